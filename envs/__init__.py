"""Soccer that is not physics: field, referee, observations, rewards, statistics, worlds."""

"""Same seed, same match for 1,000 ticks (observations, rewards, statistics); other seeds differ."""

import numpy as np

import envs
from tactics import scripted_team


def play(seed: int, steps: int = 1000):
    env = envs.make("tactical", team_size=4, opponent=scripted_team("chaser"), seed=seed)
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(123)
    obs_log, rew_log = [], []
    for _ in range(steps):
        obs, rew, *_ = env.step({a: int(rng.integers(0, 5)) for a in env.agents})
        obs_log.append(np.stack([obs[a] for a in env.possible_agents]))
        rew_log.append([rew[a] for a in env.possible_agents])
    return np.array(obs_log), np.array(rew_log), env.match.stats.summary(0)


def test_same_seed_same_match_for_1000_ticks():
    o1, r1, s1 = play(7)
    o2, r2, s2 = play(7)
    np.testing.assert_array_equal(o1, o2)
    np.testing.assert_array_equal(r1, r2)
    assert s1 == s2
    assert s1["teams"][0]["shots"] + s1["teams"][1]["shots"] > 0  # the match had kicks, so noise was drawn


def test_different_seeds_differ():
    o1, r1, _ = play(7, 300)
    o2, r2, _ = play(8, 300)
    assert not np.array_equal(o1, o2)


def test_reset_with_seed_replays_within_one_env():
    env = envs.make("tactical", team_size=2, seed=None)
    runs = []
    for _ in range(2):
        env.reset(seed=3)
        for _ in range(200):
            obs, *_ = env.step({a: 3 if i % 3 else 0 for i, a in enumerate(env.agents)})
        runs.append(np.stack(list(obs.values())))
    np.testing.assert_array_equal(runs[0], runs[1])

"""Scripted teams: formation beats chaser, chaser beats static, over a few seeded matches; names checked."""

import numpy as np
import pytest

from envs import make_match
from envs.scripted import SCRIPTED_TEAMS, scripted_team

N = 4


def duel(blue: str, red: str, matches: int = 8, seed: int = 0):
    match = make_match(team_size=N, num_matches=matches, seed=seed)
    obs = match.reset()
    a, b = scripted_team(blue), scripted_team(red)
    d = obs.shape[-1]
    while True:
        acts = np.concatenate([a.act(obs[:, :N].reshape(-1, d)).reshape(matches, N),
                               b.act(obs[:, N:].reshape(-1, d)).reshape(matches, N)], axis=1)
        tick = match.step(acts)
        obs = tick.observation
        if tick.full_time.all():
            return match.referee.score.copy()


@pytest.mark.parametrize(("stronger", "weaker"), [("chaser", "static"), ("formation", "chaser")])
def test_stronger_team_wins_more_and_scores_more(stronger, weaker):
    score = duel(stronger, weaker)
    wins, losses = (score[:, 0] > score[:, 1]).sum(), (score[:, 0] < score[:, 1]).sum()
    assert score[:, 0].sum() > score[:, 1].sum()
    assert wins > losses


def test_registry_order_and_unknown_name():
    assert list(SCRIPTED_TEAMS) == ["static", "chaser", "formation"]
    with pytest.raises(ValueError, match="unknown scripted team 'pro'.*static.*chaser.*formation"):
        scripted_team("pro")


def test_bad_observation_length():
    with pytest.raises(ValueError, match="6N \\+ 7"):
        scripted_team("chaser").act(np.zeros((4, 12)))

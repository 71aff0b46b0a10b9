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


def ticks_to_reach(monkeypatch, tolerance_rad: float, bearing_rad: float, ticks: int = 100) -> int:
    """Decision ticks robot 0 of a tactical 4 v 4 takes to steer (`envs.scripted.steer`, walking within
    tolerance_rad) to a point 2 m away, bearing_rad off its heading (the others parked far off, the ball too);
    `ticks` if it never gets there."""
    import envs.scripted as scripted

    monkeypatch.setattr(scripted, "STEER_TOLERANCE_RAD", tolerance_rad)
    match = make_match(team_size=N, num_matches=1, seed=0)
    match.reset()
    w = match.world
    xy = np.array([[[-1.0, 0.0]] + [[2.5, -2.0 + 0.6 * k] for k in range(2 * N - 1)]])
    w.place_robots(np.array([True]), xy, np.zeros((1, 2 * N)))
    w.place_ball(np.array([True]), np.array([[1.5, -2.0]]))
    target = np.array([[-1.0 + 2.0 * np.cos(bearing_rad), 2.0 * np.sin(bearing_rad)]])
    stay = int(scripted.STAY)
    for k in range(ticks):
        action = scripted.steer(scripted._View(match.observe()[0][0, :1]), target)
        if action[0] == stay:
            return k
        match.step(np.concatenate([action, np.full(2 * N - 1, stay)])[None])
    return ticks


@pytest.mark.parametrize("bearing_rad", [1.0, 2.0, -2.5])
def test_the_steer_reaches_a_point_off_its_heading_although_the_turn_coasts(bearing_rad, monkeypatch):
    """The body's turn goes on after the robot is told to walk (`envs.locomotion`): a steer that walks only
    within 0.3 rad of its target circles, as it did on the body; the shipped tolerance gets there in 20 s."""
    from envs.scripted import STEER_TOLERANCE_RAD

    assert ticks_to_reach(monkeypatch, STEER_TOLERANCE_RAD, bearing_rad) < 100
    assert ticks_to_reach(monkeypatch, 0.3, bearing_rad) == 100

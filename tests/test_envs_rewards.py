"""Reward terms per the paper and each composite equal to what its logged terms say."""

import numpy as np
import pytest

from envs import make_match
from envs.rewards import (
    CLOSE_GAIN,
    CONTROL_BASE,
    CONTROL_GAIN,
    DISTANCE_FLOOR_M,
    PAPER_X_MAX,
    PAPER_X_MIN,
    REWARD_COMPOSITES,
    reward_composite,
    reward_terms,
)


@pytest.mark.parametrize("name", sorted(REWARD_COMPOSITES))
def test_reward_equals_its_logged_terms(name):
    match = make_match(team_size=4, num_matches=4, seed=2, reward=name)
    match.reset()
    rng = np.random.default_rng(0)
    for _ in range(300):
        tick = match.step(rng.integers(0, 5, (4, 8)))
        if name == "shaped":
            total = sum(tick.composite_parts.values())
        else:
            x = np.maximum(tick.terms["goal"], 0.0) + tick.terms["close"] + tick.terms["control"]
            total = 1.0 / -np.log(np.clip(x, PAPER_X_MIN, PAPER_X_MAX))
            np.testing.assert_allclose(tick.composite_parts["x"], np.clip(x, PAPER_X_MIN, PAPER_X_MAX))
        np.testing.assert_allclose(tick.reward, total, rtol=1e-12)
        assert np.isfinite(tick.reward).all()


def test_terms_by_hand():
    n = 2
    ball_d = np.array([[0.05, 1.0, 2.0, 4.0]])  # robot 0 nearer than the floor
    goal_d = np.array([[1.0, 0.5, 3.0, 3.0]])
    terms = reward_terms(n, ball_d, goal_d, controller=np.array([0]), scorer=np.array([-1]))
    close_blue = CLOSE_GAIN / DISTANCE_FLOOR_M + CLOSE_GAIN / 1.0
    assert terms["close"][0].tolist() == pytest.approx([close_blue] * 2 + [CLOSE_GAIN / 2 + CLOSE_GAIN / 4] * 2)
    assert terms["control"][0].tolist() == pytest.approx([CONTROL_BASE + CONTROL_GAIN / 0.5] * 2 + [0.0, 0.0])
    assert terms["goal"][0].tolist() == [0.0] * 4


def test_paper_guard_keeps_the_pole_finite():
    terms = {"goal": np.array([1.0, 0.0, 0.0]), "close": np.array([0.5, 0.0, 0.3]), "control": np.array([0.0] * 3)}
    r, _ = reward_composite("paper")(terms, 4)
    assert np.isfinite(r).all() and r[0] == pytest.approx(1 / -np.log(PAPER_X_MAX))
    assert r[2] == pytest.approx(1 / -np.log(0.3))


def test_unknown_composite():
    with pytest.raises(ValueError, match="allowed: \\['paper', 'shaped'\\]"):
        reward_composite("sparse")

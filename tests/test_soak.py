"""The body's zero-fall targets at full length (marked slow: minutes on 2 cores; run with -m slow)."""

from __future__ import annotations

import pytest

from nao_wbc.trial import run_trial


@pytest.mark.slow
@pytest.mark.parametrize("primitive", ["walk", "turn_left", "turn_right", "kick", "stay"])
def test_each_primitive_for_a_minute_without_falling(primitive):
    result = run_trial(primitive, 60.0, robots=1, seed=0)
    assert result["falls"] == 0
    if primitive == "walk":
        assert result["forward_speed_mps"] >= 0.25
    if primitive.startswith("turn"):
        assert abs(result["yaw_rate_radps"]) >= 0.4
    if primitive == "kick":
        assert result["min_ball_travel_m"] >= 2.0
        assert result["max_kick_direction_error_rad"] <= 0.262  # 15 degrees
        assert result["kick_duration_s"] <= 2.5


@pytest.mark.slow
@pytest.mark.parametrize("vy", [0.2, -0.2])
def test_side_steps_at_full_speed_for_a_minute_without_falling(vy):
    result = run_trial("walk", 60.0, robots=1, seed=0, velocity=(0.0, vy, 0.0))
    assert result["falls"] == 0
    # The heading drifts 0.014-0.019 rad/s, so the sideways speed is measured in the robot's first frame.
    assert abs(result["sideways_speed_mps"]) >= 0.16


@pytest.mark.slow
def test_random_switching_for_ten_minutes_on_four_robots():
    result = run_trial("random", 600.0, robots=4, seed=0)
    assert result["min_robot_distance_m"] > 1.0, "robots met: a fall could be a collision, not the body"
    assert result["falls"] == 0

"""TacticalWorld kinematics: primitives move bodies as calibrated, footprints never overlap, the ball bounces."""

import math

import numpy as np
import pytest

from envs.calibration import load_calibration
from envs.field import field_for_team_size
from envs.tactical import TacticalWorld
from nao_wbc.primitives import Primitive

CAL = load_calibration()
WALK, LEFT, RIGHT, KICK, STAY = (int(p) for p in Primitive)


def world():
    """One robot a side on the 4v4 pitch, far apart, the ball between them."""
    w = TacticalWorld(1, 1, field=field_for_team_size(4), seed=0)
    w.place_robots(np.ones(1, bool), np.array([[[-2.0, -1.5], [2.0, 1.5]]]), np.zeros((1, 2)))
    w.place_ball(np.ones(1, bool), np.array([[0.0, 1.0]]))
    return w


def test_walk_and_turn_at_calibrated_rates():
    w = world()
    for _ in range(10):
        w.step(np.array([[WALK, LEFT]]))
    assert w.robot_xy_m[0, 0, 0] == pytest.approx(-2.0 + 10 * CAL.walk_speed_mps * w.tick_s)
    assert w.robot_heading_rad[0, 1] == pytest.approx(10 * CAL.turn_rate_radps * w.tick_s)


def test_kick_is_busy_for_its_duration_and_launches_the_ball():
    w = world()
    x0 = -(CAL.robot_radius_m + CAL.ball_radius_m + 0.5 * CAL.kick_reach_m)  # the ball within reach
    w.place_robots(np.array([True]), np.array([[[x0, 1.0], [2.0, 1.5]]]), np.zeros((1, 2)))
    events = [w.step(np.array([[KICK, STAY]])) for _ in range(1)]
    busy_ticks = 1
    while w.robot_busy[0, 0]:
        events.append(w.step(np.array([[WALK, STAY]])))  # commands are ignored while busy
        busy_ticks += 1
    assert busy_ticks * w.tick_s == pytest.approx(math.ceil(CAL.kick_duration_s / w.tick_s) * w.tick_s)
    assert w.robot_xy_m[0, 0, 0] == pytest.approx(x0)
    assert [e.kicker[0] for e in events].count(0) == 1
    for _ in range(60):
        w.step(np.array([[STAY, STAY]]))
    travel = w.ball_xy_m[0, 0]
    expected = CAL.ball_launch_speed_mps**2 / (2 * CAL.ball_rolling_decel_mps2)
    assert travel == pytest.approx(expected, rel=0.1)
    assert abs(w.ball_xy_m[0, 1] - 1.0) < 0.2


def test_footprints_never_overlap():
    w = TacticalWorld(16, 4, seed=1)
    rng = np.random.default_rng(0)
    w.place_robots(np.ones(16, bool), rng.uniform(-0.4, 0.4, (16, 8, 2)), rng.uniform(-3, 3, (16, 8)))
    for _ in range(20):
        w.step(np.full((16, 8), WALK))
    d = w.robot_xy_m[:, :, None] - w.robot_xy_m[:, None]
    dist = np.hypot(d[..., 0], d[..., 1]) + np.eye(8) * 10
    assert dist.min() > 2 * CAL.robot_radius_m - 0.05  # residual of one push per tick in a crowd


def test_ball_bounces_off_a_robot_and_walking_pushes_it():
    w = world()
    w.place_robots(np.array([True]), np.array([[[1.0, 1.0], [2.0, -1.5]]]), np.array([[math.pi, 0.0]]))
    w.place_ball(np.array([True]), np.array([[0.0, 1.0]]))
    w._ball_v[0] = (1.5, 0.0)
    touched = [w.step(np.array([[STAY, STAY]])).toucher[0] for _ in range(6)]
    assert 0 in touched and w.ball_velocity_mps[0, 0] < 0  # bounced back
    assert w.ball_xy_m[0, 0] < 1.0 - CAL.robot_radius_m
    w = world()
    w.place_robots(np.array([True]), np.array([[[-0.5, 1.0], [2.0, -1.5]]]), np.zeros((1, 2)))
    for _ in range(40):
        w.step(np.array([[WALK, STAY]]))
    assert w.ball_xy_m[0, 0] > w.robot_xy_m[0, 0, 0] > 0.5  # dribbled ahead of the robot


def test_fall_chance_one_makes_pushers_fall():
    from dataclasses import replace

    cal = replace(CAL, fall_chance_per_contact_tick=1.0)
    w = TacticalWorld(1, 1, calibration=cal, seed=0)
    w.place_robots(np.array([True]), np.array([[[0.0, 0.0], [0.3, 0.0]]]), np.zeros((1, 2)))
    events = w.step(np.array([[WALK, STAY]]))
    assert events.fell[0].tolist() == [True, False] and w.robot_fallen[0, 0]
    xy = w.robot_xy_m[0, 0].copy()
    w.step(np.array([[WALK, STAY]]))
    np.testing.assert_allclose(w.robot_xy_m[0, 0], xy)  # lies still


def test_num_matches_checked():
    with pytest.raises(ValueError, match="num_matches"):
        TacticalWorld(0, 4)

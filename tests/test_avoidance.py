"""Walking among robots: a forward step slows and side-steps for a robot in the corridor ahead, nothing else."""

from __future__ import annotations

import math

import numpy as np
import pytest

from nao_wbc.avoidance import LOOK_AHEAD_M, STOP_M, avoiding_step
from nao_wbc.primitives import Command, Primitive
from nao_wbc.squad import Squad

WALK = (0.1, 0.0, 0.0)
SIDE_M = 0.08


def test_a_clear_corridor_changes_nothing():
    beside = np.array([[0.05, 0.30], [-0.3, 0.0], [LOOK_AHEAD_M + 0.05, 0.0]])  # shoulder to shoulder, behind, far
    assert avoiding_step(WALK, beside, SIDE_M) == WALK


def test_a_robot_ahead_slows_the_walk_and_steps_away_from_its_side():
    dx, dy, dth = avoiding_step(WALK, np.array([[0.40, 0.05]]), SIDE_M)  # ahead, a little to the left
    assert 0.0 < dx < WALK[0] and dy < 0.0 and dth == 0.0  # slower, stepping right
    dx_near, dy_near, _ = avoiding_step(WALK, np.array([[STOP_M, -0.05]]), SIDE_M)
    assert dx_near == 0.0 and dy_near == pytest.approx(SIDE_M)  # no forward step, stepping left


def test_sides_mirror():
    points = np.array([[0.35, 0.12], [0.5, -0.2]])
    dx, dy, dth = avoiding_step((0.1, 0.0, 0.3), points, SIDE_M)
    dx_m, dy_m, dth_m = avoiding_step((0.1, 0.0, -0.3), points * [1.0, -1.0], SIDE_M)
    assert (dx_m, dy_m, dth_m) == pytest.approx((dx, -dy, -dth))


def test_backward_steps_and_turns_in_place_are_left_alone():
    ahead = np.array([[0.3, 0.0]])
    assert avoiding_step((-0.05, 0.0, 0.0), ahead, SIDE_M) == (-0.05, 0.0, 0.0)
    assert avoiding_step((0.0, 0.0, 0.6), ahead, SIDE_M) == (0.0, 0.0, 0.6)


def test_a_ball_before_the_robot_ahead_is_contested_not_walked_round():
    opponent_beyond_ball = np.array([[0.45, 0.0]])
    assert avoiding_step(WALK, opponent_beyond_ball, SIDE_M, ball_xy=np.array([0.3, 0.05])) == WALK
    assert avoiding_step(WALK, opponent_beyond_ball, SIDE_M, ball_xy=np.array([0.6, 0.0])) != WALK  # ball beyond
    assert avoiding_step(WALK, opponent_beyond_ball, SIDE_M, ball_xy=np.array([0.3, 0.5])) != WALK  # off to a side


def _head_on(avoid: bool) -> Squad:
    squad = Squad(2, spacing_m=3.0)
    squad.avoid_robots = avoid
    squad.stand_robot(0, -0.75, 0.0, 0.0)
    squad.stand_robot(1, 0.75, 0.05, math.pi)
    for ctrl in squad.controllers:
        ctrl.set_command(Command(Primitive.WALK))
    while squad.time_s < 10.0:
        squad.tick()
    return squad


def test_two_robots_walking_head_on_pass_each_other():
    squad = _head_on(avoid=True)
    assert squad.falls == 0
    assert squad.robots[0].position_xy()[0] > 0.75 and squad.robots[1].position_xy()[0] < -0.75  # past each other
    assert _head_on(avoid=False).falls > 0  # without looking, the same walk falls: the test provokes a collision

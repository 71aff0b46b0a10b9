"""Walking among robots: a forward step slows and side-steps for a robot in the corridor ahead, nothing else; and
every robot keeps off a fallen one."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from nao_wbc.avoidance import (
    BACKING_CLEARANCE_M,
    KEEP_OFF_M,
    LOOK_AHEAD_M,
    SIDE_CLEARANCE_M,
    STOP_M,
    avoiding_step,
    keep_off_step,
)
from nao_wbc.controller import WholeBodyController
from nao_wbc.primitives import Command, Primitive
from nao_wbc.squad import Squad

WALK = (0.1, 0.0, 0.0)
SIDE_M = 0.08
BACK_M = 0.08
NOBODY = np.empty((0, 2))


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


def test_no_side_step_goes_into_a_robot_right_beside():
    beside_left = np.array([[-0.03, SIDE_CLEARANCE_M - 0.05]])  # beside, not in the corridor ahead
    assert avoiding_step((0.05, 0.04, 0.2), beside_left, SIDE_M) == (0.05, 0.0, 0.2)  # toward it: no side step
    assert avoiding_step((0.05, -0.04, 0.2), beside_left, SIDE_M) == (0.05, -0.04, 0.2)  # away from it
    assert avoiding_step((0.0, -0.04, 0.0), beside_left * [1.0, -1.0], SIDE_M) == (0.0, 0.0, 0.0)  # mirrored
    farther = np.array([[0.05, SIDE_CLEARANCE_M + 0.05], [SIDE_CLEARANCE_M + 0.05, 0.1]])
    assert avoiding_step((0.0, 0.04, 0.0), farther, SIDE_M) == (0.0, 0.04, 0.0)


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


def test_a_fallen_robot_within_reach_is_stepped_straight_away_from():
    assert keep_off_step(NOBODY, NOBODY, BACK_M, SIDE_M) is None
    far = np.array([[KEEP_OFF_M + 0.01, 0.0], [0.0, -KEEP_OFF_M - 0.01]])
    assert keep_off_step(far, NOBODY, BACK_M, SIDE_M) is None
    dx, dy, dth = keep_off_step(np.array([[0.2, 0.0], [0.3, 0.1]]), NOBODY, BACK_M, SIDE_M)  # ahead: back off
    assert (dx, dy, dth) == pytest.approx((-BACK_M, 0.0, 0.0))
    dx, dy, _ = keep_off_step(np.array([[0.0, 0.25]]), NOBODY, BACK_M, SIDE_M)  # on the left: step right
    assert dx == pytest.approx(0.0) and dy == pytest.approx(-SIDE_M)
    points, standing = np.array([[0.15, 0.2], [0.4, -0.3]]), np.array([[0.5, 0.5]])
    mirrored = keep_off_step(points * [1.0, -1.0], standing * [1.0, -1.0], BACK_M, SIDE_M)
    assert mirrored == pytest.approx(tuple(np.array(keep_off_step(points, standing, BACK_M, SIDE_M)) * [1, -1, 1]))


def test_a_robot_between_a_fallen_one_and_a_standing_one_stands_where_it_is():
    fallen = np.array([[0.2, 0.0]])
    behind = np.array([[-BACKING_CLEARANCE_M + 0.05, 0.05]])
    assert keep_off_step(fallen, behind, BACK_M, SIDE_M) == (0.0, 0.0, 0.0)
    ahead = np.array([[0.3, 0.1]])  # a standing robot beside the fallen one does not stop the backing off
    assert keep_off_step(fallen, ahead, BACK_M, SIDE_M) == pytest.approx((-BACK_M, 0.0, 0.0))
    ctrl = WholeBodyController()
    ctrl.set_command(Command(Primitive.WALK))
    ctrl.see_robots(np.concatenate([fallen, behind]), fallen=np.array([True, False]))
    assert ctrl._wanted_step(None) is None  # it stands


@pytest.mark.parametrize("command", [Command(Primitive.STAY), Command(Primitive.TURN_LEFT),
                                     Command(Primitive.WALK)], ids=["stay", "turn", "walk"])
def test_whatever_it_was_told_a_robot_steps_off_a_fallen_one(command):
    ctrl = WholeBodyController()
    ctrl.set_command(command)
    points = np.array([[0.25, 0.0], [0.6, 0.3]])
    back_off = pytest.approx((-ctrl.settings.max_step_dx_backward_m, 0.0, 0.0))
    ctrl.see_robots(points, fallen=np.array([True, False]))
    assert ctrl._wanted_step(None) == back_off
    ctrl.see_robots(points, fallen=np.array([False, False]))  # the same robot standing: the command's own step
    assert ctrl._wanted_step(None) != back_off


def _beside_a_fallen_robot(avoid: bool) -> tuple[Squad, float]:
    """Robot 0 stands told to STAY, robot 1 lies on its back before it, head toward it; robot 0 is watched 3 s.
    Returns the squad and the nearest any point of robot 1 came to robot 0's torso over the last second [m]."""
    squad = Squad(2, spacing_m=3.0)
    squad.avoid_robots = avoid
    squad.stand_robot(0, 0.0, 0.0, 0.0)
    lying = squad.robots[1]
    squad.data.qpos[lying.root_qpos] = [0.36, 0.0, 0.1, math.cos(-math.pi / 4), 0.0, math.sin(-math.pi / 4), 0.0]
    squad.data.qvel[lying.root_dof] = 0.0
    mujoco.mj_forward(squad.model, squad.data)
    squad.records[1].down = True
    squad.getups[1].start(lying.joint_positions())
    nearest = math.inf
    while squad.time_s < 3.0:
        squad.tick()
        if squad.time_s > 2.0:
            points = squad.data.xpos[lying.body_ids, :2] - squad.robots[0].position_xy()
            nearest = min(nearest, float(np.hypot(points[:, 0], points[:, 1]).min()))
    return squad, nearest


def test_a_standing_robot_backs_off_a_fallen_one_before_it():
    squad, nearest = _beside_a_fallen_robot(avoid=True)
    assert squad.records[0].falls == 0
    assert nearest > KEEP_OFF_M - 0.05
    _, nearest_blind = _beside_a_fallen_robot(avoid=False)
    assert nearest_blind < KEEP_OFF_M - 0.1  # not looking, it stays where the fallen robot reaches it

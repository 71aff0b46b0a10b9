"""Push recovery: the capture point the IMU implies, the footsteps moved toward it, the stop, and the catch step.

A walk pushed beyond its own sway (`WalkSettings.capture_error_m`) moves its next footsteps toward the measured
capture point (unless another robot stands that way) and stops, then walks on. Without it, a walk pushed at
2 N s rocked itself over sideways within a second in most directions (bench/push.py measures the rates).
A stand pushed forward or back beyond what its soles hold steps toward the capture point (`catch_step`);
without it, a stand pushed forward or back at 2.75 N s tipped over."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from nao_wbc.catch_step import CatchSettings, CatchStep, catch_swing
from nao_wbc.controller import CONTROL_DT_S, GRAVITY_MPS2, SensorReading, WalkSettings, WholeBodyController
from nao_wbc.primitives import Command, Primitive
from nao_wbc.squad import Squad

PUSH_NS = 2.0
WALK_BEFORE_PUSH_S = 2.0
WATCH_S = 2.0
# Pushes (degrees off the robot's heading, counter-clockwise) that the walk without push recovery fell from.
PUSH_DIRECTIONS_DEG = (75, 240, 270)


def _quat_about(axis: str, angle_rad: float) -> np.ndarray:
    q = np.zeros(4)
    mujoco.mju_axisAngle2Quat(q, np.array([1.0, 0.0, 0.0] if axis == "x" else [0.0, 1.0, 0.0]), angle_rad)
    return q


def test_the_capture_point_error_is_the_tilt_and_the_gyro_as_an_inverted_pendulum():
    ctrl = WholeBodyController()
    h = ctrl.settings.com_height_m
    omega = math.sqrt(GRAVITY_MPS2 / h)
    upright = SensorReading(np.array([1.0, 0.0, 0.0, 0.0]), np.zeros(3), 25.0, 25.0)
    np.testing.assert_allclose(ctrl.capture_point_error(upright), 0.0, atol=1e-3)
    leaning_forward = SensorReading(_quat_about("y", 0.1), np.array([0.0, 0.5, 0.0]), 25.0, 25.0)
    np.testing.assert_allclose(ctrl.capture_point_error(leaning_forward), [h * (0.1 + 0.5 / omega), 0.0],
                               atol=2e-3)
    rolling_right = SensorReading(_quat_about("x", 0.1), np.array([0.5, 0.0, 0.0]), 25.0, 25.0)
    np.testing.assert_allclose(ctrl.capture_point_error(rolling_right), [0.0, -h * (0.1 + 0.5 / omega)],
                               atol=2e-3)


def _pushed_walk(direction_deg: float, settings: WalkSettings | None = None) -> Squad:
    """A robot walks, is pushed, and is watched for WATCH_S; returns the squad."""
    squad = Squad(1, settings=settings)
    squad.set_command(0, Command(Primitive.WALK))
    for _ in range(round(WALK_BEFORE_PUSH_S / CONTROL_DT_S)):
        squad.tick()
    _push_and_watch(squad, direction_deg, PUSH_NS)
    return squad


def _push_and_watch(squad: Squad, direction_deg: float, impulse_ns: float) -> None:
    """Push robot 0 `direction_deg` off its heading and watch it for WATCH_S, or until it is down."""
    angle = squad.robots[0].yaw_rad() + math.radians(direction_deg)
    squad.push(0, impulse_ns * np.array([math.cos(angle), math.sin(angle)]))
    for _ in range(round(WATCH_S / CONTROL_DT_S)):
        squad.tick()
        if squad.records[0].down:
            break


@pytest.mark.parametrize("direction_deg", PUSH_DIRECTIONS_DEG)
def test_a_pushed_walk_steps_toward_the_capture_point_stops_and_walks_on(direction_deg):
    squad = _pushed_walk(direction_deg)
    ctrl, nao = squad.controllers[0], squad.robots[0]
    assert squad.records[0].falls == 0
    assert ctrl.stats.pushes_felt == 1 and ctrl.stats.capture_steps >= 1
    x0 = nao.position_xy()
    for _ in range(200):
        squad.tick()
    heading = nao.yaw_rad()
    assert squad.records[0].falls == 0 and ctrl.mode == "walk"
    assert (nao.position_xy() - x0) @ [math.cos(heading), math.sin(heading)] > 0.2  # on its way again


def test_the_same_pushes_fell_the_walk_without_push_recovery():
    off = WalkSettings(capture_error_m=math.inf)
    falls = sum(_pushed_walk(d, off).records[0].falls for d in PUSH_DIRECTIONS_DEG)
    assert falls >= 2


@pytest.mark.parametrize("velocity", [None, (0.0, 0.13, 0.0), (-0.25, 0.0, 0.0), (0.25, 0.0, 0.5)],
                         ids=["forward", "sideways", "backward", "curve"])
def test_a_walk_alone_never_takes_its_own_sway_for_a_push(velocity):
    squad = Squad(1)
    squad.set_command(0, Command(Primitive.WALK, velocity=velocity))
    for _ in range(500):
        squad.tick()
    squad.set_command(0, Command(Primitive.TURN_LEFT))
    for _ in range(300):
        squad.tick()
    squad.set_command(0, Command(Primitive.STAY))  # ... nor a stand its stop
    for _ in range(300):
        squad.tick()
    stats = squad.controllers[0].stats
    assert stats.pushes_felt == 0 and stats.catch_steps == 0 and squad.records[0].falls == 0
    assert squad.controllers[0].mode == "stand"


def test_a_pushed_walk_does_not_step_toward_a_robot_beside_it():
    ctrl = WholeBodyController()
    ctrl.see_robots(np.array([[0.25, 0.05], [0.3, -0.1]]))  # a robot just ahead
    assert ctrl._robot_toward(np.array([0.05, 0.0]))  # pushed toward it: no step that way
    assert not ctrl._robot_toward(np.array([-0.05, 0.0]))  # pushed away from it: step
    ctrl.see_robots(np.array([[1.0, 0.0]]))  # one farther off than capture_clearance_m
    assert not ctrl._robot_toward(np.array([0.05, 0.0]))


# ----------------------------------------------------------------- the catch step from a stand
CATCH_PUSH_NS = 2.75  # a stand without the catch step fell from every such push forward or back (bench/push.py)
SIDE_BY_SIDE = np.array([[0.0, 0.05], [0.0, -0.05]])  # (left, right) sole centres from their middle [m]


def test_a_stand_steps_only_when_the_capture_point_leaves_what_the_soles_hold():
    s = CatchSettings()
    inside = np.array([0.8 * s.trigger_m, 0.0])
    assert catch_swing(s, inside, SIDE_BY_SIDE, (20.0, 30.0)) is None
    assert catch_swing(s, -inside, SIDE_BY_SIDE, (20.0, 30.0)) is None
    assert catch_swing(s, np.array([0.0, 0.2]), SIDE_BY_SIDE, (20.0, 30.0)) is None  # sideways: the soles hold
    beyond = np.array([1.2 * s.trigger_m, 0.0])
    assert catch_swing(s, beyond, SIDE_BY_SIDE, (20.0, 30.0)) is True  # the less loaded foot
    assert catch_swing(s, beyond, SIDE_BY_SIDE, (30.0, 20.0)) is False  # mirrored: the other one
    assert catch_swing(s, -beyond, SIDE_BY_SIDE, (30.0, 20.0)) is False


def test_a_staggered_stance_holds_more_and_steps_with_the_foot_that_can_go_that_way():
    s = CatchSettings()
    left_ahead = np.array([[0.05, 0.05], [-0.05, -0.05]])
    assert catch_swing(s, np.array([s.trigger_m + 0.03, 0.0]), left_ahead, (20.0, 30.0)) is None
    assert catch_swing(s, np.array([s.trigger_m + 0.06, 0.0]), left_ahead, (20.0, 30.0)) is False  # rear foot
    assert catch_swing(s, np.array([-s.trigger_m - 0.06, 0.0]), left_ahead, (30.0, 20.0)) is True  # front foot


def _sole(x: float, y: float) -> np.ndarray:
    T = np.eye(4)
    T[:2, 3] = x, y
    return T


def test_the_catch_step_aims_at_the_capture_point_within_a_step_while_it_lifts():
    s = CatchSettings()
    step = CatchStep(_sole(0.0, -0.05), _sole(0.0, 0.05), np.array([0.0, 0.0, 0.25]), True, s)
    np.testing.assert_allclose(step.swing_pose(0.0)[:3, 3], [0.0, 0.05, 0.0])
    step.aim(0.0, np.array([0.06, 0.10]))  # seen from the stance sole: ahead, and a little outward
    np.testing.assert_allclose(step.swing_pose(s.duration_s)[:3, 3], [0.06, 0.05, 0.0], atol=1e-12)
    step.aim(0.05, np.array([0.04, 0.10]))  # nearer than before: the aim stays
    np.testing.assert_allclose(step.swing_pose(s.duration_s)[:3, 3], [0.06, 0.05, 0.0], atol=1e-12)
    step.aim(0.05, np.array([0.5, 0.2]))  # far ahead and outward: a step's worth at most
    np.testing.assert_allclose(step.swing_pose(s.duration_s)[:3, 3],
                               [s.max_forward_m, 0.05 + s.max_outward_m, 0.0], atol=1e-12)
    assert step.swing_pose(s.lift_s)[2, 3] == pytest.approx(s.lift_z_m)
    step.aim(s.lift_s + 0.01, np.array([-0.5, 0.0]))  # on its way down: too late to re-aim
    assert step.swing_pose(s.duration_s)[0, 3] == pytest.approx(s.max_forward_m)
    inward = CatchStep(_sole(0.0, -0.05), _sole(0.0, 0.05), np.zeros(3), True, s)
    inward.aim(0.0, np.array([0.08, -0.3]))  # a left foot never moves inward, across the right one
    assert inward.swing_pose(s.duration_s)[1, 3] == pytest.approx(0.05)


def _feet_along(squad: Squad, direction_deg: float) -> np.ndarray:
    """Both soles' centres (left, right) along the push's direction [m]."""
    nao = squad.robots[0]
    angle = nao.yaw_rad() + math.radians(direction_deg)
    return np.array([nao.data.geom_xpos[nao.foot_geoms[s]][:2] @ [math.cos(angle), math.sin(angle)] for s in "LR"])


def _pushed_stand(direction_deg: float, catch: CatchSettings | None = None) -> tuple[Squad, np.ndarray]:
    """A robot stands, is pushed at CATCH_PUSH_NS, and is watched for WATCH_S; the squad, and how far each foot
    moved along the push."""
    squad = Squad(1)
    if catch is not None:
        squad.controllers[0].catch_settings = catch
    for _ in range(round(1.0 / CONTROL_DT_S)):
        squad.tick()
    before = _feet_along(squad, direction_deg)
    _push_and_watch(squad, direction_deg, CATCH_PUSH_NS)
    return squad, _feet_along(squad, direction_deg) - before


@pytest.mark.parametrize("direction_deg", [0, 180])
def test_a_stand_pushed_forward_or_back_catches_itself_with_a_step(direction_deg):
    squad, moved = _pushed_stand(direction_deg)
    ctrl = squad.controllers[0]
    assert squad.records[0].falls == 0 and ctrl.stats.catch_steps >= 1
    assert ctrl.mode == "stand" and squad.robots[0].tilt_rad() < 0.05  # standing still again
    assert moved.max() > 0.04  # a foot stepped along the push ...
    assert moved.min() > -0.01  # ... and neither went against it


def test_the_same_pushes_fell_a_stand_without_the_catch_step():
    off = CatchSettings(trigger_m=math.inf)
    assert all(_pushed_stand(d, off)[0].records[0].falls == 1 for d in (0, 180))

"""Push recovery while walking: the capture point the IMU implies, the footsteps moved toward it, and the stop.

A walk pushed beyond its own sway (`WalkSettings.capture_error_m`) moves its next footsteps toward the measured
capture point (unless another robot stands that way) and stops, then walks on. Without it, a walk pushed at
2 N s rocked itself over sideways within a second in most directions (bench/push.py measures the rates).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from nao_wbc.controller import CONTROL_DT_S, GRAVITY_MPS2, SensorReading, WalkSettings, WholeBodyController
from nao_wbc.primitives import Command, Primitive
from nao_wbc.squad import Squad

PUSH_NS = 2.0
WALK_BEFORE_PUSH_S = 2.0
WATCH_S = 2.0
# Pushes (degrees off the robot's heading, counter-clockwise) that the walk without push recovery fell from.
PUSH_DIRECTIONS_DEG = (45, 135, 270)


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
    angle = squad.robots[0].yaw_rad() + math.radians(direction_deg)
    squad.push(0, PUSH_NS * np.array([math.cos(angle), math.sin(angle)]))
    for _ in range(round(WATCH_S / CONTROL_DT_S)):
        squad.tick()
        if squad.records[0].down:
            break
    return squad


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
    assert squad.controllers[0].stats.pushes_felt == 0 and squad.records[0].falls == 0


def test_a_pushed_walk_does_not_step_toward_a_robot_beside_it():
    ctrl = WholeBodyController()
    ctrl.see_robots(np.array([[0.25, 0.05], [0.3, -0.1]]))  # a robot just ahead
    assert ctrl._robot_toward(np.array([0.05, 0.0]))  # pushed toward it: no step that way
    assert not ctrl._robot_toward(np.array([-0.05, 0.0]))  # pushed away from it: step
    ctrl.see_robots(np.array([[1.0, 0.0]]))  # one farther off than capture_clearance_m
    assert not ctrl._robot_toward(np.array([0.05, 0.0]))

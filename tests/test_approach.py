"""The walk-up kick's approach: where it puts the feet, how it steers, when it is lined up (no physics)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from nao_wbc.approach import ApproachSettings, BallApproach, foot_to_ball_m, kick_pose
from nao_wbc.planar import from_frame, in_frame

FOOT_IN_STANCE = np.array([0.0, 0.05])  # the left sole 5 cm left of the stance (0.10 m feet spacing)
SETTINGS = ApproachSettings()


def approach_to(ball, direction_rad, stance=(0.0, 0.0, 0.0)) -> BallApproach:
    ball = np.array(ball, float)
    target = ball + 3.0 * np.array([math.cos(direction_rad), math.sin(direction_rad)])
    return BallApproach(ball, target, FOOT_IN_STANCE, np.array(stance, float), SETTINGS)


@pytest.mark.parametrize("left_foot", [True, False])
@pytest.mark.parametrize("direction_rad", [0.0, 1.2, -2.5])
def test_the_kick_pose_puts_the_kicking_sole_behind_the_ball_just_inside_the_kick_line(left_foot, direction_rad):
    ball = np.array([1.0, -0.4])
    pose = kick_pose(ball, direction_rad, left_foot, FOOT_IN_STANCE, SETTINGS)
    sole = from_frame(pose, FOOT_IN_STANCE * (1.0 if left_foot else -1.0))
    ball_from_sole = in_frame(np.array([*sole, direction_rad]), ball)
    outward = SETTINGS.ball_outward_m * (1.0 if left_foot else -1.0)  # toward the kicking foot's outer side
    assert ball_from_sole == pytest.approx([foot_to_ball_m(SETTINGS), outward], abs=1e-12)
    assert pose[2] == pytest.approx(direction_rad)


def test_a_ball_between_the_robot_and_its_kick_pose_is_walked_round():
    a = approach_to((0.4, 0.0), math.pi)  # kick back toward the robot: the pose lies beyond the ball
    stance = np.array([0.0, 0.0, 0.0])
    waypoint = a.waypoint(stance)
    assert not np.allclose(waypoint, a.pose)
    assert abs(in_frame(np.array([*a.ball_xy, a.direction_rad]), waypoint[:2])[1]) >= SETTINGS.detour_m - 1e-9
    behind = from_frame(a.pose, (-0.1, 0.0))  # once behind the ball, straight to the pose
    assert np.allclose(a.waypoint(np.array([*behind, a.pose[2]])), a.pose)


def test_no_speed_is_asked_that_the_ramps_could_not_stop_within_the_error_left():
    decel = (0.5, 0.2, 1.0)
    for heading_err in (0.05, 0.2, 0.6, 1.5):  # the kick pose turned away, nearby: the robot turns in place
        a = approach_to((0.25, 0.05), heading_err)
        stance = a.pose.copy()
        stance[2] -= heading_err
        _, _, wz = a.velocity(stance, decel)
        assert 0.0 < wz <= math.sqrt(2.0 * decel[2] * heading_err) + 1e-9
    _, _, wz_unbraked = a.velocity(stance)
    assert wz_unbraked > wz


def test_full_side_steps_and_full_turns_are_not_asked_together():
    a = approach_to((0.3, 0.6), -1.4)
    stance = from_frame(a.pose, (0.0, -0.8))  # far to the pose's right, and turned
    vx, vy, wz = a.velocity(np.array([*stance, a.pose[2] + 1.2]))
    assert math.hypot(vy / SETTINGS.max_sideways_mps, wz / SETTINGS.max_turn_radps) <= 1.0 + 1e-9


@pytest.mark.parametrize("left_foot", [True, False])
def test_lined_up_takes_little_outward_error_the_kick_cannot_aim_in_for(left_foot):
    a = approach_to((0.3, 0.1 if left_foot else -0.1), 0.0)
    assert a.kick_left is left_foot
    out = 1.0 if left_foot else -1.0  # the kicking foot's outer side
    at = a.pose
    assert a.lined_up(at)
    shifted = lambda d: np.array([*from_frame(at, (0.0, out * d)), at[2]])  # noqa: E731
    assert a.lined_up(shifted(-0.02))  # foot 2 cm in from its place: the kick aims it out at the ball
    assert not a.lined_up(shifted(0.01))  # 1 cm out: the kick may aim in only 6 mm (the support foot is there)
    assert not a.lined_up(shifted(-0.04))

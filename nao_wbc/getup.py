"""Getting up after a fall: keyframed motions on the robot's own joints and motors, from the front and the back.

A fallen robot first lies still (its gyro quiet for `STILL_S`, or `STILL_MAX_S` at most: a motion started while
it still rolls meets the floor somewhere else), holding its joints where they were as it fell; then lets its
servos go slack where the joints now are for `RELAX_S` (pressed into the floor by its own servos, a robot got
up from its chest at the first try 52% of the time in the push trial, seeds 0-1, against 63%); if a joint is
warm (`COOL_RISE`), lies on, slack, while its motors cool; reads from its IMU which way it lies, and plays that
motion.
Between keyframes each joint target follows a minimum-jerk curve from where the last keyframe left it; the
first keyframe starts from the joints as the encoders read them. After the last keyframe (the walk's stand
pose) it holds still for `CHECK_S` and checks: torso upright and both feet loaded is a get-up; anything else
is a failed try, and it lies still and tries again. The body never gives up by itself: after how many failed
tries the referee steps in is the match's rule (`squad.GETUP_TRIES`).

The front motion follows the third probe in the WBC notes: lift the arms clear of the torso, push up onto hands
and knees, then a wide frog squat (HipYawPitch near its limit, so the feet come down beside the torso) while the
hands push the body back over the feet, then rise with the centre of mass kept over the soles. In the squat and
the rise the ankles were solved so the soles lie flat on the floor and the centre of mass stays over them
(`tests/test_getup.py` checks both on the model). From the back the robot does not sit up (on this model the
torso never got past a V-sit on the pelvis): it rolls onto its chest, settles, and goes on from the frog. On
its side, or on its chest rolled onto a shoulder (`FALLEN_ROLL_SIN`), it tucks its legs, which tips it over, and
goes on by how it then lies. The joints between the keyframes are the servos' business.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from enum import Enum

import numpy as np

from .controller import CONTROL_DT_S, SensorReading, vertical_row
from .nao_v5 import nao_v5
from .planar import min_jerk

STILL_GYRO_RADPS = 0.5  # a robot whose torso turns slower than this lies still ...
STILL_S = 0.2  # ... once it has for this long [s]
STILL_MAX_S = 1.5  # a robot that never lies quite still (rocking on a limb) starts after this anyway [s]
RELAX_S = 0.2  # lying still, it first lets its servos go slack where the joints are this long [s]
# A joint warmer than this (its temperature rise over ambient, of the rated rise) reaches the rated rise mid-motion
# and is held to its nominal torque (`actuators`): every back try that failed on real falls stood with the motors
# cold. So a warm robot lies on, slack (its servos following the joints, so they carry no load), while its
# windings cool (in seconds; the motor bodies take minutes), at most COOL_MAX_S. On 405 real tries (the push
# trial, seeds 0-1) 353 stood without the wait; with it 382 (holding the pose instead of going slack: 366).
COOL_RISE = 0.8
COOL_MAX_S = 4.0  # [s]
# after a motion that ends lying (roll, tip) the robot lies this long, then goes on (0.2 s failed 6 of 32) [s]
LIE_SETTLE_S = 0.25
CHECK_S = 0.15  # after the motion, it stands still this long before the check [s]
STAND_TILT_RAD = 0.25  # the check: torso within this of upright ...
STAND_FOOT_FORCE_N = 5.0  # ... and both feet carrying at least this
# Lying on the chest: the torso's forward (x) axis points down more steeply than this (sine of the angle under
# the horizontal); on the back, up. Between the two the robot lies on its side, and rolls onto its chest first.
LYING_FACE_SIN = 0.5
# A fallen robot on its chest but rolled onto a shoulder more steeply than this (sine of the torso's sideways axis
# under the horizontal) starts as if on its side: the front motion got up from none of 52 real falls rolled past
# 17 deg, and from fewer the more it lay rolled past 6 deg; the tip and what follows it get up from nearly all. On
# 456 real tries from the chest or the side (push trial, walking and turning) 420 stood with the line at 17 deg,
# 450 at 9 deg (the mean try 3.05 s and 3.23 s). (After the roll the robot still leans so as it comes onto its
# chest, and the motion after it is made for that.)
FALLEN_ROLL_SIN = 0.15

# Joints a keyframe names by their left-side name (without the L); the right side is the mirror image: its roll
# and yaw joints turn the other way. HipYawPitch is one motor for both legs; the head is not mirrored.
_MIRRORED = {"HipRoll", "AnkleRoll", "ShoulderRoll", "ElbowYaw", "ElbowRoll", "WristYaw"}


class Lying(Enum):
    FRONT = "front"
    BACK = "back"
    SIDE = "side"


@dataclass(frozen=True)
class Keyframe:
    """Joint targets [deg] reached `duration_s` after the keyframe before. A joint is named by its left-side name
    without the L (both sides, the right mirrored) or by its motor's full name (that side alone, the motor's own
    sign); joints not named keep the stand pose."""

    duration_s: float
    angles_deg: Mapping[str, float]


def _frame(duration_s: float, **angles_deg: float) -> Keyframe:
    return Keyframe(duration_s, angles_deg)


_ARMS_STRAIGHT = dict(ElbowYaw=0.0, ElbowRoll=-2.0)
_LEGS_STRAIGHT = dict(HipPitch=0.0, KneePitch=0.0, AnklePitch=0.0)
_FROG = dict(HipYawPitch=-65.0, HipPitch=-88.0, KneePitch=121.0, ShoulderRoll=5.0, **_ARMS_STRAIGHT)

# The squat both motions reach (torso pitched 30 deg forward, centre of mass over the soles), then the rise: the
# joints go linearly from the squat to the stand pose, the torso's pitch chosen at each step so the centre of
# mass stays over the soles' centre, the ankles solved for flat soles.
SQUAT = _frame(0.29, **_FROG, ShoulderPitch=60.0, AnklePitch=-12.8, AnkleRoll=-4.0)
RISE = (
    _frame(0.14, HipYawPitch=-48.8, HipPitch=-73.7, KneePitch=107.7, ShoulderPitch=67.2, ShoulderRoll=5.5,
           ElbowYaw=-17.2, ElbowRoll=-7.9, AnklePitch=-23.0, AnkleRoll=-4.5),
    _frame(0.17, HipYawPitch=-32.5, HipPitch=-59.4, KneePitch=94.5, ShoulderPitch=74.4, ShoulderRoll=5.9,
           ElbowYaw=-34.4, ElbowRoll=-13.9, AnklePitch=-30.9, AnkleRoll=-3.1),
    _frame(0.17, HipYawPitch=-16.2, HipPitch=-45.1, KneePitch=81.2, ShoulderPitch=81.6, ShoulderRoll=6.4,
           ElbowYaw=-51.6, ElbowRoll=-19.8, AnklePitch=-35.2, AnkleRoll=-1.0),
)

# Feet beside the torso, the hands pushing forward so the body goes back over them (hands pulled back here, on a
# grippy floor, tipped it onto its head), then the arms let go.
FROG_PUSH = _frame(0.29, **_FROG, ShoulderPitch=-30.0, AnklePitch=-35.9, AnkleRoll=-22.7)
FROG_LET_GO = _frame(0.45, **_FROG, ShoulderPitch=40.0, AnklePitch=-23.8, AnkleRoll=-14.4)

FRONT = (
    _frame(0.19, ShoulderPitch=90.0, ShoulderRoll=76.0, **_ARMS_STRAIGHT, **_LEGS_STRAIGHT),  # arms out sideways
    _frame(0.11, ShoulderPitch=-90.0, ShoulderRoll=76.0, **_ARMS_STRAIGHT, **_LEGS_STRAIGHT),
    _frame(0.14, ShoulderPitch=-90.0, ShoulderRoll=5.0, **_ARMS_STRAIGHT, **_LEGS_STRAIGHT),  # arms overhead
    # push up, tuck the knees under the hips; from here on the arms' angles and the durations were refined by a
    # cross-entropy search on real falls (see ROLL), first cold (68% to 86% of 292 falls at the first try), then
    # again with each fall's motors as warm as they were (after minutes of walking and falls): 61% to 75% of 290
    _frame(0.06, ShoulderPitch=15.7, ShoulderRoll=5.0, **_ARMS_STRAIGHT, **_LEGS_STRAIGHT),
    _frame(0.43, ShoulderPitch=-73.3, ShoulderRoll=3.6, ElbowYaw=0.0, ElbowRoll=-3.0, HipPitch=-65.8,
           KneePitch=116.3, AnklePitch=0.0),
    _frame(0.10, ShoulderPitch=-27.2, ShoulderRoll=3.6, ElbowYaw=0.0, ElbowRoll=-3.0, HipPitch=-65.8,
           KneePitch=116.3, AnklePitch=0.0),
    replace(FROG_PUSH, duration_s=0.27, angles_deg={**FROG_PUSH.angles_deg, "ShoulderPitch": -26.8,
                                                     "ElbowRoll": -8.8, "AnklePitch": -42.3, "AnkleRoll": -25.5}),
    replace(FROG_LET_GO, duration_s=0.60, angles_deg={**FROG_LET_GO.angles_deg, "ShoulderPitch": 64.1,
                                                       "ElbowRoll": -8.8, "AnklePitch": -31.2, "AnkleRoll": -15.3}),
    replace(SQUAT, duration_s=0.13, angles_deg={**SQUAT.angles_deg, "ShoulderPitch": 44.9}),
    *RISE,
)

# From the back: a roll onto the chest, ending with the arms overhead and the legs straight. The three keyframes
# were found by a cross-entropy search (every joint free, scored on how far over the chest it ended, on six
# lying poses, yaws and floor frictions 0.5-1.0), then refined by a second search on 40 real falls (robots
# pushed over while walking, turning and standing: how they really lie, knees bent and arms anywhere); they
# name every joint, the two sides differ.
ROLL = (
    _frame(0.22, LHipYawPitch=35.0, LHipRoll=7.0, LHipPitch=-38.5, LKneePitch=25.5, LAnklePitch=-27.5,
           LAnkleRoll=-22.8, RHipRoll=1.8, RHipPitch=-49.8, RKneePitch=103.0, RAnklePitch=-6.0, RAnkleRoll=-40.3,
           LShoulderPitch=69.2, LShoulderRoll=60.8, LElbowYaw=99.7, LElbowRoll=-9.2, RShoulderPitch=-39.3,
           RShoulderRoll=1.1, RElbowYaw=-72.9, RElbowRoll=17.2),
    _frame(0.40, LHipYawPitch=42.4, LHipRoll=-21.7, LHipPitch=-31.3, LKneePitch=63.5, LAnklePitch=-61.8,
           LAnkleRoll=-10.7, RHipRoll=-21.1, RHipPitch=13.5, RKneePitch=96.0, RAnklePitch=44.2, RAnkleRoll=-6.0,
           LShoulderPitch=-91.0, LShoulderRoll=57.1, LElbowYaw=-112.7, LElbowRoll=-13.5, RShoulderPitch=-55.3,
           RShoulderRoll=5.6, RElbowYaw=-100.6, RElbowRoll=41.6),
    _frame(0.38, LHipYawPitch=42.4, LHipRoll=18.8, LHipPitch=23.0, LKneePitch=96.0, LAnklePitch=45.2,
           LAnkleRoll=-14.7, RHipRoll=19.4, RHipPitch=-78.8, RKneePitch=28.0, RAnklePitch=-12.3, RAnkleRoll=-3.4,
           LShoulderPitch=70.8, LShoulderRoll=46.6, LElbowYaw=33.5, LElbowRoll=-2.0, RShoulderPitch=-80.6,
           RShoulderRoll=4.7, RElbowYaw=-70.0, RElbowRoll=29.6),
    _frame(0.45, ShoulderPitch=-90.0, ShoulderRoll=5.0, **_ARMS_STRAIGHT, **_LEGS_STRAIGHT),
)
# Rolled onto the chest with the arms overhead, the hands lie far ahead of the head, and the front motion's push-up
# left the robot bridged between hands and feet on a grippy floor; these two keyframes (a second search, from the
# rolled robot) bring the hands in and tuck the legs, then the front motion goes on from the frog. The roll leaves
# the robot lying much the same way every time, so from here it goes a little faster than from a fall on the chest:
# of 411 real back falls (push trial) 408 stood, in 3.93 s (the front's tail at its own pace: 408 in 4.07 s; the
# after-roll motion before, its own slower tail: 407 in 4.25 s; the push and let-go faster still, 0.18 s and
# 0.45 s: 249).
AFTER_ROLL = (
    _frame(0.06, ShoulderPitch=10.4, ShoulderRoll=16.7, ElbowYaw=0.0, ElbowRoll=-2.0, HipPitch=-7.8,
           KneePitch=43.7, AnklePitch=39.2),
    _frame(0.46, ShoulderPitch=54.0, ShoulderRoll=24.7, ElbowYaw=0.0, ElbowRoll=-2.0, HipPitch=-88.0,
           KneePitch=120.9, AnklePitch=13.1),
    replace(FRONT[-6], duration_s=0.24),  # the push
    replace(FRONT[-5], duration_s=0.56),  # the let-go
    *FRONT[-4:],  # the squat, the rise
)

# On its side the robot tucks its legs as after the roll, which tips it onto its back (10 of 11 real side falls),
# and goes on from there.
TIP = (AFTER_ROLL[1],)

MOTIONS: dict[str, tuple[Keyframe, ...]] = {"front": FRONT, "roll": ROLL, "after roll": AFTER_ROLL, "tip": TIP}
FIRST_MOTION = {Lying.FRONT: "front", Lying.BACK: "roll", Lying.SIDE: "tip"}  # a try's first, by how it lies
# The motions that end lying, not standing, and what follows each, by how the robot then lies; a way of lying
# not named there (the roll leaving it on its back) fails the try. A tip that leaves the robot on its side (its head
# against a board, in a crowd) rolls it on: the tip again would fail again.
THEN: dict[str, dict[Lying, str]] = {"roll": {Lying.FRONT: "after roll", Lying.SIDE: "front"},
                                     "tip": {Lying.BACK: "roll", Lying.FRONT: "front", Lying.SIDE: "roll"}}
FINAL_KEYFRAME_S = 0.17  # the last keyframe of a get-up, the stand pose itself, is reached over this [s]


def motion_targets(frames: Sequence[Keyframe], stand_rad: np.ndarray, motor_names: Sequence[str],
                   to_stand: bool = True) -> list[tuple[float, np.ndarray]]:
    """(duration [s], targets [rad] in `motor_names` order) for each keyframe, then the stand pose (`to_stand`)."""
    out = [(k.duration_s, _targets(k.angles_deg, stand_rad, motor_names)) for k in frames]
    if to_stand:
        out.append((FINAL_KEYFRAME_S, np.asarray(stand_rad, dtype=float).copy()))
    return out


def _targets(angles_deg: Mapping[str, float], stand_rad: np.ndarray, motor_names: Sequence[str]) -> np.ndarray:
    q = np.asarray(stand_rad, dtype=float).copy()
    for i, name in enumerate(motor_names):
        side, short = (name[0], name[1:]) if name[0] in "LR" else ("", name)
        if name in angles_deg:
            q[i] = math.radians(angles_deg[name])
        elif short in angles_deg:
            sign = -1.0 if side == "R" and short in _MIRRORED else 1.0
            q[i] = math.radians(sign * angles_deg[short])
    return q


def lying_of(imu_quat: np.ndarray, shoulder_roll_sin: float = 1.0) -> Lying:
    """How a robot lies, from its torso's attitude (w, x, y, z): on its chest, its back or its side. On its chest
    but rolled onto a shoulder more steeply than `shoulder_roll_sin` counts as on its side."""
    forward_z, left_z, _ = vertical_row(imu_quat)  # world z of the torso's x and y axes
    if forward_z < -LYING_FACE_SIN:
        return Lying.FRONT if abs(left_z) < shoulder_roll_sin else Lying.SIDE
    if forward_z > LYING_FACE_SIN:
        return Lying.BACK
    return Lying.SIDE


def upright_tilt_rad(imu_quat: np.ndarray) -> float:
    """Angle between the torso's z axis and the vertical [rad]."""
    return math.acos(max(-1.0, min(1.0, vertical_row(imu_quat)[2])))


class Phase(Enum):
    LYING = "lying"  # waiting to lie still
    MOVING = "moving"  # playing a motion
    CHECKING = "checking"  # standing still after it, before the check
    STANDING = "standing"  # got up: the walk takes over


class GetUp:
    """One robot's get-up, a tick at a time: `start` after a fall, then `step` every 10 ms until `standing`.

    A try starts with the first motion after the robot lies still and ends standing checked, or failed. A motion
    that ends lying (the roll from the back, the tip from the side) is followed, after `LIE_SETTLE_S`, by the one
    `THEN` names for how the robot then lies; a way of lying it does not name fails the try."""

    def __init__(self, stand_rad: np.ndarray, motor_names: Sequence[str] | None = None) -> None:
        self.motor_names = tuple(motor_names or nao_v5().motor_names)
        self.stand_rad = np.asarray(stand_rad, dtype=float).copy()
        self._motions = {name: motion_targets(frames, self.stand_rad, self.motor_names, name not in THEN)
                         for name, frames in MOTIONS.items()}
        self._motion_name = "front"
        self.phase = Phase.STANDING
        self.failed_tries = 0
        self.lying = Lying.FRONT  # how the robot lay when the try began
        self.try_s = 0.0  # time since the try began; after a get-up, how long it took [s]
        self._in_try = self._settling = False
        self._still_s = self._waited_s = 0.0
        self._hold = self.stand_rad.copy()

    @property
    def standing(self) -> bool:
        return self.phase is Phase.STANDING

    @property
    def rising(self) -> bool:
        """In the squat on its feet, rising from it, or standing for the check."""
        if self.phase is Phase.CHECKING:
            return True
        return (self.phase is Phase.MOVING and self._motion_name not in THEN
                and self._keyframe > len(self._motion) - len(RISE) - 2)

    def reset(self) -> None:
        """Standing, nothing to get up from (the referee stood the robot up)."""
        self.phase, self.failed_tries, self._in_try, self._settling = Phase.STANDING, 0, False, False

    def start(self, joints_rad: np.ndarray) -> None:
        """A fall: lie still first, holding the joints where they are (the encoders' reading)."""
        self.reset()
        self._lie_down(joints_rad)

    def step(self, sensors: SensorReading, joints_rad: np.ndarray,
             temperature_rise: np.ndarray | None = None) -> np.ndarray:
        """Joint targets [rad] for this tick, from the IMU, the feet, the encoders' joint angles and (if given) the
        joints' temperature rise over ambient, as a fraction of the rated rise (NAO reads a temperature per joint)."""
        if self._in_try:
            self.try_s += CONTROL_DT_S
        if self.phase is Phase.LYING:
            warm = temperature_rise is not None and float(np.max(temperature_rise)) >= COOL_RISE
            return self._wait_still(sensors, joints_rad, warm)
        if self.phase is Phase.MOVING:
            return self._move()
        if self.phase is Phase.CHECKING:
            return self._check(sensors, joints_rad)
        return self.stand_rad

    def _lie_down(self, joints_rad: np.ndarray) -> None:
        self.phase = Phase.LYING
        self._still_s = self._waited_s = 0.0
        self._relaxed_s = -1.0  # not yet lying still
        self._hold = np.asarray(joints_rad, dtype=float).copy()

    def _fail(self, joints_rad: np.ndarray) -> None:
        self.failed_tries += 1
        self._in_try = self._settling = False
        self._lie_down(joints_rad)

    def _wait_still(self, sensors: SensorReading, joints_rad: np.ndarray, warm: bool = False) -> np.ndarray:
        self._waited_s += CONTROL_DT_S
        quiet = float(np.linalg.norm(sensors.gyro_radps)) < STILL_GYRO_RADPS
        self._still_s = self._still_s + CONTROL_DT_S if quiet else 0.0
        if self._settling:  # a motion that ends lying is over: what follows depends on how the robot now lies
            if self._waited_s < LIE_SETTLE_S - 1e-9:
                return self._hold
            self._settling = False
            name = THEN[self._motion_name].get(lying_of(sensors.imu_quat))
            if name is None:
                self._fail(joints_rad)
                return self._hold
        else:
            if self._still_s < STILL_S - 1e-9 and self._waited_s < STILL_MAX_S - 1e-9:
                return self._hold
            if self._relaxed_s < 0.0:  # lying still: let go of the pose it fell in, where the joints are now
                self._hold, self._relaxed_s = np.asarray(joints_rad, dtype=float).copy(), 0.0
            self._relaxed_s += CONTROL_DT_S
            if self._relaxed_s < RELAX_S - 1e-9:
                return self._hold
            if warm and self._relaxed_s < RELAX_S + COOL_MAX_S - 1e-9:  # slack: the servos follow the joints
                self._hold = np.asarray(joints_rad, dtype=float).copy()
                return self._hold
            self.lying, self.try_s, self._in_try = lying_of(sensors.imu_quat, FALLEN_ROLL_SIN), 0.0, True
            name = FIRST_MOTION[self.lying]
        self._motion_name, self._motion = name, self._motions[name]
        self.phase, self._keyframe, self._in_keyframe_s = Phase.MOVING, 0, 0.0
        self._from = np.asarray(joints_rad, dtype=float).copy()
        return self._move()

    def _move(self) -> np.ndarray:
        self._in_keyframe_s += CONTROL_DT_S
        duration, goal = self._motion[self._keyframe]
        if self._in_keyframe_s < duration - 1e-9:
            return self._from + (goal - self._from) * min_jerk(self._in_keyframe_s / duration)
        self._from, self._keyframe, self._in_keyframe_s = goal, self._keyframe + 1, 0.0
        if self._keyframe == len(self._motion):
            if self._motion_name in THEN:  # it ends lying: settle, then go on by how it lies
                self._settling = True
                self._lie_down(goal)
            else:
                self.phase, self._check_s = Phase.CHECKING, 0.0
        return goal

    def _check(self, sensors: SensorReading, joints_rad: np.ndarray) -> np.ndarray:
        self._check_s += CONTROL_DT_S
        if self._check_s < CHECK_S - 1e-9:
            return self.stand_rad
        upright = upright_tilt_rad(sensors.imu_quat) < STAND_TILT_RAD
        on_feet = min(sensors.left_foot_force_n, sensors.right_foot_force_n) >= STAND_FOOT_FORCE_N
        if upright and on_feet:
            self.phase, self._in_try = Phase.STANDING, False
        else:
            self._fail(joints_rad)
        return self.stand_rad

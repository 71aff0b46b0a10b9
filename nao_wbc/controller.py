"""One NAO's whole-body controller: a primitive command in, joint targets out at 100 Hz.

PlaCo's walk pattern generator plans footsteps and a CoM trajectory (ZMP preview); its kinematics QP
turns the plan into joint angles; `kick.KickMotion` drives the same QP for a standing kick, and a walk-up
kick at a pass's strength is kicked from the walk instead: the kicking foot's swing runs on through the ball
(`kick.InWalkKick`, B-Human's in-walk kick), with no stop before it. The loop is closed
on the robot's own sensors:
  - IMU: the torso's measured roll/pitch against the plan's, and the gyro rates, feed ankle and hip
    offsets of the supporting leg(s) (a PD "ankle and hip strategy"), so a lean is pushed back
    before it grows;
  - IMU again, for pushes: the capture point the tilt and gyro imply, against the plan's; a walk pushed
    beyond its own sway moves its next footsteps toward it and stops (`_react_to_push`), and a stand pushed
    forward or back beyond its soles steps toward it (`catch_step`);
  - foot pressure (FSR): the plan's clock waits, up to a bound, while the foot the plan is about to
    stand on has not landed, so a late touchdown does not start a single support on a foot in the air.
The controller never sees the simulator: it gets a `SensorReading`, as it would on a robot.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import placo

from .approach import ApproachSettings, BallApproach
from .avoidance import avoiding_step, keep_off_step
from .catch_step import CatchSettings, CatchStep, catch_swing
from .kick import InWalkKick, KickMotion, KickSettings, in_walk_contact_speed, settings_for_strength
from .mujoco_model import BALL_RADIUS_M
from .nao_v5 import FOOT_LENGTH_M, RobotDescription, nao_v5, validate
from .planar import from_frame, in_frame, rot_z, wrap_rad, yaw_rad
from .primitives import MAX_KICK_OFF_FACING_RAD, Command, Primitive
from .urdf import urdf_file

CONTROL_DT_S = 0.01  # 100 Hz: PlaCo at 50 Hz fell, 200 Hz gains nothing (WBC notes)
# Targets (and placements, in body.py) are rounded to this grid, 1e-6 rad, far below the NAO encoders' 1.7e-3.
# It was added when two controllers fed the same inputs differed by ~1e-15 rad; the cause was PlaCo's
# reach_initial_pose, whose noise comes from the C library's process-wide rand() (see `_reach_stand_pose`).
TARGET_RESOLUTION_DECIMALS = 6
# Solver iterations that bring the QP robot from its bent-knee start onto the stand tasks (PlaCo's
# reach_initial_pose runs as many).
STAND_POSE_ITERATIONS = 100
# A stop finishes the step in the air, then one closing step sets the other foot beside it. A stop with no
# closing step (PlaCo's 0 steps) snaps the swing foot onto its landing spot (40-130 mm in one tick), and from the
# last third of a step PlaCo finds no CoM plan for it: the replan fails and hands back the old plan.
CLOSING_STEPS = 1
GRAVITY_MPS2 = 9.81
PLANNER_PROBE_STEPS = 8  # footsteps planned to measure how far a side step's plan turns
PLANNER_TURN_ITERATIONS = 12  # bisection steps for the configured turn (1e-4 of its range)
CURVE_TURN_RATE_RADPS = 0.05  # a WALK turning faster than this walks a curve, at most max_curve_speed_mps


@dataclass(frozen=True)
class WalkSettings:
    """PlaCo walk parameters (units in the comments) and our feedback gains."""

    single_support_duration_s: float = 0.22
    single_support_timesteps: int = 10
    double_support_ratio: float = 0.0  # [-] of single support
    startend_double_support_ratio: float = 1.5  # [-] of single support, at start and end of a walk
    planned_timesteps: int = 48  # preview horizon [ticks of single_support_duration / timesteps]
    # Footsteps in a walking plan (1.3 s, replanned every replan_period_s). PlaCo's CoM QP grows with the plan: a
    # replan took 12.5 ms with 12 steps, 4.5 with 6; with 5 the plan's end stop pulled the CoP to the sole edge.
    planned_steps: int = 6
    # 0.26 veered and rocked once the pitch joints had their real torque-speed line: a lower CoM bends the
    # knees more and the swing needs less joint speed (0.25: straight, 0.296 m/s; 0.24 walked too, slower).
    com_height_m: float = 0.25
    foot_height_m: float = 0.02  # swing foot apex [m]; 0.025 rolled the soles onto their edges
    foot_rise_ratio: float = 0.2
    trunk_pitch_rad: float = 0.0  # 0.1 fell
    feet_spacing_m: float = 0.10  # must exceed foot_width_m by > 0.02 or the planner marks time
    foot_length_m: float = FOOT_LENGTH_M
    foot_width_m: float = 0.075  # ZMP support width [m] (the sole is 0.088; the rest is margin)
    zmp_margin_m: float = 0.015
    # WALK's default forward speed: 0.32 walks 0.318 m/s over 20 s, 0.322 over 120 s veering 2.5 cm/s (with 0.30 s
    # steps 0.31-0.316, and 0.30 walked 0.291).
    walk_speed_mps: float = 0.32
    # With 0.30 s steps, side steps of more than 0.13 m/s slipped and rocked (tilt 0.2 rad at 0.15) and set off push
    # recovery every few steps; 0.22 s steps side-step 0.20 m/s at a tilt of 0.02 rad (0.25 s: 0.18 m/s, 0.07 rad).
    max_sideways_speed_mps: float = 0.20
    # Turning at full speed fell (0.30 m/s with 0.3 rad/s); 0.25 m/s curved cleanly at 0.3-0.5 rad/s.
    max_curve_speed_mps: float = 0.25
    # The longest steps, for the swing's joint speeds of 0.30 s steps 0.10, -0.08 m and 0.8 rad long (WBC notes:
    # -0.08 walked, -0.11 fell). Longer ones, the same speeds in longer capture steps and turns, fell 3-6 times in
    # the 10 min random soak (seeds 0, 1) where these fell none. max speed = max step / single_support_duration_s
    max_step_dx_m: float = 0.075
    max_step_dx_backward_m: float = 0.06
    # The sideways cap also clips a turn's feet spread: at 0.03 turns were held to 0.22 rad a step (WBC notes).
    max_step_dy_m: float = 0.2
    turn_step_rad: float = 0.45  # yaw per step for TURN_LEFT / TURN_RIGHT: 2.0 rad/s
    max_step_dtheta_rad: float = 0.6
    # The footstep planner shrinks any step whose foot would overlap the other one; turning in place
    # rotates the heel into the support foot, and with no lateral room the turn was capped at
    # 0.40 rad/s. This spreads the feet by dtheta_spacing x |dtheta| during turns.
    dtheta_spacing_m_per_rad: float = 0.10
    replan_period_s: float = 0.6  # replanning costs ~5 ms; the plan's horizon is 1.06 s
    # A new step is reached over several steps, at most this much change per step: reversing a
    # turn or turning out of a full-speed walk in one step tipped the robot over.
    ramp_dx_m: float = 0.05
    ramp_dy_m: float = 0.04
    ramp_dtheta_rad: float = 0.15
    stand_settle_s: float = 0.3  # stand this long after a walk or kick before the next one starts
    kick_after_landing_s: float = 0.1  # a walk-up kick starts this long after the stop's closing step lands
    # ... and until the torso rocks slower than this (a kick started mid-sway tipped over), or at most
    settled_gyro_radps: float = 0.15
    stand_settle_max_s: float = 1.0  # [s]
    kick_rock_max_s: float = 0.5  # a walk-up kick waits at most this long [s] for the rocking to stop
    knee_min_rad: float = 0.2  # avoids the straight-knee singularity (WBC pitfall 3)
    # Balance feedback: ankle/hip offset [rad] per rad of tilt error and per rad/s of gyro rate.
    ankle_pitch_kp: float = 0.4
    ankle_pitch_kd: float = 0.03
    ankle_roll_kp: float = 0.3
    ankle_roll_kd: float = 0.07  # 0.02 let a walk rock itself over after a transition; 0.10 used the sole edges
    hip_roll_kp: float = 0.2
    hip_roll_kd: float = 0.0
    feedback_limit_rad: float = 0.12
    # Push recovery while walking: when the measured capture point (divergent component of motion) runs ahead
    # of the plan's by capture_error_m (a walk's own sway reached 2.7 cm, turning, side-stepping and backward
    # included), the next footsteps move by capture_step_gain x that error (at most max_capture_offset_m each
    # way) and the walk stops for push_stop_s, then stands and settles before it walks on. Walking on after a
    # push rocked the robot over sideways within a second: 16 of 40 pushes of 2.5 N s survived, 32 with the
    # stop, 34 with the stop and the step (gains of 1 and 2 without the stop: 16 and 12). No step is moved
    # toward another robot's body within capture_clearance_m (most crowd falls start with a foot on a foot).
    capture_error_m: float = 0.04
    capture_step_gain: float = 0.5
    max_capture_offset_m: tuple[float, float] = (0.06, 0.05)
    push_stop_s: float = 0.5
    capture_clearance_m: float = 0.4
    touchdown_force_n: float = 5.0  # a foot carrying less than this has not landed
    touchdown_wait_s: float = 0.06  # the plan's clock waits at most this long per step

    @property
    def ramp_decel(self) -> tuple[float, float, float]:
        """How fast the step ramps let a walk slow down: forward, sideways [m/s^2], turning [rad/s^2]."""
        t = self.single_support_duration_s
        return (self.ramp_dx_m / t ** 2, self.ramp_dy_m / (2.0 * t ** 2), self.ramp_dtheta_rad / t ** 2)

    @property
    def max_speed_mps(self) -> float:
        return self.max_step_dx_m / self.single_support_duration_s

    @property
    def max_backward_speed_mps(self) -> float:
        return self.max_step_dx_backward_m / self.single_support_duration_s

    @property
    def max_side_step_m(self) -> float:
        """PlaCo's dy of the widest side step (`step_for_velocity`: two steps cover it)."""
        return 2.0 * self.max_sideways_speed_mps * self.single_support_duration_s

    @property
    def max_turn_rate_radps(self) -> float:
        return self.max_step_dtheta_rad / self.single_support_duration_s

    @property
    def slow_down_steps(self) -> int:
        """Ramped steps a stop takes before its closing step, from the widest side step or the turn (a forward or
        backward stride closes at once)."""
        def steps(top: float, ramp: float) -> int:
            return max(0, math.ceil((abs(top) - ramp) / ramp - 1e-9))

        return max(steps(self.max_side_step_m, self.ramp_dy_m), steps(self.turn_step_rad, self.ramp_dtheta_rad))

    @property
    def stop_bound_s(self) -> float:
        """Longest time [s] from STAY to standing (mode "stand"), from any phase of a walk or turn: up to a step
        (or the walk's first double support) before the slow-down is planned, the slowed steps, the step in the
        air, the closing steps, each with its touchdown wait, then the final double support."""
        step = self.single_support_duration_s
        double = self.startend_double_support_ratio * step
        steps = self.slow_down_steps + 1 + CLOSING_STEPS
        return max(step, double) + steps * step + (steps + 1) * self.touchdown_wait_s + double

    @property
    def kick_start_bound_s(self) -> float:
        """Longest time [s] from a KICK given while walking to the kick motion's start: the stop, then the
        stand's settling."""
        return self.stop_bound_s + self.stand_settle_max_s + CONTROL_DT_S


@dataclass
class SensorReading:
    """What the robot measures: torso attitude (w, x, y, z) and rates, and each foot's load."""

    imu_quat: np.ndarray
    gyro_radps: np.ndarray
    left_foot_force_n: float
    right_foot_force_n: float

    @cached_property
    def roll_pitch_rad(self) -> tuple[float, float]:
        """The torso's measured roll and pitch [rad] (ZYX), worked out once per reading (the balance feedback
        and the capture point both use them)."""
        return _roll_pitch_of(*vertical_row(self.imu_quat))


@dataclass
class ControllerStats:
    ticks: int = 0
    solve_s: float = 0.0
    replans: int = 0
    kicks: int = 0
    touchdown_waits: int = 0
    failed_replans: int = 0  # PlaCo found no CoM plan; the old plan went on and the replan was retried
    pushes_felt: int = 0  # walks stopped by a push (the capture point ran capture_error_m ahead of the plan's)
    capture_steps: int = 0  # ... and the replans that moved their footsteps toward it
    catch_steps: int = 0  # steps a standing robot took toward the capture point when pushed (`catch_step`)
    in_walk_kicks: int = 0  # walk-up kicks kicked from the walk, without a stop (`kick.InWalkKick`)
    kick_realignments: int = 0  # walk-up kicks that stopped off the line and stepped up again
    kicks_given_up: int = 0  # walk-up kicks abandoned (ball out of reach, moved away, not lined up in time)
    last_tick_s: float = field(default=0.0)


ARM_POSTURE = {  # arms down along the body, elbows slightly bent [rad]
    "LShoulderPitch": 1.55, "RShoulderPitch": 1.55, "LShoulderRoll": 0.12, "RShoulderRoll": -0.12,
    "LElbowYaw": -1.2, "RElbowYaw": 1.2, "LElbowRoll": -0.45, "RElbowRoll": 0.45,
    "LWristYaw": 0.0, "RWristYaw": 0.0, "HeadYaw": 0.0, "HeadPitch": 0.0,
}


def _roll_pitch(R: np.ndarray) -> tuple[float, float]:
    """Roll and pitch [rad] of a rotation matrix (ZYX convention; a 4x4 pose will do)."""
    return _roll_pitch_of(R[2, 0], R[2, 1], R[2, 2])


def _roll_pitch_of(r20: float, r21: float, r22: float) -> tuple[float, float]:
    """Roll and pitch [rad] (ZYX) from a rotation matrix's bottom row."""
    return math.atan2(r21, r22), math.asin(-max(-1.0, min(1.0, r20)))


def vertical_row(q: np.ndarray) -> tuple[float, float, float]:
    """The bottom row of the rotation matrix of the quaternion (w, x, y, z): the world z of the body's x, y and
    z axes (what tilt needs, without the other six entries)."""
    w, x, y, z = q.tolist()
    return 2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)


class WholeBodyController:
    """Turns primitive commands into joint targets for one NAO. See the module docstring."""

    def __init__(self, settings: WalkSettings | None = None, kick: KickSettings | None = None,
                 desc: RobotDescription | None = None, approach: ApproachSettings | None = None) -> None:
        self.settings = s = settings or WalkSettings()
        self.kick_settings = kick or KickSettings()
        self.catch_settings = CatchSettings()
        self.approach_settings = approach or ApproachSettings()
        self.desc = validate(desc) if desc is not None else nao_v5()
        self.motor_names = self.desc.motor_names
        self.robot = placo.HumanoidRobot(str(urdf_file(self.desc)))
        self._motor_q = np.array([self.robot.get_joint_offset(n) for n in self.motor_names])  # where in PlaCo's q
        self.params = self._humanoid_parameters(s)
        self.stats = ControllerStats()
        self._build_solver()
        self.reset()

    # ----------------------------------------------------------------- set-up
    @staticmethod
    def _humanoid_parameters(s: WalkSettings) -> placo.HumanoidParameters:
        p = placo.HumanoidParameters()
        p.single_support_duration = s.single_support_duration_s
        p.single_support_timesteps = s.single_support_timesteps
        p.double_support_ratio = s.double_support_ratio
        p.startend_double_support_ratio = s.startend_double_support_ratio
        p.planned_timesteps = s.planned_timesteps
        p.walk_com_height = s.com_height_m
        p.walk_foot_height = s.foot_height_m
        p.walk_foot_rise_ratio = s.foot_rise_ratio
        p.walk_trunk_pitch = s.trunk_pitch_rad
        p.feet_spacing = s.feet_spacing_m
        p.foot_length = s.foot_length_m
        p.foot_width = s.foot_width_m
        p.zmp_margin = s.zmp_margin_m
        p.walk_max_dx_forward = s.max_step_dx_m
        p.walk_max_dx_backward = s.max_step_dx_backward_m
        p.walk_max_dy = s.max_step_dy_m
        p.walk_max_dtheta = s.max_step_dtheta_rad
        p.walk_dtheta_spacing = s.dtheta_spacing_m_per_rad
        return p

    def _build_solver(self) -> None:
        solver = self.solver = placo.KinematicsSolver(self.robot)
        solver.enable_velocity_limits(True)
        solver.dt = CONTROL_DT_S
        for follower, leader, ratio in self.desc.coupled_joints:
            gear = solver.add_gear_task()
            gear.set_gear(follower, leader, ratio)
            gear.configure(f"{follower}_gear", "hard", 1.0)
        tasks = self.tasks = placo.WalkTasks()
        tasks.trunk_mode = False
        tasks.initialize_tasks(solver, self.robot)
        # With the hips coupled a full trunk orientation fights the coupling in turns (WBC pitfall 2).
        tasks.trunk_orientation_task.configure("trunk_orientation", "soft", 1.0)
        tasks.trunk_orientation_task.mask.set_axises("xy", "local")
        posture = solver.add_joints_task()
        posture.set_joints(ARM_POSTURE)
        posture.configure("posture", "soft", 1.0)
        self.walk = placo.WalkPatternGenerator(self.robot, self.params)
        self.planner = placo.FootstepsPlannerRepetitive(self.params)

    def reset(self) -> None:
        """Stand still in the initial posture, feet at the origin of the controller's own frame."""
        robot, s = self.robot, self.settings
        robot.reset()
        # reset() keeps the support side and its pose: a leftover side (from a kick) anchors the wrong foot below,
        # and a leftover pose (PlaCo leaves it when the side does not change) put the robot back, at the first
        # support change of its next walk, where it stood before the reset. A fresh robot's: left, at the origin.
        robot.update_support_side("left")
        robot.set_T_world_support(np.eye(4))
        for side in "LR":
            robot.set_joint(f"{side}KneePitch", 0.6)
            robot.set_joint(f"{side}HipPitch", -0.3)
            robot.set_joint(f"{side}AnklePitch", -0.3)
        for name, value in ARM_POSTURE.items():
            robot.set_joint(name, value)
        self._reach_stand_pose()
        for side in "LR":  # only once the posture is inside the new limits (WBC pitfall 3)
            lower, upper = robot.get_joint_limits(f"{side}KneePitch")
            robot.set_joint_limits(f"{side}KneePitch", max(lower, s.knee_min_rad), upper)
        self.mode = "stand"
        self.t = 0.0
        self.trajectory = None
        self.kick: KickMotion | None = None
        self.kick_t = 0.0
        self.catch: CatchStep | None = None
        self.catch_t = 0.0
        self.in_walk_kick: InWalkKick | None = None
        self.kicked_from_walk = False  # the last walk-up kick was a kick from the walk (not a standing kick)
        self._flying_left: bool | None = None  # the foot in the air last tick (None: both on the floor)
        self._stepping_to_kick = False  # a step in place whose kicking foot's swing kicks (`_step_to_kick`)
        self._catch_settle_s = 0.0  # a catch step landed: no other for this long yet [s]
        self.command = Command(Primitive.STAY)
        self._kick_request: Command | None = None
        self._kick_strength_m: float | None = None  # how far the next kick should roll the ball (None: strongest)
        self._approach: BallApproach | None = None
        self.kick_outcome: str | None = None  # what became of the last walk-up kick ("kicked", "gave up: ...")
        self._walk_config: tuple[float, float, float] | None = None
        self._robots_near = np.empty((0, 2))  # other robots' body points in this robot's frame [m] (`see_robots`)
        self._ball_seen: np.ndarray | None = None  # and the ball
        self._fallen: np.ndarray | None = None  # which of those points are a fallen robot's (None: nobody's)
        self._t_last_replan = 0.0
        self._touchdown_wait = 0.0
        self._captured_support_t = -1.0  # the support whose next footstep was last moved toward the capture point
        self._push_stop_s = 0.0  # a pushed walk stops for this long yet [s]
        self._stand_s = self.settings.stand_settle_s
        self._stand_targets()
        self._offsets = np.zeros(len(self.motor_names))
        index = {n: i for i, n in enumerate(self.motor_names)}
        self._balance_joints = [tuple(index[f"{side}{joint}"] for joint in ("AnklePitch", "AnkleRoll", "HipRoll"))
                                for side in "LR"]  # the joints the IMU feedback moves, left leg then right
        # The left sole's centre in the frame between the soles: where the approach puts a kicking foot.
        self._foot_in_stance = np.array([0.0, 0.5 * self.settings.feet_spacing_m])

    def _reach_stand_pose(self) -> None:
        """Solve the QP robot onto the stand tasks: left sole at the origin, the right one feet_spacing_m to its
        right, CoM at com_height_m above their middle, trunk pitched by trunk_pitch_rad.

        PlaCo's WalkTasks.reach_initial_pose does the same, but first nudges q toward random configurations
        (pinocchio's randomConfiguration, which draws on the C library's rand()). That state is shared with the
        whole process and reseeded from the clock by libuuid (imported with meshcat), so the stand pose, and with
        it every match, differed in its last bits from process to process. The knees start bent (reset), so
        the noise has no singularity to get out of here.
        """
        s = self.settings
        T_left = np.eye(4)
        T_right = np.eye(4)
        T_right[1, 3] = -s.feet_spacing_m
        com = 0.5 * (T_left[:3, 3] + T_right[:3, 3])
        com[2] = s.com_height_m
        c, sn = math.cos(s.trunk_pitch_rad), math.sin(s.trunk_pitch_rad)
        R_trunk = np.array([[c, 0.0, sn], [0.0, 1.0, 0.0], [-sn, 0.0, c]])
        self.tasks.update_tasks(T_left, T_right, com, R_trunk)
        for _ in range(STAND_POSE_ITERATIONS):
            self._solve()

    # ----------------------------------------------------------------- commands
    def set_command(self, command: Command | Primitive | str) -> None:
        """Take a new command; it can arrive at any tick. A KICK while kicking is ignored (busy)."""
        if not isinstance(command, Command):
            command = Command(Primitive.parse(command))
        if command.velocity is not None:
            check_velocity(self.settings, command)
        if command.primitive is Primitive.KICK:
            if self.busy:
                return
            if self._approach is None:
                check_kick_direction(command)
            self._kick_strength_m = command.strength_m
            if command.ball_xy_m is None:  # a kick where the robot stands
                self._approach = None
                self._kick_request = command
            else:
                self._sight_ball(command)
        elif not self.busy:
            self._kick_request = None
            self._approach = None
        self.command = command

    def _sight_ball(self, command: Command) -> None:
        """Start or update a walk-up kick from a KICK that says where the ball (and the target) lie."""
        pose = self.torso_pose()  # the frame the robot sees the ball in
        ball = from_frame(pose, command.ball_xy_m)
        if command.target_xy_m is not None:
            target = from_frame(pose, command.target_xy_m)
        else:  # straight ahead, along the robot's facing
            target = ball + np.array([math.cos(pose[2]), math.sin(pose[2])])
        pose = self.stance_pose()
        approach = self._approach
        if approach is None:
            approach = BallApproach(ball, target, self._foot_in_stance, pose, self.approach_settings)
            reason = approach.give_up_reason(pose)
        else:
            reason = approach.give_up_reason(pose, ball)
            approach.sight(ball, target, pose)
        self._kick_request = None
        self._approach = approach
        if reason:
            self._give_up(reason)

    def _give_up(self, reason: str) -> None:
        self.kick_outcome = f"gave up: {reason}"
        self.stats.kicks_given_up += 1
        self._approach = None
        self.command = Command(Primitive.STAY)

    def stance_pose(self) -> np.ndarray:
        """(x [m], y [m], yaw [rad]) of the frame between the soles once the step in the air has landed: where
        the walk goes, without the torso's sway from foot to foot (3-5 cm a step)."""
        traj = self.trajectory
        if self.mode != "walk" or traj.support_is_both(self.t):
            return _mid_pose(*self._feet_on_floor())
        feet = {}
        for support in (traj.get_next_support(self.t, 1), traj.get_support(self.t)):  # the standing foot last
            for footstep in support.footsteps:
                feet[str(footstep.side)] = footstep.frame
        return _mid_pose(feet["left"], feet["right"])

    def torso_pose(self) -> np.ndarray:
        """The plan's torso (x [m], y [m], yaw [rad]) in the controller's frame."""
        T = self.robot.get_T_world_frame("trunk")
        return np.array([T[0, 3], T[1, 3], yaw_rad(T)])

    @property
    def busy(self) -> bool:
        """True while committed to a kick (lined up and stopping, or kicking): new commands wait until it ends.
        Walking up to the ball is not committed: a new command replaces it."""
        return self.mode == "kick" or (self._approach is not None and self._approach.committed)

    @property
    def kicking(self) -> bool:
        """True while a kick's swing can meet the ball: the standing kick, or a kicking swing of the walk."""
        return self.mode == "kick" or self.in_walk_kick is not None

    @property
    def walking_up(self) -> bool:
        """True while walking up to the ball for a kick, not yet lined up."""
        return self._approach is not None and not self._approach.committed

    def _walk_step(self, command: Command) -> tuple[float, float, float] | None:
        """(dx [m], dy [m], dtheta [rad]) per step for a walking command, None for STAY/KICK."""
        s = self.settings
        if command.primitive is Primitive.WALK:
            vx, vy, wz = command.velocity or (s.walk_speed_mps, 0.0, 0.0)
            return step_for_velocity(s, vx, vy, wz)
        if command.primitive is Primitive.TURN_LEFT:
            return (0.0, 0.0, s.turn_step_rad)
        if command.primitive is Primitive.TURN_RIGHT:
            return (0.0, 0.0, -s.turn_step_rad)
        return None

    # ----------------------------------------------------------------- the tick
    def step(self, sensors: SensorReading) -> np.ndarray:
        """One 100 Hz tick: joint position targets [rad] in `motor_names` order."""
        t0 = time.perf_counter()
        # once a tick: nothing before the solve moves the feet
        pose = self.stance_pose() if self.walking_up or self._walking_on_to_kick else None
        self._follow_approach(pose)
        wanted = self._wanted_step(pose)
        if self.mode == "stand":
            self._stand_s += CONTROL_DT_S
            if not self.busy:
                self._catch_if_pushed(sensors)
        if self.mode == "stand" and self.busy:
            self._kick_lined_up(sensors)
        elif self.mode == "stand" and self._settled(sensors):
            if self._kick_request is not None:
                self._start_kick(self._kick_request)
            elif wanted is not None:
                self._start_walk(wanted)
        if self.mode == "walk":
            self._walk_tick(wanted, sensors)
        elif self.mode == "kick":
            self._kick_tick()
        elif self.mode == "catch":
            self._catch_tick(sensors)
        else:
            self._solve()
        self._offsets = self._balance_offsets(sensors)
        targets = np.round(self.joint_positions() + self._offsets, TARGET_RESOLUTION_DECIMALS)
        self.stats.ticks += 1
        self.stats.last_tick_s = time.perf_counter() - t0
        self.stats.solve_s += self.stats.last_tick_s
        return targets

    def _kick_lined_up(self, sensors: SensorReading) -> None:
        """Lined up and standing: kick from the walk's last step, no settling, unless the side steps left the torso
        rocking; from a step in place (`_step_to_kick`) at a pass's strength, else standing."""
        if not self._ball_in_kick_window():  # the stop carried the feet off the line: step up again
            self._approach.committed = False
            self._kick_request = None
            self.stats.kick_realignments += 1
        elif self._rocking_stopped(sensors):
            if self._can_step_to_kick():
                self._step_to_kick()
            else:
                self._start_kick(self._kick_request)

    def _follow_approach(self, pose: np.ndarray | None) -> None:
        """Walking up to a ball (the stance `pose` given): give up, or commit to the kick once lined up."""
        approach = self._approach
        if approach is None or approach.committed:
            return
        approach.elapsed_s += CONTROL_DT_S
        approach.walked |= self.mode == "walk"
        reason = approach.give_up_reason(pose)
        if reason:
            self._give_up(reason)
        elif self._ball_in_kick_window() if self.mode == "stand" else approach.lined_up(pose):
            # Standing, only the feet count: the torso's tolerances would commit, find the foot off the
            # ball, step up again, and commit again in the same place. A ball at the foot is kicked at once.
            approach.committed = True
            self._kick_request = Command(Primitive.KICK)  # the kick takes the ball from the approach
            if self.mode == "walk" and self._can_kick_from_walk():
                approach.kick_swings_left = self.approach_settings.walk_on_kick_swings

    @property
    def _walking_on_to_kick(self) -> bool:
        """Lined up while walking, at a strength the kick from a walk serves: the walk goes on, held on the kick
        pose, until the kicking foot's next swing kicks (`ApproachSettings.walk_on_kick_swings`), then stops."""
        a = self._approach
        return (self.mode == "walk" and a is not None and a.committed and self._kick_request is not None
                and a.kick_swings_left > 0)

    def _walked_up(self) -> bool:
        """The kick about to start follows steps toward the ball (not a ball at the foot kicked at once)."""
        return self._approach is not None and self._approach.walked

    def _ball_in_kick_window(self) -> bool:
        """Standing after a walk-up: does the kicking foot's swing meet the ball, along the kick line?"""
        a, k = self._approach, settings_for_strength(self.kick_settings, self._kick_strength_m, self._walked_up())
        T_kick, T_support = self._kick_and_support_feet(a.kick_left)
        toe_gap, foot_to_ball_y = _ball_from_toe(a.ball_xy, T_kick, T_support)
        facing_error = abs(wrap_rad(a.direction_rad - yaw_rad(T_support)))
        outward_m = foot_to_ball_y if a.kick_left else -foot_to_ball_y
        return (k.min_toe_gap_m <= toe_gap <= k.max_toe_gap_m and -k.inward_aim_limit_m <= outward_m <= k.aim_limit_m
                and facing_error <= self.approach_settings.kick_facing_tolerance_rad)

    def see_robots(self, points_xy: np.ndarray, ball_xy: np.ndarray | None = None,
                   fallen: np.ndarray | None = None) -> None:
        """Where the other robots are, their body points (K, 2) [m], and the ball (x, y) [m] if seen, in this
        robot's frame (x forward, y left), and which of the points (K,) are a fallen robot's: for walking round
        robots but not away from the ball, and keeping off fallen ones (`avoidance`); the world hands them over
        every tick."""
        self._robots_near = np.asarray(points_xy, dtype=float).reshape(-1, 2)
        self._ball_seen = None if ball_xy is None else np.asarray(ball_xy, dtype=float).reshape(2)
        self._fallen = fallen if fallen is not None and fallen.any() else None

    def _wanted_step(self, pose: np.ndarray | None) -> tuple[float, float, float] | None:
        """The step the walk should take now: toward the ball's kick pose (from the stance `pose`), the command's,
        or None (stand); a forward step slows and side-steps for a robot in the way, and a robot not committed to
        a kick steps off a fallen one whatever it was told (`avoidance`)."""
        s = self.settings
        if self._fallen is not None and not self.busy and self._kick_request is None:
            near, fallen = self._robots_near, self._fallen
            away = keep_off_step(near[fallen], near[~fallen], s.max_step_dx_backward_m, s.max_side_step_m)
            if away is not None:
                return away if any(away) else None
        if self._stepping_to_kick:
            return (0.0, 0.0, 0.0)
        if self.walking_up or self._walking_on_to_kick:
            step = step_for_velocity(s, *self._approach.velocity(pose, s.ramp_decel))
        elif self._kick_request is not None:
            return None
        else:
            step = self._walk_step(self.command)
        if step is None or not len(self._robots_near):
            return step
        return avoiding_step(step, self._robots_near, s.max_side_step_m, self._ball_seen)

    def joint_positions(self) -> np.ndarray:
        """The QP's current joint angles [rad] in `motor_names` order (no feedback offsets)."""
        return self.robot.state.q[self._motor_q]

    def _solve(self) -> None:
        self.robot.update_kinematics()
        self.solver.solve(True)

    # ----------------------------------------------------------------- standing
    def _feet_on_floor(self) -> tuple[np.ndarray, np.ndarray]:
        """(left, right) sole poses of the QP robot, flattened onto the floor."""
        return (placo.flatten_on_floor(self.robot.get_T_world_left()),
                placo.flatten_on_floor(self.robot.get_T_world_right()))

    def _kick_and_support_feet(self, kick_left: bool) -> tuple[np.ndarray, np.ndarray]:
        T_left, T_right = self._feet_on_floor()
        return (T_left, T_right) if kick_left else (T_right, T_left)

    def _stand_targets(self) -> None:
        """Feet where they are, CoM above the middle of the soles, trunk upright facing the feet's yaw."""
        T_left, T_right = self._feet_on_floor()
        com = 0.5 * (T_left[:3, 3] + T_right[:3, 3])
        com[2] = self.settings.com_height_m
        yaw = _mean_yaw(T_left, T_right)
        self.tasks.update_tasks(T_left, T_right, com, rot_z(yaw))
        self._T_left, self._T_right = T_left, T_right

    def _rocking_stopped(self, sensors: SensorReading) -> bool:
        """The torso rocks slower than settled_gyro_radps, or it has stood kick_rock_max_s: a kick started while
        side steps still rocked the robot fell in its swing (4 of 233 walk-up kicks)."""
        s = self.settings
        rocking = float(np.hypot(sensors.gyro_radps[0], sensors.gyro_radps[1]))
        return rocking <= s.settled_gyro_radps or self._stand_s >= s.kick_rock_max_s

    def _settled(self, sensors: SensorReading) -> bool:
        """Stood long enough, and the torso has stopped rocking (or it is time to go anyway)."""
        s = self.settings
        if self._stand_s < s.stand_settle_s:
            return False
        rocking = float(np.hypot(sensors.gyro_radps[0], sensors.gyro_radps[1]))
        return rocking <= s.settled_gyro_radps or self._stand_s >= s.stand_settle_max_s

    # ----------------------------------------------------------------- walking
    def _start_walk(self, step: tuple[float, float, float], left_first: bool | None = None) -> None:
        self._configure_planner(step, self.settings.planned_steps)
        self._walk_config = step
        # The leading foot first: the one on the side the robot steps or turns to (or as asked).
        right_first = step[1] < 0 or (step[1] == 0 and step[2] < 0) if left_first is None else not left_first
        flying = placo.HumanoidRobot_Side.right if right_first else placo.HumanoidRobot_Side.left
        T_left, T_right = self._feet_on_floor()
        footsteps = self.planner.plan(flying, T_left, T_right)
        supports = placo.FootstepsPlanner.make_supports(footsteps, self.t, True, self.params.has_double_support(),
                                                        True)
        self.trajectory = self.walk.plan(supports, self.robot.com_world(), self.t)
        self._t_last_replan = self.t
        self.stats.replans += 1
        self.mode = "walk"

    def _configure_planner(self, step: tuple[float, float, float], n_steps: int) -> None:
        """Configure PlaCo's repetitive planner for a step (dx, dy, dtheta), turning as asked while side-stepping.

        It gives every footstep the same (dx, dy, dtheta) from the foot before, and shrinks a step whose foot would
        overlap the standing one, turn included. In a side step the following foot's step is shrunk to a few
        per cent, so a side step that turned planned 53-62% of the asked turn. The configured turn is raised until
        the planned footsteps turn as asked (on average per step), within max_step_dtheta_rad."""
        dx, dy, dth = step
        if abs(dy) > 1e-6 and abs(dth) > 1e-6:
            dth = _planner_turn_for(self.planner, self.params, dx, dy, dth, self.settings.max_step_dtheta_rad)
        self.planner.configure(dx, dy, dth, n_steps)

    def _walk_tick(self, wanted, sensors: SensorReading) -> None:
        s = self.settings
        self._react_to_push(sensors)
        if self._push_stop_s > 0.0:
            self._push_stop_s -= CONTROL_DT_S
            wanted = None
        since = self.t - self._t_last_replan
        if self._walk_config is not None:
            # a change of step waits a step after the last replan; a stop that can close at once is planned at
            # once (STAY within a step), one that must slow a turn or a side step first waits its steps
            closes_now = wanted is None and self._ramp_toward(None) is None
            if wanted != self._walk_config and (since >= s.single_support_duration_s or closes_now):
                self._replan_to(self._ramp_toward(wanted))
            elif since > s.replan_period_s:
                self._replan_to(self._walk_config)
        traj = self.trajectory
        self.tasks.update_tasks_from_trajectory(traj, self.t)
        self._kick_from_walk_if_the_swing_meets_the_ball(traj)
        if self.in_walk_kick is not None:
            self._run_swing_ahead(traj)
        self._solve()
        if not traj.support_is_both(self.t):
            self.robot.update_support_side(str(traj.support_side(self.t)))
            self.robot.ensure_on_floor()
        if self._waiting_for_touchdown(traj, sensors):
            return
        self.t += CONTROL_DT_S
        if self.in_walk_kick is not None and self.in_walk_kick.over(self.t):
            self._kicked()
        if self.t >= traj.t_end or (self.busy and self._closing_step_landed(traj)):
            self._enter_stand()

    def _kick_from_walk_if_the_swing_meets_the_ball(self, traj) -> None:
        """Walking up, as the kicking foot's swing begins: if the planned swing passes behind the ball on the kick
        line, this swing kicks it (`kick.InWalkKick`) and the walk then stops; otherwise the walk-up goes on."""
        flying = None if traj.support_is_both(self.t) else str(traj.support_side(self.t)) != "left"  # True: left
        new_swing, self._flying_left = flying is not None and flying != self._flying_left, flying
        a = self._approach
        # walking up, or lined up and walking on or stopping (the stop's closing step can kick too), or stepping
        if not (new_swing and a is not None and self.in_walk_kick is None and flying == a.kick_left
                and (not a.committed or self._kick_request is not None)):
            return
        if not self._kick_from_this_swing(traj, a, flying) and a.committed:
            a.kick_swings_left = max(0, a.kick_swings_left - 1)  # none left: the walk stops

    def _kick_from_this_swing(self, traj, a: BallApproach, flying: bool) -> bool:
        """The kicking foot's swing begins: kick the ball from it if its planned swing passes behind the ball."""
        s = self.kick_settings.in_walk
        self._stepping_to_kick = False  # this swing kicks, or the step in place stops and the robot kicks standing
        t0, t1 = self.t, traj.get_part_t_end(self.t)
        t_peak = t0 + s.peak_phase * (t1 - t0)
        T_kick = traj.get_T_world_left(t_peak) if flying else traj.get_T_world_right(t_peak)
        T_support = traj.get_T_world_right(self.t) if flying else traj.get_T_world_left(self.t)
        gap, across = _ball_from_toe(a.ball_xy, T_kick, T_support)
        facing_error = abs(wrap_rad(a.direction_rad - yaw_rad(T_support)))
        speed = in_walk_contact_speed(self._kick_strength_m, s)
        if speed is None or abs(across) > s.max_across_m or facing_error > s.max_facing_error_rad:
            return False
        kick = InWalkKick(t0, t1, flying, yaw_rad(T_support), gap, speed, s)
        if not kick.within_reach:
            return False
        self.in_walk_kick = kick
        a.committed = True
        self._kick_request = None
        self.stats.kicks += 1
        self.stats.in_walk_kicks += 1
        return True

    def _can_kick_from_walk(self) -> bool:
        """The strength asked is one the kick from a walk serves (the strongest kick stops and kicks standing)."""
        return in_walk_contact_speed(self._kick_strength_m, self.kick_settings.in_walk) is not None

    def _can_step_to_kick(self) -> bool:
        """Lined up standing, at a strength the kick from a walk serves, and not tried yet for this ball."""
        return not self._approach.stepped and self._can_kick_from_walk()

    def _step_to_kick(self) -> None:
        """A ball at the foot: step in place, kicking foot first, and kick from that step (B-Human kicks a ball
        at the foot from a step too): the foot meets it sooner than a standing kick's (0.45 s against 0.9)."""
        self._approach.stepped = True
        self._stepping_to_kick = True
        self._start_walk((0.0, 0.0, 0.0), left_first=self._approach.kick_left)

    def _run_swing_ahead(self, traj) -> None:
        """The kicking swing: the foot's planned position plus the kick's run ahead."""
        kick = self.in_walk_kick
        T = (traj.get_T_world_left(self.t) if kick.kick_left else traj.get_T_world_right(self.t)).copy()
        T[:3, 3] += kick.offset(self.t)
        (self.tasks.left_foot_task if kick.kick_left else self.tasks.right_foot_task).T_world_frame = T

    def _kicked(self) -> None:
        """A kick has ended: the robot takes new commands again."""
        if self._approach is not None:
            self.kick_outcome = "kicked"
            self.kicked_from_walk = self.in_walk_kick is not None
        self.in_walk_kick = None
        self._approach = None
        if self.command.primitive is Primitive.KICK:
            self.command = Command(Primitive.STAY)

    def _closing_step_landed(self, traj) -> bool:
        """In a stop's final double support, `kick_after_landing_s` after the closing step landed: a committed
        kick starts here instead of waiting for the CoM to come to rest between the feet."""
        s = self.settings
        final_double = s.startend_double_support_ratio * s.single_support_duration_s
        return (self._walk_config is None and traj.support_is_both(self.t)
                and traj.t_end - self.t <= final_double - s.kick_after_landing_s + 1e-9)

    def _enter_stand(self) -> None:
        self.mode = "stand"
        self._stepping_to_kick = False
        self.trajectory = None
        self._walk_config = None
        self.kick = None
        self._stand_s = 0.0
        self._stand_targets()

    def _ramp_toward(self, wanted: tuple[float, float, float] | None) -> tuple[float, float, float] | None:
        """The next step on the way from the current one to `wanted` (None: stop, once slowed down)."""
        s = self.settings
        dx, dy, dth = self._walk_config
        if wanted is None:  # a stride of any length closes at once (12 phases at full speed: 0 falls, 0.3 s
            if abs(dy) <= s.ramp_dy_m and abs(dth) <= s.ramp_dtheta_rad:  # sooner than a slowed step first);
                return None  # side steps and turns slow down first, as they always have
            wanted = (dx, 0.0, 0.0)
        return (dx + float(np.clip(wanted[0] - dx, -s.ramp_dx_m, s.ramp_dx_m)),
                dy + float(np.clip(wanted[1] - dy, -s.ramp_dy_m, s.ramp_dy_m)),
                dth + float(np.clip(wanted[2] - dth, -s.ramp_dtheta_rad, s.ramp_dtheta_rad)))

    def _replan_to(self, step: tuple[float, float, float] | None, offset_m: np.ndarray | None = None) -> bool:
        """Replan the remaining footsteps for a new step (None: stop), every footstep after the one standing
        moved by `offset_m` (x, y) [m]. False if not possible this tick: the caller keeps the old plan and tries
        again on the next tick."""
        if not self._can_replan():
            return False
        if step is None:
            self.planner.configure(0.0, 0.0, 0.0, CLOSING_STEPS)
        else:
            self._configure_planner(step, self.settings.planned_steps)
        supports = self.walk.replan_supports(self.planner, self.trajectory, self.t, self._t_last_replan)
        if offset_m is not None:
            for later in list(supports)[1:]:
                later.apply_offset(offset_m)
        try:
            trajectory = self.walk.replan(supports, self.trajectory, self.t)
        except RuntimeError:  # no cause left that we know of (see _can_replan); kept so that a body error never
            trajectory = None  # ends a match: the old plan goes on and the next tick tries again
        if trajectory is None or not trajectory.replan_success:  # or its CoM QP had no solution (old plan, trimmed)
            self.stats.failed_replans += 1
            return False
        self.trajectory = trajectory
        self._walk_config = step
        self._t_last_replan = self.t
        self.stats.replans += 1
        return True

    def _react_to_push(self, sensors: SensorReading) -> None:
        """Pushed while walking (the measured capture point runs capture_error_m ahead of the plan's): the next
        footstep and those after it move toward it (once a step, and not toward another robot), and the walk
        stops for push_stop_s."""
        s, traj = self.settings, self.trajectory
        error = self.capture_point_error(sensors)
        if float(np.hypot(*error)) < s.capture_error_m:
            return
        if self._push_stop_s <= 0.0:
            self.stats.pushes_felt += 1
        self._push_stop_s = s.push_stop_s
        if self._walk_config is None or not self._can_replan() or self._robot_toward(error):
            return
        support = traj.get_support(self.t)
        if support.t_start == self._captured_support_t:
            return
        self._captured_support_t = support.t_start
        limit = np.array(s.max_capture_offset_m)
        offset = rot_z(yaw_rad(support.frame()))[:2, :2] @ np.clip(s.capture_step_gain * error, -limit, limit)
        if self._replan_to(self._walk_config, offset):
            self.stats.capture_steps += 1

    def _robot_toward(self, direction: np.ndarray) -> bool:
        """Another robot's body within capture_clearance_m, on the side `direction` (robot frame) points to: a
        step that way would land on its feet."""
        near = self._robots_near
        if not len(near):
            return False
        return bool(np.any((np.hypot(near[:, 0], near[:, 1]) < self.settings.capture_clearance_m)
                           & (near @ direction > 0.0)))

    def capture_point_error(self, sensors: SensorReading) -> np.ndarray:
        """How far (forward, left) [m] the measured capture point runs ahead of the plan's, in the robot's frame:
        the body as a rigid inverted pendulum on its soles, tilted by the measured minus the planned torso
        attitude and turning at the gyro's rate (the plan's own tilt rates are near zero)."""
        h = self.settings.com_height_m
        omega = math.sqrt(GRAVITY_MPS2 / h)
        e_roll, e_pitch = self._tilt_error(sensors)
        wx, wy = float(sensors.gyro_radps[0]), float(sensors.gyro_radps[1])
        return h * np.array([e_pitch + wy / omega, -(e_roll + wx / omega)])

    def _can_replan(self) -> bool:
        """PlaCo allows a replan now, and the standing foot's support does not end on this very tick. At its end
        PlaCo's replan gives the support a part of zero length, whose end is its start: the foot-yaw spline then
        raises "Trying to add a point in a cublic spline before a previous one" (it did once in a 60 s match,
        turning in place, when the tick's time fell exactly on the end). The next tick's support replans."""
        return (self.walk.can_replan_supports(self.trajectory, self.t)
                and self.trajectory.get_part_t_end(self.t) - self.t > 0.5 * CONTROL_DT_S)

    def _waiting_for_touchdown(self, traj, sensors: SensorReading) -> bool:
        """Hold the plan's clock while the next support foot is still in the air (bounded wait)."""
        s = self.settings
        t_next = self.t + CONTROL_DT_S
        entering_single = traj.support_is_both(self.t) and not traj.support_is_both(t_next)
        if not entering_single:
            self._touchdown_wait = 0.0
            return False
        side = str(traj.support_side(t_next))
        force = sensors.left_foot_force_n if side == "left" else sensors.right_foot_force_n
        if force >= s.touchdown_force_n or self._touchdown_wait >= s.touchdown_wait_s:
            self._touchdown_wait = 0.0
            return False
        self._touchdown_wait += CONTROL_DT_S
        self.stats.touchdown_waits += 1
        return True

    # ----------------------------------------------------------------- kicking
    def _start_kick(self, command: Command) -> None:
        ball = command.ball_xy_m
        T_left, T_right = self._feet_on_floor()
        kick_left = ball is None or ball[1] >= 0.0
        ball_xy = None if ball is None else from_frame(self.torso_pose(), ball)  # in the plan's frame
        if self._approach is not None:  # where the ball lies now that the robot has stopped
            kick_left = self._approach.kick_left
            ball_xy = self._approach.ball_xy
        T_kick, T_support = (T_left, T_right) if kick_left else (T_right, T_left)
        toe_gap = aim = None
        if ball_xy is not None:  # the ball seen from the kicking foot's toe, along the support foot
            toe_gap, aim = _ball_from_toe(ball_xy, T_kick, T_support)
        settings = settings_for_strength(self.kick_settings, self._kick_strength_m, self._walked_up())
        self.kick = KickMotion(T_support, T_kick, self.robot.com_world(), kick_left, aim or 0.0, settings, toe_gap)
        self.kick_t = 0.0
        self._kick_request = None
        self.robot.update_support_side("right" if kick_left else "left")
        self.mode = "kick"
        self.stats.kicks += 1

    def _kick_tick(self) -> None:
        kick = self.kick
        com, T_kick = kick.targets(self.kick_t)
        T_left, T_right = (T_kick, kick.T_support) if kick.kick_left else (kick.T_support, T_kick)
        self.tasks.update_tasks(T_left, T_right, com, rot_z(yaw_rad(kick.T_support)))
        self._solve()
        self.robot.ensure_on_floor()
        self.kick_t += CONTROL_DT_S
        if self.kick_t > kick.duration_s:
            self._enter_stand()
            self._catch_settle_s = self.catch_settings.after_kick_s
            self._kicked()

    # ----------------------------------------------------------------- the catch step
    def _catch_if_pushed(self, sensors: SensorReading) -> None:
        """Standing and pushed forward or back beyond what the soles hold: step toward the capture point
        (`catch_step`), unless another robot's body lies that way."""
        if self._catch_settle_s > 0.0:
            self._catch_settle_s -= CONTROL_DT_S
            return
        error = self.capture_point_error(sensors)
        if abs(error[0]) < self.catch_settings.trigger_m:  # held whatever the stance: spare the feet every tick
            return
        T_left, T_right = self._feet_on_floor()
        mid = _mid_pose(T_left, T_right)
        feet = np.array([in_frame(mid, T[:2, 3]) for T in (T_left, T_right)])
        swing_left = catch_swing(self.catch_settings, error, feet,
                                 (sensors.left_foot_force_n, sensors.right_foot_force_n))
        if swing_left is None or self._robot_toward(np.array([error[0], 0.0])):
            return
        T_swing, T_stance = (T_left, T_right) if swing_left else (T_right, T_left)
        self.catch = CatchStep(T_stance, T_swing, self.robot.com_world(), swing_left, self.catch_settings)
        self.catch_t = 0.0
        self.robot.update_support_side("right" if swing_left else "left")
        self.mode = "catch"
        self.stats.catch_steps += 1
        self._aim_catch(sensors)

    def _aim_catch(self, sensors: SensorReading) -> None:
        """Aim the catch step at the capture point, seen from the stance sole (the plan's CoM plus the error)."""
        catch = self.catch
        stance = np.array([*catch.T_stance[:2, 3], yaw_rad(catch.T_stance)])
        error_world = rot_z(stance[2])[:2, :2] @ self.capture_point_error(sensors)
        catch.aim(self.catch_t, in_frame(stance, catch.com[:2] + error_world))

    def _catch_tick(self, sensors: SensorReading) -> None:
        catch = self.catch
        self._aim_catch(sensors)
        T_swing = catch.swing_pose(self.catch_t)
        T_left, T_right = (T_swing, catch.T_stance) if catch.swing_left else (catch.T_stance, T_swing)
        self.tasks.update_tasks(T_left, T_right, catch.com, rot_z(yaw_rad(catch.T_stance)))
        self._solve()
        self.robot.ensure_on_floor()
        self.catch_t += CONTROL_DT_S
        if self.catch_t > catch.duration_s:
            self._enter_stand()
            self._catch_settle_s = catch.settings.settle_s

    # ----------------------------------------------------------------- balance
    def support_sides(self) -> tuple[bool, bool]:
        """(left, right): which feet the plan stands on now."""
        if self.mode == "walk" and not self.trajectory.support_is_both(self.t):
            left = str(self.trajectory.support_side(self.t)) == "left"
            return left, not left
        if self.mode == "kick" and self.kick.single_support(self.kick_t):
            return (not self.kick.kick_left), self.kick.kick_left
        if self.mode == "catch":
            return (not self.catch.swing_left), self.catch.swing_left
        return True, True

    def _balance_offsets(self, sensors: SensorReading) -> np.ndarray:
        """Ankle and hip offsets [rad] from the IMU: measured minus planned torso roll/pitch, and gyro."""
        s = self.settings
        e_roll, e_pitch = self._tilt_error(sensors)
        wx, wy = float(sensors.gyro_radps[0]), float(sensors.gyro_radps[1])
        lim = s.feedback_limit_rad
        d_ankle_pitch = min(max(s.ankle_pitch_kp * e_pitch + s.ankle_pitch_kd * wy, -lim), lim)
        d_ankle_roll = min(max(s.ankle_roll_kp * e_roll + s.ankle_roll_kd * wx, -lim), lim)
        d_hip_roll = min(max(s.hip_roll_kp * e_roll + s.hip_roll_kd * wx, -lim), lim)
        out = np.zeros(len(self.motor_names))
        for (ankle_pitch, ankle_roll, hip_roll), on in zip(self._balance_joints, self.support_sides(), strict=True):
            if on:
                out[ankle_pitch] += d_ankle_pitch
                out[ankle_roll] += d_ankle_roll
                out[hip_roll] += d_hip_roll
        return out

    def _tilt_error(self, sensors: SensorReading) -> tuple[float, float]:
        """Measured minus planned torso (roll, pitch) [rad]."""
        roll_m, pitch_m = sensors.roll_pitch_rad
        roll_p, pitch_p = _roll_pitch(self.robot.get_T_world_frame("trunk"))
        return roll_m - roll_p, pitch_m - pitch_p

    # ----------------------------------------------------------------- geometry
    def base_pose_in_feet_frame(self) -> np.ndarray:
        """Torso pose relative to the frame between the soles (for placing the simulated robot)."""
        T_left, T_right = self._feet_on_floor()
        T_mid = np.eye(4)
        T_mid[:3, :3] = rot_z(_mean_yaw(T_left, T_right))
        T_mid[:3, 3] = 0.5 * (T_left[:3, 3] + T_right[:3, 3])
        T_mid[2, 3] = 0.0
        return np.linalg.inv(T_mid) @ self.robot.get_T_world_fbase()

    def joint_angles(self) -> dict[str, float]:
        """Every joint's QP angle [rad], followers of couplings included."""
        return {n: self.robot.get_joint(n) for n in self.desc.joint_names}


def kick_target_ahead(command: Command) -> bool:
    """A KICK's target lies at most MAX_KICK_OFF_FACING_RAD off the robot's facing, seen from the ball."""
    dx, dy = (t - b for t, b in zip(command.target_xy_m, command.ball_xy_m, strict=True))
    return abs(math.atan2(dy, dx)) <= MAX_KICK_OFF_FACING_RAD


def check_kick_direction(command: Command) -> None:
    """A clear error for a new kick whose target lies behind the robot (more than 90 degrees off its facing)."""
    if command.target_xy_m is None:
        return
    if not kick_target_ahead(command):
        raise ValueError(f"KICK target_xy_m {command.target_xy_m} is behind the robot, seen from the ball "
                         f"{command.ball_xy_m}: a kick goes at most 90 degrees off the robot's facing")


def step_for_velocity(s: WalkSettings, vx: float, vy: float, wz: float) -> tuple[float, float, float]:
    """PlaCo's (dx, dy, dtheta) per step for a velocity in the robot's frame. A side step needs two steps (the
    leading foot steps out, the other follows), so dy is twice the distance covered in one step."""
    t = s.single_support_duration_s
    if abs(wz) > CURVE_TURN_RATE_RADPS:
        vx = float(min(max(vx, -s.max_curve_speed_mps), s.max_curve_speed_mps))
    return (vx * t, 2.0 * vy * t, wz * t)


def check_velocity(s: WalkSettings, command: Command) -> None:
    """A clear error naming the component of a WALK velocity the body cannot walk."""
    vx, vy, wz = command.velocity
    limits = (("forward speed", vx, -s.max_backward_speed_mps, s.max_speed_mps, "m/s"),
              ("sideways speed", vy, -s.max_sideways_speed_mps, s.max_sideways_speed_mps, "m/s"),
              ("turn rate", wz, -s.max_turn_rate_radps, s.max_turn_rate_radps, "rad/s"))
    for name, value, lo, hi, unit in limits:
        if not lo - 1e-9 <= value <= hi + 1e-9:
            raise ValueError(f"WALK velocity: {name} {value:g} {unit} is outside [{lo:.2f}, {hi:.2f}] {unit}")
    if vx == vy == wz == 0.0:
        raise ValueError("WALK velocity (0, 0, 0) does not move: command STAY to stand")


def _planned_turn_per_step(planner, params, dx: float, dy: float, dth: float) -> float:
    """Mean yaw [rad] per footstep PlaCo's repetitive planner plans for (dx, dy, dth), from feet side by side."""
    planner.configure(dx, dy, dth, PLANNER_PROBE_STEPS)
    T_left, T_right = np.eye(4), np.eye(4)
    T_right[1, 3] = -params.feet_spacing
    leading = placo.HumanoidRobot_Side.right if dy < 0 else placo.HumanoidRobot_Side.left
    yaws = [yaw_rad(f.frame) for f in planner.plan(leading, T_left, T_right)]
    return (yaws[-2] - yaws[1]) / (len(yaws) - 3)  # the last footstep closes the plan


def _planner_turn_for(planner, params, dx: float, dy: float, dth: float, max_dth: float) -> float:
    """The configured turn [rad] whose side-stepping plan turns `dth` per step on average (bisection; at most
    max_dth)."""
    sign, want = math.copysign(1.0, dth), abs(dth)
    lo, hi = want, max_dth
    if abs(_planned_turn_per_step(planner, params, dx, dy, sign * hi)) <= want:
        return sign * hi
    for _ in range(PLANNER_TURN_ITERATIONS):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if abs(_planned_turn_per_step(planner, params, dx, dy, sign * mid)) < want else (lo, mid)
    return sign * hi


def _ball_from_toe(ball_xy: np.ndarray, T_kick: np.ndarray, T_support: np.ndarray) -> tuple[float, float]:
    """(gap [m] from the kicking toe to the ball's surface, ahead; the ball's offset [m] to the left of the
    kicking foot), both along the support foot's heading."""
    foot_to_ball = in_frame(np.array([*T_kick[:2, 3], yaw_rad(T_support)]), ball_xy)
    return float(foot_to_ball[0] - (FOOT_LENGTH_M / 2 + BALL_RADIUS_M)), float(foot_to_ball[1])


def _mid_pose(T_a: np.ndarray, T_b: np.ndarray) -> np.ndarray:
    """(x, y, yaw) of the frame between two soles."""
    mid = 0.5 * (T_a[:2, 3] + T_b[:2, 3])
    return np.array([mid[0], mid[1], _mean_yaw(T_a, T_b)])


def _mean_yaw(T_a: np.ndarray, T_b: np.ndarray) -> float:
    ya, yb = yaw_rad(T_a), yaw_rad(T_b)
    return ya + 0.5 * math.atan2(math.sin(yb - ya), math.cos(yb - ya))



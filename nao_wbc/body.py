"""One simulated NAO inside a MuJoCo scene: its sensors, its servos, its pose.

The binding between a controller (which only sees `SensorReading`s) and the simulator. Indices are
looked up once by the robot's name prefix, so a scene holds any number of robots.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from .actuators import MotorLimits
from .controller import CONTROL_DT_S, TARGET_RESOLUTION_DECIMALS, SensorReading, WholeBodyController
from .mujoco_model import FSR_NAMES, robot_prefix
from .nao_v5 import RobotDescription, nao_v5
from .planar import yaw_rad


def _sensor_slice(model: mujoco.MjModel, name: str) -> slice:
    sid = model.sensor(name).id
    adr, dim = model.sensor_adr[sid], model.sensor_dim[sid]
    return slice(adr, adr + dim)


@dataclass(frozen=True)
class SensorNoise:
    """How far a NAO V5's sensors read from the truth (Aldebaran's H25 V5 pages where they give a figure):
    the IMU's fused attitude is off by a fixed tilt per robot (its accelerometer, the absolute reference, is
    good to 1% of g: about 0.01 rad) plus white noise; each gyro axis reads its rate within 5% (its stated
    precision) plus white noise; the joint encoders are 12-bit magnetic rotary encoders (4096 steps a turn);
    each foot's four FSRs sum to its load plus white noise. The white-noise levels are our choice, as the
    datasheet gives none: small against what the controller reacts to (a walk's own sway moves the capture
    point estimate by 2.7 cm; these by under 1 mm)."""

    attitude_bias_sd_rad: float = 0.01
    attitude_sd_rad: float = 0.002
    gyro_scale_spread: float = 0.05  # each axis reads rate x U(1 - spread, 1 + spread), fixed per robot
    gyro_sd_radps: float = 0.01
    encoder_step_rad: float = 2.0 * math.pi / 4096
    foot_force_sd_n: float = 0.25


class NoisySensors:
    """One robot's draws of `SensorNoise`: its fixed errors, then fresh white noise every reading."""

    def __init__(self, noise: SensorNoise, rng: np.random.Generator) -> None:
        self.noise, self.rng = noise, rng
        self.attitude_bias_rad = rng.normal(0.0, noise.attitude_bias_sd_rad, 2)  # about the torso's x and y
        self.gyro_scale = rng.uniform(1.0 - noise.gyro_scale_spread, 1.0 + noise.gyro_scale_spread, 3)

    def read(self, truth: SensorReading) -> SensorReading:
        n = self.noise
        # one draw for the tick's white noise, in the order the IMU, the FSRs and the gyro read (attitude 2, feet
        # 2, gyro 3): the same numbers as a draw for each
        white = self.rng.standard_normal(7)
        tilt_x, tilt_y = (self.attitude_bias_rad + n.attitude_sd_rad * white[:2]).tolist()
        quat = np.zeros(4)
        mujoco.mju_mulQuat(quat, truth.imu_quat, _quat_of_tilt(tilt_x, tilt_y))
        _, _, left_white, right_white, *_ = white.tolist()
        left_n = max(0.0, truth.left_foot_force_n + n.foot_force_sd_n * left_white)
        right_n = max(0.0, truth.right_foot_force_n + n.foot_force_sd_n * right_white)
        return SensorReading(imu_quat=quat, gyro_radps=truth.gyro_radps * self.gyro_scale + n.gyro_sd_radps * white[4:],
                             left_foot_force_n=left_n, right_foot_force_n=right_n)

    def encoders(self, angles_rad: np.ndarray) -> np.ndarray:
        step = self.noise.encoder_step_rad
        return np.round(angles_rad / step) * step


def _quat_of_tilt(x_rad: float, y_rad: float) -> np.ndarray:
    """The rotation by the vector (x, y, 0) [rad], as a quaternion (w, x, y, z)."""
    angle = math.sqrt(x_rad * x_rad + y_rad * y_rad)
    if angle == 0.0:
        return np.array([1.0, 0.0, 0.0, 0.0])
    half_sin = math.sin(angle / 2)
    return np.array([math.cos(angle / 2), half_sin * x_rad / angle, half_sin * y_rad / angle, 0.0])


class SimulatedNao:
    """Robot `index` of a scene built by `mujoco_model.floor_scene` (or any scene with its prefix)."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, index: int,
                 desc: RobotDescription | None = None) -> None:
        self.model, self.data, self.index = model, data, index
        self.desc = desc or nao_v5()
        p = self.prefix = robot_prefix(index)
        self.torso_id = model.body(p + self.desc.root).id
        root = model.joint(p + "root")
        self.root_qpos = slice(model.jnt_qposadr[root.id], model.jnt_qposadr[root.id] + 7)
        self.root_dof = slice(model.jnt_dofadr[root.id], model.jnt_dofadr[root.id] + 6)
        self.joint_qpos = np.array([model.jnt_qposadr[model.joint(p + n).id] for n in self.desc.joint_names])
        self.joint_dof = np.array([model.jnt_dofadr[model.joint(p + n).id] for n in self.desc.joint_names])
        self.actuators = np.array([model.actuator(p + n).id for n in self.desc.motor_names])
        self._ctrl_lo, self._ctrl_hi = model.actuator_ctrlrange[self.actuators].T.copy()
        motor_joints = [next(j for j in self.desc.joints if j.name == n) for n in self.desc.motor_names]
        self.motors = MotorLimits(motor_joints)
        self._motor_dof = np.array([model.jnt_dofadr[model.joint(p + n).id] for n in self.desc.motor_names])
        self._motor_qpos = np.array([model.jnt_qposadr[model.joint(p + n).id] for n in self.desc.motor_names])
        self._quat = _sensor_slice(model, p + "imu_quat")
        self._gyro = _sensor_slice(model, p + "imu_gyro")
        self._fsr = np.array([[_sensor_slice(model, f"{p}{side}Fsr{n}").start for n in FSR_NAMES]
                              for side in "LR"])  # each foot's four force sensors (their normal force)
        self.foot_geoms = {side: model.geom(f"{p}{side}AnkleRoll_geom0").id for side in "LR"}
        first, count = model.body_geomadr, model.body_geomnum
        self.body_ids = np.array([b for b in range(model.nbody) if _under(model, b, self.torso_id)])
        self.geom_ids = {g for b in self.body_ids for g in range(first[b], first[b] + count[b])}
        self.subtree_mass_kg = float(model.body_subtreemass[self.torso_id])
        self.sensors: NoisySensors | None = None  # None: the sensors read the simulator's truth

    # --------------------------------------------------------------- sensors and servos
    def read_sensors(self) -> SensorReading:
        s = self.data.sensordata
        left_n, right_n = s[self._fsr].sum(axis=1).tolist()
        truth = SensorReading(imu_quat=s[self._quat].copy(), gyro_radps=s[self._gyro].copy(),
                              left_foot_force_n=left_n, right_foot_force_n=right_n)
        return truth if self.sensors is None else self.sensors.read(truth)

    def joint_positions(self) -> np.ndarray:
        """The motors' joint angles [rad] in `motor_names` order, as the encoders read them."""
        angles = self.data.qpos[self._motor_qpos].copy()
        return angles if self.sensors is None else self.sensors.encoders(angles)

    def apply(self, targets: np.ndarray) -> None:
        """Joint position targets [rad] in motor order, clipped to the servos' ranges."""
        self.data.ctrl[self.actuators] = np.clip(targets, self._ctrl_lo, self._ctrl_hi)

    def update_motors(self, dt_s: float = CONTROL_DT_S) -> None:
        """Heat the motors by the torques of the last `dt_s` and set the torque each may give next."""
        changed = self.motors.heat(self.data.actuator_force[self.actuators], dt_s)
        if not (changed or self.motors.torque_speed_line):
            return  # the range the model holds (stall, as built, or the last one written) still stands
        self._set_torque_limits()

    def warm_motors(self, winding_rise: np.ndarray, body_rise: np.ndarray) -> None:
        """The motors as warm as given (a saved state's, in units of the rated rise), and the torque each may give."""
        self.motors.winding_rise[:], self.motors.body_rise[:] = winding_rise, body_rise
        self._set_torque_limits()

    def _set_torque_limits(self) -> None:
        lo, hi = self.motors.force_range(self.data.qvel[self._motor_dof])
        self.model.actuator_forcerange[self.actuators, 0] = lo
        self.model.actuator_forcerange[self.actuators, 1] = hi

    # --------------------------------------------------------------- pose
    def torso_rotation(self) -> np.ndarray:
        return self.data.xmat[self.torso_id].reshape(3, 3)

    def tilt_rad(self) -> float:
        """Angle between the torso's z axis and the vertical [rad]."""
        return math.acos(max(-1.0, min(1.0, float(self.torso_rotation()[2, 2]))))

    def torso_height_m(self) -> float:
        return float(self.data.xpos[self.torso_id][2])

    def yaw_rad(self) -> float:
        """The torso's heading [rad] (counter-clockwise from the world's x axis)."""
        return yaw_rad(self.torso_rotation())

    def position_xy(self) -> np.ndarray:
        return self.data.xpos[self.torso_id][:2].copy()

    def body_points_xy(self) -> np.ndarray:
        """(K, 2) [m] the centre of each of the robot's bodies (torso, head, every limb segment), from above."""
        return self.data.xpos[self.body_ids, :2].copy()

    def com(self) -> np.ndarray:
        return self.data.subtree_com[self.torso_id].copy()

    def place_standing(self, controller: WholeBodyController, x_m: float, y_m: float, yaw_rad: float) -> None:
        """Put the robot in the controller's current posture, soles on the floor, feet centred at (x, y).

        The scene attaches robot i under a frame; qpos of a free joint is in world coordinates.
        """
        T_base = controller.base_pose_in_feet_frame()
        c, s = math.cos(yaw_rad), math.sin(yaw_rad)
        T_world_feet = np.array([[c, -s, 0, x_m], [s, c, 0, y_m], [0, 0, 1, 0], [0, 0, 0, 1.0]])
        T = T_world_feet @ T_base
        q = np.zeros(4)
        mujoco.mju_mat2Quat(q, T[:3, :3].flatten())
        d = self.data
        # Rounded like the controller's targets: PlaCo's last bits differ between instances.
        d.qpos[self.root_qpos] = np.round(np.concatenate([T[:3, 3], q]), TARGET_RESOLUTION_DECIMALS)  # renormalised
        angles = controller.joint_angles()
        d.qpos[self.joint_qpos] = np.round([angles[n] for n in self.desc.joint_names], TARGET_RESOLUTION_DECIMALS)
        d.qvel[self.root_dof] = 0.0
        d.qvel[self.joint_dof] = 0.0
        d.ctrl[self.actuators] = np.round(controller.joint_positions(), TARGET_RESOLUTION_DECIMALS)


def _under(model: mujoco.MjModel, body: int, root: int) -> bool:
    while body > 0:
        if body == root:
            return True
        body = model.body_parentid[body]
    return False

"""The NAO V5 (H25) parameter table: the one home of every robot constant.

Everything else (the URDF that Pinocchio/PlaCo load, the MuJoCo model, the controllers' foot sizes)
is generated from this module. Units are SI: metres, radians, kilograms, newton-metres, rad/s.

Sources (Aldebaran / SoftBank Robotics NAOqi 2.x documentation, "NAO H25 V5"):
  [links]   family/nao_h25/links_h25.html    link offsets (HipOffsetZ 85 mm, ThighLength 100 mm, ...)
  [joints]  family/nao_h25/joints_h25.html   joint axes, ranges [deg, converted to rad]
  [motors]  family/robots/motors_robot.html  motor types (model, no-load speed, stall and nominal torque)
            and the motor type and reduction ratio of each joint; torque x ratio gives the joint's torque
            [N m], no-load speed / ratio its speed limit [rad/s]
  [masses]  family/robots/masses_robot.html  mass [kg] and centre of mass [m] of each solid,
            in the local frame of the joint that moves it, zero posture (legs straight, arms forward)
  [approx]  our approximation, stated where used: the inertia tensor of a uniform box of the
            given size carrying the published mass. The V5 inertia matrices were not at hand when
            this table was written; position-controlled walking is insensitive to them, and no test
            depends on their values. Replace a row's box with the published matrix when transcribed.

The hand's open/close joint is lumped into the wrist link (its fingers are not modelled), so the
model has 24 actuated-looking joints, 23 motors: LHipYawPitch and RHipYawPitch are one motor.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

Vec3 = tuple[float, float, float]

TOTAL_MASS_KG = 5.305  # [masses] "Whole robot", V5
FOOT_LENGTH_M = 0.16  # sole length [m], Aldebaran H25 dimensions (foot about 160 x 88 mm)
FOOT_WIDTH_M = 0.088  # sole width [m]
FOOT_CENTRE_X_M = 0.02  # sole centre ahead of the ankle axis [m]: toe 0.10 m, heel 0.06 m
SOLE_HEIGHT_M = 0.04511  # ankle axis to sole [m], [links] FootHeight (V3.2 page; 45.19 on the V3.3 page)
SOLE_PLATE_M = 0.02  # thickness of the collision box that stands for the sole [m]
HIP_OFFSET_Y_M = 0.050  # [links] HipOffsetY
HIP_OFFSET_Z_M = 0.085  # [links] HipOffsetZ
THIGH_LENGTH_M = 0.100  # [links] ThighLength
TIBIA_LENGTH_M = 0.1029  # [links] TibiaLength
NECK_OFFSET_Z_M = 0.1265  # [links] NeckOffsetZ
SHOULDER_OFFSET_Y_M = 0.098  # [links] ShoulderOffsetY
SHOULDER_OFFSET_Z_M = 0.100  # [links] ShoulderOffsetZ
UPPER_ARM_LENGTH_M = 0.105  # [links] UpperArmLength
ELBOW_OFFSET_Y_M = 0.015  # [links] ElbowOffsetY
LOWER_ARM_LENGTH_M = 0.05595  # [links] LowerArmLength
IMU_POSITION_M = (-0.008, 0.006, 0.027)  # inertial unit in the torso frame [m], [links] "InertialSensor"
# Top camera in the Head frame [m], [links] "CameraTop" (its 1.2 deg downward pitch is left out: frames carry no
# rotation here).
CAMERA_TOP_POSITION_M = (0.05871, 0.0, 0.06364)

@dataclass(frozen=True)
class Motor:
    """A NAO V5 motor type [motors], at its own shaft: brushed coreless DC (no-load speed, stall and nominal
    torque are the datasheet's; nominal is the torque it may give continuously)."""

    model: str
    no_load_rpm: float
    stall_torque_nm: float
    nominal_torque_nm: float


MOTOR_TYPE_1 = Motor("22NT82213P", 8300.0, 0.068, 0.0161)  # legs
MOTOR_TYPE_2 = Motor("17N88208E", 8400.0, 0.0094, 0.0049)  # wrists (and hands, not modelled)
MOTOR_TYPE_3 = Motor("16GT83210E", 10700.0, 0.0143, 0.0062)  # head, shoulders, elbows

# The heat (I2t) model of every motor [approx]: two thermal nodes, the winding on the motor's body, as small
# coreless DC motor datasheets give them (Portescap 22N/16G, Maxon RE 16-25: winding time constants of
# 10-20 s, body 400-900 s, the winding-to-body resistance about a fifth of the total). Running at nominal
# torque the winding settles at its rated temperature rise (1.0); above it the joint may give more only
# until that rise is reached, then nominal until it cools (see nao_wbc.actuators).
WINDING_TIME_CONSTANT_S = 12.0
BODY_TIME_CONSTANT_S = 600.0
WINDING_SHARE_OF_RISE = 0.2


@dataclass(frozen=True)
class Drive:
    """A motor behind its gearbox [motors]: the joint's torques and speed (gear losses not modelled)."""

    motor: Motor
    reduction: float

    @property
    def stall_nm(self) -> float:
        return self.motor.stall_torque_nm * self.reduction

    @property
    def nominal_nm(self) -> float:
        return self.motor.nominal_torque_nm * self.reduction

    @property
    def no_load_radps(self) -> float:
        return self.motor.no_load_rpm * 2.0 * math.pi / 60.0 / self.reduction


# Motor type and reduction ratio per joint [motors] (V5: ratio A 201.3 / B 130.85 for type 1, A 150.27 /
# B 173.22 for type 3, 50.61 for the wrist's type 2).
LEG_PITCH_DRIVE = Drive(MOTOR_TYPE_1, 130.85)  # HipPitch, KneePitch, AnklePitch: 8.9 N m stall, 6.6 rad/s
LEG_ROLL_DRIVE = Drive(MOTOR_TYPE_1, 201.3)  # HipYawPitch, HipRoll, AnkleRoll: 13.7 N m stall, 4.3 rad/s
ARM_A_DRIVE = Drive(MOTOR_TYPE_3, 150.27)  # HeadYaw, ShoulderPitch, ElbowYaw
ARM_B_DRIVE = Drive(MOTOR_TYPE_3, 173.22)  # HeadPitch, ShoulderRoll, ElbowRoll
WRIST_DRIVE = Drive(MOTOR_TYPE_2, 50.61)  # WristYaw


@dataclass(frozen=True)
class Shape:
    """A collision primitive in its link's frame: a box (half sizes), capsule (from-to, radius) or sphere."""

    kind: str  # "box" | "capsule" | "sphere"
    size_m: tuple[float, ...]  # box: half sizes (x, y, z); capsule and sphere: (radius,)
    pos_m: Vec3 = (0.0, 0.0, 0.0)  # box, sphere centre
    fromto_m: tuple[float, ...] = ()  # capsule end points (x0, y0, z0, x1, y1, z1)


@dataclass(frozen=True)
class Link:
    """A rigid solid: mass [kg], centre of mass [m] and inertia in the frame of the joint that moves it."""

    name: str
    mass_kg: float
    com_m: Vec3
    inertia_box_m: Vec3  # [approx] full sizes of the uniform box whose inertia stands in
    shapes: tuple[Shape, ...] = ()

    def inertia_kgm2(self) -> tuple[float, float, float]:
        """Principal moments (Ixx, Iyy, Izz) [kg m^2] about the centre of mass, axes of the link frame."""
        x, y, z = self.inertia_box_m
        m = self.mass_kg / 12.0
        return (m * (y * y + z * z), m * (x * x + z * z), m * (x * x + y * y))


@dataclass(frozen=True)
class Joint:
    """A revolute joint: parent link, child link, origin in the parent's frame [m], axis, range [rad]."""

    name: str
    parent: str
    child: str
    origin_m: Vec3
    axis: Vec3
    lower_rad: float
    upper_rad: float
    drive: Drive

    @property
    def effort_nm(self) -> float:
        """The most the joint can give [N m]: its motor's stall torque through the gearbox."""
        return self.drive.stall_nm

    @property
    def velocity_radps(self) -> float:
        """The joint's no-load speed [rad/s]: no servo target moves faster."""
        return self.drive.no_load_radps


@dataclass(frozen=True)
class Frame:
    """A fixed frame on a link (sole, foot centre, IMU, hip, head, camera), offset in the link's frame [m]."""

    name: str
    parent: str
    origin_m: Vec3


@dataclass(frozen=True)
class RobotDescription:
    """The whole robot: root link, links, joints, fixed frames and the hip coupling."""

    root: str
    links: tuple[Link, ...]
    joints: tuple[Joint, ...]
    frames: tuple[Frame, ...]
    coupled_joints: tuple[tuple[str, str, float], ...] = field(default=())  # (follower, leader, ratio)

    def link(self, name: str) -> Link:
        return next(lk for lk in self.links if lk.name == name)

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.joints)

    @property
    def motor_names(self) -> tuple[str, ...]:
        """Joints with their own motor (the follower of a coupling has none)."""
        followers = {f for f, _, _ in self.coupled_joints}
        return tuple(n for n in self.joint_names if n not in followers)

    def total_mass_kg(self) -> float:
        return sum(lk.mass_kg for lk in self.links)


def _deg(d: float) -> float:
    return math.radians(d)


_SQRT_HALF = math.sqrt(0.5)


def _left_leg() -> tuple[list[Link], list[Joint], list[Frame]]:
    """The left leg [links], [joints], [motors], [masses]; the right leg is its mirror image."""
    sole_z = -SOLE_HEIGHT_M + SOLE_PLATE_M / 2
    foot = Shape("box", (FOOT_LENGTH_M / 2, FOOT_WIDTH_M / 2, SOLE_PLATE_M / 2), (FOOT_CENTRE_X_M, 0.0, sole_z))
    links = [
        Link("LPelvis", 0.06981, (-0.00781, -0.01114, 0.02661), (0.05, 0.05, 0.05)),
        Link("LHip", 0.14053, (-0.01549, 0.00029, -0.00515), (0.06, 0.05, 0.05)),
        Link("LThigh", 0.38968, (0.00138, 0.00221, -0.05373), (0.07, 0.07, 0.10),
             (Shape("capsule", (0.035,), fromto_m=(0.0, 0.0, -0.02, 0.0, 0.0, -0.08)),)),
        Link("LTibia", 0.30142, (0.00453, 0.00225, -0.04936), (0.06, 0.06, 0.10),
             (Shape("capsule", (0.03,), fromto_m=(0.0, 0.0, -0.02, 0.0, 0.0, -0.085)),)),
        Link("LAnklePitch", 0.13416, (0.00045, 0.00029, 0.00685), (0.05, 0.05, 0.04)),
        Link("LAnkleRoll", 0.17184, (0.02542, 0.0033, -0.03239), (0.16, 0.088, 0.04), (foot,)),
    ]
    ankle = "LAnkleRoll"
    joints = [
        Joint("LHipYawPitch", "torso", "LPelvis", (0.0, HIP_OFFSET_Y_M, -HIP_OFFSET_Z_M),
              (0.0, _SQRT_HALF, -_SQRT_HALF), _deg(-65.62), _deg(42.44), LEG_ROLL_DRIVE),
        Joint("LHipRoll", "LPelvis", "LHip", (0, 0, 0), (1, 0, 0), _deg(-21.74), _deg(45.29), LEG_ROLL_DRIVE),
        Joint("LHipPitch", "LHip", "LThigh", (0, 0, 0), (0, 1, 0), _deg(-88.00), _deg(27.73), LEG_PITCH_DRIVE),
        Joint("LKneePitch", "LThigh", "LTibia", (0, 0, -THIGH_LENGTH_M), (0, 1, 0),
              _deg(-5.29), _deg(121.04), LEG_PITCH_DRIVE),
        Joint("LAnklePitch", "LTibia", "LAnklePitch", (0, 0, -TIBIA_LENGTH_M), (0, 1, 0),
              _deg(-68.15), _deg(52.86), LEG_PITCH_DRIVE),
        Joint("LAnkleRoll", "LAnklePitch", ankle, (0, 0, 0), (1, 0, 0), _deg(-22.79), _deg(44.06), LEG_ROLL_DRIVE),
    ]
    frames = [
        Frame("l_sole", ankle, (0.0, 0.0, -SOLE_HEIGHT_M)),
        # PlaCo plans the ZMP inside a foot-sized rectangle centred on this frame: the sole's centre.
        Frame("left_foot", ankle, (FOOT_CENTRE_X_M, 0.0, -SOLE_HEIGHT_M)),
        Frame("left_hip_yaw", "LPelvis", (0.0, 0.0, 0.0)),  # on the hip yaw-pitch axis; PlaCo measures leg spacing
    ]
    return links, joints, frames


def _left_arm() -> tuple[list[Link], list[Joint], list[Frame]]:
    """The left arm [links], [joints], [motors], [masses]; the hand is lumped into the wrist link."""
    links = [
        Link("LShoulder", 0.09304, (-0.00165, -0.02663, 0.00014), (0.04, 0.05, 0.04)),
        Link("LBicep", 0.15777, (0.02455, 0.00563, 0.0033), (0.10, 0.05, 0.05),
             (Shape("capsule", (0.025,), fromto_m=(0.015, 0.0, 0.0, 0.09, 0.01, 0.0)),)),
        Link("LElbow", 0.06483, (-0.02744, 0.0, -0.00014), (0.05, 0.04, 0.04)),
        Link("LForeArm", 0.07761, (0.02556, 0.00281, 0.00076), (0.05, 0.04, 0.04),
             (Shape("capsule", (0.024,), fromto_m=(0.0, 0.0, 0.0, 0.045, 0.0, 0.0)),)),
        Link("LHand", 0.18533, (0.03434, -0.00088, 0.00308), (0.07, 0.04, 0.04),
             (Shape("capsule", (0.022,), fromto_m=(0.0, 0.0, 0.0, 0.06, 0.0, 0.005)),)),
    ]
    joints = [
        Joint("LShoulderPitch", "torso", "LShoulder", (0.0, SHOULDER_OFFSET_Y_M, SHOULDER_OFFSET_Z_M),
              (0, 1, 0), _deg(-119.5), _deg(119.5), ARM_A_DRIVE),
        Joint("LShoulderRoll", "LShoulder", "LBicep", (0, 0, 0), (0, 0, 1), _deg(-18.0), _deg(76.0),
              ARM_B_DRIVE),
        Joint("LElbowYaw", "LBicep", "LElbow", (UPPER_ARM_LENGTH_M, ELBOW_OFFSET_Y_M, 0.0), (1, 0, 0),
              _deg(-119.5), _deg(119.5), ARM_A_DRIVE),
        Joint("LElbowRoll", "LElbow", "LForeArm", (0, 0, 0), (0, 0, 1), _deg(-88.5), _deg(-2.0),
              ARM_B_DRIVE),
        Joint("LWristYaw", "LForeArm", "LHand", (LOWER_ARM_LENGTH_M, 0.0, 0.0), (1, 0, 0),
              _deg(-104.5), _deg(104.5), WRIST_DRIVE),
    ]
    return links, joints, []


def _mirror_name(name: str) -> str:
    if name.startswith("L"):
        return "R" + name[1:]
    return {"l_sole": "r_sole", "left_foot": "right_foot", "left_hip_yaw": "right_hip_yaw"}.get(name, name)


def _mirror_vec(v: Vec3) -> Vec3:
    return (v[0], -v[1], v[2])


def _mirror_axis(axis: Vec3) -> Vec3:
    """Reflection y -> -y turns a rotation axis a into (-ax, ay, -az); NAO keeps x and z joints' axes
    and flips their ranges instead, which is the same motion. Only the hip's oblique axis changes."""
    if axis[0] == 0 and axis[1] != 0 and axis[2] != 0:
        return (0.0, axis[1], -axis[2])
    return axis


def _mirror(links: list[Link], joints: list[Joint], frames: list[Frame]):
    """The right side from the left: y offsets and CoMs negated, roll/yaw ranges swapped and negated."""
    m_links = [Link(_mirror_name(lk.name), lk.mass_kg, _mirror_vec(lk.com_m), lk.inertia_box_m,
                    tuple(_mirror_shape(s) for s in lk.shapes)) for lk in links]
    m_joints = []
    for j in joints:
        # Pitch joints (and the oblique hip, whose axis keeps its y part) keep their range.
        keeps_range = j.axis[1] != 0
        lower, upper = (j.lower_rad, j.upper_rad) if keeps_range else (-j.upper_rad, -j.lower_rad)
        m_joints.append(Joint(_mirror_name(j.name), _mirror_name(j.parent), _mirror_name(j.child),
                              _mirror_vec(j.origin_m), _mirror_axis(j.axis), lower, upper,
                              j.drive))
    m_frames = [Frame(_mirror_name(f.name), _mirror_name(f.parent), _mirror_vec(f.origin_m)) for f in frames]
    return m_links, m_joints, m_frames


def _mirror_shape(s: Shape) -> Shape:
    ft = s.fromto_m
    if ft:
        ft = (*_mirror_vec(ft[:3]), *_mirror_vec(ft[3:]))
    return Shape(s.kind, s.size_m, _mirror_vec(s.pos_m), ft)


# Published right-side ranges that are not the exact mirror of the left ones [joints] [rad].
_RIGHT_RANGE_OVERRIDES = {
    "RAnklePitch": (_deg(-67.97), _deg(53.40)),
    "RAnkleRoll": (_deg(-44.06), _deg(22.80)),
}


def nao_v5() -> RobotDescription:
    """The NAO V5 H25 description, assembled from the table above."""
    torso = Link("torso", 1.0496, (-0.00413, 0.0, 0.04342), (0.09, 0.14, 0.18),
                 (Shape("box", (0.045, 0.06, 0.08), (-0.01, 0.0, 0.03)),))
    neck = Link("Neck", 0.07842, (-1e-05, 0.0, -0.02742), (0.03, 0.03, 0.05))
    head = Link("Head", 0.60533, (-0.00112, 0.0, 0.05258), (0.12, 0.13, 0.12),
                (Shape("sphere", (0.065,), (0.0, 0.0, 0.055)),))
    links = [torso, neck, head]
    joints = [
        Joint("HeadYaw", "torso", "Neck", (0.0, 0.0, NECK_OFFSET_Z_M), (0, 0, 1), _deg(-119.5), _deg(119.5),
              ARM_A_DRIVE),
        Joint("HeadPitch", "Neck", "Head", (0, 0, 0), (0, 1, 0), _deg(-38.5), _deg(29.5), ARM_B_DRIVE),
    ]
    frames = [Frame("trunk", "torso", (0.0, 0.0, 0.0)), Frame("imu", "torso", IMU_POSITION_M),
              # PlaCo's names for the head's pan and tilt axes and its camera (for camera_look_at, unused here)
              Frame("head_base", "Neck", (0.0, 0.0, 0.0)), Frame("head_pitch", "Head", (0.0, 0.0, 0.0)),
              Frame("camera", "Head", CAMERA_TOP_POSITION_M)]
    for side in (_left_leg, _left_arm):
        lk, jt, fr = side()
        rlk, rjt, rfr = _mirror(lk, jt, fr)
        rjt = [_with_range(j, *_RIGHT_RANGE_OVERRIDES[j.name]) if j.name in _RIGHT_RANGE_OVERRIDES else j
               for j in rjt]
        links += lk + rlk
        joints += jt + rjt
        frames += fr + rfr
    return validate(RobotDescription("torso", tuple(links), tuple(joints), tuple(frames),
                                     coupled_joints=(("RHipYawPitch", "LHipYawPitch", 1.0),)))


PLACO_FRAMES = ("trunk", "left_foot", "right_foot")  # frames placo.HumanoidRobot looks up by name
# Frames it measures distances between when it loads; without them it prints a warning for each group.
PLACO_MEASURED_FRAMES = ("left_hip_yaw", "head_base", "head_pitch", "camera")


class DescriptionError(ValueError):
    """A parameter table that cannot describe a robot; the message names the offending entry."""


def validate(desc: RobotDescription) -> RobotDescription:
    """Check a description before anything is built from it; raise DescriptionError naming what is wrong."""
    names = [lk.name for lk in desc.links]
    dup = {n for n in names if names.count(n) > 1}
    if dup:
        raise DescriptionError(f"duplicate link names: {sorted(dup)}")
    if desc.root not in names:
        raise DescriptionError(f"root link {desc.root!r} is not among the links")
    _validate_links(desc)
    _validate_joints(desc, names)
    _validate_frames(desc, names)
    return desc


def _validate_links(desc: RobotDescription) -> None:
    for lk in desc.links:
        if not (lk.mass_kg > 0 and math.isfinite(lk.mass_kg)):
            raise DescriptionError(f"link {lk.name}: mass_kg must be a positive number, got {lk.mass_kg}")
        if len(lk.com_m) != 3 or any(not math.isfinite(c) or abs(c) > 1.0 for c in lk.com_m):
            raise DescriptionError(f"link {lk.name}: com_m must be 3 finite values within 1 m, got {lk.com_m}")
        if any(not d > 0 for d in lk.inertia_box_m):
            raise DescriptionError(f"link {lk.name}: inertia_box_m sizes must be positive, got {lk.inertia_box_m}")


def _validate_joints(desc: RobotDescription, names: list[str]) -> None:
    children = set()
    for j in desc.joints:
        if j.parent not in names or j.child not in names:
            missing = j.parent if j.parent not in names else j.child
            raise DescriptionError(f"joint {j.name}: link {missing!r} is not in the table")
        if j.child in children:
            raise DescriptionError(f"joint {j.name}: link {j.child!r} already has a parent joint")
        children.add(j.child)
        norm = math.sqrt(sum(a * a for a in j.axis))
        if abs(norm - 1.0) > 1e-3:
            raise DescriptionError(f"joint {j.name}: axis must be a unit vector, got {j.axis} (norm {norm:.4f})")
        if not j.lower_rad < j.upper_rad:
            raise DescriptionError(f"joint {j.name}: lower_rad {j.lower_rad} must be below upper_rad {j.upper_rad}")
        m = j.drive.motor
        if not (j.drive.reduction > 0 and m.no_load_rpm > 0 and m.stall_torque_nm > m.nominal_torque_nm > 0):
            raise DescriptionError(f"joint {j.name}: its drive needs a positive reduction and no-load speed, and a "
                                   f"stall torque above a positive nominal one, got {j.drive}")
    if set(names) - children != {desc.root}:
        raise DescriptionError(f"links not attached by any joint: {sorted(set(names) - children - {desc.root})}")
    joint_names = set(desc.joint_names)
    for follower, leader, _ in desc.coupled_joints:
        for n in (follower, leader):
            if n not in joint_names:
                raise DescriptionError(f"coupling {follower}={leader}: joint {n!r} is not in the table")


def _validate_frames(desc: RobotDescription, names: list[str]) -> None:
    frame_names = {f.name for f in desc.frames}
    for f in desc.frames:
        if f.parent not in names:
            raise DescriptionError(f"frame {f.name}: parent link {f.parent!r} is not in the table")
    for needed in PLACO_FRAMES:
        if needed not in frame_names and needed not in names:
            raise DescriptionError(f"frame {needed!r} is missing: PlaCo's HumanoidRobot needs the frames "
                                   f"{', '.join(PLACO_FRAMES)}")


def _with_range(j: Joint, lower: float, upper: float) -> Joint:
    return Joint(j.name, j.parent, j.child, j.origin_m, j.axis, lower, upper, j.drive)

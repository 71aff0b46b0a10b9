"""Build the MuJoCo model of a NAO, and a floor scene of several, from the same table as the URDF.

One robot is an MjSpec whose root body `torso` carries a free joint. Scenes attach copies under name
prefixes ("r0/", "r1/", ...). Every geom of robot i collides with the floor, the ball and the other
robots (a bit per robot in contype/conaffinity); within a robot, only its two legs collide (explicit contact
pairs, thigh, shin and foot against the other side's), so a foot cannot pass through the other unseen.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from .nao_v5 import (
    FOOT_CENTRE_X_M,
    FOOT_LENGTH_M,
    FOOT_WIDTH_M,
    SOLE_HEIGHT_M,
    RobotDescription,
    nao_v5,
    validate,
)

TIMESTEP_S = 0.002  # physics step [s]; 5 per 100 Hz control tick
FLOOR_BIT = 1  # contype bit of the floor and the ball; robots use bits 1..30
MAX_ROBOTS = 30

# The SPL ball: 100 mm diameter, 44 g (RoboCup SPL rules). Rolling friction decides how far a kick
# carries (0.002 -> about 3.7 m from 2 m/s, 0.005 -> 1.7 m, see WBC notes).
BALL_RADIUS_M = 0.05
BALL_MASS_KG = 0.044
BALL_FRICTION = (0.7, 0.005, 0.002)  # sliding, torsional, rolling


@dataclass(frozen=True)
class ActuatorSettings:
    """Position servos standing in for NAO's joint controllers (values that walked, see WBC notes)."""

    kp_nm_per_rad: float = 150.0
    dampratio: float = 1.0
    armature_kgm2: float = 0.005  # reflected rotor inertia; 0 made the walk fall
    joint_damping_nms: float = 0.05
    # A drag on every joint of 0.05 v^2 + 0.05 v^3 [N m at v rad/s] besides the viscous damping: 7.75 N m at 5 rad/s,
    # so no joint turns faster than about 5.3 rad/s (the leg pitch motors' stall torque is 8.9 N m, their no-load
    # speed 6.6 rad/s). It came in by mistake (MuJoCo 4 reads a joint's damping as linear, quadratic and cubic
    # coefficients, and all three were set to 0.05), and every motion was tuned and every figure measured with it,
    # so it stays until they are retuned on the motors' own limit, the torque-speed line (`actuators`; README,
    # "Motors").
    joint_drag: tuple[float, float] = (0.05, 0.05)  # (quadratic, cubic) coefficients
    foot_friction: float = 1.0


def _add_shapes(body: mujoco.MjsBody, link, prefix_name: str) -> None:
    for i, s in enumerate(link.shapes):
        g = body.add_geom(name=f"{prefix_name}_geom{i}")
        if s.kind == "box":
            g.type = mujoco.mjtGeom.mjGEOM_BOX
            g.size = np.array(s.size_m)
            g.pos = np.array(s.pos_m)
        elif s.kind == "sphere":
            g.type = mujoco.mjtGeom.mjGEOM_SPHERE
            g.size = np.array([s.size_m[0], 0, 0])
            g.pos = np.array(s.pos_m)
        elif s.kind == "capsule":
            g.type = mujoco.mjtGeom.mjGEOM_CAPSULE
            g.size = np.array([s.size_m[0], 0, 0])
            g.fromto = np.array(s.fromto_m)
        else:
            raise ValueError(f"link {link.name}: unknown shape kind {s.kind!r} (box, capsule, sphere)")
        g.mass = 0.0  # masses come from the table's inertials, not from geometry
        g.density = 0.0


def _add_inertial(body: mujoco.MjsBody, link) -> None:
    body.mass = link.mass_kg
    body.ipos = np.array(link.com_m)
    body.inertia = np.array(link.inertia_kgm2())
    body.iquat = np.array([1.0, 0, 0, 0])
    body.explicitinertial = True


def robot_spec(desc: RobotDescription | None = None, act: ActuatorSettings | None = None) -> mujoco.MjSpec:
    """One NAO: bodies, joints, collision geoms, servos, the hip coupling and NAO's sensors."""
    desc = validate(desc) if desc is not None else nao_v5()
    act = act or ActuatorSettings()
    spec = mujoco.MjSpec()
    spec.modelname = "nao_v5"
    spec.compiler.degree = False  # the table is in radians; MjSpec's default unit is degrees
    root = spec.worldbody.add_body(name=desc.root)
    root.add_freejoint(name="root")
    _add_inertial(root, desc.link(desc.root))
    _add_shapes(root, desc.link(desc.root), desc.root)
    bodies = {desc.root: root}
    for j in desc.joints:
        body = bodies[j.parent].add_body(name=j.child, pos=np.array(j.origin_m))
        bodies[j.child] = body
        link = desc.link(j.child)
        _add_inertial(body, link)
        _add_shapes(body, link, link.name)
        jt = body.add_joint(name=j.name, type=mujoco.mjtJoint.mjJNT_HINGE, axis=np.array(j.axis))
        jt.range = np.array([j.lower_rad, j.upper_rad])
        jt.limited = mujoco.mjtLimited.mjLIMITED_TRUE
        jt.armature = act.armature_kgm2
        jt.damping = np.array([act.joint_damping_nms, *act.joint_drag])
    for f in desc.frames:
        bodies[f.parent].add_site(name=f.name, pos=np.array(f.origin_m), size=np.array([0.005, 0, 0]))
    _add_fsr_sites(spec, bodies, desc)
    followers = {f for f, _, _ in desc.coupled_joints}
    for j in desc.joints:
        if j.name in followers:
            continue
        a = spec.add_actuator(name=j.name, target=j.name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        a.set_to_position(kp=act.kp_nm_per_rad, dampratio=act.dampratio)
        a.ctrlrange = np.array([j.lower_rad, j.upper_rad])
        a.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        # The stall torque; nao_wbc.actuators narrows it every tick (torque-speed line, heat).
        a.forcerange = np.array([-1.0, 1.0]) * j.effort_nm
        a.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
    for follower, leader, ratio in desc.coupled_joints:
        eq = spec.add_equality(name=f"{follower}_coupling", type=mujoco.mjtEq.mjEQ_JOINT)
        eq.name1, eq.name2 = follower, leader
        eq.data = np.zeros_like(eq.data)
        eq.data[1] = ratio
        # One motor on the real robot: as stiff as MuJoCo allows (its floor is 2 x timestep), or the
        # two hips drift apart by ~7 mrad under the standing load.
        eq.solref = np.array([2 * TIMESTEP_S, 1.0])
    _add_sensors(spec, desc)
    for g in spec.geoms:
        if g.type == mujoco.mjtGeom.mjGEOM_BOX and g.name.startswith(("LAnkleRoll", "RAnkleRoll")):
            g.friction = np.array([act.foot_friction, 0.005, 0.0001])
    return spec


FSR_NAMES = ("FrontLeft", "FrontRight", "RearLeft", "RearRight")


def _add_fsr_sites(spec, bodies, desc: RobotDescription) -> None:
    """Four pressure zones under each sole, as NAO's four FSRs (a quarter of the sole each)."""
    hx, hy = FOOT_LENGTH_M / 4, FOOT_WIDTH_M / 4
    for side, ankle in (("L", "LAnkleRoll"), ("R", "RAnkleRoll")):
        for name, (sx, sy) in zip(FSR_NAMES, ((1, 1), (1, -1), (-1, 1), (-1, -1)), strict=True):
            pos = np.array([FOOT_CENTRE_X_M + sx * hx, sy * hy, -SOLE_HEIGHT_M])
            bodies[ankle].add_site(name=f"{side}Fsr{name}", pos=pos, type=mujoco.mjtGeom.mjGEOM_BOX,
                                   size=np.array([hx, hy, 0.012]))


def _add_sensors(spec: mujoco.MjSpec, desc: RobotDescription) -> None:
    """NAO's sensors: IMU (gyro, accelerometer, on-board attitude), joint encoders, foot FSRs."""
    for name, kind in (("imu_gyro", mujoco.mjtSensor.mjSENS_GYRO),
                       ("imu_acc", mujoco.mjtSensor.mjSENS_ACCELEROMETER),
                       ("imu_quat", mujoco.mjtSensor.mjSENS_FRAMEQUAT)):
        s = spec.add_sensor(name=name, type=kind, objname="imu", objtype=mujoco.mjtObj.mjOBJ_SITE)
        s.objtype = mujoco.mjtObj.mjOBJ_SITE
    for j in desc.joints:
        spec.add_sensor(name=f"enc_{j.name}", type=mujoco.mjtSensor.mjSENS_JOINTPOS, objname=j.name,
                        objtype=mujoco.mjtObj.mjOBJ_JOINT)
    for side in "LR":
        for name in FSR_NAMES:
            spec.add_sensor(name=f"{side}Fsr{name}", type=mujoco.mjtSensor.mjSENS_TOUCH,
                            objname=f"{side}Fsr{name}", objtype=mujoco.mjtObj.mjOBJ_SITE)


def robot_prefix(i: int) -> str:
    """Name prefix of robot i in a scene."""
    return f"r{i}/"


def _set_collision_bits(spec: mujoco.MjSpec, prefix: str, bit: int) -> None:
    all_bits = (1 << (MAX_ROBOTS + 1)) - 1
    for g in spec.geoms:
        if g.name.startswith(prefix):
            g.contype = 1 << bit
            g.conaffinity = all_bits & ~(1 << bit)


LEG_LINKS = ("Thigh", "Tibia", "AnkleRoll")  # the links whose shapes collide with the other leg's


def _add_leg_pairs(spec: mujoco.MjSpec, prefix: str) -> None:
    """Contacts between robot `prefix`'s left and right legs (its own geoms otherwise never collide)."""
    for left in LEG_LINKS:
        for right in LEG_LINKS:
            spec.add_pair(name=f"{prefix}L{left}_R{right}", geomname1=f"{prefix}L{left}_geom0",
                          geomname2=f"{prefix}R{right}_geom0", condim=3)


def floor_scene(n_robots: int, spacing_m: float = 1.5, balls: int = 0,
                act: ActuatorSettings | None = None) -> mujoco.MjSpec:
    """A flat floor with n NAOs in a row along y (facing +x), `spacing_m` apart, and `balls` balls
    named ball0, ball1, ... (callers place them through their free joints)."""
    if not 1 <= n_robots <= MAX_ROBOTS:
        raise ValueError(f"n_robots must be in 1..{MAX_ROBOTS}, got {n_robots}")
    spec = mujoco.MjSpec()
    spec.modelname = "nao_floor"
    spec.compiler.degree = False
    spec.option.timestep = TIMESTEP_S
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_PYRAMIDAL
    floor = spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE,
                                    size=np.array([0, 0, 0.05]))
    floor.contype, floor.conaffinity = FLOOR_BIT, FLOOR_BIT
    floor.friction = np.array([1.0, 0.005, 0.0001])
    spec.worldbody.add_light(pos=np.array([0, 0, 4.0]), dir=np.array([0, 0, -1.0]))
    for i in range(n_robots):
        frame = spec.worldbody.add_frame(pos=np.array([0.0, (i - (n_robots - 1) / 2) * spacing_m, 0.0]))
        frame.attach_body(robot_spec(act=act).body("torso"), robot_prefix(i), "")
        _set_collision_bits(spec, robot_prefix(i), i + 1)
        _add_leg_pairs(spec, robot_prefix(i))
    for k in range(balls):
        add_ball(spec, f"ball{k}", (-1.0 - 0.3 * k, 0.0))
    return spec


def add_ball(spec: mujoco.MjSpec, name: str = "ball", pos_m=(0.2, 0.0)) -> None:
    """The SPL ball as a free body; rolling friction needs condim 6."""
    body = spec.worldbody.add_body(name=name, pos=np.array([pos_m[0], pos_m[1], BALL_RADIUS_M]))
    body.add_freejoint(name=name)
    g = body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_SPHERE, size=np.array([BALL_RADIUS_M, 0, 0]))
    g.mass = BALL_MASS_KG
    g.condim = 6
    g.friction = np.array(BALL_FRICTION)
    g.contype, g.conaffinity = FLOOR_BIT, FLOOR_BIT  # robots have the floor bit in conaffinity
    g.rgba = np.array([1.0, 1.0, 1.0, 1.0])

"""Physics facts about the NAO V5 model: the URDF (Pinocchio) and the MuJoCo model agree with each other
and with the parameter table in nao_wbc.nao_v5, the scene simulates cleanly, and validate() names what
is wrong in a broken table. Every number below comes from the package, except the tolerances."""

from __future__ import annotations

import dataclasses
import math
import tempfile
import threading

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from nao_wbc import nao_v5 as table
from nao_wbc.controller import WholeBodyController
from nao_wbc.mujoco_model import FSR_NAMES, ActuatorSettings, floor_scene, robot_prefix, robot_spec
from nao_wbc.nao_v5 import PLACO_FRAMES, PLACO_MEASURED_FRAMES, DescriptionError, nao_v5, validate
from nao_wbc.urdf import SHIPPED_URDF, to_urdf, urdf_file

N_CONFIGS = 20
SEED = 20240605
SOLES = ("l_sole", "r_sole")

# Straight legs: torso origin above the sole plane [m], from the table.
STANDING_Z_M = table.HIP_OFFSET_Z_M + table.THIGH_LENGTH_M + table.TIBIA_LENGTH_M + table.SOLE_HEIGHT_M


@pytest.fixture(scope="module")
def desc() -> table.RobotDescription:
    return nao_v5()


@pytest.fixture(scope="module")
def pin_model() -> pin.Model:
    return pin.buildModelFromUrdf(str(urdf_file()), pin.JointModelFreeFlyer())


@pytest.fixture(scope="module")
def mj_model() -> mujoco.MjModel:
    return robot_spec().compile()


def _leader_of(desc: table.RobotDescription) -> dict[str, tuple[str, float]]:
    return {follower: (leader, ratio) for follower, leader, ratio in desc.coupled_joints}


def _random_config(rng: np.random.Generator, desc: table.RobotDescription):
    """A random free-base pose (position, unit quaternion w-x-y-z) and in-range joint angles by name,
    with each coupled follower set from its leader."""
    pos = rng.uniform(-1.0, 1.0, 3)
    quat_wxyz = rng.normal(size=4)
    quat_wxyz /= np.linalg.norm(quat_wxyz)
    angles = {j.name: rng.uniform(j.lower_rad, j.upper_rad) for j in desc.joints}
    for follower, (leader, ratio) in _leader_of(desc).items():
        angles[follower] = ratio * angles[leader]
    return pos, quat_wxyz, angles


# a. mass -------------------------------------------------------------------------------------------

def test_total_mass_pinocchio_matches_mujoco_and_published(pin_model, mj_model):
    m_pin = pin.computeTotalMass(pin_model)
    m_mj = float(np.sum(mj_model.body_mass))
    assert m_pin == pytest.approx(m_mj, abs=1e-9)
    assert m_pin == pytest.approx(table.TOTAL_MASS_KG, rel=0.01)
    assert m_mj == pytest.approx(table.TOTAL_MASS_KG, rel=0.01)


# b. kinematics and centre of mass ------------------------------------------------------------------

def test_random_configs_com_and_soles_agree(desc, pin_model, mj_model):
    pin_data = pin_model.createData()
    mj_data = mujoco.MjData(mj_model)
    torso_id = mj_model.body(desc.root).id
    root_adr = mj_model.jnt_qposadr[mj_model.joint("root").id]
    pin_fids = {s: pin_model.getFrameId(s) for s in SOLES}
    for s, fid in pin_fids.items():
        assert fid < len(pin_model.frames), f"pinocchio has no frame {s}"
    rng = np.random.default_rng(SEED)
    for k in range(N_CONFIGS):
        pos, quat_wxyz, angles = _random_config(rng, desc)
        # Pinocchio: [x y z qx qy qz qw, joints...]
        q_pin = pin.neutral(pin_model)
        q_pin[:3] = pos
        q_pin[3:7] = [*quat_wxyz[1:], quat_wxyz[0]]
        # MuJoCo: [x y z qw qx qy qz, joints...]
        mj_data.qpos[:] = mj_model.qpos0
        mj_data.qpos[root_adr:root_adr + 3] = pos
        mj_data.qpos[root_adr + 3:root_adr + 7] = quat_wxyz
        for name, a in angles.items():
            q_pin[pin_model.joints[pin_model.getJointId(name)].idx_q] = a
            mj_data.qpos[mj_model.jnt_qposadr[mj_model.joint(name).id]] = a

        com_pin = pin.centerOfMass(pin_model, pin_data, q_pin)
        pin.forwardKinematics(pin_model, pin_data, q_pin)
        pin.updateFramePlacements(pin_model, pin_data)
        mujoco.mj_kinematics(mj_model, mj_data)
        mujoco.mj_comPos(mj_model, mj_data)

        np.testing.assert_allclose(mj_data.subtree_com[torso_id], com_pin, rtol=0, atol=1e-6,
                                   err_msg=f"config {k}: whole-body CoM")
        for s, fid in pin_fids.items():
            site = mj_model.site(s).id
            oMf = pin_data.oMf[fid]
            np.testing.assert_allclose(mj_data.site_xpos[site], oMf.translation, rtol=0, atol=1e-6,
                                       err_msg=f"config {k}: {s} position")
            np.testing.assert_allclose(mj_data.site_xmat[site].reshape(3, 3), oMf.rotation, rtol=0,
                                       atol=1e-6, err_msg=f"config {k}: {s} rotation")


# c. shipped URDF -----------------------------------------------------------------------------------

def test_shipped_urdf_is_generated_from_table(desc):
    assert SHIPPED_URDF.read_text() == to_urdf(desc), (
        f"{SHIPPED_URDF} differs from the table; regenerate it with `python -m nao_wbc.urdf`")


def test_urdf_file_written_by_many_at_once(monkeypatch, tmp_path):
    """Processes starting at once (evaluation workers, a user's two trials) each write the cached URDF: none may
    find its temp file renamed away by another."""
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    gate, errors, paths = threading.Barrier(8), [], []

    def write() -> None:
        gate.wait()
        try:
            paths.append(urdf_file())
        except OSError as e:
            errors.append(e)

    for _ in range(10):  # a fresh cache each round: every thread finds no file and writes it
        for old in tmp_path.glob("nao_soccer_urdf_*/*"):
            old.unlink()
        threads = [threading.Thread(target=write) for _ in range(8)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    assert not errors
    assert {p.read_text() for p in paths} == {to_urdf(nao_v5())}


@pytest.mark.parametrize("drag", [ActuatorSettings().joint_drag, (0.0, 0.0)], ids=["as-shipped", "viscous-only"])
def test_joint_damping_is_the_stated_polynomial(drag):
    """Each joint resists its speed v with exactly ActuatorSettings' viscous damping and drag (MuJoCo reads a joint's
    damping as polynomial coefficients: a hidden drag held every joint under 5.3 rad/s once before)."""
    act = ActuatorSettings(joint_drag=drag)
    model = robot_spec(act=act).compile()
    data = mujoco.MjData(model)
    knee = model.joint("LKneePitch").dofadr[0]
    for v in (1.0, 5.0, -5.0):
        data.qvel[:] = 0.0
        data.qvel[knee] = v
        mujoco.mj_forward(model, data)
        stated = act.joint_damping_nms * v + math.copysign(drag[0] * v**2 + drag[1] * abs(v) ** 3, v)
        assert data.qfrc_damper[knee] == pytest.approx(-stated, rel=1e-9)


def test_urdf_has_the_frames_placo_looks_for(pin_model):
    for name in PLACO_FRAMES + PLACO_MEASURED_FRAMES:
        assert pin_model.existFrame(name), f"the URDF has no frame {name!r}"
    data = pin_model.createData()
    pin.framesForwardKinematics(pin_model, data, pin.neutral(pin_model))
    trunk_to_hip = data.oMf[pin_model.getFrameId("left_hip_yaw")].translation - \
        data.oMf[pin_model.getFrameId("trunk")].translation
    np.testing.assert_allclose(trunk_to_hip, [0.0, table.HIP_OFFSET_Y_M, -table.HIP_OFFSET_Z_M], atol=1e-12)


def test_loading_the_controller_prints_nothing(capfd):
    """PlaCo warns on stderr (from C++) for each group of frames it cannot find; a user took that for errors."""
    WholeBodyController()
    out, err = capfd.readouterr()
    assert out == "" and err == "", f"stdout {out!r}, stderr {err!r}"


# d. a scene simulates cleanly ----------------------------------------------------------------------

def _stand(model: mujoco.MjModel, data: mujoco.MjData, n_robots: int) -> None:
    """Straight legs, soles on the floor: lift each robot's root to the standing height."""
    mujoco.mj_resetData(model, data)
    for i in range(n_robots):
        adr = model.jnt_qposadr[model.joint(f"{robot_prefix(i)}root").id]
        data.qpos[adr + 2] = STANDING_Z_M


def test_two_robots_and_ball_run_one_second_without_warnings(desc):
    n_robots = 2
    model = floor_scene(n_robots, balls=1).compile()
    data = mujoco.MjData(model)
    free = [model.joint(i).name for i in range(model.njnt) if model.jnt_type[i] == mujoco.mjtJoint.mjJNT_FREE]
    assert len(free) == n_robots + 1, f"expected {n_robots} robots and a ball, free joints: {free}"
    _stand(model, data, n_robots)
    mujoco.mj_forward(model, data)
    for i in range(n_robots):  # the soles start on the floor
        for s in SOLES:
            assert data.site_xpos[model.site(f"{robot_prefix(i)}{s}").id][2] == pytest.approx(0.0, abs=1e-9)
    lo, hi = model.actuator_ctrlrange[:, 0], model.actuator_ctrlrange[:, 1]
    assert model.nu == n_robots * len(desc.motor_names)
    rng = np.random.default_rng(SEED)
    n_steps = round(1.0 / model.opt.timestep)
    for step in range(n_steps):
        if step % 10 == 0:
            data.ctrl[:] = rng.uniform(lo, hi)
        mujoco.mj_step(model, data)
    assert data.time == pytest.approx(1.0)
    warnings = {mujoco.mjtWarning(i).name: data.warning[i].number for i in range(len(data.warning))}
    assert all(n == 0 for n in warnings.values()), warnings
    assert np.all(np.isfinite(data.qpos))


# e. validate() names what is wrong -----------------------------------------------------------------

def test_validate_accepts_the_table(desc):
    assert validate(desc) is desc


def test_validate_missing_placo_frame(desc):
    broken = dataclasses.replace(desc, frames=tuple(f for f in desc.frames if f.name != "left_foot"))
    with pytest.raises(DescriptionError, match="left_foot"):
        validate(broken)


def _replace_link(desc, name, **changes):
    assert name in {lk.name for lk in desc.links}
    return dataclasses.replace(desc, links=tuple(
        dataclasses.replace(lk, **changes) if lk.name == name else lk for lk in desc.links))


def _replace_joint(desc, name, **changes):
    assert name in desc.joint_names
    return dataclasses.replace(desc, joints=tuple(
        dataclasses.replace(j, **changes) if j.name == name else j for j in desc.joints))


@pytest.mark.parametrize("link", ["LThigh", "Head"])
def test_validate_negative_mass_names_link(desc, link):
    with pytest.raises(DescriptionError, match=link):
        validate(_replace_link(desc, link, mass_kg=-desc.link(link).mass_kg))


@pytest.mark.parametrize("joint", ["LKneePitch", "RShoulderRoll"])
@pytest.mark.parametrize("swap", [False, True], ids=["equal", "swapped"])
def test_validate_empty_range_names_joint(desc, joint, swap):
    j = next(j for j in desc.joints if j.name == joint)
    lower, upper = (j.upper_rad, j.lower_rad) if swap else (j.upper_rad, j.upper_rad)
    with pytest.raises(DescriptionError, match=joint):
        validate(_replace_joint(desc, joint, lower_rad=lower, upper_rad=upper))


@pytest.mark.parametrize("joint", ["RHipPitch", "LHipYawPitch"])
def test_validate_non_unit_axis_names_joint(desc, joint):
    j = next(j for j in desc.joints if j.name == joint)
    with pytest.raises(DescriptionError, match=joint):
        validate(_replace_joint(desc, joint, axis=tuple(2.0 * a for a in j.axis)))


# f. hip coupling -----------------------------------------------------------------------------------

# With MuJoCo's default solref (0.02 s) a standing robot's load pulled RHipYawPitch 7.4e-3 rad off its
# leader; the model now uses solref = (2 x timestep, 1), the stiffest MuJoCo allows.
@pytest.mark.parametrize("setting", ["floating", "standing"])
def test_hip_coupling_follower_tracks_leader(desc, setting):
    (follower, leader, ratio), = desc.coupled_joints
    if setting == "floating":  # one robot, no floor: the coupling carries only the leg's inertia
        model, p = robot_spec().compile(), ""
        data = mujoco.MjData(model)
    else:  # on the floor, straight legs, soles down: the coupling carries the right leg's load
        model, p = floor_scene(1).compile(), robot_prefix(0)
        data = mujoco.MjData(model)
        _stand(model, data, 1)
    with pytest.raises(KeyError):
        model.actuator(f"{p}{follower}")  # the follower has no motor of its own
    data.ctrl[model.actuator(f"{p}{leader}").id] = -0.3
    for _ in range(200):
        mujoco.mj_step(model, data)
    q_leader = data.qpos[model.jnt_qposadr[model.joint(f"{p}{leader}").id]]
    q_follower = data.qpos[model.jnt_qposadr[model.joint(f"{p}{follower}").id]]
    assert q_leader == pytest.approx(-0.3, abs=0.05)  # the servo moved the hip
    assert q_follower == pytest.approx(ratio * q_leader, abs=1e-3)


# g. sensors ----------------------------------------------------------------------------------------

def test_robot_sensors_exist(desc, mj_model):
    def sensor(name):
        try:
            return mj_model.sensor(name)
        except KeyError:
            pytest.fail(f"no sensor {name!r}")

    imu = mj_model.site("imu").id
    for name, kind in (("imu_gyro", mujoco.mjtSensor.mjSENS_GYRO),
                       ("imu_acc", mujoco.mjtSensor.mjSENS_ACCELEROMETER),
                       ("imu_quat", mujoco.mjtSensor.mjSENS_FRAMEQUAT)):
        s = sensor(name)
        assert s.type[0] == kind, name
        assert s.objtype[0] == mujoco.mjtObj.mjOBJ_SITE and s.objid[0] == imu, name
    for j in desc.joints:
        s = sensor(f"enc_{j.name}")
        assert s.type[0] == mujoco.mjtSensor.mjSENS_JOINTPOS
        assert s.objid[0] == mj_model.joint(j.name).id
    fsr = [f"{side}Fsr{n}" for side in "LR" for n in FSR_NAMES]
    assert len(set(fsr)) == 8
    for name in fsr:
        assert sensor(name).type[0] == mujoco.mjtSensor.mjSENS_TOUCH
    touch = [mj_model.sensor(i).name for i in range(mj_model.nsensor)
             if mj_model.sensor_type[i] == mujoco.mjtSensor.mjSENS_TOUCH]
    assert sorted(touch) == sorted(fsr)

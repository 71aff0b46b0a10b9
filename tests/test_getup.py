"""Getting up: a fallen robot gets up by itself, from the front, the back and the side, tried again after a
failed try, and the referee stands in only after `GETUP_TRIES` failed tries.

Stated bounds: a get-up ends standing (torso tilt under `STAND_TILT_RAD`, both feet loaded); from the squat on
(`GetUp.rising`) the tilt stays under RISE_TILT_BOUND_RAD; SETTLE_S after the walk took over, the centre of
pressure is inside the loaded soles' hull by at least COP_MARGIN_M (73-80 mm measured; the back get-up rocks
for up to 0.35 s after it). The rise is dynamic: it
comes into the squat with the torso pitched up to 48 deg, not the 30 deg it was designed for, and through the
rise and the check the centre of pressure rides a sole's edge (margin under 1 mm).
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

from nao_wbc.balance import LOADED_FOOT_N, foot_contact_forces, measure_balance
from nao_wbc.catch_step import CatchSettings
from nao_wbc.controller import CONTROL_DT_S, SensorReading
from nao_wbc.getup import (
    COOL_MAX_S,
    COOL_RISE,
    FALLEN_ROLL_SIN,
    FRONT,
    RELAX_S,
    RISE,
    SQUAT,
    STAND_TILT_RAD,
    STILL_S,
    GetUp,
    Lying,
    lying_of,
    motion_targets,
)
from nao_wbc.mujoco_model import floor_scene
from nao_wbc.nao_v5 import nao_v5
from nao_wbc.planar import min_jerk
from nao_wbc.primitives import Command, Primitive
from nao_wbc.squad import GETUP_TRIES, Squad

RISE_TILT_BOUND_RAD = 1.0  # measured 0.49-0.83
COP_MARGIN_M = 0.005
SETTLE_S = 0.5
SOLE_LEVEL_DEG = 2.0  # the designed squat and rise keep the soles flat within this
GETUP_WITHIN_S = 16.0  # a fall, lying still, one try (front or back) and the check, with room for a second try


def _quat(R: np.ndarray) -> np.ndarray:
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, R.flatten())
    return q


def _ry(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _rx(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def test_the_robot_knows_how_it_lies_from_its_imu():
    assert lying_of(_quat(_ry(math.pi / 2))) is Lying.FRONT  # pitched forward onto its chest
    assert lying_of(_quat(_ry(-math.pi / 2))) is Lying.BACK
    assert lying_of(_quat(_rx(math.pi / 2) @ _ry(math.pi / 2))) is Lying.SIDE
    assert lying_of(_quat(np.eye(3))) is Lying.SIDE  # upright is neither: nothing to choose by
    on_a_shoulder = _ry(math.pi / 2) @ _rz(math.radians(25.0))  # on its chest, rolled 25 deg onto a shoulder
    assert lying_of(_quat(on_a_shoulder)) is Lying.FRONT
    assert lying_of(_quat(on_a_shoulder), FALLEN_ROLL_SIN) is Lying.SIDE
    assert lying_of(_quat(_ry(math.pi / 2) @ _rz(math.radians(-5.0))), FALLEN_ROLL_SIN) is Lying.FRONT


def test_keyframes_mirror_the_right_side_and_end_in_the_stand_pose():
    desc = nao_v5()
    stand = np.linspace(-0.5, 0.5, len(desc.motor_names))
    frames = motion_targets(FRONT, stand, desc.motor_names)
    assert len(frames) == len(FRONT) + 1
    np.testing.assert_array_equal(frames[-1][1], stand)
    first = dict(zip(desc.motor_names, frames[0][1], strict=True))
    assert first["LShoulderRoll"] == pytest.approx(math.radians(76.0))
    assert first["RShoulderRoll"] == pytest.approx(-first["LShoulderRoll"])  # rolls turn the other way
    assert first["RShoulderPitch"] == pytest.approx(first["LShoulderPitch"])  # pitches do not
    assert first["HeadYaw"] == stand[desc.motor_names.index("HeadYaw")]  # not named: the stand pose
    assert min_jerk(0.0) == 0.0 and min_jerk(1.0) == 1.0 and min_jerk(0.5) == pytest.approx(0.5)


def _soles_flat_com_over_them(targets: np.ndarray) -> tuple[float, float]:
    """For a keyframe's joint targets: pitch the torso so the left sole lies flat, then return the worst sole's
    tilt from flat [deg] and the CoM's distance from the soles' centre along the heading [m]."""
    desc = nao_v5()
    model = floor_scene(1).compile()
    data = mujoco.MjData(model)
    by_name = dict(zip(desc.motor_names, targets, strict=True))
    by_name["RHipYawPitch"] = by_name["LHipYawPitch"]  # one motor drives both
    for name, value in by_name.items():
        data.qpos[model.jnt_qposadr[model.joint(f"r0/{name}").id]] = value
    data.qpos[3:7] = [1.0, 0.0, 0.0, 0.0]
    mujoco.mj_kinematics(model, data)
    torso = model.body("r0/torso").id
    feet = [model.geom(f"r0/{s}AnkleRoll_geom0").id for s in "LR"]
    sole_z = data.xmat[torso].reshape(3, 3).T @ data.geom_xmat[feet[0]].reshape(3, 3)[:, 2]
    pitch = math.atan2(-sole_z[0], sole_z[2])  # turns the left sole's normal upright in the sagittal plane
    data.qpos[3:7] = _quat(_ry(pitch))
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    tilt = max(math.degrees(math.acos(min(1.0, data.geom_xmat[g].reshape(3, 3)[2, 2]))) for g in feet)
    centre = np.mean([data.geom_xpos[g][:2] for g in feet], axis=0)
    return tilt, float(data.subtree_com[torso][0] - centre[0])


@pytest.mark.parametrize("index", range(len(RISE) + 1))
def test_the_squat_and_the_rise_keep_the_soles_flat_and_the_com_over_them(index):
    desc = nao_v5()
    frames = (SQUAT, *RISE)
    stand = np.zeros(len(desc.motor_names))
    targets = motion_targets(frames, stand, desc.motor_names)[index][1]
    tilt_deg, com_ahead_m = _soles_flat_com_over_them(targets)
    assert tilt_deg < SOLE_LEVEL_DEG
    assert abs(com_ahead_m) < 0.02  # the sole is 0.16 m long: well inside


# Two real falls from the push trial (`--primitive walk --push-n 5`), each as the robot lay still: on its chest,
# rolled onto its left (right) shoulder by 30 (33) deg, the other arm and the legs propping it. The front motion
# got up from neither; the tip, then the motion for how it then lay, from both.
ROLLED_FALLS = {
    "onto the left shoulder": ((0.08, -0.448, 0.723, -0.146, -0.506), dict(
        HeadPitch=-0.6, LHipYawPitch=0.7, LHipRoll=-0.3, LHipPitch=-12.0, LKneePitch=60.8, LAnklePitch=-51.3,
        LAnkleRoll=-0.4, RHipYawPitch=0.7, RHipRoll=-2.3, RHipPitch=-46.0, RKneePitch=62.2, RAnklePitch=-8.3,
        RAnkleRoll=-12.4, LShoulderPitch=98.7, LShoulderRoll=3.2, LElbowYaw=-68.3, LElbowRoll=-25.2,
        RShoulderPitch=88.5, RShoulderRoll=-6.6, RElbowYaw=68.7, RElbowRoll=25.9)),
    "onto the right shoulder": ((0.087, 0.543, 0.696, 0.265, -0.388), dict(
        HeadPitch=0.2, LHipYawPitch=0.1, LHipRoll=-0.8, LHipPitch=-32.3, LKneePitch=67.4, LAnklePitch=-37.2,
        RHipYawPitch=0.1, RHipRoll=-0.1, RHipPitch=-29.0, RKneePitch=69.2, RAnklePitch=-36.7, RAnkleRoll=0.1,
        LShoulderPitch=49.0, LShoulderRoll=9.5, LElbowYaw=-69.3, LElbowRoll=-25.3, LWristYaw=-0.1,
        RShoulderPitch=96.4, RShoulderRoll=-1.3, RElbowYaw=68.4, RElbowRoll=25.4)),
}


def _lay(squad: Squad, i: int, xyz_m, quat, angles_deg: dict) -> None:
    """Robot i lying still at xyz_m [m] (its torso), turned by quat, its joints at angles_deg [deg]; fallen."""
    nao = squad.robots[i]
    squad.data.qpos[nao.root_qpos] = [*xyz_m, *(np.array(quat) / np.linalg.norm(quat))]
    squad.data.qvel[nao.root_dof] = 0.0
    for name, qpos in zip(nao.desc.joint_names, nao.joint_qpos, strict=True):
        squad.data.qpos[qpos] = math.radians(angles_deg.get(name, 0.0))
    mujoco.mj_forward(squad.model, squad.data)
    squad.records[i].down = True
    squad.getups[i].start(nao.joint_positions())


@pytest.mark.parametrize("fall", ROLLED_FALLS, ids=list(ROLLED_FALLS))
def test_a_robot_on_its_chest_rolled_onto_a_shoulder_gets_up_at_the_first_try(fall):
    (height_m, *quat), angles_deg = ROLLED_FALLS[fall]
    squad = Squad(1)
    _lay(squad, 0, (0.0, 0.0, height_m), quat, angles_deg)
    while squad.records[0].down and squad.time_s < GETUP_WITHIN_S:
        squad.tick()
    rec = squad.records[0]
    assert rec.getups == 1 and rec.failed_getups == 0
    assert list(rec.getup_times_s) == ["side"]  # it started as if on its side


def _fall(push_ns: tuple[float, float]) -> Squad:
    """A stand pushed over. No stand holds 9 N s; without its catch step it falls the way it was pushed (with
    it, a step turned a fall forward into one onto the side)."""
    squad = Squad(1)
    squad.controllers[0].catch_settings = CatchSettings(trigger_m=math.inf)
    for _ in range(30):
        squad.tick()
    squad.push(0, push_ns)
    return squad


def _run_until_walking(squad: Squad, seconds: float, check=None) -> None:
    rec = squad.records[0]
    while squad.time_s < seconds and not (rec.falls and not rec.down):
        squad.tick()
        if check is not None:
            check(squad)
        assert np.isfinite(squad.data.qpos).all()


@pytest.mark.parametrize("push_ns, lying", [((9.0, 0.0), "front"), ((-9.0, 0.0), "back"), ((0.0, 9.0), None)],
                         ids=["forward", "backward", "sideways"])
def test_a_fallen_robot_gets_up_by_itself_and_stands_within_bounds(push_ns, lying):
    squad = _fall(push_ns)
    worst_tilt = [0.0]

    def check(sq: Squad) -> None:
        if sq.records[0].down and sq.getups[0].rising and _soles_carry_all(sq):
            worst_tilt[0] = max(worst_tilt[0], sq.robots[0].tilt_rad())

    _run_until_walking(squad, GETUP_WITHIN_S, check)
    rec = squad.records[0]
    assert rec.falls == 1 and rec.getups == 1 and rec.placements == 0
    if lying is not None:
        assert list(rec.getup_times_s) == [lying]
    assert squad.robots[0].tilt_rad() < STAND_TILT_RAD and worst_tilt[0] < RISE_TILT_BOUND_RAD
    for _ in range(round(SETTLE_S / CONTROL_DT_S)):
        squad.tick()
    assert measure_balance(squad.robots[0]).cop_margin_m >= COP_MARGIN_M
    squad.set_command(0, Command(Primitive.WALK))  # and the walk takes over
    x0 = squad.robots[0].position_xy()
    for _ in range(300):
        squad.tick()
    assert squad.records[0].falls == 1
    heading = squad.robots[0].yaw_rad()
    assert (squad.robots[0].position_xy() - x0) @ [math.cos(heading), math.sin(heading)] > 0.3


@pytest.mark.parametrize("push_ns", [(9.0, 0.0), (-9.0, 0.0)], ids=["forward", "backward"])
def test_a_robot_with_warm_motors_waits_for_them_to_cool_and_gets_up_at_the_first_try(push_ns):
    squad = _fall(push_ns)
    motors = squad.robots[0].motors
    motors.winding_rise[:], motors.body_rise[:] = 0.3, 0.55  # as after minutes of walking and falls
    _run_until_walking(squad, GETUP_WITHIN_S)
    rec = squad.records[0]
    assert rec.getups == 1 and rec.failed_getups == 0


def _soles_carry_all(squad: Squad) -> bool:
    per_foot, _, total = foot_contact_forces(squad.robots[0])
    return min(per_foot.values()) > LOADED_FOOT_N and sum(per_foot.values()) > total - 1e-6


def test_a_robot_that_cannot_get_up_tries_again_then_the_referee_stands_it_up():
    squad = _fall((9.0, 0.0))
    while not squad.records[0].down:
        squad.tick()
    squad.model.actuator_forcerange[:] *= 0.1  # its motors give out: no try can succeed (on ice, one did)
    _run_until_walking(squad, 60.0)
    rec = squad.records[0]
    assert rec.getups == 0 and rec.failed_getups == GETUP_TRIES and rec.placements == 1
    assert not rec.down and squad.robots[0].tilt_rad() < 0.1


def test_the_getup_holds_still_until_the_robot_lies_still_then_lets_go():
    desc = nao_v5()
    getup = GetUp(np.zeros(len(desc.motor_names)), desc.motor_names)
    as_it_fell = np.full(len(desc.motor_names), 0.1)
    getup.start(as_it_fell)
    rolling = SensorReading(_quat(_ry(math.pi / 2)), np.array([0.0, 2.0, 0.0]), 0.0, 0.0)
    for _ in range(10):
        np.testing.assert_array_equal(getup.step(rolling, as_it_fell), as_it_fell)  # still rolling: hold the joints
    assert getup.phase.value == "lying"
    still = SensorReading(_quat(_ry(math.pi / 2)), np.zeros(3), 0.0, 0.0)
    lying_now = np.full(len(desc.motor_names), 0.3)  # pressed into the floor, the joints are not where they fell
    for _ in range(round(STILL_S / CONTROL_DT_S) - 1):
        np.testing.assert_array_equal(getup.step(still, lying_now), as_it_fell)
    for _ in range(round(RELAX_S / CONTROL_DT_S) - 1):  # lying still: the servos let go, where the joints are
        np.testing.assert_array_equal(getup.step(still, lying_now), lying_now)
    assert getup.phase.value == "lying"
    getup.step(still, lying_now)
    assert getup.phase.value == "moving" and getup.lying is Lying.FRONT


def test_a_warm_robot_lies_on_while_its_motors_cool_at_most_cool_max_s():
    desc = nao_v5()
    n = len(desc.motor_names)
    still = SensorReading(_quat(_ry(math.pi / 2)), np.zeros(3), 0.0, 0.0)
    lying = np.zeros(n)

    def ticks_to_move(temperature_rise) -> int:
        getup = GetUp(np.zeros(n), desc.motor_names)
        getup.start(lying)
        for k in range(1, 1000):
            getup.step(still, lying, temperature_rise() if callable(temperature_rise) else temperature_rise)
            if getup.phase.value == "moving":
                return k
        raise AssertionError("never moved")

    cool = ticks_to_move(np.full(n, COOL_RISE - 0.01))
    assert cool == ticks_to_move(None)  # no temperatures: no wait
    assert ticks_to_move(np.full(n, COOL_RISE)) == cool + round(COOL_MAX_S / CONTROL_DT_S)  # stays warm: the most
    cooling = iter(np.linspace(1.0, 0.5, 1000))  # one joint cools, in 0.5 s below COOL_RISE
    hot_knee = lambda: np.where(np.arange(n) == 3, next(cooling), 0.0)  # noqa: E731
    assert cool < ticks_to_move(hot_knee) < cool + round(COOL_MAX_S / CONTROL_DT_S)


def _physics_squad(team_size: int = 1) -> tuple[Squad, object]:
    from envs.physics import PhysicsWorld

    world = PhysicsWorld(team_size=team_size)
    return world.squad, world.field


def _until_all_stand(squad: Squad, seconds: float) -> None:
    end = squad.time_s + seconds
    while squad.time_s < end and (not all(r.falls for r in squad.records) or any(r.down for r in squad.records)):
        squad.tick()
        assert np.isfinite(squad.data.qpos).all() and np.isfinite(squad.data.qvel).all()


def test_a_robot_that_falls_into_the_goal_net_gets_up_or_is_placed_clear():
    squad, field = _physics_squad()
    net_x = field.half_length_m + field.goal_depth_m
    squad.stand_robot(0, net_x - 0.4, 0.0, 0.0)  # falls forward with its head and arms against the net
    squad.stand_robot(1, -2.0, 0.0, 0.0)
    squad.records[1].falls = 1  # robot 1 only stands by
    for _ in range(20):
        squad.tick()
    squad.push(0, (9.0, 0.0))
    _until_all_stand(squad, 3 * GETUP_WITHIN_S)
    rec = squad.records[0]
    assert rec.falls >= 1 and not rec.down and rec.getups + rec.placements >= 1
    assert squad.robots[0].position_xy()[0] < net_x  # in front of the net's back, not through it


# A real fall from `bench/crowd.py --seed 0`: knocked over in a scrum at the touch line, on its side with its head
# against the board, 0.18 m from it (the torso). The tip left it there, on its side, every time (the referee stood it
# up after three tries); rolled on after the tip it stands.
ON_THE_SIDE_AT_THE_BOARD = ((0.18, 0.117, 0.746, 0.6, 0.183, 0.225), dict(
    LHipYawPitch=0.2, LHipRoll=5.7, LHipPitch=-30.8, LKneePitch=67.9, LAnklePitch=-37.1, LAnkleRoll=6.8,
    RHipYawPitch=0.2, RHipRoll=9.4, RHipPitch=-31.1, RKneePitch=68.3, RAnklePitch=-37.6, RAnkleRoll=7.1,
    LShoulderPitch=88.9, LShoulderRoll=6.4, LElbowYaw=-68.7, LElbowRoll=-25.8, RShoulderPitch=89.0,
    RShoulderRoll=9.9, RElbowYaw=68.9, RElbowRoll=25.7))


def test_a_robot_on_its_side_with_its_head_against_the_board_gets_up_at_the_first_try():
    squad, field = _physics_squad()
    squad.stand_robot(1, -1.0, 0.0, 0.0)
    squad.records[1].falls = 1  # robot 1 only stands by
    (gap_m, height_m, *quat), angles_deg = ON_THE_SIDE_AT_THE_BOARD
    _lay(squad, 0, (0.0, -(field.half_width_m + field.border_strip_m) + gap_m, height_m), quat, angles_deg)
    _until_all_stand(squad, GETUP_WITHIN_S)
    rec = squad.records[0]
    assert rec.getups == 1 and rec.failed_getups == 0 and rec.placements == 0


def test_a_robot_that_falls_onto_another_gets_up_or_is_placed_clear():
    squad, _ = _physics_squad()
    squad.stand_robot(0, 0.0, 0.0, 0.0)
    squad.stand_robot(1, 0.3, 0.0, math.pi)  # face to face, a step apart
    for _ in range(20):
        squad.tick()
    squad.push(0, (12.0, 0.0))  # robot 0 falls onto robot 1 (which may go down too)
    for _ in range(100):
        squad.tick()
    assert squad.records[0].falls == 1
    _until_all_stand(squad, 3 * GETUP_WITHIN_S)
    assert not any(r.down for r in squad.records)
    gaps = np.linalg.norm(squad.robots[0].body_points_xy()[:, None] - squad.robots[1].body_points_xy()[None], axis=2)
    assert gaps.min() > 0.05  # standing apart, not inside each other


def _replay_bench(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(Path(__file__).parents[1] / "bench" / "getup_replay.py"), *args],
                          capture_output=True, text=True, timeout=300)


def test_the_replay_bench_gets_up_from_saved_falls_as_the_trial_did(tmp_path):
    falls = tmp_path / "falls.npz"
    run = _replay_bench("--seconds", "30", "--robots", "2", "--seed", "1", "--save", str(falls), "--json")
    assert run.returncode == 0, run.stderr
    saved = json.loads(run.stdout.splitlines()[-1])["all"]
    assert saved["falls"] >= 3 and saved["agree_with_live"] == saved["falls"]
    again = _replay_bench("--load", str(falls), "--json")  # the same falls, replayed from the file
    assert again.returncode == 0, again.stderr
    assert json.loads(again.stdout.splitlines()[-1])["all"] == saved


def test_the_replay_bench_names_a_file_it_cannot_load_or_save(tmp_path):
    not_falls = tmp_path / "other.npz"
    np.savez(not_falls, qpos=np.zeros((1, 33)))
    for path, words in ((not_falls, "lacks"), (tmp_path / "missing.npz", "no such file")):
        run = _replay_bench("--load", str(path))
        assert run.returncode != 0 and words in run.stderr and str(path) in run.stderr
    for bad_save in (tmp_path / "no_folder" / "falls.npz", tmp_path / "falls.txt"):  # refused before the trial
        run = _replay_bench("--save", str(bad_save), "--seconds", "300")
        assert run.returncode != 0 and str(bad_save) in run.stderr and "before the trial" in run.stderr

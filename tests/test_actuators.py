"""NAO's motors as torque limits: the published figures, the heat budget, the legs' self-collision."""

from __future__ import annotations

import numpy as np
import pytest

from nao_wbc.actuators import MotorLimits
from nao_wbc.mujoco_model import LEG_LINKS, floor_scene
from nao_wbc.nao_v5 import LEG_PITCH_DRIVE, LEG_ROLL_DRIVE, nao_v5


def test_leg_drives_give_the_published_joint_torques():
    # 68 mN m stall and 16.1 mN m nominal (22NT82213P) through ratios 130.85 (pitch) and 201.3 (roll)
    assert LEG_PITCH_DRIVE.stall_nm == pytest.approx(8.898, abs=1e-3)
    assert LEG_ROLL_DRIVE.stall_nm == pytest.approx(13.688, abs=1e-3)
    assert LEG_PITCH_DRIVE.nominal_nm == pytest.approx(2.107, abs=1e-3)
    assert LEG_PITCH_DRIVE.no_load_radps == pytest.approx(6.643, abs=1e-3)


@pytest.fixture
def knee():
    return MotorLimits([next(j for j in nao_v5().joints if j.name == "LKneePitch")])


def test_stall_torque_is_available_when_cold(knee):
    lo, hi = knee.force_range(np.zeros(1))
    assert hi[0] == pytest.approx(knee.stall_nm[0]) and lo[0] == pytest.approx(-knee.stall_nm[0])


def test_nominal_torque_never_overheats(knee):
    for _ in range(round(1800 / 0.01)):  # half an hour at nominal torque
        knee.heat(knee.nominal_nm, 0.01)
    assert knee.temperature_rise[0] < 1.0
    assert not knee.hot[0]


def test_a_burst_at_stall_is_limited_to_seconds_then_held_to_nominal(knee):
    t = 0.0
    while not knee.hot[0]:
        knee.heat(knee.stall_nm, 0.01)
        t += 0.01
        assert t < 60.0, "stall torque never heated the motor"
    assert 1.0 < t < 10.0  # a few seconds at stall from cold (two-node model, winding 12 s)
    lo, hi = knee.force_range(np.zeros(1))
    assert hi[0] == pytest.approx(knee.nominal_nm[0]) and lo[0] == pytest.approx(-knee.nominal_nm[0])
    for _ in range(round(30 / 0.01)):  # resting cools the winding, and the burst torque comes back
        knee.heat(np.zeros(1), 0.01)
    assert not knee.hot[0]
    assert knee.force_range(np.zeros(1))[1][0] == pytest.approx(knee.stall_nm[0])


def test_each_robot_has_contact_pairs_between_its_legs_only():
    model = floor_scene(2).compile()
    assert model.npair == 2 * len(LEG_LINKS) ** 2
    for k in range(model.npair):
        g1, g2 = model.geom(model.pair_geom1[k]).name, model.geom(model.pair_geom2[k]).name
        assert g1.split("/")[0] == g2.split("/")[0], "a pair across two robots"
        assert g1.split("/")[1].startswith("L") and g2.split("/")[1].startswith("R")

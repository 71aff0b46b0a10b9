"""The squad's referee: a robot that failed to get up is stood up clear of the others, and every placement is
counted; a robot back on its feet takes up its order again."""

from __future__ import annotations

import math

import numpy as np
import pytest

from nao_wbc.controller import CONTROL_DT_S
from nao_wbc.primitives import Command, Primitive
from nao_wbc.squad import (
    GETUP_TRIES,
    PLACEMENT_CLEARANCE_M,
    PLACEMENT_RING_STEP_M,
    PUSH_DURATION_S,
    Squad,
    clear_spot,
)


def test_a_clear_fall_spot_is_kept():
    spot = clear_spot(np.array([1.0, 2.0]), np.array([[1.5, 2.0], [1.0, 1.0]]))
    assert spot == pytest.approx([1.0, 2.0])


def test_a_crowded_fall_spot_moves_the_least_way_clear():
    others = np.array([[0.1, 0.0]])  # another robot's body 10 cm ahead of where the robot lies
    spot = clear_spot(np.zeros(2), others)
    assert np.linalg.norm(spot - others[0]) >= PLACEMENT_CLEARANCE_M
    assert np.linalg.norm(spot) <= PLACEMENT_CLEARANCE_M - 0.1 + PLACEMENT_RING_STEP_M  # the nearest ring that clears
    assert spot[0] < 0 and spot[1] == pytest.approx(0.0, abs=1e-9)  # straight away from it


def test_the_placement_rule_looks_only_at_distances():
    rng = np.random.default_rng(3)
    lying, others = rng.uniform(-0.3, 0.3, 2), rng.uniform(-0.5, 0.5, (12, 2))
    spot = clear_spot(lying, others)
    for mirror in (np.array([-1.0, 1.0]), np.array([-1.0, -1.0])):  # a reflection and a half turn of the pitch
        assert clear_spot(lying * mirror, others * mirror) == pytest.approx(spot * mirror)


def test_a_robot_is_stood_up_clear_of_one_standing_on_its_spot():
    squad = Squad(2, spacing_m=3.0)
    lying_xy = squad.robots[0].position_xy()
    squad.stand_robot(1, float(lying_xy[0]) + 0.12, float(lying_xy[1]), 0.0)  # robot 1 steps onto robot 0's spot
    _give_up(squad, 0)  # robot 0 lies there, out of get-up tries
    squad.tick()
    placed = squad.robots[0].position_xy()
    gaps = np.linalg.norm(squad.robots[1].body_points_xy() - placed, axis=1)
    assert gaps.min() >= PLACEMENT_CLEARANCE_M - 0.01  # the feet's centre, read back through the torso
    assert squad.records[0].placements == 1 and squad.records[1].placements == 0
    assert squad.records[0].placement_shift_m > 0.1


def _give_up(squad: Squad, i: int) -> None:
    """Robot i is down and has failed its last get-up try: the referee's turn."""
    squad.records[i].down = True
    squad.getups[i].start(squad.robots[i].joint_positions())
    squad.getups[i].failed_tries = GETUP_TRIES


@pytest.mark.parametrize("order, walks_on", [(Command(Primitive.WALK), True),
                                               (Command(Primitive.KICK, ball_xy_m=(0.2, 0.05)), False)],
                         ids=["walk", "kick"])
def test_a_robot_back_on_its_feet_takes_up_its_order_again_but_not_a_kick(order, walks_on):
    squad = Squad(1)
    squad.set_command(0, order)
    for _ in range(50):
        squad.tick()
    _give_up(squad, 0)  # it fell and the referee stands it up: its controller starts again
    squad.tick()
    assert squad.records[0].placements == 1
    ctrl = squad.controllers[0]
    assert ctrl.command.primitive is (order.primitive if walks_on else Primitive.STAY)
    x0 = squad.robots[0].position_xy()
    for _ in range(150):
        squad.tick()
    moved_m = float(np.linalg.norm(squad.robots[0].position_xy() - x0))
    assert (moved_m > 0.2) if walks_on else (moved_m < 0.05 and ctrl.mode == "stand")


def test_a_push_is_an_impulse_on_the_torso_for_its_duration():
    pushed, twin = Squad(1), Squad(1)
    pushed.push(0, [1.0, 0.0])  # 1 N s forward: 0.19 m/s on 5.2 kg
    for _ in range(round(PUSH_DURATION_S / CONTROL_DT_S)):
        pushed.tick()
        twin.tick()
    assert not pushed.data.xfrc_applied.any()  # the force ends with the push
    pushed.tick()
    twin.tick()
    ahead_m = (pushed.robots[0].com() - twin.robots[0].com())[0]
    assert ahead_m > 0.003  # ~0.5 x 0.19 m/s x 50 ms + 10 ms at 0.19 m/s, less what the ankles hold back
    with pytest.raises(ValueError, match="finite"):
        pushed.push(0, [np.nan, 0.0])


def test_robots_stood_up_on_one_tick_are_placed_alike_whatever_their_numbers():
    squad = Squad(2, spacing_m=3.0)
    squad.stand_robot(0, -0.13, 0.0, 0.0)  # face to face, closer than the clearance: both must move
    squad.stand_robot(1, 0.13, 0.0, math.pi)
    for i in range(2):
        _give_up(squad, i)  # both down and out of tries on the same tick
    squad.tick()
    a, b = squad.robots[0].position_xy(), squad.robots[1].position_xy()
    assert a == pytest.approx(-b, abs=2e-3)  # mirror images: robot 0 did not choose first
    assert np.linalg.norm(a - b) > 0.26 + 2 * 0.05


def test_a_robot_stood_up_elsewhere_walks_on_from_where_it_stands():
    """A restarted controller plans from the stand, not from where its last walk left its support foot. PlaCo
    keeps that pose when the support side does not change: a walk whose first support was the left foot (the
    side a reset sets) jumped the plan back there, and a walk-up kick then saw the ball 'move away' by a metre."""
    squad = Squad(1)
    ctrl = squad.controllers[0]
    squad.set_command(0, Command(Primitive.WALK, velocity=(0.25, 0.0, 0.6)))
    for _ in range(round(2.3 / CONTROL_DT_S)):
        squad.tick()
    squad.stand_robot(0, 0.0, 0.0, 0.0)
    squad.set_command(0, Command(Primitive.WALK, velocity=(0.2, 0.0, -0.5)))  # right foot first: left support
    pose, largest_change = ctrl.torso_pose(), 0.0
    for _ in range(round(1.5 / CONTROL_DT_S)):
        squad.tick()
        largest_change = max(largest_change, float(np.abs(ctrl.torso_pose() - pose).max()))
        pose = ctrl.torso_pose()
    assert largest_change < 0.05  # m or rad in 10 ms: the plan's torso moves a centimetre a tick, it never jumps
    assert 0.05 < pose[0] < 0.6, pose

"""The primitive command contract: Primitive.parse, Command's own validation, the controller's WALK
speed range, the controller refusing a broken robot description before PlaCo sees it, and a controller that
repeats itself to the bit (after a reset, whatever the process's C random state)."""

from __future__ import annotations

import ctypes
import dataclasses
import math
from types import SimpleNamespace

import numpy as np
import pytest

from nao_wbc import controller as controller_module
from nao_wbc.controller import CONTROL_DT_S, WalkSettings, WholeBodyController
from nao_wbc.kick import (
    IN_WALK_ROLL_OUT,
    KICK_ROLL_OUT,
    PASS_SWING_M,
    WALK_UP_ROLL_OUT,
    InWalkKick,
    InWalkKickSettings,
    KickSettings,
    in_walk_contact_speed,
    kick_for_strength,
    roll_out_table,
    settings_for_strength,
)
from nao_wbc.nao_v5 import DescriptionError, nao_v5
from nao_wbc.primitives import Command, Primitive

CHOICES = ("walk", "turn_left", "turn_right", "kick", "stay")


@pytest.fixture(scope="module")
def wbc() -> WholeBodyController:
    return WholeBodyController()


# ----------------------------------------------------------------- Primitive.parse
def test_choices_are_the_five_primitives_in_index_order():
    assert Primitive.choices() == list(CHOICES)


@pytest.mark.parametrize("name, expected", [
    ("walk", Primitive.WALK), ("WALK", Primitive.WALK), ("Walk", Primitive.WALK), (" walk ", Primitive.WALK),
    ("turn_left", Primitive.TURN_LEFT), ("TURN_LEFT", Primitive.TURN_LEFT),
    ("Turn_Right", Primitive.TURN_RIGHT),
    ("kick", Primitive.KICK), ("KiCk", Primitive.KICK),
    ("stay", Primitive.STAY), ("STAY", Primitive.STAY),
])
def test_parse_names_case_insensitively(name, expected):
    assert Primitive.parse(name) is expected


@pytest.mark.parametrize("index", range(5))
def test_parse_indices(index):
    p = Primitive.parse(index)
    assert p is Primitive(index)
    assert p.name.lower() == CHOICES[index]


def test_parse_passes_a_primitive_through():
    for p in Primitive:
        assert Primitive.parse(p) is p


@pytest.mark.parametrize("name", ["dance", "", "walkk", "turn left", "0"])
def test_unknown_name_lists_every_choice(name):
    with pytest.raises(ValueError) as err:
        Primitive.parse(name)
    message = str(err.value)
    for choice in CHOICES:
        assert choice in message, f"{choice!r} missing from {message!r}"


@pytest.mark.parametrize("index", [-1, 5, 99])
def test_out_of_range_index_rejected(index):
    with pytest.raises(ValueError) as err:
        Primitive.parse(index)
    assert str(index) in str(err.value)


@pytest.mark.parametrize("flag", [True, False])
def test_bool_is_not_an_index(flag):
    # bool is an int subclass: True must not silently mean TURN_LEFT, nor False WALK.
    with pytest.raises(ValueError):
        Primitive.parse(flag)


# ----------------------------------------------------------------- Command validation
def test_valid_commands():
    assert Command(Primitive.WALK, speed_mps=0.2).speed_mps == 0.2
    assert Command("kick", ball_xy_m=(0.15, -0.05)).primitive is Primitive.KICK
    assert Command(4).primitive is Primitive.STAY
    assert Command(Primitive.WALK).speed_mps is None


@pytest.mark.parametrize("primitive", [p for p in Primitive if p is not Primitive.WALK])
def test_speed_on_non_walk_rejected(primitive):
    with pytest.raises(ValueError, match="WALK"):
        Command(primitive, speed_mps=0.1)


@pytest.mark.parametrize("speed", [math.nan, math.inf, -math.inf])
def test_non_finite_speed_rejected(speed):
    with pytest.raises(ValueError, match="finite"):
        Command(Primitive.WALK, speed_mps=speed)


@pytest.mark.parametrize("primitive", [p for p in Primitive if p is not Primitive.KICK])
def test_ball_on_non_kick_rejected(primitive):
    with pytest.raises(ValueError, match="KICK"):
        Command(primitive, ball_xy_m=(0.15, 0.0))


@pytest.mark.parametrize("ball", [(), (0.15,), (0.15, 0.0, 0.0), (0.15, math.nan), (math.inf, 0.0)])
def test_bad_ball_rejected(ball):
    with pytest.raises(ValueError, match="ball_xy_m"):
        Command(Primitive.KICK, ball_xy_m=ball)


def test_unknown_primitive_in_command_rejected():
    with pytest.raises(ValueError, match="turn_left"):
        Command("dance")


# ----------------------------------------------------------------- the controller's WALK speed range
MAX_SPEED_MPS = WalkSettings().max_speed_mps


@pytest.mark.parametrize(("velocity", "named"), [
    ((MAX_SPEED_MPS + 0.1, 0.0, 0.0), "forward speed"),
    ((-WalkSettings().max_backward_speed_mps - 0.1, 0.0, 0.0), "forward speed"),
    ((0.0, WalkSettings().max_sideways_speed_mps + 0.05, 0.0), "sideways speed"),
    ((0.0, -WalkSettings().max_sideways_speed_mps - 0.05, 0.0), "sideways speed"),
    ((0.1, 0.0, WalkSettings().max_turn_rate_radps + 0.5), "turn rate"),
    ((0.0, 0.0, 0.0), "STAY"),
])
def test_walk_velocity_out_of_range_rejected(wbc, velocity, named):
    before = wbc.command
    with pytest.raises(ValueError, match=named) as err:
        wbc.set_command(Command(Primitive.WALK, velocity=velocity))
    assert "WALK velocity" in str(err.value)
    assert wbc.command == before, "a rejected command must not replace the current one"


def test_walk_speed_is_forward_velocity():
    assert Command(Primitive.WALK, speed_mps=0.2).velocity == (0.2, 0.0, 0.0)
    with pytest.raises(ValueError, match="not both"):
        Command(Primitive.WALK, speed_mps=0.2, velocity=(0.2, 0.0, 0.0))


@pytest.mark.parametrize("velocity", [(0.1, math.nan, 0.0), (math.inf, 0.0, 0.0), (0.1, 0.0), ("a", 0, 0)])
def test_bad_velocity_rejected(velocity):
    with pytest.raises(ValueError, match="velocity must be 3 finite numbers"):
        Command(Primitive.WALK, velocity=velocity)


@pytest.mark.parametrize("strength", [-1.0, 0.0, math.nan])
def test_bad_kick_strength_rejected(strength):
    with pytest.raises(ValueError, match="strength_m must be a positive distance"):
        Command(Primitive.KICK, ball_xy_m=(0.2, 0.0), strength_m=strength)


def test_kick_target_on_the_ball_rejected():
    with pytest.raises(ValueError, match="target_xy_m .* on the ball"):
        Command(Primitive.KICK, ball_xy_m=(0.2, 0.0), target_xy_m=(0.21, 0.0))


@pytest.mark.parametrize("target", [(-1.0, 0.0), (-2.0, 1.0), (0.1, -2.0)])
def test_kick_target_behind_the_robot_rejected(wbc, target):
    wbc.set_command(Primitive.STAY)  # no walk-up under way: its later sightings may see any direction
    before = wbc.command
    with pytest.raises(ValueError, match="target_xy_m .* behind the robot"):
        wbc.set_command(Command(Primitive.KICK, ball_xy_m=(0.2, 0.0), target_xy_m=target))
    assert wbc.command == before
    wbc.set_command(Command(Primitive.KICK, ball_xy_m=(0.2, 0.0), target_xy_m=(0.2, 1.0)))  # 90 degrees: fine
    assert wbc.command.primitive is Primitive.KICK


def test_kick_target_needs_the_ball():
    with pytest.raises(ValueError, match="needs ball_xy_m"):
        Command(Primitive.KICK, target_xy_m=(1.0, 0.0))


def test_walk_speed_at_the_limit_accepted(wbc):
    assert wbc.settings.max_speed_mps == pytest.approx(MAX_SPEED_MPS)
    for speed in (wbc.settings.max_speed_mps, 0.5 * wbc.settings.max_speed_mps):
        command = Command(Primitive.WALK, speed_mps=speed)
        wbc.set_command(command)
        assert wbc.command == command
    wbc.set_command(Primitive.STAY)
    assert wbc.command.primitive is Primitive.STAY


# ----------------------------------------------------------------- a broken description
class _NoPlaco:
    """Stands in for the placo module: any use of it fails the test."""

    def __getattr__(self, name):
        raise AssertionError(f"placo.{name} was used before the description was validated")


def test_description_without_right_foot_rejected_before_placo(monkeypatch):
    desc = nao_v5()
    assert "right_foot" in {f.name for f in desc.frames}
    broken = dataclasses.replace(desc, frames=tuple(f for f in desc.frames if f.name != "right_foot"))
    monkeypatch.setattr(controller_module, "placo", _NoPlaco())
    with pytest.raises(DescriptionError, match="right_foot"):
        WholeBodyController(desc=broken)


def _upright_feet_loaded():
    from nao_wbc.controller import SensorReading
    return SensorReading(imu_quat=np.array([1.0, 0.0, 0.0, 0.0]), gyro_radps=np.zeros(3),
                         left_foot_force_n=25.0, right_foot_force_n=25.0)


def _run(ctrl, primitive, ticks, sensors):
    ctrl.set_command(Command(primitive))
    return [ctrl.step(sensors) for _ in range(ticks)]


def test_reset_mid_kick_behaves_like_a_new_controller():
    """The referee resets a fallen robot's controller: nothing from before (support foot) may leak."""
    sensors = _upright_feet_loaded()
    fresh, used = WholeBodyController(), WholeBodyController()
    _run(used, Primitive.WALK, 300, sensors)
    used.set_command(Command(Primitive.KICK))
    for _ in range(round(used.settings.kick_start_bound_s / controller_module.CONTROL_DT_S)):
        if used.mode == "kick":
            break
        used.step(sensors)
    for _ in range(50):  # into the kick
        used.step(sensors)
    assert used.mode == "kick"
    used.reset()
    for primitive, ticks in [(Primitive.STAY, 45), (Primitive.KICK, 200), (Primitive.WALK, 100)]:
        fresh_targets = _run(fresh, primitive, ticks, sensors)
        used_targets = _run(used, primitive, ticks, sensors)
        assert np.array_equal(used_targets, fresh_targets), primitive.name  # to the bit: a match replays


def test_the_stand_pose_does_not_depend_on_the_c_librarys_random_state():
    """PlaCo's reach_initial_pose nudges q with pinocchio's randomConfiguration, i.e. the C library's rand(), whose
    state the whole process shares (libuuid reseeds it from the clock when meshcat is imported): the stand pose,
    and so every match, differed in its last bits from process to process."""
    libc = ctypes.CDLL(None)
    poses = []
    for seed in (1, 2):
        libc.srand(seed)
        poses.append(WholeBodyController().robot.state.q.tobytes())
    libc.srand(3)
    restarted = WholeBodyController()
    restarted.reset()  # as the referee does after a fall
    assert poses[0] == poses[1] == restarted.robot.state.q.tobytes()


# ----------------------------------------------------------------- a stop PlaCo cannot plan
STOP_LATE_IN_STEP_TICKS = 336  # WALK this long, then STAY: the stop replan falls late in a step


def test_a_stop_placo_cannot_plan_is_retried_not_ignored(monkeypatch):
    """Without a closing step PlaCo finds no CoM plan for a stop from late in a step: its replan fails and hands
    back the old plan. The controller must try again (and stop a step later), not walk the old plan out."""
    monkeypatch.setattr(controller_module, "CLOSING_STEPS", 0)
    sensors = _upright_feet_loaded()
    ctrl = WholeBodyController()
    _run(ctrl, Primitive.WALK, STOP_LATE_IN_STEP_TICKS, sensors)
    bound_ticks = round(ctrl.settings.stop_bound_s / controller_module.CONTROL_DT_S)
    _run(ctrl, Primitive.STAY, bound_ticks, sensors)
    assert ctrl.stats.failed_replans > 0, "the stop was planned at once: this test no longer provokes a failure"
    assert ctrl.mode == "stand"


def test_no_replan_is_tried_on_the_tick_a_support_ends():
    """PlaCo's replan raised "a point in a cublic spline before a previous one" once in a 60 s match: the tick's
    time fell exactly on the end of the standing foot's support, which PlaCo then plans as a part of zero
    length. The controller waits for the next tick there, and replans from it."""
    sensors = _upright_feet_loaded()
    for primitive, new_step in ((Primitive.TURN_LEFT, (0.0, 0.0, 0.3)), (Primitive.WALK, (0.05, 0.0, 0.0))):
        ctrl = WholeBodyController()
        _run(ctrl, primitive, 200, sensors)  # 2 s in: PlaCo raises there (after 1 or 1.5 s it does not)
        while not ctrl.walk.can_replan_supports(ctrl.trajectory, ctrl.t):
            ctrl.t += CONTROL_DT_S
        ctrl.t = ctrl.trajectory.get_part_t_end(ctrl.t)  # exactly the support's end
        ctrl.planner.configure(*new_step, ctrl.settings.planned_steps)
        supports = ctrl.walk.replan_supports(ctrl.planner, ctrl.trajectory, ctrl.t, ctrl._t_last_replan)
        with pytest.raises(RuntimeError, match="cublic spline"):  # what PlaCo does there
            ctrl.walk.replan(supports, ctrl.trajectory, ctrl.t)
        assert not ctrl._replan_to(new_step) and ctrl.stats.failed_replans == 0
        ctrl.t += CONTROL_DT_S
        assert ctrl._replan_to(new_step) and ctrl._walk_config == new_step


def test_a_replan_placo_raises_on_is_retried_on_the_next_tick():
    """Should PlaCo's replan raise for a cause not yet known, instead of flagging replan_success, the controller
    keeps its plan, counts a failed replan and plans again on the next tick, as for an unsolvable plan; it never
    takes the match down."""
    sensors = _upright_feet_loaded()
    ctrl = WholeBodyController()
    _run(ctrl, Primitive.TURN_LEFT, 150, sensors)
    real_replan, raised = ctrl.walk.replan, []

    def raise_once(*args):
        if not raised:
            raised.append(ctrl.t)
            raise RuntimeError("Trying to add a point in a cublic spline before a previous one")
        return real_replan(*args)

    ctrl.walk = SimpleNamespace(replan=raise_once, **{name: getattr(ctrl.walk, name) for name in
                                                      ("can_replan_supports", "replan_supports", "plan")})
    before = (ctrl.stats.failed_replans, ctrl.stats.replans)
    _run(ctrl, Primitive.TURN_RIGHT, 300, sensors)
    assert raised and ctrl.stats.failed_replans == before[0] + 1 and ctrl.stats.replans > before[1]
    assert ctrl.mode == "walk" and ctrl._walk_config[2] < 0  # it went on, and turned the new way


@pytest.mark.parametrize("walk_up", [False, True])
def test_a_stronger_pass_never_swings_slower_and_each_measured_kick_asks_for_itself(walk_up):
    table = roll_out_table(walk_up)
    weakest_pass, strongest_pass = table[-1][0], max(r for r, _, kind in table if kind == "pass")
    asked = np.linspace(0.1, strongest_pass, 200)
    swings = [kick_for_strength(m, walk_up) for m in asked]
    assert all(kind == "pass" for _, kind in swings)
    assert all(a >= b for (a, _), (b, _) in zip(swings[:-1], swings[1:], strict=True))
    assert kick_for_strength(None, walk_up) == kick_for_strength(50.0, walk_up) == table[0][1:]
    assert kick_for_strength(0.01, walk_up) == (table[-1][1], "pass") and weakest_pass < 1.0
    for roll_out_m, swing_s, kind in table:
        assert kick_for_strength(roll_out_m, walk_up) == (pytest.approx(swing_s), kind)


def test_a_pass_after_a_walk_up_swings_quicker_for_the_same_distance():
    """The walk-up table holds the standing table's swings, each measured to roll less: so the same asked pass
    takes a quicker swing after walking up to the ball."""
    assert [row[1:] for row in WALK_UP_ROLL_OUT] == [row[1:] for row in KICK_ROLL_OUT]
    assert all(w[0] < s[0] for w, s in zip(WALK_UP_ROLL_OUT, KICK_ROLL_OUT, strict=True))
    for asked in (1.0, 1.5, 2.0, 2.5):
        assert kick_for_strength(asked, walk_up=True)[0] < kick_for_strength(asked)[0]
    assert settings_for_strength(KickSettings(), 2.0, walk_up=True).swing_s == kick_for_strength(2.0, True)[0]


def test_a_pass_swings_shorter_than_the_long_kick():
    long_kick, pass_ = (settings_for_strength(KickSettings(), m) for m in (KICK_ROLL_OUT[0][0], 1.0))
    assert (pass_.swing_x_m, pass_.swing_z_m) == PASS_SWING_M
    assert pass_.swing_x_m < long_kick.swing_x_m and pass_.swing_s > long_kick.swing_s
    assert settings_for_strength(KickSettings(), None) == KickSettings()


@pytest.mark.parametrize("dy, dtheta", [(-0.018, 0.225), (-0.065, 0.1), (0.04, -0.2)])
def test_a_side_step_that_turns_is_planned_to_turn_as_asked(wbc, dy, dtheta):
    planned = controller_module._planned_turn_per_step(wbc.planner, wbc.params, 0.0, dy, dtheta)
    assert abs(planned) < 0.75 * abs(dtheta)  # what PlaCo's planner makes of it as asked
    configured = controller_module._planner_turn_for(wbc.planner, wbc.params, 0.0, dy, dtheta,
                                                     wbc.settings.max_step_dtheta_rad)
    assert controller_module._planned_turn_per_step(wbc.planner, wbc.params, 0.0, dy, configured) == pytest.approx(
        dtheta, rel=0.01)


# ----------------------------------------------------------------- the kick from a walk
@pytest.mark.parametrize("gap_m, speed_mps", [(0.03, 1.5), (0.06, 2.5), (0.1, 3.0), (0.12, 1.25)])
def test_a_kick_from_a_walk_meets_the_ball_at_the_asked_speed_and_lands_on_its_footstep(gap_m, speed_mps):
    kick = InWalkKick(1.0, 1.22, True, math.radians(30.0), gap_m, speed_mps)
    direction = np.array([math.cos(math.radians(30.0)), math.sin(math.radians(30.0))])
    ts = np.linspace(1.0, 1.22, 4401)
    ahead = np.array([kick.offset(t)[:2] @ direction for t in ts])
    at_ball = int(np.argmax(ahead >= gap_m))  # the first instant the foot has run the gap
    speed = (ahead[at_ball + 1] - ahead[at_ball - 1]) / (ts[at_ball + 1] - ts[at_ball - 1])
    assert speed == pytest.approx(speed_mps, rel=0.01)
    assert ahead.max() == pytest.approx(kick.run_m) and kick.run_m > gap_m
    assert np.allclose(kick.offset(1.0), 0.0) and np.allclose(kick.offset(1.22), 0.0, atol=1e-12)
    sideways = [kick.offset(t)[:2] @ np.array([-direction[1], direction[0]]) for t in ts]
    assert np.allclose(sideways, 0.0, atol=1e-12)  # straight along the kick line
    assert kick.offset(1.11)[2] == pytest.approx(InWalkKickSettings().lift_m)


def test_a_faster_contact_runs_farther_and_a_run_too_long_is_out_of_reach():
    runs = [InWalkKick(0.0, 0.22, False, 0.0, 0.05, v).run_m for v in (1.0, 1.5, 2.0, 2.5, 3.0, 4.0)]
    assert all(a < b for a, b in zip(runs[:-1], runs[1:], strict=True))
    assert InWalkKick(0.0, 0.22, False, 0.0, 0.05, 2.0).within_reach
    assert not InWalkKick(0.0, 0.22, False, 0.0, 0.05, 6.0).within_reach  # would run 0.2 m or more ahead
    assert not InWalkKick(0.0, 0.22, False, 0.0, 0.0, 1.0).within_reach  # a ball at the toe: met at rest
    assert not InWalkKick(0.0, 0.22, False, 0.0, 0.11, 2.0).within_reach  # too far ahead: the foot lags its run


def test_the_kick_from_a_walk_serves_the_strengths_of_its_table_only():
    weakest, strongest = IN_WALK_ROLL_OUT[-1][0], IN_WALK_ROLL_OUT[0][0]
    settings = InWalkKickSettings()
    assert in_walk_contact_speed(None, settings) is None  # the strongest kick is the standing long kick
    assert in_walk_contact_speed(strongest + 0.01, settings) is None
    assert in_walk_contact_speed(weakest - 0.01, settings) is None
    speeds = [in_walk_contact_speed(m, settings) for m in np.linspace(weakest, strongest, 50)]
    assert all(a <= b for a, b in zip(speeds[:-1], speeds[1:], strict=True))
    for roll_out_m, speed_mps in IN_WALK_ROLL_OUT:
        assert in_walk_contact_speed(roll_out_m, settings) == pytest.approx(speed_mps)
    assert in_walk_contact_speed(None, InWalkKickSettings(contact_mps=2.2)) == 2.2  # measuring the table
    assert in_walk_contact_speed(strongest, InWalkKickSettings(enabled=False)) is None

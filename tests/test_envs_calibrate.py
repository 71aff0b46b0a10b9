"""The calibrate command: parameters derived from measurements, and one real (short) run on the body."""

from __future__ import annotations

import math

import numpy as np
import pytest

from envs.calibrate import (
    BALL_RADIUS_M,
    GETUP_TRIES,
    ROBOT_RADIUS_M,
    FallRecord,
    KickRecord,
    Measurements,
    PlayTicks,
    WalkUpRecord,
    calibration_from,
    main,
)
from envs.calibration import CALIBRATION_RANGES, load_calibration
from envs.locomotion import replay
from envs.tactical import DECISION_TICK_S

RAMPS = (0.5, 3.0, 1)  # the walk's and the turn's acceleration, and the delay in ticks, the synthetic ticks show


def _ramp_ticks(n=150, walk=0.28, turn=0.75, ramps=RAMPS, seed=3):
    """Random WALK / TURN_* / STAY held 1-5 ticks, as the body would go if it ramped as `envs.locomotion` says."""
    rng = np.random.default_rng(seed)
    actions = np.repeat(rng.choice([0, 1, 2, 4], n), rng.integers(1, 6, n))[:n]
    went, turned = replay(actions, walk, turn, *ramps, DECISION_TICK_S)
    return [(int(a), float(w), float(t)) for a, w, t in zip(actions, went, turned, strict=True)]


def _kick(travel_m=3.0, v0=1.2, error=0.02, ball_from_torso_m=0.2, bearing=0.3) -> KickRecord:
    return KickRecord(busy_s=1.8, contact_s=0.9, launch_speed_mps=v0, direction_error_rad=error, travel_m=travel_m,
                      ball_from_torso_m=ball_from_torso_m, ball_bearing_rad=bearing)


def _walk_up(travel_m=3.0, v0=1.2, error=0.02, asked_m=2.5, outcome="kicked", shot=False) -> WalkUpRecord:
    """A walk-up kick: a pass kicked from the walk (contact 0.1 s and busy 0.4 s after lining up), or a shot that
    stops and kicks standing (1.5 s and 2.8 s)."""
    return WalkUpRecord(ball_distance_m=0.6, pose_distance_m=0.4, asked_m=asked_m, outcome=outcome, shot=shot,
                        from_walk=not shot, walk_up_s=2.0, contact_s=1.5 if shot else 0.1,
                        busy_s=2.8 if shot else 0.4, launch_speed_mps=v0, direction_error_rad=error,
                        travel_m=travel_m)


def _play(alone_falls=2, slow_falls=1, fast_falls=6) -> PlayTicks:
    """100 ticks alone, 50 in contact closing at 0 m/s and 50 closing at 0.5 m/s, with these falls."""
    contact = np.r_[np.zeros(100, bool), np.ones(100, bool)]
    closing = np.r_[np.zeros(150), np.full(50, 0.5)]
    fell = np.zeros(200, bool)
    for start, count in ((0, alone_falls), (100, slow_falls), (150, fast_falls)):
        fell[start:start + count] = True
    return PlayTicks(contact, closing, fell, seconds=200 * DECISION_TICK_S / 8)


def _measurements(**kw) -> Measurements:
    m = Measurements(walk_speed_mps=0.28, turn_rates_radps=[0.7, 0.8],
                     kicks=[_walk_up(v0=1.2), _walk_up(v0=1.4, error=-0.04, asked_m=3.75, shot=True)],
                     reach_hits=[_kick(ball_from_torso_m=0.25, bearing=0.1),
                                 _kick(ball_from_torso_m=0.2, bearing=-0.6)],
                     restitutions=[0.5, 0.7], walk_pushes_mps=[0.84, 0.98], play=_play(),
                     walk_round=[(0.36, 0.16), (0.40, 0.12)],
                     falls=[FallRecord(True, False, 3.0, 1, False), FallRecord(False, False, 5.0, 1, False),
                            FallRecord(True, True, 7.0, 2, False), FallRecord(True, True, 12.0, GETUP_TRIES, True)],
                     ramp_ticks=_ramp_ticks())
    for k, v in kw.items():
        setattr(m, k, v)
    return m


def test_parameters_follow_from_the_measurements():
    cal, notes = calibration_from(_measurements())
    assert cal.turn_rate_radps == pytest.approx(0.75)
    # the ramps that made the ticks, found again; the note says how much better than rates taken at once
    assert (cal.walk_accel_mps2, cal.turn_accel_radps2) == pytest.approx(RAMPS[:2])
    assert cal.walk_delay_s == pytest.approx(RAMPS[2] * DECISION_TICK_S)
    assert "rms error of the turn over 1 s windows 0.000 rad" in notes["turn_accel_radps2"]
    assert cal.approach_speed_mps == pytest.approx(0.4 / 2.0)
    assert cal.kick_contact_s == pytest.approx(1.5) and cal.kick_duration_s == pytest.approx(2.8)  # the shot's
    assert cal.pass_contact_s == pytest.approx(0.1) and cal.pass_duration_s == pytest.approx(0.4)  # the pass's
    assert "1 walk-up kicks at a pass's strength, 1 of them kicked from the walk" in notes["pass_duration_s"]
    assert cal.kick_roll_ratio == pytest.approx((3.0 / 2.5 + 3.0 / 3.75) / 2)
    # constant deceleration that turns each launch speed into its roll-out: v0^2 / (2 d), averaged
    assert cal.ball_rolling_decel_mps2 == pytest.approx((1.2**2 / 6.0 + 1.4**2 / 6.0) / 2)
    assert cal.kick_direction_std_rad == pytest.approx(math.sqrt((0.02**2 + 0.04**2) / 2))
    assert cal.kick_reach_m == pytest.approx(0.25 - ROBOT_RADIUS_M - BALL_RADIUS_M)
    assert cal.kick_cone_rad == pytest.approx(0.6)
    assert cal.avoid_gap_m == pytest.approx(0.38) and cal.avoid_side_mps == pytest.approx(0.14)
    assert "(0.360, 0.400 m)" in notes["avoid_gap_m"]
    # alone 2 in 100; in contact 1 in 50 at rest (so nothing more than alone), 6 in 50 closing at 0.5 m/s
    assert cal.fall_chance_per_tick == pytest.approx(0.02)
    assert cal.fall_chance_per_contact_tick == pytest.approx(0.0, abs=2e-4)
    assert cal.fall_chance_per_closing_mps == pytest.approx((0.12 - 0.02) / 0.5, rel=0.02)
    assert "7 in 100 ticks (closing 0-0.15 m/s: 1 in 50; closing 0.15-inf m/s: 6 in 50)" in notes[
        "fall_chance_per_contact_tick"]
    assert cal.ball_restitution == pytest.approx(0.6)
    assert cal.walk_push_ratio == pytest.approx(0.91 / 0.28)  # the ball's push over the walk speed
    # get-ups: 1 + 1 + 2 + 3 tries over 27 s out of play; failed: the second fall's first try, all three of the last
    assert cal.getup_try_s == pytest.approx(27.0 / 7)
    assert cal.getup_failure_chance == pytest.approx(4 / 7)
    assert cal.getup_try_std_s == pytest.approx(math.sqrt(2.0))  # the two falls got up from at the first try
    assert cal.getup_tries == GETUP_TRIES
    assert "1 of 4 falls ended in the referee's placement" in notes["getup_failure_chance"]
    assert set(notes) == set(CALIBRATION_RANGES)


def test_too_few_ramp_ticks_is_an_error():
    with pytest.raises(RuntimeError, match="only 3 ticks of random commands"):
        calibration_from(_measurements(ramp_ticks=_ramp_ticks(n=3), ramp_fell=True))


def test_no_fall_toppled_is_an_error():
    with pytest.raises(RuntimeError, match="no push toppled the robot"):
        calibration_from(_measurements(falls=[]))


def test_no_fall_seen_gives_zero_chance_and_states_the_upper_bound():
    cal, notes = calibration_from(_measurements(play=_play(alone_falls=0, slow_falls=0, fast_falls=0)))
    assert cal.fall_chance_per_tick == cal.fall_chance_per_contact_tick == cal.fall_chance_per_closing_mps == 0.0
    assert "upper bound 0.03" in notes["fall_chance_per_tick"]  # 3 / 100 ticks
    assert "upper bound 0.03" in notes["fall_chance_per_contact_tick"]


def test_kicks_that_missed_the_ball_or_gave_up_are_left_out():
    kicks = [_walk_up(v0=1.2), _walk_up(v0=1.2, shot=True), _walk_up(travel_m=0.01, v0=0.05),
             _walk_up(v0=2.0, outcome="gave up: out of reach")]
    cal, notes = calibration_from(_measurements(kicks=kicks))
    assert cal.ball_rolling_decel_mps2 == pytest.approx(1.2**2 / 6.0)
    assert "1 of 4 not kicked" in notes["approach_speed_mps"]  # the one that gave up; the miss was a kick


@pytest.mark.parametrize("shot, kind", [(True, "PASS"), (False, "SHOOT")])
def test_no_kick_of_one_kind_is_an_error_naming_it(shot, kind):
    with pytest.raises(RuntimeError, match=f"no walk-up kick for {kind}"):
        calibration_from(_measurements(kicks=[_walk_up(shot=shot)]))


def test_no_kick_at_all_is_an_error():
    with pytest.raises(RuntimeError, match="no walk-up kick moved the ball"):
        calibration_from(_measurements(kicks=[_walk_up(travel_m=0.0)]))


@pytest.mark.parametrize("argv, message", [(["--kicks", "1"], "--kicks must be in 2..200"),
                                           (["--falls", "0"], "--falls must be in 2..200"),
                                           (["--ramp-s", "1"], "--ramp-s must be in 2..600"),
                                           (["--match-s", "0"], "--match-s must be in 2..7200"),
                                           (["--out", "/no/such/folder/cal.json"], "does not exist")])
def test_bad_arguments_are_named(argv, message, capsys):
    with pytest.raises(SystemExit):
        main(argv)
    assert message in capsys.readouterr().err


def test_a_real_run_writes_a_file_the_tactical_world_loads(tmp_path):
    out = tmp_path / "calibration.json"
    assert main(["--kicks", "2", "--falls", "2", "--ramp-s", "4", "--match-s", "4", "--out", str(out)]) == 0
    cal = load_calibration(out)
    # the body's figures (issue 12): walk >= 0.30 m/s, turn >= 1.5 rad/s; a walk-up kick rolls the ball about
    # as far as asked and lines up within seconds
    assert cal.walk_speed_mps >= 0.30
    assert cal.turn_rate_radps >= 1.5
    assert 0.05 <= cal.walk_accel_mps2 <= 3.0 and 0.25 <= cal.turn_accel_radps2 <= 12.0  # the body ramps
    assert 0.5 < cal.kick_roll_ratio < 1.5
    assert cal.kick_contact_s < cal.kick_duration_s <= 4.0  # the first kick is a shot, the second a pass
    assert cal.pass_contact_s < cal.pass_duration_s <= 4.0
    assert 0.05 < cal.approach_speed_mps < 0.4
    assert 1.0 < cal.getup_try_s < 15.0  # a pushed robot got up (or was stood up) within seconds

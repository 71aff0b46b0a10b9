"""The trial CLI (python -m nao_wbc.trial): its JSON summary, its argument errors, and the seeded
`random` schedule (reproducible for one seed, different for another). Simulated time is kept short."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from nao_wbc.controller import CONTROL_DT_S
from nao_wbc.primitives import Primitive
from nao_wbc.squad import Squad
from nao_wbc.trial import PRIMITIVES, KickAtTrack, _kick_at_tick, main, run_trial

SUMMARY_KEYS = {"falls", "max_tilt_rad", "forward_speed_mps", "yaw_rate_radps", "ball_travel_m",
                "kick_direction_error_rad", "solve_ms", "rtf", "sideways_speed_mps", "kick_success_rate",
                "kick_direction_error_sd_rad", "time_to_contact_s", "ball_travel_error_rel", "kicks"}
TIMING_KEYS = {"rtf", "solve_ms"}  # wall-clock measurements: the only keys allowed to differ between runs


def _cli(*args: str, timeout: float = 60) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "nao_wbc.trial", *args],
                          capture_output=True, text=True, timeout=timeout)


def _error_line(stderr: str) -> str:
    lines = [ln for ln in stderr.splitlines() if "error:" in ln]
    assert lines, f"no argparse error line in stderr:\n{stderr}"
    return lines[-1]


def _without_timing(summary: dict) -> dict:
    return {k: v for k, v in summary.items() if k not in TIMING_KEYS}


# ----------------------------------------------------------------- --json
def test_stay_json_summary(capsys):
    assert main(["--primitive", "stay", "--seconds", "0.3", "--json"]) == 0
    out = capsys.readouterr().out
    summary = json.loads(out.strip().splitlines()[-1])
    assert isinstance(summary, dict)
    assert SUMMARY_KEYS <= summary.keys(), f"missing {SUMMARY_KEYS - summary.keys()}"
    assert summary["falls"] == 0
    assert summary["primitive"] == "stay"
    assert summary["seconds"] == pytest.approx(0.3)
    # No kicks: the ball figures are null, not made-up numbers.
    assert summary["ball_travel_m"] is None and summary["kick_direction_error_rad"] is None
    for key in ("max_tilt_rad", "forward_speed_mps", "yaw_rate_radps", "solve_ms", "rtf"):
        assert isinstance(summary[key], float) and math.isfinite(summary[key]), (key, summary[key])
    assert summary["rtf"] > 0 and summary["solve_ms"] > 0


def test_cli_choices_cover_every_primitive():
    assert PRIMITIVES == [*Primitive.choices(), "kick_at", "random"]


# ----------------------------------------------------------------- argument errors (subprocess)
def test_unknown_primitive_names_the_choices():
    r = _cli("--primitive", "dance")
    assert r.returncode != 0
    assert "Traceback" not in r.stderr
    line = _error_line(r.stderr)
    assert "dance" in line
    for choice in PRIMITIVES:
        assert choice in line, f"{choice!r} missing from {line!r}"


@pytest.mark.parametrize("flag, value", [("--seconds", "-1"), ("--robots", "0")])
def test_bad_number_names_the_flag(flag, value):
    r = _cli("--primitive", "stay", flag, value)
    assert r.returncode != 0
    assert "Traceback" not in r.stderr
    assert flag in _error_line(r.stderr)


# ----------------------------------------------------------------- the seeded random schedule
DETERMINISM_SEED = 3  # STAY, then WALK from 1.09 s: a switch inside 1.5 s, and walking
_RUN_TRIAL_JSON = ("import json, sys; from nao_wbc.trial import run_trial; "
                   "print('SUMMARY ' + json.dumps(run_trial('random', 1.5, 1, int(sys.argv[1]))))")


def _run_trial_in_fresh_process(seed: int) -> dict:
    r = subprocess.run([sys.executable, "-c", _RUN_TRIAL_JSON, str(seed)],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    line = next(ln for ln in r.stdout.splitlines() if ln.startswith("SUMMARY "))
    return json.loads(line.removeprefix("SUMMARY "))


def test_random_same_seed_reproducible_across_processes():
    a = _run_trial_in_fresh_process(DETERMINISM_SEED)
    b = _run_trial_in_fresh_process(DETERMINISM_SEED)
    assert _without_timing(a) == _without_timing(b)
    assert a.keys() == b.keys()


# PlaCo's solve differs by ~1e-15 between solver instances in one process; the controller rounds its
# targets (and the initial posture) to 1e-9 rad so that this holds.
def test_random_same_seed_identical_in_process():
    a = run_trial("random", 4.0, 1, DETERMINISM_SEED)
    b = run_trial("random", 4.0, 1, DETERMINISM_SEED)
    assert _without_timing(a) == _without_timing(b)


def test_random_different_seeds_differ():
    # Seed 0: STAY, KICK from 1.17 s (the kick runs to ~3.0 s, then 0.3 s stand), WALK from ~3.3 s.
    # Seed 5: KICK from 0 s, then STAY from 2.52 s. Over 3 s neither walks (both ~0 m/s); over 5 s
    # seed 0 walks ~0.3 m (~0.06 m/s) and seed 5 stays near 0. The margin dwarfs solver noise.
    a = run_trial("random", 5.0, 1, 0)
    b = run_trial("random", 5.0, 1, 5)
    assert a["falls"] == 0 and b["falls"] == 0
    speed_gap = abs(a["forward_speed_mps"] - b["forward_speed_mps"])
    yaw_gap = abs(a["yaw_rate_radps"] - b["yaw_rate_radps"])
    assert speed_gap > 0.02 or yaw_gap > 0.05, (a, b)


@pytest.mark.parametrize(("args", "named"), [
    (["--primitive", "walk", "--vx", "1.0"], "forward speed"),
    (["--primitive", "walk", "--vy", "nan"], "velocity must be 3 finite numbers"),
    (["--primitive", "kick", "--wz", "1.0"], "--vx/--vy/--wz are for --primitive walk"),
    (["--primitive", "walk", "--strength-m", "2"], "--strength-m is for --primitive kick or kick_at"),
    (["--primitive", "kick_at", "--strength-m", "-1"], "strength_m must be a positive distance"),
    (["--primitive", "walk", "--push-n", "-1"], "--push-n must be a positive, finite impulse"),
    (["--primitive", "stay", "--push-n", "inf"], "--push-n must be a positive, finite impulse"),
])
def test_bad_skill_input_names_the_field(capsys, args, named):
    with pytest.raises(SystemExit) as exit_info:
        main([*args, "--seconds", "0.1"])
    assert exit_info.value.code == 2
    assert named in capsys.readouterr().err


@pytest.mark.parametrize("vy", [0.2, -0.2])
def test_omnidirectional_walk_goes_sideways_at_full_speed(vy):
    r = run_trial("walk", 6.0, 1, 0, velocity=(0.0, vy, 0.0))
    assert r["falls"] == 0 and r["pushes_felt"] == 0  # its own sway is not taken for a push
    assert r["sideways_speed_mps"] * math.copysign(1.0, vy) > 0.18  # measured: 0.200 each way
    assert abs(r["forward_speed_mps"]) < 0.03


def test_kick_at_walks_up_and_kicks_toward_the_target():
    r = run_trial("kick_at", 40.0, 1, 0)
    assert r["falls"] == 0
    assert r["kicks"] >= 2
    assert r["kick_success_rate"] >= 0.5
    assert r["time_to_contact_s"]["median"] < 8.0


def test_kick_at_keeps_seeing_a_ball_the_walk_up_touched():
    """The robot sees the ball every SIGHTING_PERIOD_S until it commits, a ball it nudged on the way too (as the
    physics world sends it every tick): sightings that stopped at the first touch left it to line up on where
    the ball had been and kick the air."""
    squad = Squad(1, balls=1)
    track = KickAtTrack(phase="approach", timer_s=0.5 - CONTROL_DT_S, contact_s=0.3)
    squad.place_ball(0, *(squad.robots[0].position_xy() + np.array([0.4, 0.0])))
    track.start_xy = squad.ball_xy(0) - np.array([0.05, 0.0])  # it has been pushed 5 cm since it was placed
    sent = []
    squad.set_command = lambda i, command: sent.append(command)
    _kick_at_tick(squad, 0, track, np.random.default_rng(0), None)
    assert len(sent) == 1 and sent[0].primitive is Primitive.KICK
    assert sent[0].ball_xy_m[0] == pytest.approx(0.4, abs=0.01)  # where the ball lies now


def test_a_push_trial_counts_the_pushes_survived_and_a_hard_one_fells():
    gentle = run_trial("stay", 12.0, 2, 0, push_ns=1.0)
    assert gentle["pushes"] >= 4 and gentle["pushes_survived"] == gentle["pushes"] and gentle["falls"] == 0
    hard = run_trial("stay", 12.0, 2, 0, push_ns=6.0)  # 1.15 m/s on the torso: no ankle holds that
    assert hard["falls"] > 0 and hard["pushes_survived"] < hard["pushes"]

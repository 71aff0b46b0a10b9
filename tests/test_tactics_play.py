"""The full match (tactics.play, examples/match.py): physics through the policy server, checked requests, the
progress line, the example's --help and its '' for no recording, and the same seed giving the same match to the
bit in fresh processes."""

from __future__ import annotations

import dataclasses
import importlib.util
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

import envs
from envs.scripted import SCRIPTED_TEAMS, scripted_team
from tactics.checkpoint import ALGOS
from tactics.play import MatchRequest, check_request, play_match, statistics_table
from tactics.serve import PolicyServer, PortInUseError


def _no_physics(monkeypatch):
    def forbidden(*args, **kwargs):
        raise AssertionError("the physics was built before the request was checked")

    monkeypatch.setattr(envs, "make_match", forbidden)


def test_a_short_physics_match_through_the_server_produces_statistics(tmp_path, capsys):
    html = tmp_path / "match.html"
    summary = play_match(MatchRequest(home="chaser", away="formation", minutes=20 / 60, html=html))
    assert summary["ticks"] == 100  # 20 s of 0.2 s decision ticks
    assert len(summary["teams"]) == 2 and len(summary["mean_ball_distance_m"]) == 8
    control = [t["ball_control_pct"] for t in summary["teams"]]
    assert sum(control) == pytest.approx(100.0)  # somebody controlled the ball, and the shares add up
    assert summary["default_commands"] == 0  # lock-step: every robot got the policy's command every tick
    assert html.exists() and html.stat().st_size > 1_000_000
    table = statistics_table(summary)
    assert "chaser (blue)" in table and "formation (red)" in table
    home, away = summary["teams"]
    assert f"| referee placements | {home['referee_placements']} | {away['referee_placements']} |" in table
    assert all(0 <= t["referee_placements"] <= t["falls"] for t in summary["teams"])
    last_line = re.split(r"[\r\n]", capsys.readouterr().err.strip())[-1]  # the progress line, as it ended
    assert (f"sim 00:20 / 00:20 | chaser {home['goals_for']}-{away['goals_for']} formation | "
            f"falls {home['falls']}-{away['falls']} |") in last_line


def test_same_seed_same_match():
    req = MatchRequest(home="chaser", away="chaser", minutes=0.1, html=None, team_size=2, progress=False)
    first, second = play_match(req), play_match(req)
    assert first == second


# Plays a match (MatchRequest fields as JSON in argv[1]) and prints, as JSON, the md5 of the physics state
# (qpos, qvel, ctrl: the sign of a zero target included) after every control tick, and the summary.
_FINGERPRINT = """
import hashlib, json, sys
import envs
from tactics.play import MatchRequest, play_match
ticks, make_match = [], envs.make_match
def fingerprinted_match(*args, **kwargs):
    match = make_match(*args, **kwargs)
    state = lambda d: d.qpos.tobytes() + d.qvel.tobytes() + d.ctrl.tobytes()
    match.world.control_tick_listeners.append(lambda d, time_s: ticks.append(hashlib.md5(state(d)).hexdigest()))
    return match
envs.make_match = fingerprinted_match
summary = play_match(MatchRequest(**json.loads(sys.argv[1])))
print(json.dumps({"ticks": ticks, "summary": summary}))
"""


def _fingerprint_in_a_fresh_process(req: MatchRequest) -> dict:
    fields = {**dataclasses.asdict(req), "html": None, "progress": False}
    run = subprocess.run([sys.executable, "-c", _FINGERPRINT, json.dumps(fields)], capture_output=True, text=True,
                         check=True, cwd=Path(__file__).parent.parent)
    return json.loads(run.stdout.splitlines()[-1])


def _assert_same_match(first: dict, second: dict) -> None:
    assert len(first["ticks"]) == len(second["ticks"]) > 0
    differ = [i for i, (a, b) in enumerate(zip(first["ticks"], second["ticks"], strict=True)) if a != b]
    assert not differ, f"the physics state first differs after control tick {differ[0]} of {len(first['ticks'])}"
    assert first["summary"] == second["summary"]


def test_same_seed_same_match_to_the_bit_in_two_processes():
    """The controllers' stand pose drew on process-wide C random state (seeded from the clock): two processes
    differed from the first tick, in the sign of zero targets and the last bits of the state, and ~40 s in a
    robot's heading differed enough for the match to go another way. The state must match from the first tick."""
    req = MatchRequest(home="chaser", away="formation", minutes=2 / 60, team_size=2, seed=3)
    _assert_same_match(_fingerprint_in_a_fresh_process(req), _fingerprint_in_a_fresh_process(req))


@pytest.mark.slow
def test_the_readme_match_replays_to_the_bit_in_two_processes():
    """examples/match.py --home mfac --away formation --minutes 2 --seed 1, twice (about a minute each)."""
    req = MatchRequest(home="mfac", away="formation", minutes=2.0, seed=1)
    _assert_same_match(_fingerprint_in_a_fresh_process(req), _fingerprint_in_a_fresh_process(req))


@pytest.mark.parametrize("changes, message", [
    ({"home": "nobody"}, "formation"),  # the error lists the choices
    ({"minutes": 0}, "minutes must be in"),
    ({"minutes": float("nan")}, "minutes must be in"),
    ({"mode": "fast"}, "mode must be one of"),
])
def test_bad_requests_fail_before_any_physics(monkeypatch, changes, message):
    _no_physics(monkeypatch)
    with pytest.raises(ValueError, match=message):
        play_match(MatchRequest(html=None, **changes))


def test_an_unwritable_recording_fails_before_any_physics(monkeypatch, tmp_path):
    _no_physics(monkeypatch)
    with pytest.raises(ValueError, match="does not exist"):
        check_request(MatchRequest(home="chaser", away="static", html=tmp_path / "no" / "match.html"))


def test_a_port_in_use_fails_before_any_physics(monkeypatch):
    with PolicyServer(scripted_team("static")) as taken:
        _no_physics(monkeypatch)
        with pytest.raises(PortInUseError, match="already in use"):
            play_match(MatchRequest(home="chaser", away="static", html=None, port=taken.port))


def _example():
    """examples/match.py as a module (examples/ is not a package)."""
    path = Path(__file__).parent.parent / "examples" / "match.py"
    spec = importlib.util.spec_from_file_location("match_example", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_example_names_a_bad_team_and_lists_the_choices(capsys):
    with pytest.raises(SystemExit):
        _example().main(["--home", "nobody", "--html", ""])
    err = capsys.readouterr().err
    assert "nobody" in err and "formation" in err


def test_the_example_takes_a_team_size_and_refuses_one_the_field_cannot_hold(capsys):
    assert _example().parse_args(["--team-size", "11", "--html", ""]).team_size == 11
    for size in ("0", "40"):
        with pytest.raises(SystemExit) as exit_info:
            _example().parse_args(["--team-size", size, "--html", ""])
        assert exit_info.value.code == 2 and f"team_size must be in 1..11, got {size}" in capsys.readouterr().err


def test_the_example_takes_an_empty_html_as_no_recording():
    assert _example().parse_args(["--home", "chaser", "--away", "static", "--html", ""]).html is None


def test_the_example_help_shows_usage_defaults_and_team_choices(capsys):
    with pytest.raises(SystemExit):
        _example().main(["--help"])
    text = " ".join(capsys.readouterr().out.split())  # argparse wraps lines at the terminal's width
    d = MatchRequest()
    assert text.startswith("usage: python examples/match.py [-h] [--home TEAM]")
    for option, default in [("--home", d.home), ("--away", d.away), ("--minutes", d.minutes), ("--html", d.html),
                            ("--seed", d.seed), ("--mode", d.mode), ("--port", d.port)]:
        help_of_option = text.split(f" {option} ")[-1].split(" --")[0]  # from its entry to the next option's
        assert f"(default: {default})" in help_of_option, option
    assert all(name in text for name in (*ALGOS, *SCRIPTED_TEAMS))

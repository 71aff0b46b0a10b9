"""bench/kick_strength.py: its arguments, and how it pools the trials of several seeds."""

from __future__ import annotations

import importlib.util
import math
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent


def _bench():
    spec = importlib.util.spec_from_file_location("kick_strength", REPO / "bench" / "kick_strength.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_pooled_figures_weigh_each_seed_by_its_kicks_and_skip_a_seed_without_one():
    bench = _bench()
    runs = [{"kicks": 0, "ball_travel_m": None, "falls": 0}, {"kicks": 3, "ball_travel_m": 2.0, "falls": 1},
            {"kicks": 1, "ball_travel_m": 4.0, "falls": 0}]
    assert bench._pooled(runs) == (2.5, 4, 1)
    assert math.isnan(bench._pooled_mean(runs[:1], "ball_travel_m"))


@pytest.mark.parametrize("args, message", [
    (["--seeds", "0,x"], "--seeds must be integers"),
    (["--walk-up", "--seconds", "0"], "--seconds must be positive"),
    (["--walk-up", "--strengths", "1,-2"], "--strengths must be positive"),
    (["--in-walk"], "give --measure-table too"),
])
def test_bad_arguments_are_refused_before_any_trial(args, message):
    run = subprocess.run([sys.executable, str(REPO / "bench" / "kick_strength.py"), *args], capture_output=True,
                         text=True, timeout=120)
    assert run.returncode != 0 and message in run.stderr


def test_the_kick_from_a_walk_table_pools_only_the_kicks_from_the_walk(monkeypatch, capsys):
    bench = _bench()
    seeds = [{"in_walk_kicks": 3, "in_walk_ball_travel_m": 2.0, "kicks": 5, "falls": 0},
             {"in_walk_kicks": 1, "in_walk_ball_travel_m": 4.0, "kicks": 2, "falls": 1}]
    runs = iter(seeds * len(bench.K.IN_WALK_ROLL_OUT))
    asked = []

    def trial(walk_up, seconds, seed, kick):
        asked.append(kick.in_walk.contact_mps)
        return next(runs)

    monkeypatch.setattr(bench, "_trial", trial)
    assert bench.measure_in_walk_table(10.0, [0, 1], as_json=False) == 0
    out = capsys.readouterr().out
    assert asked == [v for _, v in bench.K.IN_WALK_ROLL_OUT for _ in (0, 1)]  # each contact speed, each seed
    assert "roll-out 2.50 m" in out and "4 kicks from the walk of 7, 1 falls" in out

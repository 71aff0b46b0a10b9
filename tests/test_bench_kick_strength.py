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
])
def test_bad_arguments_are_refused_before_any_trial(args, message):
    run = subprocess.run([sys.executable, str(REPO / "bench" / "kick_strength.py"), *args], capture_output=True,
                         text=True, timeout=120)
    assert run.returncode != 0 and message in run.stderr

"""bench/match_compare.py: the whole match of this checkout against another, alternated or played at once."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def _compare(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(REPO / "bench" / "match_compare.py"), *args], capture_output=True,
                          text=True, timeout=300)


@pytest.mark.parametrize("how", ["one at a time", "together"])
def test_a_checkout_compared_with_itself_plays_each_round_on_both_sides(how):
    cores = sorted(os.sched_getaffinity(0))
    if how == "together" and len(cores) < 2:
        pytest.skip("--together needs two cores")
    where = ["--together"] if how == "together" else ["--core", str(cores[0])]
    run = _compare(str(REPO), "--seconds", "0.5", "--rounds", "2", *where, "--json")
    assert run.returncode == 0, run.stderr
    result = json.loads(run.stdout.splitlines()[-1])
    for side in ("this", "other"):
        assert len(result[side]["wall_s"]) == 2 and all(w > 0 for w in result[side]["wall_s"])
        assert result[side]["best_rtf"] >= result[side]["median_rtf"] > 0
    assert result["best_ratio"] == result["this"]["best_rtf"] / result["other"]["best_rtf"]


def test_the_comparison_names_what_it_cannot_compare_with(tmp_path):
    run = _compare(str(tmp_path))
    assert run.returncode != 0 and str(tmp_path) in run.stderr and "no bench/match.py" in run.stderr
    not_mine = max(os.sched_getaffinity(0)) + 1
    run = _compare(str(REPO), "--core", str(not_mine))
    assert run.returncode != 0 and f"--core {not_mine}" in run.stderr
    run = _compare(str(REPO), "--rounds", "0")
    assert run.returncode != 0 and "--rounds" in run.stderr

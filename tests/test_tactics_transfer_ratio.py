"""The transfer ratio: per-minute margins over seed pairs, a bootstrap interval that is honest about a tactical
margin near zero, seed-by-seed changes, and bad input named."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tactics.transfer_ratio import main, per_minute_pairs, read_rows, seed_by_seed, transfer_ratio


def _rows(goal_differences, length_s=300.0, algo="mfac"):
    """A side-balanced evaluation's rows: the first half from one side, the second replaying the same seeds."""
    half = len(goal_differences) // 2
    return [{"algo": algo, "match": k % half, "side": k // half, "match_length_s": length_s,
             "goal_difference": gd} for k, gd in enumerate(goal_differences)]


def test_pairs_are_per_minute_means_of_a_seeds_two_matches():
    pairs = per_minute_pairs(_rows([1, 2, 3, 0, 0, 1], length_s=120.0))
    np.testing.assert_allclose(pairs, [0.5 * 0.5, 1.0 * 0.5, 2.0 * 0.5])  # (1+0)/2, (2+0)/2, (3+1)/2 over 2 min
    with pytest.raises(ValueError, match="one match length"):
        per_minute_pairs(_rows([1, 2])[:1] + _rows([1, 2], length_s=60.0)[1:])


def test_the_ratio_and_its_interval():
    rng = np.random.default_rng(1)
    tactical = _rows(list(rng.integers(0, 4, 50)), length_s=600.0)  # about +1.5 a match, +0.15 a minute
    physics = _rows([2 * x for x in rng.integers(0, 4, 20)], length_s=300.0)  # about +3 a match, +0.6 a minute
    r = transfer_ratio(physics, tactical, resamples=4000)
    expected = np.mean([row["goal_difference"] for row in physics]) / 5 / (
        np.mean([row["goal_difference"] for row in tactical]) / 10)
    assert r["ratio"] == pytest.approx(expected)
    low, high = r["ratio_95"]
    assert low < r["ratio"] < high and r["tactical_at_or_below_zero"] == 0.0
    assert transfer_ratio(physics, tactical, resamples=4000) == r  # seeded


def test_a_tactical_margin_near_zero_gives_no_interval():
    level = _rows([1, -1, 0, 1, -1, 0, 0, 0, 1, -1])  # level in the tactical world
    r = transfer_ratio(_rows([2, 1, 2, 1]), level, resamples=2000)
    assert r["ratio_95"] == [None, None] and r["tactical_at_or_below_zero"] > 0.025


def test_seed_by_seed_change_pairs_the_same_seeds():
    change = seed_by_seed(_rows([2, 2, 0, 0]), _rows([1, 1, 1, 1]))
    assert change["mean"] == pytest.approx(0.0) and change["n"] == 2  # (2+0)/2 - 1 and (2+0)/2 - 1
    with pytest.raises(ValueError, match="pair the same seeds"):
        seed_by_seed(_rows([2, 2, 0, 0]), _rows([1, 1]))


def test_the_cli_reads_rows_files_and_names_bad_input(tmp_path, capsys):
    phys, tac = tmp_path / "p.jsonl", tmp_path / "t.jsonl"
    phys.write_text("\n".join(json.dumps(r) for r in _rows([2, 1, 3, 1, 2, 1, 0, 2])))
    tac.write_text("\n".join(json.dumps(r) for r in _rows([1, 0, 2, 1, 1, 0, 1, 2], length_s=600.0)))
    assert main(["--physics", str(phys), "--tactical", str(tac), "--json"]) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert set(out) == {"mfac"} and out["mfac"]["ratio"] > 0
    bad = tmp_path / "bad.jsonl"
    bad.write_text('{"algo": "mfac"}\n')
    for argv, message in ((["--physics", str(bad), "--tactical", str(tac)], "bad.jsonl:1: not an evaluation row"),
                          (["--physics", str(phys), "--tactical", str(tmp_path / "none")], "no such rows file"),
                          (["--physics", str(phys), "--tactical", str(tac), "--algo", "ppo"], "no rows for 'ppo'")):
        with pytest.raises(SystemExit):
            main(argv)
        assert message in capsys.readouterr().err
    assert read_rows(phys)["mfac"][0]["goal_difference"] == 2

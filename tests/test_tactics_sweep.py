"""The seed sweep (`tactics.sweep`): seed ranges, the shipped recipes, a tiny sweep that trains, evaluates and
writes the seed table, --resume that keeps finished runs and their evaluations and plays only what is missing,
and the comparisons behind an ordering of methods."""

from __future__ import annotations

import json

import pytest

from tactics.sweep import (
    SEED_METRICS,
    SweepArgs,
    compare_methods,
    main,
    ordering,
    over_seeds,
    parse_seeds,
    shipped_recipe,
    sweep_main,
)
from tactics.train import TrainArgs


def test_seed_ranges_and_bad_ones():
    assert parse_seeds("0-4") == [0, 1, 2, 3, 4]
    assert parse_seeds("1,3, 7") == [1, 3, 7] and parse_seeds("2") == [2] and parse_seeds("0-1,5") == [0, 1, 5]
    with pytest.raises(ValueError, match="runs backwards; write 2-5"):
        parse_seeds("5-2")
    with pytest.raises(ValueError, match="--seeds must be numbers like 0-4"):
        parse_seeds("a-b")
    with pytest.raises(ValueError, match="twice"):
        parse_seeds("0-2,1")


def test_bad_sweep_options_are_usage_errors(capsys, tmp_path):
    for argv, says in ((["--seeds", "5-2"], "runs backwards"), (["--seeds", "0", "--workers", "0"], "--workers"),
                       (["--seeds", "0", "--algo", "sac"], "unknown algorithm 'sac'"),
                       (["--seeds", "0", "--opponents", "formation,static"], "--opponents must be names among"),
                       (["--seeds", "0", "--opponents", "chaser,chaser"], "--opponents must be each named once")):
        with pytest.raises(SystemExit) as exit_info:
            main(["--algo", "ppo", "--out", str(tmp_path), *argv])
        assert exit_info.value.code == 2 and says in capsys.readouterr().err


def test_the_recipe_is_the_shipped_models_own():
    recipe = shipped_recipe("dqn")
    assert isinstance(recipe, TrainArgs) and recipe.opponent == "mixed" and recipe.steps == 24_000_000


def test_a_tiny_sweep_trains_evaluates_writes_the_table_and_resumes(tmp_path, capsys):
    args = dict(algo="ppo", out=str(tmp_path), steps=8192, eval_matches=2)
    first = sweep_main(SweepArgs(seeds="0", **args))
    model = tmp_path / "ppo_s0" / "model.pt"
    assert model.is_file() and (tmp_path / "ppo_s0" / "tb").is_dir()
    assert set(first["runs"]) == {"ppo_s0_formation", "ppo_s0_chaser"}
    assert first["over_seeds"]["ppo_formation"]["goal_difference"]["ci95"] is None  # one seed: no interval
    with pytest.raises(SystemExit, match="pass --resume"):
        sweep_main(SweepArgs(seeds="0-1", **args))  # nothing is overwritten
    stamp = model.stat().st_mtime_ns
    capsys.readouterr()
    table = sweep_main(SweepArgs(seeds="0-1", resume=True, opponents="chaser", **args))
    said = capsys.readouterr().out
    assert "2 runs in" in said and model.stat().st_mtime_ns == stamp  # seed 0 kept as it was
    assert "1 evaluations kept from an earlier sweep, 1 to play" in said  # seed 0's against chaser
    assert table["runs"]["ppo_s0_chaser"] == first["runs"]["ppo_s0_chaser"]
    assert (tmp_path / "ppo_s1" / "model.pt").is_file()
    assert set(table["over_seeds"]) == {"ppo_chaser"}  # the one opponent asked for
    chaser = table["over_seeds"]["ppo_chaser"]
    assert chaser["goal_difference"]["n"] == 2 and chaser["goal_difference"]["ci95"] is not None
    assert set(chaser) == set(SEED_METRICS)
    text = (tmp_path / "seeds.md").read_text()
    assert "| ppo | 1 | chaser |" in text and "--opponents chaser`" in text  # the command whole, in one span
    assert_tables_well_formed(text)
    assert json.loads((tmp_path / "seeds.json").read_text()) == table
    again = sweep_main(SweepArgs(seeds="0-1", resume=True, opponents="chaser", **args))
    assert "2 evaluations kept from an earlier sweep, 0 to play" in capsys.readouterr().out and again == table


def assert_tables_well_formed(text: str) -> None:
    """Every markdown table's rule has as many columns as its header (else it does not render as a table)."""
    lines = text.splitlines()
    rules = [k for k, line in enumerate(lines) if line.startswith("|---")]
    assert len(rules) >= 3  # the runs, the means over seeds, the pairs
    for k in rules:
        assert lines[k].count("|") == lines[k - 1].count("|"), (lines[k - 1], lines[k])
        body = [line for line in lines[k + 1:k + 3] if line.startswith("|")]  # one method has no pairs
        assert all(line.count("|") == lines[k - 1].count("|") for line in body), (lines[k - 1], body)


def fake_runs(goal_differences: dict[str, list[float]]) -> dict[str, dict]:
    """Sweep runs whose every metric is the seed's goal difference, for each method and opponent."""
    return {f"{algo}_s{s}_{o}": {m: {"mean": gd, "ci95": 0.1, "n": 50} for m in SEED_METRICS}
            for algo, gds in goal_differences.items() for s, gd in enumerate(gds) for o in ("formation", "chaser")}


def test_methods_are_ordered_only_where_their_seeds_intervals_separate_them():
    gds = {"mfac": [4.0, 4.4, 3.8, 4.2, 4.1], "ppo": [3.5, 5.0, 2.6, 3.4, 4.2], "dqn": [0.9, 1.1, 1.0, 1.3, 0.8]}
    runs, seeds = fake_runs(gds), list(range(5))
    ahead = compare_methods(runs, "mfac", "dqn", seeds, "formation")
    assert ahead["verdict"] == "mfac" and ahead["low"] > 0 and abs(ahead["difference"] - 3.08) < 1e-9
    behind = compare_methods(runs, "dqn", "mfac", seeds, "formation")  # the same pair the other way round
    assert behind["verdict"] == "mfac" and abs(behind["low"] + ahead["high"]) < 1e-9
    assert compare_methods(runs, "mfac", "ppo", seeds, "formation")["verdict"] == "level"  # ppo's seeds spread
    comparisons = {f"{a}-{b}_formation": compare_methods(runs, a, b, seeds, "formation")
                   for a, b in (("mfac", "ppo"), ("mfac", "dqn"), ("ppo", "dqn"))}
    means = over_seeds(runs, list(gds), seeds, ["formation"])
    assert ordering(means, comparisons, list(gds), "formation") == "mfac ~ ppo > dqn"
    one_seed = compare_methods(runs, "mfac", "dqn", [0], "formation")
    assert one_seed["verdict"] == "no interval" and one_seed["low"] is None

"""The seed sweep (`tactics.sweep`): seed ranges, the shipped recipes, a tiny sweep that trains, evaluates and
writes the seed table, and --resume that keeps finished runs and trains only what is missing."""

from __future__ import annotations

import json

import pytest

from tactics.sweep import SweepArgs, main, parse_seeds, shipped_recipe, sweep_main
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
                       (["--seeds", "0", "--algo", "sac"], "unknown algorithm 'sac'")):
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
    assert first["over_seeds"]["ppo_formation"]["ci95"] is None  # one seed: no interval
    with pytest.raises(SystemExit, match="pass --resume"):
        sweep_main(SweepArgs(seeds="0-1", **args))  # nothing is overwritten
    stamp = model.stat().st_mtime_ns
    capsys.readouterr()
    table = sweep_main(SweepArgs(seeds="0-1", resume=True, **args))
    assert "2 runs in" in capsys.readouterr().out and model.stat().st_mtime_ns == stamp  # seed 0 kept as it was
    assert (tmp_path / "ppo_s1" / "model.pt").is_file()
    assert table["over_seeds"]["ppo_chaser"]["n"] == 2 and table["over_seeds"]["ppo_chaser"]["ci95"] is not None
    text = (tmp_path / "seeds.md").read_text()
    assert "| ppo | 1 | chaser |" in text and json.loads((tmp_path / "seeds.json").read_text()) == table

"""Plots and shipping from real (tiny) runs: the PNGs the issue lists, model cards from the run's record."""

from __future__ import annotations

import json
import os

import pytest

from tactics.plots import PlotArgs, make_plots, running_mean, sliding
from tactics.ship import model_card
from tactics.train import TrainArgs, train


def test_long_term_average_and_window_by_hand():
    assert list(running_mean([1.0, 3.0, 2.0])) == pytest.approx([1.0, 2.0, 2.0])
    assert list(sliding([1.0, 3.0, 5.0], 2, max)) == [1.0, 3.0, 5.0]


@pytest.fixture(scope="module")
def tiny_runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("runs")
    for algo in ("dqn", "ppo", "mfac"):
        train(TrainArgs(algo=algo, opponent="static", steps=3_072, seed=0, out=str(root / algo), matches=4,
                        checkpoint_every=100_000, eval_every=0, log_every=4, progress=False))
    return root


def test_plots_from_training_logs_and_evaluation(tiny_runs, tmp_path):
    results = tmp_path / "evaluation.json"
    results.write_text(json.dumps({"mfac": {f"distance_R{k}": {"mean": 0.5 + k, "ci95": 0.1} for k in range(4)}}))
    written = make_plots(PlotArgs(runs=str(tiny_runs), results=str(results), out=str(tmp_path / "plots")))
    names = {p.name for p in written}
    assert names == {"long_term_reward.png", "ac_vs_mfac.png", "reward_std_variance.png", "robot_rewards.png",
                     "defender_distance.png"}
    assert all(p.stat().st_size > 5_000 for p in written)  # a drawn figure, not an empty canvas


def test_model_card_states_command_steps_wall_time_and_seed(tiny_runs):
    run = json.loads((tiny_runs / "ppo" / "run.json").read_text())
    card = model_card("ppo", run, None, "")
    assert "agent-steps: 3,072" in card and "seed 0" in card and "min of training" in card
    assert "python -m tactics.evaluate --algo ppo" in card  # not evaluated yet, and says how
    assert run["cpus"] == sorted(os.sched_getaffinity(0)) and run["machine_cpus"] == os.cpu_count()


def test_model_card_states_the_cpus_the_run_recorded():
    """The card's command carries the taskset the run ran under, from its record, and no other."""
    run = {"train_args": {"matches": 8, "opponent": "static", "seed": 3, "team_size": 2, "threads": 1},
           "settings": {}, "command": "python -m tactics.train --algo ppo", "steps": 10, "train_wall_s": 60.0}
    pinned = model_card("ppo", {**run, "cpus": [1], "machine_cpus": 2}, None, "")
    assert "`taskset -c 1 python -m tactics.train --algo ppo`" in pinned
    assert "1 of this 2-core machine's cores, taskset" in pinned and "2 learning robots each" in pinned
    free = model_card("ppo", {**run, "cpus": [0, 1], "machine_cpus": 2}, None, "")
    assert "taskset" not in free and "on all 2 cores" in free
    unknown = model_card("ppo", run, None, "")
    assert "taskset" not in unknown and "CPUs not recorded" in unknown

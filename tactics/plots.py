"""Plots: python -m tactics.plots [--runs results/training] [--results results/evaluation.json] [--out docs/plots].

PNGs of the paper's figures from the training logs (each run's tb/progress.csv, written by tactics.train)
and evaluation (the JSON that `python -m tactics.evaluate --json` printed last, saved to a file):
- long_term_reward.png: long-term average training reward per tick over training, DQN, PPO, HRL;
- ac_vs_mfac.png: the same, AC against MF-AC;
- reward_std_variance.png: standard deviation and variance of the reward over training, DQN against PPO
  (over a sliding window of logged points);
- robot_rewards.png: each robot's (R0-R3) own training reward per match over training, per method (runs
  logged before that existed show the env's reward, which the team shares);
- defender_distance.png: each robot's mean distance to the ball in evaluation, per method.
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from tactics.cli import parse_into  # noqa: E402

LABELS = {"dqn": "DQN", "ppo": "PPO", "hrl": "HRL", "ac": "AC", "mfac": "MF-AC"}


def progress_parts(tb_dir: Path) -> list[Path]:
    """A run's CSV logs in training order: the parts kept at resumes (`tactics.train.keep_earlier_log`), then
    progress.csv."""
    return [*sorted(tb_dir.glob("progress.resumed_at_*.csv")), tb_dir / "progress.csv"]


def read_progress(path: Path) -> dict[str, np.ndarray]:
    """Columns of an SB3 progress.csv, and of the parts before it if the run was resumed, as float arrays
    (missing cells NaN)."""
    rows = []
    for part in progress_parts(path.parent):
        if part.is_file():
            with open(part, newline="") as f:
                rows += list(csv.DictReader(f))
    keys = {k for r in rows for k in r}
    return {k: np.array([float(r[k]) if r.get(k) not in (None, "") else np.nan for r in rows]) for k in keys}


def agent_steps(progress: dict[str, np.ndarray]) -> np.ndarray:
    """The agent-step count of every row: tactics' own time/agent_steps where the log has it (SB3's
    time/total_timesteps counts DQN's held choices, not ticks), else SB3's; rows without one are interpolated
    between their neighbours (rows are written in training order)."""
    rows = len(next(iter(progress.values()))) if progress else 0
    x = np.full(rows, np.nan)
    key = "time/agent_steps" if "time/agent_steps" in progress else "time/total_timesteps"
    if key in progress:
        x = np.asarray(progress[key], dtype=float)
    known = np.isfinite(x)
    if known.sum() < 2:
        return x
    return np.interp(np.arange(rows), np.nonzero(known)[0], x[known])


def series(progress: dict[str, np.ndarray], key: str) -> tuple[np.ndarray, np.ndarray]:
    """(agent-steps, values) of the rows where key was logged."""
    if key not in progress:
        return np.array([]), np.array([])
    x, y = agent_steps(progress), progress[key]
    ok = np.isfinite(x) & np.isfinite(y)
    return x[ok], y[ok]


def running_mean(values: np.ndarray) -> np.ndarray:
    """The long-term average: mean of everything up to each point."""
    return np.cumsum(values) / np.arange(1, len(values) + 1) if len(values) else values


def sliding(values: np.ndarray, window: int, fn) -> np.ndarray:
    return np.array([fn(values[max(0, i - window + 1): i + 1]) for i in range(len(values))])


def _reward_plot(runs: dict, algos: tuple[str, ...], path: Path, title: str) -> None:
    fig, ax = plt.subplots(figsize=(6, 4))
    for algo in algos:
        if algo in runs:
            x, y = series(runs[algo], "reward/training_reward")
            ax.plot(x, running_mean(y), label=LABELS[algo])
    ax.set(xlabel="agent-steps", ylabel="long-term average reward per tick", title=title)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _std_plot(runs: dict, path: Path, window: int = 20) -> None:
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for algo in ("dqn", "ppo"):
        if algo in runs:
            x, y = series(runs[algo], "reward/training_reward")
            axes[0].plot(x, sliding(y, window, np.std), label=LABELS[algo])
            axes[1].plot(x, sliding(y, window, np.var), label=LABELS[algo])
    axes[0].set(xlabel="agent-steps", ylabel="reward std", title=f"std over {window} logged points")
    axes[1].set(xlabel="agent-steps", ylabel="reward variance", title=f"variance over {window} logged points",
                yscale="log")
    for ax in axes:
        ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _robot_plot(runs: dict, path: Path) -> None:
    algos = [a for a in LABELS if a in runs]
    fig, axes = plt.subplots(1, max(1, len(algos)), figsize=(3.2 * max(1, len(algos)), 3.5), squeeze=False)
    for ax, algo in zip(axes[0], algos, strict=False):
        own = "match/training_reward_R0" in runs[algo]
        key = "match/training_reward_R{k}" if own else "match/reward_R{k}"
        for k in range(4):
            x, y = series(runs[algo], key.format(k=k))
            ax.plot(x, y, marker=".", label=f"R{k}")
        ax.set(title=LABELS[algo] + ("" if own else " (team reward only)"), xlabel="agent-steps")
        ax.legend(fontsize=7)
    axes[0][0].set_ylabel("each robot's training reward per match")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _distance_plot(results: dict, path: Path) -> None:
    algos = [a for a in LABELS if a in results and "distance_R0" in results[a]]
    fig, ax = plt.subplots(figsize=(6, 4))
    width = 0.8 / max(1, len(algos))
    for i, algo in enumerate(algos):
        means = [results[algo][f"distance_R{k}"]["mean"] for k in range(4)]
        errs = [results[algo][f"distance_R{k}"]["ci95"] or 0.0 for k in range(4)]
        ax.bar(np.arange(4) + i * width, means, width, yerr=errs, label=LABELS[algo])
    ax.set_xticks(np.arange(4) + 0.4 - width / 2, [f"R{k}" for k in range(4)])
    ax.set(ylabel="mean distance to ball [m]", title="Each robot's distance to the ball (evaluation)")
    ax.legend(loc="lower center", ncol=len(algos), fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


@dataclass
class PlotArgs:
    """Where the logs are and where the PNGs go."""

    runs: str = "results/training"
    """directory holding one run directory per method (<runs>/<algo>/tb/progress.csv): the shipped runs' logs
    (tactics.ship copies them there), or runs/ for your own"""
    results: str = "results/evaluation.json"
    """evaluation JSON with per-robot distances (tactics.evaluate --json, saved)"""
    out: str = "docs/plots"
    """directory for the PNGs"""


def make_plots(args: PlotArgs) -> list[Path]:
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    logs = {algo: Path(args.runs) / algo / "tb" / "progress.csv" for algo in LABELS}
    runs = {algo: read_progress(path) for algo, path in logs.items() if path.is_file()}
    written = []
    if runs:
        for name, algos, title in (("long_term_reward.png", ("dqn", "ppo", "hrl"), "DQN, PPO and HRL"),
                                   ("ac_vs_mfac.png", ("ac", "mfac"), "AC and MF-AC")):
            _reward_plot(runs, algos, out / name, title)
            written.append(out / name)
        _std_plot(runs, out / "reward_std_variance.png")
        _robot_plot(runs, out / "robot_rewards.png")
        written += [out / "reward_std_variance.png", out / "robot_rewards.png"]
    if Path(args.results).is_file():
        _distance_plot(json.loads(Path(args.results).read_text()), out / "defender_distance.png")
        written.append(out / "defender_distance.png")
    return written


def main(argv: list[str] | None = None) -> None:
    written = make_plots(parse_into(PlotArgs, __doc__.splitlines()[0], argv, prog="python -m tactics.plots"))
    for path in written:
        print(path)
    if not written:
        raise SystemExit("nothing to plot: no <runs>/<algo>/tb/progress.csv and no results JSON found")


if __name__ == "__main__":
    main()

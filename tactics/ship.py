"""Ship a trained run: python -m tactics.ship --run runs/ppo [--evaluation results/evaluation.json].

Copies the run's model to models/<algo>/<algo>.pt (checked to load with weights_only), its training log
(tb/progress.csv) and evaluation log (eval.jsonl) to results/training/<algo>/, and writes the model card
models/<algo>/MODEL_CARD.md from the run's own record (run.json: command, steps, wall time, seed,
settings) and, when given, the evaluation JSON that `python -m tactics.evaluate --json` printed.
"""

from __future__ import annotations

import json
import shutil
from dataclasses import dataclass
from pathlib import Path

from tactics.checkpoint import load_checkpoint
from tactics.cli import parse_into
from tactics.plots import progress_parts
from tactics.policy import MODELS_DIR

RESULTS_DIR = MODELS_DIR.parent / "results"
METHOD_NAMES = {"dqn": "DQN", "ppo": "PPO", "hrl": "HRL (SMDP actor-critic over options)",
                "ac": "AC (plain actor-critic over options)", "mfac": "MF-AC (mean-field actor-critic over options)"}


def _evaluation_lines(algo: str, evaluation: dict | None, source: str, setup: str) -> list[str]:
    if not evaluation or algo not in evaluation:
        return ["Not evaluated yet: run `python -m tactics.evaluate --algo " + algo + " --matches 50`."]
    e = evaluation[algo]

    def cell(key: str, unit: str = "") -> str:
        stat = e[key]
        if stat["mean"] is None or stat["ci95"] is None:
            return "-"
        return f"{stat['mean']:.2f}{unit} ± {stat['ci95']:.2f}"

    return [f"From `{source}`, {setup} (mean ± 95% CI; RESULTS.md has the rest):", "",
            "| goals for | goals against | goal difference | ball control | passes | passing accuracy |",
            "|---|---|---|---|---|---|",
            f"| {cell('goals_for')} | {cell('goals_against')} | {cell('goal_difference')} | "
            f"{cell('ball_control', '%')} | {cell('passes')} | {cell('passing_accuracy', '%')} |"]


def training_command(run: dict) -> str:
    """The command as a person types it (older runs recorded the script path for `python -m tactics.train`)."""
    command = run.get("command") or "python -m tactics.train"
    first, _, rest = command.partition(" ")
    return f"python -m tactics.train {rest}" if first.endswith("tactics/train.py") else command


def where_it_ran(run: dict) -> tuple[str, str]:
    """The taskset prefix of the command as it was run, and the CPUs it trained on, from run.json's record
    (runs from before it was recorded say so rather than guess)."""
    cpus, machine = run.get("cpus"), run.get("machine_cpus")
    if cpus is None or machine is None:
        return "", "CPUs not recorded"
    pinned = len(cpus) < machine
    prefix = f"taskset -c {','.join(str(c) for c in cpus)} " if pinned else ""
    used = f"{len(cpus)} of this {machine}-core machine's cores" if pinned else f"all {machine} cores"
    return prefix, used + (", taskset" if pinned else "")


def model_card(algo: str, run: dict, evaluation: dict | None, source: str, setup: str = "", note: str = "") -> str:
    args = run["train_args"]
    taskset, cpus = where_it_ran(run)
    lines = [f"# {METHOD_NAMES[algo]}: model card", "",
             f"Weights: `models/{algo}/{algo}.pt`, a `tactics.checkpoint` file (state_dicts and JSON metadata; "
             "loads with `torch.load(weights_only=True)`). Use: `tactics.load_policy(\"" + algo + "\")`.", "",
             "## Training", "",
             f"- command: `{taskset}{training_command(run)}`",
             f"- agent-steps: {run['steps']:,d} ({args['matches']} matches in parallel, "
             f"{args.get('team_size', 4)} learning robots each, "
             "one shared parameter set)",
             f"- opponent: `{args['opponent']}`; seed {args['seed']}",
             f"- wall time: {run['train_wall_s'] / 60:.1f} min of training "
             f"(plus {run.get('eval_wall_s', 0.0) / 60:.1f} min of periodic evaluation) on {cpus}, "
             f"{args.get('threads', 1)} torch thread(s)",
             "- observation: `tactics.features` (40 robot-centred numbers from the env's team-frame observation); "
             "reward: `tactics.team_env.TrainingReward` (the env's shaped composite plus ball progress and ball "
             "reach); statistics are always the env's",
             *([f"- note: {note}"] if note else []),
             "", "Settings:", "", "```json", json.dumps(run["settings"], indent=2), "```", "",
             "## Evaluation", "", *_evaluation_lines(algo, evaluation, source, setup), ""]
    return "\n".join(lines)


@dataclass
class ShipArgs:
    """Which run to ship."""

    run: str
    """the run directory (python -m tactics.train --out)"""
    evaluation: str = ""
    """evaluation JSON file (the --json line of python -m tactics.evaluate), for the model card"""
    setup: str = ("against formation, 50 side-balanced matches of 600 s, seed 0: python -m tactics.evaluate "
                  "--algo all --opponent formation --matches 50 --seed 0 --json")
    """how that evaluation was run, for the model card"""
    note: str = ""
    """a line about the training that run.json does not tell (e.g. an earlier part of a resumed run)"""


def ship(args: ShipArgs) -> Path:
    run_dir = Path(args.run)
    run = json.loads((run_dir / "run.json").read_text())
    algo = run["train_args"]["algo"]
    load_checkpoint(run_dir / "model.pt", algo)  # refuses anything that is not a clean checkpoint of algo
    target = MODELS_DIR / algo
    target.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(run_dir / "model.pt", target / f"{algo}.pt")
    logs = RESULTS_DIR / "training" / algo
    (logs / "tb").mkdir(parents=True, exist_ok=True)
    for part in progress_parts(run_dir / "tb"):
        if part.is_file():
            shutil.copyfile(part, logs / "tb" / part.name)
    if (run_dir / "eval.jsonl").is_file():
        shutil.copyfile(run_dir / "eval.jsonl", logs / "eval.jsonl")
    (logs / "run.json").write_text(json.dumps(run, indent=2))
    evaluation = json.loads(Path(args.evaluation).read_text()) if args.evaluation else None
    (target / "MODEL_CARD.md").write_text(model_card(algo, run, evaluation, args.evaluation, args.setup,
                                                                args.note))
    return target


def main(argv: list[str] | None = None) -> None:
    print(ship(parse_into(ShipArgs, __doc__.splitlines()[0], argv, prog="python -m tactics.ship")))


if __name__ == "__main__":
    main()

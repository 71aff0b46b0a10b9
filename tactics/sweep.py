"""Seed sweep: python -m tactics.sweep --algo A[,B...] --seeds 0-4 [--workers N] [--ray-address ADDR] --out DIR.

Trains every method at every seed with its shipped recipe (the `train_args` the shipped model records in
models/<algo>/<algo>.pt: opponent, steps, evaluation and checkpoint intervals; --steps overrides the length),
each run a job of the runner (`tactics.runner`: here with one worker, else Ray tasks), into DIR/<algo>_s<seed>/
as `python -m tactics.train` writes it (checkpoints, TensorBoard, eval.jsonl, model.pt). Then evaluates every
run as RESULTS.md's seed section does (50 side-balanced matches of 600 s against `formation`, match seed 0, and
against `chaser`, match seed 1) and writes DIR/seeds.md (one row per run and opponent, then the mean over
seeds with its 95% interval, Student t) and DIR/seeds.json. --resume continues the runs a killed sweep left:
a finished run (model.pt at the asked steps) is kept, an unfinished one goes on from its checkpoint.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, replace
from functools import partial
from pathlib import Path

from tactics.checkpoint import check_algo, load_checkpoint
from tactics.cli import parse_into, parse_numbers, require
from tactics.evaluate import Evaluation, evaluate_all, mean_ci95, signed_cell, summarise
from tactics.runner import check_ray_address, run_jobs
from tactics.train import TrainArgs, train

# RESULTS.md's seed section: (opponent, match seed) of each evaluation
SEED_EVALUATIONS = (("formation", 0), ("chaser", 1))


def parse_seeds(text: str) -> list[int]:
    """"0-4" -> [0, 1, 2, 3, 4], "1,3,7" and "2" as written (`tactics.cli.parse_numbers`)."""
    return parse_numbers(text, "seeds")


def parse_algos(text: str) -> list[str]:
    algos = [a.strip() for a in text.split(",")]
    for a in algos:
        try:
            check_algo(a)
        except ValueError as err:
            raise ValueError(f"--algo: {err}") from err
    return algos


def shipped_recipe(algo: str) -> TrainArgs:
    """The TrainArgs the shipped model of algo was trained with (its checkpoint's metadata)."""
    from tactics.policy import shipped_policy_path

    _, metadata = load_checkpoint(shipped_policy_path(algo), algo)
    return TrainArgs(**metadata["train_args"])


@dataclass
class SweepArgs:
    """What to sweep."""

    algo: str
    """method, or methods separated by commas (dqn,ppo,hrl,ac,mfac)"""
    seeds: str
    """training seeds: a range 0-4, a list 1,3,7, or one seed"""
    out: str
    """sweep directory: one run directory per method and seed, then seeds.md and seeds.json"""
    workers: int = 1
    """runs trained at once: 1 trains them here, one after another; more start a local Ray (tactics.runner)"""
    ray_address: str = ""
    """host:port of a Ray cluster's head (or auto) to train on"""
    steps: int = 0
    """agent-steps per run (0: each method's shipped recipe)"""
    eval_matches: int = 50
    """matches of each run against each opponent, half on each side"""
    resume: bool = False
    """keep finished runs and continue unfinished ones in --out"""

    def __post_init__(self):
        self.algos, self.seed_list = parse_algos(self.algo), parse_seeds(self.seeds)
        require(self.workers > 0, "workers", "a positive integer", self.workers)
        require(self.steps >= 0, "steps", ">= 0 (0: the shipped recipe's)", self.steps)
        require(self.eval_matches > 0, "eval_matches", "a positive integer", self.eval_matches)
        check_ray_address(self.ray_address or None)


def run_dir(out: Path, algo: str, seed: int) -> Path:
    return out / f"{algo}_s{seed}"


def run_state(path: Path, steps: int) -> str:
    """"done" (model.pt of at least steps), "started" (a checkpoint to go on from) or "new"."""
    model = path / "model.pt"
    if model.is_file() and load_checkpoint(model)[1].get("steps", 0) >= steps:
        return "done"
    return "started" if (path / "checkpoint.pt").is_file() else "new"


def train_run(args: TrainArgs) -> str:
    """One run of the sweep (a runner job): trains, returns where model.pt is."""
    train(args)
    return str(Path(args.out) / "model.pt")


def plan_runs(a: SweepArgs) -> list[TrainArgs]:
    """The TrainArgs of every run still to train; refuses to overwrite a run without --resume."""
    out, todo = Path(a.out), []
    for algo in a.algos:
        recipe = shipped_recipe(algo)
        for seed in a.seed_list:
            path = run_dir(out, algo, seed)
            run = replace(recipe, seed=seed, out=str(path), steps=a.steps or recipe.steps, progress=False,
                          resume=False)
            state = run_state(path, run.steps)
            if state != "new" and not a.resume:
                raise SystemExit(f"{path} holds a run already; pass --resume to keep it and finish the others, "
                                 "or choose another --out")
            if state != "done":
                todo.append(replace(run, resume=state == "started"))
    return todo


def seed_table(rows: dict[tuple[str, int, str], list[dict]], algos: list[str], seeds: list[int],
               matches: int) -> tuple[str, dict]:
    """The markdown of RESULTS.md's seed section and its JSON: each run against each opponent (goal difference
    with its interval, goals for and against, ball control), then each method's mean over seeds."""
    lines = [f"{matches} side-balanced matches of 600 s per run and opponent (match seed: "
             + ", ".join(f"{o} {s}" for o, s in SEED_EVALUATIONS) + "); mean ± 95% CI.", "",
             "| Method | Training seed | Opponent | Goal difference | Goals for | Goals against | Ball control |",
             "|---|---|---|---|---|---|---|"]
    runs: dict[str, dict] = {}
    for algo in algos:
        for seed in seeds:
            for opponent, _ in SEED_EVALUATIONS:
                t = summarise(rows[(algo, seed, opponent)])
                runs[f"{algo}_s{seed}_{opponent}"] = {k: t[k] for k in ("goal_difference", "goals_for",
                                                                        "goals_against", "ball_control")}
                lines.append(f"| {algo} | {seed} | {opponent} | {signed_cell(t['goal_difference'])} | "
                             f"{t['goals_for']['mean']:.2f} | {t['goals_against']['mean']:.2f} | "
                             f"{t['ball_control']['mean']:.1f}% |")
    lines += ["", f"Goal difference, mean over the {len(seeds)} training seeds (95% CI, t with {len(seeds) - 1} "
              "degrees of freedom; no interval from one seed):", "",
              "| Method | " + " | ".join(f"vs {o}" for o, _ in SEED_EVALUATIONS) + " |",
              "|---|" + "---|" * len(SEED_EVALUATIONS)]
    over_seeds: dict[str, dict] = {}
    for algo in algos:
        cells = []
        for opponent, _ in SEED_EVALUATIONS:
            stat = mean_ci95([runs[f"{algo}_s{s}_{opponent}"]["goal_difference"]["mean"] for s in seeds])
            over_seeds[f"{algo}_{opponent}"] = stat
            cells.append(signed_cell(stat))
        lines.append(f"| {algo} | " + " | ".join(cells) + " |")
    return "\n".join(lines), {"runs": runs, "over_seeds": over_seeds}


def sweep_main(a: SweepArgs) -> dict:
    from tactics.policy import load_policy

    out, address = Path(a.out), a.ray_address or None
    todo = plan_runs(a)
    print(f"Sweep: {len(a.algos) * len(a.seed_list)} runs in {out}, {len(todo)} to train")
    run_jobs(train_run, [(run,) for run in todo], a.workers, address, desc="training runs", unit="run")
    evaluations = {(algo, seed, opponent): Evaluation(partial(load_policy, str(run_dir(out, algo, seed) / "model.pt")),
                                                      partial(load_policy, opponent), a.eval_matches, match_seed)
                   for algo in a.algos for seed in a.seed_list for opponent, match_seed in SEED_EVALUATIONS}
    rows = evaluate_all(evaluations, a.workers, address, progress=True)
    text, table = seed_table(rows, a.algos, a.seed_list, a.eval_matches)
    (out / "seeds.md").write_text(f"# Training seeds {a.seeds} of {', '.join(a.algos)}\n\n"
                                  f"`python -m tactics.sweep --algo {a.algo} --seeds {a.seeds} --out {a.out}`"
                                  + (f" --steps {a.steps}" if a.steps else "") + "\n\n" + text + "\n")
    (out / "seeds.json").write_text(json.dumps(table, indent=2))
    print(text)
    return table


def main(argv: list[str] | None = None) -> None:
    sweep_main(parse_into(SweepArgs, __doc__.splitlines()[0], argv, prog="python -m tactics.sweep"))


if __name__ == "__main__":
    main()

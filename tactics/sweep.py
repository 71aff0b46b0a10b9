"""Seed sweep: python -m tactics.sweep --algo A[,B...] --seeds 0-4 [--opponents O,P] [--workers N] --out DIR.

Trains every method at every seed with its shipped recipe (the `train_args` the shipped model records in
models/<algo>/<algo>.pt: opponent, steps, evaluation and checkpoint intervals; --steps overrides the length),
each run a job of the runner (`tactics.runner`: here with one worker, else Ray tasks), into DIR/<algo>_s<seed>/
as `python -m tactics.train` writes it (checkpoints, TensorBoard, eval.jsonl, model.pt). Then evaluates every
run as RESULTS.md's seed section does (50 side-balanced matches of 600 s against `formation`, match seed 0, and
against `chaser`, match seed 1; --opponents formation for one of them) and writes DIR/seeds.md and
DIR/seeds.json (each run's evaluation is kept beside its model, and a resumed sweep plays only the missing
ones): one row per run and opponent, each method's mean over seeds of every metric with its 95%
interval (Student t, a training seed one sample), Welch comparisons of every pair of methods, and the ordering
they support. --resume continues the runs a killed sweep left:
a finished run (model.pt at the asked steps) is kept, an unfinished one goes on from its checkpoint.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, replace
from functools import partial
from pathlib import Path

import numpy as np
from scipy import stats as scipy_stats

from tactics.checkpoint import check_algo, load_checkpoint
from tactics.cli import parse_into, parse_numbers, require
from tactics.evaluate import Evaluation, cell, evaluate_all, mean_ci95, signed_cell, summarise
from tactics.runner import check_ray_address, run_jobs
from tactics.train import TrainArgs, train

# RESULTS.md's seed section: (opponent, match seed) of each evaluation
SEED_EVALUATIONS = {"formation": 0, "chaser": 1}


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
    opponents: str = "formation,chaser"
    """scripted teams each run is evaluated against, separated by commas (formation: match seed 0, chaser: 1)"""
    eval_matches: int = 50
    """matches of each run against each opponent, half on each side"""
    resume: bool = False
    """keep finished runs and continue unfinished ones in --out"""

    def __post_init__(self):
        self.algos, self.seed_list = parse_algos(self.algo), parse_seeds(self.seeds)
        self.opponent_list = [o.strip() for o in self.opponents.split(",")]
        for o in self.opponent_list:
            require(o in SEED_EVALUATIONS, "opponents", f"names among {list(SEED_EVALUATIONS)}", self.opponents)
        require(len(set(self.opponent_list)) == len(self.opponent_list), "opponents", "each named once",
                self.opponents)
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


SEED_METRICS = ("goal_difference", "goals_for", "goals_against", "ball_control", "passes", "passing_accuracy")
METRIC_CELLS = {"goal_difference": signed_cell, "goals_for": cell, "goals_against": cell,
                "ball_control": partial(cell, digits=1, unit="%"), "passes": cell,
                "passing_accuracy": partial(cell, digits=1, unit="%")}


def run_summaries(rows: dict[tuple[str, int, str], list[dict]], algos: list[str], seeds: list[int],
                  opponents: list[str]) -> dict[str, dict]:
    """{"<algo>_s<seed>_<opponent>": {metric: mean_ci95 over that run's matches}} for SEED_METRICS."""
    runs = {}
    for algo in algos:
        for seed in seeds:
            for opponent in opponents:
                t = summarise(rows[(algo, seed, opponent)])
                runs[f"{algo}_s{seed}_{opponent}"] = {k: t[k] for k in SEED_METRICS}
    return runs


def run_means(runs: dict[str, dict], algo: str, seeds: list[int], opponent: str, metric: str) -> list:
    """The metric's match mean of each seed's run of algo against opponent (None where it has none)."""
    return [runs[f"{algo}_s{s}_{opponent}"][metric]["mean"] for s in seeds]


def over_seeds(runs: dict[str, dict], algos: list[str], seeds: list[int], opponents: list[str]) -> dict[str, dict]:
    """{"<algo>_<opponent>": {metric: mean_ci95 over the seeds' run means}}: a training seed is one sample."""
    return {f"{algo}_{opponent}": {m: mean_ci95(run_means(runs, algo, seeds, opponent, m)) for m in SEED_METRICS}
            for algo in algos for opponent in opponents}


def compare_methods(runs: dict[str, dict], a: str, b: str, seeds: list[int], opponent: str) -> dict:
    """a's goal difference minus b's, over the seeds: the difference of the seed means with Welch's 95%
    interval (the two methods' runs are independent samples; no pairing by seed number, which shares nothing
    between methods), and the verdict: "a" or "b" where the interval leaves out zero, else "level"."""
    x, y = (run_means(runs, m, seeds, opponent, "goal_difference") for m in (a, b))
    difference = float(np.mean(x) - np.mean(y))
    if len(seeds) < 2:
        return {"difference": difference, "low": None, "high": None, "verdict": "no interval"}
    low, high = scipy_stats.ttest_ind(x, y, equal_var=False).confidence_interval(0.95)
    verdict = a if low > 0 else b if high < 0 else "level"
    return {"difference": difference, "low": float(low), "high": float(high), "verdict": verdict}


def ordering(means: dict[str, dict], comparisons: dict[str, dict], algos: list[str], opponent: str) -> str:
    """The methods by mean goal difference, best first, joined by ">" where the pair's interval separates
    them and by "~" where it does not: "mfac > ac ~ ppo > dqn"."""
    ranked = sorted(algos, key=lambda m: -means[f"{m}_{opponent}"]["goal_difference"]["mean"])
    text = ranked[0]
    for hi, lo in zip(ranked, ranked[1:], strict=False):
        c = comparisons.get(f"{hi}-{lo}_{opponent}") or comparisons[f"{lo}-{hi}_{opponent}"]
        text += (" > " if c["verdict"] == hi else " ~ ") + lo
    return text


def seed_table(rows: dict[tuple[str, int, str], list[dict]], algos: list[str], seeds: list[int],
               opponents: list[str], matches: int) -> tuple[str, dict]:
    """The markdown of RESULTS.md's seed section and its JSON: each run against each opponent, each method's
    mean over seeds of every metric with its interval, the pairwise goal-difference comparisons, and the
    ordering they support."""
    runs = run_summaries(rows, algos, seeds, opponents)
    means = over_seeds(runs, algos, seeds, opponents)
    comparisons = {f"{a}-{b}_{o}": compare_methods(runs, a, b, seeds, o)
                   for i, a in enumerate(algos) for b in algos[i + 1:] for o in opponents}
    header = "| Goal difference | Goals for | Goals against | Ball control | Passes | Passing accuracy |"
    rule = "|---" * len(SEED_METRICS) + "|"  # the metric columns; each table adds its key columns in front
    lines = [f"{matches} side-balanced matches of 600 s per run and opponent (match seed: "
             + ", ".join(f"{o} {SEED_EVALUATIONS[o]}" for o in opponents) + "); mean ± 95% CI over the matches.", "",
             "| Method | Training seed | Opponent " + header, "|---|---|---" + rule]
    for key, run in runs.items():
        algo, seed, opponent = key.split("_", 2)
        lines.append(f"| {algo} | {seed[1:]} | {opponent} | "
                     + " | ".join(METRIC_CELLS[m](run[m]) for m in SEED_METRICS) + " |")
    lines += ["", f"Mean over the {len(seeds)} training seeds, each seed's run one sample (95% CI, Student t with "
              f"{len(seeds) - 1} degrees of freedom; no interval from one seed):", "",
              "| Method | Opponent " + header, "|---|---" + rule]
    for key, stat in means.items():
        algo, opponent = key.split("_", 1)
        lines.append(f"| {algo} | {opponent} | " + " | ".join(METRIC_CELLS[m](stat[m]) for m in SEED_METRICS) + " |")
    lines += ["", "Goal difference of the first method minus the second, mean over seeds with Welch's 95% interval "
              "(no correction for the number of pairs); the verdict names the method ahead where the interval "
              "leaves out zero:", "",
              "| Pair | " + " | ".join(f"vs {o}" for o in opponents) + " |",
              "|---|" + "---|" * len(opponents)]
    for i, a in enumerate(algos):
        for b in algos[i + 1:]:
            cells = [comparison_cell(comparisons[f"{a}-{b}_{o}"]) for o in opponents]
            lines.append(f"| {a} - {b} | " + " | ".join(cells) + " |")
    orders = {o: ordering(means, comparisons, algos, o) for o in opponents}
    lines += ["", "The ordering the intervals support (\">\": separated, \"~\": not), by mean goal difference:", ""]
    lines += [f"- against `{o}`: {text}" for o, text in orders.items()]
    return "\n".join(lines), {"runs": runs, "over_seeds": means, "comparisons": comparisons, "ordering": orders}


def comparison_cell(c: dict) -> str:
    if c["low"] is None:
        return f"{c['difference']:+.2f} (no interval)"
    return f"{c['difference']:+.2f} ({c['low']:+.2f} to {c['high']:+.2f}): {c['verdict']}"


def evaluation_file(out: Path, algo: str, seed: int, opponent: str) -> Path:
    return run_dir(out, algo, seed) / f"evaluation_{opponent}.json"


def model_digest(out: Path, algo: str, seed: int) -> str:
    return hashlib.sha256((run_dir(out, algo, seed) / "model.pt").read_bytes()).hexdigest()


def save_rows(out: Path, algo: str, seed: int, opponent: str, matches: int, rows: list[dict]) -> None:
    """Keeps a run's evaluation beside its model, so a resumed sweep does not replay it."""
    evaluation_file(out, algo, seed, opponent).write_text(json.dumps(
        {"model_sha256": model_digest(out, algo, seed), "matches": matches,
         "match_seed": SEED_EVALUATIONS[opponent], "rows": rows}))


def saved_rows(out: Path, algo: str, seed: int, opponent: str, matches: int) -> list[dict] | None:
    """The rows `save_rows` kept, if they are of this model, match count and match seed; else None. The
    evaluation is deterministic (`tactics.evaluate`), so kept rows are the rows a replay would give."""
    path = evaluation_file(out, algo, seed, opponent)
    if not path.is_file():
        return None
    saved = json.loads(path.read_text())
    same = (saved["model_sha256"] == model_digest(out, algo, seed) and saved["matches"] == matches
            and saved["match_seed"] == SEED_EVALUATIONS[opponent])
    return saved["rows"] if same else None


def sweep_main(a: SweepArgs) -> dict:
    from tactics.policy import load_policy

    out, address = Path(a.out), a.ray_address or None
    todo = plan_runs(a)
    print(f"Sweep: {len(a.algos) * len(a.seed_list)} runs in {out}, {len(todo)} to train")
    run_jobs(train_run, [(run,) for run in todo], a.workers, address, desc="training runs", unit="run")
    keys = [(algo, seed, o) for algo in a.algos for seed in a.seed_list for o in a.opponent_list]
    rows = {key: saved_rows(out, *key, a.eval_matches) for key in keys}
    evaluations = {(algo, seed, o): Evaluation(partial(load_policy, str(run_dir(out, algo, seed) / "model.pt")),
                                               partial(load_policy, o), a.eval_matches, SEED_EVALUATIONS[o])
                   for algo, seed, o in keys if rows[(algo, seed, o)] is None}
    print(f"{len(keys) - len(evaluations)} evaluations kept from an earlier sweep, {len(evaluations)} to play")
    for key, played in (evaluate_all(evaluations, a.workers, address, progress=True) if evaluations else {}).items():
        rows[key] = played
        save_rows(out, *key, a.eval_matches, played)
    text, table = seed_table(rows, a.algos, a.seed_list, a.opponent_list, a.eval_matches)
    (out / "seeds.md").write_text(f"# Training seeds {a.seeds} of {', '.join(a.algos)}\n\n"
                                  f"`python -m tactics.sweep --algo {a.algo} --seeds {a.seeds} --out {a.out}"
                                  + (f" --steps {a.steps}" if a.steps else "")
                                  + (f" --opponents {a.opponents}" if a.opponent_list != list(SEED_EVALUATIONS) else "")
                                  + "`\n\n" + text + "\n")
    (out / "seeds.json").write_text(json.dumps(table, indent=2))
    print(text)
    return table


def main(argv: list[str] | None = None) -> None:
    sweep_main(parse_into(SweepArgs, __doc__.splitlines()[0], argv, prog="python -m tactics.sweep"))


if __name__ == "__main__":
    main()

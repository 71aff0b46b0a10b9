"""Benchmark: how long PPO trains (wall time, one core) before its goal difference against formation is positive.

Example:  taskset -c 1 python bench/time_to_skill.py --run runs/ppo [--json]
   or     taskset -c 1 python bench/time_to_skill.py --out runs/time_to_skill --steps 12000000 [--json]

With --run it reads the evaluation log (eval.jsonl) of a finished `python -m tactics.train --algo ppo ...` run;
otherwise it trains PPO (opponent --opponent, evaluation every --eval-every agent-steps against formation,
side-balanced) and then reads its log. Training wall time excludes the evaluations' own time. It prints
each evaluation and the first training time at which (a) the mean goal difference against formation is
positive and (b) its 95% confidence interval lies above zero; the target is (a) within 15 minutes. With
--json the last line is one JSON object.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

TARGET_MIN = 15.0


def read_evaluations(run_dir: Path) -> list[dict]:
    path = run_dir / "eval.jsonl"
    if not path.is_file():
        raise SystemExit(f"no evaluation log at {path}: train with --eval-every > 0 first")
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def first_time(evaluations: list[dict], lower_bound: bool) -> dict | None:
    """The first evaluation whose goal difference (or its CI's lower end) is above zero."""
    for e in evaluations:
        gd = e["goal_difference"]
        value = gd["mean"] - (gd["ci95"] or 0.0) if lower_bound else gd["mean"]
        if value > 0:
            return e
    return None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", help="read this finished PPO run instead of training")
    parser.add_argument("--out", default="runs/time_to_skill", help="run directory when training")
    parser.add_argument("--steps", type=int, default=12_000_000, help="agent-steps when training")
    parser.add_argument("--opponent", default="mixed", help="training opponent when training")
    parser.add_argument("--eval-every", type=int, default=1_500_000, help="agent-steps between evaluations")
    parser.add_argument("--eval-matches", type=int, default=16, help="matches per evaluation")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", action="store_true", help="print one JSON object on the last line")
    args = parser.parse_args()
    if args.run:
        run_dir = Path(args.run)
    else:
        from tactics.train import TrainArgs, train

        train(TrainArgs(algo="ppo", opponent=args.opponent, steps=args.steps, seed=args.seed, out=args.out,
                        eval_every=args.eval_every, eval_matches=args.eval_matches, progress=False))
        run_dir = Path(args.out)
    evaluations = read_evaluations(run_dir)
    for e in evaluations:
        gd = e["goal_difference"]
        print(f"{e['train_wall_s'] / 60:6.2f} min  {e['steps']:>10,d} steps  goal difference vs {e['opponent']}: "
              f"{gd['mean']:+.2f} ± {gd['ci95']:.2f} ({gd['n']} matches)")
    positive, confident = first_time(evaluations, False), first_time(evaluations, True)
    for label, e in (("positive goal difference", positive), ("CI above zero", confident)):
        text = f"{e['train_wall_s'] / 60:.2f} min ({e['steps']:,d} agent-steps)" if e else "not reached"
        print(f"time to {label}: {text}")
    met = positive is not None and positive["train_wall_s"] / 60 <= TARGET_MIN
    print(f"target (positive goal difference within {TARGET_MIN:.0f} min): {'met' if met else 'NOT met'}")
    if args.json:
        print(json.dumps({"time_to_positive_gd_min": positive and positive["train_wall_s"] / 60,
                          "time_to_ci_above_zero_min": confident and confident["train_wall_s"] / 60,
                          "steps_to_positive_gd": positive and positive["steps"], "target_met": met,
                          "run": str(run_dir)}))


if __name__ == "__main__":
    main()

"""The whole match's real-time factor of this checkout against another, alternated on one core.

    python bench/match_compare.py OTHER_CHECKOUT [--seconds 60] [--rounds 6] [--core 0] [--json]

Plays `bench/match.py` once with each checkout per round, one process at a time, each pinned to the same core
and importing its own code (PYTHONPATH), and prints every round, then each side's best and median real-time
factor and their ratio. A shared virtual machine's speed drifts by 30% and more within minutes; alternating, and
judging by the best of several rounds, keeps that drift out of the comparison, where one run of each does not.
OTHER_CHECKOUT is a directory with the project's `bench/match.py` (`git worktree add /tmp/old <commit>`).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

from tqdm import tqdm

HERE = Path(__file__).resolve().parent.parent


def play_once(checkout: Path, seconds: float, core: int | None) -> float:
    """Wall time [s] of one `bench/match.py` match played with `checkout`'s code."""
    env = dict(os.environ, OMP_NUM_THREADS="1", PYTHONPATH=str(checkout))
    pin = (lambda: os.sched_setaffinity(0, {core})) if core is not None else None
    done = subprocess.run([sys.executable, "bench/match.py", "--seconds", str(seconds), "--json"], cwd=checkout,
                          env=env, capture_output=True, text=True, preexec_fn=pin)
    if done.returncode != 0:
        raise RuntimeError(f"bench/match.py failed in {checkout}:\n{done.stderr[-2000:]}")
    return float(json.loads(done.stdout.strip().splitlines()[-1])["wall_s"])


def summary(seconds: float, walls: list[float]) -> dict:
    return {"best_rtf": seconds / min(walls), "median_rtf": seconds / statistics.median(walls),
            "wall_s": walls}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("other", type=Path, help="the checkout to compare with (a directory with bench/match.py)")
    p.add_argument("--seconds", type=float, default=60.0, help="simulated length of each match [s]")
    p.add_argument("--rounds", type=int, default=6, help="matches per checkout, alternated")
    p.add_argument("--core", type=int, default=0, help="the core both run on (-1: not pinned)")
    p.add_argument("--json", action="store_true")
    a = p.parse_args(argv)
    other = a.other.resolve()
    if not (other / "bench" / "match.py").is_file():
        p.error(f"{a.other} is not a checkout of this project: it has no bench/match.py")
    if a.rounds < 1 or not a.seconds > 0:
        p.error("--rounds must be at least 1 and --seconds positive")
    core = None if a.core < 0 else a.core
    if core is not None and core not in os.sched_getaffinity(0):
        p.error(f"--core {a.core} is not one this process may run on: {sorted(os.sched_getaffinity(0))}")
    walls: dict[str, list[float]] = {"this": [], "other": []}
    for r in tqdm(range(a.rounds), desc="rounds", disable=a.json):
        for side, checkout in (("other", other), ("this", HERE)):
            walls[side].append(play_once(checkout, a.seconds, core))
        tqdm.write(f"round {r + 1}: this {a.seconds / walls['this'][-1]:.2f}x, "
                   f"other {a.seconds / walls['other'][-1]:.2f}x real time")
    result = {side: summary(a.seconds, w) for side, w in walls.items()}
    result["best_ratio"] = result["this"]["best_rtf"] / result["other"]["best_rtf"]
    result["median_ratio"] = result["this"]["median_rtf"] / result["other"]["median_rtf"]
    result.update(seconds=a.seconds, rounds=a.rounds, other_checkout=str(other))
    if a.json:
        print(json.dumps(result))
        return 0
    for side in ("this", "other"):
        print(f"{side:5s}: best {result[side]['best_rtf']:.2f}x, median {result[side]['median_rtf']:.2f}x real time")
    print(f"this / other: {result['best_ratio']:.3f} (best), {result['median_ratio']:.3f} (median)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

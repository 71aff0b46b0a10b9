"""The whole match's real-time factor of this checkout against another's, alternated on one core or played at once.

    python bench/match_compare.py OTHER_CHECKOUT [--seconds 60] [--rounds 6] [--core 0] [--together] [--json]

Plays `bench/match.py` once with each checkout per round, each importing its own code (PYTHONPATH), and prints
every round, then each side's best and median real-time factor and their ratio. By default one match at a time,
both pinned to the same core. --together plays the two at once, one on each of two cores, swapping the cores
every round: a shared virtual machine's speed drifts by 30% and more within minutes, and two matches played at
the same moment meet the same drift (each runs slower than alone, as the cores share the machine). Either way,
several rounds judged by their best and median keep the drift out of the comparison, where one run of each does
not. OTHER_CHECKOUT is a directory with the project's `bench/match.py` (`git worktree add /tmp/old <commit>`).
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


class Match:
    """One `bench/match.py` match played with a checkout's code, started at once (on `core`, if given)."""

    def __init__(self, checkout: Path, seconds: float, core: int | None) -> None:
        self.checkout = checkout
        env = dict(os.environ, OMP_NUM_THREADS="1", PYTHONPATH=str(checkout))
        pin = (lambda: os.sched_setaffinity(0, {core})) if core is not None else None
        self.process = subprocess.Popen([sys.executable, "bench/match.py", "--seconds", str(seconds), "--json"],
                                        cwd=checkout, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                        text=True, preexec_fn=pin)

    def wall_s(self) -> float:
        """The wall time [s] the match reports, once it has ended."""
        out, err = self.process.communicate()
        if self.process.returncode != 0:
            raise RuntimeError(f"bench/match.py failed in {self.checkout}:\n{err[-2000:]}")
        return float(json.loads(out.strip().splitlines()[-1])["wall_s"])


def play_round(checkouts: dict[str, Path], seconds: float, cores: list[int | None], together: bool,
               round_index: int) -> dict[str, float]:
    """Each checkout's wall time [s] for one match: one after the other on cores[0], or at once on two cores
    (the pairing swapped every round)."""
    if not together:
        return {side: Match(path, seconds, cores[0]).wall_s() for side, path in checkouts.items()}
    order = cores if round_index % 2 == 0 else cores[::-1]
    matches = {side: Match(path, seconds, core) for (side, path), core in zip(checkouts.items(), order, strict=True)}
    return {side: m.wall_s() for side, m in matches.items()}


def summary(seconds: float, walls: list[float]) -> dict:
    return {"best_rtf": seconds / min(walls), "median_rtf": seconds / statistics.median(walls), "wall_s": walls}


def _cores(p: argparse.ArgumentParser, core: int, together: bool) -> list[int | None]:
    allowed = sorted(os.sched_getaffinity(0))
    if together:
        if len(allowed) < 2:
            p.error(f"--together needs two cores; this process may run on {allowed}")
        return allowed[:2]
    if core < 0:
        return [None]
    if core not in allowed:
        p.error(f"--core {core} is not one this process may run on: {allowed}")
    return [core]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("other", type=Path, help="the checkout to compare with (a directory with bench/match.py)")
    p.add_argument("--seconds", type=float, default=60.0, help="simulated length of each match [s]")
    p.add_argument("--rounds", type=int, default=6, help="matches per checkout")
    p.add_argument("--core", type=int, default=0, help="the core both run on, one at a time (-1: not pinned)")
    p.add_argument("--together", action="store_true", help="play both at once on two cores, swapped every round")
    p.add_argument("--json", action="store_true")
    a = p.parse_args(argv)
    other = a.other.resolve()
    if not (other / "bench" / "match.py").is_file():
        p.error(f"{a.other} is not a checkout of this project: it has no bench/match.py")
    if a.rounds < 1 or not a.seconds > 0:
        p.error("--rounds must be at least 1 and --seconds positive")
    cores = _cores(p, a.core, a.together)
    checkouts = {"other": other, "this": HERE}
    walls: dict[str, list[float]] = {side: [] for side in checkouts}
    for r in tqdm(range(a.rounds), desc="rounds", disable=a.json):
        for side, w in play_round(checkouts, a.seconds, cores, a.together, r).items():
            walls[side].append(w)
        tqdm.write(f"round {r + 1}: this {a.seconds / walls['this'][-1]:.2f}x, "
                   f"other {a.seconds / walls['other'][-1]:.2f}x real time")
    result = {side: summary(a.seconds, w) for side, w in walls.items()}
    result["best_ratio"] = result["this"]["best_rtf"] / result["other"]["best_rtf"]
    result["median_ratio"] = result["this"]["median_rtf"] / result["other"]["median_rtf"]
    result.update(seconds=a.seconds, rounds=a.rounds, together=a.together, other_checkout=str(other))
    if a.json:
        print(json.dumps(result))
        return 0
    for side in ("this", "other"):
        print(f"{side:5s}: best {result[side]['best_rtf']:.2f}x, median {result[side]['median_rtf']:.2f}x real time")
    print(f"this / other: {result['best_ratio']:.3f} (best), {result['median_ratio']:.3f} (median)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Speed-up of the runner: the same evaluation on one worker and on W local Ray workers, in one run.

    python bench/runner.py [--workers 2] [--algo mfac] [--tactical-matches 100] [--physics-matches 4]
                           [--physics-length-s 60] [--json]

Plays a tactical evaluation (the algo against `formation`, matches of 600 s) and a physics one (4v4, 8 NAOs),
each serially in this process and then on the workers, checks that the rows are the same to the bit, and
prints the speed-ups and the rates (matches per minute). Ray's start and the workers' first imports are timed
apart (once per process, not per evaluation): they are done before the parallel runs, by a warm-up task per
worker. Needs as many free cores as workers. Both sides run with one BLAS/OpenMP thread a process (Ray sets
OMP_NUM_THREADS=1 in its workers; this script sets it for the serial run, which is 10-17% faster so than with
two threads fighting over two cores): the speed-up is the workers', not the threads'.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")  # before numpy and torch load their thread pools

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402
from functools import partial  # noqa: E402

from tactics.evaluate import Evaluation, evaluate_all  # noqa: E402
from tactics.policy import load_policy  # noqa: E402
from tactics.runner import run_jobs  # noqa: E402


def warm_up() -> int:
    """A task that imports what a match job imports (torch, MuJoCo, PlaCo), so the timed runs start warm."""
    import envs.physics  # noqa: F401
    import tactics.policy  # noqa: F401

    return 0


def timed(evaluation: Evaluation, workers: int) -> tuple[list[dict], float]:
    start = time.perf_counter()
    rows = evaluate_all({"e": evaluation}, workers)["e"]
    return rows, time.perf_counter() - start


def compare(name: str, evaluation: Evaluation, workers: int) -> dict:
    serial, serial_s = timed(evaluation, 1)
    parallel, parallel_s = timed(evaluation, workers)
    if parallel != serial:
        raise SystemExit(f"{name}: the {workers}-worker rows differ from the serial ones")
    n = evaluation.matches
    print(f"{name:9s} {n:3d} matches of {evaluation.match_length_s:.0f} s: serial {serial_s:7.1f} s "
          f"({60 * n / serial_s:6.1f} matches/min), {workers} workers {parallel_s:7.1f} s "
          f"({60 * n / parallel_s:6.1f} matches/min): {serial_s / parallel_s:.2f}x, identical rows")
    return {"matches": n, "serial_s": serial_s, "parallel_s": parallel_s, "speedup": serial_s / parallel_s}


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--algo", default="mfac")
    p.add_argument("--tactical-matches", type=int, default=100)
    p.add_argument("--physics-matches", type=int, default=4)
    p.add_argument("--physics-length-s", type=float, default=60.0)
    p.add_argument("--json", action="store_true")
    a = p.parse_args(argv)
    start = time.perf_counter()
    run_jobs(warm_up, [()] * a.workers, a.workers, progress=False)
    startup_s = time.perf_counter() - start
    print(f"Ray start and worker warm-up (once per process): {startup_s:.1f} s")
    team, foe = partial(load_policy, a.algo), partial(load_policy, "formation")
    results = {"workers": a.workers, "startup_s": startup_s,
               "tactical": compare("tactical", Evaluation(team, foe, a.tactical_matches, 0), a.workers),
               "physics": compare("physics", Evaluation(team, foe, a.physics_matches, 0,
                                                        match_length_s=a.physics_length_s, world="physics"),
                                  a.workers)}
    if a.json:
        print(json.dumps(results))


if __name__ == "__main__":
    main()

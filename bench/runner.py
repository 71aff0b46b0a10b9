"""Speed-up of the runner: the same evaluation on one worker and on W local Ray workers, in one run.

    python bench/runner.py [--workers 2] [--algo mfac] [--tactical-matches 100] [--physics-matches 4]
                           [--physics-length-s 60] [--repeats 1] [--physics-repeats 1] [--json]

Plays a tactical evaluation (the algo against `formation`, matches of 600 s) and a physics one (4v4, 8 NAOs),
each serially in this process and then on the workers, checks that the rows are the same to the bit, and
prints the speed-ups and the rates (matches per minute). What a process pays once, not per evaluation, is timed
apart: Ray's start, and in every process that plays (this one for the serial runs, each worker for the
parallel ones) the first imports, the policies' first load (stable-baselines3's import alone takes seconds)
and a first match of the world, done by a warm-up before each world's timed runs. --repeats alternates the
serial and parallel runs and prints the median speed-up: this machine's timings wander by a third. Needs as many
free cores as workers. Both sides run with one BLAS/OpenMP thread a process (Ray sets OMP_NUM_THREADS=1 in its
workers; this script sets it for the serial run, which is 10-17% faster so than with two threads fighting over
two cores): the speed-up is the workers', not the threads'.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")  # before numpy and torch load their thread pools

import argparse  # noqa: E402
import json  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402
from functools import partial  # noqa: E402

from tactics.evaluate import Evaluation, evaluate_all  # noqa: E402
from tactics.policy import load_policy  # noqa: E402
from tactics.runner import run_jobs  # noqa: E402


def started() -> int:
    """A task that does nothing: Ray has started once it has run on every worker."""
    return os.getpid()


def warm_up(make_team, make_opponent, world: str) -> int:
    """Play a short match of the world, as its timed jobs will (imports, policy loads, first calls), so they start
    warm. Each world is warmed just before its own runs: workers that had built a physics match first played
    the tactical one slower and less evenly (2 workers 10.6-15.6 s against 9.5-11.0 s, 100 matches)."""
    length_s = 10.0 if world == "tactical" else 0.4
    evaluate_all({"w": Evaluation(make_team, make_opponent, 1, 0, match_length_s=length_s, world=world)}, 1)
    return 0


def warmed(make_team, make_opponent, world: str, workers: int) -> str:
    """Warm this process and every worker for the world; what it cost, as text."""
    start = time.perf_counter()
    warm_up(make_team, make_opponent, world)
    here_s = time.perf_counter() - start
    start = time.perf_counter()
    run_jobs(warm_up, [(make_team, make_opponent, world)] * workers, workers, progress=False)
    workers_s = time.perf_counter() - start
    return f"{world} warm-up (once per process): here {here_s:.1f} s, on the workers {workers_s:.1f} s"


def timed(evaluation: Evaluation, workers: int) -> tuple[list[dict], float]:
    start = time.perf_counter()
    rows = evaluate_all({"e": evaluation}, workers)["e"]
    return rows, time.perf_counter() - start


def compare(name: str, evaluation: Evaluation, workers: int, repeats: int) -> dict:
    """Serial and parallel, alternated `repeats` times (this machine's timings wander by a third from run to
    run): each pair's speed-up, and their median."""
    pairs = []
    for _ in range(repeats):
        serial, serial_s = timed(evaluation, 1)
        parallel, parallel_s = timed(evaluation, workers)
        if parallel != serial:
            raise SystemExit(f"{name}: the {workers}-worker rows differ from the serial ones")
        pairs.append((serial_s, parallel_s))
    n = evaluation.matches
    for serial_s, parallel_s in pairs:
        print(f"{name:9s} {n:3d} matches of {evaluation.match_length_s:.0f} s: serial {serial_s:7.1f} s "
              f"({60 * n / serial_s:6.1f} matches/min), {workers} workers {parallel_s:7.1f} s "
              f"({60 * n / parallel_s:6.1f} matches/min): {serial_s / parallel_s:.2f}x, identical rows")
    speedups = [s / p for s, p in pairs]
    if repeats > 1:
        print(f"{name:9s} median speed-up over {repeats} alternated pairs: {statistics.median(speedups):.2f}x "
              f"(from {min(speedups):.2f}x to {max(speedups):.2f}x)")
    return {"matches": n, "serial_s": [s for s, _ in pairs], "parallel_s": [p for _, p in pairs],
            "speedups": speedups, "median_speedup": statistics.median(speedups)}


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--algo", default="mfac")
    p.add_argument("--tactical-matches", type=int, default=100)
    p.add_argument("--physics-matches", type=int, default=4)
    p.add_argument("--physics-length-s", type=float, default=60.0)
    p.add_argument("--repeats", type=int, default=1, help="serial and parallel runs alternated, per world")
    p.add_argument("--physics-repeats", type=int, default=1, help="the same for the physics evaluation")
    p.add_argument("--json", action="store_true")
    a = p.parse_args(argv)
    if a.repeats < 1 or a.physics_repeats < 1:
        p.error("--repeats and --physics-repeats must be at least 1")
    team, foe = partial(load_policy, a.algo), partial(load_policy, "formation")
    start = time.perf_counter()
    run_jobs(started, [()] * a.workers, a.workers, progress=False)
    print(f"Ray's start: {time.perf_counter() - start:.1f} s")
    results = {"workers": a.workers}
    print(warmed(team, foe, "tactical", a.workers))
    results["tactical"] = compare("tactical", Evaluation(team, foe, a.tactical_matches, 0), a.workers, a.repeats)
    print(warmed(team, foe, "physics", a.workers))
    results["physics"] = compare("physics", Evaluation(team, foe, a.physics_matches, 0,
                                                       match_length_s=a.physics_length_s, world="physics"),
                                 a.workers, a.physics_repeats)
    if a.json:
        print(json.dumps(results))


if __name__ == "__main__":
    main()

"""Benchmark: agent-steps per second of the batched tactical match (world, referee, observations, rewards, stats).

Example, on one core:  taskset -c 1 python bench/tactical_world.py [--json] [--seconds 3]

An agent-step is one robot's decision tick: B matches x 2N robots per batched step. Actions are random
primitives drawn beforehand, so the policy costs nothing. Memory per match is the bytes of the arrays the
world, referee, statistics and observation buffer hold, divided by B.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from envs import make_match
from envs.actions import ACTION_COUNT

BATCHES = (1, 64, 1024)


def array_bytes(obj) -> int:
    """Bytes of the numpy arrays held in an object's attributes (one level deep)."""
    return sum(v.nbytes for v in vars(obj).values() if isinstance(v, np.ndarray))


def bench_batch(num_matches: int, team_size: int, seconds: float, seed: int = 0) -> dict:
    match = make_match("tactical", team_size=team_size, num_matches=num_matches, seed=seed)
    match.reset()
    robots = 2 * team_size
    actions = np.random.default_rng(seed).integers(0, ACTION_COUNT, size=(64, num_matches, robots))
    for k in range(5):
        match.step(actions[k])
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        for k in range(16):
            match.step(actions[(steps + k) % 64])
        steps += 16
    elapsed = time.perf_counter() - start
    held = sum(array_bytes(o) for o in (match.world, match.referee, match.stats, match.observer))
    return {"agent_steps_per_s": steps * num_matches * robots / elapsed,
            "batched_step_ms": 1e3 * elapsed / steps, "bytes_per_match": held / num_matches}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=3.0, help="timed seconds per batch size")
    parser.add_argument("--team-size", type=int, default=4)
    parser.add_argument("--json", action="store_true", help="print one JSON object on the last line")
    args = parser.parse_args()
    results = {b: bench_batch(b, args.team_size, args.seconds) for b in BATCHES}
    for b, r in results.items():
        print(f"B={b:5d}: {r['agent_steps_per_s']:12,.0f} agent-steps/s  {r['batched_step_ms']:7.3f} ms/step  "
              f"{r['bytes_per_match'] / 1024:6.1f} KiB/match")
    if args.json:
        print(json.dumps({"team_size": args.team_size,
                          "agent_steps_per_s": {str(b): r["agent_steps_per_s"] for b, r in results.items()},
                          "batched_step_ms": {str(b): r["batched_step_ms"] for b, r in results.items()},
                          "bytes_per_match": {str(b): r["bytes_per_match"] for b, r in results.items()}}))


if __name__ == "__main__":
    main()

"""Benchmark: policy server round trip for 8 robots on loopback, p50 and p99 [ms]; goal p99 <= 2 ms.

Example, on one core:  taskset -c 0 python bench/server_roundtrip.py [--ticks 2000] [--policy static]
    [--mode sync|realtime] [--server thread|process] [--json]

One round trip is one decision tick as the match sees it: from the first of the 8 robots sending its
observation to the last of them holding its command (`tactics.client.act_all`: 8 DEALER clients in this
thread, all sends before any receive). The server runs in a thread of this process, as the match runs it
(--server thread), or as `python -m tactics.serve` in its own process (--server process). The observations are
those of a tactical self-play match, so a scripted policy does its real work; --policy static measures the
transport, batching and schema checks alone.

Besides wall-clock round trips it reports the CPU time this process spent per tick (with --server thread:
clients and server together): on a shared, loaded machine the wall-clock tail is mostly other processes
holding the core, and the CPU-time tail shows what the round trip itself costs. It also times the policy alone
on the same 8-row batches (what the server cannot make faster), so the rest is the server's own cost.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from contextlib import contextmanager

import numpy as np

import envs
from tactics.client import PolicyClient, act_all
from tactics.protocol import TEAM_NAMES
from tactics.serve import PolicyServer, resolve_policy

TEAM_SIZE = 4
WARMUP_TICKS = 100  # not timed: connections, caches, the first policy calls


def match_observations(ticks: int, seed: int = 0) -> list[np.ndarray]:
    """(8, 29) observations of `ticks` ticks of a formation self-play match."""
    env = envs.make("tactical", team_size=TEAM_SIZE, seed=seed)
    obs, _ = env.reset(seed=seed)
    team, frames = resolve_policy("formation"), []
    for _ in range(ticks):
        frames.append(np.stack([obs[a] for a in env.agents]))
        obs, *_ = env.step(dict(zip(env.agents, team.act(frames[-1]).tolist(), strict=True)))
    return frames


def policy_alone_ms(policy: str, frames: list[np.ndarray], ticks: int) -> np.ndarray:
    """(ticks,) wall-clock times of the policy's act on the 8-row batches alone [ms], after WARMUP_TICKS untimed."""
    team, times_ms = resolve_policy(policy), np.empty(ticks)
    for k in range(WARMUP_TICKS + ticks):
        start = time.perf_counter()
        team.act(frames[k % len(frames)])
        if k >= WARMUP_TICKS:
            times_ms[k - WARMUP_TICKS] = 1e3 * (time.perf_counter() - start)
    return times_ms


@contextmanager
def running_server(kind: str, policy: str, mode: str):
    """The port of a policy server running in a thread of this process or in a child process."""
    if kind == "thread":
        with PolicyServer(resolve_policy(policy), port=0, mode=mode, team_size=TEAM_SIZE) as server:
            yield server.port
        return
    child = subprocess.Popen([sys.executable, "-m", "tactics.serve", "--policy", policy, "--port", "0", "--mode", mode,
                              "--log-level", "WARNING"], stdout=subprocess.PIPE, text=True)
    try:
        yield int(child.stdout.readline().rsplit(":", 1)[1])
    finally:
        child.terminate()
        child.wait(10)


def round_trips_ms(port: int, frames: list[np.ndarray], ticks: int) -> tuple[np.ndarray, np.ndarray]:
    """(ticks,) wall-clock round trips and (ticks,) CPU times of this process [ms] of 8 robots, after WARMUP_TICKS
    untimed ones."""
    clients = [PolicyClient("127.0.0.1", port, i, team, timeout_s=5.0) for team in TEAM_NAMES
               for i in range(TEAM_SIZE)]
    times_ms, cpu_ms = np.empty(ticks), np.empty(ticks)
    try:
        for k in range(WARMUP_TICKS + ticks):
            start, start_cpu = time.perf_counter(), time.process_time()
            act_all(clients, frames[k % len(frames)])
            if k >= WARMUP_TICKS:
                times_ms[k - WARMUP_TICKS] = 1e3 * (time.perf_counter() - start)
                cpu_ms[k - WARMUP_TICKS] = 1e3 * (time.process_time() - start_cpu)
        defaults = sum(c.defaults for c in clients)
    finally:
        for c in clients:
            c.close()
    if defaults:
        raise RuntimeError(f"{defaults} commands were late or defaults: the round trips are not all real")
    return times_ms, cpu_ms


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ticks", type=int, default=2000, help="timed decision ticks")
    parser.add_argument("--policy", default="static", help="policy the server runs (static: transport alone)")
    parser.add_argument("--mode", choices=("sync", "realtime"), default="sync")
    parser.add_argument("--server", choices=("thread", "process"), default="thread")
    parser.add_argument("--json", action="store_true", help="print one JSON object on the last line")
    args = parser.parse_args()
    frames = match_observations(200)
    with running_server(args.server, args.policy, args.mode) as port:
        times_ms, cpu_ms = round_trips_ms(port, frames, args.ticks)
    p50, p99, worst = np.percentile(times_ms, 50), np.percentile(times_ms, 99), times_ms.max()
    cpu_p50, cpu_p99 = np.percentile(cpu_ms, 50), np.percentile(cpu_ms, 99)
    alone_ms = policy_alone_ms(args.policy, frames, args.ticks)
    policy_p50, policy_p99 = np.percentile(alone_ms, 50), np.percentile(alone_ms, 99)
    print(f"8 robots, {args.ticks} ticks, policy {args.policy}, {args.mode}, server in a {args.server}: "
          f"round trip p50 {p50:.3f} ms  p99 {p99:.3f} ms  max {worst:.3f} ms (goal p99 <= 2 ms); "
          f"CPU time of this process per tick p50 {cpu_p50:.3f} ms  p99 {cpu_p99:.3f} ms; "
          f"the policy alone p50 {policy_p50:.3f} ms  p99 {policy_p99:.3f} ms")
    if args.json:
        print(json.dumps({"robots": 2 * TEAM_SIZE, "ticks": args.ticks, "policy": args.policy, "mode": args.mode,
                          "server": args.server, "p50_ms": p50, "p99_ms": p99, "max_ms": worst,
                          "cpu_p50_ms": cpu_p50, "cpu_p99_ms": cpu_p99, "policy_p50_ms": policy_p50,
                          "policy_p99_ms": policy_p99}))


if __name__ == "__main__":
    main()

"""Benchmark the body: controller tick time per robot, and the real-time factor of 8 NAOs and a ball.

    python bench/wbc.py [--seconds 10] [--json]

Runs on one core (numpy/BLAS threads pinned to 1 before import). Every robot walks, turns and stays
on a fixed schedule (staggered so replans do not line up), so the QP, replanning and contact load are
those of a match. Prints rates and ratios; with --json one JSON object on the last line.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402

import mujoco  # noqa: E402

from nao_wbc.controller import CONTROL_DT_S  # noqa: E402
from nao_wbc.primitives import Command, Primitive  # noqa: E402
from nao_wbc.squad import Squad  # noqa: E402

SCHEDULE = (Primitive.WALK, Primitive.TURN_LEFT, Primitive.WALK, Primitive.STAY, Primitive.TURN_RIGHT)
SWITCH_EVERY_S = 2.0


def bench(robots: int, seconds: float) -> dict:
    squad = Squad(robots, balls=1, spacing_m=3.0)
    n_ticks = round(seconds / CONTROL_DT_S)
    ctrl_s = physics_s = 0.0
    t_start = time.perf_counter()
    for k in range(n_ticks):
        for i in range(robots):
            if (k + 37 * i) % round(SWITCH_EVERY_S / CONTROL_DT_S) == 0:
                phase = (k + 37 * i) // round(SWITCH_EVERY_S / CONTROL_DT_S)
                squad.set_command(i, Command(SCHEDULE[(phase + i) % len(SCHEDULE)]))
        t0 = time.perf_counter()
        for nao, ctrl in zip(squad.robots, squad.controllers, strict=True):
            nao.apply(ctrl.step(nao.read_sensors()))
        t1 = time.perf_counter()
        mujoco.mj_step(squad.model, squad.data, nstep=squad.substeps)
        squad.time_s += CONTROL_DT_S
        physics_s += time.perf_counter() - t1
        ctrl_s += t1 - t0
    wall = time.perf_counter() - t_start
    replans = sum(c.stats.replans for c in squad.controllers)
    return {
        "robots": robots,
        "simulated_s": seconds,
        "rtf": seconds / wall,
        "controller_ms_per_robot_tick": 1e3 * ctrl_s / (n_ticks * robots),
        "physics_ms_per_tick": 1e3 * physics_s / n_ticks,
        "controller_share": ctrl_s / wall,
        "replans_per_robot_s": replans / (robots * seconds),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0, help="simulated time per configuration [s]")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    results = {str(n): bench(n, args.seconds) for n in (1, 8)}
    for r in results.values():
        print(f"{r['robots']} robot(s) + ball: {r['rtf']:.2f}x real time; controller "
              f"{r['controller_ms_per_robot_tick']:.3f} ms per robot per tick "
              f"({100 * r['controller_share']:.0f}% of the wall time), physics {r['physics_ms_per_tick']:.3f} ms "
              f"per 10 ms tick, {r['replans_per_robot_s']:.2f} replans per robot per s")
    eight = results["8"]
    print(f"goal: 8 robots at >= 3x real time on one core -> {eight['rtf']:.2f}x "
          f"({'met' if eight['rtf'] >= 3 else 'NOT met'})")
    if args.json:
        print(json.dumps(results))


if __name__ == "__main__":
    main()

"""Benchmark the body: controller tick time per robot, the real-time factor of 8 NAOs and a ball, and how
soon STAY and KICK take effect in a walk.

    python bench/wbc.py [--seconds 10] [--json]

Runs on one core (numpy/BLAS threads pinned to 1 before import). Every robot walks, turns and stays
on a fixed schedule (staggered so replans do not line up), so the QP, replanning and contact load are
those of a match. Then one robot walks at the body's WALK speed and is told STAY (or KICK) at
`STOP_PHASES` times spread over a step cycle: the simulated seconds until it stands (or its kick motion
begins), against the controller's stated bounds. Prints rates and ratios; with --json one JSON object on
the last line.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402

import mujoco  # noqa: E402

from nao_wbc.controller import CONTROL_DT_S, WalkSettings  # noqa: E402
from nao_wbc.primitives import Command, Primitive  # noqa: E402
from nao_wbc.squad import Squad  # noqa: E402

SCHEDULE = (Primitive.WALK, Primitive.TURN_LEFT, Primitive.WALK, Primitive.STAY, Primitive.TURN_RIGHT)
SWITCH_EVERY_S = 2.0
STOP_PHASES = 12  # command times over one left-right step cycle
WALK_BEFORE_STOP_S = 3.0  # the steady gait, past the walk's start-up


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
    failed = sum(c.stats.failed_replans for c in squad.controllers)
    return {
        "robots": robots,
        "simulated_s": seconds,
        "rtf": seconds / wall,
        "controller_ms_per_robot_tick": 1e3 * ctrl_s / (n_ticks * robots),
        "physics_ms_per_tick": 1e3 * physics_s / n_ticks,
        "controller_share": ctrl_s / wall,
        "replans_per_robot_s": replans / (robots * seconds),
        "failed_replans_per_robot_s": failed / (robots * seconds),
    }


def time_to_take_effect(primitive: Primitive, command_s: float, limit_s: float) -> float:
    """Simulated seconds from `primitive` (given at `command_s` into a walk) until the robot stands (STAY) or its
    kick motion begins (KICK); `limit_s` if not by then."""
    squad = Squad(1)
    ctrl = squad.controllers[0]
    squad.set_command(0, Command(Primitive.WALK))
    while squad.time_s < command_s - 1e-9:
        squad.tick()
    squad.set_command(0, Command(primitive))
    wanted = "stand" if primitive is Primitive.STAY else "kick"
    while ctrl.mode != wanted and squad.time_s < command_s + limit_s:
        squad.tick()
    return squad.time_s - command_s


def stop_latency() -> dict:
    s = WalkSettings()
    cycle_s = 2 * s.single_support_duration_s
    out = {}
    for primitive, bound in ((Primitive.STAY, s.stop_bound_s), (Primitive.KICK, s.kick_start_bound_s)):
        delays = [time_to_take_effect(primitive, WALK_BEFORE_STOP_S + k * cycle_s / STOP_PHASES, 10.0)
                  for k in range(STOP_PHASES)]
        out[primitive.name.lower()] = {"walk_speed_mps": s.walk_speed_mps, "min_s": min(delays),
                                       "mean_s": sum(delays) / len(delays), "max_s": max(delays), "bound_s": bound,
                                       "within_bound": sum(d <= bound for d in delays), "commands": len(delays)}
    return out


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
              f"per 10 ms tick, {r['replans_per_robot_s']:.2f} replans per robot per s "
              f"({r['failed_replans_per_robot_s']:.3f} failed)")
    eight = results["8"]
    print(f"goal: 8 robots at >= 3x real time on one core -> {eight['rtf']:.2f}x "
          f"({'met' if eight['rtf'] >= 3 else 'NOT met'})")
    latency = results["latency"] = stop_latency()
    for name, what in (("stay", "standing"), ("kick", "the kick motion's start")):
        r = latency[name]
        print(f"{name.upper()} while walking at {r['walk_speed_mps']:.2f} m/s, {r['commands']} command times over a "
              f"step cycle: {r['min_s']:.2f} / {r['mean_s']:.2f} / {r['max_s']:.2f} s (min / mean / max) to {what}; "
              f"{r['within_bound']} within the bound {r['bound_s']:.2f} s")
    if args.json:
        print(json.dumps(results))


if __name__ == "__main__":
    main()

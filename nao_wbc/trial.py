"""Run one primitive (or random switching) on N robots on a floor and print what the body achieved.

    python -m nao_wbc.trial --primitive walk --seconds 20 --robots 1 --seed 0 [--json]

Kick trials put a ball in front of a foot (alternating feet), kick, let the ball roll out, measure,
and put it back: a ball boy, so a 60 s trial is many kicks. `random` switches primitive at random every
0.5-3 s (seeded). With --json the summary is one JSON object on the last line.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import dataclass, field

import numpy as np
from tqdm import tqdm

from .controller import CONTROL_DT_S
from .planar import wrap_rad
from .primitives import Command, Primitive
from .squad import Squad

PRIMITIVES = [*Primitive.choices(), "random"]
BALL_SETTLE_S = 0.3  # before each kick, the ball lies still this long
BALL_ROLL_S = 6.0  # a kicked ball is measured when it stops, or after this long


@dataclass
class KickTrack:
    """The ball boy's state for one robot."""

    phase: str = "place"
    timer_s: float = 0.0
    start_xy: np.ndarray = field(default_factory=lambda: np.zeros(2))
    facing_rad: float = 0.0
    left: bool = True
    travels_m: list[float] = field(default_factory=list)
    errors_rad: list[float] = field(default_factory=list)
    durations_s: list[float] = field(default_factory=list)


def _kick_tick(squad: Squad, i: int, track: KickTrack) -> None:
    nao, ctrl = squad.robots[i], squad.controllers[i]
    track.timer_s += CONTROL_DT_S
    if track.phase == "place":
        squad.place_ball_before_foot(i, i, track.left)
        track.phase, track.timer_s = "settle", 0.0
    elif track.phase == "settle" and track.timer_s >= BALL_SETTLE_S and not ctrl.busy:
        track.facing_rad = nao.yaw_rad()
        squad.kick_at_ball(i, i, track.facing_rad)
        track.start_xy = squad.ball_xy(i)
        track.phase, track.timer_s = "kicking", 0.0
    elif track.phase == "kicking" and not ctrl.busy and track.timer_s > 0.05:
        track.durations_s.append(track.timer_s)
        track.phase, track.timer_s = "rolling", 0.0
    elif track.phase == "rolling" and (squad.ball_speed_mps(i) < 0.01 or track.timer_s > BALL_ROLL_S):
        d = squad.ball_xy(i) - track.start_xy
        track.travels_m.append(float(np.linalg.norm(d)))
        track.errors_rad.append(abs(wrap_rad(math.atan2(d[1], d[0]) - track.facing_rad)))
        track.left = not track.left
        track.phase, track.timer_s = "place", 0.0


def _closest_pair_m(squad: Squad) -> float:
    """Smallest torso-to-torso distance [m] between two robots (inf for one robot)."""
    xy = np.array([n.position_xy() for n in squad.robots])
    d = np.linalg.norm(xy[:, None, :] - xy[None, :, :], axis=-1)
    d[np.diag_indices(len(xy))] = np.inf
    return float(d.min())


def run_trial(primitive: str, seconds: float, robots: int, seed: int, progress: bool = False,
              spacing_m: float = 10.0) -> dict:
    """Run the trial and return the summary (see the module docstring for the keys)."""
    if primitive not in PRIMITIVES:
        raise ValueError(f"unknown primitive {primitive!r}; choose one of {', '.join(PRIMITIVES)}")
    if not (seconds > 0 and math.isfinite(seconds)):
        raise ValueError(f"--seconds must be a positive number, got {seconds}")
    if not 1 <= robots <= 30:
        raise ValueError(f"--robots must be in 1..30, got {robots}")
    rng = np.random.default_rng(seed)
    kicking = primitive == "kick"
    squad = Squad(robots, balls=robots if kicking else 0, spacing_m=spacing_m)
    start_xy = [n.position_xy() for n in squad.robots]
    start_yaw = [n.yaw_rad() for n in squad.robots]
    yaw_total = [0.0] * robots
    prev_yaw = list(start_yaw)
    tracks = [KickTrack() for _ in range(robots)]
    next_switch = [0.0] * robots
    if primitive not in ("random", "kick"):
        for i in range(robots):
            squad.set_command(i, Command(Primitive.parse(primitive)))
    n_ticks = round(seconds / CONTROL_DT_S)
    closest_m = math.inf
    t0 = time.perf_counter()
    for _ in tqdm(range(n_ticks), desc=f"{primitive} x{robots}", unit="tick", disable=not progress,
                  file=sys.stderr, mininterval=1.0):
        for i in range(robots):
            if kicking:
                _kick_tick(squad, i, tracks[i])
            elif primitive == "random" and squad.time_s >= next_switch[i]:
                squad.set_command(i, Command(Primitive(int(rng.integers(len(Primitive))))))
                next_switch[i] = squad.time_s + float(rng.uniform(0.5, 3.0))
        squad.tick()
        for i, nao in enumerate(squad.robots):
            y = nao.yaw_rad()
            yaw_total[i] += wrap_rad(y - prev_yaw[i])
            prev_yaw[i] = y
        closest_m = min(closest_m, _closest_pair_m(squad))
    wall = time.perf_counter() - t0
    sim_s = n_ticks * CONTROL_DT_S
    forward = [float((n.position_xy() - p) @ np.array([math.cos(y0), math.sin(y0)])) / sim_s
               for n, p, y0 in zip(squad.robots, start_xy, start_yaw, strict=True)]
    travels = [v for t in tracks for v in t.travels_m]
    errors = [v for t in tracks for v in t.errors_rad]
    durations = [v for t in tracks for v in t.durations_s]
    stats = [c.stats for c in squad.controllers]
    return {
        "primitive": primitive, "seconds": sim_s, "robots": robots, "seed": seed,
        "falls": squad.falls,
        "max_tilt_rad": max(r.max_tilt_rad for r in squad.records),
        "forward_speed_mps": float(np.mean(forward)),
        "yaw_rate_radps": float(np.mean(yaw_total)) / sim_s,
        "ball_travel_m": float(np.mean(travels)) if travels else None,
        "kick_direction_error_rad": float(np.mean(errors)) if errors else None,
        "kicks": len(travels),
        "min_ball_travel_m": float(np.min(travels)) if travels else None,
        "max_kick_direction_error_rad": float(np.max(errors)) if errors else None,
        "kick_duration_s": float(np.mean(durations)) if durations else None,
        "min_robot_distance_m": closest_m if robots > 1 else None,
        "solve_ms": 1e3 * sum(s.solve_s for s in stats) / max(1, sum(s.ticks for s in stats)),
        "rtf": sim_s / wall,
    }


def _print_summary(r: dict) -> None:
    def fmt(v, unit=""):
        return "-" if v is None else f"{v:.3f}{unit}"

    print(f"primitive {r['primitive']}, {r['robots']} robot(s), {r['seconds']:.1f} s simulated, seed {r['seed']}")
    print(f"  falls                      {r['falls']}")
    print(f"  max torso tilt             {fmt(r['max_tilt_rad'], ' rad')}")
    print(f"  mean forward speed         {fmt(r['forward_speed_mps'], ' m/s')}")
    print(f"  mean yaw rate (+ = left)   {fmt(r['yaw_rate_radps'], ' rad/s')}")
    print(f"  kicks                      {r['kicks']}")
    print(f"  ball travel (mean / min)   {fmt(r['ball_travel_m'], ' m')} / {fmt(r['min_ball_travel_m'], ' m')}")
    print(f"  kick direction error       {fmt(r['kick_direction_error_rad'], ' rad')} mean, "
          f"{fmt(r['max_kick_direction_error_rad'], ' rad')} max")
    print(f"  kick duration              {fmt(r['kick_duration_s'], ' s')}")
    print(f"  closest two robots came    {fmt(r['min_robot_distance_m'], ' m')}")
    print(f"  controller tick (QP)       {fmt(r['solve_ms'], ' ms')}")
    print(f"  real-time factor           {fmt(r['rtf'], 'x')}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m nao_wbc.trial", description=__doc__.splitlines()[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("--primitive", required=True, choices=PRIMITIVES, default=argparse.SUPPRESS,
                        help="what every robot does")
    parser.add_argument("--seconds", type=float, default=10.0, help="simulated time [s]")
    parser.add_argument("--robots", type=int, default=1, help="robots on the floor, in a row (1..30)")
    parser.add_argument("--spacing", type=float, default=10.0,
                        help="distance between neighbours [m]; far enough that 10 min of random walk "
                             "does not bring two together (the summary reports the closest approach)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the random primitive schedule")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON on the last line")
    args = parser.parse_args(argv)
    try:
        if not args.spacing > 0.5:
            raise ValueError(f"--spacing must be above 0.5 m (robots would start overlapping), got {args.spacing}")
        result = run_trial(args.primitive, args.seconds, args.robots, args.seed, progress=True,
                           spacing_m=args.spacing)
    except ValueError as e:
        parser.error(str(e))
    _print_summary(result)
    if args.json:
        print(json.dumps(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

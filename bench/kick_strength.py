"""How well a kick's strength sets the ball's roll-out: kicks asked for each distance, measured.

    taskset -c 1 python bench/kick_strength.py [--strengths 0.8,1.2,1.6,2,2.5,3,3.5] [--seconds 40] [--json]
    taskset -c 1 python bench/kick_strength.py --walk-up [--strengths 1,1.5,2,2.5,3,3.5,4] [--seconds 300]
    taskset -c 1 python bench/kick_strength.py --measure-table [--walk-up --seeds 0,1]   (the table, afresh)
    taskset -c 1 python bench/kick_strength.py --measure-table --in-walk --seeds 0,1    (the kick from a walk's)

Standing kicks (the default): for each asked roll-out it runs `python -m nao_wbc.trial --primitive kick
--strength-m S` (a ball boy puts the ball at the toe, alternating feet). With --walk-up it runs `--primitive
kick_at --robots 2 --strength-m S` instead (walk-up kicks at balls within 0.6 m, toward targets up to 90 degrees
off: the kick every match plays). It prints the mean roll-out, its ratio to the asked one, and the swing time
and kind of kick it chose (`nao_wbc.kick.KICK_ROLL_OUT`, or `WALK_UP_ROLL_OUT` after a walk-up), and how far a
kick's roll-out is off the asked one on average (mean |roll-out - asked| / asked). The issue's target: within
+-15% of the asked 1-6 m. With --measure-table it kicks with each of the table's swing times
instead and prints the table as measured (the mean over --seeds), to paste into kick.py after a change to the
kick; with --in-walk, kick_at trials with each of `IN_WALK_ROLL_OUT`'s contact speeds, counting the kicks from the
walk only (the others are the standing strongest kick).
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace

import numpy as np

from nao_wbc import kick as K
from nao_wbc.trial import run_trial

WALK_UP_ROBOTS = 2  # walk-up kicks: robots per trial (each with its own ball)


def _trial(walk_up: bool, seconds: float, seed: int, **kwargs) -> dict:
    if walk_up:
        return run_trial("kick_at", seconds, WALK_UP_ROBOTS, seed, **kwargs)
    return run_trial("kick", seconds, 1, seed, **kwargs)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--strengths", default=None,
                   help="asked roll-outs [m], comma-separated (default 0.8,...,3.5 standing; 1,...,4 walking up)")
    p.add_argument("--seconds", type=float, default=None,
                   help="simulated time per strength and seed [s] (default 40 standing, about 10 s a kick; "
                        "300 walking up, about 25 kicks a robot)")
    p.add_argument("--walk-up", action="store_true", help="kicks at the end of a walk-up (kick_at trials)")
    p.add_argument("--seeds", default="0", help="trial seeds, comma-separated: each strength or swing runs once a seed")
    p.add_argument("--measure-table", action="store_true", help="measure the roll-out of each table swing time")
    p.add_argument("--in-walk", action="store_true",
                   help="with --measure-table: the kick from a walk's table (each contact speed, kick_at trials)")
    p.add_argument("--json", action="store_true")
    a = p.parse_args(argv)
    try:
        seeds = [int(v) for v in a.seeds.split(",")]
    except ValueError:
        p.error(f"--seeds must be integers, comma-separated, got {a.seeds!r}")
    seconds = a.seconds if a.seconds is not None else (300.0 if a.walk_up or a.in_walk else 40.0)
    if not seconds > 0:
        p.error(f"--seconds must be positive, got {seconds}")
    if a.in_walk and not a.measure_table:
        p.error("--in-walk measures the kick from a walk's table: give --measure-table too")
    if a.measure_table and a.in_walk:
        return measure_in_walk_table(seconds, seeds, a.json)
    if a.measure_table:
        return measure_table(a.walk_up, seconds, seeds, a.json)
    default = "1,1.5,2,2.5,3,3.5,4" if a.walk_up else "0.8,1.2,1.6,2,2.5,3,3.5"
    strengths = [float(v) for v in (a.strengths or default).split(",")]
    if any(not s > 0 for s in strengths):
        p.error(f"--strengths must be positive distances [m], got {a.strengths}")
    rows = []
    for asked in strengths:
        runs = [_trial(a.walk_up, seconds, seed, strength_m=asked) for seed in seeds]
        roll_out, kicks, falls = _pooled(runs)
        error = _pooled_mean(runs, "ball_travel_error_rel")
        swing_s, kind = K.kick_for_strength(asked, a.walk_up)
        rows.append({"asked_m": asked, "swing_s": swing_s, "kick": kind, "kicks": kicks, "roll_out_m": roll_out,
                     "ratio": roll_out / asked, "mean_abs_error_rel": error, "falls": falls})
        print(f"asked {asked:4.2f} m: {kind} {swing_s:.2f} s, roll-out {roll_out:.2f} m ({rows[-1]['ratio']:.2f}x, "
              f"a kick off by {error:.1%} on average) over {kicks} kicks, {falls} falls", flush=True)
    worst = max(abs(row["ratio"] - 1.0) for row in rows)
    table = K.roll_out_table(a.walk_up)
    print(f"worst roll-out error {worst:.1%}; the table reaches {table[-1][0]:.2f}-{table[0][0]:.2f} m")
    if a.json:
        print(json.dumps({"walk_up": a.walk_up, "rows": rows, "worst_error_rel": worst}))
    return 0


def _pooled_mean(runs: list[dict], key: str) -> float:
    """The per-kick mean `key` over every kick of the runs (NaN without a kick; a run without one has None)."""
    kicked = [r for r in runs if r["kicks"]]
    if not kicked:
        return float("nan")
    return float(np.average([r[key] for r in kicked], weights=[r["kicks"] for r in kicked]))


def _pooled(runs: list[dict]) -> tuple[float, int, int]:
    """(mean roll-out over every kick of the runs [m], kicks, falls)."""
    return _pooled_mean(runs, "ball_travel_m"), sum(r["kicks"] for r in runs), sum(r["falls"] for r in runs)


def measure_table(walk_up: bool, seconds: float, seeds: list[int], as_json: bool) -> int:
    rows = []
    name = "WALK_UP_ROLL_OUT" if walk_up else "KICK_ROLL_OUT"
    for listed_m, swing_s, kind in K.roll_out_table(walk_up):
        kick = K.settings_for_kick(K.KickSettings(), swing_s, kind)
        roll_out, kicks, falls = _pooled([_trial(walk_up, seconds, seed, kick=kick) for seed in seeds])
        rows.append((round(roll_out, 2), swing_s, kind))
        print(f"{kind} {swing_s:.2f} s: roll-out {roll_out:.2f} m (table {listed_m:.2f}), "
              f"{kicks} kicks, {falls} falls", flush=True)
    print(f"{name} = (" + ", ".join(f'({m:.2f}, {t}, "{k}")' for m, t, k in rows) + ")")
    if as_json:
        print(json.dumps({"table": rows, "walk_up": walk_up, "seeds": seeds}))
    return 0


def measure_in_walk_table(seconds: float, seeds: list[int], as_json: bool) -> int:
    rows = []
    for listed_m, contact_mps in K.IN_WALK_ROLL_OUT:
        kick = replace(K.KickSettings(), in_walk=K.InWalkKickSettings(contact_mps=contact_mps))
        runs = [_trial(True, seconds, seed, kick=kick) for seed in seeds]
        n = sum(r["in_walk_kicks"] for r in runs)
        roll_out = (sum(r["in_walk_ball_travel_m"] * r["in_walk_kicks"] for r in runs if r["in_walk_kicks"]) / n
                    if n else float("nan"))
        falls = sum(r["falls"] for r in runs)
        rows.append((round(roll_out, 2), contact_mps))
        print(f"contact {contact_mps:.2f} m/s: roll-out {roll_out:.2f} m (table {listed_m:.2f}), {n} kicks from the "
              f"walk of {sum(r['kicks'] for r in runs)}, {falls} falls", flush=True)
    print("IN_WALK_ROLL_OUT = (" + ", ".join(f"({m:.2f}, {v})" for m, v in rows) + ")")
    if as_json:
        print(json.dumps({"in_walk_table": rows, "seeds": seeds}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

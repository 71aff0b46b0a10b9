"""Push recovery: the largest push the body survives 95% of the time, standing and walking.

    python bench/push.py [--impulses 0.5,1,1.5,2,2.5,2.75,3,3.5] [--primitives stay,walk] [--seconds 120] [--robots 4]
                         [--seed 0] [--json]

For each primitive and impulse, a push trial (`python -m nao_wbc.trial --primitive P --push-n N`): every robot
pushed in the torso every 2-4 s, in a random direction, with a horizontal impulse of N newton-seconds over
50 ms (1 N s changes a 5.2 kg NAO's velocity by 0.19 m/s). A push is survived if the robot does not fall within
2 s. Prints the survival rate per impulse and, per primitive, the largest impulse survived at least 95% of
the time (and every weaker impulse tried was survived as often).
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402

from nao_wbc.trial import PRIMITIVES, run_trial  # noqa: E402

SURVIVAL_TARGET = 0.95


def sweep(primitive: str, impulses: list[float], seconds: float, robots: int, seed: int) -> dict:
    rows = []
    for n in impulses:
        r = run_trial(primitive, seconds, robots, seed, progress=True, push_ns=n)
        rows.append({"impulse_ns": n, "pushes": r["pushes"], "survived": r["pushes_survived"],
                     "rate": r["push_survival_rate"], "falls": r["falls"]})
    survived = None
    for row in rows:
        if row["rate"] is None or row["rate"] < SURVIVAL_TARGET:
            break
        survived = row["impulse_ns"]
    return {"primitive": primitive, "rows": rows, "survived_95_ns": survived}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python bench/push.py", description=__doc__.splitlines()[0],
                                formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument("--impulses", default="0.5,1,1.5,2,2.5,2.75,3,3.5", help="impulses to try, ascending [N s]")
    p.add_argument("--primitives", default="stay,walk", help="what the robots do while pushed")
    p.add_argument("--seconds", type=float, default=120.0, help="simulated time per trial [s]")
    p.add_argument("--robots", type=int, default=4)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", action="store_true")
    a = p.parse_args(argv)
    try:
        impulses = [float(v) for v in a.impulses.split(",")]
    except ValueError:
        p.error(f"--impulses must be numbers separated by commas, got {a.impulses!r}")
    if impulses != sorted(impulses) or not all(n > 0 for n in impulses):
        p.error(f"--impulses must be positive and ascend, got {a.impulses}")
    primitives = [prim.strip() for prim in a.primitives.split(",")]
    for prim in primitives:
        if prim not in PRIMITIVES:
            p.error(f"unknown primitive {prim!r} in --primitives; choose from {', '.join(PRIMITIVES)}")
    try:
        results = [sweep(prim, impulses, a.seconds, a.robots, a.seed) for prim in primitives]
    except ValueError as err:
        p.error(str(err))
    for res in results:
        cells = ", ".join(f"{row['impulse_ns']:g} N s {row['survived']}/{row['pushes']}" for row in res["rows"])
        best = "none" if res["survived_95_ns"] is None else f"{res['survived_95_ns']:g} N s"
        print(f"{res['primitive']}: {cells}; survived 95%: {best}")
    if a.json:
        print(json.dumps(results))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""How well a kick's strength sets the ball's roll-out: standing kicks asked for each distance, measured.

    taskset -c 1 python bench/kick_strength.py [--strengths 0.8,1.2,1.6,2,2.5,3,3.5] [--seconds 40] [--json]
    taskset -c 1 python bench/kick_strength.py --measure-table    (the table itself, measured afresh)

For each asked roll-out it runs `python -m nao_wbc.trial --primitive kick --strength-m S` (a ball boy puts the
ball at the toe, alternating feet) and prints the mean roll-out, its ratio to the asked one, and the swing time
and kind of kick it chose (`nao_wbc.kick.KICK_ROLL_OUT`). The issue's target: within +-15% of the asked 1-6 m.
With --measure-table it kicks with each of the table's swing times instead and prints the table as measured,
to paste into kick.py after a change to the kick.
"""

from __future__ import annotations

import argparse
import json

from nao_wbc.kick import KICK_ROLL_OUT, KickSettings, kick_for_strength, settings_for_kick
from nao_wbc.trial import run_trial


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--strengths", default="0.8,1.2,1.6,2,2.5,3,3.5", help="asked roll-outs [m], comma-separated")
    p.add_argument("--seconds", type=float, default=40.0, help="simulated time per strength [s] (about 10 s a kick)")
    p.add_argument("--measure-table", action="store_true", help="measure the roll-out of each table swing time")
    p.add_argument("--json", action="store_true")
    a = p.parse_args(argv)
    if a.measure_table:
        return measure_table(a.seconds, a.json)
    strengths = [float(v) for v in a.strengths.split(",")]
    if any(not s > 0 for s in strengths):
        p.error(f"--strengths must be positive distances [m], got {a.strengths}")
    rows = []
    for asked in strengths:
        r = run_trial("kick", a.seconds, 1, 0, strength_m=asked)
        swing_s, kind = kick_for_strength(asked)
        rows.append({"asked_m": asked, "swing_s": swing_s, "kick": kind, "kicks": r["kicks"],
                     "roll_out_m": r["ball_travel_m"], "ratio": r["ball_travel_m"] / asked, "falls": r["falls"]})
        print(f"asked {asked:4.2f} m: {kind} {swing_s:.2f} s, roll-out {r['ball_travel_m']:.2f} m "
              f"({rows[-1]['ratio']:.2f}x) over {r['kicks']} kicks, {r['falls']} falls", flush=True)
    worst = max(abs(row["ratio"] - 1.0) for row in rows)
    reach = f"{KICK_ROLL_OUT[-1][0]:.2f}-{KICK_ROLL_OUT[0][0]:.2f} m"
    print(f"worst roll-out error {worst:.1%}; the table reaches {reach}")
    if a.json:
        print(json.dumps({"rows": rows, "worst_error_rel": worst}))
    return 0


def measure_table(seconds: float, as_json: bool) -> int:
    rows = []
    for listed_m, swing_s, kind in KICK_ROLL_OUT:
        r = run_trial("kick", seconds, 1, 0, kick=settings_for_kick(KickSettings(), swing_s, kind))
        rows.append((round(r["ball_travel_m"], 2), swing_s, kind))
        print(f"{kind} {swing_s:.2f} s: roll-out {r['ball_travel_m']:.2f} m (table {listed_m:.2f}), "
              f"{r['kicks']} kicks, {r['falls']} falls", flush=True)
    print("KICK_ROLL_OUT = (" + ", ".join(f'({m:.2f}, {t}, "{k}")' for m, t, k in rows) + ")")
    if as_json:
        print(json.dumps({"table": rows}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

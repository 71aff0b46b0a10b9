"""How well a kick's strength sets the ball's roll-out: standing kicks asked for each distance, measured.

    taskset -c 1 python bench/kick_strength.py [--strengths 0.8,1.2,1.6,2,2.5,3,3.5] [--seconds 40] [--json]

For each asked roll-out it runs `python -m nao_wbc.trial --primitive kick --strength-m S` (a ball boy puts the
ball at the toe, alternating feet) and prints the mean roll-out, its ratio to the asked one, and the swing time
the kick chose (`nao_wbc.kick.SWING_ROLL_OUT`). The issue's target: within +-15% of the asked 1-6 m.
"""

from __future__ import annotations

import argparse
import json

from nao_wbc.kick import SWING_ROLL_OUT, swing_for_strength
from nao_wbc.trial import run_trial


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--strengths", default="0.8,1.2,1.6,2,2.5,3,3.5", help="asked roll-outs [m], comma-separated")
    p.add_argument("--seconds", type=float, default=40.0, help="simulated time per strength [s] (about 10 s a kick)")
    p.add_argument("--json", action="store_true")
    a = p.parse_args(argv)
    strengths = [float(v) for v in a.strengths.split(",")]
    if any(not s > 0 for s in strengths):
        p.error(f"--strengths must be positive distances [m], got {a.strengths}")
    rows = []
    for asked in strengths:
        r = run_trial("kick", a.seconds, 1, 0, strength_m=asked)
        rows.append({"asked_m": asked, "swing_s": swing_for_strength(asked), "kicks": r["kicks"],
                     "roll_out_m": r["ball_travel_m"], "ratio": r["ball_travel_m"] / asked, "falls": r["falls"]})
        print(f"asked {asked:4.2f} m: swing {rows[-1]['swing_s']:.2f} s, roll-out {r['ball_travel_m']:.2f} m "
              f"({rows[-1]['ratio']:.2f}x) over {r['kicks']} kicks, {r['falls']} falls", flush=True)
    worst = max(abs(row["ratio"] - 1.0) for row in rows)
    reach = f"{SWING_ROLL_OUT[-1][1]:.2f}-{SWING_ROLL_OUT[0][1]:.2f} m"
    print(f"worst roll-out error {worst:.1%}; the table reaches {reach}")
    if a.json:
        print(json.dumps({"rows": rows, "worst_error_rel": worst}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

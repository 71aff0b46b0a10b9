"""Real-time factor of the whole match: 8 controllers, physics, both teams' policies and the policy server.

    taskset -c 1 python bench/match.py [--seconds 30] [--home chaser] [--away formation] [--html] [--json]

Plays one physics match through the in-process server in lock-step mode (what examples/match.py runs) and
prints simulated seconds per wall second; with --html the recording is included. Goal: at least 2x on one core.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from tactics.play import MatchRequest, play_match


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=30.0, help="simulated match length [s]")
    p.add_argument("--home", default="chaser")
    p.add_argument("--away", default="formation")
    p.add_argument("--html", action="store_true", help="record to HTML as well")
    p.add_argument("--json", action="store_true")
    a = p.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        req = MatchRequest(home=a.home, away=a.away, minutes=a.seconds / 60.0, progress=False,
                           html=Path(tmp) / "match.html" if a.html else None)
        t0 = time.perf_counter()
        summary = play_match(req)
        wall_s = time.perf_counter() - t0
    result = {"simulated_s": a.seconds, "wall_s": wall_s, "rtf": a.seconds / wall_s, "robots": 8,
              "teams": [a.home, a.away], "recorded": a.html, "default_commands": summary["default_commands"]}
    print(f"{a.home} v {a.away}, {a.seconds:.0f} s simulated in {wall_s:.1f} s: {result['rtf']:.2f}x real time"
          f"{' (with HTML recording)' if a.html else ''}; {summary['default_commands']} late commands")
    if a.json:
        print(json.dumps(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""A 4v4 match in full physics between two named teams, through the policy server, recorded to HTML.

    python examples/match.py --home mfac --away formation --minutes 2 --html match.html [--live] [--seed 0]

Teams: a method in models/ (dqn, ppo, hrl, ac, mfac) or a scripted team (static, chaser, formation).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from tactics.play import MatchRequest, check_request, play_match, statistics_table
from tactics.serve import MODES


def parse_args(argv: list[str] | None = None) -> MatchRequest:
    d = MatchRequest()
    p = argparse.ArgumentParser(prog="python examples/match.py", description=__doc__.splitlines()[0])
    p.add_argument("--home", default=d.home, help=f"blue team, attacks +x (default {d.home})")
    p.add_argument("--away", default=d.away, help=f"red team (default {d.away})")
    p.add_argument("--minutes", type=float, default=d.minutes, help="simulated match length [min]; fractions allowed")
    p.add_argument("--html", type=Path, default=d.html, help="the recording (one offline HTML file); '' for none")
    p.add_argument("--live", action="store_true", help="also watch it in a live meshcat viewer")
    p.add_argument("--seed", type=int, default=d.seed, help="same seed, same match")
    p.add_argument("--mode", choices=MODES, default=d.mode, help="server mode: lock-step sync, or realtime deadlines")
    p.add_argument("--port", type=int, default=d.port, help="policy server port on loopback (0: any free one)")
    a = p.parse_args(argv)
    html = None if a.html is not None and str(a.html) == "" else a.html
    req = MatchRequest(home=a.home, away=a.away, minutes=a.minutes, seed=a.seed, html=html, live=a.live,
                       mode=a.mode, port=a.port)
    try:
        check_request(req)
    except (ValueError, OSError) as error:
        p.error(str(error))
    return req


def main(argv: list[str] | None = None) -> int:
    req = parse_args(argv)
    try:
        summary = play_match(req)
    except OSError as error:  # the port is taken: said before any physics
        print(f"error: {error}", file=sys.stderr)
        return 2
    print(statistics_table(summary))
    if "html" in summary:
        size_mb = Path(summary["html"]).stat().st_size / 1e6
        print(f"\nrecorded to {summary['html']} ({size_mb:.1f} MB): open it in a browser")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

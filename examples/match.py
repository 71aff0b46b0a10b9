"""A 4v4 match in full physics between two named teams, through the policy server, recorded to HTML.

    python examples/match.py --home mfac --away formation --minutes 2 --html match.html [--live] [--seed 0]
                             [--team-size 4]

Teams: a method in models/ (dqn, ppo, hrl, ac, mfac), a scripted team (static, chaser, formation) or a checkpoint.
While it plays, one line on stderr shows the simulated clock, the score and each team's falls.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from envs.scripted import SCRIPTED_TEAMS
from tactics.checkpoint import ALGOS
from tactics.cli import DefaultsHelpFormatter
from tactics.play import MatchRequest, check_request, play_match, statistics_table
from tactics.serve import MODES

TEAM_CHOICES = f"{', '.join(ALGOS)} (trained, models/), {', '.join(SCRIPTED_TEAMS)} (scripted), or a checkpoint file"


class _HelpFormatter(DefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    """--help with every default shown and the module docstring kept as written."""


def parse_args(argv: list[str] | None = None) -> MatchRequest:
    d = MatchRequest()
    p = argparse.ArgumentParser(prog="python examples/match.py", description=__doc__, formatter_class=_HelpFormatter)
    p.add_argument("--home", default=d.home, metavar="TEAM", help=f"blue team, attacks +x: {TEAM_CHOICES}")
    p.add_argument("--away", default=d.away, metavar="TEAM", help="red team, same choices")
    p.add_argument("--minutes", type=float, default=d.minutes,
                   help="simulated match length [min]; fractions allowed (0.2 is a 12 s match)")
    p.add_argument("--html", default=str(d.html), metavar="PATH",
                   help="the recording (one offline HTML file); '' for none")
    p.add_argument("--live", action="store_true", help="also watch it in a live meshcat viewer")
    p.add_argument("--seed", type=int, default=d.seed, help="same seed, same match")
    p.add_argument("--mode", choices=MODES, default=d.mode, help="server mode: lock-step sync, or realtime deadlines")
    p.add_argument("--port", type=int, default=d.port, help="policy server port on loopback (0: any free one)")
    p.add_argument("--team-size", type=int, default=d.team_size,
                   help="robots a side, 1-11 (the field scales with sqrt(N / 4)); the policies play any N")
    a = p.parse_args(argv)
    # a str, not a Path: Path("") is "." and '' (no recording) would become the current folder
    req = MatchRequest(home=a.home, away=a.away, minutes=a.minutes, seed=a.seed, html=Path(a.html) if a.html else None,
                       live=a.live, mode=a.mode, port=a.port, team_size=a.team_size)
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

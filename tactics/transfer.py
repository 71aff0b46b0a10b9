"""Transfer: the tactics evaluation replayed in full physics (MuJoCo, 8 whole-body-controlled NAOs).

The physics world runs one match at a time at about 2.7x real time on one core, so its evaluation is fewer,
shorter matches than the tactical one (stated with every table). Policies see the same observations and act
the same way as in the tactical world; the commands equal the policy server's in sync mode (tested there).
"""

from __future__ import annotations

import sys

from tqdm import tqdm

from envs import make_match
from tactics.match_loop import play_out

PHYSICS_MATCH_LENGTH_S = 60.0  # default physics evaluation match [s] (the tactical one is 600 s)


def play_physics_matches(blue, red, num_matches: int, seed: int, team_size: int = 4,
                         match_length_s: float = PHYSICS_MATCH_LENGTH_S, progress: bool = True) -> list[dict]:
    """num_matches physics matches, blue vs red (policies with act/reset), seeds seed, seed+1, ...; statistics."""
    summaries = []
    for m in tqdm(range(num_matches), desc="physics matches", unit="match", disable=not progress, file=sys.stderr):
        match = make_match("physics", team_size=team_size, seed=seed + m, match_length_s=match_length_s)
        summaries += play_out(match, match.reset(seed=seed + m), blue, red, seed + m)
    return summaries

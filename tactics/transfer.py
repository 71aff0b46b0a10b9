"""Transfer: the tactics evaluation replayed in full physics (MuJoCo, 8 whole-body-controlled NAOs).

The physics world runs one match at a time at about 2.7x real time on one core, so its evaluation is fewer,
shorter matches than the tactical one (stated with every table). Policies see the same observations and act
the same way as in the tactical world; the commands equal the policy server's in sync mode (tested there).
"""

from __future__ import annotations

import sys

import numpy as np
from tqdm import tqdm

from envs import make_match

PHYSICS_MATCH_LENGTH_S = 60.0  # default physics evaluation match [s] (the tactical one is 600 s)


def play_physics_matches(blue, red, num_matches: int, seed: int, team_size: int = 4,
                         match_length_s: float = PHYSICS_MATCH_LENGTH_S, progress: bool = True) -> list[dict]:
    """num_matches physics matches, blue vs red (policies with act/reset), seeds seed, seed+1, ...; statistics."""
    summaries = []
    n = team_size
    for m in tqdm(range(num_matches), desc="physics matches", unit="match", disable=not progress, file=sys.stderr):
        match = make_match("physics", team_size=n, seed=seed + m, match_length_s=match_length_s)
        obs = match.reset(seed=seed + m)
        for policy, offset in ((blue, 0), (red, 1)):
            if callable(getattr(policy, "reset", None)):
                policy.reset(seed + m + offset)
        primitives = np.empty((1, 2 * n), dtype=np.int64)
        for _ in range(match.referee.match_ticks):
            primitives[0, :n] = np.asarray(blue.act(obs[0, :n]), dtype=np.int64)
            primitives[0, n:] = np.asarray(red.act(obs[0, n:]), dtype=np.int64)
            obs = match.step(primitives).observation
        summaries.append(match.stats.summary(0))
    return summaries

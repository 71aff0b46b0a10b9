"""Random streams of a seeded batch of matches: every match draws from its own, whatever batch it is played in.

Match k of seed s (k counted from the first match of an evaluation or a training batch) draws from children
of `SeedSequence(s)` keyed (k, stream): stream 0 and 1 are the two teams' (falls, kick spreads), stream 2 the
referee's (coin tosses), stream 3 the physics world's (`envs.variation`: kick-offs, sensors, servos, ball). So
a match plays the same alone, in a batch of 64, or as the 20th match of a batch started at match 7: a runner
may split an evaluation into batches any way it likes (`tactics.runner`).
"""

from __future__ import annotations

import numpy as np

TEAM_STREAMS = (0, 1)
REFEREE_STREAM = 2
PHYSICS_STREAM = 3  # the physics world's variation (`envs.variation`)


def match_rngs(seed: int | None, num_matches: int, stream: int, first_match: int = 0) -> list[np.random.Generator]:
    """One generator per match of the batch: matches first_match .. first_match + num_matches - 1 of seed, on
    the named stream. seed None draws fresh entropy (a different batch every call)."""
    entropy = np.random.SeedSequence(seed).entropy
    return [np.random.default_rng(np.random.SeedSequence(entropy, spawn_key=(first_match + k, stream)))
            for k in range(num_matches)]

"""The match loop both evaluations share: two team policies play B matches of any world to full time."""

from __future__ import annotations

import numpy as np

from envs.pettingzoo_env import opponent_act


def play_out(match, obs: np.ndarray, blue, red, seed: int) -> list[dict]:
    """Play a freshly reset match (any world, B batched matches, obs (B, 2N, D) its first observation) to
    full time, blue vs red, the policies reset with seed and seed + 1; each of the B matches' statistics."""
    b, n = match.num_matches, match.team_size
    for policy, offset in ((blue, 0), (red, 1)):
        if callable(getattr(policy, "reset", None)):
            policy.reset(seed + offset)
    primitives = np.empty((b, 2 * n), dtype=np.int64)
    for _ in range(match.referee.match_ticks):
        primitives[:, :n] = opponent_act(blue, obs[:, :n].reshape(b * n, -1)).reshape(b, n)
        primitives[:, n:] = opponent_act(red, obs[:, n:].reshape(b * n, -1)).reshape(b, n)
        obs = match.step(primitives).observation
    return [match.stats.summary(m) for m in range(b)]

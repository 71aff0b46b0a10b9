"""The match loop both evaluations share: two team policies play B matches of any world to full time."""

from __future__ import annotations

import numpy as np

from envs.pettingzoo_env import opponent_act


def reset_policies(blue, red, seed: int) -> None:
    """Reset the policies that keep state (options, held choices) with seed and seed + 1."""
    for policy, offset in ((blue, 0), (red, 1)):
        if callable(getattr(policy, "reset", None)):
            policy.reset(seed + offset)


def team_primitives(obs: np.ndarray, blue, red, team_size: int) -> np.ndarray:
    """(B, 2N) both teams' primitives for observations (B, 2N, D): blue plays the first N rows, red the rest."""
    b, n = obs.shape[0], team_size
    primitives = np.empty((b, 2 * n), dtype=np.int64)
    primitives[:, :n] = opponent_act(blue, obs[:, :n].reshape(b * n, -1)).reshape(b, n)
    primitives[:, n:] = opponent_act(red, obs[:, n:].reshape(b * n, -1)).reshape(b, n)
    return primitives


def play_out(match, obs: np.ndarray, blue, red, seed: int) -> list[dict]:
    """Play a freshly reset match (any world, B batched matches, obs (B, 2N, D) its first observation) to
    full time, blue vs red, the policies reset with seed and seed + 1; each of the B matches' statistics."""
    reset_policies(blue, red, seed)
    for _ in range(match.referee.match_ticks):
        obs = match.step(team_primitives(obs, blue, red, match.team_size)).observation
    return [match.stats.summary(m) for m in range(match.num_matches)]

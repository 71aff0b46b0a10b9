"""A seeded Stable-Baselines3 VecEnv over B tactical matches: one slot per learning robot, shared parameters."""

from __future__ import annotations

import gymnasium
import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from .actions import ACTION_COUNT
from .match import SoccerMatch
from .pettingzoo_env import check_opponent, opponent_act


class SoccerVecEnv(VecEnv):
    """Slots are robots: match b's learning robots fill slots b*L .. b*L + L - 1 (L = 2N in self-play, else N,
    blue's robots in index order). Every slot sees its own team-frame observation, so one policy serves all.

    A match that reaches full time ends its slots' episodes (dones, TimeLimit.truncated, terminal_observation,
    an "episode" record and the match statistics in infos) and restarts from kick-off. `seed(s)` makes the next
    `reset()` replay exactly; the opponent, if any, is called once per step on (B*N, D) rows in the same order.
    """

    def __init__(self, match: SoccerMatch, opponent=None, seed: int | None = 0):
        self.match = match
        self.opponent = check_opponent(opponent)
        n, b = match.team_size, match.num_matches
        self._learners = n if opponent is not None else 2 * n
        low, high = match.layout.bounds(match.field)
        self.render_mode = None
        super().__init__(b * self._learners, gymnasium.spaces.Box(low, high, dtype=np.float32),
                         gymnasium.spaces.Discrete(ACTION_COUNT))
        self._seed = seed
        self._actions = np.zeros(self.num_envs, dtype=np.int64)
        self._obs = None
        self._returns = np.zeros(self.num_envs)
        self._lengths = np.zeros(b, dtype=np.int64)

    def seed(self, seed: int | None = None):
        self._seed = seed
        return [seed] * self.num_envs

    def reset(self) -> np.ndarray:
        self._obs = self.match.reset(seed=self._seed)
        self._seed = None
        self._returns[:] = 0.0
        self._lengths[:] = 0
        if self.opponent is not None and callable(getattr(self.opponent, "reset", None)):
            self.opponent.reset(None)
        return self._slots(self._obs)

    def _slots(self, per_robot: np.ndarray) -> np.ndarray:
        """(B, R, ...) -> (B*L, ...) for the learning robots."""
        part = per_robot[:, : self._learners]
        return part.reshape(self.num_envs, *per_robot.shape[2:])

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions, dtype=np.int64).reshape(self.num_envs)

    def step_wait(self):
        b, n = self.match.num_matches, self.match.team_size
        primitives = np.empty((b, 2 * n), dtype=np.int64)
        primitives[:, : self._learners] = self._actions.reshape(b, self._learners)
        if self.opponent is not None:
            foes = self._obs[:, n:].reshape(b * n, -1)
            primitives[:, n:] = opponent_act(self.opponent, foes).reshape(b, n)
        tick = self.match.step(primitives)
        self._obs = tick.observation
        rewards = self._slots(tick.reward).astype(np.float32)
        self._returns += rewards
        self._lengths += 1
        dones = np.repeat(tick.full_time, self._learners)
        infos = [{} for _ in range(self.num_envs)]
        if tick.full_time.any():
            self._finish(tick.full_time, infos)
        return self._slots(self._obs), rewards, dones, infos

    def _finish(self, ended: np.ndarray, infos: list[dict]) -> None:
        terminal = self._slots(self._obs)
        for m in np.nonzero(ended)[0]:
            stats = self.match.stats.summary(int(m))
            for s in range(m * self._learners, (m + 1) * self._learners):
                infos[s] = {"terminal_observation": terminal[s].copy(), "TimeLimit.truncated": True,
                            "episode": {"r": float(self._returns[s]), "l": int(self._lengths[m])},
                            "statistics": stats}
        self._returns[np.repeat(ended, self._learners)] = 0.0
        self._lengths[ended] = 0
        self._obs = self._obs.copy()
        self._obs[ended] = self.match.reset(mask=ended)[ended]

    def close(self) -> None:
        pass

    def get_attr(self, attr_name: str, indices=None) -> list:
        return [getattr(self, attr_name)] * len(self._indices(indices))

    def set_attr(self, attr_name: str, value, indices=None) -> None:
        setattr(self, attr_name, value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list:
        result = getattr(self, method_name)(*method_args, **method_kwargs)
        return [result] * len(self._indices(indices))

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False] * len(self._indices(indices))

    def _indices(self, indices) -> list[int]:
        if indices is None:
            return list(range(self.num_envs))
        return [indices] if isinstance(indices, int) else list(indices)


def make_vec_env(num_matches: int, team_size: int = 4, opponent=None, seed: int | None = 0, **match_kwargs):
    """A SoccerVecEnv over num_matches tactical matches (match_kwargs as for `envs.make_match`)."""
    from . import make_match

    return SoccerVecEnv(make_match("tactical", team_size, num_matches, seed, **match_kwargs), opponent, seed)

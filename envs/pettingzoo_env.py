"""The match as a PettingZoo ParallelEnv: per-robot observations, primitives, rewards and reward terms."""

from __future__ import annotations

import gymnasium
import numpy as np
from pettingzoo import ParallelEnv

from .actions import ACTION_COUNT, Action
from .match import SoccerMatch
from .observation import __doc__ as OBSERVATION_DOC

TEAM_NAMES = ("blue", "red")  # team 0 attacks +x in the world frame, team 1 attacks -x


def agent_names(team_size: int) -> list[str]:
    """blue_0 .. blue_{N-1}, red_0 .. red_{N-1}: robot index order."""
    return [f"{team}_{k}" for team in TEAM_NAMES for k in range(team_size)]


def check_opponent(opponent):
    """The opponent itself if it can act (a callable or an object with .act), else a TypeError saying how."""
    if opponent is None or callable(opponent) or callable(getattr(opponent, "act", None)):
        return opponent
    raise TypeError(f"opponent must be None (self-play) or a policy: a callable or an object with "
                    f"act(observations (N, D)) -> primitives (N,); got {opponent!r}. Scripted teams by name: "
                    "envs.scripted.scripted_team(name)")


def opponent_act(opponent, observations: np.ndarray) -> np.ndarray:
    act = opponent.act if callable(getattr(opponent, "act", None)) else opponent
    return np.asarray(act(observations), dtype=np.int64)


class SoccerParallelEnv(ParallelEnv):
    __doc__ = f"""N vs N NAO soccer, one match (a SoccerMatch with B = 1) as a ParallelEnv.

    Agents: without an opponent, all 2N robots (self-play); with one, only blue's N robots, and the
    opponent policy plays red from red's own observations (rows in robot order).
    Action: Discrete(6), an `envs.actions.Action` (WALK, TURN_LEFT, TURN_RIGHT, SHOOT, STAY, PASS); a busy
    or fallen robot's action is ignored. Reward: the composite chosen by name (`envs.rewards`); infos
    carry each term (r_goal, r_close, r_control) and the composite's parts. The episode is the match:
    truncated at full time, never terminated (goals restart from kick-off). infos also carry the score and,
    at full time, the statistics (`envs.stats`).

    Observation (Box, float32):
    {OBSERVATION_DOC}"""

    metadata = {"name": "nao_soccer_tactical_v0", "render_modes": [], "is_parallelizable": True}

    def __init__(self, match: SoccerMatch, opponent=None, seed: int | None = 0):
        if match.num_matches != 1:
            raise ValueError(f"a ParallelEnv plays one match; got num_matches={match.num_matches}")
        self.match = match
        self.opponent = check_opponent(opponent)
        n = match.team_size
        self.team_size = n
        names = agent_names(n)
        self.possible_agents = names[:n] if opponent is not None else names
        self.agents: list[str] = []
        self._index = {a: i for i, a in enumerate(names)}
        low, high = match.layout.bounds(match.field)
        self._obs_space = gymnasium.spaces.Box(low, high, dtype=np.float32)
        self._act_space = gymnasium.spaces.Discrete(ACTION_COUNT)
        self._seed = seed
        self._obs = None

    def observation_space(self, agent: str) -> gymnasium.spaces.Box:
        """The same space object for every agent and call."""
        return self._obs_space

    def action_space(self, agent: str) -> gymnasium.spaces.Discrete:
        return self._act_space

    def reset(self, seed: int | None = None, options: dict | None = None):
        if seed is None and self._seed is not None:
            seed, self._seed = self._seed, None
        if seed is not None:
            self._obs_space.seed(seed)
            self._act_space.seed(seed)
        self._obs = self.match.reset(seed=seed)[0]
        if self.opponent is not None and callable(getattr(self.opponent, "reset", None)):
            self.opponent.reset(seed)
        self.agents = list(self.possible_agents)
        return self._observations(), {a: {} for a in self.agents}

    def _observations(self) -> dict[str, np.ndarray]:
        return {a: self._obs[self._index[a]] for a in self.agents}

    def step(self, actions: dict[str, int]):
        n = self.team_size
        primitives = np.full(2 * n, int(Action.STAY), dtype=np.int64)
        for agent, action in actions.items():
            primitives[self._index[agent]] = int(action)
        if self.opponent is not None:
            primitives[n:] = opponent_act(self.opponent, self._obs[n:])
        tick = self.match.step(primitives[None])
        self._obs = tick.observation[0]
        done = bool(tick.full_time[0])
        rewards = {a: float(tick.reward[0, self._index[a]]) for a in self.agents}
        infos = {a: self._info(tick, self._index[a], done) for a in self.agents}
        obs = self._observations()
        terminations = {a: False for a in self.agents}
        truncations = {a: done for a in self.agents}
        if done:
            self.agents = []
        return obs, rewards, terminations, truncations, infos

    def _info(self, tick, i: int, done: bool) -> dict:
        info = {f"r_{k}": float(v[0, i]) for k, v in tick.terms.items()}
        info["reward_parts"] = {k: float(v[0, i]) for k, v in tick.composite_parts.items()}
        info["score"] = self.match.referee.score[0].tolist()
        if done:
            info["statistics"] = self.match.stats.summary(0)
        return info

"""The 8 direction options of the hierarchy, how they enter the low level, and the VecEnv that runs them.

An option is a direction of travel in the team frame (`OPTION_ANGLES_RAD`: 0 = toward the attacked goal,
counter-clockwise in 45 degree steps). The high level picks one for every robot every DELTA decision ticks
(all robots at once; matches start together and last a whole number of option periods); it holds until the
next decision or full time.

How the option enters the low level (PPO over primitives, every tick):
- observation: the robot features (`tactics.features`) followed by `option_encoding`: the option one-hot (8)
  and the option direction in the body frame (cos, sin of the direction minus the heading), 10 numbers;
- reward: the training reward (`tactics.team_env.TrainingReward`) plus OPTION_FOLLOW_PER_TICK x
  `option_following` (how far the robot moved along the option direction this tick, as a share of a full
  walk step, in [-1, 1]): 0.02 a tick, 40% of what ball_reach pays for walking straight at the ball, so
  the option steers but does not override the ball. (Trials that took ball_reach away from the low level,
  leaving going to the ball to the high level alone, learned far slower: a robot turns 45 degrees in about
  one option period, so one option's own effect on the return is small against the state's.)

The high level sees the robot features of the decision tick and earns the training reward (without the
option-following bonus) summed over the option, discounted per tick:
R = sum_k gamma^k r_{t+k}, then bootstraps with gamma^k at the next decision (`tactics.hierarchy`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from envs.observation import ObservationLayout, team_size_of
from tactics.features import FEATURE_SIZE, NEIGHBOURS, robot_features
from tactics.team_env import FeatureVecEnv, feature_space

OPTION_COUNT = 8
OPTION_ANGLES_RAD = np.arange(OPTION_COUNT) * (2.0 * math.pi / OPTION_COUNT)
OPTION_ENCODING_SIZE = OPTION_COUNT + 2
LOW_LEVEL_INPUT_SIZE = FEATURE_SIZE + OPTION_ENCODING_SIZE
DELTA_TICKS = 5  # the high level decides every 5 decision ticks (1 s)
OPTION_FOLLOW_PER_TICK = 0.02  # low-level reward for a full walk step along the option


def one_hot(options: np.ndarray, count: int = OPTION_COUNT) -> np.ndarray:
    return np.eye(count, dtype=np.float32)[np.asarray(options, dtype=np.int64)]


def option_encoding(options: np.ndarray, raw_obs: np.ndarray) -> np.ndarray:
    """(M, 10): one-hot option and its direction in the body frame, for (M,) options and (M, D) observations."""
    lay = ObservationLayout(team_size_of(raw_obs))
    heading = np.arctan2(raw_obs[:, lay.heading.start + 1], raw_obs[:, lay.heading.start])
    rel = OPTION_ANGLES_RAD[options] - heading
    return np.concatenate([one_hot(options), np.stack([np.cos(rel), np.sin(rel)], axis=1)], axis=1).astype(
        np.float32)


def option_following(prev_raw: np.ndarray, raw: np.ndarray, options: np.ndarray, walk_step_m: float) -> np.ndarray:
    """(M,) displacement along the option direction between two observations, in walk steps, clipped to [-1, 1]."""
    moved = raw[:, 0:2] - prev_raw[:, 0:2]
    along = moved[:, 0] * np.cos(OPTION_ANGLES_RAD[options]) + moved[:, 1] * np.sin(OPTION_ANGLES_RAD[options])
    return np.clip(along / walk_step_m, -1.0, 1.0)


def teammate_order(team_size: int) -> np.ndarray:
    """(N, N-1): robot i's teammates in the order its observation lists them (index order, itself left out)."""
    return np.array([[k for k in range(team_size) if k != i] for i in range(team_size)], dtype=np.int64).reshape(
        team_size, team_size - 1)


def uniform_mean_option(m: int) -> np.ndarray:
    """(m, 8) the mean option 1/8 each: what a robot is given at a match's first decision, with no earlier one."""
    return np.full((m, OPTION_COUNT), 1.0 / OPTION_COUNT, dtype=np.float32)


def neighbour_mean_option(options: np.ndarray, raw_obs: np.ndarray, neighbours: int = NEIGHBOURS) -> np.ndarray:
    """Mean one-hot option of each robot's neighbours, (M, 8), for rows grouped by team in robot order.

    Neighbours: the `neighbours` teammates nearest to the robot (distances from raw_obs, the observation
    of the tick the mean is taken at), so for 4v4 all three teammates; the robot itself is never one. A
    robot without teammates gets the uniform mean 1/8.
    """
    n = team_size_of(raw_obs)
    m = options.shape[0]
    if n == 1:
        return uniform_mean_option(m)
    group = options.reshape(-1, n)  # (G, N)
    robot = np.arange(m) % n
    mates = group[np.arange(m) // n][np.arange(m)[:, None], teammate_order(n)[robot]]  # (M, N-1)
    own = raw_obs[:, ObservationLayout(n).own].reshape(m, n, 2)
    dist = np.hypot(*(own[:, 1:] - own[:, :1]).transpose(2, 0, 1))  # (M, N-1), same order as mates
    k = min(neighbours, n - 1)
    nearest = np.argsort(dist, axis=1, kind="stable")[:, :k]
    chosen = np.take_along_axis(mates, nearest, axis=1)
    return one_hot(chosen).mean(axis=1)


@dataclass
class OptionBatch:
    """High-level transitions, one row per robot and option period."""

    state: list[np.ndarray] = field(default_factory=list)  # (T, F) features at the decision tick
    option: list[np.ndarray] = field(default_factory=list)  # (T,) the option chosen
    mean_before: list[np.ndarray] = field(default_factory=list)  # (T, 8) neighbours' mean option held until then
    mean_now: list[np.ndarray] = field(default_factory=list)  # (T, 8) neighbours' mean option chosen with it
    option_return: list[np.ndarray] = field(default_factory=list)  # (T,) sum_k gamma^k r_{t+k}
    discount: list[np.ndarray] = field(default_factory=list)  # (T,) gamma^k, k ticks the option ran
    next_state: list[np.ndarray] = field(default_factory=list)  # (T, F) features at the next decision

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: np.concatenate(v) for k, v in vars(self).items()}

    def __len__(self) -> int:
        return sum(len(x) for x in self.option)


class OptionVecEnv(FeatureVecEnv):
    """The hierarchy's VecEnv: the high level (`tactics.hierarchy.HighLevel`) picks every slot's option every
    DELTA_TICKS ticks; the low level sees and is rewarded as the module docstring says; high-level
    transitions collect in `batch` until the trainer takes them (`take_batch`)."""

    def __init__(self, venv, high_level, delta_ticks: int = DELTA_TICKS, gamma: float = 0.99,
                 explore_uniform: bool = False, seed: int = 0, **kwargs):
        super().__init__(venv, observation_space=feature_space(LOW_LEVEL_INPUT_SIZE), **kwargs)
        self.high_level, self.delta_ticks, self.gamma = high_level, delta_ticks, gamma
        self.explore_uniform = explore_uniform  # warm-up: options drawn uniformly, not by the high level
        self.rng = np.random.default_rng(seed)
        self.walk_step_m = venv.match.world.calibration.walk_speed_mps * venv.match.world.tick_s
        self.batch = OptionBatch()
        self.options = np.zeros(self.num_envs, dtype=np.int64)
        self._open: dict[str, np.ndarray] = {}

    def observe(self, raw_obs: np.ndarray) -> np.ndarray:
        return np.concatenate([robot_features(raw_obs), option_encoding(self.options, raw_obs)], axis=1)

    def reset(self) -> np.ndarray:
        raw = self.venv.reset()
        self.raw_obs = raw
        self._decide(raw, uniform_mean_option(self.num_envs))
        return self.observe(raw)

    def _decide(self, raw: np.ndarray, mean_before: np.ndarray) -> None:
        state = robot_features(raw)
        if self.explore_uniform:
            self.options = self.rng.integers(0, OPTION_COUNT, self.num_envs)
        else:
            self.options = self.high_level.choose(state, mean_before, self.rng)
        self._open = {"state": state, "option": self.options.copy(), "mean_before": mean_before,
                      "mean_now": neighbour_mean_option(self.options, raw),
                      "option_return": np.zeros(self.num_envs), "discount": np.ones(self.num_envs), "ticks": 0}

    def step_wait(self):
        prev, obs, last, env_rewards, dones, infos, ended = self._step_match()
        team_reward = self._training_reward(prev, last, env_rewards)
        follow = option_following(prev, last, self.options, self.walk_step_m)
        self.last_terms["option_following"] = OPTION_FOLLOW_PER_TICK * follow
        op = self._open
        op["option_return"] += op["discount"] * team_reward
        op["discount"] *= self.gamma
        op["ticks"] += 1
        rewards = (team_reward + OPTION_FOLLOW_PER_TICK * follow).astype(np.float32)
        terminal = self.observe(last) if ended.any() else None  # with the options held until full time
        if op["ticks"] >= self.delta_ticks or ended.any():
            self._close(last)
            # a match that restarted begins with no earlier option, as at reset and in play (`tactics.policy`)
            self._decide(obs, np.where(ended[:, None], uniform_mean_option(self.num_envs), op["mean_now"]))
        return self._hand_out(obs, last, rewards, dones, infos, ended, terminal)

    def _close(self, last_raw: np.ndarray) -> None:
        op, b = self._open, self.batch
        for key in ("state", "option", "mean_before", "mean_now", "option_return", "discount"):
            getattr(b, key).append(op[key])
        b.next_state.append(robot_features(last_raw))

    def take_batch(self) -> dict[str, np.ndarray] | None:
        """The transitions collected since the last call (None if there are none)."""
        if not len(self.batch):
            return None
        out, self.batch = self.batch.arrays(), OptionBatch()
        return out

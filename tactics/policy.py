"""Team policies the match and server layers call: act(observations (M, 6N + 7)) -> primitives (M,), any method.

`load_policy(path_or_name)` gives one for a checkpoint file, a shipped method ("ppo", ...: models/<algo>/)
or a scripted team ("formation", ...). Rows are robots grouped by team in robot order (M = k N for k
matches), each in its team's frame, as `envs` hands them out. The hierarchical policies and DQN keep state
(the options or the choices held, the ticks since the last decision): call `reset()` at every kick-off of
a new match and feed every tick. Learned policies pick the most likely primitive and option
(deterministic) unless told not to.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.dqn.policies import DQNPolicy

from envs.actions import ACTION_COUNT
from envs.scripted import SCRIPTED_TEAMS, scripted_team
from tactics.checkpoint import ALGOS, check_action_space, check_algo, load_checkpoint
from tactics.features import FEATURE_SIZE, robot_features
from tactics.hierarchy import HIGH_LEVELS, HighLevel, HighLevelSettings
from tactics.options import (
    DELTA_TICKS,
    LOW_LEVEL_INPUT_SIZE,
    neighbour_mean_option,
    option_encoding,
    uniform_mean_option,
)
from tactics.sb3_baselines import SplitLrPolicy
from tactics.team_env import feature_space

MODELS_DIR = Path(__file__).resolve().parent.parent / "models"
ACTIONS = spaces.Discrete(ACTION_COUNT)
HIERARCHICAL = ("hrl", "ac", "mfac")


def _constant(lr: float):
    return lambda _progress: lr


def ppo_policy(hidden: int, input_size: int = FEATURE_SIZE) -> SplitLrPolicy:
    """The PPO actor-critic network, as trained (`tactics.sb3_baselines.PaperPPO`), without an env."""
    return SplitLrPolicy(feature_space(input_size), ACTIONS, _constant(3e-4),
                         net_arch={"pi": [hidden, hidden], "vf": [hidden, hidden]})


def dqn_policy(hidden: int) -> DQNPolicy:
    """The DQN Q-network pair, as trained, without an env."""
    return DQNPolicy(feature_space(), ACTIONS, _constant(1e-3), net_arch=[hidden, hidden])


class FeaturePolicy:
    """A flat learned policy (DQN or PPO): features, then the SB3 network's action, chosen every decision_ticks
    calls and held in between, as it was trained (DQN's `DQNSettings.decision_ticks`)."""

    def __init__(self, network, name: str, deterministic: bool = True, decision_ticks: int = 1):
        self.network, self.name, self.deterministic = network.eval(), name, deterministic
        self.decision_ticks = decision_ticks
        self.reset()

    def reset(self, seed: int | None = None) -> None:
        if seed is not None:
            th.manual_seed(seed)
        self.ticks, self.held = 0, None

    @th.no_grad()
    def act(self, observations: np.ndarray) -> np.ndarray:
        if self.held is None or len(self.held) != len(observations) or self.ticks % self.decision_ticks == 0:
            features = th.as_tensor(robot_features(observations))
            self.held = self.network._predict(features, deterministic=self.deterministic).numpy().astype(np.int64)
            self.ticks = 0
        self.ticks += 1
        return self.held.copy()


class HierarchicalPolicy:
    """HRL, AC or MF-AC: the high level picks options every delta_ticks calls, the low level primitives."""

    def __init__(self, high_level: HighLevel, low_level: SplitLrPolicy, name: str, delta_ticks: int = DELTA_TICKS,
                 deterministic: bool = True):
        self.high, self.low, self.name = high_level.eval(), low_level.eval(), name
        self.delta_ticks, self.deterministic = delta_ticks, deterministic
        self.reset()

    def reset(self, seed: int | None = None) -> None:
        self.rng = np.random.default_rng(seed)
        self.ticks, self.options, self.mean_before = 0, None, None

    @th.no_grad()
    def act(self, observations: np.ndarray) -> np.ndarray:
        obs = np.asarray(observations, dtype=np.float32)
        features = robot_features(obs)
        if self.options is None or len(self.options) != len(obs):
            self.ticks, self.mean_before = 0, uniform_mean_option(len(obs))
        if self.ticks % self.delta_ticks == 0:
            self.options = self.high.choose(features, self.mean_before, self.rng, self.deterministic)
            self.mean_before = neighbour_mean_option(self.options, obs)
        self.ticks += 1
        low_in = th.as_tensor(np.concatenate([features, option_encoding(self.options, obs)], axis=1))
        return self.low._predict(low_in, deterministic=self.deterministic).numpy().astype(np.int64)


def policy_from_checkpoint(state: dict, metadata: dict, deterministic: bool = True):
    """Rebuild the policy a checkpoint's state and metadata describe (weights only, no optimizer)."""
    algo, hidden = metadata["algo"], metadata["hidden"]
    if algo == "dqn":
        net = dqn_policy(hidden)
        net.load_state_dict(state["policy"])
        return FeaturePolicy(net.q_net, algo, deterministic=True, decision_ticks=metadata.get("decision_ticks", 1))
    if algo == "ppo":
        net = ppo_policy(hidden)
        net.load_state_dict(state["policy"])
        return FeaturePolicy(net, algo, deterministic)
    high = HIGH_LEVELS[algo](HighLevelSettings(hidden=hidden))
    high.load_state_dict(state["high_level"])
    low = ppo_policy(hidden, LOW_LEVEL_INPUT_SIZE)
    low.load_state_dict(state["policy"])
    return HierarchicalPolicy(high, low, algo, metadata.get("delta_ticks", DELTA_TICKS), deterministic)


def shipped_policy_path(algo: str) -> Path:
    """models/<algo>/<algo>.pt."""
    return MODELS_DIR / check_algo(algo) / f"{algo}.pt"


def shipped_policy(algo: str, deterministic: bool = True):
    """The trained model shipped in models/<algo>/."""
    return load_policy(shipped_policy_path(algo), deterministic=deterministic)


def load_policy(path_or_name: str | Path, deterministic: bool = True, algo: str | None = None):
    """A team policy from a scripted team name, a shipped method name, or a checkpoint path (module docstring)."""
    key = str(path_or_name)
    if key in SCRIPTED_TEAMS:
        return scripted_team(key)
    if key in ALGOS and not Path(key).exists():
        return shipped_policy(key, deterministic)
    if not Path(key).exists():
        raise ValueError(f"{key!r} is neither a scripted team {list(SCRIPTED_TEAMS)}, a method {list(ALGOS)} "
                         "(shipped in models/), nor a checkpoint file")
    state, metadata = load_checkpoint(key, algo)
    check_action_space(metadata, key)
    return policy_from_checkpoint(state, metadata, deterministic)

"""Building, saving and restoring each method's learner: the SB3 model, its env, and the high level if any."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import torch as th

from envs.actions import ACTION_NAMES
from tactics.checkpoint import check_action_space, check_algo, load_checkpoint, save_checkpoint
from tactics.features import FEATURE_SIZE
from tactics.hierarchy import HIGH_LEVELS, HighLevel, HighLevelSettings
from tactics.options import DELTA_TICKS, OptionVecEnv
from tactics.sb3_baselines import DQNSettings, PaperPPO, PPOSettings, make_dqn
from tactics.team_env import FeatureVecEnv, TrainingReward, make_soccer_vec_env


@dataclass
class Learner:
    """One method's training state: algo, the SB3 model (low level for the hierarchy), env, high level."""

    algo: str
    model: object
    env: FeatureVecEnv
    high_level: HighLevel | None
    hidden: int
    delta_ticks: int = DELTA_TICKS

    @property
    def decision_ticks(self) -> int:
        """Decision ticks one step of the SB3 model spans: DQN holds each choice this long; 1 for the others."""
        return self.model.settings.decision_ticks if self.algo == "dqn" else 1

    @property
    def steps(self) -> int:
        """Agent-steps: one robot's decision tick, whatever the model counts."""
        return int(self.model.num_timesteps) * self.decision_ticks

    def policy_metadata(self) -> dict:
        """What `tactics.policy.policy_from_checkpoint` needs besides the weights."""
        return {"algo": self.algo, "hidden": self.hidden, "delta_ticks": self.delta_ticks,
                "decision_ticks": self.decision_ticks, "actions": list(ACTION_NAMES), "features": FEATURE_SIZE}


def build_learner(algo: str, opponent: str, seed: int, num_matches: int, hidden: int = 64,
                  delta_ticks: int = DELTA_TICKS, team_size: int = 4, ppo: PPOSettings | None = None,
                  dqn: DQNSettings | None = None, reward: TrainingReward | None = None) -> Learner:
    """A fresh learner for algo on num_matches parallel matches against opponent, fully seeded (ppo, dqn:
    settings other than the defaults, for small test runs; reward: the training reward's weights)."""
    check_algo(algo)
    th.manual_seed(seed)
    venv = make_soccer_vec_env(num_matches, opponent, seed, team_size)
    high = None
    if algo in HIGH_LEVELS:
        high = HIGH_LEVELS[algo](HighLevelSettings(hidden=hidden), seed=seed)
        env = OptionVecEnv(venv, high, delta_ticks=delta_ticks, seed=seed, reward=reward)
    else:
        env = FeatureVecEnv(venv, reward)
    if algo == "dqn":
        model = make_dqn(env, dqn or DQNSettings(hidden=hidden), seed=seed, device="cpu", verbose=0)
    else:
        settings = ppo or PPOSettings(hidden=hidden)
        settings.batch_size = min(settings.batch_size, settings.n_steps * env.num_envs)
        model = PaperPPO(env, settings, seed=seed, device="cpu", verbose=0)
    return Learner(algo, model, env, high, hidden, delta_ticks)


def learner_state(learner: Learner) -> dict[str, dict]:
    """Every state_dict a resume needs (weights, optimizers, return statistics, step count)."""
    model = learner.model
    state = {"policy": model.policy.state_dict(), "optimizer": model.policy.optimizer.state_dict(),
             "counters": {"num_timesteps": int(model.num_timesteps), "n_updates": int(model._n_updates)}}
    if learner.high_level is not None:
        state["high_level"] = learner.high_level.state_dict()
        state["high_level_optimizers"] = learner.high_level.optimizer_states()
    return state


def save_learner(path, learner: Learner, metadata: dict) -> None:
    meta = {**learner.policy_metadata(), "steps": learner.steps, **metadata}
    save_checkpoint(path, learner.algo, learner_state(learner), meta)


def restore_learner(learner: Learner, path) -> dict:
    """Load a checkpoint of the same method into a freshly built learner; returns its metadata."""
    state, metadata = load_checkpoint(path, learner.algo)
    check_action_space(metadata, path)
    model = learner.model
    model.policy.load_state_dict(state["policy"])
    model.policy.optimizer.load_state_dict(state["optimizer"])
    model.num_timesteps = int(state["counters"]["num_timesteps"])
    model._n_updates = int(state["counters"]["n_updates"])
    if learner.high_level is not None:
        learner.high_level.load_state_dict(state["high_level"])
        learner.high_level.load_optimizer_states(state["high_level_optimizers"])
    return metadata


def settings_of(learner: Learner) -> dict:
    """The hyperparameters a model card and checkpoint record."""
    out = {"dqn" if learner.algo == "dqn" else "ppo": asdict(learner.model.settings)}
    if learner.high_level is not None:
        out["high_level"] = asdict(learner.high_level.settings)
        out["delta_ticks"] = learner.delta_ticks
    out["training_reward"] = asdict(learner.env.reward_weights)
    return out

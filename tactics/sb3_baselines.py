"""The paper's PPO and DQN on Stable-Baselines3: separate actor/critic learning rates, returns normalised (eq. 3).

PPO (`PaperPPO`) keeps SB3's rollout loop and writes only its update (`train`), built from
`clipped_surrogate_loss` and `normalise_returns` so both are tested on hand-worked numbers:

- eq. (3): R_norm = (R - mu) / sigma, with mu, sigma running statistics of every lambda-return seen
  (`ReturnNormaliser`, stored in the policy's state_dict). The critic predicts normalised returns; the
  policy hands SB3's rollout loop raw-scale values (V_raw = mu + sigma V) so its bootstrapping on
  truncation and GAE stay in the reward's scale.
- eq. (4): A_t = R_norm - V(s_t) (= (R - V_raw) / sigma); then, as SB3 does by default, each minibatch's
  advantages are scaled to mean 0, std 1 (`PPOSettings.normalise_advantages`, on as shipped; off leaves
  eq. (4) alone).
- eqs. (5)-(7): L = -L^CLIP + c1 (V - R_norm)^2 - c2 H, clip epsilon 0.2. Ticks on which the robot was
  busy (a walk-up kick in progress, or fallen: its command is ignored) carry no policy gradient; they still train
  the critic.
- The optimizer has two parameter groups: the actor's (policy MLP and action head) at 3e-4 and the
  critic's (value MLP and value head) at 1e-3; SB3's one-learning-rate schedule is replaced by a per-group
  constant, and both are logged.

DQN is SB3's, with the paper's lr 1e-3 and exploration 0.3 decaying (`DQNSettings`), and three changes
that together made it beat `chaser` (RESULTS.md has the trials; each can be turned off in DQNSettings):
- decision_ticks 3: each choice is held for 3 decision ticks (0.6 s), DQN's frame skip (Mnih et al. 2015),
  through `tactics.team_env.HeldActionVecEnv`; the target discounts gamma^3 per choice. At 0.2 s a choice
  made one tick late costs about 1% of the value, so one-tick action gaps are smaller than the network's
  errors and the greedy policy dithers between turns and standing; held choices widen the gaps threefold.
- busy_all_actions: busy ticks (kicking, fallen: the command is ignored) train every action's Q toward the
  target, since all share one value; trained only on the action the robot happened to hold, the others
  drift, and the max over them overvalues every state a kick (9 busy ticks) or a fall leads into;
- double_q: the Double DQN target (van Hasselt et al. 2016), against the overestimate a plain max
  compounds where a robot turning beside the ball lands in almost the state it left.
Also available, off: action_gap_alpha (advantage learning, Bellemare et al. 2016) and n_steps (SB3's
n-step targets); neither helped in the trials.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3 import DQN, PPO
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.policies import ActorCriticPolicy
from torch import nn
from torch.nn import functional as F

from tactics.features import BUSY_FEATURE
from tactics.team_env import HeldActionVecEnv


@dataclass
class PPOSettings:
    """The paper's PPO and the rollout shape used here."""

    actor_lr: float = 3e-4
    """actor (policy) learning rate, the paper's"""
    critic_lr: float = 1e-3
    """critic (value) learning rate, the paper's"""
    clip_range: float = 0.2
    """PPO clip epsilon, the paper's"""
    gamma: float = 0.99
    """discount per decision tick, the paper's"""
    gae_lambda: float = 0.95
    """GAE lambda for the returns R_t"""
    n_steps: int = 64
    """decision ticks per rollout, per slot"""
    batch_size: int = 512
    """minibatch size in agent-steps"""
    n_epochs: int = 4
    """passes over each rollout"""
    ent_coef: float = 0.001
    """c2, entropy bonus weight"""
    normalise_advantages: bool = True
    """after eq. (4), also scale each minibatch's advantages to mean 0, std 1 (SB3's default)"""
    vf_coef: float = 0.5
    """c1, value loss weight"""
    hidden: int = 64
    """width of each of the two hidden layers of actor and critic"""


def clipped_surrogate_loss(advantages: th.Tensor, ratio: th.Tensor, clip_range: float,
                           weight: th.Tensor | None = None) -> th.Tensor:
    """-L^CLIP of eq. (6): minus the (weighted) mean of min(r A, clip(r, 1 - eps, 1 + eps) A); minimise it."""
    unclipped = advantages * ratio
    clipped = advantages * th.clamp(ratio, 1.0 - clip_range, 1.0 + clip_range)
    surrogate = th.min(unclipped, clipped)
    if weight is None:
        return -surrogate.mean()
    return -(surrogate * weight).sum() / weight.sum().clamp_min(1.0)


def normalise_returns(returns: np.ndarray, mean: float, std: float) -> np.ndarray:
    """Eq. (3): (R - mu) / sigma."""
    return (returns - mean) / std


class ReturnNormaliser(nn.Module):
    """Running mean and standard deviation of returns (parallel Welford), kept as buffers in the state_dict."""

    def __init__(self, epsilon: float = 1e-4):
        super().__init__()
        self.register_buffer("mean", th.zeros((), dtype=th.float64))
        self.register_buffer("var", th.ones((), dtype=th.float64))
        self.register_buffer("count", th.tensor(epsilon, dtype=th.float64))

    @property
    def std(self) -> float:
        return float(th.sqrt(self.var).clamp_min(1e-6))

    def update(self, values: np.ndarray) -> None:
        x = np.asarray(values, dtype=np.float64).ravel()
        b_mean, b_var, b_count = x.mean(), x.var(), x.size
        delta, total = b_mean - float(self.mean), float(self.count) + b_count
        new_mean = float(self.mean) + delta * b_count / total
        m2 = float(self.var) * float(self.count) + b_var * b_count + delta**2 * float(self.count) * b_count / total
        self.mean.fill_(new_mean)
        self.var.fill_(m2 / total)
        self.count.fill_(total)


class SplitLrPolicy(ActorCriticPolicy):
    """SB3's actor-critic MLP policy with an actor and a critic parameter group, and a critic that predicts
    normalised returns (eq. 3): `forward`/`predict_values` give raw-scale values, `evaluate_actions` normalised."""

    def __init__(self, *args, actor_lr: float = 3e-4, critic_lr: float = 1e-3, **kwargs):
        self.actor_lr, self.critic_lr = actor_lr, critic_lr
        super().__init__(*args, **kwargs)
        self.return_normaliser = ReturnNormaliser()

    def _build(self, lr_schedule) -> None:
        super()._build(lr_schedule)
        actor = [*self.mlp_extractor.policy_net.parameters(), *self.action_net.parameters()]
        critic = [*self.mlp_extractor.value_net.parameters(), *self.value_net.parameters()]
        grouped = {id(p) for p in actor + critic}
        shared = [p for p in self.parameters() if id(p) not in grouped]  # a features extractor, if it has any
        groups = [{"params": actor + shared, "lr": self.actor_lr, "name": "actor"},
                  {"params": critic, "lr": self.critic_lr, "name": "critic"}]
        self.optimizer = self.optimizer_class(groups, **self.optimizer_kwargs)

    def _raw(self, normalised: th.Tensor) -> th.Tensor:
        rn = self.return_normaliser
        return normalised * rn.std + float(rn.mean)

    def forward(self, obs: th.Tensor, deterministic: bool = False):
        actions, values, log_prob = super().forward(obs, deterministic)
        return actions, self._raw(values), log_prob

    def predict_values(self, obs: th.Tensor) -> th.Tensor:
        return self._raw(super().predict_values(obs))


class NormalisedReturnBuffer(RolloutBuffer):
    """SB3's rollout buffer, whose returns and advantages are turned into eqs. (3) and (4) after GAE."""

    normaliser: ReturnNormaliser | None = None

    def compute_returns_and_advantage(self, last_values: th.Tensor, dones: np.ndarray) -> None:
        super().compute_returns_and_advantage(last_values, dones)
        rn = self.normaliser
        rn.update(self.returns)
        mean, std = float(rn.mean), rn.std
        self.returns = normalise_returns(self.returns, mean, std).astype(np.float32)
        self.advantages = (self.returns - normalise_returns(self.values, mean, std)).astype(np.float32)


class PaperPPO(PPO):
    """PPO whose update is eqs. (3)-(7) with separate actor and critic learning rates (module docstring)."""

    def __init__(self, env, settings: PPOSettings | None = None, **kwargs):
        s = settings or PPOSettings()
        self.settings = s
        policy_kwargs = {"actor_lr": s.actor_lr, "critic_lr": s.critic_lr,
                         "net_arch": {"pi": [s.hidden, s.hidden], "vf": [s.hidden, s.hidden]}}
        super().__init__(SplitLrPolicy, env, learning_rate=s.actor_lr, n_steps=s.n_steps, batch_size=s.batch_size,
                         n_epochs=s.n_epochs, gamma=s.gamma, gae_lambda=s.gae_lambda, clip_range=s.clip_range,
                         ent_coef=s.ent_coef, vf_coef=s.vf_coef, normalize_advantage=False,
                         rollout_buffer_class=NormalisedReturnBuffer, policy_kwargs=policy_kwargs, **kwargs)

    def _setup_model(self) -> None:
        super()._setup_model()
        self.rollout_buffer.normaliser = self.policy.return_normaliser

    def _update_learning_rate(self, optimizers) -> None:
        """Each parameter group keeps its own constant rate (SB3 would set one rate on all groups)."""
        for group in self.policy.optimizer.param_groups:
            self.logger.record(f"train/learning_rate_{group['name']}", group["lr"])

    def train(self) -> None:
        """One PPO update on the rollout buffer: n_epochs passes of minibatch steps on eq. (7)."""
        self.policy.set_training_mode(True)
        self._update_learning_rate(self.policy.optimizer)
        clip = self.clip_range(self._current_progress_remaining)
        logs: dict[str, list[float]] = {"policy_gradient_loss": [], "value_loss": [], "entropy_loss": [],
                                        "clip_fraction": []}
        for _ in range(self.n_epochs):
            for batch in self.rollout_buffer.get(self.batch_size):
                actions = batch.actions.long().flatten() if isinstance(self.action_space, spaces.Discrete) \
                    else batch.actions
                values, log_prob, entropy = self.policy.evaluate_actions(batch.observations, actions)
                ratio = th.exp(log_prob - batch.old_log_prob)
                advantages = batch.advantages
                if self.settings.normalise_advantages and len(advantages) > 1:
                    advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
                free = 1.0 - batch.observations[:, BUSY_FEATURE]
                policy_loss = clipped_surrogate_loss(advantages, ratio, clip, free)
                value_loss = F.mse_loss(batch.returns, values.flatten())
                entropy_loss = -th.mean(entropy)
                loss = policy_loss + self.vf_coef * value_loss + self.ent_coef * entropy_loss
                self.policy.optimizer.zero_grad()
                loss.backward()
                th.nn.utils.clip_grad_norm_(self.policy.parameters(), self.max_grad_norm)
                self.policy.optimizer.step()
                for key, value in (("policy_gradient_loss", policy_loss), ("value_loss", value_loss),
                                   ("entropy_loss", entropy_loss),
                                   ("clip_fraction", th.mean((th.abs(ratio - 1) > clip).float()))):
                    logs[key].append(float(value.detach()))
            self._n_updates += 1
        for key, values in logs.items():
            self.logger.record(f"train/{key}", float(np.mean(values)))
        rn = self.policy.return_normaliser
        self.logger.record("train/return_mean", float(rn.mean))
        self.logger.record("train/return_std", rn.std)


@dataclass
class DQNSettings:
    """The paper's DQN and the replay shape used here."""

    learning_rate: float = 1e-3
    """the paper's"""
    exploration_initial_eps: float = 0.3
    """the paper's epsilon, decaying linearly ..."""
    exploration_final_eps: float = 0.02
    """... to this ..."""
    exploration_fraction: float = 0.5
    """... over this share of the run"""
    gamma: float = 0.99
    """discount per decision tick"""
    buffer_size: int = 200_000
    """replay transitions"""
    batch_size: int = 512
    """replay minibatch"""
    train_freq: int = 4
    """vector-env steps between gradient phases"""
    gradient_steps: int = 8
    """gradient steps per phase (each transition is replayed about 4 times)"""
    target_update_interval: int = 250_000
    """agent-steps between target network copies (about 2,000 gradient steps with 256 slots)"""
    learning_starts: int = 5_000
    """agent-steps of random play before learning"""
    hidden: int = 64
    """width of each of the two hidden layers"""
    n_steps: int = 1
    """TD target over this many decision ticks (SB3's n-step replay); 1 is the classic one-step target"""
    double_q: bool = True
    """Double DQN target (van Hasselt et al. 2016): the online net picks the next action, the target net values it"""
    busy_all_actions: bool = True
    """on ticks where the robot is busy (kicking, fallen) train every action's Q toward the target (`q_loss`)"""
    action_gap_alpha: float = 0.0
    """advantage learning (Bellemare et al. 2016): alpha of `advantage_learning_target`; 0 is plain DQN"""
    decision_ticks: int = 3
    """each choice is held for this many decision ticks (`tactics.team_env.HeldActionVecEnv`); the target then
    discounts gamma ** decision_ticks per step"""


def dqn_settings_kwargs(s: DQNSettings) -> dict:
    """SB3 DQN keyword arguments from the settings."""
    return {"learning_rate": s.learning_rate, "exploration_initial_eps": s.exploration_initial_eps,
            "exploration_final_eps": s.exploration_final_eps, "exploration_fraction": s.exploration_fraction,
            "gamma": s.gamma**s.decision_ticks, "buffer_size": s.buffer_size, "batch_size": s.batch_size,
            "train_freq": s.train_freq, "gradient_steps": s.gradient_steps,
            "target_update_interval": s.target_update_interval, "learning_starts": s.learning_starts,
            "n_steps": s.n_steps, "policy_kwargs": {"net_arch": [s.hidden, s.hidden]}}


def double_q_target(rewards: th.Tensor, dones: th.Tensor, discounts, next_q_online: th.Tensor,
                    next_q_target: th.Tensor) -> th.Tensor:
    """(B, 1) r + (1 - done) discount Q_target(s', argmax_a Q_online(s', a))."""
    choice = next_q_online.argmax(dim=1, keepdim=True)
    return rewards + (1 - dones) * discounts * th.gather(next_q_target, 1, choice)


def q_loss(q_values: th.Tensor, actions: th.Tensor, target: th.Tensor, busy: th.Tensor | None) -> th.Tensor:
    """Huber loss of Q(s, a) against the target; on busy rows (busy (B,) bool) every action's Q is trained,
    since a busy robot's command is ignored and all its actions share one value."""
    taken = th.gather(q_values, 1, actions.long())
    if busy is None:
        return F.smooth_l1_loss(taken, target)
    free_loss = F.smooth_l1_loss(taken, target, reduction="none")[:, 0]
    busy_loss = F.smooth_l1_loss(q_values, target.expand_as(q_values), reduction="none").mean(dim=1)
    return th.where(busy, busy_loss, free_loss).mean()


def advantage_learning_target(target: th.Tensor, q_target_now: th.Tensor, actions: th.Tensor,
                              alpha: float) -> th.Tensor:
    """Bellemare et al. (2016) advantage learning: the TD target minus alpha (max_b Q(s, b) - Q(s, a)), both
    by the target network (q_target_now (B, A) at s). It widens the gap between the best action and the rest
    by about 1 / (1 - alpha): at 0.2 s decision ticks doing the right thing one tick later costs little, so
    plain Q-learning's action gaps are small next to its errors, and its greedy policy dithers."""
    gap = q_target_now.max(dim=1, keepdim=True)[0] - th.gather(q_target_now, 1, actions.long())
    return target - alpha * gap


class SoccerDQN(DQN):
    """SB3's DQN, its update changed only as its DQNSettings say (module docstring): the Double DQN target
    (`double_q_target`), busy ticks training every action (`q_loss`), advantage learning
    (`advantage_learning_target`). Exploration, replay, n-step targets and target copies are SB3's; build it
    with `make_dqn`, which also holds the choices and passes the settings' SB3 arguments."""

    def __init__(self, *args, settings: DQNSettings | None = None, **kwargs):
        self.settings = settings or DQNSettings()
        super().__init__(*args, **kwargs)

    def train(self, gradient_steps: int, batch_size: int = 100) -> None:
        self.policy.set_training_mode(True)
        self._update_learning_rate(self.policy.optimizer)
        losses = []
        for _ in range(gradient_steps):
            data = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)
            discounts = data.discounts if data.discounts is not None else self.gamma
            busy = data.observations[:, BUSY_FEATURE] > 0.5
            s = self.settings
            with th.no_grad():
                next_target = self.q_net_target(data.next_observations)
                if s.double_q:
                    target = double_q_target(data.rewards, data.dones, discounts, self.q_net(data.next_observations),
                                             next_target)
                else:
                    target = data.rewards + (1 - data.dones) * discounts * next_target.max(dim=1, keepdim=True)[0]
                if s.action_gap_alpha:  # busy rows keep the plain target: their actions share one value
                    widened = advantage_learning_target(target, self.q_net_target(data.observations), data.actions,
                                                        s.action_gap_alpha)
                    target = th.where(busy[:, None], target, widened)
            loss = q_loss(self.q_net(data.observations), data.actions, target, busy if s.busy_all_actions else None)
            losses.append(loss.item())
            self.policy.optimizer.zero_grad()
            loss.backward()
            th.nn.utils.clip_grad_norm_(self.policy.parameters(), self.max_grad_norm)
            self.policy.optimizer.step()
        self._n_updates += gradient_steps
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/loss", np.mean(losses))


def make_dqn(env, settings: DQNSettings | None = None, **kwargs) -> DQN:
    """SB3 DQN on the (featurised) VecEnv with the paper's settings, holding each choice as settings say."""
    s = settings or DQNSettings()
    if s.decision_ticks != 1:  # (fewer than 1 is refused there)
        env = HeldActionVecEnv(env, s.decision_ticks, s.gamma)
    return SoccerDQN("MlpPolicy", env, settings=s, **dqn_settings_kwargs(s), **kwargs)

"""The hierarchy's high levels (HRL, AC, MF-AC): each writes only its update; the loop is shared.

All three pick one of the 8 options (`tactics.options`) per robot every DELTA ticks from the robot features
(one parameter set for the team) and learn from transitions (s_i, o_i, R_i, gamma^k, s_{i+1}) with
R_i = sum_{k<Delta} gamma^k r_{t_i + k}, the team's training reward over the option period.

- HRL (`SMDPActorCritic`): the paper's SMDP actor-critic, eqs. (11)-(13). Critic V(s); the Delta-step TD
  error delta_i = R_i + gamma^Delta V(s_{i+1}) - V(s_i) (eq. 11 with the SMDP discount gamma^Delta of the
  option's Delta ticks; the paper writes gamma). Critic: w += beta delta grad V (eq. 12, as the loss
  delta^2 / 2 with the target held); actor: theta += alpha delta grad log pi(o | s) (eq. 13).
- AC (`QActorCritic`): the same hierarchy with a plain actor-critic high level: critic Q(s, o), target
  R_i + gamma^Delta sum_o' pi(o' | s') Q(s', o'), actor weighted by Q(s, o) - sum_o pi(o | s) Q(s, o)
  (eq. 19 with a baseline, which leaves its expectation unchanged), no mean field. It is MF-AC with the
  mean action taken out: the paper's "AC" curve beside MF-AC.
- MF-AC (`MeanFieldActorCritic`): eqs. (14)-(19). Actor pi(o | s, mean_o) and critic Q(s, o, mean_o), where
  mean_o is the mean one-hot option of the robot's neighbours (`tactics.options.neighbour_mean_option`:
  the 3 nearest teammates, so all of them in 4v4). The actor, which must decide before its neighbours do,
  gets the mean of the options they held in the previous period (chosen at decision i-1; uniform 1/8 at
  a match's first decision); the critic gets the mean of the options they chose at decision i, the
  joint action it values. V(s') = sum_o pi(o | s', mean_i) Q(s', o, mean_i) (eq. 17): the next actor input
  is this period's mean. Input sizes: 40 + 8, whatever the team size.

Actor and critic have their own Adam optimisers (alpha = 3e-4, beta = 1e-3, as the paper's PPO: it gives
none for the high level; 1e-3 and 3e-3 made the option policy swing in trials), an entropy bonus, two
passes over each batch in minibatches of 256, and the actor's weights (delta or Q - V) are normalised per
minibatch.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch as th
from torch import nn
from torch.nn import functional as F

from tactics.features import FEATURE_SIZE
from tactics.networks import as_tensor, mlp
from tactics.options import OPTION_COUNT, one_hot


@dataclass
class HighLevelSettings:
    """The high level's learning rates and shape."""

    actor_lr: float = 3e-4
    """alpha in eq. (13)"""
    critic_lr: float = 1e-3
    """beta in eq. (12)"""
    entropy_coef: float = 0.01
    """entropy bonus on the option policy"""
    hidden: int = 64
    """width of each of the two hidden layers"""
    minibatch: int = 256
    """transitions per gradient step"""
    epochs: int = 2
    """passes over each batch of option periods"""


def delta_step_td_target(option_return: th.Tensor, discount: th.Tensor, next_value: th.Tensor) -> th.Tensor:
    """R_i + gamma^k V(s_{i+1}): the Delta-step TD target of eq. (11) (discount = gamma^k)."""
    return option_return + discount * next_value


def discounted_option_return(rewards: np.ndarray, gamma: float) -> float:
    """sum_k gamma^k r_k over one option period's rewards (what `tactics.options.OptionVecEnv` accumulates)."""
    return float(sum(gamma**k * r for k, r in enumerate(rewards)))


def normalised(weights: th.Tensor) -> th.Tensor:
    return (weights - weights.mean()) / (weights.std() + 1e-8) if weights.numel() > 1 else weights


class HighLevel(nn.Module):
    """What every high level shares: an option actor, choosing, minibatching; `update_minibatch` is its own."""

    name = "high-level"
    uses_mean_field = False

    def __init__(self, settings: HighLevelSettings | None = None, seed: int = 0):
        super().__init__()
        self.settings = s = settings or HighLevelSettings()
        th.manual_seed(seed)
        extra = OPTION_COUNT if self.uses_mean_field else 0
        self.actor = mlp(FEATURE_SIZE + extra, OPTION_COUNT, s.hidden, out_gain=0.01)
        self.critic = self._make_critic(s)
        self.actor_optimizer = th.optim.Adam(self.actor.parameters(), lr=s.actor_lr)
        self.critic_optimizer = th.optim.Adam(self.critic.parameters(), lr=s.critic_lr)

    def _make_critic(self, s: HighLevelSettings) -> nn.Module:
        raise NotImplementedError

    def actor_input(self, state: th.Tensor, mean_before: th.Tensor) -> th.Tensor:
        return th.cat([state, mean_before], dim=1) if self.uses_mean_field else state

    def logits(self, state: th.Tensor, mean_before: th.Tensor) -> th.Tensor:
        return self.actor(self.actor_input(state, mean_before))

    @th.no_grad()
    def choose(self, state: np.ndarray, mean_before: np.ndarray, rng: np.random.Generator,
               deterministic: bool = False) -> np.ndarray:
        """(M,) options for (M, F) features and (M, 8) neighbours' previous mean option."""
        logits = self.logits(as_tensor(state), as_tensor(mean_before))
        if deterministic:
            return logits.argmax(dim=1).numpy()
        p = th.softmax(logits, dim=1).double().numpy()
        u = rng.random((p.shape[0], 1))
        return np.minimum((np.cumsum(p, axis=1) < u).sum(axis=1), OPTION_COUNT - 1)

    def update(self, batch: dict[str, np.ndarray], rng: np.random.Generator) -> dict[str, float]:
        """`epochs` passes over the batch in shuffled minibatches; returns the mean of each logged loss."""
        t = {k: as_tensor(v) for k, v in batch.items()}
        t["option"] = t["option"].long()
        logs: dict[str, list[float]] = {}
        for _ in range(self.settings.epochs):
            order = rng.permutation(len(batch["option"]))
            for start in range(0, len(order), self.settings.minibatch):
                idx = th.as_tensor(order[start: start + self.settings.minibatch])
                for key, value in self.update_minibatch({k: v[idx] for k, v in t.items()}).items():
                    logs.setdefault(key, []).append(value)
        return {k: float(np.mean(v)) for k, v in logs.items()}

    def update_minibatch(self, b: dict[str, th.Tensor]) -> dict[str, float]:
        raise NotImplementedError

    def _step_actor(self, b: dict[str, th.Tensor], weight: th.Tensor) -> dict[str, float]:
        """theta += alpha weight grad log pi(o | s) plus the entropy bonus."""
        logits = self.logits(b["state"], b["mean_before"])
        log_p = F.log_softmax(logits, dim=1)
        chosen = log_p.gather(1, b["option"][:, None])[:, 0]
        entropy = -(log_p.exp() * log_p).sum(dim=1).mean()
        loss = -(normalised(weight.detach()) * chosen).mean() - self.settings.entropy_coef * entropy
        self.actor_optimizer.zero_grad()
        loss.backward()
        nn.utils.clip_grad_norm_(self.actor.parameters(), 0.5)
        self.actor_optimizer.step()
        return {"actor_loss": float(loss.detach()), "option_entropy": float(entropy.detach())}

    def _step_critic(self, loss: th.Tensor) -> None:
        self.critic_optimizer.zero_grad()
        loss.backward()
        nn.utils.clip_grad_norm_(self.critic.parameters(), 0.5)
        self.critic_optimizer.step()

    def optimizer_states(self) -> dict:
        return {"actor_optimizer": self.actor_optimizer.state_dict(),
                "critic_optimizer": self.critic_optimizer.state_dict()}

    def load_optimizer_states(self, states: dict) -> None:
        self.actor_optimizer.load_state_dict(states["actor_optimizer"])
        self.critic_optimizer.load_state_dict(states["critic_optimizer"])


class SMDPActorCritic(HighLevel):
    """HRL: V critic, Delta-step TD error (eqs. 11-13)."""

    name = "hrl"

    def _make_critic(self, s: HighLevelSettings) -> nn.Module:
        return mlp(FEATURE_SIZE, 1, s.hidden)

    def td_error(self, b: dict[str, th.Tensor]) -> th.Tensor:
        """delta_i of eq. (11), gradient only through V(s_i)."""
        with th.no_grad():
            target = delta_step_td_target(b["option_return"], b["discount"], self.critic(b["next_state"])[:, 0])
        return target - self.critic(b["state"])[:, 0]

    def update_minibatch(self, b: dict[str, th.Tensor]) -> dict[str, float]:
        delta = self.td_error(b)
        critic_loss = 0.5 * (delta**2).mean()
        self._step_critic(critic_loss)
        return {"critic_loss": float(critic_loss.detach()), "td_error": float(delta.detach().abs().mean()),
                **self._step_actor(b, delta)}


class QActorCritic(HighLevel):
    """AC: Q(s, o) critic with an expected-SARSA target, actor weighted by Q - V (module docstring)."""

    name = "ac"

    def _make_critic(self, s: HighLevelSettings) -> nn.Module:
        extra = OPTION_COUNT if self.uses_mean_field else 0
        return mlp(FEATURE_SIZE + extra, OPTION_COUNT, s.hidden)

    def q_values(self, state: th.Tensor, mean_now: th.Tensor) -> th.Tensor:
        """(T, 8) Q(s, ., mean_o) for every own option."""
        return self.critic(th.cat([state, mean_now], dim=1) if self.uses_mean_field else state)

    def next_state_value(self, b: dict[str, th.Tensor]) -> th.Tensor:
        """V(s') = sum_o' pi(o' | s', mean_i) Q(s', o', mean_i) (eq. 17's V for the mean field)."""
        with th.no_grad():
            p = th.softmax(self.logits(b["next_state"], b["mean_now"]), dim=1)
            return (p * self.q_values(b["next_state"], b["mean_now"])).sum(dim=1)

    def update_minibatch(self, b: dict[str, th.Tensor]) -> dict[str, float]:
        target = delta_step_td_target(b["option_return"], b["discount"], self.next_state_value(b))
        q = self.q_values(b["state"], b["mean_now"])
        q_taken = q.gather(1, b["option"][:, None])[:, 0]
        critic_loss = F.mse_loss(q_taken, target)
        self._step_critic(critic_loss)
        with th.no_grad():
            p = th.softmax(self.logits(b["state"], b["mean_before"]), dim=1)
            weight = q_taken - (p * q).sum(dim=1)
        return {"critic_loss": float(critic_loss.detach()), **self._step_actor(b, weight)}


class MeanFieldActorCritic(QActorCritic):
    """MF-AC: actor pi(o | s, mean_o) and critic Q(s, o, mean_o) (module docstring)."""

    name = "mfac"
    uses_mean_field = True


HIGH_LEVELS = {"hrl": SMDPActorCritic, "ac": QActorCritic, "mfac": MeanFieldActorCritic}


def mean_option(options: np.ndarray) -> np.ndarray:
    """The plain mean one-hot of a set of options (eq. 15), (8,)."""
    return one_hot(options).mean(axis=0)

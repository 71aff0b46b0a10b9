"""The VecEnv a team trains on: envs' SoccerVecEnv against a named opponent, observations turned into features.

One slot per learning robot (`envs.vec_env.SoccerVecEnv`); the policy is shared by all slots. Opponents by
name: the scripted teams (`envs.scripted`), "mixed" (the B matches shared round-robin between static,
chaser and formation: match b plays the (b mod 3)-th, so every rollout has easy and hard opponents), "league"
(`LeagueOpponents`: the scripted teams, the shipped models and the learner's own past checkpoints, one drawn
per match), or "self" (both teams learn: every robot is a slot). The match is watched by `TickRecorder`, so
callbacks can log every reward term of every tick.

Training reward (`TrainingReward`, per slot and tick): the env's "shaped" composite (`envs.rewards`: r_goal
+-1, r_close and r_control weighted 0.002 / N) plus two shaping terms computed here from the observations,
because the env's closeness and control terms alone are too weak to learn from in minutes (PPO against
formation did not score once in 5 M agent-steps with them alone; with the shaping at a tenth of the
weights below, PPO learned to stand at the ball and keep it):
- ball_progress = BALL_PROGRESS_PER_M x (the ball's advance toward the attacked goal this tick) [m], zero on
  the ticks the referee places the ball (goals, out of play, kick-offs);
- ball_reach = ball_reach_per_m x (how much nearer the robot walked to where the ball was at the start of
  the tick) [m], the robot's own: its own motion only, so a kick that sends the ball away costs nothing;
  with `reach_nearest_only`, only the team's robot nearest the ball earns it;
- pass_completed = TrainingReward.pass_completed to each robot of a team on the tick a teammate receives its
  pass, and -pass_intercepted on the tick an opponent takes it (the events of `envs.stats`, so the reward
  counts exactly the passes the results table counts). Both are 0 unless a run asks for them
  (`python -m tactics.train --pass-reward R --interception-penalty P`);
- possession = TrainingReward.possession_per_tick to each robot of a team on every tick it controls the ball
  (`envs.possession`), and minus it on every tick the opponent does: keeping the ball is worth something of its
  own, so a long kick that hands it over costs what a pass that keeps it does not. 0 unless a run asks for it
  (`--possession-reward W`);
- turnover = TrainingReward.turnover to each robot of a team on the tick it wins the ball from the other (the
  team controlling it changes, ticks in which nobody controls it between), and minus it to the team that lost
  it; a goal and a new match start the count afresh, so scoring is never a loss of the ball, where a per-tick
  possession reward charges the kick-off that follows a goal. 0 unless a run asks for it (`--turnover-reward T`);
- goal_bonus = TrainingReward.goal_bonus to each robot of a team on the tick it scores, minus it on the tick it
  concedes, on top of the env's r_goal: with a possession reward, a goal must pay more than the ball it hands to
  the opponent for the kick-off. 0 unless a run asks for it (`--goal-bonus G`).
ball_progress is the difference of a potential (Ng et al. 1999); ball_reach favours going to the ball over
holding a position away from it. The statistics and every result are the env's, never this reward. (Trials:
a ball_reach that also counted the ball's motion taught robots to stand at the ball and never kick it.)
"""

from __future__ import annotations

from dataclasses import dataclass

import gymnasium
import numpy as np
from stable_baselines3.common.vec_env import VecEnvWrapper

from envs import make_match
from envs.observation import ObservationLayout, team_size_of
from envs.scripted import SCRIPTED_TEAMS, scripted_team
from envs.vec_env import SoccerVecEnv
from tactics.features import FEATURE_SIZE, robot_features

OPPONENTS = (*SCRIPTED_TEAMS, "mixed", "league", "self")
LEAGUE_STREAM = 7  # child of the run's seed the league's draws come from (the matches' are `envs.seeding`'s)


def check_opponent_name(name: str) -> str:
    """name if it is a training opponent, else a ValueError listing the choices."""
    if name not in OPPONENTS:
        raise ValueError(f"unknown opponent {name!r}; choose one of {list(OPPONENTS)}")
    return name


class TickRecorder:
    """A SoccerMatch that keeps the last MatchTick it returned (`last_tick`); everything else is the match's."""

    def __init__(self, match):
        self._match = match
        self.last_tick = None

    def __getattr__(self, name: str):
        return getattr(self._match, name)

    def step(self, primitives: np.ndarray):
        self.last_tick = self._match.step(primitives)
        return self.last_tick


@dataclass(frozen=True)
class TrainingReward:
    """Weights of the shaping added to the env's composite for training (module docstring)."""

    ball_progress_per_m: float = 1.0
    """reward per metre the ball advances toward the attacked goal (whole team)"""
    ball_reach_per_m: float = 1.0
    """reward per metre the robot gains on the ball (its own)"""
    reach_nearest_only: bool = False
    """pay ball_reach only to the team's robot nearest the ball: its teammates are free to get open"""
    pass_completed: float = 0.0
    """reward to the whole team when a teammate receives its pass (envs.stats' definition)"""
    pass_intercepted: float = 0.0
    """penalty to the whole team when an opponent takes its pass"""
    possession_per_tick: float = 0.0
    """reward to the whole team each tick it controls the ball, and penalty each tick the opponent does"""
    turnover: float = 0.0
    """reward to the whole team when it wins the ball from the other, and penalty to the team that loses it"""
    goal_bonus: float = 0.0
    """reward to the whole team when it scores, on top of the env's r_goal, and penalty when it concedes"""


def pass_terms(tick, slot_team: np.ndarray, weights: TrainingReward) -> dict[str, np.ndarray]:
    """(B * L,) pass_completed and pass_intercepted for the slots, slot_team (L,) the team of each of a
    match's L learning robots."""
    done = tick.pass_completed_by[:, None] == slot_team[None]
    lost = tick.pass_intercepted_from[:, None] == slot_team[None]
    return {"pass_completed": (weights.pass_completed * done).reshape(-1),
            "pass_intercepted": (-weights.pass_intercepted * lost).reshape(-1)}


def possession_terms(tick, slot_team: np.ndarray, team_size: int, weights: TrainingReward) -> dict[str, np.ndarray]:
    """(B * L,) possession for the slots (slot_team as in `pass_terms`): +w while the slot's team controls the
    ball, -w while the other does, 0 while nobody does."""
    holder = holding_team(tick, team_size)[:, None]
    sign = np.where(holder == slot_team[None], 1.0, np.where(holder >= 0, -1.0, 0.0))
    return {"possession": (weights.possession_per_tick * sign).reshape(-1)}


def goal_bonus_terms(tick, slot_team: np.ndarray, weights: TrainingReward) -> dict[str, np.ndarray]:
    """(B * L,) goal_bonus for the slots (slot_team as in `pass_terms`)."""
    scored = tick.scorer[:, None] >= 0
    sign = np.where(tick.scorer[:, None] == slot_team[None], 1.0, -1.0)
    return {"goal_bonus": (weights.goal_bonus * scored * sign).reshape(-1)}


def holding_team(tick, team_size: int) -> np.ndarray:
    """(B,) the team controlling the ball this tick, -1 for nobody (read from r_control, positive exactly then)."""
    holds = tick.terms["control"][:, [0, team_size]] > 0.0
    return np.where(holds[:, 0], 0, np.where(holds[:, 1], 1, -1))


def turnover_terms(last_team: np.ndarray, tick, slot_team: np.ndarray, team_size: int,
                   weights: TrainingReward) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """(B * L,) turnover for the slots, and (B,) the team that last controlled the ball after this tick, from the
    one before (-1: nobody since the match started or since the last goal)."""
    now = holding_team(tick, team_size)
    won = (last_team >= 0) & (now >= 0) & (now != last_team)  # the ball changed teams
    sign = np.where(now[:, None] == slot_team[None], 1.0, -1.0)
    last = np.where(now >= 0, now, last_team)
    last = np.where((tick.scorer >= 0) | tick.full_time, -1, last)
    return {"turnover": (weights.turnover * won[:, None] * sign).reshape(-1)}, last


def shaping_terms(prev_raw: np.ndarray, raw: np.ndarray, restarted: np.ndarray,
                  weights: TrainingReward) -> dict[str, np.ndarray]:
    """(M,) ball_progress and ball_reach between two observations of the same slots; restarted (M,) bool
    marks ticks where the referee moved the ball (their shaping is zero)."""
    lay = ObservationLayout(team_size_of(raw))
    ball0, ball1 = prev_raw[:, lay.ball], raw[:, lay.ball]
    was = np.hypot(prev_raw[:, 0] - ball0[:, 0], prev_raw[:, 1] - ball0[:, 1])
    now = np.hypot(raw[:, 0] - ball0[:, 0], raw[:, 1] - ball0[:, 1])  # to where the ball was: own motion only
    live = ~restarted
    reach_paid = live
    if weights.reach_nearest_only:
        team = prev_raw[:, lay.own].reshape(len(prev_raw), -1, 2) - ball0[:, None, :]
        reach_paid = live & (was <= np.hypot(team[..., 0], team[..., 1]).min(axis=1) + 1e-9)  # ties: both paid
    return {"ball_progress": np.where(live, weights.ball_progress_per_m * (ball1[:, 0] - ball0[:, 0]), 0.0),
            "ball_reach": np.where(reach_paid, weights.ball_reach_per_m * (was - now), 0.0)}


class HeldActionVecEnv(VecEnvWrapper):
    """Each slot's action held for `ticks` decision ticks (DQN's action repeat, the frame skip of Mnih et al.
    2015): one step here is `ticks` steps of the wrapped env, rewarded sum_i gamma^i r_i over the held ticks.
    A match that ends inside a hold ends the transition there (its reward, terminal observation and statistics
    are the full-time tick's); the rest of the hold plays on in the next match, whose observation comes back."""

    def __init__(self, venv, ticks: int, gamma: float):
        if ticks < 1:
            raise ValueError(f"an action is held for at least 1 tick, not {ticks}")
        super().__init__(venv)
        self.ticks, self.gamma = ticks, gamma
        self._actions = None

    def reset(self) -> np.ndarray:
        return self.venv.reset()

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self):
        total = np.zeros(self.num_envs, dtype=np.float32)
        playing = np.ones(self.num_envs, dtype=bool)  # not yet at full time in this hold
        ended_infos: list[dict | None] = [None] * self.num_envs
        for i in range(self.ticks):
            obs, rewards, dones, infos = self.venv.step(self._actions)
            total += np.where(playing, self.gamma**i * rewards, 0.0).astype(np.float32)
            for slot in np.nonzero(dones & playing)[0]:
                ended_infos[slot] = infos[slot]
            playing &= ~dones
        infos = [ended if ended is not None else info for ended, info in zip(ended_infos, infos, strict=True)]
        return obs, total, ~playing, infos


def feature_space(size: int = FEATURE_SIZE) -> gymnasium.spaces.Box:
    return gymnasium.spaces.Box(-np.inf, np.inf, (size,), dtype=np.float32)


class FeatureVecEnv(VecEnvWrapper):
    """Slots see `tactics.features.robot_features` of their observation (terminal observations too)."""

    def __init__(self, venv: SoccerVecEnv, reward: TrainingReward | None = None,
                 observation_space: gymnasium.spaces.Box | None = None):
        super().__init__(venv, observation_space=observation_space or feature_space())
        self.soccer = venv
        self.reward_weights = reward or TrainingReward()
        self.raw_obs: np.ndarray | None = None
        self.last_terms: dict[str, np.ndarray] = {}
        self._last_team: np.ndarray | None = None  # (B,) the team that last controlled the ball (`turnover_terms`)

    def reset(self) -> np.ndarray:
        self.raw_obs = self.venv.reset()
        self._last_team = None
        return self.observe(self.raw_obs)

    def observe(self, raw_obs: np.ndarray) -> np.ndarray:
        """What the policy sees of (M, D) raw observations."""
        return robot_features(raw_obs)

    def _step_match(self):
        """Step the wrapped env: (previous raw obs, new raw obs, the tick's last raw obs (terminal ones where a
        match ended), env rewards, dones, infos, ended (M,) bool)."""
        prev = self.raw_obs
        obs, env_rewards, dones, infos = self.venv.step_wait()
        ended = np.array(["terminal_observation" in info for info in infos])
        last = obs.copy()
        if ended.any():
            last[ended] = np.stack([infos[i]["terminal_observation"] for i in np.nonzero(ended)[0]])
        return prev, obs, last, env_rewards, dones, infos, ended

    def _hand_out(self, obs: np.ndarray, last: np.ndarray, rewards: np.ndarray, dones: np.ndarray, infos: list,
                  ended: np.ndarray, last_seen: np.ndarray | None = None):
        """Keep the raw obs; return what the policy sees. Terminal observations become what the policy saw of
        the tick's last observations (last_seen, else `observe(last)`)."""
        self.raw_obs = obs
        if ended.any():
            seen = last_seen if last_seen is not None else self.observe(last)
            for i in np.nonzero(ended)[0]:
                infos[i]["terminal_observation"] = seen[i]
        return self.observe(obs), rewards, dones, infos

    def step_wait(self):
        prev, obs, last, env_rewards, dones, infos, ended = self._step_match()
        return self._hand_out(obs, last, self._training_reward(prev, last, env_rewards), dones, infos, ended)

    def _training_reward(self, prev: np.ndarray, last: np.ndarray, env_rewards: np.ndarray) -> np.ndarray:
        tick = self.match.last_tick
        per_slot = self.learners_per_match
        restarted = np.repeat((tick.scorer >= 0) | tick.out_of_play, per_slot)
        shaping = shaping_terms(prev, last, restarted, self.reward_weights)
        slot_team = np.arange(per_slot) // self.match.team_size
        shaping.update(pass_terms(tick, slot_team, self.reward_weights))
        if self.reward_weights.possession_per_tick:
            shaping.update(possession_terms(tick, slot_team, self.match.team_size, self.reward_weights))
        if self.reward_weights.goal_bonus:
            shaping.update(goal_bonus_terms(tick, slot_team, self.reward_weights))
        if self.reward_weights.turnover:
            if self._last_team is None:
                self._last_team = np.full(self.match.num_matches, -1)
            terms, self._last_team = turnover_terms(self._last_team, tick, slot_team, self.match.team_size,
                                                    self.reward_weights)
            shaping.update(terms)
        self.last_terms = {f"r_{k}": v[:, :per_slot].reshape(-1) for k, v in tick.terms.items()}
        self.last_terms.update({f"shaped_{k}": v[:, :per_slot].reshape(-1) for k, v in tick.composite_parts.items()})
        self.last_terms.update(shaping)
        return (env_rewards + sum(shaping.values())).astype(np.float32)

    @property
    def match(self) -> TickRecorder:
        return self.soccer.match

    @property
    def learners_per_match(self) -> int:
        return self.soccer.num_envs // self.soccer.match.num_matches


def act_by_match(members: list, member_of_match: np.ndarray, observations: np.ndarray) -> np.ndarray:
    """Each member policy plays the matches given to it ((B,) member index per match) on (B*N, D) rows."""
    n = team_size_of(observations)
    rows = observations.reshape(-1, n, observations.shape[1])
    out = np.empty((rows.shape[0], n), dtype=np.int64)
    for k, member in enumerate(members):
        mine = member_of_match == k
        if mine.any():
            out[mine] = member.act(rows[mine].reshape(-1, observations.shape[1])).reshape(-1, n)
    return out.reshape(-1)


class MixedOpponents:
    """Scripted teams taking turns over the matches: match b plays teams[b % len(teams)] (module docstring)."""

    def __init__(self, names: tuple[str, ...] = tuple(SCRIPTED_TEAMS)):
        self.teams = [scripted_team(name) for name in names]

    def reset(self, seed: int | None = None) -> None:
        pass

    def act(self, observations: np.ndarray) -> np.ndarray:
        matches = len(observations) // team_size_of(observations)
        return act_by_match(self.teams, np.arange(matches) % len(self.teams), observations)


LEAGUE_SNAPSHOTS = 4  # the learner's latest snapshots kept in the league


class LeagueOpponents:
    """The league as a training opponent: the scripted teams, the shipped models and the learner's own latest
    snapshots (`add_snapshot`, at every checkpoint of the run; the LEAGUE_SNAPSHOTS latest are kept). Each
    match plays one member, drawn uniformly from a stream of the run's seed at the start and again whenever
    the league changes (the members' held options and choices start afresh then). Between draws a member
    sees the same matches in the same order, so what it holds stays its own."""

    def __init__(self, seed: int | None = 0):
        from tactics.checkpoint import ALGOS  # tactics.policy imports this module
        from tactics.policy import shipped_policy

        self.fixed = [scripted_team(name) for name in SCRIPTED_TEAMS] + [shipped_policy(a) for a in ALGOS]
        self.snapshots: list = []
        self.rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(LEAGUE_STREAM,)))
        self.member_of_match: np.ndarray | None = None

    @property
    def members(self) -> list:
        return self.fixed + self.snapshots

    def add_snapshot(self, policy) -> None:
        self.snapshots = [*self.snapshots, policy][-LEAGUE_SNAPSHOTS:]
        self.member_of_match = None

    def reset(self, seed: int | None = None) -> None:
        self.member_of_match = None

    def act(self, observations: np.ndarray) -> np.ndarray:
        matches = len(observations) // team_size_of(observations)
        if self.member_of_match is None or len(self.member_of_match) != matches:
            self.member_of_match = self.rng.integers(0, len(self.members), matches)
            for member in self.members:
                if callable(getattr(member, "reset", None)):
                    member.reset()
        return act_by_match(self.members, self.member_of_match, observations)


def opponent_policy(name: str, seed: int | None = 0):
    """The policy object for a training opponent name (None for self-play)."""
    name = check_opponent_name(name)
    if name == "self":
        return None
    if name == "league":
        return LeagueOpponents(seed)
    return MixedOpponents() if name == "mixed" else scripted_team(name)


def make_soccer_vec_env(num_matches: int, opponent: str, seed: int, team_size: int = 4,
                        reward: str = "shaped") -> SoccerVecEnv:
    """envs' SoccerVecEnv over num_matches matches against the named opponent, its match tick-recorded."""
    match = TickRecorder(make_match("tactical", team_size=team_size, num_matches=num_matches, seed=seed,
                                    reward=reward))
    return SoccerVecEnv(match, opponent_policy(opponent, seed), seed)


def make_team_env(num_matches: int, opponent: str, seed: int, team_size: int = 4) -> FeatureVecEnv:
    """The featurised training VecEnv (module docstring)."""
    return FeatureVecEnv(make_soccer_vec_env(num_matches, opponent, seed, team_size))

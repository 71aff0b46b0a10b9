"""Train one method: python -m tactics.train --algo {dqn,ppo,hrl,ac,mfac} --opponent O --steps N --seed K --out DIR.

Steps are agent-steps (one robot's decision tick; B matches x N learning robots per batched tick; a DQN
choice held for k ticks counts k). The run writes DIR/checkpoint.pt every --checkpoint-every steps
(atomic), DIR/model.pt at the end, TensorBoard logs in DIR/tb (every reward term, match statistics,
losses, periodic evaluation), DIR/eval.jsonl (one line per evaluation, with training wall time) and
DIR/run.json. --resume continues from DIR/checkpoint.pt:
step count, weights, optimizers and return statistics come back (DQN's replay buffer does not: it refills),
so a killed run loses at most one checkpoint interval. The hierarchy's schedule: for the first
--warmup-fraction of the steps the options are drawn uniformly and the high level does not learn (the low
level learns to follow options and play); then both levels learn together, the high level once per low
level PPO rollout, on the option periods that rollout completed.
"""

from __future__ import annotations

import json
import os
import sys
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np
import torch as th
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.logger import configure

from envs.field import MAX_TEAM_SIZE, MIN_TEAM_SIZE
from envs.scripted import SCRIPTED_TEAMS
from tactics.checkpoint import ALGOS
from tactics.cli import parse_into, require
from tactics.methods import Learner, build_learner, restore_learner, save_learner, settings_of
from tactics.team_env import OPPONENTS, TrainingReward, check_opponent_name

STAT_KEYS = ("goals_for", "goals_against", "ball_control_pct", "passes_attempted", "passes_completed", "shots")


@dataclass
class TrainArgs:
    """What a training run is."""

    algo: str
    """method to train"""
    opponent: str = "formation"
    """who the learning team (blue) plays; mixed: static, chaser and formation over the matches; league: the
    scripted teams, the shipped models and this run's own checkpoints, one drawn per match; self: both teams
    are the learner (evaluation is then against formation for these three)"""
    steps: int = 5_000_000
    """agent-steps to train for (total, counting any resumed part)"""
    seed: int = 0
    """seeds the networks, exploration and the matches"""
    out: str = "runs/train"
    """run directory: checkpoints, TensorBoard logs, evaluation log"""
    resume: bool = False
    """continue the run in --out from its checkpoint"""
    matches: int = 64
    """matches played in parallel"""
    team_size: int = 4
    """robots a side (the field scales with sqrt(N / 4)); the features are the same size at every N"""
    checkpoint_every: int = 1_000_000
    """agent-steps between checkpoints"""
    eval_every: int = 2_000_000
    """agent-steps between evaluations against the opponent (0: none)"""
    eval_matches: int = 8
    """matches per evaluation, half on each side"""
    hidden: int = 64
    """hidden layer width of every network"""
    pass_reward: float = TrainingReward.pass_completed
    """training reward to the team for each completed pass (tactics.team_env.TrainingReward)"""
    interception_penalty: float = TrainingReward.pass_intercepted
    """training penalty to the team for each of its passes an opponent takes"""
    reach_nearest_only: bool = TrainingReward.reach_nearest_only
    """pay the ball_reach shaping only to the team's robot nearest the ball (tactics.team_env.TrainingReward)"""
    possession_reward: float = TrainingReward.possession_per_tick
    """training reward to the team each tick it controls the ball, penalty each tick the opponent does"""
    possession_anneal_steps: int = 0
    """agent-steps over which the possession reward falls linearly to zero, a curriculum (0: held throughout)"""
    turnover_reward: float = TrainingReward.turnover
    """training reward to the team that wins the ball from the other, penalty to the team that loses it"""
    goal_bonus: float = TrainingReward.goal_bonus
    """training reward to the team for each goal it scores on top of the env's, penalty for each it concedes"""
    warmup_fraction: float = 0.1
    """hierarchy only: share of the steps with uniform options and no high-level learning"""
    log_every: int = 64
    """batched ticks between TensorBoard points of the reward terms"""
    progress: bool = True
    """show a progress bar"""
    threads: int = 1
    """torch CPU threads"""

    def __post_init__(self):
        for name in ("steps", "matches", "checkpoint_every", "eval_matches", "hidden", "log_every", "threads"):
            require(getattr(self, name) > 0, name, "a positive integer", getattr(self, name))
        require(MIN_TEAM_SIZE <= self.team_size <= MAX_TEAM_SIZE, "team_size",
                f"a whole number from {MIN_TEAM_SIZE} to {MAX_TEAM_SIZE}", self.team_size)
        require(self.eval_every >= 0, "eval_every", ">= 0 (0: no evaluations)", self.eval_every)
        require(self.possession_anneal_steps >= 0, "possession_anneal_steps", ">= 0 (0: held throughout)",
                self.possession_anneal_steps)
        require(0.0 <= self.warmup_fraction < 1.0, "warmup_fraction", "in [0, 1)", self.warmup_fraction)


class RewardTermLogger(BaseCallback):
    """Logs the mean per tick of every reward term (env terms, composite parts, shaping) and, at each full
    time, the match statistics of the learning team and each of its robots' (R0..) training reward total.
    Where a model step spans several ticks (DQN's held choices) the training reward, summed over them, is
    logged per tick (divided by their number) and the terms are those of the step's last tick."""

    def __init__(self, learner: Learner, every: int):
        super().__init__()
        self.learner, self.env, self.every = learner, learner.env, every
        self._sums: dict[str, float] = {}
        self._count = 0
        self._robot_totals = np.zeros(learner.env.num_envs)

    def _on_step(self) -> bool:
        for key, value in self.env.last_terms.items():
            self._sums[key] = self._sums.get(key, 0.0) + float(np.mean(value))
        self._count += 1
        rewards = self.locals.get("rewards")
        if rewards is not None:
            per_tick = rewards / self.learner.decision_ticks
            self._sums["training_reward"] = self._sums.get("training_reward", 0.0) + float(np.mean(per_tick))
            self._sums["training_reward_std"] = self._sums.get("training_reward_std", 0.0) + float(np.std(per_tick))
            self._robot_totals += rewards
        self._log_statistics(self.locals.get("infos", []))
        if self._count >= self.every:
            for key, total in self._sums.items():
                self.logger.record(f"reward/{key}", total / self._count)
            self.logger.record("time/agent_steps", self.learner.steps)
            self._sums, self._count = {}, 0
            self.logger.dump(self.learner.steps)
        return True

    def _log_statistics(self, infos) -> None:
        stats = [i["statistics"] for i in infos[:: self.env.learners_per_match] if "statistics" in i]
        if not stats:
            return
        for key in STAT_KEYS:
            self.logger.record(f"match/{key}", float(np.mean([s["teams"][0][key] for s in stats])))
        per_robot = np.mean([s["reward_total"][: self.env.learners_per_match] for s in stats], axis=0)
        distances = np.mean([s["mean_ball_distance_m"][: self.env.learners_per_match] for s in stats], axis=0)
        training = self._robot_totals.reshape(-1, self.env.learners_per_match).mean(axis=0)
        for k in range(min(4, len(per_robot))):
            self.logger.record(f"match/reward_R{k}", float(per_robot[k]))  # the env's, shared by the team
            self.logger.record(f"match/training_reward_R{k}", float(training[k]))  # the robot's own
            self.logger.record(f"match/ball_distance_R{k}", float(distances[k]))
        self._robot_totals[:] = 0.0


class PossessionSchedule(BaseCallback):
    """The possession reward's curriculum: from its full weight down to zero, linearly over `steps` agent-steps,
    so a team that learned to keep the ball early is paid for goals alone by the end."""

    def __init__(self, learner: Learner, steps: int):
        super().__init__()
        self.env = learner.env
        while "reward_weights" not in vars(self.env):
            self.env = self.env.venv  # the wrapper that computes the training reward
        self.full, self.steps = self.env.reward_weights.possession_per_tick, steps
        self.learner = learner

    def _on_step(self) -> bool:
        share = max(0.0, 1.0 - self.learner.steps / self.steps)
        self.env.reward_weights = replace(self.env.reward_weights, possession_per_tick=self.full * share)
        return True


class HighLevelTrainer(BaseCallback):
    """The hierarchy's schedule: after the warm-up, one high-level update per low-level rollout."""

    def __init__(self, learner: Learner, warmup_steps: int, seed: int):
        super().__init__()
        self.learner, self.warmup_steps = learner, warmup_steps
        self.rng = np.random.default_rng(seed + 1)

    def _on_step(self) -> bool:
        self.learner.env.explore_uniform = self.num_timesteps < self.warmup_steps
        return True

    def _on_rollout_end(self) -> None:
        batch = self.learner.env.take_batch()
        if batch is None or self.num_timesteps < self.warmup_steps:
            return
        for key, value in self.learner.high_level.update(batch, self.rng).items():
            self.logger.record(f"high_level/{key}", value)
        self.logger.record("high_level/option_return", float(batch["option_return"].mean()))


class Checkpointer(BaseCallback):
    """Saves the learner every `every` agent-steps, atomically."""

    def __init__(self, learner: Learner, path: Path, every: int, metadata: dict):
        super().__init__()
        self.learner, self.path, self.every, self.metadata = learner, path, every, metadata
        self._next = None

    def _on_step(self) -> bool:
        if self._next is None:
            self._next = (self.learner.steps // self.every + 1) * self.every
        if self.learner.steps >= self._next:
            save_learner(self.path, self.learner, self.metadata)
            self._next += self.every
        return True


class LeagueSnapshots(BaseCallback):
    """--opponent league: every `every` agent-steps the learner as it is now joins the league it trains against
    (`tactics.team_env.LeagueOpponents`)."""

    def __init__(self, learner: Learner, every: int):
        super().__init__()
        self.learner, self.every, self._next = learner, every, None

    def _on_step(self) -> bool:
        from tactics.methods import learner_state
        from tactics.policy import policy_from_checkpoint

        if self._next is None:
            self._next = (self.learner.steps // self.every + 1) * self.every
        if self.learner.steps >= self._next:
            policy = policy_from_checkpoint(learner_state(self.learner), self.learner.policy_metadata())
            self.learner.env.soccer.opponent.add_snapshot(policy)
            self._next += self.every
        return True


class Evaluator(BaseCallback):
    """Every `every` agent-steps: side-balanced matches against the opponent; logs and appends to eval.jsonl."""

    def __init__(self, learner: Learner, opponent: str, every: int, matches: int, path: Path, seed: int,
                 clock: dict, team_size: int = 4):
        super().__init__()
        self.learner, self.opponent, self.every, self.matches = learner, opponent, every, matches
        self.path, self.seed, self.clock, self.team_size = path, seed, clock, team_size
        self._next = None

    def _on_step(self) -> bool:
        if self._next is None:
            self._next = (self.learner.steps // self.every + 1) * self.every
        if self.learner.steps >= self._next:
            self.evaluate()
            self._next += self.every
        return True

    def evaluate(self) -> dict:
        from tactics.evaluate import evaluate_against, summarise
        from tactics.methods import learner_state
        from tactics.policy import load_policy, policy_from_checkpoint

        started = time.perf_counter()
        policy = policy_from_checkpoint(learner_state(self.learner), self.learner.policy_metadata())
        foe = self.opponent if self.opponent in SCRIPTED_TEAMS else "formation"
        rows = evaluate_against(lambda: policy, lambda: load_policy(foe), self.matches, self.seed, self.team_size)
        table = summarise(rows)
        spent = time.perf_counter() - started
        self.clock["eval_s"] += spent
        record = {"steps": self.learner.steps, "opponent": foe,
                  "train_wall_s": time.perf_counter() - self.clock["start"] - self.clock["eval_s"],
                  **{k: table[k] for k in ("goal_difference", "goals_for", "goals_against", "ball_control")}}
        with open(self.path, "a") as f:
            f.write(json.dumps(record) + "\n")
        for key in ("goal_difference", "goals_for", "goals_against", "ball_control"):
            self.logger.record(f"eval/{key}", table[key]["mean"])
        return record


def keep_earlier_log(tb_dir: Path, steps: int) -> None:
    """SB3's CSV logger starts progress.csv afresh: on a resume, keep the earlier part as
    progress.resumed_at_<steps>.csv (`tactics.plots` reads the parts in order)."""
    current = tb_dir / "progress.csv"
    if steps and current.is_file():
        current.rename(tb_dir / f"progress.resumed_at_{steps:012d}.csv")


def run_metadata(args: TrainArgs, learner: Learner) -> dict:
    # the CPUs the run may use (a taskset pins it) and the machine's, so its card states how it was timed
    return {"train_args": asdict(args), "settings": settings_of(learner),
            "command": "python -m tactics.train " + " ".join(sys.argv[1:]),
            "cpus": sorted(os.sched_getaffinity(0)), "machine_cpus": os.cpu_count()}


def train(args: TrainArgs) -> Learner:
    """Run (or resume) one training run as args say; returns the trained learner."""
    check_opponent_name(args.opponent)
    th.set_num_threads(args.threads)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    reward = TrainingReward(pass_completed=args.pass_reward, pass_intercepted=args.interception_penalty,
                            reach_nearest_only=args.reach_nearest_only, possession_per_tick=args.possession_reward,
                            turnover=args.turnover_reward, goal_bonus=args.goal_bonus)
    learner = build_learner(args.algo, args.opponent, args.seed, args.matches, args.hidden,
                            team_size=args.team_size, reward=reward)
    checkpoint = out / "checkpoint.pt"
    previous_wall_s = 0.0
    if not args.resume:  # a fresh run's evaluations start a fresh log (they were appended to an earlier run's)
        (out / "eval.jsonl").unlink(missing_ok=True)
    if args.resume:
        meta = restore_learner(learner, checkpoint)
        previous_wall_s = float(meta.get("train_wall_s", 0.0))
        learner.env.soccer.seed(args.seed + learner.steps)  # fresh matches, reproducible from the step count
    keep_earlier_log(out / "tb", learner.steps)
    learner.model.set_logger(configure(str(out / "tb"), ["tensorboard", "csv"]))
    clock = {"start": time.perf_counter() - previous_wall_s, "eval_s": 0.0}
    metadata = run_metadata(args, learner)
    callbacks = [RewardTermLogger(learner, args.log_every),
                 Checkpointer(learner, checkpoint, args.checkpoint_every, metadata)]
    if args.opponent == "league":
        callbacks.append(LeagueSnapshots(learner, args.checkpoint_every))
    if args.possession_anneal_steps:
        callbacks.append(PossessionSchedule(learner, args.possession_anneal_steps))
    if learner.high_level is not None:
        callbacks.append(HighLevelTrainer(learner, int(args.warmup_fraction * args.steps), args.seed))
    if args.eval_every > 0:
        callbacks.append(Evaluator(learner, args.opponent, args.eval_every, args.eval_matches, out / "eval.jsonl",
                                   args.seed + 1000, clock, args.team_size))
    remaining = -(-max(0, args.steps - learner.steps) // learner.decision_ticks)  # in model steps, rounded up
    if remaining:
        learner.model.learn(remaining, callback=CallbackList(callbacks), reset_num_timesteps=not args.resume,
                            progress_bar=args.progress)
    wall_s = time.perf_counter() - clock["start"]
    metadata.update({"train_wall_s": wall_s - clock["eval_s"], "eval_wall_s": clock["eval_s"]})
    save_learner(checkpoint, learner, metadata)
    save_learner(out / "model.pt", learner, metadata)
    (out / "run.json").write_text(json.dumps({**metadata, "steps": learner.steps}, indent=2))
    return learner


def main(argv: list[str] | None = None) -> None:
    args = parse_into(TrainArgs, __doc__.splitlines()[0], argv, choices={"algo": ALGOS, "opponent": OPPONENTS},
                      prog="python -m tactics.train")
    learner = train(args)
    print(f"trained {args.algo} for {learner.steps} agent-steps; model at {Path(args.out) / 'model.pt'}")


if __name__ == "__main__":
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    main()

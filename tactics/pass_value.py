"""What a pass is worth in the game: python -m tactics.pass_value --team mfac --opponent formation [--json].

Plays `--matches` tactical matches of the team (blue) against the opponent (red). Every `--every` ticks, in each
match where a robot of the team has the ball (`envs.possession`) and is free to act, the whole batch is copied
three times and played on for `--horizon-s` seconds: as the team chose ("own"), with the holder told PASS, and with
it told SHOOT (one command each: the walk-up kick is committed, then the team plays on as it would). For each
branch it prints the mean over the forks, and for PASS and SHOOT the difference from "own" with a 95% interval
(Student t over the forks, which come from the same matches a few seconds apart, so the interval is optimistic):

- goal difference over the horizon (the team's goals minus the opponent's);
- possession: the share of the horizon's ticks the team controls the ball, minus the opponent's share;
- ball advance [m]: how far the ball ended up toward the attacked goal (what the training's ball_progress pays,
  `tactics.team_env`);
- passes the team completed.

A question the training reward cannot answer by itself: does the game pay for a pass where the team holds the
ball, and in which coin? The counterfactual branches replay the same draws (each branch is a copy of the world
with its random streams), so the differences are the choice's, not luck's.
"""

from __future__ import annotations

import copy
import json
import math
from dataclasses import dataclass

import numpy as np
from scipy import stats as scipy_stats

from envs import make_match
from envs.actions import Action
from envs.possession import ball_controller, ball_distances_m
from envs.scripted import SCRIPTED_TEAMS
from tactics.cli import parse_into, require
from tactics.match_loop import reset_policies, team_primitives
from tactics.team_env import holding_team

FIGURES = ("goal_difference", "possession", "ball_advance_m", "passes_completed")
BRANCHES = {"own": None, "pass": int(Action.PASS), "shoot": int(Action.SHOOT)}


@dataclass
class PassValueArgs:
    """What to measure."""

    team: str = "mfac"
    """team to fork: a shipped method, a checkpoint path, or a scripted team"""
    opponent: str = "formation"
    """scripted team it plays"""
    matches: int = 48
    """matches played at once (the team is blue in all)"""
    seed: int = 5
    """seeds the matches"""
    every: int = 10
    """decision ticks between forks"""
    horizon_s: float = 10.0
    """how long each branch plays on [s]"""
    match_length_s: float = 600.0
    """length of the matches forked [s]"""
    json: bool = False
    """print one JSON object on the last line"""

    def __post_init__(self):
        for name in ("matches", "every"):
            require(getattr(self, name) > 0, name, "a positive integer", getattr(self, name))
        for name in ("horizon_s", "match_length_s"):
            require(getattr(self, name) > 0, name, "a positive number of seconds", getattr(self, name))


def play_branch(match, obs: np.ndarray, blue, red, ticks: int, holder: np.ndarray | None,
                command: int | None) -> dict[str, np.ndarray]:
    """Play `ticks` on from (match, obs) with holder (B,) robot index or -1 told `command` at the first tick
    (None: as the team chooses); (B,) each figure of the module docstring, blue's view."""
    n, rows = match.team_size, np.arange(match.num_matches)
    ball0, score0 = match.world.ball_xy_m[:, 0].copy(), match.referee.score.copy()
    passes0 = match.stats.passes_completed[:, 0].copy()
    possession = np.zeros(match.num_matches)
    for t in range(ticks):
        primitives = team_primitives(obs, blue, red, n)
        if t == 0 and command is not None:
            told = holder >= 0
            primitives[rows[told], holder[told]] = command
        tick = match.step(primitives)
        obs, holder_team = tick.observation, holding_team(tick, n)
        possession += (holder_team == 0).astype(float) - (holder_team == 1)
    score = match.referee.score - score0
    return {"goal_difference": (score[:, 0] - score[:, 1]).astype(float), "possession": possession / ticks,
            "ball_advance_m": match.world.ball_xy_m[:, 0] - ball0,
            "passes_completed": (match.stats.passes_completed[:, 0] - passes0).astype(float)}


def holders(match) -> np.ndarray:
    """(B,) the blue robot that has the ball and is free to act in each match, else -1."""
    world, n = match.world, match.team_size
    controller = ball_controller(ball_distances_m(world.robot_xy_m, world.ball_xy_m), ~world.robot_fallen)
    held = (controller >= 0) & (controller < n)
    free = ~(world.robot_busy | world.robot_fallen)
    ok = held & free[np.arange(match.num_matches), np.maximum(controller, 0)]
    return np.where(ok, controller, -1)


def measure(blue, red, matches: int, seed: int, every: int, horizon_s: float, match_length_s: float,
            progress: bool = False) -> dict[str, dict[str, list[float]]]:
    """{branch: {figure: one value per fork}} over the matches (module docstring)."""
    from tqdm import tqdm

    match = make_match("tactical", team_size=4, num_matches=matches, seed=seed, match_length_s=match_length_s)
    obs = match.reset()
    reset_policies(blue, red, seed)
    horizon = max(1, round(horizon_s / match.world.tick_s))
    forks = {branch: {f: [] for f in FIGURES} for branch in BRANCHES}
    for t in tqdm(range(match.referee.match_ticks - horizon), desc="pass value", unit="tick", disable=not progress):
        if t and t % every == 0:
            holder = holders(match)
            rows = np.flatnonzero(holder >= 0)
            if rows.size:
                for branch, command in BRANCHES.items():
                    m, b, r = copy.deepcopy((match, blue, red))
                    out = play_branch(m, obs.copy(), b, r, horizon, holder, command)
                    for f in FIGURES:
                        forks[branch][f].extend(out[f][rows].tolist())
        obs = match.step(team_primitives(obs, blue, red, match.team_size)).observation
    return forks


def differences(forks: dict[str, dict[str, list[float]]]) -> dict:
    """{figure: {branch: mean, branch - own: {mean, ci95}}}."""
    out = {}
    for f in FIGURES:
        own = np.array(forks["own"][f])
        row = {branch: float(np.mean(forks[branch][f])) if own.size else math.nan for branch in BRANCHES}
        for branch in ("pass", "shoot"):
            d = np.array(forks[branch][f]) - own
            half = (float(scipy_stats.t.ppf(0.975, d.size - 1) * d.std(ddof=1) / math.sqrt(d.size))
                    if d.size > 1 else math.nan)
            row[f"{branch} - own"] = {"mean": float(d.mean()) if d.size else math.nan, "ci95": half}
        out[f] = row
    return out


def table(result: dict, forks: int) -> str:
    lines = [f"{forks} forks; mean over them, and each forced choice minus the team's own (95% CI):", "",
             "| figure | own | pass | shoot | pass - own | shoot - own |", "|---|---|---|---|---|---|"]
    for f, row in result.items():
        diffs = [f"{row[k]['mean']:+.3f} ± {row[k]['ci95']:.3f}" for k in ("pass - own", "shoot - own")]
        lines.append(f"| {f} | {row['own']:+.3f} | {row['pass']:+.3f} | {row['shoot']:+.3f} | " + " | ".join(diffs)
                     + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    from tactics.policy import load_policy

    args = parse_into(PassValueArgs, __doc__.splitlines()[0], argv, {"opponent": tuple(SCRIPTED_TEAMS)},
                      prog="python -m tactics.pass_value")
    try:
        blue = load_policy(args.team)
    except (ValueError, OSError) as err:
        raise SystemExit(f"cannot load {args.team!r}: {err}") from err
    forks = measure(blue, load_policy(args.opponent), args.matches, args.seed, args.every, args.horizon_s,
                    args.match_length_s, progress=True)
    result = differences(forks)
    count = len(forks["own"]["goal_difference"])
    print(f"{args.team} (blue) v {args.opponent}, {args.matches} tactical matches of {args.match_length_s:g} s, "
          f"seed {args.seed}: a fork every {args.every} ticks where the team has the ball, {args.horizon_s:g} s on.")
    print(table(result, count))
    if args.json:
        print(json.dumps({"forks": count, **result}))


if __name__ == "__main__":
    main()

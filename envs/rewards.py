"""The paper's reward terms (r_goal, r_close, r_control) and the composites built from them, by name.

Terms, per robot and tick, as section III.B writes them (team sums, so teammates share them):
- r_goal: +1 when the robot's team scores, -1 when it concedes, else 0 (the paper's is +1 on a goal);
- r_close = sum over the team's robots n of 0.1 / d_n, d_n the distance to the ball, floored;
- r_control = 0.4 + sum over the team's non-holders k of 0.1 / d_k^goal (distance to the opponent goal,
  floored) while a robot of the team controls the ball (`envs.possession`), else 0.

Composites:
- "paper": eq. (2), r = 1 / (-log x) with x = max(r_goal, 0) + r_close + r_control. It has a pole at x = 1
  and is undefined for x <= 0 and x >= 1 (a goal alone gives 1). Guard: x is clipped to
  [PAPER_X_MIN, PAPER_X_MAX] first, so r lies in [0.072, 99.5]. Kept to reproduce the paper only.
- "shaped": SHAPED_WEIGHTS . (r_goal, r_close / N, r_control / N): bounded (|r| <= 1 + 0.002), a goal
  dominates a whole match of closeness; for training. Its weighted terms sum exactly to the reward.
"""

from __future__ import annotations

import math

import numpy as np

DISTANCE_FLOOR_M = 0.2  # distances in r_close and r_control never count below this [m]
CLOSE_GAIN = 0.1
CONTROL_BASE = 0.4
CONTROL_GAIN = 0.1
PAPER_X_MIN = 1e-6
PAPER_X_MAX = 0.99
SHAPED_WEIGHTS = {"goal": 1.0, "close": 0.002, "control": 0.002}  # per tick; close and control per robot
TERM_NAMES = ("goal", "close", "control")


def reward_terms(team_size: int, ball_distance_m: np.ndarray, goal_distance_m: np.ndarray,
                 controller: np.ndarray, scorer: np.ndarray) -> dict[str, np.ndarray]:
    """(B, 2N) r_goal, r_close, r_control for every robot. controller, scorer: (B,) index / team or -1."""
    b, r = ball_distance_m.shape
    n = team_size
    team = np.repeat(np.arange(2), n)
    close_team = CLOSE_GAIN / np.maximum(ball_distance_m, DISTANCE_FLOOR_M)
    close_team = close_team.reshape(b, 2, n).sum(axis=2)  # (B, 2)
    pull = (CONTROL_GAIN / np.maximum(goal_distance_m, DISTANCE_FLOOR_M))
    holder = np.arange(r)[None] == controller[:, None]
    pull_team = np.where(holder, 0.0, pull).reshape(b, 2, n).sum(axis=2)
    holding_team = np.where(controller >= 0, controller // n, -1)
    control_team = np.where(holding_team[:, None] == np.arange(2)[None], CONTROL_BASE + pull_team, 0.0)
    goal_team = np.where(scorer[:, None] == np.arange(2)[None], 1.0, 0.0) - np.where(
        scorer[:, None] == np.arange(2)[::-1][None], 1.0, 0.0)
    return {"goal": goal_team[:, team], "close": close_team[:, team], "control": control_team[:, team]}


def paper_reward(terms: dict[str, np.ndarray], team_size: int) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Eq. (2) with the guard (module docstring). Returns reward and {"x": the guarded sum it was taken of}."""
    x = np.maximum(terms["goal"], 0.0) + terms["close"] + terms["control"]
    x = np.clip(x, PAPER_X_MIN, PAPER_X_MAX)
    return 1.0 / -np.log(x), {"x": x}


def shaped_reward(terms: dict[str, np.ndarray], team_size: int) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The weighted sum; returns reward and its weighted terms, which sum to it."""
    parts = {"goal": SHAPED_WEIGHTS["goal"] * terms["goal"],
             "close": SHAPED_WEIGHTS["close"] / team_size * terms["close"],
             "control": SHAPED_WEIGHTS["control"] / team_size * terms["control"]}
    return parts["goal"] + parts["close"] + parts["control"], parts


REWARD_COMPOSITES = {"paper": paper_reward, "shaped": shaped_reward}


def reward_composite(name: str):
    """The composite called name, or a ValueError naming the allowed ones."""
    if name not in REWARD_COMPOSITES:
        raise ValueError(f"unknown reward {name!r}; allowed: {sorted(REWARD_COMPOSITES)}")
    return REWARD_COMPOSITES[name]


def paper_reward_bounds() -> tuple[float, float]:
    """The guarded eq. (2)'s range."""
    return 1.0 / -math.log(PAPER_X_MIN), 1.0 / -math.log(PAPER_X_MAX)

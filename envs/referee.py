"""The referee: goals, kick-offs, out-of-play restarts and the match clock, over B matches at once.

Rules (SPL 2020 where it has one, simplified where a 2-D world has nothing to decide):
- Goal: the whole ball is over the goal line (centre beyond it by a ball radius) and it crossed between
  the posts (its centre, where it crossed, is between the posts' inner faces). Posts are not bodies in the
  tactical world; its nets only keep a ball that no referee restarts (`TacticalWorld._catch_in_net`).
- Kick-off: the team that wins the coin toss (seeded, one per match) kicks off the match; after a goal the
  conceding team kicks off; every robot and the ball go back to the kick-off positions
  (`envs.field.kickoff_positions`).
- Touch line: the whole ball over it -> the ball is put back on the field where it crossed, INSET_M inside
  the line, at rest (a kick-in; no clearance distance is enforced).
- Goal line, not a goal: last touched by the attacking side -> goal kick, ball on the defending team's
  goal-area front corner on the side it left; last touched by the defending side -> corner kick, ball
  INSET_M inside the corner on that side. Nobody touched it yet -> goal kick.
- Clock: MATCH_LENGTH_S of play in one period (no half-time side switch), counted in decision ticks;
  the clock runs through restarts. Falls are counted by the statistics, never stop the clock.
"""

from __future__ import annotations

import math

import numpy as np

from .field import Field, kickoff_positions
from .seeding import REFEREE_STREAM, match_rngs

MATCH_LENGTH_S = 600.0  # default match length: one 10-minute SPL half [s]
INSET_M = 0.1  # a restart puts the ball this far inside the line [m]
NO_TEAM = -1


def mirror_xy(xy_m: np.ndarray) -> np.ndarray:
    """Team 1's frame from the world frame and back: the half turn about the centre spot, (x, y) -> (-x, -y)."""
    return -xy_m


def kickoff_layout(team_size: int, field: Field, kicking_team: int) -> tuple[np.ndarray, np.ndarray]:
    """World-frame kick-off (xy (2N, 2) [m], heading (2N,) [rad]) of both teams; team 1 faces -x."""
    xy0, h0 = kickoff_positions(team_size, field, kicking_off=kicking_team == 0)
    xy1, h1 = kickoff_positions(team_size, field, kicking_off=kicking_team == 1)
    return np.concatenate([xy0, mirror_xy(xy1)]), np.concatenate([h0, h1 + math.pi])


def goal_scored(prev_ball_xy_m: np.ndarray, ball_xy_m: np.ndarray, field: Field, ball_radius_m: float) -> np.ndarray:
    """(B,) team that scored this tick (0 into the +x goal, 1 into the -x goal), NO_TEAM if none."""
    line_m = field.half_length_m + ball_radius_m  # the ball's centre here = the whole ball over the line
    x0, x1 = prev_ball_xy_m[:, 0], ball_xy_m[:, 0]
    crossed_pos = x1 > line_m
    crossed_neg = x1 < -line_m
    side = np.where(crossed_pos, line_m, -line_m)
    dx = x1 - x0
    frac = np.clip((side - x0) / np.where(np.abs(dx) > 1e-12, dx, 1.0), 0.0, 1.0)
    y_cross = prev_ball_xy_m[:, 1] + frac * (ball_xy_m[:, 1] - prev_ball_xy_m[:, 1])
    between = np.abs(y_cross) < field.goal_half_width_m
    return np.where(crossed_pos & between, 0, np.where(crossed_neg & between, 1, NO_TEAM))


def out_of_play_spot(ball_xy_m: np.ndarray, last_touch_team: np.ndarray, field: Field,
                     ball_radius_m: float) -> tuple[np.ndarray, np.ndarray]:
    """(B,) bool whether the ball is out (call after `goal_scored`: a goal is not out), (B, 2) restart spot [m]."""
    x, y = ball_xy_m[:, 0], ball_xy_m[:, 1]
    over_goal_line = np.abs(x) > field.half_length_m + ball_radius_m
    over_touch_line = np.abs(y) > field.half_width_m + ball_radius_m
    sx, sy = np.sign(x), np.where(y >= 0.0, 1.0, -1.0)
    kick_in = np.stack([np.clip(x, -field.half_length_m + INSET_M, field.half_length_m - INSET_M),
                        sy * (field.half_width_m - INSET_M)], axis=1)
    defending_team = np.where(sx > 0, 1, 0)  # the team whose goal line it is
    gk_x, gk_y = field.goal_kick_spot_m()
    goal_kick = np.stack([sx * gk_x, sy * gk_y], axis=1)
    corner = np.stack([sx * (field.half_length_m - INSET_M), sy * (field.half_width_m - INSET_M)], axis=1)
    is_corner = last_touch_team == defending_team
    goal_line_spot = np.where(is_corner[:, None], corner, goal_kick)
    spot = np.where(over_goal_line[:, None], goal_line_spot, kick_in)
    return over_goal_line | over_touch_line, spot


class Referee:
    """Keeps each match's clock, score, last touch and kick-off team, and restarts play through the world."""

    def __init__(self, num_matches: int, team_size: int, field: Field, ball_radius_m: float, tick_s: float,
                 match_length_s: float = MATCH_LENGTH_S, seed: int | None = 0, first_match: int = 0):
        if not (isinstance(match_length_s, (int, float)) and math.isfinite(match_length_s) and match_length_s > 0):
            raise ValueError(f"match_length_s must be a positive number of seconds, got {match_length_s!r}")
        self.num_matches, self.team_size, self.field, self.ball_radius_m = num_matches, team_size, field, ball_radius_m
        self.match_ticks = max(1, round(match_length_s / tick_s))
        self._layouts = [kickoff_layout(team_size, field, t) for t in (0, 1)]
        self.ticks = np.zeros(num_matches, dtype=np.int64)
        self.score = np.zeros((num_matches, 2), dtype=np.int64)
        self.last_touch_team = np.full(num_matches, NO_TEAM)
        self.seed(seed, first_match)

    def seed(self, seed: int | None, first_match: int = 0) -> None:
        """The coin tosses' streams, one per match (`envs.seeding`), apart from the teams' streams."""
        self.rngs = match_rngs(seed, self.num_matches, REFEREE_STREAM, first_match)

    def kick_off(self, world, mask: np.ndarray, kicking_team: np.ndarray) -> None:
        """Place robots and ball of the masked matches for a kick-off by kicking_team (B,)."""
        for team in (0, 1):
            m = mask & (kicking_team == team)
            if m.any():
                xy, heading = world.kick_off_spots(*(spots[None] for spots in self._layouts[team]), m)
                world.place_robots(m, xy, heading)
                world.place_ball(m, np.zeros((1, 2)))
        self.last_touch_team[mask] = NO_TEAM

    def start_match(self, world, mask: np.ndarray) -> None:
        self.ticks[mask] = 0
        self.score[mask] = 0
        toss = np.array([rng.integers(0, 2) if started else 0 for rng, started in zip(self.rngs, mask, strict=True)])
        self.kick_off(world, mask, toss)

    def officiate(self, world, prev_ball_xy_m: np.ndarray, toucher: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Judge one tick after the world moved: (scoring team (B,) or NO_TEAM, out of play (B,) bool).

        Restarts play (kick-off after a goal, ball placement after out of play) and advances the clock.
        """
        touched = toucher >= 0
        self.last_touch_team = np.where(touched, toucher // self.team_size, self.last_touch_team)
        ball = world.ball_xy_m
        scorer = goal_scored(prev_ball_xy_m, ball, self.field, self.ball_radius_m)
        goal = scorer != NO_TEAM
        out, spot = out_of_play_spot(ball, self.last_touch_team, self.field, self.ball_radius_m)
        out &= ~goal
        if goal.any():
            self.score[goal, scorer[goal]] += 1
            self.kick_off(world, goal, 1 - scorer)
        if out.any():
            world.place_ball(out, spot)
        self.ticks += 1
        return scorer, out

    @property
    def full_time(self) -> np.ndarray:
        """(B,) bool: the clock has run out."""
        return self.ticks >= self.match_ticks

"""Match statistics over plain arrays of positions and events, so both worlds report the same numbers.

- ball control %: of the ticks in which some robot controls the ball (`envs.possession`), the share a
  team's robots did; the two teams' shares sum to 100.
- passes: a PASS kick that is not a shot is a pass attempt (a SHOOT that misses or is blocked is none: before
  2026-12-24 it counted as a failed pass, and blocked shots were most of the tactical world's "passes"),
  resolved by the next control by a robot other than the kicker: a teammate completes it, an opponent
  intercepts it; a goal, out of play or another kick (one contested by both teams too) first fails it.
  Once the ball has left the kicker's control, the kicker controlling it again before anyone else does
  withdraws the attempt (a dribble, not a pass). passing accuracy = completed / attempted.
- shots: kicks whose launch line crosses the opponent goal line between the posts.
- each robot's mean distance to the ball [m] (the paper's defensive table), falls, reward totals.
"""

from __future__ import annotations

import numpy as np

from .possession import NO_ROBOT


def is_shot(kick_xy_m: np.ndarray, ball_velocity_mps: np.ndarray, kicker_team: np.ndarray,
            goal_line_x_m: float, goal_half_width_m: float) -> np.ndarray:
    """(B,) bool: the launch line from kick_xy_m along ball_velocity_mps crosses the kicker's target goal
    mouth (team 0 attacks +x). kicker_team (B,) 0/1, or -1 for no kick (never a shot)."""
    target_x = np.where(kicker_team == 0, goal_line_x_m, -goal_line_x_m)
    vx, vy = ball_velocity_mps[:, 0], ball_velocity_mps[:, 1]
    toward = np.where(kicker_team == 0, vx > 0, vx < 0)
    t = (target_x - kick_xy_m[:, 0]) / np.where(np.abs(vx) > 1e-12, vx, 1e-12)
    y_hit = kick_xy_m[:, 1] + t * vy
    return (kicker_team >= 0) & toward & (np.abs(y_hit) < goal_half_width_m)


class MatchStatistics:
    """Running statistics of B matches with teams of N (robots 0..N-1 team 0, N..2N-1 team 1)."""

    def __init__(self, num_matches: int, team_size: int):
        self.num_matches, self.team_size = num_matches, team_size
        self._team = np.repeat(np.arange(2), team_size)
        self.reset(np.ones(num_matches, dtype=bool))

    def reset(self, mask: np.ndarray) -> None:
        """Zero the statistics of the masked matches (first call creates the arrays)."""
        b, r = self.num_matches, 2 * self.team_size
        if not hasattr(self, "ticks"):
            self.ticks = np.zeros(b, dtype=np.int64)
            self.goals = np.zeros((b, 2), dtype=np.int64)
            self.control_ticks = np.zeros((b, 2), dtype=np.int64)
            self.passes_attempted = np.zeros((b, 2), dtype=np.int64)
            self.passes_completed = np.zeros((b, 2), dtype=np.int64)
            self.interceptions = np.zeros((b, 2), dtype=np.int64)  # passes this team's robots intercepted
            self.shots = np.zeros((b, 2), dtype=np.int64)
            self.falls = np.zeros((b, r), dtype=np.int64)
            self.ball_distance_sum_m = np.zeros((b, r))
            self.reward_total = np.zeros((b, r))
            self.pending_kicker = np.full(b, NO_ROBOT)
            self.pending_left_kicker = np.zeros(b, dtype=bool)
            self.pass_completed_by = np.full(b, -1)  # the last tick's events: team that completed a pass, else -1
            self.pass_intercepted_from = np.full(b, -1)  # team whose pass an opponent took that tick, else -1
        for arr in (self.ticks, self.goals, self.control_ticks, self.passes_attempted, self.passes_completed,
                    self.interceptions, self.shots, self.falls, self.ball_distance_sum_m, self.reward_total):
            arr[mask] = 0
        self.pending_kicker[mask] = NO_ROBOT
        self.pending_left_kicker[mask] = False

    def record(self, ball_distance_m: np.ndarray, controller: np.ndarray, kicker: np.ndarray, shot: np.ndarray,
               scorer: np.ndarray, out_of_play: np.ndarray, fell: np.ndarray, reward: np.ndarray,
               launched: np.ndarray | None = None, passing: np.ndarray | None = None) -> None:
        """One tick. ball_distance_m (B, R) [m]; controller, kicker (B,) index or -1; shot, out_of_play (B,)
        bool; scorer (B,) team or -1; fell (B, R) bool; reward (B, R); launched (B,) bool, a kick met the ball
        (also one contested by both teams, whose kicker is -1; default: where kicker >= 0); passing (B,) bool, the
        kick was a PASS (default: every kick that is not a shot)."""
        n = self.team_size
        self.ticks += 1
        self.ball_distance_sum_m += ball_distance_m
        self.reward_total += reward
        self.falls += fell
        controlled = controller >= 0
        control_team = np.where(controlled, controller // n, 0)
        np.add.at(self.control_ticks, (np.nonzero(controlled)[0], control_team[controlled]), 1)
        scored = scorer >= 0
        np.add.at(self.goals, (np.nonzero(scored)[0], scorer[scored]), 1)
        self._resolve_passes(controller, scored | out_of_play)
        self._open_passes(kicker, shot, kicker >= 0 if launched is None else launched,
                          np.ones_like(shot) if passing is None else passing)

    def _resolve_passes(self, controller: np.ndarray, dead_ball: np.ndarray) -> None:
        n, k = self.team_size, self.pending_kicker
        pending = k >= 0
        other = pending & (controller >= 0) & (controller != k)
        same_team = other & (controller // n == k // n)
        np.add.at(self.passes_completed, (np.nonzero(same_team)[0], k[same_team] // n), 1)
        intercepted = other & ~same_team
        self.pass_completed_by = np.where(same_team, k // n, -1)
        self.pass_intercepted_from = np.where(intercepted, k // n, -1)
        np.add.at(self.interceptions, (np.nonzero(intercepted)[0], 1 - k[intercepted] // n), 1)
        self.pending_left_kicker |= pending & (controller != k)
        back_to_kicker = pending & (controller == k) & self.pending_left_kicker & ~other
        np.add.at(self.passes_attempted, (np.nonzero(back_to_kicker)[0], k[back_to_kicker] // n), -1)
        done = other | back_to_kicker | (pending & dead_ball)
        self.pending_kicker[done] = NO_ROBOT
        self.pending_left_kicker[done] = False

    def _open_passes(self, kicker: np.ndarray, shot: np.ndarray, launched: np.ndarray, passing: np.ndarray) -> None:
        """A kick ends the pending pass (any launch does, a contested one too) and may open a new one."""
        n = self.team_size
        kicked = kicker >= 0
        np.add.at(self.shots, (np.nonzero(kicked & shot)[0], kicker[kicked & shot] // n), 1)
        passing = kicked & passing & ~shot
        np.add.at(self.passes_attempted, (np.nonzero(passing)[0], kicker[passing] // n), 1)
        launched = launched | kicked
        self.pending_kicker = np.where(passing, kicker, np.where(launched, NO_ROBOT, self.pending_kicker))
        self.pending_left_kicker[launched] = False

    def summary(self, match: int = 0) -> dict:
        """The statistics of one match, per team (index 0, 1) and per robot (index 0..2N-1)."""
        m, n = match, self.team_size
        controlled = self.control_ticks[m].sum()
        ticks = max(1, int(self.ticks[m]))
        teams = []
        for t in (0, 1):
            attempted = int(self.passes_attempted[m, t])
            completed = int(self.passes_completed[m, t])
            teams.append({
                "goals_for": int(self.goals[m, t]), "goals_against": int(self.goals[m, 1 - t]),
                "ball_control_pct": float(100.0 * self.control_ticks[m, t] / controlled) if controlled else 0.0,
                "passes_attempted": attempted, "passes_completed": completed,
                "passing_accuracy_pct": 100.0 * completed / attempted if attempted else None,
                "interceptions": int(self.interceptions[m, t]), "shots": int(self.shots[m, t]),
                "falls": int(self.falls[m, t * n:(t + 1) * n].sum()),
            })
        return {"ticks": int(self.ticks[m]), "teams": teams,
                "mean_ball_distance_m": (self.ball_distance_sum_m[m] / ticks).tolist(),
                "reward_total": self.reward_total[m].tolist(), "falls": self.falls[m].tolist()}

"""Scripted baseline teams, weakest to strongest: static, chaser, formation; every result is reported against them.

Each team reads only the team-frame observation (`envs.observation`: it attacks +x) and returns one
primitive per row. Rows come grouped by team in robot order (M = k * N rows for k matches), as both
`envs.make(..., opponent=team)` and `envs.vec_env.SoccerVecEnv` pass them; row % N is the robot's index,
which fixes roles (robot 0 keeps goal).
"""

from __future__ import annotations

import numpy as np

from envs.calibration import Calibration, load_calibration
from envs.field import Field, field_for_team_size
from envs.observation import ObservationLayout, team_size_of
from nao_wbc.planar import wrap_rad
from nao_wbc.primitives import Primitive

WALK, LEFT, RIGHT, KICK, STAY = (int(p) for p in Primitive)
AIM_TOLERANCE_RAD = 0.25  # kick when the heading is this close to the aim
STEER_TOLERANCE_RAD = 0.3  # walk when the target is this close to the heading, else turn
ARRIVED_M = 0.15  # a robot this close to its spot stops walking [m]
SHOOT_RANGE_M = 3.5  # the formation shoots from this close to the goal, else passes [m]
PRESS_COUNT = 2  # field players nearest the ball that go for it; all of them while it is in our half
PASS_RANGE_M = 3.5  # ... to a teammate this close to the ball and ahead of it [m]


class _View:
    """The parts of (M, D) team-frame observations that the scripted teams use."""

    def __init__(self, obs: np.ndarray):
        n = team_size_of(obs)
        lay = ObservationLayout(n)
        self.n = n
        self.me = obs[:, 0:2]
        self.mates = obs[:, lay.own].reshape(-1, n, 2)  # self first
        self.foes = obs[:, lay.opponents].reshape(-1, n, 2)
        self.ball = obs[:, lay.ball]
        self.heading = np.arctan2(obs[:, lay.heading.start + 1], obs[:, lay.heading.start])
        self.robot = np.arange(obs.shape[0]) % n


def steer(view: _View, target_xy: np.ndarray) -> np.ndarray:
    """Turn toward target_xy (M, 2) until it is within STEER_TOLERANCE_RAD, then walk; stay when there."""
    to = target_xy - view.me
    error = wrap_rad(np.arctan2(to[:, 1], to[:, 0]) - view.heading)
    action = np.where(np.abs(error) > STEER_TOLERANCE_RAD, np.where(error > 0, LEFT, RIGHT), WALK)
    return np.where(np.hypot(to[:, 0], to[:, 1]) < ARRIVED_M, STAY, action)


def face(view: _View, target_xy: np.ndarray) -> np.ndarray:
    """Turn toward target_xy in place; stay once it is within STEER_TOLERANCE_RAD."""
    to = target_xy - view.me
    error = wrap_rad(np.arctan2(to[:, 1], to[:, 0]) - view.heading)
    return np.where(np.abs(error) > STEER_TOLERANCE_RAD, np.where(error > 0, LEFT, RIGHT), STAY)


def kick_toward(view: _View, aim_xy: np.ndarray, calibration: Calibration) -> np.ndarray:
    """Go round behind the ball on the aim line, walk into it, and kick once the heading is on the aim."""
    reach_m = calibration.robot_radius_m + calibration.ball_radius_m + calibration.kick_reach_m
    line = aim_xy - view.ball
    u = line / np.maximum(np.hypot(line[:, 0], line[:, 1]), 1e-9)[:, None]
    rel = view.me - view.ball
    dist = np.hypot(rel[:, 0], rel[:, 1])
    along = rel[:, 0] * u[:, 0] + rel[:, 1] * u[:, 1]  # < 0: the robot is behind the ball
    side = np.where(rel[:, 0] * -u[:, 1] + rel[:, 1] * u[:, 0] >= 0.0, 1.0, -1.0)
    perp = np.stack([-u[:, 1], u[:, 0]], axis=1) * side[:, None]
    behind = view.ball - u * (reach_m + 0.05)
    around = view.ball - u * 0.2 + perp * 0.45
    target = np.where((along > -0.1)[:, None], around, behind)
    aim_error = wrap_rad(np.arctan2(u[:, 1], u[:, 0]) - view.heading)
    to_ball = wrap_rad(np.arctan2(-rel[:, 1], -rel[:, 0]) - view.heading)
    in_front = np.abs(to_ball) < calibration.kick_cone_rad
    kick = (dist <= reach_m) & in_front & (np.abs(aim_error) < AIM_TOLERANCE_RAD)
    lined_up = (along < -0.1) & (np.abs(aim_error) < 2 * AIM_TOLERANCE_RAD) & (dist < 2 * reach_m)
    approach = np.where(lined_up, steer(view, view.ball), steer(view, target))
    at_spot = approach == STAY  # behind the ball: turn onto the aim, then walk into the ball
    turn = face(view, aim_xy)
    approach = np.where(at_spot, np.where(turn == STAY, WALK, turn), approach)
    return np.where(kick, KICK, approach)


class StaticTeam:
    """Stands still: every robot STAYs."""

    name = "static"

    def act(self, observations: np.ndarray) -> np.ndarray:
        team_size_of(observations)
        return np.full(observations.shape[0], STAY, dtype=np.int64)

    def reset(self, seed: int | None = None) -> None:
        pass


class ChaserTeam(StaticTeam):
    """Everyone goes for the ball and kicks it toward the opponent goal."""

    name = "chaser"

    def __init__(self, calibration: Calibration | None = None):
        self.calibration = calibration or load_calibration()

    def act(self, observations: np.ndarray) -> np.ndarray:
        view = _View(observations)
        goal = np.broadcast_to(field_for_team_size(view.n).opponent_goal_xy_m(), view.ball.shape)
        return kick_toward(view, goal, self.calibration).astype(np.int64)


class FormationTeam(ChaserTeam):
    """Robot 0 keeps goal; the PRESS_COUNT field players nearest the ball play it (all of them while it is in
    our half): they shoot in range, else pass to an open teammate ahead, else kick upfield; the others hold
    spots that shift with the ball."""

    name = "formation"

    def act(self, observations: np.ndarray) -> np.ndarray:
        view = _View(observations)
        field = field_for_team_size(view.n)
        goal = np.broadcast_to(field.opponent_goal_xy_m(), view.ball.shape)
        keeper = view.robot == 0
        active = self._pressing(view)
        aim = self._aim(view, field, goal)
        play = kick_toward(view, aim, self.calibration)
        hold = self._hold(view, field)
        keep = self._keep_goal(view, field, goal)
        action = np.where(active, play, hold)
        return np.where(keeper, keep, action).astype(np.int64)

    @staticmethod
    def _pressing(view: _View) -> np.ndarray:
        """(M,) bool: this robot is one of the PRESS_COUNT field players nearest the ball (ties to the lower index)."""
        d = np.hypot(*(view.mates - view.ball[:, None, :]).transpose(2, 0, 1))  # (M, N), self first
        others = np.array([[k for k in range(view.n) if k != i] for i in range(view.n)]).reshape(view.n, -1)
        mate_index = np.concatenate([view.robot[:, None], others[view.robot]], axis=1)  # robot index of each
        d = np.where(mate_index == 0, np.inf, d) + 1e-6 * mate_index  # the keeper never counts
        rank = (d < d[:, :1]).sum(axis=1)
        pressing = np.where(view.ball[:, 0] < 0.0, view.n - 1, PRESS_COUNT)
        return (view.robot != 0) & (rank < pressing)

    def _aim(self, view: _View, field: Field, goal: np.ndarray) -> np.ndarray:
        """Where the active player kicks: the goal in range, else the most advanced open teammate, else the goal."""
        ball_to_goal = np.hypot(*(goal - view.ball).T)
        rel = view.mates[:, 1:] - view.ball[:, None, :]  # teammates other than self
        ahead = rel[..., 0] > 0.5
        near = np.hypot(rel[..., 0], rel[..., 1]) < PASS_RANGE_M
        open_ = self._open(view, view.mates[:, 1:])
        candidate = ahead & near & open_ & (view.mates[:, 1:, 0] > -field.half_length_m * 0.8)
        score = np.where(candidate, view.mates[:, 1:, 0], -np.inf)
        best = np.argmax(score, axis=1)
        has_pass = np.isfinite(score[np.arange(score.shape[0]), best])
        receiver = view.mates[np.arange(score.shape[0]), 1 + best]
        passing = has_pass & (ball_to_goal > SHOOT_RANGE_M)
        return np.where(passing[:, None], receiver, goal)

    @staticmethod
    def _open(view: _View, receivers: np.ndarray) -> np.ndarray:
        """(M, K) bool: no opponent within 0.4 m of the line from the ball to receiver k."""
        seg = receivers - view.ball[:, None, :]  # (M, K, 2)
        seg_len2 = np.maximum((seg**2).sum(-1), 1e-9)
        foe = view.foes[:, None, :, :] - view.ball[:, None, None, :]  # (M, 1, N, 2)
        t = np.clip((foe * seg[:, :, None, :]).sum(-1) / seg_len2[..., None], 0.0, 1.0)  # (M, K, N)
        closest = seg[:, :, None, :] * t[..., None] - foe
        return (np.hypot(closest[..., 0], closest[..., 1]) > 0.4).all(axis=2)

    @staticmethod
    def _hold(view: _View, field: Field) -> np.ndarray:
        """Field players not on the ball walk to their spot (shifted with the ball), then face the ball."""
        n, hl, hw = view.n, field.half_length_m, field.half_width_m
        k = np.maximum(view.robot, 1)
        x0 = np.where(n > 2, -0.45 * hl + 0.8 * hl * (k - 1) / max(1, n - 2), -0.1 * hl)
        y0 = np.where(k == 1, 0.0, np.where(k % 2 == 0, 0.4, -0.4) * hw)
        spot = np.stack([np.clip(x0 + 0.4 * view.ball[:, 0], -0.85 * hl, 0.85 * hl),
                         np.clip(y0 + 0.3 * view.ball[:, 1], -0.9 * hw, 0.9 * hw)], axis=1)
        there = np.hypot(*(spot - view.me).T) < 2 * ARRIVED_M
        return np.where(there, face(view, view.ball), steer(view, spot))

    def _keep_goal(self, view: _View, field: Field, goal: np.ndarray) -> np.ndarray:
        """Between ball and own goal on the goal line; clears the ball when it comes within 0.8 m."""
        spot = np.stack([np.full(view.ball.shape[0], -field.half_length_m + 0.35),
                         np.clip(0.5 * view.ball[:, 1], -field.goal_half_width_m, field.goal_half_width_m)], axis=1)
        near = np.hypot(*(view.ball - view.me).T) < 0.8
        there = np.hypot(*(spot - view.me).T) < 2 * ARRIVED_M
        guard = np.where(there, face(view, view.ball), steer(view, spot))
        return np.where(near, kick_toward(view, goal, self.calibration), guard)


SCRIPTED_TEAMS = {"static": StaticTeam, "chaser": ChaserTeam, "formation": FormationTeam}  # weakest first


def scripted_team(name: str):
    """A scripted team by name, or a ValueError naming the allowed ones."""
    if name not in SCRIPTED_TEAMS:
        raise ValueError(f"unknown scripted team {name!r}; allowed: {list(SCRIPTED_TEAMS)}")
    return SCRIPTED_TEAMS[name]()

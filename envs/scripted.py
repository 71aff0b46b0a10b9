"""Scripted baseline teams, weakest to strongest: static, chaser, formation; every result is reported against them.

They live with the worlds, not with the learned tactics: they are the opponents every environment offers
(`envs.make(..., opponent=...)`) and the players of the fidelity report's scripted matches (`envs.fidelity`).

Each team reads only the team-frame observation (`envs.observation`: it attacks +x) and returns one
action (`envs.actions.Action`) per row. Rows come grouped by team in robot order (M = k * N rows for k matches), as both
`envs.make(..., opponent=team)` and `envs.vec_env.SoccerVecEnv` pass them; row % N is the robot's index,
which fixes roles (robot 0 keeps goal).
"""

from __future__ import annotations

import numpy as np

from nao_wbc.planar import wrap_rad

from .actions import Action
from .calibration import Calibration, load_calibration
from .field import Field, field_for_team_size
from .observation import ObservationLayout, team_size_of

WALK, LEFT, RIGHT, SHOOT, STAY, PASS = (int(a) for a in Action)
# Walk when the target is this close to the heading, else turn. The body's turn goes on for a tick after it is
# told to stop and then slows down (`envs.locomotion`), about 1.1 rad from full rate: with 0.3 the steer overshot
# both ways and never reached a point 2 m away 50-150 degrees off its heading in 20 s on the body; with 0.9 it
# reached each in 7-16 s (straight ahead: 6.4 s).
STEER_TOLERANCE_RAD = 0.9
ARRIVED_M = 0.15  # a robot this close to its spot stops walking [m]
SHOOT_RANGE_M = 3.5  # the formation shoots from this close to the goal, else passes [m]
PRESS_COUNT = 2  # field players nearest the ball that go for it; all of them while it is in our half
DRIBBLE_BEHIND_M = 0.35  # a dribbler lines up this far behind the ball before walking through it [m]
PRESSURE_M = 1.0  # an opponent this near the ball leaves no time to line a kick up: dribble [m]
SUPPORT_M = 0.7  # a presser not on the ball waits this far behind it and to its side [m]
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


def play_ball(view: _View, calibration: Calibration, passing: np.ndarray | bool = False) -> np.ndarray:
    """Go to the ball; within the walk-up kick's reach SHOOT, or PASS where `passing` (M,) says so (the world
    lines the robot up and picks the receiver)."""
    near = np.hypot(*(view.ball - view.me).T) <= calibration.walk_up_reach_m
    return np.where(near, np.where(passing, PASS, SHOOT), steer(view, view.ball))


def dribble(view: _View, aim_xy: np.ndarray) -> np.ndarray:
    """Walk the ball toward aim_xy (M, 2): from behind it (within a cone about the aim line) walk through it, a
    robot walking into the ball pushes it ahead; from elsewhere go round to DRIBBLE_BEHIND_M behind it."""
    line = aim_xy - view.ball
    u = line / np.maximum(np.hypot(line[:, 0], line[:, 1]), 1e-9)[:, None]
    rel = view.me - view.ball
    along = rel[:, 0] * u[:, 0] + rel[:, 1] * u[:, 1]  # < 0: the robot is behind the ball
    across = rel[:, 0] * -u[:, 1] + rel[:, 1] * u[:, 0]
    behind = (along < -0.1) & (np.abs(across) < 0.15 - 0.5 * along)
    side = np.where(across >= 0.0, 1.0, -1.0)[:, None] * np.stack([-u[:, 1], u[:, 0]], axis=1)
    around = view.ball - u * DRIBBLE_BEHIND_M + side * np.where(along > -0.1, 0.3, 0.0)[:, None]
    return np.where(behind, steer(view, view.ball + u * 1.0), steer(view, around))


class StaticTeam:
    """Stands still: every robot STAYs."""

    name = "static"

    def act(self, observations: np.ndarray) -> np.ndarray:
        team_size_of(observations)
        return np.full(observations.shape[0], STAY, dtype=np.int64)

    def reset(self, seed: int | None = None) -> None:
        pass


class ChaserTeam(StaticTeam):
    """Everyone goes for the ball and shoots."""

    name = "chaser"

    def __init__(self, calibration: Calibration | None = None):
        self.calibration = calibration or load_calibration()

    def act(self, observations: np.ndarray) -> np.ndarray:
        return play_ball(_View(observations), self.calibration).astype(np.int64)


class FormationTeam(ChaserTeam):
    """Robot 0 keeps goal; the PRESS_COUNT field players nearest the ball press (all of them while it is in our
    half). The nearest of them plays it: SHOOT in range, else PASS when a teammate ahead is open, else dribble it
    toward the goal; the other pressers wait beside and behind the ball, SUPPORT_M off it (two robots walking
    up to one kick pose block each other). The others hold spots that shift with the ball."""

    name = "formation"

    def act(self, observations: np.ndarray) -> np.ndarray:
        view = _View(observations)
        field = field_for_team_size(view.n)
        goal = np.broadcast_to(field.opponent_goal_xy_m(), view.ball.shape)
        keeper = view.robot == 0
        rank = self._rank_to_ball(view)
        pressing = np.where(view.ball[:, 0] < 0.0, view.n - 1, PRESS_COUNT)
        # a walk-up kick takes seconds to line up: only with no opponent near the ball, else dribble on
        free = np.hypot(*(view.foes - view.ball[:, None, :]).transpose(2, 0, 1)).min(axis=1) > PRESSURE_M
        passing = self._should_pass(view, field, goal) & free
        shooting = (np.hypot(*(goal - view.ball).T) <= SHOOT_RANGE_M) & free
        play = np.where(passing | shooting, play_ball(view, self.calibration, passing), dribble(view, goal))
        on_ball = (rank == 0) | ((rank == 1) & ~free)  # a contested ball: the second presser dribbles too
        action = np.where(on_ball, play, np.where(rank < pressing, self._support(view), self._hold(view, field)))
        keep = self._keep_goal(view, field, goal)
        return np.where(keeper, keep, action).astype(np.int64)

    @staticmethod
    def _rank_to_ball(view: _View) -> np.ndarray:
        """(M,) how many field players are nearer the ball than this one (ties to the lower index; the keeper
        is not counted, and gets rank N)."""
        d = np.hypot(*(view.mates - view.ball[:, None, :]).transpose(2, 0, 1))  # (M, N), self first
        others = np.array([[k for k in range(view.n) if k != i] for i in range(view.n)]).reshape(view.n, -1)
        mate_index = np.concatenate([view.robot[:, None], others[view.robot]], axis=1)  # robot index of each
        d = np.where(mate_index == 0, np.inf, d) + 1e-6 * mate_index  # the keeper never counts
        return np.where(view.robot == 0, view.n, (d < d[:, :1]).sum(axis=1))

    @staticmethod
    def _support(view: _View) -> np.ndarray:
        """Walk to a spot SUPPORT_M behind the ball and SUPPORT_M to this robot's side of it, then face the ball."""
        side = np.where(view.me[:, 1] >= view.ball[:, 1], 1.0, -1.0)
        spot = view.ball + SUPPORT_M * np.stack([-np.ones_like(side), side], axis=1)
        there = np.hypot(*(spot - view.me).T) < 2 * ARRIVED_M
        return np.where(there, face(view, view.ball), steer(view, spot))

    def _should_pass(self, view: _View, field: Field, goal: np.ndarray) -> np.ndarray:
        """(M,) bool: out of shooting range with an open teammate ahead of the ball, within passing range."""
        ball_to_goal = np.hypot(*(goal - view.ball).T)
        rel = view.mates[:, 1:] - view.ball[:, None, :]  # teammates other than self
        ahead = rel[..., 0] > 0.5
        near = np.hypot(rel[..., 0], rel[..., 1]) < PASS_RANGE_M
        open_ = self._open(view, view.mates[:, 1:])
        candidate = ahead & near & open_ & (view.mates[:, 1:, 0] > -field.half_length_m * 0.8)
        return candidate.any(axis=1) & (ball_to_goal > SHOOT_RANGE_M)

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
        return np.where(near, play_ball(view, self.calibration), guard)


SCRIPTED_TEAMS = {"static": StaticTeam, "chaser": ChaserTeam, "formation": FormationTeam}  # weakest first


def scripted_team(name: str):
    """A scripted team by name, or a ValueError naming the allowed ones."""
    if name not in SCRIPTED_TEAMS:
        raise ValueError(f"unknown scripted team {name!r}; allowed: {list(SCRIPTED_TEAMS)}")
    return SCRIPTED_TEAMS[name]()

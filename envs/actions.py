"""The action space both worlds share, and where SHOOT and PASS send the ball.

A policy picks one `Action` per robot per decision tick. The first five are the paper's primitives (move
forward, turn left, turn right, shoot, stay); PASS is the body's walk-up kick aimed at a teammate. SHOOT and
PASS are both the walk-up kick (`nao_wbc`'s KICK with a ball, a target and a strength): the robot walks up to
the ball, lines a foot up behind it on the line to the target and kicks. The robot is busy (committed, its
new actions ignored) from the tick it is told until the kick ends, or until the walk-up gives up as the body's
does (`nao_wbc.approach`: the ball out of reach or moved away, or not lined up in time): one choice is one
whole kick, as a RoboCup behaviour's kick decision is, where a walk-up that any other action cut short would
ask a policy for 10-40 PASS choices in a row. A ball farther than the body's reach (`Calibration.
walk_up_reach_m`) is not walked to: the robot stands.

The targets are the world's, by one rule for every robot (`kick_targets`), computed in each team's frame so
that a mirrored state gets the mirrored target:
- SHOOT: the open part of the attacked goal, at full strength: of `GOAL_AIM_POINTS` points across the mouth
  (inset by a ball's width from the posts), the one whose line from the ball passes farthest from every
  opponent; on a tie, the one nearest the goal's centre (then the lower one in the team frame).
- PASS: to the teammate with the clearest line ahead: the score is the clearance of the line from the ball to
  the teammate (distance of the nearest opponent, counted up to `CLEAR_LINE_M`) plus `PASS_PROGRESS_WEIGHT`
  per metre the teammate stands nearer the attacked goal than the ball; teammates within `MIN_PASS_M` of the
  ball are no receivers. The strength is the distance plus `PASS_OVERRUN_M`, so the ball reaches the
  receiver still rolling. With no receiver (team size 1, or every teammate at the ball) PASS is SHOOT.
Side steps are not an action: the walk-up kick side-steps where it matters (lining up), and in open play a
60 cm robot side-stepping at 0.12 m/s covers in a 0.2 s tick what a 1.8 rad/s turn does better.
"""

from __future__ import annotations

import enum

import numpy as np

from .field import Field

GOAL_AIM_POINTS = 7  # candidate aim points across the goal mouth
CLEAR_LINE_M = 1.0  # a line this clear of every opponent is fully open [m]
PASS_PROGRESS_WEIGHT = 0.1  # a receiver 1 m further up the field is worth 0.1 m of clearance
MIN_PASS_M = 0.5  # a teammate nearer the ball than this is not passed to [m]
PASS_OVERRUN_M = 0.3  # a pass is asked to roll this far past the receiver [m]
GOAL_AIM_INSET_M = 0.1  # the aim points stay this far inside the posts (a ball width) [m]


class Action(enum.IntEnum):
    """What a policy outputs for one robot; the integer is the action index."""

    WALK = 0
    TURN_LEFT = 1
    TURN_RIGHT = 2
    SHOOT = 3
    STAY = 4
    PASS = 5

    @classmethod
    def choices(cls) -> list[str]:
        return [a.name.lower() for a in cls]


ACTION_COUNT = len(Action)
ACTION_NAMES = tuple(Action.choices())
KICK_ACTIONS = (int(Action.SHOOT), int(Action.PASS))


def team_sign(team_size: int) -> np.ndarray:
    """(R,) +1 for team 0 (attacks +x), -1 for team 1: world (x, y) times this is the team frame (half a turn)."""
    return np.repeat([1.0, -1.0], team_size)


def kick_targets(robot_xy_m: np.ndarray, kicker: np.ndarray, ball_xy_m: np.ndarray, field: Field,
                 strongest_m: float, passing: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Where K kicking robots send the ball, and how far (see the module docstring).

    robot_xy_m (K, R, 2): all robots of each kicker's match, world frame; kicker (K,) the kicking robot's index
    (team = index // N); ball_xy_m (K, 2); strongest_m: the strongest kick's roll-out [m]; passing (K,) bool:
    PASS (else SHOOT). Returns (target_xy (K, 2) in the world frame, strength_m (K,)); a PASS without a
    receiver is the shot, at full strength. Each rule runs only on the rows that need it (the tactical world
    calls this every tick for every robot walking up).
    """
    n = robot_xy_m.shape[1] // 2
    team = kicker // n
    sign = np.where(team == 0, 1.0, -1.0)[:, None]
    ball = ball_xy_m * sign  # the team frame: attacking +x
    rows = np.arange(len(kicker))[:, None]
    foes = robot_xy_m[rows, (1 - team)[:, None] * n + np.arange(n)] * sign[..., None]  # (K, N, 2)
    target = np.zeros_like(ball)
    strength = np.full(len(kicker), float(strongest_m))
    shooting = ~np.asarray(passing, dtype=bool)
    if not shooting.all():
        p = ~shooting
        own = robot_xy_m[rows[p], team[p, None] * n + np.arange(n)] * sign[p, None]
        mate_xy, has = _best_receiver(ball[p], own, foes[p], kicker[p] % n)
        dist = np.hypot(*(mate_xy - ball[p]).T)
        target[p] = mate_xy
        strength[p] = np.where(has, np.minimum(dist + PASS_OVERRUN_M, strongest_m), strongest_m)
        shooting[np.flatnonzero(p)[~has]] = True
    if shooting.any():
        target[shooting] = _shot_aim(ball[shooting], foes[shooting], field)
    return target * sign, strength


def within_kick_cone(ball_xy_m: np.ndarray, target_xy_m: np.ndarray, facing: np.ndarray) -> np.ndarray:
    """(K, 2) the target turned about the ball to at most 90 degrees off the robot's facing (K, 2 unit vectors),
    on its own side: the body starts no kick behind itself, so it kicks sideways, or turns round as it walks up
    and the target comes back into the cone. Applied every tick in both worlds."""
    line = target_xy_m - ball_xy_m
    ahead = line[:, 0] * facing[:, 0] + line[:, 1] * facing[:, 1]
    across = facing[:, 0] * line[:, 1] - facing[:, 1] * line[:, 0]
    side = np.where(across >= 0.0, 1.0, -1.0)
    sideways = np.stack([-facing[:, 1], facing[:, 0]], axis=1) * (side * np.hypot(line[:, 0], line[:, 1]))[:, None]
    return np.where((ahead < 0.0)[:, None], ball_xy_m + sideways, target_xy_m)


def _line_clearance(start: np.ndarray, end: np.ndarray, foes: np.ndarray) -> np.ndarray:
    """(K, M) distance from each segment start (K, 2) -> end (K, M, 2) to the nearest of foes (K, N, 2) [m]."""
    seg = end - start[:, None, :]  # (K, M, 2)
    seg_len2 = np.maximum((seg**2).sum(-1), 1e-12)
    rel = foes - start[:, None, :]  # (K, N, 2)
    t = np.clip(np.einsum("kmd,knd->kmn", seg, rel) / seg_len2[..., None], 0.0, 1.0)  # (K, M, N)
    gap = seg[:, :, None, :] * t[..., None] - rel[:, None, :, :]
    return np.hypot(gap[..., 0], gap[..., 1]).min(axis=-1)


def _shot_aim(ball: np.ndarray, foes: np.ndarray, field: Field) -> np.ndarray:
    """(K, 2) the open part of the attacked goal (+x in the team frame): see the module docstring."""
    half = field.goal_half_width_m - GOAL_AIM_INSET_M
    ys = np.linspace(-half, half, GOAL_AIM_POINTS)
    points = np.stack([np.full_like(ys, field.half_length_m), ys], axis=-1)  # (M, 2)
    clear = _line_clearance(ball, np.broadcast_to(points, (len(ball), *points.shape)), foes)
    # the most open point to the millimetre; ties to the centre, then to the lower side
    score = np.round(np.minimum(clear, CLEAR_LINE_M) * 1000.0) - 1e-3 * np.abs(ys) - 1e-6 * ys
    return points[np.argmax(score, axis=-1)]


def _best_receiver(ball: np.ndarray, own: np.ndarray, foes: np.ndarray, me: np.ndarray) -> tuple[np.ndarray,
                                                                                               np.ndarray]:
    """(K, 2) the receiver's position and (K,) whether there is one; me (K,) the kicker's index in its team."""
    clear = _line_clearance(ball, own, foes)
    rel = own - ball[:, None, :]
    score = np.minimum(clear, CLEAR_LINE_M) + PASS_PROGRESS_WEIGHT * rel[..., 0]
    candidate = (np.arange(own.shape[1])[None, :] != me[:, None]) & (np.hypot(rel[..., 0], rel[..., 1]) >= MIN_PASS_M)
    score = np.where(candidate, score, -np.inf)
    best = np.argmax(score, axis=-1)
    rows = np.arange(len(ball))
    return own[rows, best], np.isfinite(score[rows, best])

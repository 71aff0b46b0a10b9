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
- PASS: to the teammate the ball reaches first with the most time to spare (the interception check of
  RoboCup passing behaviours): along the line from the ball to each teammate, the ball's time to each point
  (rolling at the pass's launch speed, slowing as the calibrated ball does, after the kick's contact delay)
  against each opponent's (walking at the robots' speed to within control of it); the least of those spares
  is the pass's margin, counted up to `SAFE_PASS_MARGIN_S`, plus `PASS_PROGRESS_WEIGHT` per metre the
  teammate stands nearer the attacked goal than the ball. Teammates within `MIN_PASS_M` of the ball are no
  receivers. The strength is the distance plus `PASS_OVERRUN_M`, so the ball reaches the receiver still
  rolling, and at least the softest kick the body makes from the walk: a firmer pass to a near teammate, not
  a slower one (on the body a pass from the walk meets the ball about 0.2 s after lining up, a standing one
  1-1.7 s after, time in which an opponent that presses arrives). With no receiver (team size 1, or every
  teammate at the ball) PASS is SHOOT. What the rule assumes of the body and the ball is a `KickRule`, from
  the calibration in both worlds.
Side steps are not an action: the walk-up kick side-steps where it matters (lining up), and in open play a
60 cm robot side-stepping at 0.12 m/s covers in a 0.2 s tick what a 1.8 rad/s turn does better.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np

from .field import Field
from .possession import CONTROL_RADIUS_M

GOAL_AIM_POINTS = 7  # candidate aim points across the goal mouth
CLEAR_LINE_M = 1.0  # a shot's line this clear of every opponent is fully open [m]
SAFE_PASS_MARGIN_S = 1.0  # a pass that reaches every point of its line this long before any opponent is safe [s]
PASS_PROGRESS_WEIGHT = 0.1  # a receiver 1 m further up the field is worth 0.1 s of margin [s/m]
PASS_LINE_POINTS = 8  # points along a pass's line where the ball's and the opponents' times are compared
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


@dataclass(frozen=True)
class KickRule:
    """What the targets rule assumes of the body and the ball; both worlds build it from the calibration."""

    strongest_m: float  # the strongest kick's roll-out: SHOOT's strength [m]
    softest_pass_m: float  # the least a PASS asks the ball to roll [m]
    ball_decel_mps2: float  # a rolling ball slows by this much
    contact_s: float  # a pass meets the ball this long after the kicker lines up [s]
    robot_speed_mps: float  # an opponent walks this fast to cut a pass out

    @classmethod
    def from_calibration(cls, c) -> KickRule:
        """From an `envs.calibration.Calibration`."""
        return cls(c.strongest_kick_m, c.softest_pass_m, c.ball_rolling_decel_mps2, c.pass_contact_s, c.walk_speed_mps)


def team_sign(team_size: int) -> np.ndarray:
    """(R,) +1 for team 0 (attacks +x), -1 for team 1: world (x, y) times this is the team frame (half a turn)."""
    return np.repeat([1.0, -1.0], team_size)


def kick_targets(robot_xy_m: np.ndarray, kicker: np.ndarray, ball_xy_m: np.ndarray, field: Field,
                 rule: KickRule, passing: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Where K kicking robots send the ball, and how far (see the module docstring).

    robot_xy_m (K, R, 2): all robots of each kicker's match, world frame; kicker (K,) the kicking robot's index
    (team = index // N); ball_xy_m (K, 2); passing (K,) bool:
    PASS (else SHOOT). Returns (target_xy (K, 2) in the world frame, strength_m (K,)); a PASS without a
    receiver is the shot, at full strength. Each rule runs only on the rows that need it (the tactical world
    calls this every tick for every robot walking up).
    """
    n = robot_xy_m.shape[1] // 2
    team = kicker // n
    sign = np.where(team == 0, 1.0, -1.0)[:, None]
    ball = ball_xy_m * sign  # the team frame: attacking +x
    rows = np.arange(len(kicker))
    by_team = robot_xy_m.reshape(len(kicker), 2, n, 2)
    foes = by_team[rows, 1 - team] * sign[..., None]  # (K, N, 2)
    target = np.zeros_like(ball)
    strength = np.full(len(kicker), float(rule.strongest_m))
    shooting = ~np.asarray(passing, dtype=bool)
    if not shooting.all():
        p = ~shooting
        own = by_team[rows[p], team[p]] * sign[p, None]
        mate_xy, has = _best_receiver(ball[p], own, foes[p], kicker[p] % n, rule)
        target[p] = mate_xy
        strength[p] = np.where(has, _pass_strength(np.hypot(*(mate_xy - ball[p]).T), rule), rule.strongest_m)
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
    seg_x, seg_y = (end - start[:, None, :]).transpose(2, 0, 1)  # (K, M) each
    seg_len2 = np.maximum(seg_x * seg_x + seg_y * seg_y, 1e-12)
    rel = foes - start[:, None, :]  # (K, N, 2)
    nearest2 = np.full(seg_x.shape, np.inf)
    for n in range(rel.shape[1]):  # a loop over the few opponents: numpy reduces a short last axis slowly
        rx, ry = rel[:, n, 0, None], rel[:, n, 1, None]
        t = np.clip((seg_x * rx + seg_y * ry) / seg_len2, 0.0, 1.0)
        gx, gy = seg_x * t - rx, seg_y * t - ry
        nearest2 = np.minimum(nearest2, gx * gx + gy * gy)
    return np.sqrt(nearest2)


def _shot_aim(ball: np.ndarray, foes: np.ndarray, field: Field) -> np.ndarray:
    """(K, 2) the open part of the attacked goal (+x in the team frame): see the module docstring."""
    half = field.goal_half_width_m - GOAL_AIM_INSET_M
    ys = np.linspace(-half, half, GOAL_AIM_POINTS)
    points = np.stack([np.full_like(ys, field.half_length_m), ys], axis=-1)  # (M, 2)
    clear = _line_clearance(ball, np.broadcast_to(points, (len(ball), *points.shape)), foes)
    # the most open point to the millimetre; ties to the centre, then to the lower side
    score = np.round(np.minimum(clear, CLEAR_LINE_M) * 1000.0) - 1e-3 * np.abs(ys) - 1e-6 * ys
    return points[np.argmax(score, axis=-1)]


def _pass_strength(distance_m: np.ndarray, rule: KickRule) -> np.ndarray:
    """How far a pass over distance_m is asked to roll [m] (see the module docstring)."""
    return np.clip(distance_m + PASS_OVERRUN_M, rule.softest_pass_m, rule.strongest_m)


def _pass_margin(ball: np.ndarray, own: np.ndarray, foes: np.ndarray, rule: KickRule) -> np.ndarray:
    """(K, N) the least time [s] by which a pass from ball (K, 2) to each of own (K, N, 2) reaches a point of its
    line before any of foes (K, M, 2) can get within control of it (negative: an opponent gets there first)."""
    rel = own - ball[:, None, :]
    dist = np.hypot(rel[..., 0], rel[..., 1])  # (K, N)
    if not foes.shape[1]:
        return np.full(dist.shape, np.inf)
    v0 = np.sqrt(2.0 * rule.ball_decel_mps2 * _pass_strength(dist, rule))
    # the points along each line lead (P, K, N), and the opponents are looped: both axes are short, and numpy
    # reduces a short last axis slowly
    along = (np.arange(1, PASS_LINE_POINTS + 1) / PASS_LINE_POINTS)[:, None, None] * dist  # [m]
    # time to roll `along` from v0 slowing at a: s = v0 t - a t^2 / 2 (the strength rolls past the receiver)
    ball_s = rule.contact_s + (v0 - np.sqrt(np.maximum(v0 * v0 - 2.0 * rule.ball_decel_mps2 * along, 0.0))
                               ) / rule.ball_decel_mps2
    # each opponent in the line's frame: along it (a) and across it (c), so its squared distance to the point
    # `along` of the line is (along - a)^2 + c^2; the nearest opponent is also the first there
    ux, uy = (rel / np.maximum(dist, 1e-9)[..., None]).transpose(2, 0, 1)  # (K, N) each
    nearest2 = None
    for m in range(foes.shape[1]):
        fx, fy = foes[:, m, 0, None] - ball[:, 0, None], foes[:, m, 1, None] - ball[:, 1, None]  # (K, 1)
        a, c = ux * fx + uy * fy, ux * fy - uy * fx
        d2 = (along - a) ** 2 + c * c
        nearest2 = d2 if nearest2 is None else np.minimum(nearest2, d2)
    foe_s = np.maximum(np.sqrt(nearest2) - CONTROL_RADIUS_M, 0.0) / rule.robot_speed_mps
    return (foe_s - ball_s).min(axis=0)


def _best_receiver(ball: np.ndarray, own: np.ndarray, foes: np.ndarray, me: np.ndarray,
                   rule: KickRule) -> tuple[np.ndarray, np.ndarray]:
    """(K, 2) the receiver's position and (K,) whether there is one; me (K,) the kicker's index in its team."""
    rel = own - ball[:, None, :]
    margin = np.minimum(_pass_margin(ball, own, foes, rule), SAFE_PASS_MARGIN_S)
    score = margin + PASS_PROGRESS_WEIGHT * rel[..., 0]
    candidate = (np.arange(own.shape[1])[None, :] != me[:, None]) & (np.hypot(rel[..., 0], rel[..., 1]) >= MIN_PASS_M)
    score = np.where(candidate, score, -np.inf)
    best = np.argmax(score, axis=-1)
    rows = np.arange(len(ball))
    return own[rows, best], np.isfinite(score[rows, best])

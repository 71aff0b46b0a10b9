"""Walking among robots: a step that would carry the robot into another one slows and side-steps.

Most crowd falls began with a foot on or against another robot's foot at walking speed (WBC notes, fourth
probe), and stopping with another robot within 0.35 m ahead halved the falls in matches while the ball still
travelled 85-90% as far. The body does it itself, as SPL walks do, from where the other robots are: the world
(`squad.Squad`) hands each controller the other robots' body points every tick, as a NAO would see them.

Only what lies in the walking corridor ahead slows the walk: a robot beside this one (shoulder to shoulder at
the ball) or behind it does not, so robots still contest the ball; but no side step goes into a robot right
beside. Only distances and sides decide.

A fallen robot is another matter: it sweeps its arms and legs round itself as it gets up, and a robot standing
on its hand or turning over its head made it fail three tries in a crowd, or tripped over it as it rose. So a
robot keeps KEEP_OFF_M from every point of a fallen one, whatever it was told, stepping straight away from the
nearest, or standing where it is if that would back it into a standing robot.
"""

from __future__ import annotations

import math

import numpy as np

LOOK_AHEAD_M = 0.60  # a point nearer than this ahead, in the corridor, slows the walk ...
STOP_M = 0.25  # ... to no forward step at all this near (the toe reaches 0.1 m ahead of the torso)
CORRIDOR_HALF_WIDTH_M = 0.25  # two NAOs' shoulders (0.14 m each) and feet pass at this lateral offset
KEEP_OFF_M = 0.50  # a standing robot keeps this far from any point of a fallen one (its limbs reach 0.2 m out)
BACKING_CLEARANCE_M = 0.30  # ... but does not step away toward a standing robot this near
# No side step goes toward a point beside the robot this near [m] (ankles met as two robots walking up to one
# ball side-stepped into each other, and both fell).
SIDE_CLEARANCE_M = 0.20
SPEED_LEVELS = 4  # the forward step is cut in quarters, so a closing robot replans a few times, not every step


def blocking_point(points_xy: np.ndarray, reach_m: float = LOOK_AHEAD_M) -> np.ndarray | None:
    """The nearest point (x forward, y left) [m] in the corridor ahead of the robot, in its frame, nearer than
    reach_m ahead; None if clear."""
    if len(points_xy) == 0:
        return None
    x, y = points_xy[:, 0], points_xy[:, 1]
    ahead = (x > 0.0) & (x < min(LOOK_AHEAD_M, reach_m)) & (np.abs(y) < CORRIDOR_HALF_WIDTH_M)
    if not ahead.any():
        return None
    candidates = points_xy[ahead]
    return candidates[int(np.argmin(candidates[:, 0]))]


def _beside(points_xy: np.ndarray, dy: float) -> bool:
    """A point (K, 2) [m] beside the robot, within SIDE_CLEARANCE_M on the side a side step `dy` goes to."""
    x, y = points_xy[:, 0], points_xy[:, 1] * math.copysign(1.0, dy)
    return bool(np.any((np.abs(x) < SIDE_CLEARANCE_M) & (y > 0.0) & (y < SIDE_CLEARANCE_M)))


def avoiding_step(step: tuple[float, float, float], points_xy: np.ndarray, side_step_m: float,
                  ball_xy: np.ndarray | None = None) -> tuple[float, float, float]:
    """The step (dx, dy [m], dtheta [rad]) to take instead of `step` with other robots' points (K, 2) [m] in
    the robot's frame: a forward step shrinks (in quarters) as the nearest point in the corridor comes within
    LOOK_AHEAD_M, to none at STOP_M, and a side step of up to side_step_m [m] (PlaCo's dy) takes the robot
    away from that point's side while it is slowed, in place of the step's own (a point dead ahead: to the left;
    exactly dead ahead is the one tie, and it is not mirrored). Backward steps, turns
    in place and a clear corridor are left alone. With the ball (x, y) [m] in the corridor, what lies beyond
    it does not count: an opponent on its far side is contested, not walked round."""
    dx, dy, dth = step
    if dy != 0.0 and _beside(points_xy, dy):
        dy = 0.0
        step = (dx, dy, dth)
    if dx <= 0.0:
        return step
    ball_in_corridor = ball_xy is not None and ball_xy[0] > 0.0 and abs(ball_xy[1]) < CORRIDOR_HALF_WIDTH_M
    point = blocking_point(points_xy, float(ball_xy[0]) if ball_in_corridor else LOOK_AHEAD_M)
    if point is None:
        return step
    free = float(np.clip((point[0] - STOP_M) / (LOOK_AHEAD_M - STOP_M), 0.0, 1.0))
    free = np.floor(free * SPEED_LEVELS) / SPEED_LEVELS
    away = -1.0 if point[1] > 0.0 else 1.0
    return (dx * free, away * side_step_m * (1.0 - free), dth)


def keep_off_step(fallen_xy: np.ndarray, standing_xy: np.ndarray, back_step_m: float,
                  side_step_m: float) -> tuple[float, float, float] | None:
    """The step (dx, dy [m], 0) straight away from the nearest point of a fallen robot (K, 2) [m] in the robot's
    frame if one lies within KEEP_OFF_M, at most back_step_m along and side_step_m across; no step at all (0, 0, 0)
    if a standing robot's point (M, 2) lies within BACKING_CLEARANCE_M on that side (backing away from one robot
    into another fell); None if no fallen robot is that near."""
    if len(fallen_xy) == 0:
        return None
    distances = np.hypot(fallen_xy[:, 0], fallen_xy[:, 1])
    k = int(np.argmin(distances))
    if distances[k] >= KEEP_OFF_M:
        return None
    away = -fallen_xy[k] / max(float(distances[k]), 1e-6)
    if len(standing_xy):
        behind = (np.hypot(standing_xy[:, 0], standing_xy[:, 1]) < BACKING_CLEARANCE_M) & (standing_xy @ away > 0.0)
        if behind.any():
            return (0.0, 0.0, 0.0)
    return (back_step_m * float(away[0]), side_step_m * float(away[1]), 0.0)

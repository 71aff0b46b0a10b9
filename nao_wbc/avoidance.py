"""Walking among robots: a step that would carry the robot into another one slows and side-steps.

Most crowd falls began with a foot on or against another robot's foot at walking speed (WBC notes, fourth
probe), and stopping with another robot within 0.35 m ahead halved the falls in matches while the ball still
travelled 85-90% as far. The body does it itself, as SPL walks do, from where the other robots are: the world
(`squad.Squad`) hands each controller the other robots' body points every tick, as a NAO would see them.

Only what lies in the walking corridor ahead counts: a robot beside this one (shoulder to shoulder at the
ball) or behind it changes nothing, so robots still contest the ball. Only distances and sides decide.
"""

from __future__ import annotations

import numpy as np

LOOK_AHEAD_M = 0.60  # a point nearer than this ahead, in the corridor, slows the walk ...
STOP_M = 0.25  # ... to no forward step at all this near (the toe reaches 0.1 m ahead of the torso)
CORRIDOR_HALF_WIDTH_M = 0.25  # two NAOs' shoulders (0.14 m each) and feet pass at this lateral offset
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

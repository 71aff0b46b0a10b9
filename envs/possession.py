"""Who controls the ball: the nearest robot on its feet, within the control radius; a contested ball is nobody's."""

from __future__ import annotations

import numpy as np

CONTROL_RADIUS_M = 0.30  # robot centre to ball centre: footprint 0.14 + ball 0.05 + 0.11 m of reach [m]
NO_ROBOT = -1  # the controller index when nobody controls the ball
TIE_TOLERANCE = 1e-9  # scores this close count as equal: mirrored states differ by rounding [m or fraction]


def ball_distances_m(robot_xy_m: np.ndarray, ball_xy_m: np.ndarray) -> np.ndarray:
    """(B, R) distance of each robot's centre to the ball's centre [m]."""
    d = robot_xy_m - ball_xy_m[:, None, :]
    return np.sqrt(d[..., 0] ** 2 + d[..., 1] ** 2)


def tied_for_least(score: np.ndarray) -> np.ndarray:
    """(B, R) bool: the robots whose finite score is the row's least (within TIE_TOLERANCE)."""
    least = score.min(axis=1, keepdims=True)
    return np.isfinite(least) & (score <= least + TIE_TOLERANCE)


def uncontested_robot(score: np.ndarray, team_size: int) -> np.ndarray:
    """(B,) the robot with the least finite score (inf: not a candidate), NO_ROBOT where there is none or where
    robots of both teams share the least: a contested ball belongs to neither team, whatever their indices.

    Teammates sharing it resolve to the lower index: the team's outcome is the same, and the rule maps onto
    itself when the two teams swap places.
    """
    tied = tied_for_least(score)
    both_teams = tied[:, :team_size].any(axis=1) & tied[:, team_size:].any(axis=1)
    return np.where(tied.any(axis=1) & ~both_teams, np.argmax(tied, axis=1), NO_ROBOT)


def ball_controller(distance_m: np.ndarray, standing: np.ndarray) -> np.ndarray:
    """(B,) index of the robot controlling the ball, NO_ROBOT where none is within CONTROL_RADIUS_M or where
    the nearest are from both teams (`uncontested_robot`).

    distance_m: (B, R) from `ball_distances_m`; standing: (B, R) bool, fallen robots control nothing.
    """
    team_size = distance_m.shape[1] // 2
    return uncontested_robot(np.where(standing & (distance_m <= CONTROL_RADIUS_M), distance_m, np.inf), team_size)

"""Who controls the ball: the nearest robot on its feet, within the control radius."""

from __future__ import annotations

import numpy as np

CONTROL_RADIUS_M = 0.30  # robot centre to ball centre: footprint 0.14 + ball 0.05 + 0.11 m of reach [m]
NO_ROBOT = -1  # the controller index when nobody controls the ball


def ball_distances_m(robot_xy_m: np.ndarray, ball_xy_m: np.ndarray) -> np.ndarray:
    """(B, R) distance of each robot's centre to the ball's centre [m]."""
    d = robot_xy_m - ball_xy_m[:, None, :]
    return np.sqrt(d[..., 0] ** 2 + d[..., 1] ** 2)


def ball_controller(distance_m: np.ndarray, standing: np.ndarray) -> np.ndarray:
    """(B,) index of the robot controlling the ball, NO_ROBOT where none is within CONTROL_RADIUS_M.

    distance_m: (B, R) from `ball_distances_m`; standing: (B, R) bool, fallen robots control nothing.
    """
    d = np.where(standing, distance_m, np.inf)
    nearest = np.argmin(d, axis=1)
    within = np.take_along_axis(d, nearest[:, None], axis=1)[:, 0] <= CONTROL_RADIUS_M
    return np.where(within, nearest, NO_ROBOT)

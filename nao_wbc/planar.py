"""Headings on the floor: the yaw of a pose, an angle wrapped to [-pi, pi), a rotation about z, and points
seen from a planar pose (x, y, yaw); and the minimum-jerk blend the get-up and the catch step move by."""

from __future__ import annotations

import math

import numpy as np


def wrap_rad(angle):
    """angle [rad] (a float or an array) wrapped to [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def yaw_rad(T: np.ndarray) -> float:
    """Heading [rad] of a 3x3 rotation or 4x4 pose: its x axis seen from above, counter-clockwise."""
    return math.atan2(T[1, 0], T[0, 0])


def in_frame(pose: np.ndarray, point_xy) -> np.ndarray:
    """A point [m] in the frame of a pose (x, y, yaw): (forward, left)."""
    c, s = math.cos(pose[2]), math.sin(pose[2])
    dx, dy = point_xy[0] - pose[0], point_xy[1] - pose[1]
    return np.array([c * dx + s * dy, -s * dx + c * dy])


def from_frame(pose: np.ndarray, xy) -> np.ndarray:
    """A point given in the frame of a pose (forward, left) [m], in the pose's own frame of reference."""
    c, s = math.cos(pose[2]), math.sin(pose[2])
    return np.array([pose[0] + (c * xy[0] - s * xy[1]), pose[1] + (s * xy[0] + c * xy[1])])


def rot_z(yaw: float) -> np.ndarray:
    """The 3x3 rotation by yaw [rad] about the vertical."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def min_jerk(s: float) -> float:
    """Minimum-jerk progress (0 to 1, zero speed and acceleration at both ends) at phase s in [0, 1]."""
    s = min(max(s, 0.0), 1.0)
    return s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)

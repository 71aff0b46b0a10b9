"""Headings on the floor: the yaw of a pose, an angle wrapped to [-pi, pi), a rotation about z."""

from __future__ import annotations

import math

import numpy as np


def wrap_rad(angle):
    """angle [rad] (a float or an array) wrapped to [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def yaw_rad(T: np.ndarray) -> float:
    """Heading [rad] of a 3x3 rotation or 4x4 pose: its x axis seen from above, counter-clockwise."""
    return math.atan2(T[1, 0], T[0, 0])


def rot_z(yaw: float) -> np.ndarray:
    """The 3x3 rotation by yaw [rad] about the vertical."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])

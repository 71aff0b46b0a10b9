"""The recording's cameras: a broadcast view from the side that frames the pitch, and a close one that follows the ball.

Positions are in MuJoCo's world frame (z up, metres). The broadcast camera sits behind the near touch line (-y),
looks down at the centre spot and stands back just far enough for everything drawn on the pitch (lines, goals,
boards, the robots where they start) to fit a FRAME_ASPECT frame: at 1280 x 720 the pitch fills the width.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

FRAME_ASPECT = 16 / 9  # width / height the broadcast view is framed for (1280 x 720)
BROADCAST_FOV_DEG = 30.0  # vertical field of view: a long lens from far back, as a TV camera at the side [deg]
BROADCAST_ELEVATION_DEG = 30.0  # how steeply the broadcast camera looks down at the centre spot [deg]
FRAME_MARGIN = 0.03  # share of each half of the frame left free around the pitch
FOLLOW_DISTANCE_M = 3.0  # the ball camera's distance from the ball [m]
FOLLOW_ELEVATION_DEG = 30.0  # ... and how steeply it looks down at it [deg]
FOLLOW_FOV_DEG = 50.0  # its vertical field of view: the players around the ball in frame [deg]
FOLLOW_LAG_S = 0.25  # time constant of the ball camera chasing the ball: a kick does not jerk the view [s]
_CLOSEST_M, _FARTHEST_M = 0.5, 200.0  # the broadcast camera's search range from the target [m]


@dataclass(frozen=True)
class CameraView:
    """Where a camera is, what it looks at (world frame, z up) [m], and its vertical field of view [deg]."""

    position_m: tuple[float, float, float]
    target_m: tuple[float, float, float]
    fov_deg: float

    def lower(self) -> dict:
        return {"position": list(self.position_m), "target": list(self.target_m), "fov": self.fov_deg}


def side_direction(elevation_deg: float) -> np.ndarray:
    """Unit vector from the target to a camera behind the near (-y) touch line, `elevation_deg` above the pitch."""
    e = math.radians(elevation_deg)
    return np.array([0.0, -math.cos(e), math.sin(e)])


def project_ndc(view: CameraView, points_m: np.ndarray, aspect: float = FRAME_ASPECT) -> np.ndarray:
    """(n, 3) world points [m] -> (n, 3): x, y in normalised device coordinates (the frame is [-1, 1]^2, x right,
    y up, as three.js) and depth along the view [m] (negative: behind the camera)."""
    eye, target = np.asarray(view.position_m, float), np.asarray(view.target_m, float)
    forward = (target - eye) / np.linalg.norm(target - eye)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    d = np.asarray(points_m, float) - eye
    depth = d @ forward
    tan_half = math.tan(math.radians(view.fov_deg) / 2)
    return np.stack([(d @ right) / (depth * tan_half * aspect), (d @ up) / (depth * tan_half), depth], -1)


def box_corners(half_extent_m: Sequence[float]) -> np.ndarray:
    """The 8 corners of [-hx, hx] x [-hy, hy] x [0, hz] [m]."""
    hx, hy, hz = half_extent_m
    return np.array([[x, y, z] for x in (-hx, hx) for y in (-hy, hy) for z in (0.0, hz)])


def _fits(view: CameraView, corners: np.ndarray, aspect: float, margin: float) -> bool:
    p = project_ndc(view, corners, aspect)
    return bool(np.all(p[:, 2] > 0) and np.all(np.abs(p[:, :2]) <= 1.0 - margin))


def broadcast_view(half_extent_m: Sequence[float], aspect: float = FRAME_ASPECT, fov_deg: float = BROADCAST_FOV_DEG,
                   elevation_deg: float = BROADCAST_ELEVATION_DEG, margin: float = FRAME_MARGIN) -> CameraView:
    """The closest side view of the centre spot in which the box [-hx, hx] x [-hy, hy] x [0, hz] fits the frame."""
    corners, direction = box_corners(half_extent_m), side_direction(elevation_deg)
    near, far = _CLOSEST_M, _FARTHEST_M
    for _ in range(60):  # bisection on the distance: fitting is monotone in it
        mid = 0.5 * (near + far)
        near, far = (near, mid) if _fits(CameraView(tuple(mid * direction), (0.0, 0.0, 0.0), fov_deg), corners,
                                        aspect, margin) else (mid, far)
    return CameraView(tuple(float(c) for c in far * direction), (0.0, 0.0, 0.0), fov_deg)


def follow_offset_m(distance_m: float = FOLLOW_DISTANCE_M, elevation_deg: float = FOLLOW_ELEVATION_DEG) -> np.ndarray:
    """Where the ball camera starts, relative to the ball [m] (the viewer may orbit it; the offset is then kept)."""
    return distance_m * side_direction(elevation_deg)


def framed_half_extent_m(model: mujoco.MjModel, geoms: Sequence[int]) -> tuple[float, float, float]:
    """What the broadcast view keeps in frame, from the drawn geoms in the model's initial pose, infinite planes left
    out (lines, goals, boards, the robots where they start): the |x| and |y| they reach, and the height of the
    tallest thing, a goal's top or a robot's head above its soles [m] (a robot may start below the floor)."""
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    reach = np.zeros(2)
    top: dict[int, float] = {0: 0.0}  # per kinematic tree (0: fixed to the world, standing on the floor) [m]
    bottom: dict[int, float] = {0: 0.0}
    for g in geoms:
        if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_PLANE and not np.all(model.geom_size[g][:2] > 0):
            continue
        rot = data.geom_xmat[g].reshape(3, 3)
        centre = data.geom_xpos[g] + rot @ model.geom_aabb[g][:3]  # the box about the geom, turned to the world
        half = np.abs(rot) @ model.geom_aabb[g][3:]
        reach = np.maximum(reach, np.abs(centre[:2]) + half[:2])
        tree = int(model.body_rootid[model.geom_bodyid[g]])
        top[tree] = max(top.get(tree, -np.inf), centre[2] + half[2])
        bottom[tree] = min(bottom.get(tree, np.inf), centre[2] - half[2])
    return float(reach[0]), float(reach[1]), float(max(top[t] - bottom[t] for t in top))

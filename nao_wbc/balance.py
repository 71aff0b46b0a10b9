"""The balance monitor: torso tilt, the measured centre of pressure against the support polygon, falls.

The centre of pressure (CoP) is measured from MuJoCo's contact forces between the robot and the floor.
The support polygon is the convex hull of the soles of the feet that carry load. The margin is the
CoP's signed distance to the polygon's edge (positive inside): a robot that starts to tip over an
edge has its CoP on that edge, margin 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from .body import SimulatedNao
from .nao_v5 import FOOT_LENGTH_M, FOOT_WIDTH_M

FALL_TILT_RAD = 0.8  # beyond ~45 degrees a NAO does not come back by itself
FALL_TORSO_HEIGHT_M = 0.20  # the torso stands at ~0.31 m when walking
LOADED_FOOT_N = 2.0  # a foot carrying less is not part of the support polygon


@dataclass(frozen=True)
class BalanceState:
    tilt_rad: float
    cop_xy_m: np.ndarray | None  # None when nothing touches the floor
    support_polygon: np.ndarray  # (k, 2) counter-clockwise hull of the loaded soles' corners
    cop_margin_m: float  # signed distance of the CoP inside the polygon (-inf if no support)
    normal_force_n: float
    fallen: bool


def sole_corners_world(nao: SimulatedNao, side: str) -> np.ndarray:
    """The four corners (x, y) of a sole in the world [m]."""
    gid = nao.foot_geoms[side]
    R = nao.data.geom_xmat[gid].reshape(3, 3)
    c = nao.data.geom_xpos[gid]
    hx, hy = FOOT_LENGTH_M / 2, FOOT_WIDTH_M / 2
    local = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
    return np.array([(c + R @ np.array([x, y, 0.0]))[:2] for x, y in local])


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise convex hull of 2-D points (Andrew's monotone chain)."""
    pts = sorted({(float(x), float(y)) for x, y in points})
    if len(pts) <= 2:
        return np.array(pts)

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower, upper = [], []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def signed_distance_inside(point: np.ndarray, polygon: np.ndarray) -> float:
    """Distance from a point to the nearest edge of a convex CCW polygon, positive inside [m]."""
    if len(polygon) < 3:
        return -np.inf
    d = np.inf
    for a, b in zip(polygon, np.roll(polygon, -1, axis=0), strict=True):
        edge = b - a
        normal_in = np.array([-edge[1], edge[0]]) / np.linalg.norm(edge)
        d = min(d, float((point - a) @ normal_in))
    return d


def foot_contact_forces(nao: SimulatedNao) -> tuple[dict[str, float], np.ndarray | None, float]:
    """Normal force per foot [N], the CoP of all the robot's floor contacts, and the total normal force."""
    m, d = nao.model, nao.data
    per_foot = {"L": 0.0, "R": 0.0}
    foot_of = {g: s for s, g in nao.foot_geoms.items()}
    wrench = np.zeros(6)
    moment = np.zeros(2)
    total = 0.0
    for i in range(d.ncon):
        c = d.contact[i]
        g1, g2 = int(c.geom1), int(c.geom2)
        mine = g1 in nao.geom_ids or g2 in nao.geom_ids
        other = g2 if g1 in nao.geom_ids else g1
        if not mine or m.geom_bodyid[other] != 0:  # only contacts with the world body (the floor)
            continue
        mujoco.mj_contactForce(m, d, i, wrench)
        fn = float(wrench[0])
        if fn <= 0:
            continue
        total += fn
        moment += fn * np.asarray(c.pos[:2])
        own = g1 if g1 in nao.geom_ids else g2
        if own in foot_of:
            per_foot[foot_of[own]] += fn
    cop = moment / total if total > 0 else None
    return per_foot, cop, total


def measure_balance(nao: SimulatedNao) -> BalanceState:
    """Tilt, CoP, support polygon and whether the robot is down, from the current MuJoCo state."""
    per_foot, cop, total = foot_contact_forces(nao)
    corners = [sole_corners_world(nao, s) for s, f in per_foot.items() if f > LOADED_FOOT_N]
    polygon = convex_hull(np.vstack(corners)) if corners else np.zeros((0, 2))
    margin = signed_distance_inside(cop, polygon) if cop is not None else -np.inf
    tilt = nao.tilt_rad()
    fallen = tilt > FALL_TILT_RAD or nao.torso_height_m() < FALL_TORSO_HEIGHT_M
    return BalanceState(tilt, cop, polygon, margin, total, fallen)


def com_over_feet_margin(nao: SimulatedNao) -> float:
    """Signed distance [m] of the CoM's ground projection inside the hull of both soles."""
    polygon = convex_hull(np.vstack([sole_corners_world(nao, s) for s in "LR"]))
    return signed_distance_inside(nao.com()[:2], polygon)


"""The meshcat scene of a MuJoCo match: a node per body in the kinematic tree, geoms coloured by team, body poses.

Each body's node sits under its parent's, so a body turned by hinges only (every NAO link) needs a rotation per
frame and no position; a free body (a robot's torso, the ball) needs both; a body with no joint needs nothing.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import meshcat.geometry as mg
import mujoco
import numpy as np

from .camera import CameraView, broadcast_view, framed_half_extent_m
from .shapes import geom_shape, pose_matrix

HOME_BLUE = 0x1F4FD8  # the paper's snapshots: home team blue
AWAY_RED = 0xD8261F  # ... away team red
BALL_ORANGE = 0xFF7F00
FIELD_GREEN = 0x2E8B3C  # a plane left at MuJoCo's default grey is drawn as turf
MUJOCO_DEFAULT_RGBA = (0.5, 0.5, 0.5, 1.0)
DRAWN_GEOM_GROUPS = (0, 1, 2)  # what MuJoCo's own viewer shows; groups 3+ hold collision-only copies by convention
SCENE_ROOT = "/meshcat/match"
CAMERA_PATH = "/Cameras/default/rotated/<object>"  # meshcat's camera, in a frame turned to three.js's y-up
ROTATING_JOINTS = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_BALL))

Colour = int | Sequence[float]


def hex_colour(colour: Colour) -> int:
    """0xRRGGBB from an int or an (r, g, b[, a]) sequence in 0..1."""
    if isinstance(colour, int | np.integer):
        if not 0 <= colour <= 0xFFFFFF:
            raise ValueError(f"colour {colour:#x} is not 0xRRGGBB")
        return int(colour)
    rgb = np.clip(np.asarray(colour, dtype=float)[:3], 0.0, 1.0)
    if rgb.shape != (3,):
        raise ValueError(f"colour {colour!r} is neither 0xRRGGBB nor (r, g, b) in 0..1")
    r, g, b = (int(round(255 * c)) for c in rgb)
    return (r << 16) | (g << 8) | b


def team_colour_map(home_prefixes: Sequence[str], away_prefixes: Sequence[str], home: Colour = HOME_BLUE,
                    away: Colour = AWAY_RED) -> dict[str, int]:
    """Body-name prefix -> colour for two teams, e.g. team_colour_map(["r0/", "r1/"], ["r2/", "r3/"])."""
    out = {p: hex_colour(home) for p in home_prefixes}
    out.update({p: hex_colour(away) for p in away_prefixes})
    return out


def body_name(model: mujoco.MjModel, body_id: int) -> str:
    return mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, body_id) or f"body{body_id}"


def body_motion(model: mujoco.MjModel, body_id: int) -> str:
    """'static' (fixed to its parent), 'rotating' (hinges or ball joints about its origin) or 'free'."""
    n, first = model.body_jntnum[body_id], model.body_jntadr[body_id]
    if model.body_mocapid[body_id] >= 0:
        return "free"
    if n == 0:
        return "static"
    joints = range(first, first + n)
    if all(int(model.jnt_type[j]) in ROTATING_JOINTS and not np.any(model.jnt_pos[j]) for j in joints):
        return "rotating"
    return "free"


def quat_conj(q: np.ndarray) -> np.ndarray:
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product of (..., 4) MuJoCo (w, x, y, z) quaternions."""
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack([aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw], -1)


class FrameClock:
    """Which calls are frames: `fps` per simulated second, counted from the first call's time."""

    def __init__(self, fps: float) -> None:
        if not (math.isfinite(fps) and fps > 0):
            raise ValueError(f"fps must be a positive number of frames per second, got {fps!r}")
        self.fps = float(fps)
        self.t0_s: float | None = None
        self.last_frame = -1

    def elapsed_s(self, time_s: float) -> float:
        if self.t0_s is None:
            self.t0_s = float(time_s)
        return float(time_s) - self.t0_s

    def due(self, time_s: float) -> int | None:
        """The frame number if a frame is due at `time_s` [s] (and count it as taken), else None."""
        frame = math.floor(self.elapsed_s(time_s) * self.fps + 1e-6)
        if frame <= self.last_frame:
            return None
        self.last_frame = frame
        return frame


class GeomPalette:
    """The colour of each geom: team prefix of its body, else the ball's, else turf for grey planes, else its rgba."""

    def __init__(self, team_colours: Mapping[str, Colour] | None = None, ball_colour: Colour = BALL_ORANGE,
                 ball_prefix: str = "ball", field_colour: Colour = FIELD_GREEN) -> None:
        self.team_colours = {p: hex_colour(c) for p, c in (team_colours or {}).items()}
        self.ball_colour, self.ball_prefix = hex_colour(ball_colour), ball_prefix
        self.field_colour = hex_colour(field_colour)

    def colour(self, model: mujoco.MjModel, geom_id: int) -> tuple[int, float]:
        """(0xRRGGBB, opacity) of a geom."""
        name = body_name(model, model.geom_bodyid[geom_id])
        rgba = self._model_rgba(model, geom_id)
        for prefix, colour in self.team_colours.items():
            if name.startswith(prefix):
                return colour, 1.0
        if name.startswith(self.ball_prefix):
            return self.ball_colour, 1.0
        if model.geom_type[geom_id] == mujoco.mjtGeom.mjGEOM_PLANE and np.allclose(rgba, MUJOCO_DEFAULT_RGBA):
            return self.field_colour, 1.0
        return hex_colour(rgba), float(rgba[3])

    @staticmethod
    def _model_rgba(model: mujoco.MjModel, geom_id: int) -> np.ndarray:
        mat = model.geom_matid[geom_id]
        if mat >= 0 and np.allclose(model.geom_rgba[geom_id], MUJOCO_DEFAULT_RGBA):
            return model.mat_rgba[mat]
        return model.geom_rgba[geom_id]


def drawn_geoms(model: mujoco.MjModel, groups: Sequence[int] = DRAWN_GEOM_GROUPS) -> list[int]:
    """Geoms to draw: in a visible group and not fully transparent."""
    return [g for g in range(model.ngeom) if model.geom_group[g] in groups and model.geom_rgba[g][3] > 0]


class MatchScene:
    """The scene graph of one MuJoCo model, and the per-frame poses that animate it."""

    def __init__(self, model: mujoco.MjModel, palette: GeomPalette | None = None,
                 groups: Sequence[int] = DRAWN_GEOM_GROUPS) -> None:
        self.model = model
        self.palette = palette or GeomPalette()
        self.geoms = drawn_geoms(model, groups)
        self.paths = self._body_paths()
        motion = [body_motion(model, b) for b in range(model.nbody)]
        self.animated = np.array([b for b in range(1, model.nbody) if motion[b] != "static"], dtype=int)
        self.free = np.array([b for b in self.animated if motion[b] == "free"], dtype=int)
        self.broadcast: CameraView = broadcast_view(framed_half_extent_m(model, self.geoms))
        balls = [b for b in self.free if body_name(model, b).startswith(self.palette.ball_prefix)]
        self.ball_path: str | None = self.paths[balls[0]] if balls else None  # what the ball camera follows

    def _body_paths(self) -> list[str]:
        paths = [f"{SCENE_ROOT}/world"]
        for b in range(1, self.model.nbody):
            parent = self.model.body_parentid[b]
            base = SCENE_ROOT if parent == 0 else paths[parent]
            paths.append(f"{base}/{body_name(self.model, b).replace('/', ':')}")
        return paths

    def draw(self, vis, camera: bool = True) -> None:
        """Send the static scene to a meshcat Visualizer: geoms once, fixed poses, the broadcast camera (unless a
        page script aims it); hide grid and axes. Meshcat's orbit target is the origin, the broadcast target."""
        for b in range(1, self.model.nbody):
            vis[self.paths[b]].set_transform(pose_matrix(self.model.body_pos[b], self.model.body_quat[b]))
        for g in self.geoms:
            self._draw_geom(vis, g)
        vis["/Grid"].set_property("visible", False)
        vis["/Axes"].set_property("visible", False)
        if not camera:
            return
        x, y, z = self.broadcast.position_m
        vis[CAMERA_PATH].set_property("position", [x, z, -y])  # the camera node is y-up
        vis[CAMERA_PATH].set_property("fov", self.broadcast.fov_deg)  # three.js updates the projection each render

    def _draw_geom(self, vis, geom_id: int) -> None:
        shape = geom_shape(self.model, geom_id)
        if shape is None:
            return
        geometry, pose = shape
        colour, opacity = self.palette.colour(self.model, geom_id)
        node = vis[f"{self.paths[self.model.geom_bodyid[geom_id]]}/g{geom_id}"]
        node.set_object(geometry, mg.MeshPhongMaterial(color=colour, opacity=opacity))
        node.set_transform(pose)

    def poses(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """Each animated body's rotation in its parent's frame, three.js (x, y, z, w) order, and each free body's
        position there [m], from data.xquat, data.xpos and data.xmat (after mj_forward or mj_step)."""
        parent = self.model.body_parentid
        b = self.animated
        q = quat_mul(quat_conj(data.xquat[parent[b]]), data.xquat[b])
        f = self.free
        rot_parent = data.xmat[parent[f]].reshape(-1, 3, 3)
        pos = np.einsum("nji,nj->ni", rot_parent, data.xpos[f] - data.xpos[parent[f]])
        return q[:, [1, 2, 3, 0]].astype(np.float32), pos.astype(np.float32)

    def body_matrices(self, data: mujoco.MjData) -> np.ndarray:
        """(animated bodies, 4, 4): each animated body's pose in its parent's frame, for set_transform."""
        quats, positions = self.poses(data)
        out = np.tile(np.eye(4), (len(self.animated), 1, 1))
        rot = np.zeros(9)
        for i, q in enumerate(quats.astype(float)):
            mujoco.mju_quat2Mat(rot, q[[3, 0, 1, 2]])
            out[i, :3, :3] = rot.reshape(3, 3)
        out[:, :3, 3] = self.model.body_pos[self.animated]
        out[np.isin(self.animated, self.free), :3, 3] = positions
        return out

"""Record a MuJoCo match as a meshcat animation and save it as one standalone, offline HTML page.

Size: the scene (geoms, colours) is sent once; each frame stores, per body, only what its joints can change
(rotation for hinge-driven links, position too for free bodies) as float32, key times as uint16 frame numbers,
and runs of frames where a body does not move keep only their ends. 8 NAOs and a ball at 25 fps: see
bench/recording_size.py.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import meshcat
import mujoco
import numpy as np
import umsgpack
from meshcat.animation import Animation, AnimationClip
from meshcat.path import Path as MeshcatPath

from .camera import FOLLOW_FOV_DEG, FOLLOW_LAG_S, FRAME_ASPECT, follow_offset_m
from .page import OfflineWindow, camera_bar, caption_overlay
from .scene import BALL_ORANGE, DRAWN_GEOM_GROUPS, Colour, FrameClock, GeomPalette, MatchScene

DEFAULT_FPS = 25.0  # frames per simulated second in the recording
STILL_QUAT_TOL = 1e-6  # a body whose rotation changes less than this between frames is still [quaternion units]
STILL_POS_TOL_M = 1e-5  # ... and whose position changes less than this [m]
_EXT_UINT16, _EXT_UINT32, _EXT_FLOAT32 = 0x14, 0x16, 0x17  # msgpack-lite typed-array codes, as meshcat's viewer reads


class UnwritablePathError(ValueError):
    """The recording cannot be written where asked."""


def check_writable(path: str | os.PathLike) -> Path:
    """The path, if a file can be written there (tried, and left as it was), else UnwritablePathError saying why."""
    p = Path(path).expanduser()
    if p.is_dir():
        raise UnwritablePathError(f"cannot write the recording to {p}: it is a folder (name a file, e.g. {p}/a.html)")
    if not p.parent.is_dir():
        raise UnwritablePathError(f"cannot write the recording to {p}: folder {p.parent} does not exist")
    existed = p.exists()
    try:
        with open(p, "ab"):
            pass
    except OSError as e:
        raise UnwritablePathError(f"cannot write the recording to {p}: {e.strerror or e}") from e
    if not existed:
        p.unlink(missing_ok=True)
    return p


def moving_keys(values: np.ndarray, tol: float) -> np.ndarray:
    """Which frames of a (frames, k) track to keep: all but the inside of runs where the value stays put."""
    keep = np.ones(len(values), dtype=bool)
    if len(values) > 2:
        same_as_prev = np.all(np.abs(np.diff(values, axis=0)) <= tol, axis=1)
        keep[1:-1] = ~(same_as_prev[:-1] & same_as_prev[1:])
    return keep


class FrameTrack:
    """One three.js keyframe track as typed arrays (meshcat's AnimationTrack lowers keys one by one, 9x larger)."""

    __slots__ = ["name", "jstype", "frames", "values"]

    def __init__(self, name: str, jstype: str, frames: np.ndarray, values: np.ndarray) -> None:
        self.name, self.jstype, self.frames, self.values = name, jstype, frames, values

    def lower(self) -> dict:
        times = self.frames.astype(np.uint16 if self.frames[-1] < 2**16 else np.uint32)
        code = _EXT_UINT16 if times.dtype == np.uint16 else _EXT_UINT32
        return {"name": "." + self.name, "type": self.jstype, "times": umsgpack.Ext(code, times.tobytes()),
                "values": umsgpack.Ext(_EXT_FLOAT32, np.ascontiguousarray(self.values, np.float32).tobytes())}


def _track(name: str, jstype: str, frames: np.ndarray, values: np.ndarray, tol: float) -> FrameTrack:
    keep = moving_keys(values, tol)
    return FrameTrack(name, jstype, frames[keep], values[keep])


class MatchRecorder:
    """Frames of a match, from any MjModel/MjData, saved as one offline HTML page (meshcat viewer + animation).

    team_colours maps a body-name prefix to a colour (0xRRGGBB or (r, g, b) in 0..1), e.g.
    `team_colour_map(["r0/", "r1/", "r2/", "r3/"], ["r4/", "r5/", "r6/", "r7/"])`. Call `add_frame` as often as
    you like (every control tick is fine): it keeps `fps` frames per simulated second. `html_path`, if given, is
    checked now, before any simulation, and is where `save_html()` writes by default.
    """

    def __init__(self, model: mujoco.MjModel, team_colours: Mapping[str, Colour] | None = None,
                 fps: float = DEFAULT_FPS, *, html_path: str | os.PathLike | None = None,
                 ball_colour: Colour = BALL_ORANGE, title: str = "nao-soccer match",
                 groups: Sequence[int] = DRAWN_GEOM_GROUPS) -> None:
        self.clock = FrameClock(fps)
        self.html_path = check_writable(html_path) if html_path is not None else None
        self.fps, self.title = self.clock.fps, title
        self.scene = MatchScene(model, GeomPalette(team_colours, ball_colour), groups)
        self.frames: list[int] = []
        self._quats: list[np.ndarray] = []
        self._positions: list[np.ndarray] = []
        self.captions: list[tuple[float, str]] = []  # (time since the first frame [s], text), when the text changes

    @property
    def n_frames(self) -> int:
        return len(self.frames)

    @property
    def duration_s(self) -> float:
        return self.frames[-1] / self.fps if self.frames else 0.0

    def add_frame(self, data: mujoco.MjData, time_s: float, caption: str | None = None) -> bool:
        """Record the bodies' poses at match time `time_s` [s] if a frame is due; True if one was recorded.
        `caption` (score, clock) is kept from this time on, whether or not a frame was due."""
        elapsed_s = self.clock.elapsed_s(time_s)
        if caption is not None and (not self.captions or self.captions[-1][1] != caption):
            self.captions.append((max(elapsed_s, 0.0), caption))
        frame = self.clock.due(time_s)
        if frame is None:
            return False
        quats, positions = self.scene.poses(data)
        self.frames.append(frame)
        self._quats.append(quats)
        self._positions.append(positions)
        return True

    def animation(self) -> Animation:
        """The recorded frames as a meshcat Animation (one clip per moving body)."""
        if not self.frames:
            raise ValueError("no frames recorded: call add_frame(data, time_s) during the match")
        frames = np.asarray(self.frames)
        quats, positions = np.stack(self._quats, 1), np.stack(self._positions, 1)  # (bodies, frames, k)
        free_row = {b: i for i, b in enumerate(self.scene.free)}
        clips = {}
        for i, b in enumerate(self.scene.animated):
            tracks = {"quaternion": _track("quaternion", "quaternion", frames, quats[i], STILL_QUAT_TOL)}
            if b in free_row:
                tracks["position"] = _track("position", "vector3", frames, positions[free_row[b]], STILL_POS_TOL_M)
            path = MeshcatPath(tuple(p for p in self.scene.paths[b].split("/") if p))
            clips[path] = AnimationClip(tracks=tracks, fps=self.fps)
        return Animation(clips=clips, default_framerate=self.fps)

    def html(self) -> str:
        """The standalone page: viewer script, scene, animation (playing once), caption overlay and camera bar."""
        window = OfflineWindow(self.title)
        vis = meshcat.Visualizer(window=window)
        self.scene.draw(vis, camera=False)  # the page's camera bar aims it
        vis.set_animation(self.animation(), play=True, repetitions=1)
        window.overlay = caption_overlay(self.captions) + camera_bar(
            self.scene.broadcast, self.scene.ball_path, follow_offset_m(), FOLLOW_FOV_DEG, FOLLOW_LAG_S, FRAME_ASPECT)
        return vis.static_html()

    def save_html(self, path: str | os.PathLike | None = None) -> Path:
        """Write the page to `path` (default: the constructor's html_path); returns where it went."""
        if path is None and self.html_path is None:
            raise ValueError("save_html needs a path (none was given to MatchRecorder either)")
        target = check_writable(path) if path is not None else self.html_path
        target.write_text(self.html(), encoding="utf-8")
        return target

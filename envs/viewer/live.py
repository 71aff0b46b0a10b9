"""Watch a MuJoCo match live in meshcat's browser viewer (meshcat starts its own local server and prints the URL)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import meshcat
import meshcat.geometry as mg
import mujoco
import numpy as np

from .scene import BALL_ORANGE, DRAWN_GEOM_GROUPS, SCENE_ROOT, Colour, FrameClock, GeomPalette, MatchScene

LIVE_FPS = 15.0  # frames per simulated second sent live (each body is one zmq round trip, ~0.25 ms)
SCOREBOARD_PATH = f"{SCENE_ROOT}/scoreboard"
SCOREBOARD_POSITION_M = (0.0, 3.5, 1.5)  # above the far touch line, facing the default camera [m]
SCOREBOARD_SIZE_M = 3.0  # side of the square the caption is drawn on (the text fills its middle band) [m]


def scoreboard(text: str) -> mg.Mesh:
    """A see-through square carrying `text` (meshcat's canvas text texture), upright in the x-z plane."""
    texture = mg.GenericTexture({"type": "_text", "text": text, "font_size": 40, "font_face": "sans-serif"})
    material = mg.MeshBasicMaterial(map=texture, transparent=True, side=0)  # front faces only: no mirror image
    return mg.Mesh(mg.Box([SCOREBOARD_SIZE_M, 0.001, SCOREBOARD_SIZE_M]), material)


class LiveViewer:
    """The match scene in a live meshcat viewer, updated by `update(data, time_s, caption)` at up to `fps` frames
    per simulated second. Pass zmq_url to use a meshcat-server already running; otherwise one is started."""

    def __init__(self, model: mujoco.MjModel, team_colours: Mapping[str, Colour] | None = None,
                 fps: float = LIVE_FPS, *, zmq_url: str | None = None, ball_colour: Colour = BALL_ORANGE,
                 groups: Sequence[int] = DRAWN_GEOM_GROUPS, open_browser: bool = False) -> None:
        self.clock = FrameClock(fps)
        self.scene = MatchScene(model, GeomPalette(team_colours, ball_colour), groups)
        self.vis = meshcat.Visualizer(zmq_url=zmq_url)
        self.vis.delete()
        self.scene.draw(self.vis)
        self._nodes = [self.vis[self.scene.paths[b]] for b in self.scene.animated]
        self._caption: str | None = None
        print(f"live match view: {self.url}", flush=True)
        if open_browser:
            self.vis.open()

    @property
    def url(self) -> str:
        return self.vis.url()

    def update(self, data: mujoco.MjData, time_s: float, caption: str | None = None) -> bool:
        """Send the bodies' poses if a frame is due at match time `time_s` [s]; True if sent."""
        if caption is not None and caption != self._caption:
            self._caption = caption
            self._show_caption(caption)
        if self.clock.due(time_s) is None:
            return False
        for node, matrix in zip(self._nodes, self.scene.body_matrices(data), strict=True):
            node.set_transform(matrix)
        return True

    def _show_caption(self, text: str) -> None:
        node = self.vis[SCOREBOARD_PATH]
        node.set_object(scoreboard(text))
        pose = np.eye(4)
        pose[:3, 3] = SCOREBOARD_POSITION_M
        node.set_transform(pose)

    def close(self) -> None:
        """Stop the meshcat server this viewer started (if it started one)."""
        proc = getattr(self.vis.window, "server_proc", None)
        if proc is not None:
            proc.kill()
            proc.wait()

"""One standalone, offline HTML page of a meshcat scene, built without meshcat's server, plus a caption overlay
and camera controls.

`OfflineWindow` stands in for meshcat's ViewerWindow: a `meshcat.Visualizer(window=OfflineWindow())` takes the
usual calls, the window keeps the scene tree as meshcat's zmq server does, and `vis.static_html()` returns the
page the server would (viewer script inlined, every command a base64 data: URL), so no port, process or network
is needed to record. The overlay shows the caption (score, clock) for the animation's current time. The camera
bar switches between the broadcast view and a camera following the ball (buttons, or keys 1 and 2; space pauses);
meshcat's orbit controls work in both (drag to orbit, right-drag to pan, wheel to zoom).
"""

from __future__ import annotations

import html
import json
from collections.abc import Sequence
from pathlib import Path

import umsgpack
from meshcat.servers.zmqserver import VIEWER_ROOT, create_command

from .camera import CameraView

CAPTION_ELEMENT_ID = "match-caption"
CAMERA_BAR_ID = "match-cameras"
VIEW_KEYS = {"1": "broadcast", "2": "ball"}  # key -> camera view

_PAGE = """<!DOCTYPE html>
<html>
<head><meta charset=utf-8><title>{title}</title></head>
<body>
<div id="meshcat-pane"></div>
<script>
{viewer_js}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
{commands}
</script>
{overlay}
<style>
body {{margin: 0; }}
#meshcat-pane {{width: 100vw; height: 100vh; overflow: hidden; }}
</style>
<script id="embedded-json"></script>
</body>
</html>
"""

_OVERLAY = """<div id="{element_id}" style="position: absolute; left: 12px; top: 12px; padding: 6px 14px;
 background: rgba(0, 0, 0, 0.6); color: #fff; font: bold 20px sans-serif; border-radius: 4px;
 white-space: pre; pointer-events: none; display: none;"></div>
<script>
(function () {{
  var captions = {captions_json};  // [[time_s, text], ...], sorted by time
  var el = document.getElementById("{element_id}");
  function caption_at(t) {{
    var lo = 0, hi = captions.length - 1, text = captions.length ? captions[0][1] : "";
    while (lo <= hi) {{
      var mid = (lo + hi) >> 1;
      if (captions[mid][0] <= t + 1e-6) {{ text = captions[mid][1]; lo = mid + 1; }} else {{ hi = mid - 1; }}
    }}
    return text;
  }}
  function show() {{
    var text = caption_at((viewer.animator && viewer.animator.time) || 0);
    if (el.textContent !== text) {{ el.textContent = text; el.style.display = text ? "" : "none"; }}
    requestAnimationFrame(show);
  }}
  show();
}})();
</script>"""


_CAMERA_BAR = """<div id="{element_id}">
 <button data-view="broadcast" title="key 1">1 Broadcast</button>
 <button data-view="ball" title="key 2">2 Follow ball</button>
 <span>drag: orbit &middot; right-drag: pan &middot; wheel: zoom &middot; space: pause / play</span>
</div>
<style>
#{element_id} {{position: absolute; left: 12px; bottom: 12px; font: 14px sans-serif; color: #fff;
 text-shadow: 0 0 3px #000; user-select: none; }}
#{element_id} button {{font: bold 14px sans-serif; padding: 5px 12px; margin-right: 4px; border: 0;
 border-radius: 4px; background: rgba(0, 0, 0, 0.6); color: #fff; cursor: pointer; }}
#{element_id} button.active {{background: #fff; color: #000; }}
#{element_id} button:disabled {{display: none; }}
</style>
<script>
(function () {{
  var cfg = {config_json};
  var THREE = MeshCat.THREE, camera = viewer.camera;
  // Meshcat's camera and orbit target live in three.js's y-up world; the views are given in MuJoCo's (z up).
  function three(p) {{ return new THREE.Vector3(p[0], p[2], -p[1]); }}
  var ball = cfg.ball_path ? viewer.scene_tree.find(cfg.ball_path).object : null;
  var buttons = document.querySelectorAll("#{element_id} button");
  var view = null, last_ms = null;
  function ball_at() {{ var p = new THREE.Vector3(); ball.getWorldPosition(p); return p; }}
  function aim(position, target, fov) {{
    camera.position.copy(position); viewer.controls.target.copy(target); camera.fov = fov;
    viewer.controls.update(); viewer.set_dirty();
  }}
  function show(name) {{
    if (name === "ball" && !ball) return;
    view = name;
    if (name === "ball") {{
      var p = ball_at();
      aim(p.clone().add(three(cfg.follow_offset)), p, cfg.follow_fov);
    }} else {{
      var b = cfg.broadcast, target = three(b.target);
      var back = Math.max(1, cfg.aspect / camera.aspect);  // a narrower window: stand back so the width still fits
      aim(three(b.position).sub(target).multiplyScalar(back).add(target), target, b.fov);
    }}
    buttons.forEach(function (el) {{ el.classList.toggle("active", el.dataset.view === name); }});
  }}
  function chase(now_ms) {{  // the ball camera moves with the ball, keeping wherever the viewer orbited it to
    if (view === "ball" && last_ms !== null) {{
      var k = Math.min(1, (now_ms - last_ms) / 1000 / cfg.follow_lag_s);
      var step = ball_at().sub(viewer.controls.target).multiplyScalar(k);
      camera.position.add(step); viewer.controls.target.add(step);
      viewer.controls.update(); viewer.set_dirty();
    }}
    last_ms = now_ms;
    requestAnimationFrame(chase);
  }}
  buttons.forEach(function (el) {{
    el.disabled = el.dataset.view === "ball" && !ball;
    el.addEventListener("click", function () {{ show(el.dataset.view); el.blur(); }});
  }});
  document.addEventListener("keydown", function (e) {{
    if (e.target.tagName === "INPUT") return;  // typing in meshcat's control panel
    if (cfg.keys[e.key]) {{
      show(cfg.keys[e.key]);
    }} else if (e.key === " ") {{
      if (viewer.animator.playing) viewer.animator.pause(); else viewer.animator.play();
      e.preventDefault();
    }}
  }});
  window.match_cameras = {{show: show, view: function () {{ return view; }}}};
  show("broadcast");
  requestAnimationFrame(chase);
}})();
</script>"""


def _script_json(value) -> str:
    """JSON that cannot close the <script> it is written into."""
    return json.dumps(value).replace("</", "<\\/")


def camera_bar(broadcast: CameraView, ball_path: str | None, follow_offset_m: Sequence[float],
               follow_fov_deg: float, follow_lag_s: float, aspect: float) -> str:
    """The camera buttons and the script behind them: the broadcast view (framed for `aspect`, width / height) and,
    if `ball_path` names the ball's node, a camera `follow_offset_m` [m] from the ball that chases it with a lag
    of `follow_lag_s` [s]."""
    config = {"broadcast": broadcast.lower(), "aspect": aspect, "keys": VIEW_KEYS,
              "ball_path": [p for p in ball_path.split("/") if p] if ball_path else None,
              "follow_offset": [float(v) for v in follow_offset_m], "follow_fov": follow_fov_deg,
              "follow_lag_s": follow_lag_s}
    return _CAMERA_BAR.format(element_id=CAMERA_BAR_ID, config_json=_script_json(config))


def viewer_script() -> str:
    """meshcat's bundled viewer (three.js, msgpack, controls), to be inlined: the page fetches nothing."""
    return (Path(VIEWER_ROOT) / "main.min.js").read_text(encoding="utf-8")


def caption_overlay(captions: list[tuple[float, str]]) -> str:
    """The overlay element and the script that shows the caption of the animation's current time."""
    captions_json = _script_json([[round(t, 3), text] for t, text in captions])
    return _OVERLAY.format(element_id=CAPTION_ELEMENT_ID, captions_json=captions_json)


class OfflineWindow:
    """meshcat's ViewerWindow without a server: keeps the scene tree and renders it as one static page."""

    web_url = None

    def __init__(self, title: str = "MeshCat") -> None:
        self.title = title
        self.overlay = ""
        self.nodes: dict[str, dict] = {}  # path -> {"object": bytes, "properties": [bytes], "transform": bytes}
        self.animation: bytes | None = None

    def send(self, command) -> None:
        data = command.lower()
        packed = umsgpack.packb(data)
        kind = data["type"]
        if kind == "set_animation":
            self.animation = packed
            return
        path = "/" + "/".join(p for p in data["path"].split("/") if p)
        if kind == "delete":
            self.nodes = {p: n for p, n in self.nodes.items() if p != path and not p.startswith(path + "/")}
            return
        node = self.nodes.setdefault(path, {"object": None, "properties": [], "transform": None})
        if kind == "set_object":
            node["object"], node["properties"] = packed, []
        elif kind == "set_property":
            node["properties"].append(packed)
        elif kind == "set_transform":
            node["transform"] = packed
        else:
            raise ValueError(f"OfflineWindow cannot record a {kind!r} command")

    def scene_commands(self) -> list[bytes]:
        """The packed commands that rebuild the scene, in meshcat's server order, the animation last."""
        out: list[bytes] = []
        for node in self.nodes.values():
            out.extend(([node["object"]] if node["object"] else []) + node["properties"])
            out.extend([node["transform"]] if node["transform"] else [])
        return out + ([self.animation] if self.animation else [])

    def get_scene(self) -> str:
        """The standalone page (what `Visualizer.static_html()` returns)."""
        commands = "".join(create_command(c) for c in self.scene_commands())
        return _PAGE.format(title=html.escape(self.title), viewer_js=viewer_script(), commands=commands,
                            overlay=self.overlay)

"""One standalone, offline HTML page of a meshcat scene, built without meshcat's server, plus a caption overlay.

`OfflineWindow` stands in for meshcat's ViewerWindow: a `meshcat.Visualizer(window=OfflineWindow())` takes the
usual calls, the window keeps the scene tree as meshcat's zmq server does, and `vis.static_html()` returns the
page the server would (viewer script inlined, every command a base64 data: URL), so no port, process or network
is needed to record. The overlay shows the caption (score, clock) for the animation's current time.
"""

from __future__ import annotations

import html
import json
from pathlib import Path

import umsgpack
from meshcat.servers.zmqserver import VIEWER_ROOT, create_command

CAPTION_ELEMENT_ID = "match-caption"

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


def viewer_script() -> str:
    """meshcat's bundled viewer (three.js, msgpack, controls), to be inlined: the page fetches nothing."""
    return (Path(VIEWER_ROOT) / "main.min.js").read_text(encoding="utf-8")


def caption_overlay(captions: list[tuple[float, str]]) -> str:
    """The overlay element and the script that shows the caption of the animation's current time."""
    captions_json = json.dumps([[round(t, 3), text] for t, text in captions]).replace("</", "<\\/")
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

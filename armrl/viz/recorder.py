"""A Meshcat window that keeps the scene in memory, for self-contained HTML without a server.

It takes the commands a ``meshcat.Visualizer`` sends and files them in a scene tree exactly as
meshcat's own server does; :meth:`SceneRecorder.static_html` then packs the tree and the viewer's
JavaScript into one HTML page, as the server's ``get_scene`` does. No process, socket or port is
involved.
"""

from __future__ import annotations

import base64
from pathlib import Path

import meshcat
import umsgpack
from meshcat.servers.tree import SceneTree, find_node, walk

VIEWER_JS = Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js"

PAGE = """<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>{title}</title>
<style>body {{ margin: 0; }} #meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
#armrl-caption {{ position: absolute; left: 8px; bottom: 8px; font: 13px sans-serif;
  color: #222; background: rgba(255,255,255,0.75); padding: 4px 8px; border-radius: 4px; }}
</style></head>
<body>
<div id="meshcat-pane"></div>
<div id="armrl-caption">{caption}</div>
<script>{viewer_js}</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
var armrlCommands = {commands};
armrlCommands.forEach(function (b64) {{
  var bytes = Uint8Array.from(atob(b64), function (c) {{ return c.charCodeAt(0); }});
  viewer.handle_command_bytearray(bytes);
}});
window.armrlReady = true;
</script>
</body>
</html>
"""


class SceneRecorder:
    """Stands in for ``meshcat.visualizer.ViewerWindow``: ``send`` files commands in a tree."""

    def __init__(self):
        self.tree = SceneTree()

    def send(self, command) -> None:
        """File one Meshcat command (``SetObject``, ``SetTransform``, ...) in the scene tree."""
        data = command.lower()
        path = [part for part in data["path"].split("/") if part]
        packed = umsgpack.packb(data, force_float_precision="single")  # float32: half the size
        kind = data["type"]
        if kind == "delete":
            if path:
                parent = find_node(self.tree, path[:-1])
                parent.pop(path[-1], None)
            else:
                self.tree = SceneTree()
            return
        node = find_node(self.tree, path)
        if kind == "set_object":
            node.object, node.properties = packed, []
        elif kind == "set_transform":
            node.transform = packed
        elif kind == "set_property":
            node.properties.append(packed)
        elif kind == "set_animation":
            node.animation = packed

    def static_html(self, title: str = "armrl", caption: str = "") -> str:
        """The recorded scene as one self-contained HTML page."""
        blobs = []
        for node in walk(self.tree):
            for packed in (node.object, *node.properties, node.transform, node.animation):
                if packed is not None:
                    blobs.append(base64.b64encode(packed).decode("ascii"))
        commands = "[" + ",".join(f'"{b}"' for b in blobs) + "]"
        return PAGE.format(
            title=title, caption=caption, viewer_js=VIEWER_JS.read_text(), commands=commands
        )

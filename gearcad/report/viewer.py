"""report.html's 3D view: the build's GLB files embedded (base64) with the vendored WebGL library inlined.

The page stays self-contained and offline: ``vendor/ogl.min.js`` (ogl, see
``vendor/LICENSE.ogl``; re-vendored by ``scripts/vendor_viewer.sh``) and
``viewer.js`` are inlined, the GLB bytes sit in ``<script
type="application/octet-stream">`` blocks, and nothing is fetched.
"""

from __future__ import annotations

import base64
import html
import json
from pathlib import Path
from typing import Any

__all__ = ["CSS", "viewer_section"]

_HERE = Path(__file__).parent
LIBRARY = _HERE / "vendor" / "ogl.min.js"
SCRIPT = _HERE / "viewer.js"

CSS = (".gc-stage{width:100%;max-width:1000px;border:1px solid #ccc;background:#f5f7fa}"
       ".gc-stage canvas{display:block;width:100%}.gc-bar label,.gc-parts label{margin-right:1.2em;white-space:nowrap}"
       ".gc-swatch{display:inline-block;width:.9em;height:.9em;border:1px solid #555;vertical-align:-.1em;"
       "margin:0 .2em}.gc-status.bad{color:#b00}")


def _inline(path: Path) -> str:
    # a literal "</script" would end the inline block early; the escaped form means the same inside JS strings
    return path.read_text(encoding="utf-8").replace("</script", "<\\/script")


def viewer_section(report: dict[str, Any], folder: Path) -> str:
    """The "3D view" section, or "" when the build wrote no GLB files (``gearcad profiles``) or
    ``report.viewer = "off"``.

    The models are ``glb.view``'s (``report.viewer``: decimated copies in ``glb/view/``, or the glb/ files
    themselves), or the glb/ files where report.json has no view section.
    """
    glb = report.get("glb", {})
    view = glb.get("view", {"mode": "full", "models": glb.get("models", {})})
    if view["mode"] == "off":
        return ""
    models = view["models"]
    present = {k: m for k, m in models.items() if (folder / m["file"]).is_file()}
    if not present:
        return ""
    ids = {k: f"gc-glb-{i}" for i, k in enumerate(present)}
    radios = "".join(
        f"<label><input type='radio' name='gc-model' value='{html.escape(k)}'{' checked' if i == 0 else ''}> "
        f"{html.escape(m['label'])}</label>" for i, (k, m) in enumerate(present.items()))
    blobs = "".join(
        f"<script type='application/octet-stream' id='{ids[k]}'>"
        f"{base64.b64encode((folder / m['file']).read_bytes()).decode('ascii')}</script>" for k, m in present.items())
    files = ", ".join(f"{html.escape(m['file'])} ({m['bytes']:,} bytes, {sum(m['triangles'].values()):,} triangles"
                      + (f", vertices clustered on a {m['cell_mm']:.3f} mm grid" if m.get("cell_mm") else "") + ")"
                      for m in present.values())
    return (f"<h2>3D view</h2><div id='gc-viewer' data-models='{html.escape(json.dumps(ids))}'>"
            f"<div class='gc-bar'>{radios}</div><div class='gc-stage'><canvas></canvas></div>"
            "<div class='gc-parts'></div>"
            "<p class='gc-status muted'>Loading the 3D view (needs JavaScript and WebGL)…</p></div>"
            f"<p class='muted'>Embedded files: {files}. Drawn with ogl (inlined, public domain); nothing is "
            "fetched.</p>"
            f"{blobs}<script>{_inline(LIBRARY)}</script><script>{_inline(SCRIPT)}</script>")

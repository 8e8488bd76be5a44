"""The replay's page: one HTML file with meshcat's viewer, the scene's commands and a caption.

The commands are decoded synchronously, in the order they were recorded (meshcat's own
``static_html()`` writes the animation before the objects it moves, and its ``fetch`` of data
URLs is asynchronous). The page aims the camera at the centre of everything the robot
reaches, shows the animation's time (top left) and a caption with the run's verdict and
effort. ``snapshot.html#t=2.5`` shows the pose at t = 2.5 s, paused (used by the tests).
"""

from __future__ import annotations

import base64
import contextlib
import html
import json
import os
import re
import tempfile
from pathlib import Path

import numpy as np

from ..exceptions import SnapshotError
from ..simulation.loop import SimulationResult


def _caption(result: SimulationResult, geometry: str, ghost: bool) -> str:
    """The page's caption (HTML lines): the run, its verdict, its worst error and effort."""
    err = result.max_error()
    window = f"after {result.window_start:g} s"
    if not np.isfinite(err).any():  # a run shorter than the window: the whole run
        err, window = result.max_error(window_start=-np.inf), "over the run"
    finite = np.isfinite(err)
    worst = int(np.nanargmax(np.where(finite, err, -np.inf))) if finite.any() else None
    units = result.output_units or ("rad",) * len(result.output_names)
    error = (
        "-"
        if worst is None
        else f"{err[worst]:.3g} {units[worst]} on {html.escape(result.output_names[worst])}"
    )
    parts = [
        f"<b>{html.escape(result.scenario)}</b> — law <b>{html.escape(result.law)}</b> on "
        f"{html.escape(result.robot)}",
        f"{result.t[-1] if len(result.t) else 0:.3g} s at {result.control_rate:g} Hz, "
        f"status {html.escape(result.status)}"
        + ("" if result.plant == "pinocchio" else f", plant {html.escape(result.plant)}"),
        f"verdict: <b>{html.escape(result.verdict_text())}</b>",
        f"max |e| {window}: {error}",
        *(_task_lines(result) if result.task else []),
        f"effort: {_effort(result)}",
        "robot in its own colours; black line: its tool path; red line: the reference's"
        if not result.task
        else f"robot in its own colours; black line: {html.escape(result.task['frame'])}'s "
        "path; red line: its target's",
    ]
    if ghost and not result.task:  # (a task's reference is a path: no reference pose)
        parts[-1] += "; translucent blue: the reference pose"
    parts += [
        f"geometry: {geometry}",
    ]
    return "<br>".join(parts)


def _task_lines(result: SimulationResult) -> list[str]:
    """A task run's path error (and orientation error), over the window."""
    lines = [f"path error after {result.window_start:g} s: {result.path_error():.3g} m"]
    if result.task.get("kind") == "pose":
        lines[0] += f", orientation {result.orientation_error():.3g} rad"
    return lines


_NO_LIMIT = 1e300
"""An effort limit this large is none: Pinocchio's default for a model built in code is the
largest double [u's units]."""


def _effort(result: SimulationResult) -> str:
    """The largest commanded |u| of the run, where, and against its effort limit if rated."""
    peak = result.peak_abs_u()
    if not np.isfinite(peak).any():
        return "-"
    limits = np.full(peak.size, np.inf)
    if len(result.input_limit) == peak.size:
        limits = np.asarray(result.input_limit, dtype=float)
    rated = np.isfinite(limits) & (limits > 0) & (limits < _NO_LIMIT)
    ratio = np.where(rated, peak / np.where(rated, limits, 1.0), np.nan)
    # the input nearest its limit if any is rated, else the largest |u|
    i = int(np.nanargmax(ratio)) if rated.any() else int(np.nanargmax(peak))
    units = result.input_units or (result.input_unit,) * len(result.input_names)
    text = f"peak |u| {peak[i]:.3g} {units[i]} on {html.escape(result.input_names[i])}"
    if rated[i]:
        return text + f", {ratio[i]:.2g}x its limit {limits[i]:g} {units[i]}"
    return text + " (no rated effort limits)"


_TEMPLATE = """<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>tsmc replay: {title}</title>
<style>
body {{ margin: 0; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
#caption {{ position: absolute; left: 10px; bottom: 10px; font: 13px sans-serif;
  background: rgba(255,255,255,0.8); padding: 6px 8px; border-radius: 4px; }}
#clock {{ position: absolute; left: 10px; top: 10px; font: bold 16px monospace;
  background: rgba(255,255,255,0.8); padding: 4px 8px; border-radius: 4px; }}
</style></head>
<body>
<div id="meshcat-pane"></div>
<div id="clock">t = 0.00 s</div>
<div id="caption">{caption}</div>
<script>
{viewer_js}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
function tsmcCommand(b64) {{
  var raw = atob(b64), bytes = new Uint8Array(raw.length);
  for (var i = 0; i < raw.length; i++) bytes[i] = raw.charCodeAt(i);
  viewer.handle_command_bytearray(bytes);
}}
{commands}
// The camera aimed at the centre of the motion, at the distance that frames a sphere of the
// given radius in the window's field of view (the view is in three.js axes, y up).
var tsmcView = {view};
function tsmcFrame() {{
  var camera = viewer.camera, v = tsmcView;
  var pane = document.getElementById("meshcat-pane");
  var aspect = Math.max(pane.offsetWidth, 1) / Math.max(window.innerHeight, 1);
  var half = Math.PI / 360 * camera.fov;  // half the vertical field of view [rad]
  var narrowest = Math.min(half, Math.atan(Math.tan(half) * aspect));
  var distance = v.radius / Math.sin(narrowest);
  camera.position.set(v.target[0] + distance * v.direction[0],
                      v.target[1] + distance * v.direction[1],
                      v.target[2] + distance * v.direction[2]);
  camera.far = Math.max(100, 4 * distance);
  viewer.controls.target.set(v.target[0], v.target[1], v.target[2]);
  viewer.controls.update();
  viewer.set_dirty();
}}
tsmcFrame();
window.addEventListener("resize", tsmcFrame);
// The animation's time, in the top left corner.
var tsmcDuration = {duration};
(function tsmcClock() {{
  var animator = viewer.animator, t = 0;
  if (animator && animator.actions.length)
    t = animator.actions.reduce(function (m, a) {{ return Math.max(m, a.time); }}, 0);
  document.getElementById("clock").textContent =
    "t = " + t.toFixed(2) + " s / " + tsmcDuration.toFixed(2) + " s";
  requestAnimationFrame(tsmcClock);
}})();
// "#t=2.5" in the address shows the pose at 2.5 s, paused.
(function () {{
  var match = /t=([0-9.eE+-]+)/.exec(window.location.hash);
  if (match && viewer.animator) {{
    viewer.animator.pause();
    viewer.animator.seek(parseFloat(match[1]));
  }}
}})();
</script>
</body>
</html>
"""


def _html(commands: list[bytes], caption: str, view: dict, duration: float) -> str:
    """The page: meshcat's viewer inline, then the commands, the camera and the clock."""
    import meshcat

    viewer_js = (Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js").read_text()
    lines = "\n".join(f'tsmcCommand("{base64.b64encode(c).decode()}");' for c in commands)
    title = re.sub(r"<[^>]*>", "", caption.split("<br>")[0])
    # A literal "</script>" inside the viewer's code would end the script element early.
    viewer_js = viewer_js.replace("</script>", "<\\/script>")
    return _TEMPLATE.format(
        title=title,
        caption=caption,
        viewer_js=viewer_js,
        commands=lines,
        view=json.dumps(view),
        duration=f"{duration:.6g}",
    )


def _atomic_write(path: Path, text: str) -> Path:
    """Write ``text`` to ``path`` through a temporary file, renamed: never a partial file.

    Raises:
        SnapshotError: the file cannot be written.
    """
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as exc:
        raise SnapshotError(f"cannot write {path}: {exc.strerror or exc}") from None
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes it 0600; a replay is for sharing
        os.replace(tmp, path)
    except OSError as exc:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise SnapshotError(f"cannot write {path}: {exc.strerror or exc}") from None
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    return path

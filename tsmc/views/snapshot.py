"""Animated 3D replays of simulation results, as self-contained meshcat HTML files.

The file holds the meshcat viewer's JavaScript, the robot's geometry and the whole
animation inline: it opens in a browser with no server and no network. The robot is drawn
moving along the simulated trajectory, with the reference as a translucent ghost (when the
geometry is small enough to include twice) and the tool paths of both as traces.

How it is built, and why not with meshcat's own export:

* Pinocchio's ``MeshcatVisualizer`` turns the URDF's geometry into meshcat objects, but its
  viewer is a :class:`meshcat.Visualizer`, which normally spawns a zmq/web server process.
  ``meshcat.Visualizer(window=...)`` accepts any object with a ``send`` method: tsmc passes
  :class:`_SceneRecorder`, which records every command in order instead. No server, no
  subprocess, no port, nothing to clean up.
* meshcat's ``static_html()`` writes the ``set_animation`` command before the scene's objects
  (it walks the scene tree from the root, where the animation is stored), so the animation in
  that file never moves anything. tsmc writes the commands in the order they were issued,
  the animation last, and decodes them synchronously (meshcat's ``fetch`` of data URLs is
  asynchronous).

* STL meshes whose facet normals are zero (the UR5's collision meshes) render black under
  three.js's lights: tsmc embeds them with the normals computed from the facets.
* meshcat's camera looks at the world origin from a fixed place: the page aims it at the
  centre of everything the robot reaches, from the distance that frames it in the window
  (its orbit controls then turn about that centre).

The page shows the animation's time (top left) and a caption with the run's verdict and
effort. Open ``snapshot.html#t=2.5`` to show the pose at t = 2.5 s, paused (used by the tests).
"""

from __future__ import annotations

import base64
import contextlib
import html
import io
import json
import os
import re
import tempfile
import warnings
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..exceptions import SnapshotError, TsmcError
from ..robots.robot import Robot, load_robot
from ..simulation.loop import SimulationResult

__all__ = ["GEOMETRY_CHOICES", "SnapshotError", "geometry_size", "write_snapshot"]

GEOMETRY_CHOICES = ("auto", "visual", "collision", "skeleton")
"""What to draw: ``auto`` is the visual meshes if they are small enough (see
:data:`AUTO_VISUAL_LIMIT`), else the collision meshes; ``skeleton`` draws joints and links as
spheres and segments (always available, also for a robot without URDF geometry)."""

AUTO_VISUAL_LIMIT = 4_000_000
"""Largest total size of the visual mesh files that ``geometry="auto"`` embeds [bytes]."""

GHOST_LIMIT = 4_000_000
"""Largest geometry size for which the reference is drawn as a ghost robot [bytes]."""

_ROBOT_COLOR = None  # the URDF's own colours
_GHOST_COLOR = np.array([0.25, 0.55, 1.0, 0.3])
_ACTUAL_TRACE = 0x111111
_REFERENCE_TRACE = 0xD62728


class _SceneRecorder:
    """A meshcat "window" that records the packed commands in order instead of sending them."""

    def __init__(self) -> None:
        self.commands: list[bytes] = []

    def send(self, command) -> None:
        import umsgpack  # meshcat's own packer

        self.commands.append(umsgpack.packb(command.lower()))


def _geometry_models(robot: Robot, kind: str):
    if robot.urdf is None:
        return None
    geometry_type = pin.GeometryType.VISUAL if kind == "visual" else pin.GeometryType.COLLISION
    with _quiet():
        return pin.buildGeomFromUrdfString(
            robot.model, robot.urdf, geometry_type, package_dirs=list(robot.package_dirs)
        )


def geometry_size(robot: Robot, kind: str) -> int:
    """Total size of the mesh files a geometry kind would embed [bytes] (0 for primitives)."""
    model = _geometry_models(robot, kind)
    if model is None:
        return 0
    paths = {g.meshPath for g in model.geometryObjects if g.meshPath and os.path.isfile(g.meshPath)}
    return sum(os.path.getsize(p) for p in paths)


def write_snapshot(
    result: SimulationResult,
    path: str | os.PathLike,
    *,
    robot: Robot | None = None,
    geometry: str = "auto",
    fps: float = 30.0,
    ghost: bool | None = None,
) -> Path:
    """Write an animated, self-contained HTML replay of ``result``.

    Args:
        result: the run to replay.
        path: the HTML file to write (written to a temporary file first, then renamed, so a
            failure never leaves a partial file).
        robot: the robot that was simulated; default: reloaded from ``result.urdf`` or
            ``result.robot_source``.
        geometry: one of :data:`GEOMETRY_CHOICES`.
        fps: frames per second of the animation (the trajectory is resampled).
        ghost: draw the reference as a translucent robot; default: if the geometry is small.

    Returns:
        The path written.

    Raises:
        SnapshotError: unknown ``geometry``, no robot, or the file cannot be written.
    """
    with warnings.catch_warnings():  # meshcat 0.3.2 imports a deprecated pyzmq module
        warnings.simplefilter("ignore", DeprecationWarning)
        import meshcat
        import meshcat.geometry as mg
        from meshcat.animation import Animation
        from pinocchio.visualize import MeshcatVisualizer

    class _Visualizer(MeshcatVisualizer):
        """Pinocchio's meshcat loader, with STL meshes embedded with their normals."""

        def loadMeshFromFile(self, geometry_object):
            if Path(geometry_object.meshPath).suffix.lower() == ".stl":
                return _stl_geometry(geometry_object.meshPath)
            return super().loadMeshFromFile(geometry_object)

    if geometry not in GEOMETRY_CHOICES:
        raise SnapshotError(
            f"geometry: expected one of {', '.join(GEOMETRY_CHOICES)}, got {geometry!r}"
        )
    if robot is None:
        robot = _robot_of(result)
    model = robot.model
    if geometry == "auto":
        geometry = "visual" if geometry_size(robot, "visual") <= AUTO_VISUAL_LIMIT else "collision"
    geom_model = None if geometry == "skeleton" else _geometry_models(robot, geometry)
    if geom_model is not None and geom_model.ngeoms == 0:
        geom_model = None
    if geom_model is None:
        geometry = "skeleton"  # no URDF geometry: say what is actually drawn
    if ghost is None:
        ghost = geom_model is None or geometry_size(robot, geometry) <= GHOST_LIMIT

    recorder = _SceneRecorder()
    viewer = meshcat.Visualizer(window=recorder)
    data = model.createData()
    actors = [("robot", _ROBOT_COLOR, result.q)]
    if ghost:
        actors.append(("reference", _GHOST_COLOR, _ghost_configurations(result, model)))
    drawers = []
    for name, color, _ in actors:
        if geom_model is None:
            drawers.append(_Skeleton(model, viewer[name], color))
        else:
            viz = _Visualizer(model, None, geom_model.copy())
            viz.initViewer(viewer=viewer)
            with _quiet():
                viz.loadViewerModel(rootNodeName=name, visual_color=color)
            drawers.append(_Meshes(viz))

    frame = _tool_frame(model)
    traces = {}
    for name, q_all in (("actual", result.q), ("reference", result.qd)):
        points = np.empty((len(q_all), 3))
        for i, q in enumerate(q_all):
            pin.framesForwardKinematics(model, data, q)
            points[i] = data.oMf[frame].translation
        traces[name] = points
    for name, color in (("actual", _ACTUAL_TRACE), ("reference", _REFERENCE_TRACE)):
        viewer["traces"][name].set_object(
            mg.Line(mg.PointsGeometry(traces[name].T), mg.LineBasicMaterial(color=color))
        )

    # Initial pose, then the camera, then the animation (last: it must follow the objects).
    for drawer, (_, _, q_all) in zip(drawers, actors, strict=True):
        for node, T in drawer.transforms(q_all[0]):
            viewer[node].set_transform(T)
    view = _camera_view(
        np.vstack(
            [
                traces["actual"],
                traces["reference"],
                _joint_points(model, result.q),
                _joint_points(model, result.qd),
            ]
        )
    )
    animation = Animation(default_framerate=fps)
    duration = float(result.t[-1]) if len(result.t) else 0.0
    n_frames = max(1, int(duration * fps) + 1)
    indices = np.searchsorted(result.t, np.arange(n_frames) / fps).clip(0, len(result.t) - 1)
    for k, i in enumerate(indices):
        with animation.at_frame(viewer, k) as f:
            for drawer, (_, _, q_all) in zip(drawers, actors, strict=True):
                for node, T in drawer.transforms(q_all[i]):
                    f[node].set_transform(T)
    viewer.set_animation(animation, play=True, repetitions=1000)

    page = _html(recorder.commands, _caption(result, geometry, ghost), view, duration)
    return _atomic_write(Path(path), page)


def _ghost_configurations(result: SimulationResult, model: pin.Model) -> np.ndarray:
    """The reference as a pose: q_d, or the actual q with only the tracked outputs set to it.

    (For an underactuated robot the other joints have no reference.)
    """
    outputs = result.output_q_indices or None
    if not outputs or len(outputs) == model.nv:
        return result.qd
    ghost = result.q.copy()
    for j in outputs:
        if j is not None:
            ghost[:, j] = result.qd[:, j]
    return ghost


class _Meshes:
    """The URDF geometry of one robot, through Pinocchio's meshcat loader."""

    def __init__(self, viz) -> None:
        self.viz = viz
        self.nodes = [
            viz.getViewerNodeName(g, pin.GeometryType.VISUAL)
            for g in viz.visual_model.geometryObjects
        ]

    def transforms(self, q: np.ndarray):
        viz = self.viz
        pin.forwardKinematics(viz.model, viz.data, q)
        pin.updateGeometryPlacements(viz.model, viz.data, viz.visual_model, viz.visual_data)
        for node, g, M in zip(
            self.nodes, viz.visual_model.geometryObjects, viz.visual_data.oMg, strict=True
        ):
            yield node, M.homogeneous @ np.diag([*np.asarray(g.meshScale).ravel(), 1.0])


class _Skeleton:
    """Joints as spheres and links as bars: a drawing for any model, with or without URDF."""

    def __init__(self, model: pin.Model, node, color) -> None:
        import meshcat.geometry as mg

        self.model = model
        self.data = model.createData()
        rgba = np.array([0.95, 0.5, 0.1, 1.0]) if color is None else np.asarray(color)
        hex_color = int(rgba[0] * 255) << 16 | int(rgba[1] * 255) << 8 | int(rgba[2] * 255)
        material = mg.MeshLambertMaterial(
            color=hex_color, opacity=float(rgba[3]), transparent=bool(rgba[3] < 1)
        )
        self.root = node.path.lower()
        for j in range(model.njoints):
            node[f"joint{j}"].set_object(mg.Sphere(0.04), material)
        for j in range(1, model.njoints):
            node[f"link{j}"].set_object(mg.Cylinder(1.0, 0.02), material)

    def transforms(self, q: np.ndarray):
        pin.forwardKinematics(self.model, self.data, q)
        for j in range(self.model.njoints):
            yield f"{self.root}/joint{j}", self.data.oMi[j].homogeneous
        for j in range(1, self.model.njoints):
            a = self.data.oMi[self.model.parents[j]].translation
            b = self.data.oMi[j].translation
            yield f"{self.root}/link{j}", _segment(a, b)


def _segment(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Transform of a unit-length meshcat cylinder (along y) onto the segment a-b."""
    axis = b - a
    length = float(np.linalg.norm(axis))
    T = np.eye(4)
    T[:3, 3] = (a + b) / 2
    if length < 1e-9:
        T[:3, :3] *= 1e-6
        return T
    y = axis / length
    helper = np.array([1.0, 0.0, 0.0]) if abs(y[0]) < 0.9 else np.array([0.0, 0.0, 1.0])
    x = np.cross(y, helper)
    x /= np.linalg.norm(x)
    z = np.cross(x, y)
    T[:3, :3] = np.column_stack([x, y * length, z])
    return T


def _tool_frame(model: pin.Model) -> int:
    """The frame traced: ``tool`` if the model has one, else the last body frame."""
    if model.existFrame("tool"):
        return model.getFrameId("tool")
    bodies = [i for i, f in enumerate(model.frames) if f.type == pin.FrameType.BODY]
    return bodies[-1] if bodies else len(model.frames) - 1


def _joint_points(model: pin.Model, q_all: np.ndarray) -> np.ndarray:
    """Every joint's position at every sample, (N * njoints, 3) [m]."""
    data = model.createData()
    points = np.empty((len(q_all), model.njoints, 3))
    for i, q in enumerate(q_all):
        pin.forwardKinematics(model, data, q)
        for j in range(model.njoints):
            # assigned, not kept: Pinocchio's translation is a view into data, which the
            # next forwardKinematics overwrites
            points[i, j] = data.oMi[j].translation
    return points.reshape(-1, 3)


def _camera_view(points: np.ndarray) -> dict:
    """Where the page's camera looks and from where: it frames every point given.

    The target is the centre of the points' bounding box; ``radius`` is the largest distance
    of a point from it, plus a margin for the links' thickness [m]; ``direction`` is from the
    target to the camera: from the front (-y), a little to the right and above. The page sets
    the distance from the window's field of view. Both are in three.js axes, y up: the
    camera's parent frame (meshcat turns its scene, z up, by -90° about x):
    [x, y, z]_three = [x, z, -y]_world.
    """
    points = points[np.all(np.isfinite(points), axis=1)]
    if len(points) == 0:
        points = np.zeros((1, 3))
    target = (points.min(axis=0) + points.max(axis=0)) / 2
    radius = float(np.max(np.linalg.norm(points - target, axis=1)))
    radius = max(1.15 * radius + 0.05, 0.2)
    direction = np.array([0.35, -1.0, 0.45])
    direction /= np.linalg.norm(direction)

    def three(v):
        return [float(v[0]), float(v[2]), float(-v[1])]

    return {"target": three(target), "radius": radius, "direction": three(direction)}


def _caption(result: SimulationResult, geometry: str, ghost: bool) -> str:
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
        f"effort: {_effort(result)}",
        "robot in its URDF colours; black line: its tool path; red line: the reference's"
        + ("; translucent blue: the reference pose" if ghost else ""),
        f"geometry: {geometry}",
    ]
    return "<br>".join(parts)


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


def _robot_of(result: SimulationResult) -> Robot:
    source = result.urdf or result.robot_source or result.robot
    for prefix in ("tsmc:", "example-robot-data:"):
        if isinstance(source, str) and source.startswith(prefix):
            source = source.removeprefix(prefix)
    try:
        return load_robot(source)
    except TsmcError as exc:
        raise SnapshotError(
            f"cannot reload the robot of this result ({source!r}): {exc}; pass robot= "
            "(tsmc snapshot --robot NAME|URDF)"
        ) from None


def _stl_geometry(path: str):
    """An STL mesh for meshcat, with every zero facet normal computed from its vertices.

    three.js lights a facet by its normal: a file that leaves them zero (the UR5's
    collision meshes do) renders as a black silhouette. ASCII files are converted to binary.
    """
    import umsgpack
    from meshcat.geometry import MeshGeometry, threejs_type

    data = _stl_with_normals(Path(path).read_bytes())
    _, extcode = threejs_type(np.uint8)
    return MeshGeometry(umsgpack.Ext(extcode, data), "stl")


_STL_FACET = np.dtype([("normal", "<f4", 3), ("vertices", "<f4", (3, 3)), ("attribute", "<u2")])


def _stl_with_normals(data: bytes) -> bytes:
    """Binary STL of ``data`` (binary or ASCII STL) with zero facet normals computed."""
    count = int.from_bytes(data[80:84], "little") if len(data) >= 84 else -1
    if count >= 0 and len(data) == 84 + 50 * count:
        header = data[:84]
        facets = np.frombuffer(data, dtype=_STL_FACET, count=count, offset=84).copy()
    else:
        numbers = re.findall(rb"vertex\s+(\S+)\s+(\S+)\s+(\S+)", data)
        try:
            vertices = np.array(numbers, dtype=float).reshape(-1, 3, 3)
        except ValueError:  # not an STL we can read: three.js's loader decides
            return data
        header = b"tsmc: from ASCII STL".ljust(80, b" ") + len(vertices).to_bytes(4, "little")
        facets = np.zeros(len(vertices), dtype=_STL_FACET)
        facets["vertices"] = vertices
    v = facets["vertices"].astype(float)
    normals = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    length = np.linalg.norm(normals, axis=1)
    missing = (np.linalg.norm(facets["normal"], axis=1) < 1e-6) & (length > 0)
    facets["normal"][missing] = normals[missing] / length[missing, None]
    return header + facets.tobytes()


@contextlib.contextmanager
def _quiet():
    """Silence the loaders' chatter (warnings and prints about meshes and textures)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with contextlib.redirect_stdout(io.StringIO()):
            yield

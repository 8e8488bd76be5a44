"""The replay's meshcat scene: the robot and its ghost, the tool paths, the camera, the motion.

meshcat's ``Visualizer(window=...)`` accepts any object with a ``send`` method: the scene is
built on a :class:`_SceneRecorder`, which records every command in order instead of sending
it to a server. No server, no subprocess, no port, nothing to clean up. meshcat is imported
on first use.
"""

from __future__ import annotations

import contextlib
import io
import warnings
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from ..simulation.loop import SimulationResult
from .stl import _stl_geometry

if TYPE_CHECKING:
    import meshcat
    from pinocchio.visualize import MeshcatVisualizer

_ROBOT_COLOR = None  # the URDF's own colours
_GHOST_COLOR = np.array([0.25, 0.55, 1.0, 0.3])
_ACTUAL_TRACE = 0x111111
_REFERENCE_TRACE = 0xD62728

_Pose = tuple[str, np.ndarray]
"""A meshcat node's path and its 4 × 4 homogeneous transform."""


@contextlib.contextmanager
def _quiet() -> Iterator[None]:
    """Silence the loaders' chatter (warnings and prints about meshes and textures)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with contextlib.redirect_stdout(io.StringIO()):
            yield


class _SceneRecorder:
    """A meshcat "window" that records the packed commands in order instead of sending them."""

    def __init__(self) -> None:
        self.commands: list[bytes] = []

    def send(self, command: Any) -> None:
        """Record ``command`` as meshcat would send it (packed with msgpack)."""
        import umsgpack  # meshcat's own packer

        self.commands.append(umsgpack.packb(command.lower()))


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

    def __init__(self, viz: MeshcatVisualizer) -> None:
        self.viz = viz
        self.nodes = [
            viz.getViewerNodeName(g, pin.GeometryType.VISUAL)
            for g in viz.visual_model.geometryObjects
        ]

    def transforms(self, q: np.ndarray) -> Iterator[_Pose]:
        """Each geometry's node and placement (its mesh scale included) at configuration q."""
        viz = self.viz
        pin.forwardKinematics(viz.model, viz.data, q)
        pin.updateGeometryPlacements(viz.model, viz.data, viz.visual_model, viz.visual_data)
        for node, g, M in zip(
            self.nodes, viz.visual_model.geometryObjects, viz.visual_data.oMg, strict=True
        ):
            yield node, M.homogeneous @ np.diag([*np.asarray(g.meshScale).ravel(), 1.0])


class _Skeleton:
    """Joints as spheres and links as bars: a drawing for any model, with or without URDF."""

    def __init__(
        self, model: pin.Model, node: meshcat.Visualizer, color: np.ndarray | None
    ) -> None:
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

    def transforms(self, q: np.ndarray) -> Iterator[_Pose]:
        """Each joint's sphere and each link's bar placement at configuration q."""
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


def _mesh_loader() -> type[MeshcatVisualizer]:
    """Pinocchio's meshcat loader, with STL meshes embedded with their normals."""
    from pinocchio.visualize import MeshcatVisualizer

    class _Visualizer(MeshcatVisualizer):
        """Pinocchio's meshcat loader, with STL meshes embedded with their normals."""

        def loadMeshFromFile(self, geometry_object: pin.GeometryObject) -> Any:
            if Path(geometry_object.meshPath).suffix.lower() == ".stl":
                return _stl_geometry(geometry_object.meshPath)
            return super().loadMeshFromFile(geometry_object)

    return _Visualizer


def _drawer(
    viewer: meshcat.Visualizer,
    name: str,
    color: np.ndarray | None,
    model: pin.Model,
    geom_model: pin.GeometryModel | None,
    loader: type[MeshcatVisualizer],
) -> _Meshes | _Skeleton:
    """One robot drawn under node ``name``: its URDF geometry, or a skeleton if it has none.

    ``loader`` is the visualizer class that loads the geometry (see :func:`_mesh_loader`).
    """
    if geom_model is None:
        return _Skeleton(model, viewer[name], color)
    viz = loader(model, None, geom_model.copy())
    viz.initViewer(viewer=viewer)
    with _quiet():
        viz.loadViewerModel(rootNodeName=name, visual_color=color)
    return _Meshes(viz)


def _tool_frame(model: pin.Model) -> int:
    """The frame traced: ``tool`` if the model has one, else the last body frame."""
    if model.existFrame("tool"):
        return model.getFrameId("tool")
    bodies = [i for i, f in enumerate(model.frames) if f.type == pin.FrameType.BODY]
    return bodies[-1] if bodies else len(model.frames) - 1


def _tool_paths(model: pin.Model, result: SimulationResult) -> dict[str, np.ndarray]:
    """The tool frame's positions along the run, ``actual`` and ``reference``, (N, 3) [m].

    A task-space run traces its task's frame, and its target (the first three numbers of each
    target row: the position) as the reference.
    """
    data = model.createData()
    frame = model.getFrameId(result.task["frame"]) if result.task else _tool_frame(model)

    def path(q_all: np.ndarray) -> np.ndarray:
        points = np.empty((len(q_all), 3))
        for i, q in enumerate(q_all):
            pin.framesForwardKinematics(model, data, q)
            points[i] = data.oMf[frame].translation
        return points

    reference = np.array(result.qd[:, :3]) if result.task else path(result.qd)
    return {"actual": path(result.q), "reference": reference}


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

    def three(v: np.ndarray) -> list[float]:
        return [float(v[0]), float(v[2]), float(-v[1])]

    return {"target": three(target), "radius": radius, "direction": three(direction)}


def _animate(
    viewer: meshcat.Visualizer,
    drawers: Sequence[_Meshes | _Skeleton],
    motions: Sequence[np.ndarray],
    t: np.ndarray,
    fps: float,
) -> float:
    """Set the animation: each drawer along its motion (q per sample at times t); its length.

    The trajectory is resampled at ``fps`` frames per second; the animation plays at once.
    """
    with warnings.catch_warnings():  # (as meshcat itself: see _record_scene)
        warnings.simplefilter("ignore", DeprecationWarning)
        from meshcat.animation import Animation

    animation = Animation(default_framerate=fps)
    duration = float(t[-1]) if len(t) else 0.0
    n_frames = max(1, int(duration * fps) + 1)
    indices = np.searchsorted(t, np.arange(n_frames) / fps).clip(0, len(t) - 1)
    for k, i in enumerate(indices):
        with animation.at_frame(viewer, k) as f:
            for drawer, q_all in zip(drawers, motions, strict=True):
                for node, T in drawer.transforms(q_all[i]):
                    f[node].set_transform(T)
    viewer.set_animation(animation, play=True, repetitions=1000)
    return duration


def _record_scene(
    result: SimulationResult,
    model: pin.Model,
    geom_model: pin.GeometryModel | None,
    ghost: bool,
    fps: float,
) -> tuple[list[bytes], dict, float]:
    """The replay's meshcat commands in order, the camera's view and the animation's length.

    The robot (and, with ``ghost``, the reference as a translucent robot), the tool paths of
    both, the initial pose, then the animation: last, as it must follow the objects it moves.
    """
    with warnings.catch_warnings():  # meshcat 0.3.2 imports a deprecated pyzmq module
        warnings.simplefilter("ignore", DeprecationWarning)
        import meshcat
        import meshcat.geometry as mg

        loader = _mesh_loader()
    recorder = _SceneRecorder()
    viewer = meshcat.Visualizer(window=recorder)
    actors = [("robot", _ROBOT_COLOR, result.q)]
    if ghost and not result.task:  # (a task's reference is a path: traced, not a robot)
        actors.append(("reference", _GHOST_COLOR, _ghost_configurations(result, model)))
    drawers = [_drawer(viewer, name, color, model, geom_model, loader) for name, color, _ in actors]
    motions = [q_all for _, _, q_all in actors]
    traces = _tool_paths(model, result)
    for name, color in (("actual", _ACTUAL_TRACE), ("reference", _REFERENCE_TRACE)):
        viewer["traces"][name].set_object(
            mg.Line(mg.PointsGeometry(traces[name].T), mg.LineBasicMaterial(color=color))
        )
    for drawer, q_all in zip(drawers, motions, strict=True):  # the initial pose
        for node, T in drawer.transforms(q_all[0]):
            viewer[node].set_transform(T)
    view = _camera_view(
        np.vstack(
            [
                traces["actual"],
                traces["reference"],
                _joint_points(model, result.q),
                *([] if result.task else [_joint_points(model, result.qd)]),
            ]
        )
    )
    duration = _animate(viewer, drawers, motions, result.t, fps)
    return recorder.commands, view, duration

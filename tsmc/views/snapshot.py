"""Animated 3D replays of simulation results, as self-contained meshcat HTML files.

The file holds the meshcat viewer's JavaScript, the robot's geometry and the whole
animation inline: it opens in a browser with no server and no network. The robot is drawn
moving along the simulated trajectory, with the reference as a translucent ghost (when the
geometry is small enough to include twice) and the tool paths of both as traces.

How it is built, and why not with meshcat's own export:

* Pinocchio's ``MeshcatVisualizer`` turns the URDF's geometry into meshcat objects, but its
  viewer is a :class:`meshcat.Visualizer`, which normally spawns a zmq/web server process.
  ``meshcat.Visualizer(window=...)`` accepts any object with a ``send`` method: tsmc passes
  one that records every command in order instead (:mod:`tsmc.views.scene`). No server, no
  subprocess, no port, nothing to clean up.
* meshcat's ``static_html()`` writes the ``set_animation`` command before the scene's objects
  (it walks the scene tree from the root, where the animation is stored), so the animation in
  that file never moves anything. tsmc writes the commands in the order they were issued,
  the animation last, and decodes them synchronously (meshcat's ``fetch`` of data URLs is
  asynchronous): :mod:`tsmc.views.replay_page`.

* STL meshes whose facet normals are zero (the UR5's collision meshes) render black under
  three.js's lights: tsmc embeds them with the normals computed from the facets
  (:mod:`tsmc.views.stl`).
* meshcat's camera looks at the world origin from a fixed place: the page aims it at the
  centre of everything the robot reaches, from the distance that frames it in the window
  (its orbit controls then turn about that centre).

The page shows the animation's time (top left) and a caption with the run's verdict and
effort. Open ``snapshot.html#t=2.5`` to show the pose at t = 2.5 s, paused (used by the tests).
"""

from __future__ import annotations

import os
import re
from collections.abc import Sequence
from pathlib import Path

import pinocchio as pin

from ..exceptions import SnapshotError, TsmcError, TsmcWarning, warn
from ..robots.robot import Robot, load_robot
from ..simulation.loop import SimulationResult
from .replay_page import _atomic_write, _caption, _html
from .scene import _quiet, _record_scene

__all__ = ["GEOMETRY_CHOICES", "SnapshotError", "geometry_size", "write_snapshot"]

GEOMETRY_CHOICES = ("auto", "visual", "collision", "skeleton")
"""What to draw: ``auto`` is the visual meshes if they are small enough (see
:data:`AUTO_VISUAL_LIMIT`), else the collision meshes; ``skeleton`` draws joints and links as
spheres and segments (always available, also for a robot without URDF geometry)."""

AUTO_VISUAL_LIMIT = 4_000_000
"""Largest total size of the visual mesh files that ``geometry="auto"`` embeds [bytes]."""

GHOST_LIMIT = 4_000_000
"""Largest geometry size for which the reference is drawn as a ghost robot [bytes]."""


def _geometry_models(robot: Robot, kind: str) -> pin.GeometryModel | None:
    """The robot's geometry of a kind (``visual`` or ``collision``), from its URDF or MJCF.

    None for a robot with neither (a ``pin.Model``).

    Raises:
        SnapshotError: a mesh cannot be found in ``robot.package_dirs`` or cannot be read.
    """
    if robot.urdf is None and robot.mjcf is None:
        return None
    geometry_type = pin.GeometryType.VISUAL if kind == "visual" else pin.GeometryType.COLLISION
    try:
        with _quiet():
            if robot.urdf is None:
                return pin.buildGeomFromMJCF(robot.model, robot.mjcf, geometry_type)
            return pin.buildGeomFromUrdfString(
                robot.model, robot.urdf, geometry_type, package_dirs=list(robot.package_dirs)
            )
    except (ValueError, RuntimeError) as exc:  # Pinocchio's and coal's mesh loaders
        raise SnapshotError(f"{robot.name}'s {kind} {_mesh_failure(exc)}") from None


def _mesh_failure(exc: Exception) -> str:
    """Pinocchio's (or coal's, several lines long) reason for a mesh it cannot load, one line.

    Worded to follow "<robot>'s visual ": "mesh ... was not found: ...".
    """
    text = str(exc)
    missing = re.search(r"Mesh (\S+) could not be found", text)
    if missing:
        uri = missing.group(1)
        relative = uri.split("://", 1)[-1]
        return (
            f"mesh {uri} was not found: no package folder holds {relative} (searched: those "
            "given, the URDF's ancestors, ROS_PACKAGE_PATH, example-robot-data's)"
        )
    unreadable = re.search(r"Could not load resource (.+)", text)
    if unreadable:
        return f"mesh {unreadable.group(1).strip()} cannot be read"
    return "geometry: " + "; ".join(line.strip() for line in text.splitlines() if line.strip())


def geometry_size(robot: Robot, kind: str) -> int:
    """Total size of the mesh files a geometry kind would embed [bytes] (0 for primitives).

    Raises:
        SnapshotError: a mesh cannot be found or read.
    """
    model = _geometry_models(robot, kind)
    if model is None:
        return 0
    paths = {g.meshPath for g in model.geometryObjects if g.meshPath and os.path.isfile(g.meshPath)}
    return sum(os.path.getsize(p) for p in paths)


def _drawn_geometry(robot: Robot, geometry: str) -> tuple[str, pin.GeometryModel | None]:
    """What is actually drawn for a choice of :data:`GEOMETRY_CHOICES`, and its geometry.

    ``auto`` is ``visual`` or ``collision`` by the size of the visual meshes (``collision``
    if the visual ones cannot be loaded); a robot without URDF geometry (None) is drawn as a
    ``skeleton``, and so is one whose meshes cannot be loaded, with a :class:`TsmcWarning`
    naming the mesh (the replay is still worth having).
    """
    failure: SnapshotError | None = None  # why the geometry asked for is not drawn
    try:
        if geometry == "auto":
            try:
                small = geometry_size(robot, "visual") <= AUTO_VISUAL_LIMIT
            except SnapshotError as exc:  # the visual meshes cannot be loaded: the collision ones
                failure, small = exc, False
            geometry = "visual" if small else "collision"
        geom_model = None if geometry == "skeleton" else _geometry_models(robot, geometry)
    except SnapshotError as exc:
        failure, geom_model = failure or exc, None
    if geom_model is not None and geom_model.ngeoms == 0:
        geom_model = None
    if geom_model is None:
        geometry = "skeleton"  # no URDF geometry: say what is actually drawn
    if failure is not None:
        hint = (
            "; add the folder holding it with --package-dir DIR (or load_robot(..., "
            "package_dirs=[DIR]))"
            if "was not found" in str(failure)
            else ""
        )
        drawn = "as a skeleton" if geom_model is None else f"with the {geometry} geometry"
        warn(f"replay drawn {drawn}: {failure}{hint}", TsmcWarning)
    return geometry, geom_model


def write_snapshot(
    result: SimulationResult,
    path: str | os.PathLike,
    *,
    robot: Robot | None = None,
    geometry: str = "auto",
    fps: float = 30.0,
    ghost: bool | None = None,
    package_dirs: Sequence[str | os.PathLike] = (),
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
        package_dirs: with ``robot=None``, folders where the reloaded robot's ``package://``
            meshes resolve first (see :func:`tsmc.load_robot`); a robot given was loaded with
            its own.

    Returns:
        The path written. A geometry whose meshes cannot be found or read is drawn as a
        ``skeleton`` instead, with a :class:`~tsmc.exceptions.TsmcWarning` naming the mesh.

    Raises:
        SnapshotError: unknown ``geometry``, no robot, ``package_dirs`` with a robot, or the
            file cannot be written.
    """
    if geometry not in GEOMETRY_CHOICES:
        raise SnapshotError(
            f"geometry: expected one of {', '.join(GEOMETRY_CHOICES)}, got {geometry!r}"
        )
    if robot is not None and package_dirs:
        raise SnapshotError(
            "package_dirs: expected none with robot= (give them to "
            "load_robot(..., package_dirs=...) when loading the robot)"
        )
    if robot is None:
        robot = _robot_of(result, package_dirs)
    geometry, geom_model = _drawn_geometry(robot, geometry)
    if ghost is None:
        ghost = geom_model is None or geometry_size(robot, geometry) <= GHOST_LIMIT
    commands, view, duration = _record_scene(result, robot.model, geom_model, ghost, fps)
    page = _html(commands, _caption(result, geometry, ghost), view, duration)
    return _atomic_write(Path(path), page)


def _robot_of(result: SimulationResult, package_dirs: Sequence[str | os.PathLike]) -> Robot:
    """The robot of a result, reloaded from the URDF or the name it records.

    ``package_dirs`` go before the defaults where its meshes resolve.

    Raises:
        SnapshotError: it cannot be reloaded (its file has moved, say).
    """
    source = result.urdf or result.robot_source or result.robot
    for prefix in ("tsmc:", "example-robot-data:"):
        if isinstance(source, str) and source.startswith(prefix):
            source = source.removeprefix(prefix)
    try:
        return load_robot(
            source, package_dirs=package_dirs, locked=getattr(result, "locked", None) or None
        )
    except TsmcError as exc:
        raise SnapshotError(
            f"cannot reload the robot of this result ({source!r}): {exc}; pass robot= "
            "(tsmc snapshot --robot NAME|URDF)"
        ) from None

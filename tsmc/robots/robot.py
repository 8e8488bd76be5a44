"""Loading a robot: one entry point for URDF and MJCF files, URDF strings, names and models.

:func:`load_robot` turns any of the sources a user has at hand into a :class:`Robot`: a thin,
immutable holder of the Pinocchio ``model`` plus the per-joint facts that a controller and a
simulator need (viscous and Coulomb friction, effort limits, armature) and the URDF it came
from (for drawing it later).

Every URDF goes through the same checks before Pinocchio sees it, so that a bad file gets a
:class:`~tsmc.exceptions.URDFError` saying what is wrong and where, instead of Pinocchio's
bare ``ValueError: ... does not contain a valid URDF model`` (whose reason Pinocchio prints
on the C-level stderr; tsmc captures it and puts it in the exception).
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import math
import os
import sys
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ..exceptions import (
    FloatingBaseError,
    InvalidInputError,
    InvalidModelError,
    MJCFError,
    RobotNotFoundError,
    SingularInertiaError,
    TsmcWarning,
    URDFError,
    URDFFileNotFoundError,
    URDFWarning,
    warn,
)
from .locked import lock_joints
from .mjcf import is_mjcf, load_mjcf

if TYPE_CHECKING:
    from example_robot_data.robots_loader import RobotLoader

__all__ = [
    "REFERENCE_ROBOTS",
    "SINGULAR_INERTIA_RTOL",
    "Robot",
    "available_robots",
    "check_inertia",
    "load_robot",
]

REFERENCE_ROBOTS: dict[str, str] = {
    "mobayen2021_3dof": "Example 1 of the paper: planar 3-link arm with motors, vertical plane",
    "mobayen2021_pendulum": "Example 2 of the paper: rotary (Furuta) inverted pendulum, eq. 42",
}
"""The paper's robots shipped in ``urdf/`` (installed as ``tsmc.urdf``), with a description."""

SINGULAR_INERTIA_RTOL = 1e-10
"""M(q) counts as singular when its smallest eigenvalue is at most this times its largest.

Relative, so that a small robot is judged like a large one. The arms, hands and mobile
manipulators of example-robot-data span down to 1.3e-7 (tiago_pro; finger joints of 1e-6 kg m²
beside a torso of 20 kg m²); a matrix singular in exact arithmetic comes out of ``pin.crba``
and ``eigh`` at 0 (a link without inertia at the end of a chain) to about 1e-17 (one between
two coaxial joints). 1e-10 sits three decades below the most disparate real model and six
above rounding: past it, solving M q̈ = τ in double precision keeps fewer than six digits,
and the model is almost always a URDF whose link inertia is missing or a placeholder.
"""

# A link this much lighter than the robot's heaviest is named as a likely cause (a missing or
# placeholder <inertial>); a real arm's lightest links are 1e-3 to 1e-4 of its heaviest.
_LIGHT = 1e-6

# example-robot-data loaders that add a free-flyer although the robot is a fixed-base arm.
_ERD_ARMS_DESPITE_FREE_FLYER = frozenset({"so100", "so101"})
# example-robot-data's "ur3" loader points at the UR5 file; the UR3 file is next to it.
_ERD_URDF_OVERRIDES = {"ur3": "ur3_robot.urdf"}
_FLOATING_JOINT_TYPES = {"floating", "planar"}
_FLOATING_PIN_JOINTS = {"JointModelFreeFlyer", "JointModelPlanar"}
_LIMITED_JOINT_TYPES = {"revolute", "prismatic"}
# Joints whose configuration space is a vector space: q ⊖ qd is q - qd for them.
_EUCLIDEAN_JOINTS = frozenset(
    {
        "JointModelRX",
        "JointModelRY",
        "JointModelRZ",
        "JointModelRevoluteUnaligned",
        "JointModelPX",
        "JointModelPY",
        "JointModelPZ",
        "JointModelPrismaticUnaligned",
        "JointModelTranslation",
    }
)


@dataclass(frozen=True, eq=False)
class Robot:
    """A fixed-base robot model, as :func:`load_robot` returns it.

    The Pinocchio ``model`` is shared, not copied: treat it as read-only. Each user of the
    model (a controller, a simulator) makes its own ``data`` with :meth:`data`.

    Attributes:
        name: The robot's name (the URDF's ``<robot name>``, or the name it was loaded by).
        model: The Pinocchio model.
        source: Where it came from: a file path, ``"<URDF string>"``,
            ``"tsmc:<name>"``, ``"example-robot-data:<name>"`` or ``"<pin.Model>"``.
        urdf: The URDF text, if the robot came from a URDF (used to load its geometry).
        package_dirs: Folders where ``package://`` mesh paths resolve, in the order they are
            searched: those given to :func:`load_robot`, then its defaults.
        mimic_joints: Joints the URDF declares as ``<mimic>``, mapped to
            ``(mimicked joint, multiplier, offset)``. They are loaded as independent joints
            (Pinocchio's default), so that forward dynamics (``pin.aba``) works on the model.
        mjcf: The MJCF file the robot was loaded from (absolute path), else None: its MuJoCo
            plant by default (:mod:`tsmc.robots.mjcf`).
        locked: The joints locked out of the model, by name, and the value each is held at
            [rad or m] (:mod:`tsmc.robots.locked`); empty if none.
    """

    name: str
    model: pin.Model
    source: str
    urdf: str | None = field(default=None, repr=False)
    package_dirs: tuple[str, ...] = ()
    mimic_joints: dict[str, tuple[str, float, float]] = field(default_factory=dict)
    mjcf: str | None = None
    locked: dict[str, float] = field(default_factory=dict)

    @property
    def nq(self) -> int:
        """Dimension of the configuration vector q."""
        return self.model.nq

    @property
    def nv(self) -> int:
        """Dimension of the velocity vector q̇ (differs from nq with continuous joints)."""
        return self.model.nv

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Names of the model's joints, in configuration order (the universe excluded)."""
        return tuple(self.model.names[1:])

    @property
    def damping(self) -> np.ndarray:
        """Viscous friction per degree of freedom, from URDF ``<dynamics damping>`` [N m s/rad]."""
        return np.array(self.model.damping, dtype=float)

    @property
    def friction(self) -> np.ndarray:
        """Coulomb friction per degree of freedom, from URDF ``<dynamics friction>`` [N m]."""
        return np.array(self.model.friction, dtype=float)

    @property
    def effort_limit(self) -> np.ndarray:
        """Effort limit per degree of freedom, from URDF ``<limit effort>`` [N m] or [N]."""
        return np.array(self.model.effortLimit, dtype=float)

    @property
    def velocity_limit(self) -> np.ndarray:
        """Velocity limit per degree of freedom, from URDF ``<limit velocity>`` [rad/s]."""
        return np.array(self.model.velocityLimit, dtype=float)

    @property
    def armature(self) -> np.ndarray:
        """Armature (reflected rotor inertia) per degree of freedom [kg m²].

        URDF has no armature tag: this is zero unless ``load_robot(..., armature=...)`` set it.
        """
        return np.array(self.model.armature, dtype=float)

    @property
    def lower_limits(self) -> np.ndarray:
        """Lower position limits, per configuration coordinate (nq,) [rad] or [m]."""
        return np.array(self.model.lowerPositionLimit, dtype=float)

    @property
    def upper_limits(self) -> np.ndarray:
        """Upper position limits, per configuration coordinate (nq,) [rad] or [m]."""
        return np.array(self.model.upperPositionLimit, dtype=float)

    @property
    def is_euclidean(self) -> bool:
        r"""Whether every joint's configuration space is a vector space.

        Then :math:`q \ominus q_d = q - q_d` and :math:`q \oplus v = q + v`; a continuous
        joint (nq = 2, nv = 1) makes it False, and ``pin.difference``/``pin.integrate`` are
        needed.
        """
        model = self.model
        return all(
            model.joints[j].shortname() in _EUCLIDEAN_JOINTS for j in range(1, model.njoints)
        )

    def data(self) -> pin.Data:
        """A new Pinocchio ``data`` for this model."""
        return self.model.createData()

    def to_urdf(self, name: str | None = None) -> str:
        """The URDF text of this model: an MJCF robot for the tools that read URDFs only.

        Joints, inertias, ranges, effort limits, damping and Coulomb friction as the model has
        them (:func:`tsmc.robots.urdf_export.urdf_of`); ``load_robot(robot.to_urdf(),
        armature=robot.armature)`` is the same model (URDF has no armature).
        """
        from .urdf_export import urdf_of

        return urdf_of(self, name)

    def neutral(self) -> np.ndarray:
        """The neutral configuration (zero angles; (1, 0) for continuous joints)."""
        return pin.neutral(self.model)

    def random_configuration(self, rng: np.random.Generator | None = None) -> np.ndarray:
        """A configuration drawn uniformly inside the joint limits.

        Unbounded or very wide ranges are drawn from [-π, π] (or the part of it inside the
        limits), since a uniform draw over an infinite range is not defined.

        Args:
            rng: The random generator (seed it for reproducible tests). Default: a fresh one.
        """
        rng = np.random.default_rng() if rng is None else rng
        q = self.neutral()
        for j in range(1, self.model.njoints):
            joint = self.model.joints[j]
            i, n = joint.idx_q, joint.nq
            if joint.nq == 2 and joint.nv == 1:  # continuous joint: (cos θ, sin θ)
                theta = rng.uniform(-math.pi, math.pi)
                q[i : i + 2] = (math.cos(theta), math.sin(theta))
                continue
            lo = np.maximum(self.model.lowerPositionLimit[i : i + n], -math.pi)
            hi = np.minimum(self.model.upperPositionLimit[i : i + n], math.pi)
            hi = np.maximum(hi, lo)
            q[i : i + n] = rng.uniform(lo, hi)
        return q

    def __str__(self) -> str:
        """One line: name, dimensions, and each joint with its range."""
        joints = []
        for j in range(1, self.model.njoints):
            joint = self.model.joints[j]
            name = self.model.names[j]
            if joint.nq == 2 and joint.nv == 1:
                joints.append(f"{name} (continuous)")
            elif joint.nq == 1:
                lo = self.model.lowerPositionLimit[joint.idx_q]
                hi = self.model.upperPositionLimit[joint.idx_q]
                joints.append(f"{name} [{lo:.3g}, {hi:.3g}]")
            else:
                joints.append(f"{name} ({joint.shortname()})")
        text = f"Robot {self.name!r}: nq={self.nq}, nv={self.nv}, joints: {', '.join(joints)}"
        if self.mimic_joints:
            text += f", mimic loaded as independent: {', '.join(self.mimic_joints)}"
        if self.locked:
            text += ", locked: " + ", ".join(f"{k} at {v:g}" for k, v in self.locked.items())
        return text


def reference_urdf_dir() -> Path:
    """The folder of the shipped reference URDFs.

    Installed, they are the package data ``tsmc.urdf``; in a source checkout (``tsmc``
    imported from the repository, e.g. ``python -m tsmc`` run at its root) they are the
    repository's ``urdf/`` folder next to the package.
    """
    try:
        return Path(str(resources.files("tsmc.urdf")))
    except ModuleNotFoundError:
        return Path(__file__).resolve().parents[2] / "urdf"  # tsmc/robots/ → the checkout


def available_robots() -> dict[str, str]:
    """Every robot name :func:`load_robot` accepts, mapped to where it comes from.

    The shipped reference robots first, then example-robot-data's fixed-base robots (the
    entries whose loader adds no free-flyer, plus the so100/so101 arms).
    """
    names = {name: f"tsmc: {text}" for name, text in REFERENCE_ROBOTS.items()}
    for name in sorted(_erd_loaders()):
        loader = _erd_loaders()[name]
        if _erd_is_fixed_base(name, loader) and getattr(loader, "urdf_filename", ""):
            names[name] = f"example-robot-data: {_erd_urdf_filename(name, loader)}"
    return names


def load_robot(
    source: str | os.PathLike | pin.Model | Robot,
    *,
    package_dirs: str | os.PathLike | Iterable[str | os.PathLike] | None = None,
    armature: float | np.ndarray | None = None,
    mimic: bool = False,
    allow_singular: bool = False,
    locked: Iterable[str] | Mapping[str, float | None] | None = None,
) -> Robot:
    """Load a fixed-base robot from whatever describes it.

    Args:
        source: One of: a path to a URDF or an MJCF file (MuJoCo's XML, whose root is
            ``<mujoco>``: :mod:`tsmc.robots.mjcf`); a URDF XML string; the name of a shipped
            reference robot (``"mobayen2021_3dof"``, ``"mobayen2021_pendulum"``); the name of
            an example-robot-data robot (``"ur5"``, ``"panda"``, ... — see
            :func:`available_robots`); an existing ``pin.Model``; or a :class:`Robot`
            (returned as is, unless ``armature`` is given).
        package_dirs: Folders where ``package://`` mesh paths resolve, searched first; they
            extend the defaults, which follow: every ancestor folder of a URDF file (nearest
            first), each entry of ``ROS_PACKAGE_PATH``, then example-robot-data's share and
            model folders. ``package://pkg/mesh.stl`` resolves in the first folder that holds
            ``pkg/mesh.stl``: a URDF inside its package ``pkg`` finds its meshes with no help.
            One folder may be given as a string or a path. The folders are not checked
            (Pinocchio skips those that do not exist); :attr:`Robot.package_dirs` lists them.
        armature: Reflected rotor inertia per degree of freedom [kg m²] (scalar or (nv,)),
            written into the model (URDF cannot declare it). Default: leave the model's.
        mimic: Load ``<mimic>`` joints as Pinocchio mimic joints. Off by default, because
            Pinocchio's forward dynamics (``pin.aba``) does not accept mimic joints; they are
            then independent joints, listed in :attr:`Robot.mimic_joints`.
        allow_singular: Load a robot whose inertia matrix M is singular or nearly so at the
            neutral configuration (see :func:`check_inertia`), with a :class:`TsmcWarning`
            instead of a :class:`SingularInertiaError`. A fully actuated controller then runs,
            commanding no torque for the motion without inertia; neither a simulation nor an
            underactuated controller can (they need M⁻¹), and each says so.
        locked: Joints to lock out of the model (a gripper's fingers): names, each held at
            its neutral value, or ``{name: value}`` [rad or m]. The model is then the reduced
            one (:mod:`tsmc.robots.locked`), and so is tsmc's plant; :attr:`Robot.locked`
            keeps them.

    Returns:
        The robot.

    Raises:
        URDFFileNotFoundError: ``source`` looks like a file path that does not exist.
        URDFError: the URDF is not well-formed XML, not a URDF, rejected by Pinocchio (with
            Pinocchio's reason), or physically invalid (negative mass or inertia).
        MJCFError: the MJCF is not well-formed, rejected by Pinocchio (with its reason), has a
            joint tsmc cannot model (ball), or is given as a string (give its file).
        UnknownJointError: a name in ``locked`` is not a joint of the robot.
        FloatingBaseError: the robot has a floating (free-flyer or planar) base.
        RobotNotFoundError: ``source`` is a name that no shipped or example-robot-data robot
            has (the message lists the valid names).
        InvalidModelError: the model has no movable joint, or a negative mass.
        SingularInertiaError: M is singular or nearly so at the neutral configuration (links
            without mass or inertia), naming the joints and links; not with
            ``allow_singular=True``.
        TypeError: ``source`` is of another type.
    """
    robot = _load(source, package_dirs, mimic)
    if armature is not None:
        robot = _with_armature(robot, armature)
    if isinstance(locked, str):
        locked = [locked]
    elif locked is not None and not isinstance(locked, Mapping):
        locked = list(locked)  # (once: an iterator is read by the test below and by the lock)
    if locked:
        robot = lock_joints(robot, locked)
    elif armature is None and isinstance(source, Robot):
        return robot  # checked when it was loaded
    remedy = "give the links an <inertial> or add rotor inertia (load_robot(..., armature=...))"
    try:
        check_inertia(
            robot.model,
            source=robot.source,
            remedy=remedy if allow_singular else f"{remedy}, or pass allow_singular=True",
        )
    except SingularInertiaError as exc:
        if not allow_singular:
            raise
        warn(
            f"{exc}. Loaded anyway (allow_singular=True): a simulation or an underactuated "
            "controller will refuse it",
            TsmcWarning,
        )
    return robot


def check_inertia(
    model: pin.Model,
    q: np.ndarray | None = None,
    *,
    source: str = "<pin.Model>",
    where: str = "the neutral configuration",
    remedy: str = "",
    rtol: float = SINGULAR_INERTIA_RTOL,
) -> None:
    """Raise :class:`SingularInertiaError` if M(q) is singular or nearly so.

    M(q) is singular when its smallest eigenvalue is at most ``rtol`` times its largest (see
    :data:`SINGULAR_INERTIA_RTOL`). The error names the joints that the eigenvectors of those
    eigenvalues move and, of the links those joints move, the ones with (almost) no mass.

    Args:
        model: The model (its armature counts: it is part of M).
        q: The configuration (nq,); default: the neutral one.
        source: Where the model came from, for the message.
        where: How the message calls ``q``.
        remedy: What the caller can do about it, ending the message.
        rtol: The relative threshold.
    """
    q = pin.neutral(model) if q is None else q
    M = pin.crba(model, model.createData(), q)
    M = np.triu(M) + np.triu(M, 1).T
    if np.all(np.isfinite(M)):
        eigenvalues, vectors = np.linalg.eigh(M)
    else:  # not a matrix eigh can decompose: report it as singular, joint by joint
        eigenvalues, vectors = np.full(model.nv, np.nan), np.eye(model.nv)
    largest = float(eigenvalues[-1])
    weak = ~(eigenvalues > rtol * max(largest, 0.0))  # a NaN counts as singular
    if not weak.any():
        return
    weights = np.linalg.norm(vectors[:, weak], axis=1)
    dofs = np.flatnonzero(weights >= 0.5 * weights.max())
    joint_ids = sorted({_joint_of_dof(model, i) for i in dofs})
    moved = sorted({k for j in joint_ids for k in model.subtrees[j]})
    # The links to blame: those of (almost) no mass among the moved ones, else all of them.
    heaviest = max(model.inertias[k].mass for k in range(1, model.njoints))
    light = {k for k in moved if model.inertias[k].mass <= _LIGHT * heaviest}
    which = "links of (almost) no mass that they move" if light else "the links they move"
    light = light or set(moved)
    links = [
        (frame.name, model.inertias[frame.parentJoint].mass)
        for frame in model.frames
        if frame.type == pin.FrameType.BODY and frame.parentJoint in light
    ]
    joints = [model.names[j] for j in joint_ids]
    smallest = float(eigenvalues[0])
    message = (
        f"the joint-space inertia matrix M is singular at {where}: its smallest eigenvalue is "
        f"{smallest:.3g} against a largest of {largest:.3g} (tsmc needs a ratio above "
        f"{rtol:g}). The motion of joint(s) {', '.join(map(repr, joints))} has (almost) no "
        "inertia: forward dynamics is undefined there, and a torque controller commands "
        "(almost) no torque for it"
    )
    if links:
        listed = ", ".join(f"{name} ({mass:.3g} kg)" for name, mass in links)
        message += f"; {which}: {listed}"
    raise SingularInertiaError(
        source,
        f"{message}; {remedy}" if remedy else message,
        smallest=smallest,
        largest=largest,
        joints=joints,
        links=[name for name, _ in links],
    )


def _joint_of_dof(model: pin.Model, index: int) -> int:
    """The joint id whose velocity coordinates include ``index``."""
    for j in range(1, model.njoints):
        joint = model.joints[j]
        if joint.idx_v <= index < joint.idx_v + joint.nv:
            return j
    raise IndexError(index)  # pragma: no cover - every DoF belongs to a joint


def _load(
    source: str | os.PathLike | pin.Model | Robot,
    package_dirs: str | os.PathLike | Iterable[str | os.PathLike] | None,
    mimic: bool,
) -> Robot:
    if isinstance(package_dirs, (str, bytes, os.PathLike)):
        package_dirs = [package_dirs]  # one folder, not a sequence of characters
    try:
        dirs = tuple(os.fsdecode(os.path.abspath(d)) for d in package_dirs or ())  # (any cwd)
    except TypeError:
        raise InvalidInputError(
            "package_dirs", f"expected folders (paths), got {package_dirs!r}"
        ) from None
    if isinstance(source, Robot):
        return source
    if isinstance(source, pin.Model):
        return _from_model(source.copy() if hasattr(source, "copy") else pin.Model(source))
    if isinstance(source, os.PathLike):
        return _from_file(Path(source), dirs, mimic)
    if not isinstance(source, str):
        raise TypeError(
            "source: expected a URDF path, a URDF string, a robot name, a pin.Model or a "
            f"tsmc.Robot, got {type(source).__name__}"
        )
    text = source.strip()
    if text.startswith("<"):
        if is_mjcf(text):
            raise MJCFError(
                "<MJCF string>",
                "give the MJCF as a file: Pinocchio's parser reads files, and an MJCF's "
                "meshes and includes are relative to its folder",
            )
        return _from_xml(source, "<URDF string>", _package_dirs(dirs, None), mimic)
    if not text:
        raise URDFError("<URDF string>", "the source is an empty string")
    if text in REFERENCE_ROBOTS:
        path = reference_urdf_dir() / f"{text}.urdf"
        robot = _from_file(path, dirs, mimic)
        return _renamed(robot, text, f"tsmc:{text}")
    if text in _erd_loaders():
        return _from_erd(text, dirs, mimic)
    looks_like_path = any(sep in text for sep in ("/", os.sep)) or text.lower().endswith(
        (".urdf", ".xml")
    )
    if looks_like_path:
        return _from_file(Path(text), dirs, mimic)
    raise RobotNotFoundError(text, available_robots())


def _from_file(path: Path, package_dirs: tuple[str, ...], mimic: bool) -> Robot:
    """A robot from a URDF file; ``package_dirs`` (the caller's) go before the defaults."""
    if not path.exists():
        raise URDFFileNotFoundError(f"URDF file not found: {path}")
    if path.is_dir():
        raise URDFError(str(path), "this is a directory, not a URDF file")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise URDFError(str(path), f"not a text file ({exc.reason} at byte {exc.start})") from None
    if is_mjcf(text):
        return load_mjcf(path, text)
    return _from_xml(text, str(path), _package_dirs(package_dirs, path), mimic)


def _default_package_dirs(urdf: str | os.PathLike | None = None) -> tuple[str, ...]:
    """The folders where :func:`load_robot` resolves ``package://`` mesh paths by default.

    In this order, each folder once:

    1. every ancestor folder of the URDF file ``urdf``, nearest first: those of its real
       path, then those of the path as given where a symbolic link makes them differ. So
       ``package://pkg/meshes/a.dae`` resolves when an ancestor is ``pkg`` or holds it (the
       layout of a ROS package, and of example-robot-data's share folder:
       ``share/example-robot-data/robots/ur_description/urdf/ur5_robot.urdf`` refers to
       ``package://example-robot-data/robots/...``);
    2. each entry of the ``ROS_PACKAGE_PATH`` environment variable (read at each call);
    3. example-robot-data's share folder (which holds ``example-robot-data``) and its model
       folder (which holds ``ur_description``, ``panda_description``...), if installed.

    Args:
        urdf: The URDF file's path, or None (a URDF string: no ancestors).

    Returns:
        The folders, as absolute paths.
    """
    folders: list[str] = []
    if urdf is not None:
        given = Path(os.path.abspath(urdf))
        folders += [str(folder) for folder in given.resolve().parents]
        folders += [str(folder) for folder in given.parents]
    ros = os.environ.get("ROS_PACKAGE_PATH", "")
    folders += [os.path.abspath(entry) for entry in ros.split(os.pathsep) if entry]
    folders += _erd_package_dirs()
    return tuple(dict.fromkeys(folders))


def _package_dirs(given: tuple[str, ...], urdf: Path | None) -> tuple[str, ...]:
    """The caller's folders, then the defaults (:func:`_default_package_dirs`), each once."""
    return tuple(dict.fromkeys((*given, *_default_package_dirs(urdf))))


@functools.cache
def _erd_package_dirs() -> tuple[str, ...]:
    """example-robot-data's share folder and model folder, if it is installed; else none.

    Found the way its own ``getModelPath`` does for an installed copy, without importing it
    (that waits for a robot loaded by name): ``<prefix>/share/example-robot-data/robots``
    beside a ``<prefix>/lib/pythonX.Y/site-packages`` on ``sys.path``.
    """
    for entry in sys.path:
        models = Path(entry, "..", "..", "..", "share", "example-robot-data", "robots")
        if entry and models.is_dir():
            models = models.resolve()
            return (str(models.parent.parent), str(models))
    return ()


def _from_xml(text: str, source: str, package_dirs: tuple[str, ...], mimic: bool) -> Robot:
    root = _parse_urdf(text, source)
    with _captured_c_stderr() as stderr:
        try:
            model = pin.buildModelFromXML(text, mimic=mimic)
        except ValueError:
            model = None
    message = _pinocchio_message(stderr.text)
    if model is None:
        raise URDFError(source, message or "Pinocchio's URDF parser rejected it")
    if message:
        warn(f"{source}: Pinocchio says: {message}", URDFWarning)
    mimic_joints = {}
    for joint in root.iter("joint"):
        tag = joint.find("mimic")
        if tag is not None:
            mimic_joints[joint.get("name", "")] = (
                tag.get("joint", ""),
                float(tag.get("multiplier", "1")),
                float(tag.get("offset", "0")),
            )
    robot = _from_model(model, name=root.get("name") or model.name, source=source)
    return Robot(
        name=robot.name,
        model=robot.model,
        source=source,
        urdf=text,
        package_dirs=package_dirs,
        mimic_joints=mimic_joints,
    )


def _from_model(model: pin.Model, name: str | None = None, source: str = "<pin.Model>") -> Robot:
    for j in range(1, model.njoints):
        shortname = model.joints[j].shortname()
        if shortname in _FLOATING_PIN_JOINTS:
            raise FloatingBaseError(
                f"{source}: joint {model.names[j]!r} is a {shortname}, a floating base; tsmc "
                "controls fixed-base robots (load the URDF without a free-flyer root joint)"
            )
    if model.nv == 0:
        raise InvalidModelError(f"{source}: the model has no movable joint, nothing to control")
    for j in range(1, model.njoints):
        mass = model.inertias[j].mass
        if not math.isfinite(mass) or mass < 0:
            raise InvalidModelError(
                f"{source}: the body of joint {model.names[j]!r} has mass {mass} kg; masses "
                "must be finite and non-negative"
            )
    return Robot(name=name or model.name or "robot", model=model, source=source)


def _parse_urdf(text: str, source: str) -> ET.Element:
    """Check what Pinocchio accepts silently or reports badly, before it sees the URDF."""
    if not text.strip():
        raise URDFError(source, "the URDF is empty")
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise URDFError(source, f"not well-formed XML: {exc}") from None
    if root.tag != "robot":
        raise URDFError(source, f"not a URDF: the root element is <{root.tag}>, expected <robot>")
    for link in root.iter("link"):
        _check_inertial(link, source)
    for joint in root.iter("joint"):
        name = joint.get("name", "?")
        kind = joint.get("type", "")
        if kind in _FLOATING_JOINT_TYPES:
            raise FloatingBaseError(
                f"{source}: joint {name!r} is of type {kind!r}, a floating base; tsmc controls "
                "fixed-base robots"
            )
        limit = joint.find("limit")
        if kind in _LIMITED_JOINT_TYPES and limit is not None:
            missing = [key for key in ("lower", "upper") if limit.get(key) is None]
            if missing:
                warn(
                    f"{source}: joint {name!r} has a <limit> without {' and '.join(missing)}; "
                    "URDF defaults them to 0, so Pinocchio gives it the range [0, 0]",
                    URDFWarning,
                )
    return root


def _check_inertial(link: ET.Element, source: str) -> None:
    name = link.get("name", "?")
    inertial = link.find("inertial")
    if inertial is None:
        return
    mass_tag = inertial.find("mass")
    if mass_tag is not None:
        mass = _number(mass_tag.get("value"), source, f"link {name!r}: <mass value>")
        if not mass >= 0:  # also catches NaN
            raise URDFError(
                source, f"link {name!r} has mass {mass:g} kg; a mass must be non-negative"
            )
    inertia = inertial.find("inertia")
    if inertia is not None:
        for key in ("ixx", "iyy", "izz"):
            value = _number(inertia.get(key, "0"), source, f"link {name!r}: <inertia {key}>")
            if not value >= 0:
                raise URDFError(
                    source,
                    f"link {name!r} has {key} = {value:g} kg m²; principal moments must be "
                    "non-negative",
                )


def _number(text: str | None, source: str, what: str) -> float:
    try:
        return float(text)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise URDFError(source, f"{what} is {text!r}, not a number") from None


class _Captured:
    text = ""


@contextlib.contextmanager
def _captured_c_stderr() -> Iterator[_Captured]:
    """Capture what C++ code writes to file descriptor 2 (Python's sys.stderr is not enough)."""
    captured = _Captured()
    sys.stderr.flush()
    with tempfile.TemporaryFile() as sink:
        saved = os.dup(2)
        try:
            os.dup2(sink.fileno(), 2)
            yield captured
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            sink.seek(0)
            captured.text = sink.read().decode("utf-8", errors="replace")


def _pinocchio_message(text: str) -> str:
    """The useful part of urdfdom's report: drop the 'at line N in model.cpp' location."""
    lines = []
    for raw in text.splitlines():
        line = raw.strip()
        if not line or line.startswith("at line "):
            continue
        lines.append(line.removeprefix("Error:").strip())
    return "; ".join(lines)


def _renamed(robot: Robot, name: str, source: str) -> Robot:
    return dataclasses.replace(robot, name=name, source=source)


def _with_armature(robot: Robot, armature: float | np.ndarray) -> Robot:
    values = np.broadcast_to(np.asarray(armature, dtype=float), (robot.nv,)).copy()
    if not np.all(np.isfinite(values)) or np.any(values < 0):
        raise ValueError(f"armature: expected finite values >= 0 [kg m²], got {values}")
    model = robot.model.copy()
    model.armature = values
    return dataclasses.replace(robot, model=model)


def _erd_loaders() -> dict[str, type[RobotLoader]]:
    from example_robot_data.robots_loader import ROBOTS

    return ROBOTS


def _erd_is_fixed_base(name: str, loader: type[RobotLoader]) -> bool:
    return not loader.free_flyer or name in _ERD_ARMS_DESPITE_FREE_FLYER


def _erd_urdf_filename(name: str, loader: type[RobotLoader]) -> str:
    return _ERD_URDF_OVERRIDES.get(name, loader.urdf_filename)


def _from_erd(name: str, package_dirs: tuple[str, ...], mimic: bool) -> Robot:
    from example_robot_data.robots_loader import getModelPath

    loader = _erd_loaders()[name]
    if not _erd_is_fixed_base(name, loader) or not getattr(loader, "urdf_filename", ""):
        raise FloatingBaseError(
            f"example-robot-data's {name!r} is a floating-base robot (its loader adds a "
            "free-flyer); tsmc controls fixed-base arms: "
            + ", ".join(n for n, s in available_robots().items() if "example-robot-data" in s)
        )
    subpath = os.path.join(loader.path, loader.urdf_subpath, _erd_urdf_filename(name, loader))
    try:
        model_dir = getModelPath(subpath)
    except OSError:
        raise RobotNotFoundError(
            name, available_robots(), hint=f"example-robot-data has no file {subpath}"
        ) from None
    # Its mesh paths are package://example-robot-data/robots/...: share/, an ancestor of the
    # URDF, holds example-robot-data (and is among the defaults in any case).
    robot = _from_file(Path(model_dir) / subpath, package_dirs, mimic)
    return _renamed(robot, name, f"example-robot-data:{name}")

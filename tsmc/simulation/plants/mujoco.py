r"""MuJoCo as the plant: the robot's URDF, or the user's own MJCF, stepped by MuJoCo.

The controller keeps its Pinocchio model; the plant is a MuJoCo model of the same robot,
compiled from the URDF by MuJoCo's own importer (:func:`model_from_urdf`) or read from an MJCF
file the user made (:func:`model_from_mjcf`, with a ``joint_map`` from the URDF's joint names
to the MJCF's). Between the two, :class:`JointMap` converts states (a continuous joint is
(cos, sin) in Pinocchio and an angle in MuJoCo) and generalized forces.

What the plant applies (:class:`MujocoPlant`):

* the actuator torque of the controller, held over the control period (zero-order hold),
  clipped at the robot's effort limits if the scenario says ``torque_limit`` (as tsmc's own
  plant does): through the MJCF's ``<motor>`` on a joint that has one (``ctrl = τ / gear``,
  clamped where MuJoCo clamps the motor, :mod:`.motors`), as ``qfrc_applied`` elsewhere. A
  position or velocity servo on a controlled joint is an error naming it; an actuator that
  moves no controlled joint (a locked gripper's) is switched off;
* the URDF's viscous friction as ``dof_damping``, integrated implicitly by ``implicitfast`` so
  that a light wrist with URDF damping needs no tiny steps; its Coulomb friction as
  ``dof_frictionloss``, MuJoCo's dry-friction constraint, solved with each step: a joint at
  rest stays at rest while the load is below F_s (stiction) without tsmc's zero-crossing logic;
  the URDF's armature (``load_robot(..., armature=)``) as ``dof_armature``. An MJCF keeps its
  own damping, friction loss and armature: it is the user's plant;
* the scenario's springs as ``jnt_stiffness`` (about q = 0), its disturbance torque as
  ``qfrc_applied`` (evaluated at each substep's start), its ``mass_scale`` and ``payload`` in
  the compiled model;
* no contacts, and no joint limits unless ``Scenario.joint_limits`` (a real arm's hard stops);
* from a URDF, no ``<mimic>`` coupling: MuJoCo's importer makes each a joint equality, which
  is switched off, because tsmc's robot (``load_robot``'s default) and plant have mimic joints
  independent (the panda's second finger).

MuJoCo is an optional extra: ``pip install 'pin-tsmc[mujoco]'``. :func:`attach` runs a tsmc
controller inside the user's own MuJoCo loop or viewer.
"""

from __future__ import annotations

import math
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Callable, Collection, Mapping
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ...exceptions import InvalidInputError, InvalidModelError, MissingExtraError
from .base import Plant as BasePlant
from .base import actuator_limits, link_scales
from .motors import Motors, route
from .rk4 import RK4Plant
from .steps import warn_stiff_joints

if TYPE_CHECKING:
    import mujoco as mj

    from ...control.controller import TSMCController
    from ...robots.robot import Robot
    from ..scenario import Payload, Scenario

__all__ = ["JointMap", "MujocoPlant", "attach", "model_from_mjcf", "model_from_urdf"]


def _mujoco() -> ModuleType:
    """The mujoco module, or a :class:`MissingExtraError` naming the extra."""
    try:
        import mujoco
    except ImportError:
        raise MissingExtraError("mujoco", "the MuJoCo plant") from None
    if mujoco.get_mju_user_warning() is None:
        # MuJoCo's default handler appends its warnings to MUJOCO_LOG.TXT in the current
        # directory; a run that diverges is reported by the plant itself, and the text goes
        # to Python's warnings instead of a file nobody asked for.
        mujoco.set_mju_user_warning(_mujoco_warning)
    return mujoco


def _mujoco_warning(text: str) -> None:
    warnings.warn(f"MuJoCo: {text.strip()}", RuntimeWarning, stacklevel=2)


# --- models -----------------------------------------------------------------------------------


def _urdf_without_geometry(urdf: str) -> str:
    """The URDF with its visual and collision elements removed.

    Contacts are off in the plant and the replay draws the robot from the URDF itself, so
    MuJoCo needs the kinematics and inertias only; meshes (Collada files, ``package://``
    paths) would make its importer fail on files it does not read.
    """
    try:
        root = ET.fromstring(urdf)
    except ET.ParseError as exc:
        raise InvalidModelError(f"the URDF is not well-formed XML: {exc}") from None
    for link in root.iter("link"):
        for tag in ("visual", "collision"):
            for element in link.findall(tag):
                link.remove(element)
        for inertia in link.iter("inertia"):
            _make_positive(inertia)
    return ET.tostring(root, encoding="unicode")


_INERTIA = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")


def _make_positive(element: ET.Element) -> None:
    """Give a URDF inertia with a zero principal moment a tiny one, as MuJoCo requires.

    A slender rod (the paper's pendulum, eq. 42) has no moment about its axis; MuJoCo refuses
    a rotational inertia without positive eigenvalues. The smallest becomes 1e-9 of the
    largest: nothing a joint of the rod can feel (the rod does not turn about its own axis
    relative to its joint in the reference robots), and far below any tolerance tsmc reports.
    """
    try:
        xx, xy, xz, yy, yz, zz = (float(element.get(k, "0")) for k in _INERTIA)
    except ValueError:
        return  # (load_robot has refused such a URDF already)
    eigenvalues = np.linalg.eigvalsh(np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]]))
    largest = float(eigenvalues[-1])
    if largest > 0 and eigenvalues[0] <= 1e-9 * largest:
        floor = 1e-9 * largest - float(eigenvalues[0])
        for key, value in (("ixx", xx), ("iyy", yy), ("izz", zz)):
            element.set(key, repr(value + floor))


def _spec_from_urdf(robot: Robot) -> mj.MjSpec:
    mujoco = _mujoco()
    if not robot.urdf:
        raise InvalidInputError(
            "robot", f"the MuJoCo plant compiles the robot's URDF, and {robot.name} has none"
        )
    try:
        spec = mujoco.MjSpec.from_string(_urdf_without_geometry(robot.urdf))
    except ValueError as exc:
        raise InvalidModelError(f"MuJoCo cannot import {robot.name}'s URDF: {exc}") from None
    return spec


def _spec_from_mjcf(path: str | Path) -> mj.MjSpec:
    mujoco = _mujoco()
    path = Path(path)
    if not path.is_file():
        raise InvalidInputError("mjcf", f"no such MJCF file: {path}")
    try:
        return mujoco.MjSpec.from_file(str(path))
    except ValueError as exc:
        raise InvalidInputError("mjcf", f"MuJoCo cannot read {path}: {exc}") from None


HOLD_TIME_CONSTANT = 0.002
"""solref[0] [s] of the equality that holds a locked joint (MuJoCo keeps it >= 2 timesteps)."""


def _held_name(joint: str) -> str:
    """The name of the equality that holds a locked MuJoCo joint."""
    return f"tsmc_locked_{joint}"


def _hold_locked(spec: mj.MjSpec, robot: Robot, joint_map: Mapping[str, str]) -> dict[str, float]:
    """Hold the robot's locked joints that the plant's model still has: ``{mj_joint: value}``.

    Each gets a joint equality that fixes it to its value (MuJoCo's ``<equality><joint
    joint1=... polycoef="value 0 0 0 0"/>``), a soft constraint of time constant
    :data:`HOLD_TIME_CONSTANT` (MuJoCo's default, 20 ms, let the panda's fingers wander 7e-4 m
    under random 20 N m torques on the arm; 2 ms holds them within 2.2e-5,
    tests/test_mjcf.py), and starts there at rest. A locked joint the plant's model lacks
    needs nothing.
    """
    mujoco = _mujoco()
    held = {}
    for name, value in robot.locked.items():
        target = joint_map.get(name, name)
        if spec.joint(target) is None:
            continue
        equality = spec.add_equality()
        equality.type = mujoco.mjtEq.mjEQ_JOINT
        equality.name = _held_name(target)
        equality.name1 = target
        equality.solref = [HOLD_TIME_CONSTANT, 1.0]
        data = np.zeros(len(equality.data))
        data[0] = value
        equality.data = data
        held[target] = float(value)
    return held


def _compile(spec: mj.MjSpec, what: str) -> mj.MjModel:
    try:
        return spec.compile()
    except ValueError as exc:
        raise InvalidModelError(f"MuJoCo cannot compile {what}: {exc}") from None


def model_from_urdf(robot: Robot) -> mj.MjModel:
    """The ``mujoco.MjModel`` of ``robot``, compiled from its URDF by MuJoCo's importer.

    Geometry is dropped (see the module's notes); kinematics, inertias, damping and friction are
    MuJoCo's reading of the same file.
    """
    return _compile(_spec_from_urdf(robot), f"{robot.name}'s URDF")


def model_from_mjcf(path: str | Path) -> mj.MjModel:
    """The ``mujoco.MjModel`` of an MJCF file (``InvalidInputError`` naming ``mjcf`` if not)."""
    return _compile(_spec_from_mjcf(path), str(path))


# --- joint correspondence ---------------------------------------------------------------------


class JointMap:
    """Where each joint of a Pinocchio model is in a MuJoCo model, and the conversions.

    Every movable Pinocchio joint must have one DoF (revolute, prismatic, continuous) and map
    to a hinge or slide joint of the MuJoCo model; every MuJoCo joint must be mapped.

    Args:
        model: the controller's Pinocchio model.
        mj_model: the plant's ``mujoco.MjModel``.
        joint_map: ``{pinocchio_joint_name: mujoco_joint_name}``; joints not in it keep their
            name.
        held: MuJoCo joints no Pinocchio joint maps to that the plant holds still (the
            robot's locked joints).

    Raises:
        InvalidInputError: (``joint_map``) a joint the map cannot place, a MuJoCo joint no
            Pinocchio joint maps to, or a kind that does not match (naming the joint).
    """

    def __init__(
        self,
        model: pin.Model,
        mj_model: mj.MjModel,
        joint_map: Mapping[str, str] | None = None,
        held: Collection[str] = (),
    ) -> None:
        mujoco = _mujoco()
        joint_map = dict(joint_map or {})
        names = [model.names[j] for j in range(1, model.njoints)]
        unknown = sorted(set(joint_map) - set(names))
        if unknown:
            raise InvalidInputError(
                "joint_map", f"the robot has no joint {', '.join(map(repr, unknown))}"
            )
        hinge, slide = mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE
        self.nq, self.nv = model.nq, model.nv
        self.qpos = np.zeros(model.nv, dtype=int)  # per Pinocchio DoF: its qpos address
        self.dof = np.zeros(model.nv, dtype=int)  # and its dof address
        self.q_index = np.zeros(model.nv, dtype=int)  # its Pinocchio configuration index
        self.circular = np.zeros(model.nv, dtype=bool)  # (cos, sin) in Pinocchio
        used = set()
        for j in range(1, model.njoints):
            joint, name = model.joints[j], model.names[j]
            target = joint_map.get(name, name)
            if joint.nv != 1:
                raise InvalidInputError(
                    "joint_map",
                    f"joint {name!r} has {joint.nv} DoFs: the MuJoCo plant takes 1-DoF joints",
                )
            jid = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_JOINT, target)
            if jid < 0:
                raise InvalidInputError(
                    "joint_map",
                    f"joint {name!r} has no MuJoCo joint {target!r}"
                    + ("" if name in joint_map else _map_hint(mujoco, model, mj_model, held)),
                )
            kind = int(mj_model.jnt_type[jid])
            prismatic = "Prismatic" in joint.shortname() or joint.shortname()[-2:-1] == "P"
            if kind not in (int(hinge), int(slide)) or prismatic != (kind == int(slide)):
                raise InvalidInputError(
                    "joint_map",
                    f"joint {name!r} is {'prismatic' if prismatic else 'revolute'} but MuJoCo "
                    f"joint {target!r} is not a {'slide' if prismatic else 'hinge'}",
                )
            i = joint.idx_v
            self.qpos[i] = mj_model.jnt_qposadr[jid]
            self.dof[i] = mj_model.jnt_dofadr[jid]
            self.q_index[i] = joint.idx_q
            self.circular[i] = joint.nq == 2
            used.add(jid)
        surplus = [
            mujoco.mj_id2name(mj_model, mujoco.mjtObj.mjOBJ_JOINT, k) or f"#{k}"
            for k in range(mj_model.njnt)
            if k not in used
        ]
        surplus = [name for name in surplus if name not in held]
        if surplus or mj_model.nv != model.nv + len(held):
            raise InvalidInputError(
                "joint_map",
                f"the MuJoCo model has {mj_model.nv} DoFs and the robot {model.nv}"
                + (f"; joints no robot joint maps to: {', '.join(surplus)}" if surplus else ""),
            )
        self._plain = not self.circular.any()
        # The same coordinates in the same order (a URDF of revolute and prismatic joints
        # compiled by MuJoCo): states and forces are then MuJoCo's own arrays.
        self.identity = (
            self._plain
            and mj_model.nq == model.nq
            and bool(np.all(self.qpos == np.arange(model.nv)))
            and bool(np.all(self.dof == np.arange(model.nv)))
            and bool(np.all(self.q_index == np.arange(model.nv)))
        )

    def to_mujoco(self, q: np.ndarray, dq: np.ndarray, qpos: np.ndarray, qvel: np.ndarray):
        """Write the Pinocchio state ``(q, dq)`` into MuJoCo's ``qpos``, ``qvel``."""
        if self._plain:
            qpos[self.qpos] = q[self.q_index]
        else:
            angle = np.where(
                self.circular,
                np.arctan2(q[np.minimum(self.q_index + 1, self.nq - 1)], q[self.q_index]),
                q[self.q_index],
            )
            qpos[self.qpos] = angle
        qvel[self.dof] = dq

    def from_mujoco(self, qpos: np.ndarray, qvel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The Pinocchio state ``(q, dq)`` (new arrays) of MuJoCo's ``qpos``, ``qvel``."""
        q = np.empty(self.nq)
        angle = qpos[self.qpos]
        if self._plain:
            q[self.q_index] = angle
        else:
            q[self.q_index] = np.where(self.circular, np.cos(angle), angle)
            circ = self.circular
            q[self.q_index[circ] + 1] = np.sin(angle[circ])
        return q, qvel[self.dof].copy()


def _map_hint(mujoco, model: pin.Model, mj_model: mj.MjModel, held: Collection[str]) -> str:
    """How to map the joints: the form, and the map by order when the counts agree."""
    names = [model.names[j] for j in range(1, model.njoints)]
    theirs = [
        mujoco.mj_id2name(mj_model, mujoco.mjtObj.mjOBJ_JOINT, k) for k in range(mj_model.njnt)
    ]
    theirs = [n for n in theirs if n and n not in held]
    if len(theirs) != len(names):
        return f" (give joint_map={{robot_joint: mujoco_joint}}; MuJoCo's: {', '.join(theirs)})"
    pairs = ", ".join(f"{a!r}: {b!r}" for a, b in zip(names, theirs, strict=True))
    return f" (give joint_map={{robot_joint: mujoco_joint}}; in order, that is {{{pairs}}})"


# --- the plant ---------------------------------------------------------------------------------


def _scale_masses(spec: mj.MjSpec, scale: float) -> None:
    for body in spec.bodies[1:]:  # (the world body first)
        _scale_body(body, scale)


def _scale_links(
    spec: mj.MjSpec, model: pin.Model, scales: Mapping[str, float], joint_map: Mapping[str, str]
) -> None:
    """``Scenario.link_mass_scale`` on MuJoCo's bodies: each named body and those welded to it.

    The body is the one that carries the robot joint's MuJoCo joint; the bodies below it
    with no joint of their own are the links Pinocchio holds in the same inertia.
    """
    for j, scale in link_scales(model, scales).items():
        target = joint_map.get(model.names[j], model.names[j])
        joint = next((jt for jt in spec.joints if jt.name == target), None)
        if joint is None:
            raise InvalidInputError("link_mass_scale", f"the MuJoCo model has no joint {target!r}")
        stack = [joint.parent]
        while stack:
            body = stack.pop()
            _scale_body(body, scale)
            stack.extend(child for child in body.bodies if not child.joints)


def _scale_body(body: mj.MjsBody, scale: float) -> None:
    body.mass = body.mass * scale
    body.inertia = np.asarray(body.inertia) * scale
    body.fullinertia = np.asarray(body.fullinertia) * scale


def _add_payload(
    spec: mj.MjSpec, model: pin.Model, payload: Payload, joint_map: Mapping[str, str]
) -> None:
    name = model.names[model.njoints - 1] if payload.joint is None else payload.joint
    if name not in list(model.names):
        raise InvalidInputError("payload", f"the robot has no joint {name!r}")
    target = joint_map.get(name, name)
    joint = next((j for j in spec.joints if j.name == target), None)
    if joint is None:
        raise InvalidInputError("payload", f"the MuJoCo model has no joint {target!r}")
    joint.parent.add_body(
        name="tsmc_payload",
        pos=np.asarray(payload.position, float),
        ipos=[0.0, 0.0, 0.0],  # its mass at the body's origin (unset, a fused body misplaces it)
        iquat=[1.0, 0.0, 0.0, 0.0],
        mass=float(payload.mass),
        inertia=[1e-12, 1e-12, 1e-12],  # a point mass (MuJoCo wants a positive inertia)
        explicitinertial=True,
    )


class MujocoPlant(BasePlant):
    """A scenario's robot stepped by MuJoCo, with the interface of tsmc's own plant.

    :meth:`start` sets the state, :meth:`hold` the actuator torque of the period,
    :meth:`advance` steps MuJoCo over the period with ``implicitfast``; states are in the
    controller's (Pinocchio) coordinates.

    Args:
        scenario: the plant's description (``mjcf``, ``joint_map``, ``friction``,
            ``stiffness``, ``mass_scale``, ``link_mass_scale``, ``payload``, ``disturbance``,
            ``torque_limit``, ``joint_limits``, ``max_speed``).
        nominal: the controller's robot.
        actuated: the velocity indices of the actuated joints.
    """

    engine = "mujoco"
    divergence_report = "MuJoCo found the acceleration not finite or huge (and reset its state)"

    def __init__(self, scenario: Scenario, nominal: Robot, actuated: np.ndarray) -> None:
        mujoco = self._mj = _mujoco()
        mjcf = scenario.mjcf if scenario.mjcf is not None else nominal.mjcf
        self.name = f"mujoco:{mjcf}" if mjcf else "mujoco"
        joint_map = dict(scenario.joint_map or {})
        from_mjcf = mjcf is not None
        spec = _spec_from_mjcf(mjcf) if from_mjcf else _spec_from_urdf(nominal)
        held = _hold_locked(spec, nominal, joint_map)
        if scenario.mass_scale != 1.0:
            if not scenario.mass_scale > 0:
                raise InvalidInputError("mass_scale", f"must be > 0, got {scenario.mass_scale}")
            _scale_masses(spec, scenario.mass_scale)
        if scenario.link_mass_scale:
            _scale_links(spec, nominal.model, scenario.link_mass_scale, joint_map)
        if scenario.payload is not None:
            _add_payload(spec, nominal.model, scenario.payload, joint_map)
        model = _compile(spec, str(mjcf) if from_mjcf else f"{nominal.name}'s URDF")
        self.map = JointMap(nominal.model, model, joint_map, held=held)
        self.nominal = nominal.model  # for integrate (the controller's coordinates)
        nv = nominal.model.nv
        names = [""] * nv
        for j in range(1, nominal.model.njoints):
            names[nominal.model.joints[j].idx_v] = nominal.model.names[j]
        self.motors: Motors = route(mujoco, model, self.map.dof, names)
        dof = self.map.dof
        if not from_mjcf:  # the URDF's friction and armature, as tsmc's plant has them
            # MuJoCo imports a <mimic> as a joint equality; tsmc's robot has its mimic joints
            # independent (load_robot's default), and so does its plant: switch them off.
            model.eq_active0[:] = 0
            model.dof_damping[dof] = nominal.damping
            # (Equivalent: MuJoCo's URDF importer reads <dynamics friction> as frictionloss.)
            model.dof_frictionloss[dof] = nominal.friction
            model.dof_armature[dof] = nominal.model.armature
        self._held = []  # (qpos address, dof address, value) of each locked joint
        for name, value in held.items():
            eq = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_EQUALITY, _held_name(name))
            model.eq_active0[eq] = 1
            jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
            self._held.append((int(model.jnt_qposadr[jid]), int(model.jnt_dofadr[jid]), value))
        if not scenario.friction:
            model.dof_damping[:] = 0.0
            model.dof_frictionloss[:] = 0.0
        if scenario.stiffness is not None:
            if not nominal.is_euclidean:
                raise InvalidInputError(
                    "stiffness", "a joint spring needs a robot without continuous joints"
                )
            stiffness = np.broadcast_to(np.asarray(scenario.stiffness, float), (nv,))
            for i in range(nv):
                jid = int(model.dof_jntid[dof[i]])
                model.jnt_stiffness[jid] = stiffness[i]
                model.qpos_spring[model.jnt_qposadr[jid]] = 0.0
        flags = mujoco.mjtDisableBit
        model.opt.disableflags |= int(flags.mjDSBL_CONTACT)
        if not self.motors.any:  # (the actuators that act on no controlled joint are off)
            model.opt.disableflags |= int(flags.mjDSBL_ACTUATION)
        # No automatic reset on a bad state: the run ends as diverged on the state itself,
        # which a reset would replace by the initial one (a plausible state, silently).
        model.opt.disableflags |= int(flags.mjDSBL_AUTORESET)
        if not scenario.joint_limits:
            model.opt.disableflags |= int(flags.mjDSBL_LIMIT)
        model.opt.integrator = int(mujoco.mjtIntegrator.mjINT_IMPLICITFAST)
        self.model = model
        self.data = mujoco.MjData(model)
        self.disturbance = scenario.disturbance
        self.actuated = actuated
        self.max_speed = scenario.max_speed
        self.limit = actuator_limits(nominal, actuated) if scenario.torque_limit else None
        self._tau = np.zeros(nv)
        # The torque that goes as qfrc_applied: all of it, or what no motor carries.
        self._direct = np.zeros(nv) if self.motors.any else self._tau
        self._force = np.zeros(model.nv)
        self._step = mujoco.mj_step
        self._arrays = (self.data.qpos, self.data.qvel, self.data.qfrc_applied)  # (views)
        self._h = None
        self._speed2 = self.max_speed**2 if self.max_speed < 1e150 else math.inf
        q_view, dq_view = self.data.qpos.view(), self.data.qvel.view()
        q_view.flags.writeable = dq_view.flags.writeable = False  # what a disturbance sees
        self._views = (q_view, dq_view)
        self._q = pin.neutral(nominal.model)
        self._dq = np.zeros(nv)

    @classmethod
    def for_run(
        cls,
        scenario: Scenario,
        robot: Robot,
        actuated: np.ndarray,
        *,
        q0: np.ndarray,
        dt: float,
        substeps: int | None,
        backend: str,
    ) -> tuple[MujocoPlant, int]:
        """The plant of a run, and its MuJoCo steps per control period.

        Without ``substeps``, :func:`substeps_for`. A plant compiled from the URDF has its
        inertias and damping: the warning about joints whose damping outruns the control
        period (:func:`warn_stiff_joints`, on tsmc's plant of the same scenario) applies.
        ``backend`` is not used: MuJoCo is compiled.

        Raises:
            MissingExtraError: MuJoCo is not installed.
            SingularInertiaError: (from the URDF) M(q0) is singular or nearly so.
        """
        if scenario.mjcf is None and robot.mjcf is None:  # the URDF's: tsmc's checks apply
            warn_stiff_joints(RK4Plant(scenario, robot, actuated), q0, dt)
        plant = cls(scenario, robot, actuated)
        if substeps is None:
            substeps = substeps_for(plant, q0, dt)
        return plant, substeps

    def start(self, q: np.ndarray, dq: np.ndarray) -> None:
        """Set the state (Pinocchio coordinates), MuJoCo's time to 0 and its warnings cleared."""
        mujoco = self._mj
        mujoco.mj_resetData(self.model, self.data)
        self.map.to_mujoco(
            np.asarray(q, float), np.asarray(dq, float), self.data.qpos, self.data.qvel
        )
        for qpos, dof, value in self._held:  # the locked joints, at their values and at rest
            self.data.qpos[qpos], self.data.qvel[dof] = value, 0.0
        mujoco.mj_forward(self.model, self.data)
        self._q, self._dq = np.array(q, dtype=float), np.array(dq, dtype=float)

    @property
    def q(self) -> np.ndarray:
        """The configuration (a new array, Pinocchio coordinates)."""
        return self._q.copy()

    @property
    def dq(self) -> np.ndarray:
        """The velocity (a new array)."""
        return self._dq.copy()

    def hold(self, tau_act: np.ndarray, clip: bool = True) -> np.ndarray:
        """Hold the generalized actuator force ``tau_act`` (nv,) over the next :meth:`advance`.

        Clipped at the effort limits if the plant has them (and ``clip``). On a joint an MJCF
        motor drives, the torque becomes the motor's ``ctrl`` and is clipped where MuJoCo
        clamps the motor (``ctrlrange`` × gear, ``forcerange``, ``actuatorfrcrange``), always:
        the torque returned is the one MuJoCo applies.
        """
        tau = self._tau
        tau[:] = tau_act
        if clip and self.limit is not None:
            act = self.actuated
            tau[act] = np.clip(tau[act], -self.limit, self.limit)
        motors = self.motors
        if motors.any:
            np.clip(tau, motors.lower, motors.upper, out=tau)
            self.data.ctrl[motors.ids] = tau[motors.dofs] / motors.per_ctrl
            direct = self._direct
            direct[:] = tau
            direct[motors.dofs] = 0.0
        return tau

    def advance(self, t: float, dt: float, substeps: int) -> tuple[np.ndarray, np.ndarray, bool]:
        """Step MuJoCo from ``t`` over ``dt`` in ``substeps`` steps, the torques held.

        Returns the new ``(q, dq)`` (new arrays) and whether the run diverged: a non-finite
        state or a joint faster than ``max_speed`` (MuJoCo's auto-reset on a bad state is
        off, so a blown-up state is never replaced by the initial one; MuJoCo's own warning
        still comes as a RuntimeWarning). The plant owns its ``model``: its timestep is set
        here, once per change of ``dt / substeps``.
        """
        model, data, step = self.model, self.data, self._step
        h = dt / substeps
        if h != self._h:
            model.opt.timestep = self._h = h
        disturbance, tau = self.disturbance, self._direct
        qpos, qvel, applied = self._arrays
        if self.map.identity:  # MuJoCo's own arrays, no conversion
            if disturbance is None:
                applied[:] = tau
                step(model, data, substeps)
            else:
                q_view, dq_view = self._views
                for i in range(substeps):
                    np.add(tau, disturbance(t + i * h, q_view, dq_view), out=applied)
                    step(model, data)
            q, dq = qpos.copy(), qvel.copy()
        else:
            dof, force = self.map.dof, self._force
            force[:] = 0.0
            for i in range(substeps):
                force[dof] = tau
                if disturbance is not None:
                    q, dq = self.map.from_mujoco(qpos, qvel)
                    q.flags.writeable = dq.flags.writeable = False
                    force[dof] += disturbance(t + i * h, q, dq)
                applied[:] = force
                step(model, data)
            q, dq = self.map.from_mujoco(qpos, qvel)
        self._q, self._dq = q, dq
        # MuJoCo's auto-reset is off, so a bad state stays in the state. One dot product tests
        # q̇ for finiteness and for a bound every joint must keep (only above it is the exact
        # per-joint test made, so the flag is definite); under that bound q stays finite
        # (q += h q̇ from a finite start), so q is tested only without one.
        speed2 = dq.dot(dq)  # (a method call: half the cost of float(dq @ dq))
        bad = False
        if not speed2 <= self._speed2:
            bad = not math.isfinite(speed2) or float(np.abs(dq).max()) > self.max_speed
        elif self._speed2 == math.inf:
            bad = not math.isfinite(speed2) or not math.isfinite(float(q @ q))
        return q, dq, bad

    def integrate(self, q: np.ndarray, v: np.ndarray, h: float) -> np.ndarray:
        """The configuration q ⊕ h v in the controller's coordinates."""
        return pin.integrate(self.nominal, q, h * v)


# The longest MuJoCo step by default [s]. implicitfast is first order: on the paper's arm
# (paper-3dof, theorem2) joint 3's max|e| is 9 % below tsmc's RK4 plant with one 1 ms step
# per period, 4.6 % with two, 1.8 % with five (docs/engines.md).
DEFAULT_STEP = 5e-4


def substeps_for(plant: MujocoPlant, q: np.ndarray, dt: float) -> int:
    r"""MuJoCo steps per control period: steps of at most :data:`DEFAULT_STEP`, finer for springs.

    ``implicitfast`` integrates damping implicitly, so the viscous rates that make tsmc's RK4
    take many substeps on a light wrist need none here; a spring is still explicit, and its
    fastest mode :math:`\omega = \sqrt{\lambda_{max}(M^{-1}K)}` is kept at
    :math:`h\,\omega \le 0.5` (semi-implicit Euler's accuracy, not just its stability).
    """
    steps = max(1, math.ceil(dt / DEFAULT_STEP - 1e-9))
    model = plant.model
    stiffness = model.jnt_stiffness[model.dof_jntid]
    if not np.any(stiffness):
        return steps
    mujoco = plant._mj
    data = mujoco.MjData(model)
    plant.map.to_mujoco(q, np.zeros(plant.map.nv), data.qpos, data.qvel)
    mujoco.mj_forward(model, data)
    M = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, M)
    omega2 = float(np.max(np.real(np.linalg.eigvals(np.linalg.solve(M, np.diag(stiffness))))))
    return max(steps, math.ceil(dt * math.sqrt(max(omega2, 0.0)) / 0.5))


# --- the user's own loop -------------------------------------------------------------------------


def attach(
    controller: TSMCController,
    model: mj.MjModel,
    data: mj.MjData,
    reference: Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray]],
    *,
    joint_map: Mapping[str, str] | None = None,
    rate: float | None = None,
) -> Callable[[mj.MjModel, mj.MjData], None]:
    """A control callback that runs ``controller`` in the user's own MuJoCo loop or viewer.

    The callback reads the state from ``data`` at the controller's rate, computes the torque
    for ``reference(t)`` and holds it (zero-order hold) as ``qfrc_applied`` until the next
    control instant; call it before every ``mujoco.mj_step``, or install it with
    ``mujoco.set_mjcb_control(callback)`` (MuJoCo then calls it inside each step). The model's
    actuators are the user's: disable them (``model.opt.disableflags |= mjDSBL_ACTUATION``) if
    they should not act beside the controller.

    Args:
        controller: the controller (its robot's joints are mapped into ``model``).
        model: the user's ``mujoco.MjModel``.
        data: its ``mujoco.MjData``.
        reference: ``t -> (qd, dqd, ddqd)`` in the controller's coordinates.
        joint_map: ``{urdf_joint: mjcf_joint}`` (see :class:`JointMap`).
        rate: the controller's rate [Hz]; default ``1 / controller.dt``.

    Returns:
        ``callback(model, data)``; its ``.torque`` is the torque held, ``.samples`` the count
        of control instants so far.
    """
    _mujoco()
    mapping = JointMap(controller.robot.model, model, joint_map)
    period = controller.dt if rate is None else 1.0 / float(rate)
    if not (isinstance(period, float) and period > 0 and math.isfinite(period)):
        raise InvalidInputError("rate", f"expected a rate > 0 in Hz, got {rate!r}")
    nv = controller.robot.nv
    full = np.zeros(nv)
    applied = np.zeros(model.nv)
    actuated = controller.actuated

    def callback(model: mj.MjModel, data: mj.MjData) -> None:
        # The next control instant is samples * period: compute there, hold in between.
        if data.time + 1e-9 * period >= callback.samples * period:
            q, dq = mapping.from_mujoco(data.qpos, data.qvel)
            t = callback.samples * period
            torque = controller.compute(q, dq, *reference(t), period)
            full[:] = 0.0
            full[actuated] = torque
            applied[:] = 0.0
            applied[mapping.dof] = full
            callback.torque = torque
            callback.samples += 1
        data.qfrc_applied[:] = applied

    callback.samples = 0
    callback.torque = np.zeros(controller.n_inputs)
    return callback

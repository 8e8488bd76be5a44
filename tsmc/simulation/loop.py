r"""Closed-loop simulation: an honest plant, sampled-data control, and the result as data.

The plant (:mod:`tsmc.plant`) is Pinocchio's forward dynamics (``pin.aba``) of the *plant's*
model — which may differ from the controller's nominal model (a payload, scaled masses) —
plus what ``aba`` leaves out: the URDF's viscous and Coulomb friction (``pin.aba`` ignores
``model.damping`` and ``model.friction``), a scenario's passive springs, and external
disturbance torques:

.. math:: M_p(q)\ddot q + n_p(q, \dot q) = S^\top \kappa u - F_d \dot q
          - F_s \operatorname{sgn}(\dot q) - K q + \tau_{ext}(t, q, \dot q)

with :math:`\kappa` the input gain (the pendulum's :math:`I_p`) and sgn(0) = 0.

Sampled data, as on a real robot: the controller runs at ``control_rate`` and its output is
held (zero-order hold) over the period, during which the plant is integrated by fixed-step
RK4 with ``substeps`` steps; friction and the disturbance are evaluated at every RK4 stage.
Sensor noise, if any, is added to what the controller sees, never to the plant's state;
position encoders, if any, then round the measured configuration to whole counts.
"""

from __future__ import annotations

import inspect
import json
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import pinocchio as pin

from ..control.controller import TSMCController
from ..control.laws import REGISTRY, Law
from ..exceptions import (
    InvalidGainError,
    InvalidInputError,
    ResultFileError,
    TsmcError,
    TsmcWarning,
    warn,
)
from ..robots.forces import describe
from ..robots.robot import Robot, check_inertia, load_robot
from . import metrics
from .plants.rk4 import Plant as _Plant

__all__ = [
    "PLANTS",
    "Payload",
    "Scenario",
    "SimulationResult",
    "controller_option_names",
    "simulate",
]

PLANTS = ("pinocchio", "mujoco")
"""The plant's physics engines (:attr:`Scenario.plant`)."""

Reference = Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray]]
Disturbance = Callable[[float, np.ndarray, np.ndarray], np.ndarray]


@dataclass(frozen=True)
class Payload:
    """A point mass rigidly attached to a joint's body, in the plant only (model mismatch).

    Attributes:
        mass: the payload's mass [kg].
        joint: the joint whose body carries it (None: the last joint of the model).
        position: its position in that joint's frame [m].
    """

    mass: float
    joint: str | None = None
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True, eq=False)
class Scenario:
    r"""Everything a closed-loop run needs except the law: robot, plant, task, timing, gains.

    Attributes:
        name: the scenario's name.
        robot: the controller's (nominal) robot: anything :func:`tsmc.load_robot` accepts.
        reference: ``t -> (qd, dqd, ddqd)``; for an underactuated robot a full configuration
            of which the output joints are tracked. None: hold ``q0``. A reference with a
            ``sample(times)`` method (:class:`tsmc.JointSinusoid`) is sampled once, at every
            control instant, before the run (see :mod:`tsmc.trajectories`).
        q0: initial configuration (nq,); None: the neutral configuration.
        dq0: initial velocity (nv,); None: zero.
        duration: simulated time [s].
        known: what the controller compensates (see :class:`tsmc.TSMCController`).
        gains: per-law gain overrides, ``{law: {gain: value}}``; ``"*"`` applies to every
            law that has that gain.
        controller_options: other keyword arguments of :class:`tsmc.TSMCController`
            (``coulomb_from``, ``saturate``, ``printed_lambda``, ``singular_tol``, ...; see
            :func:`controller_option_names`); those given to :func:`simulate` override them.
        actuated: actuated joint names (underactuated robots), with ``outputs``.
        outputs: controlled joint names (underactuated robots), with ``actuated``.
        disturbance: external generalized force ``(t, q, dq) -> (nv,)`` on the plant [N m],
            evaluated at every RK4 stage; ``q`` and ``dq`` are read-only views of the stage's
            state, valid during the call (copy them to keep them).
        friction: whether the plant has the URDF's viscous and Coulomb friction.
        stiffness: passive spring per DoF on the plant, :math:`-K q` [N m/rad] (robots
            without continuous joints only); unknown to the controller unless its
            ``known_forces`` include it (``controller_options={"known_forces":
            tsmc.JointSpring(K)}``).
        input_gain: :math:`\kappa`, per actuated input: the plant's torque is
            :math:`\kappa u`. The controller's torque is divided by it, so ``u`` is in the
            input's own units (the pendulum's volts).
        input_unit: the unit of ``u`` for reports and figures.
        mass_scale: every body's mass and inertia in the plant, times this (model mismatch).
        link_mass_scale: per moving body (a joint's child link, see
            :func:`tsmc.plant.moving_bodies`), a factor on its mass and inertia in the plant
            only, the links welded to it by fixed joints included, on top of ``mass_scale``
            (model mismatch body by body, as a Monte-Carlo study draws it); None: none.
        payload: a point mass added to the plant only (model mismatch).
        noise_q: standard deviation of the noise on the measured q [rad].
        noise_dq: standard deviation of the noise on the measured dq [rad/s].
        encoder_resolution: position encoders: the size of one count [rad, or m for a
            prismatic joint], a scalar or one value per joint; None: no quantisation. The
            measured configuration (after ``noise_q``, which models what moves the angle the
            encoder reads: vibration, compliance, runout) is rounded to whole counts,
            ``round(q / res) * res``, so every reading is on the encoder's grid; a continuous
            joint's angle ``atan2(sin, cos)`` is rounded the same way. Velocities are not
            quantised (``noise_dq`` models their sensor). Every joint must have one DoF.
        seed: seed of the noise.
        torque_limit: clip the plant's actuator torques at the URDF effort limits.
        rated_limits: whether the URDF's effort limits are the actuators' ratings, against
            which a run's commanded torque is judged (:attr:`SimulationResult.within_limits`).
            False for a model whose limits are placeholders (the paper states none for its
            two robots): the result then records no limits.
        control_rate: controller rate [Hz].
        substeps: RK4 steps per control period; None: enough for the plant's fastest
            passive mode (see :func:`stable_substeps`).
        window_start: start of the metric window [s].
        settle_tol: tolerance of the settling time [rad].
        tracking_tol: the largest |e| over the metric window for the run to count as
            tracking (its verdict, see :attr:`SimulationResult.verdict`) [rad, or m for a
            prismatic joint]; None: ``settle_tol``.
        plant: the physics engine of the plant: ``"pinocchio"`` (tsmc's own: ABA and RK4) or
            ``"mujoco"`` (:mod:`tsmc.mujoco`, the optional extra ``pin-tsmc[mujoco]``).
        mjcf: with ``plant="mujoco"``, the user's own MJCF file as the plant (the controller
            keeps the URDF model); None: MuJoCo compiles the robot's URDF.
        joint_map: ``{urdf_joint: mjcf_joint}`` for an MJCF whose joint names differ (joints
            not in it keep their names).
        joint_limits: MuJoCo's joint limits on (a real arm's hard stops); off by default, as
            tsmc's own plant has none.
        max_speed: a joint faster than this means the run diverged [rad/s].
        description: one paragraph for reports.
    """

    name: str
    robot: str | Robot
    reference: Reference | None = None
    q0: np.ndarray | None = None
    dq0: np.ndarray | None = None
    duration: float = 10.0
    known: frozenset[str] | None = None
    gains: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    controller_options: Mapping[str, Any] = field(default_factory=dict)
    actuated: tuple[str, ...] | None = None
    outputs: tuple[str, ...] | None = None
    disturbance: Disturbance | None = None
    friction: bool = True
    stiffness: np.ndarray | None = None
    input_gain: np.ndarray | None = None
    input_unit: str = "N m"
    mass_scale: float = 1.0
    link_mass_scale: Mapping[str, float] | None = None
    payload: Payload | None = None
    noise_q: float = 0.0
    noise_dq: float = 0.0
    encoder_resolution: float | np.ndarray | tuple[float, ...] | None = None
    seed: int = 0
    torque_limit: bool = False
    rated_limits: bool = True
    control_rate: float = 1000.0
    substeps: int | None = None
    window_start: float = 2.0
    settle_tol: float = 0.01
    tracking_tol: float | None = None
    plant: str = "pinocchio"
    mjcf: str | Path | None = None
    joint_map: Mapping[str, str] | None = None
    joint_limits: bool = False
    max_speed: float = 1000.0
    description: str = ""

    def gains_for(self, law: str | Law) -> dict[str, Any]:
        """The gains this scenario sets for ``law`` (``"*"`` entries the law has, then its own).

        None for a law object: its gains are its own.
        """
        if isinstance(law, Law):
            return {}
        spec = REGISTRY.get(law)
        names = {f.name for f in fields(spec.gains)} if spec else set()
        common = {k: v for k, v in self.gains.get("*", {}).items() if k in names}
        return {**common, **self.gains.get(law, {})}

    def with_options(self, **changes: Any) -> Scenario:
        """A copy with some fields changed (``duration``, ``control_rate``, ...)."""
        return replace(self, **changes)


@dataclass(frozen=True, eq=False)
class SimulationResult:
    r"""The samples of a closed-loop run, one row per control period, and its measures.

    Rows are taken at the control instants :math:`t_k = k/f_c`, before the control of that
    period is applied. ``e``, ``s``, ``v`` and ``dhat`` are in output coordinates (every DoF
    for a fully actuated robot); ``u`` is per actuated input.

    Attributes:
        scenario: the scenario's name.
        law: the control law.
        robot: the robot's name.
        output_names: names of the output coordinates (joint names, suffixed for multi-DoF).
        input_names: names of the actuated inputs.
        control_rate: controller rate [Hz].
        window_start: start of the metric window [s].
        settle_tol: tolerance of :meth:`settle_time` [rad].
        t: sample times (N,) [s].
        q, dq: true plant state (N, nq), (N, nv).
        qd, dqd, ddqd: the reference (N, nq), (N, nv), (N, nv).
        e: tracking error :math:`q \ominus q_d` as the controller saw it (N, n_out) [rad].
        s: sliding variable (N, n_out) [rad/s].
        v: commanded output acceleration (N, n_out) [rad/s²].
        u: controller output, in the input's units (N, n_in).
        tau: generalized force applied by the actuators (N, nv) [N m].
        dhat: :math:`\hat D` in use (N, n_out), or None for laws without adaptation.
        switched: barrier phase per output (N, n_out), or None.
        guard_events: barrier guard events per output at the end, or None.
        singular: near-singular underactuated steps (N,) bool.
        status: ``"ok"`` or ``"diverged"`` (the run stopped early).
        message: what happened, for a person.
        gains: the law's gains by name (the gains dataclass of a named law, else
            ``Law.parameters()``), JSON-ready.
        known: what the controller compensated (see :class:`tsmc.TSMCController`).
        printed_lambda: whether the controller used the printed λq̇ (an erratum).
        substeps: RK4 steps per control period.
        duration: the simulated time asked for [s] (the run is shorter if it diverged).
        mass_scale: the plant's mass scale (model mismatch).
        link_mass_scale: the plant's mass scale per moving body, or None.
        payload: the plant's payload (``mass``, ``joint``, ``position``), or None.
        noise: standard deviations of the noise on the measured q and dq.
        torque_limit: whether the plant clipped the actuator torques at their limits.
        singular_events: near-singular underactuated steps of the run.
        input_unit: the unit of ``u``.
        robot_source: where the robot came from (``Robot.source``; a URDF file's absolute
            path).
        urdf: the URDF text of a robot loaded from a string (to draw it again), else None.
        output_q_indices: per output, its configuration index (None for joints with
            nq != 1), to plot the output's configuration.
        controller_options: the controller's options as it used them, for those it has
            as attributes among ``discretization``, ``estimator``, ``tde_tau``,
            ``coulomb_from``, ``known_forces`` (by name: a function's ``module.qualname``,
            another callable's repr; None if none), ``saturate``, ``backend`` (the backend
            actually running).
        encoder_resolution: the encoders' count size (a float, or one per joint), or None.
        plant: the plant's engine, ``"pinocchio"`` or ``"mujoco"`` (``"mujoco:PATH"`` for a
            user's MJCF).
        tracking_tol: the largest |e| over the metric window of a run that tracks (see
            :attr:`verdict`) [rad, or m for a prismatic output].
        input_limit: per actuated input, its effort limit in the input's units (the URDF's
            effort limit divided by the scenario's input gain); inf where the URDF gives none;
            empty if the scenario's limits are not ratings (``Scenario.rated_limits``).
        output_units: per output, ``"rad"`` or ``"m"`` (prismatic), the unit of ``e``; ``s``
            is in it per second, ``v`` and ``dhat`` per second squared.
        input_units: per actuated input, the unit of ``u`` (``"N m"``, ``"N"`` for a
            prismatic joint, or the scenario's ``input_unit``).
    """

    scenario: str
    law: str
    robot: str
    output_names: tuple[str, ...]
    input_names: tuple[str, ...]
    control_rate: float
    window_start: float
    settle_tol: float
    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    qd: np.ndarray
    dqd: np.ndarray
    ddqd: np.ndarray
    e: np.ndarray
    s: np.ndarray
    v: np.ndarray
    u: np.ndarray
    tau: np.ndarray
    dhat: np.ndarray | None
    switched: np.ndarray | None
    guard_events: np.ndarray | None
    singular: np.ndarray
    status: str = "ok"
    message: str = ""
    gains: dict[str, Any] = field(default_factory=dict)
    known: tuple[str, ...] = ()
    printed_lambda: bool = False
    substeps: int = 1
    duration: float = 0.0
    mass_scale: float = 1.0
    link_mass_scale: dict[str, float] | None = None
    payload: dict[str, Any] | None = None
    noise: tuple[float, float] = (0.0, 0.0)
    torque_limit: bool = False
    singular_events: int = 0
    input_unit: str = "N m"
    robot_source: str = ""
    urdf: str | None = None
    output_q_indices: tuple[int | None, ...] = ()
    controller_options: dict[str, Any] = field(default_factory=dict)
    encoder_resolution: float | tuple[float, ...] | None = None
    plant: str = "pinocchio"
    tracking_tol: float = 0.01
    input_limit: tuple[float, ...] = ()
    output_units: tuple[str, ...] = ()
    input_units: tuple[str, ...] = ()

    _METADATA: ClassVar[tuple[str, ...]] = (
        "gains",
        "known",
        "printed_lambda",
        "substeps",
        "duration",
        "mass_scale",
        "link_mass_scale",
        "payload",
        "noise",
        "torque_limit",
        "singular_events",
        "input_unit",
        "robot_source",
        "urdf",
        "output_q_indices",
        "controller_options",
        "encoder_resolution",
        "plant",
        "tracking_tol",
        "input_limit",
        "output_units",
        "input_units",
    )

    @property
    def info(self) -> dict[str, Any]:
        """The run's metadata fields (``gains`` … ``encoder_resolution``) as a JSON-ready dict."""
        info = _jsonable({name: getattr(self, name) for name in self._METADATA})
        info["input_limit"] = [x if math.isfinite(x) else None for x in info["input_limit"]]
        return info

    @property
    def ok(self) -> bool:
        """True if the run went to the end without diverging."""
        return self.status == "ok"

    @property
    def tracking(self) -> bool:
        """Whether the run tracked its reference.

        True if it went to the end and max|e| ≤ ``tracking_tol`` on every output over the
        metric window.
        """
        if not self.ok:
            return False
        worst = self.max_error()
        finite = bool(worst.size) and bool(np.all(np.isfinite(worst)))
        return finite and bool(np.all(worst <= self.tracking_tol))

    def limit_ratio(self) -> np.ndarray:
        """Per input, the largest commanded |u| of the whole run over its effort limit.

        NaN where the input has no limit (or the result records none).
        """
        peak = self.peak_abs_u()
        if len(self.input_limit) != peak.size:
            return np.full(peak.size, np.nan)
        limit = np.asarray(self.input_limit, dtype=float)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(np.isfinite(limit) & (limit > 0), peak / limit, np.nan)

    @property
    def within_limits(self) -> bool | None:
        """Whether the commanded |u| stayed within every input's effort limit.

        Over the whole run, transient included; None if no input has a limit.
        """
        ratio = self.limit_ratio()
        known = ratio[np.isfinite(ratio)]
        return None if known.size == 0 else bool(np.all(known <= 1.0))

    @property
    def verdict(self) -> str:
        """``"diverged"``, ``"tracking"`` or ``"not tracking"`` (see :attr:`tracking`)."""
        if not self.ok:
            return "diverged"
        return "tracking" if self.tracking else "not tracking"

    def verdict_text(self) -> str:
        """The verdict and the effort limits, for a person.

        For example ``"not tracking (max|e| 0.79 rad on joint6, tolerance 0.01); 20x the
        effort limit on joint1"``. A barrier law's guard events are named too: the barrier
        did not keep |s| < ε for that run (see :mod:`tsmc.barrier`), whatever the error.
        """
        text = self.verdict
        if text == "not tracking":
            worst = self.max_error()
            if worst.size and np.any(np.isfinite(worst)):
                i = int(np.nanargmax(worst))
                unit = self.output_units[i] if len(self.output_units) > i else "rad"
                text += (
                    f" (max|e| {worst[i]:.3g} {unit} on {self.output_names[i]}, tolerance "
                    f"{self.tracking_tol:g})"
                )
        ratio = self.limit_ratio()
        if np.any(ratio > 1.0):
            i = int(np.nanargmax(ratio))
            text += f"; {ratio[i]:.3g}x the effort limit on {self.input_names[i]}"
        elif self.within_limits:
            text += "; within the effort limits"
        events = self.guard_events
        if events is not None and np.any(events > 0):
            where = ", ".join(
                f"{int(n)} on {name}"
                for n, name in zip(events, self.output_names, strict=True)
                if n > 0
            )
            text += f"; barrier guard events (|s| >= eps after the switch): {where}"
        return text

    # --- measures (see tsmc.metrics for the definitions) ------------------------------------

    def _start(self, window_start: float | None) -> float:
        return self.window_start if window_start is None else window_start

    def rms_error(self, window_start: float | None = None) -> np.ndarray:
        """RMS of the tracking error per output over the window [rad]."""
        return metrics.rms(self.t, self.e, self._start(window_start))

    def max_error(self, window_start: float | None = None) -> np.ndarray:
        """Largest |e| per output over the window [rad]."""
        return metrics.max_abs(self.t, self.e, self._start(window_start))

    def settle_time(self, tol: float | None = None) -> float:
        """Time after which |e| < tol on every output until the end (NaN: never) [s]."""
        return metrics.final_time_below(self.t, self.e, self.settle_tol if tol is None else tol)

    def reaching_time(self, tol: float = 0.01) -> np.ndarray:
        """Per output, time after which |s| < tol until the end (NaN: never) [s]."""
        return metrics.final_time_below(self.t, self.s, tol, all_columns=False)

    def tv_per_s(self, window_start: float | None = None) -> np.ndarray:
        """Total variation of u per second over the window (chattering) [u/s]."""
        return metrics.total_variation_per_second(self.t, self.u, self._start(window_start))

    def hf_fraction(self, cutoff: float = 50.0, window_start: float | None = None) -> np.ndarray:
        """Fraction of the energy of u (mean removed) above ``cutoff`` Hz over the window."""
        return metrics.hf_fraction(self.t, self.u, cutoff, self._start(window_start))

    def effort(self, window_start: float | None = None) -> np.ndarray:
        """Control effort ∫u² dt per input over the window [u² s]."""
        return metrics.control_effort(self.t, self.u, self._start(window_start))

    def max_abs_u(self, window_start: float | None = None) -> np.ndarray:
        """Largest |u| per input over the window."""
        return metrics.max_abs(self.t, self.u, self._start(window_start))

    def peak_abs_u(self) -> np.ndarray:
        """Largest |u| per input over the whole run, transient included."""
        return metrics.max_abs(self.t, self.u, -np.inf)

    def final_dhat(self) -> np.ndarray | None:
        r"""The last :math:`\hat D` per output, or None for laws without adaptation."""
        return None if self.dhat is None or len(self.dhat) == 0 else self.dhat[-1].copy()

    def summary(self) -> dict[str, Any]:
        """The measures as a JSON-ready dict (NaN becomes None)."""

        def clean(x):
            if x is None:
                return None
            array = np.asarray(x, dtype=float)
            values = [None if not math.isfinite(v) else float(v) for v in array.ravel()]
            return values[0] if array.ndim == 0 else values

        return {
            "status": self.status,
            "message": self.message,
            "verdict": self.verdict,
            "tracking": self.tracking,
            "tracking_tol": self.tracking_tol,
            "within_limits": self.within_limits,
            "limit_ratio": clean(self.limit_ratio()),
            "rms_error": clean(self.rms_error()),
            "max_error": clean(self.max_error()),
            "settle_time": clean(self.settle_time()),
            "reaching_time": clean(self.reaching_time()),
            "tv_per_s": clean(self.tv_per_s()),
            "hf_fraction": clean(self.hf_fraction()),
            "effort": clean(self.effort()),
            "max_abs_u": clean(self.max_abs_u()),
            "peak_abs_u": clean(self.peak_abs_u()),
            "final_Dhat": clean(self.final_dhat()),
            "guard_events": None
            if self.guard_events is None
            else [int(x) for x in self.guard_events],
            "singular_steps": int(np.count_nonzero(self.singular)),
        }

    # --- export -----------------------------------------------------------------------------

    _ARRAYS = ("t", "q", "dq", "qd", "dqd", "ddqd", "e", "s", "v", "u", "tau", "singular")
    _OPTIONAL = ("dhat", "switched", "guard_events")

    def to_npz(self, path: str | Path, *, overwrite: bool = False) -> Path:
        """Save every array and the metadata to ``path``; :meth:`from_npz` reads it.

        ``.npz`` is appended to a name without it, as numpy does. Returns the file's path.

        Raises:
            ResultFileError: the file exists (and ``overwrite`` is false) or cannot be written.
        """
        path = _result_path(path, ".npz", overwrite)
        arrays = {name: getattr(self, name) for name in self._ARRAYS}
        for name in self._OPTIONAL:
            value = getattr(self, name)
            if value is not None:
                arrays[name] = value
        meta = {
            name: getattr(self, name)
            for name in (
                "scenario",
                "law",
                "robot",
                "output_names",
                "input_names",
                "control_rate",
                "window_start",
                "settle_tol",
                "status",
                "message",
            )
        }
        meta.update(self.info)
        try:
            np.savez_compressed(path, meta=np.array(json.dumps(meta)), **arrays)
        except OSError as exc:
            raise ResultFileError(path, f"cannot write: {exc.strerror or exc}") from None
        return path

    @classmethod
    def from_npz(cls, path: str | Path) -> SimulationResult:
        """Load a result saved by :meth:`to_npz`.

        Raises:
            ResultFileError: the file is missing, unreadable, or not a result of tsmc.
        """
        try:
            with np.load(Path(path), allow_pickle=False) as archive:
                meta = json.loads(str(archive["meta"]))
                arrays = {name: archive[name] for name in archive.files if name != "meta"}
        except FileNotFoundError:
            raise ResultFileError(path, "no such file") from None
        except (OSError, ValueError, KeyError, EOFError) as exc:  # zip, pickle, json or key
            raise ResultFileError(
                path, f"not a result saved by SimulationResult.to_npz ({type(exc).__name__})"
            ) from None
        for name in cls._OPTIONAL:
            arrays.setdefault(name, None)
        meta.update(meta.pop("info", {}))  # a file of tsmc 0.1 keeps the metadata in "info"
        for name in (
            "output_names",
            "input_names",
            "known",
            "noise",
            "output_q_indices",
            "output_units",
            "input_units",
        ):
            if name in meta:
                meta[name] = tuple(meta[name])
        if "input_limit" in meta:  # JSON has no inf: to_npz writes None
            meta["input_limit"] = tuple(math.inf if x is None else x for x in meta["input_limit"])
        if isinstance(meta.get("encoder_resolution"), list):
            meta["encoder_resolution"] = tuple(meta["encoder_resolution"])
        names = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in meta.items() if k in names}, **arrays)

    def to_csv(self, path: str | Path, *, overwrite: bool = False) -> Path:
        """Write one row per sample: t, then q, qd, e, s, v, dhat, u per coordinate.

        Raises:
            ResultFileError: the file exists (and ``overwrite`` is false) or cannot be written.
        """
        path = _result_path(path, "", overwrite)
        columns = [("t", self.t[:, None])]
        columns += [(f"q[{i}]", self.q[:, [i]]) for i in range(self.q.shape[1])]
        columns += [(f"qd[{i}]", self.qd[:, [i]]) for i in range(self.qd.shape[1])]
        for name, array in (("e", self.e), ("s", self.s), ("v", self.v), ("dhat", self.dhat)):
            if array is not None:
                columns += [
                    (f"{name}[{n}]", array[:, [i]]) for i, n in enumerate(self.output_names)
                ]
        columns += [(f"u[{n}]", self.u[:, [i]]) for i, n in enumerate(self.input_names)]
        data = np.hstack([c for _, c in columns])
        header = ",".join(name for name, _ in columns)
        try:
            np.savetxt(path, data, delimiter=",", header=header, comments="", fmt="%.10g")
        except OSError as exc:
            raise ResultFileError(path, f"cannot write: {exc.strerror or exc}") from None
        return path


# What a plant without forward dynamics at q0 is told to do (see check_inertia).
_NO_FORWARD_DYNAMICS = (
    "simulate cannot integrate it: give the links an <inertial> or add rotor inertia "
    "(load_robot(..., armature=...))"
)

# RK4's stability interval on the negative real axis is about [-2.785, 0] and on the imaginary
# axis about [-2.83i, 2.83i]; a margin keeps the integration accurate, not just bounded.
_RK4_SAFE_STEP = 2.0


def stable_substeps(plant: _Plant, q: np.ndarray, dt: float) -> int:
    r"""RK4 steps per control period so that the plant's fastest passive mode is integrated.

    Small links with URDF damping are stiff: a wrist of inertia 1e-4 kg m² with damping
    2 N m s/rad relaxes in 50 µs, and RK4 at 1 ms would blow up. The fastest rates are the
    eigenvalues of :math:`M^{-1}F_d` (viscous) and the square roots of those of
    :math:`M^{-1}K` (springs) at ``q``; the step h is chosen with :math:`h\,\lambda_{max} \le 2`.

    Raises:
        SingularInertiaError: M(q) is singular or nearly so (see :func:`tsmc.robot.check_inertia`):
            the plant has no forward dynamics there.
    """
    check_inertia(plant.model, q, source="the plant", where="q0", remedy=_NO_FORWARD_DYNAMICS)
    M = pin.crba(plant.model, plant.data, q)
    M = np.triu(M) + np.triu(M, 1).T
    Minv = np.linalg.inv(M)
    rate = 0.0
    if np.any(plant.damping):
        rate = max(rate, float(np.max(np.real(np.linalg.eigvals(Minv * plant.damping)))))
    if plant.stiffness is not None and np.any(plant.stiffness):
        omega2 = np.max(np.real(np.linalg.eigvals(Minv * plant.stiffness)))
        rate = max(rate, math.sqrt(max(float(omega2), 0.0)))
    return max(1, math.ceil(dt * rate / _RK4_SAFE_STEP))


def _warn_stiff_joints(plant: _Plant, q: np.ndarray, dt: float) -> None:
    """Warn about joints whose viscous damping outruns a sampled-data torque controller.

    With zero-order hold, a joint of inertia I and damping c reaches its terminal speed in
    about I/c; when that is shorter than the control period, a torque command changes the
    speed by about (I/c)·v per period instead of dt·v, and no torque-level law can track it.
    This is nearly always a URDF without armature (reflected rotor inertia).

    Raises:
        SingularInertiaError: M(q) is singular or nearly so: the plant cannot be simulated
            (checked here too, since ``stable_substeps`` is skipped when substeps are given).
    """
    check_inertia(plant.model, q, source="the plant", where="q0", remedy=_NO_FORWARD_DYNAMICS)
    if not np.any(plant.damping):
        return
    time_constant = _damping_time_constants(plant, q)
    stiff = np.flatnonzero(time_constant < dt)
    if stiff.size:
        names = ", ".join(
            f"{_dof_name(plant.model, i)} ({time_constant[i] * 1e6:.0f} µs)" for i in stiff
        )
        warn(
            f"joints whose damping time constant I/c is shorter than the control period "
            f"({dt * 1e3:g} ms): {names}; a sampled-data torque controller cannot track them "
            "well. The URDF probably lacks armature: load_robot(..., armature=...) adds it.",
            TsmcWarning,
        )


def _damping_time_constants(plant: _Plant, q: np.ndarray) -> np.ndarray:
    """Per DoF, I/c: its inertia M_ii(q) over its viscous damping (inf where undamped) [s]."""
    M = pin.crba(plant.model, plant.data, q)
    with np.errstate(divide="ignore"):
        return np.where(plant.damping > 0, np.diag(M) / plant.damping, np.inf)


# More RK4 steps per control period than this is a run worth warning about before it starts.
LONG_RUN_SUBSTEPS = 20


def _warn_long_run(plant: _Plant, q: np.ndarray, dt: float, substeps: int) -> None:
    """Warn, before it starts, about a run whose plant needs many RK4 steps per period.

    Each substep costs four forward-dynamics calls: 810 substeps (the Allegro hand's
    fingertips at 1 kHz) make a run some hundred times slower than one substep would. The
    message names the joint with the shortest damping time constant I/c and the ways out.
    """
    if substeps <= LONG_RUN_SUBSTEPS:
        return
    why = ""
    if np.any(plant.damping):
        time_constant = _damping_time_constants(plant, q)
        i = int(np.argmin(time_constant))
        why = (
            f" (the fastest passive mode: joint {_dof_name(plant.model, i)!r}, damping time "
            f"constant I/c = {time_constant[i] * 1e6:.3g} µs)"
        )
    warn(
        f"the plant needs {substeps} RK4 steps per control period of {dt * 1e3:g} ms{why}: "
        f"{4 * substeps} forward-dynamics calls per period, so this run will take long. Ways "
        "out: add the drives' reflected inertia (load_robot(..., armature=...), tsmc run "
        "--armature), which real arms have and URDFs omit; or pass substeps= yourself (RK4 "
        "may then be unstable on that joint).",
        TsmcWarning,
    )


# Keyword arguments of TSMCController that simulate sets itself, and why.
_SIMULATE_SETS = {
    "known": "simulate takes it from the scenario: set Scenario.known",
    "actuated": "simulate takes it from the scenario: set Scenario.actuated",
    "outputs": "simulate takes it from the scenario: set Scenario.outputs",
    "dt": "simulate sets it from the control rate: give control_rate= instead",
}

# The controller's options recorded in SimulationResult.controller_options (those it has).
_RECORDED_OPTIONS = (
    "discretization",
    "estimator",
    "tde_tau",
    "coulomb_from",
    "known_forces",
    "saturate",
    "backend",
)


def controller_option_names() -> tuple[str, ...]:
    """The options :func:`simulate` passes on to :class:`tsmc.TSMCController`.

    Every keyword-only parameter of ``TSMCController.__init__`` (read from its signature, so
    the list follows the controller) except those simulate sets itself: ``known``,
    ``actuated``, ``outputs`` (from the scenario) and ``dt`` (from the control rate).
    """
    parameters = inspect.signature(TSMCController.__init__).parameters.values()
    return tuple(
        p.name for p in parameters if p.kind is p.KEYWORD_ONLY and p.name not in _SIMULATE_SETS
    )


def _split_options(
    law: str | Law, given: Mapping[str, Any], scenario: Scenario
) -> tuple[dict[str, Any], dict[str, Any]]:
    """``(options, gains)`` of simulate's keyword arguments, each name checked.

    Options override the scenario's ``controller_options``; a name simulate sets itself is an
    :class:`InvalidInputError`, a name that is neither an option nor a gain of the law an
    :class:`InvalidGainError`, both naming it.
    """
    for name in scenario.controller_options:
        if name in _SIMULATE_SETS:
            raise InvalidInputError(
                "controller_options", f"{name!r} is not an option here: {_SIMULATE_SETS[name]}"
            )
    names = controller_option_names()
    options, gains = {}, {}
    for name, value in given.items():
        if name in _SIMULATE_SETS:
            raise InvalidInputError(name, _SIMULATE_SETS[name])
        (options if name in names else gains)[name] = value
    spec = REGISTRY.get(law) if isinstance(law, str) else None
    if isinstance(law, Law) or spec is not None:  # (an unknown law name: the controller says)
        gain_names = () if spec is None else tuple(f.name for f in fields(spec.gains))
        for name in gains:
            if name not in gain_names:
                whose = (
                    "a law object carries its own gains (set them on the object)"
                    if spec is None
                    else f"law {law!r} has no such gain (its gains: {', '.join(gain_names)})"
                )
                raise InvalidGainError(
                    name,
                    f"{whose}, and TSMCController has no such option (its options: "
                    f"{', '.join(names)})",
                )
    return {**scenario.controller_options, **options}, gains


def simulate(
    scenario: Scenario,
    law: str | Law = "barrier",
    *,
    controller: TSMCController | None = None,
    duration: float | None = None,
    control_rate: float | None = None,
    substeps: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    plant: str | None = None,
    **options: Any,
) -> SimulationResult:
    """Run ``law`` on ``scenario`` in closed loop and return every sample and its measures.

    Args:
        scenario: the robot, plant, task and timing.
        law: the control law, a name or a :class:`tsmc.Law` object (ignored if
            ``controller`` is given); the scenario's gains apply to a named law only.
        controller: a controller of your own (its robot must be the scenario's); it is
            ``reset()`` first, and no ``**options`` may be given beside it. Default:
            ``TSMCController(scenario.robot, law, ...)`` with the scenario's known terms,
            actuation, controller options and gains for ``law``, updated by ``options``.
        duration: override of the scenario's duration [s].
        control_rate: override of the scenario's controller rate [Hz].
        substeps: override of the scenario's integrator steps per control period (RK4 steps
            on tsmc's plant, MuJoCo steps on MuJoCo's).
        progress: called as ``progress(step, n_steps)`` every control period (e.g. a
            progress bar's update).
        plant: override of the scenario's physics engine, ``"pinocchio"`` (tsmc's plant:
            ABA and RK4, :mod:`tsmc.plant`) or ``"mujoco"`` (:mod:`tsmc.mujoco`, the extra
            ``pin-tsmc[mujoco]``).
        **options: gains for ``law``, on top of the scenario's, and options of
            :class:`tsmc.TSMCController` (``saturate``, ``coulomb_from``, ``backend``,
            ``printed_lambda``, ...: every keyword-only parameter of its constructor but
            ``known``, ``actuated``, ``outputs`` and ``dt``, see
            :func:`controller_option_names`), on top of ``scenario.controller_options``.

    Returns:
        The result; a run that diverges (a non-finite state, a joint faster than
        ``scenario.max_speed``, or a controller error on such a state) stops early with
        ``status == "diverged"`` and a message naming the joint and the time.

    Raises:
        InvalidInputError: a bad duration, rate, substeps, initial state, plant or encoder
            setting, a keyword argument simulate sets itself (``known``, ``actuated``,
            ``outputs``, ``dt``), or a controller option beside ``controller=`` (it is
            already built).
        InvalidGainError: a keyword argument that is neither an option of the controller
            nor a gain of the law, a gain beside ``controller=``, or a gain out of range (the
            controller checks the values).
        SingularInertiaError: the plant's M(q0) is singular or nearly so (a robot loaded with
            ``allow_singular=True``): it has no forward dynamics.
    """
    duration = scenario.duration if duration is None else float(duration)
    rate = scenario.control_rate if control_rate is None else float(control_rate)
    substeps = scenario.substeps if substeps is None else substeps
    engine = scenario.plant if plant is None else plant
    if engine not in PLANTS:
        raise InvalidInputError("plant", f"expected one of {', '.join(PLANTS)}, got {engine!r}")
    if scenario.mjcf is not None and engine != "mujoco":
        raise InvalidInputError("mjcf", "an MJCF is a MuJoCo plant: give plant='mujoco' too")
    if not (math.isfinite(duration) and duration > 0):
        raise InvalidInputError("duration", f"expected a time > 0 in seconds, got {duration}")
    if not (math.isfinite(rate) and rate > 0):
        raise InvalidInputError("control_rate", f"expected a rate > 0 in Hz, got {rate}")
    dt = 1.0 / rate
    if substeps is not None and not (isinstance(substeps, int | np.integer) and substeps >= 1):
        raise InvalidInputError("substeps", f"expected an integer >= 1, got {substeps!r}")

    if controller is None:
        options, gains = _split_options(law, options, scenario)
        controller = TSMCController(
            load_robot(scenario.robot),
            law,
            known=scenario.known,
            actuated=scenario.actuated,
            outputs=scenario.outputs,
            dt=dt,
            **options,
            **{**scenario.gains_for(law), **gains},
        )
    else:
        for name in options:  # nothing can reach a controller that is already built
            if name in _SIMULATE_SETS:
                raise InvalidInputError(name, _SIMULATE_SETS[name])
            if name in controller_option_names():
                raise InvalidInputError(
                    name,
                    "controller= is already built: give its options to TSMCController(...), "
                    "or leave controller= out",
                )
            raise InvalidGainError(
                name,
                "controller= is already built: give its gains to TSMCController(...), or "
                "leave controller= out",
            )
        controller.reset()
    robot = controller.robot
    model = robot.model
    q = pin.neutral(model) if scenario.q0 is None else np.array(scenario.q0, dtype=float)
    if q.shape != (model.nq,):
        raise InvalidInputError("q0", f"expected shape ({model.nq},), got {q.shape}")
    if engine == "mujoco":
        from .plants.mujoco import MujocoPlant, substeps_for

        if scenario.mjcf is None:  # the URDF's inertias and damping: tsmc's own checks apply
            _warn_stiff_joints(_Plant(scenario, robot, controller.actuated), q, dt)
        plant = MujocoPlant(scenario, robot, controller.actuated)
        if substeps is None:
            substeps = substeps_for(plant, q, dt)
    else:
        # The plant runs compiled when the controller does (same results, see tsmc.plant).
        plant = _Plant(
            scenario, robot, controller.actuated, backend=getattr(controller, "backend", "python")
        )
        if substeps is None:
            substeps = stable_substeps(plant, q, dt)
            _warn_long_run(plant, q, dt, substeps)
        _warn_stiff_joints(plant, q, dt)
    n_out, n_in = controller.n_outputs, controller.n_inputs
    kappa = (
        np.ones(n_in)
        if scenario.input_gain is None
        else np.broadcast_to(np.asarray(scenario.input_gain, float), (n_in,)).copy()
    )

    dq = np.zeros(model.nv) if scenario.dq0 is None else np.array(scenario.dq0, dtype=float)
    if dq.shape != (model.nv,):
        raise InvalidInputError("dq0", f"expected shape ({model.nv},), got {dq.shape}")
    reference = scenario.reference or _Hold(q.copy(), model.nv)
    rng = np.random.default_rng(scenario.seed)
    encoders = (
        None
        if scenario.encoder_resolution is None
        else _Encoders(model, scenario.encoder_resolution)
    )

    n_steps = round(duration * rate)
    if n_steps < 1:
        raise InvalidInputError(
            "duration", f"{duration} s is shorter than one control period ({dt} s)"
        )
    # A reference that can be sampled at every control instant at once is (see
    # tsmc.trajectories): the loop then reads rows, and the recorder keeps the arrays.
    sample = getattr(reference, "sample", None)
    samples = None if sample is None else sample(np.arange(n_steps) * dt)
    rec = _Recorder(n_steps, model.nq, model.nv, n_out, n_in, controller, dt, samples)
    if samples is not None:
        sampled_qd, sampled_dqd, sampled_ddqd = samples
    status, message = "ok", f"ran {duration:g} s at {rate:g} Hz"
    tau_full = np.zeros(model.nv)
    unit_gain = bool(np.all(kappa == 1.0))  # u = torque / κ and κ u are then the torque itself
    every_joint = n_in == model.nv and bool(np.all(controller.actuated == np.arange(model.nv)))
    noise_q, noise_dq, max_speed = scenario.noise_q, scenario.noise_dq, scenario.max_speed
    compute, record, actuated = controller.compute, rec.record, controller.actuated
    plant.start(q, dq)
    for k in range(n_steps):
        t = k * dt
        if samples is None:
            qd, dqd, ddqd = reference(t)
        else:
            qd, dqd, ddqd = sampled_qd[k], sampled_dqd[k], sampled_ddqd[k]
        q_meas, dq_meas = q, dq
        if noise_q:
            q_meas = plant.integrate(q, rng.normal(0.0, noise_q, model.nv), 1.0)
        if noise_dq:
            dq_meas = dq + rng.normal(0.0, noise_dq, model.nv)
        if encoders is not None:
            q_meas = encoders(q_meas)
        try:
            torque = compute(q_meas, dq_meas, qd, dqd, ddqd, dt)
        except TsmcError as exc:
            status, message = "diverged", f"controller refused the state at t = {t:.4g} s: {exc}"
            rec.n = k
            break
        if unit_gain:
            u = applied = torque
        else:
            u = torque / kappa
            applied = kappa * u
        if every_joint:
            tau_full = applied
        else:
            tau_full[:] = 0.0
            tau_full[actuated] = applied
        # The torque held over the period, clipped at the limits if the plant has them.
        record(k, q, dq, qd, dqd, ddqd, u, plant.hold(tau_full), controller)
        q, dq, suspect = plant.advance(t, dt, substeps)
        if suspect and (bad := _divergence(q, dq, max_speed, plant)) is not None:
            status = "diverged"
            if bad == _ENGINE:
                message = (
                    f"diverged at t = {t + dt:.4g} s: MuJoCo found the acceleration not finite "
                    "or huge (and reset its state)"
                )
            elif bad < 0:
                message = f"diverged at t = {t + dt:.4g} s: the configuration is not finite"
            else:
                message = (
                    f"diverged at t = {t + dt:.4g} s: joint {_dof_name(model, bad)!r} "
                    f"(velocity {dq[bad]:.3g} rad/s)"
                )
            rec.n = k + 1
            break
        if progress is not None:
            progress(k + 1, n_steps)
    else:
        rec.n = n_steps

    output_names = tuple(_dof_name(model, i) for i in controller.outputs)
    input_names = tuple(_dof_name(model, i) for i in controller.actuated)
    gains = controller.law.parameters() if controller.gains is None else vars(controller.gains)
    metadata = {
        "gains": _jsonable(gains),
        "known": tuple(sorted(controller.known)),
        "printed_lambda": controller.printed_lambda,
        "substeps": int(substeps),
        "duration": duration,
        "mass_scale": scenario.mass_scale,
        "link_mass_scale": None
        if not scenario.link_mass_scale
        else {str(k): float(v) for k, v in scenario.link_mass_scale.items()},
        "payload": None if scenario.payload is None else _jsonable(vars(scenario.payload)),
        "noise": (scenario.noise_q, scenario.noise_dq),
        "torque_limit": scenario.torque_limit,
        "singular_events": int(controller.state.singular_events),
        "input_unit": scenario.input_unit,
        # a URDF file by its absolute path: the result replays from any directory
        "robot_source": str(Path(robot.source).resolve())
        if Path(robot.source).is_file()
        else robot.source,
        "urdf": robot.urdf if robot.source == "<URDF string>" else None,
        "output_q_indices": tuple(_q_index(model, i) for i in controller.outputs),
        "controller_options": _jsonable(
            {
                name: getattr(controller, name)
                for name in _RECORDED_OPTIONS
                if hasattr(controller, name)
            }
        ),
        "encoder_resolution": None if encoders is None else encoders.recorded,
        "plant": f"mujoco:{scenario.mjcf}" if engine == "mujoco" and scenario.mjcf else engine,
        "tracking_tol": float(
            scenario.settle_tol if scenario.tracking_tol is None else scenario.tracking_tol
        ),
        "input_limit": tuple(
            # (Pinocchio's "no limit" of a model built in code is 1.8e308, not inf)
            float(x) if x < 1e300 else math.inf
            for x in controller.effort_limit / np.abs(np.where(kappa == 0, 1.0, kappa))
        )
        if scenario.rated_limits
        else (),
        "output_units": tuple(_dof_unit(model, i) for i in controller.outputs),
        "input_units": tuple(
            scenario.input_unit
            if scenario.input_unit != "N m"  # the scenario's own unit (the pendulum's volts)
            else ("N" if _dof_unit(model, i) == "m" else "N m")
            for i in controller.actuated
        ),
    }
    result = rec.result(
        scenario=scenario.name,
        law=controller.law_name,
        robot=robot.name,
        output_names=output_names,
        input_names=input_names,
        control_rate=rate,
        window_start=scenario.window_start,
        settle_tol=scenario.settle_tol,
        status=status,
        message=message,
        **metadata,
    )
    _warn_guard_events(controller, result, dt)
    return result


def _warn_guard_events(controller: TSMCController, result: SimulationResult, dt: float) -> None:
    """Warn when the barrier let |s| reach ε after its switch: the scenario broke it.

    Sampled, the barrier holds only ε > T(1 + |d|)²/2 (explicit) or T|d| below about
    √(εT) − T/2 (implicit, see docs/discretization.md); the controller alone cannot know d.
    """
    events, barrier = result.guard_events, controller.law.barrier
    if events is None or barrier is None or not np.any(events > 0):
        return
    n = controller.n_outputs
    hit = np.flatnonzero(events > 0)
    where = ", ".join(f"{int(events[i])} on {result.output_names[i]}" for i in hit)
    eps = np.broadcast_to(np.asarray(barrier.eps, dtype=float), (n,))[hit]
    if controller.discretization == "explicit":
        limit = barrier.stable_disturbance(dt, n)[hit]
        why = (
            f"sampled at dt = {dt:g} s the barrier (eps = {_numbers(eps)}) holds only "
            f"|d| < sqrt(2 eps/dt) - 1 = {_numbers(limit)} rad/s^2 (eps > dt (1 + |d|)^2 / 2, "
            "see tsmc.barrier)"
        )
        fix = "raise eps or the rate, or use discretization='implicit' with estimator='tde'"
    else:
        margin = np.sqrt(eps * dt) - dt / 2
        why = (
            f"the implicit barrier keeps the nominal next s only {_numbers(margin)} rad/s inside "
            "eps, and dt |d| above that pushes s out"
        )
        fix = "raise eps or the rate" + (
            "" if controller.estimator == "tde" else ", or add estimator='tde'"
        )
    if controller.saturate:
        why += "; clipping at the effort limits (saturate=True) also lets |s| pass eps"
    warn(
        f"{controller.law_name}: |s| reached eps after the barrier's switch (guard events: "
        f"{where}); {why}: {fix}",
        TsmcWarning,
    )


def _numbers(values: np.ndarray) -> str:
    """One number if all equal, else a list, 3 significant digits."""
    unique = sorted(set(float(f"{v:.3g}") for v in values))
    return f"{unique[0]:g}" if len(unique) == 1 else "[" + ", ".join(f"{v:g}" for v in unique) + "]"


class _Encoders:
    """Position encoders: the measured configuration rounded to whole counts.

    A coordinate of a 1-DoF joint with nq = 1 (revolute, prismatic) becomes
    ``round(q / res) * res``; a continuous joint's (cos θ, sin θ) becomes that of θ so rounded,
    θ = atan2(sin, cos). Joints of more than one DoF are refused.
    """

    def __init__(self, model: pin.Model, resolution: Any) -> None:
        joints = [model.joints[j] for j in range(1, model.njoints)]
        for j, joint in enumerate(joints, start=1):
            if joint.nv != 1:
                raise InvalidInputError(
                    "encoder_resolution",
                    f"joint {model.names[j]!r} has {joint.nv} DoFs: encoders are modelled on "
                    "1-DoF joints only",
                )
        try:
            res = np.array(resolution, dtype=float)
        except (TypeError, ValueError):
            raise InvalidInputError(
                "encoder_resolution", f"expected a size in rad per count, got {resolution!r}"
            ) from None
        n = len(joints)
        if res.ndim > 1 or (res.ndim == 1 and res.shape != (n,)):
            raise InvalidInputError(
                "encoder_resolution",
                f"expected a scalar or one value per joint ({n}), got shape {res.shape}",
            )
        if not (np.all(np.isfinite(res)) and np.all(res > 0)):
            raise InvalidInputError(
                "encoder_resolution",
                f"expected finite sizes > 0 (rad per count), got {res.tolist()}",
            )
        self.recorded: float | tuple[float, ...] = (
            float(res) if res.ndim == 0 else tuple(float(x) for x in res)
        )
        per_joint = np.broadcast_to(res, (n,))
        linear = [j for j, joint in enumerate(joints) if joint.nq == 1]
        self.index = np.array([joints[j].idx_q for j in linear], dtype=int)
        self.res = per_joint[linear].astype(float)
        self.every = len(linear) == model.nq  # every coordinate is an angle (or a length)
        # Continuous joints (nq = 2: cos θ, sin θ): their angle is quantised.
        self.angles = [
            (joint.idx_q, float(per_joint[j])) for j, joint in enumerate(joints) if joint.nq == 2
        ]

    def __call__(self, q: np.ndarray) -> np.ndarray:
        """The reading of the encoders at ``q`` (a new array)."""
        if self.every:
            return np.round(q / self.res) * self.res
        out = q.copy()
        out[self.index] = np.round(q[self.index] / self.res) * self.res
        for i, res in self.angles:
            theta = round(math.atan2(q[i + 1], q[i]) / res) * res
            out[i], out[i + 1] = math.cos(theta), math.sin(theta)
        return out


class _Hold:
    """The reference that holds a configuration: ``t -> (q0, 0, 0)``."""

    def __init__(self, q0: np.ndarray, nv: int) -> None:
        self.q0, self.zero = q0, np.zeros(nv)

    def __call__(self, t: float):
        return self.q0, self.zero, self.zero


class _Recorder:
    """Preallocated rows for a run, truncated to the steps actually simulated.

    The vectors of a sample (q, dq, u, tau, e, s, v, dhat for adaptive laws, and qd, dqd, ddqd
    unless the reference was sampled before the run) are side by side in one row of one
    matrix, written by one ``np.concatenate``: each numpy call on small vectors costs about
    the same whatever its size, and a row written per array cost eleven.
    """

    def __init__(self, n, nq, nv, n_out, n_in, controller: TSMCController, dt, reference=None):
        self.n, self.dt = 0, dt
        law = controller.law
        self.adaptive = law.adaptation is not None
        self.reference = reference  # (qd, dqd, ddqd) sampled before the run, or None
        sizes = dict(q=nq, dq=nv, u=n_in, tau=nv, e=n_out, s=n_out, v=n_out)
        if self.adaptive:
            sizes["dhat"] = n_out
        if reference is None:
            sizes.update(qd=nq, dqd=nv, ddqd=nv)
        self.columns, end = {}, 0
        for name, size in sizes.items():  # the order of a sample in record()
            self.columns[name], end = slice(end, end + size), end + size
        self.rows = np.zeros((n, end))
        self.switched = np.zeros((n, n_out), dtype=bool) if law.barrier is not None else None
        self.singular = np.zeros(n, dtype=bool)  # (always False if fully actuated)
        self.fully_actuated = controller.fully_actuated
        self._controller = controller

    def record(self, k, q, dq, qd, dqd, ddqd, u, tau, controller: TSMCController) -> None:
        sample = (q, dq, u, tau, controller.e, controller.s, controller.v)
        if self.adaptive:
            sample += (controller.dhat,)
        if self.reference is None:
            sample += (qd, dqd, ddqd)
        np.concatenate(sample, out=self.rows[k])
        if self.switched is not None:
            self.switched[k] = controller.switched
        if not self.fully_actuated:
            self.singular[k] = controller.actuation.singular

    def result(self, **meta: Any) -> SimulationResult:
        n = self.n
        cut = {name: self.rows[:n, columns].copy() for name, columns in self.columns.items()}
        if not self.adaptive:
            cut["dhat"] = None
        if self.reference is not None:
            qd, dqd, ddqd = self.reference
            cut.update(qd=qd[:n].copy(), dqd=dqd[:n].copy(), ddqd=ddqd[:n].copy())
        # t_k = k dt, the very numbers the loop computed
        cut.update(t=np.arange(n) * self.dt, singular=self.singular[:n].copy())
        cut["switched"] = None if self.switched is None else self.switched[:n].copy()
        return SimulationResult(**meta, **cut, guard_events=self._controller.guard_events)


def _result_path(path: str | Path, suffix: str, overwrite: bool) -> Path:
    """The file a result is written to (``suffix`` appended if missing), refused if it exists."""
    path = Path(path)
    if suffix and path.suffix != suffix:
        path = path.with_name(path.name + suffix)
    if path.exists() and not overwrite:
        raise ResultFileError(path, "exists: pass overwrite=True to replace it")
    return path


# _divergence's answer when the engine itself reported the step unstable.
_ENGINE = -2


def _divergence(q: np.ndarray, dq: np.ndarray, max_speed: float, plant=None) -> int | None:
    """Index of the first offending DoF (its velocity index), -1 for a non-finite q, or None.

    A MuJoCo plant's flag is definite (it includes MuJoCo's own bad-acceleration warning,
    after which MuJoCo resets a state that then looks sane): ``_ENGINE`` then.
    """
    # A NaN fails the comparison, an inf exceeds the bound: one test on dq, one on q.
    if np.abs(dq).max() <= max_speed and np.isfinite(q).all():
        return _ENGINE if getattr(plant, "engine", "pinocchio") == "mujoco" else None
    bad = np.flatnonzero(~np.isfinite(dq) | (np.abs(dq) > max_speed))
    if bad.size:
        return int(bad[0])
    return -1  # a non-finite configuration with finite velocities


def _dof_name(model: pin.Model, index: int) -> str:
    """Name of the joint of velocity index ``index`` (suffixed for multi-DoF joints)."""
    for j in range(1, model.njoints):
        joint = model.joints[j]
        if joint.idx_v <= index < joint.idx_v + joint.nv:
            name = model.names[j]
            return name if joint.nv == 1 else f"{name}[{index - joint.idx_v}]"
    return f"dof{index}"


def _dof_unit(model: pin.Model, v_index: int) -> str:
    """``"m"`` for a DoF of a prismatic joint, else ``"rad"``."""
    for j in range(1, model.njoints):
        joint = model.joints[j]
        if joint.idx_v <= v_index < joint.idx_v + joint.nv:
            kind = joint.shortname()  # JointModelPX, ..., JointModelPrismaticUnaligned
            return "m" if "Prismatic" in kind or kind[-2:-1] == "P" else "rad"
    return "rad"


def _q_index(model: pin.Model, v_index: int) -> int | None:
    """The configuration index of a 1-DoF joint's velocity index (None for other joints)."""
    for j in range(1, model.njoints):
        joint = model.joints[j]
        if joint.idx_v <= v_index < joint.idx_v + joint.nv:
            return joint.idx_q if joint.nq == joint.nv == 1 else None
    return None


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if callable(value):  # an option that is a function (known_forces): recorded by its name
        return describe(value)
    return value

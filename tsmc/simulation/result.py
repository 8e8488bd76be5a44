"""The result of a closed-loop run: its samples, one row per control period, and its measures.

:class:`SimulationResult` holds the samples and the run's metadata, computes the measures
(:mod:`tsmc.metrics`), gives its verdict, and is written to and read from ``.npz`` and
``.csv`` files.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from ..exceptions import ResultFileError
from ..robots.forces import describe
from . import metrics

__all__ = ["SimulationResult", "jsonable"]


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
        e: the true tracking error :math:`q \ominus q_d` of the plant's state (N, n_out)
            [rad]: what every measure of tracking reads (the encoders' counts and an
            observer's estimate are not the arm's error).
        e_measured: the error the controller measured, from its sensors' reading of q
            (N, n_out) [rad]; ``e`` itself where the sensors are ideal.
        e_estimated: the error an estimator made of it (``estimator="eso"``,
            ``velocity_filter="levant"``), which the law used (N, n_out) [rad], or None.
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
        velocity: how the measured velocity was made (``Scenario.velocity``: ``"sensor"``
            or ``"difference"``).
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
            actually running), ``delay`` and ``rate_limit`` (per input, None where none).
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
        delay: the drives' delay (``Scenario.delay``): whole control periods between the
            sample at :math:`t_k` and the torque it produces, applied from :math:`t_{k+d}`
            (the first command before; see :mod:`tsmc.simulation.drives`). ``tau`` is the
            torque applied, ``u`` the command as computed.
        rate_limit: per actuated input, the drives' rate limit (``Scenario.rate_limit``) in
            the input's units per second (N m/s), against which the commanded rate is judged
            (:meth:`rate_ratio`); inf where the input has none; empty if the scenario has none.
        locked: the robot's locked joints and their values (``Robot.locked``): a replay
            reloads the robot with them.
        task: a task-space run's ``{"frame", "kind", "axes"}`` (``Scenario.frame``), or None.
            Its outputs are then the task coordinates (x, y, z [m], rx, ry, rz [rad]), ``e``
            the frame's error, ``qd`` the target per sample (a position, or a position and a
            rotation vector), ``dqd`` and ``ddqd`` its velocity and acceleration.
        model_check: the model–plant check before the run
            (:mod:`tsmc.simulation.model_check`): ``same``, ``missing`` joints and the
            ``differences`` per joint and quantity (each with ``dangerous`` and ``why``), or
            None for a result of an earlier tsmc.
        friction_dominated: the joints whose viscous damping's time constant M_jj/F_d on the
            controller's model is below two control periods
            (:func:`tsmc.control.controller.friction_dominated`): no sampled torque controls
            them as the model says, and a wrong damping there weighs the most. The verdict
            names them.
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
    e_measured: np.ndarray | None = None
    e_estimated: np.ndarray | None = None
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
    velocity: str = "sensor"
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
    delay: int = 0
    rate_limit: tuple[float, ...] = ()
    friction_dominated: tuple[str, ...] = ()
    model_check: dict[str, Any] | None = None
    locked: dict[str, float] = field(default_factory=dict)
    task: dict[str, Any] | None = None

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
        "velocity",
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
        "delay",
        "rate_limit",
        "friction_dominated",
        "model_check",
        "locked",
        "task",
    )

    @property
    def info(self) -> dict[str, Any]:
        """The run's metadata fields (``gains`` … ``rate_limit``) as a JSON-ready dict."""
        info = jsonable({name: getattr(self, name) for name in self._METADATA})
        for name in ("input_limit", "rate_limit"):  # (JSON has no inf: None, none)
            info[name] = [x if math.isfinite(x) else None for x in info[name]]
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

    def rate_ratio(self) -> np.ndarray:
        r"""Per input, the largest commanded rate of the whole run over its rate limit.

        The rate of sample k >= 1 is :math:`|u_k - u_{k-1}| / T` of the command ``u`` (what
        the controller returned, not what the drives applied), T the control period; the
        limit is :attr:`rate_limit`. NaN where the input has no rate limit (or the result
        records none), and for a run of fewer than two samples.
        """
        n = self.u.shape[1] if np.ndim(self.u) == 2 else len(self.input_names)
        if len(self.rate_limit) != n or len(self.u) < 2:
            return np.full(n, np.nan)
        limit = np.asarray(self.rate_limit, dtype=float)
        rate = np.abs(np.diff(self.u, axis=0)).max(axis=0) * self.control_rate
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(np.isfinite(limit) & (limit > 0), rate / limit, np.nan)

    def _over_rate(self) -> np.ndarray:
        """Per input, whether the commanded rate exceeds its limit by more than rounding.

        A command held at the limit, :math:`u_k = u_{k-1} + rT` in floating point, differs
        from its predecessor by rT give or take half an ulp of :math:`|u|`: its ratio can be
        1 + 1e-14 (87 N m at 1 N m per period). That is not a violation; a ratio above
        1 + 4 ε max|u| / (rT) + 1e-12 is.
        """
        ratio = self.rate_ratio()
        if np.all(np.isnan(ratio)):
            return np.zeros(ratio.shape, dtype=bool)
        step = np.asarray(self.rate_limit, dtype=float) / self.control_rate
        with np.errstate(divide="ignore", invalid="ignore"):
            slack = 4.0 * np.finfo(float).eps * self.peak_abs_u() / step + 1e-12
        return np.isfinite(ratio) & (ratio > 1.0 + slack)

    @property
    def within_limits(self) -> bool | None:
        """Whether the commanded u stayed within every input's effort and rate limits.

        Over the whole run, transient included: False if a peak |u| exceeds its effort limit
        (:meth:`limit_ratio` > 1) or a commanded rate its rate limit (:meth:`rate_ratio` > 1,
        rounding aside); None if no input has a limit of either kind.
        """
        effort, rate = self.limit_ratio(), self.rate_ratio()
        known = effort[np.isfinite(effort)]
        if known.size == 0 and not np.any(np.isfinite(rate)):
            return None
        return bool(np.all(known <= 1.0)) and not bool(np.any(self._over_rate()))

    @property
    def verdict(self) -> str:
        """``"diverged"``, ``"tracking"`` or ``"not tracking"`` (see :attr:`tracking`).

        Whether the command chatters and stays within the effort and rate limits are said
        beside it: :attr:`chattering`, :attr:`within_limits`, :meth:`verdict_label`,
        :meth:`verdict_text`.
        """
        if not self.ok:
            return "diverged"
        return "tracking" if self.tracking else "not tracking"

    @property
    def chattering(self) -> bool | None:
        """Whether the command chatters: HF fraction above :data:`~tsmc.metrics.CHATTERING_HF`.

        The run's HF fraction is its worst input's (:meth:`hf_fraction_worst`) over the
        metric window; None when no input has one (a constant command, an empty window) or
        the run diverged.
        """
        if not self.ok:
            return None
        hf = self.hf_fraction_worst()
        return None if math.isnan(hf) else hf > metrics.CHATTERING_HF

    def verdict_label(self) -> str:
        """The verdict in a few words, for a table: ``"tracking, chattering, over limit"``.

        ``over limit``: a peak |u| beyond its effort limit; ``over rate limit``: a commanded
        rate beyond its rate limit.
        """
        label = self.verdict
        if self.chattering:
            label += ", chattering"
        if np.any(self.limit_ratio() > 1.0):
            label += ", over limit"
        if np.any(self._over_rate()):
            label += ", over rate limit"
        return label

    def verdict_text(self) -> str:
        """The verdict, the command's smoothness and the effort and rate limits, for a person.

        For example ``"not tracking (max|e| 0.79 rad on joint6, tolerance 0.01), chattering
        (HF 0.97 on joint2), beyond the effort limit on joint1 (20x), beyond the rate limit on
        joint6 (50x)"``. A barrier law's guard events are named too: the barrier did not keep
        |s| < ε for that run (see :mod:`tsmc.barrier`), whatever the error.
        """
        parts = [self.verdict]
        if parts[0] == "not tracking":
            worst = self.max_error()
            if worst.size and np.any(np.isfinite(worst)):
                i = int(np.nanargmax(worst))
                unit = self.output_units[i] if len(self.output_units) > i else "rad"
                parts[0] += (
                    f" (max|e| {worst[i]:.3g} {unit} on {self.output_names[i]}, tolerance "
                    f"{self.tracking_tol:g})"
                )
        if self.chattering:
            hf = self.hf_fraction()
            i = int(np.nanargmax(hf))
            parts.append(f"chattering (HF {hf[i]:.2g} on {self.input_names[i]})")
        ratio, rate = self.limit_ratio(), self.rate_ratio()
        if np.any(ratio > 1.0):
            i = int(np.nanargmax(ratio))
            parts.append(f"beyond the effort limit on {self.input_names[i]} ({ratio[i]:.3g}x)")
        over = self._over_rate()
        if np.any(over):
            i = int(np.nanargmax(np.where(over, rate, np.nan)))
            parts.append(f"beyond the rate limit on {self.input_names[i]} ({rate[i]:.3g}x)")
        if self.within_limits:
            kinds = [
                kind
                for kind, values in (("effort", ratio), ("rate", rate))
                if np.any(np.isfinite(values))
            ]
            parts.append(f"within the {' and '.join(kinds)} limits")
        text = ", ".join(parts)
        events = self.guard_events
        if events is not None and np.any(events > 0):
            where = ", ".join(
                f"{int(n)} on {name}"
                for n, name in zip(events, self.output_names, strict=True)
                if n > 0
            )
            text += f"; barrier guard events (|s| >= eps after the switch): {where}"
        if self.friction_dominated:
            text += "; friction-dominated (damping time constant below 2 periods): " + ", ".join(
                self.friction_dominated
            )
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

    def hf_fraction(
        self, cutoff: float = metrics.HF_CUTOFF, window_start: float | None = None
    ) -> np.ndarray:
        """Per input, the fraction of the energy of u (mean removed) above ``cutoff`` Hz."""
        return metrics.hf_fraction(self.t, self.u, cutoff, self._start(window_start))

    def hf_fraction_worst(self, window_start: float | None = None) -> float:
        """The run's HF fraction: its worst input's (NaN if none has one).

        The number ``tsmc run``'s table, a study's ``hf_fraction`` column, the verdict
        (:attr:`chattering`) and the docs report.
        """
        return metrics.worst(self.hf_fraction(window_start=window_start))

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

    def path_error(self, window_start: float | None = None) -> float:
        """A task-space run's largest distance of the frame from its target, |p − p_d| [m].

        Over the controlled axes (a task on chosen axes: in their subspace); NaN for a
        joint-space run or an empty window.
        """
        rows = [i for i, name in enumerate(self.output_names) if name in ("x", "y", "z")]
        if not self.task or not rows:
            return math.nan
        window = self.t >= self._start(window_start)
        if not window.any():
            return math.nan
        return float(np.linalg.norm(self.e[window][:, rows], axis=1).max())

    def orientation_error(self, window_start: float | None = None) -> float:
        """A pose task's largest orientation error, the angle of log₃(R R_dᵀ) [rad] (else NaN)."""
        if not self.task or self.task.get("kind") != "pose":
            return math.nan
        window = self.t >= self._start(window_start)
        if not window.any():
            return math.nan
        return float(np.linalg.norm(self.e[window][:, -3:], axis=1).max())

    def summary(self) -> dict[str, Any]:
        """The measures as a JSON-ready dict (NaN becomes None)."""

        def clean(x: Any) -> float | list[float | None] | None:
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
            "rate_ratio": clean(self.rate_ratio()),
            "rms_error": clean(self.rms_error()),
            "max_error": clean(self.max_error()),
            "settle_time": clean(self.settle_time()),
            "reaching_time": clean(self.reaching_time()),
            "tv_per_s": clean(self.tv_per_s()),
            "hf_fraction": clean(self.hf_fraction()),
            "hf_fraction_worst": clean(self.hf_fraction_worst()),
            "chattering": self.chattering,
            "effort": clean(self.effort()),
            "max_abs_u": clean(self.max_abs_u()),
            "peak_abs_u": clean(self.peak_abs_u()),
            "final_Dhat": clean(self.final_dhat()),
            "guard_events": None
            if self.guard_events is None
            else [int(x) for x in self.guard_events],
            "singular_steps": int(np.count_nonzero(self.singular)),
            "path_error": clean(self.path_error()),
            "orientation_error": clean(self.orientation_error()),
        }

    # --- export -----------------------------------------------------------------------------

    _ARRAYS = ("t", "q", "dq", "qd", "dqd", "ddqd", "e", "s", "v", "u", "tau", "singular")
    _OPTIONAL = ("dhat", "switched", "guard_events", "e_measured", "e_estimated")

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
            "friction_dominated",
        ):
            if name in meta:
                meta[name] = tuple(meta[name])
        for name in ("input_limit", "rate_limit"):  # JSON has no inf: to_npz writes None
            if name in meta:
                meta[name] = tuple(math.inf if x is None else x for x in meta[name])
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


def _result_path(path: str | Path, suffix: str, overwrite: bool) -> Path:
    """The file a result is written to (``suffix`` appended if missing), refused if it exists."""
    path = Path(path)
    if suffix and path.suffix != suffix:
        path = path.with_name(path.name + suffix)
    if path.exists() and not overwrite:
        raise ResultFileError(path, "exists: pass overwrite=True to replace it")
    return path


def jsonable(value: Any) -> Any:
    """``value`` with its numpy arrays and scalars, tuples and callables made JSON-ready.

    Dict keys become strings, tuples lists, arrays lists, numpy scalars Python numbers, and a
    callable (an option such as ``known_forces``) its name (:func:`tsmc.forces.describe`).
    """
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if callable(value):  # an option that is a function (known_forces): recorded by its name
        return describe(value)
    return value

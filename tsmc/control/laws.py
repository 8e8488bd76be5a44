r"""The control laws: a sliding surface, a reaching term, an adaptive gain and a barrier, composed.

Every law commands an acceleration of the output coordinates,

.. math:: v = \ddot q_d - \lambda \dot e - \rho(s) - \hat D \operatorname{sgn}(s),
          \qquad s = \dot e + \lambda e \quad \text{(eq. 4)}

which :mod:`tsmc.control.actuation` turns into torques (Remark 2 of the paper, for n joints). On the
surface (:math:`s = 0`) the error decays as :math:`e(t) = e(t_r)\,e^{-\lambda (t - t_r)}`, so
λ sets the bandwidth of the sliding motion; ``e`` is Pinocchio's ``difference`` (right for
continuous joints too). The laws of the paper (equation numbers of Mobayen, Alattas,
Assawinchaichote 2021):

* ``continuous`` — eq. (7): :math:`\rho = k\,\mathrm{sig}(s)^r`, no adaptive term;
* ``theorem1`` — eqs. (16)-(17): :math:`\dot{\hat D} = \psi|s|`, no reaching term;
* ``theorem2`` — eqs. (23)-(24) as the proof needs them: :math:`\rho = k\,\mathrm{sig}(s)^r`,
  :math:`\dot{\hat D} = \psi|s|^{m/n-1}`, robust term :math:`\hat D \operatorname{sgn}(s)`;
* ``theorem2_printed`` — eq. (24) exactly as printed: robust term :math:`\hat D` (no sgn);
* ``barrier`` — Remark 3, eqs. (31)-(34): ``theorem2`` until :math:`|s_i| \le \varepsilon_i`,
  then eq. (34): only :math:`\hat D_{psd} \operatorname{sgn}(s)`;
* ``barrier_tsmc`` — the other reading of eq. (31): eq. (24) with
  :math:`\hat D = \hat D_{psd}` (the reaching term kept);

and the classical baselines ``computed_torque`` (PD on e, ė), ``smc``
(:math:`K \operatorname{sgn} s`), ``boundary_layer`` (:math:`K \operatorname{sat}(s/\phi)`) and
``super_twisting``. Here :math:`k = \mu n / (\eta m)`, :math:`r = b + 1 - m/n`.

A law is an object: :class:`SlidingModeLaw` (a surface and the pieces of
:mod:`tsmc.control.pieces`) or :class:`ComputedTorqueLaw`; ``TSMCController(robot, law)``
takes one, or the name of one in :data:`REGISTRY`. A named law is a **preset of pieces**: its
gains are a frozen dataclass whose fields are the paper's symbols (scalars broadcast to every
output coordinate, sequences give one value per coordinate), and :meth:`Gains.law` builds the
pieces from them; the pieces check the gains (one vocabulary: the check of ``eta`` is the
power rate's, named ``eta``). Every law is computed by the one control step of
:mod:`tsmc.control.step`, specialised with its pieces' kernels.
"""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from ..exceptions import InvalidGainError, InvalidInputError, TsmcWarning, UnknownLawError
from . import step
from .gains import Gain, broadcast, positive
from .pieces.adaptation import AdaptationLaw, AdaptiveGain
from .pieces.barrier import PSDBarrier
from .pieces.power_rate import PowerRate, terminal_gains
from .pieces.reaching import ReachingTerm, identity_root, zero_rho
from .pieces.saturation import Saturation
from .pieces.sign import Sign
from .pieces.super_twisting import SuperTwisting

__all__ = [
    "BASELINES",
    "LAWS",
    "PAPER_LAWS",
    "REGISTRY",
    "BarrierGains",
    "BoundaryLayerGains",
    "ComputedTorqueGains",
    "ComputedTorqueLaw",
    "ContinuousGains",
    "Gains",
    "Law",
    "LawSpec",
    "SignGains",
    "SlidingModeLaw",
    "StepSpec",
    "SuperTwistingGains",
    "Theorem1Gains",
    "Theorem2Gains",
    "make_gains",
    "make_law",
]

_SCALAR = {"scalar": True}
"""Field metadata of a gain that is one number for every coordinate (δ)."""


@dataclass(frozen=True)
class Gains:
    """Base of the named laws' gains: a preset of pieces, checked by the pieces it builds."""

    def __post_init__(self) -> None:
        self.law("gains")  # each piece checks its own gains, named as here

    def law(self, name: str, **options: Any) -> Law:
        """The law these gains make, named ``name`` (``options``: the preset's variants).

        Raises:
            InvalidGainError: a gain out of its range (named), from the piece that takes it.
        """
        raise NotImplementedError

    def arrays(self, size: int) -> dict[str, Any]:
        """Every gain as an array of length ``size`` (scalars broadcast; δ stays one number).

        Raises:
            InvalidGainError: a gain has a length other than 1 or ``size`` (named).
        """
        return {
            f.name: getattr(self, f.name)
            if f.metadata.get("scalar")
            else broadcast(f.name, getattr(self, f.name), size)
            for f in fields(self)
        }


@dataclass(frozen=True)
class SurfaceGains(Gains):
    """Gains of the sliding surface.

    Attributes:
        lam: λ of eq. (4), the bandwidth of the sliding motion, > 0 [1/s].
    """

    lam: Gain = 8.0


@dataclass(frozen=True)
class ContinuousGains(SurfaceGains):
    r"""Gains of the continuous terminal law, eq. (7). Defaults: the paper's Example 1.

    Attributes:
        lam: λ of eq. (4), > 0 [1/s].
        mu: μ of eq. (10), the decay rate of :math:`V = \eta|s|^{m/n}`, > 0.
        eta: η of eq. (8), the weight of the Lyapunov function, > 0.
        m: m of eq. (7), positive odd integer, m > n.
        n: n of eq. (7), positive odd integer.
        b: b of eq. (10), positive odd integer; finite-time reaching needs b < m/n.
    """

    mu: Gain = 0.4
    eta: Gain = 0.005
    m: Gain = 5
    n: Gain = 3
    b: Gain = 1

    def law(self, name: str, **options: Any) -> Law:
        """Eq. (7): the power rate alone."""
        return SlidingModeLaw(self.lam, self.power_rate(), name=name)

    def power_rate(self) -> PowerRate:
        """The reaching term of eq. (7) (:meth:`PowerRate.terminal`)."""
        return PowerRate.terminal(self.mu, self.eta, self.m, self.n, self.b)

    @property
    def k(self) -> np.ndarray:
        r""":math:`k = \mu n / (\eta m)`, the gain of the reaching term of eq. (7)."""
        return np.asarray(terminal_gains(self.mu, self.eta, self.m, self.n, self.b)[0])

    @property
    def r(self) -> np.ndarray:
        """:math:`r = b + 1 - m/n`, the exponent of the reaching term of eq. (7)."""
        return np.asarray(terminal_gains(self.mu, self.eta, self.m, self.n, self.b)[1])


@dataclass(frozen=True)
class Theorem1Gains(SurfaceGains):
    r"""Gains of Theorem 1, eqs. (16)-(17).

    Attributes:
        lam: λ of eq. (4), > 0 [1/s].
        psi: ψ of eq. (16), the adaptation rate of :math:`\dot{\hat D} = \psi|s|`, > 0 [1/s].
        dhat0: :math:`\hat D(0)`, the initial estimate of the disturbance bound, >= 0 [rad/s²].
    """

    psi: Gain = 3.0
    dhat0: Gain = 0.0

    def law(self, name: str, **options: Any) -> Law:
        """Eqs. (16)-(17): the adaptive gain alone."""
        return SlidingModeLaw(
            self.lam, None, AdaptiveGain.theorem1(self.psi, self.dhat0), name=name
        )


@dataclass(frozen=True)
class Theorem2Gains(ContinuousGains):
    r"""Gains of Theorem 2, eqs. (23)-(24). Defaults: the paper's Example 1 (ψ: ours).

    Attributes:
        lam, mu, eta, m, n, b: as in :class:`ContinuousGains`.
        psi: ψ of eq. (23), the rate of :math:`\dot{\hat D} = \psi|s|^{m/n-1}`, > 0.
        dhat0: :math:`\hat D(0)`, >= 0 [rad/s²].
    """

    psi: Gain = 0.3
    dhat0: Gain = 0.0

    def law(self, name: str, **options: Any) -> Law:
        """Eqs. (23)-(24); ``sign_robust=False``: eq. (24) as printed."""
        return SlidingModeLaw(self.lam, self.power_rate(), self.adaptation(), name=name, **options)

    def adaptation(self) -> AdaptiveGain:
        """The adaptation of eq. (23) (:meth:`AdaptiveGain.theorem2`)."""
        return AdaptiveGain.theorem2(self.psi, self.m, self.n, self.dhat0)


@dataclass(frozen=True)
class BarrierGains(Theorem2Gains):
    r"""Gains of the barrier laws, Remark 3, eqs. (31)-(34).

    Attributes:
        lam, mu, eta, m, n, b, psi, dhat0: as in :class:`Theorem2Gains` (phase 1).
        eps: ε of eq. (33), the region :math:`|s| < \varepsilon` the barrier keeps, > 0
            [rad/s]. While it holds, the tracking error tends to at most ε/λ. Sampled at
            period T it holds only if :math:`\varepsilon > T(1 + |d|)^2/2` (see
            :mod:`tsmc.control.pieces.barrier`).
        delta: δ of tsmc's sampled-data guard (see :mod:`tsmc.control.pieces.barrier`), in
            (0, 1): the barrier gain is at most :math:`\min(|s|/T, (1 - \delta)/\delta)`
            [rad/s²].
    """

    eps: Gain = 0.2
    delta: float = field(default=1e-3, metadata=_SCALAR)

    def law(self, name: str, **options: Any) -> Law:
        """Remark 3; ``keep_reaching=True``: the reading of eq. (31) that keeps eq. (24)."""
        barrier = PSDBarrier(
            self.eps, self.delta, keep_reaching=options.get("keep_reaching", False)
        )
        return SlidingModeLaw(self.lam, self.power_rate(), self.adaptation(), barrier, name=name)


@dataclass(frozen=True)
class ComputedTorqueGains(Gains):
    r"""Gains of the computed-torque baseline :math:`v = \ddot q_d - k_d \dot e - k_p e`.

    Attributes:
        kp: proportional gain, > 0 [1/s²] (:math:`\omega_n^2`).
        kd: derivative gain, > 0 [1/s] (:math:`2\zeta\omega_n`).
    """

    kp: Gain = 64.0
    kd: Gain = 16.0

    def law(self, name: str, **options: Any) -> Law:
        """PD on e."""
        return ComputedTorqueLaw(self.kp, self.kd, name=name)


@dataclass(frozen=True)
class SignGains(SurfaceGains):
    r"""Gains of classical sliding mode, :math:`v = \ddot q_d - \lambda\dot e - K\,\mathrm{sgn}(s)`.

    Attributes:
        lam: λ of eq. (4), > 0 [1/s].
        K: switching gain, larger than the disturbance bound, > 0 [rad/s²].
    """

    K: Gain = 30.0

    def law(self, name: str, **options: Any) -> Law:
        """K sgn(s)."""
        return SlidingModeLaw(self.lam, Sign(self.K), name=name)


@dataclass(frozen=True)
class BoundaryLayerGains(SignGains):
    r"""Gains of boundary-layer sliding mode, :math:`K \operatorname{sat}(s/\phi)`.

    Attributes:
        lam: λ of eq. (4), > 0 [1/s].
        K: gain outside the layer, > 0 [rad/s²].
        phi: layer half-width φ, > 0 [rad/s].
    """

    phi: Gain = 0.05

    def law(self, name: str, **options: Any) -> Law:
        """K sat(s/φ)."""
        return SlidingModeLaw(self.lam, Saturation(self.K, self.phi), name=name)


@dataclass(frozen=True)
class SuperTwistingGains(SurfaceGains):
    r"""Gains of the super-twisting baseline (see :class:`tsmc.SuperTwisting`).

    Defaults follow :math:`k_1 = 1.5\sqrt{L}`, :math:`k_2 = 1.1 L` for L = 100 rad/s³.

    Attributes:
        lam: λ of eq. (4), > 0 [1/s].
        k1: gain of :math:`|s|^{1/2}\operatorname{sgn}(s)`, > 0.
        k2: gain of the integral of :math:`\operatorname{sgn}(s)`, > 0 [rad/s³].
    """

    k1: Gain = 15.0
    k2: Gain = 110.0

    def law(self, name: str, **options: Any) -> Law:
        """k₁|s|^½ sgn(s) − z, ż = −k₂ sgn(s)."""
        return SlidingModeLaw(self.lam, SuperTwisting(self.k1, self.k2), name=name)


@dataclass(frozen=True, eq=False)
class StepSpec:
    """What the control step of :mod:`tsmc.control.step` runs for one law on ``size`` coordinates.

    Attributes:
        mode: the bits of :mod:`tsmc.control.step` that select the law's options.
        parameters: the parameter rows ``P`` (``step.N_PARAMETERS``, size).
        gains: the pieces' gains ``G``: the reaching term's, one row per coordinate, over the
            adaptation law's (:func:`tsmc.control.step.gain_block`).
        initial: the block ``B`` of a fresh controller (``step.N_ROWS``, size).
        kernels: the pieces' kernels the step is specialised with.
        on_commit: ``on_commit(s, dt)`` after each accepted step (a term of one's own with
            state of its own), or None.
        on_reset: called by ``TSMCController.reset()``, or None.
    """

    mode: int
    parameters: np.ndarray
    gains: np.ndarray
    initial: np.ndarray
    kernels: step.Kernels
    on_commit: Callable[[np.ndarray, float], None] | None = None
    on_reset: Callable[[], None] | None = None

    @property
    def compilable(self) -> bool:
        """Whether every piece is given by kernels (none by a method of its own)."""
        return self.kernels.uncompiled is None


class Law:
    r"""Base class of a control law: it says how :mod:`tsmc.control.step` computes it.

    Attributes:
        name: the law's name (in reports, tables and file names).
        reaching: its reaching term, or None.
        adaptation: its adaptation law (:math:`\hat D`), or None.
        barrier: its Remark 3 barrier, or None.
    """

    name: str = "law"
    reaching: ReachingTerm | None = None
    adaptation: AdaptationLaw | None = None
    barrier: PSDBarrier | None = None

    def step_spec(self, size: int) -> StepSpec:
        """The parameters, mode and initial state of the step on ``size`` output coordinates.

        Raises:
            InvalidGainError: a gain has a length other than 1 or ``size``.
        """
        raise NotImplementedError

    def parameters(self) -> dict[str, Any]:
        """The law's gains by name, for reports."""
        raise NotImplementedError

    def check_implicit(self) -> None:
        """Refuse ``discretization="implicit"`` where a piece has no implicit step (naming it).

        Raises:
            InvalidInputError: naming ``discretization`` and the piece.
        """


class SlidingModeLaw(Law):
    r"""A sliding-mode law: surface, optional reaching term, adaptive gain and barrier.

    .. math:: v = \ddot q_d - \lambda \dot e - \rho(s) - \hat D\, \sigma(s)

    with :math:`\sigma(s) = \operatorname{sgn}(s)` (or 1 for the printed eq. 24) and
    :math:`\hat D` the adaptive estimate, replaced per coordinate by the PSD barrier gain once
    that coordinate has switched (Remark 3). Every named law but computed torque is one; a law
    of one's own is one with pieces of one's own (see :mod:`tsmc.control.pieces`).

    Args:
        lam: λ of eq. (4), > 0 [1/s] (a scalar or one value per output coordinate).
        reaching: ρ(s), or None.
        adaptation: the adaptive :math:`\hat D`, or None.
        barrier: the Remark 3 switch, or None (it needs ``adaptation``: its gain replaces
            :math:`\hat D` after the switch).
        sign_robust: multiply :math:`\hat D` by sgn(s) (True) or not (the printed eq. 24).
        name: the law's name in reports.

    Raises:
        InvalidGainError: ``lam`` is not > 0.
        InvalidInputError: a piece is not of its base class, or a barrier has no adaptation.
    """

    def __init__(
        self,
        lam: Gain = 8.0,
        reaching: ReachingTerm | None = None,
        adaptation: AdaptationLaw | None = None,
        barrier: PSDBarrier | None = None,
        *,
        sign_robust: bool = True,
        name: str = "sliding_mode",
    ) -> None:
        positive("lam", lam)
        for argument, value, base in (
            ("reaching", reaching, ReachingTerm),
            ("adaptation", adaptation, AdaptationLaw),
            ("barrier", barrier, PSDBarrier),
        ):
            if value is not None and not isinstance(value, base):
                raise InvalidInputError(
                    argument, f"expected a tsmc.{base.__name__} (or None), got {value!r}"
                )
        if not isinstance(sign_robust, bool | np.bool_):
            raise InvalidInputError("sign_robust", f"expected True or False, got {sign_robust!r}")
        if barrier is not None and adaptation is None:
            raise InvalidInputError(
                "barrier", "needs an adaptation law: the barrier gain replaces D-hat after t-bar"
            )
        self.lam = lam
        self.reaching = reaching
        self.adaptation = adaptation
        self.barrier = barrier
        self.sign_robust = bool(sign_robust)
        self.name = str(name)

    def step_spec(self, size: int) -> StepSpec:
        """See :meth:`Law.step_spec`."""
        P = np.zeros((step.N_PARAMETERS, size))
        B = step.blank(size)
        P[step.LAM] = positive("lam", self.lam, size)
        mode = step.SIGN_ROBUST if self.sign_robust else 0
        rho, root, barrier_root, R, stateful, hooks, reasons = _reaching(self.reaching, size)
        increment, A = step._absent, np.zeros((size, 0))
        adaptation = self.adaptation
        if adaptation is not None:
            mode |= step.ADAPTIVE
            B[step.DHAT] = B[step.DHAT_USED] = adaptation.initial_value(size)
            if adaptation.kernels():
                increment, A = type(adaptation).increment, adaptation.gains(size)
            else:
                increment, A = step.MethodRate(adaptation), step.index_rows(size)
                reasons.append(step.uncompiled_reason(adaptation, "rate(s, i)", "increment"))
        if self.barrier is not None:
            mode |= step.BARRIER | (step.KEEP_REACHING if self.barrier.keep_reaching else 0)
            P[step.EPS], P[step.KNEE], P[step.FLOOR] = self.barrier.rows(size)
        names = tuple(type(p).__name__ for p in (self.reaching, adaptation) if p is not None)
        kernels = step.Kernels(
            rho, root, barrier_root, increment, stateful, "; ".join(reasons) or None, names
        )
        return StepSpec(mode, P, step.gain_block(R, A), B, kernels, *hooks)

    def check_implicit(self) -> None:
        """See :meth:`Law.check_implicit`: every piece's implicit kernel, or an error naming it."""
        term, kind = self.reaching, None if self.reaching is None else type(self.reaching)
        if kind is not None and kind.kernels() and kind.root is None:
            raise InvalidInputError(
                "discretization",
                f"{kind.__name__} has no implicit root (its kernel root(st, T, g) is None): "
                "give it one, or use 'explicit'",
            )
        if self.adaptation is not None and kind is not None and not kind.with_adaptive_gain:
            raise InvalidInputError(
                "discretization",
                f"no implicit step for {kind.__name__} with an adaptive gain (its root is not a "
                "shift of s by T D-hat): use 'explicit'",
            )
        keep = self.barrier is not None and self.barrier.keep_reaching
        if keep and term is not None and (not kind.kernels() or kind.barrier_root is None):
            raise InvalidInputError(
                "discretization",
                f"no implicit step for the barrier with {kind.__name__} kept after the switch "
                "(it has no kernel barrier_root): use 'explicit'",
            )

    def parameters(self) -> dict[str, Any]:
        """λ and the pieces' fields (or, for pieces of one's own, their repr)."""
        out: dict[str, Any] = {"lam": self.lam}
        for piece in (self.reaching, self.adaptation, self.barrier):
            if piece is None:
                continue
            try:
                out.update({f.name: getattr(piece, f.name) for f in fields(piece)})
            except TypeError:  # not a dataclass
                out[type(piece).__name__] = repr(piece)
        return out

    def __repr__(self) -> str:
        pieces = ", ".join(
            f"{name}={value!r}"
            for name, value in (
                ("lam", self.lam),
                ("reaching", self.reaching),
                ("adaptation", self.adaptation),
                ("barrier", self.barrier),
            )
            if value is not None
        )
        return f"SlidingModeLaw({pieces}, sign_robust={self.sign_robust}, name={self.name!r})"


class ComputedTorqueLaw(Law):
    r"""The computed-torque baseline: :math:`v = \ddot q_d - k_d \dot e - k_p e`.

    Its "sliding variable" is reported as :math:`s = \dot e + (k_p/k_d) e`, the surface on
    which the PD law acts as a first-order filter (:math:`v = \ddot q_d - k_d s`), so metrics
    stay comparable.

    Args:
        kp: proportional gain, > 0 [1/s²].
        kd: derivative gain, > 0 [1/s].
        name: the law's name in reports.
    """

    def __init__(self, kp: Gain = 64.0, kd: Gain = 16.0, *, name: str = "computed_torque") -> None:
        positive("kp", kp)
        positive("kd", kd)
        self.kp, self.kd, self.name = kp, kd, str(name)

    def step_spec(self, size: int) -> StepSpec:
        """See :meth:`Law.step_spec`."""
        P = np.zeros((step.N_PARAMETERS, size))
        kp, kd = positive("kp", self.kp, size), positive("kd", self.kd, size)
        P[step.LAM] = kp / kd
        kernels = step.Kernels(pd_rho, None, None, step._absent, names=("ComputedTorqueLaw",))
        R, A = kd.reshape(size, 1).copy(), np.zeros((size, 0))
        return StepSpec(step.PD, P, step.gain_block(R, A), step.blank(size), kernels)

    def parameters(self) -> dict[str, Any]:
        """``kp`` and ``kd``."""
        return {"kp": self.kp, "kd": self.kd}

    def __repr__(self) -> str:
        return f"ComputedTorqueLaw(kp={self.kp!r}, kd={self.kd!r}, name={self.name!r})"


def pd_rho(s: float, g: np.ndarray) -> float:
    """The kernel of computed torque: w = k_d s (k_d ė + k_p e with λ = k_p/k_d)."""
    return g[0] * s


def _reaching(term: ReachingTerm | None, size: int) -> tuple:
    """A reaching term's kernels (or adapters of its methods), its gains, state and hooks.

    ``(rho, root, barrier_root, R, stateful, (on_commit, on_reset), reasons)``, the reasons
    why it is not compiled (none for a term of kernels).

    Raises:
        InvalidInputError: a term given by kernels that is not a dataclass of its gains.
    """
    if term is None:
        return zero_rho, identity_root, None, np.zeros((size, 0)), False, (None, None), []
    kind = type(term)
    if not kind.kernels():
        reason = step.uncompiled_reason(term, "value(s, i)", "rho(s, g)")
        hooks = (term.commit, term.reset)
        rows = step.index_rows(size)
        return step.MethodValue(term), step.MethodRoot(term), None, rows, False, hooks, [reason]
    if not dataclasses.is_dataclass(term):
        raise InvalidInputError(
            "reaching",
            f"{kind.__name__} is given by kernels, so its gains must be the fields of a "
            "dataclass (the kernels read them as g[0], g[1], ... in the fields' order)",
        )
    R = term.gains(size)
    return kind.rho, kind.root, kind.barrier_root, R, kind.stateful, (None, None), []


@dataclass(frozen=True)
class LawSpec:
    """A law in the registry.

    Attributes:
        name: the law's name, as passed to ``TSMCController(law=...)``.
        gains: its gains dataclass, whose :meth:`Gains.law` is the preset of pieces.
        equations: where it comes from (the paper's equation numbers, or the literature).
        summary: one line for tables and ``--help``.
        paper: whether it is one of the paper's laws (else a classical baseline).
        options: the variant of the preset (``sign_robust=False``, ``keep_reaching=True``).
    """

    name: str
    gains: type[Gains]
    equations: str
    summary: str
    paper: bool
    options: dict[str, Any] = field(default_factory=dict)

    def build(self, gains: Gains, size: int) -> Law:
        """The law of ``gains``, each broadcast to ``size`` output coordinates."""
        with warnings.catch_warnings():  # said once, when the gains were made
            warnings.simplefilter("ignore", TsmcWarning)
            sized = self.gains(**gains.arrays(size))
        return sized.law(self.name, **self.options)


REGISTRY: dict[str, LawSpec] = {
    spec.name: spec
    for spec in [
        LawSpec(
            "continuous",
            ContinuousGains,
            "eq. (7)",
            "continuous terminal law, k sig(s)^r",
            paper=True,
        ),
        LawSpec(
            "theorem1",
            Theorem1Gains,
            "eqs. (16)-(17)",
            "adaptive switching, dD = psi|s|, D sgn(s)",
            paper=True,
        ),
        LawSpec(
            "theorem2",
            Theorem2Gains,
            "eqs. (23)-(24), corrected",
            "adaptive terminal, k sig(s)^r + D sgn(s), dD = psi|s|^(m/n-1)",
            paper=True,
        ),
        LawSpec(
            "theorem2_printed",
            Theorem2Gains,
            "eq. (24) as printed",
            "eq. (24) literally: k sig(s)^r + D (no sgn)",
            paper=True,
            options={"sign_robust": False},
        ),
        LawSpec(
            "barrier",
            BarrierGains,
            "Remark 3, eqs. (31)-(34)",
            "theorem2, then the PSD barrier |s|/(eps-|s|) sgn(s) once |s| <= eps",
            paper=True,
        ),
        LawSpec(
            "barrier_tsmc",
            BarrierGains,
            "eqs. (24) and (31)",
            "theorem2, then k sig(s)^r + PSD barrier once |s| <= eps",
            paper=True,
            options={"keep_reaching": True},
        ),
        LawSpec(
            "computed_torque",
            ComputedTorqueGains,
            "baseline",
            "computed torque, PD on e",
            paper=False,
        ),
        LawSpec("smc", SignGains, "baseline", "classical sliding mode, K sgn(s)", paper=False),
        LawSpec(
            "boundary_layer",
            BoundaryLayerGains,
            "baseline",
            "boundary-layer sliding mode, K sat(s/phi)",
            paper=False,
        ),
        LawSpec(
            "super_twisting",
            SuperTwistingGains,
            "baseline",
            "super-twisting, k1|s|^1/2 sgn(s) + int k2 sgn(s)",
            paper=False,
        ),
    ]
}
"""Every named law."""

LAWS: tuple[str, ...] = tuple(REGISTRY)
"""The names of every law: the paper's first, then the baselines."""

PAPER_LAWS: tuple[str, ...] = tuple(name for name, spec in REGISTRY.items() if spec.paper)
"""The laws of the paper (including ``theorem2_printed``, the literal eq. 24)."""

BASELINES: tuple[str, ...] = tuple(name for name, spec in REGISTRY.items() if not spec.paper)
"""The classical baselines, for comparison."""


def gain_names(law: str | Law) -> tuple[str, ...]:
    """The names of a law's gains, in its gains dataclass's order.

    What ``tsmc run --set``, a study's grid and ``simulate``'s keywords may set; none for a law
    object (it carries its own) or a name that is not in :data:`LAWS`.
    """
    spec = REGISTRY.get(law) if isinstance(law, str) else None
    return () if spec is None else tuple(f.name for f in fields(spec.gains))


def make_gains(law: str, **gains: Any) -> Gains:
    """The gains dataclass of the named ``law`` with the given values (the rest default).

    Raises:
        UnknownLawError: ``law`` is not in :data:`LAWS`.
        InvalidGainError: a gain is unknown to this law or outside its range.
    """
    spec = REGISTRY.get(law) if isinstance(law, str) else None
    if spec is None:
        raise UnknownLawError(str(law), LAWS)
    names = gain_names(law)
    for name in gains:
        if name not in names:
            raise InvalidGainError(
                name, f"law {law!r} has no such gain; its gains: {', '.join(names)}"
            )
    return spec.gains(**gains)


def make_law(law: str, gains: Gains, size: int) -> Law:
    """The named ``law`` with ``gains``, each broadcast to ``size`` output coordinates."""
    return REGISTRY[law].build(gains, size)

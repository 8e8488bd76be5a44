r"""The control laws: a sliding surface, a reaching term, an adaptive gain and a barrier, composed.

Every law commands an acceleration of the output coordinates,

.. math:: v = \ddot q_d - \lambda \dot e - \rho(s) - \hat D \operatorname{sgn}(s),
          \qquad s = \dot e + \lambda e \quad \text{(eq. 4)}

which :mod:`tsmc.actuation` turns into torques (Remark 2 of the paper, for n joints). On the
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
:mod:`tsmc.reaching`, :mod:`tsmc.adaptation`, :mod:`tsmc.barrier`) or
:class:`ComputedTorqueLaw`; ``TSMCController(robot, law)`` takes one, or the name of one in
:data:`REGISTRY`. Each named law's gains are a frozen dataclass whose fields are the paper's
symbols; scalars broadcast to every output coordinate, sequences give one value per
coordinate. Every law is computed by the one control step of :mod:`tsmc.step`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, fields
from typing import Any, ClassVar

import numpy as np

from ..exceptions import InvalidGainError, InvalidInputError, TsmcWarning, UnknownLawError, warn
from . import step
from .gains import Gain, broadcast, fraction, non_negative, odd_integer, positive, show
from .pieces.adaptation import AdaptationLaw, AdaptiveGain
from .pieces.barrier import PSDBarrier
from .pieces.reaching import PowerRate, ReachingTerm, Saturation, Sign, SuperTwisting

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


@dataclass(frozen=True)
class Gains:
    """Base of the gains dataclasses: validated at construction, broadcast by :meth:`arrays`."""

    _checks: ClassVar[dict[str, Callable]] = {}

    def __post_init__(self) -> None:
        for f in fields(self):
            check = self._checks.get(f.name)
            if check is not None:
                check(f.name, getattr(self, f.name))

    def arrays(self, size: int) -> dict[str, np.ndarray]:
        """Every gain as an array of length ``size`` (scalars broadcast), validated again."""
        return {
            f.name: self._checks.get(f.name, broadcast)(f.name, getattr(self, f.name), size)
            for f in fields(self)
        }


@dataclass(frozen=True)
class SurfaceGains(Gains):
    """Gains of the sliding surface.

    Attributes:
        lam: λ of eq. (4), the bandwidth of the sliding motion, > 0 [1/s].
    """

    lam: Gain = 8.0

    _checks: ClassVar[dict[str, Callable]] = {"lam": positive}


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

    _checks: ClassVar[dict[str, Callable]] = {
        "lam": positive,
        "mu": positive,
        "eta": positive,
        "m": odd_integer,
        "n": odd_integer,
        "b": odd_integer,
    }

    def __post_init__(self) -> None:
        super().__post_init__()
        m, n, b = (np.asarray(x, dtype=float) for x in (self.m, self.n, self.b))
        try:
            np.broadcast_shapes(m.shape, n.shape, b.shape)
        except ValueError:
            raise InvalidGainError(
                "m",
                f"m, n and b must be scalars or have the same length, got m = {show(self.m)}, "
                f"n = {show(self.n)}, b = {show(self.b)}",
            ) from None
        if not np.all(m > n):
            raise InvalidGainError("m", f"must be > n, got m = {show(self.m)}, n = {show(self.n)}")
        r = b + 1 - m / n
        if not np.all(r > 0):
            raise InvalidGainError(
                "b",
                f"b + 1 - m/n must be > 0 (else the reaching term |s|^(b+1-m/n) is singular "
                f"at s = 0), got {show(r)} with m = {show(self.m)}, n = {show(self.n)}, "
                f"b = {show(self.b)}",
            )
        if not np.all(r < 1):
            warn(
                f"b = {show(self.b)} >= m/n = {show(m / n)}: the reaching exponent "
                f"b + 1 - m/n = {show(r)} is >= 1, so reaching is asymptotic, not finite-time",
                TsmcWarning,
            )

    @property
    def k(self) -> np.ndarray:
        r""":math:`k = \mu n / (\eta m)`, the gain of the reaching term of eq. (7)."""
        return (
            np.asarray(self.mu) * np.asarray(self.n) / (np.asarray(self.eta) * np.asarray(self.m))
        )

    @property
    def r(self) -> np.ndarray:
        """:math:`r = b + 1 - m/n`, the exponent of the reaching term of eq. (7)."""
        return np.asarray(self.b) + 1 - np.asarray(self.m) / np.asarray(self.n)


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

    _checks: ClassVar[dict[str, Callable]] = {
        "lam": positive,
        "psi": positive,
        "dhat0": non_negative,
    }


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

    _checks: ClassVar[dict[str, Callable]] = {
        **ContinuousGains._checks,
        "psi": positive,
        "dhat0": non_negative,
    }


@dataclass(frozen=True)
class BarrierGains(Theorem2Gains):
    r"""Gains of the barrier laws, Remark 3, eqs. (31)-(34).

    Attributes:
        lam, mu, eta, m, n, b, psi, dhat0: as in :class:`Theorem2Gains` (phase 1).
        eps: ε of eq. (33), the region :math:`|s| < \varepsilon` the barrier keeps, > 0
            [rad/s]. While it holds, the tracking error tends to at most ε/λ. Sampled at
            period T it holds only if :math:`\varepsilon > T(1 + |d|)^2/2` (see
            :mod:`tsmc.barrier`).
        delta: δ of tsmc's sampled-data guard (see :mod:`tsmc.barrier`), in (0, 1): the
            barrier gain is at most :math:`\min(|s|/T, (1 - \delta)/\delta)` [rad/s²].
    """

    eps: Gain = 0.2
    delta: float = 1e-3

    _checks: ClassVar[dict[str, Callable]] = {
        **Theorem2Gains._checks,
        "eps": positive,
        "delta": fraction,
    }

    def __post_init__(self) -> None:
        super().__post_init__()
        PSDBarrier(self.eps, self.delta)  # its own checks (a representable δε)


@dataclass(frozen=True)
class ComputedTorqueGains(Gains):
    r"""Gains of the computed-torque baseline :math:`v = \ddot q_d - k_d \dot e - k_p e`.

    Attributes:
        kp: proportional gain, > 0 [1/s²] (:math:`\omega_n^2`).
        kd: derivative gain, > 0 [1/s] (:math:`2\zeta\omega_n`).
    """

    kp: Gain = 64.0
    kd: Gain = 16.0

    _checks: ClassVar[dict[str, Callable]] = {"kp": positive, "kd": positive}


@dataclass(frozen=True)
class SignGains(SurfaceGains):
    r"""Gains of classical sliding mode, :math:`v = \ddot q_d - \lambda\dot e - K\,\mathrm{sgn}(s)`.

    Attributes:
        lam: λ of eq. (4), > 0 [1/s].
        K: switching gain, larger than the disturbance bound, > 0 [rad/s²].
    """

    K: Gain = 30.0

    _checks: ClassVar[dict[str, Callable]] = {"lam": positive, "K": positive}


@dataclass(frozen=True)
class BoundaryLayerGains(SignGains):
    r"""Gains of boundary-layer sliding mode, :math:`K \operatorname{sat}(s/\phi)`.

    Attributes:
        lam: λ of eq. (4), > 0 [1/s].
        K: gain outside the layer, > 0 [rad/s²].
        phi: layer half-width φ, > 0 [rad/s].
    """

    phi: Gain = 0.05

    _checks: ClassVar[dict[str, Callable]] = {**SignGains._checks, "phi": positive}


@dataclass(frozen=True)
class SuperTwistingGains(SurfaceGains):
    r"""Gains of the super-twisting baseline (see :class:`tsmc.reaching.SuperTwisting`).

    Defaults follow :math:`k_1 = 1.5\sqrt{L}`, :math:`k_2 = 1.1 L` for L = 100 rad/s³.

    Attributes:
        lam: λ of eq. (4), > 0 [1/s].
        k1: gain of :math:`|s|^{1/2}\operatorname{sgn}(s)`, > 0.
        k2: gain of the integral of :math:`\operatorname{sgn}(s)`, > 0 [rad/s³].
    """

    k1: Gain = 15.0
    k2: Gain = 110.0

    _checks: ClassVar[dict[str, Callable]] = {"lam": positive, "k1": positive, "k2": positive}


@dataclass(frozen=True, eq=False)
class StepSpec:
    """What the control step of :mod:`tsmc.step` runs for one law on ``size`` coordinates.

    Attributes:
        mode: the bits of :mod:`tsmc.step` that select the law's pieces.
        parameters: the parameter rows ``P`` (``step.N_PARAMETERS``, size).
        initial: the block ``B`` of a fresh controller (``step.N_ROWS``, size).
        rho: the law's own reaching term ``rho(s, i)``, or None (a built-in term).
        rate: the law's own adaptation rate ``rate(s, i)``, or None (a built-in one).
        on_commit: ``on_commit(s, dt)`` after each accepted step (a term of one's own with
            state), or None.
        on_reset: called by ``TSMCController.reset()``, or None.
    """

    mode: int
    parameters: np.ndarray
    initial: np.ndarray
    rho: Callable[[float, int], float] | None = None
    rate: Callable[[float, int], float] | None = None
    on_commit: Callable[[np.ndarray, float], None] | None = None
    on_reset: Callable[[], None] | None = None

    @property
    def compilable(self) -> bool:
        """Whether the compiled step knows every piece (no term or rate of one's own)."""
        return self.rho is None and self.rate is None


class Law:
    r"""Base class of a control law: it says how :mod:`tsmc.step` computes it.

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


class SlidingModeLaw(Law):
    r"""A sliding-mode law: surface, optional reaching term, adaptive gain and barrier.

    .. math:: v = \ddot q_d - \lambda \dot e - \rho(s) - \hat D\, \sigma(s)

    with :math:`\sigma(s) = \operatorname{sgn}(s)` (or 1 for the printed eq. 24) and
    :math:`\hat D` the adaptive estimate, replaced per coordinate by the PSD barrier gain once
    that coordinate has switched (Remark 3). Every named law but computed torque is one; a law
    of one's own is one with pieces of one's own (see :mod:`tsmc.reaching` and
    :mod:`tsmc.adaptation`).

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
        reaching, adaptation, barrier = self.reaching, self.adaptation, self.barrier
        mode = step.SIGN_ROBUST if self.sign_robust else 0
        rho = rate = on_commit = on_reset = None
        if reaching is None:
            mode |= step.NONE
        else:
            mode |= reaching.kind
            P[step.RHO_A], P[step.RHO_B] = reaching.rows(size)
            if reaching.kind == step.CUSTOM:
                rho, on_commit, on_reset = reaching.value, reaching.commit, reaching.reset
        if adaptation is not None:
            mode |= step.ADAPTIVE
            P[step.P_EXP], P[step.PSI] = adaptation.rows(size)
            B[step.DHAT] = B[step.DHAT_USED] = adaptation.initial_value(size)
            if adaptation.kind == step.CUSTOM:
                mode |= step.CUSTOM_RATE
                rate = adaptation.rate
        if barrier is not None:
            mode |= step.BARRIER | (step.KEEP_REACHING if barrier.keep_reaching else 0)
            P[step.EPS], P[step.KNEE], P[step.FLOOR] = barrier.rows(size)
        return StepSpec(mode, P, B, rho, rate, on_commit, on_reset)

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

    def __init__(self, kp: Gain = 64.0, kd: Gain = 16.0, *, name: str = "computed_torque"):
        positive("kp", kp)
        positive("kd", kd)
        self.kp, self.kd, self.name = kp, kd, str(name)

    def step_spec(self, size: int) -> StepSpec:
        """See :meth:`Law.step_spec`."""
        P = np.zeros((step.N_PARAMETERS, size))
        kp, kd = positive("kp", self.kp, size), positive("kd", self.kd, size)
        P[step.LAM], P[step.RHO_A] = kp / kd, kd
        return StepSpec(step.COMPUTED_TORQUE, P, step.blank(size))

    def parameters(self) -> dict[str, Any]:
        """``kp`` and ``kd``."""
        return {"kp": self.kp, "kd": self.kd}

    def __repr__(self) -> str:
        return f"ComputedTorqueLaw(kp={self.kp!r}, kd={self.kd!r}, name={self.name!r})"


def _power_rate(g: dict) -> PowerRate:
    return PowerRate(g["mu"] * g["n"] / (g["eta"] * g["m"]), g["b"] + 1.0 - g["m"] / g["n"])


def _theorem2_adaptation(g: dict) -> AdaptiveGain:
    return AdaptiveGain(g["psi"], g["m"] / g["n"] - 1.0, g["dhat0"])


def _continuous(g: dict, name: str) -> SlidingModeLaw:
    return SlidingModeLaw(g["lam"], _power_rate(g), name=name)


def _theorem1(g: dict, name: str) -> SlidingModeLaw:
    return SlidingModeLaw(g["lam"], None, AdaptiveGain(g["psi"], 1.0, g["dhat0"]), name=name)


def _theorem2(g: dict, name: str) -> SlidingModeLaw:
    return SlidingModeLaw(g["lam"], _power_rate(g), _theorem2_adaptation(g), name=name)


def _theorem2_printed(g: dict, name: str) -> SlidingModeLaw:
    return SlidingModeLaw(
        g["lam"], _power_rate(g), _theorem2_adaptation(g), sign_robust=False, name=name
    )


def _barrier(keep_reaching: bool) -> Callable[[dict, str], SlidingModeLaw]:
    def build(g: dict, name: str) -> SlidingModeLaw:
        barrier = PSDBarrier(g["eps"], g["delta"], keep_reaching=keep_reaching)
        return SlidingModeLaw(g["lam"], _power_rate(g), _theorem2_adaptation(g), barrier, name=name)

    return build


def _computed_torque(g: dict, name: str) -> ComputedTorqueLaw:
    return ComputedTorqueLaw(g["kp"], g["kd"], name=name)


def _smc(g: dict, name: str) -> SlidingModeLaw:
    return SlidingModeLaw(g["lam"], Sign(g["K"]), name=name)


def _boundary_layer(g: dict, name: str) -> SlidingModeLaw:
    return SlidingModeLaw(g["lam"], Saturation(g["K"], g["phi"]), name=name)


def _super_twisting(g: dict, name: str) -> SlidingModeLaw:
    return SlidingModeLaw(g["lam"], SuperTwisting(g["k1"], g["k2"]), name=name)


@dataclass(frozen=True)
class LawSpec:
    """A law in the registry.

    Attributes:
        name: the law's name, as passed to ``TSMCController(law=...)``.
        gains: its gains dataclass.
        build: ``build(gain arrays, name) -> Law``, the arrays one value per coordinate.
        equations: where it comes from (the paper's equation numbers, or the literature).
        summary: one line for tables and ``--help``.
        paper: whether it is one of the paper's laws (else a classical baseline).
    """

    name: str
    gains: type[Gains]
    build: Callable[[dict[str, np.ndarray], str], Law]
    equations: str
    summary: str
    paper: bool


REGISTRY: dict[str, LawSpec] = {
    spec.name: spec
    for spec in [
        LawSpec(
            "continuous",
            ContinuousGains,
            _continuous,
            "eq. (7)",
            "continuous terminal law, k sig(s)^r",
            paper=True,
        ),
        LawSpec(
            "theorem1",
            Theorem1Gains,
            _theorem1,
            "eqs. (16)-(17)",
            "adaptive switching, dD = psi|s|, D sgn(s)",
            paper=True,
        ),
        LawSpec(
            "theorem2",
            Theorem2Gains,
            _theorem2,
            "eqs. (23)-(24), corrected",
            "adaptive terminal, k sig(s)^r + D sgn(s), dD = psi|s|^(m/n-1)",
            paper=True,
        ),
        LawSpec(
            "theorem2_printed",
            Theorem2Gains,
            _theorem2_printed,
            "eq. (24) as printed",
            "eq. (24) literally: k sig(s)^r + D (no sgn)",
            paper=True,
        ),
        LawSpec(
            "barrier",
            BarrierGains,
            _barrier(keep_reaching=False),
            "Remark 3, eqs. (31)-(34)",
            "theorem2, then the PSD barrier |s|/(eps-|s|) sgn(s) once |s| <= eps",
            paper=True,
        ),
        LawSpec(
            "barrier_tsmc",
            BarrierGains,
            _barrier(keep_reaching=True),
            "eqs. (24) and (31)",
            "theorem2, then k sig(s)^r + PSD barrier once |s| <= eps",
            paper=True,
        ),
        LawSpec(
            "computed_torque",
            ComputedTorqueGains,
            _computed_torque,
            "baseline",
            "computed torque, PD on e",
            paper=False,
        ),
        LawSpec(
            "smc", SignGains, _smc, "baseline", "classical sliding mode, K sgn(s)", paper=False
        ),
        LawSpec(
            "boundary_layer",
            BoundaryLayerGains,
            _boundary_layer,
            "baseline",
            "boundary-layer sliding mode, K sat(s/phi)",
            paper=False,
        ),
        LawSpec(
            "super_twisting",
            SuperTwistingGains,
            _super_twisting,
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


def make_gains(law: str, **gains) -> Gains:
    """The gains dataclass of the named ``law`` with the given values (the rest default).

    Raises:
        UnknownLawError: ``law`` is not in :data:`LAWS`.
        InvalidGainError: a gain is unknown to this law or outside its range.
    """
    spec = REGISTRY.get(law) if isinstance(law, str) else None
    if spec is None:
        raise UnknownLawError(str(law), LAWS)
    names = [f.name for f in fields(spec.gains)]
    for name in gains:
        if name not in names:
            raise InvalidGainError(
                name, f"law {law!r} has no such gain; its gains: {', '.join(names)}"
            )
    return spec.gains(**gains)


def make_law(law: str, gains: Gains, size: int) -> Law:
    """The named ``law`` with ``gains``, each broadcast to ``size`` output coordinates."""
    return REGISTRY[law].build(gains.arrays(size), law)

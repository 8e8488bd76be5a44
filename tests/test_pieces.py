"""The pieces carry their kernels: a law's step is built from them, compiled or not.

A reaching term (or adaptation law) given by kernels in the compiled subset runs with
``backend="numba"`` like tsmc's own; one without an implicit root is refused for
``discretization="implicit"`` at construction, naming it (it once fell silently into the sign
law's root); one that numba cannot compile says why it runs uncompiled. Expected values are
hand computations on the unit robot (M = 1, no gravity: τ = v).
"""

from __future__ import annotations

import decimal
import math
from dataclasses import dataclass

import numpy as np
import pytest

import tsmc
from robots import robot
from tsmc import InvalidInputError, TSMCController
from tsmc.control import step as step_module

UNIT = robot("unit")
Z = np.zeros(1)
T = 1e-3
needs_numba = pytest.mark.skipif(not step_module.available(), reason="numba is not installed")


@dataclass(frozen=True)
class TanhTerm(tsmc.ReachingTerm):
    """ρ(s) = K tanh(s/φ), given by kernels, with its implicit root."""

    K: float = 30.0
    phi: float = 0.05

    @staticmethod
    def rho(s, g):
        return g[0] * math.tanh(s / g[1])

    @staticmethod
    def root(st, T, g):  # x + T K tanh(x/φ) = s̃: increasing in x, bisection on [−|s̃|, |s̃|]
        lo, hi = -abs(st), abs(st)
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            if mid + T * g[0] * math.tanh(mid / g[1]) < st:
                lo = mid
            else:
                hi = mid
        return 0.5 * (lo + hi)


@dataclass(frozen=True)
class TanhWithoutRoot(tsmc.ReachingTerm):
    """The same term with no implicit root: the case that was a silently wrong law."""

    K: float = 30.0
    phi: float = 0.05

    @staticmethod
    def rho(s, g):
        return g[0] * math.tanh(s / g[1])


@dataclass(frozen=True)
class LinearRate(tsmc.AdaptationLaw):
    """D̂' = c |s|, given by its kernel (Theorem 1's rate)."""

    c: float = 3.0
    initial: float = 0.2

    @staticmethod
    def increment(s, T, g):
        return g[0] * T * abs(s)


def hand_root(st: float, K: float, phi: float) -> float:
    """X + T K tanh(x/φ) = s̃ by 200 bisections, independent of the kernel's code."""
    lo, hi = -abs(st), abs(st)
    for _ in range(200):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if mid + T * K * math.tanh(mid / phi) < st else (lo, mid)
    return (lo + hi) / 2


def test_a_compiled_reaching_term_without_an_implicit_root_is_refused_for_implicit_naming_it():
    """Regression: a compiled term without its root ran implicit as the sign law's root.

    (max|e| 4.18 rad, status ok, no warning, on the paper's arm.) It is now an error at
    construction that names the term; explicit runs.
    """
    law = tsmc.SlidingModeLaw(lam=2.0, reaching=TanhWithoutRoot())
    with pytest.raises(
        InvalidInputError, match=r"^discretization: TanhWithoutRoot has no implicit root"
    ):
        TSMCController(UNIT, law, discretization="implicit", backend="python")
    tau = TSMCController(UNIT, law, backend="python").compute(Z, np.array([0.02]), Z, dt=T)
    assert tau[0] == pytest.approx(-2.0 * 0.02 - 30.0 * math.tanh(0.02 / 0.05), rel=1e-14)


@pytest.mark.parametrize("s", [0.3, -0.01, 1e-5])
def test_a_reaching_term_of_kernels_is_the_hand_computed_law_explicit_and_implicit(s):
    law = tsmc.SlidingModeLaw(lam=2.0, reaching=TanhTerm())
    explicit = TSMCController(UNIT, law, backend="python").compute(Z, np.array([s]), Z, dt=T)
    assert explicit[0] == pytest.approx(-2.0 * s - 30.0 * math.tanh(s / 0.05), rel=1e-13)
    implicit = TSMCController(UNIT, law, discretization="implicit", backend="python")
    x = hand_root(s, 30.0, 0.05)
    tau = implicit.compute(Z, np.array([s]), Z, dt=T)[0]
    assert tau == pytest.approx(-2.0 * s - (s - x) / T, rel=1e-9, abs=1e-9)


@needs_numba
@pytest.mark.parametrize("discretization", ["explicit", "implicit"])
@pytest.mark.parametrize("estimator", [None, "tde"])
def test_a_users_term_of_kernels_runs_compiled_with_the_python_torques(discretization, estimator):
    law = tsmc.SlidingModeLaw(lam=[2.0, 3.0, 4.0], reaching=TanhTerm(K=[30.0, 20.0, 10.0]),
                              adaptation=LinearRate(), name="tanh")  # fmt: skip
    options = dict(discretization=discretization, estimator=estimator)
    fast = TSMCController("mobayen2021_3dof", law, backend="numba", **options)
    plain = TSMCController("mobayen2021_3dof", law, backend="python", **options)
    assert TSMCController("mobayen2021_3dof", law, **options).backend == "numba"  # auto
    rng = np.random.default_rng(3)
    for _ in range(40):
        row = [0.05 * rng.standard_normal(3) for _ in range(5)]
        np.testing.assert_allclose(fast.compute(*row), plain.compute(*row), rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(fast.state.dhat, plain.state.dhat, rtol=1e-12)
    assert fast.state.dhat[0] > 0.2  # the user's rate integrated


@dataclass(frozen=True)
class OutsideTheSubset(tsmc.ReachingTerm):
    """A term of kernels that numba cannot compile (it calls decimal.Decimal)."""

    K: float = 1.0

    @staticmethod
    def rho(s, g):
        return g[0] * float(decimal.Decimal(s))

    @staticmethod
    def root(st, T, g):
        return st / (1.0 + T * g[0])


@needs_numba
def test_a_term_outside_the_compiled_subset_says_why_it_runs_uncompiled():
    law = tsmc.SlidingModeLaw(lam=2.0, reaching=OutsideTheSubset())
    with pytest.warns(tsmc.TsmcWarning, match=r"runs uncompiled.*numba cannot compile the kernels "
                      r"of OutsideTheSubset"):  # fmt: skip
        controller = TSMCController(UNIT, law)
    assert controller.backend == "python"
    tau = controller.compute(Z, np.array([0.5]), Z, dt=T)
    assert tau[0] == pytest.approx(-2.0 * 0.5 - 0.5, rel=1e-14)
    with pytest.raises(InvalidInputError, match=r"^backend: the step cannot run compiled: numba"):
        TSMCController(UNIT, law, backend="numba")


@needs_numba
def test_a_term_given_by_its_method_value_says_how_to_compile_it():
    class Cubic(tsmc.ReachingTerm):
        def value(self, s, i):
            return s**3

    law = tsmc.SlidingModeLaw(lam=1.0, reaching=Cubic())
    with pytest.raises(InvalidInputError, match=r"give it a static kernel rho\(s, g\)"):
        TSMCController(UNIT, law, backend="numba")


def test_a_term_of_kernels_must_be_a_dataclass_of_its_gains():
    class Loose(tsmc.ReachingTerm):
        @staticmethod
        def rho(s, g):
            return g[0] * s

    law = tsmc.SlidingModeLaw(lam=1.0, reaching=Loose())
    with pytest.raises(InvalidInputError, match=r"^reaching: Loose is given by kernels, so its"):
        TSMCController(UNIT, law, backend="python")


def test_an_adaptive_boundary_layer_is_solved_implicitly_at_the_shifted_sliding_variable():
    r"""X = s̃ − T(K sat(x/φ) + D̂ sgn x): the layer's root at s̃ − T D̂ sgn s̃ (new with pieces).

    The root by hand: past the set-valued part (|s̃| > T D̂), x solves the layer's piecewise
    linear equation at s' = s̃ − T D̂; inside the layer x = s' φ/(φ + T K).
    """
    K, phi, D = 3.0, 0.1, 0.4
    law = tsmc.SlidingModeLaw(lam=2.0, reaching=tsmc.Saturation(K=K, phi=phi),
                              adaptation=tsmc.AdaptiveGain(psi=1.0, initial=D))  # fmt: skip
    for s in (0.05, -0.05, 3e-4):
        ctrl = TSMCController(UNIT, law, discretization="implicit", backend="python")
        tau = ctrl.compute(Z, np.array([s]), Z, dt=T)[0]
        if abs(s) <= T * D:
            x = 0.0
        else:
            shifted = s - T * D * math.copysign(1.0, s)
            x = shifted * phi / (phi + T * K)
        assert tau == pytest.approx(-2.0 * s - (s - x) / T, rel=1e-12, abs=1e-12)


def test_super_twisting_with_an_adaptive_gain_has_no_implicit_step_and_says_so():
    law = tsmc.SlidingModeLaw(lam=2.0, reaching=tsmc.SuperTwisting(k1=3.0, k2=5.0),
                              adaptation=tsmc.AdaptiveGain(psi=1.0))  # fmt: skip
    with pytest.raises(InvalidInputError, match=r"^discretization: no implicit step for SuperTw"):
        TSMCController(UNIT, law, discretization="implicit")
    TSMCController(UNIT, law)  # explicit is fine


def test_the_printed_eq24_implicit_is_the_power_roots_at_s_minus_t_dhat():
    """sign_robust=False: x = s̃ − T(k sig(x)^r + D̂), solved by hand with r = 1 (linear)."""
    law = tsmc.SlidingModeLaw(lam=2.0, reaching=tsmc.PowerRate(k=5.0, r=1.0),
                              adaptation=tsmc.AdaptiveGain(psi=1.0, initial=0.7),
                              sign_robust=False)  # fmt: skip
    for s in (0.3, -0.3, 1e-4):
        ctrl = TSMCController(UNIT, law, discretization="implicit", backend="python")
        x = (s - T * 0.7) / (1.0 + T * 5.0)  # x + T 5 x = s̃ − T D̂ (no set-valued part)
        tau = ctrl.compute(Z, np.array([s]), Z, dt=T)[0]
        assert tau == pytest.approx(-2.0 * s - (s - x) / T, rel=1e-12, abs=1e-12)


def test_a_users_implicit_sign_law_with_the_printed_dhat_commands_the_closed_form_root(
    each_backend: str,
) -> None:
    """sign_robust=False with a Sign term: x + T(K sgn x + D̂) = s̃, D̂ adapting, by hand.

    Closed form: with s' = s̃ − T D̂ (D̂ without sgn moves s̃ one way only), x = 0 if
    |s'| ≤ T K, else s' − T K sgn s'. Gap: the printed D̂ was checked only with the power
    rate (no set-valued part), one period, uncompiled; backend agreement cannot see a step
    that shifts s̃ the wrong way (+T D̂): both backends run it.
    """
    K, psi, dhat = 0.5, 2.0, 0.7
    law = tsmc.SlidingModeLaw(lam=2.0, reaching=tsmc.Sign(K=K),
                              adaptation=tsmc.AdaptiveGain(psi=psi, initial=dhat),
                              sign_robust=False)  # fmt: skip
    ctrl = TSMCController(UNIT, law, discretization="implicit")
    assert ctrl.backend == each_backend
    outcomes = set()
    for s in (0.3, -0.3, 1e-4, 1e-3, -2e-4):
        shifted = s - T * dhat
        x = 0.0 if abs(shifted) <= T * K else shifted - T * K * math.copysign(1.0, shifted)
        outcomes.add((x == 0.0, x * s > 0.0))
        tau = ctrl.compute(Z, np.array([s]), Z, dt=T)[0]
        assert tau == pytest.approx(-2.0 * s - (s - x) / T, rel=1e-12, abs=1e-12), s
        dhat += T * psi * abs(s)  # D̂' = ψ|s|, explicit Euler after the command
        assert ctrl.state.dhat[0] == pytest.approx(dhat, rel=1e-14)
    # the root on the set, on the side of s̃, and across it (1e-4 − T D̂ < −T K)
    assert outcomes == {(True, False), (False, True), (False, False)}


def test_gains_are_checked_once_by_the_piece_that_takes_them_with_the_laws_names():
    """One vocabulary: the named law's η is the power rate's η, checked there, named eta."""
    with pytest.raises(tsmc.InvalidGainError, match=r"^gain 'eta': must be > 0"):
        tsmc.Theorem2Gains(eta=0.0)
    with pytest.raises(tsmc.InvalidGainError, match=r"^gain 'eta': must be > 0"):
        tsmc.PowerRate.terminal(mu=1.0, eta=-1.0, m=5, n=3, b=1)
    with pytest.raises(tsmc.InvalidGainError, match=r"^gain 'dhat0': must be >= 0"):
        tsmc.Theorem1Gains(dhat0=-1.0)
    with pytest.raises(tsmc.InvalidGainError, match=r"^gain 'm': has 3 values where mu has 2"):
        tsmc.ContinuousGains(mu=[1.0, 2.0], m=[5, 5, 5])
    term = tsmc.PowerRate.terminal(mu=0.6, eta=0.1, m=5, n=3, b=1)
    assert term.k == pytest.approx(0.6 * 3 / (0.1 * 5), rel=1e-15)
    assert term.r == pytest.approx(1 + 1 - 5 / 3, rel=1e-15)
    gains = tsmc.ContinuousGains(mu=0.6, eta=0.1)
    assert gains.k == term.k and gains.r == term.r


NOTEBOOK_CELL = """
@dataclass(frozen=True)
class Linear(tsmc.ReachingTerm):
    K: float = 3.0

    @staticmethod
    def rho(s, g):
        return g[0] * s

    @staticmethod
    def root(st, T, g):
        return st / (1.0 + T * g[0])
"""


@needs_numba
def test_a_term_defined_where_there_is_no_source_file_compiles_without_a_disk_cache():
    """A notebook's term (code without a file): numba cannot cache it, so it is not cached.

    Regression: numba's disk cache needs a source file; without one, the term ran uncompiled.
    """
    namespace = {"dataclass": dataclass, "tsmc": tsmc, "__name__": "notebook"}
    exec(compile(NOTEBOOK_CELL, "<ipython-input-1>", "exec", dont_inherit=True), namespace)
    law = tsmc.SlidingModeLaw(lam=2.0, reaching=namespace["Linear"]())
    controller = TSMCController(UNIT, law, discretization="implicit")
    assert controller.backend == "numba"
    tau = controller.compute(Z, np.array([0.5]), Z, dt=T)[0]
    x = 0.5 / (1.0 + T * 3.0)
    assert tau == pytest.approx(-2.0 * 0.5 - (0.5 - x) / T, rel=1e-12)

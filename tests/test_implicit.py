"""The implicit (backward-Euler) solves of tsmc.implicit, uncompiled and compiled by numba.

Every solve is checked against its own equation, evaluated exactly (mpmath, 256 bits) at the
float it returns: the residual of ``x = s̃ − T w(x)`` (for set-valued w at x = 0, the distance
of s̃ − x from the set T·W(0)) is at most 1e-12 · max(1, |s̃|, |x|, and for the constant law
its terms T D and T k|x|^r, which cancel each other where T D ≫ |s̃|). The barrier laws are
ill-conditioned near their barrier (w' ~ ε/(ε − |x|)² there, so one ulp of x moves T·w by
far more than 1e-12 |s̃|); there the check is that x is within two ulps of the exact root
(the exact residual changes sign between x − 2 ulp and x + 2 ulp).
"""

from __future__ import annotations

import itertools
import math
import struct
import types

import mpmath
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tsmc.control import implicit
from tsmc.control.pieces import power_rate
from tsmc.control.pieces.barrier import barrier_root
from tsmc.control.pieces.power_rate import barrier_power_root, power_sign_root
from tsmc.control.pieces.saturation import saturation_root
from tsmc.control.pieces.sign import sign_root
from tsmc.control.pieces.super_twisting import super_twisting_implicit

BACKENDS = ["python", "numba"]
TOL = 1e-12
CUBIC_TOL = 1e-15
"""The relative residual of Cardano's root and of Newton's for r < 1, as measured with a
margin: 4.6e-16 (3.9e-14 without Cardano's Newton polish) and 2.5e-16."""
# 7.0: with p = T k tiny or 0 (k = 0 below) y³ exceeds c = 7 by an ulp: the cap of
# cardano_magnitude keeps |x| <= |s̃| there.
EXTREME_S = [0.0, 1e-300, 1e-12, 0.3, 1.0, 7.0, 1e12, 1e300]
EXTREME_S = sorted({v for a in EXTREME_S for v in (a, -a)})
PERIODS = [1e-6, 1e-3, 1.0, 1e2]
GAINS = [0.0, 1e-6, 1.0, 1e6]
EXPONENTS = [1.0 / 3.0, 0.2, 0.5, 0.7, 1.0, 1.5, 2.0]
EPSILONS = [1e-3, 0.2, 10.0]
LAYERS = [0.0, 1e-6, 0.05, 1.0]


def power_const_root(st, T, k, r, D):
    """The printed eq. 24's implicit root as the step forms it: the power rate's at s̃ − T D."""
    return power_sign_root(st - T * D, T, k, r, 0.0)


SOLVERS = {
    "sign_root": sign_root,
    "power_sign_root": power_sign_root,
    "power_const_root": power_const_root,
    "barrier_root": barrier_root,
    "barrier_power_root": barrier_power_root,
    "saturation_root": saturation_root,
    "super_twisting_implicit": super_twisting_implicit,
    "depressed_cubic_root": implicit.depressed_cubic_root,
    "cardano_magnitude": implicit.cardano_magnitude,
    "newton_magnitude": implicit.newton_magnitude,
    "power_magnitude": implicit.power_magnitude,
}
"""The pieces' implicit roots and the solvers they share (tsmc.control.implicit)."""
plain = types.SimpleNamespace(**SOLVERS)


def _numba_namespace():
    """Every solver compiled by numba the way the step's kernels are (``njit_tree``)."""
    pytest.importorskip("numba")
    from tsmc.compiling import njit_tree

    return types.SimpleNamespace(**{name: njit_tree(f) for name, f in SOLVERS.items()})


@pytest.fixture(scope="module")
def compiled():
    return _numba_namespace()


@pytest.fixture(scope="module", params=BACKENDS)
def solve(request):
    """The module's functions, uncompiled (plain floats) or compiled by numba."""
    if request.param == "python":
        return plain
    return request.getfixturevalue("compiled")


# ---------------------------------------------------------------- exact residuals (mpmath)


def mp(v):
    return mpmath.mpf(v)


def sgn(v):
    return (v > 0) - (v < 0)


def sig(x, r):
    """The signed power |x|^r sgn(x), exactly."""
    if x == 0:
        return mp(0)
    return sgn(x) * mpmath.power(abs(mp(x)), mp(r))


def distance(value, lo, hi):
    """The distance of value from the interval [lo, hi]."""
    if value < lo:
        return lo - value
    if value > hi:
        return value - hi
    return mp(0)


def residual(law, x, s0, T, *g):
    """The exact distance of s̃ − x from the set T·W(x) of the law's robust part.

    Also returns the largest term of T·w whose sign may differ from the others' (T D of the
    constant law, which T k sig(x)^r can cancel), to scale the residual with; 0 otherwise.
    """
    big = 0.0
    with mpmath.workprec(256):
        T_ = mp(T)
        if law == "sign":
            (K,) = g
            lo = hi = T_ * mp(K) * sgn(x)
            if x == 0:
                lo, hi = -T_ * mp(K), T_ * mp(K)
        elif law == "power_sign":
            k, r, D = g
            lo = hi = T_ * (mp(k) * sig(x, r) + mp(D) * sgn(x))
            if x == 0:
                lo, hi = -T_ * mp(D), T_ * mp(D)
        elif law == "power_const":
            k, r, D = g
            lo = hi = T_ * (mp(k) * sig(x, r) + mp(D))
            big = float(max(T_ * mp(D), abs(T_ * mp(k) * sig(x, r))))
        elif law == "barrier":
            (eps,) = g
            lo = hi = T_ * mp(x) / (mp(eps) - abs(mp(x)))
        elif law == "barrier_power":
            k, r, eps = g
            lo = hi = T_ * (mp(k) * sig(x, r) + mp(x) / (mp(eps) - abs(mp(x))))
        elif law == "saturation":
            K, phi = g
            if phi == 0:
                y = sgn(x)
                lo, hi = (-1, 1) if x == 0 else (y, y)
                lo, hi = T_ * mp(K) * lo, T_ * mp(K) * hi
            else:
                y = mp(x) / mp(phi)
                lo = hi = T_ * mp(K) * max(mp(-1), min(mp(1), y))
        else:
            raise ValueError(law)
        return float(distance(mp(s0) - mp(x), lo, hi)), big


def signed_residual(law, x, s0, T, *g):
    """The exact x − s̃ + T w(x), for a single-valued w near x (x ≠ 0)."""
    with mpmath.workprec(256):
        if law == "barrier":
            (eps,) = g
            if abs(x) >= eps:
                return math.inf * sgn(x)
            w = mp(x) / (mp(eps) - abs(mp(x)))
        elif law == "barrier_power":
            k, r, eps = g
            if abs(x) >= eps:
                return math.inf * sgn(x)
            w = mp(k) * sig(x, r) + mp(x) / (mp(eps) - abs(mp(x)))
        else:
            raise ValueError(law)
        return float(mp(x) - mp(s0) + mp(T) * w)


def near_root(law, x, s0, T, *g):
    """Whether the exact root lies within two ulps of x (the residual changes sign there)."""
    below = math.nextafter(math.nextafter(x, -math.inf), -math.inf)
    above = math.nextafter(math.nextafter(x, math.inf), math.inf)
    return signed_residual(law, below, s0, T, *g) <= 0.0 <= signed_residual(law, above, s0, T, *g)


ILL_CONDITIONED = {"barrier", "barrier_power"}
FUNCTIONS = {
    "sign": "sign_root",
    "power_sign": "power_sign_root",
    "power_const": "power_const_root",
    "barrier": "barrier_root",
    "barrier_power": "barrier_power_root",
    "saturation": "saturation_root",
}


def check(law, x, s0, T, *g):
    """The residual bound, the sign of x and |x| ≤ |s̃| (s̃ − T D for the constant law).

    Returns the residual relative to its scale, and whether the near-root test was needed.
    """
    assert math.isfinite(x), (law, x, s0, T, g)
    res, big = residual(law, x, s0, T, *g)
    scale = max(1.0, abs(s0), abs(x), big)
    needed = False
    if res > TOL * scale:
        assert law in ILL_CONDITIONED, (law, x, s0, T, g, res)
        assert near_root(law, x, s0, T, *g), (law, x, s0, T, g, res)
        needed = True
    reference = s0
    if law == "power_const":
        reference = s0 - T * g[2]
        assert abs(x) <= abs(reference) * (1 + 2e-16) + 1e-300, (law, x, s0, T, g)
    else:
        assert abs(x) <= abs(s0), (law, x, s0, T, g)
    assert x == 0.0 or sgn(x) == sgn(reference), (law, x, s0, T, g)
    if law in ILL_CONDITIONED:
        assert abs(x) < g[-1], (law, x, s0, T, g)
    return res / scale, needed


def extreme_cases(law):
    """Every combination of the extreme values of the law's arguments."""
    if law == "sign":
        grid = itertools.product(EXTREME_S, PERIODS, GAINS)
    elif law in ("power_sign", "power_const"):
        grid = itertools.product(EXTREME_S, PERIODS, GAINS, EXPONENTS, GAINS)
    elif law == "barrier":
        grid = itertools.product(EXTREME_S, PERIODS, EPSILONS)
    elif law == "barrier_power":
        grid = itertools.product(EXTREME_S, PERIODS, GAINS, EXPONENTS, EPSILONS)
    else:
        grid = itertools.product(EXTREME_S, PERIODS, GAINS, LAYERS)
    return list(grid)


def random_cases(law, n, seed):
    """Random argument tuples, seeded: log-uniform magnitudes.

    s̃ from 1e-12 to 1e12 (either sign), T 1e-6..1e2, gains 1e-6..1e6 (D = 0 one time in
    ten), r in [0.1, 3] or 1/3, ε 1e-4..1e2, φ 1e-6..1.
    """
    rng = np.random.default_rng(seed)

    def logu(lo, hi, size=n):
        return 10.0 ** rng.uniform(lo, hi, size)

    s = logu(-12, 12) * rng.choice([-1.0, 1.0], n)
    T = logu(-6, 2)
    k, K, D = logu(-6, 6), logu(-6, 6), logu(-6, 6)
    D[rng.random(n) < 0.1] = 0.0
    r = np.where(rng.random(n) < 0.3, 1.0 / 3.0, rng.uniform(0.1, 3.0, n))
    eps, phi = logu(-4, 2), logu(-6, 0)
    columns = {
        "sign": (s, T, K),
        "power_sign": (s, T, k, r, D),
        "power_const": (s, T, k, r, D),
        "barrier": (s, T, eps),
        "barrier_power": (s, T, k, r, eps),
        "saturation": (s, T, K, phi),
    }[law]
    return [tuple(float(c[i]) for c in columns) for i in range(n)]


# ---------------------------------------------------------------- residuals and properties


@pytest.mark.parametrize("law", list(FUNCTIONS))
def test_residual_extreme_inputs(solve, law):
    function = getattr(solve, FUNCTIONS[law])
    worst, near = 0.0, 0
    for args in extreme_cases(law):
        rel, needed = check(law, function(*args), *args)
        if needed:
            near += 1
        else:
            worst = max(worst, rel)
    assert worst <= TOL
    if law not in ILL_CONDITIONED:
        assert near == 0


@pytest.mark.parametrize("law", list(FUNCTIONS))
def test_residual_random_inputs(solve, law):
    function = getattr(solve, FUNCTIONS[law])
    worst, near = 0.0, 0
    for args in random_cases(law, 3000, seed=sorted(FUNCTIONS).index(law)):
        rel, needed = check(law, function(*args), *args)
        if needed:
            near += 1
        else:
            worst = max(worst, rel)
    assert worst <= TOL


def test_nan_gives_nan(solve):
    nan = math.nan
    assert math.isnan(solve.sign_root(nan, 1e-3, 1.0))
    assert math.isnan(solve.power_sign_root(nan, 1e-3, 1.0, 1.0 / 3.0, 1.0))
    assert math.isnan(solve.power_sign_root(nan, 1e-3, 1.0, 0.7, 1.0))
    assert math.isnan(solve.power_const_root(nan, 1e-3, 1.0, 0.7, 1.0))
    assert math.isnan(solve.barrier_root(nan, 1e-3, 0.2))
    assert math.isnan(solve.barrier_power_root(nan, 1e-3, 1.0, 0.5, 0.2))
    assert math.isnan(solve.saturation_root(nan, 1e-3, 1.0, 0.05))
    x, z = solve.super_twisting_implicit(nan, 0.0, 1e-3, 1.0, 1.0)
    assert math.isnan(x) and math.isnan(z)


barrier_settings = settings(max_examples=400, deadline=None, derandomize=True)
finite_s = st.floats(-1e300, 1e300, allow_nan=False, allow_infinity=False)
periods = st.floats(1e-9, 1e3)
epsilons = st.floats(1e-6, 1e3)


@barrier_settings
@given(s0=finite_s, T=periods, eps=epsilons)
def test_implicit_barrier_is_never_crossed(solve, s0, T, eps):
    x = solve.barrier_root(s0, T, eps)
    assert abs(x) < eps
    assert x == 0.0 or sgn(x) == sgn(s0)
    assert abs(x) <= abs(s0)


@barrier_settings
@given(
    s0=finite_s,
    T=periods,
    k=st.floats(0.0, 1e6),
    r=st.one_of(st.just(1.0 / 3.0), st.floats(0.05, 3.0)),
    eps=epsilons,
)
def test_implicit_barrier_with_reaching_is_never_crossed(solve, s0, T, k, r, eps):
    x = solve.barrier_power_root(s0, T, k, r, eps)
    assert abs(x) < eps
    assert x == 0.0 or sgn(x) == sgn(s0)
    assert abs(x) <= abs(s0)
    # Both terms push s back: x is no farther out than with either one alone (to rounding).
    assert abs(x) <= abs(solve.barrier_root(s0, T, eps)) * (1 + 1e-15) + 1e-300


@barrier_settings
@given(s0=st.floats(-1e12, 1e12), T=periods, eps=epsilons)
def test_implicit_barrier_residual(solve, s0, T, eps):
    check("barrier", solve.barrier_root(s0, T, eps), s0, T, eps)


# ---------------------------------------------------------------- the closed forms


def cubic_cases():
    """(c, p) with u = (c/2)/(p/3)^(3/2) log-uniform over 1e-300..1e300, c and p normal."""
    rng = np.random.default_rng(7)
    cases = []
    while len(cases) < 4000:
        log_p = rng.uniform(-100, 100)
        log_u = rng.uniform(-300, 300)
        log_c = math.log10(2.0) + log_u + 1.5 * (log_p - math.log10(3.0))
        if -300 < log_c < 300:
            cases.append((10.0**log_c, 10.0**log_p))
    for log_u in (-300, -100, -1, 0, 1, 100, 300):  # the ends and the switch of branch
        cases.append((2.0 * 10.0**log_u, 3.0))
    cases += [(1e-300, 1e-300), (1e300, 1e300), (1e300, 1e-300), (1.0, 0.0)]
    return cases


def test_cardano_residual_over_the_whole_range(solve):
    """y³ + p y = c to 1e-15 relative, for (c/2)/(p/3)^(3/2) from 1e-300 to 1e300.

    Gap: at 1e-12 the check passed without the two Newton steps that polish the closed form
    (113 ulp, 3.9e-14); with them the worst is 4.6e-16 (about 2 ulp), hence CUBIC_TOL.
    """
    worst = 0.0
    with mpmath.workprec(256):
        for c, p in cubic_cases():
            y = solve.depressed_cubic_root(c, p)
            assert y > 0.0
            rel = abs(mp(y) ** 3 + mp(p) * mp(y) - mp(c)) / mp(c)
            worst = max(worst, float(rel))
    assert worst <= CUBIC_TOL


def test_cardano_magnitude_is_never_above_c_when_p_is_tiny(solve: types.SimpleNamespace) -> None:
    """A root a of a + p a^(1/3) = c is at most c; the cube of the cubic's root may not be.

    Gap: with p = 0 or tiny, y³ exceeds c by one ulp for about a fifth of the values of c
    (c = 7, p = 0 among them), which would make |x| > |s̃|; the cap was never tested.
    """
    assert solve.cardano_magnitude(7.0, 0.0) <= 7.0
    rng = np.random.default_rng(17)
    for c in 10.0 ** rng.uniform(-12, 12, 2000):
        for p in (0.0, 1e-300, 1e-18, 1e-12):
            assert solve.cardano_magnitude(float(c), p) <= c, (c, p)


def test_cardano_equals_safeguarded_newton(solve):
    """The closed form of r = 1/3 and the general Newton path agree to 1e-12 relative."""
    worst = 0.0
    for c, p in cubic_cases():
        a = solve.cardano_magnitude(c, p)
        b = solve.newton_magnitude(c, p, 1.0 / 3.0)
        if min(a, b) < 1e-290:  # a ≈ (c/p)³ is subnormal or 0: agreement is absolute
            assert max(a, b) < 1e-290
            continue
        worst = max(worst, abs(a - b) / abs(a))
    assert worst <= TOL
    # And power_magnitude picks the closed form for r = 1/3.
    assert solve.power_magnitude(2.0, 0.5, 1.0 / 3.0) == solve.cardano_magnitude(2.0, 0.5)


def test_newton_converges_in_few_steps(monkeypatch):
    """The safeguarded Newton iterations end well before their cap of 100 (uncompiled).

    With the cap at 20 every result is the same, bit for bit, over the whole test range.
    """
    power = [*random_cases("power_sign", 1000, 21), *extreme_cases("power_sign")[::2]]
    barrier = [*random_cases("barrier_power", 1000, 22), *extreme_cases("barrier_power")[::2]]
    cubic = cubic_cases()[::2]

    def results():
        return (
            [power_sign_root(*a) for a in power],
            [barrier_power_root(*a) for a in barrier],
            [implicit.newton_magnitude(c, p, r) for c, p in cubic for r in (0.1, 0.7, 2.0)],
        )

    full = results()
    monkeypatch.setattr(implicit, "ITERATIONS", 20)
    monkeypatch.setattr(power_rate, "ITERATIONS", 20)
    assert results() == full


def test_newton_keeps_iterating_where_its_slope_overflows(solve: types.SimpleNamespace) -> None:
    """Newton's a solves a + p a^r = c to 1e-15 relative over the cubic's c and p, r < 1.

    Gap: with a tiny and p large the slope 1 + r p a^(r−1) overflowed, the Newton step was 0
    and the solve stopped where it started: at its lower bound (c/(2p))^(1/r), a residual of
    c/2 (r = 0.1: a 1024 times too small). The worst is now 2.5e-16 (results that are
    subnormal or zero, below 1e-290, are left out: they have fewer digits).
    """
    worst, checked = 0.0, 0
    with mpmath.workprec(256):
        for c, p in cubic_cases():
            for r in (0.05, 0.1, 0.2, 0.5, 0.9):
                a = solve.newton_magnitude(c, p, r)
                if a < 1e-290:
                    continue
                rel = abs(mp(a) + mp(p) * mpmath.power(mp(a), mp(r)) - mp(c)) / mp(c)
                worst = max(worst, float(rel))
                checked += 1
    assert worst <= CUBIC_TOL
    assert checked > 10000


def test_newton_matches_closed_forms(solve):
    """Newton agrees to 1e-12 with r = 1/2 (a quadratic in √a) and r = 2 (in a)."""
    rng = np.random.default_rng(3)
    for _ in range(2000):
        c, p = 10.0 ** rng.uniform(-12, 12), 10.0 ** rng.uniform(-12, 12)
        y = 2.0 * c / (p + math.sqrt(p * p + 4.0 * c))  # y² + p y = c
        a = solve.newton_magnitude(c, p, 0.5)
        assert abs(a - y * y) <= TOL * y * y
        b = 2.0 * c / (1.0 + math.sqrt(1.0 + 4.0 * p * c))  # a + p a² = c
        a = solve.newton_magnitude(c, p, 2.0)
        assert abs(a - b) <= TOL * b


def test_sign_law_is_saturated_by_the_implicit_solve(solve):
    """The command (s̃ − x)/T is K sat(s̃/(T K)), to rounding (of s̃ − x included)."""
    rng = np.random.default_rng(11)
    exact = 0
    n = 5000
    for _ in range(n):
        s0 = float(10.0 ** rng.uniform(-8, 6) * rng.choice([-1.0, 1.0]))
        T, K = float(10.0 ** rng.uniform(-6, 2)), float(10.0 ** rng.uniform(-6, 6))
        x = solve.sign_root(s0, T, K)
        w = (s0 - x) / T
        y = s0 / (T * K)
        reference = K * max(-1.0, min(1.0, y))
        bound = 4 * 2.2e-16 * abs(reference) + 2 * 2.2e-16 * abs(s0) / T
        assert abs(w - reference) <= bound, (s0, T, K, w, reference)
        exact += w == reference
        if abs(s0) <= T * K:
            assert x == 0.0
    assert exact > n // 4  # most are bit-exact; the rest differ in the last bits only


def test_saturation_law_inside_and_outside(solve):
    # inside the layer: x = s̃ φ/(φ + T K), so w = K x/φ exactly on the nominal model
    x = solve.saturation_root(0.02, 1e-3, 10.0, 0.05)
    assert x == pytest.approx(0.02 * 0.05 / 0.06, rel=1e-15) and abs(x) <= 0.05
    # outside: x = s̃ − T K sgn(s̃)
    assert solve.saturation_root(-1.0, 1e-3, 10.0, 0.05) == -1.0 + 1e-2
    # the two branches meet at |s̃| = φ + T K
    assert solve.saturation_root(0.06, 1e-3, 10.0, 0.05) == pytest.approx(0.05, rel=1e-15)


def test_barrier_closed_form(solve):
    # a² − (ε + T + s) a + s ε = 0, the smaller root
    s0, T, eps = 0.5, 1e-2, 0.2
    B = eps + T + s0
    a = (B - math.sqrt(B * B - 4 * s0 * eps)) / 2
    assert solve.barrier_root(s0, T, eps) == pytest.approx(a, rel=1e-14)
    assert solve.barrier_root(-s0, T, eps) == -solve.barrier_root(s0, T, eps)
    # far out, the root is the float just below ε
    assert solve.barrier_root(1e300, 1e-9, 0.2) == math.nextafter(0.2, 0.0)
    assert solve.barrier_root(-math.inf, 1e-3, 0.2) == -math.nextafter(0.2, 0.0)


def test_power_const_has_no_dead_zone(solve):
    # theorem2_printed: s̃ inside T D still moves to −(...): x has the sign of s̃ − T D
    x = solve.power_const_root(1e-4, 1e-3, 1.0, 0.5, 1.0)
    assert x < 0.0
    assert residual("power_const", x, 1e-4, 1e-3, 1.0, 0.5, 1.0)[0] <= TOL
    assert solve.power_const_root(1e-3, 1e-3, 1.0, 0.5, 1.0) == 0.0


# ---------------------------------------------------------------- compiled == uncompiled


def bits(v):
    return struct.pack("<d", v)


def test_compiled_equals_uncompiled_bitwise(compiled):
    """Every solve gives the same float, bit for bit, compiled and uncompiled."""
    checked = 0
    for law, name in FUNCTIONS.items():
        plain_, fast = getattr(plain, name), getattr(compiled, name)
        cases = extreme_cases(law)[::3] + random_cases(law, 1000, seed=100)
        for args in cases:
            assert bits(plain_(*args)) == bits(fast(*args)), (name, args)
            checked += 1
    for c, p in cubic_cases()[::4]:
        assert bits(implicit.cardano_magnitude(c, p)) == bits(compiled.cardano_magnitude(c, p))
        for r in (0.1, 0.7):
            assert bits(implicit.newton_magnitude(c, p, r)) == bits(
                compiled.newton_magnitude(c, p, r)
            )
    rng = np.random.default_rng(5)
    for n in range(1000):
        s0, z = (float(v) for v in rng.normal(size=2))
        T, k1, k2 = (float(10.0**e) for e in (rng.uniform(-5, -1), *rng.uniform(-2, 3, 2)))
        args = (s0, z, T, 0.0 if n % 10 == 0 else k1, k2)  # k1 = 0: no square-root term
        a, b = super_twisting_implicit(*args), compiled.super_twisting_implicit(*args)
        assert bits(a[0]) == bits(b[0]) and bits(a[1]) == bits(b[1]), args
    assert checked > 5000


# ---------------------------------------------------------------- super-twisting


def test_super_twisting_branches(solve):
    """Both implicit equations hold at x ≠ 0; at x = 0, z_next is consistent with Sgn(0)."""
    rng = np.random.default_rng(2)
    seen = {0: 0, 1: 0}
    with mpmath.workprec(256):
        for _ in range(5000):
            s0 = float(rng.normal() * 10.0 ** rng.uniform(-8, 2))
            z = float(rng.normal() * 10.0 ** rng.uniform(-4, 2))
            T = float(10.0 ** rng.uniform(-5, -1))
            k1, k2 = (float(10.0 ** rng.uniform(-2, 4)) for _ in range(2))
            x, zn = solve.super_twisting_implicit(s0, z, T, k1, k2)
            scale = max(1.0, abs(s0), abs(T * z))
            first = mp(x) - mp(s0) + mp(T) * (mp(k1) * sig(x, 0.5) - mp(zn))
            assert abs(float(first)) <= TOL * scale, (s0, z, T, k1, k2)
            if x != 0.0:
                seen[1] += 1
                second = mp(zn) - (mp(z) - mp(T) * mp(k2) * sgn(x))
                assert abs(float(second)) <= TOL * max(1.0, abs(z)), (s0, z, T, k1, k2)
                assert sgn(x) == sgn(s0 + T * z)
            else:
                seen[0] += 1
                assert zn == -s0 / T
                # z_next = z − T k2 σ with σ ∈ [−1, 1]
                assert abs(zn - z) <= T * k2 * (1 + 1e-12), (s0, z, T, k1, k2)
    assert min(seen.values()) > 100  # both branches were exercised


def test_super_twisting_without_its_square_root_term_is_exact(solve: types.SimpleNamespace) -> None:
    """k₁ = 0 (p = T k₁ = 0): x + T² k₂ sgn x = s̃ + T z, so x = s̃ − T² k₂ exactly.

    Gap: the scaled square root of the general branch gave (√c)², 0.9999990000000001 for
    1 − 1e-6, and k₁ = 0 was never tried (``SuperTwisting`` refuses it; the kernel takes it).
    """
    assert solve.super_twisting_implicit(1.0, 0.0, 1e-3, 0.0, 1.0) == (1 - 1e-6, -1e-3)
    assert solve.super_twisting_implicit(-1.0, 0.0, 1e-3, 0.0, 1.0) == (-(1 - 1e-6), 1e-3)
    # with z: v = s̃ + T z = 0.5 + 1e-3·0.2, c = |v| − T² k₂
    v, b = 0.5 + 1e-3 * 0.2, 1e-3 * 1e-3 * 4.0
    assert solve.super_twisting_implicit(0.5, 0.2, 1e-3, 0.0, 4.0) == (v - b, 0.2 - 1e-3 * 4.0)


def d_integral(t, T):
    """∫ 0.5 sin over [t, t + T] (the disturbance the zero-order-held command meets)."""
    return 0.5 * (math.cos(t) - math.cos(t + T))


def closed_loop(stepper, T, t_end=10.0, settle=5.0, s0=1.0):
    """ṡ = −w + d, d(t) = 0.5 sin t, w held over each period T; max |s| after ``settle``.

    ``stepper(s, z, t)`` returns (w, z_next). Returns (max |s| after settle, max |s_{k+1} −
    ∫d| after settle).
    """
    n = round(t_end / T)
    s, z = s0, 0.0
    worst = gap = 0.0
    for k in range(n):
        t = k * T
        w, z = stepper(s, z)
        dint = d_integral(t, T)
        s = s - T * w + dint
        if t >= settle:
            worst = max(worst, abs(s))
            gap = max(gap, abs(s - dint))
    return worst, gap


def implicit_stepper(solve, T, k1, k2):
    def stepper(s, z):
        x, zn = solve.super_twisting_implicit(s, z, T, k1, k2)
        return (s - x) / T, zn

    return stepper


def explicit_stepper(T, k1, k2):
    def stepper(s, z):
        sg = sgn(s)
        return k1 * math.sqrt(abs(s)) * sg - z, z - T * k2 * sg

    return stepper


@pytest.mark.parametrize("T", [1e-3, 1e-2])
def test_super_twisting_closed_loop(solve, T):
    r"""The implicit super-twisting under d = 0.5 sin t (Lipschitz, L = 0.5), zero-order hold.

    Measured: after convergence the implicit law takes its x = 0 branch at every step, so it
    is dead-beat on the nominal model: :math:`s_{k+1} = \int d` over the period, i.e.
    :math:`|s| \le T \max|d| = 0.5 T` — O(T), whatever the gains (5.0e-4 at T = 1e-3 for
    k1, k2 = 2, 1 and for 200, 1e4). The explicit super-twisting with the same small gains
    keeps :math:`|s| \approx 1.9 T^2` (1.93e-6 at T = 1e-3): better, the O(T²) accuracy of a
    second-order sliding mode under sampling (Levant); but its chattering grows with the gains
    (1.3e-2 at k1, k2 = 200, 1e4), while the implicit one does not move. So this implicit
    scheme, with a zero-order-held command, does not reach O(T²); Seeber and Andritsch
    (Automatica 173, 2025) propose another implicit discretization, motivated (their abstract
    says) by restrictions of the existing ones, with the best possible worst-case accuracy.
    """
    k1, k2 = 2.0, 1.0
    worst, gap = closed_loop(implicit_stepper(solve, T, k1, k2), T)
    assert gap <= 1e-12  # dead-beat: s_{k+1} = ∫d
    assert worst <= 0.5 * T * 1.0001  # |s| ≤ T max|d|
    assert worst >= 0.4 * T  # and no better: O(T), not O(T²)
    # Gain-insensitive: the same with k1 100 and k2 10⁴ times larger.
    worst_big, _ = closed_loop(implicit_stepper(solve, T, 200.0, 1e4), T)
    assert worst_big == pytest.approx(worst, rel=1e-9)
    # The explicit law with the same small gains: O(T²) (c ≈ 1.1 at 1e-2, 1.9 at 1e-3) ...
    explicit, _ = closed_loop(explicit_stepper(T, k1, k2), T)
    assert explicit <= 3.0 * T * T
    # ... but with the large gains it chatters far above the implicit law.
    explicit_big, _ = closed_loop(explicit_stepper(T, 200.0, 1e4), T)
    assert explicit_big >= 10.0 * worst_big


def test_super_twisting_without_disturbance_reaches_zero(solve):
    """Without disturbance the implicit law puts s exactly on 0 in finite time, for good."""
    T, k1, k2 = 1e-3, 2.0, 1.0
    s, z = 1.0, 0.0
    hit = None
    for k in range(20000):
        x, z = solve.super_twisting_implicit(s, z, T, k1, k2)
        s = x  # the nominal model (d = 0) is the prediction
        if s == 0.0 and hit is None:
            hit = k
        if hit is not None:
            assert s == 0.0 and x == 0.0
    assert hit is not None

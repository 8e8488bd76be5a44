r"""Implicit (backward-Euler) discretization of the reaching laws: the scalar solves.

Per output coordinate, on the nominal model, a law makes :math:`\dot s = -w + d` over one
control period T, where w is the law's robust part (see :mod:`tsmc.step`). The explicit
(sampled) law commands :math:`w_k = w(s_k)` and chatters at an amplitude that grows with its
gains and with T. The implicit law, after Acary and Brogliato (Systems & Control Letters 59,
2010), Huber, Acary and Brogliato (IEEE TAC 61, 2016) and the tutorial of Brogliato and
Polyakov (IJRNC 31, 2021), evaluates w at the *predicted* next value instead: it solves

.. math:: x = \tilde s - T\,w(x), \qquad \tilde s = s_k,

for :math:`x = s_{k+1}` (the value the nominal model reaches at the end of the period) and
commands

.. math:: w_k = \frac{\tilde s - x}{T}.

Conventions of every function here:

* they return x, the predicted next s, never w: the caller computes :math:`w = (\tilde s -
  x)/T` (super-twisting also returns its next integral :math:`z_{k+1}`);
* :math:`\operatorname{sgn}(x)` is set-valued at :math:`x = 0`, the interval :math:`[-1, 1]`
  (the sliding-mode reading of the discontinuity). At :math:`x = 0` the equation holds when
  :math:`|\tilde s| \le T\,\bar w`, :math:`\bar w` the bound of the set; the command is then
  :math:`w = \tilde s / T`, which reaches the surface exactly in one period (on the nominal
  model) with a gain no larger than the law's own: the implicit law does not chatter;
* :math:`\operatorname{sig}(x)^r = |x|^r \operatorname{sgn}(x)`;
* T > 0 and the gains are ≥ 0 (ε > 0, φ ≥ 0, r > 0); every w is monotone non-decreasing in x,
  so each equation has exactly one root. A NaN input gives a NaN x.

The conditioning of :math:`w = (\tilde s - x)/T` is the caller's: its absolute error is about
:math:`\operatorname{ulp}(\tilde s)/T`, small against w for any realistic :math:`|\tilde s|`
(it is 1e-13 for :math:`|\tilde s| = 10^3` at T = 1 ms) but not for :math:`|\tilde s| \gg T w`
(e.g. :math:`\tilde s = 10^{300}`: then x rounds to :math:`\tilde s` and the computed w to 0).

Like :mod:`tsmc.step`, the functions are written in the subset of Python that both CPython
(on floats) and numba's ``njit`` run: float arithmetic, ``abs``, :mod:`math`, ``if`` and
loops, and calls to the other functions of this module (compiled and substituted the way
``step._compile`` does). No power can overflow (CPython raises where numba returns inf): the
only powers are of numbers in [0, c] guarded by a bound on their logarithm, and no negative
number is raised to a non-integer power.
"""

from __future__ import annotations

import math

__all__ = [
    "barrier_power_root",
    "barrier_root",
    "cardano_magnitude",
    "depressed_cubic_root",
    "newton_magnitude",
    "power_const_root",
    "power_magnitude",
    "power_sign_root",
    "saturation_root",
    "sign_root",
    "super_twisting_implicit",
]

THIRD = 1.0 / 3.0
"""The exponent r for which :func:`power_magnitude` uses the closed form (to 1e-15)."""
TOLERANCE = 1e-15
"""Relative size of the Newton step at which the iterative solves stop."""
ITERATIONS = 100
"""Iteration cap of the iterative solves (they converge in 16 steps or fewer)."""
LOG_HUGE = 700.0
"""Logarithm above which a power is evaluated through :func:`math.exp` (e^709.78 overflows)."""
TINY = 1e-300
"""Below this the bounds from :func:`math.exp` are not trusted (subnormals lose digits)."""
SMALLEST = 5e-324
"""The smallest positive float: the floor of the geometric bisection."""


def sign_root(st, T, K):
    r"""The implicit sign law: :math:`x = \tilde s - T K \operatorname{sgn}(x)`.

    Laws ``smc`` (:math:`w = K \operatorname{sgn} s`) and ``theorem1`` (eq. 17 of Mobayen et
    al. 2021, :math:`w = \hat D \operatorname{sgn} s`, with K = :math:`\hat D`): the
    implicit sign controller of Acary and Brogliato (2010). Closed form: x = 0 if
    :math:`|\tilde s| \le T K`, else :math:`\tilde s - T K \operatorname{sgn}(\tilde s)`, so
    that the command is :math:`w = K \operatorname{sat}(\tilde s / (T K))`.

    Args:
        st: :math:`\tilde s`, the current sliding variable.
        T: the control period, > 0.
        K: the gain, ≥ 0.

    Returns:
        x, the predicted next s.
    """
    b = T * K
    if abs(st) <= b:
        return 0.0
    if st > 0.0:
        return st - b
    return st + b  # st < 0, or NaN


def depressed_cubic_root(c, p):
    r"""The real root y of the depressed cubic :math:`y^3 + p y = c` (c ≥ 0, p ≥ 0), by Cardano.

    With q = p/3, Cardano's :math:`y = A - q/A`, :math:`A^3 = c/2 + \sqrt{(c/2)^2 + q^3}`,
    loses every digit to cancellation when :math:`q^3 \gg c^2`; since :math:`A^3 - (q/A)^3 =
    c`, the same root is

    .. math:: y = \frac{c}{A^2 + q + (q/A)^2},

    a quotient of positive terms. It is evaluated scaled, so that nothing overflows or
    underflows for :math:`u = (c/2)/q^{3/2}` from 1e-300 to 1e300:

    * :math:`u \le 1`: :math:`y = \sqrt q\,Z`, :math:`Z^3 + 3Z = 2u`,
      :math:`Z = 2u/(A^2 + 1 + A^{-2})`, :math:`A^3 = u + \sqrt{u^2 + 1}`;
    * :math:`u > 1`: :math:`y = m W` with :math:`m = (c/2)^{1/3}`, :math:`Q = q/m^2 < 1`,
      :math:`W^3 + 3QW = 2`, :math:`W = 2/(A^2 + Q + (Q/A)^2)`,
      :math:`A^3 = 1 + \sqrt{1 + Q^3}`.

    The cube roots are ``v ** (1/3)`` of v ≥ 1 or of c/2 > 0 (numba has no ``math.cbrt``),
    accurate to about 1e-14; two Newton steps on :math:`y^3 + p y - c` (the equation itself,
    written in y, where its derivative :math:`3y^2 + p` stays finite at 0, unlike that of
    :math:`a + p a^{1/3}`) then bring y to rounding accuracy.
    """
    if not (c > 0.0):
        return c if c != c else 0.0
    if c == math.inf:
        return c
    if p == math.inf:
        return 0.0
    q = p / 3.0
    h = 0.5 * c
    sq = math.sqrt(q)
    if q == 0.0:
        y = c**THIRD
    elif h / q <= sq:  # u <= 1 (h / q overflows to inf, not past sq, when q is tiny)
        u = (h / q) / sq
        A = (u + math.sqrt(u * u + 1.0)) ** THIRD
        y = sq * (2.0 * u / (A * A + 1.0 + 1.0 / (A * A)))
    else:
        m = h**THIRD
        Q = (q / m) / m
        A = (1.0 + math.sqrt(1.0 + Q * Q * Q)) ** THIRD
        B = Q / A
        y = m * (2.0 / (A * A + Q + B * B))
    for _ in range(2):
        y -= ((y * y + p) * y - c) / (3.0 * y * y + p)
    return y if y > 0.0 else 0.0


def cardano_magnitude(c, p):
    r"""The root a ≥ 0 of :math:`a + p\,a^{1/3} = c` (c ≥ 0, p ≥ 0), in closed form.

    :math:`a = y^3` with y the root of the depressed cubic :math:`y^3 + p y = c`
    (:func:`depressed_cubic_root`), and never above c. a underflows to 0 when
    :math:`c/p < 10^{-103}` or so (a ≈ (c/p)³): y is still accurate there.
    """
    y = depressed_cubic_root(c, p)
    a = y * y * y
    return c if a > c else a


def _power_term(a, p, r, log_p):
    """:math:`p a^r` for a > 0 without overflow (inf where it would), log_p = log(p)."""
    if r > 1.0 and a > 1.0:
        la = r * math.log(a)
        if la > LOG_HUGE:
            lt = log_p + la
            return math.exp(lt) if lt < LOG_HUGE else math.inf
    return p * a**r


def newton_magnitude(c, p, r):
    r"""The root a ≥ 0 of :math:`a + p\,a^r = c` (c ≥ 0, p ≥ 0, r > 0), by safeguarded Newton.

    :math:`f(a) = a + p a^r - c` increases from :math:`-c` at 0; the root lies in [0, c] and
    also below :math:`(c/p)^{1/r}`, and above :math:`\min(c/2, (c/(2p))^{1/r})` (one of the two
    terms is at least c/2 there). f is concave for r < 1 and convex for r > 1, so Newton
    started at the lower bound (r < 1) or the upper one (r > 1) approaches the root
    monotonically from that side. The iteration keeps the bracket [lo, hi] (from the signs
    of f) and takes a bisection step (geometric when hi/lo > 4, from 5e-324 if lo = 0)
    whenever a Newton step leaves it; it stops when the step is below 1e-15 of a
    (:data:`TOLERANCE`) or after :data:`ITERATIONS` steps (16 are enough for every case of
    the tests, c and p from 1e-300 to 1e300). r = 1 is solved in closed form, a = c/(1 + p).
    """
    if not (c > 0.0):
        return c if c != c else 0.0
    if p == 0.0 or c == math.inf:
        return c
    if p == math.inf:
        return 0.0
    if r == 1.0:
        return c / (1.0 + p)
    if r != r:
        return r
    log_c = math.log(c)
    log_p = math.log(p)
    log_half = log_c - math.log(2.0)
    log_hi = (log_c - log_p) / r  # log((c/p)^(1/r))
    log_lo = (log_half - log_p) / r  # log((c/(2p))^(1/r))
    if log_hi < -745.0:  # the root is below half the smallest subnormal: it rounds to 0
        return 0.0
    hi = c if log_hi >= log_c else math.exp(log_hi) * (1.0 + 1e-9)
    if hi > c:
        hi = c
    if hi < TINY:  # exp is inaccurate (or 0) among the subnormals: a wider bound
        hi = c if c < TINY else TINY
    lo = 0.5 * c if log_lo >= log_half else math.exp(log_lo) * (1.0 - 1e-9)
    if lo < TINY:
        lo = 0.0
    a = lo if (r < 1.0 and lo > 0.0) else hi
    for _ in range(ITERATIONS):
        t = _power_term(a, p, r, log_p)
        f = a + t - c
        if f == 0.0:
            return a
        if f < 0.0:
            lo = a
        else:
            hi = a
        step = f / (1.0 + r * t / a)
        nxt = a - step
        if abs(step) <= TOLERANCE * a:
            return nxt if (nxt >= lo and nxt <= hi) else a
        if not (nxt >= lo and nxt <= hi and nxt > 0.0):  # outside, at 0, or NaN
            floor = lo if lo > 0.0 else SMALLEST  # a root below it rounds to 0
            geometric = hi > 4.0 * floor
            nxt = math.sqrt(floor) * math.sqrt(hi) if geometric else 0.5 * lo + 0.5 * hi
            if not (nxt > lo and nxt < hi):  # the bracket is one ulp wide
                return nxt if nxt > 0.0 else hi
        a = nxt
    return a


def power_magnitude(c, p, r):
    r"""The root a ≥ 0 of :math:`a + p\,a^r = c`: the closed form for r = 1/3, else Newton.

    r is taken as exactly 1/3 when :math:`|r - 1/3| \le 10^{-15}`
    (:func:`cardano_magnitude`); any other r > 0 goes to :func:`newton_magnitude`.
    """
    if abs(r - THIRD) <= 1e-15:
        return cardano_magnitude(c, p)
    return newton_magnitude(c, p, r)


def power_sign_root(st, T, k, r, D):
    r"""The implicit power-rate law with a sign term.

    It solves :math:`x = \tilde s - T(k\,\mathrm{sig}(x)^r + D \operatorname{sgn}(x))`.
    Laws ``continuous`` (eq. 7 of Mobayen et al. 2021, D = 0), ``theorem2`` (eq. 24 with the
    robust term :math:`\hat D \operatorname{sgn} s`, D = :math:`\hat D`) and ``barrier``'s
    phase 1. x = 0 when :math:`|\tilde s| \le T D` (the set-valued sgn absorbs it); else
    :math:`\operatorname{sgn} x = \operatorname{sgn}\tilde s` and :math:`a = |x|` solves
    :math:`a + T k\,a^r = |\tilde s| - T D` (:func:`power_magnitude`: Cardano for r = 1/3,
    safeguarded Newton otherwise).

    Args:
        st: :math:`\tilde s`.
        T: the control period, > 0.
        k: the reaching gain, ≥ 0.
        r: the exponent, > 0.
        D: the gain of the sign term, ≥ 0.

    Returns:
        x, the predicted next s.
    """
    c = abs(st) - T * D
    if c <= 0.0:
        return 0.0
    a = power_magnitude(c, T * k, r)
    return a if st > 0.0 else -a


def power_const_root(st, T, k, r, D):
    r"""The implicit power-rate law with a constant term.

    It solves :math:`x = \tilde s - T(k\,\mathrm{sig}(x)^r + D)`.
    Law ``theorem2_printed``: eq. (24) of Mobayen et al. (2021) as printed, robust term
    :math:`\hat D` with no sgn (D = :math:`\hat D`). There is no set-valued part: with
    :math:`s' = \tilde s - T D` it is :math:`x + T k\,\mathrm{sig}(x)^r = s'`, so
    :math:`x = \operatorname{sgn}(s')\,a` with :math:`a + T k\,a^r = |s'|`
    (:func:`power_magnitude`). x has the sign of s', not necessarily of :math:`\tilde s`.
    """
    sp = st - T * D
    a = power_magnitude(abs(sp), T * k, r)
    if sp > 0.0:
        return a
    if sp < 0.0:
        return -a
    return sp  # 0, or NaN


def barrier_root(st, T, eps):
    r"""The implicit PSD barrier law: :math:`x = \tilde s - T\,x/(\varepsilon - |x|)`.

    Law ``barrier`` after its switch, eq. (34) of Mobayen et al. (2021): w is the PSD barrier
    gain :math:`|x|/(\varepsilon - |x|)` (eq. 33, Obeid et al., Automatica 2018) times
    :math:`\operatorname{sgn} x`. With :math:`a = |x|`, :math:`\operatorname{sgn} x =
    \operatorname{sgn}\tilde s` and :math:`s = |\tilde s|`, multiplying by
    :math:`\varepsilon - a > 0`:

    .. math:: a^2 - B a + s\varepsilon = 0, \qquad B = \varepsilon + T + s,

    whose smaller root lies in :math:`[0, \varepsilon)` (the quadratic is :math:`-T\varepsilon
    < 0` at ε). With the discriminant written as a sum of non-negative terms,
    :math:`R = \sqrt{B^2 - 4 s \varepsilon} = \sqrt{(s - \varepsilon)^2 + T(T + 2\varepsilon
    + 2 s)}`, it is computed without cancellation:

    * :math:`a = \varepsilon\,2 s/(B + R)`, accurate to a few ulps of a;
    * where that is above ε/2 (a may then be within a few ulps of ε, and what matters is
      :math:`\varepsilon - a`), :math:`a = \varepsilon - \varepsilon N/(B + R)` with
      :math:`N = B + R - 2s = (\varepsilon - s) + T + R` for :math:`s \le \varepsilon`, and,
      for :math:`s > \varepsilon`, since :math:`R - (s - \varepsilon) = T(T + 2\varepsilon +
      2s)/(R + s - \varepsilon)`,

      .. math:: N = T\,(1 + \rho), \qquad
                \rho = \frac{T + 2\varepsilon + 2 s}{R + s - \varepsilon},

      sums of positive terms both.

    R is scaled by max(s, ε, T) and the other sums are halved, so that nothing overflows. The
    root is below ε for every :math:`\tilde s` and T: the implicit barrier is never crossed by
    its own command. When the exact root is within half an ulp of ε the result is the float
    just below ε (so a residual evaluated with :math:`x/(\varepsilon - |x|)` at the float x
    can be far from 0 there: the equation is that ill-conditioned, the root is within an ulp).
    """
    s = abs(st)
    if s != s:
        return st
    below = math.nextafter(eps, 0.0)
    if s == math.inf:
        a = below
    else:
        m = max(s, max(eps, T))
        dd = (s - eps) / m
        tt = T / m
        half_root = 0.5 * m * math.sqrt(dd * dd + tt * (tt + 2.0 * (eps / m) + 2.0 * (s / m)))
        half_b = 0.5 * eps + 0.5 * T + 0.5 * s
        a = eps * (s / (half_b + half_root))
        if a > 0.5 * eps:  # near the barrier: ε − a without cancellation, then a
            if s <= eps:
                half_n = 0.5 * (eps - s) + 0.5 * T + half_root
            else:
                half_n = 0.5 * T * (1.0 + (0.5 * T + eps + s) / (half_root + 0.5 * (s - eps)))
            a = eps - eps * (half_n / (half_b + half_root))
        if a > below:
            a = below
    return -a if st < 0.0 else a


def barrier_power_root(st, T, k, r, eps):
    r"""The implicit barrier law that keeps the reaching term.

    It solves :math:`x = \tilde s - T(k\,\mathrm{sig}(x)^r + x/(\varepsilon - |x|))`.
    Law ``barrier_tsmc`` after its switch (the reading of eq. 31 of Mobayen et al. 2021 that
    keeps eq. 24's :math:`k\,\mathrm{sig}(s)^r` with :math:`\hat D = \hat D_{psd}`). With
    :math:`a = |x|`, :math:`s = |\tilde s|`, :math:`\operatorname{sgn} x =
    \operatorname{sgn}\tilde s`:

    .. math:: F(a) = a + T k\,a^r + \frac{T a}{\varepsilon - a} - s = 0, \qquad
              0 \le a < \varepsilon,

    F increases from :math:`-s` to :math:`+\infty`. Each of its two sub-equations (without
    the power term, :func:`barrier_root`; without the barrier term,
    :func:`power_magnitude`) has a root where F ≥ 0, so the smaller one is an upper bound
    and the starting point; safeguarded Newton on F (bisection when a step leaves the
    bracket), stopping at a relative step of 1e-15. The result is below ε strictly.
    """
    s = abs(st)
    if s != s:
        return st
    if s == 0.0:
        return 0.0
    p = T * k
    below = math.nextafter(eps, 0.0)
    hi = barrier_root(s, T, eps)
    if p > 0.0:
        other = power_magnitude(s, p, r)
        if other < hi:
            hi = other
    lo = 0.0
    a = hi
    if p > 0.0 and a > 0.0 and a < below:
        log_p = math.log(p)
        for _ in range(ITERATIONS):
            gap = eps - a
            t = _power_term(a, p, r, log_p)
            f = a + t + T * a / gap - s
            if f == 0.0:
                break
            if f < 0.0:
                lo = a
            else:
                hi = a
            step = f / (1.0 + r * t / a + (T * eps / gap) / gap)  # gap² could underflow
            nxt = a - step
            if abs(step) <= TOLERANCE * a:
                if nxt >= lo and nxt <= hi:
                    a = nxt
                break
            if not (nxt >= lo and nxt <= hi and nxt > 0.0):  # outside, at 0, or NaN
                floor = lo if lo > 0.0 else SMALLEST  # a root below it rounds to 0
                geometric = hi > 4.0 * floor
                nxt = math.sqrt(floor) * math.sqrt(hi) if geometric else 0.5 * lo + 0.5 * hi
                if not (nxt > lo and nxt < hi):  # the bracket is one ulp wide
                    if nxt > 0.0:
                        a = nxt
                    break
            a = nxt
    if a > below:
        a = below
    return -a if st < 0.0 else a


def saturation_root(st, T, K, phi):
    r"""The implicit boundary-layer law: :math:`x = \tilde s - T K \operatorname{sat}(x/\phi)`.

    Law ``boundary_layer`` (:math:`w = K \operatorname{sat}(s/\phi)`). Piecewise linear:
    inside the layer, :math:`|\tilde s| \le \phi + T K`, :math:`x = \tilde s\,\phi/(\phi +
    T K)` (so :math:`|x| \le \phi`); outside, :math:`x = \tilde s - T K
    \operatorname{sgn}(\tilde s)`. φ = 0 is the sign law (:func:`sign_root`).
    """
    b = T * K
    if phi == 0.0:
        return sign_root(st, T, K)
    if abs(st) <= phi + b:
        x = st * (phi / (phi + b))
        if abs(x) <= phi:
            return x
    if st > 0.0:
        return st - b
    return st + b


def super_twisting_implicit(st, z, T, k1, k2):
    r"""The implicit super-twisting step: ``(x, z_next)``.

    Law ``super_twisting``: :math:`w = k_1 |s|^{1/2} \operatorname{sgn}(s) - z`,
    :math:`\dot z = -k_2 \operatorname{sgn}(s)`, discretized implicitly as in Brogliato,
    Polyakov and Efimov, "The implicit discretization of the super-twisting sliding-mode
    control algorithm", IEEE TAC 65(8), 2020 (their :math:`x_1 = s`, :math:`x_2 = z`):

    .. math:: x = \tilde s - T\,(k_1\,\mathrm{sig}(x)^{1/2} - z_{k+1}), \qquad
              z_{k+1} = z - T k_2 \operatorname{sgn}(x),

    sgn set-valued at 0. Derivation (done here, not copied): substituting the second
    equation into the first, with :math:`v = \tilde s + T z`,

    .. math:: x + T k_1 |x|^{1/2} \sigma + T^2 k_2 \sigma = v, \qquad
              \sigma \in \operatorname{Sgn}(x).

    * x = 0 needs :math:`\sigma = v/(T^2 k_2) \in [-1, 1]`, i.e. :math:`|v| \le T^2 k_2`;
      then :math:`z_{k+1} = z - T k_2 \sigma = z - v/T = -\tilde s/T` (and indeed
      :math:`\tilde s + T z_{k+1} = 0`), with :math:`|z_{k+1} - z| = |v|/T \le T k_2`.
    * Otherwise :math:`\sigma = \operatorname{sgn} v` (the left side is increasing in x) and
      :math:`y = |x|^{1/2} > 0` solves :math:`y^2 + T k_1 y - c = 0`, :math:`c = |v| - T^2
      k_2 > 0`: :math:`y = 2c/(T k_1 + \sqrt{(T k_1)^2 + 4c})` (no cancellation; the square
      root is scaled by the larger of :math:`T k_1` and :math:`2\sqrt c`, so that nothing
      overflows), :math:`x = \sigma y^2`,
      :math:`z_{k+1} = z - T k_2 \sigma`.

    The command is :math:`w = (\tilde s - x)/T = k_1\,\mathrm{sig}(x)^{1/2} - z_{k+1}`.

    Once s has converged, the x = 0 branch holds at every step: the command is dead-beat
    (:math:`w = \tilde s/T`) and, held over the period against a disturbance d, leaves
    :math:`s_{k+1} = \int d\,dt` over that period, :math:`|s| \le T \max|d|`, whatever the
    gains. That is O(T): in ``tests/test_implicit.py`` the explicit super-twisting reaches
    :math:`|s| \approx 1.9\,T^2` with small gains, but chatters with large ones, where the
    implicit one does not change.

    Args:
        st: :math:`\tilde s`.
        z: the integral :math:`z_k`.
        T: the control period, > 0.
        k1: the gain of the square-root term, ≥ 0.
        k2: the gain of the integral, ≥ 0.

    Returns:
        ``(x, z_next)``: the predicted next s and :math:`z_{k+1}`.
    """
    v = st + T * z
    b = T * T * k2
    if abs(v) <= b:
        return 0.0, -st / T
    sg = 1.0 if v > 0.0 else (-1.0 if v < 0.0 else v)  # NaN stays NaN
    c = abs(v) - b
    root_c = math.sqrt(c)
    p = T * k1
    q = 2.0 * root_c
    # sqrt(p² + 4c), scaled (math.hypot would round differently in CPython and in numba)
    big, small = (p, q) if p >= q else (q, p)
    root = big * math.sqrt(1.0 + (small / big) * (small / big))
    y = root_c * (q / (p + root))
    return sg * (y * y), z - T * k2 * sg

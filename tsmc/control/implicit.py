r"""Implicit (backward-Euler) discretization: the conventions, and the solvers the pieces share.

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

Each piece of a law carries its own implicit root next to its gains (:mod:`tsmc.control.pieces`:
the sign law's closed form, the power rate's, the barrier's quadratic, the boundary layer's
piecewise-linear one, super-twisting's); this module keeps what they share: the root of
:math:`a + p\,a^r = c` (Cardano's closed form for r = 1/3, :func:`cardano_magnitude`, and the
safeguarded Newton iteration otherwise, :func:`newton_magnitude`), and :func:`sgn`.

Conventions of every root:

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
loops, and calls to other such functions (compiled along with them by
:func:`tsmc.compiling.njit_tree`). No power can overflow (CPython raises where numba returns
inf): the only powers are of numbers in [0, c] guarded by a bound on their logarithm, and no
negative number is raised to a non-integer power.
"""

from __future__ import annotations

import math

__all__ = [
    "cardano_magnitude",
    "depressed_cubic_root",
    "newton_magnitude",
    "power_magnitude",
    "power_term",
    "sgn",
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


def sgn(x: float) -> float:
    """The sign of ``x``: 1.0, −1.0, or ``x`` itself for 0 and NaN (sgn(0) = 0)."""
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else x * 0.0)


def depressed_cubic_root(c: float, p: float) -> float:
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


def cardano_magnitude(c: float, p: float) -> float:
    r"""The root a ≥ 0 of :math:`a + p\,a^{1/3} = c` (c ≥ 0, p ≥ 0), in closed form.

    :math:`a = y^3` with y the root of the depressed cubic :math:`y^3 + p y = c`
    (:func:`depressed_cubic_root`), and never above c. a underflows to 0 when
    :math:`c/p < 10^{-103}` or so (a ≈ (c/p)³): y is still accurate there.
    """
    y = depressed_cubic_root(c, p)
    a = y * y * y
    return c if a > c else a


def power_term(a: float, p: float, r: float, log_p: float) -> float:
    """:math:`p a^r` for a > 0 without overflow (inf where it would), log_p = log(p)."""
    if r > 1.0 and a > 1.0:
        la = r * math.log(a)
        if la > LOG_HUGE:
            lt = log_p + la
            return math.exp(lt) if lt < LOG_HUGE else math.inf
    return p * a**r


def newton_magnitude(c: float, p: float, r: float) -> float:
    r"""The root a ≥ 0 of :math:`a + p\,a^r = c` (c ≥ 0, p ≥ 0, r > 0), by safeguarded Newton.

    :math:`f(a) = a + p a^r - c` increases from :math:`-c` at 0; the root lies in [0, c] and
    also below :math:`(c/p)^{1/r}`, and above :math:`\min(c/2, (c/(2p))^{1/r})` (one of the two
    terms is at least c/2 there). f is concave for r < 1 and convex for r > 1, so Newton
    started at the lower bound (r < 1) or the upper one (r > 1) approaches the root
    monotonically from that side (where the slope :math:`1 + r p a^{r-1}` overflows, the
    Newton step is taken as :math:`a f/(a + r p a^r)`). The iteration keeps the bracket
    [lo, hi] (from the signs of f) and takes a bisection step (geometric when hi/lo > 4,
    from 5e-324 if lo = 0) whenever a Newton step leaves it; it stops when the step is below
    1e-15 of a (:data:`TOLERANCE`) or after :data:`ITERATIONS` steps (16 are enough for every
    case of the tests, c and p from 1e-300 to 1e300). r = 1 is solved in closed form,
    a = c/(1 + p).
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
    # Equivalent: for r < 1, starting at hi changes a by at most 3e-15 (the tests' cases).
    a = lo if (r < 1.0 and lo > 0.0) else hi
    for _ in range(ITERATIONS):
        t = power_term(a, p, r, log_p)
        f = a + t - c
        if f == 0.0:
            return a
        if f < 0.0:
            lo = a
        else:
            hi = a
        slope = 1.0 + r * t / a
        # Where r t/a overflows (a tiny, p large), f/slope is 0 and the solve stopped where it
        # started: a (f/(a + r t)) is the same step without the overflow.
        step = f / slope if slope < math.inf else a * (f / (a + r * t))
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


def power_magnitude(c: float, p: float, r: float) -> float:
    r"""The root a ≥ 0 of :math:`a + p\,a^r = c`: the closed form for r = 1/3, else Newton.

    r is taken as exactly 1/3 when :math:`|r - 1/3| \le 10^{-15}`
    (:func:`cardano_magnitude`); any other r > 0 goes to :func:`newton_magnitude`.
    """
    if abs(r - THIRD) <= 1e-15:
        return cardano_magnitude(c, p)
    return newton_magnitude(c, p, r)

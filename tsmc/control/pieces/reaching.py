r"""Reaching terms: what drives the sliding variable s to zero, and how a piece carries its kernels.

Every law commands :math:`v = \ddot q_d - \lambda \dot e - \rho(s) - \dots`, so that on the nominal
model :math:`\dot s = -\rho(s) + d`. A reaching term is the :math:`\rho(s)` of one law. Each term
of tsmc is one class in a module of its own (:mod:`~tsmc.control.pieces.power_rate`,
:mod:`~tsmc.control.pieces.sign`, :mod:`~tsmc.control.pieces.saturation`,
:mod:`~tsmc.control.pieces.super_twisting`), with the equation it comes from, its gains (a
scalar for every output coordinate or one value per coordinate), their checks, and its
**kernels**: the scalar functions the control step (:mod:`tsmc.control.step`) is built from,
written in the subset of Python that numba compiles (floats, ``abs``, :mod:`math`, ``if``,
loops, calls of other such functions):

* ``rho(s, g)``: the explicit value :math:`\rho(s)` at the sliding variable s, g the term's
  gains of this coordinate (``g[0], g[1], …`` in the order of the dataclass's fields);
* ``root(st, T, g)``: the implicit step, the root x of :math:`x = \tilde s - T\rho(x)`
  (:mod:`tsmc.control.implicit`); or ``None``: then ``discretization="implicit"`` is refused
  at construction, naming the term (never solved by something else);
* ``barrier_root(st, T, g, eps)``, optional: the root with the PSD barrier added,
  :math:`x = \tilde s - T(\rho(x) + x/(\varepsilon - |x|))` (``barrier_tsmc``, implicit).

A term with state (super-twisting's integral z, one value per coordinate) sets ``stateful``
and its kernels take and return it: ``rho(s, T, g, z) -> (ρ, z_next)``, ``root(st, T, g, z) ->
(x, z_next)``. The step adds the adaptive gain :math:`\hat D \operatorname{sgn}(s)` to an
implicit root itself, by solving the term's root at :math:`\tilde s - T\hat D \operatorname{sgn}
\tilde s` (exact for every ρ that is non-decreasing and has the sign of s); a term for which that
does not hold sets ``with_adaptive_gain = False``.

**A term of your own** is a subclass of :class:`ReachingTerm`, passed in a
:class:`tsmc.SlidingModeLaw`. Written as kernels (a frozen dataclass of its gains with static
``rho`` and ``root``), it compiles like tsmc's own (``backend="numba"``)::

    @dataclass(frozen=True)
    class TanhReaching(tsmc.ReachingTerm):
        K: float = 30.0
        phi: float = 0.05

        @staticmethod
        def rho(s, g):                      # K tanh(s/φ)
            return g[0] * math.tanh(s / g[1])

        @staticmethod
        def root(st, T, g):                 # x + T K tanh(x/φ) = s̃, by bisection
            ...

Written as a method ``value(s, i)`` instead (any Python: ``i`` is the output coordinate), it
runs on the uncompiled step, and :meth:`ReachingTerm.implicit_root` solves its implicit step by
bisection; ``commit`` and ``reset`` give it state of its own.

:math:`\operatorname{sig}(s)^p = |s|^p \operatorname{sgn}(s)` is the real, sign-keeping reading of
the paper's powers of s with odd-integer ratios.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any, ClassVar

import numpy as np

from ..gains import broadcast

__all__ = ["ReachingTerm", "identity_root", "zero_rho"]


class ReachingTerm:
    r"""Base class of a reaching term :math:`\rho(s)`, evaluated per output coordinate.

    A subclass gives either the kernels ``rho`` and ``root`` (static functions in the compiled
    subset, see the module docstring) or the method :meth:`value`.
    """

    rho: ClassVar[Callable[..., Any] | None] = None
    """The explicit kernel ``rho(s, g) -> ρ`` (stateful: ``rho(s, T, g, z) -> (ρ, z_next)``)."""
    root: ClassVar[Callable[..., Any] | None] = None
    """The implicit kernel ``root(st, T, g) -> x`` (stateful: ``-> (x, z_next)``), or None."""
    barrier_root: ClassVar[Callable[..., float] | None] = None
    """The implicit kernel with the PSD barrier added, ``(st, T, g, eps) -> x``, or None."""
    stateful: ClassVar[bool] = False
    """Whether the kernels carry one state per coordinate (z), taken and returned."""
    with_adaptive_gain: ClassVar[bool] = True
    r"""Whether the implicit root composes with :math:`\hat D \operatorname{sgn}(s)` by the shift
    of :math:`\tilde s` (ρ non-decreasing, with the sign of s)."""

    @classmethod
    def kernels(cls) -> bool:
        """Whether the term is given by kernels (else by :meth:`value`, uncompiled)."""
        return cls.rho is not None

    def gains(self, size: int) -> np.ndarray:
        """The kernels' gains, one row per coordinate (``g`` of coordinate i is row i).

        The columns are the dataclass's fields, in order, each a scalar or one value per
        coordinate.

        Raises:
            InvalidGainError: a field is not a real gain of length 1 or ``size``.
        """
        if not dataclasses.is_dataclass(self):
            return np.zeros((size, 0))
        columns = [broadcast(f.name, getattr(self, f.name), size) for f in dataclasses.fields(self)]
        return np.ascontiguousarray(np.array(columns, dtype=float).reshape(len(columns), size).T)

    def value(self, s: float, i: int) -> float:
        r""":math:`\rho_i(s)` of output coordinate ``i`` at the sliding variable ``s`` [rad/s²].

        A term of kernels evaluates its ``rho``; a term of your own without kernels implements
        this method. Called once per coordinate and step, before the step is known to be
        accepted: change no state here (see :meth:`commit`).
        """
        rho = type(self).rho
        if rho is None:
            raise NotImplementedError(f"{type(self).__name__} must implement value(s, i)")
        if self.stateful:
            raise NotImplementedError(f"{type(self).__name__} has state: its value needs z")
        return float(rho(float(s), self.gains(i + 1)[i]))

    def commit(self, s: np.ndarray, dt: float) -> None:
        """Advance the term's own state, if any, once a step of period ``dt`` is accepted.

        ``s`` is the accepted step's sliding variable, one value per output coordinate. A term
        with state of its own keeps it on the object: give each controller its own instance.
        (A term of kernels keeps its state in the controller instead: ``stateful``.)
        """

    def reset(self) -> None:
        """Return the term's own state, if any, to its initial value."""

    def implicit_root(self, st: float, T: float, D: float, i: int) -> float:
        r"""The implicit step of a term given by :meth:`value`: x of :math:`x = \tilde s - T w(x)`.

        With :math:`w(x) = \rho_i(x) + D \operatorname{sgn}(x)` (sgn set-valued at 0) and
        :math:`\tilde s` = ``st``, the sliding variable now; x is the predicted next s and
        the step commands :math:`w = (\tilde s - x)/T` (see :mod:`tsmc.control.implicit`).
        This default solves it by bisection, for any :meth:`value` that is non-decreasing in
        s and has the sign of s; a term with a closed form may override it. (The step calls
        it with D = 0, at :math:`\tilde s` already shifted by an adaptive gain's
        :math:`T\hat D \operatorname{sgn}\tilde s`.)
        """
        if not st or st != st:  # zero, or NaN
            return st
        sign = 1.0 if st > 0.0 else -1.0

        def excess(a: float) -> float:  # f(x) = x + T w(x) − s̃ along the sign of s̃, over |s̃|
            return a + T * (sign * self.value(sign * a, i) + D) - abs(st)

        if excess(0.0) >= 0.0:
            return 0.0  # inside the set T·[ρ(0) − D, ρ(0) + D]: the surface in one period
        lo, hi = 0.0, abs(st)
        for _ in range(2000):
            mid = 0.5 * (lo + hi)
            if mid in (lo, hi):
                break
            if excess(mid) < 0.0:
                lo = mid
            else:
                hi = mid
        return sign * 0.5 * (lo + hi)


def zero_rho(s: float, g: Any) -> float:
    """The kernel of no reaching term: ρ = 0."""
    return 0.0


def identity_root(st: float, T: float, g: Any) -> float:
    """The implicit root of no reaching term: x = s̃."""
    return st

r"""What a real drive allows: effort and torque-rate limits, and what the step does about them.

A controller of real drives returns a command they can apply. With ``saturate=True`` it clips
each input at its effort limit :math:`L_j`, and with ``rate_limit=R`` it moves each input by at
most :math:`R_j T` from the command it returned last: the command is

.. math:: u_j = \min\bigl(\max(u^*_j, \ell_j), h_j\bigr), \qquad
          \ell_j = \max(-L_j, u_{j,k-1} - R_j T), \quad h_j = \min(L_j, u_{j,k-1} + R_j T)

(the box is never empty: :math:`|u_{j,k-1}| \le L_j`). The first command after construction or
:meth:`~tsmc.TSMCController.reset` has no previous one and is only clipped at the effort limit.

The rest of the step is told what was applied (:func:`finish` writes the difference
:math:`\Delta u = u - u^*` and which inputs were **held** at a limit):

* **time-delay estimation** compares the last period's motion with the robust command that was
  *applied* (:math:`r - \Delta v`, :math:`\Delta v = M^{-1}\Delta u`, or :math:`H\Delta u` for an
  underactuated map), so a clipped command is not taken for a disturbance — without that, the
  estimate integrates the clipped part (windup: the UR5 started 0.3 rad off commanded 39× its
  effort limit);
* **conditional integration**: where a command is held, :math:`\hat D`'s adaptation and
  super-twisting's z do not integrate, and the barrier does not switch on that sample
  (:func:`tsmc.control.step._commit`);
* a **delay** of d periods (``TSMCController(delay=d)``): the commands in flight, whose
  applied r the step predicts s over, are the applied ones too (rows ``R_PREV`` on of the
  step's block).

:func:`finish` also adds the known friction torque of a fully actuated step and checks the
torque's finiteness, in one compiled call: with the limits, it costs no more than the two numpy
operations it replaces.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..compiling import Once, njit_tree
from ..exceptions import InvalidInputError
from .step import FRICTION, HELD

__all__ = ["LIMIT_ROWS", "check_limit", "finish", "limit_block"]

# Rows of the limits block L, one column per actuated input.
EFFORT, RATE, PREV, DELTA, SATURATED, RATE_LIMITED, LAST = range(7)
LIMIT_ROWS = 7
# finish()'s mode bits.
ADD_FRICTION = 1  # add the step's known friction row to u (fully actuated)
LIMITED = 2  # clip at the limits (else only the friction and the finiteness check)
PER_OUTPUT = 4  # input j is output j: mark the step's HELD row (fully actuated)


def finish(u: Any, B: Any, L: Any, mode: int, dt: float) -> int:
    r"""Complete a command in place: known friction, finiteness, the limits; -1 if not finite.

    Returns the number of inputs held at a limit (0 when none binds: u is then untouched),
    or -1 if u holds a NaN or inf (nothing is changed but the friction added). Writes, per
    input, the applied command into ``L[PREV]``, :math:`\Delta u` into ``L[DELTA]``, the flags
    ``L[SATURATED]`` (beyond the effort limit) and ``L[RATE_LIMITED]`` (held at the rate band
    :math:`u_{k-1} \pm R T`, where it is inside the effort limits),
    and with ``PER_OUTPUT`` 1.0 into the step's ``B[HELD]`` where an input is held.
    """
    n = len(u)
    if (mode & ADD_FRICTION) != 0:
        friction = B[FRICTION]
        for i in range(n):
            u[i] += friction[i]
    for i in range(n):
        if not math.isfinite(u[i]):
            return -1
    if (mode & LIMITED) == 0:
        return 0
    effort, rate, prev, delta = L[EFFORT], L[RATE], L[PREV], L[DELTA]
    saturated, rate_limited, last = L[SATURATED], L[RATE_LIMITED], L[LAST]
    held = 0
    for i in range(n):
        x = u[i]
        limit = effort[i]
        lo, hi = -limit, limit
        beyond = x > hi or x < lo
        moved = False
        if last[i] != 0.0 and rate[i] < math.inf:
            step = rate[i] * dt
            p = prev[i]
            # held by the band, not by the effort limit beyond it
            moved = (x > p + step and p + step < hi) or (x < p - step and p - step > lo)
            lo, hi = max(lo, p - step), min(hi, p + step)
        y = min(max(x, lo), hi)
        delta[i] = y - x
        saturated[i] = 1.0 if beyond else 0.0
        rate_limited[i] = 1.0 if moved else 0.0
        if y != x:
            held += 1
            u[i] = y
            if (mode & PER_OUTPUT) != 0:
                B[HELD][i] = 1.0
        prev[i] = y
        last[i] = 1.0
    return held


def _compile() -> Any:
    import numba

    matrix = numba.float64[:, ::1]
    return njit_tree(
        finish,
        numba.int64(numba.float64[:], matrix, matrix, numba.int64, numba.float64),
    )


compiled = Once(_compile)
""":func:`finish` compiled by numba (on first use)."""


def limit_block(effort: np.ndarray, rate: np.ndarray) -> np.ndarray:
    """A fresh limits block L for these effort limits [N m] and rate limits [N m/s] (inf: none)."""
    block = np.zeros((LIMIT_ROWS, len(effort)))
    block[EFFORT], block[RATE] = effort, rate
    return block


def check_limit(argument: str, value: object, size: int, unit: str) -> np.ndarray:
    """A limit given as None, a scalar or one value per input, as (size,) floats (inf: none).

    Raises:
        InvalidInputError: naming ``argument``: not numbers, the wrong length, NaN, or <= 0.
    """
    if value is None:
        return np.full(size, np.inf)
    if isinstance(value, bool | np.bool_ | str | bytes):
        raise InvalidInputError(
            argument, f"expected a limit > 0 in {unit}, or one per input, got {value!r}"
        )
    try:
        raw = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError(
            argument, f"expected a limit > 0 in {unit}, or one per input, got {value!r}"
        ) from None
    if raw.ndim == 0:
        raw = np.full(size, float(raw))
    elif raw.shape != (size,):
        raise InvalidInputError(
            argument,
            f"expected one limit or {size} (one per actuated input) in {unit}, got shape "
            f"{raw.shape}",
        )
    bad = np.flatnonzero(~(raw > 0))  # NaN fails the comparison
    if bad.size:
        j = int(bad[0])
        raise InvalidInputError(
            argument, f"must be > 0 (inf: no limit) in {unit}, got {raw[j]} at input {j}"
        )
    raw = raw.copy()
    raw.flags.writeable = False  # (set the controller's attribute to change it)
    return raw


def check_delay(delay: object) -> int:
    """``delay`` as a whole number of control periods >= 0, or an error naming it."""
    if isinstance(delay, int | np.integer) and not isinstance(delay, bool | np.bool_):
        if delay >= 0:
            return int(delay)
        raise InvalidInputError("delay", f"expected a whole number of periods >= 0, got {delay}")
    raise InvalidInputError(
        "delay", f"expected a whole number of control periods >= 0 (an int), got {delay!r}"
    )


def default_tau(delay: int, dt: float) -> float:
    r"""The TDE filter's default time constant τ for a delay of d periods: d T (0 without).

    With commands in flight the estimate enters the prediction of s, d times over
    (:math:`\tilde s = s_k + T\sum(\hat d - r_j)`), and the law answers the prediction within
    a period: unfiltered, the estimate and the prediction feed each other (the panda with one
    period of delay chattered at HF 0.27 with τ = T/2 and 0.95 unfiltered). τ = d T is the
    shortest that keeps panda-hardware smooth (HF < 1e-12) and costs paper-3dof the least lag
    on its disturbance (4.5e-5 rad, against 7.2e-5 at 2 d T): docs/hardware.md has the sweep.
    """
    return float(delay) * dt


__all__ += ["check_delay", "default_tau"]

r"""The drives between the controller and the plant: computation delay, torque-rate limit, clip.

A real controller's command does not reach the joints as it left the controller. Between the
two, a scenario's drives (:class:`Drives`, built from ``Scenario.delay``, ``rate_limit`` and
``torque_limit``) do, per actuated input and per control period k, in this order:

* **delay** (``Scenario.delay`` = d, whole control periods): the command :math:`u_k`
  computed from the sample at :math:`t_k` is applied from :math:`t_{k+d}`, held over
  :math:`[t_{k+d}, t_{k+d+1})`. Before the first command can arrive (periods 0 … d−1) the
  drives apply the controller's holding torque at the initial state
  (:meth:`~tsmc.TSMCController.holding_torque`: the command of zero acceleration, what held the
  arm before the controller started). ``TSMCController(delay=d)``, which compensates the
  delay, assumes the same of its commands in flight.
* **rate limit** (``Scenario.rate_limit`` = r, in u's units per second: N m/s for a torque):
  :math:`a_k = \operatorname{clip}(c_k, a_{k-1} - rT, a_{k-1} + rT)`, with :math:`c_k` the
  command due at period k and :math:`a_{k-1}` what the drives applied over the period before
  (after the effort clip); the first counts from the holding torque, as the controller's own
  rate limit does.
* **effort clip** (``Scenario.torque_limit``): the plant clips the torque :math:`\kappa a_k`
  at the URDF effort limits (:meth:`~tsmc.simulation.plants.base.Plant.hold`), as without
  drives. A command within both limits after a within-limits one stays within both: the
  effort clip of a rate-limited value never moves it out of the rate band.

The loop records the command :math:`u_k` (``SimulationResult.u``, which the verdicts judge)
and the torque the plant held (``SimulationResult.tau``). Without a delay and a rate limit
the drives do nothing and the loop does not call them (the torques are today's, to the bit).
"""

from __future__ import annotations

import numbers
from typing import TYPE_CHECKING

import numpy as np

from ..exceptions import InvalidInputError

if TYPE_CHECKING:
    from .scenario import Scenario

__all__ = ["Drives", "checked_delay", "checked_rate_limit"]


def checked_delay(value: object) -> int:
    """``Scenario.delay`` checked: a whole number of control periods >= 0.

    Raises:
        InvalidInputError: (``delay``) not an integer (a float such as 1.5 or 1.0, a bool, a
            string) or negative.
    """
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Integral):
        raise InvalidInputError(
            "delay", f"expected a whole number of control periods >= 0, got {value!r}"
        )
    if value < 0:
        raise InvalidInputError(
            "delay", f"expected a whole number of control periods >= 0, got {value!r}"
        )
    return int(value)


def checked_rate_limit(value: object, n_inputs: int) -> np.ndarray | None:
    """``Scenario.rate_limit`` checked: per actuated input, inf where none; None for none at all.

    Args:
        value: None, a number, or one number per actuated input, each > 0 (inf: no limit)
            [u's units per second: N m/s for a torque].
        n_inputs: the number of actuated inputs.

    Raises:
        InvalidInputError: (``rate_limit``) not a number or numbers, of the wrong length, NaN,
            or not > 0.
    """
    if value is None:
        return None
    expected = f"a rate > 0 (u's units per second, inf: none), one or one per input ({n_inputs})"
    if isinstance(value, str | bytes | bool | np.bool_):
        raise InvalidInputError("rate_limit", f"expected {expected}, got {value!r}")
    try:
        rate = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError("rate_limit", f"expected {expected}, got {value!r}") from None
    if np.asarray(value).dtype.kind not in "iuf":  # booleans, strings, objects in a sequence
        raise InvalidInputError("rate_limit", f"expected {expected}, got {value!r}")
    if rate.ndim > 1 or (rate.ndim == 1 and rate.shape != (n_inputs,)):
        raise InvalidInputError(
            "rate_limit", f"expected {expected}, got {rate.size} values (shape {rate.shape})"
        )
    if np.any(np.isnan(rate)) or np.any(rate <= 0):
        raise InvalidInputError("rate_limit", f"expected {expected}, got {rate.tolist()}")
    return np.broadcast_to(rate, (n_inputs,)).copy()


class Drives:
    """A run's drives: its delay and rate limit, applied to the commands period by period.

    Args:
        delay: whole control periods between a sample and the command it produces (>= 0).
        rate_limit: per actuated input, its rate limit (inf where none), or None.
        dt: the control period [s].
        actuated: the velocity indices of the actuated inputs.
        kappa: the input gain per actuated input (the plant's torque is κ u).

    Attributes:
        delay: as given.
        rate_limit: as given (None: no rate limit at all).
        ideal: no delay and no finite rate limit: the drives pass every command on as it is
            (the loop then does not call them).
    """

    def __init__(
        self,
        delay: int,
        rate_limit: np.ndarray | None,
        dt: float,
        actuated: np.ndarray,
        kappa: np.ndarray,
    ) -> None:
        self.delay, self.rate_limit = delay, rate_limit
        limited = rate_limit is not None and bool(np.any(np.isfinite(rate_limit)))
        self._step = rate_limit * dt if limited else None  # the largest change per period
        self.ideal = delay == 0 and not limited
        n = len(actuated)
        self._ring = np.zeros((delay + 1, n))  # the commands in flight, by k mod (d + 1)
        self._out = np.zeros(n)
        self._last: np.ndarray | None = None  # what was applied over the period before
        self._hold: np.ndarray | None = None  # what was applied before the run
        self._actuated, self._kappa = np.asarray(actuated), np.asarray(kappa, dtype=float)
        self._every = n == 0 or bool(np.all(self._actuated == np.arange(n)))
        self._k = 0

    @classmethod
    def of(cls, scenario: Scenario, dt: float, actuated: np.ndarray, kappa: np.ndarray) -> Drives:
        """The scenario's drives, their settings checked (before anything runs).

        Raises:
            InvalidInputError: a bad ``delay`` or ``rate_limit`` (see :func:`checked_delay`,
                :func:`checked_rate_limit`), naming it.
        """
        delay = checked_delay(scenario.delay)
        rate = checked_rate_limit(scenario.rate_limit, len(actuated))
        return cls(delay, rate, dt, actuated, kappa)

    @property
    def rate_limited(self) -> bool:
        """Whether some input has a finite rate limit (the drives then need what was held)."""
        return self._step is not None

    def start(self, hold: np.ndarray | None = None) -> None:
        """Forget the commands of an earlier run: the next command is the run's first.

        Args:
            hold: what the drives applied before the run (the controller's holding torque at
                the initial state, in u's units, per actuated input): what they apply until
                the first command arrives, and where the first rate limit counts from. None:
                the first command (not rate limited).
        """
        self._k = 0
        self._hold = None if hold is None else np.array(hold, dtype=float)
        self._last = None if hold is None or self._step is None else self._hold.copy()

    def command(self, u: np.ndarray) -> np.ndarray:
        """The command applied this period, given the controller's ``u`` of this period.

        The command computed d periods ago (the holding torque before there was one), moved by
        at most the rate limit from what was applied over the last period (see
        :meth:`applied`); the effort clip is the plant's. Returns an array valid until the
        next call.
        """
        ring, k = self._ring, self._k
        size = len(ring)
        if k == 0:  # until the first command arrives, the drives hold what they held
            ring[:] = u if self._hold is None else self._hold
        ring[k % size] = u
        self._k = k + 1
        due = ring[(k + 1) % size]  # u_{k-d}: (k - d) mod (d + 1) = (k + 1) mod (d + 1)
        if self._step is None or self._last is None:  # (no hold given: the first is not limited)
            return due
        last, step, out = self._last, self._step, self._out
        np.clip(due, last - step, last + step, out=out)
        return out

    def applied(self, held: np.ndarray) -> None:
        """Take note of the torque the plant held this period (nv,), after its effort clip.

        The rate limit of the next period counts from it (in u's units: held / κ on the
        actuated DoFs). Needed only when :attr:`rate_limited`.
        """
        torque = held if self._every and len(held) == len(self._kappa) else held[self._actuated]
        self._last = torque / self._kappa

r"""Known generalized forces: model terms a URDF cannot carry, given to the controller.

A URDF describes the rigid bodies, the joint friction and the limits; it has no tag for a
spring, a gravity balancer or a friction model identified on the real robot. Such terms, when
they are known, are given to :class:`tsmc.TSMCController` as ``known_forces``: any callable
``f(q, dq) -> (nv,)`` returning the generalized force that they exert **on** the robot, so that

.. math:: M(q)\ddot q + n(q, \dot q) = S^\top u + f(q, \dot q) + \tau_{ext}

(a spring is :math:`f = -K q`). In the paper's eq. (2), :math:`\ddot x = g + h u + d`, f is
part of the known g: the controller commands :math:`\tau = M v + n_k - f` (fully actuated) or
:math:`u = H^{-1}(v - g)` with :math:`g = C M^{-1}(f - n_k)` (underactuated outputs), and
leaves only what it does not know to the disturbance d.

:class:`JointSpring` is one such callable; a function of one's own works the same way.
"""

from __future__ import annotations

import types
from collections.abc import Callable, Sequence

import numpy as np

from ..exceptions import InvalidInputError

__all__ = ["JointSpring", "describe"]


class JointSpring:
    r"""A linear spring on each joint: :math:`f(q, \dot q) = -K (q - q_0)`.

    The same spring as :attr:`tsmc.Scenario.stiffness` on the plant (with :math:`q_0 = 0`),
    for robots whose joints each have one coordinate per degree of freedom (no continuous
    joints).

    Args:
        stiffness: K per DoF, a scalar or one value per DoF [N m/rad] or [N/m].
        rest: :math:`q_0`, the configuration where the spring exerts no force; default 0.
    """

    def __init__(
        self,
        stiffness: float | Sequence[float] | np.ndarray,
        rest: float | Sequence[float] | np.ndarray = 0.0,
    ) -> None:
        self.stiffness = _finite("stiffness", stiffness)
        self.rest = _finite("rest", rest)

    def __call__(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """The spring's force :math:`-K (q - q_0)` (nv,) at ``q``."""
        if len(q) != len(dq):
            raise InvalidInputError(
                "known_forces",
                f"JointSpring needs one coordinate per DoF (nq = {len(q)}, nv = {len(dq)}: "
                "a continuous joint has no spring angle)",
            )
        return -self.stiffness * (q - self.rest)

    def __repr__(self) -> str:
        stiffness = self.stiffness.tolist()
        if not np.any(self.rest):
            return f"JointSpring(stiffness={stiffness})"
        return f"JointSpring(stiffness={stiffness}, rest={self.rest.tolist()})"


def describe(forces: Callable[..., object]) -> str:
    """How a result records a callable: ``module.qualname`` of a function, else its repr."""
    if isinstance(forces, types.FunctionType | types.BuiltinFunctionType | types.MethodType | type):
        module = getattr(forces, "__module__", None)
        name = getattr(forces, "__qualname__", getattr(forces, "__name__", repr(forces)))
        return f"{module}.{name}" if module else name
    return repr(forces)


def _finite(name: str, value: float | Sequence[float] | np.ndarray) -> np.ndarray:
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError(name, f"expected numbers, got {value!r}") from None
    if array.ndim > 1 or not np.all(np.isfinite(array)):
        raise InvalidInputError(name, f"expected a finite scalar or vector, got {value!r}")
    return array

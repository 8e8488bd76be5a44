r"""Actuation maps: from a commanded acceleration v to the inputs of the robot.

The paper writes each joint as :math:`\ddot x = g + h u + d` (eq. 2) and every law as
:math:`u = h^{-1}(v - g)`. For a robot :math:`M(q)\ddot q + n(q, \dot q) = S^\top u`, with the
part :math:`n_k` of the nonlinear effects that the controller knows (Coriolis, gravity, friction:
a choice, see ``known``), known generalized forces f acting on the robot (``known_forces``, see
:mod:`tsmc.robots.forces`), and the rest left to the disturbance:

* **Fully actuated** (:class:`FullyActuated`): :math:`S = I`, so
  :math:`u = M(q) v + n_k(q, \dot q) - f(q, \dot q)` — exactly one ``pin.rnea`` call (Remark 2
  of the paper, for n joints): no CRBA, no inverse. (The controller subtracts f.)
* **Underactuated** (:class:`PartialFeedbackLinearization`): the controlled outputs are
  :math:`y = C q` (a selection of joints), so :math:`\ddot y = g + H u + d` with
  :math:`g = C M^{-1}(f - n_k)` and :math:`H = C M^{-1} S^\top`, and :math:`u = H^{-1}(v - g)`. That
  is partial feedback linearisation (Spong 1994). It is singular where H loses rank; for the
  rotary pendulum :math:`H \propto \cos\alpha`, zero with the pendulum horizontal.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
import pinocchio as pin

from ..exceptions import InvalidInputError
from ..robots.robot import check_inertia
from .step import friction_torques

__all__ = ["KNOWN_TERMS", "FullyActuated", "PartialFeedbackLinearization", "known_terms"]

_NEEDS_MINV = (
    "partial feedback linearisation (actuated=, outputs=) needs M⁻¹: give the links an "
    "<inertial> or add rotor inertia (load_robot(..., armature=...))"
)

KNOWN_TERMS = frozenset({"coriolis", "gravity", "friction"})
"""What a controller may compensate besides the inertia M(q), which it always uses."""


def known_terms(known: Iterable[str] | None) -> frozenset[str]:
    """Validate ``known``: a subset of :data:`KNOWN_TERMS` (None means all of them)."""
    if known is None:
        return KNOWN_TERMS
    if isinstance(known, str):
        known = {known}
    try:
        terms = frozenset(known)
    except TypeError:
        raise InvalidInputError(
            "known", f"expected a set drawn from {sorted(KNOWN_TERMS)}, got {known!r}"
        ) from None
    unknown = terms - KNOWN_TERMS
    if unknown:
        raise InvalidInputError(
            "known",
            f"unknown term(s) {sorted(unknown, key=repr)}; choose from {sorted(KNOWN_TERMS)}",
        )
    return terms


class _KnownDynamics:
    r"""The controller's nominal model and the part of :math:`n(q, \dot q)` it compensates."""

    def __init__(
        self, model: pin.Model, damping: np.ndarray, coulomb: np.ndarray, known: frozenset[str]
    ) -> None:
        self.model = model.copy()
        if "gravity" not in known:
            # Gravity is left to the disturbance (the paper's Example 1): the nominal model
            # has none, so that RNEA still computes M v + C q̇ in one call.
            self.model.gravity = pin.Motion.Zero()
        self.data = self.model.createData()
        self.coriolis = "coriolis" in known
        friction = "friction" in known
        self.damping = np.array(damping, dtype=float)
        self.coulomb = np.array(coulomb, dtype=float)
        # Skip the terms the URDF does not declare.
        self.viscous = friction and bool(np.any(self.damping))
        self.dry = friction and bool(np.any(self.coulomb))
        self.friction = self.viscous or self.dry
        self._zero = np.zeros(model.nv)

    def rnea(self, q: np.ndarray, dq: np.ndarray, v: np.ndarray) -> np.ndarray:
        r"""The torques :math:`M(q) v + n_k(q, \dot q)` without friction (one ``pin.rnea``)."""
        return pin.rnea(self.model, self.data, q, dq if self.coriolis else self._zero, v)


class FullyActuated(_KnownDynamics):
    r""":math:`\tau = M(q) v + n_k(q, \dot q)` by one RNEA call.

    The known friction of every joint is computed by the control step itself, in the same
    loop as the law (:func:`tsmc.control.step.friction_torque`), and added to :meth:`rnea`'s torque
    by the controller.

    Args:
        model: the controller's nominal model (copied).
        damping: viscous friction per DoF, compensated if "friction" is known.
        coulomb: Coulomb friction per DoF, compensated if "friction" is known.
        known: the compensated terms, a subset of :data:`KNOWN_TERMS`.
    """

    def __init__(
        self, model: pin.Model, damping: np.ndarray, coulomb: np.ndarray, known: frozenset[str]
    ) -> None:
        super().__init__(model, damping, coulomb, known)
        self.actuated = np.arange(model.nv)
        self.outputs = np.arange(model.nv)
        self.singular = False
        self.singular_events = 0

    def commit(self) -> None:
        """Nothing to record (kept for symmetry with the underactuated map)."""

    def reset(self) -> None:
        """Nothing to reset (kept for symmetry with the underactuated map)."""


class PartialFeedbackLinearization(_KnownDynamics):
    r""":math:`u = H^{-1}(v - g)`, :math:`H = C M^{-1} S^\top`, :math:`g = C M^{-1}(f - n_k)`.

    Near a singularity (smallest singular value :math:`\sigma` of H below ``tol``), H is
    inverted by damped least squares with the damping
    :math:`\rho^2 = (1 - (\sigma/\mathrm{tol})^2)\,\mathrm{tol}^2` (Nakamura and Hanafusa 1986):
    exact inversion above ``tol``, continuous across it, and below it the gain along the
    weak direction is :math:`\sigma/\mathrm{tol}^2`, so :math:`\|u\| \le \|v - g\| /
    \mathrm{tol}` — never inf or NaN. Each such sample sets
    :attr:`singular` and counts in :attr:`singular_events`; the commanded output acceleration
    is then not realised exactly.

    Args:
        model: the controller's nominal model (copied).
        damping, coulomb, known: as in :class:`FullyActuated`.
        actuated: velocity indices of the actuated DoFs (the rows of S).
        outputs: velocity indices of the output DoFs (the rows of C), as many as actuated.
        tol: the singular-value threshold of H; None: 1 % of the smallest singular value of
            H at the neutral configuration.

    Raises:
        SingularInertiaError: M is singular or nearly so at the neutral configuration (see
            :func:`tsmc.robots.robot.check_inertia`): H = C M⁻¹ Sᵀ does not exist.
    """

    def __init__(
        self,
        model: pin.Model,
        damping: np.ndarray,
        coulomb: np.ndarray,
        known: frozenset[str],
        actuated: np.ndarray,
        outputs: np.ndarray,
        tol: float | None = None,
    ) -> None:
        super().__init__(model, damping, coulomb, known)
        check_inertia(self.model, source=model.name or "<pin.Model>", remedy=_NEEDS_MINV)
        self.actuated = np.asarray(actuated)
        self.outputs = np.asarray(outputs)
        self._rows_cols = np.ix_(self.outputs, self.actuated)
        if tol is None:
            H0 = self._H(pin.neutral(model))
            tol = 0.01 * float(np.linalg.svd(H0, compute_uv=False)[-1])
        elif (
            isinstance(tol, bool)
            or not isinstance(tol, int | float | np.floating)
            or not (np.isfinite(tol) and tol > 0)
        ):
            raise InvalidInputError(
                "singular_tol", f"expected a finite number > 0 (or None), got {tol!r}"
            )
        self.tol = float(tol)
        self.singular = False
        self.singular_events = 0
        self._singular_now = False
        self._friction = [0.0] * model.nv
        self._coefficients = (self.damping.tolist(), self.coulomb.tolist())  # once, as floats

    def _H(self, q: np.ndarray) -> np.ndarray:
        Minv = pin.computeMinverse(self.model, self.data, q)
        return Minv[self._rows_cols]

    def __call__(
        self,
        q: np.ndarray,
        dq: np.ndarray,
        v: np.ndarray,
        direction: np.ndarray,
        forces: np.ndarray | None = None,
    ) -> np.ndarray:
        """The actuated inputs (len(actuated),) that realise ``v`` on the outputs.

        ``direction`` is the velocity whose sign the known Coulomb friction takes; ``forces``
        the known generalized forces f (nv,) on the robot, or None.
        """
        n_k = self.rnea(q, dq, self._zero)
        if forces is not None:
            n_k -= forces
        if self.friction:
            friction = self._friction
            damping, coulomb = self._coefficients
            friction_torques(
                dq.tolist(), direction.tolist(), damping, coulomb, self.viscous, self.dry, friction
            )
            n_k += friction
        Minv = pin.computeMinverse(self.model, self.data, q)
        rhs = v + Minv[self.outputs] @ n_k  # v - g, with g = -C M^-1 n_k
        H = Minv[self._rows_cols]
        if H.shape == (1, 1):  # one output, one input (the rotary pendulum): no SVD needed
            h = float(H[0, 0])
            if h != h:  # NaN: a NaN state, or M singular here
                self._check_inertia(q, dq)
            self._singular_now = abs(h) < self.tol
            if not self._singular_now:
                return rhs / h
            return rhs * (h / self.tol**2)  # σ/(σ² + ρ²) with ρ² = tol² − σ²
        if not np.all(np.isfinite(H)):  # a NaN state: let the controller name the input
            self._check_inertia(q, dq)  # (or M singular here: say so)
            self._singular_now = False
            return np.full(len(self.actuated), np.nan)
        U, sigma, Vt = np.linalg.svd(H)
        self._singular_now = sigma[-1] < self.tol
        if not self._singular_now:
            return np.linalg.solve(H, rhs)
        rho2 = (1.0 - (sigma[-1] / self.tol) ** 2) * self.tol**2
        return Vt.T @ ((sigma / (sigma**2 + rho2)) * (U.T @ rhs))

    def _check_inertia(self, q: np.ndarray, dq: np.ndarray) -> None:
        """Raise SingularInertiaError if a finite state has a singular M (no M⁻¹, no H)."""
        if np.all(np.isfinite(q)) and np.all(np.isfinite(dq)):
            check_inertia(self.model, q, source="the controller", where="q", remedy=_NEEDS_MINV)

    def commit(self) -> None:
        """Record the accepted step's singularity flag (and count it)."""
        self.singular = self._singular_now
        if self.singular:
            self.singular_events += 1

    def reset(self) -> None:
        """Clear the singularity flag and count."""
        self.singular = False
        self.singular_events = 0

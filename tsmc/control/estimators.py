r"""What the step knows of the velocity and of the disturbance: the estimators' kernels.

The control step (:mod:`tsmc.control.step`) runs, per output coordinate, one of:

* **time-delay estimation** (``estimator="tde"``): :math:`\hat d_k = (s_k - s_{k-1})/T +
  r_{k-1}`, low-pass filtered; it needs the measured velocity, and differentiates s once
  more (written out in the step);
* an **extended-state observer** (``estimator="eso"``, :func:`eso_update`): the error's
  double integrator :math:`\ddot e = a + d` with the commanded error acceleration
  :math:`a = v - \ddot q_d` known, observed from the measured e alone;
* **Levant's robust exact differentiator** (``velocity_filter="levant"``,
  :func:`levant_update`): a model-free estimate of ė from e, implicitly discretized.

These are scalar kernels on plain floats, in the subset of Python that numba compiles (see
:mod:`tsmc.compiling`): the step calls them per coordinate, compiled or not.
:class:`JointObserver` runs the same two kernels per joint on the measured configuration, for a
controller whose step is not on the joints (:class:`tsmc.TaskSpaceController`).

The ESO
-------
States :math:`x = (e, \dot e, d)` (order 3: d constant between samples, Gao's linear ESO,
2003; Han, IEEE TIE 56(3), 2009) or :math:`(e, \dot e, d, \dot d)` (order 4: a ramp
disturbance). Over a period T with a held, the model is exact:

.. math:: x_{k}^- = \Phi x_{k-1} + \Gamma a_{k-1}, \qquad
          \Phi = \begin{pmatrix} 1 & T & T^2/2 & T^3/6 \\ & 1 & T & T^2/2 \\
                 & & 1 & T \\ & & & 1 \end{pmatrix}, \quad
          \Gamma = (T^2/2,\ T,\ 0,\ 0)^\top

(order 3: the upper-left 3 × 3 block). In **current-estimator** form the sample
:math:`y_k = e_k` corrects the prediction at once, :math:`\hat x_k = x_k^- + L(y_k - x_{k,0}^-)`,
so the estimate of this sample is used by this sample's command. The estimation error obeys
:math:`\tilde x_k = (I - LC)\Phi\,\tilde x_{k-1}`; L places every eigenvalue of
:math:`(I - LC)\Phi` at :math:`p = e^{-\omega_o T}` (:func:`eso_gains`, the closed form of
Ackermann's formula for this Φ), so the observer is stable for every :math:`\omega_o T > 0`
and its error decays as :math:`k^{n-1}p^k`: the bandwidth :math:`\omega_o` sets the rate.

The differentiator
------------------
The first-order robust exact differentiator (Levant, 1998) of a signal f with
:math:`|\ddot f| \le L`:

.. math:: \dot z_0 = -\lambda_1 L^{1/2} |\sigma|^{1/2}\operatorname{sgn}\sigma + z_1,\qquad
          \dot z_1 \in -\lambda_0 L \operatorname{Sgn}\sigma,\qquad \sigma = z_0 - f,

with :math:`(\lambda_0, \lambda_1) = (1.1, 1.5)`, discretized by implicit Euler at the new
sample (Mojallizadeh, Brogliato, Acary, Efimov and Polyakov, IJRNC 31(16), 2021;
Carvajal-Rubio et al., IFAC 2020): with :math:`a = z_{0,k} + T z_{1,k} - f_{k+1}`,
:math:`\sigma_{k+1}` solves
:math:`\sigma + T\lambda_1\sqrt{L}\,|\sigma|^{1/2}\operatorname{sgn}\sigma
+ T^2\lambda_0 L\,\operatorname{Sgn}\sigma \ni a`: zero where :math:`|a| \le T^2\lambda_0 L` (the
set-valued sign takes :math:`a/(T^2\lambda_0 L)`), else :math:`\operatorname{sgn}(a)\,x^2` with x
the positive root of :math:`x^2 + T\lambda_1\sqrt{L}\,x - (|a| - T^2\lambda_0 L) = 0`. No
chattering of its own, for any L T; its derivative's error is of order L T without noise and
:math:`\sqrt{L\,\epsilon}` with noise of size ε (what no model-free differentiator escapes).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from ..exceptions import InvalidInputError

__all__ = [
    "LEVANT_LAMBDA0",
    "LEVANT_LAMBDA1",
    "JointObserver",
    "eso_gains",
    "eso_update",
    "levant_update",
]

LEVANT_LAMBDA0 = 1.1
"""λ₀ of the first-order differentiator (Levant's), on L sgn σ."""
LEVANT_LAMBDA1 = 1.5
"""λ₁ of the first-order differentiator (Levant's), on L^½ |σ|^½ sgn σ."""


def eso_gains(order: int, T: float, w: float) -> tuple[float, float, float, float]:
    r"""The current-estimator gains :math:`(l_0, l_1, l_2, l_3)`, every pole at :math:`e^{-wT}`.

    :math:`l_3 = 0` for order 3. With :math:`c = 1 - p` (computed as ``-expm1(-w T)``: exact
    for small ω_o T):
    order 3: :math:`l_0 = 1 - p^3`, :math:`l_1 = 3c^2(1 + p)/(2T)`, :math:`l_2 = c^3/T^2`;
    order 4: :math:`l_0 = 1 - p^4`, :math:`l_1 = c^2(11p^2 + 14p + 11)/(6T)`,
    :math:`l_2 = 2c^3(1 + p)/T^2`, :math:`l_3 = c^4/T^3`.
    """
    c = -math.expm1(-w * T)
    p = 1.0 - c
    if order == 3:
        return c * (1.0 + p + p * p), 1.5 * c * c * (1.0 + p) / T, c * c * c / (T * T), 0.0
    return (
        c * (1.0 + p) * (1.0 + p * p),
        c * c * (11.0 * p * p + 14.0 * p + 11.0) / (6.0 * T),
        2.0 * c * c * c * (1.0 + p) / (T * T),
        c * c * c * c / (T * T * T),
    )


def eso_update(
    order: int, T: float, w: float, y: float, a: float,
    e: float, de: float, d: float, dd: float,
) -> tuple[float, float, float, float]:  # fmt: skip
    r"""The ESO's estimate :math:`(\hat e, \hat{\dot e}, \hat d, \hat{\dot d})` at this sample.

    From the last estimate ``(e, de, d, dd)``, the error acceleration ``a`` commanded (and
    applied) over the period T since, and the measured error ``y``: predict on the exact
    model, then correct by :func:`eso_gains` (bandwidth ``w`` [rad/s]). Order 3 keeps
    :math:`\hat{\dot d} = 0`.
    """
    h2 = 0.5 * T * T
    if order == 3:
        dd = 0.0
    p_e = e + T * de + h2 * (a + d) + (T * h2 / 3.0) * dd
    p_de = de + T * (a + d) + h2 * dd
    p_d = d + T * dd
    l0, l1, l2, l3 = eso_gains(order, T, w)
    nu = y - p_e
    return p_e + l0 * nu, p_de + l1 * nu, p_d + l2 * nu, dd + l3 * nu


def levant_update(T: float, L: float, f: float, z0: float, z1: float) -> tuple[float, float]:
    """The differentiator's state ``(z0, z1)`` at the new sample ``f`` (implicit Euler).

    ``z1`` estimates ḟ; ``L`` [units of f per s²] bounds |f̈|. See the module docstring.
    """
    k0 = T * T * LEVANT_LAMBDA0 * L
    a = z0 + T * z1 - f
    if abs(a) <= k0:
        # σ = 0: the set-valued sign absorbs a (the differentiator on its sliding set)
        return f, z1 - a / T
    k1 = T * LEVANT_LAMBDA1 * math.sqrt(L)
    x = 0.5 * (-k1 + math.sqrt(k1 * k1 + 4.0 * (abs(a) - k0)))
    sign = 1.0 if a > 0.0 else -1.0
    return f + sign * x * x, z1 - T * LEVANT_LAMBDA0 * L * sign


# --- the controller's options --------------------------------------------------------------

ESO_ORDERS = (3, 4)
"""``TSMCController(eso_order=...)``: (e, ė, d), or (e, ė, d, ḋ) for a ramp disturbance."""

DEFAULT_ESO_ORDER = 4
DEFAULT_ESO_BANDWIDTH = 130.0
"""ω_o [rad/s] when ``eso_bandwidth`` is not given. With 17-bit encoders and the velocity by
difference it keeps paper-3dof's ``barrier`` (ε = 0.02, implicit) within 1e-3 rad at HF
below 1e-3 at 1 and 2 kHz (9.1e-4 rad, HF 6.0e-4 and 2.6e-4), and the panda's default task
at 2.1e-3 rad with HF 0.018, where TDE on the same sensors chatters at HF 1.0
(docs/sensing.md has the sweep: a lower ω_o is smoother, a higher one more accurate)."""
DEFAULT_LEVANT_LIPSCHITZ = 200.0
"""L [rad/s²] when ``levant_lipschitz`` is not given: a bound on |ë|, the reaching transient
included (paper-3dof's 5-rad start needs about 80)."""


def check_per_output(
    argument: str, value: object, size: int, unit: str, per: str = "output"
) -> np.ndarray:
    """A value > 0 and finite, one or one per output (or ``per`` joint), as (size,) floats.

    Raises:
        InvalidInputError: naming ``argument``: not numbers, the wrong length, NaN, inf or
            <= 0.
    """
    expected = f"expected a finite number > 0 in {unit}, or one per {per} ({size})"
    if isinstance(value, bool | np.bool_ | str | bytes) or value is None:
        raise InvalidInputError(argument, f"{expected}, got {value!r}")
    try:
        raw = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError(argument, f"{expected}, got {value!r}") from None
    if raw.ndim == 0:
        raw = np.full(size, float(raw))
    elif raw.shape != (size,):
        raise InvalidInputError(argument, f"{expected}, got shape {raw.shape}")
    bad = np.flatnonzero(~((raw > 0) & np.isfinite(raw)))
    if bad.size:
        j = int(bad[0])
        raise InvalidInputError(argument, f"{expected}, got {raw[j]} at {per} {j}")
    return raw.copy()


def check_observers(
    eso: bool, velocity_filter: str | None, bandwidth: object, order: object, lipschitz: object,
    size: int, per: str = "output",
) -> tuple[int | None, np.ndarray | None, np.ndarray | None]:  # fmt: skip
    """The ESO's order and bandwidth and the differentiator's L, checked; None where unused.

    ``bandwidth`` and ``lipschitz`` None take their defaults; ``size`` values each (one per
    output, or ``per`` joint).

    Raises:
        InvalidInputError: an option of an observer not chosen, both observers, or a bad
            value (named).
    """
    if bandwidth is not None and not eso:
        raise InvalidInputError("eso_bandwidth", "sets the ESO's: give estimator='eso' too")
    if order != DEFAULT_ESO_ORDER and not eso:
        raise InvalidInputError("eso_order", "sets the ESO's: give estimator='eso' too")
    if lipschitz is not None and velocity_filter is None:
        raise InvalidInputError(
            "levant_lipschitz", "sets the differentiator's: give velocity_filter='levant' too"
        )
    if eso and velocity_filter is not None:
        raise InvalidInputError(
            "velocity_filter",
            "the ESO estimates the velocity itself: give one of estimator='eso' and "
            "velocity_filter='levant'",
        )
    if eso:
        bandwidth = DEFAULT_ESO_BANDWIDTH if bandwidth is None else bandwidth
        checked = (
            check_order(order),
            check_per_output("eso_bandwidth", bandwidth, size, "rad/s", per),
        )
        return (*checked, None)
    if velocity_filter is not None:
        lipschitz = DEFAULT_LEVANT_LIPSCHITZ if lipschitz is None else lipschitz
        return None, None, check_per_output("levant_lipschitz", lipschitz, size, "rad/s²", per)
    return None, None, None


def check_order(order: object) -> int:
    """``eso_order`` as 3 or 4, or an error naming it."""
    if isinstance(order, int | np.integer) and not isinstance(order, bool) and order in ESO_ORDERS:
        return int(order)
    raise InvalidInputError("eso_order", f"expected 3 (e, ė, d) or 4 (e, ė, d, ḋ), got {order!r}")


class JointObserver:
    r"""The joints' velocity, and with the ESO their disturbance, from the encoders alone.

    Per joint, the ESO of :func:`eso_update` on the model :math:`\ddot q = a + d_q` (a the
    joint acceleration the controller asked the inverse dynamics for, applied over the last
    period; :math:`d_q` what the model misses, in rad/s²), or Levant's differentiator of
    :func:`levant_update` (model-free, no :math:`\hat d_q`). It is a task-space controller's
    sensor side: a redundant arm's joint velocity is not given by its tool's, so the law's
    step, on the task coordinates, cannot estimate it; this observes it where it is measured.

    The kernels run on the tangent space: each sample is measured from the last estimate,
    :math:`y = q_k \ominus \hat q_{k-1}`, and the estimate moves by the observer's
    :math:`\hat\xi`, :math:`\hat q_k = \hat q_{k-1} \oplus \hat\xi` (``pin.difference``
    and ``pin.integrate``): on a vector space that is the kernels on q themselves (they are
    invariant under a shift), on a continuous joint it never wraps.

    Args:
        model: the robot's Pinocchio model.
        kind: ``"eso"`` or ``"levant"``.
        bandwidth: the ESO's ω_o per joint (nv,) [rad/s].
        order: the ESO's order (3 or 4; None for the differentiator).
        lipschitz: the differentiator's L per joint (nv,), a bound on :math:`|\ddot q|`
            [rad/s²].
        euclidean: the configuration is a vector space (:attr:`tsmc.Robot.is_euclidean`):
            q − q̂ in place of ``pin.difference``.
    """

    def __init__(
        self,
        model: pin.Model,
        kind: str,
        bandwidth: np.ndarray | None = None,
        order: int | None = DEFAULT_ESO_ORDER,
        lipschitz: np.ndarray | None = None,
        euclidean: bool = False,
    ) -> None:
        self.model, self.kind, self.order = model, kind, order
        self.bandwidth, self.lipschitz = bandwidth, lipschitz
        self._euclidean = euclidean
        self.reset()

    def reset(self) -> None:
        """Back to no sample: the next :meth:`update` starts from its q (and dq, if given)."""
        nv = self.model.nv
        self.q: np.ndarray | None = None
        self.velocity = np.zeros(nv)
        self.disturbance = np.zeros(nv)
        self._ramp = np.zeros(nv)
        self._pending: tuple[np.ndarray, ...] | None = None

    def update(
        self, q: np.ndarray, dq: np.ndarray | None, applied: np.ndarray, T: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """The estimates ``(q̇̂, d̂_q)`` at the sample q, kept pending until :meth:`commit`.

        ``applied`` is the joint acceleration applied over the period T since the last
        sample; ``dq`` (or zero) starts the velocity at the first sample.
        """
        nv = self.model.nv
        if self.q is None:
            velocity = np.zeros(nv) if dq is None else np.array(dq, dtype=float)
            self._pending = (q.copy(), velocity, np.zeros(nv), np.zeros(nv))
            return velocity, self._pending[2]
        y = q - self.q if self._euclidean else pin.difference(self.model, self.q, q)
        xi, velocity = np.empty(nv), np.empty(nv)
        disturbance, ramp = np.zeros(nv), np.zeros(nv)
        v, d, dd = self.velocity, self.disturbance, self._ramp
        for j in range(nv):
            if self.kind == "eso":
                xi[j], velocity[j], disturbance[j], ramp[j] = eso_update(
                    self.order, T, self.bandwidth[j], y[j], applied[j], 0.0, v[j], d[j], dd[j]
                )
            else:
                xi[j], velocity[j] = levant_update(T, self.lipschitz[j], y[j], 0.0, v[j])
        moved = self.q + xi if self._euclidean else pin.integrate(self.model, self.q, xi)
        self._pending = (moved, velocity, disturbance, ramp)
        return velocity, disturbance

    def commit(self) -> None:
        """Keep the estimates of the last :meth:`update` (the step it served was accepted)."""
        if self._pending is not None:
            self.q, self.velocity, self.disturbance, self._ramp = self._pending
            self._pending = None


__all__ += [
    "DEFAULT_ESO_BANDWIDTH",
    "DEFAULT_ESO_ORDER",
    "DEFAULT_LEVANT_LIPSCHITZ",
    "ESO_ORDERS",
    "check_observers",
    "check_order",
    "check_per_output",
]

r"""Frame tasks: the tool's position or pose as the controlled coordinates (issue 27, part 1).

A :class:`FrameTask` names one frame of the robot and what of it is controlled; it gives the
pieces a task-space controller needs, all in Pinocchio's ``LOCAL_WORLD_ALIGNED`` convention
(the frame's origin, the world's axes — what most users mean by "the tool's velocity"):

* the **error** :math:`e`: for a position, :math:`p - p_d` (3,) [m]; for a pose, the position
  error and the rotation error :math:`\log_3(R R_d^\top) = R_d \log_3(R_d^\top R)` (6,)
  [m, rad], the rotational part of :math:`\log_6(X_d^{-1}X)` expressed in the world's axes.
  (The translational part of :math:`\log_6` mixes in the rotation through :math:`V(\theta)^{-1}`;
  :math:`p - p_d` is what ``LOCAL_WORLD_ALIGNED`` velocities differentiate exactly.)
* the **Jacobian** :math:`J` (3 or 6, nv), so that :math:`\dot e = J\dot q - \dot x_d` (exactly
  for the position; for the rotation to first order in the error,
  :math:`\frac{d}{dt}\log_3 E = J_l^{-1}(\log_3 E)(\omega - E\,\omega_d) = \omega - \omega_d +
  O(|e|)`);
* the **drift** :math:`\dot J \dot q`: Pinocchio's classical frame acceleration at
  :math:`\ddot q = 0`, not a finite difference;
* :func:`damped_inverse`, the damped least-squares inverse of :math:`J` (Nakamura & Hanafusa
  1986; Wampler 1986) with the damping of Maciejewski & Klein / Chiaverini: zero while the
  smallest singular value :math:`\sigma_{min}` stays above ``threshold``, rising to
  ``max_damping`` as it goes to zero, and the null-space projector of the undamped rank;
* :meth:`FrameTask.joint_acceleration`: :math:`\ddot q = J^{+}(a_x - \dot J\dot q) + N\ddot
  q_0` for a task acceleration :math:`a_x` and a posture acceleration :math:`\ddot q_0` (a PD
  to a rest configuration, :meth:`FrameTask.posture_acceleration`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..compiling import Once, njit_tree
from ..exceptions import InvalidInputError
from ..robots.robot import Robot, load_robot

__all__ = ["KINDS", "DampedInverse", "FrameTask", "damped_inverse", "resolve"]

KINDS = {"position": 3, "pose": 6}
"""The task kinds and their dimensions."""

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@dataclass(frozen=True)
class DampedInverse:
    r"""The damped least-squares inverse of a task Jacobian, and what it cost.

    Attributes:
        pinv: :math:`J^{+} = V\,\mathrm{diag}(\sigma_i / (\sigma_i^2 + \lambda^2))\,U^\top`
            (nv, m).
        null: :math:`N = I - V_r V_r^\top`, the projector on the null space of J's rank r
            (nv, nv), undamped: a posture moves nothing the task sees.
        damping: :math:`\lambda`, 0 away from a singularity [same units as σ].
        sigma_min: the smallest singular value of J.
    """

    pinv: np.ndarray
    null: np.ndarray
    damping: float
    sigma_min: float


def damped_inverse(
    J: np.ndarray, threshold: float = 0.05, max_damping: float = 0.05, rank_tol: float = 1e-9
) -> DampedInverse:
    r""":math:`J^{+}` with a damping that acts only near a singularity.

    :math:`\lambda^2 = (1 - (\sigma_{min}/\varepsilon)^2)\,\lambda_{max}^2` when
    :math:`\sigma_{min} < \varepsilon` (``threshold``), else 0 — so away from singularities
    :math:`J^{+}` is the exact pseudo-inverse and :math:`J J^{+} = I`.

    Args:
        J: the task Jacobian (m, nv), m ≤ nv expected (a redundant or square arm).
        threshold: ε, the singular value below which the damping starts.
        max_damping: :math:`\lambda_{max}`, the damping at a singularity.
        rank_tol: singular values below ``rank_tol · σ_max`` count as zero for the null space.

    Raises:
        InvalidInputError: (``threshold``, ``max_damping``) not finite ≥ 0.
    """
    for name, value in (("threshold", threshold), ("max_damping", max_damping)):
        if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0):
            raise InvalidInputError(name, f"expected a finite number >= 0, got {value!r}")
    m, nv = J.shape
    if m <= nv:  # J Jᵀ's eigenvalues are the σ²: one small symmetric solve, no SVD
        A = J @ J.T
        sigma2 = np.linalg.eigvalsh(A)
        if sigma2[0] > (rank_tol * max(math.sqrt(max(sigma2[-1], 0.0)), 1e-300)) ** 2:
            smallest = math.sqrt(sigma2[0])
            lam2 = _damping2(smallest, threshold, max_damping)
            X = np.linalg.solve(A, J)  # (J Jᵀ)⁻¹ J: the undamped null space's projector
            null = np.eye(nv) - J.T @ X
            pinv = X.T if lam2 == 0.0 else np.linalg.solve(A + lam2 * np.eye(m), J).T
            return DampedInverse(pinv=pinv, null=null, damping=math.sqrt(lam2), sigma_min=smallest)
    U, sigma, Vt = np.linalg.svd(J, full_matrices=False)  # (rank-deficient, or m > nv)
    smallest = float(sigma[-1]) if len(sigma) == m and m <= nv else 0.0
    lam2 = _damping2(smallest, threshold, max_damping)
    if lam2 > 0:
        scale = sigma / (sigma**2 + lam2)
    else:  # (an exact zero singular value, undamped: no gain along it)
        scale = np.divide(1.0, sigma, out=np.zeros_like(sigma), where=sigma > 0)
    pinv = Vt.T @ (scale[:, None] * U.T)
    rank = int(np.sum(sigma > rank_tol * max(float(sigma[0]), 1e-300))) if len(sigma) else 0
    Vr = Vt[:rank].T
    null = np.eye(nv) - Vr @ Vr.T
    return DampedInverse(pinv=pinv, null=null, damping=math.sqrt(lam2), sigma_min=smallest)


def resolve(
    J: np.ndarray,
    JT: np.ndarray,
    wanted: np.ndarray,
    qdd0: np.ndarray,
    threshold: float,
    max_damping: float,
    out: np.ndarray,
    shortfall: np.ndarray,
) -> tuple[float, float]:
    r""":math:`\ddot q = J^{+} w + N\ddot q_0` into ``out``, by :math:`A = J J^\top` (no SVD).

    Undamped (σ_min ≥ ``threshold``) it is one solve,
    :math:`\ddot q = \ddot q_0 + J^\top A^{-1}(w - J\ddot q_0)`; damped,
    :math:`J^\top (A + \lambda^2 I)^{-1} w + \ddot q_0 - J^\top A^{-1} J \ddot q_0`, and
    ``shortfall`` gets :math:`J\ddot q - w`, what the task does not get. The same as
    :func:`damped_inverse`'s (tests/test_task.py); written in the subset numba compiles.

    Args:
        J: the task Jacobian (m, nv), C-contiguous.
        JT: its transpose, C-contiguous.
        wanted: :math:`w = a_x - \dot J\dot q` (m,).
        qdd0: the posture's acceleration (nv,).
        threshold: as for :func:`damped_inverse`.
        max_damping: as for :func:`damped_inverse`.
        out: (nv,), written.
        shortfall: (m,), written (zeros when undamped).

    Returns:
        ``(σ_min, λ)``; σ_min = -1 where J has not full row rank (``out`` is not written: the
        caller takes :func:`damped_inverse`'s SVD instead).
    """
    A = J @ JT
    w = np.linalg.eigvalsh(A)
    if not w[0] > 1e-18 * w[-1]:
        return -1.0, 0.0
    smallest = math.sqrt(w[0])
    lam2 = _damping2(smallest, threshold, max_damping)
    if lam2 == 0.0:
        out[:] = qdd0 + JT @ np.linalg.solve(A, wanted - J @ qdd0)
        shortfall[:] = 0.0
    else:
        task = JT @ np.linalg.solve(A + lam2 * np.eye(len(wanted)), wanted)
        out[:] = task + qdd0 - JT @ np.linalg.solve(A, J @ qdd0)
        shortfall[:] = J @ task - wanted
    return smallest, math.sqrt(lam2)


def _compile_resolve():
    import numba

    matrix, vector = numba.float64[:, ::1], numba.float64[::1]
    signature = numba.types.UniTuple(numba.float64, 2)(
        matrix, matrix, vector, vector, numba.float64, numba.float64, vector, vector
    )
    return njit_tree(resolve, signature)


compiled_resolve = Once(_compile_resolve)
""":func:`resolve` compiled by numba (on first use)."""


def _damping2(smallest: float, threshold: float, max_damping: float) -> float:
    """λ²: zero above the threshold, rising to λ_max² as σ_min goes to zero."""
    if threshold > 0 and smallest < threshold:
        return (1.0 - (smallest / threshold) ** 2) * max_damping**2
    return 0.0


class FrameTask:
    """The position or the pose of one frame of a robot, as the controlled coordinates.

    Args:
        robot: a :class:`tsmc.Robot` or anything :func:`tsmc.load_robot` takes.
        frame: the frame's name; default the tool frame on the last joint (a name with
            ``tcp``, ``tool``, ``end_effector``, ``ee`` or ``hand``), else its last link.
        kind: ``"position"`` (3 coordinates, m) or ``"pose"`` (6: m, then rad).
        axes: for a position task, the world axes controlled (``"xz"`` for an arm in the xz
            plane, whose position Jacobian has rank 2); default all three. Targets stay
            positions (3,); their other coordinates are not used.

    Raises:
        InvalidInputError: (``frame``) a name the robot does not have (its frames listed);
            (``kind``) not one of :data:`KINDS`; (``axes``) not a selection of ``"xyz"``.
    """

    def __init__(
        self,
        robot: Robot | str,
        frame: str | None = None,
        kind: str = "position",
        axes: str | None = None,
    ):
        self.robot = load_robot(robot)
        model = self.robot.model
        if kind not in KINDS:
            raise InvalidInputError("kind", f"expected 'position' or 'pose', got {kind!r}")
        self.kind, self.dim = kind, KINDS[kind]
        self.rows = np.arange(self.dim)
        if axes is not None:
            valid = isinstance(axes, str) and axes and len(set(axes)) == len(axes)
            if kind != "position" or not valid or not set(axes) <= set("xyz"):
                raise InvalidInputError(
                    "axes", f"expected distinct letters of 'xyz' for a position task, got {axes!r}"
                )
            self.rows = np.array(sorted("xyz".index(a) for a in axes))
            self.dim = len(self.rows)
        self.axes = axes
        self.frame = _default_frame(model) if frame is None else frame
        if not isinstance(self.frame, str) or not model.existFrame(self.frame):
            names = [f.name for f in model.frames if f.type == pin.FrameType.BODY]
            raise InvalidInputError(
                "frame",
                f"{robot_name(self.robot)} has no frame {self.frame!r}; its links: "
                + ", ".join(names),
            )
        self.frame_id = model.getFrameId(self.frame)
        self._data = model.createData()
        self._zero_v = np.zeros(model.nv)

    def __repr__(self) -> str:
        axes = "" if self.axes is None else f", axes={self.axes!r}"
        return f"FrameTask({self.robot.name!r}, frame={self.frame!r}, kind={self.kind!r}{axes})"

    # --- geometry -------------------------------------------------------------------------

    def placement(self, q: np.ndarray) -> pin.SE3:
        """The frame's placement in the world at ``q`` (a copy)."""
        model, data = self.robot.model, self._data
        pin.framesForwardKinematics(model, data, q)
        return pin.SE3(data.oMf[self.frame_id])

    def position(self, q: np.ndarray) -> np.ndarray:
        """The frame's origin in the world at ``q`` [m] (3,)."""
        return self.placement(q).translation.copy()

    def error(self, q: np.ndarray, target: np.ndarray | pin.SE3) -> np.ndarray:
        """:math:`e` at ``q`` against ``target`` (a position (3,), or a pose: ``pin.SE3``/4×4)."""
        target = as_position(target) if self.kind == "position" else as_pose(target)
        X = self.placement(q)
        return self.error_at(X.rotation, X.translation, target)

    def kinematics(
        self, q: np.ndarray, dq: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        r"""``(R, p, J, J̇q̇)`` at ``(q, q̇)`` in three Pinocchio passes (the controller's step).

        The frame's rotation and position, the Jacobian (:meth:`jacobian`) and the drift
        (:meth:`drift`), each a new array.
        """
        model, data, fid = self.robot.model, self._data, self.frame_id
        pin.forwardKinematics(model, data, q, dq, self._zero_v)
        X = pin.updateFramePlacement(model, data, fid)
        R, p = X.rotation, X.translation  # (copies)
        drift = pin.getFrameClassicalAcceleration(model, data, fid, _LWA).vector[self.rows]
        J = pin.computeFrameJacobian(model, data, q, fid, _LWA)[self.rows]
        return R, p, J, drift

    def error_at(self, R: np.ndarray, p: np.ndarray, target) -> np.ndarray:
        """:meth:`error` from the frame's ``R``, ``p`` and a checked target."""
        if self.kind == "position":
            return (p - target)[self.rows]
        rotation = pin.log3(R @ target.rotation.T)
        return np.concatenate([p - target.translation, rotation])

    @property
    def coordinate_names(self) -> tuple[str, ...]:
        """The task coordinates' names: x, y, z (the axes chosen), then rx, ry, rz for a pose."""
        names = ("x", "y", "z", "rx", "ry", "rz")
        return tuple(names[i] for i in self.rows)

    @property
    def coordinate_units(self) -> tuple[str, ...]:
        """Their units: m, then rad."""
        return tuple("m" if i < 3 else "rad" for i in self.rows)

    @property
    def target_size(self) -> int:
        """The numbers of a target row (:meth:`target_row`): 3, or 6 for a pose."""
        return 3 if self.kind == "position" else 6

    def target_row(self, target) -> np.ndarray:
        """A target as numbers: a position (3,), or a pose's position and rotation vector (6,)."""
        if self.kind == "position":
            return np.asarray(target, dtype=float)
        return np.concatenate([target.translation, pin.log3(target.rotation)])

    def rate_row(self, value: np.ndarray) -> np.ndarray:
        """A target's velocity or acceleration as the task's coordinates (its axes' of a (3,))."""
        value = np.asarray(value, dtype=float)
        return value[self.rows] if self.axes is not None and value.shape == (3,) else value

    def target_of_row(self, row: np.ndarray):
        """The target of a :meth:`target_row`."""
        if self.kind == "position":
            return np.asarray(row, dtype=float)
        return pin.SE3(pin.exp3(np.asarray(row[3:], float)), np.asarray(row[:3], float))

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """:math:`J` (``dim``, nv), ``LOCAL_WORLD_ALIGNED``: linear rows first."""
        model, data = self.robot.model, self._data
        J = pin.computeFrameJacobian(model, data, q, self.frame_id, _LWA)
        return J[self.rows]

    def drift(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        r""":math:`\dot J\dot q` (``dim``,): the classical frame acceleration at q̈ = 0."""
        model, data = self.robot.model, self._data
        pin.forwardKinematics(model, data, q, dq, self._zero_v)
        pin.updateFramePlacements(model, data)
        a = pin.getFrameClassicalAcceleration(model, data, self.frame_id, _LWA)
        return a.vector[self.rows]

    # --- from a task acceleration to the joints' ------------------------------------------

    def posture_acceleration(
        self, q: np.ndarray, dq: np.ndarray, rest: np.ndarray, kp: float, kd: float
    ) -> np.ndarray:
        r""":math:`\ddot q_0 = k_p (q_{rest} \ominus q) - k_d \dot q`, the posture's PD."""
        return kp * pin.difference(self.robot.model, q, rest) - kd * np.asarray(dq, float)

    def joint_acceleration(
        self,
        q: np.ndarray,
        dq: np.ndarray,
        a_x: np.ndarray,
        qdd0: np.ndarray | None = None,
        *,
        threshold: float = 0.05,
        max_damping: float = 0.05,
    ) -> tuple[np.ndarray, DampedInverse]:
        r""":math:`\ddot q = J^{+}(a_x - \dot J\dot q) + N\ddot q_0`, and the inverse it used."""
        inverse = damped_inverse(self.jacobian(q), threshold, max_damping)
        qdd = inverse.pinv @ (np.asarray(a_x, float) - self.drift(q, dq))
        if qdd0 is not None:
            qdd = qdd + inverse.null @ np.asarray(qdd0, float)
        return qdd, inverse


TOOL_WORDS = ("tcp", "tool", "end_effector", "ee", "hand")
"""Words of a tool frame's name, in the order the default frame prefers them."""


def _default_frame(model: pin.Model) -> str:
    """The tool frame on the last joint (by :data:`TOOL_WORDS`), else its last link frame."""
    last = model.njoints - 1
    frames = [f for f in model.frames if f.parentJoint == last]
    bodies = [f for f in frames if f.type == pin.FrameType.BODY] or frames
    for word in TOOL_WORDS:
        named = [f for f in bodies if word in f.name.lower()]
        if named:
            return named[-1].name
    return bodies[-1].name


def robot_name(robot: Robot) -> str:
    return robot.name or "the robot"


def as_position(target) -> np.ndarray:
    """A position target (3,), or an error naming ``xd``."""
    if isinstance(target, pin.SE3) or np.shape(target) == (4, 4):
        raise InvalidInputError("xd", "a position task takes a position (3,), got a pose")
    try:
        x = np.asarray(target, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError("xd", f"expected a position (3,), got {target!r}") from None
    if x.shape != (3,):
        raise InvalidInputError("xd", f"expected a position (3,), got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        raise InvalidInputError("xd", f"expected finite numbers, got {x}")
    return x


def as_pose(target) -> pin.SE3:
    """A pose target: a ``pin.SE3`` or a homogeneous 4×4, its rotation orthonormal.

    The checks run on the 12 numbers as Python floats (a few µs; NumPy's reductions on arrays
    this small cost several times more): finite, |RᵀR − I| ≤ 1e-6, det R > 0.
    """
    if isinstance(target, pin.SE3):
        R, p = target.rotation, target.translation
    else:
        try:
            T = np.asarray(target, dtype=float)
        except (TypeError, ValueError):
            raise InvalidInputError("xd", f"expected a pose, got {target!r}") from None
        if T.shape != (4, 4):
            raise InvalidInputError(
                "xd", f"a pose task takes a pin.SE3 or a 4x4 matrix, got shape {T.shape}"
            )
        R, p = T[:3, :3], T[:3, 3]
        target = None
    a, b, c, d, e, f, g, h, i = values = R.ravel().tolist()
    if not math.isfinite(sum(values) + sum(p.tolist())):
        raise InvalidInputError("xd", "the pose has a non-finite entry")
    deviation = max(  # |RᵀR − I|, its six distinct entries written out (2 µs, not 8)
        abs(a * a + d * d + g * g - 1.0),
        abs(b * b + e * e + h * h - 1.0),
        abs(c * c + f * f + i * i - 1.0),
        abs(a * b + d * e + g * h),
        abs(a * c + d * f + g * i),
        abs(b * c + e * f + h * i),
    )
    det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    if deviation > 1e-6 or det < 0:
        raise InvalidInputError(
            "xd", f"the pose's rotation is not orthonormal (|RᵀR − I| = {deviation:.2g})"
        )
    return target if target is not None else pin.SE3(np.array(R), np.array(p))

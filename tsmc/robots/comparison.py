r"""The model–plant check: where the controller's model and the plant disagree, per joint.

A controller is only as good as its model, and nobody tells it when the plant is another one:
an MJCF of the same arm from another package (the panda's of one framework has 5× the URDF's
M₁₁), a URDF with the dampings of another, a payload, a mass scale. :func:`compare_models`
compares the two where the law feels it:

* **inertia**: per joint, the largest relative difference of its row of M(q) over the
  configurations compared, ``max |M_p,i − M_m,i| / max |M_m,i|``;
* **gravity**: per joint, the largest difference of the gravity torque over them, relative to
  the largest gravity torque of that joint in the model (or 1 N m if it has none);
* **damping**, **Coulomb friction**, **armature**, **effort limits**: the two values per joint.

Differences beyond ``tolerance`` (relative) are reported; one is **dangerous**, not merely
different, where it can make the loop diverge whatever the law: a damping the controller
compensates (``known`` with friction) that the plant lacks, on a joint where the excess
:math:`(c_m - c_p)\,T/M_{jj}` reaches :data:`~tsmc.control.controller.FRICTION_DOMINATED`
(the compensation is then a negative damping faster than the period: the xarm7 MJCF whose
wrist has 0.01 N m s/rad where the URDF says 2 diverges in 13 ms under every law).
"""

from __future__ import annotations

import math
from collections.abc import Collection, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from ..exceptions import InvalidInputError

__all__ = ["JointDifference", "ModelComparison", "compare_models"]

DANGER_RATIO = 0.5
"""(c_m − c_p) T / M_jj from which an excess compensated damping is dangerous (as
:data:`tsmc.control.controller.FRICTION_DOMINATED`)."""

QUANTITIES = ("inertia", "gravity", "damping", "coulomb", "armature", "effort_limit")
"""What :func:`compare_models` compares, per joint."""

_UNITS = {
    "inertia": "relative",
    "gravity": "relative",
    "damping": "N m s/rad",
    "coulomb": "N m",
    "armature": "kg m²",
    "effort_limit": "N m",
}


@dataclass(frozen=True)
class JointDifference:
    """One quantity of one joint on which the model and the plant differ.

    Attributes:
        joint: the joint's name (the model's).
        quantity: one of :data:`QUANTITIES`.
        model: the model's value (for ``inertia`` and ``gravity``: the model's largest
            |M| entry of the row [kg m²] or gravity torque [N m]).
        plant: the plant's value (same units; for ``inertia`` and ``gravity``: the model's plus
            the largest difference).
        relative: the relative difference (for ``inertia`` and ``gravity``, as the module
            docstring defines it; else |plant − model| / max(|model|, |plant|)).
        dangerous: whether it can make the loop diverge (see the module docstring).
        why: one sentence on what it does, for a person.
    """

    joint: str
    quantity: str
    model: float
    plant: float
    relative: float
    dangerous: bool = False
    why: str = ""


@dataclass(frozen=True)
class ModelComparison:
    """What :func:`compare_models` found: per-joint values and the differences beyond tolerance.

    Attributes:
        model: the model's name.
        plant: the plant's name.
        joints: the joints compared (the model's, in its order).
        inertia: per joint, the relative difference of its row of M (max over configurations).
        gravity: per joint, the relative difference of its gravity torque.
        values: ``{quantity: (model values, plant values)}`` for damping, coulomb, armature
            and effort_limit, per joint.
        differences: every quantity of every joint beyond the tolerance.
        missing: joints of one side that the other lacks (``"plant lacks J"``, …).
        tolerance: the relative tolerance used.
    """

    model: str
    plant: str
    joints: tuple[str, ...]
    inertia: np.ndarray
    gravity: np.ndarray
    values: dict[str, tuple[np.ndarray, np.ndarray]]
    differences: tuple[JointDifference, ...]
    missing: tuple[str, ...] = ()
    tolerance: float = 0.01
    configurations: int = 0

    @property
    def same(self) -> bool:
        """Whether nothing differs beyond the tolerance (and no joint is missing)."""
        return not self.differences and not self.missing

    @property
    def dangers(self) -> tuple[JointDifference, ...]:
        """The differences that can make the loop diverge."""
        return tuple(d for d in self.differences if d.dangerous)

    def table(self) -> str:
        """The differences as a text table, one line each (dangerous ones marked ``!``)."""
        if self.same:
            return f"{self.plant} is {self.model} (within {self.tolerance:g})"
        lines = [f"{self.model} (model) against {self.plant} (plant):"]
        lines += [f"  {m}" for m in self.missing]
        width = max((len(d.joint) for d in self.differences), default=5)
        for d in self.differences:
            mark = "!" if d.dangerous else " "
            values = (
                f"{d.relative:.0%} off"
                if d.quantity in ("inertia", "gravity")
                else f"{d.model:.4g} -> {d.plant:.4g} {_UNITS[d.quantity]}"
            )
            lines.append(f"{mark} {d.joint:<{width}}  {d.quantity:<12} {values}  {d.why}".rstrip())
        return "\n".join(lines)

    def summary(self) -> dict[str, Any]:
        """JSON-ready: the differences (joint, quantity, values, danger) and what is missing."""

        def number(x: float) -> float | None:
            return float(x) if math.isfinite(x) else None

        return {
            "model": self.model,
            "plant": self.plant,
            "same": self.same,
            "missing": list(self.missing),
            "differences": [
                {
                    "joint": d.joint,
                    "quantity": d.quantity,
                    "model": number(d.model),
                    "plant": number(d.plant),
                    "relative": number(d.relative),
                    "dangerous": d.dangerous,
                    "why": d.why,
                }
                for d in self.differences
            ],
        }

    def __str__(self) -> str:
        return self.table()


def compare_models(
    model: Any,
    plant: Any,
    *,
    configurations: np.ndarray | Sequence[np.ndarray] | None = None,
    tolerance: float = 0.01,
    dt: float = 1e-3,
    compensated: bool = True,
    joint_map: dict[str, str] | None = None,
    held: Collection[str] = (),
    seed: int = 0,
) -> ModelComparison:
    """Compare the controller's model with a plant, joint by joint (see the module docstring).

    Args:
        model: the controller's robot: a :class:`tsmc.Robot` or anything
            :func:`tsmc.load_robot` accepts.
        plant: the plant's robot, the same way (another URDF, an MJCF), or a
            ``pin.Model``.
        configurations: the model's configurations to compare M and gravity at (nq each);
            default: the neutral one and five drawn within the joint limits (``seed``).
        tolerance: the relative difference below which a quantity counts as the same.
        dt: the control period [s], for the danger of a compensated damping.
        compensated: whether the controller compensates the model's friction (``known``
            with ``"friction"``, its default): only then is a damping the plant lacks
            dangerous.
        joint_map: ``{model_joint: plant_joint}`` where their names differ.
        held: joints of the plant that the model lacks on purpose (the plant holds them
            still: the model's locked joints): not reported missing.
        seed: the seed of the configurations drawn.

    Returns:
        The comparison; ``.same`` when nothing differs, ``.table()`` to print,
        ``.differences`` and ``.dangers`` to read.

    Raises:
        InvalidInputError: (``tolerance``, ``dt``) not finite > 0; (``configurations``) of
            the wrong size.
    """
    from .robot import load_robot

    if not (isinstance(tolerance, int | float) and math.isfinite(tolerance) and tolerance > 0):
        raise InvalidInputError(
            "tolerance", f"expected a relative tolerance > 0, got {tolerance!r}"
        )
    if not (isinstance(dt, int | float) and math.isfinite(dt) and dt > 0):
        raise InvalidInputError("dt", f"expected a period > 0 in seconds, got {dt!r}")
    nominal, other = load_robot(model), load_robot(plant)
    m, p = nominal.model, other.model
    joint_map = dict(joint_map or {})
    names = list(m.names[1:])
    plant_names = set(p.names[1:])
    missing = [f"the plant lacks {n!r}" for n in names if joint_map.get(n, n) not in plant_names]
    mapped = {joint_map.get(n, n) for n in names}
    missing += [f"the model lacks {n!r}" for n in p.names[1:] if n not in mapped and n not in held]
    shared = [n for n in names if joint_map.get(n, n) in plant_names]
    qs = _configurations(nominal, configurations, seed)
    rows = _dynamics_rows(m, p, shared, joint_map, qs)
    inertia, gravity, scale_m, scale_g, M0 = rows
    differences: list[JointDifference] = []
    index = {n: i for i, n in enumerate(shared)}
    dm, dp = _per_joint(m, shared, None), _per_joint(p, shared, joint_map)
    values = {}
    for quantity in ("damping", "coulomb", "armature", "effort_limit"):
        values[quantity] = (dm[quantity], dp[quantity])
    for name in shared:
        i = index[name]
        for quantity, rel, ref in (("inertia", inertia, scale_m), ("gravity", gravity, scale_g)):
            if rel[i] > tolerance:
                differences.append(
                    JointDifference(name, quantity, ref[i], ref[i] * (1 + rel[i]), rel[i])
                )
        for quantity in ("damping", "coulomb", "armature", "effort_limit"):
            a, b = float(dm[quantity][i]), float(dp[quantity][i])
            rel = _relative(a, b)
            if rel <= tolerance:
                continue
            why = ""
            if quantity == "damping" and compensated and a > b:
                v = m.joints[m.getJointId(name)].idx_v
                why = _negative_damping(a - b, float(M0[v, v]), dt)
            differences.append(JointDifference(name, quantity, a, b, rel, bool(why), why))
    return ModelComparison(
        model=nominal.name,
        plant=_plant_name(nominal, other),
        joints=tuple(shared),
        inertia=inertia,
        gravity=gravity,
        values=values,
        differences=tuple(differences),
        missing=tuple(missing),
        tolerance=float(tolerance),
        configurations=len(qs),
    )


def _plant_name(nominal: Any, other: Any) -> str:
    """The plant's name in the report: its own, with its file when the model's name is the same."""
    source = other.source
    named_file = isinstance(source, str) and source.lower().endswith((".xml", ".urdf"))
    if other.name == nominal.name and source != nominal.source and named_file:
        return f"{other.name} from {Path(source).name}"
    return other.name


def _negative_damping(excess: float, inertia: float, dt: float) -> str:
    """Why a compensated damping ``excess`` the plant lacks is dangerous, or "" if it is not.

    It is where ``excess · dt / inertia`` reaches :data:`DANGER_RATIO`.
    """
    ratio = excess * dt / inertia if inertia > 0 else math.inf
    if ratio < DANGER_RATIO:
        return ""
    return (
        f"the controller compensates {excess:.3g} N m s/rad the plant does not have: a "
        f"negative damping of (c_m - c_p) T / M_jj = {ratio:.3g} per period, which diverges "
        "within a few periods"
    )


def _relative(a: float, b: float) -> float:
    """|a − b| / max(|a|, |b|), 0 for two zeros, inf against an infinite one."""
    if a == b:
        return 0.0
    if not (math.isfinite(a) and math.isfinite(b)):
        return math.inf
    return abs(a - b) / max(abs(a), abs(b))


def _configurations(robot: Any, given: Any, seed: int) -> list[np.ndarray]:
    """The model's configurations to compare at (neutral and five random ones by default)."""
    model = robot.model
    if given is None:
        rng = np.random.default_rng(seed)
        return [pin.neutral(model)] + [robot.random_configuration(rng) for _ in range(5)]
    qs = [np.asarray(q, dtype=float) for q in np.atleast_2d(np.asarray(given, dtype=float))]
    for q in qs:
        if q.shape != (model.nq,):
            raise InvalidInputError(
                "configurations", f"expected configurations of {model.nq} numbers, got {q.shape}"
            )
    return qs


def _plant_configuration(
    m: pin.Model, p: pin.Model, q: np.ndarray, joint_map: dict[str, str]
) -> np.ndarray:
    """The plant's configuration with each shared joint at the model's value (others neutral)."""
    out = pin.neutral(p)
    for j in range(1, m.njoints):
        name = joint_map.get(m.names[j], m.names[j])
        if not p.existJointName(name):
            continue
        a, b = m.joints[j], p.joints[p.getJointId(name)]
        if a.nq == b.nq:
            out[b.idx_q : b.idx_q + b.nq] = q[a.idx_q : a.idx_q + a.nq]
    return out


def _dynamics_rows(
    m: pin.Model, p: pin.Model, shared: list[str], joint_map: dict[str, str], qs: list[np.ndarray]
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per shared joint, M's row and gravity's relative differences; their scales; M(qs[0]).

    The scales are the model's largest |M| entry of each row and its largest gravity torque
    (at least 1 N m); the last is the model's whole M at the first configuration.
    """
    dm, dp = m.createData(), p.createData()
    vm = [m.joints[m.getJointId(n)].idx_v for n in shared]
    vp = [p.joints[p.getJointId(joint_map.get(n, n))].idx_v for n in shared]
    k = len(shared)
    worst_m, worst_g = np.zeros(k), np.zeros(k)
    scale_m, scale_g = np.zeros(k), np.zeros(k)
    first = None
    for q in qs:
        qp = _plant_configuration(m, p, q, joint_map)
        Mm = pin.crba(m, dm, q)
        Mm = np.triu(Mm) + np.triu(Mm, 1).T
        if first is None:
            first = Mm
        Mp = pin.crba(p, dp, qp)
        Mp = np.triu(Mp) + np.triu(Mp, 1).T
        gm = pin.computeGeneralizedGravity(m, dm, q)[vm]
        gp = pin.computeGeneralizedGravity(p, dp, qp)[vp]
        rows_m, rows_p = Mm[np.ix_(vm, vm)], Mp[np.ix_(vp, vp)]
        worst_m = np.maximum(worst_m, np.abs(rows_p - rows_m).max(axis=1))
        scale_m = np.maximum(scale_m, np.abs(rows_m).max(axis=1))
        worst_g = np.maximum(worst_g, np.abs(gp - gm))
        scale_g = np.maximum(scale_g, np.abs(gm))
    inertia = worst_m / np.where(scale_m > 0, scale_m, 1.0)
    gravity = worst_g / np.maximum(scale_g, 1.0)
    return inertia, gravity, scale_m, np.maximum(scale_g, 1.0), first


def _per_joint(
    model: pin.Model, names: list[str], joint_map: dict[str, str] | None
) -> dict[str, np.ndarray]:
    """Damping, Coulomb friction, armature and effort limit of the named joints."""
    index = [model.joints[model.getJointId((joint_map or {}).get(n, n))].idx_v for n in names]
    limits = np.array(model.effortLimit, dtype=float)[index]
    return {
        "damping": np.array(model.damping, dtype=float)[index],
        "coulomb": np.array(model.friction, dtype=float)[index],
        "armature": np.array(model.armature, dtype=float)[index],
        "effort_limit": np.where(limits > 1e300, math.inf, limits),
    }

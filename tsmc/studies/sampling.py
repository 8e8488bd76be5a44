r"""The random draws of a study: its distributions, each name's own stream, the noise seeds.

The distributions of ``perturb`` (:data:`DISTRIBUTIONS`):

========================  ==========================================================
``("uniform", a, b)``     uniform on [a, b], a <= b
``("normal", m, s)``      normal of mean m and standard deviation s >= 0
``("normal+", m, s)``     its absolute value, \|N(m, s)\|: a non-negative draw
``("loguniform", a, b)``  log-uniform on [a, b], 0 < a <= b
``("choice", [v...])``    one of the values, equally likely
========================  ==========================================================

``"link_mass_scale"`` draws one factor per moving body (:func:`tsmc.plant.moving_bodies`),
each independently, into :attr:`tsmc.Scenario.link_mass_scale`.

The draws of sample ``i`` are a function of ``(seed, i)`` only (and of the name drawn), the
same for every law and grid point, and so is the noise seed of its runs.
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..exceptions import StudySpecError

__all__ = ["DISTRIBUTIONS", "draws", "sample_seed"]

DISTRIBUTIONS = ("uniform", "normal", "normal+", "loguniform", "choice")
"""The distributions a ``perturb`` entry may name."""


@dataclass(frozen=True)
class _Distribution:
    """A ``perturb`` entry: ``kind`` of :data:`DISTRIBUTIONS` and its parameters."""

    kind: str
    params: tuple[Any, ...]

    def draw(self, rng: np.random.Generator) -> Any:
        """One draw (a float, or one of the values of a choice)."""
        kind, p = self.kind, self.params
        if kind == "uniform":
            return float(rng.uniform(p[0], p[1]))
        if kind == "normal":
            return float(rng.normal(p[0], p[1]))
        if kind == "normal+":
            return float(abs(rng.normal(p[0], p[1])))
        if kind == "loguniform":
            return float(math.exp(rng.uniform(math.log(p[0]), math.log(p[1]))))
        values = p[0]
        return values[int(rng.integers(len(values)))]

    def to_json(self) -> list[Any]:
        """``[kind, *params]``, as a TOML spec writes it."""
        return [self.kind, *[list(x) if isinstance(x, tuple | list) else x for x in self.params]]


def _distribution(name: str, spec: Any) -> _Distribution:
    """The distribution of ``perturb[name]``, checked.

    Raises:
        StudySpecError: an unknown distribution, or parameters it does not take.
    """
    where = f"perturb.{name}"
    if not isinstance(spec, Sequence) or isinstance(spec, str) or not spec:
        raise StudySpecError(
            where,
            f"expected (distribution, parameters...), e.g. ('uniform', 0.8, 1.2); got {spec!r}",
        )
    kind, params = spec[0], tuple(spec[1:])
    if kind not in DISTRIBUTIONS:
        raise StudySpecError(
            where, f"unknown distribution {kind!r}; choose from {', '.join(DISTRIBUTIONS)}"
        )
    if kind == "choice":
        if len(params) != 1 or isinstance(params[0], str) or not isinstance(params[0], Sequence):
            raise StudySpecError(where, "choice takes one list of values: ('choice', [a, b, ...])")
        if not params[0]:
            raise StudySpecError(where, "choice needs at least one value")
        return _Distribution(kind, (tuple(params[0]),))
    if len(params) != 2:
        raise StudySpecError(where, f"{kind} takes two numbers, got {len(params)}")
    try:
        a, b = (float(x) for x in params)
    except (TypeError, ValueError):
        raise StudySpecError(where, f"{kind} takes two numbers, got {params!r}") from None
    if not (math.isfinite(a) and math.isfinite(b)):
        raise StudySpecError(where, f"{kind} takes finite numbers, got {params!r}")
    if kind in ("uniform", "loguniform") and a > b:
        raise StudySpecError(where, f"{kind}: low {a:g} > high {b:g}")
    if kind == "loguniform" and a <= 0:
        raise StudySpecError(where, f"loguniform needs 0 < low, got {a:g}")
    if kind in ("normal", "normal+") and b < 0:
        raise StudySpecError(where, f"{kind}: the standard deviation {b:g} is < 0")
    return _Distribution(kind, (a, b))


def sample_seed(seed: int, sample: int) -> int:
    """The noise seed (``Scenario.seed``) of the runs of ``sample``: from (seed, sample) only."""
    return int(np.random.SeedSequence(seed, spawn_key=(sample,)).generate_state(1)[0])


def _stream(seed: int, sample: int, *names: str) -> np.random.Generator:
    """The random stream of one drawn name (and body) of one sample: its own, whatever else."""
    keys = tuple(zlib.crc32(n.encode()) for n in names)
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(sample, *keys)))


def draws(
    perturb: Mapping[str, Any], seed: int, sample: int, bodies: Sequence[str] = ()
) -> dict[str, Any]:
    """The values drawn for ``sample``: ``{name: value}``, ``link_mass_scale`` as a dict.

    A function of ``(seed, sample)`` and of each name alone: adding a name to ``perturb``
    leaves the others' draws as they were; each body's factor has its own stream.

    Args:
        perturb: ``{name: (distribution, parameters...)}`` (see the module's table).
        seed: the study's seed.
        sample: the sample's index.
        bodies: the robot's moving bodies, for ``link_mass_scale``.
    """
    values: dict[str, Any] = {}
    for name, spec in perturb.items():
        dist = spec if isinstance(spec, _Distribution) else _distribution(name, spec)
        if name == "link_mass_scale":
            values[name] = {b: dist.draw(_stream(seed, sample, name, b)) for b in bodies}
        else:
            values[name] = dist.draw(_stream(seed, sample, name))
    return values

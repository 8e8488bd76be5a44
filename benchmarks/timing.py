"""Side-by-side timing: interleave two callables and report the ratio of their costs."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass


@dataclass(frozen=True)
class Ratio:
    """Median and quartiles of per-repetition ratios, with the two median costs.

    Attributes:
        median: median of cost(a) / cost(b) over repetitions.
        q1: first quartile of the ratios.
        q3: third quartile of the ratios.
        a_us: median cost of one call of a [µs].
        b_us: median cost of one call of b [µs].
    """

    median: float
    q1: float
    q3: float
    a_us: float
    b_us: float

    def cell(self) -> str:
        """``median [q1–q3]`` for a table."""
        return f"{self.median:.2f} [{self.q1:.2f}–{self.q3:.2f}]"


def per_call(fn: Callable[[], object], number: int) -> float:
    """Seconds per call of ``fn`` over ``number`` calls."""
    start = time.perf_counter()
    for _ in range(number):
        fn()
    return (time.perf_counter() - start) / number


def ratio(a: Callable[[], object], b: Callable[[], object], number: int, repeat: int) -> Ratio:
    """Cost of ``a`` over cost of ``b``, interleaved ``repeat`` times, ``number`` calls each."""
    per_call(a, number)  # warm up both
    per_call(b, number)
    ratios, costs_a, costs_b = [], [], []
    for _ in range(repeat):
        ta = per_call(a, number)
        tb = per_call(b, number)
        ratios.append(ta / tb)
        costs_a.append(ta)
        costs_b.append(tb)
    quartiles = statistics.quantiles(ratios, n=4) if len(ratios) > 1 else [ratios[0]] * 3
    return Ratio(
        statistics.median(ratios),
        quartiles[0],
        quartiles[2],
        statistics.median(costs_a) * 1e6,
        statistics.median(costs_b) * 1e6,
    )

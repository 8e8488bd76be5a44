"""What the scripts that generate docs/ share: table cells, and their runs on every core."""

from __future__ import annotations

import math
import multiprocessing
from collections.abc import Callable, Sequence
from typing import Any


def g(value: float | None, digits: int = 2) -> str:
    """A number for a table cell (— for none or not finite)."""
    return "—" if value is None or not math.isfinite(value) else f"{value:.{digits}g}"


def cell(r: dict) -> str:
    """A run's ``max|e| / HF``, or how it ended (``status``, ``t_end``, ``max_e``, ``hf``)."""
    if r["status"] != "ok":
        return f"diverged at {r['t_end']:.3g} s"
    return f"{g(r['max_e'])} / {g(r['hf'])}"


def run_all(run: Callable[[Any], Any], jobs: Sequence[Any], workers: int) -> list[Any]:
    """``run`` of every job, in forked processes when there are several cores."""
    if workers < 2 or "fork" not in multiprocessing.get_all_start_methods():
        return [run(job) for job in jobs]
    with multiprocessing.get_context("fork").Pool(workers) as pool:
        return pool.map(run, jobs, chunksize=1)

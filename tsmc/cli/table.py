"""The tables the command prints.

``tsmc run``'s: one line per law, its verdict and measures, then why not; and
:func:`aligned`, the text layout of ``tsmc sweep``'s and ``tsmc tune``'s.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Mapping

import numpy as np

from ..simulation.loop import SimulationResult
from ..simulation.metrics import CHATTERING_HF, HF_CUTOFF, worst


def _controller_label(options: Mapping[str, object]) -> str:
    """The given controller options for the table's title: ``implicit + TDE (tau 5 ms)``."""
    parts = []
    if "discretization" in options:
        parts.append(options["discretization"])
    if "estimator" in options:
        estimator = options["estimator"]
        parts.append({None: "no estimator", "tde": "TDE"}.get(estimator, str(estimator).upper()))
    eso = []
    if options.get("eso_order") is not None:
        eso.append(f"order {options['eso_order']}")
    if options.get("eso_bandwidth") is not None:
        eso.append(f"{options['eso_bandwidth']:g} rad/s")
    if eso:
        if parts and parts[-1] == "ESO":
            parts.pop()
        parts.append(f"ESO ({', '.join(eso)})")
    if options.get("velocity_filter") is not None:
        parts.append(f"{options['velocity_filter']} differentiator")
    if options.get("tde_tau") is not None:  # (None: the controller's choice per delay)
        tau = f"tau {options['tde_tau'] * 1e3:g} ms"
        if parts and parts[-1] == "TDE":
            parts[-1] = f"TDE ({tau})"
        else:
            parts.append(tau)
    if options.get("delay"):
        parts.append(f"delay {options['delay']}")
    if options.get("rate_limit") is not None:
        parts.append(_rate_label(options["rate_limit"]))
    if options.get("saturate"):
        parts.append("saturated")
    return " + ".join(parts)


def _rate_label(rate: object) -> str:
    """The controller's rate limit for the title: ``rate limit 1000/s`` (u's units per second)."""
    with contextlib.suppress(TypeError, ValueError):
        values = {float(x) for x in np.ravel(np.asarray(rate, dtype=float))}
        finite = sorted(x for x in values if math.isfinite(x))
        if len(finite) == 1:
            return f"rate limit {finite[0]:g}/s"
    return "rate limited"


def _cell(value: object, width: int, spec: str = ".3g") -> str:
    """A number of the table, right-aligned in ``width``; ``-`` for none or not finite."""
    with contextlib.suppress(TypeError, ValueError):
        if value is not None and math.isfinite(float(value)):
            return f"{float(value):{width}{spec}}"
    return f"{'-':>{width}s}"


def _row(law: str, r: SimulationResult, width: int) -> str:
    """One law's line: its verdict (in ``width`` characters) and measures over the window."""
    dhat = r.final_dhat()
    return (
        f"{law:18s} {r.verdict_label():{width}s} {_cell(worst(r.max_error()), 9)} "
        f"{_cell(worst(r.rms_error()), 9)} {_cell(r.settle_time(), 7)} "
        f"{_cell(r.hf_fraction_worst(), 7, '.2g')} "
        f"{_cell(worst(r.tv_per_s()), 9)} {_cell(worst(r.max_abs_u()), 9)} "
        f"{_cell(worst(r.limit_ratio()), 7, '.2g')} {_cell(worst(r.rate_ratio()), 8, '.2g')} "
        f"{_cell(None if dhat is None else worst(dhat), 9)}"
    )


def print_table(
    name: str,
    rate: float,
    window: float,
    results: Mapping[str, SimulationResult],
    options: Mapping[str, object] | None = None,
) -> None:
    """Print the table of a run of scenario ``name``, then why each law does not track.

    Args:
        name: The scenario's name.
        rate: The control rate [Hz].
        window: The start of the metric window [s].
        results: Each law's run.
        options: The controller options given on the command line (for the title).
    """
    label = _controller_label(options or {})
    title = f"{name} at {rate:g} Hz" + (f", {label}" if label else "")
    engine = next(iter(results.values())).plant if results else "pinocchio"
    if engine != "pinocchio":  # (the default plant goes unsaid, as the default options do)
        title += f", plant {engine}"
    first = next(iter(results.values()), None)
    task = first.task if first is not None else None
    worst = (
        f"worst coordinate of {task['frame']}'s {task['kind']}: m for x, y, z, rad for rx, ry, rz"
        if task
        else "worst joint"
    )
    print(f"\n{title}; metrics over t >= {window:g} s ({worst})")
    width = max([12, *(len(r.verdict_label()) for r in results.values())])
    header = (
        f"{'law':18s} {'verdict':{width}s} {'max|e|':>9s} {'RMS e':>9s} {'settle':>7s} "
        f"{'HF':>7s} {'TV [u/s]':>9s} {'max|u|':>9s} {'u/limit':>7s} {'du/limit':>8s} "
        f"{'final D^':>9s}"
    )
    print(header)
    print("-" * len(header))
    for law, r in results.items():
        print(_row(law, r, width))
    if first is not None:
        print(
            f"verdict: tracking if max|e| <= {first.tracking_tol:g} over the window; "
            f"chattering if HF > {CHATTERING_HF:g} (HF: the share of u's energy above "
            f"{HF_CUTOFF:g} Hz); over limit if the peak commanded |u| exceeds the rated effort "
            "limit (u/limit; -: none rated); over rate limit if the largest commanded "
            "|u_k - u_k-1|/T exceeds the drives' rate limit (du/limit; -: none)"
            + (f"; the drives delay u by {first.delay} period(s)" if first.delay else "")
        )
    for law, r in results.items():
        if not r.ok:  # where and why, not only in metrics.json
            print(f"{law}: {r.message}")
        elif r.verdict_label() != "tracking":
            print(f"{law}: {r.verdict_text()}")


def aligned(header: list[str], rows: list[list[str]], right: bool = False) -> list[str]:
    """A text table's lines: the header, a dash under each column, the rows, padded to fit.

    Cells left-aligned, or right-aligned (``right``: columns of numbers).
    """
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]

    def line(cells: list[str]) -> str:
        padded = (c.rjust(w) if right else c.ljust(w) for c, w in zip(cells, widths, strict=True))
        return "  ".join(padded)

    return [line(header), "  ".join("-" * w for w in widths), *(line(r) for r in rows)]

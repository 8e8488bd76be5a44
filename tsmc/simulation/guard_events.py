"""After a run: the warning that the barrier let |s| reach ε after its switch, and why.

A barrier law's guard events (:attr:`SimulationResult.guard_events`) mean the scenario broke
the barrier's sampled-data condition; :func:`warn_guard_events` says which and what to change.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..exceptions import TsmcWarning, warn

if TYPE_CHECKING:
    from ..control.controller import TSMCController
    from .result import SimulationResult

__all__ = ["warn_guard_events"]


def warn_guard_events(controller: TSMCController, result: SimulationResult, dt: float) -> None:
    """Warn when the barrier let |s| reach ε after its switch: the scenario broke it.

    Sampled, the barrier holds only ε > T(1 + |d|)²/2 (explicit) or T|d| below about
    √(εT) − T/2 (implicit, see docs/discretization.md); the controller alone cannot know d.
    """
    events, barrier = result.guard_events, controller.law.barrier
    if events is None or barrier is None or not np.any(events > 0):
        return
    n = controller.n_outputs
    hit = np.flatnonzero(events > 0)
    where = ", ".join(f"{int(events[i])} on {result.output_names[i]}" for i in hit)
    eps = np.broadcast_to(np.asarray(barrier.eps, dtype=float), (n,))[hit]
    if controller.discretization == "explicit":
        limit = barrier.stable_disturbance(dt, n)[hit]
        why = (
            f"sampled at dt = {dt:g} s the barrier (eps = {_numbers(eps)}) holds only "
            f"|d| < sqrt(2 eps/dt) - 1 = {_numbers(limit)} rad/s^2 (eps > dt (1 + |d|)^2 / 2, "
            "see tsmc.control.pieces.barrier)"
        )
        fix = "raise eps or the rate, or use discretization='implicit' with estimator='tde'"
    else:
        margin = np.sqrt(eps * dt) - dt / 2
        why = (
            f"the implicit barrier keeps the nominal next s only {_numbers(margin)} rad/s inside "
            "eps, and dt |d| above that pushes s out"
        )
        fix = "raise eps or the rate" + (
            ""
            if controller.estimator is not None
            else ", or add an estimator of d (estimator='tde', or 'eso' on noisy sensors)"
        )
    if controller.saturate:
        why += "; clipping at the effort limits (saturate=True) also lets |s| pass eps"
    warn(
        f"{controller.law_name}: |s| reached eps after the barrier's switch (guard events: "
        f"{where}); {why}: {fix}",
        TsmcWarning,
    )


def _numbers(values: np.ndarray) -> str:
    """One number if all equal, else a list, 3 significant digits."""
    unique = sorted(set(float(f"{v:.3g}") for v in values))
    return f"{unique[0]:g}" if len(unique) == 1 else "[" + ", ".join(f"{v:g}" for v in unique) + "]"

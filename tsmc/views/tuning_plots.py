"""The figures of a tuning (issue 28): its history, its Pareto front, the gains' importance.

* ``history``: every trial's first objective (log scale), feasible trials as dots and the
  others as crosses, and the best feasible value so far as a step line;
* ``pareto``: the first two objectives of every trial, the feasible front joined (a tuning of
  two objectives or more);
* ``importance``: how much each gain explains of where the first objective is low (Optuna's
  PED-ANOVA over the finished trials, Watanabe et al., IJCAI 2023: no scikit-learn; the lists'
  combination as one bar).
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..exceptions import StudySpecError

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ..studies.tuning import Tuning

__all__ = ["PLOTS", "plot_history", "plot_importance", "plot_pareto", "write_figures"]


def plot_history(tuning: Tuning) -> Figure:
    """The first objective of every trial and the best feasible so far."""
    from matplotlib.figure import Figure

    trials, name = tuning.trials, tuning.objectives[0]
    fig = Figure(figsize=(8, 4.2), layout="constrained")
    ax = fig.subplots()
    if len(trials):
        x, y = trials["trial"].to_numpy(), trials[name].to_numpy(dtype=float)
        ok = trials["feasible"].to_numpy(dtype=bool)
        shown = np.where(np.isfinite(y), y, np.nan)
        ax.semilogy(x[ok], shown[ok], "o", color="tab:blue", markersize=4, label="feasible")
        if (~ok).any():
            ax.semilogy(x[~ok], shown[~ok], "x", color="tab:red", markersize=5,
                        label="breaks a constraint")  # fmt: skip
        best = np.fmin.accumulate(np.where(ok & np.isfinite(y), y, np.inf))
        ax.step(x, np.where(np.isfinite(best), best, np.nan), where="post", color="black",
                linewidth=1.2, label="best so far")  # fmt: skip
        ax.legend(fontsize=8)
    ax.set_xlabel("trial")
    ax.set_ylabel(name)
    ax.set_title(f"{tuning.law}: {len(trials)} trials", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    return fig


def plot_pareto(tuning: Tuning) -> Figure:
    """The first two objectives of every trial, the feasible Pareto front joined.

    Raises:
        StudySpecError: (``kind``) a tuning of one objective.
    """
    from matplotlib.figure import Figure

    if len(tuning.objectives) < 2:
        raise StudySpecError("kind", "a Pareto front needs two objectives (objective=[a, b])")
    a, b = tuning.objectives[:2]
    trials, front = tuning.trials, tuning.pareto
    fig = Figure(figsize=(6.5, 5), layout="constrained")
    ax = fig.subplots()
    if len(trials):
        ok = trials["feasible"].to_numpy(dtype=bool)
        ax.loglog(trials[a][ok], trials[b][ok], "o", color="0.6", markersize=4, label="feasible")
        if (~ok).any():
            ax.loglog(trials[a][~ok], trials[b][~ok], "x", color="tab:red", markersize=5,
                      label="breaks a constraint")  # fmt: skip
    if len(front):
        ax.loglog(front[a], front[b], "o-", color="tab:blue", markersize=5, label="front")
    ax.set_xlabel(a)
    ax.set_ylabel(b)
    ax.set_title(f"{tuning.law}: the Pareto front", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def plot_importance(tuning: Tuning) -> Figure:
    """Optuna's PED-ANOVA importance of each gain for the first objective."""
    import optuna
    from matplotlib.figure import Figure

    importances: dict[str, float] = {}
    finished = tuning.study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))
    if len(finished) >= 2:
        with warnings.catch_warnings():  # (it says low targets are what it explains: yes)
            warnings.simplefilter("ignore")
            importances = optuna.importance.get_param_importances(
                tuning.study,
                evaluator=optuna.importance.PedAnovaImportanceEvaluator(),
                target=lambda t: _finite(t.values[0]),
            )
    labels = {"choice": ", ".join(_listed(tuning)) or "choice"}
    fig = Figure(figsize=(6.5, 0.5 + 0.45 * max(len(importances), 1)), layout="constrained")
    ax = fig.subplots()
    names = list(importances)[::-1]
    ax.barh([labels.get(n, n) for n in names], [importances[n] for n in names], color="tab:blue")
    ax.set_xlabel(f"importance for a low {tuning.objectives[0]} (PED-ANOVA)")
    ax.set_title(f"{tuning.law}: what the gains explain", fontsize=9)
    return fig


def _finite(value: float) -> float:
    """A failed trial's inf as a large number the evaluator can rank."""
    return float(value) if np.isfinite(value) else 1e300


def _listed(tuning: Tuning) -> list[str]:
    """The gains the lists gave (those held in the one choice parameter)."""
    gains = [c for c in tuning.trials.columns if c not in ("trial", "feasible", "seconds")]
    ranged = {d for t in tuning.study.get_trials(deepcopy=False) for d in t.params}
    return [g for g in gains if g not in ranged and g not in tuning.objectives]


PLOTS: dict[str, Any] = {
    "history": plot_history,
    "pareto": plot_pareto,
    "importance": plot_importance,
}
"""The kinds :meth:`tsmc.Tuning.plot` draws."""


def write_figures(tuning: Tuning, directory: Path) -> list[Path]:
    """``history.png``, ``importance.png`` and (two objectives) ``pareto.png`` in ``directory``."""
    directory.mkdir(parents=True, exist_ok=True)
    kinds = ["history", "importance"] + (["pareto"] if len(tuning.objectives) > 1 else [])
    written = []
    for kind in kinds:
        path = directory / f"{kind}.png"
        PLOTS[kind](tuning).savefig(path, dpi=110)
        written.append(path)
    return written

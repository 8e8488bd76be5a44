"""Every figure of a study at once: the scatter, the box plots and the heatmaps, as PNG files.

Each figure has its module (:mod:`.scatter`, :mod:`.boxplot`, :mod:`.heatmap`); each law has
the colour ``tsmc run`` gives it, and a run that failed (``status`` not ``"ok"``) is drawn or
counted in red.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..exceptions import InvalidInputError
from .boxplot import study_boxplot
from .heatmap import _heatmap_cells, study_heatmap
from .runs_table import _grid_axes, _numeric, _runs_frame, _study_laws
from .scatter import study_scatter

if TYPE_CHECKING:
    from pandas import DataFrame

__all__ = ["study_figures"]


def _file_name(name: str) -> str:
    """``name`` as part of a file name: runs of other characters as ``_`` (``law`` if empty)."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name).strip("._") or "law"


def _heatmap_figures(frame: DataFrame, axes: Sequence[str], directory: Path) -> list[Path]:
    """``study_heatmap_<law>.png`` per law over the first two grid axes, on one colour scale."""
    laws = _study_laws(frame)
    values = _numeric(frame, "max_error", "runs")
    _, _, cells = _heatmap_cells(frame, values, axes[0], axes[1], "median", laws)
    every = np.concatenate([stat.ravel() for stat, _, _ in cells.values()])
    every = every[np.isfinite(every)]
    vmin, vmax = (float(every.min()), float(every.max())) if every.size else (None, None)
    paths = []
    for law in laws:
        paths.append(directory / f"study_heatmap_{_file_name(law)}.png")
        study_heatmap(
            frame, "max_error", axes[0], axes[1], law=law, path=paths[-1], vmin=vmin, vmax=vmax
        )
    return paths


def study_figures(runs: Any, directory: str | Path) -> list[Path]:
    """Write the figures that make sense for a study as PNG files; return their paths.

    Always ``study_scatter.png`` (:func:`study_scatter`: max |e| against HF fraction, or
    total variation if the table has no HF fraction); a box plot of max |e| per law
    (:func:`study_boxplot`), ``study_boxplot.png`` for a study without a grid axis of two
    values or more, else ``study_boxplot_<axis>.png`` grouped by each such axis; and, if
    the study has two such axes or more, ``study_heatmap_<law>.png`` per law over the first
    two (:func:`study_heatmap`, on one colour scale for every law).

    Args:
        runs: The study's table, one row per run (``Study.runs``, a pandas DataFrame, or a
            study itself).
        directory: Where to write them (made if missing).

    Returns:
        The paths written, in the order above.

    Raises:
        InvalidInputError: ``runs`` is empty or not a table, or lacks the ``max_error``
            column or both of ``hf_fraction`` and ``tv_per_s``.
        MissingExtraError: pandas is not installed.
    """
    frame = _runs_frame(runs)
    if "max_error" not in frame.columns:
        raise InvalidInputError("runs", "the table has no 'max_error' column")
    smoothness = next((c for c in ("hf_fraction", "tv_per_s") if c in frame.columns), None)
    if smoothness is None:
        raise InvalidInputError("runs", "the table has neither 'hf_fraction' nor 'tv_per_s'")
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    paths = [directory / "study_scatter.png"]
    study_scatter(frame, smoothness, "max_error", path=paths[0])
    axes = _grid_axes(frame)
    if axes:
        for axis in axes:
            paths.append(directory / f"study_boxplot_{_file_name(axis)}.png")
            study_boxplot(frame, "max_error", by=axis, path=paths[-1])
    else:
        paths.append(directory / "study_boxplot.png")
        study_boxplot(frame, "max_error", path=paths[-1])
    if len(axes) >= 2:
        paths += _heatmap_figures(frame, axes, directory)
    return paths

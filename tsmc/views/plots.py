"""Figures of closed-loop runs, with matplotlib (object API: no pyplot, no display needed).

The paper's figures of one run (:mod:`tsmc.views.run_plots`): joint tracking with the
reference dashed (Figs. 3 and 8) and each joint's |e| on a log scale against the tracking
tolerance, sliding variables (Figs. 4 and 9, on a symmetric log scale, with the barrier's ±ε),
control inputs (Figs. 5 and 10, with the rated effort limits and the applied torque where the
plant clipped it; beside them, u zoomed on the metric window and its spectrum with the 50 Hz
cutoff of the HF fraction) and adaptive gains (Figs. 6 and 11, for laws that adapt); two
comparisons of several laws on one scenario (:mod:`tsmc.views.comparison`): accuracy against
smoothness, one point per law, and every law's |e| over time; and the figures of a study: a
scatter of its runs (:mod:`tsmc.views.scatter`), box plots (:mod:`tsmc.views.boxplot`),
heatmaps (:mod:`tsmc.views.heatmap`), all at once (:mod:`tsmc.views.study_plots`).

Every axis carries its unit (an output in [rad] or, prismatic, [m]; an input in [N m], [N] or
the scenario's unit), every time axis marks the start of the metric window, and every title
the run's verdict (:attr:`tsmc.SimulationResult.verdict`). This module gathers the public
names of those modules, as ``tsmc.plots`` (its path before the modules moved) too.
"""

from __future__ import annotations

from .boxplot import study_boxplot
from .comparison import plot_comparison, plot_errors, save_comparison
from .heatmap import study_heatmap
from .run_plots import plot_adaptation, plot_control, plot_sliding, plot_tracking, save_figures
from .scatter import study_scatter
from .study_plots import study_figures
from .style import HF_FLOOR
from .style import _law_styles as _law_styles  # (tests/test_study_plots.py reads it here)

__all__ = [
    "HF_FLOOR",
    "plot_adaptation",
    "plot_comparison",
    "plot_control",
    "plot_errors",
    "plot_sliding",
    "plot_tracking",
    "save_comparison",
    "save_figures",
    "study_boxplot",
    "study_figures",
    "study_heatmap",
    "study_scatter",
]

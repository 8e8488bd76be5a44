"""Views: matplotlib figures and the meshcat replay.

Figures (``tsmc.views.plots`` gathers their public names, also as ``tsmc.plots``): what they
share (:mod:`.style`), one run's (:mod:`.run_plots`), several laws' (:mod:`.comparison`, its
labels placed by :mod:`.labels`), a study's (:mod:`.scatter`, :mod:`.boxplot`, :mod:`.heatmap`,
all at once :mod:`.study_plots`, reading the table of runs with :mod:`.runs_table`).

The replay (``tsmc.views.snapshot``, also ``tsmc.snapshot``): its meshcat scene
(:mod:`.scene`, meshes by :mod:`.stl`) and its HTML page (:mod:`.replay_page`).

Nothing is imported here: ``import tsmc.snapshot`` stays free of matplotlib.
"""

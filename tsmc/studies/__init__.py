"""Studies: grids of gains and options, random draws, executors, the Parquet store.

One concept a module: :mod:`~tsmc.studies.spec` (the arguments of a study checked, its
canonical spec), :mod:`~tsmc.studies.specfile` (a TOML study file), :mod:`~tsmc.studies.sampling`
(the random draws), :mod:`~tsmc.studies.plan` (the runs to make), :mod:`~tsmc.studies.table`
(a run's row and the table's columns), :mod:`~tsmc.studies.executors` (serial, forked processes,
dask), :mod:`~tsmc.studies.store` (the ``out=`` directory), :mod:`~tsmc.studies.fingerprints`
(a scenario's digest), :mod:`~tsmc.studies.study` (the :class:`Study` and its summaries),
:mod:`~tsmc.studies.pipeline` (:func:`sweep`), :mod:`~tsmc.studies.pool` (the fork pool) and
:mod:`~tsmc.studies.tuning` (:func:`tune`: gains found by Optuna, every trial a small study).
"""

from .fingerprints import fingerprint
from .pipeline import sweep
from .sampling import DISTRIBUTIONS, draws, sample_seed
from .spec import EXECUTORS
from .specfile import load_spec
from .study import Study
from .table import METRICS
from .tuning import Tuning, tune

__all__ = [
    "DISTRIBUTIONS",
    "EXECUTORS",
    "METRICS",
    "Study",
    "Tuning",
    "draws",
    "fingerprint",
    "load_spec",
    "sample_seed",
    "sweep",
    "tune",
]

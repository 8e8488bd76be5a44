"""The sweep pipeline: a study's arguments checked, its runs planned, made, kept and consolidated.

:func:`sweep` runs the full product of a grid (gains, controller options, scenario fields)
for every law, ``samples`` times per grid point with model mismatch and noise drawn at random
(:mod:`~tsmc.studies.sampling`), on this process, forked local processes or a dask cluster
(:mod:`~tsmc.studies.executors`), and returns a :class:`~tsmc.studies.study.Study`: one row per
run (:attr:`Study.runs`) and its statistics (:meth:`Study.summary`).

Reproducible and paired: the draws of sample ``i`` are a function of ``(seed, i)`` only (and
of the name drawn), the same for every law and grid point, and so is the noise seed of its
runs; the table is the same, to the bit, whatever the executor, the number of workers or the
order in which runs finish. With ``out=``, finished rows are written as they come
(:mod:`~tsmc.studies.store`) and the same call again resumes where the last one stopped. Each
run is its own task on every executor, so a Ctrl-C, a killed worker or a crashed run loses no
run already finished; a run that kills the process running it (again, when made alone) is a
row of ``status="crashed"``, and the study goes on. One sweep at a time writes to a directory
(a lock, ``out/.lock``).

Needs the ``sweep`` extra (pandas, pyarrow for ``out=``, dask for the dask executors).
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from ..control.laws import Law
from ..exceptions import StudyError
from ..simulation.loop import Scenario
from .executors import Row, _Executor, _executor
from .plan import _check_controllers, _plan, _Run
from .spec import _checked, _spec
from .store import _Directory
from .study import Study, _require
from .table import _JOINTS, _column_units, _normalize

__all__ = ["sweep"]


def sweep(
    scenario: str | Scenario,
    laws: str | Law | Sequence[str | Law],
    *,
    grid: Mapping[str, Sequence[Any]] | None = None,
    samples: int = 1,
    perturb: Mapping[str, Any] | None = None,
    seed: int = 0,
    executor: Any = "processes",
    workers: int | None = None,
    out: str | Path | None = None,
    duration: float | None = None,
    keep: str | None = None,
    progress: Callable[[int, int, int], None] | None = None,
) -> Study:
    """Run every law at every grid point, ``samples`` times with drawn perturbations.

    Args:
        scenario: a :class:`tsmc.Scenario` or the name of a registered one.
        laws: a law name or :class:`tsmc.Law`, or a list of them.
        grid: ``{name: [values]}``, run as a full product (in the order given) for every law.
            A name is a gain of the laws (applied to those that have it; the others' rows
            say so in ``not_applied``), a controller option (:func:`controller_option_names`)
            or a scenario field (``control_rate``, ``mass_scale``, ``noise_dq``,
            ``duration``, ``payload.mass``, ...).
        samples: runs per law and grid point, each with its own draws and noise seed.
        perturb: ``{name: (distribution, parameters...)}`` (:mod:`~tsmc.studies.sampling`), the same
            names as the grid's (never one in both) and ``link_mass_scale`` (one draw per
            moving body).
        seed: the study's seed: the draws and the noise seed of sample ``i`` come from
            ``(seed, i)`` alone, the same for every law and grid point.
        executor: ``"serial"`` (here), ``"processes"`` (forked local processes, one or more),
            ``"dask"`` (a local ``dask.distributed.LocalCluster``, closed afterwards), a
            scheduler's address (``tcp://host:8786``; also ``tls``, ``inproc``, ``ws``, ``wss``,
            ``ucx``), reached before ``out`` is written, or a ``dask.distributed.Client`` (left
            open).
        workers: processes (``"processes"``, ``"dask"``); None: one per core.
        out: a directory for the runs (Parquet part files as they finish, then
            ``runs.parquet``, ``summary.csv`` and ``spec.json``); the same call again
            resumes: the runs found there are not made again. None: in memory only.
        duration: the simulated time of every run [s]; None: the scenario's.
        keep: ``"npz"`` to keep every run's time series as ``out/series/<run key>.npz``
            (needs ``out``); None: measures only.
        progress: called as ``progress(done, total, failures)`` when runs finish (``done``
            counts the runs resumed from ``out``; failures are runs not ``ok``).

    Returns:
        The study (from ``out``'s consolidated file if given).

    Raises:
        StudySpecError: an unknown or doubly varied name, an empty grid list, a bad
            distribution, a value that cannot run (``payload.position`` not [x, y, z], an
            unknown ``estimator`` or ``discretization``), ``samples < 1``, a scenario dask
            cannot receive, a scheduler that cannot be reached (``field="executor"``), a
            scenario that cannot be fingerprinted given ``out``, or a spec that differs from
            the study already in ``out``.
        StudyDirectoryError: ``out`` holds something that is not a study, or another sweep
            is writing to it.
        StudyError: the dask cluster lost the study, a part file could not be written, or
            ``out`` holds other runs than the study's (finished runs are kept).
        MissingExtraError: pandas, pyarrow or dask is not installed (``pin-tsmc[sweep]``).
    """
    _require(parquet=out is not None)
    args = _checked(
        scenario, laws, grid, samples, perturb, seed, executor, workers, out, duration, keep
    )
    spec = _spec(args)
    runs = _plan(
        args.scenario,
        args.laws,
        args.grid,
        args.perturb,
        args.samples,
        args.seed,
        args.duration,
        args.keep is not None,
    )
    _check_controllers(runs, args.scenario, args.grid, args.perturb)  # before anything runs
    directory = None if args.out is None else _Directory(args.out, spec)  # checked, not made yet
    with contextlib.ExitStack() as stack:
        # Everything that can fail before a run is made fails before out= is written: the
        # scenario pickled for dask, the cluster reached.
        execute = _executor(args, stack)
        if directory is not None:
            directory.open()  # made if new, and locked until the study ends
            stack.callback(directory.close)
        sink = _Sink(directory, len(runs), progress)
        _make(execute, sink.resume(runs), sink)
        return _consolidated(sink, spec, runs, args.law_names)


class _Sink:
    """Where a study's rows go as its runs finish (its directory, or memory), and its progress.

    Attributes:
        directory: the study's directory, or None: the rows are kept in :attr:`rows`.
        rows: the rows of a study without a directory.
        count: the runs done (those resumed from the directory too), of ``total``.
        failures: the runs done that are not ``ok``.
        units: the units of the measure columns of the rows kept (the directory's too).
    """

    def __init__(
        self,
        directory: _Directory | None,
        total: int,
        progress: Callable[[int, int, int], None] | None,
    ) -> None:
        self.directory = directory
        self.rows: list[dict[str, Any]] = []  # (with out=, the directory holds them)
        self.total = total
        self.count = 0
        self.failures = 0
        self.units: dict[str, str] = {} if directory is None else directory.units
        self._joints: set[Any] = set()
        self._progress = progress

    def resume(self, runs: list[_Run]) -> list[_Run]:
        """The runs still to make: those the directory holds already are not made again."""
        done = None if self.directory is None else self.directory.done()
        if done is not None:
            finished = set(zip(done["law"], done["point"], done["sample"], strict=True))
            runs = [run for run in runs if run.key not in finished]
            self.failures = int((done["status"] != "ok").sum())
        self.count = self.total - len(runs)
        self._report()
        return runs

    def keep(self, made: list[Row]) -> None:
        """Keep rows (and the time series of kept runs, in the directory), their units apart."""
        for row, result in made:
            joints = row.pop(_JOINTS, None)  # (not a column: what the units are made of)
            if joints is not None and joints not in self._joints:
                self._joints.add(joints)
                self.units.update(_column_units(joints))
            if self.directory is not None and result is not None:
                self.directory.series((row["law"], row["point"], row["sample"]), result)
        if self.directory is not None:
            self.directory.add([row for row, _ in made])
        else:
            self.rows.extend(row for row, _ in made)

    def finished(self, row: dict[str, Any]) -> None:
        """Count a run that finished (its row kept), and report the progress."""
        self.failures += row["status"] != "ok"
        self.count += 1
        self._report()

    def flush(self) -> None:
        """Write the rows the directory buffers (nothing finished is lost)."""
        if self.directory is not None:
            self.directory.flush()

    def _report(self) -> None:
        if self._progress is not None:
            self._progress(self.count, self.total, self.failures)


def _make(execute: _Executor, runs: list[_Run], sink: _Sink) -> None:
    """Make the runs, each row kept as its run finishes, however the study ends."""
    late: list[Row] = []  # rows a stopped executor hands over after the fact
    made = execute(runs, late)
    try:
        with contextlib.closing(made):
            for row, result in made:  # each run as it finishes
                sink.keep([(row, result)])
                sink.finished(row)
    finally:
        if late:
            sink.keep(late)
        sink.flush()  # whatever happened: nothing finished is lost


def _consolidated(sink: _Sink, spec: dict[str, Any], runs: list[_Run], laws: list[str]) -> Study:
    """The study of every run, in canonical order; with a directory, consolidated and summarised.

    The measure columns' ``units`` join the settings' in the table's ``attrs["units"]`` (and
    so in ``runs.parquet``'s).

    Raises:
        StudyError: the directory holds other runs than the study's (nothing is removed).
    """
    import pandas as pd

    directory = sink.directory
    if directory is None:
        rows = sink.rows
        table = _normalize(pd.DataFrame(rows), laws) if rows else pd.DataFrame()
        table.attrs["units"] = {c: u for c, u in sink.units.items() if c in table.columns}
        return Study(table, spec, None)
    study = Study.load(directory.path)  # (with the units its part files and runs.parquet give)
    present = {c: u for c, u in sink.units.items() if c in study.runs.columns}
    study.runs.attrs["units"] = {**study.runs.attrs.get("units", {}), **present}
    expected, total = {run.key for run in runs}, len(runs)
    keys = list(zip(study.runs["law"], study.runs["point"], study.runs["sample"], strict=True))
    if len(keys) != total or set(keys) != expected:
        missing, extra = expected - set(keys), set(keys) - expected
        raise StudyError(
            f"{directory.path}: {len(keys)} distinct runs after the study, {total} expected "
            f"({len(missing)} missing, e.g. {sorted(missing)[:3]}; {len(extra)} not of this "
            "study): not consolidated; the part files are kept"
        )
    directory.finish(study.runs, study.summary())  # runs.parquet holds study.runs now
    return study

r"""Gain tuning: robust gains found by Optuna, every trial a small study (issue 28).

:func:`tune` asks Optuna for gains, runs each set as a study of ``samples`` paired draws
(:func:`tsmc.sweep`: the same draws for every trial, so that trials compare on the same
mismatch), scores it by a statistic of the study's table, and keeps Optuna's journal and each
trial's study under ``out/`` so that the same call resumes after Ctrl-C or a crash without
making a finished trial again.

* **The space** (:func:`parse_space`): per gain a range ``(low, high)`` (or ``("uniform", low,
  high)``) or ``("log", low, high)``, or a list of values. The law's own constraints hold by
  construction: the lists (the paper's odd exponents m, n, b …) are offered as one choice among
  their combinations that the law accepts (m > n, b + 1 − m/n > 0), and a range is checked at
  both ends against the law's validation (its valid sets are intervals). No trial has an
  invalid gain.
* **The objective**: ``"metric"`` or ``"metric:statistic"`` of the study's table (default
  ``max_error:p95``, the 95th percentile over the draws of the worst joint's max|e|), or several
  for a Pareto front; a failed draw scores inf.
* **Constraints**: ``{"metric[:statistic]": bound}`` (≤ bound), ``"within_limits"`` (every
  draw within the effort and rate limits) and ``"failures"`` (at most that many failed draws).
  Optuna's TPE (one objective) or its multi-objective TPE takes them as constraints; the best
  trial is a feasible one.
* **Determinism**: trial k's sampler is seeded by ``(seed, k)`` and sees the finished trials
  alone, so an interrupted tuning resumed ends as an uninterrupted one with the same seed.
"""

from __future__ import annotations

import contextlib
import itertools
import json
import math
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..control.laws import LAWS, gain_names, make_gains
from ..exceptions import InvalidGainError, MissingExtraError, StudySpecError, UnknownLawError
from .pipeline import sweep
from .spec import _jsonable
from .table import METRICS

if TYPE_CHECKING:
    import pandas as pd

    from ..simulation.scenario import Scenario

__all__ = ["STATISTICS", "Dimension", "Tuning", "parse_space", "tune"]

STATISTICS = ("p95", "p5", "median", "mean", "max", "min")
"""How a trial's draws are reduced to one number: ``metric:statistic``."""

DEFAULT_OBJECTIVE = "max_error:p95"
JOURNAL = "optuna.journal"
"""Optuna's journal under ``out/``: every trial as it is asked and told."""
_NOT_GAINS = ("trial", "feasible", "seconds")
"""The columns of :attr:`Tuning.trials` that are not gains (nor objectives)."""
_CHOICE = "choice"
"""The name of the one categorical parameter that holds the lists' valid combinations."""


def _optuna() -> Any:
    try:
        import optuna
    except ImportError:
        raise MissingExtraError("tune", "gain tuning (tsmc.tune, tsmc tune)") from None
    return optuna


# --- the space --------------------------------------------------------------------------------


@dataclass(frozen=True)
class Dimension:
    """One tuned gain's range: ``low``–``high`` (on a log scale if ``log``)."""

    name: str
    low: float
    high: float
    log: bool = False


@dataclass(frozen=True)
class Space:
    """The ranges, and the lists' valid combinations (each a ``{gain: value}``)."""

    ranges: tuple[Dimension, ...]
    combinations: tuple[dict[str, Any], ...] = ()


def parse_space(law: str, space: Mapping[str, Any]) -> Space:
    """The space of :func:`tune` checked against the law: ranges and valid combinations.

    Raises:
        StudySpecError: ``field="space.<gain>"``: a gain the law does not have, an empty or
            reversed range, a range whose end the law refuses, a list that is empty or whose
            every combination the law refuses; ``field="space"``: an empty space.
    """
    if law not in LAWS:
        raise UnknownLawError(str(law), LAWS)
    if not isinstance(space, Mapping) or not space:
        raise StudySpecError("space", "expected {gain: range or list of values}, got none")
    names = gain_names(law)
    ranges, lists = [], {}
    for name, value in space.items():
        where = f"space.{name}"
        if name not in names:
            raise StudySpecError(where, f"{law!r} has no such gain; its gains: {', '.join(names)}")
        if isinstance(value, list):
            if not value:
                raise StudySpecError(where, "an empty list of values")
            lists[name] = value
            continue
        ranges.append(_dimension(law, name, value, where))
    return Space(tuple(ranges), _combinations(law, lists))


def _dimension(law: str, name: str, value: Any, where: str) -> Dimension:
    """A range ``(low, high)`` or ``("log", low, high)``, both ends valid for the law."""
    expected = "expected (low, high), ('log', low, high) or a list of values"
    if not isinstance(value, tuple | list) or len(value) not in (2, 3):
        raise StudySpecError(where, f"{expected}, got {value!r}")
    scale = value[0] if len(value) == 3 else "uniform"
    if scale not in ("uniform", "log"):
        raise StudySpecError(where, f"{expected}, got {value!r}")
    log = scale == "log"
    low, high = value[1:] if len(value) == 3 else value
    if not all(isinstance(v, int | float) and math.isfinite(v) for v in (low, high)):
        raise StudySpecError(where, f"expected finite numbers, got {value!r}")
    if not low < high:
        raise StudySpecError(where, f"an empty range: low {low} is not below high {high}")
    if log and low <= 0:
        raise StudySpecError(where, f"a log range needs low > 0, got {low}")
    for end in (low, high):
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                make_gains(law, **{name: float(end)})
        except InvalidGainError as error:
            raise StudySpecError(
                where, f"the range [{low}, {high}] leaves {law!r}'s valid values: {error}"
            ) from None
    return Dimension(name, float(low), float(high), log)


def _combinations(law: str, lists: dict[str, list[Any]]) -> tuple[dict[str, Any], ...]:
    """The combinations of the listed values that the law accepts (with its other defaults)."""
    if not lists:
        return ()
    valid = []
    for values in itertools.product(*lists.values()):
        combination = dict(zip(lists, values, strict=True))
        try:
            with warnings.catch_warnings():  # (a valid but slow choice warns: the trials say it)
                warnings.simplefilter("ignore")
                make_gains(law, **combination)
        except InvalidGainError:
            continue
        valid.append(combination)
    if not valid:
        names = ", ".join(lists)
        raise StudySpecError(
            f"space.{next(iter(lists))}",
            f"no combination of the values of {names} is valid for {law!r} (its constraints, "
            "e.g. m > n for odd m, n)",
        )
    return tuple(valid)


# --- the objective and the constraints --------------------------------------------------------


def _measure(text: str, where: str) -> tuple[str, str]:
    """``metric[:statistic]`` as (column, statistic)."""
    column, _, statistic = str(text).partition(":")
    statistic = statistic or "p95"
    base = column.partition(".")[0]
    if base not in METRICS:
        raise StudySpecError(
            where, f"unknown metric {column!r}; the study's metrics: {', '.join(METRICS)}"
        )
    if statistic not in STATISTICS:
        raise StudySpecError(
            where, f"unknown statistic {statistic!r}; expected one of {', '.join(STATISTICS)}"
        )
    return column, statistic


def _reduce(runs: pd.DataFrame, column: str, statistic: str) -> float:
    """The statistic of ``column`` over a trial's draws; inf if a draw failed or gave none."""
    if column not in runs or (runs["status"] != "ok").any():
        return math.inf
    values = runs[column].to_numpy(dtype=float)
    if not np.all(np.isfinite(values)):
        return math.inf
    reduce = {
        "p95": lambda v: np.percentile(v, 95),
        "p5": lambda v: np.percentile(v, 5),
        "median": np.median,
        "mean": np.mean,
        "max": np.max,
        "min": np.min,
    }[statistic]
    return float(reduce(values))


@dataclass(frozen=True)
class _Scoring:
    objectives: tuple[tuple[str, str], ...]
    bounds: tuple[tuple[str, str, float], ...]
    within_limits: bool
    failures: int | None

    def score(self, runs: pd.DataFrame) -> tuple[list[float], list[float]]:
        """The objectives' values, and the constraints' (≤ 0 where met)."""
        values = [_reduce(runs, c, s) for c, s in self.objectives]
        constraints = [_reduce(runs, c, s) - bound for c, s, bound in self.bounds]
        if self.within_limits:
            ok = bool(runs["within_limits"].fillna(False).all())
            constraints.append(0.0 if ok else 1.0)
        if self.failures is not None:
            constraints.append(float((runs["status"] != "ok").sum() - self.failures))
        return values, [c if math.isfinite(c) else 1e300 for c in constraints]


def _scoring(objective: str | Sequence[str], constraints: Mapping[str, Any] | None) -> _Scoring:
    texts = [objective] if isinstance(objective, str) else list(objective)
    if not texts:
        raise StudySpecError("objective", "expected a metric or a list of metrics, got none")
    objectives = tuple(_measure(t, "objective") for t in texts)
    bounds, within, failures = [], False, None
    for name, bound in (constraints or {}).items():
        where = f"constraints.{name}"
        if name == "within_limits":
            within = bool(bound)
        elif name == "failures":
            if isinstance(bound, bool) or not isinstance(bound, int) or bound < 0:
                raise StudySpecError(where, f"expected a count >= 0, got {bound!r}")
            failures = bound
        else:
            column, statistic = _measure(name, where)
            if isinstance(bound, bool) or not isinstance(bound, int | float):
                raise StudySpecError(where, f"expected an upper bound (a number), got {bound!r}")
            bounds.append((column, statistic, float(bound)))
    return _Scoring(objectives, tuple(bounds), within, failures)


# --- the result -------------------------------------------------------------------------------


@dataclass
class Tuning:
    """What :func:`tune` found.

    Attributes:
        law: the tuned law's name.
        best: every gain of the best feasible trial (the tuned ones, the fixed ones and the
            scenario's for the law), ready to pass:
            ``TSMCController(robot, law, **tuning.options, **tuning.best)``; for several
            objectives, the front's trial best on the first; None if no trial was feasible.
        trials: one row per finished trial: ``trial``, the gains, the objectives' values
            (named ``metric:statistic``), ``feasible``, ``seconds`` (its wall time).
        pareto: the feasible trials no other feasible trial dominates (for one objective:
            the best), sorted by the first objective.
        objectives: the objectives, as ``metric:statistic``.
        options: the controller options every trial ran with (the scenario's, then the
            call's: ``discretization``, ``estimator``, ...).
        out: the directory, or None.
        study: the Optuna study (its journal under ``out``).
    """

    law: str
    best: dict[str, Any] | None
    trials: pd.DataFrame
    pareto: pd.DataFrame
    objectives: list[str]
    options: dict[str, Any] = field(default_factory=dict)
    out: Path | None = None
    study: Any = field(default=None, repr=False)
    _runs: dict[int, pd.DataFrame] = field(default_factory=dict, repr=False)

    @classmethod
    def load(cls, out: str | Path) -> Tuning:
        """The tuning kept in ``out`` (its journal and spec), without running anything.

        Raises:
            StudySpecError: ``out`` holds no tuning (``field="out"``).
        """
        out = Path(out)
        spec_file = out / "tuning.json"
        if not spec_file.is_file():
            raise StudySpecError("out", f"{out} holds no tuning (no tuning.json)")
        spec = json.loads(spec_file.read_text())
        study = _open_study(_optuna(), out, spec["objectives"], None)
        tuning = _result(study, spec, out)
        tuning.study = study
        return tuning

    @property
    def runs(self) -> pd.DataFrame:
        """Every trial's study rows, a ``trial`` column first (the sweeps' table)."""
        import pandas as pd

        if self.out is not None:
            from .study import Study

            tables = {}
            for directory in sorted((self.out / "trials").glob("[0-9]*")):
                if (directory / "runs.parquet").is_file():
                    tables[int(directory.name)] = Study.load(directory).runs
        else:
            tables = self._runs
        if not tables:
            return pd.DataFrame()
        return pd.concat(
            [t.assign(trial=k)[["trial", *t.columns]] for k, t in sorted(tables.items())],
            ignore_index=True,
        )

    def plot(self, kind: str = "history") -> Any:
        """A matplotlib figure: ``"history"``, ``"pareto"`` (two objectives) or ``"importance"``.

        Raises:
            StudySpecError: an unknown kind, or a Pareto front of one objective.
        """
        from ..views.tuning_plots import PLOTS

        if kind not in PLOTS:
            raise StudySpecError("kind", f"expected one of {', '.join(PLOTS)}, got {kind!r}")
        return PLOTS[kind](self)

    def figures(self, directory: str | Path) -> list[Path]:
        """Every figure that applies, as ``<kind>.png`` in ``directory``."""
        from ..views.tuning_plots import write_figures

        return write_figures(self, Path(directory))


def _result(study: Any, spec: dict[str, Any], out: Path | None) -> Tuning:
    """The tuning's trials, front and best, from its study and spec."""
    import pandas as pd

    law, objectives = spec["law"], spec["objectives"]
    optuna = _optuna()
    rows = []
    for trial in study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,)):
        gains = trial.user_attrs.get("gains", {})
        row = {"trial": trial.user_attrs.get("index", trial.number), **gains}
        row.update(dict(zip(objectives, trial.values, strict=True)))
        row["feasible"] = _feasible(trial)
        row["seconds"] = (trial.datetime_complete - trial.datetime_start).total_seconds()
        rows.append(row)
    trials = pd.DataFrame(rows)
    feasible = trials[trials["feasible"]] if len(trials) else trials
    pareto = _front(feasible, objectives)
    best = None
    if len(pareto):  # (sorted by the first objective)
        names = [c for c in trials.columns if c not in (*_NOT_GAINS, *objectives)]
        best = {**spec.get("gains", {}), **_jsonable(pareto.iloc[0][names].to_dict())}
    return Tuning(law, best, trials, pareto, list(objectives), spec.get("controller", {}), out)


def _front(trials: pd.DataFrame, objectives: list[str]) -> pd.DataFrame:
    """The rows no other row dominates (every objective minimised)."""
    if not len(trials):
        return trials
    values = trials[objectives].to_numpy(dtype=float)
    keep = []
    for v in values:
        dominated = np.any(np.all(values <= v, axis=1) & np.any(values < v, axis=1))
        keep.append(not dominated)
    return trials[np.array(keep)].sort_values(objectives[0], kind="stable")


def _feasible(trial: Any) -> bool:
    """Whether a finished trial met every constraint (its values, ≤ 0 where met)."""
    return all(c <= 0 for c in trial.user_attrs.get("constraints", []))


# --- the loop ---------------------------------------------------------------------------------


@contextlib.contextmanager
def _quiet(optuna: Any) -> Any:
    """Optuna's log at WARNING while tsmc works (its progress says what Optuna's INFO would)."""
    verbosity = optuna.logging.get_verbosity()
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            yield
    finally:
        optuna.logging.set_verbosity(verbosity)


def _open_study(optuna: Any, out: Path | None, objectives: list[str], sampler: Any) -> Any:
    """The tuning's Optuna study: in memory, or ``out``'s journal (made, or loaded)."""
    directions = ["minimize"] * len(objectives)
    with _quiet(optuna):
        if out is None:
            return optuna.create_study(directions=directions, sampler=sampler)
        from optuna.storages import JournalStorage
        from optuna.storages.journal import JournalFileBackend

        storage = JournalStorage(JournalFileBackend(str(out / JOURNAL)))
        return optuna.create_study(
            study_name="tsmc", storage=storage, directions=directions, sampler=sampler,
            load_if_exists=True,
        )  # fmt: skip


def _sampler(optuna: Any, seed: int, index: int, scoring: _Scoring) -> Any:
    """Trial ``index``'s sampler: TPE seeded by (seed, index), the constraints given."""
    rng_seed = int(np.random.SeedSequence([seed, index]).generate_state(1)[0])
    constraints = None
    if scoring.bounds or scoring.within_limits or scoring.failures is not None:

        def constraints(trial: Any) -> list[float]:
            return trial.user_attrs.get("constraints", [])

    return optuna.samplers.TPESampler(
        seed=rng_seed, constraints_func=constraints, multivariate=True, n_startup_trials=10
    )


def _suggest(trial: Any, space: Space) -> dict[str, Any]:
    gains = {}
    for d in space.ranges:
        gains[d.name] = trial.suggest_float(d.name, d.low, d.high, log=d.log)
    if space.combinations:
        labels = [json.dumps(c, sort_keys=True) for c in space.combinations]
        gains.update(json.loads(trial.suggest_categorical(_CHOICE, labels)))
    return gains


def tune(
    scenario: Any,
    law: str,
    space: Mapping[str, Any],
    *,
    objective: str | Sequence[str] = DEFAULT_OBJECTIVE,
    constraints: Mapping[str, Any] | None = None,
    samples: int = 8,
    perturb: Mapping[str, Any] | None = None,
    trials: int = 200,
    executor: Any = "processes",
    workers: int | None = None,
    out: str | Path | None = None,
    seed: int = 0,
    duration: float | None = None,
    progress: Callable[[int, int, float], None] | None = None,
    **options: Any,
) -> Tuning:
    """Find gains of ``law`` that do best on ``scenario`` over ``samples`` paired draws.

    Args:
        scenario: a :class:`tsmc.Scenario` or a registered scenario's name.
        law: the law's name (:data:`tsmc.LAWS`).
        space: ``{gain: (low, high) | ("log", low, high) | [values]}`` (:func:`parse_space`).
        objective: ``"metric[:statistic]"`` of the study's table, or several (a Pareto
            front); default the 95th percentile over the draws of the worst joint's max|e|.
        constraints: ``{"metric[:statistic]": upper bound, "within_limits": True,
            "failures": 0}``.
        samples: draws per trial (the same draws for every trial: the study's seed).
        perturb: the draws' distributions, as :func:`tsmc.sweep` takes them.
        trials: the trials to have finished (a resumed tuning makes the rest).
        executor: as :func:`tsmc.sweep`: each trial's draws run on it (a dask cluster is
            started or reached once, for every trial).
        workers: as :func:`tsmc.sweep`.
        out: a directory for Optuna's journal, the spec and every trial's study
            (``trials/<k>/``, a sweep's layout); the same call resumes. None: in memory.
        seed: the draws' seed and the sampler's.
        duration: each run's simulated time [s]; None: the scenario's.
        progress: called as ``progress(done, trials, best)`` after each trial (``done``
            counts the trials resumed from ``out``; ``best`` the best feasible first
            objective so far, inf if none).
        **options: the same for every trial: gains not in ``space`` and controller options
            (``discretization="implicit"``, ``estimator="tde"``, ...), as a sweep's grid
            takes them.

    Returns:
        The :class:`Tuning`.

    Raises:
        StudySpecError: a bad space, objective, constraint, option or count (named), or
            ``out`` holding another tuning.
        MissingExtraError: optuna (``pin-tsmc[tune]``) or the study extra is missing.
    """
    optuna = _optuna()
    parsed = parse_space(law, space)
    scoring = _scoring(objective, constraints)
    names = [f"{c}:{s}" for c, s in scoring.objectives]
    if isinstance(trials, bool) or not isinstance(trials, int) or trials < 1:
        raise StudySpecError("trials", f"expected a count >= 1, got {trials!r}")
    for name in options:
        if name in space:
            raise StudySpecError(name, "given in space and as a fixed option: give one")
    fixed = {name: [value] for name, value in options.items()}
    sc = _probe(scenario, law, parsed, fixed, samples, perturb, seed, executor, workers, duration)
    spec = _tuning_spec(scenario, law, space, names, constraints, samples, perturb, seed,
                        duration, options, out is not None)  # fmt: skip
    spec.update(_what_trials_run(sc, law, options))
    out_path = None if out is None else Path(out)
    if out_path is not None:
        _claim(out_path, spec)
    study = _open_study(optuna, out_path, names, None)
    _fail_interrupted(optuna, study)
    with contextlib.ExitStack() as stack:
        stack.enter_context(_quiet(optuna))
        if executor not in ("serial", "processes"):  # a dask cluster, reached once
            from .executors import _connect

            cluster = _connect(executor, workers)
            stack.callback(cluster.close)
            executor = cluster.client

        def study_of(index: int, gains: dict[str, Any]) -> Any:
            """Trial ``index``'s draws with ``gains``: a sweep of one grid point."""
            return sweep(
                scenario, law, grid={**fixed, **{k: [v] for k, v in gains.items()}},
                samples=samples, perturb=perturb, seed=seed, executor=executor,
                workers=workers, duration=duration,
                out=None if out_path is None else out_path / "trials" / f"{index:05d}",
            )  # fmt: skip

        kept = _trials(optuna, study, parsed, scoring, trials, seed, study_of, progress)
    tuning = _result(study, spec, out_path)
    tuning.study = study
    tuning._runs = {} if out_path is not None else kept
    return tuning


def _trials(
    optuna: Any, study: Any, space: Space, scoring: _Scoring, trials: int, seed: int,
    study_of: Callable[[int, dict[str, Any]], Any],
    progress: Callable[[int, int, float], None] | None,
) -> dict[int, Any]:  # fmt: skip
    """Ask, run and tell the trials not yet finished; their study rows by trial.

    A trial interrupted (Ctrl-C, an error) is told failed before the exception goes on: the
    journal never holds a trial left running by this process.
    """
    kept: dict[int, Any] = {}
    done = len(study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,)))
    if progress is not None:
        progress(done, trials, _best_value(study, optuna))
    for index in range(done, trials):
        study.sampler = _sampler(optuna, seed, index, scoring)
        trial = study.ask()
        try:
            gains = _suggest(trial, space)
            trial.set_user_attr("gains", gains)
            trial.set_user_attr("index", index)
            runs = study_of(index, gains).runs
            values, constraint_values = scoring.score(runs)
            trial.set_user_attr("constraints", constraint_values)
        except BaseException:
            with contextlib.suppress(Exception):
                study.tell(trial, state=optuna.trial.TrialState.FAIL)
            raise
        study.tell(trial, values)
        kept[index] = runs
        if progress is not None:
            progress(index + 1, trials, _best_value(study, optuna))
    return kept


def _probe(
    scenario: Any, law: str, space: Space, fixed: dict[str, list[Any]], samples: int,
    perturb: Mapping[str, Any] | None, seed: int, executor: Any, workers: int | None,
    duration: float | None,
) -> Scenario:  # fmt: skip
    """Everything a trial's sweep checks, checked before ``out`` is written (named as it names).

    Returns the scenario itself (a registered one's, by its name). The scenario, the fixed
    options, ``samples``, ``perturb``, ``seed``, ``executor``,
    ``workers`` and ``duration``, on a grid point of the space (its ranges' lows, its first
    combination).
    """
    from .spec import _checked

    point = {d.name: [d.low] for d in space.ranges}
    if space.combinations:
        point.update({k: [v] for k, v in space.combinations[0].items()})
    return _checked(scenario, law, {**fixed, **point}, samples, perturb, seed, executor,
                    workers, None, duration, None).scenario  # fmt: skip


def _what_trials_run(sc: Scenario, law: str, options: Mapping[str, Any]) -> dict[str, Any]:
    """Every trial's gains besides the tuned ones, and its controller options.

    ``{"gains": the scenario's for the law and the fixed ones, "controller": the scenario's
    controller options and the fixed ones}``: with the tuned gains, the whole controller.
    """
    names = gain_names(law)
    gains = {**sc.gains_for(law), **{k: v for k, v in options.items() if k in names}}
    controller = {
        **dict(sc.controller_options),
        **{k: v for k, v in options.items() if k not in names},
    }
    return {"gains": _jsonable(gains), "controller": _jsonable(controller)}


def _tuning_spec(
    scenario: Any, law: str, space: Mapping[str, Any], names: list[str],
    constraints: Mapping[str, Any] | None, samples: int, perturb: Mapping[str, Any] | None,
    seed: int, duration: float | None, options: Mapping[str, Any], fingerprinted: bool,
) -> dict[str, Any]:  # fmt: skip
    """What ``tuning.json`` holds: a resume must be the same call."""
    plain = _jsonable  # (tuples as lists, numpy as numbers: as tuning.json reads back)
    if isinstance(scenario, str) or not fingerprinted:
        name = scenario if isinstance(scenario, str) else getattr(scenario, "name", "")
    else:  # (a resume must be of the same scenario: its digest, as a sweep's spec keeps it)
        from .fingerprints import fingerprint

        name = f"{getattr(scenario, 'name', '')}:{fingerprint(scenario)}"
    return {
        "law": law, "space": plain(space), "objectives": names,
        "constraints": plain(constraints or {}), "samples": samples,
        "perturb": plain(perturb or {}), "seed": seed, "duration": duration,
        "options": plain(options), "scenario": name,
    }  # fmt: skip


def _best_value(study: Any, optuna: Any) -> float:
    finished = study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))
    values = [t.values[0] for t in finished if _feasible(t)]
    return min(values) if values else math.inf


def _fail_interrupted(optuna: Any, study: Any) -> None:
    """A trial left running by a crash is a failed one (its draws resume in its directory)."""
    for trial in study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.RUNNING,)):
        study.tell(trial.number, state=optuna.trial.TrialState.FAIL)


def _claim(out: Path, spec: dict[str, Any]) -> None:
    """``out`` for this tuning: new, or holding the same spec (a resume)."""
    spec_file = out / "tuning.json"
    text = json.dumps(spec, sort_keys=True, indent=1, default=str)
    if spec_file.is_file():
        if json.loads(spec_file.read_text()) != json.loads(text):
            raise StudySpecError(
                "out", f"{out} holds another tuning (its tuning.json differs from this call's)"
            )
        return
    if out.exists() and any(out.iterdir()):
        raise StudySpecError("out", f"{out} is not empty and holds no tuning")
    out.mkdir(parents=True, exist_ok=True)
    spec_file.write_text(text)

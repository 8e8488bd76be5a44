"""A study's directory (``out=``): its spec, its Parquet part files and table, its lock.

Finished rows are written as they come (Parquet part files, each renamed into place whole),
so that a killed study loses nothing it flushed and the same call again resumes; one sweep at
a time writes to a directory (a lock, ``out/.lock``).
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import re
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..exceptions import StudyDirectoryError, StudyError, StudySpecError
from .spec import _SPEC_VERSION
from .table import _KEY, _metric, _normalize

if TYPE_CHECKING:
    import pandas as pd

    from ..simulation.loop import SimulationResult

_FLUSH_SECONDS = 2.0  # a part file at least this often while runs finish ...
_FLUSH_ROWS = 256  # ... or after this many rows


class _Directory:
    """A study's directory: ``spec.json``, ``parts/``, ``runs.parquet``, ``summary.csv``."""

    def __init__(self, path: Path, spec: dict[str, Any]) -> None:
        self.path = path
        self.parts = path / "parts"
        self._spec = spec
        self._rows: list[dict[str, Any]] = []
        self._last = time.monotonic()
        self._lock: int | None = None
        self._next = 0
        self.units: dict[str, str] = {}  # of the measure columns, in every part file's attrs
        self._check(spec)  # (nothing written yet: open() does)

    def open(self) -> None:
        """Make the directory (and its spec.json) if new, and lock it against other sweeps.

        Raises:
            StudyDirectoryError: another sweep holds the lock.
        """
        self.path.mkdir(parents=True, exist_ok=True)
        spec_file = self.path / "spec.json"
        if not spec_file.is_file():
            _atomic_write(spec_file, (json.dumps(self._spec, indent=2) + "\n").encode())
        try:
            import fcntl
        except ImportError:  # pragma: no cover - Windows: no lock
            fcntl = None
        if fcntl is not None:
            handle = os.open(self.path / ".lock", os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                os.close(handle)
                raise StudyDirectoryError(
                    self.path,
                    "another sweep is writing to it (it holds .lock); wait for that one to "
                    "end, or choose another out=",
                ) from None
            self._lock = handle
        self._check(self._spec)  # again, locked: another sweep may have written it meanwhile
        self.parts.mkdir(exist_ok=True)
        numbers = [_part_number(p) for p in self.parts.glob("part-*.parquet")]
        self._next = max(numbers, default=-1) + 1

    def close(self) -> None:
        """Release the lock (the lock file stays: removing it would race another sweep)."""
        if self._lock is not None:
            os.close(self._lock)  # (closing the descriptor releases the flock)
            self._lock = None

    def _check(self, spec: dict[str, Any]) -> None:
        """A directory that is new, empty, or holds this very study.

        Raises:
            StudyDirectoryError: it holds something else than a study.
            StudySpecError: it holds another study (the first field that differs).
        """
        path = self.path
        if path.exists() and not path.is_dir():
            raise StudyDirectoryError(path, "exists and is not a directory")
        spec_file = path / "spec.json"
        if spec_file.is_file():
            try:
                old = json.loads(spec_file.read_text())
            except (OSError, ValueError) as exc:
                raise StudyDirectoryError(
                    path, f"spec.json is not a study's spec ({exc})"
                ) from None
            if not isinstance(old, dict) or old.get("study") != _SPEC_VERSION:
                raise StudyDirectoryError(path, "spec.json is not the spec of a tsmc study")
            for name in sorted(set(old) | set(spec)):
                if old.get(name) != spec.get(name):
                    raise StudySpecError(
                        name,
                        f"differs from the study already in this directory "
                        f"({_short(old.get(name))} there, {_short(spec.get(name))} now): "
                        "choose another out= or remove it",
                        source=spec_file,
                    )
            return
        if path.is_dir() and any(p.name != ".lock" for p in path.iterdir()):
            raise StudyDirectoryError(
                path, "is not empty and holds no study (no spec.json): choose another out="
            )

    def done(self) -> pd.DataFrame | None:
        """The rows already written (consolidated file and part files), or None."""
        return _read_rows(self.path)

    def add(self, rows: list[dict[str, Any]]) -> None:
        """Buffer finished rows; write a part file every few seconds or rows."""
        self._rows.extend(rows)
        if len(self._rows) >= _FLUSH_ROWS or time.monotonic() - self._last >= _FLUSH_SECONDS:
            self.flush()

    def flush(self) -> None:
        """Write the buffered rows as the next part file (whole or not at all)."""
        self._last = time.monotonic()
        if not self._rows:
            return
        import pandas as pd

        frame = _normalize(pd.DataFrame(self._rows))
        frame.attrs["units"] = {c: u for c, u in self.units.items() if c in frame.columns}
        target = self.parts / f"part-{self._next:06d}.parquet"
        _atomic_parquet(frame, target)
        self._next += 1
        self._rows = []

    def series(self, key: tuple[str, int, int], result: SimulationResult) -> None:
        """Save a kept run's time series as ``series/<run key>.npz`` (:func:`_file_key`)."""
        folder = self.path / "series"
        folder.mkdir(exist_ok=True)
        target = folder / f"{_file_key(key)}.npz"
        temporary = folder / f".{target.name}.tmp.npz"
        result.to_npz(temporary, overwrite=True)
        os.replace(temporary, target)

    def finish(self, runs: pd.DataFrame, summary: pd.DataFrame) -> None:
        """The consolidated ``runs.parquet`` and ``summary.csv``; the part files then go."""
        _atomic_parquet(runs, self.path / "runs.parquet")
        _atomic_write(self.path / "summary.csv", summary.to_csv(index=False).encode())
        for part in self.parts.glob("part-*.parquet"):
            part.unlink()


def _part_number(path: Path) -> int:
    """A part file's number (-1 for a name that holds none)."""
    try:
        return int(path.stem.removeprefix("part-"))
    except ValueError:
        return -1


def _file_key(key: tuple[str, int, int]) -> str:
    """A kept run's file name: ``<law>-p<point>-s<sample>``.

    A law name with characters other than ``[A-Za-z0-9_.+-]`` has them replaced by ``_`` and
    a digest of the name added, so that two names never give one file.
    """
    law, point, sample = key
    safe = re.sub(r"[^A-Za-z0-9_.+-]", "_", law)
    if safe != law:
        safe += "-" + hashlib.sha256(law.encode()).hexdigest()[:8]
    return f"{safe}-p{point}-s{sample}"


def _short(value: Any) -> str:
    """A spec's value as JSON, cut to 80 characters."""
    text = json.dumps(value)
    return text if len(text) <= 80 else text[:77] + "..."


def _atomic_write(path: Path, data: bytes) -> None:
    """Write a file whole or not at all (a temporary file renamed into place)."""
    temporary = path.with_name(f".{path.name}.tmp")
    temporary.write_bytes(data)
    os.replace(temporary, path)


def _atomic_parquet(frame: pd.DataFrame, path: Path) -> None:
    """Write a Parquet file whole or not at all.

    Raises:
        StudyError: the table does not make Parquet columns (naming the columns at fault).
    """
    import pyarrow as pa

    temporary = path.with_name(f".{path.name}.tmp")
    try:
        frame.to_parquet(temporary, engine="pyarrow", index=False)
    except (pa.ArrowException, ValueError, TypeError) as exc:
        with contextlib.suppress(OSError):
            temporary.unlink()
        bad = []
        for name in frame.columns:
            try:
                pa.array(frame[name], from_pandas=True)
            except (pa.ArrowException, ValueError, TypeError):
                bad.append(str(name))
        where = f"column {', '.join(bad)}" if bad else "the table"
        raise StudyError(
            f"cannot write {path.name}: {where} does not make one Parquet column "
            f"({type(exc).__name__}: {exc}); the rows not written are in memory only"
        ) from None
    os.replace(temporary, path)


def _read_rows(path: Path) -> pd.DataFrame | None:
    """The rows of a study's directory (consolidated file first, then the parts), or None."""
    import pandas as pd

    files = []
    if (path / "runs.parquet").is_file():
        files.append(path / "runs.parquet")
    files += sorted((path / "parts").glob("part-*.parquet"))
    frames = [pd.read_parquet(f, engine="pyarrow") for f in files]
    frames = [f for f in frames if len(f)]
    if not frames:
        return None
    units = {}  # the measure columns' units, each file's (concat keeps attrs only if equal)
    for frame in frames:
        units.update({c: u for c, u in (frame.attrs.get("units") or {}).items() if _metric(c)})
    rows = pd.concat(frames, ignore_index=True)
    rows = rows.drop_duplicates(subset=list(_KEY), keep="first")
    rows.attrs = {"units": units}
    return rows

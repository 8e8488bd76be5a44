"""Gain values: validation and broadcasting to the output coordinates.

A gain is one number for every output coordinate, or a sequence with one value per
coordinate. Each check raises :class:`~tsmc.InvalidGainError` naming the gain and what would
have been valid; given ``size``, it also returns the gain as a new array of that length.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..exceptions import InvalidGainError

__all__ = [
    "Gain",
    "broadcast",
    "fraction",
    "non_negative",
    "odd_integer",
    "positive",
    "real",
    "show",
]

Gain = float | Sequence[float] | np.ndarray
"""A gain: one number for every coordinate, or one per coordinate."""


def real(name: str, value: object) -> np.ndarray:
    """``value`` as a float scalar or 1-D array of finite numbers, or an error naming ``name``."""
    if isinstance(value, bool | np.bool_):
        raise InvalidGainError(name, f"must be a number, got {value!r}")
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError):  # e.g. a ragged sequence
        raw = np.asarray(None)
    if raw.dtype.kind not in "iuf":  # refuses bools, strings, objects and complex numbers
        raise InvalidGainError(name, f"must be a number or a sequence of numbers, got {value!r}")
    array = raw.astype(float)
    if array.ndim > 1:
        raise InvalidGainError(name, f"must be a scalar or a 1-D sequence, got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise InvalidGainError(name, f"must be finite, got {show(value)}")
    return array


def broadcast(name: str, value: object, size: int | None = None) -> np.ndarray:
    """A real gain; with ``size``, as a new array of that length (a scalar is repeated)."""
    return _sized(name, real(name, value), size)


def positive(name: str, value: object, size: int | None = None) -> np.ndarray:
    """A gain > 0 (every value)."""
    array = real(name, value)
    if not np.all(array > 0):
        raise InvalidGainError(name, f"must be > 0, got {show(value)}")
    return _sized(name, array, size)


def non_negative(name: str, value: object, size: int | None = None) -> np.ndarray:
    """A gain >= 0 (every value)."""
    array = real(name, value)
    if not np.all(array >= 0):
        raise InvalidGainError(name, f"must be >= 0, got {show(value)}")
    return _sized(name, array, size)


def odd_integer(name: str, value: object, size: int | None = None) -> np.ndarray:
    """A positive odd integer (the paper's exponents m, n, b)."""
    array = real(name, value)
    if not np.all((array == np.round(array)) & (array > 0) & (np.mod(array, 2) == 1)):
        raise InvalidGainError(name, f"must be a positive odd integer, got {show(value)}")
    return _sized(name, array, size)


def fraction(name: str, value: object, size: int | None = None) -> float:
    """One number in (0, 1), the same for every coordinate (``size`` is ignored)."""
    array = real(name, value)
    if array.ndim != 0 or not 0 < float(array) < 1:
        raise InvalidGainError(name, f"must be a number in (0, 1), got {show(value)}")
    return float(array)


def _sized(name: str, array: np.ndarray, size: int | None) -> np.ndarray:
    if size is None:
        return array
    if array.ndim == 0:
        return np.full(size, float(array))
    if array.shape != (size,):
        raise InvalidGainError(
            name,
            f"has {array.shape[0]} values, expected "
            + (f"1 or {size} (one per output coordinate)" if size > 1 else "1 (one output)"),
        )
    return array.copy()


def show(value: object) -> str:
    """A gain for a message: plain numbers, never numpy reprs."""
    try:
        return repr(np.asarray(value).tolist())
    except (TypeError, ValueError):
        return repr(value)

"""Compiling once: a numba compilation made on first use, its result kept, its failure remembered.

The compiled step (:mod:`tsmc.step`) and the compiled plant (:mod:`tsmc.plant`) are each
compiled (or loaded from numba's cache) the first time they are needed. A compilation that
fails is not tried again: it would fail again, after as long (about a second), at every
controller or plant made; its exception is raised again instead, for the caller to fall back
on the uncompiled code.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Generic, TypeVar

__all__ = ["Once"]

T = TypeVar("T")


class Once(Generic[T]):
    """``build()`` called on the first call, its result returned by every call after.

    Args:
        build: makes the compiled functions (or raises).
    """

    def __init__(self, build: Callable[[], T]) -> None:
        self._build = build
        self._result: T | None = None
        self._failure: Exception | None = None

    def __call__(self) -> T:
        """The result of ``build()``; the exception it raised, raised again."""
        if self._failure is not None:
            raise self._failure
        if self._result is None:
            try:
                self._result = self._build()
            except Exception as exc:  # whatever numba raises: the caller decides
                self._failure = exc
                raise
        return self._result

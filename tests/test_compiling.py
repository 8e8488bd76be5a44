"""tsmc.compiling: a compilation made once, and a failed one remembered, not retried.

The numba side (:func:`tsmc.compiling.njit_tree`) is exercised by every compiled test; here,
:class:`tsmc.compiling.Once` with builds that count their calls.
"""

from __future__ import annotations

import pytest

from tsmc.compiling import Once


def test_a_failed_build_is_called_once_and_its_error_raised_at_every_call() -> None:
    """A build that raises is not tried again: its exception is raised again instead.

    Gap: a failing build was never tested; retrying it (about a second each time a controller
    or a plant is made, failing again) passed every test.
    """
    calls: list[int] = []

    def build() -> int:
        calls.append(1)
        raise RuntimeError("numba cannot compile this")

    once = Once(build)
    errors = []
    for _ in range(2):
        with pytest.raises(RuntimeError, match="numba cannot compile this") as info:
            once()
        errors.append(info.value)
    assert len(calls) == 1
    assert errors[0] is errors[1]


def test_a_successful_build_is_called_once_and_its_result_returned_at_every_call() -> None:
    calls: list[int] = []

    def build() -> object:
        calls.append(1)
        return object()

    once = Once(build)
    first = once()
    assert once() is first and once() is first
    assert len(calls) == 1

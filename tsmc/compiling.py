"""Compiling with numba: a function and every plain function it calls, once, cached on disk.

The control step (:mod:`tsmc.control.step`), the pieces' kernels
(:mod:`tsmc.control.pieces`) and the plant (:mod:`tsmc.simulation.plants.rk4`) are written in
the subset of Python that CPython (on floats) and numba's ``njit`` both run. Uncompiled, they
call each other as plain functions; :func:`njit_tree` compiles a copy of a function whose
globals that are plain functions are compiled copies too (recursively), so that the same
source runs compiled without a decorator in it. A compilation is made on first use and cached
on disk by numba; :class:`Once` keeps a result, or remembers a failure.
"""

from __future__ import annotations

import hashlib
import marshal
import os
import types
from collections.abc import Callable, Collection, Mapping
from typing import Any, Generic, TypeVar

__all__ = ["Once", "code_digest", "njit_tree"]

T = TypeVar("T")


class Once(Generic[T]):
    """``build()`` called on the first call, its result returned by every call after.

    A compilation that fails is not tried again: it would fail again, after as long (about a
    second), at every controller or plant made; its exception is raised again instead, for the
    caller to fall back on the uncompiled code.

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


def _called(function: types.FunctionType) -> list[tuple[str, types.FunctionType]]:
    """The plain Python functions that ``function``'s code reaches by global name."""
    names: set[str] = set()
    stack = [function.__code__]
    while stack:
        code = stack.pop()
        names.update(code.co_names)
        stack.extend(c for c in code.co_consts if isinstance(c, types.CodeType))
    return [
        (name, value)
        for name in sorted(names)
        if isinstance(value := function.__globals__.get(name), types.FunctionType)
    ]


def code_digest(function: Callable[..., Any]) -> str:
    """A digest of ``function``'s code and of every plain function it calls (recursively).

    It names a specialisation of the step in numba's disk cache, which checks only the stamp
    of the step's own source file: a changed kernel gets a new name, not a stale entry.
    """
    seen: dict[int, bytes] = {}

    def visit(f: types.FunctionType) -> None:
        if id(f.__code__) in seen:
            return
        seen[id(f.__code__)] = (
            f.__module__.encode() + f.__qualname__.encode() + marshal.dumps(f.__code__)
        )
        for _, g in _called(f):
            visit(g)

    if isinstance(function, types.FunctionType):
        visit(function)
    else:  # a numba dispatcher: its Python function
        visit(function.py_func)
    return hashlib.sha256(b"".join(sorted(seen.values()))).hexdigest()[:16]


_TREES: dict[tuple[int, str, bool], Any] = {}


def _has_source(function: types.FunctionType, bindings: Mapping[str, Any]) -> bool:
    """Whether ``function``, what it calls and the bound functions all have a source file."""
    seen: set[int] = set()

    def visit(f: types.FunctionType) -> bool:
        if id(f.__code__) in seen:
            return True
        seen.add(id(f.__code__))
        if not os.path.isfile(f.__code__.co_filename):
            return False
        return all(visit(g) for _, g in _called(f))

    bound = [v for v in bindings.values() if isinstance(v, types.FunctionType)]
    return visit(function) and all(visit(f) for f in bound)


def _uses(function: types.FunctionType, names: Mapping[str, Any], seen: set[int]) -> bool:
    """Whether ``function`` or a plain function it calls refers to one of ``names``."""
    if id(function.__code__) in seen:
        return False
    seen.add(id(function.__code__))
    stack, referred = [function.__code__], set()
    while stack:
        code = stack.pop()
        referred.update(code.co_names)
        stack.extend(c for c in code.co_consts if isinstance(c, types.CodeType))
    if referred & set(names):
        return True
    return any(_uses(callee, names, seen) for _, callee in _called(function))


def njit_tree(
    function: types.FunctionType,
    signature: Any = None,
    *,
    bindings: Mapping[str, Any] | None = None,
    name: str | None = None,
    inline: Collection[str] = (),
    inlined: bool = False,
) -> Any:
    """Numba's ``njit`` of a copy of ``function`` calling compiled copies of its callees.

    The plain functions it calls are compiled copies too (made by this function, once each).
    Each copy is named after its code and that of every function it calls
    (:func:`code_digest`), which keys numba's disk cache: numba checks an entry only against
    its own source file, so a change in a callee elsewhere would otherwise load stale code.
    Code without a source file (a notebook's cell), and anything that calls it, is compiled
    without the disk cache, which needs one.

    Args:
        function: a function written in the compiled subset.
        signature: numba's explicit signature, or None (compiled at the first call).
        bindings: globals to replace in the copy and in the copies of the functions it calls
            that refer to them (a specialisation: the kernels of a law's pieces, constants);
            compiled like the others if they are plain functions.
        name: the copy's qualified name; required with ``bindings`` (two specialisations of
            one source must not share a cache entry), else made of the code's digest.
        inline: names of callees (or bindings) to inline into the copy (numba's
            ``inline="always"``): small ones in a hot loop, which a call would cost more than.
        inlined: whether this copy is itself to be inlined where it is called.

    Raises:
        Exception: whatever numba raises when it cannot compile (the caller decides).
    """
    import numba

    bindings = dict(bindings or {})
    name = name or f"{function.__qualname__}__{code_digest(function)}"
    key = (id(function.__code__), name, inlined)
    if not bindings and key in _TREES:
        return _TREES[key]
    namespace = dict(function.__globals__)
    for bound_name, value in bindings.items():
        if isinstance(value, types.FunctionType):
            value = njit_tree(value, inlined=bound_name in inline)
        namespace[bound_name] = value
    for callee_name, callee in _called(function):
        if callee_name in bindings:
            continue
        inlined = callee_name in inline
        if bindings and _uses(callee, bindings, set()):
            specialised = f"{callee.__qualname__}_{name}"
            namespace[callee_name] = njit_tree(
                callee, bindings=bindings, name=specialised, inline=inline, inlined=inlined
            )
        else:
            namespace[callee_name] = njit_tree(callee, inlined=inlined)
    code, defaults = function.__code__, function.__defaults__
    copy = types.FunctionType(code, namespace, function.__name__, defaults)
    copy.__qualname__ = name
    copy.__module__ = function.__module__
    cache = _has_source(function, bindings)
    compiled = _njit(numba, copy, signature, cache=cache, inlined=inlined)
    if not bindings:
        _TREES[key] = compiled
    return compiled


def _njit(
    numba: Any, function: types.FunctionType, signature: Any, *, cache: bool, inlined: bool
) -> Any:
    """``numba.njit`` of ``function``, eagerly for a ``signature``, else at its first call."""
    options: dict[str, Any] = {"cache": cache, "nogil": True}
    if inlined:
        options["inline"] = "always"
    compile_ = numba.njit(signature, **options) if signature else numba.njit(**options)
    return compile_(function)

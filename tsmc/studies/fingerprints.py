"""A scenario's fingerprint: a digest of everything it holds, stable between processes.

A study's directory records its scenario's fingerprint (``spec.json``), so that a resume can
tell the same study from another made of a changed scenario.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import math
import types
from collections.abc import Mapping
from dataclasses import fields
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..exceptions import StudySpecError
from ..robots.robot import Robot

if TYPE_CHECKING:
    import pinocchio as pin

    from ..simulation.loop import Scenario

__all__ = ["fingerprint"]


class _UnfingerprintableError(Exception):
    """A value whose content cannot be digested (it neither is known nor pickles)."""


def fingerprint(sc: Scenario) -> str:
    """A digest of everything a scenario holds, stable from one process to the next.

    Arrays by value, robots by their inertias and friction, functions by their code, closure,
    defaults and the plain values of the globals they read, ``functools.partial`` by its
    function and arguments, bound methods by their function and object, objects by their
    attributes (``__dict__`` and ``__slots__``), anything else by its cloudpickle bytes: a
    changed scenario gets another fingerprint.

    Raises:
        StudySpecError: something in the scenario can be digested none of these ways (a study
            of it in ``out=`` could not tell a resume of the same study from another).
    """
    try:
        text = json.dumps(_canonical(sc), sort_keys=True, default=str)
    except _UnfingerprintableError as exc:
        raise StudySpecError(
            "scenario",
            f"cannot be fingerprinted: {exc}; a study of it cannot be resumed from out= "
            "(run it without out=, or make that part plain data)",
        ) from None
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _qualname(obj: Any) -> str:
    """``module.qualname`` of a class or function (``?`` for an unknown module)."""
    return f"{getattr(obj, '__module__', '?')}.{getattr(obj, '__qualname__', type(obj).__name__)}"


def _code_digest(code: types.CodeType) -> str:
    """A function's code: its bytecode, constants (nested code too) and the names it reads."""
    digest = hashlib.sha256(code.co_code)
    for const in code.co_consts:
        digest.update(
            (_code_digest(const) if isinstance(const, types.CodeType) else repr(const)).encode()
        )
    digest.update(repr(code.co_names).encode())
    return digest.hexdigest()[:16]


_PLAIN = (type(None), bool, int, float, str, np.ndarray, np.generic)


def _pickled_digest(value: Any) -> dict[str, str]:
    """Anything else: the digest of its cloudpickle bytes, or un-fingerprintable."""
    try:
        import cloudpickle

        data = cloudpickle.dumps(value)
    except Exception as exc:
        raise _UnfingerprintableError(
            f"a {_qualname(type(value))} that does not pickle ({type(exc).__name__}: {exc})"
        ) from None
    return {"class": _qualname(type(value)), "pickle": hashlib.sha256(data).hexdigest()[:16]}


def _slots(value: Any) -> dict[str, Any]:
    """The attributes an object holds in ``__slots__`` (of its class and every base)."""
    names = []
    for klass in type(value).__mro__:
        slots = klass.__dict__.get("__slots__", ())
        names += [slots] if isinstance(slots, str) else list(slots)
    state = {}
    for name in dict.fromkeys(names):
        if name not in ("__dict__", "__weakref__") and hasattr(value, name):
            state[name] = getattr(value, name)
    return state


def _canonical(value: Any, depth: int = 0) -> Any:
    """``value`` as plain JSON data: plain data as it is, the rest by :func:`_canonical_object`."""
    if depth > 32:  # deeper than data is nested: a structure that refers to itself
        return _pickled_digest(value)
    down = depth + 1
    if value is None or isinstance(value, bool | str):
        return value
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        return float(value) if math.isfinite(value) else repr(float(value))
    if isinstance(value, np.ndarray):
        return {"array": _canonical(value.tolist(), down), "dtype": str(value.dtype)}
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, Mapping):
        return {
            str(k): _canonical(v, down) for k, v in sorted(value.items(), key=lambda i: str(i[0]))
        }
    if isinstance(value, set | frozenset):
        return sorted((_canonical(v, down) for v in value), key=json.dumps)
    if isinstance(value, list | tuple):
        return [_canonical(v, down) for v in value]
    return _canonical_object(value, down)


def _canonical_object(value: Any, down: int) -> Any:
    """An object that is not plain data: a robot, a model, a dataclass, a function, ..."""
    import pinocchio as pin

    if isinstance(value, Robot):
        return {"robot": value.name, "source": value.source, "model": _canonical(value.model, down)}
    if isinstance(value, pin.Model):
        return _canonical_model(value, down)
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {
            "class": _qualname(type(value)),
            **{f.name: _canonical(getattr(value, f.name), down) for f in fields(value)},
        }
    if isinstance(value, types.FunctionType):
        return _canonical_function(value, down)
    if isinstance(value, functools.partial):
        return {
            "partial": _canonical(value.func, down),
            "args": _canonical(value.args, down),
            "keywords": _canonical(value.keywords, down),
        }
    if isinstance(value, types.MethodType):
        return {
            "method": _canonical(value.__func__, down),
            "self": _canonical(value.__self__, down),
        }
    if isinstance(value, type):
        return {"type": _qualname(value)}
    if isinstance(value, types.ModuleType):
        return {"module": value.__name__}
    if isinstance(value, types.BuiltinFunctionType):
        return {
            "builtin": _qualname(value),
            "self": _canonical(
                value.__self__ if not isinstance(value.__self__, types.ModuleType) else None, down
            ),
        }
    state = dict(vars(value)) if hasattr(value, "__dict__") else {}
    state.update(_slots(value))
    if state:
        return {"class": _qualname(type(value)), "state": _canonical(state, down)}
    return _pickled_digest(value)


def _canonical_model(value: pin.Model, down: int) -> dict[str, Any]:
    """A Pinocchio model by its joints, inertias, armature, damping, friction and gravity."""
    inertias = [[x.mass, *x.lever.tolist(), *x.inertia.ravel().tolist()] for x in value.inertias]
    return {
        "model": value.name,
        "joints": list(value.names),
        "inertias": _canonical(inertias, down),
        "armature": _canonical(value.armature, down),
        "damping": _canonical(value.damping, down),
        "friction": _canonical(value.friction, down),
        "gravity": _canonical(value.gravity.linear, down),
    }


def _canonical_function(value: types.FunctionType, down: int) -> dict[str, Any]:
    """A function by its code, closure, defaults and the plain globals it reads."""
    cells = []
    for cell in value.__closure__ or ():
        try:
            cells.append(cell.cell_contents)
        except ValueError:  # a cell not filled yet
            cells.append(None)
    names = value.__code__.co_names
    read = {n: value.__globals__[n] for n in names if n in value.__globals__}
    return {
        "function": _qualname(value),
        "code": _code_digest(value.__code__),
        "closure": _canonical(cells, down),
        "defaults": _canonical(value.__defaults__, down),
        "kwdefaults": _canonical(value.__kwdefaults__, down),
        # the plain values it reads from its module (a constant changed between two calls)
        "globals": _canonical({k: v for k, v in read.items() if isinstance(v, _PLAIN)}, down),
    }

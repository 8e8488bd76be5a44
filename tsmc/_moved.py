"""The module paths of tsmc 0.1.0.dev0 before the modules moved into folders, kept importable.

``import tsmc.plots`` and ``from tsmc.mujoco import attach`` still work: each old path is the
same module object as its new one (``tsmc.plots is tsmc.views.plots``), imported when first
asked for, so that ``import tsmc`` stays as light as before.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import sys
from types import ModuleType

MOVED: dict[str, str] = {
    "robot": "robots.robot",
    "reference": "robots.reference",
    "forces": "robots.forces",
    "controller": "control.controller",
    "step": "control.step",
    "actuation": "control.actuation",
    "laws": "control.laws",
    "gains": "control.gains",
    "implicit": "control.implicit",
    "reaching": "control.pieces",
    "adaptation": "control.pieces.adaptation",
    "barrier": "control.pieces.barrier",
    "plant": "simulation.plants.rk4",
    "mujoco": "simulation.plants.mujoco",
    "metrics": "simulation.metrics",
    "scenarios": "simulation.scenarios",
    "trajectories": "simulation.trajectories",
    "study": "studies",
    "pool": "studies.pool",
    "plots": "views.plots",
    "snapshot": "views.snapshot",
}
"""Old name under ``tsmc`` → where the module lives now (under ``tsmc``)."""


class _Alias(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Finds ``tsmc.<old>`` and loads it as the module at its new path."""

    def find_spec(
        self, fullname: str, path: object = None, target: object = None
    ) -> importlib.machinery.ModuleSpec | None:
        package, _, name = fullname.rpartition(".")
        if package != "tsmc" or name not in MOVED:
            return None
        return importlib.machinery.ModuleSpec(fullname, self)

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType:
        """The module at its new path (imported now if need be)."""
        module = importlib.import_module(f"tsmc.{MOVED[spec.name.rpartition('.')[2]]}")
        self._own = module.__spec__  # the import system sets __spec__ to the alias's: undone
        return module

    def exec_module(self, module: ModuleType) -> None:
        """Nothing to execute (it ran at its new path); its own ``__spec__`` put back."""
        module.__spec__ = self._own


def attribute(name: str) -> ModuleType:
    """``tsmc.<old>`` as an attribute (``tsmc.laws`` after ``import tsmc``), imported on first use.

    Raises:
        AttributeError: ``name`` is not an old module path either.
    """
    if name not in MOVED:
        raise AttributeError(f"module 'tsmc' has no attribute {name!r}")
    return importlib.import_module(f"tsmc.{name}")


def install() -> None:
    """Register the old paths (once)."""
    if not any(isinstance(finder, _Alias) for finder in sys.meta_path):
        sys.meta_path.append(_Alias())

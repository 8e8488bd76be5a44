"""Simulation: scenarios, the plants (tsmc's RK4 plant, MuJoCo), the sampled-data loop, metrics.

:class:`Scenario` (:mod:`.scenario`) describes a run, :func:`simulate` (:mod:`.loop`) runs a
law on it, :class:`SimulationResult` (:mod:`.result`) holds what it did; the plants are in
:mod:`.plants`, the sensors in :mod:`.sensors`.
"""

from .loop import simulate
from .options import controller_option_names
from .plants import PLANTS
from .result import SimulationResult
from .scenario import Payload, Scenario

__all__ = [
    "PLANTS",
    "Payload",
    "Scenario",
    "SimulationResult",
    "controller_option_names",
    "simulate",
]

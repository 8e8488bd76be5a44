"""Simulation: scenarios, the plants (tsmc's RK4 plant, MuJoCo), the sampled-data loop, metrics."""

from .loop import PLANTS, Payload, Scenario, SimulationResult, controller_option_names, simulate

__all__ = [
    "PLANTS",
    "Payload",
    "Scenario",
    "SimulationResult",
    "controller_option_names",
    "simulate",
]

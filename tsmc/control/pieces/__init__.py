"""The pieces of a sliding-mode law, each with its gains and its kernels (one module each)."""

from .adaptation import AdaptationLaw, AdaptiveGain
from .barrier import PSDBarrier
from .power_rate import PowerRate
from .reaching import ReachingTerm
from .saturation import Saturation
from .sign import Sign
from .super_twisting import SuperTwisting

__all__ = [
    "AdaptationLaw",
    "AdaptiveGain",
    "PSDBarrier",
    "PowerRate",
    "ReachingTerm",
    "Saturation",
    "Sign",
    "SuperTwisting",
]

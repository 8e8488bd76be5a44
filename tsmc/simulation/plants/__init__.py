"""The plants: tsmc's RK4 plant on Pinocchio, and MuJoCo, behind one interface.

Every plant is a :class:`Plant` (:mod:`.base`); :data:`ENGINES` names them for
``Scenario.plant`` and :func:`plant_class` finds the one a run asks for. Each plant's module
is imported when its engine is first asked for (MuJoCo's only by a run on MuJoCo).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from types import MappingProxyType

from ...exceptions import InvalidInputError
from .base import Plant

__all__ = ["ENGINES", "PLANTS", "Plant", "plant_class"]


def _rk4() -> type[Plant]:
    from .rk4 import RK4Plant

    return RK4Plant


def _mujoco() -> type[Plant]:
    from .mujoco import MujocoPlant  # (mujoco itself is imported when the plant is built)

    return MujocoPlant


ENGINES: Mapping[str, Callable[[], type[Plant]]] = MappingProxyType(
    {"pinocchio": _rk4, "mujoco": _mujoco}
)
"""``Scenario.plant`` → its plant's class (a function importing it): ``"pinocchio"``, tsmc's
own (ABA and RK4, :class:`.rk4.RK4Plant`); ``"mujoco"``, MuJoCo (:class:`.mujoco.MujocoPlant`,
the optional extra ``pin-tsmc[mujoco]``)."""

PLANTS = tuple(ENGINES)
"""The plant's physics engines (:attr:`Scenario.plant`)."""


def plant_class(engine: str) -> type[Plant]:
    """The plant of the physics engine ``engine`` (a key of :data:`ENGINES`).

    Raises:
        InvalidInputError: (``plant``) an engine that is not one of :data:`PLANTS`.
    """
    if engine not in ENGINES:
        raise InvalidInputError("plant", f"expected one of {', '.join(PLANTS)}, got {engine!r}")
    return ENGINES[engine]()

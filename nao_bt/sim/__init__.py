"""Simulation: the only package that talks to PyBullet (world, Nao, walk engine, person, sonars, cameras).

Importing the package is cheap: each name is imported from its module on first use.
"""

from __future__ import annotations

import importlib
from typing import Any

#: Public name -> the module that defines it.
_LAZY: dict[str, str] = {
    "World": "nao_bt.sim.world",
    "GroundTruth": "nao_bt.sim.world",
    "WorldConfig": "nao_bt.sim.config",
    "load_world": "nao_bt.sim.loader",
    "CeilingCamera": "nao_bt.sim.cameras",
    "HeadCamera": "nao_bt.sim.cameras",
    "OccupancyGrid": "nao_bt.sim.occupancy",
}

__all__ = ["World", "GroundTruth", "WorldConfig", "load_world", "CeilingCamera", "HeadCamera", "OccupancyGrid"]


def __getattr__(name: str) -> Any:
    """Import a public name from its module on first use (PyBullet loads only then)."""
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    """The module's names and the public names (for completion)."""
    return sorted(list(globals()) + __all__)

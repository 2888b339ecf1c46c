"""Simulation: the only package that talks to PyBullet (world, Nao, walk engine, person, sonars, cameras).

Importing the package is cheap: each name is imported from its module on first use.
"""

from __future__ import annotations

from nao_bt.lazy import lazy_exports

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

__all__ = list(_LAZY)
__getattr__, __dir__ = lazy_exports(__name__, _LAZY)

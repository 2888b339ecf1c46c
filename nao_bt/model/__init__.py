"""The paper's sensorimotor map model, numpy and scipy only.

Importing the package is cheap: each name is imported from its module on first use.
"""

from __future__ import annotations

from nao_bt.lazy import lazy_exports

#: Public name -> the module that defines it.
_LAZY: dict[str, str] = {
    "Departure": "nao_bt.model.presets",
    "MapConfig": "nao_bt.model.config",
    "PRESETS": "nao_bt.model.presets",
    "SensorimotorMap": "nao_bt.model.sensorimotor_map",
    "load_map": "nao_bt.model.persistence",
    "load_model_config": "nao_bt.model.presets",
    "preset_departures": "nao_bt.model.presets",
    "save_map": "nao_bt.model.persistence",
}

__all__ = list(_LAZY)
__getattr__, __dir__ = lazy_exports(__name__, _LAZY)

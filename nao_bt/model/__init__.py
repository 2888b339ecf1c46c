"""The paper's sensorimotor map model, numpy and scipy only.

Importing the package is cheap: each name is imported from its module on first use.
"""

from __future__ import annotations

import importlib
from typing import Any

#: Public name -> the module that defines it.
_LAZY: dict[str, str] = {
    "MapConfig": "nao_bt.model.config",
    "SensorimotorMap": "nao_bt.model.sensorimotor_map",
    "load_map": "nao_bt.model.persistence",
    "save_map": "nao_bt.model.persistence",
}

__all__ = ["MapConfig", "SensorimotorMap", "load_map", "save_map"]


def __getattr__(name: str) -> Any:
    """Import a public name from its module on first use (scipy loads only then)."""
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    """The module's names and the public names (for completion)."""
    return sorted(list(globals()) + __all__)

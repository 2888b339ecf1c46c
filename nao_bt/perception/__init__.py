"""Perception: camera images to estimates (ceiling-camera tracking, head-camera appearance features).

Importing the package is cheap: each name is imported from its module on first use.
"""

from __future__ import annotations

import importlib
from typing import Any

#: Public name -> the module that defines it.
_LAZY: dict[str, str] = {
    "BackgroundConfig": "nao_bt.perception.background",
    "BackgroundModel": "nao_bt.perception.background",
    "CeilingCalibration": "nao_bt.perception.calibration",
    "CeilingTracker": "nao_bt.perception.tracker",
    "TrackerConfig": "nao_bt.perception.tracker",
    "TrackEstimate": "nao_bt.perception.tracker",
    "FeatureConfig": "nao_bt.perception.features",
    "FeatureExtractor": "nao_bt.perception.features",
    "load_query_image": "nao_bt.perception.features",
}

__all__ = ["BackgroundConfig", "BackgroundModel", "CeilingCalibration", "CeilingTracker", "TrackerConfig", "TrackEstimate", "FeatureConfig", "FeatureExtractor", "load_query_image"]


def __getattr__(name: str) -> Any:
    """Import a public name from its module on first use (OpenCV and scipy load only then)."""
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    """The module's names and the public names (for completion)."""
    return sorted(list(globals()) + __all__)

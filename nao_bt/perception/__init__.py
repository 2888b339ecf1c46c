"""Perception: camera images to estimates (ceiling-camera tracking, head-camera appearance features).

Importing the package is cheap: each name is imported from its module on first use.
"""

from __future__ import annotations

from nao_bt.lazy import lazy_exports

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

__all__ = list(_LAZY)
__getattr__, __dir__ = lazy_exports(__name__, _LAZY)

"""Viewer: meshcat live view and self-contained HTML replay (see docs/viewer.md)."""

from __future__ import annotations

from typing import Any

from nao_bt.conventions import image_angle_to_yaw
from nao_bt.viz.frame import VizFrame, place_on_floor

__all__ = ["VizFrame", "Viewer", "Recorder", "RecorderConfig", "PainterStyle", "place_on_floor",
           "image_angle_to_yaw"]

_LAZY = {"Viewer": "nao_bt.viz.viewer", "Recorder": "nao_bt.viz.record", "RecorderConfig": "nao_bt.viz.record",
         "PainterStyle": "nao_bt.viz.painter"}


def __getattr__(name: str) -> Any:
    """Import the viewer and recorder on first use (they pull in meshcat, ZeroMQ and yourdfpy)."""
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'nao_bt.viz' has no attribute {name!r}")

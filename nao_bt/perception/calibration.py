"""Ceiling-camera calibration: the camera model the robot knows (nao_bt.geometry.CeilingCameraModel)."""

from __future__ import annotations

from nao_bt.geometry import CeilingCameraModel

#: The ceiling camera's intrinsic and mounting parameters (model, focal, centre, height), as a real
#: installation measures them once; ``to_floor`` / ``from_floor`` move a pixel seen at some height to
#: the pixel of the floor point below it and back.
CeilingCalibration = CeilingCameraModel

__all__ = ["CeilingCalibration"]

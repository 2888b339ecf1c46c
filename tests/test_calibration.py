"""Tests of nao_bt.perception.calibration (the ceiling camera's calibration is the geometry's camera model)."""

from __future__ import annotations

import numpy as np

from nao_bt.geometry import CeilingCameraModel
from nao_bt.perception.calibration import CeilingCalibration


def test_calibration_is_the_camera_model() -> None:
    """A CeilingCalibration is a nao_bt.geometry.CeilingCameraModel, with its height shift."""
    cal = CeilingCalibration("pinhole", 100.0, (159.5, 119.5), 2.7)
    assert isinstance(cal, CeilingCameraModel)
    np.testing.assert_allclose(cal.to_floor(np.array([[199.5, 119.5]]), 1.35), [[179.5, 119.5]])

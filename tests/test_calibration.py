"""Tests of nao_bt.perception.calibration (height correction of ceiling-camera pixels)."""

from __future__ import annotations

import numpy as np
import pytest

from nao_bt.errors import ConfigError
from nao_bt.perception.calibration import CeilingCalibration

FISH = CeilingCalibration("fisheye", 139.8, (159.5, 119.5), 2.7)
PIN = CeilingCalibration("pinhole", 100.0, (159.5, 119.5), 2.7)


def test_pinhole_scales_offsets_by_the_depth_ratio() -> None:
    """In a pinhole camera a point 1.35 m up on a 2.7 m mount appears twice as far from the centre as its floor point."""
    np.testing.assert_allclose(PIN.to_floor(np.array([[199.5, 119.5]]), 1.35), [[179.5, 119.5]])


def test_optical_axis_is_a_fixed_point() -> None:
    """A point on the optical axis maps to itself at any height, in both models."""
    for cal in (FISH, PIN):
        np.testing.assert_allclose(cal.to_floor(np.array([159.5, 119.5]), 1.0), [159.5, 119.5])


@pytest.mark.parametrize("cal", [FISH, PIN])
def test_from_floor_inverts_to_floor(cal: CeilingCalibration) -> None:
    """from_floor(to_floor(uv, z), z) returns uv over the image."""
    uv = np.stack(np.meshgrid(np.linspace(5, 315, 9), np.linspace(5, 235, 7)), -1).reshape(-1, 2)
    np.testing.assert_allclose(cal.from_floor(cal.to_floor(uv, 1.2), 1.2), uv, atol=1e-9)


def test_fisheye_moves_elevated_points_inwards_along_the_radius() -> None:
    """A raised point's floor pixel lies on the same ray from the centre, closer to it."""
    uv = np.array([[300.0, 200.0]])
    fl = FISH.to_floor(uv, 1.2)
    a, b = uv[0] - FISH.centre, fl[0] - FISH.centre
    assert np.linalg.norm(b) < np.linalg.norm(a)
    assert abs(a[0] * b[1] - a[1] * b[0]) < 1e-6


def test_height_above_the_camera_is_rejected() -> None:
    """A height at or above the camera is a ConfigError."""
    with pytest.raises(ConfigError, match="below the camera"):
        FISH.to_floor(np.zeros((1, 2)), 3.0)


def test_unknown_model_is_rejected() -> None:
    """Only fisheye and pinhole models exist."""
    with pytest.raises(ConfigError, match="calibration.model"):
        CeilingCalibration("orthographic", 1.0, (0.0, 0.0), 2.0)

"""Ceiling-camera calibration: move an image point seen at some height to where its floor point appears."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nao_bt.errors import ConfigError


@dataclass(frozen=True)
class CeilingCalibration:
    """Intrinsic and mounting parameters of a ceiling camera looking straight down.

    A real installation measures these once (checkerboard, tape measure); the simulated camera reports
    them (focal, image centre, height, model). They are knowledge about the sensor, not about the agents.

    A point at height z [m] whose horizontal distance from the camera's foot point is rho [m] is seen at
    the angle theta = atan(rho / (height - z)) from the optical axis and at the image radius
    r = focal * theta (equidistant fish-eye) or r = focal * tan(theta) (pinhole) from ``centre``.

    Attributes:
        model: "fisheye" (equidistant) or "pinhole".
        focal: focal length, [px/rad] (fisheye) or [px] (pinhole).
        centre: image position of the optical axis (cx, cy), [px].
        height: camera height above the floor, [m].
    """

    model: str
    focal: float  # [px/rad] or [px]
    centre: tuple[float, float]  # [px]
    height: float  # [m]

    def __post_init__(self) -> None:
        if self.model not in ("fisheye", "pinhole"):
            raise ConfigError(f"calibration.model: expected 'fisheye' or 'pinhole', got {self.model!r}")
        if not (self.focal > 0 and self.height > 0):
            raise ConfigError(f"calibration: focal and height must be > 0, got {self.focal}, {self.height}")

    def to_floor(self, uv: np.ndarray, z: float) -> np.ndarray:
        """Image position of the floor point under a point at height z seen at uv.

        Args:
            uv: image positions, shape (n, 2) or (2,), [px].
            z: height of the seen points above the floor, [m], below the camera.

        Returns:
            Image positions of the floor points below them, same shape, [px].
        """
        if not z < self.height:
            raise ConfigError(f"calibration: height z={z} m must be below the camera at {self.height} m")
        uv = np.asarray(uv, float)
        c = np.asarray(self.centre, float)
        q = (uv - c) / self.focal
        r = np.hypot(q[..., 0], q[..., 1])[..., None]
        h, f = self.height, self.focal
        if self.model == "fisheye":
            theta = np.minimum(r, math.pi / 2 - 1e-6)
            r0 = np.arctan((h - z) * np.tan(theta) / h)
            scale = np.where(r > 1e-12, r0 / np.maximum(r, 1e-12), (h - z) / h)
        else:
            scale = np.full_like(r, (h - z) / h)
        return c + f * q * scale

    def from_floor(self, uv0: np.ndarray, z: float) -> np.ndarray:
        """Inverse of ``to_floor``: where a point at height z above a floor point seen at uv0 appears.

        Args:
            uv0: image positions of floor points, shape (n, 2) or (2,), [px].
            z: height above the floor, [m].

        Returns:
            Image positions, same shape, [px].
        """
        if not z < self.height:
            raise ConfigError(f"calibration: height z={z} m must be below the camera at {self.height} m")
        uv0 = np.asarray(uv0, float)
        c = np.asarray(self.centre, float)
        q = (uv0 - c) / self.focal
        r0 = np.hypot(q[..., 0], q[..., 1])[..., None]
        h = self.height
        if self.model == "fisheye":
            theta0 = np.minimum(r0, math.pi / 2 - 1e-6)
            r = np.arctan(h * np.tan(theta0) / (h - z))
            scale = np.where(r0 > 1e-12, r / np.maximum(r0, 1e-12), h / (h - z))
        else:
            scale = np.full_like(r0, h / (h - z))
        return c + self.focal * q * scale

"""Conventions every part agrees on: image angles, camera image size, the sonars' hardware range."""

from __future__ import annotations

import numpy as np

#: Ceiling- and head-camera image size, [px].
IMAGE_WIDTH: int = 320
IMAGE_HEIGHT: int = 240

#: Sonar range the hardware reports, [m].
SONAR_RANGE_MIN: float = 0.25
SONAR_RANGE_MAX: float = 2.55


def image_angle(dx: np.ndarray | float, dy: np.ndarray | float) -> np.ndarray | float:
    """Angle of an image direction, measured from +y (down) towards +x (right).

    This is the convention of Eqs. 15 and 24: a direction (dx, dy) in ceiling-image
    pixels has angle ``atan2(dx, dy)``. Moving along +x is +pi/2, along +y is 0.

    Args:
        dx: displacement along the image x axis (right), [px].
        dy: displacement along the image y axis (down), [px].

    Returns:
        The angle in (-pi, pi], [rad].
    """
    return np.arctan2(dx, dy)


def wrap_angle(a: np.ndarray | float) -> np.ndarray | float:
    """Wrap an angle to (-pi, pi], [rad]."""
    return np.pi - np.mod(np.pi - np.asarray(a, dtype=float), 2.0 * np.pi)


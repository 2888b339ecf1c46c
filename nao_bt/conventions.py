"""Conventions every part agrees on: image angles, sonar normalization, camera image size."""

from __future__ import annotations

import numpy as np

#: Ceiling- and head-camera image size, [px].
IMAGE_WIDTH: int = 320
IMAGE_HEIGHT: int = 240

#: Sonar band in which the Nao's sonars are reliable, [m] (paper, Section 6).
SONAR_RELIABLE_MIN: float = 0.3
SONAR_RELIABLE_MAX: float = 0.8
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


def sonar_normalize(distance_m: np.ndarray | float) -> np.ndarray | float:
    """Normalized sonar reading for Eq. 35: 0 at or under 0.3 m, 1 at 0.8 m and beyond.

    s = clip((d - 0.3) / 0.5, 0, 1). With the paper's G(s1, s2) (a=1, b=10, c=0.5)
    and gamma = 0.45 the reflex then fires when the mean distance is under about 0.42 m.

    Args:
        distance_m: sonar distance, [m].

    Returns:
        The normalized reading in [0, 1], [1].
    """
    span = SONAR_RELIABLE_MAX - SONAR_RELIABLE_MIN
    return np.clip((np.asarray(distance_m, dtype=float) - SONAR_RELIABLE_MIN) / span, 0.0, 1.0)

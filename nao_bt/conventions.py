"""Conventions every part agrees on: image angles, sonar normalization, camera image size."""

from __future__ import annotations

import numpy as np

#: Ceiling- and head-camera image size, [px].
IMAGE_WIDTH: int = 320
IMAGE_HEIGHT: int = 240

#: What the full moveToward command means (docs/interfaces.md): the walk engine's forward speed at
#: x = 1, [m/s], and its turn rate at theta = 1, [rad/s]. Commands are fractions of these.
MOVE_TOWARD_FULL_SPEED: float = 0.1  # [m/s]
MOVE_TOWARD_FULL_TURN_RATE: float = 0.6  # [rad/s]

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


def image_angle_to_yaw(angle: np.ndarray | float) -> np.ndarray | float:
    """World yaw of a ceiling-image angle: image angle = yaw + pi/2 (image +x = world +X, image +y = world -Y).

    Args:
        angle: image angle, from +y (down) towards +x (right), [rad].

    Returns:
        The same direction as a world yaw, counter-clockwise from +X, in (-pi, pi], [rad].
    """
    return wrap_angle(np.asarray(angle, dtype=float) - np.pi / 2.0)


def yaw_to_image_angle(yaw: np.ndarray | float) -> np.ndarray | float:
    """Ceiling-image angle of a world yaw (inverse of image_angle_to_yaw).

    Args:
        yaw: world yaw, counter-clockwise from +X, [rad].

    Returns:
        The same direction as an image angle (from +y towards +x), in (-pi, pi], [rad].
    """
    return wrap_angle(np.asarray(yaw, dtype=float) + np.pi / 2.0)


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

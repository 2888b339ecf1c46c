"""Conventions every part agrees on: image angles, camera image size, the sonars' hardware range."""

from __future__ import annotations

import numpy as np

#: Ceiling- and head-camera image size, [px].
IMAGE_WIDTH: int = 320
IMAGE_HEIGHT: int = 240

#: What the full moveToward command means (docs/interfaces.md): the walk engine's forward speed at
#: x = 1, [m/s], and its turn rate at theta = 1, [rad/s]. Commands are fractions of these.
MOVE_TOWARD_FULL_SPEED: float = 0.1  # [m/s]
MOVE_TOWARD_FULL_TURN_RATE: float = 0.6  # [rad/s]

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


"""Tests of nao_bt.conventions: image angle <-> world yaw."""

from __future__ import annotations

import math

import numpy as np
import pytest

from nao_bt.conventions import image_angle, image_angle_to_yaw, yaw_to_image_angle


def test_yaw_round_trip() -> None:
    """yaw_to_image_angle(image_angle_to_yaw(a)) is a again, for angles in (-pi, pi]."""
    a = np.random.default_rng(0).uniform(-math.pi, math.pi, 1000)
    np.testing.assert_allclose(yaw_to_image_angle(image_angle_to_yaw(a)), a, atol=1e-12)


def test_image_x_is_world_yaw_zero_and_image_up_is_world_north() -> None:
    """Image +x (image angle pi/2) is yaw 0 (world +X); image -y (angle pi) is yaw pi/2 (world +Y)."""
    assert image_angle_to_yaw(image_angle(1.0, 0.0)) == pytest.approx(0.0)
    assert image_angle_to_yaw(image_angle(0.0, -1.0)) == pytest.approx(math.pi / 2)
    assert yaw_to_image_angle(-math.pi / 2) == pytest.approx(0.0)  # world -Y is image +y


def test_yaw_is_wrapped() -> None:
    """The conversions return angles in (-pi, pi], for arrays and scalars."""
    a = np.linspace(-10.0, 10.0, 401)
    for y in (image_angle_to_yaw(a), yaw_to_image_angle(a)):
        assert np.all(y > -math.pi) and np.all(y <= math.pi)
    assert float(image_angle_to_yaw(-math.pi / 2)) == pytest.approx(math.pi)  # -pi is reported as +pi

"""Tests of nao_bt.perception.detect on synthetic ceiling images."""

from __future__ import annotations

import numpy as np
import pytest

import synthetic_ceiling as sc
from nao_bt.conventions import wrap_angle
from nao_bt.errors import ImageError
from nao_bt.perception.detect import BackgroundModel, DetectorConfig, detect


@pytest.fixture(scope="module")
def bg() -> np.ndarray:
    return sc.background(seed=3, orange_furniture=True)


def test_person_centroid_is_subpixel_accurate(bg: np.ndarray) -> None:
    """The shirt blob's centroid lies within 0.5 px of where the person was drawn."""
    img = sc.render(bg, person=(101.3, 120.6, 0.4))
    det = detect(img, BackgroundModel(bg), DetectorConfig())
    assert len(det.person) == 1
    assert np.linalg.norm(det.person.centroids[0] - [101.3, 120.6]) < 0.5


@pytest.mark.parametrize("angle_deg", [0.0, 45.0, 90.0, 160.0, -120.0])
def test_marker_orientation_follows_the_drawn_heading(bg: np.ndarray, angle_deg: float) -> None:
    """The cyan-to-magenta direction of a 7 x 5 px marker gives the drawn image angle within 10 deg."""
    a = np.radians(angle_deg)
    img = sc.render(bg, robot=(180.4, 70.7, a))
    det = detect(img, BackgroundModel(bg), DetectorConfig())
    assert len(det.markers) >= 1 and det.markers.separations[0] > 0
    assert abs(np.degrees(wrap_angle(det.markers.orientations[0] - a))) < 10.0
    assert np.linalg.norm(det.markers.centres[0] - [180.4, 70.7]) < 1.0


def test_orange_furniture_in_the_background_is_ignored(bg: np.ndarray) -> None:
    """An orange cushion that is part of the empty room gives no person detection."""
    det = detect(bg.copy(), BackgroundModel(bg), DetectorConfig())
    assert len(det.person) == 0 and len(det.markers) == 0


def test_without_background_difference_the_cushion_would_be_found(bg: np.ndarray) -> None:
    """Against a plain grey background the same cushion is detected, so the background cue does the work."""
    grey = np.full_like(bg, 128)
    det = detect(bg.copy(), BackgroundModel(grey), DetectorConfig())
    assert len(det.person) >= 1


def test_lone_marker_half_is_a_weak_candidate(bg: np.ndarray) -> None:
    """A marker whose cyan half is hidden still gives a candidate, without orientation and with a lower score."""
    img = sc.render(bg, robot=(180.0, 70.0, 0.0))
    pair = detect(img, BackgroundModel(bg), DetectorConfig()).markers
    hidden = img.copy()
    hidden[63:71, 175:186] = (200, 200, 205)  # the back (cyan) half and the blended seam row, in body grey
    lone = detect(hidden, BackgroundModel(bg), DetectorConfig()).markers
    assert len(lone) == 1 and np.isnan(lone.orientations[0])
    assert lone.scores[0] < pair.scores[0]


def test_wrong_image_shape_raises_image_error(bg: np.ndarray) -> None:
    """A frame whose shape differs from the background's is rejected with ImageError."""
    with pytest.raises(ImageError, match="shape"):
        detect(np.zeros((10, 10, 3), np.uint8), BackgroundModel(bg), DetectorConfig())


def test_non_rgb_background_raises_image_error() -> None:
    """A float or grey background is rejected with ImageError naming the background."""
    with pytest.raises(ImageError, match="background"):
        BackgroundModel(np.zeros((240, 320), np.uint8))


def test_background_learns_a_moved_object_but_not_agents(bg: np.ndarray) -> None:
    """Slow updating absorbs a changed region away from agents and keeps agent pixels out."""
    model = BackgroundModel(bg, rate=0.2)
    scene = bg.copy()
    scene[20:40, 150:180] = (20, 200, 20)  # an object put down
    img = sc.render(scene, person=(60.0, 150.0, 0.0))
    keep_out = np.zeros(bg.shape[:2], bool)
    keep_out[130:170, 40:80] = True
    for _ in range(40):
        model.update(img, keep_out)
    fg = model.foreground(img, DetectorConfig().diff_threshold) > 0
    assert not fg[20:40, 150:180].any()
    assert fg[150, 60 + 9]  # a shirt pixel is still foreground

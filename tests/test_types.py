"""Tests of nao_bt/types.py: the lazy head frame of an Observation."""

from __future__ import annotations

import numpy as np

from nao_bt.types import HeadFrame


class CountingExtractor:
    """A feature extractor that counts its calls and returns the image's mean."""

    def __init__(self) -> None:
        self.calls = 0

    def extract(self, image: np.ndarray) -> float:
        self.calls += 1
        return float(image.mean())


def test_head_frame_renders_once_and_extracts_once() -> None:
    """However many consumers read a due frame and its features, it is rendered once and its features extracted once."""
    renders = []

    def render() -> np.ndarray:
        renders.append(1)
        return np.full((240, 320, 3), 7, np.uint8)

    frame, extractor = HeadFrame(0.3, render), CountingExtractor()
    assert not frame.taken
    images = [frame.get() for _ in range(3)]
    features = [frame.features(extractor) for _ in range(3)]
    assert len(renders) == 1 and all(img is images[0] for img in images)
    assert extractor.calls == 1 and features == [7.0, 7.0, 7.0]


def test_head_frame_without_a_due_image_gives_none() -> None:
    """A tick with no frame due gives no image and no features, and keeps the stamp of the newest image."""
    frame, extractor = HeadFrame(0.2), CountingExtractor()
    assert frame.get() is None and frame.features(extractor) is None
    assert extractor.calls == 0 and frame.stamp == 0.2 and not frame.due


def test_a_read_head_image_is_read_only() -> None:
    """The shared image of a tick cannot be changed by one of its consumers."""
    frame = HeadFrame(0.1, lambda: np.zeros((240, 320, 3), np.uint8))
    assert not frame.get().flags.writeable

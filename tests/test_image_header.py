"""Tests of nao_bt.image_header: PNG and JPEG sizes read from header bytes."""

from __future__ import annotations

import cv2
import numpy as np

from nao_bt.image_header import image_size


def _encode(ext: str, h: int, w: int, params: list[int] | None = None) -> bytes:
    img = np.random.default_rng(1).integers(0, 256, (h, w, 3), dtype=np.uint8)
    ok, buf = cv2.imencode(ext, img, params or [])
    assert ok
    return buf.tobytes()


def test_png_size_is_read_from_its_header() -> None:
    """A PNG's width and height come from IHDR."""
    assert image_size(_encode(".png", 37, 53)) == ("png", 53, 37)


def test_jpeg_size_is_read_from_its_frame_header() -> None:
    """A baseline JPEG's width and height come from its start-of-frame segment."""
    assert image_size(_encode(".jpg", 41, 29)) == ("jpeg", 29, 41)


def test_progressive_jpeg_size_is_read() -> None:
    """A progressive JPEG (SOF2) is measured too."""
    data = _encode(".jpg", 30, 70, [cv2.IMWRITE_JPEG_PROGRESSIVE, 1])
    assert image_size(data) == ("jpeg", 70, 30)


def test_other_or_truncated_bytes_give_none() -> None:
    """Bytes that are no PNG or JPEG, or a header cut short, have no size."""
    assert image_size(b"GIF89a" + b"\0" * 20) is None
    assert image_size(_encode(".png", 8, 8)[:20]) is None
    assert image_size(b"\xff\xd8\xff") is None

"""Fuzzing load_query_image: every mutated PNG or JPEG decodes to a bounded RGB image or raises ImageError, fast."""

from __future__ import annotations

import random
import struct
import zlib
from pathlib import Path

import cv2
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from fuzz_support import BOMB_PEAK_BYTES, fuzz_settings, outcome, traced_peak
from nao_bt.errors import ImageError
from nao_bt.limits import QUERY_MAX_SIDE
from nao_bt.perception.features import load_query_image


def _encoded(rng: np.random.Generator) -> dict[str, bytes]:
    img = rng.integers(0, 256, (48, 64, 3), dtype=np.uint8)
    out = {}
    for name, ext, arr in (("rgb.png", ".png", img), ("grey.png", ".png", img[..., 0]),
                           ("alpha.png", ".png", np.dstack([img, img[..., :1]])),
                           ("deep.png", ".png", img.astype(np.uint16) * 257), ("rgb.jpg", ".jpg", img),
                           ("grey.jpg", ".jpg", img[..., 0])):
        ok, buf = cv2.imencode(ext, arr)
        assert ok
        out[name] = buf.tobytes()
    return out


BASES = _encoded(np.random.default_rng(3))


def _png_chunk(tag: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)


def _set_png_size(data: bytes, w: int, h: int) -> bytes:
    """The PNG with its IHDR width and height replaced (CRC recomputed)."""
    ihdr = struct.pack(">II", w, h) + data[24:29]
    return data[:8] + _png_chunk(b"IHDR", ihdr) + data[33:]


def _set_jpeg_size(data: bytes, w: int, h: int) -> bytes:
    """The JPEG with its start-of-frame width and height replaced."""
    i = data.find(b"\xff\xc0")
    return data if i < 0 else data[:i + 5] + struct.pack(">HH", min(h, 65535), min(w, 65535)) + data[i + 9:]


def test_generated_images_load_or_raise_image_error(tmp_path: Path) -> None:
    """400 mutated PNGs and JPEGs: each decodes to a bounded uint8 RGB image or raises ImageError naming the file."""

    @fuzz_settings(400)
    @given(st.integers(0, 2**32 - 1))
    def run(seed: int) -> None:
        rng = random.Random(seed)
        name = rng.choice(sorted(BASES))
        data = BASES[name]
        for _ in range(rng.randint(1, 3)):
            k = rng.randrange(6)
            if k == 0:
                at = rng.randrange(len(data))
                data = data[:at] + bytes([data[at] ^ (1 << rng.randrange(8))]) + data[at + 1:]
            elif k == 1:
                data = data[:rng.randrange(len(data) + 1)]
            elif k == 2:
                w, h = rng.choice([(0, 0), (1, 1), (40000, 40000), (2**31, 2), (65535, 65535), (64, 4800), (5000, 5000)])
                data = _set_png_size(data, w, h) if name.endswith(".png") else _set_jpeg_size(data, w, h)
            elif k == 3:
                data = bytes(rng.randrange(256) for _ in range(rng.randint(0, 64))) + data[rng.randrange(8):]
            elif k == 4:
                at = rng.randrange(len(data) + 1)
                data = data[:at] + bytes(rng.randrange(256) for _ in range(rng.randint(1, 32))) + data[at:]
        path = tmp_path / ("q" + name[name.index("."):])
        path.write_bytes(data)
        res = outcome(load_query_image, path, name=str(path))
        if isinstance(res, np.ndarray):
            assert res.dtype == np.uint8 and res.ndim == 3 and res.shape[2] == 3
            assert 1 <= max(res.shape[:2]) <= QUERY_MAX_SIDE
        else:
            assert isinstance(res, ImageError)

    run()


def test_a_12_megapixel_photo_is_accepted_downscaled(tmp_path: Path) -> None:
    """An ordinary 4000 x 3000 photo loads, shrunk to QUERY_MAX_SIDE on its longer side with its aspect kept."""
    rng = np.random.default_rng(4)
    small = rng.integers(0, 256, (75, 100, 3), dtype=np.uint8)
    photo = cv2.resize(small, (4000, 3000), interpolation=cv2.INTER_LINEAR)
    ok, buf = cv2.imencode(".jpg", photo)
    path = tmp_path / "photo.jpg"
    path.write_bytes(buf.tobytes())
    img = load_query_image(path)
    assert img.shape == (QUERY_MAX_SIDE * 3 // 4, QUERY_MAX_SIDE, 3)


FAMILIES = {
    "PNG declaring 40,000 x 40,000": lambda: _set_png_size(BASES["rgb.png"], 40000, 40000),
    "JPEG declaring 65,535 x 65,535": lambda: _set_jpeg_size(BASES["rgb.jpg"], 65535, 65535),
    "PNG of zero width": lambda: _set_png_size(BASES["rgb.png"], 0, 48),
    "truncated PNG": lambda: BASES["rgb.png"][:60],
    "a GIF header": lambda: b"GIF89a" + b"\0" * 64,
    "empty file": lambda: b"",
}


@pytest.mark.parametrize("family", sorted(FAMILIES))
def test_hostile_image_family_is_one_image_error(tmp_path: Path, family: str) -> None:
    """Each hand-made hostile image is rejected with ImageError naming the file, in bounded time and memory."""
    path = tmp_path / "bad.png"
    path.write_bytes(FAMILIES[family]())
    res, peak = traced_peak(load_query_image, path)
    assert isinstance(res, ImageError), f"{family}: accepted"
    assert str(path) in str(res)
    assert peak < BOMB_PEAK_BYTES

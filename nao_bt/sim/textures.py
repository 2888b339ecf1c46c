"""Procedural textures for the worlds: dense, distinct patterns that give SIFT many keypoints.

Run ``python -m nao_bt.sim.textures [OUT_DIR]`` to (re)write the PNGs shipped in worlds/textures/.
Every texture is drawn from a generator seeded with a fixed number, so the files are reproducible.
No texture uses the colours reserved for the trackers (orange shirt, magenta/cyan head marker).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

import cv2
import numpy as np

from nao_bt.io import atomic_write_bytes
from nao_bt.paths import WORLDS_DIR

#: Size of the object textures, [px]; the floor uses twice this.
TEXTURE_SIZE: int = 128

_LETTERS = "ABCDEFGHJKLMNPQRSTUVWXYZ0123456789"
_FONTS = (cv2.FONT_HERSHEY_SIMPLEX, cv2.FONT_HERSHEY_DUPLEX, cv2.FONT_HERSHEY_TRIPLEX, cv2.FONT_HERSHEY_PLAIN)


def _canvas(size: int, rgb: Sequence[int]) -> np.ndarray:
    """A blank RGB image of one colour, shape (size, size, 3), uint8."""
    img = np.empty((size, size, 3), np.uint8)
    img[:] = np.asarray(rgb, np.uint8)
    return img


def _noise(img: np.ndarray, rng: np.random.Generator, amplitude: float) -> np.ndarray:
    """Add per-pixel Gaussian noise of the given standard deviation [grey levels]."""
    noisy = img.astype(np.float32) + rng.normal(0.0, amplitude, img.shape).astype(np.float32)
    return np.clip(noisy, 0, 255).astype(np.uint8)


def _glyphs(img: np.ndarray, rng: np.random.Generator, n: int, box: tuple[int, int, int, int],
            colours: Sequence[Sequence[int]], scale: tuple[float, float] = (0.3, 0.6)) -> None:
    """Draw n random text-like strings inside box (x0, y0, x1, y1) [px], in place."""
    x0, y0, x1, y1 = box
    for _ in range(n):
        text = "".join(rng.choice(list(_LETTERS), size=int(rng.integers(2, 6))))
        font = _FONTS[int(rng.integers(len(_FONTS)))]
        s = float(rng.uniform(*scale))
        colour = tuple(int(c) for c in colours[int(rng.integers(len(colours)))])
        org = (int(rng.integers(x0, max(x0 + 1, x1 - 20))), int(rng.integers(y0 + 8, max(y0 + 9, y1))))
        cv2.putText(img, text, org, font, s, colour, 1, cv2.LINE_AA)


def floor_wood(rng: np.random.Generator) -> np.ndarray:
    """Pale, greyish oak planks with grain lines and dark joints (tiles seamlessly every plank row)."""
    size = 2 * TEXTURE_SIZE
    img = _canvas(size, (175, 150, 120))
    plank_h = size // 8
    for row in range(8):
        y0 = row * plank_h
        shade = rng.uniform(-18, 18)
        img[y0:y0 + plank_h] = np.clip(np.asarray((175, 150, 120)) + shade, 0, 255)
        for _ in range(10):
            yy = int(y0 + rng.integers(2, plank_h - 2))
            phase, amp = rng.uniform(0, 6.3), rng.uniform(0.5, 2.5)
            xs = np.arange(size)
            ys = (yy + amp * np.sin(xs / rng.uniform(8, 30) + phase)).astype(np.int32)
            img[np.clip(ys, 0, size - 1), xs] = (130, 112, 94)
        cut = int(rng.integers(0, size))
        img[y0:y0 + plank_h, cut:cut + 2] = (80, 70, 62)
        img[y0:y0 + 1] = (80, 70, 62)
    return img


def fabric(rng: np.random.Generator) -> np.ndarray:
    """Blue-grey tartan: crossing stripes of several widths over a woven grain."""
    size = TEXTURE_SIZE
    img = _canvas(size, (72, 80, 128)).astype(np.float32)
    for _ in range(7):
        w, pos = int(rng.integers(2, 9)), int(rng.integers(0, size))
        col = np.asarray(rng.choice([(190, 192, 210), (40, 42, 75), (118, 122, 170), (200, 190, 120)]), np.float32)
        img[:, pos:pos + w] = 0.5 * img[:, pos:pos + w] + 0.5 * col
        img[pos:pos + w, :] = 0.5 * img[pos:pos + w, :] + 0.5 * col
    yy, xx = np.mgrid[0:size, 0:size]
    img += (((xx + yy) % 4) < 2)[..., None] * 12.0
    return _noise(np.clip(img, 0, 255).astype(np.uint8), rng, 5.0)


def dark_wood(rng: np.random.Generator) -> np.ndarray:
    """Walnut veneer: dark grey-brown with wavy light grain and knots."""
    size = TEXTURE_SIZE
    img = _canvas(size, (86, 72, 64)).astype(np.float32)
    xs = np.arange(size)
    for _ in range(18):
        y = rng.uniform(0, size)
        ys = (y + 3.0 * np.sin(xs / rng.uniform(6, 20) + rng.uniform(0, 6.3))).astype(np.int32) % size
        img[ys, xs] += 35
    for _ in range(3):
        c = (int(rng.integers(10, size - 10)), int(rng.integers(10, size - 10)))
        cv2.ellipse(img, c, (int(rng.integers(4, 9)), int(rng.integers(2, 5))), 0, 0, 360, (50, 46, 44), 2)
    return _noise(np.clip(img, 0, 255).astype(np.uint8), rng, 5.0)


def book_spines(rng: np.random.Generator) -> np.ndarray:
    """A shelf front: rows of coloured book spines with titles and dark gaps."""
    size = TEXTURE_SIZE
    img = _canvas(size, (45, 42, 40))
    palette = [(140, 20, 65), (30, 70, 130), (40, 110, 60), (215, 200, 140), (70, 60, 130), (230, 230, 220),
               (100, 25, 45), (50, 50, 60)]
    for r in range(3):
        y0, y1 = r * size // 3 + 3, (r + 1) * size // 3 - 2
        x = 0
        while x < size:
            w = int(rng.integers(6, 15))
            top = y0 + int(rng.integers(0, 8))
            col = palette[int(rng.integers(len(palette)))]
            img[top:y1, x:x + w - 1] = col
            ink = (20, 20, 20) if sum(col) > 400 else (235, 225, 200)
            for k in range(top + 4, y1 - 4, 6):
                img[k:k + 2, x + 2:x + w - 3] = ink
            x += w
    return _noise(img, rng, 3.0)


def book_cover(rng: np.random.Generator) -> np.ndarray:
    """A navy book cover: a cream frame, a title, a night-sky picture and lines of text."""
    size = TEXTURE_SIZE
    img = _canvas(size, (25, 40, 110))
    cv2.rectangle(img, (8, 8), (size - 9, size - 9), (235, 225, 190), 2)
    cv2.rectangle(img, (24, 40), (size - 25, 88), (10, 15, 40), -1)
    stars = [(250, 250, 240), (150, 200, 250), (240, 230, 120), (170, 220, 170)]
    for _ in range(14):
        c = (int(rng.integers(26, size - 26)), int(rng.integers(42, 86)))
        cv2.circle(img, c, int(rng.integers(2, 7)), stars[int(rng.integers(len(stars)))], -1)
    _glyphs(img, rng, 3, (14, 12, size - 30, 36), [(245, 235, 200)], (0.5, 0.7))
    _glyphs(img, rng, 6, (14, 92, size - 30, size - 12), [(245, 235, 200), (255, 255, 255)], (0.3, 0.4))
    return img


def bottle_label(rng: np.random.Generator) -> np.ndarray:
    """A green bottle label: stripes, a brand name, small print and a barcode."""
    size = TEXTURE_SIZE
    img = _canvas(size, (30, 100, 50))
    img[30:98] = (240, 235, 215)
    img[30:34] = img[94:98] = (170, 20, 70)
    _glyphs(img, rng, 2, (8, 36, size - 30, 60), [(20, 60, 30), (170, 20, 70)], (0.6, 0.8))
    _glyphs(img, rng, 5, (8, 60, size - 40, 92), [(40, 40, 40)], (0.3, 0.35))
    bars = rng.integers(0, 2, 40)
    for i, b in enumerate(bars):
        if b:
            img[64:90, 88 + i:89 + i] = (0, 0, 0)
    for y in range(4, 26, 5):
        img[y:y + 2] = (200, 220, 200)
    return _noise(img, rng, 2.0)


def dock_panel(rng: np.random.Generator) -> np.ndarray:
    """The docking station: dark grey plastic, a white logo ring, a charge symbol and a vent grille."""
    size = TEXTURE_SIZE
    img = _canvas(size, (55, 58, 62))
    cv2.circle(img, (size // 2, 44), 24, (235, 235, 235), 3)
    pts = np.array([[64, 26], [54, 48], [64, 46], [60, 64], [74, 38], [64, 40]], np.int32)
    cv2.fillPoly(img, [pts], (235, 225, 45))
    for x in range(20, size - 20, 8):
        img[80:110, x:x + 3] = (25, 25, 28)
    cv2.putText(img, "NAO", (40, 124), cv2.FONT_HERSHEY_DUPLEX, 0.5, (220, 220, 220), 1, cv2.LINE_AA)
    return _noise(img, rng, 2.0)


def cup_pattern(rng: np.random.Generator) -> np.ndarray:
    """A white mug with a blue checkerboard band and lettering."""
    size = TEXTURE_SIZE
    img = _canvas(size, (240, 240, 235))
    cell = 8
    yy, xx = np.mgrid[0:40, 0:size]
    band = ((xx // cell + yy // cell) % 2 == 0)
    img[44:84][band] = (30, 50, 150)
    _glyphs(img, rng, 4, (4, 4, size - 20, 40), [(30, 50, 150), (20, 20, 20)], (0.4, 0.55))
    _glyphs(img, rng, 4, (4, 88, size - 20, size - 4), [(150, 20, 30), (20, 20, 20)], (0.4, 0.55))
    return img


def plant_leaves(rng: np.random.Generator) -> np.ndarray:
    """Foliage: many overlapping leaves in greens with light midribs."""
    size = TEXTURE_SIZE
    img = _canvas(size, (30, 60, 25))
    for _ in range(70):
        c = (int(rng.integers(0, size)), int(rng.integers(0, size)))
        axes = (int(rng.integers(6, 16)), int(rng.integers(3, 6)))
        ang = float(rng.uniform(0, 180))
        g = int(rng.integers(90, 190))
        cv2.ellipse(img, c, axes, ang, 0, 360, (int(g * 0.35), g, int(g * 0.25)), -1, cv2.LINE_AA)
        rad = np.deg2rad(ang)
        d = (int(axes[0] * np.cos(rad)), int(axes[0] * np.sin(rad)))
        cv2.line(img, (c[0] - d[0], c[1] - d[1]), (c[0] + d[0], c[1] + d[1]), (200, 230, 160), 1, cv2.LINE_AA)
    return img


def painting(rng: np.random.Generator) -> np.ndarray:
    """An abstract painting in a dark frame: overlapping polygons and circles in strong colours."""
    size = TEXTURE_SIZE
    img = _canvas(size, (235, 225, 200))
    palette = [(30, 60, 160), (235, 225, 45), (20, 20, 20), (40, 140, 70), (250, 250, 250), (120, 170, 220)]
    for _ in range(14):
        col = palette[int(rng.integers(len(palette)))]
        if rng.random() < 0.5:
            pts = rng.integers(10, size - 10, (int(rng.integers(3, 6)), 2)).astype(np.int32)
            cv2.fillPoly(img, [pts], col)
        else:
            c = (int(rng.integers(15, size - 15)), int(rng.integers(15, size - 15)))
            cv2.circle(img, c, int(rng.integers(5, 20)), col, -1 if rng.random() < 0.6 else 3)
    cv2.rectangle(img, (0, 0), (size - 1, size - 1), (110, 100, 92), 7)
    return img


#: Every texture the repository ships: file name -> generator.
TEXTURES: dict[str, Callable[[np.random.Generator], np.ndarray]] = {
    "floor_wood.png": floor_wood,
    "fabric.png": fabric,
    "dark_wood.png": dark_wood,
    "book_spines.png": book_spines,
    "book_cover.png": book_cover,
    "bottle_label.png": bottle_label,
    "dock_panel.png": dock_panel,
    "cup_pattern.png": cup_pattern,
    "plant_leaves.png": plant_leaves,
    "painting.png": painting,
}


def generate(name: str) -> np.ndarray:
    """Draw one texture by file name; each has its own fixed seed.

    Args:
        name: a key of TEXTURES.

    Returns:
        The texture, shape (h, w, 3), uint8 RGB.
    """
    seed = sorted(TEXTURES).index(name) + 1000
    return TEXTURES[name](np.random.default_rng(seed))


def write_png(path: Path, rgb: np.ndarray) -> None:
    """Write an RGB image (h, w, 3) uint8 to a PNG atomically (temp file, fsync, rename)."""
    ok, buf = cv2.imencode(".png", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_PNG_COMPRESSION, 9])
    if not ok:
        raise OSError(f"{path}: PNG encoding failed")
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(path, buf.tobytes())


def main(argv: Sequence[str] | None = None) -> int:
    """Write every texture into OUT_DIR (default worlds/textures) and print sizes."""
    parser = argparse.ArgumentParser(prog="python -m nao_bt.sim.textures", description=__doc__)
    parser.add_argument("out", nargs="?", type=Path, default=WORLDS_DIR / "textures")
    args = parser.parse_args(argv)
    for name in TEXTURES:
        path = args.out / name
        write_png(path, generate(name))
        print(f"{path}  {path.stat().st_size / 1024:.1f} KiB")
    return 0


if __name__ == "__main__":
    from nao_bt.cli import run_main

    sys.exit(run_main(main))

"""Tests of nao_bt.perception.features: extraction, query images, OpenCV matchers, Eq. 28 scoring."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from nao_bt.errors import ConfigError, ImageError
from nao_bt.model.appearance import AppearanceMemory
from nao_bt.model.descriptors import FeatureSet, numpy_matcher
from nao_bt.perception.features import (
    FeatureConfig,
    FeatureExtractor,
    FlannSetMatcher,
    OpenCVSetMatcher,
    load_query_image,
    score_memory,
)


def _texture(seed: int, w: int = 320, h: int = 240) -> np.ndarray:
    """A random collage of ellipses, polylines and words: plenty of distinctive corners and blobs."""
    rng = np.random.default_rng(seed)
    img = np.full((h, w, 3), 128, np.uint8)

    def colour() -> tuple[int, ...]:
        return tuple(int(v) for v in rng.integers(0, 256, 3))

    for _ in range(40):
        c = (int(rng.integers(0, w)), int(rng.integers(0, h)))
        ax = (int(rng.integers(4, 30)), int(rng.integers(4, 30)))
        cv2.ellipse(img, c, ax, float(rng.uniform(0, 180)), 0, 360, colour(), -1)
    for _ in range(15):
        pts = rng.integers(0, [w, h], (4, 2)).astype(np.int32)
        cv2.polylines(img, [pts], False, colour(), int(rng.integers(1, 4)))
    for _ in range(8):
        word = "".join(chr(int(c)) for c in rng.integers(65, 91, 4))
        org = (int(rng.integers(0, w - 60)), int(rng.integers(20, h)))
        cv2.putText(img, word, org, cv2.FONT_HERSHEY_SIMPLEX, float(rng.uniform(0.5, 1.2)), colour(), 2)
    return img


def _warp(img: np.ndarray, angle: float = 8.0, scale: float = 0.9) -> np.ndarray:
    """The same scene from a slightly different viewpoint (rotation and zoom)."""
    h, w = img.shape[:2]
    m = cv2.getRotationMatrix2D((w / 2, h / 2), angle, scale)
    return cv2.warpAffine(img, m, (w, h), borderValue=(128, 128, 128))


@pytest.fixture(scope="module")
def scenes() -> list[np.ndarray]:
    return [_texture(s) for s in range(6)]


@pytest.mark.parametrize("kind,dim,dtype", [("sift", 128, np.float32), ("orb", 32, np.uint8)])
def test_extract_gives_at_most_n_features_of_the_kind(scenes: list[np.ndarray], kind: str, dim: int,
                                                      dtype: type) -> None:
    """SIFT and ORB give at most n_features keypoints with 128 float / 32 byte descriptors inside the image."""
    fs = FeatureExtractor(FeatureConfig(kind=kind, n_features=50)).extract(scenes[0])
    assert 10 <= len(fs) <= 50
    assert fs.kind == kind and fs.dim == dim and fs.descriptors.dtype == dtype
    assert np.all((fs.keypoints >= 0) & (fs.keypoints < [320, 240]))


def test_featureless_image_gives_an_empty_set() -> None:
    """A uniform grey image yields zero keypoints rather than an error."""
    fs = FeatureExtractor().extract(np.full((240, 320, 3), 90, np.uint8))
    assert len(fs) == 0 and fs.dim == 128


def test_extract_rejects_a_float_image() -> None:
    """A float image is rejected with ImageError."""
    with pytest.raises(ImageError, match="uint8"):
        FeatureExtractor().extract(np.zeros((10, 10, 3), np.float32))


def test_unknown_kind_is_a_config_error() -> None:
    """Asking for SURF (not in OpenCV 5) is a ConfigError naming the field."""
    with pytest.raises(ConfigError, match="features.kind"):
        FeatureConfig(kind="surf")


def test_load_query_image_reads_png_and_jpeg_as_rgb(tmp_path: Path, scenes: list[np.ndarray]) -> None:
    """A PNG comes back pixel-exact in RGB order; a red JPEG comes back red, not blue."""
    rgb = scenes[1]
    cv2.imwrite(str(tmp_path / "q.png"), rgb[:, :, ::-1])
    red = np.zeros((32, 32, 3), np.uint8)
    red[..., 0] = 220
    cv2.imwrite(str(tmp_path / "q.jpg"), red[:, :, ::-1], [cv2.IMWRITE_JPEG_QUALITY, 95])
    np.testing.assert_array_equal(load_query_image(tmp_path / "q.png"), rgb)
    jpg = load_query_image(tmp_path / "q.jpg").astype(int)
    assert jpg.shape == (32, 32, 3) and jpg[..., 0].mean() > 200 and jpg[..., 2].mean() < 20


def test_load_query_image_expands_grey_and_drops_alpha(tmp_path: Path) -> None:
    """A grey PNG becomes three equal channels; a transparent RGBA PNG is composited over white."""
    cv2.imwrite(str(tmp_path / "g.png"), np.full((8, 8), 77, np.uint8))
    rgba = np.zeros((8, 8, 4), np.uint8)  # fully transparent black
    cv2.imwrite(str(tmp_path / "a.png"), rgba)
    assert np.all(load_query_image(tmp_path / "g.png") == 77)
    assert np.all(load_query_image(tmp_path / "a.png") == 255)


def _write(path: Path, data: bytes) -> Path:
    path.write_bytes(data)
    return path


_PNG = cv2.imencode(".png", np.zeros((50, 50, 3), np.uint8))[1].tobytes()


@pytest.mark.parametrize("make,match", [
    (lambda d: d / "missing.png", "not found"),
    (lambda d: d, "directory"),
    (lambda d: _write(d / "empty.png", b""), "empty"),
    (lambda d: _write(d / "text.png", b"hello, not an image"), "not a readable image"),
    (lambda d: _write(d / "cut.png", _PNG[:40]), "not a readable image"),
])
def test_bad_query_paths_raise_image_error(tmp_path: Path, make, match: str) -> None:
    """Missing, directory, empty, non-image and truncated files raise ImageError naming the path."""
    path = make(tmp_path)
    with pytest.raises(ImageError, match=match) as info:
        load_query_image(path)
    assert str(path) in str(info.value)


def test_opencv_matcher_counts_equal_the_numpy_matcher() -> None:
    """cv2.BFMatcher with the ratio test counts the same matches per set as the model's numpy matcher."""
    rng = np.random.default_rng(0)
    sets = rng.random((40, 30, 128), dtype=np.float32) * 100
    lengths = rng.integers(2, 31, 40)
    query = np.concatenate([sets[3, :10], sets[7, :2]]) + rng.normal(0, 2, (12, 128)).astype(np.float32)
    np.testing.assert_array_equal(OpenCVSetMatcher()(query, sets, lengths, 0.75),
                                  numpy_matcher(query, sets, lengths, 0.75))


@pytest.mark.parametrize("binary", [False, True])
def test_flann_matcher_finds_the_planted_matches(binary: bool) -> None:
    """The FLANN matcher finds the set that holds noisy copies of the query's descriptors, as brute force does."""
    rng = np.random.default_rng(1)
    if binary:
        sets = rng.integers(0, 256, (100, 32, 32)).astype(np.uint8)
        query = sets[42, :15].copy()
        query[:, 0] ^= 1  # one flipped bit
    else:
        sets = rng.random((100, 32, 128), dtype=np.float32) * 100
        query = sets[42, :15] + rng.normal(0, 2, (15, 128)).astype(np.float32)
    lengths = np.full(100, 32)
    counts = FlannSetMatcher()(query, sets, lengths, 0.75)
    exact = numpy_matcher(query, sets, lengths, 0.75)
    assert int(np.argmax(counts)) == 42 and counts[42] >= 0.8 * exact[42]


def test_flann_index_is_reused_until_the_memory_changes() -> None:
    """Matching twice against the same sets builds the index once; changing a set rebuilds it."""
    rng = np.random.default_rng(2)
    sets = rng.random((20, 16, 128), dtype=np.float32)
    lengths = np.full(20, 16)
    m = FlannSetMatcher()
    q = sets[0, :5].copy()
    m(q, sets, lengths, 0.75)
    m(q, sets, lengths, 0.75)
    assert m.builds == 1
    sets2 = sets.copy()
    sets2[5, 0] += 1.0
    m(q, sets2, lengths, 0.75)
    assert m.builds == 2


def _memory(scenes: list[np.ndarray], ext: FeatureExtractor) -> AppearanceMemory:
    mem = AppearanceMemory()
    for i, img in enumerate(scenes):
        assert mem.add(i, ext.extract(img))
    return mem


@pytest.mark.parametrize("kind", ["sift", "orb"])
@pytest.mark.parametrize("verify", [False, True])
def test_a_new_view_matches_its_own_scene_best(scenes: list[np.ndarray], kind: str, verify: bool) -> None:
    """A rotated, zoomed view of scene 4 scores highest at the neuron that stored scene 4."""
    cfg = FeatureConfig(kind=kind, geometric_verification=verify)
    ext = FeatureExtractor(cfg)
    mem = _memory(scenes, ext)
    result = score_memory(mem, ext.extract(_warp(scenes[4])), len(scenes), cfg)
    assert not result.no_match and result.best() == 4
    assert result.scores[4] > 2 * np.delete(result.scores, 4).max()


def test_featureless_query_is_an_explicit_no_match(scenes: list[np.ndarray]) -> None:
    """A blank query gives no_match with a reason, best() == -1 and all-zero scores."""
    ext = FeatureExtractor()
    mem = _memory(scenes, ext)
    result = score_memory(mem, ext.extract(np.full((240, 320, 3), 200, np.uint8)), len(scenes))
    assert result.no_match and result.best() == -1 and "featureless" in result.reason
    assert result.scores.shape == (len(scenes),) and not result.scores.any()


def test_empty_memory_is_an_explicit_no_match(scenes: list[np.ndarray]) -> None:
    """Matching against a memory without sets gives no_match and zeros."""
    ext = FeatureExtractor()
    result = score_memory(AppearanceMemory(), ext.extract(scenes[0]), 10)
    assert result.no_match and "empty" in result.reason and not result.scores.any()


def test_unrelated_query_scores_low(scenes: list[np.ndarray]) -> None:
    """A textured image the memory never saw matches every stored scene far worse than a true view does."""
    cfg = FeatureConfig()
    ext = FeatureExtractor(cfg)
    mem = _memory(scenes, ext)
    true = score_memory(mem, ext.extract(_warp(scenes[2])), len(scenes), cfg).scores.max()
    other = score_memory(mem, ext.extract(_texture(99)), len(scenes), cfg).scores.max()
    assert other < 0.5 * true


def test_flann_matcher_plugs_into_score_memory(scenes: list[np.ndarray]) -> None:
    """score_memory with the FLANN matcher ranks the true scene first, as with the default matcher."""
    ext = FeatureExtractor()
    mem = _memory(scenes, ext)
    result = score_memory(mem, ext.extract(_warp(scenes[1])), len(scenes), matcher=FlannSetMatcher())
    assert result.best() == 1


def test_feature_set_type_is_the_models() -> None:
    """The extractor returns the model's FeatureSet, so the memory accepts it directly."""
    fs = FeatureExtractor().extract(_texture(5))
    assert isinstance(fs, FeatureSet)


# ------------------------------------------------------------------------------------ rendered world
# Poses in front of each object (x, y [m], yaw [deg]) from which the head camera sees it.
OBJECT_VIEWS = {
    "book": [(-0.85, 0.85, 90), (-1.05, 0.9, 75)],
    "bottle": [(-0.3, 0.85, 90), (-0.1, 0.9, 105)],
    "cup": [(1.0, 2.55, 0), (1.05, 2.3, 25)],
    "plant": [(1.5, 2.3, 20), (1.6, 2.0, 45)],
    "picture": [(1.8, 0.3, 0), (1.8, 0.0, 20)],
    "docking_station": [(1.6, -1.2, 0), (1.7, -0.9, -25)],
}


@pytest.fixture(scope="module")
def world_views() -> dict:
    """Head-camera views next to every object, a photo of the book from a new viewpoint, a blank-wall view."""
    pytest.importorskip("pybullet")
    import math
    from dataclasses import replace

    from nao_bt.paths import WORLDS_DIR
    from nao_bt.sim.loader import load_world
    from nao_bt.sim.world import World
    from nao_bt.types import STOP

    cfg = load_world(WORLDS_DIR / "home.yaml")
    cfg = replace(cfg, person=replace(cfg.person, enabled=False), ceiling=replace(cfg.ceiling, enabled=False))
    world = World(cfg, seed=0)
    try:
        def view(x: float, y: float, yaw: float) -> np.ndarray:
            world.teleport_robot(x, y, math.radians(yaw))
            world.tick(STOP)
            return world.head.render()

        views = {name: [view(*p) for p in poses] for name, poses in OBJECT_VIEWS.items()}
        # 25 deg around the book from its front, closer than the robot stood, higher than its head camera.
        photo = world.render_object_photo("book", distance=0.5, angle_deg=25.0, height=0.6)
        wall = view(0.0, -2.6, -90)  # facing the plain south wall from 0.4 m
    finally:
        world.close()
    return {"views": views, "photo": photo, "wall": wall}


def test_book_photo_matches_the_neuron_recorded_next_to_the_book(world_views: dict) -> None:
    """Features recorded next to the book match a rendered photo of the book best among all objects."""
    ext = FeatureExtractor()
    names = list(OBJECT_VIEWS)
    mem = AppearanceMemory()
    for i, name in enumerate(names):
        for img in world_views["views"][name]:
            mem.add(i, ext.extract(img))
    result = score_memory(mem, ext.extract(world_views["photo"]), len(names))
    assert not result.no_match
    assert names[result.best()] == "book"


def test_plain_wall_query_is_no_match(world_views: dict) -> None:
    """A head-camera image of a plain wall has no keypoints and gives an explicit no match."""
    ext = FeatureExtractor()
    mem = AppearanceMemory()
    for i, name in enumerate(OBJECT_VIEWS):
        for img in world_views["views"][name]:
            mem.add(i, ext.extract(img))
    result = score_memory(mem, ext.extract(world_views["wall"]), len(OBJECT_VIEWS))
    assert result.no_match and result.best() == -1 and not result.scores.any()

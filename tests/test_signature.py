"""Tests of nao_bt.perception.signature: colour signatures of person blobs and the person's model."""

from __future__ import annotations

import numpy as np
import pytest

from nao_bt.perception.detect import BackgroundModel, DetectorConfig, detect
from nao_bt.perception.signature import SignatureConfig, SignatureModel, bhattacharyya, blob_signatures, isolated

ORANGE = (230, 104, 0)


def _scene(heads: list[tuple[int, int, tuple[int, int, int]]]) -> tuple[np.ndarray, np.ndarray]:
    """A grey floor with orange 'shirts' (20 x 12 px) and a coloured 'head' (6 x 6 px) in each; (image, bg)."""
    bg = np.full((120, 160, 3), 120, np.uint8)
    img = bg.copy()
    for x, y, head in heads:
        img[y - 6:y + 6, x - 10:x + 10] = ORANGE
        img[y - 3:y + 3, x - 3:x + 3] = head
    return img, bg


def _signatures(heads: list) -> tuple[np.ndarray, np.ndarray, object]:
    img, bg = _scene(heads)
    det = detect(img, BackgroundModel(bg), DetectorConfig())
    h, known = blob_signatures(img, det, SignatureConfig())
    return h, known, det


def test_bhattacharyya_is_zero_for_equal_and_one_for_disjoint_histograms() -> None:
    """Equal histograms are 0 apart, histograms without common bins 1 apart."""
    p = np.array([0.5, 0.5, 0.0, 0.0])
    assert bhattacharyya(p, p) == pytest.approx(0.0, abs=1e-7)
    assert bhattacharyya(p, np.array([0.0, 0.0, 0.3, 0.7])) == pytest.approx(1.0)


def test_signature_leaves_the_shirt_out_and_sees_the_head() -> None:
    """Blobs with skin and with dark heads get far-apart signatures; two skin heads get equal ones."""
    h, known, det = _signatures([(40, 40, (220, 175, 140)), (120, 40, (30, 22, 18)), (40, 90, (220, 175, 140))])
    assert len(det.person) == 3 and known.all()
    skin = [i for i in range(3) if det.person.centroids[i][1] < 60 and det.person.centroids[i][0] < 80][0]
    dark = [i for i in range(3) if det.person.centroids[i][0] > 80][0]
    other_skin = 3 - skin - dark
    assert bhattacharyya(h[skin], h[dark]) > 0.9
    assert bhattacharyya(h[skin], h[other_skin]) < 0.05


def test_blob_without_non_shirt_pixels_has_no_signature() -> None:
    """A shirt blob with nothing else around it has an unknown signature."""
    h, known, det = _signatures([(80, 60, ORANGE)])
    assert len(det.person) == 1 and not known[0] and h[0].sum() == 0.0


def test_model_is_ready_after_enough_samples_and_learns_slowly_then() -> None:
    """The model gives distances only after ready_after samples; a running mean, then steps of learn_rate."""
    cfg = SignatureConfig(bins=2, ready_after=3, learn_rate=0.3)
    m = SignatureModel(cfg)
    a = np.eye(8)[0]
    b = np.eye(8)[1]
    for _ in range(2):
        m.learn(a)
    assert np.isnan(m.distances(a[None], np.array([True]))[0])
    m.learn(a)
    assert m.distances(a[None], np.array([True]))[0] == pytest.approx(0.0, abs=1e-7)
    m.learn(b)
    np.testing.assert_allclose(m.histogram[:2], [0.7, 0.3])  # 1/4 < 0.3: the exponential step


def test_blobs_close_together_are_not_isolated() -> None:
    """Two shirt blobs side by side are ambiguous; one far from both is isolated."""
    _, _, det = _signatures([(40, 40, (220, 175, 140)), (64, 40, (30, 22, 18)), (130, 95, (220, 175, 140))])
    iso = isolated(det, SignatureConfig())
    far = int(np.argmax(det.person.centroids[:, 0]))
    assert iso[far] and iso.sum() == 1

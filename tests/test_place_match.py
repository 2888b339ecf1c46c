"""Tests of Eq. 28 with Lowe's ratio test taken across places (appearance.place_match_scores)."""

from __future__ import annotations

import numpy as np

from nao_bt.model.appearance import AppearanceMemory, FeatureSet, match_scores, place_match_scores

#: Four neurons: 0 and 1 are neighbours (one place), 2 and 3 lie far away.
POSITIONS = np.array([[0.0, 0.0], [20.0, 0.0], [200.0, 0.0], [200.0, 150.0]])


def descriptors(rng: np.random.Generator, n: int) -> np.ndarray:
    """Random SIFT-like descriptors, shape (n, 128)."""
    return rng.random((n, 128), dtype=np.float32) * 100.0


def noisy(d: np.ndarray, rng: np.random.Generator, scale: float = 3.0) -> np.ndarray:
    """The same descriptors seen again (small noise)."""
    return (d + rng.normal(0.0, scale, d.shape)).astype(np.float32)


def fs(d: np.ndarray) -> FeatureSet:
    return FeatureSet(np.zeros((d.shape[0], 2), np.float32), d)


def test_what_is_seen_everywhere_does_not_count():
    """Query keypoints also stored at a far place (floor, walls) give no match; the object's do."""
    rng = np.random.default_rng(1)
    floor, book = descriptors(rng, 30), descriptors(rng, 20)
    mem = AppearanceMemory()
    mem.add(0, fs(np.vstack([noisy(floor, rng), noisy(book, rng)])))
    mem.add(2, fs(np.vstack([noisy(floor, rng), descriptors(rng, 20)])))
    mem.add(3, fs(np.vstack([noisy(floor, rng), descriptors(rng, 20)])))
    query = fs(np.vstack([noisy(floor, rng), noisy(book, rng)]))
    m = place_match_scores(mem, query, POSITIONS, place_radius=40.0)
    assert np.isclose(m[0], 20 / 50) and m[2] == 0.0 and m[3] == 0.0


def test_neighbouring_views_of_one_object_do_not_reject_each_other():
    """The same object stored at two neurons of one place matches at both."""
    rng = np.random.default_rng(2)
    book = descriptors(rng, 20)
    mem = AppearanceMemory()
    mem.add(0, fs(noisy(book, rng)))
    mem.add(1, fs(noisy(book, rng)))
    mem.add(2, fs(descriptors(rng, 20)))
    m = place_match_scores(mem, fs(noisy(book, rng)), POSITIONS, place_radius=40.0)
    assert m[0] > 0.8 and m[1] > 0.8 and m[2] == 0.0


def test_a_memory_in_one_place_falls_back_to_the_per_set_test():
    """With no stored set farther than place_radius the scores equal match_scores' per-set test."""
    rng = np.random.default_rng(3)
    a, b = descriptors(rng, 20), descriptors(rng, 20)
    mem = AppearanceMemory()
    mem.add(0, fs(a))
    mem.add(1, fs(b))
    query = fs(noisy(a, rng))
    got = place_match_scores(mem, query, POSITIONS, place_radius=40.0)
    assert np.array_equal(got, match_scores(mem, query, 4)) and got[0] > 0.8


def test_a_featureless_query_matches_nothing():
    """An empty query gives all-zero scores (explicit "no match")."""
    rng = np.random.default_rng(4)
    mem = AppearanceMemory()
    mem.add(0, fs(descriptors(rng, 20)))
    mem.add(2, fs(descriptors(rng, 20)))
    m = place_match_scores(mem, FeatureSet.empty("sift", 128), POSITIONS)
    assert np.array_equal(m, np.zeros(4))

"""Tests of Eq. 28, per stored set (match_scores) and with Lowe's test across places (place_match_scores), nao_bt/model/matching.py."""

from __future__ import annotations

import numpy as np
import pytest
from feature_fakes import noisy, orb_set, sift_set

from nao_bt.errors import ConfigError
from nao_bt.model.appearance import AppearanceMemory
from nao_bt.model.descriptors import FeatureSet
from nao_bt.model.matching import match_scores, place_match_scores


#: Four neurons: 0 and 1 are neighbours (one place), 2 and 3 lie far away.
POSITIONS = np.array([[0.0, 0.0], [20.0, 0.0], [200.0, 0.0], [200.0, 150.0]])


def descriptors(rng: np.random.Generator, n: int) -> np.ndarray:
    """Random SIFT-like descriptors, shape (n, 128)."""
    return rng.random((n, 128), dtype=np.float32) * 100.0


def noisy_rows(d: np.ndarray, rng: np.random.Generator, scale: float = 3.0) -> np.ndarray:
    """The same descriptors seen again (small noise)."""
    return (d + rng.normal(0.0, scale, d.shape)).astype(np.float32)


def fs(d: np.ndarray) -> FeatureSet:
    return FeatureSet(np.zeros((d.shape[0], 2), np.float32), d)


def test_what_is_seen_everywhere_does_not_count():
    """Query keypoints also stored at a far place (floor, walls) give no match; the object's do."""
    rng = np.random.default_rng(1)
    floor, book = descriptors(rng, 30), descriptors(rng, 20)
    mem = AppearanceMemory()
    mem.add(0, fs(np.vstack([noisy_rows(floor, rng), noisy_rows(book, rng)])))
    mem.add(2, fs(np.vstack([noisy_rows(floor, rng), descriptors(rng, 20)])))
    mem.add(3, fs(np.vstack([noisy_rows(floor, rng), descriptors(rng, 20)])))
    query = fs(np.vstack([noisy_rows(floor, rng), noisy_rows(book, rng)]))
    m = place_match_scores(mem, query, POSITIONS, place_radius=40.0)
    assert np.isclose(m[0], 20 / 50) and m[2] == 0.0 and m[3] == 0.0


def test_neighbouring_views_of_one_object_do_not_reject_each_other():
    """The same object stored at two neurons of one place matches at both."""
    rng = np.random.default_rng(2)
    book = descriptors(rng, 20)
    mem = AppearanceMemory()
    mem.add(0, fs(noisy_rows(book, rng)))
    mem.add(1, fs(noisy_rows(book, rng)))
    mem.add(2, fs(descriptors(rng, 20)))
    m = place_match_scores(mem, fs(noisy_rows(book, rng)), POSITIONS, place_radius=40.0)
    assert m[0] > 0.8 and m[1] > 0.8 and m[2] == 0.0


def test_a_memory_in_one_place_falls_back_to_the_per_set_test():
    """With no stored set farther than place_radius the scores equal match_scores' per-set test."""
    rng = np.random.default_rng(3)
    a, b = descriptors(rng, 20), descriptors(rng, 20)
    mem = AppearanceMemory()
    mem.add(0, fs(a))
    mem.add(1, fs(b))
    query = fs(noisy_rows(a, rng))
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


# ----------------------------------------------------------------------------- per-set test (match_scores)


def test_query_equal_to_stored_scores_highest_there():
    """Eq. 28: a query equal to the features stored at neuron k scores 1 at k and less elsewhere."""
    rng = np.random.default_rng(4)
    mem = AppearanceMemory()
    sets = [sift_set(rng) for _ in range(6)]
    for k, fs in enumerate(sets):
        mem.add(k, fs)
    m = match_scores(mem, sets[3], 6)
    assert int(np.argmax(m)) == 3
    assert m[3] == pytest.approx(1.0)
    assert np.all(np.delete(m, 3) < 0.2)


def test_noisy_partial_view_still_matches_its_neuron():
    """Eq. 28: half the stored features seen again with noise score highest at their neuron."""
    rng = np.random.default_rng(5)
    mem = AppearanceMemory()
    sets = [sift_set(rng, 60) for _ in range(5)]
    for k, fs in enumerate(sets):
        mem.add(10 + k, fs)
    q = noisy(FeatureSet(sets[2].keypoints[:30], sets[2].descriptors[:30], "sift"), rng)
    q = FeatureSet(
        np.concatenate([q.keypoints, sift_set(rng, 30).keypoints]),
        np.concatenate([q.descriptors, sift_set(rng, 30).descriptors]),
        "sift",
    )
    m = match_scores(mem, q, 20)
    assert int(np.argmax(m)) == 12
    assert m[12] >= 0.4


def test_orb_query_scores_highest_at_its_neuron():
    """Eq. 28 with binary descriptors: an ORB view matches the neuron where it was stored."""
    rng = np.random.default_rng(6)
    mem = AppearanceMemory()
    sets = [orb_set(rng) for _ in range(4)]
    for k, fs in enumerate(sets):
        mem.add(k, fs)
    assert int(np.argmax(match_scores(mem, sets[1], 4))) == 1


def test_empty_query_gives_zeros():
    """Eq. 28: a featureless query matches nothing (all zeros, no error)."""
    rng = np.random.default_rng(7)
    mem = AppearanceMemory()
    mem.add(0, sift_set(rng))
    assert np.array_equal(match_scores(mem, FeatureSet.empty("sift", 128), 3), np.zeros(3))


def test_empty_memory_gives_zeros():
    """Eq. 28: with nothing stored every neuron scores 0."""
    rng = np.random.default_rng(8)
    assert np.array_equal(match_scores(AppearanceMemory(), sift_set(rng), 4), np.zeros(4))


def test_query_of_other_kind_is_refused():
    """Eq. 28: an ORB query against a SIFT memory raises ConfigError naming the kinds."""
    rng = np.random.default_rng(9)
    mem = AppearanceMemory()
    mem.add(0, sift_set(rng))
    with pytest.raises(ConfigError, match="kind"):
        match_scores(mem, orb_set(rng), 1)


def test_plugged_matcher_is_used():
    """Eq. 28: a custom SetMatcher's counts decide the scores."""
    rng = np.random.default_rng(10)
    mem = AppearanceMemory()
    mem.add(0, sift_set(rng, 10))
    mem.add(1, sift_set(rng, 10))

    def favour_last(query, sets, lengths, ratio):
        out = np.zeros(len(sets), np.int64)
        out[-1] = len(query)
        return out

    m = match_scores(mem, sift_set(rng, 4), 2, matcher=favour_last)
    assert m.tolist() == [0.0, 1.0]

"""Tests of Eq. 28: pooled (pooled_match_scores), per stored set (match_scores) and across places (place_match_scores)."""

from __future__ import annotations

import numpy as np
import pytest
from feature_fakes import noisy, orb_set, sift_set

from nao_bt.errors import ConfigError
from nao_bt.model.appearance import AppearanceMemory
from nao_bt.model.descriptors import FeatureSet
from nao_bt.model.appearance import AppearanceConfig
from nao_bt.model.matching import match_scores, place_match_scores, pooled_match_scores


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


def brute_pooled(mem_sets: dict[int, list[np.ndarray]], query: np.ndarray, n: int, ratio: float = 0.75) -> np.ndarray:
    """Lowe's test of every query row against all rows stored at each neuron, by explicit distances."""
    out = np.zeros(n)
    for i, sets in mem_sets.items():
        pool = np.vstack(sets).astype(np.float64)
        d = np.sqrt(((query[:, None, :].astype(np.float64) - pool[None]) ** 2).sum(-1))
        d.sort(axis=1)
        out[i] = np.count_nonzero(d[:, 0] < ratio * d[:, 1]) / query.shape[0]
    return out


def test_pooled_match_is_lowes_test_against_all_of_a_neurons_features():
    """Eq. 28 as printed: one ratio test per query descriptor against the neuron's pooled descriptors."""
    rng = np.random.default_rng(7)
    obj = descriptors(rng, 15)
    stored = {0: [noisy_rows(obj, rng), descriptors(rng, 20)], 2: [descriptors(rng, 20), descriptors(rng, 25)],
              3: [np.vstack([noisy_rows(obj[:5], rng), descriptors(rng, 10)])]}
    mem = AppearanceMemory(config=AppearanceConfig(dedup=False))
    for i, sets in stored.items():
        for d in sets:
            mem.add(i, fs(d))
    query = np.vstack([noisy_rows(obj, rng), descriptors(rng, 10)])
    got = pooled_match_scores(mem, fs(query), 4)
    assert got == pytest.approx(brute_pooled(stored, query, 4), abs=1e-12)
    assert int(np.argmax(got)) == 0


def test_a_keypoint_in_two_views_of_one_neuron_is_ambiguous_when_pooled():
    """Pooled, a keypoint stored in two views of a neuron fails the ratio test; per set it passes."""
    rng = np.random.default_rng(8)
    obj = descriptors(rng, 20)
    mem = AppearanceMemory(config=AppearanceConfig(dedup=False))
    mem.add(0, fs(noisy_rows(obj, rng, 0.5)))
    mem.add(0, fs(noisy_rows(obj, rng, 0.5)))
    query = fs(noisy_rows(obj, rng, 0.5))
    assert pooled_match_scores(mem, query, 1)[0] < 0.2 and match_scores(mem, query, 1)[0] > 0.8


def test_pooled_match_of_an_empty_memory_is_zero():
    """No stored feature: every pooled m_i is 0."""
    rng = np.random.default_rng(9)
    assert np.array_equal(pooled_match_scores(AppearanceMemory(), fs(descriptors(rng, 10)), 3), np.zeros(3))


def test_without_dedup_a_repeated_view_is_stored():
    """AppearanceConfig(dedup=False) stores a repeated view as a new set (Eq. 13 as printed)."""
    rng = np.random.default_rng(10)
    d = descriptors(rng, 20)
    on, off = AppearanceMemory(), AppearanceMemory(config=AppearanceConfig(dedup=False))
    for mem in (on, off):
        mem.add(0, fs(d))
        mem.add(0, fs(noisy_rows(d, rng, 0.5)))
    assert on.n_sets == 1 and off.n_sets == 2

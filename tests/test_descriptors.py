"""Tests of feature sets and Lowe's ratio-test matching primitives, nao_bt/model/descriptors.py."""

from __future__ import annotations

import numpy as np
import pytest
from feature_fakes import noisy, orb_set, sift_set

from nao_bt.model.descriptors import FeatureSet, keypoint_matches, numpy_matcher, set_best_two


def reference_counts(query: np.ndarray, sets: np.ndarray, lengths: np.ndarray, ratio: float) -> np.ndarray:
    """Lowe's ratio test per set written the slow, obvious way (sorted distances per query)."""
    out = []
    for s, n in zip(sets, lengths):
        stored = s[:n]
        if query.dtype == np.uint8:
            bits_q = np.unpackbits(query, axis=1).astype(int)
            bits_s = np.unpackbits(stored, axis=1).astype(int)
            dist = np.abs(bits_q[:, None, :] - bits_s[None, :, :]).sum(axis=2).astype(float)
        else:
            dist = np.linalg.norm(query[:, None, :].astype(float) - stored[None, :, :], axis=2)
        two = np.sort(dist, axis=1)[:, :2]
        out.append(int(np.sum(two[:, 0] < ratio * two[:, 1])))
    return np.array(out)


# ----------------------------------------------------------------------------- FeatureSet


def test_featureset_rejects_mismatched_keypoints():
    """FeatureSet: keypoints must be one (x, y) row per descriptor."""
    with pytest.raises(ValueError, match="keypoints"):
        FeatureSet(np.zeros((3, 2), np.float32), np.zeros((4, 128), np.float32), "sift")


def test_featureset_rejects_wrong_dtype_for_kind():
    """FeatureSet: SIFT descriptors must be float32, not float64."""
    with pytest.raises(ValueError, match="dtype"):
        FeatureSet(np.zeros((2, 2), np.float32), np.zeros((2, 128)), "sift")


def test_featureset_copies_and_freezes_its_arrays():
    """FeatureSet: changing the caller's array later does not change the set, which is read-only."""
    d = np.ones((2, 8), np.float32)
    fs = FeatureSet(np.zeros((2, 2), np.float32), d, "sift")
    d[0, 0] = 5.0
    assert fs.descriptors[0, 0] == 1.0
    with pytest.raises(ValueError):
        fs.descriptors[0, 0] = 2.0


def test_featureset_empty_has_dtype_of_kind():
    """FeatureSet.empty: an ORB set without keypoints has uint8 descriptors of the given length."""
    fs = FeatureSet.empty("orb", 32)
    assert len(fs) == 0 and fs.descriptors.dtype == np.uint8 and fs.dim == 32 and fs.metric == "hamming"


# ----------------------------------------------------------------------------- matching


def test_matcher_agrees_with_plain_ratio_test_l2():
    """Eq. 28 matcher: vectorized counts equal a plain sorted-distance ratio test (L2, with near matches)."""
    rng = np.random.default_rng(1)
    stored = [sift_set(rng, n) for n in (5, 17, 30, 64)]
    k = 64
    sets = np.zeros((4, k, 128), np.float32)
    lengths = np.array([len(s) for s in stored])
    for i, s in enumerate(stored):
        sets[i, : len(s)] = s.descriptors
    query = np.concatenate([noisy(stored[1], rng, 20.0).descriptors[:9], sift_set(rng, 20).descriptors])
    got = numpy_matcher(query, sets, lengths, 0.75)
    assert np.array_equal(got, reference_counts(query, sets, lengths, 0.75))
    assert got[1] >= 5


def test_matcher_agrees_with_plain_ratio_test_hamming():
    """Eq. 28 matcher: vectorized counts equal a plain ratio test on Hamming distances."""
    rng = np.random.default_rng(2)
    stored = [orb_set(rng, n) for n in (6, 40)]
    sets = np.zeros((2, 64, 32), np.uint8)
    lengths = np.array([len(s) for s in stored])
    for i, s in enumerate(stored):
        sets[i, : len(s)] = s.descriptors
    flip = stored[1].descriptors[:10] ^ np.uint8(0b00010001)
    query = np.concatenate([flip, orb_set(rng, 15).descriptors])
    got = numpy_matcher(query, sets, lengths, 0.75)
    assert np.array_equal(got, reference_counts(query, sets, lengths, 0.75))
    assert got[1] == 10


def test_duplicate_stored_descriptor_fails_ratio_test():
    """Eq. 28 matcher: a query equal to a descriptor stored twice in one set is ambiguous, not a match."""
    rng = np.random.default_rng(3)
    d = sift_set(rng, 6).descriptors.copy()
    d[1] = d[0]
    sets = d[None, :, :]
    assert numpy_matcher(d[:1], sets, np.array([6]), 0.75)[0] == 0
    assert numpy_matcher(d[2:3], sets, np.array([6]), 0.75)[0] == 1


# ----------------------------------------------------------------------------- keypoint_matches


def test_keypoint_matches_pair_each_query_descriptor_with_its_copy_in_the_view():
    """keypoint_matches returns (query index, view index) of descriptors seen again, here a shuffled noisy copy."""
    rng = np.random.default_rng(21)
    q = sift_set(rng, 12)
    view_desc = np.vstack([sift_set(rng, 30).descriptors, q.descriptors[[4, 9]] + 0.5])
    view = FeatureSet((rng.random((32, 2)) * 300).astype(np.float32), view_desc, "sift")
    qi, vi = keypoint_matches(q, view)
    assert sorted(zip(qi.tolist(), vi.tolist())) == [(4, 30), (9, 31)]


def test_keypoint_matches_reject_a_descriptor_seen_twice():
    """A query descriptor stored twice in the view is ambiguous: the ratio test rejects it."""
    rng = np.random.default_rng(22)
    q = sift_set(rng, 5)
    view_desc = np.vstack([q.descriptors[[2, 2]], sift_set(rng, 10).descriptors])
    view = FeatureSet(np.zeros((12, 2), np.float32), view_desc, "sift")
    qi, _ = keypoint_matches(q, view)
    assert 2 not in qi.tolist()


def test_keypoint_matches_work_on_binary_descriptors():
    """ORB-like descriptors are compared by Hamming distance: an exact copy matches."""
    rng = np.random.default_rng(23)
    q = orb_set(rng, 8)
    view = FeatureSet(np.zeros((21, 2), np.float32), np.vstack([orb_set(rng, 20).descriptors, q.descriptors[[3]]]),
                      "orb")
    qi, vi = keypoint_matches(q, view)
    assert (3, 20) in list(zip(qi.tolist(), vi.tolist()))


def test_copies_of_a_descriptor_are_at_distance_zero_wherever_they_are_stored():
    """set_best_two gives exactly 0 for a stored copy of a query descriptor, in every set and row position."""
    rng = np.random.default_rng(3)
    query = (rng.random((40, 128)) * 200).astype(np.float32)
    sets = (rng.random((9, 60, 128)) * 200).astype(np.float32)
    for s in range(9):  # the query's rows at a different offset in every set
        sets[s, s : s + 40] = query
    b1, _ = set_best_two(query, sets, np.full(9, 60))
    assert np.all(b1 == 0.0)

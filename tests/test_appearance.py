"""Tests of the appearance memory and feature matching (Eqs. 13, 28), nao_bt/model/appearance.py."""

from __future__ import annotations

import numpy as np
import pytest

from nao_bt.errors import ConfigError, MapFileError
from nao_bt.model.appearance import (
    AppearanceConfig,
    AppearanceMemory,
    FeatureSet,
    keypoint_matches,
    match_scores,
    numpy_matcher,
)


def sift_set(rng: np.random.Generator, n: int = 40, dim: int = 128) -> FeatureSet:
    """A random SIFT-like set: non-negative float32 descriptors, keypoints in a 320 x 240 image."""
    desc = (rng.random((n, dim)) * 100).astype(np.float32)
    kp = (rng.random((n, 2)) * [320, 240]).astype(np.float32)
    return FeatureSet(kp, desc, "sift")


def orb_set(rng: np.random.Generator, n: int = 40) -> FeatureSet:
    """A random ORB-like set: 32-byte binary descriptors."""
    desc = rng.integers(0, 256, (n, 32), dtype=np.uint8)
    kp = (rng.random((n, 2)) * [320, 240]).astype(np.float32)
    return FeatureSet(kp, desc, "orb")


def noisy(fs: FeatureSet, rng: np.random.Generator, scale: float = 3.0) -> FeatureSet:
    """The same view seen again: small noise on every SIFT descriptor."""
    d = fs.descriptors + rng.normal(0, scale, fs.descriptors.shape).astype(np.float32)
    return FeatureSet(fs.keypoints, d, fs.kind)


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
    with pytest.raises(ConfigError, match="keypoints"):
        FeatureSet(np.zeros((3, 2), np.float32), np.zeros((4, 128), np.float32), "sift")


def test_featureset_rejects_wrong_dtype_for_kind():
    """FeatureSet: SIFT descriptors must be float32, not float64."""
    with pytest.raises(ConfigError, match="dtype"):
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


# ----------------------------------------------------------------------------- buffers


def test_capacity_evicts_the_oldest_set():
    """Eq. 13: after 65 new views at one neuron the first is gone and the other 64 remain."""
    rng = np.random.default_rng(11)
    mem = AppearanceMemory(capacity=64)
    views = [sift_set(rng, 5) for _ in range(65)]
    for v in views:
        assert mem.add(0, v)
    assert mem.count(0) == 64
    kept = mem.sets_of(0)
    assert np.array_equal(kept[0].descriptors, views[1].descriptors)
    assert np.array_equal(kept[-1].descriptors, views[-1].descriptors)


def test_descriptor_budget_evicts_oldest_sets():
    """Eq. 13 with a per-neuron descriptor budget of 20: three 10-descriptor views keep the last two."""
    rng = np.random.default_rng(12)
    cfg = AppearanceConfig(max_features_per_set=10, max_descriptors_per_neuron=20)
    mem = AppearanceMemory(config=cfg)
    views = [sift_set(rng, 10) for _ in range(3)]
    for v in views:
        mem.add(4, v)
    assert mem.count(4) == 2
    assert np.array_equal(mem.sets_of(4)[0].descriptors, views[1].descriptors)


def test_long_sets_are_capped():
    """Eq. 13: only the first max_features_per_set descriptors of a view are kept."""
    rng = np.random.default_rng(13)
    mem = AppearanceMemory(config=AppearanceConfig(max_features_per_set=16, max_descriptors_per_neuron=64))
    fs = sift_set(rng, 50)
    mem.add(0, fs)
    assert np.array_equal(mem.sets_of(0)[0].descriptors, fs.descriptors[:16])


def test_repeated_view_is_not_stored_twice():
    """Deduplication: the same view seen again with noise adds no set."""
    rng = np.random.default_rng(14)
    mem = AppearanceMemory()
    fs = sift_set(rng)
    assert mem.add(2, fs)
    assert not mem.add(2, noisy(fs, rng))
    assert mem.count(2) == 1 and mem.n_skipped == 1


def test_same_view_at_another_neuron_is_stored():
    """Deduplication is per neuron: the same view at a different neuron is stored there."""
    rng = np.random.default_rng(15)
    mem = AppearanceMemory()
    fs = sift_set(rng)
    mem.add(0, fs)
    assert mem.add(1, fs)


def test_repeated_view_counts_as_recent():
    """Deduplication: a view seen again becomes the newest, so an older one is evicted first."""
    rng = np.random.default_rng(16)
    mem = AppearanceMemory(capacity=3)
    a, b, c, d = (sift_set(rng, 8) for _ in range(4))
    for v in (a, b, c, a, d):
        mem.add(0, v)
    kept = [s.descriptors for s in mem.sets_of(0)]
    assert mem.count(0) == 3
    assert not any(np.array_equal(k, b.descriptors) for k in kept)
    assert any(np.array_equal(k, a.descriptors) for k in kept)


def test_featureless_view_is_not_stored():
    """Eq. 13: a view with fewer than min_features keypoints adds nothing."""
    rng = np.random.default_rng(17)
    mem = AppearanceMemory()
    assert not mem.add(0, sift_set(rng, 4))
    assert mem.count(0) == 0 and not mem.neurons_with_appearance(1)[0]


def test_reindex_keeps_buffers_with_their_neurons():
    """GWR removal: after removing neurons 1 and 3, old neuron 2's views belong to new neuron 1."""
    rng = np.random.default_rng(18)
    mem = AppearanceMemory()
    sets = [sift_set(rng) for _ in range(5)]
    for k, fs in enumerate(sets):
        mem.add(k, fs)
    mem.reindex(np.array([0, -1, 1, -1, 2]))
    assert mem.n_neurons == 3 and mem.n_sets == 3
    assert np.array_equal(mem.sets_of(1)[0].descriptors, sets[2].descriptors)
    assert np.array_equal(mem.sets_of(2)[0].descriptors, sets[4].descriptors)
    assert int(np.argmax(match_scores(mem, sets[4], 3))) == 2


def test_reindex_merging_neurons_keeps_the_newest_sets():
    """reindex: two neurons mapped onto one keep only the newest `capacity` sets between them."""
    rng = np.random.default_rng(25)
    mem = AppearanceMemory(capacity=2)
    views = [sift_set(rng, 8) for _ in range(4)]
    for k, v in zip([0, 1, 0, 1], views):
        mem.add(k, v)
    mem.reindex(np.array([0, 0]))
    kept = mem.sets_of(0)
    assert len(kept) == 2
    assert np.array_equal(kept[0].descriptors, views[2].descriptors)
    assert np.array_equal(kept[1].descriptors, views[3].descriptors)


def test_neurons_with_appearance_mask():
    """neurons_with_appearance: True exactly where sets are stored."""
    rng = np.random.default_rng(19)
    mem = AppearanceMemory()
    mem.add(1, sift_set(rng))
    mem.add(3, sift_set(rng))
    assert mem.neurons_with_appearance(5).tolist() == [False, True, False, True, False]


def test_mixing_kinds_is_refused():
    """add: an ORB set at a memory of SIFT sets raises ConfigError."""
    rng = np.random.default_rng(20)
    mem = AppearanceMemory()
    mem.add(0, sift_set(rng))
    with pytest.raises(ConfigError, match="kind"):
        mem.add(1, orb_set(rng))


# ----------------------------------------------------------------------------- persistence


def test_arrays_round_trip_through_npz(tmp_path):
    """to_arrays/from_arrays: a memory saved in an .npz (no pickle) reloads with the same sets and scores."""
    rng = np.random.default_rng(21)
    mem = AppearanceMemory()
    queries = []
    for k in range(4):
        for _ in range(3):
            fs = sift_set(rng, int(rng.integers(5, 70)))
            mem.add(k, fs)
            queries.append(fs)
    mem.reindex(np.array([0, 1, -1, 2]))
    path = tmp_path / "app.npz"
    np.savez(path, **mem.to_arrays())
    with np.load(path, allow_pickle=False) as z:
        back = AppearanceMemory.from_arrays(dict(z))
    assert back.n_sets == mem.n_sets and back.n_neurons == mem.n_neurons and back.kind == "sift"
    for k in range(3):
        assert [s.descriptors.tolist() for s in back.sets_of(k)] == [s.descriptors.tolist() for s in mem.sets_of(k)]
        assert [s.keypoints.tolist() for s in back.sets_of(k)] == [s.keypoints.tolist() for s in mem.sets_of(k)]
    for q in queries[:4]:
        assert np.array_equal(match_scores(back, q, 3), match_scores(mem, q, 3))


def test_empty_memory_round_trips():
    """to_arrays/from_arrays: an empty memory reloads empty."""
    back = AppearanceMemory.from_arrays(AppearanceMemory().to_arrays())
    assert back.n_sets == 0 and back.kind == ""


def test_missing_array_is_a_map_file_error():
    """from_arrays: a missing key raises MapFileError naming it."""
    arrays = AppearanceMemory().to_arrays()
    del arrays["appearance_offsets"]
    with pytest.raises(MapFileError, match="appearance_offsets"):
        AppearanceMemory.from_arrays(arrays)


def test_corrupted_offsets_are_a_map_file_error():
    """from_arrays: offsets that do not end at the number of descriptors raise MapFileError."""
    rng = np.random.default_rng(22)
    mem = AppearanceMemory()
    mem.add(0, sift_set(rng))
    arrays = mem.to_arrays()
    arrays["appearance_offsets"] = np.array([0, 39])
    with pytest.raises(MapFileError, match="offsets"):
        AppearanceMemory.from_arrays(arrays)


def test_owner_beyond_neurons_is_a_map_file_error():
    """from_arrays: a set owned by a neuron the map does not have raises MapFileError."""
    rng = np.random.default_rng(23)
    mem = AppearanceMemory()
    mem.add(0, sift_set(rng))
    arrays = mem.to_arrays()
    arrays["appearance_owner"] = np.array([5])
    with pytest.raises(MapFileError, match="owner"):
        AppearanceMemory.from_arrays(arrays)


def test_repr_names_counts():
    """__repr__: shows the kind and the number of stored sets."""
    rng = np.random.default_rng(24)
    mem = AppearanceMemory()
    mem.add(0, sift_set(rng))
    assert "sets=1" in repr(mem) and "'sift'" in repr(mem)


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

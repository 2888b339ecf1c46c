"""Tests of the appearance memory (Eq. 13): per-neuron buffers and their persistence, nao_bt/model/appearance.py."""

from __future__ import annotations

import numpy as np
import pytest
from feature_fakes import noisy, orb_set, sift_set

from nao_bt.errors import ConfigError, MapFileError
from nao_bt.model.appearance import AppearanceConfig, AppearanceMemory
from nao_bt.model.matching import match_scores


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

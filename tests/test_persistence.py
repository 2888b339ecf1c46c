"""Tests of saving and loading a whole sensorimotor map (.npz, atomic, validated)."""

from __future__ import annotations

import numpy as np
import pytest
from test_gwr import person_walk

from nao_bt.errors import MapFileError
from nao_bt.model import persistence
from nao_bt.model.descriptors import FeatureSet
from nao_bt.model.config import DNFConfig, MapConfig
from nao_bt.model.persistence import load_map, map_arrays, save_map
from nao_bt.model.sensorimotor_map import ObjectTarget, PersonTarget, SensorimotorMap

ONE = np.array([1.0])


@pytest.fixture(scope="module")
def learned() -> tuple[SensorimotorMap, np.ndarray, FeatureSet]:
    """A map learned on part of a walk, with appearance at one neuron and a ticked DNF; the rest of the walk."""
    walk = person_walk(np.random.default_rng(21), 6000)
    smap = SensorimotorMap(MapConfig(dnf=DNFConfig(tau=4.0)))
    smap.learn_trajectory(walk[:5000])
    rng = np.random.default_rng(22)
    fs = FeatureSet(rng.uniform(0, 320, (30, 2)).astype(np.float32), rng.random((30, 128)).astype(np.float32), "sift")
    smap.observe_appearance((np.array([[150.0, 120.0]]), ONE), fs)
    smap.plan((np.array([[40.0, 40.0]]), ONE), PersonTarget(np.array([[260.0, 200.0]]), ONE), 0.0)
    return smap, walk[5000:], fs


def write_arrays(path, arrays) -> None:
    """Write arrays as an .npz (for crafting bad files)."""
    np.savez(path, **arrays)


def test_round_trip_keeps_every_array(learned, tmp_path):
    """A saved and reloaded map has the same arrays and configuration."""
    smap, _, _ = learned
    save_map(tmp_path / "m.npz", smap)
    back = load_map(tmp_path / "m.npz")
    a, b = map_arrays(smap), map_arrays(back)
    assert a.keys() == b.keys()
    for k in a:
        assert np.array_equal(a[k], b[k]), k
    assert back.config == smap.config


def test_reloaded_map_plans_identically(learned, tmp_path):
    """The next planning ticks of the saved and the reloaded map give the same output."""
    smap, _, fs = learned
    save_map(tmp_path / "m.npz", smap)
    back = load_map(tmp_path / "m.npz")
    robot = (np.array([[60.0, 50.0]]), ONE)
    for target in (PersonTarget(np.array([[250.0, 190.0]]), ONE), ObjectTarget(fs)):
        ra, rb = smap.plan(robot, target, 0.5), back.plan(robot, target, 0.5)
        assert np.array_equal(ra.r, rb.r) and np.array_equal(ra.u, rb.u)
        assert ra.turn == rb.turn and np.array_equal(ra.goodness, rb.goodness)


def test_reloaded_map_learns_identically(learned, tmp_path):
    """Learning the same further samples on the saved and the reloaded map gives the same map."""
    smap, rest, _ = learned
    save_map(tmp_path / "m.npz", smap)
    back = load_map(tmp_path / "m.npz")
    a = load_map(tmp_path / "m.npz")  # a copy of the original, so the fixture stays unchanged
    a.learn_trajectory(rest)
    back.learn_trajectory(rest)
    for k, v in map_arrays(a).items():
        assert np.array_equal(v, map_arrays(back)[k]), k


def test_missing_file_is_a_map_file_error(tmp_path):
    """Loading a file that does not exist names it."""
    with pytest.raises(MapFileError, match="nothere.npz"):
        load_map(tmp_path / "nothere.npz")


def test_truncated_file_is_refused_naming_it(learned, tmp_path):
    """A file cut in half raises MapFileError naming the file."""
    smap, _, _ = learned
    p = tmp_path / "m.npz"
    save_map(p, smap)
    data = p.read_bytes()
    p.write_bytes(data[: len(data) // 2])
    with pytest.raises(MapFileError, match="m.npz"):
        load_map(p)


def test_corrupted_bytes_are_refused(learned, tmp_path):
    """Overwriting bytes inside the archive raises MapFileError, not a crash or a wrong map."""
    smap, _, _ = learned
    p = tmp_path / "m.npz"
    save_map(p, smap)
    data = bytearray(p.read_bytes())
    mid = len(data) // 2
    data[mid : mid + 64] = b"\xff" * 64
    p.write_bytes(bytes(data))
    with pytest.raises(MapFileError, match="m.npz"):
        load_map(p)


def test_another_format_version_is_refused(learned, tmp_path):
    """A different format_version is refused, naming the key."""
    arrays = map_arrays(learned[0])
    arrays["format_version"] = np.array(99, dtype=np.int64)
    write_arrays(tmp_path / "v.npz", arrays)
    with pytest.raises(MapFileError, match="format_version"):
        load_map(tmp_path / "v.npz")


@pytest.mark.parametrize(
    ("key", "change", "message"),
    [
        ("positions", lambda a: a.__setitem__((0, 0), np.nan), "NaN"),
        ("edges", lambda a: a.__setitem__((0, 1), 10**6), "neuron indices"),
        ("c", lambda a: a.__setitem__(0, 1.5), r"\[0, 1\]"),
        ("ages", lambda a: a.__setitem__(0, -1), ">= 0"),
        ("prev_winner", None, "prev_winner"),
    ],
)
def test_bad_values_are_refused_naming_the_key(learned, tmp_path, key, change, message):
    """NaN, out-of-range indices, weights outside [0, 1] and negative ages are refused by key."""
    arrays = {k: v.copy() for k, v in map_arrays(learned[0]).items()}
    if change is None:
        arrays[key] = np.array(10**6, dtype=np.int64)
    else:
        change(arrays[key])
    write_arrays(tmp_path / "bad.npz", arrays)
    with pytest.raises(MapFileError, match=key) as err:
        load_map(tmp_path / "bad.npz")
    assert err.match(message)


def test_wrong_dtype_and_shape_are_refused(learned, tmp_path):
    """A float edge array and a w_fwd of the wrong width are refused by key."""
    base = map_arrays(learned[0])
    bad = dict(base, edges=base["edges"].astype(np.float64))
    write_arrays(tmp_path / "d.npz", bad)
    with pytest.raises(MapFileError, match="'edges'.*dtype"):
        load_map(tmp_path / "d.npz")
    bad = dict(base, w_fwd=base["w_fwd"][:, :10])
    write_arrays(tmp_path / "s.npz", bad)
    with pytest.raises(MapFileError, match="'w_fwd'.*shape"):
        load_map(tmp_path / "s.npz")


def test_missing_key_is_named(learned, tmp_path):
    """A map without its action weights is refused, naming the missing key."""
    arrays = map_arrays(learned[0])
    del arrays["w_bwd"]
    write_arrays(tmp_path / "k.npz", arrays)
    with pytest.raises(MapFileError, match="'w_bwd'.*missing"):
        load_map(tmp_path / "k.npz")


def test_pickled_object_arrays_are_never_loaded(learned, tmp_path):
    """An object array in the file is refused (allow_pickle=False), naming its key."""
    arrays = map_arrays(learned[0])
    arrays["config"] = np.array([{"evil": 1}], dtype=object)
    np.savez(tmp_path / "p.npz", **arrays)
    with pytest.raises(MapFileError, match="config"):
        load_map(tmp_path / "p.npz")


def test_bad_config_json_is_refused(learned, tmp_path):
    """A configuration that is not valid JSON or has unknown fields is refused by key."""
    arrays = map_arrays(learned[0])
    arrays["config"] = np.array('{"gwr": {"sigma": -1}}')
    write_arrays(tmp_path / "c.npz", arrays)
    with pytest.raises(MapFileError, match="config.*sigma"):
        load_map(tmp_path / "c.npz")


def test_failed_save_leaves_the_old_file_and_no_temporary(learned, tmp_path, monkeypatch):
    """If writing fails midway, the previous map file is untouched and no temporary file stays."""
    smap, _, _ = learned
    p = tmp_path / "m.npz"
    save_map(p, smap)
    before = p.read_bytes()

    def boom(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(persistence.os, "replace", boom)
    with pytest.raises(OSError):
        save_map(p, smap)
    assert p.read_bytes() == before
    assert [q.name for q in tmp_path.iterdir()] == ["m.npz"]


def test_saving_into_a_missing_folder_is_refused(learned, tmp_path):
    """save_map names a destination folder that does not exist."""
    with pytest.raises(MapFileError, match="does not exist"):
        save_map(tmp_path / "no" / "m.npz", learned[0])


def test_a_counter_beyond_int64_range_is_refused(learned, tmp_path):
    """A stored n_learned of 2^64 - 1 (uint64) is a MapFileError at load, not a crash at the next save."""
    smap, _, _ = learned
    arrays = map_arrays(smap)
    arrays["n_learned"] = np.array(np.uint64(2**64 - 1))
    write_arrays(tmp_path / "m.npz", arrays)
    with pytest.raises(MapFileError, match="n_learned"):
        load_map(tmp_path / "m.npz")


def test_a_member_declaring_more_than_it_holds_is_refused(learned, tmp_path):
    """An npy header declaring 2^60 rows is refused from the header, before any allocation."""
    import io
    import zipfile

    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, {"descr": "<f8", "fortran_order": False, "shape": (2**60, 2)})
    with zipfile.ZipFile(tmp_path / "m.npz", "w") as zf:
        zf.writestr("positions.npy", buf.getvalue() + b"\0" * 64)
    with pytest.raises(MapFileError, match="declares shape"):
        load_map(tmp_path / "m.npz")

"""Fuzzing nao_bt.model.persistence.load_map: every mutated map loads (and then saves and plans) or raises MapFileError."""

from __future__ import annotations

import io
import json
import random
import struct
import warnings
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from test_gwr import person_walk

from fuzz_support import BOMB_PEAK_BYTES, RSS_GROWTH_BYTES, fuzz_settings, outcome, peak_rss_bytes, traced_peak
from nao_bt.errors import MapFileError
from nao_bt.model.descriptors import FeatureSet
from nao_bt.model.persistence import load_map, map_arrays, save_map
from nao_bt.model.sensorimotor_map import PersonTarget, SensorimotorMap

ONE = np.array([1.0])


@pytest.fixture(scope="module")
def arrays() -> dict[str, np.ndarray]:
    """The arrays of a small learned map with one appearance set."""
    smap = SensorimotorMap()
    smap.learn_trajectory(person_walk(np.random.default_rng(5), 800))
    rng = np.random.default_rng(6)
    fs = FeatureSet(rng.uniform(0, 320, (20, 2)).astype(np.float32), rng.random((20, 128)).astype(np.float32), "sift")
    smap.observe_appearance((np.array([[150.0, 120.0]]), ONE), fs)
    return map_arrays(smap)


def _npz(arrays: dict[str, Any], compressed: bool = True) -> bytes:
    buf = io.BytesIO()
    (np.savez_compressed if compressed else np.savez)(buf, **arrays)
    return buf.getvalue()


def _use(path: Path) -> Any:
    """Load a map; if accepted, it must also save and plan without any error or warning."""
    res = load_map(path)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        save_map(path.with_name("resaved.npz"), res)
        res.plan((np.array([[60.0, 50.0]]), ONE), PersonTarget(np.array([[250.0, 190.0]]), ONE), 0.5)
    return res


def _mutant(rng: random.Random, a: np.ndarray) -> Any:
    """A hostile replacement for one array."""
    k = rng.randrange(12)
    if a.dtype.kind == "U" and k in (0, 1, 6, 9):
        return np.array(rng.choice(["", "orb", "x" * 1000, "sift\0", "float64"]))
    if k == 0:
        return a.astype(rng.choice([np.float32, np.int32, np.uint8, np.complex64, np.bool_]))
    if k == 1:
        return np.full(a.shape, rng.choice([1e308, -1e308, np.nan, np.inf, 1e30, -1.0]), np.float64)
    if k == 2:
        return np.array(rng.choice([2**63 - 1, -(2**63), -1, 0, 2**31]), np.int64)
    if k == 3:
        return a.reshape(-1) if a.ndim else np.zeros((rng.randint(0, 3),) * rng.randint(1, 3))
    if k == 4:
        return np.zeros((0,) + a.shape[1:], a.dtype) if a.ndim else np.zeros(0)
    if k == 5:
        return np.array("not a number")
    if k == 6 and a.size:
        b = a.copy().reshape(-1)
        if b.dtype.kind in "iu":
            b = b.astype(np.int64)
            b[rng.randrange(b.size)] = rng.choice([-1, 10**6, 2**40])
        elif b.dtype.kind == "f":
            with np.errstate(over="ignore"):
                b[rng.randrange(b.size)] = rng.choice([1e308, -5.0, np.nan, 7.5])
        return b.reshape(a.shape)
    if k == 7:
        return np.concatenate([a, a]) if a.ndim else a
    if k == 8:
        return np.array(np.uint64(2**64 - 1))
    if k == 9:
        return np.random.default_rng(rng.randrange(2**32)).random(a.shape) * 10.0 ** rng.randint(-3, 12)
    if k == 10:
        return np.array(["a", "b"])
    return a


def _config_mutant(rng: random.Random, text: str) -> str:
    """A hostile map config JSON."""
    data = json.loads(text)
    k = rng.randrange(6)
    sec = rng.choice(sorted(data))
    name = rng.choice(sorted(data[sec]))
    if k == 0:
        data[sec][name] = rng.choice([2**64 - 1, -1, 0, 10**30, 1e308, "x", None, [], True, 3.5])
    elif k == 1:
        return text.replace("36", "9" * rng.choice([20, 400, 5000]), 1)
    elif k == 2:
        return "[" * rng.choice([10, 1000, 100_000]) + "]" * 10
    elif k == 3:
        at = rng.randrange(len(text))
        return text[:at] + rng.choice(["{", "}", '"', ",", "\\u0000", "1e999", "NaN"]) + text[at:]
    elif k == 4:
        data[sec]["unknown"] = 1
    else:
        data[rng.choice(["gwr", "dnf", "bogus"])] = rng.choice([[], "x", {"n": 2**64 - 1}])
    return json.dumps(data)


def test_the_base_map_loads(arrays: dict[str, np.ndarray], tmp_path: Path) -> None:
    """The unmutated map of the fuzzer loads, saves and plans (so rejections come from the mutations)."""
    path = tmp_path / "m.npz"
    path.write_bytes(_npz(arrays))
    assert isinstance(_use(path), SensorimotorMap)


def test_mutated_arrays_load_or_raise_map_file_error(arrays: dict[str, np.ndarray], tmp_path: Path) -> None:
    """250 maps with hostile arrays or configs: each loads, saves and plans, or raises MapFileError naming the file."""
    rss0 = peak_rss_bytes()

    @fuzz_settings(250)
    @given(st.integers(0, 2**32 - 1))
    def run(seed: int) -> None:
        rng = random.Random(seed)
        a = dict(arrays)
        for _ in range(rng.randint(1, 3)):
            key = rng.choice(sorted(a) + ["extra"])
            if key == "config":
                a[key] = np.array(_config_mutant(rng, str(a[key])))
            elif key == "extra" or rng.random() < 0.1:
                a.pop(key, None) if rng.random() < 0.5 else a.setdefault("extra", np.zeros(3))
            else:
                a[key] = _mutant(rng, a[key])
        path = tmp_path / "m.npz"
        path.write_bytes(_npz(a, compressed=rng.random() < 0.7))
        res = outcome(_use, path, name=str(path))
        assert isinstance(res, (SensorimotorMap, MapFileError))

    run()
    assert peak_rss_bytes() - rss0 < RSS_GROWTH_BYTES


def test_mutated_bytes_load_or_raise_map_file_error(arrays: dict[str, np.ndarray], tmp_path: Path) -> None:
    """250 maps with bytes flipped, cut or zip header fields changed: each loads or raises MapFileError."""
    data0 = _npz(arrays)

    @fuzz_settings(250)
    @given(st.integers(0, 2**32 - 1))
    def run(seed: int) -> None:
        rng = random.Random(seed)
        data = bytearray(data0)
        for _ in range(rng.randint(1, 4)):
            k = rng.randrange(4)
            at = rng.randrange(len(data))
            if k == 0:
                data[at] ^= 1 << rng.randrange(8)
            elif k == 1:
                del data[at:]
                if not data:
                    data = bytearray(b"PK")
            elif k == 2:  # a header field of a local or central zip record: flags, method, sizes
                sig = data.find(rng.choice([b"PK\x03\x04", b"PK\x01\x02"]), at) if rng.random() < 0.9 else -1
                if sig >= 0:
                    off = sig + rng.choice([6, 8, 18, 22, 24]) + (2 if data[sig + 2] == 1 else 0)
                    if off + 4 <= len(data):
                        data[off:off + 4] = struct.pack("<I", rng.choice([1, 99, 12, 14, 0xFFFFFFFF, 2**31]))
            else:
                data[at:at] = bytes(rng.randrange(256) for _ in range(rng.randint(1, 16)))
        path = tmp_path / "b.npz"
        path.write_bytes(bytes(data))
        res = outcome(_use, path, name=str(path))
        assert isinstance(res, (SensorimotorMap, MapFileError))

    run()


def _member(name: str, payload: bytes, method: int = zipfile.ZIP_DEFLATED) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=method) as zf:
        zf.writestr(name, payload)
    return buf.getvalue()


def _npy_header(shape: tuple[int, ...], dtype: str = "<f8") -> bytes:
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, {"descr": dtype, "fortran_order": False, "shape": shape})
    return buf.getvalue()


def _declare_size(data: bytes, size: int) -> bytes:
    """A one-member zip with the uncompressed size in its local and central headers set to ``size``."""
    out = bytearray(data)
    for sig, off in ((b"PK\x03\x04", 22), (b"PK\x01\x02", 24)):
        i = out.find(sig)
        out[i + off:i + off + 4] = struct.pack("<I", size)
    return bytes(out)


FAMILIES = {
    "deflate bomb (declares 3 GiB)": lambda: _declare_size(_member("positions.npy", _npy_header((2**19, 4))
                                                                    + b"\0" * 2**24), 3 * 2**30),
    "member that is not npy": lambda: _member("positions.txt", b"hello"),
    "npy declaring 2^60 elements": lambda: _member("positions.npy", _npy_header((2**60, 2)) + b"\0" * 64),
    "object array": lambda: _member("positions.npy", _npy_header((2,), "|O") + b"\0" * 64),
    "bzip2 member": lambda: _member("positions.npy", _npy_header((1, 2)) + b"\0" * 16, zipfile.ZIP_BZIP2),
    "not a zip": lambda: b"this is not a map",
    "empty file": lambda: b"",
}


@pytest.mark.parametrize("family", sorted(FAMILIES))
def test_hostile_map_family_is_one_map_file_error(tmp_path: Path, family: str) -> None:
    """Each hand-made hostile map file is rejected with MapFileError naming the file, in bounded time and memory."""
    path = tmp_path / "family.npz"
    path.write_bytes(FAMILIES[family]())
    res, peak = traced_peak(load_map, path)
    assert isinstance(res, MapFileError), f"{family}: accepted"
    assert str(path) in str(res)
    assert peak < BOMB_PEAK_BYTES, f"{family}: {peak / 2**20:.0f} MiB allocated"


def test_encrypted_flag_and_corrupt_deflate_are_map_file_errors(arrays: dict[str, np.ndarray], tmp_path: Path) -> None:
    """A member flagged encrypted, and one whose deflate stream is damaged, are MapFileErrors (not zlib/Runtime errors)."""
    data = bytearray(_npz(arrays))
    enc = bytearray(data)
    for sig in (b"PK\x03\x04", b"PK\x01\x02"):
        i = enc.find(sig)
        off = i + (6 if sig == b"PK\x03\x04" else 8)
        enc[off] |= 1
    (tmp_path / "enc.npz").write_bytes(bytes(enc))
    assert isinstance(outcome(load_map, tmp_path / "enc.npz"), MapFileError)
    bad = bytearray(data)
    start = bad.find(b"PK\x03\x04") + 30 + struct.unpack("<H", bad[26:28])[0]
    bad[start:start + 40] = b"\xff" * 40
    (tmp_path / "zlib.npz").write_bytes(bytes(bad))
    assert isinstance(outcome(load_map, tmp_path / "zlib.npz"), MapFileError)


def test_positions_of_1e308_are_refused_without_numpy_warnings(arrays: dict[str, np.ndarray], tmp_path: Path) -> None:
    """Finite but absurd neuron positions (1e308 px) are a MapFileError, and no numpy warning is raised first."""
    a = dict(arrays)
    a["positions"] = np.full_like(a["positions"], 1e308)
    path = tmp_path / "far.npz"
    path.write_bytes(_npz(a))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(MapFileError, match="positions"):
            load_map(path)

"""Save and load a whole sensorimotor map as one .npz: atomic writes, validated reads, no pickle."""

from __future__ import annotations

import io
import json
import math
import os
import stat
import zipfile
import zlib
from pathlib import Path
from typing import Any

import numpy as np

from nao_bt.errors import ConfigError, MapFileError
from nao_bt.io import atomic_write_bytes
from nao_bt.limits import (MAP_APPEARANCE_SETS, MAP_CONFIG_CHARS, MAP_CONFIG_DEPTH, MAP_DESCRIPTOR_DIM, MAP_DIRECTIONS,
                           MAP_COUNT_MAX, MAP_EDGES, MAP_FILE_BYTES, MAP_MEMBER_BYTES, MAP_MEMBERS, MAP_NEURON_DESCRIPTORS,
                           MAP_NEURONS, MAP_POSITION_ABS, MAP_SET_FEATURES, MAP_STORED_SETS, MAP_TOTAL_BYTES,
                           MAP_VALUE_ABS)
from nao_bt.model.appearance import AppearanceMemory
from nao_bt.model.config import MapConfig
from nao_bt.model.graph import Graph
from nao_bt.model.sensorimotor_map import SensorimotorMap

#: Version of the file layout; load_map refuses others.
FORMAT_VERSION = 1

#: Arrays of the map itself (the appearance memory adds its own ``appearance_*`` keys).
MAP_KEYS = ("format_version", "config", "positions", "counters", "edges", "ages", "c", "w_fwd", "w_bwd",
            "dnf_u", "prev_winner", "n_samples", "n_learned")


def map_arrays(smap: SensorimotorMap) -> dict[str, np.ndarray]:
    """Everything needed to rebuild the map, as plain arrays.

    Args:
        smap: the map.

    Returns:
        Mapping key -> array: the MAP_KEYS and the appearance memory's arrays.
    """
    g = smap.graph
    w_fwd, w_bwd = g.action_weights()
    arrays: dict[str, np.ndarray] = {
        "format_version": np.array(FORMAT_VERSION, dtype=np.int64),
        "config": np.array(smap.config.to_json()),
        "positions": g.positions(),
        "counters": g.counters(),
        "edges": g.edges(),
        "ages": g.ages(),
        "c": g.weights(),
        "w_fwd": w_fwd,
        "w_bwd": w_bwd,
        "dnf_u": smap.dnf.u.copy(),
        "prev_winner": np.array(smap.prev_winner, dtype=np.int64),
        "n_samples": np.array(smap.gwr.n_samples, dtype=np.int64),
        "n_learned": np.array(smap.actions.n_learned, dtype=np.int64),
    }
    app = smap.appearance.to_arrays()
    clash = set(app) & set(arrays)
    if clash:
        raise RuntimeError(f"appearance arrays clash with map keys: {sorted(clash)}")
    arrays.update(app)
    return arrays


def _atomic_write(path: Path, data: bytes) -> None:
    """Write through a temporary file in the same folder, fsync, then rename over ``path``."""
    atomic_write_bytes(path, data)


def save_map(path: str | os.PathLike[str], smap: SensorimotorMap) -> Path:
    """Save the whole map to one .npz, atomically (a crash never leaves a half-written file).

    Args:
        path: destination file (written exactly there; its folder must exist).
        smap: the map.

    Returns:
        The path written.
    """
    p = Path(path)
    if not p.parent.is_dir():
        raise MapFileError(f"{p}: folder {p.parent} does not exist")
    buf = io.BytesIO()
    np.savez_compressed(buf, **map_arrays(smap))
    _atomic_write(p, buf.getvalue())
    return p


class _Reader:
    """Checked access to the arrays of an opened .npz, errors naming the file and the key."""

    def __init__(self, path: Path, npz: np.lib.npyio.NpzFile) -> None:
        self.path = path
        self.npz = npz
        self.cache: dict[str, np.ndarray] = {}

    def fail(self, key: str, what: str) -> MapFileError:
        return MapFileError(f"{self.path}: key {key!r}: {what}")

    def get(self, key: str) -> np.ndarray:
        if key in self.cache:
            return self.cache[key]
        if key not in self.npz.files:
            raise self.fail(key, "missing (not a nao_bt map, or written by another version)")
        try:
            a = self.npz[key]
        except _READ_ERRORS as exc:
            raise self.fail(key, f"unreadable, the file is truncated or corrupted ({exc})") from None
        self.cache[key] = a
        return a

    def array(self, key: str, dtype: type, shape: tuple[int | None, ...], finite: bool = True,
              bound: float = MAP_VALUE_ABS) -> np.ndarray:
        a = self.get(key)
        if a.dtype != np.dtype(dtype):
            raise self.fail(key, f"expected dtype {np.dtype(dtype)}, got {a.dtype}")
        if a.ndim != len(shape) or any(s is not None and s != t for s, t in zip(shape, a.shape)):
            want = "(" + ", ".join("n" if s is None else str(s) for s in shape) + ("," if len(shape) == 1 else "") + ")"
            raise self.fail(key, f"expected shape {want}, got {a.shape}")
        if finite and a.dtype.kind == "f" and not np.isfinite(a).all():
            raise self.fail(key, "contains NaN or infinite values")
        if a.dtype.kind in "fi" and a.size and float(np.max(np.abs(a))) > bound:
            raise self.fail(key, f"values of magnitude up to {float(np.max(np.abs(a))):g}; at most {bound:g} accepted")
        return a

    def scalar(self, key: str) -> int:
        a = self.get(key)
        if a.shape != () or a.dtype.kind not in "iu":
            raise self.fail(key, f"expected an integer scalar, got {a.dtype} {a.shape}")
        if not -MAP_COUNT_MAX <= int(a) <= MAP_COUNT_MAX:
            raise self.fail(key, f"{int(a)} is out of range, |value| <= {MAP_COUNT_MAX} accepted")
        return int(a)

    def text(self, key: str) -> str:
        a = self.get(key)
        if a.shape != () or a.dtype.kind != "U":
            raise self.fail(key, f"expected a string scalar, got {a.dtype} {a.shape}")
        return str(a)


def load_map(path: str | os.PathLike[str]) -> SensorimotorMap:
    """Load a map saved by save_map, checking version, keys, shapes, dtypes, values and indices.

    Args:
        path: the .npz file.

    Returns:
        The map, behaving exactly as the saved one.

    Raises:
        MapFileError: missing, truncated or corrupted file, another format version, or a key
            with the wrong shape, dtype or values (the message names the file and the key).
    """
    p = Path(path)
    try:
        st = p.stat()
    except (OSError, ValueError):
        raise MapFileError(f"{p}: no such map file") from None
    if not stat.S_ISREG(st.st_mode):
        raise MapFileError(f"{p}: expected a regular .npz map file, got a directory or special file")
    if st.st_size > MAP_FILE_BYTES:
        raise MapFileError(f"{p}: map file of {st.st_size} bytes, at most {MAP_FILE_BYTES} accepted")
    check_archive(p)
    try:
        npz = np.load(p, allow_pickle=False)
    except _READ_ERRORS as exc:
        raise MapFileError(f"{p}: not a readable .npz map, truncated or corrupted ({exc})") from None
    if not isinstance(npz, np.lib.npyio.NpzFile):
        raise MapFileError(f"{p}: expected an .npz archive of arrays, got a single array")
    with npz:
        return _load(_Reader(p, npz))


#: What reading a damaged archive raises: a bad zip, bad deflate data, an unsupported compression method
#: (NotImplementedError), the encrypted flag (RuntimeError), a bad npy header (ValueError).
_READ_ERRORS = (zipfile.BadZipFile, zlib.error, ValueError, OSError, EOFError, KeyError, NotImplementedError,
                RuntimeError, MemoryError)


def check_archive(path: Path) -> None:
    """Check a map .npz from its zip directory and npy headers before any array is read.

    Every member must be a stored or deflated, unencrypted ``.npy`` of at most MAP_MEMBER_BYTES
    (MAP_TOTAL_BYTES together), whose header declares a plain dtype and a shape that fits in the
    member's size (a decompression bomb or a shape of 2^64 - 1 elements is refused here).

    Raises:
        MapFileError: naming the file and the member.
    """
    try:
        with zipfile.ZipFile(path) as zf:
            infos = zf.infolist()
            if len(infos) > MAP_MEMBERS:
                raise MapFileError(f"{path}: {len(infos)} archive members, at most {MAP_MEMBERS} accepted")
            total = 0
            for info in infos:
                name = info.filename[:80]
                if not info.filename.endswith(".npy"):
                    raise MapFileError(f"{path}: member {name!r} is not an .npy array")
                if info.flag_bits & 0x1:
                    raise MapFileError(f"{path}: member {name!r} is encrypted")
                if info.compress_type not in (zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED):
                    raise MapFileError(f"{path}: member {name!r} uses compression method {info.compress_type}; "
                                       "only stored and deflated members are read")
                total += info.file_size
                if info.file_size > MAP_MEMBER_BYTES or total > MAP_TOTAL_BYTES:
                    raise MapFileError(f"{path}: member {name!r} unpacks to {info.file_size} bytes; at most "
                                       f"{MAP_MEMBER_BYTES} per member and {MAP_TOTAL_BYTES} in all accepted")
                with zf.open(info) as f:
                    version = np.lib.format.read_magic(f)
                    if version == (1, 0):
                        shape, _, dtype = np.lib.format.read_array_header_1_0(f)
                    else:
                        shape, _, dtype = np.lib.format.read_array_header_2_0(f)
                if dtype.hasobject:
                    raise MapFileError(f"{path}: member {name!r} holds Python objects (not accepted)")
                nbytes = math.prod(int(d) for d in shape) * dtype.itemsize
                if nbytes > info.file_size:
                    raise MapFileError(f"{path}: member {name!r} declares shape {shape} ({nbytes} bytes) but "
                                       f"holds {info.file_size} bytes")
    except MapFileError:
        raise
    except _READ_ERRORS as exc:
        raise MapFileError(f"{path}: not a readable .npz map, truncated or corrupted "
                           f"({exc.__class__.__name__}: {str(exc)[:120]})") from None


#: Integer fields of the map config that size arrays, with their largest accepted value.
_CONFIG_SIZES: dict[tuple[str, str], int] = {
    ("action", "n_directions"): MAP_DIRECTIONS, ("dnf", "n"): MAP_DIRECTIONS,
    ("gwr", "initial_capacity"): MAP_NEURONS, ("appearance", "capacity"): MAP_APPEARANCE_SETS,
    ("appearance", "max_features_per_set"): MAP_SET_FEATURES,
    ("appearance", "max_descriptors_per_neuron"): MAP_NEURON_DESCRIPTORS,
}


def _config(rd: _Reader) -> MapConfig:
    """The map's config from its JSON text, with the text's size, nesting and every number bounded first."""
    text = rd.text("config")
    if len(text) > MAP_CONFIG_CHARS:
        raise rd.fail("config", f"{len(text)} characters, at most {MAP_CONFIG_CHARS} accepted")
    depth = deepest = 0
    for ch in text:
        if ch in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif ch in "]}":
            depth -= 1
    if deepest > MAP_CONFIG_DEPTH:
        raise rd.fail("config", f"JSON nested {deepest} deep, at most {MAP_CONFIG_DEPTH} accepted")
    try:
        data = json.loads(text)
    except (ValueError, RecursionError) as exc:  # JSONDecodeError is a ValueError, and so is a 5,000-digit integer
        raise rd.fail("config", f"not valid JSON ({str(exc)[:120]})") from None
    if isinstance(data, dict):
        for sec, fields in data.items():
            if not isinstance(fields, dict):
                continue
            for name, value in fields.items():
                if isinstance(value, (int, float)) and not isinstance(value, bool):
                    hi = _CONFIG_SIZES.get((sec, name), MAP_VALUE_ABS)
                    if not abs(value) <= hi:
                        raise rd.fail("config", f"{sec}.{name}: {value!r:.40} is out of range, |value| <= {hi:g} "
                                                "accepted")
    try:
        return MapConfig.from_dict(data, where="config")
    except ConfigError as exc:
        raise rd.fail("config", str(exc)) from None


def _check_appearance(rd: _Reader, app_keys: dict[str, Any], config: MapConfig) -> None:
    """Bound the appearance memory's sizes before it is rebuilt (its own checks then see sane sizes)."""
    for key, hi in (("appearance_dim", MAP_DESCRIPTOR_DIM), ("appearance_n_neurons", MAP_NEURONS)):
        a = app_keys.get(key)
        if a is not None and a.shape == () and a.dtype.kind in "iu" and not 0 <= int(a) <= hi:
            raise rd.fail(key, f"expected an integer in [0, {hi}], got {int(a)}")
    off = app_keys.get("appearance_offsets")
    if off is not None and off.size > MAP_STORED_SETS + 1:
        raise rd.fail("appearance_offsets", f"{off.size - 1} stored sets, at most {MAP_STORED_SETS} accepted")
    dim = app_keys.get("appearance_dim")
    if off is not None and dim is not None and dim.shape == () and dim.dtype.kind in "iu":
        need = max(off.size - 1, 0) * config.appearance.max_features_per_set * max(int(dim), 1) * 4
        if need > MAP_MEMBER_BYTES:
            raise rd.fail("appearance_offsets", f"{off.size - 1} sets of up to {config.appearance.max_features_per_set}"
                                                f" descriptors would take {need} bytes; at most {MAP_MEMBER_BYTES}")
    for key, a in app_keys.items():
        if a.dtype.kind == "f" and a.size and not np.all(np.abs(a) <= MAP_VALUE_ABS):
            raise rd.fail(key, f"expected finite values of magnitude at most {MAP_VALUE_ABS:g}")


def _load(rd: _Reader) -> SensorimotorMap:
    version = rd.scalar("format_version")
    if version != FORMAT_VERSION:
        raise rd.fail("format_version", f"expected {FORMAT_VERSION}, got {version}")
    config = _config(rd)
    nd = config.action.n_directions
    pos = rd.array("positions", np.float64, (None, 2), bound=MAP_POSITION_ABS)
    m = pos.shape[0]
    if m > MAP_NEURONS:
        raise rd.fail("positions", f"{m} neurons, at most {MAP_NEURONS} accepted")
    h = rd.array("counters", np.float64, (m,))
    if (h < 0).any():
        raise rd.fail("counters", "firing counters must be >= 0")
    edges = rd.array("edges", np.int64, (None, 2))
    e = edges.shape[0]
    if e > MAP_EDGES:
        raise rd.fail("edges", f"{e} edges, at most {MAP_EDGES} accepted")
    if e:
        if edges.min() < 0 or edges.max() >= m:
            raise rd.fail("edges", f"neuron indices must be in [0, {m}), got [{edges.min()}, {edges.max()}]")
        if (edges[:, 0] >= edges[:, 1]).any():
            raise rd.fail("edges", "every edge (i, j) must have i < j")
        if np.unique(edges[:, 0] * m + edges[:, 1]).size != e:
            raise rd.fail("edges", "duplicate edges")
    ages = rd.array("ages", np.int64, (e,))
    if e and ages.min() < 0:
        raise rd.fail("ages", "edge ages must be >= 0")
    c = rd.array("c", np.float64, (e,))
    if e and (c.min() < 0.0 or c.max() > 1.0):
        raise rd.fail("c", "connection weights must be in [0, 1]")
    w_fwd = rd.array("w_fwd", np.float64, (e, nd))
    w_bwd = rd.array("w_bwd", np.float64, (e, nd))
    u = rd.array("dnf_u", np.float64, (config.dnf.n,))
    prev = rd.scalar("prev_winner")
    if not -1 <= prev < m:
        raise rd.fail("prev_winner", f"expected -1 or a neuron index in [0, {m}), got {prev}")
    n_samples = rd.scalar("n_samples")
    n_learned = rd.scalar("n_learned")
    if n_samples < 0 or n_learned < 0:
        raise rd.fail("n_samples" if n_samples < 0 else "n_learned", "expected >= 0")
    app_keys = {k: rd.get(k) for k in rd.npz.files if k.startswith("appearance_")}
    _check_appearance(rd, app_keys, config)
    try:
        appearance = AppearanceMemory.from_arrays(app_keys, config.appearance)
    except (MapFileError, ConfigError, ValueError) as exc:  # FeatureSet checks of the file's arrays
        raise MapFileError(f"{rd.path}: {exc}") from None
    owner = app_keys.get("appearance_owner")
    if owner is not None and owner.size and int(owner.max()) >= m:
        raise rd.fail("appearance_owner", f"feature sets stored at neurons >= {m} (the map has {m})")
    graph = Graph.from_arrays(pos, h, edges, ages, c, w_fwd, w_bwd)
    smap = SensorimotorMap(config, graph=graph, appearance=appearance)
    smap.dnf.u[:] = u
    smap.prev_winner = prev
    smap.gwr.n_samples = n_samples
    smap.actions.n_learned = n_learned
    return smap

"""Save and load a whole sensorimotor map as one .npz: atomic writes, validated reads, no pickle."""

from __future__ import annotations

import io
import os
import zipfile
from pathlib import Path

import numpy as np

from nao_bt.errors import ConfigError, MapFileError
from nao_bt.io import atomic_write_bytes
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
        except (zipfile.BadZipFile, ValueError, OSError, EOFError, KeyError) as exc:
            raise self.fail(key, f"unreadable, the file is truncated or corrupted ({exc})") from None
        self.cache[key] = a
        return a

    def array(self, key: str, dtype: type, shape: tuple[int | None, ...], finite: bool = True) -> np.ndarray:
        a = self.get(key)
        if a.dtype != np.dtype(dtype):
            raise self.fail(key, f"expected dtype {np.dtype(dtype)}, got {a.dtype}")
        if a.ndim != len(shape) or any(s is not None and s != t for s, t in zip(shape, a.shape)):
            want = "(" + ", ".join("n" if s is None else str(s) for s in shape) + ("," if len(shape) == 1 else "") + ")"
            raise self.fail(key, f"expected shape {want}, got {a.shape}")
        if finite and a.dtype.kind == "f" and not np.isfinite(a).all():
            raise self.fail(key, "contains NaN or infinite values")
        return a

    def scalar(self, key: str) -> int:
        a = self.get(key)
        if a.shape != () or a.dtype.kind not in "iu":
            raise self.fail(key, f"expected an integer scalar, got {a.dtype} {a.shape}")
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
    if not p.is_file():
        raise MapFileError(f"{p}: no such map file")
    try:
        npz = np.load(p, allow_pickle=False)
    except (zipfile.BadZipFile, ValueError, OSError, EOFError) as exc:
        raise MapFileError(f"{p}: not a readable .npz map, truncated or corrupted ({exc})") from None
    if not isinstance(npz, np.lib.npyio.NpzFile):
        raise MapFileError(f"{p}: expected an .npz archive of arrays, got a single array")
    with npz:
        return _load(_Reader(p, npz))


def _load(rd: _Reader) -> SensorimotorMap:
    version = rd.scalar("format_version")
    if version != FORMAT_VERSION:
        raise rd.fail("format_version", f"expected {FORMAT_VERSION}, got {version}")
    try:
        config = MapConfig.from_json(rd.text("config"), where="config")
    except ConfigError as exc:
        raise rd.fail("config", str(exc)) from None
    nd = config.action.n_directions
    pos = rd.array("positions", np.float64, (None, 2))
    m = pos.shape[0]
    h = rd.array("counters", np.float64, (m,))
    if (h < 0).any():
        raise rd.fail("counters", "firing counters must be >= 0")
    edges = rd.array("edges", np.int64, (None, 2))
    e = edges.shape[0]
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

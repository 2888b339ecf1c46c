"""What a run was made from, for metrics.json: every configuration, the input files' hashes and the package versions."""

from __future__ import annotations

import dataclasses
import hashlib
import importlib.metadata
import platform
import subprocess
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from nao_bt.model.config import MapConfig
from nao_bt.paths import ROOT, TREES_DIR

#: Packages whose versions a run records: name in metrics.json -> distribution names to try, in order.
PACKAGES: dict[str, tuple[str, ...]] = {
    "nao_bt": ("nao_bt",),
    "numpy": ("numpy",),
    "scipy": ("scipy",),
    "pybullet": ("pybullet",),
    "py_trees": ("py_trees", "py-trees"),
    "opencv": ("opencv-python-headless", "opencv-python", "opencv-contrib-python-headless", "opencv-contrib-python"),
    "meshcat": ("meshcat",),
    "yourdfpy": ("yourdfpy",),
    "pyyaml": ("pyyaml", "PyYAML"),
}


def jsonable(value: Any) -> Any:
    """A JSON-ready copy of a configuration value.

    Dataclasses become dicts of their fields (recursively), numpy arrays lists, numpy scalars
    Python numbers, tuples and sets lists, paths strings, anything else its repr; a non-finite
    float stays a float (json writes NaN and Infinity, as in the rest of metrics.json).

    Args:
        value: a dataclass instance, mapping, sequence, numpy value, path or plain value.

    Returns:
        Nested dicts, lists, strings, numbers, booleans and None.
    """
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: jsonable(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, (list, tuple, set, frozenset)):
        items = sorted(value, key=repr) if isinstance(value, (set, frozenset)) else value
        return [jsonable(v) for v in items]
    if isinstance(value, Path):
        return str(value)
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    return repr(value)


def file_sha256(path: str | Path) -> str:
    """SHA-256 of a file's bytes, as 64 hex digits."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _file_record(path: str | Path | None) -> dict[str, Any] | None:
    """A file's path as given, its absolute path and its hash (None if it is no file), or None without a path."""
    if path is None:
        return None
    p = Path(path)
    return {"path": str(p), "resolved": str(p.resolve()), "sha256": file_sha256(p) if p.is_file() else None}


def _repo_path(path: Path) -> str:
    """A path relative to the checkout when it lies inside it, else absolute."""
    p = path.resolve()
    try:
        return str(p.relative_to(ROOT))
    except ValueError:
        return str(p)


def package_versions() -> dict[str, str | None]:
    """Versions of Python and of every package in PACKAGES (None where one is not installed)."""
    out: dict[str, str | None] = {"python": platform.python_version()}
    for name, dists in PACKAGES.items():
        out[name] = None
        for dist in dists:
            try:
                out[name] = importlib.metadata.version(dist)
                break
            except importlib.metadata.PackageNotFoundError:
                continue
    return out


def source_revision(root: Path = ROOT) -> dict[str, Any]:
    """The git commit of the checkout nao_bt runs from, and whether it has local changes (None outside git)."""
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True,
                                timeout=10)
        if commit.returncode != 0:
            return {"commit": None, "dirty": None}
        status = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=root,
                                capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return {"commit": None, "dirty": None}
    return {"commit": commit.stdout.strip(), "dirty": bool(status.stdout.strip()) if status.returncode == 0 else None}


def tree_files(task: str | None = None) -> dict[str, str]:
    """SHA-256 of every tree file in trees/ and of a task's own tree file: path (relative to the checkout) -> hash."""
    paths = sorted(TREES_DIR.glob("*.xml"))
    if task is not None and task.endswith(".xml"):
        paths.append(Path(task))
    return {_repo_path(p): file_sha256(p) for p in paths if p.is_file()}


def run_config(session: Any, protocol: Any, command_line: Mapping[str, Any], world_path: str | Path,
               model_preset: str | None = None) -> dict[str, Any]:
    """The full configuration of a finished run (metrics.json's "config").

    Args:
        session: the run's Session (its map, tracker, feature extractor, world and pacing).
        protocol: the run's Protocol (its ProtocolConfig as the run used it, e.g. after --time).
        command_line: the command-line values (task, seed, quick, person_trials, time, map,
            query_image, realtime, ...); the map and query image paths are recorded with their hashes.
        world_path: the world file the run was built from.
        model_preset: the label of the model's configuration (--model: "paper", "tuned", a YAML
            file; "loaded map" for a map keeping its own), or None.

    Returns:
        A JSON-ready dict: model (MapConfig of the map on the blackboard, or the configuration a
        new map is made with), model_preset, tracker (TrackerConfig), features (FeatureConfig), protocol
        (ProtocolConfig), world (path, sha256, rates), trees (path -> sha256), command_line,
        map_file and query_image (path, sha256), source (git commit), versions.
    """
    smap = session.map
    model = smap.config if smap is not None else (getattr(protocol, "map_config", None) or MapConfig())
    world = session.world
    cl = dict(command_line)
    return {
        "model": jsonable(model),
        "model_source": "blackboard map" if smap is not None else "the configuration a new map is made with (no map was made)",
        "model_preset": model_preset,
        "tracker": jsonable(session.tracker.config),
        "features": jsonable(session.extractor.config),
        "protocol": jsonable(protocol.config),
        "world": {**(_file_record(world_path) or {}), "rates": jsonable(world.config.rates)},
        "trees": tree_files(str(cl.get("task")) if cl.get("task") is not None else None),
        "command_line": jsonable(cl),
        "map_file": _file_record(cl.get("map")),
        "query_image": _file_record(cl.get("query_image")),
        "source": source_revision(),
        "versions": package_versions(),
    }

"""Tests of the run's recorded configuration (nao_bt/experiment/run_config.py)."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from nao_bt.experiment.run_config import file_sha256, jsonable, package_versions
from nao_bt.model.config import MapConfig


@dataclass(frozen=True)
class Inner:
    centre: tuple[float, float] = (160.0, 120.0)
    weights: np.ndarray = field(default_factory=lambda: np.array([0.5, 1.5]))


@dataclass(frozen=True)
class Outer:
    inner: Inner = field(default_factory=Inner)
    count: np.int64 = np.int64(3)
    where: Path = Path("worlds/home.yaml")


def test_jsonable_turns_nested_dataclasses_and_numpy_into_plain_json() -> None:
    """Nested dataclasses become dicts, arrays and tuples lists, numpy scalars numbers, paths strings."""
    out = jsonable(Outer())
    assert out == {"inner": {"centre": [160.0, 120.0], "weights": [0.5, 1.5]}, "count": 3,
                   "where": "worlds/home.yaml"}
    json.dumps(out)  # no default= needed


def test_map_config_round_trips_through_its_record() -> None:
    """The recorded MapConfig rebuilds the same configuration (a run's model can be made again from it)."""
    cfg = MapConfig()
    assert MapConfig.from_dict(json.loads(json.dumps(jsonable(cfg)))) == cfg


def test_file_hash_changes_with_the_content(tmp_path: Path) -> None:
    """Two files differing in one byte have different hashes; the same bytes the same hash."""
    a, b, c = tmp_path / "a", tmp_path / "b", tmp_path / "c"
    a.write_bytes(b"world: 1\n")
    b.write_bytes(b"world: 2\n")
    c.write_bytes(b"world: 1\n")
    assert file_sha256(a) == file_sha256(c) != file_sha256(b)
    assert len(file_sha256(a)) == 64


def test_package_versions_name_python_and_the_installed_packages() -> None:
    """The versions hold Python's and numpy's (installed here), as strings."""
    v = package_versions()
    assert v["python"].count(".") == 2 and v["numpy"] == np.__version__

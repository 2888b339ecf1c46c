"""Tests for the main job's command line (python -m nao_bt.run): bad input, outputs, determinism."""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys
from pathlib import Path

from nao_bt.paths import HOME_WORLD, ROOT


def _run(args: list[str]) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "nao_bt.run", *args], capture_output=True, text=True,
                          cwd=ROOT, timeout=600)


def test_missing_world_exits_2_without_traceback(tmp_path: Path) -> None:
    """A missing world file gives one clear line naming it, exit 2, and no output folder."""
    out = tmp_path / "out"
    r = _run([str(tmp_path / "nope.yaml"), "--out", str(out)])
    assert r.returncode == 2
    assert "nope.yaml" in r.stderr and "Traceback" not in r.stderr
    assert not out.exists()


def test_unknown_task_exits_2(tmp_path: Path) -> None:
    """An unknown --task is rejected before anything runs."""
    r = _run([str(HOME_WORLD), "--task", "dance", "--out", str(tmp_path / "o")])
    assert r.returncode == 2 and "--task" in r.stderr


def test_corrupt_map_exits_2_and_keeps_earlier_run(tmp_path: Path) -> None:
    """A corrupted --map file exits 2 and leaves an earlier run's files untouched."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "metrics.json").write_text('{"earlier": true}')
    bad = tmp_path / "map.npz"
    bad.write_bytes(b"PK\x03\x04 this is not a map")
    r = _run([str(HOME_WORLD), "--map", str(bad), "--out", str(out)])
    assert r.returncode == 2 and "map.npz" in r.stderr
    assert json.loads((out / "metrics.json").read_text()) == {"earlier": True}


def test_unreadable_query_image_exits_2(tmp_path: Path) -> None:
    """A query image that is not an image exits 2 naming the file."""
    img = tmp_path / "book.png"
    img.write_text("not a png")
    r = _run([str(HOME_WORLD), "--task", "find_object", "--query-image", str(img), "--out", str(tmp_path / "o")])
    assert r.returncode == 2 and "book.png" in r.stderr


def test_metrics_record_the_full_configuration(tmp_path: Path) -> None:
    """A finished run's metrics.json holds the model, tracker, feature and protocol configuration, inputs and versions."""
    out = tmp_path / "run"
    r = _run([str(HOME_WORLD), "--task", "learn_map", "--time", "2", "--seed", "3", "--out", str(out)])
    assert r.returncode == 0, r.stderr[-2000:]
    metrics = json.loads((out / "metrics.json").read_text())
    cfg = metrics["config"]
    assert {"gwr", "action", "dnf", "planning"} <= set(cfg["model"])
    assert "calibration" in cfg["tracker"] and "n_features" in cfg["features"]
    assert cfg["protocol"]["learn_time"] == 2.0  # the ProtocolConfig the run used, --time applied
    assert cfg["command_line"]["seed"] == 3 and cfg["command_line"]["task"] == "learn_map"
    assert cfg["world"]["sha256"] == hashlib.sha256(HOME_WORLD.read_bytes()).hexdigest()
    assert all(cfg["versions"][k] for k in ("python", "numpy", "scipy", "pybullet", "py_trees", "opencv"))
    assert {"trees/learn_map.xml", "trees/go_to_person.xml"} <= set(cfg["trees"])
    assert metrics["pacing"]["late_ticks"] == 0 and metrics["pacing"]["realtime"] is False
    assert "map" in metrics and "trials" in metrics  # the earlier fields stay


def test_a_bad_fault_option_exits_2_before_anything_runs(tmp_path: Path) -> None:
    """A --fault with an unknown key is rejected with a line naming --fault and the key, and no output folder."""
    out = tmp_path / "out"
    r = _run([str(HOME_WORLD), "--fault", "camera_dropout:at=3,lenght=2", "--out", str(out)])
    assert r.returncode == 2 and "--fault" in r.stderr and "lenght" in r.stderr
    assert "Traceback" not in r.stderr and not out.exists()

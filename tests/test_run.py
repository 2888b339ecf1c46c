"""Tests for the main job's command line (python -m nao_bt.run): bad input, outputs, determinism."""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys
from pathlib import Path

import pytest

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
    assert (out / "map_growth.png").read_bytes()[:4] == b"\x89PNG"  # learn_map draws its coverage over time


def fake_run(folder: Path, label: str) -> Path:
    """A folder holding a run's metrics.json that says which run it is."""
    folder.mkdir()
    (folder / "metrics.json").write_text(json.dumps({"run": label}))
    return folder


def run_label(folder: Path) -> str:
    """Which fake run a folder holds."""
    return json.loads((folder / "metrics.json").read_text())["run"]


def test_partial_results_go_beside_an_earlier_run(tmp_path: Path) -> None:
    """An interrupted run into an --out holding a run lands in OUT-interrupted-*, the earlier run untouched."""
    from nao_bt.cli.run import _finish

    out = fake_run(tmp_path / "out", "A")
    dest, kept = _finish(fake_run(tmp_path / ".stage", "B"), out, complete=False)
    assert run_label(out) == "A" and kept is None
    assert dest.parent == tmp_path and dest.name.startswith("out-interrupted-") and run_label(dest) == "B"


def test_complete_run_keeps_the_earlier_one_as_previous(tmp_path: Path) -> None:
    """A complete run into an --out holding a run becomes --out; the earlier run moves to OUT-previous-*."""
    from nao_bt.cli.run import _finish

    out = fake_run(tmp_path / "out", "A")
    dest, kept = _finish(fake_run(tmp_path / ".stage", "B"), out, complete=True)
    assert dest == out and run_label(out) == "B"
    assert kept is not None and kept.name.startswith("out-previous-") and run_label(kept) == "A"
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["out", kept.name])


def test_runs_moved_aside_in_the_same_second_get_distinct_names(tmp_path: Path) -> None:
    """Three interrupted runs in a row into one --out each get their own OUT-interrupted-* folder."""
    from nao_bt.cli.run import _finish

    out = fake_run(tmp_path / "out", "A")
    dests = [_finish(fake_run(tmp_path / f".stage{k}", f"B{k}"), out, complete=False)[0] for k in range(3)]
    assert len(set(dests)) == 3 and sorted(run_label(d) for d in dests) == ["B0", "B1", "B2"]


def test_results_fill_an_empty_out(tmp_path: Path) -> None:
    """Partial results go into an existing empty --out itself, not beside it."""
    from nao_bt.cli.run import _finish

    (tmp_path / "out").mkdir()
    dest, kept = _finish(fake_run(tmp_path / ".stage", "B"), tmp_path / "out", complete=False)
    assert dest == tmp_path / "out" and run_label(dest) == "B" and kept is None


def test_out_that_is_a_file_is_refused_before_anything_is_created(tmp_path: Path) -> None:
    """An --out naming a regular file is a ConfigError, and no stage or lock appears beside it."""
    from nao_bt.cli.run import _open_stage
    from nao_bt.errors import ConfigError

    (tmp_path / "out").write_text("a file")
    with pytest.raises(ConfigError, match="not a folder"):
        _open_stage(tmp_path / "out")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_a_complete_run_into_a_used_out_keeps_the_earlier_run(tmp_path: Path) -> None:
    """python -m nao_bt.run into an --out holding a run: exit 0, the new run there, the earlier one in OUT-previous-*."""
    out = fake_run(tmp_path / "out", "A")
    r = _run([str(HOME_WORLD), "--task", "learn_map", "--time", "1", "--out", str(out)])
    assert r.returncode == 0, r.stderr[-2000:]
    assert json.loads((out / "metrics.json").read_text())["complete"] is True
    (kept,) = tmp_path.glob("out-previous-*")
    assert run_label(kept) == "A" and str(kept) in r.stdout
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_out_inside_a_file_is_one_config_error(tmp_path: Path) -> None:
    """An --out whose parent is a regular file is a ConfigError naming --out, not an OSError traceback."""
    from nao_bt.cli.run import _open_stage
    from nao_bt.errors import ConfigError

    (tmp_path / "file").write_text("x")
    with pytest.raises(ConfigError, match="--out"):
        _open_stage(tmp_path / "file" / "out")


def test_a_bad_fault_option_exits_2_before_anything_runs(tmp_path: Path) -> None:
    """A --fault with an unknown key is rejected with a line naming --fault and the key, and no output folder."""
    out = tmp_path / "out"
    r = _run([str(HOME_WORLD), "--fault", "camera_dropout:at=3,lenght=2", "--out", str(out)])
    assert r.returncode == 2 and "--fault" in r.stderr and "lenght" in r.stderr
    assert "Traceback" not in r.stderr and not out.exists()

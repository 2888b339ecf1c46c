"""Tests for the main job's command line (python -m nao_bt.run): bad input, outputs, determinism."""

from __future__ import annotations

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

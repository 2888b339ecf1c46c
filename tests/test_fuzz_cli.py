"""The command lines on rejected inputs: exit code 2, exactly one line on stderr, pre-existing outputs untouched."""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
HOME = ROOT / "worlds" / "home.yaml"


def _run(module: str, *args: str | Path, cwd: Path) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    return subprocess.run([sys.executable, "-m", module, *map(str, args)], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=120)


def _tree_digest(folder: Path) -> dict[str, str]:
    """Every file below folder (and its siblings' names) -> sha256, to prove nothing changed."""
    out = {str(p.relative_to(folder.parent)): hashlib.sha256(p.read_bytes()).hexdigest()
           for p in folder.parent.rglob("*") if p.is_file()}
    out.update({str(p.relative_to(folder.parent)): "dir" for p in folder.parent.rglob("*") if p.is_dir()})
    return out


@pytest.fixture()
def place(tmp_path: Path) -> Path:
    """A folder with a previous run's outputs, a good map-like file and hostile inputs."""
    prev = tmp_path / "out"
    prev.mkdir()
    (prev / "metrics.json").write_text('{"complete": true}\n')
    (tmp_path / "old_map.npz").write_bytes(b"PK-old-map-bytes")
    (tmp_path / "cell10.yaml").write_text("room: {width: 4, depth: 4}\noccupancy: {cell_size: 10}\n")
    (tmp_path / "deep.yaml").write_text("room: " + "[" * 1000 + "]" * 1000 + "\n")
    (tmp_path / "bad.csv").write_text("t,x,y\n0,1e300,-1e300\n1,0,0\n")
    (tmp_path / "good.csv").write_text("t,x,y\n0,10,10\n0.1,11,10\n0.2,12,10\n")
    (tmp_path / "bad.npz").write_bytes(b"PK\x03\x04" + b"\0" * 64)
    (tmp_path / "bad.xml").write_text('<root BTCPP_format="4"><BehaviorTree ID="M">' + "<Sequence>" * 500
                                      + "</Sequence>" * 500 + "</BehaviorTree></root>")
    (tmp_path / "bad.png").write_bytes(b"\x89PNG\r\n\x1a\n" + b"\0" * 32)
    return tmp_path


CASES = {
    "run: occupancy.cell_size 10": ("nao_bt.run", "cell10.yaml", "--out", "out"),
    "run: 1,000-level nesting": ("nao_bt.run", "deep.yaml", "--out", "out"),
    "run: corrupt map": ("nao_bt.run", HOME, "--task", "go_to_person", "--map", "bad.npz", "--out", "out"),
    "run: bad query image": ("nao_bt.run", HOME, "--task", "find_object", "--query-image", "bad.png", "--out", "out"),
    "run: unknown option": ("nao_bt.run", HOME, "--bogus", "--out", "out"),
    "learn: 1e300 coordinates": ("nao_bt.learn", "bad.csv", "--out", "old_map.npz", "--no-progress"),
    "learn: --out is a folder": ("nao_bt.learn", "good.csv", "--out", "out", "--no-progress"),
    "run: --out name too long": ("nao_bt.run", HOME, "--out", "o" * 300),
    "run: negative seed": ("nao_bt.run", HOME, "--seed", "-1", "--out", "out"),
    "view: corrupt map": ("nao_bt.view", "bad.npz", "--html", "out/view.html"),
    "preview: bad world": ("nao_bt.preview", "cell10.yaml", "--out", "out"),
    "tree: 500-deep nesting": ("nao_bt.tree", "bad.xml", "--dot", "out/t.dot"),
    "results: bad world": ("nao_bt.results", "--world", "cell10.yaml", "--runs", "out", "--out", "out/results.md"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_rejected_input_is_one_line_exit_2_and_touches_nothing(place: Path, case: str) -> None:
    """A rejected input exits 2 with one stderr line, and the previous outputs are byte-identical, nothing added."""
    before = _tree_digest(place / "out")
    res = _run(*CASES[case][:1], *CASES[case][1:], cwd=place)
    lines = res.stderr.splitlines()
    assert res.returncode == 2, res.stderr[-2000:]
    assert len(lines) == 1, res.stderr[-2000:]
    assert lines[0].startswith("error: ")
    assert _tree_digest(place / "out") == before

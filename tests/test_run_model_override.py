"""Tests for python -m nao_bt.run --model-override (the MapConfig a sweep cell learns its map with)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from nao_bt.paths import HOME_WORLD, ROOT


def _run(args: list[str]) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "nao_bt.run", *args], capture_output=True, text=True,
                          cwd=ROOT, timeout=600)


def test_unknown_override_field_exits_2_naming_it(tmp_path: Path) -> None:
    """A misspelt MapConfig field in --model-override exits 2 naming the option and the field; nothing is written."""
    out = tmp_path / "o"
    r = _run([str(HOME_WORLD), "--task", "learn_map", "--time", "1", "--out", str(out),
              "--model-override", '{"planning": {"discont": 0.8}}'])
    assert r.returncode == 2 and "--model-override" in r.stderr and "discont" in r.stderr
    assert "Traceback" not in r.stderr and not out.exists()


def test_override_reaches_the_learned_map_and_metrics(tmp_path: Path) -> None:
    """A run with a changed discount learns its map with it: metrics.json's model and command line show 0.8."""
    out = tmp_path / "run"
    r = _run([str(HOME_WORLD), "--task", "learn_map", "--time", "2", "--out", str(out),
              "--model-override", '{"planning": {"discount": 0.8}, "gwr": {"a_t": 0.75}}'])
    assert r.returncode == 0, r.stderr[-2000:]
    cfg = json.loads((out / "metrics.json").read_text())["config"]
    assert cfg["model"]["planning"]["discount"] == 0.8 and cfg["model"]["gwr"]["a_t"] == 0.75
    assert cfg["command_line"]["model_override"] == {"planning": {"discount": 0.8}, "gwr": {"a_t": 0.75}}

"""Tests of python -m nao_bt.run --model: the preset of a learned map, of a loaded map, and in metrics.json."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from bt_fakes import corridor_map

from nao_bt.model.config import MapConfig, PlanningConfig
from nao_bt.model.persistence import load_map, save_map
from nao_bt.paths import HOME_WORLD, ROOT


def _run(args: list[str]) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "nao_bt.run", str(HOME_WORLD), *args], capture_output=True,
                          text=True, cwd=ROOT, timeout=600)


@pytest.fixture(scope="module")
def saved_map(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A small map (a corridor walk in the ceiling image) saved with the planning discount 0.7."""
    smap = corridor_map()
    smap.config = MapConfig(planning=PlanningConfig(discount=0.7))  # its own configuration, saved with it
    return save_map(tmp_path_factory.mktemp("map") / "corridor.npz", smap)


def _metrics(out: Path) -> dict:
    return json.loads((out / "metrics.json").read_text())


def test_a_map_learned_with_model_paper_uses_the_printed_values(tmp_path: Path) -> None:
    """learn_map --model paper learns with Table A3's tau_1 = 0.3; metrics.json names the preset."""
    out = tmp_path / "run"
    r = _run(["--task", "learn_map", "--time", "2", "--model", "paper", "--out", str(out)])
    assert r.returncode == 0, r.stderr[-2000:]
    cfg = _metrics(out)["config"]
    assert cfg["model_preset"] == "paper" and cfg["model"]["obstacle"]["tau_1"] == 0.3
    assert cfg["command_line"]["model"] == "paper"
    assert load_map(out / "map.npz").config.obstacle.tau_1 == 0.3


def test_model_replaces_a_loaded_maps_configuration_and_keeps_its_state(saved_map: Path, tmp_path: Path) -> None:
    """--map with --model paper runs on the map's neurons with the paper's configuration, not the map's discount 0.7."""
    out = tmp_path / "run"
    r = _run(["--task", "go_to_person", "--person-trials", "1", "--time", "1", "--map", str(saved_map),
              "--model", "paper", "--out", str(out)])
    assert r.returncode == 0, r.stderr[-2000:]
    m = _metrics(out)
    assert m["config"]["model_preset"] == "paper" and m["config"]["model"]["obstacle"]["tau_1"] == 0.3
    assert m["config"]["model"]["planning"]["discount"] != 0.7
    after = load_map(out / "map.npz")
    np.testing.assert_array_equal(after.graph.positions(), load_map(saved_map).graph.positions())


def test_without_model_a_loaded_map_keeps_its_configuration(saved_map: Path, tmp_path: Path) -> None:
    """--map without --model runs with the map's own discount 0.7, labelled 'loaded map'."""
    out = tmp_path / "run"
    r = _run(["--task", "go_to_person", "--person-trials", "1", "--time", "1", "--map", str(saved_map),
              "--out", str(out)])
    assert r.returncode == 0, r.stderr[-2000:]
    cfg = _metrics(out)["config"]
    assert cfg["model_preset"] == "loaded map" and cfg["model"]["planning"]["discount"] == 0.7


def test_time_is_each_go_to_person_trials_budget(saved_map: Path, tmp_path: Path) -> None:
    """--time 1.5 with --task go_to_person ends each trial after 1.5 s simulated (not the default 120 s)."""
    out = tmp_path / "run"
    r = _run(["--task", "go_to_person", "--person-trials", "1", "--time", "1.5", "--map", str(saved_map),
              "--out", str(out)])
    assert r.returncode == 0, r.stderr[-2000:]
    trials = _metrics(out)["trials"]
    assert len(trials) == 1 and trials[0]["time_to_goal"] == pytest.approx(1.5, abs=0.11)


def test_unknown_model_exits_2_with_one_line(tmp_path: Path) -> None:
    """A misspelt preset exits 2 naming --model, without a traceback, and writes nothing."""
    out = tmp_path / "o"
    r = _run(["--task", "learn_map", "--time", "1", "--model", "papr", "--out", str(out)])
    assert r.returncode == 2 and "--model" in r.stderr and "Traceback" not in r.stderr and not out.exists()

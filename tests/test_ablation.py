"""Tests of python -m nao_bt.results --ablation: the grid of departures, its sweep and docs/ablation.md."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
from bt_fakes import corridor_map

from nao_bt.cli.ablation import run_ablation
from nao_bt.cli.common import run_main
from nao_bt.cli.results import main, parse_args
from nao_bt.experiment.ablation import ablation_cells, variants
from nao_bt.experiment.sweep import OUT_TOKEN, PYTHON_TOKEN
from nao_bt.model.persistence import save_map
from nao_bt.paths import HOME_WORLD


@dataclass(frozen=True)
class Dep:
    """A departure as preset_departures() gives them."""

    section: str
    field: str
    paper_value: Any
    tuned_value: Any
    reason: str


TAU = Dep("obstacle", "tau_1", 0.3, 0.8, "faster blocking")
UPHILL = Dep("action", "uphill_only", False, True, "uphill only")

#: A stand-in for nao_bt.run: ten trials of the cell's task, all successful for tuned as it is, 2 of 10 otherwise.
FAKE_RUN = """
import json, os, sys
out, task, preset, overrides = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4]
os.makedirs(out, exist_ok=True)
good = preset == "tuned" and overrides == "{}"
name = "find_object:book" if task == "find_object" else task
trials = [{"task": name, "success": good or k % 5 == 0, "spl": 0.9 if good else 0.4, "time_to_goal": 30.0}
          for k in range(10)]
with open(os.path.join(out, "metrics.json"), "w") as f:
    json.dump({"complete": True, "trials": trials}, f)
"""


def fake_command(cell: Any) -> list[str]:
    return [PYTHON_TOKEN, "-c", FAKE_RUN, OUT_TOKEN, cell.task, str(cell.preset), json.dumps(dict(cell.overrides))]


def test_variants_switch_each_departure_back_from_tuned_and_forward_from_paper() -> None:
    """Two departures give tuned, paper, two tuned variants with the printed values and two paper ones with tuned's."""
    vs = variants([TAU, UPHILL])
    assert [v.preset for v in vs] == ["tuned", "paper", "tuned", "tuned", "paper", "paper"]
    assert [v.overrides for v in vs[2:]] == [(("obstacle.tau_1", 0.3),), (("action.uphill_only", False),),
                                              (("obstacle.tau_1", 0.8),), (("action.uphill_only", True),)]
    assert vs[0].overrides == vs[1].overrides == ()


def test_the_grid_is_variants_by_tasks_by_seeds_with_distinct_folders() -> None:
    """Six variants x two tasks x three seeds give 36 cells, each with its own folder."""
    pairs = ablation_cells(HOME_WORLD, [1, 2, 3], ["go_to_person", "find_object"], variants([TAU, UPHILL]))
    assert len(pairs) == 36 and len({c.folder_name() for _, c in pairs}) == 36


def test_page_gives_intervals_and_names_the_departure_that_matters(tmp_path: Path) -> None:
    """With 10/10 for tuned and 2/10 when tau_1 is printed (disjoint intervals) the page shows both and lists it."""
    out = tmp_path / "ablation.md"
    args = parse_args(["--ablation", "--seeds", "1", "--tasks", "go_to_person,find_object",
                       "--runs", str(tmp_path / "runs"), "--out", str(out)])
    assert run_ablation(args, departures=[TAU], command=fake_command) == 0
    text = out.read_text()
    assert "| tuned | 10 | 100 % (10/10) [72, 100] % | base |" in text
    assert "| tuned, obstacle.tau_1 printed | 10 | 20 % (2/10) [6, 51] % | -80 | yes |" in text
    assert "## find_object: success" in text and "## Narrow path" not in text
    assert "- tuned, obstacle.tau_1 printed (faster blocking), go_to_person: success diff [pp] -80" in text


@pytest.mark.parametrize("argv", [["--ablation", "--tasks", "go_to_persn"], ["--map", "m.npz"],
                                  ["--ablation", "--time", "-1"]])
def test_bad_ablation_options_exit_2(argv: list[str], tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """An unknown task, --map without --ablation or a negative --time exits 2 with one line."""
    code = run_main(main, [*argv, "--runs", str(tmp_path / "r"), "--out", str(tmp_path / "a.md"), "--summarize-only"])
    assert code == 2 and "error:" in capsys.readouterr().err and not (tmp_path / "a.md").exists()


def test_a_tiny_real_grid_runs_each_preset_with_its_configuration(tmp_path: Path) -> None:
    """On one saved map with 1 s trials, the tuned and paper cells run nao_bt.run with tau_1 0.8 and 0.3."""
    map_file = save_map(tmp_path / "corridor.npz", corridor_map())
    runs = tmp_path / "runs"
    args = parse_args(["--ablation", "--seeds", "1", "--tasks", "go_to_person", "--person-trials", "1", "--time", "1",
                       "--map", str(map_file), "--runs", str(runs), "--out", str(tmp_path / "ablation.md")])
    assert run_ablation(args, departures=[]) == 0
    tau = {}
    for v, cell in ablation_cells(HOME_WORLD, [1], ["go_to_person"], variants([]), 1, 1.0, map_file):
        m = json.loads((runs / cell.folder_name() / "metrics.json").read_text())
        tau[v.name] = m["config"]["model"]["obstacle"]["tau_1"]
        assert len(m["trials"]) == 1
    assert tau == {"tuned": 0.8, "paper": 0.3}
    assert "| tuned | 1 | " in (tmp_path / "ablation.md").read_text()


EDGES = Dep("action", "learn_all_winner_edges", True, False, "walked edge only")


def test_per_seed_maps_are_filled_in_and_learning_variants_learn_their_own() -> None:
    """A --map naming {preset} and {seed} gives each cell its own map; a variant switching map learning gets none."""
    pairs = ablation_cells(HOME_WORLD, [3], ["go_to_person"], variants([TAU, EDGES]), map_file="m/{preset}-{seed}.npz")
    maps = {v.name: c.map for v, c in pairs}
    assert maps["tuned"] == Path("m/tuned-3.npz").resolve() and maps["paper"] == Path("m/paper-3.npz").resolve()
    assert maps["tuned, obstacle.tau_1 printed"] == Path("m/tuned-3.npz").resolve()
    assert maps["tuned, action.learn_all_winner_edges printed"] is None


def test_departures_and_directions_select_a_part_of_the_grid(tmp_path: Path) -> None:
    """--departures obstacle.tau_1 --directions back runs tuned, paper and tuned with tau_1 printed only."""
    out = tmp_path / "ablation.md"
    args = parse_args(["--ablation", "--seeds", "1", "--tasks", "go_to_person", "--departures", "obstacle.tau_1",
                       "--directions", "back", "--runs", str(tmp_path / "runs"), "--out", str(out)])
    assert run_ablation(args, departures=[TAU, UPHILL], command=fake_command) == 0
    text = out.read_text()
    assert "| tuned, obstacle.tau_1 printed |" in text
    assert "uphill_only printed |" not in text and "paper, obstacle.tau_1 tuned |" not in text
    assert "1 of the 4 switched variants were run" in text


def test_an_unknown_departure_is_a_config_error_naming_the_option(tmp_path: Path,
                                                                 capsys: pytest.CaptureFixture[str]) -> None:
    """--departures naming a field that is not a departure exits 2 naming --departures."""
    code = run_main(main, ["--ablation", "--departures", "obstacle.tau_9", "--runs", str(tmp_path / "r"),
                           "--out", str(tmp_path / "a.md"), "--summarize-only"])
    assert code == 2 and "--departures" in capsys.readouterr().err

"""Tests for nao_bt.experiment.sweep (spec, cells, runner, tables) and python -m nao_bt.sweep."""

from __future__ import annotations

import csv
import json
import os
import sys
from pathlib import Path

import pytest

from nao_bt.cli.common import run_main
from nao_bt.cli.sweep import main as sweep_main
from nao_bt.errors import ConfigError
from nao_bt.experiment.sweep import OUT_TOKEN, PYTHON_TOKEN, STATE_FILE, Cell, load_spec, mean_ci, run_sweep, wilson
from nao_bt.paths import HOME_WORLD

#: A stand-in for nao_bt.run: writes a complete metrics.json with one trial per seed (success on even
#: seeds, SPL = seed / 10), or fails with exit 3 and a message for the seeds listed in argv[3].
FAKE_RUN = """
import json, os, sys
out, seed, fail = sys.argv[1], int(sys.argv[2]), json.loads(sys.argv[3])
if seed in fail:
    sys.stderr.write("starting\\nboom: seed %d broke\\n" % seed)
    sys.exit(3)
os.makedirs(out, exist_ok=True)
trial = {"task": "go_to_person", "success": seed % 2 == 0, "spl": seed / 10, "time_to_goal": 10.0 + seed}
with open(os.path.join(out, "metrics.json"), "w") as f:
    json.dump({"complete": True, "sim_time_s": 1.0, "trials": [trial], "map": {"neurons": seed}}, f)
"""


def fake_command(fail: tuple[int, ...] = ()):
    """A cell command that runs FAKE_RUN instead of nao_bt.run."""
    return lambda cell: [PYTHON_TOKEN, "-c", FAKE_RUN, OUT_TOKEN, str(cell.seed), json.dumps(list(fail))]


def cells(seeds: range | list[int], **kw: object) -> list[Cell]:
    """go_to_person cells on the home world, one per seed."""
    return [Cell(world=HOME_WORLD, seed=s, task="go_to_person", **kw) for s in seeds]


def read_csv(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def write_spec(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "spec.yaml"
    p.write_text(text.replace("HOME", str(HOME_WORLD)), encoding="utf-8")
    return p


# ----------------------------------------------------------------------------------------- spec

def test_spec_gives_one_cell_per_combination(tmp_path: Path) -> None:
    """Two model values x three seeds x two tasks give twelve cells with distinct folder names."""
    spec = load_spec(write_spec(tmp_path, "worlds: [HOME]\nseeds: 1-3\ntasks: [learn_map, go_to_person]\n"
                                          "model:\n  planning: {discount: [0.8, 0.9]}\n  gwr: {a_t: 0.6}\n"))
    grid = spec.cells()
    assert len(grid) == 12 and len({c.folder_name() for c in grid}) == 12
    assert {dict(c.overrides)["planning.discount"] for c in grid} == {0.8, 0.9}
    assert all(dict(c.overrides)["gwr.a_t"] == 0.6 for c in grid)


def test_spec_paths_are_taken_from_the_spec_folder(tmp_path: Path) -> None:
    """The out folder of a spec is relative to the spec file's folder."""
    spec = load_spec(write_spec(tmp_path, "worlds: [HOME]\nseeds: [4, 7]\nout: results/a\n"))
    assert spec.out == (tmp_path / "results" / "a").resolve() and spec.seeds == (4, 7)


@pytest.mark.parametrize(("text", "field"), [
    ("worlds: [HOME]\nseeds: 1-2\ntsks: [learn_map]\n", "tsks"),
    ("worlds: [HOME]\nseeds: one-two\n", "seeds"),
    ("worlds: [nowhere.yaml]\nseeds: 1\n", "worlds[0]"),
    ("worlds: [HOME]\nseeds: 1\ntasks: [go_to_persn]\n", "tasks[0]"),
    ("worlds: [HOME]\nseeds: 1\nmodel: {planning: {discont: [0.8]}}\n", "model.planning.discont"),
    ("worlds: [HOME]\nseeds: 1\nmodel: {planning: {discount: [0.8, 1.5]}}\n", "model.planning.discount"),
    ("worlds: [HOME]\nseeds: 1\nperson_trials: 0\n", "person_trials"),
    ("seeds: 1\n", "worlds"),
])
def test_spec_errors_name_the_file_and_the_field(tmp_path: Path, text: str, field: str) -> None:
    """A bad spec is a ConfigError naming the spec file and the offending field."""
    with pytest.raises(ConfigError) as info:
        load_spec(write_spec(tmp_path, text))
    assert "spec.yaml" in str(info.value) and field in str(info.value)


def test_bad_spec_exits_2_with_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """python -m nao_bt.sweep on a bad spec exits 2 with one error line and no traceback."""
    spec = write_spec(tmp_path, "worlds: [HOME]\nseeds: 1\nquick: maybe\n")
    assert run_main(sweep_main, [str(spec)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error:") and "quick" in err[0]


def test_ray_without_ray_installed_is_a_config_error(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    """--ray when Ray cannot be imported exits 2 with a line saying how to install it."""
    monkeypatch.setitem(sys.modules, "ray", None)
    spec = write_spec(tmp_path, "worlds: [HOME]\nseeds: 1\n")
    assert run_main(sweep_main, [str(spec), "--ray", "local"]) == 2
    assert "pip install -e '.[ray]'" in capsys.readouterr().err


# --------------------------------------------------------------------------------------- cells

def test_cell_command_passes_the_model_override_as_sections() -> None:
    """A cell with a dotted override runs nao_bt.run with --model-override as JSON sections of fields."""
    argv = Cell(world=HOME_WORLD, seed=3, task="learn_map", overrides=(("planning.discount", 0.8),), time=5.0).command()
    i = argv.index("--model-override")
    assert json.loads(argv[i + 1]) == {"planning": {"discount": 0.8}}
    assert argv[argv.index("--seed") + 1] == "3" and argv[argv.index("--time") + 1] == "5.0"


# -------------------------------------------------------------------------------------- runner

def test_failed_cell_is_recorded_and_the_others_finish(tmp_path: Path) -> None:
    """A cell that exits 3 is recorded with its exit code and last stderr line; the other cells complete."""
    res = run_sweep(cells([1, 2, 3]), tmp_path, jobs=2, command=fake_command(fail=(2,)), progress=False)
    state = json.loads((tmp_path / STATE_FILE).read_text())["cells"]
    bad = state["home-go_to_person-seed2"]
    assert res.failed == ["home-go_to_person-seed2"]
    assert bad["status"] == "failed" and bad["exit_code"] == 3 and "boom: seed 2 broke" in bad["stderr_tail"]
    assert [state[f"home-go_to_person-seed{s}"]["status"] for s in (1, 3)] == ["complete", "complete"]


def test_rerun_skips_complete_cells_and_resumes_the_rest(tmp_path: Path) -> None:
    """After a sweep, a rerun only runs the cell whose metrics.json says it did not finish (an interrupted run)."""
    run_sweep(cells([1, 2, 3]), tmp_path, jobs=2, command=fake_command(), progress=False)
    (tmp_path / "home-go_to_person-seed3" / "metrics.json").write_text('{"complete": false, "trials": []}')
    res = run_sweep(cells([1, 2, 3]), tmp_path, jobs=2, command=fake_command(), progress=False)
    assert res.ran == ["home-go_to_person-seed3"] and sorted(res.skipped) == ["home-go_to_person-seed1",
                                                                               "home-go_to_person-seed2"]


def test_a_folder_made_with_other_parameters_is_a_config_error(tmp_path: Path) -> None:
    """Reusing a sweep folder with the same cells but another time budget is refused before anything runs."""
    run_sweep(cells([1]), tmp_path, jobs=1, command=fake_command(), progress=False)
    with pytest.raises(ConfigError, match="other parameters"):
        run_sweep(cells([1], time=9.0), tmp_path, jobs=1, command=fake_command(), progress=False)


def test_trial_table_has_one_row_per_trial_with_the_cell_parameters(tmp_path: Path) -> None:
    """trials.csv holds each cell's trial with its seed, task and model override as columns."""
    grid = [Cell(world=HOME_WORLD, seed=s, task="go_to_person", overrides=(("planning.discount", d),))
            for d in (0.8, 0.9) for s in (1, 2)]
    run_sweep(grid, tmp_path, jobs=2, command=fake_command(), progress=False)
    rows = read_csv(tmp_path / "trials.csv")
    assert sorted((r["seed"], r["model.planning.discount"], r["task"], r["experiment"]) for r in rows) == [
        ("1", "0.8", "go_to_person", "go_to_person"), ("1", "0.9", "go_to_person", "go_to_person"),
        ("2", "0.8", "go_to_person", "go_to_person"), ("2", "0.9", "go_to_person", "go_to_person")]


def test_summary_pools_seeds_per_cell_group(tmp_path: Path) -> None:
    """summary.csv has one row per override value, pooling its two seeds (one success in two trials)."""
    grid = [Cell(world=HOME_WORLD, seed=s, task="go_to_person", overrides=(("planning.discount", d),))
            for d in (0.8, 0.9) for s in (1, 2)]
    run_sweep(grid, tmp_path, jobs=2, command=fake_command(), progress=False)
    rows = read_csv(tmp_path / "summary.csv")
    assert sorted(r["model.planning.discount"] for r in rows) == ["0.8", "0.9"]
    assert all(r["trials"] == "2" and r["successes"] == "1" for r in rows)


# -------------------------------------------------------------------------------------- tables

def test_wilson_interval_matches_the_textbook_case() -> None:
    """The Wilson 95 % interval of 5 successes in 10 trials is about [0.237, 0.763]."""
    lo, hi = wilson(5, 10)
    assert lo == pytest.approx(0.2366, abs=1e-3) and hi == pytest.approx(0.7634, abs=1e-3)


def test_mean_ci_uses_student_t() -> None:
    """The 95 % interval of the mean of 1, 2, 3 is 2 +- 2.484 (t = 4.303 with 2 degrees of freedom)."""
    m, half, n = mean_ci([1.0, 2.0, 3.0, float("nan")])
    assert (m, n) == (2.0, 3) and half == pytest.approx(4.3027 / 3 ** 0.5, abs=1e-3)


# ------------------------------------------------------------------------- real cells, pool and Ray

def _real_grid() -> list[Cell]:
    return [Cell(world=HOME_WORLD, seed=s, task="learn_map", time=3.0) for s in (1, 2)]


def _figures(out: Path) -> list[tuple[str, ...]]:
    keep = ("cell", "seed", "complete", "sim_time_s", "map.neurons", "map.edges", "map.coverage")
    return sorted(tuple(r[k] for k in keep) for r in read_csv(out / "cells.csv"))


@pytest.fixture(scope="module")
def pool_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Two real nao_bt.run learn_map cells (3 s simulated) on the local process pool."""
    out = tmp_path_factory.mktemp("pool")
    res = run_sweep(_real_grid(), out, jobs=2, progress=False)
    assert not res.failed, res.state
    return out


def test_real_cells_write_their_folders(pool_run: Path) -> None:
    """Each real cell's folder holds nao_bt.run's metrics.json (complete) and the cell's cell.json."""
    for s in (1, 2):
        folder = pool_run / f"home-learn_map-seed{s}"
        assert json.loads((folder / "metrics.json").read_text())["complete"] is True
        assert json.loads((folder / "cell.json").read_text())["params"]["seed"] == s


def test_local_ray_gives_the_same_rows_as_the_process_pool(pool_run: Path, tmp_path: Path) -> None:
    """The same real grid on a local Ray instance gives the same cell figures as on the process pool."""
    if os.environ.get("CI"):
        import ray  # noqa: F401  (CI installs the ray extra: this test must run there)
    else:
        pytest.importorskip("ray")
    res = run_sweep(_real_grid(), tmp_path, jobs=2, ray="local", progress=False)
    assert not res.failed, res.state
    assert _figures(tmp_path) == _figures(pool_run)


def test_example_spec_is_valid() -> None:
    """sweeps/discount.yaml (the README's example) loads: 2 discounts x 5 seeds of go_to_person on the home world."""
    from nao_bt.paths import ROOT

    spec = load_spec(ROOT / "sweeps" / "discount.yaml")
    assert len(spec.cells()) == 10 and spec.worlds == (HOME_WORLD,)

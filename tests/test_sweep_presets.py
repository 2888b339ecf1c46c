"""Tests of the sweep's model-preset axis (presets: in a spec, Cell.preset -> nao_bt.run --model) and Cell.map."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from nao_bt.errors import ConfigError
from nao_bt.experiment.sweep import Cell, load_spec
from nao_bt.paths import HOME_WORLD


def write_spec(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "spec.yaml"
    p.write_text(text.replace("HOME", str(HOME_WORLD)), encoding="utf-8")
    return p


def test_presets_axis_multiplies_the_grid_and_reaches_the_command_line(tmp_path: Path) -> None:
    """Two presets x two seeds give four cells with distinct folders, each passing its preset as --model."""
    spec = load_spec(write_spec(tmp_path, "worlds: [HOME]\nseeds: [1, 2]\ntasks: [go_to_person]\n"
                                          "presets: [paper, tuned]\n"))
    grid = spec.cells()
    assert len(grid) == 4 and len({c.folder_name() for c in grid}) == 4
    for c in grid:
        argv = c.command()
        assert argv[argv.index("--model") + 1] == c.preset and c.params()["preset"] == c.preset
    assert {c.preset for c in grid} == {"paper", "tuned"}


def test_a_preset_file_is_taken_from_the_spec_folder(tmp_path: Path) -> None:
    """A YAML preset named in a spec is resolved against the spec's folder and checked by loading it."""
    (tmp_path / "mine.yaml").write_text('{"planning": {"discount": 0.8}}\n', encoding="utf-8")
    spec = load_spec(write_spec(tmp_path, "worlds: [HOME]\nseeds: 1\npresets: [mine.yaml]\n"))
    assert spec.presets == (str((tmp_path / "mine.yaml").resolve()),)
    assert "mine" in spec.cells()[0].folder_name()


@pytest.mark.parametrize(("text", "field"), [
    ("presets: [papr]\n", "presets[0]"),
    ("presets: [paper, paper]\n", "presets"),
    ("presets: [nowhere.yaml]\n", "presets[0]"),
])
def test_bad_presets_name_the_field(tmp_path: Path, text: str, field: str) -> None:
    """An unknown preset, a repeated one or a missing file is a ConfigError naming the spec and the field."""
    with pytest.raises(ConfigError, match="spec.yaml: " + re.escape(field)):
        load_spec(write_spec(tmp_path, "worlds: [HOME]\nseeds: 1\n" + text))


def test_a_spec_without_presets_passes_no_model_option(tmp_path: Path) -> None:
    """Without presets: a cell runs nao_bt.run's default model (no --model) and its parameters have no preset."""
    cell = load_spec(write_spec(tmp_path, "worlds: [HOME]\nseeds: 1\n")).cells()[0]
    assert "--model" not in cell.command() and "preset" not in cell.params()


def test_cell_map_reaches_the_command_line(tmp_path: Path) -> None:
    """A cell with a map passes it as --map and records it in its parameters."""
    m = tmp_path / "m.npz"
    cell = Cell(world=HOME_WORLD, seed=1, task="go_to_person", map=m)
    argv = cell.command()
    assert argv[argv.index("--map") + 1] == str(m.resolve()) and cell.params()["map"] == str(m.resolve())

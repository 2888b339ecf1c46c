"""Tests for nao_bt.preview: the world-designer's check command."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest

from nao_bt.cli.common import run_main
from nao_bt.cli.preview import main, occupancy_picture
from nao_bt.paths import HOME_WORLD


def test_bad_world_exits_2_without_writing(tmp_path: Path) -> None:
    """A world with an unknown key exits 2 with a message naming file and field, and writes nothing."""
    bad = tmp_path / "bad.yaml"
    bad.write_text("room: {width: 4, depth: 4, wdith: 3}\n", encoding="utf-8")
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "nao_bt.preview", str(bad), "--out", str(out)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert "bad.yaml: room.wdith: unknown key" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert not out.exists()


def test_missing_world_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A world file that does not exist exits 2 and names it."""
    code = run_main(main, [str(tmp_path / "none.yaml"), "--out", str(tmp_path / "o")])
    assert code == 2
    assert "none.yaml: world file not found" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_home_preview_writes_three_pictures(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The home world's preview writes ceiling, head and occupancy PNGs and prints size and speed."""
    out = tmp_path / "prev"
    assert run_main(main, [str(HOME_WORLD), "--out", str(out), "--seconds", "0.3"]) == 0
    printed = capsys.readouterr().out
    assert "5.00 m x 6.00 m" in printed and "x real time" in printed
    ceiling = cv2.imread(str(out / "ceiling.png"))
    head = cv2.imread(str(out / "head.png"))
    occ = cv2.imread(str(out / "occupancy.png"))
    assert ceiling.shape == (240, 320, 3) and head.shape == (240, 320, 3)
    nx, ny = round(5.0 / 0.05), round(6.0 / 0.05)  # the home's cells at 5 cm, 4 px each, two panels
    assert occ.shape == (ny * 4 + 20, 2 * nx * 4 + 10, 3)
    assert ceiling.std() > 10 and head.std() > 10


def test_occupancy_picture_marks_person_only_cells() -> None:
    """Cells free for the person but not the robot are amber in the right panel; the start is red on the left."""
    robot = np.zeros((4, 5), bool)
    person = np.zeros((4, 5), bool)
    person[1, 2] = True
    img = occupancy_picture(robot, person, np.zeros((4, 5), bool), (0, 0), scale=4)
    right = img[20:, 5 * 4 + 10:]
    row = (4 - 1 - 1) * 4 + 2  # row 0 of the grid is the south edge, drawn at the bottom
    assert tuple(right[row, 2 * 4 + 2]) == (255, 200, 60)
    assert tuple(img[20 + 3 * 4 + 2, 2]) == (220, 0, 0)


def test_photos_option_writes_one_loadable_query_per_object(tmp_path: Path) -> None:
    """--photos writes photos/<object>.png for every world object, each accepted as a query image."""
    from nao_bt.perception.features import load_query_image
    from nao_bt.sim.loader import load_world

    out = tmp_path / "prev"
    assert run_main(main, [str(HOME_WORLD), "--out", str(out), "--seconds", "0.1", "--photos"]) == 0
    names = {o.name for o in load_world(HOME_WORLD).objects}
    written = {f.stem for f in (out / "photos").glob("*.png")}
    assert written == names
    img = load_query_image(out / "photos" / "book.png")
    assert img.shape == (240, 320, 3) and img.std() > 10

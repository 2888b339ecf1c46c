"""Tests for a world file's changing layout (nao_bt.sim.layout): object candidates, narrow-path tests and the late obstacle."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import pytest

from nao_bt.paths import WORLDS_DIR
from nao_bt.sim.loader import load_world
from test_loader import error_of, minimal, write

OBSTACLE = {"name": "basket", "kind": "box", "position": [0.0, 1.2], "size": [0.6, 0.4, 0.4]}


def with_layout(**extra: Any) -> dict[str, Any]:
    """The loader tests' minimal world with extra top-level keys."""
    w = minimal()
    w.update(extra)
    return w


def test_candidates_load_in_both_forms(tmp_path: Path) -> None:
    """A bare [x, y] keeps the object's support; a mapping moves it to another support at the given yaw."""
    w = with_layout()
    w["objects"][0]["candidates"] = [[1.1, 0.9], {"support": "table", "position": [-1.0, -1.1], "yaw": 90},
                                     {"support": "stool"}]
    book = load_world(write(tmp_path, w)).objects[0]
    assert len(book.placements) == 4 and book.placements[0] == book.placement
    same, table, stool = book.placements[1:]
    assert same.support == "crate" and (same.x, same.y) == (1.1, 0.9) and same.z == pytest.approx(0.4 + 0.1)
    assert table.support == "table" and table.z == pytest.approx(0.7 + 0.1) and table.yaw == pytest.approx(math.pi / 2)
    assert (stool.x, stool.y) == (-1.0, 1.0) and stool.z == pytest.approx(0.45 + 0.1)


@pytest.mark.parametrize(("candidate", "field", "expected"), [
    ([3.0, 3.0], "objects[0].candidates[0]", "not on 'crate'"),
    ({"support": "sofa"}, "objects[0].candidates[0].support", "expected one of"),
    ({"support": "floor"}, "objects[0].candidates[0]", "missing key 'position'"),
    ({"support": "table", "positon": [-1.0, -1.0]}, "objects[0].candidates[0].positon", "did you mean 'position'"),
    ([1.0, 1.0], "objects[0].candidates[0]", "same placement as the position"),
    ({"support": "floor", "position": [1.98, 0.0]}, "objects[0].candidates[0].position", "outside the room"),
])
def test_bad_candidate_names_its_field(tmp_path: Path, candidate: Any, field: str, expected: str) -> None:
    """A candidate off its support, on an unknown support, without a position, misspelt or repeated is rejected by field."""
    w = with_layout()
    w["objects"][0]["candidates"] = [candidate]
    msg = error_of(tmp_path, w)
    assert f"{field}:" in msg and expected in msg


def test_placements_of_two_objects_must_keep_apart(tmp_path: Path) -> None:
    """An object's candidate next to where another object may stand is rejected, naming both fields."""
    w = with_layout()
    w["objects"].append({"name": "cup", "shape": "cylinder", "size": [0.09, 0.09, 0.11], "support": "table",
                         "position": [-1.2, -1.0], "candidates": [{"support": "crate", "position": [1.05, 1.0]}]})
    msg = error_of(tmp_path, w)
    assert "objects[1].candidates[0]:" in msg and "objects[0].position" in msg


def test_floor_candidate_may_not_block_the_robots_start(tmp_path: Path) -> None:
    """A floor candidate where the robot starts is rejected at the robot's start field."""
    w = with_layout()
    w["objects"].append({"name": "plant", "shape": "cylinder", "size": [0.4, 0.4, 0.7], "position": [1.5, -1.5],
                         "candidates": [[0.1, 0.0]]})
    msg = error_of(tmp_path, w)
    assert "robot:" in msg and "object 'plant' at candidates[0]" in msg


def test_narrow_path_list_and_late_obstacle_load(tmp_path: Path) -> None:
    """A list of tests loads in order with the late-obstacle flag; the obstacle is a furniture entry kept apart."""
    w = with_layout(narrow_path=[{"start": [0.0, -1.0, 90], "person": [0.5, 0.5]},
                                 {"start": [1.5, -1.5, 180], "person": [-1.5, 0.5], "late_obstacle": True}],
                    late_obstacle=OBSTACLE)
    cfg = load_world(write(tmp_path, w))
    assert [t.late_obstacle for t in cfg.narrow_path] == [False, True]
    assert cfg.narrow_path[1].start == pytest.approx((1.5, -1.5, math.pi))
    assert cfg.late_obstacle.name == "basket" and cfg.late_obstacle.size == (0.6, 0.4, 0.4)
    assert "basket" not in {f.name for f in cfg.furniture}


@pytest.mark.parametrize(("layout", "field", "expected"), [
    ({"narrow_path": [{"start": [0.0, -1.0, 90], "person": [0.5, 0.5], "late_obstacle": True}]},
     "narrow_path[0].late_obstacle", "no late_obstacle"),
    ({"narrow_path": [{"start": [0.0, -1.0, 90], "person": [0.5, 0.5]}], "late_obstacle": OBSTACLE},
     "late_obstacle", "no narrow_path test is marked"),
    ({"narrow_path": [{"start": [0.0, 1.2, 0], "person": [0.5, 0.5], "late_obstacle": True}],
      "late_obstacle": OBSTACLE}, "narrow_path[0].start", "furniture 'basket'"),
    ({"narrow_path": [{"start": [0.0, -1.0, 90]}]}, "narrow_path[0]", "missing key 'person'"),
    ({"narrow_path": [{"start": [0.0, -1.0, 90], "person": [0.5, 0.5]}],
      "late_obstacle": dict(OBSTACLE, name="crate")}, "late_obstacle.name", "used twice"),
    ({"narrow_path": [{"start": [0.0, -1.0, 90], "person": [0.5, 0.5], "late_obstacle": True}],
      "late_obstacle": dict(OBSTACLE, kind="wardrobe")}, "late_obstacle.kind", "expected one of"),
    ({"narrow_path": [{"start": [0.0, -1.0, 90], "person": [0.5, 0.5], "late_obstacle": True}],
      "late_obstacle": dict(OBSTACLE, position=[0.0, 0.1])}, "late_obstacle", "the robot's start"),
])
def test_bad_narrow_path_or_obstacle_names_its_field(tmp_path: Path, layout: dict, field: str, expected: str) -> None:
    """Inconsistent tests and obstacles (unmatched flag, start inside the obstacle, bad entry) are rejected by field."""
    msg = error_of(tmp_path, with_layout(**layout))
    assert f"{field}:" in msg and expected in msg


def test_single_mapping_is_one_test(tmp_path: Path) -> None:
    """The single-test form narrow_path: {start, person} still loads as one test without the obstacle."""
    cfg = load_world(write(tmp_path, with_layout(narrow_path={"start": [0.0, -1.0, 90], "person": [0.5, 0.5]})))
    assert len(cfg.narrow_path) == 1 and not cfg.narrow_path[0].late_obstacle


def test_home_keeps_its_fig7_trial_as_test_1() -> None:
    """home.yaml's first narrow-path test is the single trial it had before (start and person unchanged)."""
    cfg = load_world(WORLDS_DIR / "home.yaml")
    first = cfg.narrow_path[0]
    assert first.start == pytest.approx((0.45, 1.8, math.radians(-150))) and first.person == (-1.4, 1.95)
    assert not first.late_obstacle and any(t.late_obstacle for t in cfg.narrow_path)


@pytest.mark.parametrize("path", sorted(WORLDS_DIR.glob("*.yaml")), ids=lambda p: p.name)
def test_narrow_path_tests_have_a_way_only_the_person_takes(path: Path) -> None:
    """In every shipped world each plain test's person way is at least 0.5 m shorter than the robot's; an obstacle test's robot way grows but exists."""
    import dataclasses

    from nao_bt.sim.world import occupancy_grids

    cfg = load_world(path)
    grids = occupancy_grids(cfg)
    blocked = None if cfg.late_obstacle is None else occupancy_grids(
        dataclasses.replace(cfg, furniture=(*cfg.furniture, cfg.late_obstacle)))
    for test in cfg.narrow_path:
        start, person = test.start[:2], test.person
        robot = grids["robot"].path_length(start, person)
        if test.late_obstacle:
            around = blocked["robot"].path_length(start, person)
            assert math.isfinite(around) and around > robot + 0.2
        else:
            assert math.isfinite(robot) and robot > grids["person"].path_length(start, person) + 0.5

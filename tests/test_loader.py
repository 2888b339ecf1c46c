"""Tests for nao_bt.sim.loader (and the footprint helpers of nao_bt.sim.config): loading worlds and rejecting bad world files with clear messages."""

from __future__ import annotations

import copy
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from nao_bt.errors import ConfigError
from nao_bt.paths import WORLDS_DIR
from nao_bt.sim.config import distance_to_polygon, reserved_colour_mask
from nao_bt.sim.loader import load_world

TEXTURE = WORLDS_DIR / "textures" / "book_cover.png"


def minimal() -> dict[str, Any]:
    """A small valid world: a 4 x 4 m room with one box and one object."""
    return {
        "name": "mini",
        "room": {"width": 4.0, "depth": 4.0},
        "furniture": [
            {"name": "crate", "kind": "box", "position": [1.0, 1.0], "size": [0.5, 0.5, 0.4],
             "colour": [0.3, 0.4, 0.5]},
            {"name": "stool", "kind": "cylinder", "position": [-1.0, 1.0], "size": [0.4, 0.4, 0.45]},
            {"name": "table", "kind": "table", "position": [-1.0, -1.0], "size": [0.8, 0.6, 0.7]},
        ],
        "objects": [
            {"name": "book", "shape": "box", "size": [0.15, 0.04, 0.2], "support": "crate",
             "position": [1.0, 1.0], "texture": "tex.png", "graspable": True},
        ],
        "robot": {"x": 0.0, "y": 0.0, "yaw": 90},
    }


def write(tmp_path: Path, world: dict[str, Any] | str, name: str = "w.yaml") -> Path:
    """Write a world (dict or raw text) next to a copy of a texture; returns its path."""
    folder = tmp_path / "world"
    folder.mkdir(exist_ok=True)
    (folder / "tex.png").write_bytes(TEXTURE.read_bytes())
    path = folder / name
    path.write_text(world if isinstance(world, str) else yaml.safe_dump(world), encoding="utf-8")
    return path


def error_of(tmp_path: Path, world: dict[str, Any] | str) -> str:
    """The ConfigError message load_world gives for a world."""
    path = write(tmp_path, world)
    with pytest.raises(ConfigError) as info:
        load_world(path)
    msg = str(info.value)
    assert str(path) in msg, "the message names the file"
    return msg


@pytest.mark.parametrize("path", sorted(WORLDS_DIR.glob("*.yaml")), ids=lambda p: p.name)
def test_every_shipped_world_loads(path: Path) -> None:
    """Every world file in worlds/ loads and has a room with positive size."""
    cfg = load_world(path)
    assert cfg.room.width > 0 and cfg.room.depth > 0


def test_minimal_world_loads_with_derived_heights(tmp_path: Path) -> None:
    """An object standing on furniture gets its centre at the support height plus half its height."""
    cfg = load_world(write(tmp_path, minimal()))
    book = cfg.objects[0]
    assert book.z == pytest.approx(0.4 + 0.1)
    assert cfg.robot.yaw == pytest.approx(math.pi / 2)
    assert book.texture is not None and book.texture.is_file()


def test_home_has_the_papers_objects_and_gap() -> None:
    """The home world has book, bottle, docking station (>= 6 textured objects) and a 25 cm sofa/tea-table gap."""
    cfg = load_world(WORLDS_DIR / "home.yaml")
    names = {o.name for o in cfg.objects}
    assert {"book", "bottle", "docking_station"} <= names
    assert sum(o.texture is not None for o in cfg.objects) >= 6
    sofa, table = cfg.furniture_named("sofa"), cfg.furniture_named("tea_table")
    gap = (sofa.y - sofa.size[1] / 2) - (table.y + table.size[1] / 2)
    assert gap == pytest.approx(0.25, abs=1e-9)


def test_missing_file(tmp_path: Path) -> None:
    """A missing world file gives a ConfigError naming it."""
    path = tmp_path / "nope.yaml"
    with pytest.raises(ConfigError, match="nope.yaml: world file not found"):
        load_world(path)


def test_yaml_syntax_error_gives_line(tmp_path: Path) -> None:
    """A YAML syntax error names the line where the parser stopped."""
    msg = error_of(tmp_path, "room:\n  width: 4\n  depth: [4, 5\nrobot: {}\n")
    assert "line 4" in msg and "YAML syntax error" in msg


def test_unknown_key_suggests_closest(tmp_path: Path) -> None:
    """A misspelt key is reported with its path and the closest valid name."""
    w = minimal()
    w["furniture"][1]["colur"] = [0.2, 0.2, 0.2]
    msg = error_of(tmp_path, w)
    assert "furniture[1].colur" in msg and "did you mean 'colour'" in msg


def test_unknown_key_in_external_section(tmp_path: Path) -> None:
    """Keys of the cameras' own config are checked too (with a suggestion)."""
    w = minimal()
    w["cameras"] = {"ceiling": {"hieght": 2.5}}
    msg = error_of(tmp_path, w)
    assert "cameras.ceiling.hieght" in msg and "'height'" in msg


def test_yaml_boolean_key_is_explained(tmp_path: Path) -> None:
    """A key YAML 1.1 reads as a boolean (on:) gets an explanation, not a bare 'unknown key'."""
    text = yaml.safe_dump(minimal()).replace("support: crate", "on: crate")
    assert "on: crate" in text
    msg = error_of(tmp_path, text)
    assert "objects[0].True" in msg and "boolean" in msg


def test_wrong_type(tmp_path: Path) -> None:
    """A string where a number belongs names the field and what was expected."""
    w = minimal()
    w["room"]["width"] = "wide"
    msg = error_of(tmp_path, w)
    assert "room.width: expected a number" in msg


def test_non_positive_size(tmp_path: Path) -> None:
    """A size with a negative or zero entry is rejected with the list shown."""
    w = minimal()
    w["furniture"][2]["size"] = [1, -2, 0.5]
    msg = error_of(tmp_path, w)
    assert "furniture[2].size: expected 3 positive numbers, got [1, -2, 0.5]" in msg


def test_robot_start_inside_furniture(tmp_path: Path) -> None:
    """A robot starting within its clearance of furniture is rejected, naming the piece."""
    w = minimal()
    w["robot"] = {"x": 1.0, "y": 0.6}  # 0.15 m from the crate's edge, clearance 0.17 m
    msg = error_of(tmp_path, w)
    assert "robot" in msg and "crate" in msg and "clearance" in msg


def test_robot_start_outside_room(tmp_path: Path) -> None:
    """A robot starting outside the floor is rejected."""
    w = minimal()
    w["robot"] = {"x": 2.5, "y": 0.0}
    msg = error_of(tmp_path, w)
    assert "robot.x" in msg and "outside the room" in msg


def test_missing_texture(tmp_path: Path) -> None:
    """A texture that does not exist is rejected with the path looked for."""
    w = minimal()
    w["objects"][0]["texture"] = "missing.png"
    msg = error_of(tmp_path, w)
    assert "objects[0].texture" in msg and "does not exist" in msg


def test_texture_escaping_world_folder(tmp_path: Path) -> None:
    """A texture path leading out of the world's folder is rejected even when the file exists."""
    (tmp_path / "outside.png").write_bytes(TEXTURE.read_bytes())
    w = minimal()
    w["objects"][0]["texture"] = "../outside.png"
    msg = error_of(tmp_path, w)
    assert "objects[0].texture" in msg and "leaves the world's folder" in msg


@pytest.mark.parametrize("colour", [[1.0, 0.45, 0.0], [0.95, 0.05, 0.9], [0.1, 0.9, 0.95]])
def test_reserved_tracker_colours_rejected(tmp_path: Path, colour: list[float]) -> None:
    """Furniture painted like the shirt or the head marker is rejected."""
    w = minimal()
    w["furniture"][0]["colour"] = colour
    msg = error_of(tmp_path, w)
    assert "furniture[0].colour" in msg and "reserved" in msg


def test_reserved_mask_allows_ordinary_colours() -> None:
    """Greyish browns, dark reds, blues, greys and yellow are not reserved colours."""
    ok = np.array([[0.45, 0.38, 0.33], [0.6, 0.1, 0.15], [0.2, 0.3, 0.6], [0.5, 0.5, 0.5], [0.94, 0.78, 0.12]])
    assert not reserved_colour_mask(ok).any()


def test_object_not_on_its_support(tmp_path: Path) -> None:
    """An object placed beside the furniture it claims to stand on is rejected."""
    w = minimal()
    w["objects"][0]["position"] = [0.0, 0.0]
    msg = error_of(tmp_path, w)
    assert "objects[0].position" in msg and "not on 'crate'" in msg


def test_camera_faster_than_control(tmp_path: Path) -> None:
    """A camera rate above the control rate is rejected (at most one frame per tick)."""
    w = minimal()
    w["cameras"] = {"head": {"rate_hz": 20}}
    msg = error_of(tmp_path, w)
    assert "cameras.head.rate_hz" in msg


def test_physics_rate_multiple_of_control(tmp_path: Path) -> None:
    """A physics rate that is not a whole multiple of the control rate is rejected."""
    w = minimal()
    w["rates"] = {"physics_hz": 235, "control_hz": 10}
    msg = error_of(tmp_path, w)
    assert "rates.physics_hz" in msg and "multiple" in msg


def test_external_config_validation_is_wrapped(tmp_path: Path) -> None:
    """A value the camera module rejects comes back as a ConfigError naming file and section."""
    w = minimal()
    w["cameras"] = {"ceiling": {"model": "orthographic"}}
    msg = error_of(tmp_path, w)
    assert "cameras.ceiling" in msg and "fisheye" in msg


def test_wall_object_snaps_to_wall(tmp_path: Path) -> None:
    """A picture near the east wall is moved flat onto it and turned to face the room."""
    w = minimal()
    w["objects"].append({"name": "pic", "shape": "box", "size": [0.5, 0.02, 0.4], "support": "wall",
                         "position": [1.9, 0.0, 0.8]})
    pic = load_world(write(tmp_path, w)).objects[1]
    assert pic.x == pytest.approx(2.0 - 0.01)
    assert pic.yaw == pytest.approx(-math.pi / 2)  # local -y (the front) points to -x, into the room


def test_distance_to_polygon() -> None:
    """Distance to a unit square is 0 inside and the Euclidean gap outside."""
    sq = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    assert distance_to_polygon((0.5, 0.5), sq) == 0.0
    assert distance_to_polygon((2.0, 0.5), sq) == pytest.approx(1.0)
    assert distance_to_polygon((2.0, 2.0), sq) == pytest.approx(math.sqrt(2.0))


def test_loader_does_not_mutate_input(tmp_path: Path) -> None:
    """Loading the same file twice gives equal configs (no hidden state)."""
    w = minimal()
    path = write(tmp_path, copy.deepcopy(w))
    assert load_world(path) == load_world(path)


def test_named_starts_and_narrow_path(tmp_path: Path) -> None:
    """Named starts and the narrow-path trial load with yaw in radians; a start inside furniture is rejected."""
    w = minimal()
    w["starts"] = {"corner": [-1.5, 1.5, 180]}
    w["narrow_path"] = {"start": [0.0, -1.0, 90], "person": [0.5, 0.5]}
    cfg = load_world(write(tmp_path, w))
    assert cfg.starts["corner"] == pytest.approx((-1.5, 1.5, math.pi))
    assert cfg.narrow_path[0].person == (0.5, 0.5) and not cfg.narrow_path[0].late_obstacle
    w["starts"] = {"bad": [1.0, 1.0, 0]}
    msg = error_of(tmp_path, w)
    assert "starts.bad" in msg and "crate" in msg


def test_trajectory_csv_checked_at_load(tmp_path: Path) -> None:
    """A trajectory CSV with a point outside the room is rejected when the world loads, naming the CSV's line."""
    w = minimal()
    w["person"] = {"trajectory_csv": "walk.csv"}
    path = write(tmp_path, w)
    (path.parent / "walk.csv").write_text("t,x,y\n0,0,0\n1,9,0\n", encoding="utf-8")
    with pytest.raises(ConfigError) as info:
        load_world(path)
    msg = str(info.value)
    assert str(path) in msg and "person.trajectory_csv" in msg and "walk.csv:3" in msg


# ---------------------------------------------------------------------------------------- person.distractor
def test_distractor_option_is_parsed(tmp_path: Path) -> None:
    """person.distractor loads into the person's DistractorConfig with its colours, speeds and entry time."""
    w = minimal()
    w["person"] = {"distractor": {"enabled": True, "trousers_color": [0.2, 0.6, 0.3], "hair_color": None,
                                  "speed_max": 0.8, "enter_time": 12}}
    d = load_world(write(tmp_path, w)).person.config.distractor
    assert d.enabled and d.trousers_color == (0.2, 0.6, 0.3) and d.hair_color is None
    assert d.speed_max == 0.8 and d.speed_min is None and d.enter_time == 12.0


def test_distractor_is_off_unless_asked(tmp_path: Path) -> None:
    """Without a distractor entry (and in worlds/home.yaml) the distractor is disabled."""
    assert not load_world(write(tmp_path, minimal())).person.config.distractor.enabled
    assert not load_world(WORLDS_DIR / "home.yaml").person.config.distractor.enabled


@pytest.mark.parametrize("entry, field, expected", [
    ({"enabled": "yes"}, "person.distractor.enabled", "true or false"),
    ({"speed_min": -0.5}, "person.distractor.speed_min", "> 0"),
    ({"speed_min": 1.0, "speed_max": 0.7}, "person.distractor.speed_max", "speed_min"),
    ({"hair_color": [0.1, 0.2]}, "person.distractor.hair_color", "3 values"),
    ({"trousers_color": [0.1, 2.0, 0.1]}, "person.distractor.trousers_color", "[0, 1]"),
    ({"enter_time": -1}, "person.distractor.enter_time", ">= 0"),
    ({"colour": [0.1, 0.1, 0.1]}, "person.distractor.colour", "unknown key"),
])
def test_bad_distractor_values_name_the_field(tmp_path: Path, entry: dict, field: str, expected: str) -> None:
    """A bad person.distractor value gives a ConfigError naming the file, the field and what was expected."""
    w = minimal()
    w["person"] = {"distractor": {"enabled": True, **entry}}
    msg = error_of(tmp_path, w)
    assert field in msg and expected in msg


def test_home_distractor_is_home_with_the_distractor_on() -> None:
    """worlds/home_distractor.yaml equals worlds/home.yaml except its name and person.distractor (enabled)."""
    home = yaml.safe_load((WORLDS_DIR / "home.yaml").read_text(encoding="utf-8"))
    other = yaml.safe_load((WORLDS_DIR / "home_distractor.yaml").read_text(encoding="utf-8"))
    assert other["person"].pop("distractor")["enabled"] is True
    home.pop("name"), other.pop("name")
    assert other == home


def test_person_favourites_are_parsed_and_checked(tmp_path: Path) -> None:
    """person.favourites loads into Favourite entries; a bad weight names person.favourites."""
    w = minimal()
    w["person"] = {"favourites": [{"position": [0.5, -1.0], "weight": 0.2}]}
    favs = load_world(write(tmp_path, w)).person.config.favourites
    assert len(favs) == 1 and favs[0].position == (0.5, -1.0) and favs[0].weight == 0.2
    w["person"] = {"favourites": [{"position": [0.5, -1.0], "weight": 2}]}
    msg = error_of(tmp_path, w)
    assert "person.favourites" in msg and "[0, 1]" in msg


def test_cell_size_above_the_limit_names_the_field(tmp_path):
    """An occupancy.cell_size of 10 m is refused at load time, naming occupancy.cell_size and the accepted range."""
    w = minimal()
    w["occupancy"] = {"cell_size": 10}
    msg = error_of(tmp_path, w)
    assert "occupancy.cell_size" in msg and "0.25" in msg


def test_a_key_given_twice_is_refused(tmp_path):
    """A section given twice (the second would silently win) is refused with the line of the second."""
    msg = error_of(tmp_path, "room: {width: 4, depth: 4}\nrobot: {x: 0}\nroom: {width: 5, depth: 5}\n")
    assert "line 3" in msg and "twice" in msg


def test_numbers_have_upper_bounds(tmp_path):
    """A room 1e300 m wide is refused with the field and the largest accepted value."""
    w = minimal()
    w["room"]["width"] = 1e300
    msg = error_of(tmp_path, w)
    assert "room.width" in msg and "100" in msg


def test_texture_size_is_checked_from_its_header(tmp_path):
    """A PNG whose header declares 40,000 x 40,000 pixels is refused without decoding it."""
    import struct
    import zlib

    def chunk(tag: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)

    w = minimal()
    path = write(tmp_path, w)
    (path.parent / "tex.png").write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", 40000, 40000,
                                                                                            8, 2, 0, 0, 0)))
    with pytest.raises(ConfigError, match=r"objects\[0\]\.texture.*40000 x 40000"):
        load_world(path)

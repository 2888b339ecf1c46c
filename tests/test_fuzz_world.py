"""Fuzzing nao_bt.sim.loader.load_world: every generated world file loads or raises ConfigError naming the file, fast."""

from __future__ import annotations

import copy
import random
import struct
import zlib
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import given
from hypothesis import strategies as st

from fuzz_support import BOMB_PEAK_BYTES, RSS_GROWTH_BYTES, fuzz_settings, outcome, peak_rss_bytes, traced_peak
from nao_bt.errors import ConfigError
from nao_bt.sim.config import WorldConfig
from nao_bt.sim.loader import load_world

BASE: dict[str, Any] = {
    "name": "fuzz", "seed": 3,
    "room": {"width": 4.0, "depth": 4.0, "wall_height": 1.2},
    "furniture": [{"name": "box", "kind": "box", "position": [1.0, 1.0], "size": [0.4, 0.4, 0.4]}],
    "objects": [{"name": "cup", "shape": "box", "size": [0.1, 0.1, 0.1], "support": "box", "position": [1.0, 1.0]}],
    "robot": {"x": -1.0, "y": -1.0, "yaw": 0},
    "occupancy": {"cell_size": 0.05},
    "rates": {"physics_hz": 240, "control_hz": 10},
}
#: (section, key) paths a mutation may set; None as key replaces the whole section.
FIELDS = [("room", "width"), ("room", "depth"), ("room", "wall_height"), ("room", "wall_thickness"),
          ("room", "texture_tile"), ("room", "floor_colour"), ("room", "floor_texture"), ("room", "wall_texture"),
          ("robot", "x"), ("robot", "yaw"), ("robot", "clearance"), ("robot", "walk"),
          ("occupancy", "cell_size"), ("rates", "physics_hz"), ("rates", "control_hz"),
          ("cameras", "ceiling"), ("cameras", "head"), ("person", "trajectory_csv"), ("person", "enabled"),
          ("person", "clearance"), ("sonar", "rays"), ("sonar", "range"), ("starts", "a"), ("narrow_path", "start"),
          ("seed", None), ("name", None), ("furniture", None), ("objects", None), ("room", None), ("unknown", None)]
NASTY = [10**400, -10**309, 2**64 - 1, 1e308, -1e308, float("nan"), float("inf"), 0, -1, 1e-300, "a\0b", "x" * 300,
         "../../../etc/passwd", "/dev/zero", "", "yes", True, None, [], {}, [1e308, 1e308], [0, 0, 0], [40000, 40000],
         {"image_size": [100000, 100000]}, {"rate_hz": 1e9}, "textures/none.png", "\u202e\u0000", 10**18, 0.5,
         [1.0, 1.0], [0.5, 0.5, 0.5], 240, 10, 0.01]


def value(rng: random.Random, depth: int = 0) -> Any:
    """A random YAML value: a hostile special, a number, a string, a list or a mapping."""
    k = rng.random()
    if k < 0.45:
        return rng.choice(NASTY)
    if k < 0.6:
        return rng.randint(-10**6, 10**6)
    if k < 0.72:
        return rng.choice([rng.uniform(-1e3, 1e3), rng.uniform(-1, 1) * 10.0 ** rng.randint(-320, 308)])
    if k < 0.82:
        return "".join(chr(rng.randint(1, 0x2FF)) for _ in range(rng.randint(0, 10)))
    if k < 0.92 and depth < 3:
        return [value(rng, depth + 1) for _ in range(rng.randint(0, 4))]
    if depth < 3:
        return {rng.choice(["a", "x", "rate_hz", "image_size", "height", "enabled"]): value(rng, depth + 1)
                for _ in range(rng.randint(0, 3))}
    return None


YAML_CHARS = st.sampled_from(list("&*!|>-:[]{}#\n '\"%@`,?\t\\") + ["!!float ", "!!bool ", "!!python/object:os.system ",
                                                                      "*a ", "&a ", "<<: ", "\x00", "\ufeff", "9" * 400])


def mutate(base: dict[str, Any], edits: list[tuple[tuple[str, str | None], Any]]) -> dict[str, Any]:
    """A copy of base with the given (section, key) -> value edits."""
    world = copy.deepcopy(base)
    for (section, key), value in edits:
        if key is None:
            world[section] = value
        else:
            sec = world.get(section)
            if not isinstance(sec, dict):
                sec = world[section] = {}
            sec[key] = value
    return world


def _dump(world: dict[str, Any]) -> str:
    return yaml.dump(world, Dumper=getattr(yaml, "CSafeDumper", yaml.SafeDumper), allow_unicode=False)


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    d = tmp_path_factory.mktemp("fuzz_world")
    (d / "textures").mkdir()
    (d / "base.yaml").write_text(_dump(BASE))
    load_world(d / "base.yaml")  # warm-up: the first load imports the simulator's config classes
    return d


def test_the_base_world_loads(folder: Path) -> None:
    """The unmutated base world of the fuzzer is valid (so rejections come from the mutations)."""
    assert isinstance(load_world(folder / "base.yaml"), WorldConfig)


def test_mutated_fields_load_or_raise_config_error(folder: Path) -> None:
    """400 worlds with hostile values in known fields: each loads or raises ConfigError naming the file, within limits."""
    rss0 = peak_rss_bytes()

    @fuzz_settings(400)
    @given(st.integers(0, 2**32 - 1))
    def run(seed: int) -> None:
        rng = random.Random(seed)
        edits = [(rng.choice(FIELDS), value(rng)) for _ in range(rng.randint(1, 4))]
        path = folder / "mutated.yaml"
        path.write_text(_dump(mutate(BASE, edits)))
        res = outcome(load_world, path, name=str(path))
        assert isinstance(res, (WorldConfig, ConfigError))

    run()
    assert peak_rss_bytes() - rss0 < RSS_GROWTH_BYTES


def test_mutated_text_loads_or_raises_config_error(folder: Path) -> None:
    """300 worlds with YAML-significant characters spliced into the text: each loads or raises ConfigError."""
    text = _dump(BASE)

    @fuzz_settings(300)
    @given(st.lists(st.tuples(st.integers(0, len(text)), st.integers(0, 8), YAML_CHARS), min_size=1, max_size=6))
    def run(splices: list[tuple[int, int, str]]) -> None:
        t = text
        for at, cut, ins in splices:
            at = min(at, len(t))
            t = t[:at] + ins + t[at + cut:]
        path = folder / "spliced.yaml"
        path.write_bytes(t.encode("utf-8", "surrogatepass"))
        res = outcome(load_world, path, name=str(path))
        assert isinstance(res, (WorldConfig, ConfigError))

    run()


def _billion_laughs(levels: int) -> str:
    lines = ['a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    lines += [f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]" for i in range(1, levels)]
    return "\n".join(lines) + "\n"


def _png(width: int, height: int) -> bytes:
    def chunk(tag: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)

    ihdr = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(b"\0" * 64)) + chunk(b"IEND", b"")


FAMILIES = {
    "alias bomb (513 bytes, 9^9 expanded)": _billion_laughs(9),
    "recursive alias": "room: &r {width: 4, depth: 4, x: *r}\n",
    "310-digit integer": "room: {width: " + "9" * 310 + ", depth: 4}\n",
    "5,000-digit seed": "seed: " + "7" * 5000 + "\nroom: {width: 4, depth: 4}\n",
    "!!float abc": "room: {width: !!float abc, depth: 4}\n",
    "!!bool maybe": "room: {width: 4, depth: 4}\nperson: {enabled: !!bool maybe}\n",
    "!!python tag": "room: !!python/object/apply:os.system [echo hi]\n",
    "1,000-level flow nesting": "room: " + "[" * 1000 + "]" * 1000 + "\n",
    "200-level block nesting": "".join("  " * i + f"k{i}:\n" for i in range(200)),
    "NUL in a texture path": 'room: {width: 4, depth: 4, floor_texture: "a\\0b.png"}\n',
    "300-character texture name": "room: {width: 4, depth: 4, floor_texture: " + "t" * 300 + ".png}\n",
    "texture /dev/zero": "room: {width: 4, depth: 4, floor_texture: /dev/zero}\n",
    "occupancy.cell_size 10": "room: {width: 4, depth: 4}\noccupancy: {cell_size: 10}\n",
    "room of 1e300 m": "room: {width: 1.0e+300, depth: 4}\n",
    "camera of 10^10 pixels": "room: {width: 4, depth: 4}\ncameras: {ceiling: {image_size: [100000, 100000]}}\n",
    "duplicate key": "room: {width: 4, depth: 4}\nroom: {width: 5, depth: 5}\n",
    "physics at 1e9 Hz": "room: {width: 4, depth: 4}\nrates: {physics_hz: 1.0e+9, control_hz: 10}\n",
    "40,000 x 40,000 texture": "room: {width: 4, depth: 4, floor_texture: textures/huge.png}\n",
    "truncated PNG texture": "room: {width: 4, depth: 4, floor_texture: textures/cut.png}\n",
    "huge CSV field": "room: {width: 4, depth: 4}\nperson: {trajectory_csv: wide.csv}\n",
    "UTF-16 file": None,
}


@pytest.mark.parametrize("family", sorted(FAMILIES))
def test_hostile_world_family_is_one_config_error(folder: Path, family: str) -> None:
    """Each hand-made hostile world file is rejected with ConfigError naming the file, in bounded time and memory."""
    (folder / "textures" / "huge.png").write_bytes(_png(40000, 40000))
    (folder / "textures" / "cut.png").write_bytes(_png(64, 64)[:40])
    (folder / "wide.csv").write_text("t,x,y\n0," + "1" * 140_000 + ",0\n")
    path = folder / "family.yaml"
    text = FAMILIES[family]
    path.write_bytes("room: {width: 4, depth: 4}\n".encode("utf-16") if text is None else text.encode())
    res, peak = traced_peak(load_world, path)
    assert isinstance(res, ConfigError), f"{family}: accepted"
    assert str(path) in str(res)
    assert peak < BOMB_PEAK_BYTES, f"{family}: {peak / 2**20:.0f} MiB allocated"

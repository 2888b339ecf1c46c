"""Tests of the model presets (nao_bt/model/presets.py and presets/*.yaml): loading, validation, departures."""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import fields
from pathlib import Path

import numpy as np
import pytest
import yaml

from nao_bt.errors import ConfigError
from nao_bt.limits import MODEL_FILE_BYTES
from nao_bt.model import presets
from nao_bt.model.config import _SECTIONS, MapConfig
from nao_bt.model.presets import PRESETS, departures_markdown, load_model_config, preset_departures, preset_path
from nao_bt.model.sensorimotor_map import PersonTarget, SensorimotorMap
from nao_bt.paths import ROOT
from test_gwr import person_walk


def write(tmp_path: Path, text: str, name: str = "model.yaml") -> str:
    """A model file with ``text``; returns its path as a string."""
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return str(p)


def test_tuned_preset_is_mapconfigs_defaults():
    """load_model_config("tuned") is exactly MapConfig() (the defaults every run used)."""
    config, label = load_model_config("tuned")
    assert config == MapConfig() and config.to_json() == MapConfig().to_json() and label == "tuned"


def test_paper_preset_has_the_tables_values():
    """The paper preset carries Tables A1-A3 as printed, including tau_1 = 0.3, tau_2 = 0.05 and DNF c = 0.3."""
    cfg, label = load_model_config("paper")
    assert label == "paper"
    g = cfg.gwr
    assert (g.sigma, g.eps_b, g.eps_n, g.tau_b, g.tau_n, g.mu, g.h0, g.age_max, g.a_t, g.h_t) == (
        20, 0.05, 0.02, 0.165, 0.066, 0.09, 1, 50, 0.7, 0.5)
    assert (cfg.action.eta, cfg.dnf.sigma, cfg.dnf.g, cfg.dnf.d, cfg.dnf.c, cfg.dnf.c_o) == (0.2, 2, 3, 0.3, 0.3, 0.3)
    o = cfg.obstacle
    assert (o.a, o.b, o.c, o.gamma, o.c_o, o.e, o.tau_1, o.tau_2) == (1, 10, 0.5, 0.45, 0.25, 0.3, 0.3, 0.05)


def test_paper_preset_selects_every_printed_form():
    """The paper preset switches every equation to its printed form (Eqs. 14, 20, 26, 28, 29, 33, 34, 36-39)."""
    cfg = load_model_config("paper")[0]
    a, d, o, p, ap = cfg.action, cfg.dnf, cfg.obstacle, cfg.planning, cfg.appearance
    assert not a.uphill_only and a.learn_all_winner_edges and not d.proportional
    assert not p.relative_softmax and p.softmax_next_state and p.combine == "sum" and p.robot_sigma == 0.0
    assert ap.match == "pooled" and not ap.match_fraction and not ap.dedup
    assert not (o.recover_up_only or o.compound or o.winner_only or o.hold_activation) and o.min_block_steps == 0.0
    assert o.release == o.gamma and o.view_half_angle == pytest.approx(math.pi)


@pytest.mark.parametrize("name", PRESETS)
def test_each_shipped_preset_gives_every_field(name):
    """Each preset file lists every field of every MapConfig section (no value is left to a default)."""
    raw = yaml.safe_load(preset_path(name).read_text(encoding="utf-8"))
    for sec, cls in _SECTIONS.items():
        assert set(raw[sec]) == {f.name for f in fields(cls)}, sec


def test_every_departure_has_a_one_line_reason_and_the_two_values():
    """preset_departures lists the fields where tuned differs from paper, each with both values and a reason."""
    paper, tuned = load_model_config("paper")[0], load_model_config("tuned")[0]
    deps = preset_departures()
    assert deps
    for d in deps:
        assert getattr(getattr(paper, d.section), d.field) == d.paper_value
        assert getattr(getattr(tuned, d.section), d.field) == d.tuned_value != d.paper_value
        assert d.reason and "\n" not in d.reason


def test_departures_are_exactly_the_differing_fields():
    """Every field that differs between the presets is a departure, and no equal field is."""
    paper, tuned = load_model_config("paper")[0], load_model_config("tuned")[0]
    differ = {(s, f.name) for s, cls in _SECTIONS.items() for f in fields(cls)
              if getattr(getattr(paper, s), f.name) != getattr(getattr(tuned, s), f.name)}
    assert {(d.section, d.field) for d in preset_departures()} == differ


def test_tables_misread_before_are_departures():
    """tau_1, tau_2 (Table A3) and DNF c (Table A2) are listed as departures of tuned."""
    listed = {(d.section, d.field) for d in preset_departures()}
    assert {("obstacle", "tau_1"), ("obstacle", "tau_2"), ("dnf", "c")} <= listed


def test_a_missing_reason_is_refused():
    """A departure without a reason in tuned.yaml is a ConfigError naming the field."""
    tuned = presets._preset("tuned")[1]
    reasons = {f"{d.section}.{d.field}": d.reason for d in preset_departures()}
    del reasons["dnf.c"]
    with pytest.raises(ConfigError, match=r"tuned\.yaml.*dnf\.c"):
        presets._reasons(reasons, preset_path("tuned"), tuned)


def test_a_reason_for_an_equal_field_is_refused():
    """A reason naming a field that equals the paper's is a ConfigError naming it."""
    tuned = presets._preset("tuned")[1]
    reasons = {f"{d.section}.{d.field}": d.reason for d in preset_departures()}
    reasons["gwr.sigma"] = "not a departure"
    with pytest.raises(ConfigError, match=r"gwr\.sigma"):
        presets._reasons(reasons, preset_path("tuned"), tuned)


def test_every_departure_is_in_the_docs_table():
    """docs/model.md's "Presets: paper and tuned" table has a row for every departure, and only those."""
    text = (ROOT / "docs" / "model.md").read_text(encoding="utf-8")
    section = text.split("## Presets: paper and tuned", 1)[1].split("\n## ", 1)[0]
    rows = set(re.findall(r"^\| `(\w+\.\w+)` \|", section, flags=re.M))
    assert rows == {f"{d.section}.{d.field}" for d in preset_departures()}


def test_the_docs_table_is_the_generated_one():
    """The departures table in docs/model.md is departures_markdown() verbatim (values and reasons from the presets)."""
    assert departures_markdown() in (ROOT / "docs" / "model.md").read_text(encoding="utf-8")


def test_user_file_with_a_base_overrides_only_what_it_gives(tmp_path):
    """base: paper plus one field gives the paper preset with that field changed; the label is the path."""
    path = write(tmp_path, "base: paper\ndnf:\n  proportional: true\n")
    cfg, label = load_model_config(path)
    paper = load_model_config("paper")[0]
    assert cfg.dnf.proportional and label == path
    assert cfg.dnf.c == paper.dnf.c and cfg.obstacle == paper.obstacle and cfg.planning == paper.planning


def test_user_file_without_a_base_starts_from_the_defaults(tmp_path):
    """Without base, fields not given take MapConfig's defaults (the tuned preset)."""
    cfg, _ = load_model_config(write(tmp_path, "planning:\n  discount: 0.5\n"))
    assert cfg.planning.discount == 0.5 and cfg.dnf == MapConfig().dnf


def test_integer_values_of_real_fields_become_floats(tmp_path):
    """A value written as an integer (beta: 2) is stored as a float, so the config's JSON matches its defaults' form."""
    cfg, _ = load_model_config(write(tmp_path, "dnf:\n  beta: 2\n"))
    assert type(cfg.dnf.beta) is float


@pytest.mark.parametrize(("text", "pattern"), [
    ("dnf:\n  c_x: 1\n", r"model\.yaml: dnf: unknown field\(s\) c_x"),
    ("dnff:\n  c: 1\n", r"model\.yaml: unknown key\(s\) dnff"),
    ("base: printed\n", r"model\.yaml: base: expected"),
    ("dnf:\n  c: -1\n", r"model\.yaml.*DNFConfig\.c"),
    ("dnf: 3\n", r"model\.yaml: dnf: expected a mapping"),
    ("planning:\n  combine: mean\n", r"model\.yaml.*combine"),
    ("dnf:\n  c: [1\n", r"model\.yaml: line \d+, column \d+: YAML"),
    ("", r"model\.yaml: the file is empty"),
    ("- 1\n- 2\n", r"model\.yaml: expected a mapping"),
    ("reasons:\n  dnf.c: x\n", r"model\.yaml: unknown key\(s\) reasons"),
    ("a: &a [1]\na: 2\n", r"model\.yaml: line"),
])
def test_bad_model_files_name_the_file_and_field(tmp_path, text, pattern):
    """A malformed model file is a ConfigError naming the file and the field or line."""
    with pytest.raises(ConfigError, match=pattern):
        load_model_config(write(tmp_path, text))


def test_missing_directory_and_oversized_files_are_refused(tmp_path):
    """A missing file, a directory and a file over MODEL_FILE_BYTES are ConfigErrors naming the path."""
    with pytest.raises(ConfigError, match="not found"):
        load_model_config(str(tmp_path / "nope.yaml"))
    with pytest.raises(ConfigError, match="regular"):
        load_model_config(str(tmp_path))
    big = write(tmp_path, "# " + "x" * MODEL_FILE_BYTES + "\n", "big.yaml")
    with pytest.raises(ConfigError, match="larger than"):
        load_model_config(big)


def test_package_data_ships_the_preset_files():
    """pyproject's package-data pattern covers every file in nao_bt/model/presets (a non-editable install ships them)."""
    data = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["tool"]["setuptools"]["package-data"]
    shipped = {p for pattern in data["nao_bt"] for p in (ROOT / "nao_bt").glob(pattern)}
    assert {preset_path(n) for n in PRESETS} <= shipped


def test_the_paper_preset_plans_a_heading_on_a_learned_map():
    """A map learned with the paper preset from a synthetic walk plans towards a person and gives a finite O^d."""
    smap = SensorimotorMap(load_model_config("paper")[0])
    smap.learn_trajectory(person_walk(np.random.default_rng(3), 4000))
    target = PersonTarget(np.array([[260.0, 180.0]]), np.ones(1))
    robot = (np.array([[60.0, 60.0]]), np.ones(1))
    for _ in range(30):
        res = smap.plan(robot, target, 0.0)
    bearing = math.atan2(200.0, 120.0)
    assert math.isfinite(res.o_d) and abs(math.remainder(res.o_d - bearing, 2 * math.pi)) < math.radians(90)

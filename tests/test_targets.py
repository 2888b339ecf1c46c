"""Tests of the targets table (nao_bt.experiment.targets) and the results page for several worlds."""

from __future__ import annotations

import math

import pytest

from nao_bt.cli.results import parse_worlds
from nao_bt.errors import ConfigError
from nao_bt.experiment.summary import summarize_worlds
from nao_bt.experiment.targets import targets


def run(person: list[bool], times: list[float], oracle: float, coverage: float = 0.97) -> dict:
    """A protocol run with go_to_person trials and one narrow-path test of len(times) trials (nan: not reached)."""
    trials = [{"task": "go_to_person", "success": ok, "spl": 0.8 * ok, "soft_spl": 0.7, "time_to_goal": 60.0,
               "reflex_activations": 3, "collisions": 0, "final_distance": 0.6} for ok in person]
    test = {"test": 1, "late_obstacle": False, "trial_times_s": times,
            "success": [math.isfinite(t) for t in times], "oracle_limited_time_s": oracle}
    return {"world": "w", "map": {"coverage": coverage}, "trials": trials, "extra": {"narrow_path": {"tests": [test]}}}


def by_name(runs: dict) -> dict:
    return {t.name.split(" ")[0] + (" fast" if "within" in t.name else "") + (" reach" if "reach" in t.name else ""):
            t for t in targets(runs)}


def test_go_to_person_meets_the_target_at_nine_of_ten_and_not_at_eight() -> None:
    """90 % of go_to_person trials meet the target; 80 % do not."""
    met = by_name({1: run([True] * 9 + [False], [], 30.0)})["go_to_person"]
    missed = by_name({1: run([True] * 8 + [False] * 2, [], 30.0)})["go_to_person"]
    assert met.met is True and missed.met is False and "(9/10)" in met.text


def test_an_adapted_trial_slower_than_one_and_a_half_oracles_fails_the_speed_target() -> None:
    """Trial 3 at 46 s against a 30 s speed-limited oracle misses the 1.5x target, though it reached the person."""
    t = by_name({1: run([True], [80.0, 40.0, 46.0], 30.0)})
    assert t["narrow reach"].met is True and t["narrow fast"].met is False


def test_trial_one_does_not_count_for_the_narrow_path_targets() -> None:
    """A first trial that never arrives does not fail the targets on trials 2 and 3."""
    t = by_name({1: run([True], [math.nan, 40.0, 44.0], 30.0)})
    assert t["narrow reach"].met is True and t["narrow fast"].met is True


def test_coverage_target_needs_every_run() -> None:
    """One run under 95 % coverage fails the coverage target, even if the mean is above it."""
    t = [x for x in targets({1: run([True], [], 30.0, 0.99), 2: run([True], [], 30.0, 0.94)}) if "coverage" in x.name]
    assert t[0].met is False and "(1/2 runs" in t[0].text


def test_page_has_a_chapter_per_world_and_a_targets_column_per_world_and_preset() -> None:
    """Two worlds give two world chapters and one targets column for each world and preset."""
    page = summarize_worlds({"worlds/a.yaml": {"tuned": {1: run([True], [], 30.0)}},
                             "worlds/b.yaml": {"tuned": {1: run([False], [], 30.0)}}})
    assert "# World `worlds/a.yaml`" in page and "# World `worlds/b.yaml`" in page
    assert "| target | worlds/a.yaml: tuned | worlds/b.yaml: tuned |" in page


def test_parse_worlds_all_is_the_three_rooms_and_a_missing_file_is_a_config_error(tmp_path) -> None:
    """'all' names home, flat and loft; a world file that does not exist is bad input."""
    assert [w.name for w in parse_worlds("all")] == ["home.yaml", "flat.yaml", "loft.yaml"]
    with pytest.raises(ConfigError, match="does not exist"):
        parse_worlds(str(tmp_path / "nowhere.yaml"))

"""Tests for nao_bt.results: seed parsing (nao_bt.cli.results) and the summary page (nao_bt.experiment.summary)."""

from __future__ import annotations

import pytest

from nao_bt.cli.results import parse_seeds
from nao_bt.errors import ConfigError
from nao_bt.experiment.summary import summarize


def test_parse_seeds_reads_ranges_and_lists() -> None:
    """"1-3" and "4,6" give the seeds they name."""
    assert parse_seeds("1-3") == [1, 2, 3] and parse_seeds("4,6") == [4, 6]


def test_parse_seeds_rejects_words() -> None:
    """A non-numeric seed list is a ConfigError naming --seeds."""
    with pytest.raises(ConfigError, match="--seeds"):
        parse_seeds("one-five")


def test_summary_pools_go_to_person_trials_over_seeds() -> None:
    """Two seeds with one success in two trials give a 50 % row."""
    def trial(ok: bool) -> dict[str, object]:
        return {"task": "go_to_person", "success": ok, "spl": 1.0 if ok else 0.0, "soft_spl": 0.5,
                "time_to_goal": 10.0, "reflex_activations": 1, "collisions": 0}

    runs = {1: {"world": "w", "map": {}, "trials": [trial(True)]}, 2: {"world": "w", "map": {}, "trials": [trial(False)]}}
    text = summarize(runs)
    assert "| 2 | 50 % | 0.50 |" in text


def test_summary_lists_go_to_person_per_seed() -> None:
    """Each seed gets its own go_to_person row with successes out of trials."""
    def trial(ok: bool) -> dict[str, object]:
        return {"task": "go_to_person", "success": ok, "spl": 1.0 if ok else 0.0, "soft_spl": 0.5,
                "time_to_goal": 10.0, "reflex_activations": 1, "collisions": 0}

    runs = {1: {"world": "w", "map": {}, "trials": [trial(True), trial(True)]},
            2: {"world": "w", "map": {}, "trials": [trial(False), trial(True)]}}
    text = summarize(runs)
    assert "| 1 | 2 | 2/2 |" in text and "| 2 | 2 | 1/2 |" in text


def test_summary_shows_wall_time_in_minutes() -> None:
    """A seed's 600 s wall time is shown as 10.0 min next to its simulated time."""
    runs = {3: {"world": "/tmp/x/worlds/home.yaml", "map": {}, "trials": [], "sim_time_s": 1200.0}}
    text = summarize(runs, walls={3: 600.0}, provenance="Measured today.")
    assert "| 3 | 10.0 | 20.0 |" in text and "Measured today." in text and "`worlds/home.yaml`" in text


def test_summary_says_how_a_failed_narrow_trial_ended() -> None:
    """A narrow-path trial that missed the person shows its time and remaining distance instead of a time to goal."""
    ok = {"task": "narrow_path", "success": True, "time_to_goal": 40.0, "final_distance": 0.6,
          "reflex_activations": 2}
    miss = {"task": "narrow_path", "success": False, "time_to_goal": 120.0, "final_distance": 1.63,
            "reflex_activations": 9}
    runs = {1: {"world": "w", "map": {}, "trials": [miss, ok],
                "extra": {"narrow_path": {"oracle_time_s": 28.0}}}}
    text = summarize(runs)
    assert "| 1 | not reached: 120 s, 1.63 m left (9) | 40.0 (2) |  | 28.0 |" in text


def test_summary_declares_the_versions_the_runs_recorded() -> None:
    """The page lists the package versions from the runs' metrics.json, each seed's where they differ."""
    runs = {1: {"world": "w", "map": {}, "trials": [], "config": {"versions": {"python": "3.11.7", "numpy": "2.4.6"}}},
            2: {"world": "w", "map": {}, "trials": [], "config": {"versions": {"python": "3.11.7", "numpy": "2.3.0"}}}}
    text = summarize(runs)
    assert "## Versions" in text and "| python | 3.11.7 |" in text and "| numpy | 2.3.0, 2.4.6 |" in text

"""Tests for nao_bt.results: seeds and presets (nao_bt.cli.results) and the page (nao_bt.experiment.summary)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from nao_bt.cli.results import main, parse_models, parse_seeds
from nao_bt.errors import ConfigError
from nao_bt.experiment.protocol import PERSON_MIN_CLEARANCE_M, START_MIN_CLEARANCE_M
from nao_bt.experiment.summary import summarize


def person(ok: bool, spl: float = 1.0) -> dict[str, object]:
    return {"task": "go_to_person", "success": ok, "spl": spl if ok else 0.0, "soft_spl": 0.5,
            "time_to_goal": 10.0, "reflex_activations": 1, "collisions": 0}


def test_parse_seeds_reads_ranges_and_lists() -> None:
    """"1-3" and "4,6" give the seeds they name."""
    assert parse_seeds("1-3") == [1, 2, 3] and parse_seeds("4,6") == [4, 6]


def test_parse_seeds_rejects_words() -> None:
    """A non-numeric seed list is a ConfigError naming --seeds."""
    with pytest.raises(ConfigError, match="--seeds"):
        parse_seeds("one-five")


def test_parse_models_reads_both_presets_and_rejects_an_unknown_one() -> None:
    """"paper,tuned" gives both presets; a misspelt one is a ConfigError naming --model."""
    assert parse_models("paper,tuned") == ["paper", "tuned"]
    with pytest.raises(ConfigError, match="--model"):
        parse_models("paper,tunde")


def test_summary_pools_go_to_person_trials_with_count_and_wilson_interval() -> None:
    """Two seeds with one success in two trials give 50 % (1/2) with its 95 % Wilson interval [9, 91] %."""
    runs = {"tuned": {1: {"world": "w", "map": {}, "trials": [person(True)]},
                      2: {"world": "w", "map": {}, "trials": [person(False)]}}}
    assert "| success [95 % CI] | 50 % (1/2) [9, 91] % |" in summarize(runs)


def test_summary_has_a_column_per_preset() -> None:
    """Runs of paper and tuned give a paper column and a tuned column in the go_to_person table."""
    runs = {"paper": {1: {"world": "w", "map": {}, "trials": [person(False), person(False)]}},
            "tuned": {1: {"world": "w", "map": {}, "trials": [person(True), person(True)]}}}
    text = summarize(runs)
    assert "|  | paper | tuned |" in text
    assert "| success [95 % CI] | 0 % (0/2) [0, 66] % | 100 % (2/2) [34, 100] % |" in text


def test_summary_lists_go_to_person_per_seed_and_preset() -> None:
    """Each seed gets a row with each preset's successes out of trials."""
    runs = {"paper": {1: {"world": "w", "map": {}, "trials": [person(True), person(False)]},
                      2: {"world": "w", "map": {}, "trials": [person(False)]}},
            "tuned": {1: {"world": "w", "map": {}, "trials": [person(True), person(True)]},
                      2: {"world": "w", "map": {}, "trials": [person(True, 0.5)]}}}
    text = summarize(runs)
    assert "| 1 | 1/2 | 0.50 | 2/2 | 1.00 |" in text and "| 2 | 0/1 | 0.00 | 1/1 | 0.50 |" in text


def test_summary_states_the_trial_selection_rules() -> None:
    """The go_to_person section states the person's and the start's clearances and the start distance."""
    runs = {"tuned": {1: {"world": "w", "map": {}, "trials": [person(True)],
                          "config": {"protocol": {"min_start_distance": 2.5}}}}}
    text = summarize(runs)
    assert f"at least {PERSON_MIN_CLEARANCE_M} m from furniture" in text
    assert f"at least {START_MIN_CLEARANCE_M} m from them" in text and "at least 2.5 m (straight line)" in text


def test_summary_shows_wall_time_in_minutes() -> None:
    """A run's 600 s wall time is shown as 10.0 min next to its simulated time."""
    runs = {"tuned": {3: {"world": "/tmp/x/worlds/home.yaml", "map": {}, "trials": [], "sim_time_s": 1200.0}}}
    text = summarize(runs, walls={"tuned": {3: 600.0}}, provenance="Measured today.")
    assert "| tuned | 3 | 10.0 | 20.0 |" in text and "Measured today." in text and "`worlds/home.yaml`" in text


def test_summary_says_how_a_failed_narrow_trial_ended_and_shows_both_oracles() -> None:
    """A narrow-path trial that missed the person shows its time and distance left; both oracles have a column."""
    ok = {"task": "narrow_path", "success": True, "time_to_goal": 40.0, "final_distance": 0.6,
          "reflex_activations": 2}
    miss = {"task": "narrow_path", "success": False, "time_to_goal": 120.0, "final_distance": 1.63,
            "reflex_activations": 9}
    runs = {"tuned": {1: {"world": "w", "map": {}, "trials": [miss, ok],
                          "extra": {"narrow_path": {"oracle_time_s": 28.0, "oracle_limited_time_s": 41.5}}}}}
    text = summarize(runs)
    assert "| tuned | 1 | 1 | not reached: 120 s, 1.63 m left (9) | 40.0 (2) | 28.0 | 41.5 | 0.96 |" in text
    assert "| test 1, trial 1: reached | 0 % (0/1) [0, 79] % |" in text


def test_summary_reports_both_follow_trees() -> None:
    """The follow section has the paper's tree and ours side by side, per preset."""
    f = {"mean_distance_m": 1.2, "standing_baseline_m": 2.0, "max_distance_m": 3.0, "person_speed_mps": 0.1,
         "robot_speed_mps": 0.05, "duration_s": 60.0, "person_leads": True, "near_fraction": 0.1}
    runs = {"tuned": {1: {"world": "w", "map": {}, "trials": [], "follow": f,
                          "follow_steer": {**f, "mean_distance_m": 0.9}}}}
    text = summarize(runs)
    assert "|  | tuned: follow_person | tuned: follow_person_steer |" in text
    assert "| tuned | follow_person | 1 | yes | 1.20 |" in text and "| tuned | follow_person_steer | 1 | yes | 0.90 |" in text


def test_summary_declares_the_versions_the_runs_recorded() -> None:
    """The page lists the package versions from the runs' metrics.json, each run's where they differ."""
    runs = {"tuned": {1: {"world": "w", "map": {}, "trials": [], "config": {"versions": {"python": "3.11.7",
                                                                                         "numpy": "2.4.6"}}},
                      2: {"world": "w", "map": {}, "trials": [], "config": {"versions": {"python": "3.11.7",
                                                                                         "numpy": "2.3.0"}}}}}
    text = summarize(runs)
    assert "## Versions" in text and "| python | 3.11.7 |" in text and "| numpy | 2.3.0, 2.4.6 |" in text


def test_summarize_only_reads_each_presets_runs(tmp_path: Path) -> None:
    """--summarize-only writes the page from runs/<world>-<preset>-seed<N>/metrics.json of both presets."""
    for preset, ok in (("paper", False), ("tuned", True)):
        folder = tmp_path / "runs" / f"home-{preset}-seed1"
        folder.mkdir(parents=True)
        (folder / "metrics.json").write_text(json.dumps({"world": "w", "map": {}, "trials": [person(ok)]}))
    out = tmp_path / "results.md"
    assert main(["--summarize-only", "--world", "worlds/home.yaml", "--seeds", "1", "--runs", str(tmp_path / "runs"), "--out", str(out),
                 "--notes", str(tmp_path / "none.md")]) == 0
    text = out.read_text()
    assert "| success [95 % CI] | 0 % (0/1) [0, 79] % | 100 % (1/1) [21, 100] % |" in text


def test_robot_map_section_is_left_out_without_runs(tmp_path: Path) -> None:
    """A world with no robot-map runs gets no robot-map section on the page."""
    from nao_bt.cli.results import robot_map_section

    assert robot_map_section(tmp_path / "home", Path("worlds/home.yaml")) == []


def test_results_spread_twenty_object_experiments_over_the_seeds(tmp_path: Path, monkeypatch) -> None:
    """With five seeds, each run gets four find_object experiments, twenty per object in all (the paper's count)."""
    import nao_bt.experiment.sweep as sweep_pkg

    seen = []

    def fake_sweep(cells, *a, **k):
        seen.extend(cells)
        raise SystemExit(0)

    monkeypatch.setattr(sweep_pkg, "run_sweep", fake_sweep)
    with pytest.raises(SystemExit):
        main(["--world", "worlds/home.yaml", "--model", "tuned", "--seeds", "1-5", "--runs", str(tmp_path)])
    assert {c.object_experiments for c in seen} == {4} and len(seen) == 5
    assert "--object-experiments" in seen[0].command() and "4" in seen[0].command()


@pytest.mark.parametrize("rerun", [False, True])
def test_command_wall_time_adds_up_on_resume_and_restarts_on_rerun(tmp_path: Path, monkeypatch, rerun: bool) -> None:
    """A resumed command adds its wall time to the earlier commands'; --rerun, which redoes every run, replaces it."""
    from types import SimpleNamespace

    import nao_bt.experiment.sweep as sweep_pkg

    runs = tmp_path / "runs"
    runs.mkdir()
    (runs / "info.json").write_text(json.dumps({"provenance": "p", "command_wall_s": 1000.0, "walls": {}}))
    monkeypatch.setattr(sweep_pkg, "run_sweep", lambda *a, **k: SimpleNamespace(ran=[1], failed=[]))
    args = ["--world", "worlds/home.yaml", "--model", "tuned", "--seeds", "1", "--runs", str(runs),
            "--out", str(tmp_path / "page.md")] + (["--rerun"] if rerun else [])
    try:
        main(args)
    except (ConfigError, SystemExit):
        pass  # no run folders to summarize: only info.json matters here
    wall = json.loads((runs / "info.json").read_text())["command_wall_s"]
    assert (wall < 1000.0) if rerun else (wall >= 1000.0)

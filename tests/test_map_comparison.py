"""Tests of the person/robot/combined map comparison read from runs' metrics.json."""

from __future__ import annotations

import json

import numpy as np

from nao_bt.experiment.map_comparison import comparison_table, coverage_series, load_runs, run_commands


def _learned(neurons: int, coverage: float, t: float) -> dict:
    return {"neurons": neurons, "edges": 2 * neurons, "coverage": coverage, "robot_coverage": coverage,
            "watch_time_s": t, "stopped_growing": True,
            "coverage_over_time": [{"t": 0.0, "coverage": 0.0, "neurons": 0}, {"t": t, "coverage": coverage,
                                                                                 "neurons": neurons}]}


def _trial(task: str, ok: bool) -> dict:
    return {"task": task, "success": ok, "spl": 0.8 if ok else 0.0, "time_to_goal": 50.0, "final_distance": 0.5,
            "reflex_activations": 2}


def _write(root, seed: int) -> None:
    runs = {
        "person": {"map": _learned(70, 0.99, 240.0), "extra": {}},
        "robot": {"map": {}, "extra": {"explore_map": _learned(40, 0.9, 400.0)}},
        "combined": {"map": {}, "extra": {"explore_map": {**_learned(72, 0.995, 300.0)}}},
        "gtp_robot": {"trials": [_trial("go_to_person", k < 3) for k in range(4)]},
        "np_robot": {"trials": [_trial("narrow_path", True)] * 3 + [_trial("narrow_path_oracle", True)]},
    }
    for name, m in runs.items():
        (root / f"s{seed}" / name).mkdir(parents=True)
        (root / f"s{seed}" / name / "metrics.json").write_text(json.dumps(m))


def test_table_counts_trials_with_wilson_intervals(tmp_path):
    """go_to_person successes are summed over seeds with their 95 % interval; oracle trials are not narrow-path trials."""
    _write(tmp_path, 1)
    _write(tmp_path, 2)
    table = comparison_table(load_runs(tmp_path, [1, 2]))
    robot = next(line for line in table.splitlines() if line.startswith("| robot's map"))
    assert "6/8 (75 %, 41-93 %)" in robot and "6/6 (100 %" in robot


def test_combined_coverage_continues_after_the_persons_learning_time(tmp_path):
    """The combined map's coverage series is the person's, then the robot's walk shifted by 240 s."""
    _write(tmp_path, 1)
    series = coverage_series(load_runs(tmp_path, [1]), "combined")[1]
    assert np.allclose(series[:, 0], [0.0, 240.0, 240.0, 540.0])
    assert np.allclose(series[-1, 1], 0.995)


def test_run_commands_learn_the_maps_before_using_them(tmp_path):
    """The three maps are made first; every later run loads one of them with --map."""
    cmds = run_commands(3, tmp_path)
    assert [c[0] for c in cmds[:3]] == ["person", "robot", "combined"]
    assert all("--map" in argv for _, argv in cmds[3:]) and "--map" in cmds[2][1]

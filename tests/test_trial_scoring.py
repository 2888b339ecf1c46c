"""Tests of scoring the protocol's trials against ground truth (follow_person figures), nao_bt/trial_scoring.py."""

from __future__ import annotations

import math

import numpy as np
import pytest

from nao_bt.experiment.session import TRAJECTORY_COLUMNS, RunLog
from nao_bt.experiment.trial_scoring import follow_figures


def log_of(robot: np.ndarray, person: np.ndarray, leaves: list[str]) -> RunLog:
    """A RunLog with the given ground-truth robot and person positions (n, 2) [m] and active leaves."""
    log = RunLog()
    for (rx, ry), (px, py), leaf in zip(robot, person, leaves):
        row = dict.fromkeys(TRAJECTORY_COLUMNS, 0.0)
        row.update(robot_x=rx, robot_y=ry, person_x=px, person_y=py, active_leaf=leaf)
        log.rows.append(tuple(row[c] for c in TRAJECTORY_COLUMNS))
    return log


def test_follow_figures_give_the_standing_baseline_from_the_robots_start():
    """standing_baseline_m is the mean distance from the robot's first position to the person's walk."""
    person = np.stack([np.linspace(1.0, 3.0, 11), np.zeros(11)], 1)  # walks 1 -> 3 m along x
    robot = np.zeros((11, 2))
    robot[:, 0] = np.linspace(0.0, 1.0, 11)  # the robot follows, 1 m behind at the start
    f = follow_figures(log_of(robot, person, ["NavigateDNF"] * 11), 0, 0.1)
    assert f["standing_baseline_m"] == pytest.approx(2.0)  # mean of 1..3 m
    assert f["mean_distance_m"] == pytest.approx(np.mean(person[:, 0] - robot[:, 0]))


def test_follow_figures_count_stops_and_their_distance():
    """Each onset of StandStill is a stop; stop_distance_m is the median distance at those ticks."""
    robot = np.zeros((6, 2))
    person = np.stack([[0.7, 0.9, 0.9, 0.6, 0.6, 2.0], np.zeros(6)], 1)
    leaves = ["StandStill", "NavigateDNF", "StandStill", "StandStill", "NavigateDNF", "StandStill"]
    f = follow_figures(log_of(robot, person, leaves), 1, 0.1)  # from row 1: stops at rows 2 and 5
    assert f["stops"] == 2 and f["stop_distance_m"] == pytest.approx((0.9 + 2.0) / 2)


def test_follow_figures_measure_speeds_over_the_run():
    """person_speed_mps is the path walked over the run's duration (ticks x period)."""
    person = np.stack([np.arange(10) * 0.01, np.zeros(10)], 1)  # 0.09 m in 10 ticks of 0.1 s
    f = follow_figures(log_of(np.zeros((10, 2)), person, [""] * 10), 0, 0.1)
    assert f["person_speed_mps"] == pytest.approx(0.09) and f["robot_speed_mps"] == 0.0
    assert f["near_fraction"] == 1.0


def test_follow_figures_of_an_empty_run_are_nan():
    """No rows: the distances are nan and the duration 0."""
    f = follow_figures(RunLog(), 0, 0.1)
    assert math.isnan(f["mean_distance_m"]) and f["duration_s"] == 0.0

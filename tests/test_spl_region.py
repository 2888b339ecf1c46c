"""SPL and SoftSPL against the shortest path to the success region (the free floor within the success radius)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from nao_bt.experiment.metrics import path_length, score_trial, spl
from nao_bt.experiment.session import TRAJECTORY_COLUMNS, RunLog
from nao_bt.experiment.trial_scoring import score_walk
from nao_bt.sim.occupancy import OccupancyConfig, OccupancyGrid

#: An empty 6 m x 4 m room with a 0.1 m clearance.
OPEN = OccupancyGrid((6.0, 4.0), config=OccupancyConfig(clearance=0.1))


def _session(grid: OccupancyGrid, walked: np.ndarray) -> SimpleNamespace:
    """The parts of a Session score_walk reads: the robot's grid and a log of the walk (no events, no contact)."""
    log = RunLog()
    for k, (x, y) in enumerate(walked):
        row = dict.fromkeys(TRAJECTORY_COLUMNS, 0.0)
        row.update(t=0.1 * k, robot_x=float(x), robot_y=float(y), touching=0)
        log.rows.append(tuple(row[c] for c in TRAJECTORY_COLUMNS))
    return SimpleNamespace(world=SimpleNamespace(occupancy=lambda kind: grid), log=log)


def test_region_path_in_open_floor_is_the_centre_distance_minus_the_radius() -> None:
    """In open floor l is the straight distance to the goal less the success radius (3.4 m - 0.75 m)."""
    assert OPEN.path_length_to_region(np.array([-2.0, 0.0]), np.array([1.4, 0.0]), 0.75) == pytest.approx(2.65, abs=1e-6)


def test_region_path_off_the_grid_axes_is_the_straight_distance_minus_the_radius() -> None:
    """A diagonal start also gives the Euclidean distance less the radius, not an 8-connected grid length."""
    l = OPEN.path_length_to_region(np.array([-2.0, -1.0]), np.array([1.4, 0.5]), 0.75)
    assert l == pytest.approx(math.hypot(3.4, 1.5) - 0.75, abs=0.01)


def test_a_trial_that_walked_less_than_the_centre_distance_no_longer_scores_spl_one() -> None:
    """A 2.81 m walk ending 0.6 m from a goal 3.4 m away: SPL 1 against the centre, 2.65 / 2.81 against the region."""
    walked = np.array([[-2.0, 0.0], [-0.6, 0.1], [0.8, 0.0]])
    p = path_length(walked)
    assert p == pytest.approx(2.81, abs=0.01)
    assert spl(True, 3.4, p) == 1.0  # the old definition: l to the person's centre
    res = score_walk(_session(OPEN, walked), "go_to_person", walked, 0, np.array([1.4, 0.0]), 0.75, 10.0)
    assert res.success and res.shortest_path == pytest.approx(2.65, abs=1e-6)
    assert res.spl == pytest.approx(2.65 / p, rel=1e-6)


def test_stopping_at_the_region_edge_by_the_shortest_way_scores_one() -> None:
    """The straight walk to the edge of the success disc has SPL 1 and SoftSPL 1."""
    walked = np.stack([np.linspace(-2.0, 0.65, 30), np.zeros(30)], axis=1)
    res = score_walk(_session(OPEN, walked), "go_to_person", walked, 0, np.array([1.4, 0.0]), 0.75, 10.0)
    assert res.spl == pytest.approx(1.0, abs=1e-6) and res.soft_spl == pytest.approx(1.0, abs=1e-6)


def test_region_path_around_a_wall_ends_where_the_last_leg_enters_the_disc() -> None:
    """Round a wall the path bends at its end and stops at the disc: about 2 x 2.19 + 0.2 - 0.75 m."""
    g = OccupancyGrid((6.0, 4.0), rectangles=[(0.0, 0.5, 0.2, 3.0, 0.0)], config=OccupancyConfig(clearance=0.1))
    start, goal = np.array([-2.0, 0.0]), np.array([2.0, 0.0])
    expected = 2 * math.hypot(1.9, 1.1) + 0.2 - 0.75  # round the wall's inflated corner at y = -1.1
    l = g.path_length_to_region(start, goal, 0.75)
    assert expected * 0.99 <= l <= expected * 1.04
    assert l < g.path_length(start, goal) - 0.7


def test_a_start_inside_the_region_has_a_zero_path() -> None:
    """A start already within the success radius needs no walk: l = 0."""
    assert OPEN.path_length_to_region(np.array([1.0, 0.0]), np.array([1.4, 0.0]), 0.75) == 0.0


def test_a_region_cut_off_from_the_start_is_unreachable() -> None:
    """A goal inside a closed box has no reachable free cell in its region: l is infinite."""
    walls = [(0.0, 0.7, 1.6, 0.1, 0.0), (0.0, -0.7, 1.6, 0.1, 0.0), (0.75, 0.0, 0.1, 1.5, 0.0), (-0.75, 0.0, 0.1, 1.5, 0.0)]
    g = OccupancyGrid((6.0, 4.0), rectangles=walls, config=OccupancyConfig(clearance=0.1))
    assert math.isinf(g.path_length_to_region(np.array([-2.5, 0.0]), np.array([0.0, 0.0]), 0.3))


def test_soft_spl_measures_distances_to_the_region() -> None:
    """A trial that stops inside the success disc after the shortest way has SoftSPL 1 even when it fails."""
    walked = np.array([[-2.0, 0.0], [0.7, 0.0]])
    res = score_trial("t", walked, np.array([1.4, 0.0]), shortest=2.65, success_distance=0.75, duration=1.0,
                      success=False)
    assert res.spl == 0.0 and res.soft_spl == pytest.approx(2.65 / 2.7, rel=1e-9)

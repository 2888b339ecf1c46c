"""Tests of the exploration tour planner: walking distances, open floor, viewpoints and their order."""

from __future__ import annotations

import numpy as np

from nao_bt.model.tour import appearance_coverage, open_sectors, path_distances, plan_tour


def test_path_distances_follow_the_connections():
    """path_distances sums connection lengths and does not walk a blocked (c = 0) connection."""
    pos = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]])
    edges = np.array([[0, 1], [1, 2], [2, 3], [3, 0]])
    d = path_distances(pos, edges, np.array([1.0, 1.0, 1.0, 0.0]), 0)
    assert np.allclose(d, [0.0, 10.0, 20.0, 30.0])


def test_tour_sees_every_neuron_and_walks_the_line_once():
    """plan_tour's viewpoints see every neuron still to visit and, on a line, come in walking order."""
    pos = np.stack([np.arange(0.0, 310.0, 10.0), np.zeros(31)], axis=1)
    edges = np.stack([np.arange(30), np.arange(1, 31)], axis=1)
    todo = np.ones(31, dtype=bool)
    tour = plan_tour(pos, lambda src: path_distances(pos, edges, np.ones(30), list(src)), 0, todo, 40.0)
    seen = np.any(np.abs(pos[:, 0][:, None] - pos[tour, 0][None, :]) <= 40.0, axis=1)
    assert seen.all() and np.all(np.diff(pos[tour, 0]) > 0) and len(tour) <= 5


def test_open_sectors_tell_open_floor_from_a_corner():
    """A neuron inside a grid of neurons has neighbours in all 8 directions; one at the grid's corner in 3 or fewer."""
    xs, ys = np.meshgrid(np.arange(0.0, 100.0, 10.0), np.arange(0.0, 100.0, 10.0))
    pos = np.stack([xs.ravel(), ys.ravel()], axis=1)
    sec = open_sectors(pos, 25.0)
    centre = int(np.argmin(np.hypot(*(pos - (50, 50)).T)))
    assert sec[centre] == 8 and sec[0] <= 3


def test_appearance_coverage_counts_neurons_near_a_stored_view():
    """appearance_coverage is the share of neurons within the radius of a neuron that holds a view."""
    pos = np.array([[0.0, 0.0], [30.0, 0.0], [100.0, 0.0], [200.0, 0.0]])
    has = np.array([True, False, False, False])
    assert appearance_coverage(pos, has, 40.0) == 0.5
    assert appearance_coverage(pos, np.zeros(4, bool), 40.0) == 0.0

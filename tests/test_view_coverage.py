"""Tests of exploring until every region holds views (nao_bt.model.view_coverage and Explore's "views" rule)."""

from __future__ import annotations

import numpy as np
import pytest
from py_trees.common import Status

from bt_fakes import Harness, corridor_map, estimate, observation, with_view_rule, write_tree
from nao_bt.errors import ConfigError
from nao_bt.model.appearance import AppearanceMemory
from nao_bt.model.descriptors import FeatureSet
from nao_bt.model.view_coverage import ViewExplorationConfig, gaze_cover, lacking_views, views_left

GRID = np.stack(np.meshgrid(np.arange(0.0, 101.0, 20.0), np.arange(0.0, 101.0, 20.0)), -1).reshape(-1, 2)  # 6 x 6


def features(seed: int, n: int = 60) -> FeatureSet:
    """Random SIFT-like features (distinct seeds give sets that do not match each other)."""
    rng = np.random.default_rng(seed)
    return FeatureSet(rng.random((n, 2)).astype(np.float32) * 300.0, rng.random((n, 128), dtype=np.float32) * 100.0)


def test_a_look_around_gives_views_to_the_ring_at_the_gaze_distance():
    """From the middle of a 20 px grid with gaze 40 px, the views go to neurons about 40 px away, none to the standpoint."""
    centre = int(np.argmin(np.hypot(*(GRID - (40.0, 40.0)).T)))
    cover = gaze_cover(GRID, 40.0, 36)
    d = np.hypot(*(GRID[cover[centre]] - GRID[centre]).T)
    assert not cover[centre, centre]
    assert d.min() >= 20.0 * np.sqrt(2.0) and d.max() <= 40.0 * np.sqrt(2.0) + 1e-9


def test_gaze_zero_gives_the_view_to_the_standpoint_itself():
    """With gaze_px 0 (Eq. 13's anchoring) a look-around gives a view only to the neuron the robot stands at."""
    assert np.array_equal(gaze_cover(GRID, 0.0, 18), np.eye(len(GRID), dtype=bool))


def test_views_left_ignores_neurons_no_allowed_standpoint_reaches():
    """A neuron lacking views counts only while some allowed standpoint's look-around would give it one."""
    cover = np.array([[False, True, False], [False, False, True], [False, False, False]])
    lack = np.array([False, True, True])
    assert views_left(lack, cover, np.array([True, True, True])).tolist() == [False, True, True]
    assert views_left(lack, cover, np.array([False, True, False])).tolist() == [False, False, True]
    assert not views_left(lack, cover, np.array([False, False, True])).any()


def test_lacking_views_counts_stored_sets():
    """A neuron lacks views while it holds fewer than min_views stored sets."""
    mem = AppearanceMemory()
    mem.add(0, features(1))
    mem.add(0, features(2))
    mem.add(2, features(3))
    assert mem.counts(3).tolist() == [2, 0, 1]
    assert lacking_views(mem.counts(3), 2).tolist() == [False, True, True]


def test_unknown_done_rule_is_a_config_error():
    """ViewExplorationConfig with an unknown done_rule raises ConfigError naming the field."""
    with pytest.raises(ConfigError, match="done_rule"):
        ViewExplorationConfig(done_rule="everything")


def test_explore_goes_to_a_standpoint_that_gives_a_lacking_neuron_a_view(tmp_path):
    """Under the views rule Explore's target is a standpoint whose look-around reaches a neuron without views."""
    m = with_view_rule(corridor_map(), "views")
    h = Harness(write_tree(tmp_path, '<Explore gaze_px="40" spacing_px="50" metric="path" order="tour"/>'), m)
    h.tick(observation(0.0), estimate((100, 120), 0.0))
    assert h.tree.root.status == Status.SUCCESS
    cover = gaze_cover(m.graph.positions(), 40.0, m.config.view_exploration.headings)
    assert np.any(cover[h.io.target.node] & (m.appearance.counts(m.n_neurons) == 0))


def test_explore_is_done_when_every_neuron_holds_a_view(tmp_path):
    """Under the views rule Explore fails (exploring done) at once when every neuron already holds a view."""
    m = with_view_rule(corridor_map(), "views")
    for i in range(m.n_neurons):
        m.appearance.add(i, features(10 + i))
    h = Harness(write_tree(tmp_path, '<Explore gaze_px="40" spacing_px="50" metric="path" order="tour"/>'), m)
    h.tick(observation(0.0), estimate((100, 120), 0.0))
    assert h.tree.root.status == Status.FAILURE


def test_explore_gives_up_once_every_standpoint_was_tried(tmp_path):
    """Where no view ever gets stored (blank walls), the views rule still ends: each standpoint is tried once."""
    m = with_view_rule(corridor_map(), "views")
    h = Harness(write_tree(tmp_path, '<Explore gaze_px="40" spacing_px="50" metric="path" order="tour"/>'), m)
    chosen = []
    for k in range(m.n_neurons + 1):
        h.tick(observation(0.1 * k), estimate((100, 120), 0.0))
        if h.tree.root.status == Status.FAILURE:
            break
        chosen.append(h.io.target.node)
    assert h.tree.root.status == Status.FAILURE and len(set(chosen)) == len(chosen)


def test_explore_skips_the_region_that_already_holds_views(tmp_path):
    """Under the views rule the first target lies by the neurons lacking views, not by the robot amid viewed ones."""
    m = with_view_rule(corridor_map(), "views")
    pos = m.graph.positions()
    for i in np.flatnonzero(pos[:, 0] < 200.0):
        m.appearance.add(int(i), features(100 + int(i)))
    h = Harness(write_tree(tmp_path, '<Explore gaze_px="40" spacing_px="50" metric="path" order="tour"/>'), m)
    h.tick(observation(0.0), estimate((100, 120), 0.0))
    target = pos[h.io.target.node]
    lacking = pos[m.appearance.counts(m.n_neurons) == 0]
    assert h.tree.root.status == Status.SUCCESS and target[0] > 150.0
    assert np.hypot(*(lacking - target).T).min() <= 50.0

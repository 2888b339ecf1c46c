"""Tests of the Growing When Required spatial memory, from Eqs. 1-12 and Table A1."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from nao_bt.model.config import GWRConfig
from nao_bt.model.graph import Graph
from nao_bt.model.gwr import GWR, activity

CFG = GWRConfig()


def person_walk(rng: np.random.Generator, n: int, lo=(10.0, 10.0), hi=(310.0, 230.0), speed=1.0) -> np.ndarray:
    """A person walking straight between random waypoints in the image, about ``speed`` px per sample."""
    pts, total = [], 0
    p = rng.uniform(lo, hi)
    while total < n:
        q = rng.uniform(lo, hi)
        k = max(int(np.hypot(*(q - p)) / speed), 1)
        pts.append(p + (q - p) * (np.arange(1, k + 1) / k)[:, None])
        total += k
        p = q
    return np.concatenate(pts)[:n]


def two_neurons(a, b, h=(1.0, 1.0), config: GWRConfig = CFG) -> GWR:
    """A GWR with neurons at a and b (counters h), joined by an edge."""
    g = Graph(36, 8)
    g.add_neuron(*a, h[0])
    g.add_neuron(*b, h[1])
    g.add_edge(0, 1)
    return GWR(config, g)


def test_activity_is_the_gaussian_of_eq1():
    """Eq. 1: s = exp(-d^2 / (2 sigma^2)), 1 at the neuron and exp(-1/2) at one sigma."""
    s = activity(np.array([[0.0, 0.0], [20.0, 0.0]]), np.array([0.0, 0.0]), 20.0)
    assert s == pytest.approx([1.0, math.exp(-0.5)])


def test_first_two_samples_create_two_connected_neurons():
    """The network starts with two neurons at the first two samples, joined by an edge."""
    gwr = GWR()
    gwr.update(np.array([10.0, 20.0]))
    gwr.update(np.array([50.0, 60.0]))
    g = gwr.graph
    assert g.positions().tolist() == [[10.0, 20.0], [50.0, 60.0]]
    assert g.edges().tolist() == [[0, 1]]
    assert g.counters().tolist() == [CFG.h0, CFG.h0]


def test_nearest_two_matches_a_sort_of_distances():
    """The winner and second winner (Eqs. 2-3) are the two nearest neurons."""
    rng = np.random.default_rng(3)
    g = Graph(36, 4)
    for x, y in rng.uniform(0, 300, (200, 2)):
        g.add_neuron(x, y, 1.0)
    gwr = GWR(CFG, g)
    for xi in rng.uniform(0, 300, (50, 2)):
        i1, d1, i2, d2 = gwr.nearest_two(*xi)
        d = ((g.positions() - xi) ** 2).sum(axis=1)
        order = np.argsort(d)
        assert (i1, i2) == (order[0], order[1])
        assert d1 == pytest.approx(d[order[0]]) and d2 == pytest.approx(d[order[1]])


def test_no_insertion_while_the_winner_is_active_enough():
    """A sample with s_i* >= a_t moves the winner instead of inserting, even if h_i* < h_t."""
    gwr = two_neurons((100.0, 100.0), (160.0, 100.0), h=(0.2, 0.2))
    step = gwr.update(np.array([110.0, 100.0]))  # s = exp(-100/800) = 0.88 > 0.7
    assert not step.inserted and gwr.graph.n_neurons == 2


def test_no_insertion_while_the_winner_is_still_mobile():
    """A far sample does not insert while the winner's counter h_i* >= h_t."""
    gwr = two_neurons((100.0, 100.0), (160.0, 100.0), h=(0.6, 0.6))
    step = gwr.update(np.array([100.0, 150.0]))  # s = exp(-2500/800) = 0.04 < 0.7
    assert not step.inserted and gwr.graph.n_neurons == 2


def test_insertion_halfway_between_winner_and_sample_with_eq6_eq7_edges():
    """s_i* < a_t and h_i* < h_t insert r at (v_i* + xi)/2, edges r-i*, r-i**, and drop i*-i** (Eqs. 4-7)."""
    gwr = two_neurons((100.0, 100.0), (160.0, 100.0), h=(0.2, 0.2))
    xi = np.array([100.0, 150.0])
    step = gwr.update(xi)
    g = gwr.graph
    assert step.inserted and step.winner == 0 and step.second == 1 and step.new_neuron == 2
    assert g.positions()[2].tolist() == [100.0, 125.0]
    assert g.edge_row(2, 0) >= 0 and g.edge_row(2, 1) >= 0
    assert g.edge_row(0, 1) == -1
    assert g.counters()[2] == CFG.h0


def test_winner_and_neighbours_move_by_eqs_8_9():
    """Without insertion the winner moves by eps_b h (xi - v) and its neighbour by eps_n h (xi - v)."""
    gwr = two_neurons((100.0, 100.0), (130.0, 100.0), h=(0.8, 0.6))
    gwr.update(np.array([110.0, 100.0]))
    x = gwr.graph.positions()[:, 0]
    assert x[0] == pytest.approx(100.0 + CFG.eps_b * 0.8 * 10.0)
    assert x[1] == pytest.approx(130.0 + CFG.eps_n * 0.6 * (110.0 - 130.0))


def test_winner_counter_steps_by_eq10_and_neighbour_by_eq11():
    """One win changes h_i* by tau_b (mu h0 - h) and the neighbour's h by tau_n (mu h0 - h)."""
    gwr = two_neurons((100.0, 100.0), (130.0, 100.0), h=(0.8, 0.6))
    gwr.update(np.array([105.0, 100.0]))
    h = gwr.graph.counters()
    target = CFG.mu * CFG.h0
    assert h[0] == pytest.approx(0.8 + CFG.tau_b * (target - 0.8))
    assert h[1] == pytest.approx(0.6 + CFG.tau_n * (target - 0.6))


def test_counters_decay_towards_mu_h0_and_not_below():
    """A neuron that keeps winning has its firing counter converge to mu h0 from above."""
    gwr = two_neurons((100.0, 100.0), (130.0, 100.0))
    seen = []
    for _ in range(200):
        gwr.update(np.array([100.0, 100.0]))
        seen.append(gwr.graph.counters()[0])
    assert seen[-1] == pytest.approx(CFG.mu * CFG.h0, abs=1e-6)
    assert min(seen) >= CFG.mu * CFG.h0 - 1e-12
    assert all(a >= b for a, b in zip(seen, seen[1:]))


def test_winner_and_second_winner_get_connected():
    """Competitive Hebbian rule: winner and second winner are connected when no insertion happens."""
    g = Graph(36, 8)
    for p in [(100.0, 100.0), (120.0, 100.0), (100.0, 130.0)]:
        g.add_neuron(*p, 1.0)
    g.add_edge(0, 1)
    g.add_edge(0, 2)
    g.add_edge(1, 2)
    g.remove_edge(1, 2)
    gwr = GWR(CFG, g)
    step = gwr.update(np.array([112.0, 100.0]))  # winner 1, second 0: already connected
    assert (step.winner, step.second) == (1, 0)
    step = gwr.update(np.array([112.0, 118.0]))  # winner 2 or 1 with the other second: new edge 1-2
    assert {step.winner, step.second} == {1, 2}
    assert g.edge_row(1, 2) >= 0


def test_old_edges_and_isolated_neurons_disappear():
    """An edge of the winner not refreshed for age_max wins is removed, then its isolated end (Eq. 12)."""
    cfg = GWRConfig(age_max=5)
    g = Graph(36, 8)
    g.add_neuron(200.0, 200.0, 1.0)  # 0: far, only linked to A
    g.add_neuron(0.0, 0.0, 1.0)  # 1: A
    g.add_neuron(15.0, 0.0, 1.0)  # 2: B
    g.add_edge(0, 1)
    g.add_edge(1, 2)
    gwr = GWR(cfg, g)
    removed_at = None
    for k in range(10):
        step = gwr.update(np.array([3.0, 0.0]))  # winner A, second B: A-B refreshed, A-far ages
        if step.removed:
            removed_at = k
            break
    assert removed_at == cfg.age_max  # aged 1, 2, ..., age_max + 1 > age_max on the (age_max+1)-th win
    assert g.n_neurons == 2 and g.edges().tolist() == [[0, 1]]
    assert step.old_to_new.tolist() == [-1, 0, 1]
    assert (step.winner, step.second) == (0, 1)  # reported in the new indices
    assert g.positions()[0, 0] < 3.0 and g.positions()[0, 1] == 0.0


@pytest.fixture(scope="module")
def room_map():
    """A GWR trained on a 20,000-sample walk covering the room, and the walk."""
    rng = np.random.default_rng(7)
    walk = person_walk(rng, 20000)
    gwr = GWR()
    gwr.learn(walk)
    return gwr, walk, rng


def test_every_visited_point_is_within_two_sigma_of_a_neuron(room_map):
    """On a trajectory covering the room, every visited point lies within 2 sigma of a neuron."""
    gwr, walk, _ = room_map
    pos = gwr.graph.positions()
    d2 = ((walk[:, None, :] - pos[None, :, :]) ** 2).sum(axis=2).min(axis=1)
    assert np.sqrt(d2.max()) <= 2.0 * CFG.sigma


def test_map_growth_slows_sharply_when_the_same_area_is_revisited(room_map):
    """Walking the same room for 40,000 more samples adds under a fifth of the first 20,000's neurons."""
    gwr, _, rng = room_map
    n0 = gwr.graph.n_neurons
    gwr.learn(person_walk(rng, 40000))
    assert gwr.graph.n_neurons - n0 < 0.2 * n0


def test_without_neighbour_drift_the_map_stops_growing():
    """With eps_n = 0 (no pull of Eq. 9 on the border neurons) 60,000 more samples add at most 3 %."""
    rng = np.random.default_rng(11)
    gwr = GWR(GWRConfig(eps_n=0.0))
    gwr.learn(person_walk(rng, 40000))
    n0 = gwr.graph.n_neurons
    gwr.learn(person_walk(rng, 60000))
    assert gwr.graph.n_neurons <= 1.03 * n0


def test_learn_reports_progress_for_every_sample():
    """learn() calls the progress callback with counts adding up to the trajectory length."""
    counts: list[int] = []
    GWR().learn(person_walk(np.random.default_rng(0), 2500), callback=counts.append, every=1000)
    assert counts == [1000, 1000, 500]


def test_update_refuses_a_nan_position():
    """A NaN sample is refused instead of corrupting the map."""
    with pytest.raises(ValueError):
        GWR().update(np.array([np.nan, 1.0]))


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**32 - 1), st.floats(0.3, 8.0))
def test_any_walk_keeps_the_graph_valid(seed, speed):
    """Whatever the walk, positions stay finite, c in [0, 1], and edges join existing neurons."""
    rng = np.random.default_rng(seed)
    walk = person_walk(rng, 1500, speed=speed)
    gwr = GWR(GWRConfig(age_max=20))
    gwr.learn(walk)
    g = gwr.graph
    e = g.edges()
    assert np.isfinite(g.positions()).all() and np.isfinite(g.counters()).all()
    assert ((g.weights() >= 0.0) & (g.weights() <= 1.0)).all()
    assert e.min() >= 0 and e.max() < g.n_neurons and (e[:, 0] < e[:, 1]).all()
    assert all(g.degree(i) > 0 for i in range(g.n_neurons))


def test_weighted_activity_equals_the_reward_modules_eq27():
    """Eq. 1 summed over weighted hypotheses equals reward.goodness_from_hypotheses (Eq. 27)."""
    from nao_bt.model.gwr import weighted_activity
    from nao_bt.model.reward import goodness_from_hypotheses

    rng = np.random.default_rng(12)
    gwr = GWR()
    gwr.learn(person_walk(rng, 3000))
    hyps, w = rng.uniform(0, 320, (7, 2)), rng.dirichlet(np.ones(7))
    expect = goodness_from_hypotheses(gwr.graph.positions(), hyps, w, 20.0)
    assert np.allclose(weighted_activity(gwr.graph, hyps, w, 20.0), expect, rtol=1e-9, atol=1e-12)

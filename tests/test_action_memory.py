"""Tests of the Sigma-Pi action memory, from Eqs. 14-20."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.special import i0

from nao_bt.model.action_memory import (
    ActionMemory,
    connection_orientation,
    connection_orientation_paper,
    direction_angles,
    von_mises_bump,
)
from nao_bt.model.config import ActionConfig
from nao_bt.model.graph import Graph


def graph_of(points, edges) -> Graph:
    """A graph with neurons at ``points`` and the given edges."""
    g = Graph(36, 4)
    for x, y in points:
        g.add_neuron(float(x), float(y), 1.0)
    for i, j in edges:
        g.add_edge(i, j)
    return g


def circ_diff(a: float, b: float) -> float:
    """|a - b| on the circle, [rad]."""
    return abs(math.remainder(a - b, 2 * math.pi))


def test_orientation_is_measured_from_plus_y_towards_plus_x():
    """Eq. 15's angle: moving along +y is 0, along +x is pi/2, along -x is -pi/2."""
    assert connection_orientation(0.0, 1.0) == pytest.approx(0.0)
    assert connection_orientation(1.0, 0.0) == pytest.approx(math.pi / 2)
    assert connection_orientation(-1.0, 0.0) == pytest.approx(-math.pi / 2)


def test_atan2_form_equals_the_papers_arcsin_form():
    """atan2(dx, dy) equals Eq. 15's arcsin(dx / r), pi - o when dy < 0, modulo 2 pi."""
    rng = np.random.default_rng(0)
    d = rng.normal(size=(500, 2)) * 30
    a = connection_orientation(d[:, 0], d[:, 1])
    b = connection_orientation_paper(d[:, 0], d[:, 1])
    assert np.allclose(np.cos(a), np.cos(b)) and np.allclose(np.sin(a), np.sin(b))


def test_eq19_integral_is_the_modified_bessel_function():
    """Eq. 19's (1/pi) int_0^pi exp(kappa cos t) dt is scipy's modified Bessel I_0."""
    for kappa in (0.5, 2.0, 8.0):
        integral = quad(lambda t: math.exp(kappa * math.cos(t)), 0, math.pi)[0] / math.pi
        assert integral == pytest.approx(float(i0(kappa)), rel=1e-9)


def test_von_mises_bump_peaks_at_its_centre_and_is_a_density():
    """The bump of Eq. 17 is largest at theta_k = o and sums to 1 over the circle (times 2 pi / 36)."""
    p = von_mises_bump(math.radians(120.0), 8.0)
    assert int(np.argmax(p)) == 12
    assert p.sum() * 2 * math.pi / 36 == pytest.approx(1.0, rel=1e-3)


def test_kappa_zero_of_table_a2_would_be_flat():
    """With kappa = 0 as printed in Table A2 the bump carries no direction."""
    p = von_mises_bump(1.0, 0.0)
    assert np.allclose(p, 1.0 / (2 * math.pi))


def test_first_transition_sets_weights_to_eta_times_the_bumps():
    """From zero weights one step of Eq. 20 gives w = eta p for both directions."""
    g = graph_of([(0, 0), (30, 0)], [(0, 1)])
    am = ActionMemory(g, ActionConfig())
    assert am.learn_transition(0, 1)
    wf, wb = g.action_weights()
    assert np.allclose(wf[0], 0.2 * von_mises_bump(math.pi / 2, 8.0))
    assert np.allclose(wb[0], 0.2 * von_mises_bump(-math.pi / 2, 8.0))


def test_learned_weights_peak_at_the_connection_and_opposite_for_the_reverse():
    """After learning, w for i1 -> i2 peaks at the connection's direction, w for i2 -> i1 opposite."""
    rng = np.random.default_rng(1)
    for _ in range(20):
        a, b = rng.uniform(0, 300, 2), rng.uniform(0, 300, 2)
        g = graph_of([a, b], [(0, 1)])
        am = ActionMemory(g)
        for _ in range(30):
            am.learn_transition(0, 1)
        o = math.atan2(b[0] - a[0], b[1] - a[1])
        assert circ_diff(am.preferred_direction(0, 1), o) < math.radians(1)
        assert circ_diff(am.preferred_direction(1, 0), o + math.pi) < math.radians(1)
        k = int(np.argmax(g.w_fwd[0]))
        assert circ_diff(direction_angles(36)[k], o) <= math.radians(5) + 1e-9


def test_walking_either_way_trains_both_directions_alike():
    """A transition 1 -> 0 trains the same weights as 0 -> 1 (both directed edges at once)."""
    g1 = graph_of([(0, 0), (20, 25)], [(0, 1)])
    g2 = graph_of([(0, 0), (20, 25)], [(0, 1)])
    ActionMemory(g1).learn_transition(0, 1)
    ActionMemory(g2).learn_transition(1, 0)
    assert np.allclose(g1.w_fwd[:1], g2.w_fwd[:1]) and np.allclose(g1.w_bwd[:1], g2.w_bwd[:1])


def test_unconnected_or_repeated_winner_learns_nothing():
    """No weight changes for i1 == i2 or for neurons without a connection."""
    g = graph_of([(0, 0), (30, 0), (60, 0)], [(0, 1)])
    am = ActionMemory(g)
    assert not am.learn_transition(1, 1)
    assert not am.learn_transition(0, 2)
    assert not g.w_fwd[:1].any() and am.n_learned == 0


def test_action_input_equals_the_dense_sigma_pi_sum_of_eq14():
    """I_k = sum over i1, i2 of w_k,i1,i2 s_i1 q_i2, with w stored per directed edge."""
    rng = np.random.default_rng(2)
    pts = rng.uniform(0, 200, (12, 2))
    edges = [(i, j) for i in range(12) for j in range(i + 1, 12) if rng.random() < 0.3]
    g = graph_of(pts, edges)
    am = ActionMemory(g)
    for _ in range(40):
        i, j = edges[rng.integers(len(edges))]
        am.learn_transition(i, j) if rng.random() < 0.5 else am.learn_transition(j, i)
    dense = np.zeros((36, 12, 12))
    for row, (i, j) in enumerate(g.edges().tolist()):
        dense[:, i, j] = g.w_fwd[row]
        dense[:, j, i] = g.w_bwd[row]
    s = rng.random(12)
    q = rng.random(12) * (rng.random(12) < 0.5)
    expect = np.einsum("kab,a,b->k", dense, s, q)
    assert np.allclose(am.action_input(s, q), expect)


def test_action_input_is_zero_without_a_desired_state():
    """With q^d = 0 everywhere no action neuron receives input."""
    g = graph_of([(0, 0), (30, 0)], [(0, 1)])
    am = ActionMemory(g)
    am.learn_transition(0, 1)
    assert not am.action_input(np.ones(2), np.zeros(2)).any()


def test_action_input_points_from_the_robot_to_the_desired_neighbour():
    """Robot at neuron 0, desire at neuron 1 to its +x side: the input peaks at 90 deg."""
    g = graph_of([(100, 100), (130, 100), (70, 100)], [(0, 1), (0, 2)])
    am = ActionMemory(g)
    for _ in range(10):
        am.learn_transition(0, 1)
        am.learn_transition(0, 2)
    inp = am.action_input(np.array([1.0, 0.2, 0.2]), np.array([0.0, 1.0, 0.0]))
    assert int(np.argmax(inp)) == 9


def test_uphill_gating_ignores_transitions_that_lose_reward():
    """With a reward, Eq. 14 counts i1 -> i2 only when r_i2 > r_i1; the printed sum counts both ways."""
    g = graph_of([(100, 100), (130, 100), (70, 100)], [(0, 1), (0, 2)])
    am = ActionMemory(g)
    for _ in range(10):
        am.learn_transition(0, 1)
        am.learn_transition(0, 2)
    s = np.array([1.0, 0.3, 0.3])
    q = np.array([0.0, 1.0, 1.0])  # both neighbours equally desirable by q^d
    r = np.array([0.5, 1.0, 0.25])  # but only the +x one is uphill
    gated = am.action_input(s, q, r)
    assert int(np.argmax(gated)) == 9 and gated[27] < 1e-3 * gated[9]
    printed = ActionMemory(g, ActionConfig(uphill_only=False)).action_input(s, q, r)
    assert printed[27] == pytest.approx(printed[9])


def star() -> Graph:
    """Neuron 0 at (100, 100) joined to neurons east (1), north (2) and west (3); 3 also to a far neuron 4."""
    return graph_of([(100, 100), (130, 100), (100, 130), (70, 100), (40, 100)], [(0, 1), (0, 2), (0, 3), (3, 4)])


def test_winner_edges_each_learn_their_own_direction_both_ways():
    """Eq. 20 over all the winner's connections: each learns its own geometric direction and the reverse."""
    g = star()
    am = ActionMemory(g, ActionConfig(learn_all_winner_edges=True))
    for _ in range(30):
        assert am.learn_winner_edges(0) == 3
    for j in (1, 2, 3):
        d = g.positions()[j] - g.positions()[0]
        o = math.atan2(d[0], d[1])
        assert circ_diff(am.preferred_direction(0, j), o) < 1e-6
        assert circ_diff(am.preferred_direction(j, 0), o + math.pi) < 1e-6


def test_winner_edges_leave_connections_of_other_neurons_alone():
    """Only connections that touch the winner learn; the connection 3-4 keeps zero weights."""
    g = star()
    ActionMemory(g, ActionConfig(learn_all_winner_edges=True)).learn_winner_edges(0)
    row = g.edge_row(3, 4)
    assert not g.w_fwd[row].any() and not g.w_bwd[row].any()


def test_winner_edges_move_by_eta_towards_the_bumps():
    """One sample moves each of the winner's weights by eta (p - w) from zero: w = eta p."""
    g = star()
    am = ActionMemory(g, ActionConfig(learn_all_winner_edges=True))
    am.learn_winner_edges(0)
    row = g.edge_row(0, 2)  # 0 -> 2 is +y, o = 0
    assert np.allclose(g.w_fwd[row], 0.2 * von_mises_bump(0.0, 8.0))
    assert np.allclose(g.w_bwd[row], 0.2 * von_mises_bump(math.pi, 8.0))


def test_learn_sample_chooses_the_configured_form():
    """learn_sample trains the walked edge only by default and every winner edge with the switch."""
    g1, g2 = star(), star()
    ActionMemory(g1).learn_sample(1, 0)
    ActionMemory(g2, ActionConfig(learn_all_winner_edges=True)).learn_sample(1, 0)
    trained1 = {j for j in (1, 2, 3) if g1.w_fwd[g1.edge_row(0, j)].any()}
    trained2 = {j for j in (1, 2, 3) if g2.w_fwd[g2.edge_row(0, j)].any()}
    assert trained1 == {1} and trained2 == {1, 2, 3}

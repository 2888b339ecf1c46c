"""Tests of the spatial memory's storage: neurons, edges, lookup, compaction, CSR adjacency."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from nao_bt.model.graph import Graph


def _line(n: int) -> Graph:
    """n neurons on a line, 10 px apart, joined in a chain."""
    g = Graph(n_actions=4, capacity=2)
    for k in range(n):
        g.add_neuron(10.0 * k, 5.0, 1.0)
    for k in range(n - 1):
        g.add_edge(k + 1, k)
    return g


def _check_invariants(g: Graph) -> None:
    """Edges join existing neurons with i < j, no duplicates, and the lookup matches the rows."""
    e = g.edges()
    m = g.n_neurons
    assert e.shape == (g.n_edges, 2)
    if e.size:
        assert e.min() >= 0 and e.max() < m
        assert (e[:, 0] < e[:, 1]).all()
        assert np.unique(e[:, 0] * m + e[:, 1]).size == e.shape[0]
    for row, (i, j) in enumerate(e.tolist()):
        assert g.edge_row(i, j) == row and g.edge_row(j, i) == row
    assert sum(len(d) for d in g.nbr) == 2 * g.n_edges
    assert np.array_equal(g.pos[:m, 2], g.pos[:m, 0] ** 2 + g.pos[:m, 1] ** 2)


def test_new_edge_is_stored_once_with_weight_one_age_zero_and_no_action():
    """A new edge is stored as (i, j) with i < j, c = 1, age 0 and zero action weights."""
    g = _line(2)
    assert g.edges().tolist() == [[0, 1]]
    assert g.weights().tolist() == [1.0]
    assert g.ages().tolist() == [0]
    wf, wb = g.action_weights()
    assert wf.shape == (1, 4) and not wf.any() and not wb.any()


def test_adding_an_existing_edge_returns_its_row_and_changes_nothing():
    """add_edge on a connected pair returns the existing row without a duplicate."""
    g = _line(3)
    g.edge_age[0] = 7
    assert g.add_edge(1, 0) == 0
    assert g.n_edges == 2 and g.ages()[0] == 7


def test_lookup_of_unconnected_pair_is_minus_one():
    """edge_row gives -1 for neurons that are not connected."""
    assert _line(3).edge_row(0, 2) == -1


def test_removing_an_edge_keeps_lookup_consistent():
    """Removing an edge moves the last edge into its row and the lookup follows."""
    g = _line(5)
    g.edge_c[3] = 0.25  # the last edge (3, 4)
    assert g.remove_edge(0, 1)
    _check_invariants(g)
    assert g.edge_row(0, 1) == -1
    assert g.weights()[g.edge_row(3, 4)] == 0.25


def test_capacity_doubling_preserves_contents():
    """Growing past the preallocated capacity keeps every neuron and edge."""
    g = _line(300)
    assert g.n_neurons == 300 and g.n_edges == 299
    assert np.allclose(g.positions()[:, 0], 10.0 * np.arange(300))
    _check_invariants(g)


def test_removing_neurons_compacts_in_order_and_maps_indices():
    """remove_neurons drops the neurons and their edges and returns the old-to-new index map."""
    g = _line(5)
    before = g.positions()
    o2n = g.remove_neurons(np.array([1]))
    assert o2n.tolist() == [0, -1, 1, 2, 3]
    assert g.n_neurons == 4
    assert np.array_equal(g.positions(), before[[0, 2, 3, 4]])
    # Only the chain 2-3-4 survives, renumbered 1-2-3.
    assert sorted(map(tuple, g.edges().tolist())) == [(1, 2), (2, 3)]
    _check_invariants(g)


def test_accessors_return_copies():
    """Changing an array returned by positions()/weights()/edges() leaves the graph unchanged."""
    g = _line(3)
    g.positions()[:] = -1.0
    g.weights()[:] = 0.0
    g.edges()[:] = 0
    assert g.positions()[1, 0] == 10.0 and g.weights().tolist() == [1.0, 1.0] and g.edges()[1].tolist() == [1, 2]


def test_set_weights_clips_to_unit_interval_and_rejects_nan():
    """Connection weights are clipped to [0, 1] and NaN is refused."""
    g = _line(3)
    g.set_weights(np.array([0, 1]), np.array([-0.5, 1.5]))
    assert g.weights().tolist() == [0.0, 1.0]
    with pytest.raises(ValueError):
        g.set_weights(np.array([0]), np.array([np.nan]))


def test_adjacency_is_symmetric_with_connection_weights():
    """The CSR adjacency holds c at (i, j) and (j, i) for every edge, zero weights included."""
    g = _line(4)
    g.set_weights(np.array([g.edge_row(1, 2)]), np.array([0.0]))
    a = g.adjacency()
    assert a.shape == (4, 4) and a.nnz == 6
    dense = a.toarray()
    assert np.array_equal(dense, dense.T)
    assert dense[0, 1] == 1.0 and dense[1, 2] == 0.0 and dense[0, 2] == 0.0


def test_adjacency_is_cached_until_the_graph_changes():
    """adjacency() returns the cached matrix until an edge or weight changes."""
    g = _line(4)
    a = g.adjacency()
    assert g.adjacency() is a
    g.set_weights(np.array([0]), np.array([0.5]))
    b = g.adjacency()
    assert b is not a and b[0, 1] == 0.5


def test_self_loops_are_refused():
    """A neuron cannot be connected to itself."""
    with pytest.raises(ValueError):
        _line(2).add_edge(1, 1)


ops = st.lists(
    st.tuples(st.sampled_from(["neuron", "edge", "unedge", "kill"]), st.integers(0, 50), st.integers(0, 50)),
    max_size=80,
)


@settings(max_examples=60, deadline=None)
@given(ops)
def test_random_operations_keep_edges_on_existing_neurons(seq):
    """Any sequence of insertions and removals keeps edges valid and the lookup consistent."""
    g = Graph(n_actions=3, capacity=2)
    for op, a, b in seq:
        m = g.n_neurons
        if op == "neuron" or m < 2:
            g.add_neuron(float(a), float(b), 1.0)
        elif op == "edge" and a % m != b % m:
            g.add_edge(a % m, b % m)
        elif op == "unedge":
            g.remove_edge(a % m, b % m)
        elif op == "kill":
            o2n = g.remove_neurons(np.array([a % m]))
            assert o2n.shape == (m,) and (o2n == -1).sum() == 1
        _check_invariants(g)

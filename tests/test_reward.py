"""Tests of planning by reward spreading (Eqs. 27-34), nao_bt/model/reward.py."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse.csgraph import shortest_path

from nao_bt.errors import ConfigError
from nao_bt.model.reward import (
    PlanningConfig,
    desired_next_state,
    goodness_from_appearance,
    goodness_from_hypotheses,
    initial_reward,
    softmax_match,
    spread_reward,
    spread_reward_wave,
    threshold_reward,
)


def grid_graph(nx: int, ny: int, spacing: float = 30.0) -> tuple[np.ndarray, np.ndarray]:
    """Positions (nx*ny, 2) and 4-neighbour edges (i < j) of a grid; node = y * nx + x."""
    xs, ys = np.meshgrid(np.arange(nx), np.arange(ny))
    pos = np.stack([xs.ravel(), ys.ravel()], axis=1) * spacing + spacing
    idx = np.arange(nx * ny).reshape(ny, nx)
    right = np.stack([idx[:, :-1].ravel(), idx[:, 1:].ravel()], axis=1)
    down = np.stack([idx[:-1, :].ravel(), idx[1:, :].ravel()], axis=1)
    return pos.astype(float), np.concatenate([right, down])


def hops_from(n: int, edges: np.ndarray, node: int) -> np.ndarray:
    """Graph distance in hops from node to every node."""
    g = sp.csr_array((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(n, n))
    return shortest_path(g, directed=False, unweighted=True, indices=node)


def chain(n: int) -> np.ndarray:
    """Edges of a chain 0 - 1 - ... - n-1."""
    return np.stack([np.arange(n - 1), np.arange(1, n)], axis=1)


def test_goodness_is_weight_at_each_hypothesis():
    """Eq. 27: a neuron exactly at an isolated hypothesis gets that hypothesis' weight."""
    pos = np.array([[0.0, 0.0], [200.0, 0.0], [100.0, 100.0]])
    m = goodness_from_hypotheses(pos, np.array([[0.0, 0.0], [200.0, 0.0]]), np.array([0.7, 0.3]), 20.0)
    assert m[0] == pytest.approx(0.7, abs=1e-9)
    assert m[1] == pytest.approx(0.3, abs=1e-9)
    assert m[2] < 1e-5


def test_goodness_one_sigma_away_is_exp_minus_half():
    """Eq. 27: a neuron one sigma from a single unit-weight hypothesis gets exp(-1/2)."""
    m = goodness_from_hypotheses(np.array([[20.0, 0.0]]), np.zeros((1, 2)), np.ones(1), 20.0)
    assert m[0] == pytest.approx(np.exp(-0.5))


def test_goodness_without_hypotheses_is_zero():
    """Eq. 27: an empty hypothesis list matches no neuron."""
    m = goodness_from_hypotheses(np.ones((4, 2)), np.zeros((0, 2)), np.zeros(0))
    assert np.array_equal(m, np.zeros(4))


def test_goodness_from_appearance_rejects_negative_scores():
    """Eq. 28 input: negative match scores are refused with ValueError (a bug in the caller)."""
    with pytest.raises(ValueError, match="scores"):
        goodness_from_appearance(np.array([0.1, -0.2]))


def test_plain_softmax_flattens_with_many_neurons():
    """Eq. 29 as printed gives the best of 1,000 neurons under 0.3 % (why we changed it)."""
    m = np.zeros(1000)
    m[0] = 1.0
    assert softmax_match(m, relative=False).max() < 0.003


def test_relative_softmax_gives_best_neuron_one():
    """Eq. 29 (relative): the best neuron gets 1 and one at half its match exp(-0.5 / T)."""
    m = np.zeros(1000)
    m[0], m[1] = 1.0, 0.5
    mt = softmax_match(m, temperature=0.2)
    assert mt[0] == pytest.approx(1.0)
    assert mt[1] == pytest.approx(np.exp(-0.5 / 0.2))


def test_relative_softmax_is_scale_free():
    """Eq. 29 (relative): multiplying every match by 10 does not change m~."""
    m = np.array([0.2, 0.5, 0.9, 0.0])
    assert np.allclose(softmax_match(m), softmax_match(10.0 * m))


def test_softmax_of_no_match_is_zero():
    """Eq. 29: when no neuron matches, no neuron becomes a target."""
    assert np.array_equal(softmax_match(np.zeros(5)), np.zeros(5))


def test_threshold_keeps_only_values_above():
    """Eq. 30: values at or under the threshold become 0, others are kept."""
    r0 = threshold_reward(np.array([0.05, 0.1, 0.5, 1.0]), 0.1)
    assert np.array_equal(r0, np.array([0.0, 0.0, 0.5, 1.0]))


def test_reward_on_chain_is_discount_power_of_distance():
    """Eq. 31: with c = 1 the reward k hops from a unit seed is lambda^k."""
    r0 = np.zeros(6)
    r0[0] = 1.0
    r = spread_reward(6, chain(6), np.ones(5), r0, lam=0.9)
    assert np.allclose(r, 0.9 ** np.arange(6))


@pytest.mark.parametrize("combine", ["max", "sum"])
def test_reward_never_increases_away_from_target(combine):
    """Eqs. 31-33: with equal weights, no edge leading one hop further from the target gains reward."""
    pos, edges = grid_graph(8, 7)
    n = len(pos)
    target = 27
    r0 = np.zeros(n)
    r0[target] = 1.0
    r = spread_reward(n, edges, np.full(len(edges), 0.7), r0, 0.9, combine)
    hops = hops_from(n, edges, target)
    i, j = edges[:, 0], edges[:, 1]
    away = np.where(hops[j] > hops[i], j, i)
    near = np.where(hops[j] > hops[i], i, j)
    assert np.all(r[away] <= r[near])
    assert r[target] == pytest.approx(1.0)


def test_every_rewarded_neuron_has_a_better_neighbour():
    """Eqs. 31-33: with uneven weights the target is the only local maximum of the reward."""
    rng = np.random.default_rng(3)
    pos, edges = grid_graph(8, 7)
    n = len(pos)
    c = rng.uniform(0.3, 1.0, len(edges))
    target = 27
    r0 = np.zeros(n)
    r0[target] = 1.0
    r = spread_reward(n, edges, c, r0)
    best_nbr = np.zeros(n)
    np.maximum.at(best_nbr, edges[:, 0], r[edges[:, 1]])
    np.maximum.at(best_nbr, edges[:, 1], r[edges[:, 0]])
    others = np.arange(n) != target
    assert np.all(best_nbr[others] > r[others])


def test_spread_is_a_fixed_point_of_the_wave():
    """Eq. 31: after spreading no connection can raise a neighbour's reward any more."""
    rng = np.random.default_rng(4)
    pos, edges = grid_graph(7, 7)
    n = len(pos)
    c = rng.uniform(0.0, 1.0, len(edges))
    r0 = np.where(rng.random(n) < 0.1, rng.uniform(0.2, 1.0, n), 0.0)
    r = spread_reward(n, edges, c, r0, 0.9, "max")
    i, j = edges[:, 0], edges[:, 1]
    assert np.all(0.9 * c * r[i] <= r[j] * (1 + 1e-12))
    assert np.all(0.9 * c * r[j] <= r[i] * (1 + 1e-12))


def test_reward_decreases_with_hops_on_uniform_grid():
    """Eqs. 31-33: with equal weights, reward is strictly lower at every larger hop distance."""
    pos, edges = grid_graph(6, 6)
    n = len(pos)
    r0 = np.zeros(n)
    r0[14] = 1.0
    r = spread_reward(n, edges, np.full(len(edges), 0.8), r0)
    hops = hops_from(n, edges, 14)
    levels = [r[hops == h].max() for h in range(int(hops.max()) + 1)]
    assert all(a > b for a, b in zip(levels, levels[1:]))


def test_zero_weight_connection_carries_no_reward():
    """Eq. 31: a connection with c = 0 passes nothing, so the far end of a chain stays at 0."""
    r0 = np.array([1.0, 0.0, 0.0, 0.0])
    c = np.array([1.0, 0.0, 1.0])
    r = spread_reward(4, chain(4), c, r0)
    assert r[1] > 0 and r[2] == 0.0 and r[3] == 0.0


def test_reward_goes_around_a_blocked_connection():
    """Eq. 31: with the direct link at c = 0, reward reaches its end the long way round."""
    edges = np.array([[0, 1], [0, 2], [2, 3], [1, 3]])
    r = spread_reward(4, edges, np.array([0.0, 1.0, 1.0, 1.0]), np.array([1.0, 0, 0, 0]), lam=0.5)
    assert r[1] == pytest.approx(0.5**3)


def test_sum_matches_the_papers_wave():
    """Eq. 33: the Dijkstra "sum" spreading equals the paper's iterative wave per seed, summed."""
    rng = np.random.default_rng(5)
    pos, edges = grid_graph(7, 5)
    n = len(pos)
    c = rng.uniform(0.0, 1.0, len(edges))
    r0 = np.where(rng.random(n) < 0.15, rng.uniform(0.2, 1.0, n), 0.0)
    assert np.allclose(spread_reward(n, edges, c, r0, 0.85, "sum"), spread_reward_wave(n, edges, c, r0, 0.85))


def test_max_is_the_largest_single_seed_spread():
    """Eqs. 31-33 ("max"): the combined reward is the largest of the seeds' separate spreads."""
    rng = np.random.default_rng(6)
    pos, edges = grid_graph(6, 6)
    n = len(pos)
    c = rng.uniform(0.2, 1.0, len(edges))
    seeds = [3, 20, 33]
    singles = []
    for p, v in zip(seeds, [0.4, 1.0, 0.7]):
        r0 = np.zeros(n)
        r0[p] = v
        singles.append(spread_reward_wave(n, edges, c, r0, 0.9))
    r0 = np.zeros(n)
    r0[seeds] = [0.4, 1.0, 0.7]
    assert np.allclose(spread_reward(n, edges, c, r0, 0.9, "max"), np.max(singles, axis=0))


def test_no_seed_gives_no_reward():
    """Eq. 31: without a seed every reward is 0."""
    assert np.array_equal(spread_reward(4, chain(4), np.ones(3), np.zeros(4)), np.zeros(4))


def robot_mid_chain(n: int = 7) -> tuple[np.ndarray, np.ndarray]:
    """(s^r, r) on a chain of n neurons: the robot at the middle neuron only, reward spread from the last."""
    r0 = np.zeros(n)
    r0[n - 1] = 1.0
    s_r = np.zeros(n)
    s_r[n // 2] = 1.0
    return s_r, spread_reward(n, chain(n), np.ones(n - 1), r0)


def test_qd_prefers_neighbour_towards_goal():
    """Eq. 34: on a chain with the robot in the middle, the neighbour on the goal side wins."""
    n = 7
    s_r, r = robot_mid_chain(n)
    q = desired_next_state(chain(n), np.ones(n - 1), s_r, r)
    assert q[4] == pytest.approx(1.0)
    assert q[2] < q[4]
    assert q[5] == 0.0 and q[3] == 0.0  # only neighbours of the robot's neuron


def test_qd_ignores_a_blocked_neighbour():
    """Eq. 34: a neighbour behind a connection with c = 0 gets no desire even if rewarded."""
    edges = np.array([[0, 1], [0, 2]])
    q = desired_next_state(edges, np.array([0.0, 1.0]), np.array([1.0, 0, 0]), np.array([0.5, 1.0, 0.2]))
    assert q[1] == 0.0 and q[2] == pytest.approx(1.0)


def test_qd_of_wide_alpha_can_peak_at_the_robot():
    """Eq. 34 as written: with three active neurons the middle one (the robot's) gets the largest q^d."""
    edges = chain(4)
    s_r = np.array([0.6, 1.0, 0.6, 0.0])
    r = np.array([0.7, 0.8, 0.9, 1.0])
    q = desired_next_state(edges, np.ones(3), s_r, r)
    assert int(np.argmax(q)) == 1


def test_qd_excluding_alpha_points_past_the_robot():
    """Eq. 34 with exclude_alpha: only neighbours outside alpha are desired, here the goal side's."""
    edges = chain(5)
    s_r = np.array([0.0, 0.6, 1.0, 0.6, 0.0])
    r = np.array([0.6, 0.7, 0.8, 0.9, 1.0])
    q = desired_next_state(edges, np.ones(4), s_r, r, exclude_alpha=True)
    assert q[4] == pytest.approx(1.0) and q[0] < q[4]
    assert np.all(q[1:4] == 0.0)


def test_qd_of_a_robot_far_from_every_neuron_is_zero_with_a_fixed_alpha_threshold():
    """Eq. 34 with a fixed threshold: a robot whose s^r is under active_threshold everywhere has q^d = 0."""
    s_r = np.array([0.0, 0.09, 0.05, 0.0])  # robot between neurons 1 and 2, 26 px from 1 at sigma 12 px
    q = desired_next_state(chain(4), np.ones(3), s_r, np.array([0.6, 0.7, 0.8, 1.0]))
    assert np.array_equal(q, np.zeros(4))


def test_qd_of_a_robot_far_from_every_neuron_points_onwards_with_a_relative_alpha():
    """Eq. 34 with relative_alpha: alpha is the robot's nearest neurons, and q^d peaks on the goal side of the nearest."""
    s_r = np.array([0.0, 0.09, 0.05, 0.0])
    q = desired_next_state(chain(4), np.ones(3), s_r, np.array([0.6, 0.7, 0.8, 1.0]), relative_alpha=True)
    assert q.max() == pytest.approx(1.0)
    assert int(np.argmax(q)) == 2


def test_relative_alpha_leaves_a_robot_on_a_neuron_as_it_was():
    """relative_alpha with the robot on a neuron (max s^r = 1) gives the q^d of the fixed threshold."""
    s_r, r = robot_mid_chain(7)
    q_fixed = desired_next_state(chain(7), np.ones(6), s_r, r)
    q_rel = desired_next_state(chain(7), np.ones(6), s_r, r, relative_alpha=True)
    assert np.array_equal(q_fixed, q_rel)


def test_qd_is_zero_without_reward():
    """Eq. 34: with no reward anywhere q^d is the zero vector, not NaN."""
    q = desired_next_state(chain(3), np.ones(2), np.array([1.0, 0.0, 0.0]), np.zeros(3))
    assert np.array_equal(q, np.zeros(3))


def test_greedy_qd_reaches_goal_from_every_grid_node():
    """Eqs. 27-34: following the neighbour with the largest q^d reaches the goal from any node."""
    pos, edges = grid_graph(8, 6)
    n = len(pos)
    goal = 29
    m = goodness_from_hypotheses(pos, pos[goal : goal + 1], np.ones(1))
    c = np.ones(len(edges))
    cfg = PlanningConfig()
    r = spread_reward(n, edges, c, initial_reward(m, cfg), cfg.discount, cfg.combine)
    nbrs = [set() for _ in range(n)]
    for i, j in edges:
        nbrs[i].add(int(j))
        nbrs[j].add(int(i))
    hops = hops_from(n, edges, goal)
    for start in range(n):
        node, steps = start, 0
        while node != goal and steps <= hops[start]:
            s_r = np.exp(-((pos - pos[node]) ** 2).sum(axis=1) / (2 * 20.0**2))
            q = desired_next_state(edges, c, s_r, r)
            cand = sorted(nbrs[node])
            node = cand[int(np.argmax(q[cand]))]
            steps += 1
        assert node == goal, f"start {start} did not reach the goal"
        assert steps == hops[start]


def test_initial_reward_marks_only_close_neurons():
    """Eqs. 29-30: by default only neurons matching at least 54 % as well as the best become seeds."""
    m = np.array([1.0, 0.6, 0.4, 0.0])
    r0 = initial_reward(m, PlanningConfig())
    assert r0[0] == 1.0 and r0[1] > 0 and r0[2] == 0.0 and r0[3] == 0.0


def test_edges_out_of_range_are_refused():
    """Input check: an edge naming a missing neuron raises ValueError naming edges."""
    with pytest.raises(ValueError, match="edges"):
        spread_reward(3, np.array([[0, 3]]), np.ones(1), np.ones(3))


def test_weights_outside_unit_interval_are_refused():
    """Input check: a connection weight above 1 raises ValueError naming c."""
    with pytest.raises(ValueError, match="c:"):
        spread_reward(3, chain(3), np.array([1.0, 1.5]), np.ones(3))


def test_config_rejects_discount_of_one():
    """PlanningConfig: lambda = 1 (no discount) is refused."""
    with pytest.raises(ConfigError, match="discount"):
        PlanningConfig(discount=1.0)


@settings(max_examples=60, deadline=None)
@given(
    n=st.integers(1, 12),
    data=st.data(),
    combine=st.sampled_from(["max", "sum"]),
)
def test_reward_and_qd_stay_finite_and_bounded(n, data, combine):
    """Eqs. 31-34 on any small graph: r in [0, n max r0] without NaN, q^d in [0, 1] with max 1 or all 0."""
    pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]
    chosen = data.draw(st.lists(st.sampled_from(pairs), unique=True, max_size=len(pairs))) if pairs else []
    edges = np.array(chosen, dtype=np.int64).reshape(-1, 2)
    c = np.array(data.draw(st.lists(st.floats(0.0, 1.0), min_size=len(edges), max_size=len(edges))))
    r0 = np.array(data.draw(st.lists(st.floats(0.0, 1.0), min_size=n, max_size=n)))
    s_r = np.array(data.draw(st.lists(st.floats(0.0, 1.0), min_size=n, max_size=n)))
    r = spread_reward(n, edges, c, r0, 0.9, combine)
    assert np.all(np.isfinite(r)) and np.all(r >= 0.0)
    assert np.all(r <= n * r0.max() + 1e-12)
    assert np.all(r[r0 > 0] >= r0[r0 > 0] * (1 - 1e-12))
    q = desired_next_state(edges, c, s_r, r)
    assert np.all(np.isfinite(q)) and np.all((q >= 0.0) & (q <= 1.0))
    assert q.max() == 0.0 or q.max() == pytest.approx(1.0)


def test_printed_softmax_is_selected_by_the_config():
    """PlanningConfig(relative_softmax=False) seeds Eq. 30 from e^m / sum e^m, Eq. 29 as printed."""
    m = np.array([1.0, 0.5, 0.0])
    e = np.exp(m)
    r0 = initial_reward(m, PlanningConfig(relative_softmax=False, threshold=0.0))
    assert np.allclose(r0, e / e.sum())


def test_printed_softmax_with_threshold_keeps_only_the_share_above_it():
    """Eq. 30 after the printed softmax keeps a neuron only when its share e^m / sum e^m exceeds threshold_m."""
    m = np.array([1.0, 0.0, 0.0, 0.0])  # shares e/(e+3) = 0.475 and 1/(e+3) = 0.175
    r0 = initial_reward(m, PlanningConfig(relative_softmax=False, threshold=0.2))
    assert r0[0] > 0.0 and np.all(r0[1:] == 0.0)


def test_qd_softmax_read_out_is_a_softmax_over_the_rated_neurons():
    """Eq. 34's softmax read-out: exp(q / T) over the neurons next to alpha, summing to 1; others 0."""
    n = 7
    s_r, r = robot_mid_chain(n)
    scaled = desired_next_state(chain(n), np.ones(n - 1), s_r, r)
    q = desired_next_state(chain(n), np.ones(n - 1), s_r, r, softmax_temperature=0.5)
    z = np.exp(scaled[[2, 4]] / 0.5)
    assert q[[2, 4]] == pytest.approx(z / z.sum())
    assert q.sum() == pytest.approx(1.0) and np.all(q[[0, 1, 3, 5, 6]] == 0.0)


def test_qd_softmax_read_out_gives_an_unrewarded_neighbour_a_share():
    """A neighbour of alpha without reward keeps exp(-1/T) of the best one's share (the softmax of q = 0)."""
    edges = np.array([[0, 1], [0, 2]])
    q = desired_next_state(edges, np.ones(2), np.array([1.0, 0.0, 0.0]), np.array([0.5, 1.0, 0.0]),
                           softmax_temperature=1.0)
    assert q[2] / q[1] == pytest.approx(np.exp(-1.0))


def test_qd_softmax_read_out_is_zero_without_reward():
    """With no reward anywhere the softmax read-out is the zero vector too."""
    q = desired_next_state(chain(3), np.ones(2), np.array([1.0, 0.0, 0.0]), np.zeros(3), softmax_temperature=1.0)
    assert np.array_equal(q, np.zeros(3))

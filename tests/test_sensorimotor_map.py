"""Tests of the composed sensorimotor map: learning, planning on a graph, obstacles and appearance hooks."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from nao_bt.model.descriptors import FeatureSet
from nao_bt.model.config import ActionConfig, GWRConfig, MapConfig
from nao_bt.model.graph import Graph
from nao_bt.model.reflex import Reflex
from nao_bt.model.reward import PlanningConfig
from nao_bt.model.sensorimotor_map import ObjectTarget, PersonTarget, SensorimotorMap
from test_gwr import person_walk

ONE = np.array([1.0])


def grid_map(nx: int = 6, ny: int = 5, spacing: float = 30.0, config: MapConfig | None = None) -> SensorimotorMap:
    """A map whose graph is an nx x ny grid, every connection's action weights learned both ways."""
    g = Graph(36, 8)
    for j in range(ny):
        for i in range(nx):
            g.add_neuron(40.0 + spacing * i, 40.0 + spacing * j, 0.09)
    for j in range(ny):
        for i in range(nx):
            k = j * nx + i
            if i + 1 < nx:
                g.add_edge(k, k + 1)
            if j + 1 < ny:
                g.add_edge(k, k + nx)
    smap = SensorimotorMap(config, graph=g)
    for i, j in g.edges().tolist():
        for _ in range(10):
            smap.actions.learn_transition(i, j)
    return smap


def at(smap: SensorimotorMap, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Robot hypotheses: certainly at neuron k's position."""
    return smap.graph.positions()[k][None, :], ONE


def features(rng: np.random.Generator, n: int = 40) -> FeatureSet:
    """A random SIFT-like feature set."""
    kp = rng.uniform(0, 320, (n, 2)).astype(np.float32)
    desc = rng.random((n, 128)).astype(np.float32)
    return FeatureSet(kp, desc, "sift")


def test_repr_names_neurons_and_edges():
    """The map's repr gives its neuron and edge counts."""
    r = repr(grid_map(3, 2))
    assert "neurons=6" in r and "edges=7" in r


def test_observing_a_person_walking_along_x_learns_plus_and_minus_x_actions():
    """Walking back and forth along +x teaches the connections 90 deg one way and -90 deg the other."""
    smap = SensorimotorMap()
    xs = np.concatenate([np.arange(20.0, 300.0, 1.0), np.arange(300.0, 20.0, -1.0)] * 4)
    walk = np.column_stack((xs, np.full_like(xs, 120.0)))
    for xi in walk:
        smap.observe_person(xi)
    g = smap.graph
    learned = 0
    for i, j in g.edges().tolist():
        if not g.w_fwd[g.edge_row(i, j)].any():
            continue
        learned += 1
        dx = g.positions()[j, 0] - g.positions()[i, 0]
        expect = math.pi / 2 if dx > 0 else -math.pi / 2
        assert abs(math.remainder(smap.actions.preferred_direction(i, j) - expect, 2 * math.pi)) < math.radians(10)
        assert abs(math.remainder(smap.actions.preferred_direction(j, i) + expect, 2 * math.pi)) < math.radians(10)
    assert learned >= 5


def test_learn_trajectory_equals_observing_sample_by_sample():
    """The fast batch path learns exactly what observe_person does sample by sample."""
    walk = person_walk(np.random.default_rng(4), 3000)
    a, b = SensorimotorMap(), SensorimotorMap()
    a.learn_trajectory(walk)
    for xi in walk:
        b.observe_person(xi)
    assert np.array_equal(a.graph.positions(), b.graph.positions())
    assert np.array_equal(a.graph.action_weights()[0], b.graph.action_weights()[0])
    assert a.prev_winner == b.prev_winner


def test_robot_activity_is_the_weighted_sum_of_eq1_over_hypotheses():
    """s^r_i = sum_s w_s exp(-||v_i - xi_s||^2 / (2 sigma^2))."""
    smap = grid_map(3, 2)
    hyps = np.array([[40.0, 40.0], [70.0, 55.0]])
    w = np.array([0.7, 0.3])
    pos = smap.graph.positions()
    expect = sum(w[s] * np.exp(-((pos - hyps[s]) ** 2).sum(1) / 800.0) for s in range(2))
    assert np.allclose(smap.robot_activity(hyps, w), expect)


def test_following_q_d_from_every_node_of_a_grid_reaches_the_goal():
    """From any node, stepping to the neuron with the largest q^d reaches the goal in a shortest path."""
    nx, ny = 6, 5
    smap = grid_map(nx, ny)
    goal = nx * ny - 1
    target = PersonTarget(smap.graph.positions()[goal][None, :], ONE)
    for start in range(nx * ny):
        k, steps = start, 0
        sx, sy = start % nx, start // nx
        shortest = (nx - 1 - sx) + (ny - 1 - sy)
        while k != goal and steps <= shortest:
            res = smap.plan(at(smap, k), target)
            k = int(np.argmax(res.q_d))
            steps += 1
        assert k == goal and steps == shortest, f"start {start}: ended at {k} after {steps} steps"


def test_planned_heading_points_along_the_corridor_to_the_goal():
    """In a corridor with the goal to the +x side, the DNF's O^d settles within 20 deg of 90 deg."""
    smap = grid_map(8, 1)
    target = PersonTarget(smap.graph.positions()[7][None, :], ONE)
    for _ in range(30):
        res = smap.plan(at(smap, 2), target, robot_orientation=0.0)
    assert abs(math.degrees(res.o_d) - 90.0) < 20.0
    assert res.turn == pytest.approx(smap.config.dnf.c_o)  # facing 0 deg, it turns towards +90 deg


def test_at_target_when_the_robot_is_on_the_goal():
    """at_target is True only when the robot's most active neuron holds initial reward."""
    smap = grid_map(4, 1)
    target = PersonTarget(smap.graph.positions()[3][None, :], ONE)
    assert smap.plan(at(smap, 3), target).at_target
    assert not smap.plan(at(smap, 0), target).at_target


@pytest.fixture(scope="module")
def room() -> SensorimotorMap:
    """A map learned from a 20,000-sample person walk in the room."""
    smap = SensorimotorMap()
    smap.learn_trajectory(person_walk(np.random.default_rng(8), 20000))
    return smap


def test_a_point_robot_steered_by_the_map_reaches_the_person(room):
    """A robot walking 2 px per tick and turning by the heading command reaches the target."""
    target_xy = np.array([280.0, 200.0])
    target = PersonTarget(target_xy[None, :], ONE)
    room.dnf.reset()
    pos, ori = np.array([40.0, 40.0]), 0.0  # facing +y, about 56 deg off the target's direction
    for _ in range(400):
        res = room.plan((pos[None, :], ONE), target, ori)
        if res.at_target:
            break
        ori += 0.5 * res.turn
        pos = pos + 2.0 * np.array([math.sin(ori), math.cos(ori)])
    assert res.at_target and np.hypot(*(pos - target_xy)) < 3 * room.config.gwr.sigma


def test_plan_drives_towards_person_hypotheses():
    """Eqs. 27-34: with a person at one grid corner, q^d from the opposite corner points at both ways there."""
    smap = grid_map(5, 5)
    res = smap.plan(at(smap, 0), PersonTarget(smap.graph.positions()[24][None, :], ONE))
    assert res.r.argmax() == 24
    assert res.q_d[1] == pytest.approx(1.0) and res.q_d[5] == pytest.approx(1.0)


def test_plan_uses_the_planning_sigma_for_the_robot_activity():
    """plan's s^r is Eq. 1 with PlanningConfig.robot_sigma (12 px), not the GWR's 20 px."""
    smap = grid_map(3, 1, spacing=10.0)
    res = smap.plan(at(smap, 0), PersonTarget(smap.graph.positions()[2][None, :], ONE))
    assert smap.planning_sigma == 12.0
    assert res.s_r[1] == pytest.approx(math.exp(-100.0 / (2 * 12.0**2)))


def test_plan_gives_a_heading_to_a_robot_between_neurons_far_from_all():
    """With the tuned planning (relative_alpha), a robot 27 px from the nearest neuron (s^r < 0.1) still gets q^d and O^d."""
    smap = grid_map(6, 1, spacing=60.0)
    robot = (np.array([[70.0, 67.0]]), ONE)  # 27 px off the corridor's neuron 1 (s^r 0.08 at 12 px)
    target = PersonTarget(smap.graph.positions()[5][None, :], ONE)
    for _ in range(30):
        res = smap.plan(robot, target, robot_orientation=0.0)
    assert res.s_r.max() < smap.config.planning.active_threshold
    assert res.q_d.max() > 0.0
    assert abs(math.degrees(res.o_d) - 90.0) < 30.0  # along the corridor towards the person at +x


def test_plan_leaves_a_robot_far_from_all_neurons_without_q_d_in_the_paper_preset():
    """With relative_alpha off (the paper preset's Eq. 34), the same robot has q^d = 0 and no heading."""
    cfg = MapConfig(planning=PlanningConfig(relative_alpha=False))
    smap = grid_map(6, 1, spacing=60.0, config=cfg)
    res = smap.plan((np.array([[70.0, 67.0]]), ONE), PersonTarget(smap.graph.positions()[5][None, :], ONE), 0.0)
    assert not np.any(res.q_d > 0.0)
    assert math.isnan(res.o_d)


def test_planning_sigma_of_zero_is_the_gwr_sigma():
    """PlanningConfig.robot_sigma = 0 plans with GWRConfig.sigma."""
    smap = grid_map(3, 1, spacing=10.0, config=MapConfig(planning=PlanningConfig(robot_sigma=0.0)))
    res = smap.plan(at(smap, 0), PersonTarget(smap.graph.positions()[2][None, :], ONE))
    assert smap.planning_sigma == smap.config.gwr.sigma
    assert res.s_r[1] == pytest.approx(math.exp(-100.0 / (2 * smap.config.gwr.sigma**2)))


def blocked_ticks(smap: SensorimotorMap, reflex: Reflex, res, sonar_m: float, n: int, t0: float = 0.0):
    """n reflex ticks 0.1 s apart at neuron 1 with both sonars at sonar_m metres, after the plan res at t0."""
    step = None
    for k in range(n):
        t = t0 + 0.1 * (k + 1)
        step = reflex.step(np.full(2, sonar_m), t, 0.1, smap=smap, robot=at(smap, 1), plan_reward=res.r, plan_t=t - 0.1)
    return step


def test_blocked_connection_loses_weight_and_reward_goes_around():
    """Sonar readings under gamma lower the travelled connection's weight in the map itself."""
    smap = grid_map(4, 1)
    target = PersonTarget(smap.graph.positions()[3][None, :], ONE)
    res = smap.plan(at(smap, 1), target)
    step = blocked_ticks(smap, Reflex(), res, 0.3, 30)
    assert step.firing and step.blocked_edge == smap.graph.edge_row(1, 2)
    assert smap.graph.weights()[step.blocked_edge] < 0.1
    res2 = smap.plan(at(smap, 0), target)
    assert res2.r[0] < 0.5 * res.r[0]


def test_clear_sonar_recovers_a_lowered_weight_slowly():
    """With clear readings the lowered connection near the robot recovers, more slowly than it fell."""
    smap = grid_map(4, 1)
    target = PersonTarget(smap.graph.positions()[3][None, :], ONE)
    res = smap.plan(at(smap, 1), target)
    row = smap.graph.edge_row(1, 2)
    reflex = Reflex()
    blocked_ticks(smap, reflex, res, 0.3, 1)
    fell = 1.0 - smap.graph.weights()[row]
    before = smap.graph.weights()[row]
    blocked_ticks(smap, reflex, res, 2.0, 1, t0=0.1)
    rose = smap.graph.weights()[row] - before
    assert 0.0 < rose < fell


def test_lower_walked_takes_one_step_of_eq38_towards_zero():
    """lower_walked lowers the connection the plan walks by tau_1 of the way to 0, and only that one."""
    smap = grid_map(4, 1)
    res = smap.plan(at(smap, 1), PersonTarget(smap.graph.positions()[3][None, :], ONE))
    edge = smap.lower_walked(res.s_r, res.q_d, math.pi / 2)  # facing +x, along the corridor
    c = smap.graph.weights()
    assert edge == smap.graph.edge_row(1, 2)
    assert c[edge] == pytest.approx(1.0 - smap.config.obstacle.tau_1)
    assert np.all(np.delete(c, edge) == 1.0)


def test_lower_walked_ignores_a_plan_for_another_map_size():
    """lower_walked changes nothing for an s^r of the wrong length (the map grew since the plan)."""
    smap = grid_map(4, 1)
    assert smap.lower_walked(np.ones(3), np.ones(3), math.nan) == -1
    assert np.all(smap.graph.weights() == 1.0)


def test_appearance_is_stored_at_the_robots_neuron_and_found_by_an_object_query():
    """Features seen at a neuron (Eq. 13) make that neuron the best match of the same query (Eq. 28)."""
    smap = grid_map(4, 2)
    rng = np.random.default_rng(5)
    fs = features(rng)
    assert smap.observe_appearance(at(smap, 5), fs) == 5
    smap.observe_appearance(at(smap, 1), features(rng))
    m = smap.goodness(ObjectTarget(fs))
    assert int(np.argmax(m)) == 5 and m[5] > 0.9


def test_object_goodness_ignores_what_was_seen_at_far_apart_places():
    """goodness(ObjectTarget) is the place-aware test: a view stored at two distant neurons matches neither."""
    smap = grid_map(6, 2)  # neurons 0 and 5 lie 150 px apart, beyond the 40 px place radius
    rng = np.random.default_rng(7)
    everywhere, book = features(rng), features(rng)
    smap.appearance.add(0, everywhere)
    smap.appearance.add(5, everywhere)
    smap.appearance.add(8, book)
    m = smap.goodness(ObjectTarget(everywhere))
    assert m[0] == 0.0 and m[5] == 0.0
    assert smap.goodness(ObjectTarget(book))[8] > 0.9


def test_object_match_is_the_goodness_of_an_object_target():
    """object_match (what SetTargetObject uses) and goodness(ObjectTarget) give the same vector."""
    smap = grid_map(4, 2)
    rng = np.random.default_rng(8)
    for k in (1, 6):
        smap.appearance.add(k, features(rng))
    query = features(rng)
    smap.appearance.add(3, query)
    assert np.array_equal(smap.object_match(query), smap.goodness(ObjectTarget(query)))


def test_removed_neurons_carry_their_appearance_and_person_track_along():
    """When GWR removes a neuron, the appearance sets and the previous winner move to the new indices."""
    g = Graph(36, 8)
    g.add_neuron(200.0, 200.0, 1.0)  # 0: far, only linked to A
    g.add_neuron(0.0, 0.0, 1.0)  # 1: A
    g.add_neuron(15.0, 0.0, 1.0)  # 2: B
    g.add_edge(0, 1)
    g.add_edge(1, 2)
    smap = SensorimotorMap(MapConfig(gwr=GWRConfig(age_max=5)), graph=g)
    rng = np.random.default_rng(6)
    fs = features(rng)
    assert smap.appearance.add(2, fs)
    removed = False
    for _ in range(8):
        removed |= smap.observe_person(np.array([3.0, 0.0])).removed
    assert removed and smap.n_neurons == 2
    assert smap.prev_winner == 0  # A, renumbered from 1
    assert smap.appearance.count(1) == 1 and smap.appearance.count(0) == 0


def test_plan_without_any_robot_hypothesis_gives_no_command():
    """With no robot hypothesis there is no activity, no desired state and no turn."""
    smap = grid_map(3, 1)
    target = PersonTarget(smap.graph.positions()[2][None, :], ONE)
    res = smap.plan((np.zeros((0, 2)), np.zeros(0)), target, 0.0)
    assert not res.q_d.any() and res.turn == 0.0 and not res.at_target


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**32 - 1), st.lists(st.tuples(st.floats(0.0, 1.0), st.floats(0.0, 1.0)), min_size=1, max_size=15))
def test_learning_planning_and_obstacles_keep_the_map_valid(seed, sonars):
    """Any mix of learning, planning and sonar readings keeps c in [0, 1], no NaN, edges on existing neurons."""
    rng = np.random.default_rng(seed)
    smap = SensorimotorMap(MapConfig(gwr=GWRConfig(age_max=15)))
    walk = person_walk(rng, 1200, speed=float(rng.uniform(0.5, 6.0)))
    target = PersonTarget(rng.uniform(0, 320, (3, 2)), rng.dirichlet(np.ones(3)))
    reflex = Reflex()
    for k, (s1, s2) in enumerate(sonars):
        smap.learn_trajectory(walk[k * 80 : (k + 1) * 80])
        robot = (rng.uniform(0, 320, (2, 2)), np.array([0.6, 0.4]))
        heading = float(rng.uniform(-np.pi, np.pi))
        res = smap.plan(robot, target, heading)
        reflex.step(0.3 + 0.5 * np.array([s1, s2]), 0.1 * (k + 1), 0.1, smap=smap, robot=robot, heading=heading,
                    plan_reward=res.r, plan_t=0.1 * (k + 1))
        g = smap.graph
        c, e = g.weights(), g.edges()
        assert ((c >= 0.0) & (c <= 1.0)).all()
        assert np.isfinite(g.positions()).all() and np.isfinite(res.u).all() and np.isfinite(res.r).all()
        assert np.isfinite(res.action_input).all() and np.isfinite(res.turn)
        assert e.size == 0 or (e.min() >= 0 and e.max() < g.n_neurons and (e[:, 0] < e[:, 1]).all())


def test_learning_all_winner_edges_leaves_no_edge_without_action_weights():
    """With Eq. 20 over all the winner's connections, every connection of a learned walk has action weights."""
    smap = SensorimotorMap(MapConfig(action=ActionConfig(learn_all_winner_edges=True)))
    smap.learn_trajectory(person_walk(np.random.default_rng(4), 3000))
    wf, wb = smap.graph.action_weights()
    assert (wf.any(axis=1) & wb.any(axis=1)).all()


def test_learn_trajectory_equals_observing_sample_by_sample_with_all_winner_edges():
    """The batch path and observe_person learn the same weights when all winner edges learn."""
    walk = person_walk(np.random.default_rng(5), 2000)
    cfg = MapConfig(action=ActionConfig(learn_all_winner_edges=True))
    a, b = SensorimotorMap(cfg), SensorimotorMap(cfg)
    a.learn_trajectory(walk)
    for xi in walk:
        b.observe_person(xi)
    assert np.array_equal(a.graph.action_weights()[0], b.graph.action_weights()[0])
    assert np.array_equal(a.graph.action_weights()[1], b.graph.action_weights()[1])


def test_plan_reads_q_d_out_with_a_softmax_when_configured():
    """PlanningConfig.softmax_next_state makes plan's q^d a softmax over alpha's neighbours (sums to 1)."""
    smap = grid_map(5, 1, config=MapConfig(planning=PlanningConfig(softmax_next_state=True, next_state_temperature=0.5)))
    res = smap.plan(at(smap, 2), PersonTarget(smap.graph.positions()[4][None, :], ONE))
    assert res.q_d.sum() == pytest.approx(1.0)
    assert int(np.argmax(res.q_d)) == 3


@pytest.mark.parametrize("form", ["pooled", "per_set", "place"])
def test_object_match_uses_the_configured_form_of_eq28(form):
    """SensorimotorMap.object_match computes the Eq. 28 form AppearanceConfig.match names."""
    from nao_bt.model.appearance import AppearanceConfig
    from nao_bt.model.matching import match_scores, place_match_scores, pooled_match_scores

    rng = np.random.default_rng(11)
    smap = grid_map(3, 1, config=MapConfig(appearance=AppearanceConfig(match=form, dedup=False)))
    obj = features(rng)
    for k in range(3):
        smap.appearance.add(k, obj if k == 0 else features(rng))
        smap.appearance.add(k, features(rng))
    query = FeatureSet(obj.keypoints, obj.descriptors + 0.01, "sift")
    expect = {"pooled": lambda: pooled_match_scores(smap.appearance, query, 3),
              "per_set": lambda: match_scores(smap.appearance, query, 3),
              "place": lambda: place_match_scores(smap.appearance, query, smap.graph.positions(), 40.0)}[form]()
    assert np.array_equal(smap.object_match(query), expect)


def test_object_match_counts_matched_keypoints_without_match_fraction():
    """AppearanceConfig.match_fraction false gives Eq. 28 as the number of matched query keypoints."""
    from nao_bt.model.appearance import AppearanceConfig

    rng = np.random.default_rng(12)
    frac = grid_map(3, 1)
    count = grid_map(3, 1, config=MapConfig(appearance=AppearanceConfig(match_fraction=False)))
    obj = features(rng)
    for smap in (frac, count):
        smap.appearance.add(0, obj)
        smap.appearance.add(2, features(rng))
    query = FeatureSet(obj.keypoints, obj.descriptors + 0.01, "sift")
    assert np.array_equal(count.object_match(query), frac.object_match(query) * len(query))
    assert count.object_match(query)[0] == len(query)


def test_planning_again_on_an_unchanged_map_gives_the_same_reward_and_a_lowered_weight_changes_it():
    """The remembered reward spread is reused only for equal inputs: lowering a connection's weight spreads anew."""
    smap = grid_map()
    goal = PersonTarget(smap.graph.positions()[29][None, :], ONE)
    first = smap.plan(at(smap, 0), goal, 0.0).r.copy()
    again = smap.plan(at(smap, 0), goal, 0.0).r
    np.testing.assert_array_equal(first, again)
    k = int(np.flatnonzero((smap.graph.edges() == [28, 29]).all(axis=1))[0])
    smap.graph.set_weights(np.array([k]), np.array([0.0]))
    lowered = smap.plan(at(smap, 0), goal, 0.0).r
    assert lowered[28] < first[28]

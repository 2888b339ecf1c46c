"""Tests of the sonar reflex and the adaptation it drives (Eqs. 35-39), nao_bt/model/reflex.py."""

from __future__ import annotations

import math

import numpy as np
import pytest

from nao_bt.model.config import MapConfig
from nao_bt.model.graph import Graph
from nao_bt.model.obstacle import ObstacleConfig, normalize_sonar, obstacle_signal
from nao_bt.model.reflex import Reflex
from nao_bt.model.sensorimotor_map import PersonTarget, SensorimotorMap

ONE = np.array([1.0])
CLEAR = np.array([2.55, 2.55])  # [m]
NEAR = np.array([0.3, 0.3])  # [m]: G far under 0.8 gamma
PERIOD = 0.1  # [s]


def corridor(n: int = 4, spacing: float = 30.0) -> SensorimotorMap:
    """A map of n neurons in a row along +x, each connection's action weights learned both ways."""
    g = Graph(36, 8)
    for i in range(n):
        g.add_neuron(40.0 + spacing * i, 40.0, 0.09)
    for i in range(n - 1):
        g.add_edge(i, i + 1)
    smap = SensorimotorMap(graph=g)
    for i, j in g.edges().tolist():
        for _ in range(10):
            smap.actions.learn_transition(i, j)
    return smap


def at(smap: SensorimotorMap, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Robot hypotheses: certainly at neuron k's position."""
    return smap.graph.positions()[k][None, :], ONE


def tick(reflex: Reflex, sonar_m, t: float, smap: SensorimotorMap | None = None, plan=None, adapt: bool = True):
    """One reflex tick at neuron 1 facing +x, with the plan made one period earlier."""
    return reflex.step(np.asarray(sonar_m, dtype=float), t, PERIOD, smap=smap,
                       robot=None if smap is None else at(smap, 1), heading=math.pi / 2,
                       plan_reward=None if plan is None else plan.r, plan_t=t - PERIOD, adapt=adapt)


def planned(smap: SensorimotorMap):
    """A plan from neuron 1 towards neuron 3."""
    return smap.plan(at(smap, 1), PersonTarget(smap.graph.positions()[3][None, :], ONE), math.pi / 2)


def test_without_a_map_the_reflex_commands_and_adapts_nothing():
    """No map: a near reading still backs off and turns, with no connection held."""
    step = tick(Reflex(), NEAR, 1.0)
    cfg = ObstacleConfig()
    assert step.firing and step.active and step.blocked_edge == -1 and not step.lowered
    assert step.forward == cfg.backward_speed and abs(step.turn) == cfg.c_o


def test_signal_is_eq35_of_the_normalized_metres():
    """The tick's G is Eq. 35 of the readings normalized from metres."""
    step = tick(Reflex(), [0.4, 0.6], 1.0)
    s = normalize_sonar(np.array([0.4, 0.6]))
    assert step.G == obstacle_signal(float(s[0]), float(s[1]))


def test_clear_readings_do_not_take_control():
    """Readings beyond the reliable band leave the reflex inactive, with no command and no event."""
    step = tick(Reflex(), CLEAR, 1.0)
    assert not step.active and step.forward == 0.0 and step.turn == 0.0 and step.events == ()


def test_onset_event_names_the_readings_and_the_held_connection():
    """The firing tick records reflex_on with G, s1, s2, the held edge and its onset weight."""
    smap = corridor()
    step = tick(Reflex(), NEAR, 1.0, smap, planned(smap))
    (name, data), = step.events
    assert name == "reflex_on" and data["edge"] == smap.graph.edge_row(1, 2) and data["c0"] == 1.0
    assert data["G"] == step.G and data["s1"] == 0.0 and data["s2"] == 0.0


def test_reflex_holds_control_until_g_rises_above_release():
    """Once fired, a G between gamma and release keeps the reflex turning on the spot (hysteresis)."""
    cfg = ObstacleConfig()
    between = 0.3 + 0.5 * np.full(2, 0.3)  # G about 0.73: above gamma, under release
    assert cfg.gamma < obstacle_signal(0.3, 0.3) < cfg.release
    reflex = Reflex()
    tick(reflex, NEAR, 1.0)
    step = tick(reflex, between, 1.1)
    assert step.active and not step.firing and step.forward == 0.0 and step.turn != 0.0
    assert not tick(Reflex(), between, 1.0).active


def test_release_records_duration_and_updates():
    """The tick that hands control back records reflex_off with the activation's duration and Eq. 38 updates."""
    smap = corridor()
    reflex = Reflex()
    plan = planned(smap)
    tick(reflex, NEAR, 1.0, smap, plan)
    tick(reflex, NEAR, 1.1, smap, plan)
    (name, data), = tick(reflex, CLEAR, 1.5, smap, plan).events
    assert name == "reflex_off" and data["duration"] == pytest.approx(0.5) and data["lowered"] == 2


def test_turn_side_is_chosen_at_onset():
    """The side picked when the reflex fires (the freer sonar) is kept while the readings swap."""
    reflex = Reflex()
    first = tick(reflex, [0.35, 0.3], 1.0)
    later = tick(reflex, [0.3, 0.35], 1.1)
    assert first.turn > 0.0 and later.turn == first.turn


def test_a_tie_of_normalized_readings_is_broken_by_the_metres():
    """Both sonars under the band (normalized 0) turn to the side with the larger raw distance."""
    assert tick(Reflex(), [0.25, 0.28], 1.0).turn < 0.0
    assert tick(Reflex(), [0.28, 0.25], 1.0).turn > 0.0


def test_the_firing_tick_counts_as_one_walking_step():
    """A 0.1 s firing tick lowers the held connection by one step's tau_1 towards G c0."""
    smap = corridor()
    step = tick(Reflex(), NEAR, 1.0, smap, planned(smap))
    tau_1 = smap.config.obstacle.tau_1
    assert step.lowered
    assert smap.graph.weights()[step.blocked_edge] == pytest.approx(1.0 + tau_1 * (step.G - 1.0))


def test_the_held_connection_stays_for_the_whole_activation():
    """Later ticks lower the connection chosen at onset even when a new plan would point elsewhere."""
    smap = corridor()
    reflex = Reflex()
    first = tick(reflex, NEAR, 1.0, smap, planned(smap))
    replanned = smap.plan(at(smap, 1), PersonTarget(smap.graph.positions()[0][None, :], ONE), -math.pi / 2)
    assert tick(reflex, NEAR, 1.1, smap, replanned).blocked_edge == first.blocked_edge


def test_a_stale_plan_gives_no_connection_to_lower():
    """A plan older than two control periods gives no travelling direction: nothing is held or lowered."""
    smap = corridor()
    plan = planned(smap)
    step = Reflex().step(NEAR, 5.0, PERIOD, smap=smap, robot=at(smap, 1), heading=math.pi / 2,
                         plan_reward=plan.r, plan_t=4.0)
    assert step.firing and step.blocked_edge == -1 and np.all(smap.graph.weights() == 1.0)


def test_adapt_false_leaves_the_weights_alone():
    """With adapt off the reflex fires but no weight changes."""
    smap = corridor()
    step = tick(Reflex(), NEAR, 1.0, smap, planned(smap), adapt=False)
    assert step.firing and not step.lowered and np.all(smap.graph.weights() == 1.0)


def test_clear_readings_recover_lowered_connections_near_the_robot():
    """While clear, a lowered connection at the robot's neuron rises towards G (Eq. 39)."""
    smap = corridor()
    smap.graph.set_weights(np.arange(smap.graph.n_edges), np.full(smap.graph.n_edges, 0.2))
    tick(Reflex(), CLEAR, 1.0, smap)
    assert smap.graph.weights()[smap.graph.edge_row(1, 2)] > 0.2


def test_the_reflex_uses_the_maps_obstacle_config():
    """A map with a larger gamma makes readings fire that the defaults leave clear."""
    smap = SensorimotorMap(MapConfig(obstacle=ObstacleConfig(gamma=0.95, release=0.96)), graph=corridor().graph)
    mid = np.array([0.45, 0.45])  # G about 0.73
    assert not tick(Reflex(), mid, 1.0).firing
    assert tick(Reflex(), mid, 1.0, smap).firing


def unheld(n: int = 4) -> SensorimotorMap:
    """A corridor map whose reflex re-evaluates Eqs. 36-37 on every firing tick (hold_activation false)."""
    smap = corridor(n)
    return SensorimotorMap(MapConfig(obstacle=ObstacleConfig(hold_activation=False)), graph=smap.graph)


def test_without_hold_the_turn_side_follows_every_reading():
    """hold_activation false: Eq. 36 turns to the freer sonar of each reading, not of the onset's."""
    smap = unheld()
    reflex = Reflex()
    first = tick(reflex, [0.35, 0.3], 1.0, smap)
    later = tick(reflex, [0.3, 0.35], 1.1, smap)
    assert first.turn > 0.0 and later.turn < 0.0


def test_without_hold_a_tie_turns_right_as_printed():
    """hold_activation false: equal normalized readings take Eq. 36's "else" branch (turn right)."""
    assert tick(Reflex(), [0.28, 0.25], 1.0, unheld()).turn < 0.0


def test_without_hold_eq37_follows_the_robot():
    """hold_activation false: a later firing tick at another neuron lowers that neuron's forward connection."""
    smap = unheld(5)
    reflex = Reflex()
    plan = smap.plan(at(smap, 1), PersonTarget(smap.graph.positions()[4][None, :], ONE), math.pi / 2)
    first = reflex.step(NEAR, 1.0, PERIOD, smap=smap, robot=at(smap, 1), heading=math.pi / 2,
                        plan_reward=plan.r, plan_t=1.0 - PERIOD)
    later = reflex.step(NEAR, 1.1, PERIOD, smap=smap, robot=at(smap, 2), heading=math.pi / 2,
                        plan_reward=plan.r, plan_t=1.0 - PERIOD)
    assert first.blocked_edge == smap.graph.edge_row(1, 2) and later.blocked_edge == smap.graph.edge_row(2, 3)

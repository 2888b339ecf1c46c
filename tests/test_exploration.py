"""Tests of learning the map from the robot's own walking: observe_robot, the stop rule and the novelty drive."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

from nao_bt.errors import ConfigError
from nao_bt.model.config import MapConfig
from nao_bt.model.exploration import (
    ObstacleMemory,
    RobotLearningConfig,
    RobotMapLearner,
    familiarity,
    free_points,
    novelty_scores,
    ray_points,
)
from nao_bt.model.graph import Graph
from nao_bt.model.sensorimotor_map import SensorimotorMap


def two_neuron_map() -> SensorimotorMap:
    """A map of two connected neurons 40 px apart along x, no transition learned."""
    g = Graph(36, 8)
    g.add_neuron(100.0, 100.0, 0.09)
    g.add_neuron(140.0, 100.0, 0.09)
    g.add_edge(0, 1)
    return SensorimotorMap(MapConfig(), graph=g)


def test_observe_robot_grows_the_map_along_the_robots_walk():
    """A robot walking a straight line grows a chain of neurons along it, none off the line."""
    smap = SensorimotorMap()
    for x in np.arange(40.0, 280.0, 4.0):
        smap.observe_robot(np.array([x, 120.0]))
    pos = smap.graph.positions()
    assert smap.n_neurons >= 6
    assert np.all(np.abs(pos[:, 1] - 120.0) < 1.0)
    assert pos[:, 0].max() - pos[:, 0].min() > 150.0


def test_observe_robot_learns_the_direction_it_walked():
    """The action weights learned from a robot walking a line to and fro code the line's direction (+pi/2 eastwards)."""
    smap = SensorimotorMap()
    line = np.arange(40.0, 280.0, 4.0)
    for _ in range(5):
        for x in np.concatenate([line, line[::-1]]):
            smap.observe_robot(np.array([x, 120.0]))
    x = smap.graph.positions()[:, 0]
    pairs = [(a, b) if x[a] < x[b] else (b, a) for a, b in smap.graph.edges().tolist()]  # west end first
    learned = [smap.actions.preferred_direction(a, b) for a, b in pairs]
    learned = [o for o in learned if math.isfinite(o)]
    assert len(learned) >= 5
    assert all(abs(o - math.pi / 2) < math.radians(10.0) for o in learned)


def test_robot_and_person_tracks_are_kept_apart():
    """Alternating samples of a person at one neuron and the robot at its neighbour teach no transition."""
    smap = two_neuron_map()
    for _ in range(10):
        smap.observe_person(np.array([100.0, 100.0]))
        smap.observe_robot(np.array([140.0, 100.0]))
    assert smap.actions.n_learned == 0


def test_robot_moving_between_neighbours_learns_a_transition():
    """The robot's own move from one neuron to its connected neighbour is learned (Eqs. 15-20)."""
    smap = two_neuron_map()
    smap.observe_robot(np.array([100.0, 100.0]))
    smap.observe_robot(np.array([140.0, 100.0]))
    assert smap.actions.n_learned == 1


def test_forget_robot_ends_the_track():
    """After forget_robot the next robot sample starts a new track: no transition across the gap."""
    smap = two_neuron_map()
    smap.observe_robot(np.array([100.0, 100.0]))
    smap.forget_robot()
    smap.observe_robot(np.array([140.0, 100.0]))
    assert smap.actions.n_learned == 0


def test_robot_learning_config_rejects_a_negative_spacing():
    """RobotLearningConfig with a negative sample spacing is a ConfigError naming the field."""
    with pytest.raises(ConfigError, match="sample_spacing_px"):
        RobotLearningConfig(sample_spacing_px=-1.0)


def test_map_config_round_trips_the_robot_learning_section():
    """MapConfig's JSON keeps a changed robot_learning section."""
    cfg = MapConfig.from_dict({"robot_learning": {"quiet_seconds": 12.5, "min_neurons": 4}})
    back = MapConfig.from_json(cfg.to_json())
    assert back.robot_learning == RobotLearningConfig(quiet_seconds=12.5, min_neurons=4)


def test_learner_samples_once_per_spacing_walked():
    """Walking 1 px per image with a 4 px spacing learns about one position in four."""
    smap = SensorimotorMap()
    lr = RobotMapLearner(RobotLearningConfig(sample_spacing_px=4.0))
    for k in range(400):
        lr.step(smap, np.array([50.0 + k, 100.0]), 0.1 * k)
    assert 95 <= lr.samples <= 101


@dataclass
class _Step:
    inserted: bool


class _StubMap:
    """Stands in for a SensorimotorMap: every sample inserts a neuron or none, and walks no new connection."""

    def __init__(self, inserting: bool) -> None:
        self.inserting = inserting

    def observe_robot(self, xi: np.ndarray) -> _Step:
        return _Step(self.inserting)

    def walked_connections(self) -> np.ndarray:
        return np.zeros(3, dtype=bool)

    def forget_robot(self) -> None:
        pass


def _walk(lr: RobotMapLearner, smap: _StubMap, points: np.ndarray, t0: float, dt: float = 0.1) -> float:
    for k, p in enumerate(points):
        lr.step(smap, p, t0 + dt * k)
    return t0 + dt * len(points)


def test_stop_rule_waits_for_quiet_seconds_without_insertion():
    """Walking round a known loop, the map counts as grown only once quiet_seconds passed with no insertion."""
    cfg = RobotLearningConfig(quiet_seconds=30.0, min_neurons=2)
    lr = RobotMapLearner(cfg)
    loop = np.stack([100 + 30 * np.cos(np.linspace(0, 2 * np.pi, 100)),
                     100 + 30 * np.sin(np.linspace(0, 2 * np.pi, 100))], axis=1)
    t = _walk(lr, _StubMap(True), loop, 0.0)  # 10 s of growing
    quiet = _StubMap(False)
    t = _walk(lr, quiet, loop, t)  # 10 s quiet: not yet
    assert not lr.stopped(20)
    for _ in range(3):  # 30 s more, the same loop
        t = _walk(lr, quiet, loop, t)
    assert lr.stopped(20)


def test_stop_rule_waits_while_the_track_still_grows():
    """With no insertion but the robot still walking into new cells, the map does not count as grown."""
    cfg = RobotLearningConfig(quiet_seconds=10.0, min_neurons=2, track_cell_px=20.0)
    lr = RobotMapLearner(cfg)
    line = np.stack([np.linspace(0.0, 300.0, 600), np.full(600, 50.0)], axis=1)  # 60 s, a new cell every 4 s
    _walk(lr, _StubMap(False), line, 0.0)
    assert lr.quiet_s >= cfg.quiet_seconds
    assert not lr.stopped(20)


def test_untracked_time_is_not_walking_time():
    """Images without a robot position end the track and add nothing to the walking time."""
    lr = RobotMapLearner()
    smap = _StubMap(False)
    lr.step(smap, np.array([10.0, 10.0]), 0.0)
    lr.step(smap, np.array([11.0, 10.0]), 1.0)
    for k in range(50):
        lr.step(smap, None, 2.0 + k)
    lr.step(smap, np.array([12.0, 10.0]), 60.0)
    assert lr.walked_s == pytest.approx(1.0)


def test_stop_rule_needs_min_neurons():
    """A quiet, stable track does not stop learning a map with fewer than min_neurons neurons."""
    lr = RobotMapLearner(RobotLearningConfig(quiet_seconds=1.0, min_neurons=10))
    _walk(lr, _StubMap(False), np.tile([[50.0, 50.0]], (100, 1)), 0.0)
    assert not lr.stopped(9) and lr.stopped(10)


def test_familiarity_is_higher_near_a_habituated_neuron():
    """Floor by a neuron that won often (low counter) is more familiar than by a new one, and far floor is unknown."""
    neurons = np.array([[0.0, 0.0], [5.0, 0.0]])
    f = familiarity(np.array([[0.0, 0.0], [5.0, 0.0], [20.0, 0.0]]), neurons, np.array([0.09, 1.0]), 1.0, 0.5)
    assert f[0] > f[1] > 0.0
    assert f[2] == pytest.approx(0.0, abs=1e-9)


def test_ray_points_run_along_the_image_angle():
    """The last point of a ray at image angle +pi/2 lies length along +x (atan2(dx, dy) convention)."""
    pts = ray_points(np.array([1.0, 2.0]), np.array([math.pi / 2]), 3.0, 6)
    assert pts.shape == (1, 6, 2)
    assert np.allclose(pts[0, -1], [4.0, 2.0])


def test_novelty_prefers_the_unknown_side():
    """With the known floor to the robot's left (-x), the best heading points to +x."""
    neurons = np.stack([np.linspace(-3.0, -0.3, 10), np.zeros(10)], axis=1)
    angles = 2 * np.pi * np.arange(24) / 24
    s = novelty_scores(np.zeros(2), angles, math.nan, neurons, np.full(10, 0.09), 1.0, np.zeros((0, 2)),
                       3.0, 12, 0.5, 0.25, 0.0)
    best = angles[int(np.argmax(s))]
    assert abs(math.remainder(best - math.pi / 2, 2 * math.pi)) <= math.radians(30.0)


def test_remembered_obstacle_blocks_the_heading_towards_it():
    """A remembered obstacle 0.5 m along +x leaves that heading only the floor before it."""
    angles = np.array([math.pi / 2, -math.pi / 2])
    s = novelty_scores(np.zeros(2), angles, math.nan, np.zeros((0, 2)), np.zeros(0), 1.0, np.array([[0.5, 0.0]]),
                       3.0, 12, 0.5, 0.25, 0.0)
    assert s[0] < 0.2 and s[1] == pytest.approx(1.0)


def test_free_points_stop_at_the_first_blocked_point():
    """Points past the first one near an obstacle are not free even where they are clear again."""
    pts = ray_points(np.zeros(2), np.array([math.pi / 2]), 3.0, 12)
    free = free_points(pts, np.array([[1.0, 0.0]]), 0.1)
    assert free[0].tolist() == [True, True, True] + [False] * 9


def test_track_drops_obstacle_points_under_the_robots_body():
    """An obstacle point where the robot later walks is forgotten; one beside its track is kept."""
    mem = ObstacleMemory(body_radius=0.2)
    mem.saw(np.zeros(2), np.array([math.pi / 2, 0.0]), 0.5)  # (0.5, 0) and (0, 0.5)
    mem.walked(np.array([0.5, 0.05]))
    assert mem.obstacles.shape == (1, 2) and np.allclose(mem.obstacles[0], [0.0, 0.5])


def test_a_reading_where_the_robot_walked_is_not_stored():
    """A reading that would put an obstacle on the robot's own track is dropped when it is taken."""
    mem = ObstacleMemory(body_radius=0.2)
    mem.walked(np.array([1.0, 0.0]))
    assert mem.saw(np.zeros(2), np.array([math.pi / 2]), 1.0) == 0
    assert mem.obstacles.shape[0] == 0


def test_walked_connections_are_those_with_a_learned_transition():
    """A connection counts as walked once the robot moved along it, not before."""
    smap = two_neuron_map()
    assert smap.walked_connections().tolist() == [False]
    smap.observe_robot(np.array([100.0, 100.0]))
    smap.observe_robot(np.array([140.0, 100.0]))
    assert smap.walked_connections().tolist() == [True]


def test_a_newly_walked_connection_counts_as_growth():
    """Walking a connection for the first time restarts the quiet time of the stop rule; walking it again does not."""
    smap = two_neuron_map()
    lr = RobotMapLearner(RobotLearningConfig(sample_spacing_px=0.0))
    lr.step(smap, np.array([100.0, 100.0]), 0.0)
    lr.step(smap, np.array([100.5, 100.0]), 10.0)
    assert lr.quiet_s == pytest.approx(10.0)
    lr.step(smap, np.array([140.0, 100.0]), 20.0)  # first move along the connection
    assert lr.quiet_s == pytest.approx(0.0)
    lr.step(smap, np.array([100.0, 100.0]), 30.0)  # back along it: nothing new
    assert lr.quiet_s == pytest.approx(10.0)


def test_novelty_is_drawn_to_a_connection_not_walked_yet():
    """On known floor all round, the heading past the middle of an unwalked connection scores best."""
    xs, ys = np.meshgrid(np.linspace(-3.0, 3.0, 13), np.linspace(-3.0, 3.0, 13))
    neurons = np.stack([xs.ravel(), ys.ravel()], axis=1)
    angles = 2 * np.pi * np.arange(24) / 24
    s = novelty_scores(np.zeros(2), angles, math.nan, neurons, np.full(len(neurons), 0.09), 1.0, np.zeros((0, 2)),
                       3.0, 12, 0.5, 0.25, 0.0, unwalked=np.array([[0.0, -1.5]]), unwalked_weight=0.7)
    assert angles[int(np.argmax(s))] == pytest.approx(math.pi)  # image angle pi: towards -y

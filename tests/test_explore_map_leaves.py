"""Tests of ObserveRobot and Wander, each ticked alone with hand-made blackboard inputs."""

from __future__ import annotations

import math

import numpy as np
from py_trees.common import Status

from bt_fakes import Harness, corridor_map, estimate, observation, write_tree
from nao_bt.bt.context import TreeContext
from nao_bt.geometry import CeilingCameraModel
from nao_bt.model.config import MapConfig
from nao_bt.model.exploration import RobotLearningConfig
from nao_bt.model.sensorimotor_map import SensorimotorMap

CAL = CeilingCameraModel("pinhole", 100.0, (160.0, 120.0), 2.0)  # 50 px per floor metre
WEST = -math.pi / 2  # image angle of -x


def leaf(tmp_path, xml, smap=None, **kw):
    """A harness whose main tree is the single node ``xml``."""
    return Harness(write_tree(tmp_path, xml), smap, **kw)


def test_observe_robot_refines_the_map_on_the_blackboard(tmp_path):
    """A robot walking off a person's corridor map grows that same map with new neurons where it walked."""
    m = corridor_map(x0=20.0, x1=200.0)
    n0 = m.n_neurons
    h = leaf(tmp_path, "<ObserveRobot/>", m)
    for k in range(200):  # 0.5 px per image eastwards, from x = 200 to 300 px
        x = 200.0 + 0.5 * k
        h.tick(observation(0.1 * k, ceiling_stamp=0.1 * k), estimate((x, 120.0), math.pi / 2, t=0.1 * k))
    assert h.io.map is m
    new = m.graph.positions()[n0:]
    assert m.n_neurons > n0 and np.all(new[:, 0] > 200.0)


def test_observe_robot_does_not_learn_the_person(tmp_path):
    """A person walking far from the map teaches ObserveRobot nothing while the robot stands still on the map."""
    m = corridor_map()
    n0, samples0 = m.n_neurons, m.gwr.n_samples
    h = leaf(tmp_path, "<ObserveRobot/>", m)
    for k in range(100):
        h.tick(observation(0.1 * k, ceiling_stamp=0.1 * k),
               estimate((100.0, 120.0), 0.0, person_xy=(100.0 + 2.0 * k, 220.0), t=0.1 * k))
    assert m.n_neurons == n0 and m.gwr.n_samples == samples0 + 1


def test_observe_robot_succeeds_when_the_map_stopped_growing(tmp_path):
    """A robot walking to and fro on its known corridor ends ObserveRobot with a quiet map_learned event."""
    cfg = MapConfig(robot_learning=RobotLearningConfig(quiet_seconds=5.0, min_neurons=5))
    m = corridor_map()
    smap = SensorimotorMap(cfg, graph=m.graph)
    h = leaf(tmp_path, '<ObserveRobot max_seconds="100"/>', smap)
    xs = np.concatenate([np.linspace(60.0, 100.0, 40), np.linspace(100.0, 60.0, 40)])
    status, k = Status.RUNNING, 0
    while status == Status.RUNNING and k < 600:
        t = 0.1 * k
        h.tick(observation(t, ceiling_stamp=t), estimate((xs[k % len(xs)], 120.0), 0.0, t=t))
        status, k = h.tree.root.status, k + 1
    events = [e for e in h.io.drain_events() if e["event"] == "map_learned"]
    assert status == Status.SUCCESS and events and events[-1]["reason"] == "quiet"
    assert 5.0 <= 0.1 * k < 20.0


def test_wander_turns_away_from_the_known_floor(tmp_path):
    """Facing west along its known corridor, the robot chooses a heading at least 45 deg away from west."""
    m = corridor_map(x0=20.0, x1=200.0, ys=(120.0,))
    h = leaf(tmp_path, "<Wander/>", m, context=TreeContext(calibration=CAL))
    cmd = h.tick(observation(0.0), estimate((190.0, 120.0), WEST))
    leaf_ = next(b for b in h.tree.root.iterate() if type(b).__name__ == "Wander")
    assert abs(math.remainder(leaf_.goal - WEST, 2 * math.pi)) >= math.radians(45.0)
    assert cmd.theta != 0.0


def test_wander_remembers_what_its_sonars_see_and_turns_from_it(tmp_path):
    """A sonar reading of 0.35 m ahead stores obstacle points ahead and makes the robot turn on the spot."""
    h = leaf(tmp_path, "<Wander/>", SensorimotorMap(), context=TreeContext(calibration=CAL))
    h.tick(observation(0.0), estimate((160.0, 120.0), 0.0))  # first choice: straight on (+y), nothing known
    cmd = h.tick(observation(0.1, sonar=(0.1, 0.1)), estimate((160.0, 120.0), 0.0))  # 0.35 m on both sonars
    leaf_ = next(b for b in h.tree.root.iterate() if type(b).__name__ == "Wander")
    pts = leaf_.memory.obstacles
    assert pts.shape[0] > 0 and np.all(pts[:, 1] - CAL.floor_offset(np.array([160.0, 120.0]))[1] > 0.2)
    assert abs(math.remainder(leaf_.goal, 2 * math.pi)) > math.radians(45.0)
    assert cmd.x == 0.0 and cmd.theta != 0.0

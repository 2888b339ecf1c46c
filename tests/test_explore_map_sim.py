"""explore_map in the simulated home (PyBullet DIRECT, real tracker): the map grows from the robot's own walking."""

from __future__ import annotations

import numpy as np
import pytest

from nao_bt.bt.context import TreeContext
from nao_bt.bt.nodes import NODES
from nao_bt.bt.registry import NodeRegistry
from nao_bt.bt.xml_loader import load_document, load_tree
from nao_bt.experiment.protocol import EXTRA_PHASES, PHASES, Protocol, ProtocolConfig, tree_path
from nao_bt.experiment.session import Session
from nao_bt.paths import WORLDS_DIR
from nao_bt.sim.loader import load_world
from nao_bt.sim.world import World

PERSON_AT = (-1.4, 1.95)  # [m] in front of the sofa, far from the robot's start (1.2, -0.4)
WALK_TIME = 15.0  # [s] simulated
EVERY = 5.0  # [s] between coverage samples


@pytest.fixture(scope="module")
def run() -> dict:
    """Protocol.explore_map for 15 simulated seconds from an empty map, the person standing by the sofa."""
    world = World(load_world(WORLDS_DIR / "home.yaml"), seed=2)
    try:
        world.set_camera_enabled("head", False)
        world.set_person_walking(False, at=PERSON_AT)
        session = Session(world, seed=2)
        protocol = Protocol(session, ProtocolConfig(explore_map_time=WALK_TIME, coverage_every=EVERY))
        protocol.explore_map()
        smap = session.map
        gt = world.ground_truth()
        yield {
            "neurons_px": smap.graph.positions(),
            "floor": world.ceiling.pixel_to_floor(smap.graph.positions()),
            "track": np.stack([session.log.column("robot_x"), session.log.column("robot_y")], axis=1),
            "person": np.array([gt.person_x, gt.person_y]),
            "extra": protocol.result.extra["explore_map"],
            "map": protocol.result.map,
        }
    finally:
        world.close()


def test_the_map_grows_where_the_robot_walked(run):
    """After 15 s of wandering the map has neurons, each within 0.3 m of the robot's own (ground-truth) track."""
    floor, track = run["floor"], run["track"]
    assert floor.shape[0] >= 3
    d = np.hypot(floor[:, None, 0] - track[None, :, 0], floor[:, None, 1] - track[None, :, 1]).min(axis=1)
    assert d.max() < 0.3
    assert np.hypot(*(track[-1] - track[0])) > 0.5  # the robot did walk


def test_the_standing_person_is_not_learned(run):
    """No neuron lies near the person, who stood still 2 m and more from the robot's walk."""
    floor = run["floor"]
    assert np.hypot(*(floor - run["person"]).T).min() > 1.0


def test_coverage_is_recorded_over_time(run):
    """The phase records the map's size and coverage from its start, every 5 s, into extra and map."""
    rows = run["extra"]["coverage_over_time"]
    ts = [r["t"] for r in rows]
    assert ts[0] == 0.0 and rows[0]["neurons"] == 0
    assert ts[1:4] == pytest.approx([EVERY, 2 * EVERY, 3 * EVERY], abs=0.15)
    assert rows[-1]["coverage"] > 0.0 and rows[-1]["neurons"] == run["floor"].shape[0]
    assert run["extra"]["learned_from"] == "robot" and run["map"]["learned_from"] == "robot"


def test_explore_map_is_a_task_outside_the_default_protocol_with_its_own_tree():
    """explore_map runs through a Protocol method, is not a default phase, and its tree uses registered leaves."""
    assert "explore_map" in EXTRA_PHASES and "explore_map" not in PHASES and hasattr(Protocol, "explore_map")
    names = set(NodeRegistry(NODES).names())
    assert {"ObserveRobot", "Wander"} <= names
    assert load_document(tree_path("explore_map")).main == "ExploreMap"
    tree = load_tree(tree_path("explore_map"), TreeContext())
    assert {type(b).__name__ for b in tree.root.iterate()} >= {"ObserveRobot", "Wander", "SonarReflex"}

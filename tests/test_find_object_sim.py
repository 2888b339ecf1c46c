"""Finding an object from a photo in the simulated home (PyBullet DIRECT, real tracker, head camera and SIFT).

The robot looks around at a few places (LearnAppearance as trees/explore.xml configures it: a view
every 15 deg of turn at the neuron 40 px ahead), one of them 0.75 m in front of the book; then the
book's photo from a new viewpoint must select a target node within the paper's 30 px of the book
(Eqs. 28-30), and a featureless photo must give no target at all.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from py_trees.common import Status

from sim_helpers import person_walk_pixels

from nao_bt.bt.blackboard import Query
from nao_bt.bt.xml_loader import load_tree
from nao_bt.experiment.protocol import Protocol
from nao_bt.experiment.session import Session
from nao_bt.experiment.trial_scoring import OBJECT_NODE_RADIUS_PX
from nao_bt.model.sensorimotor_map import SensorimotorMap
from nao_bt.paths import WORLDS_DIR
from nao_bt.sim.loader import load_world
from nao_bt.sim.world import World

#: Where the robot looks around: (x [m], y [m], yaw [deg]). The first is 0.75 m south of the book,
#: facing it across the tea table; the others are elsewhere in the room (the far places of Eq. 28's test).
PLACES = ((-0.85, 0.75, 60.0), (1.2, -0.4, 150.0), (0.3, -0.3, -30.0), (-1.6, -1.2, 30.0), (1.4, 0.9, 30.0))
LOOK = """<root BTCPP_format="4" main_tree_to_execute="Look"><BehaviorTree ID="Look">
  <Parallel success_count="1" failure_count="1">
    <LearnAppearance assign="gaze" gaze_px="40" min_turn_deg="15"/>
    <LookAround angle_deg="60" turn="1.0"/>
  </Parallel></BehaviorTree></root>"""
FIND = """<root BTCPP_format="4" main_tree_to_execute="Find"><BehaviorTree ID="Find">
  <SetTargetObject features="{query}"/></BehaviorTree></root>"""


@pytest.fixture(scope="module")
def explored(tmp_path_factory: pytest.TempPathFactory) -> dict:
    """A map of the home with views the robot stored while looking around at PLACES; the session to query it."""
    folder = tmp_path_factory.mktemp("trees")
    (folder / "look.xml").write_text(LOOK)
    (folder / "find.xml").write_text(FIND)
    world = World(load_world(WORLDS_DIR / "home.yaml"), seed=3)
    smap = SensorimotorMap()
    smap.learn_trajectory(person_walk_pixels(world, np.random.default_rng(3)))
    session = Session(world, seed=3, sensorimotor_map=smap)
    protocol = Protocol(session)
    world.set_person_walking(False, at=(2.0, -2.5))  # out of the way, in the south-east corner
    world.set_camera_enabled("head", True)
    for x, y, yaw in PLACES:
        world.teleport_robot(x, y, math.radians(yaw))
        protocol._settle(0.5)
        session.run(load_tree(folder / "look.xml", protocol.context), 3.0)
    world.set_camera_enabled("head", False)
    yield {"world": world, "session": session, "protocol": protocol, "find": folder / "find.xml", "map": smap}
    world.close()


def find(explored: dict, photo: np.ndarray) -> tuple[Status, object, list]:
    """Tick SetTargetObject once with the photo's features as /nao/query; (status, target, its events)."""
    session = explored["session"]
    session.io.client.set("target", None)
    session.io.client.set("query", Query("book", session.extractor.extract(photo)))
    n_events = len(session.log.events)
    tree = load_tree(explored["find"], explored["protocol"].context)
    tree.setup()
    status = session.tick(tree)
    return status, session.io.target, session.log.events[n_events:]


def test_book_photo_selects_a_target_node_near_the_book(explored):
    """The book's photo from a new viewpoint selects a target node within 30 px of the book (Eqs. 28-30)."""
    world = explored["world"]
    assert explored["map"].appearance.n_sets >= 10
    photo = world.render_object_photo("book", distance=0.7, angle_deg=25.0)
    status, target, _ = find(explored, photo)
    book_px = world.ceiling.floor_to_pixel(np.array(world.object_position("book")[:2]).reshape(1, 2))[0]
    assert status == Status.SUCCESS
    assert float(np.hypot(*(target.position - book_px))) <= OBJECT_NODE_RADIUS_PX


def test_featureless_photo_gives_no_target(explored):
    """A photo without keypoints (a blank wall) gives no target and an explicit object_not_found event."""
    blank = np.full((240, 320, 3), 200, np.uint8)
    status, target, events = find(explored, blank)
    assert status == Status.FAILURE and target is None
    assert [e["reason"] for e in events if e["event"] == "object_not_found"] == ["featureless query"]


def test_query_task_on_a_map_without_appearance_explores_first() -> None:
    """find_object with a query image on a map learned only by watching runs the explore phase before matching."""
    import dataclasses

    from nao_bt.experiment.protocol import ProtocolConfig

    world = World(load_world(WORLDS_DIR / "home.yaml"), seed=4)
    try:
        smap = SensorimotorMap()
        smap.learn_trajectory(person_walk_pixels(world, np.random.default_rng(4), legs=20))
        assert smap.appearance.n_sets == 0
        session = Session(world, seed=4, sensorimotor_map=smap)
        protocol = Protocol(session, dataclasses.replace(ProtocolConfig(), explore_time=2.0))
        photo = world.render_object_photo("book", distance=1.0, angle_deg=30.0)
        result = protocol.run_task("find_object", query_image=photo, max_time=1.0, query_label="book")
        assert "explore" in result.extra and result.extra["explore"]["time_s"] >= 1.9
        assert "find_object" in result.extra
    finally:
        world.close()

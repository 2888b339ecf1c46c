"""Reaching and grasping in the simulated home (PyBullet DIRECT, real tracker, head camera and SIFT).

The robot stands 0.85 m south of the book on the tea table, facing it; the book's target node is
the map neuron nearest to it (the experimenter's setup, as if SetTargetObject had found it). The
fetch tree's own ApproachSeenObject and PickUp must walk it up to the book as the head camera sees
it and get the grasp granted, and PickUp must refuse when the robot has not seen the book.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from py_trees.common import Status

from sim_helpers import person_walk_pixels

from nao_bt.bt.blackboard import Query, Target
from nao_bt.bt.xml_loader import load_tree
from nao_bt.experiment.protocol import Protocol
from nao_bt.experiment.session import Session
from nao_bt.model.sensorimotor_map import SensorimotorMap
from nao_bt.paths import WORLDS_DIR
from nao_bt.sim.loader import load_world
from nao_bt.sim.world import World

REACH = """<root BTCPP_format="4" main_tree_to_execute="Reach"><BehaviorTree ID="Reach">
  <Sequence><ApproachSeenObject features="{query}"/><PickUp object="{query}" seconds="2"/></Sequence>
</BehaviorTree></root>"""
GRASP_BLIND = """<root BTCPP_format="4" main_tree_to_execute="Grasp"><BehaviorTree ID="Grasp">
  <PickUp object="{query}" seconds="2"/></BehaviorTree></root>"""


@pytest.fixture
def home(tmp_path):
    """The home with a map from a replayed walk, the robot 0.85 m south of the book facing north, its query set."""
    world = World(load_world(WORLDS_DIR / "home.yaml"), seed=2)
    smap = SensorimotorMap()
    smap.learn_trajectory(person_walk_pixels(world, np.random.default_rng(2), legs=20))
    session = Session(world, seed=2, sensorimotor_map=smap)
    protocol = Protocol(session)
    world.set_person_walking(False, at=(2.0, -2.5))
    book = np.array(world.object_position("book")[:2])
    world.teleport_robot(float(book[0]), float(book[1]) - 0.85, math.radians(90.0))
    protocol._settle(1.0)
    photo = world.render_object_photo("book", distance=0.7, angle_deg=10.0)
    query = Query("book", session.extractor.extract(photo))
    session.io.set_query(query)
    px = world.ceiling.floor_to_pixel(book.reshape(1, 2))[0]
    node = int(np.argmin(np.hypot(*(smap.graph.positions() - px).T)))
    session.io.client.set("target", Target("object", "book", np.zeros(smap.n_neurons), np.zeros(smap.n_neurons),
                                           smap.graph.positions()[node], node))
    for name, text in (("reach.xml", REACH), ("blind.xml", GRASP_BLIND)):
        (tmp_path / name).write_text(text)
    yield world, session, protocol, tmp_path
    world.close()


def test_walks_up_to_the_seen_book_and_grasps_it(home):
    """ApproachSeenObject brings the robot within reach of the book it sees, and PickUp then holds it."""
    world, session, protocol, folder = home
    status = session.run(load_tree(folder / "reach.xml", protocol.context), 40.0)
    kinds = [e["event"] for e in session.log.events]
    assert status == Status.SUCCESS and world.holding == "book"
    assert kinds.index("object_seen") < kinds.index("grasp_start")


def test_pick_up_refuses_a_book_it_has_not_seen(home):
    """Within reach but never seen in the head image, PickUp asks for nothing and fails."""
    world, session, protocol, folder = home
    book = np.array(world.object_position("book")[:2])
    world.teleport_robot(float(book[0]), float(book[1]) - 0.42, math.radians(90.0))  # the hand would reach it
    status = session.run(load_tree(folder / "blind.xml", protocol.context), 3.0)
    assert status == Status.FAILURE and world.holding is None
    assert any(e["event"] == "grasp_refused" for e in session.log.events)

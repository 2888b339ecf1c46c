"""Map-guided DNF navigation to a standing person in the simulated home (PyBullet DIRECT, real tracker)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from py_trees.common import Status

from sim_helpers import person_walk_pixels

from nao_bt.bt.xml_loader import load_tree
from nao_bt.experiment.protocol import Protocol, ProtocolConfig, tree_path
from nao_bt.experiment.session import Session, ceiling_calibration
from nao_bt.experiment.trial_scoring import PERSON_SUCCESS_M
from nao_bt.model.config import MapConfig
from nao_bt.model.sensorimotor_map import SensorimotorMap
from nao_bt.paths import WORLDS_DIR
from nao_bt.sim.loader import load_world
from nao_bt.sim.world import World
from nao_bt.types import STOP

ROBOT_START = (1.2, -0.4, math.radians(180.0))  # [m, m, rad] the world's own start, facing west
PERSON_AT = (-1.2, 0.9)  # [m] open floor west of the room centre, 2.7 m from the start
TRIAL_TIME = 120.0  # [s] simulated, the protocol's trial budget


@pytest.fixture(scope="module")
def trial() -> dict:
    """One go_to_person trial (trees/go_to_person.xml, GoToPerson) on a map learned from a replayed walk."""
    world = World(load_world(WORLDS_DIR / "home.yaml"), seed=3)
    try:
        world.set_camera_enabled("head", False)
        smap = SensorimotorMap(MapConfig())
        smap.learn_trajectory(person_walk_pixels(world, np.random.default_rng(3), legs=60))
        session = Session(world, seed=3, sensorimotor_map=smap)
        protocol = Protocol(session, ProtocolConfig(trial_time=TRIAL_TIME))
        world.set_person_walking(False, at=PERSON_AT)
        world.teleport_robot(*ROBOT_START)
        for _ in range(10):  # let the tracker find both before the trial starts
            obs = world.tick(STOP)
            session.tracker.update(obs.ceiling_image, obs.t)
        tree = load_tree(tree_path("go_to_person"), protocol.context, main_tree="GoToPerson")
        t0 = world.t
        status = session.run(tree, TRIAL_TIME)
        gt = world.ground_truth()
        yield {
            "status": status,
            "time": world.t - t0,
            "distance": math.hypot(gt.robot_x - gt.person_x, gt.robot_y - gt.person_y),
            "neurons": smap.n_neurons,
            "events": list(session.log.events),
        }
    finally:
        world.close()


def test_robot_stops_within_success_distance_of_the_person(trial):
    """From a fixed start the robot walks the map to the standing person and stops within the success distance."""
    assert trial["neurons"] > 30
    assert trial["status"] == Status.SUCCESS
    assert trial["distance"] <= PERSON_SUCCESS_M
    assert trial["time"] < TRIAL_TIME


def test_robot_does_not_touch_the_person(trial):
    """The trial ends before the robot comes closer than its sonar reflex would let it (no collision)."""
    assert trial["distance"] > 0.45


def test_floor_distance_through_the_calibration_matches_the_floor():
    """The calibration's floor_distance (robot-side: pixels only) equals the true floor distance."""
    world = World(load_world(WORLDS_DIR / "home.yaml"), seed=0)
    try:
        cal = ceiling_calibration(world)
        rng = np.random.default_rng(5)
        a, b = rng.uniform(-2.2, 2.2, (2, 20, 2))
        ua, ub = world.ceiling.floor_to_pixel(a), world.ceiling.floor_to_pixel(b)
        got = [cal.floor_distance(p, q) for p, q in zip(ua, ub)]
    finally:
        world.close()
    np.testing.assert_allclose(got, np.linalg.norm(a - b, axis=1), atol=1e-6)

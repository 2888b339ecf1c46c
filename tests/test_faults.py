"""Faults injected by the World (nao_bt.sim.faults): validation, effects, and the robot's recovery from each."""

from __future__ import annotations

import math

import numpy as np
import pytest
from py_trees.common import Status

from sim_helpers import person_walk_pixels

from nao_bt.bt.xml_loader import load_tree
from nao_bt.errors import ConfigError
from nao_bt.experiment.protocol import Protocol, ProtocolConfig, tree_path
from nao_bt.experiment.session import Session
from nao_bt.experiment.trial_scoring import PERSON_SUCCESS_M
from nao_bt.model.config import MapConfig
from nao_bt.model.reflex import Reflex
from nao_bt.model.sensorimotor_map import SensorimotorMap
from nao_bt.paths import WORLDS_DIR
from nao_bt.sim.faults import FAULT_GREY
from nao_bt.sim.loader import load_world, with_faults
from nao_bt.sim.world import World
from nao_bt.types import STOP, Command

HOME = WORLDS_DIR / "home.yaml"
SEED = 3
PERSON_AT = (-1.2, 0.9)  # [m] open floor west of the room centre
START = (1.2, -0.4, math.pi)  # [m, m, rad] the world's own start, facing west
NEAR_START = (0.0, 0.0, math.pi)  # [m, m, rad] 1.5 m from the person, facing west
NEAR_WALL = (2.1, 0.0, 0.0)  # [m, m, rad] facing the east wall 0.4 m away: the reflex fires
OPEN_FLOOR = (0.0, 0.3, math.pi / 2)  # [m, m, rad] the open middle of the room
RECOVERED_M = 0.2  # [m] a track within this of the truth counts as re-acquired
RECOVER_S = 1.0  # [s] re-acquisition must come within this after the fault ends
DT = 0.1  # [s] control period of home.yaml
MINI = "name: mini\nroom: {width: 4.0, depth: 4.0}\n"  # an empty room (robot at the origin)


@pytest.fixture(scope="module")
def home():
    return load_world(HOME)


def _session(home, *specs: str, person_standing: bool = True) -> Session:
    world = World(with_faults(home, list(specs)), seed=SEED)
    world.set_camera_enabled("head", False)
    if person_standing:
        world.set_person_walking(False, at=PERSON_AT)
    return Session(world, seed=SEED)


def _errors(session: Session) -> tuple[float, float]:
    """Distances of the tracker's best robot and person estimates from the truth, [m] (inf without one)."""
    world, est = session.world, session.estimate
    gt = world.ground_truth()
    out = []
    for hyp, true in ((est.robot, (gt.robot_x, gt.robot_y)), (est.person, (gt.person_x, gt.person_y))):
        b = hyp.best()
        out.append(math.inf if b is None else math.dist(world.ceiling.pixel_to_floor(b[None])[0], true))
    return out[0], out[1]


def _run(session: Session, seconds: float, command: Command = STOP) -> list[tuple[float, object, float, float]]:
    """Tick without a tree; rows of (t, observation, robot error [m], person error [m])."""
    rows = []
    for _ in range(int(round(seconds / DT))):
        session.tick(command=command, record=False)
        rows.append((session.world.t, session.observation, *_errors(session)))
    return rows


def _first_recovered(rows, after: float, which: tuple[int, ...] = (2, 3)) -> float:
    """First time >= after with every chosen error under RECOVERED_M (inf if never)."""
    return next((r[0] for r in rows if r[0] >= after - 1e-9 and all(r[k] < RECOVERED_M for k in which)), math.inf)


# ----------------------------------------------------------------------------------------------- validation
def test_world_file_faults_are_read_in_order(tmp_path, home):
    """A world file's faults: list becomes FaultConfigs with the per-kind defaults and yaw in radians."""
    (tmp_path / "w.yaml").write_text(MINI + "faults:\n  - {kind: camera_dropout, at: 30}\n"
                                     "  - {kind: kidnap, at: 5, x: 0.0, y: 0.3, yaw: 90}\n")
    faults = load_world(tmp_path / "w.yaml").faults
    assert [f.kind for f in faults] == ["camera_dropout", "kidnap"]
    assert faults[0].duration == 2.0
    assert faults[1].yaw == pytest.approx(math.pi / 2)


def test_a_bad_fault_in_a_world_file_names_the_file_and_field(tmp_path):
    """An unknown key in a fault is a ConfigError naming the file and faults[i].key."""
    (tmp_path / "w.yaml").write_text(MINI + "faults:\n  - {kind: sonar_stuck, at: 3, lenght: 2}\n")
    with pytest.raises(ConfigError, match=r"w\.yaml: faults\[0\]\.lenght: unknown key"):
        load_world(tmp_path / "w.yaml")


@pytest.mark.parametrize("spec, field", [
    ("camera_dropout:at=abc", "at"), ("teleport:at=1", "kind"), ("obstacle:at=1", "x"),
    ("obstacle:at=1,x=4,y=0", "outside the room"), ("kidnap:at=1,x=-0.6,y=2.5", "sofa"),
    ("sonar_dropout:at=1,duration=0", "duration"), ("odometry_bias:at", "kind:key=value"),
])
def test_a_bad_fault_option_names_the_option_and_what_is_wrong(home, spec, field):
    """A malformed --fault SPEC is a ConfigError naming --fault, the spec and the offending key or reason."""
    with pytest.raises(ConfigError, match="--fault") as err:
        with_faults(home, [spec])
    assert field in str(err.value)


def test_fault_option_adds_after_the_file_faults(home):
    """--fault specs are appended to the world's faults with their values parsed as numbers."""
    w = with_faults(home, ["odometry_bias:at=0,theta_rate=0.05", "obstacle:at=2,x=0.5,y=-0.4,size=0.4"])
    assert [(f.kind, f.at) for f in w.faults] == [("odometry_bias", 0.0), ("obstacle", 2.0)]
    assert w.faults[0].theta_rate == 0.05 and w.faults[1].size == 0.4


# ----------------------------------------------------------------------------------------------- perception
def test_tracker_reacquires_robot_and_person_after_a_camera_dropout(home):
    """No ceiling frame arrives for the 2 s of the dropout; within 1 s after it both tracks are back on the truth."""
    s = _session(home, "camera_dropout:at=1,duration=2", person_standing=False)
    try:
        rows = _run(s, 4.5, Command(1.0, 0.0, 0.4))
        assert all(r[1].ceiling_image is None for r in rows if 1.0 <= r[0] < 3.0 - 1e-9)
        assert any(r[1].ceiling_image is not None for r in rows if r[0] >= 3.0)
        assert _first_recovered(rows, 3.0) <= 3.0 + RECOVER_S
        assert [e["event"] for e in s.log.events] == ["fault_start", "fault_end"]
    finally:
        s.world.close()


def test_tracker_reacquires_the_person_after_an_occlusion(home):
    """A grey box covers the person in the ceiling image for 2 s; within 1 s after, the person track is on the truth."""
    s = _session(home, "person_occluded:at=1,duration=2")
    try:
        rows = _run(s, 4.5)
        mid = next(r for r in rows if r[0] >= 2.0 and r[1].ceiling_image is not None)
        gt = s.world.ground_truth()
        u, v = np.round(s.world.ceiling.floor_to_pixel(np.array([[gt.person_x, gt.person_y]]), 1.0)[0]).astype(int)
        np.testing.assert_array_equal(mid[1].ceiling_image[v, u], np.round(np.array(FAULT_GREY) * 255))
        assert _first_recovered(rows, 3.0, which=(3,)) <= 3.0 + RECOVER_S
    finally:
        s.world.close()


def test_tracker_relocalizes_a_kidnapped_robot(home):
    """Moved by hand to a random spot at least 1 m away, the robot track is back on the truth within 1 s."""
    s = _session(home, "kidnap:at=1")
    try:
        before = s.world.nao.pose()
        rows = _run(s, 3.0)
        after = s.world.nao.pose()
        assert math.dist(before[:2], after[:2]) >= 1.0
        assert _first_recovered(rows, 1.0 + DT, which=(2,)) <= 1.0 + RECOVER_S
        ev = s.log.events[0]
        assert ev["event"] == "fault_start" and ev["kind"] == "kidnap" and ev["t"] == pytest.approx(1.0)
    finally:
        s.world.close()


# ----------------------------------------------------------------------------------------------- sonar
def _reflex_rows(session: Session, seconds: float, reflex: Reflex, move_at: float | None = None):
    """Tick standing still, stepping the reflex on each reading; rows of (t, sonar (2,), reflex active)."""
    rows = []
    for _ in range(int(round(seconds / DT))):
        if move_at is not None and abs(session.world.t - move_at) < DT / 2:
            session.world.teleport_robot(*OPEN_FLOOR)
        session.tick(command=STOP, record=False)
        step = reflex.step(session.observation.sonar_m, session.world.t, DT)
        rows.append((session.world.t, session.observation.sonar_m.copy(), step.active))
    return rows


def test_sonar_dropout_silences_the_reflex_only_while_it_lasts(home):
    """Facing a wall, the reflex fires; during a dropout the sonars read max range and it stops; after, it fires again."""
    s = _session(home, "sonar_dropout:at=1,duration=1")
    try:
        s.world.teleport_robot(*NEAR_WALL)
        rows = _reflex_rows(s, 3.0, Reflex())
        rmax = s.world.sonars.config.range_max
        assert all(r[2] for r in rows if r[0] < 1.0 - 1e-9)
        during = [r for r in rows if 1.0 <= r[0] < 2.0 - 1e-9]
        assert all(np.all(r[1] == rmax) and not r[2] for r in during[1:])
        assert all(r[2] for r in rows if r[0] >= 2.0 + DT)
    finally:
        s.world.close()


def test_a_stuck_sonar_holds_the_reflex_only_until_it_is_freed(home):
    """Frozen near a wall and then carried to open floor, the reflex stays on while stuck and lets go within 0.5 s after."""
    s = _session(home, "sonar_stuck:at=1,duration=2")
    try:
        s.world.teleport_robot(*NEAR_WALL)
        rows = _reflex_rows(s, 4.5, Reflex(), move_at=1.5)
        stuck = [r for r in rows if 1.0 <= r[0] < 3.0 - 1e-9]
        assert all(np.array_equal(r[1], stuck[0][1]) and r[2] for r in stuck)
        assert not any(r[2] for r in rows if r[0] >= 3.5)
    finally:
        s.world.close()


# ----------------------------------------------------------------------------------------------- navigation
@pytest.fixture(scope="module")
def walk(home):
    """A person's walk through the home as the tracker would report it, shape (n, 2), [px]."""
    world = World(home, seed=SEED)
    try:
        return person_walk_pixels(world, np.random.default_rng(SEED), legs=60)
    finally:
        world.close()


@pytest.fixture
def learned_map(walk):
    """A fresh map learned from the walk (each test adapts its own)."""
    smap = SensorimotorMap(MapConfig())
    smap.learn_trajectory(walk)
    return smap


def _go_to_person(home, smap, *specs: str, budget: float = 60.0, start=NEAR_START) -> dict:
    """One go_to_person trial from START to the standing person with the given faults (times from the world's t=0)."""
    s = _session(home, *specs)
    s.io.reset(smap)
    try:
        protocol = Protocol(s, ProtocolConfig(trial_time=budget))
        s.world.teleport_robot(*start)
        for _ in range(5):  # let the tracker find both
            s.tick(command=STOP, record=False)
        tree = load_tree(tree_path("go_to_person"), protocol.context, main_tree="GoToPerson")
        weights = [np.array(smap.graph.weights(), float).copy()]
        tree.setup()
        status = Status.RUNNING
        while s.world.t < budget and status == Status.RUNNING:
            status = s.tick(tree)
            weights.append(np.array(smap.graph.weights(), float).copy())
        gt = s.world.ground_truth()
        return {"status": status, "distance": math.hypot(gt.robot_x - gt.person_x, gt.robot_y - gt.person_y),
                "events": list(s.log.events), "rows": s.log, "weights": weights, "world": s.world, "map": smap}
    finally:
        s.world.close()


def test_navigation_replans_after_a_kidnap(home, learned_map):
    """Carried away in mid-walk, the robot re-plans from where it was put and still stops at the person."""
    r = _go_to_person(home, learned_map, "kidnap:at=4,x=0.3,y=-0.5,yaw=0")
    assert any(e["event"] == "fault_start" and e["kind"] == "kidnap" for e in r["events"])
    assert r["status"] == Status.SUCCESS
    assert r["distance"] <= PERSON_SUCCESS_M


def test_navigation_reaches_the_person_with_biased_odometry(home, learned_map):
    """With the odometry drifting 0.05 rad/s and 0.01 m/s the robot still reaches the person (it steers by the ceiling)."""
    r = _go_to_person(home, learned_map, "odometry_bias:at=0,theta_rate=0.05,x_rate=0.01")
    assert r["status"] == Status.SUCCESS
    assert r["distance"] <= PERSON_SUCCESS_M


def test_weights_near_an_added_obstacle_fall_then_recover_after_it_is_removed(home, learned_map):
    """A box in the robot's way lowers a connection weight (Eq. 38); once the box is gone they rise again (Eq. 39)."""
    smap = learned_map
    r = _go_to_person(home, smap, "obstacle:at=1,x=0.75,y=-0.35,duration=9", budget=20.0,
                      start=START)
    w = np.stack(r["weights"])  # (ticks, E): the graph's edges do not change while navigating
    times = np.arange(len(w)) * DT + 0.5
    lowered = np.flatnonzero(w[times < 10.0].min(axis=0) < w[0] - 0.05)
    assert lowered.size > 0
    at_removal = w[np.searchsorted(times, 10.0), lowered]
    assert np.any(w[-1, lowered] > at_removal + 1e-6)

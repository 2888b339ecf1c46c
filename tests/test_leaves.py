"""Tests of the project's leaves, each ticked alone with hand-made blackboard inputs."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import py_trees
import pytest
from py_trees.common import Access, Status

from bt_fakes import Harness, corridor_map, estimate, observation, with_view_rule, write_tree
from nao_bt.bt import blackboard as bbk
from nao_bt.bt.blackboard import ObjectMemory, Query, Sighting
from nao_bt.bt.context import TreeContext
from nao_bt.bt.leaves.base import NaoLeaf
from nao_bt.bt.nodes import NODES
from nao_bt.bt.registry import register
from nao_bt.bt.xml_loader import load_tree
from nao_bt.errors import ImageError, TreeError
from nao_bt.geometry import CeilingCameraModel
from nao_bt.model.config import MapConfig
from nao_bt.model.descriptors import FeatureSet
from nao_bt.model.map_growth import PersonLearningConfig
from nao_bt.model.sensorimotor_map import ObjectTarget, SensorimotorMap
from nao_bt.types import STOP


@pytest.fixture(scope="module")
def smap():
    """A corridor map shared by the tests that only read it."""
    return corridor_map()


def leaf(tmp_path, xml, smap=None, **kw):
    """A harness whose main tree is the single node ``xml``."""
    return Harness(write_tree(tmp_path, xml), smap, **kw)


def nearest(smap, xy):
    return int(np.argmin(np.hypot(*(smap.graph.positions() - np.asarray(xy)).T)))


def features(seed: int, n: int = 60) -> FeatureSet:
    """Random SIFT-like features (distinct seeds give sets that do not match each other)."""
    rng = np.random.default_rng(seed)
    desc = rng.random((n, 128), dtype=np.float32) * 100.0
    return FeatureSet(rng.random((n, 2)).astype(np.float32) * 300.0, desc, "sift")


# ---- waiting ---------------------------------------------------------------------------------


def test_wait_runs_for_its_time_then_succeeds(tmp_path):
    """Wait stands still (STOP) while its simulated time runs, then succeeds."""
    h = leaf(tmp_path, '<Wait seconds="1.0"/>')
    statuses = []
    for k in range(12):
        h.tick(observation(0.1 * k), estimate((0, 0), 0.0))
        statuses.append(h.tree.root.status)
    assert statuses[:10] == [Status.RUNNING] * 10 and statuses[10] == Status.SUCCESS
    assert h.io.command == STOP


def test_wait_reads_blackboard_port(tmp_path):
    """A "{key}" port is read from the blackboard when the leaf ticks."""
    h = leaf(tmp_path, '<Wait seconds="{pause}"/>')
    py_trees.blackboard.Blackboard.set("/nao/pause", 0.0)
    h.tick(observation(0.0), estimate((0, 0), 0.0))
    assert h.tree.root.status == Status.SUCCESS


def test_missing_blackboard_key_is_a_tree_error(tmp_path):
    """A port referring to a key nobody wrote raises TreeError naming the key."""
    h = leaf(tmp_path, '<Wait seconds="{nobody}"/>')
    with pytest.raises(TreeError, match="nobody"):
        h.tick(observation(0.0), estimate((0, 0), 0.0))


def test_stand_still_never_finishes(tmp_path):
    """StandStill keeps running and commands STOP."""
    h = leaf(tmp_path, "<StandStill/>")
    for k in range(5):
        h.tick(observation(k), estimate((0, 0), 0.0))
    assert h.tree.root.status == Status.RUNNING and h.io.active_leaf == "StandStill"


# ---- targets ---------------------------------------------------------------------------------


def test_set_target_person_marks_the_neuron_nearest_the_person(tmp_path, smap):
    """SetTargetPerson's target node is the neuron nearest the person (Eqs. 27-30)."""
    h = leaf(tmp_path, "<SetTargetPerson/>", smap)
    h.tick(observation(0.0), estimate((40, 120), 0.0, person_xy=(250, 110)))
    target = h.io.target
    assert h.tree.root.status == Status.SUCCESS and target.kind == "person"
    assert target.node == nearest(smap, (250, 110)) and np.allclose(target.position, (250, 110))


def test_set_target_person_reward_falls_with_distance(tmp_path, smap):
    """The initial reward is largest at the person and zero far from them."""
    h = leaf(tmp_path, "<SetTargetPerson/>", smap)
    h.tick(observation(0.0), estimate((40, 120), 0.0, person_xy=(250, 120)))
    r0 = h.io.target.reward
    far = nearest(smap, (30, 120))
    assert r0[h.io.target.node] == r0.max() and r0[far] == 0.0


def test_set_target_person_fails_without_a_person(tmp_path, smap):
    """Without any person hypothesis (and no earlier target) SetTargetPerson fails."""
    h = leaf(tmp_path, "<SetTargetPerson/>", smap)
    h.tick(observation(0.0), estimate((40, 120), 0.0, person_xy=None))
    assert h.tree.root.status == Status.FAILURE and h.io.target is None


def test_set_target_person_holds_last_target_briefly(tmp_path, smap):
    """A lost person keeps the last target for hold_seconds, then the leaf fails."""
    h = leaf(tmp_path, '<SetTargetPerson hold_seconds="1.0"/>', smap)
    h.tick(observation(0.0), estimate((40, 120), 0.0, person_xy=(200, 120)))
    h.tick(observation(0.5), estimate((40, 120), 0.0, person_xy=None))
    held = h.tree.root.status
    h.tick(observation(1.5), estimate((40, 120), 0.0, person_xy=None))
    assert held == Status.SUCCESS and h.tree.root.status == Status.FAILURE


def test_set_target_pixel(tmp_path, smap):
    """SetTargetPixel marks the neuron nearest the pixel."""
    h = leaf(tmp_path, '<SetTargetPixel x="150" y="130"/>', smap)
    h.tick(observation(0.0), estimate((40, 120), 0.0))
    assert h.io.target.node == nearest(smap, (150, 130)) and h.io.target.kind == "pixel"


def test_set_target_fails_without_map(tmp_path):
    """Target setters fail when there is no map."""
    h = leaf(tmp_path, '<SetTargetPixel x="150" y="130"/>', None)
    h.tick(observation(0.0), estimate((40, 120), 0.0))
    assert h.tree.root.status == Status.FAILURE


def appearance_map():
    """A corridor map with one feature set stored at the neuron nearest (200, 120)."""
    m = corridor_map()
    node = m.observe_appearance(estimate((200, 120), 0.0).robot, features(1))
    assert node >= 0
    return m, node


def test_set_target_object_finds_the_neuron_that_saw_it(tmp_path):
    """SetTargetObject's target node is the neuron whose appearance matches the query (Eq. 28)."""
    m, node = appearance_map()
    h = leaf(tmp_path, '<SetTargetObject features="{query}"/>', m)
    py_trees.blackboard.Blackboard.set("/nao/query", Query("book", features(1)))
    h.tick(observation(0.0), estimate((40, 120), 0.0))
    t = h.io.target
    assert t.kind == "object" and t.label == "book" and t.node == node
    assert np.allclose(t.position, m.graph.positions()[node])


def test_set_target_object_posts_the_maps_object_goodness(tmp_path):
    """The match SetTargetObject posts is the map's goodness of an ObjectTarget for the same query."""
    m, _ = appearance_map()
    m.observe_appearance(estimate((60, 120), 0.0).robot, features(3))
    h = leaf(tmp_path, '<SetTargetObject features="{query}"/>', m)
    py_trees.blackboard.Blackboard.set("/nao/query", Query("book", features(1)))
    h.tick(observation(0.0), estimate((40, 120), 0.0))
    assert np.array_equal(h.io.target.match, m.goodness(ObjectTarget(features(1))))


def test_set_target_object_fails_when_nothing_matches(tmp_path):
    """A query with no matching stored feature fails and records object_not_found."""
    m, _ = appearance_map()
    h = leaf(tmp_path, '<SetTargetObject features="{query}"/>', m)
    py_trees.blackboard.Blackboard.set("/nao/query", Query("cup", features(2)))
    h.tick(observation(0.0), estimate((40, 120), 0.0))
    assert h.tree.root.status == Status.FAILURE
    assert any(e["event"] == "object_not_found" for e in h.io.drain_events())


def test_set_target_object_image_port_uses_the_extractor(tmp_path):
    """With an image port, the query image is read and its features extracted at load time."""
    m, node = appearance_map()
    img = tmp_path / "book.png"
    img.write_bytes(b"not really a png")

    class Extractor:
        def extract(self, image):
            return features(1)

    ctx = TreeContext(extractor=Extractor(), load_image=lambda p: p.read_bytes())
    h = leaf(tmp_path, '<SetTargetObject image="book.png"/>', m, context=ctx)
    h.tick(observation(0.0), estimate((40, 120), 0.0))
    assert h.io.target.node == node and h.io.target.label == "book"


def test_set_target_object_missing_image_file(tmp_path):
    """A query image that does not exist is an ImageError naming the tree file and line."""
    p = write_tree(tmp_path, '<SetTargetObject image="nope.png"/>')
    with pytest.raises(ImageError, match=r"t\.xml:3: .*nope\.png"):
        load_tree(p)


@pytest.mark.parametrize("attrs", ["", 'image="a.png" features="{query}"', 'features="query"'])
def test_set_target_object_needs_exactly_one_source(tmp_path, attrs):
    """SetTargetObject needs exactly one of image and a blackboard features reference."""
    (tmp_path / "a.png").write_bytes(b"x")
    p = write_tree(tmp_path, f"<SetTargetObject {attrs}/>")
    with pytest.raises(TreeError, match=r"t\.xml:3:"):
        load_tree(p)


def test_goal_reached_within_distance(tmp_path, smap):
    """GoalReached succeeds within distance_px of the target and fails beyond."""
    h = leaf(tmp_path, '<Sequence><SetTargetPixel x="150" y="120"/><GoalReached distance_px="20"/></Sequence>', smap)
    h.tick(observation(0.0), estimate((140, 120), 0.0))
    near = h.tree.root.status
    h.tick(observation(0.1), estimate((100, 120), 0.0))
    assert near == Status.SUCCESS and h.tree.root.status == Status.FAILURE


def test_goal_reached_within_a_floor_distance(tmp_path, smap):
    """With distance_m, GoalReached compares floor metres through the context's calibration."""
    cal = CeilingCameraModel("pinhole", 100.0, (160.0, 120.0), 2.0)  # 50 px per floor metre
    h = leaf(tmp_path, '<Sequence><SetTargetPixel x="150" y="120"/><GoalReached distance_m="0.5"/></Sequence>', smap,
             context=TreeContext(calibration=cal))
    h.tick(observation(0.0), estimate((126, 120), 0.0))  # 0.48 m
    near = h.tree.root.status
    h.tick(observation(0.1), estimate((124, 120), 0.0))  # 0.52 m
    assert near == Status.SUCCESS and h.tree.root.status == Status.FAILURE


def test_goal_reached_in_metres_needs_a_calibration(tmp_path, smap):
    """GoalReached with distance_m in a context without a calibration is a RuntimeError (a wiring bug)."""
    h = leaf(tmp_path, '<Sequence><SetTargetPixel x="150" y="120"/><GoalReached distance_m="0.5"/></Sequence>', smap)
    with pytest.raises(RuntimeError, match="calibration"):
        h.tick(observation(0.0), estimate((126, 120), 0.0))


def test_next_query_pops_in_order_then_fails(tmp_path):
    """NextQuery moves the queries into /nao/query one by one and fails when none is left."""
    h = leaf(tmp_path, "<NextQuery/>")
    h.io.set_queries([Query("a", None), Query("b", None)])
    labels = []
    for k in range(3):
        h.tick(observation(k), estimate((0, 0), 0.0))
        labels.append((h.tree.root.status, h.io.client.get(bbk.QUERY).label))
    assert labels == [(Status.SUCCESS, "a"), (Status.SUCCESS, "b"), (Status.FAILURE, "b")]


# ---- navigation ------------------------------------------------------------------------------


def test_navigate_fails_without_target(tmp_path, smap):
    """NavigateDNF fails when no target was set."""
    h = leaf(tmp_path, "<NavigateDNF/>", smap)
    h.tick(observation(0.0), estimate((40, 120), math.pi / 2))
    assert h.tree.root.status == Status.FAILURE


def test_navigate_waits_for_a_confident_robot_estimate(tmp_path, smap):
    """With an unconfident robot estimate NavigateDNF stands still and keeps running."""
    xml = '<Sequence><SetTargetPixel x="250" y="120"/><NavigateDNF min_confidence="0.5"/></Sequence>'
    h = leaf(tmp_path, xml, smap)
    h.tick(observation(0.0), estimate((40, 120), math.pi / 2, confidence=0.2))
    assert h.tree.root.status == Status.RUNNING and h.io.command == STOP


def test_navigate_succeeds_at_goal(tmp_path, smap):
    """NavigateDNF succeeds (and stops) when the robot is within goal_distance of the target."""
    h = leaf(tmp_path, '<Sequence><SetTargetPixel x="250" y="120"/><NavigateDNF goal_distance="20"/></Sequence>', smap)
    h.tick(observation(0.0), estimate((240, 120), math.pi / 2))
    assert h.tree.root.status == Status.SUCCESS and h.io.command == STOP


def test_navigate_with_zero_goal_distance_keeps_running(tmp_path, smap):
    """goal_distance 0 never succeeds (following), even on the target."""
    h = leaf(tmp_path, '<Sequence><SetTargetPixel x="250" y="120"/><NavigateDNF goal_distance="0"/></Sequence>', smap)
    h.tick(observation(0.0), estimate((250, 120), math.pi / 2))
    assert h.tree.root.status == Status.RUNNING


def test_navigate_writes_plan(tmp_path, smap):
    """Each navigation step leaves a Plan with one activity per neuron on the blackboard."""
    h = leaf(tmp_path, '<Sequence><SetTargetPixel x="250" y="120"/><NavigateDNF/></Sequence>', smap)
    h.tick(observation(0.0), estimate((40, 120), math.pi / 2))
    plan = h.io.client.get(bbk.PLAN)
    assert plan.q_d.shape == (smap.n_neurons,) and plan.q_d.max() == pytest.approx(1.0)


# ---- learning --------------------------------------------------------------------------------


def test_observe_person_grows_a_map_from_the_factory(tmp_path):
    """ObservePerson starts a map from the context's factory and inserts neurons as the person walks."""
    ctx = TreeContext(map_factory=SensorimotorMap)
    h = leaf(tmp_path, '<ObservePerson max_seconds="1000"/>', None, context=ctx)
    for k in range(150):
        h.tick(observation(0.1 * k), estimate((0, 0), 0.0, person_xy=(20 + 2 * k, 120), t=0.1 * k))
    assert h.io.map.n_neurons > 5 and h.tree.root.status == Status.RUNNING and h.io.command == STOP


def test_observe_person_succeeds_when_the_map_stops_growing(tmp_path):
    """With the person standing still, no insertion for person_learning.quiet_seconds ends learning with SUCCESS."""
    m = corridor_map()
    m.config = dataclasses.replace(m.config, person_learning=PersonLearningConfig(stop_rule="insertions", quiet_seconds=2.0))
    h = leaf(tmp_path, "<ObservePerson/>", m)
    n0 = m.n_neurons
    statuses = []
    for k in range(21):
        h.tick(observation(0.1 * k), estimate((0, 0), 0.0, person_xy=(100, 120), t=0.1 * k))
        statuses.append(h.tree.root.status)
    assert statuses[19] == Status.RUNNING and statuses[20] == Status.SUCCESS and m.n_neurons == n0
    assert any(e["event"] == "map_learned" for e in h.io.drain_events())


def test_observe_person_skips_repeated_estimates(tmp_path):
    """An estimate with the same time stamp is learned once."""
    m = SensorimotorMap()
    h = leaf(tmp_path, "<ObservePerson/>", m)
    for k in range(5):
        h.tick(observation(0.1 * k), estimate((0, 0), 0.0, person_xy=(50, 50), t=0.0))
    assert m.gwr.n_samples == 1


def test_observe_person_learns_once_per_ceiling_frame(tmp_path):
    """Between ceiling frames (same ceiling_stamp) the tracker's predictions are not learned."""
    m = SensorimotorMap()
    h = leaf(tmp_path, "<ObservePerson/>", m)
    for k in range(6):
        obs = observation(0.1 * k, ceiling_stamp=0.2 * (k // 3))
        h.tick(obs, estimate((0, 0), 0.0, person_xy=(50 + k, 50), t=0.1 * k))
    assert m.gwr.n_samples == 2


def test_observe_person_fails_when_budget_runs_out_small(tmp_path):
    """The time budget ends learning with FAILURE while the map is smaller than min_neurons."""
    m = SensorimotorMap(MapConfig(person_learning=PersonLearningConfig(min_neurons=50)))
    h = leaf(tmp_path, '<ObservePerson max_seconds="1"/>', m)
    for k in range(11):
        h.tick(observation(0.1 * k), estimate((0, 0), 0.0, person_xy=(50 + k, 50), t=0.1 * k))
    assert h.tree.root.status == Status.FAILURE


def test_learn_appearance_stores_views_at_robot_neuron(tmp_path):
    """LearnAppearance stores a new head-camera feature set at the robot's neuron and keeps running (Eq. 13)."""
    m = corridor_map()
    h = leaf(tmp_path, "<LearnAppearance/>", m)
    h.io.begin_tick(observation(0.0, head_stamp=0.0), estimate((150, 120), 0.0), features(3))
    h.tree.tick()
    node = nearest(m, (150, 120))
    assert h.tree.root.status == Status.RUNNING and m.appearance.count(node) == 1


def test_learn_appearance_skips_an_old_head_image(tmp_path):
    """The same head image (same stamp) is not stored twice."""
    m = corridor_map()
    h = leaf(tmp_path, "<LearnAppearance/>", m)
    for k in range(3):
        h.io.begin_tick(observation(0.1 * k, head_stamp=0.0), estimate((150, 120), 0.0), features(3 + k))
        h.tree.tick()
    assert m.appearance.n_sets == 1


def test_have_map(tmp_path, smap):
    """HaveMap succeeds with a big enough map and fails without one."""
    h1 = leaf(tmp_path, '<HaveMap min_neurons="10"/>', smap)
    h1.tick(observation(0.0), estimate((0, 0), 0.0))
    ok = h1.tree.root.status
    h2 = leaf(tmp_path, '<HaveMap min_neurons="10"/>', None)
    h2.tick(observation(0.0), estimate((0, 0), 0.0))
    assert ok == Status.SUCCESS and h2.tree.root.status == Status.FAILURE


# ---- exploring -------------------------------------------------------------------------------


def test_explore_picks_nearest_neuron_without_appearance(tmp_path):
    """Explore targets the nearest neuron that has no stored view yet."""
    m = with_view_rule(corridor_map(), "seen")
    here = m.observe_appearance(estimate((100, 120), 0.0).robot, features(4))
    h = leaf(tmp_path, "<Explore/>", m)
    h.tick(observation(0.0), estimate((100, 120), 0.0))
    pos = m.graph.positions()
    d = np.hypot(*(pos - (100, 120)).T)
    d[here] = np.inf
    assert h.tree.root.status == Status.SUCCESS and h.io.target.node == int(np.argmin(d))


def test_explore_does_not_repeat_a_target(tmp_path):
    """Explore never picks the same neuron twice."""
    m = with_view_rule(corridor_map(), "seen")
    h = leaf(tmp_path, "<Explore/>", m)
    nodes = []
    for k in range(4):
        h.tick(observation(k), estimate((100, 120), 0.0))
        nodes.append(h.io.target.node)
    assert len(set(nodes)) == 4


def test_explore_fails_when_coverage_reached(tmp_path):
    """Explore fails (exploring done) once the wanted fraction of neurons has appearance."""
    m = with_view_rule(corridor_map(), "seen")
    h = leaf(tmp_path, '<Explore coverage="0.0"/>', m)
    h.tick(observation(0.0), estimate((100, 120), 0.0))
    assert h.tree.root.status == Status.FAILURE


# ---- grasping --------------------------------------------------------------------------------


def seen(label: str, t: float, bearing: float = 0.0) -> Query:
    """Put a confirmed head-image sighting of ``label`` at time t [s] and bearing [rad] on /nao/object_memory."""
    q = Query(label, None)
    mem = ObjectMemory(q, sightings=[Sighting(t, bearing, 0.0, None, math.nan, 10)])
    py_trees.blackboard.Blackboard.set("/nao/object_memory", mem)
    py_trees.blackboard.Blackboard.set("/nao/query", q)
    return q


def test_pick_up_commands_grasp_until_holding(tmp_path):
    """PickUp sends grasp commands until the observation reports the object in hand."""
    h = leaf(tmp_path, '<PickUp object="book"/>')
    seen("book", 0.0)
    h.tick(observation(0.0), estimate((0, 0), 0.0))
    cmd = h.io.command
    h.tick(observation(0.1, holding="book"), estimate((0, 0), 0.0))
    assert cmd.grasp == "book" and h.tree.root.status == Status.SUCCESS


def test_pick_up_takes_query_label(tmp_path):
    """PickUp object="{query}" grasps the object named by the Query."""
    h = leaf(tmp_path, '<PickUp object="{query}"/>')
    seen("bottle", 0.0)
    h.tick(observation(0.0), estimate((0, 0), 0.0))
    assert h.io.command.grasp == "bottle"


def test_pick_up_gives_up(tmp_path):
    """PickUp fails when the hand is still empty after its time limit."""
    h = leaf(tmp_path, '<PickUp object="book" seconds="0.5"/>')
    seen("book", 0.0)
    statuses = []
    for k in range(6):
        h.tick(observation(0.1 * k), estimate((0, 0), 0.0))
        statuses.append(h.tree.root.status)
    assert statuses == [Status.RUNNING] * 5 + [Status.FAILURE]


@pytest.mark.parametrize("what", ["never seen", "another object seen", "seen too long ago", "seen to the side"])
def test_pick_up_refuses_without_a_recent_sighting_in_front(tmp_path, what):
    """PickUp fails at once, asking for no grasp, unless the object was seen within seen_within_s inside the cone."""
    h = leaf(tmp_path, '<PickUp object="book" seen_within_s="3" reach_cone_deg="35"/>')
    if what == "another object seen":
        seen("cup", 9.5)
    elif what == "seen too long ago":
        seen("book", 6.0)
    elif what == "seen to the side":
        seen("book", 9.5, bearing=math.radians(50.0))
    h.tick(observation(10.0), estimate((0, 0), 0.0))
    assert h.io.command.grasp is None and h.tree.root.status == Status.FAILURE


def test_pick_up_asks_when_seen_recently_in_front(tmp_path):
    """A sighting 2 s old at 20 deg (inside a 35 deg cone) lets PickUp ask for the grasp."""
    h = leaf(tmp_path, '<PickUp object="book" seen_within_s="3" reach_cone_deg="35"/>')
    seen("book", 8.0, bearing=math.radians(20.0))
    h.tick(observation(10.0), estimate((0, 0), 0.0))
    assert h.io.command.grasp == "book" and h.tree.root.status == Status.RUNNING


def test_put_down_releases_until_empty(tmp_path):
    """PutDown sends release commands until the hand is empty."""
    h = leaf(tmp_path, "<PutDown/>")
    h.tick(observation(0.0, holding="book"), estimate((0, 0), 0.0))
    cmd = h.io.command
    h.tick(observation(0.1, holding=None), estimate((0, 0), 0.0))
    assert cmd.release and h.tree.root.status == Status.SUCCESS


# ---- bookkeeping -----------------------------------------------------------------------------


def test_phase_writes_phase(tmp_path):
    """Phase writes /nao/phase and a phase event."""
    h = leaf(tmp_path, '<Phase label="explore"/>')
    h.tick(observation(0.0), estimate((0, 0), 0.0))
    assert h.io.client.get(bbk.PHASE) == "explore"


def test_request_placement_waits_for_answer(tmp_path):
    """RequestPlacement runs until the run loop answers the request, then succeeds."""
    h = leaf(tmp_path, '<RequestPlacement start="narrow"/>')
    h.tick(observation(0.0), estimate((0, 0), 0.0))
    pending = (h.tree.root.status, h.io.request["start"])
    h.io.answer_request()
    h.tick(observation(0.1), estimate((0, 0), 0.0))
    assert pending == (Status.RUNNING, "narrow") and h.tree.root.status == Status.SUCCESS


def test_trial_records_start_and_end(tmp_path):
    """Trial records a trial_start and a trial_end with the child's status and duration."""
    h = leaf(tmp_path, '<Trial label="demo"><Wait seconds="0.25"/></Trial>')
    for k in range(4):
        h.tick(observation(0.1 * k), estimate((0, 0), 0.0))
    ev = [e for e in h.io.drain_events() if e["event"].startswith("trial")]
    assert [e["event"] for e in ev] == ["trial_start", "trial_end"]
    assert ev[1]["status"] == "SUCCESS" and ev[1]["duration"] == pytest.approx(0.3)


def test_trial_records_cancellation(tmp_path):
    """A trial stopped by a Timeout above it ends with status INVALID."""
    h = leaf(tmp_path, '<Timeout msec="200"><Trial label="demo"><StandStill/></Trial></Timeout>')
    for k in range(4):
        h.tick(observation(0.1 * k), estimate((0, 0), 0.0))
    ends = [e for e in h.io.drain_events() if e["event"] == "trial_end"]
    assert len(ends) == 1 and ends[0]["status"] == "INVALID"


def test_leaves_use_only_the_nao_namespace(tmp_path, smap):
    """A leaf's blackboard client is confined to /nao keys."""
    h = leaf(tmp_path, "<NavigateDNF/>", smap)
    keys = set(h.tree.root.blackboards[0].read) | set(h.tree.root.blackboards[0].write)
    assert keys and all(k.startswith("/nao/") for k in keys)
    assert h.tree.root.blackboards[0].is_registered("/nao/command", Access.WRITE)


# ---- blackboard access through ports ----------------------------------------------------------


def test_a_leaf_registers_the_keys_its_ports_name(tmp_path, smap):
    """NavigateDNF's client reads the estimate, writes the plan, and has no access to keys it has no port for."""
    h = leaf(tmp_path, "<NavigateDNF/>", smap)
    client = h.tree.root.blackboards[0]
    assert client.is_registered("/nao/estimate", Access.READ) and client.is_registered("/nao/plan", Access.WRITE)
    assert not client.is_registered("/nao/queries")


def test_a_remapped_output_port_writes_the_given_key(tmp_path, smap):
    """target="{goal}" makes a target setter write /nao/goal instead of /nao/target."""
    h = leaf(tmp_path, '<SetTargetPixel x="150" y="130" target="{goal}"/>', smap)
    h.tick(observation(0.0), estimate((40, 120), 0.0))
    goal = py_trees.blackboard.Blackboard.get("/nao/goal")
    assert goal.node == nearest(smap, (150, 130)) and h.io.target is None


def test_a_remapped_input_port_reads_the_given_key(tmp_path, smap):
    """map="{other}" makes HaveMap look at /nao/other, not at /nao/map."""
    h = leaf(tmp_path, '<HaveMap map="{other}" min_neurons="1"/>', None)
    py_trees.blackboard.Blackboard.set("/nao/other", smap)
    h.tick(observation(0.0), estimate((0, 0), 0.0))
    assert h.tree.root.status == Status.SUCCESS


def test_one_key_in_two_places_is_a_tree_error(tmp_path):
    """A tree that remaps a leaf's key and also reads that key through another port is rejected with its line."""
    p = write_tree(tmp_path, '<GoalReached target="{goal}" distance_px="{target}"/>')
    with pytest.raises(TreeError, match=r"t\.xml:3: .*'target'"):
        load_tree(p)


@register("ReadsUndeclared")
class ReadsUndeclared(NaoLeaf):
    """A test-only leaf that reads /nao/estimate without a port bound to it."""

    def update(self) -> Status:
        self.get(bbk.ESTIMATE)
        return Status.SUCCESS


def test_reading_a_key_without_its_port_is_an_error(tmp_path):
    """A leaf that reads a key none of its ports binds fails with an error naming the key, not silently."""
    py_trees.blackboard.Blackboard.clear()
    tree = load_tree(write_tree(tmp_path, "<ReadsUndeclared/>"), nodes=(*NODES, ReadsUndeclared))
    with pytest.raises(AttributeError, match=r"/nao/estimate .*\{estimate\}"):
        tree.tick()

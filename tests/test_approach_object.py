"""Tests of ApproachSeenObject: bearing from matched keypoints, steering, searching and closing in."""

from __future__ import annotations

import math

import numpy as np
import pytest
from py_trees.common import Status

from bt_fakes import Harness, estimate, observation, write_tree
from nao_bt.bt.blackboard import Query, Target
from nao_bt.bt.context import TreeContext
from nao_bt.geometry import CeilingCameraModel
from nao_bt.bt.leaves.approach_object import central_keypoints, keypoint_bearing, steer
from nao_bt.model.descriptors import FeatureSet

HFOV = math.radians(60.0)


def picture(seed: int = 0, n: int = 40) -> FeatureSet:
    """A query picture: random SIFT-like descriptors at keypoints spread over its middle (px)."""
    rng = np.random.default_rng(seed)
    kp = np.stack([rng.uniform(100, 220, n), rng.uniform(60, 180, n)], 1).astype(np.float32)
    return FeatureSet(kp, rng.random((n, 128), dtype=np.float32) * 100.0, "sift")


def view_showing(query: FeatureSet, column: float, seed: int = 1) -> FeatureSet:
    """A head-camera view with the query's descriptors near one image column and unrelated ones elsewhere."""
    rng = np.random.default_rng(seed)
    n = len(query)
    kp = np.stack([np.full(n, column) + rng.uniform(-5, 5, n), rng.uniform(80, 160, n)], 1)
    other = rng.random((30, 128), dtype=np.float32) * 100.0
    okp = np.stack([rng.uniform(0, 320, 30), rng.uniform(0, 240, 30)], 1)
    return FeatureSet(np.vstack([kp, okp]).astype(np.float32), np.vstack([query.descriptors + 0.01, other]), "sift")


def test_bearing_is_zero_at_the_image_centre_and_half_the_field_at_its_left_edge():
    """keypoint_bearing: the centre column is straight ahead, column 0 is hfov/2 to the left (counter-clockwise)."""
    assert keypoint_bearing(np.array([160.0]), 320.0, HFOV) == pytest.approx(0.0)
    assert keypoint_bearing(np.array([0.0]), 320.0, HFOV) == pytest.approx(HFOV / 2)
    assert keypoint_bearing(np.array([320.0]), 320.0, HFOV) == pytest.approx(-HFOV / 2)


def test_bearing_uses_the_median_column():
    """One stray keypoint does not move the bearing of a cluster (the median column is used)."""
    u = np.array([80.0, 80.0, 80.0, 300.0])
    assert keypoint_bearing(u, 320.0, HFOV) == pytest.approx(keypoint_bearing(np.array([80.0]), 320.0, HFOV))


def test_steer_walks_when_aligned_and_turns_on_the_spot_beyond_the_band():
    """steer: full speed at bearing 0; no forward speed and a left turn for a goal far to the left."""
    assert steer(0.0, 2.0, math.radians(20)) == (1.0, 0.0)
    x, theta = steer(math.radians(40), 2.0, math.radians(20))
    assert x == 0.0 and theta > 0.0


def test_central_keypoints_drop_the_pictures_border():
    """central_keypoints keeps keypoints in the middle share of the picture only."""
    fs = FeatureSet(np.array([[160, 120], [10, 120], [160, 5], [200, 150]], np.float32),
                    np.zeros((4, 128), np.float32), "sift")
    kept = central_keypoints(fs, 320, 240, 0.5, 0.5)
    assert kept.keypoints.tolist() == [[160, 120], [200, 150]]


def harness(tmp_path, attrs: str = "") -> Harness:
    """ApproachSeenObject alone, reading the query from {query}, looking at every head image."""
    return Harness(write_tree(tmp_path, f'<ApproachSeenObject features="{{query}}" look_period_s="0" {attrs}/>'),
                   None)


def tick(h: Harness, view: FeatureSet | None, sonar=(1.0, 1.0)):
    """One tick with the given head features and normalized sonar readings; returns the command."""
    h.io.begin_tick(observation(h.t, sonar=sonar), estimate((100, 100), 0.0, t=h.t), view)
    h.tree.tick()
    h.t += h.dt
    return h.io.command


def test_turns_towards_an_object_seen_left_of_centre(tmp_path):
    """With the query's keypoints left of the image centre the leaf turns counter-clockwise."""
    h = harness(tmp_path)
    q = picture()
    h.io.client.set("query", Query("book", q))
    tick(h, view_showing(q, 40.0))
    cmd = tick(h, view_showing(q, 40.0, seed=2))
    assert cmd.theta > 0.0 and h.tree.root.status == Status.RUNNING


def test_walks_straight_at_an_object_ahead(tmp_path):
    """An object in the middle of the image gives a forward command with (almost) no turn."""
    h = harness(tmp_path)
    q = picture()
    h.io.client.set("query", Query("book", q))
    tick(h, view_showing(q, 160.0))
    cmd = tick(h, view_showing(q, 160.0, seed=2))
    assert cmd.x > 0.9 and abs(cmd.theta) < 0.1


def test_searches_on_the_spot_and_fails_after_the_search_angle(tmp_path):
    """Never seeing the object, the leaf turns without walking and fails once it turned search_deg."""
    h = harness(tmp_path, 'search_deg="30" search_turn="1.0"')  # 0.6 rad/s: 30 deg in about 0.9 s
    h.io.client.set("query", Query("book", picture()))
    other = picture(seed=5)
    cmds = [tick(h, other) for _ in range(5)]
    assert all(c.x == 0.0 and c.theta != 0.0 for c in cmds) and h.tree.root.status == Status.RUNNING
    later = []
    for _ in range(10):
        tick(h, other)
        later.append(h.tree.root.status)
    assert Status.FAILURE in later


def test_closes_in_when_the_sonar_sees_the_support_then_succeeds(tmp_path):
    """Seen and with the sonar under stop_sonar_m, the leaf walks on for creep_seconds and then succeeds."""
    h = harness(tmp_path, 'stop_sonar_m="0.45" creep_seconds="0.5" creep_speed="0.4"')
    q = picture()
    h.io.client.set("query", Query("book", q))
    tick(h, view_showing(q, 160.0), sonar=(0.2, 0.2))  # 0.4 m
    first = tick(h, view_showing(q, 160.0, seed=2), sonar=(0.2, 0.2))
    statuses = []
    for _ in range(6):
        tick(h, None, sonar=(0.0, 0.0))
        statuses.append(h.tree.root.status)
    assert first.x == pytest.approx(0.4)
    assert statuses[:4] == [Status.RUNNING] * 4 and Status.SUCCESS in statuses[4:]


def test_one_sighting_is_not_enough_and_two_far_apart_do_not_agree(tmp_path):
    """A single sighting, or two sightings at bearings far apart, do not make the leaf walk (it keeps searching)."""
    h = harness(tmp_path, 'search_turn="0.5"')
    q = picture()
    h.io.client.set("query", Query("book", q))
    once = tick(h, view_showing(q, 160.0))
    apart = tick(h, view_showing(q, 300.0, seed=2))  # 25 deg to the right of the first sighting
    assert once.x == 0.0 and apart.x == 0.0 and abs(apart.theta) == pytest.approx(0.5)


def test_fails_when_the_sonar_sees_something_well_short_of_the_object(tmp_path):
    """Sonar at 0.2 m while the object's estimate (target node 2.5 m ahead) is far: FAILURE, object_blocked."""
    cal = CeilingCameraModel("pinhole", 40.0 * 2.7, (160.0, 120.0), 2.7)
    h = Harness(write_tree(tmp_path, '<ApproachSeenObject features="{query}" look_period_s="0" max_close_m="1.0"/>'),
                None, context=TreeContext(calibration=cal))
    q = picture()
    h.io.client.set("query", Query("book", q))
    h.io.client.set("target", Target("object", "book", np.zeros(1), np.zeros(1), np.array([100.0, 200.0]), 0))
    for k in range(4):
        tick(h, view_showing(q, 160.0, seed=k), sonar=(-0.2, -0.2))
    assert h.tree.root.status == Status.FAILURE
    assert any(e["event"] == "object_blocked" for e in h.io.client.get("events"))


def test_a_sighting_far_off_the_target_node_is_not_the_object(tmp_path):
    """Matches whose ray passes 5 m from the object target node are dropped: the leaf keeps searching."""
    cal = CeilingCameraModel("pinhole", 40.0 * 2.7, (160.0, 120.0), 2.7)
    h = Harness(write_tree(tmp_path, '<ApproachSeenObject features="{query}" look_period_s="0" gate_m="1.0"/>'),
                None, context=TreeContext(calibration=cal))
    q = picture()
    h.io.client.set("query", Query("book", q))
    h.io.client.set("target", Target("object", "book", np.zeros(1), np.zeros(1), np.array([300.0, 100.0]), 0))
    cmds = [tick(h, view_showing(q, 160.0, seed=k)) for k in range(4)]
    assert all(c.x == 0.0 and c.theta != 0.0 for c in cmds)
    assert h.io.client.get("object_memory").sightings == []

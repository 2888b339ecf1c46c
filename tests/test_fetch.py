"""Tests of fetching: locating a seen object, choosing the side of its support, and recovering from a missed grasp."""

from __future__ import annotations

import math

import numpy as np
import pytest
from py_trees.common import Status

from bt_fakes import Harness, corridor_map, estimate, observation
from nao_bt.bt.blackboard import Query, Target
from nao_bt.bt.context import TreeContext
from nao_bt.geometry import CeilingCameraModel
from nao_bt.model.descriptors import FeatureSet
from nao_bt.model.fetch import (
    free_floor_points,
    locate_from_bearings,
    merge_rays,
    rank_approach_points,
    ray_offsets,
    stalled,
)
from nao_bt.paths import TREES_DIR

PX_PER_M = 40.0


def test_crossing_rays_fix_the_object_whatever_the_prior():
    """Two rays that cross at (1, 2) m put the object there, with a weak prior 1 m away."""
    origins = np.array([[0.0, 0.0], [2.0, 0.0]])
    angles = np.array([math.atan2(1.0, 2.0), math.atan2(-1.0, 2.0)])  # image angles: atan2(dx, dy)
    got = locate_from_bearings(origins, angles, np.array([2.0, 2.5]), 10.0, math.radians(5.0), 0.05)
    assert got == pytest.approx([1.0, 2.0], abs=0.01)


def test_one_ray_leaves_the_range_to_the_prior():
    """With one ray along +y from the origin the object lies on it, at the prior's distance along it."""
    got = locate_from_bearings(np.zeros((1, 2)), np.zeros(1), np.array([0.4, 1.5]), 0.5, math.radians(5.0), 0.05)
    assert abs(got[0]) < 0.1 and got[1] == pytest.approx(1.5, abs=0.01)


def table_ring() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A map round a 2 x 1 m table centred at the origin: eight neurons 0.5 m from its edges, joined in a ring."""
    pos = np.array([[-1.5, -1.0], [0.0, -1.0], [1.5, -1.0], [1.5, 0.0], [1.5, 1.0], [0.0, 1.0], [-1.5, 1.0],
                    [-1.5, 0.0]])
    edges = np.array([[k, (k + 1) % 8] for k in range(8)])
    return pos, edges, np.ones(8)


def test_the_approach_point_is_on_the_side_of_the_support_nearest_the_object():
    """An object 0.15 m inside the table's south edge, west of centre, is approached from the south side."""
    pos, edges, w = table_ring()
    pts = free_floor_points(pos, edges, w, 0.3, 0.1)
    obj = np.array([-0.6, -0.35])  # table spans y in [-0.5, 0.5]: 0.15 m from the south edge, 0.85 m from the north
    best = pts[rank_approach_points(pts, obj, np.zeros((0, 2)), 0.4, 0.3)[0]]
    assert best[1] == pytest.approx(-1.0) and abs(best[0] - obj[0]) < 0.1


def test_tried_points_and_lowered_connections_are_left_out():
    """After the south side was tried (and with the south connections lowered) the next point is elsewhere."""
    pos, edges, w = table_ring()
    obj = np.array([-0.6, -0.35])
    pts = free_floor_points(pos, edges, w, 0.3, 0.1)
    first = pts[rank_approach_points(pts, obj, np.zeros((0, 2)), 0.4, 0.3)[0]]
    second = pts[rank_approach_points(pts, obj, first.reshape(1, 2), 0.4, 0.3)[0]]
    w_low = w.copy()
    w_low[:2] = 0.1  # neurons 0-1-2 along the south side
    pts_low = free_floor_points(pos, edges, w_low, 0.3, 0.1)
    blocked = pts_low[rank_approach_points(pts_low, obj, np.zeros((0, 2)), 0.4, 0.3)[0]]
    assert np.hypot(*(second - first)) >= 0.4 and blocked[1] > -1.0 + 1e-9


# ---- the shipped ReachAndGrasp subtree with fake senses ---------------------------------------------------


def picture(seed: int = 0, n: int = 40) -> FeatureSet:
    """A query picture: random SIFT-like descriptors at keypoints spread over its middle (px)."""
    rng = np.random.default_rng(seed)
    kp = np.stack([rng.uniform(100, 220, n), rng.uniform(60, 180, n)], 1).astype(np.float32)
    return FeatureSet(kp, rng.random((n, 128), dtype=np.float32) * 100.0, "sift")


def view_ahead(query: FeatureSet, k: int) -> FeatureSet:
    """A head view with the query's descriptors near the image centre (straight ahead)."""
    rng = np.random.default_rng(100 + k)
    n = len(query)
    kp = np.stack([160.0 + rng.uniform(-5, 5, n), rng.uniform(80, 160, n)], 1).astype(np.float32)
    return FeatureSet(kp, query.descriptors + 0.01, "sift")


def run_reach_and_grasp(grasped_on_attempt: int | None, ticks: int = 400) -> tuple[Status, list[dict], list]:
    """ReachAndGrasp of trees/fetch_object.xml, the object always ahead and the sonar at its support (0.2 m), the
    robot at each approach point as soon as it is chosen; the hand reports the object held after the given grasp
    attempt starts (None: never)."""
    cal = CeilingCameraModel("pinhole", PX_PER_M * 2.7, (160.0, 120.0), 2.7)
    h = Harness(TREES_DIR / "fetch_object.xml", corridor_map(), main_tree="ReachAndGrasp",
                context=TreeContext(calibration=cal))
    q = picture()
    query = Query("book", q)
    h.io.client.set("query", query)
    h.io.client.set("target", Target("object", "book", np.zeros(1), np.zeros(1), np.array([150.0, 140.0]), 0))
    commands, status = [], Status.RUNNING
    for k in range(ticks):
        events = h.io.client.get("events")
        held = "book" if grasped_on_attempt is not None and sum(
            e["event"] == "grasp_start" for e in events) >= grasped_on_attempt else None
        target = h.io.client.get("target")
        here = target.position if target is not None and target.kind == "approach" else (150, 120)  # arrives at once
        h.io.begin_tick(observation(h.t, sonar=(-0.2, -0.2), holding=held), estimate(here, 0.0, t=h.t),
                        view_ahead(q, k))
        h.tree.tick()
        h.t += h.dt
        commands.append(h.io.command)
        status = h.tree.root.status
        if status != Status.RUNNING:
            break
    return status, h.io.client.get("events"), commands


def test_a_missed_grasp_backs_off_and_tries_another_approach_point():
    """After a missed grasp the robot walks backwards and asks again from the next approach point; it succeeds."""
    status, events, commands = run_reach_and_grasp(grasped_on_attempt=2)
    kinds = [e["event"] for e in events]
    points = [np.array([e["x"], e["y"]]) for e in events if e["event"] == "approach_point"]
    assert status == Status.SUCCESS and kinds.count("grasp_start") == 2 and kinds.count("grasped") == 1
    assert any(c.x < 0 for c in commands) and np.hypot(*(points[1] - points[0])) > 0.4 * PX_PER_M - 1e-6


def test_grasp_retries_are_bounded():
    """A grasp that never succeeds is tried three times, then ReachAndGrasp fails."""
    status, events, _ = run_reach_and_grasp(grasped_on_attempt=None, ticks=1000)
    assert status == Status.FAILURE and [e["event"] for e in events].count("grasp_start") == 3


def test_an_object_seen_from_the_north_is_approached_from_the_north():
    """With the object 0.15 m inside the south edge but seen only from the north, side_m 2 m picks the north side."""
    pos, edges, w = table_ring()
    pts = free_floor_points(pos, edges, w, 0.3, 0.1)
    obj = np.array([-0.6, -0.35])
    best = pts[rank_approach_points(pts, obj, np.zeros((0, 2)), 0.4, 0.3, np.array([0.0, 1.0]), 2.0)[0]]
    assert best[1] == pytest.approx(1.0)


def test_ray_offsets_measure_along_and_across():
    """A point 2 m along a ray pointing +y and 0.5 m to its side is (2, +-0.5) from it."""
    along, across = ray_offsets(np.zeros(2), 0.0, np.array([0.5, 2.0]))
    assert along == pytest.approx(2.0) and abs(across) == pytest.approx(0.5)


def test_never_seen_the_approach_point_is_round_the_target_node_and_the_node_is_missed(tmp_path):
    """Without a sighting LocateObject marks free floor near the target node (0.3 m or more) and remembers it missed."""
    from bt_fakes import write_tree

    cal = CeilingCameraModel("pinhole", PX_PER_M * 2.7, (160.0, 120.0), 2.7)
    h = Harness(write_tree(tmp_path, '<LocateObject features="{query}"/>'), corridor_map(),
                context=TreeContext(calibration=cal))
    h.io.client.set("query", Query("book", picture()))
    node = np.array([250.0, 120.0])
    h.io.client.set("target", Target("object", "book", np.zeros(1), np.zeros(1), node, 0))
    h.io.begin_tick(observation(0.0), estimate((50, 120), 0.0), None)
    h.tree.tick()
    target, mem = h.io.client.get("target"), h.io.client.get("object_memory")
    d_m = np.hypot(*(target.position - node)) / PX_PER_M
    assert h.tree.root.status == Status.SUCCESS and target.kind == "approach" and 0.3 <= d_m < 0.6
    assert len(mem.missed) == 1 and np.allclose(mem.missed[0], node)


def test_many_rays_from_one_spot_leave_the_range_to_the_prior():
    """Forty jittered rays from one spot, merged into one, put the object at the prior's range, not on the robot."""
    rng = np.random.default_rng(0)
    origins = rng.normal(0.0, 0.02, (40, 2))
    angles = rng.normal(0.0, math.radians(5.0), 40)  # all looking along +y
    merged = merge_rays(origins, angles, 0.2)
    got = locate_from_bearings(*merged[:2], np.array([0.2, 1.0]), 0.5, math.radians(8.0), 0.1)
    assert len(merged[2]) == 1 and merged[2][0] == 40 and got[1] == pytest.approx(1.0, abs=0.1)


def test_a_walk_held_in_one_place_is_stalled_and_a_slow_detour_is_not():
    """Distances stuck near 2 m for 40 s are stalled over a 30 s window; a walk nearing 0.05 m/s is not."""
    t = np.arange(0.0, 40.0, 0.5)
    held = 2.0 + 0.1 * np.sin(t)  # walking in and backing out in one spot
    detour = np.concatenate([3.0 + 0.05 * t[:20], 3.5 - 0.05 * (t[20:] - 10.0)])  # away 10 s, then nearer
    assert stalled(t, held, 30.0, 0.3) and not stalled(t, detour, 30.0, 0.3)
    assert not stalled(t[:50], held[:50], 30.0, 0.3)  # 25 s of history: too early to tell


def test_near_object_gives_up_a_walk_that_gets_no_nearer():
    """NearObject of trees/fetch_object.xml fails (walk_stalled) after 30 s of a robot held 3 m from the target."""
    cal = CeilingCameraModel("pinhole", PX_PER_M * 2.7, (160.0, 120.0), 2.7)
    smap = corridor_map()
    pos = smap.graph.positions()
    q = picture()
    smap.appearance.add(int(np.argmin(np.hypot(pos[:, 0] - 270.0, pos[:, 1] - 120.0))), q)  # seen at x = 270 px
    smap.appearance.add(int(np.argmin(np.hypot(pos[:, 0] - 30.0, pos[:, 1] - 120.0))), picture(seed=1))
    h = Harness(TREES_DIR / "fetch_object.xml", smap, main_tree="NearObject", context=TreeContext(calibration=cal))
    h.io.client.set("query", Query("book", q))
    status = Status.RUNNING
    while status == Status.RUNNING and h.t < 60.0:
        h.io.begin_tick(observation(h.t), estimate((150, 120), 0.0, t=h.t), None)  # the robot never moves
        h.tree.tick()
        h.t += h.dt
        status = h.tree.root.status
    kinds = [e["event"] for e in h.io.client.get("events")]
    assert status == Status.FAILURE and "walk_stalled" in kinds and 30.0 <= h.t < 35.0

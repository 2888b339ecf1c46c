"""Tests of exploring for appearance: Explore's viewpoints, LookAround, LearnAppearance's gaze and view gate."""

from __future__ import annotations

import math

import numpy as np
from py_trees.common import Status

from bt_fakes import Harness, corridor_map, estimate, observation, with_view_rule, write_tree
from nao_bt.model.descriptors import FeatureSet
from nao_bt.types import Observation, Odometry


def leaf(tmp_path, xml, smap=None):
    """A harness whose main tree is the single node ``xml``."""
    return Harness(write_tree(tmp_path, xml), smap)


def features(seed: int, n: int = 60) -> FeatureSet:
    """Random SIFT-like features (distinct seeds give sets that do not match each other)."""
    rng = np.random.default_rng(seed)
    return FeatureSet(rng.random((n, 2)).astype(np.float32) * 300.0, rng.random((n, 128), dtype=np.float32) * 100.0)


def odo_obs(t: float, theta: float = 0.0, x: float = 0.0, head_stamp: float = math.nan) -> Observation:
    """An observation with the given odometry heading and forward position."""
    base = observation(t, head_stamp=head_stamp)
    return Observation(base.t, None, base.ceiling_stamp, base.head, base.sonar_m,
                       odometry=Odometry(x=x, y=0.0, theta=theta))


def test_viewpoints_skip_neurons_near_where_the_robot_stood(tmp_path):
    """With spacing_px, neurons near the robot count as seen and the next target lies beyond the spacing."""
    m = with_view_rule(corridor_map(), "seen")
    h = leaf(tmp_path, '<Explore spacing_px="40" coverage="1.0"/>', m)
    h.tick(observation(0.0), estimate((100, 120), 0.0))
    target = m.graph.positions()[h.io.target.node]
    assert h.tree.root.status == Status.SUCCESS and 40.0 < np.hypot(*(target - (100, 120))) < 60.0


def walk_to_viewpoints(h, start: tuple[float, float] = (20.0, 120.0), ticks: int = 30) -> list[Status]:
    """Tick the leaf, standing the robot at each viewpoint it gives, until it stops succeeding; the statuses."""
    here, statuses = np.array(start), []
    for k in range(ticks):
        h.tick(observation(float(k)), estimate(tuple(here), 0.0))
        statuses.append(h.tree.root.status)
        if statuses[-1] != Status.SUCCESS:
            break
        here = np.asarray(h.io.target.position, float)  # the robot walks to the viewpoint
    return statuses


def test_viewpoints_end_when_every_neuron_was_seen(tmp_path):
    """Explore in viewpoint mode fails (done) once the robot has stood at the viewpoints it chose."""
    m = with_view_rule(corridor_map(), "seen")
    h = leaf(tmp_path, '<Explore spacing_px="40" coverage="1.0"/>', m)
    statuses = walk_to_viewpoints(h)
    assert statuses[-1] == Status.FAILURE and 4 <= len(statuses) <= 12


def test_a_viewpoint_not_reached_is_skipped_with_its_surroundings(tmp_path):
    """When the robot did not get to the last viewpoint, neurons near that viewpoint are not chosen again."""
    m = with_view_rule(corridor_map(), "seen")
    h = leaf(tmp_path, '<Explore spacing_px="40" coverage="1.0"/>', m)
    h.tick(observation(0.0), estimate((25, 120), 0.0))  # at the corridor's west end: all targets lie east
    first = np.asarray(h.io.target.position, float)
    h.tick(observation(1.0), estimate((25, 120), 0.0))  # still where it was: the walk was given up
    second = np.asarray(h.io.target.position, float)
    assert np.hypot(*(second - first)) > 20.0


def test_path_metric_does_not_choose_an_unreachable_neuron(tmp_path):
    """With metric="path" a neuron the map's connections do not reach is never a target."""
    m = with_view_rule(corridor_map(), "seen")
    g = m.graph
    pos = g.positions()
    cut = np.flatnonzero(np.any(pos[g.edges()][:, :, 0] > 200.0, axis=1) & np.any(pos[g.edges()][:, :, 0] <= 200.0,
                                                                                   axis=1))
    g.set_weights(cut, np.zeros(cut.size))
    h = leaf(tmp_path, '<Explore metric="path" spacing_px="30" coverage="1.0"/>', m)
    chosen = []
    for k in range(40):
        h.tick(observation(float(k)), estimate((60, 120), 0.0))
        if h.tree.root.status != Status.SUCCESS:
            break
        chosen.append(h.io.target.node)
    assert chosen and np.all(pos[chosen, 0] <= 200.0)


def test_look_around_turns_until_the_odometry_says_a_whole_turn(tmp_path):
    """LookAround commands a turn until the odometry heading has changed by angle_deg, then succeeds."""
    h = leaf(tmp_path, '<LookAround angle_deg="90" turn="0.5"/>')
    theta, statuses, turns = 0.0, [], []
    for k in range(30):
        cmd = h.tick(odo_obs(0.1 * k, theta=math.remainder(theta, 2 * math.pi)), estimate((0, 0), 0.0))
        statuses.append(h.tree.root.status)
        turns.append(cmd.theta)
        theta += 0.1  # [rad] per tick
    done = statuses.index(Status.SUCCESS)
    assert turns[0] == 0.5 and 15 <= done <= 17


def test_gaze_assignment_stores_the_view_ahead_of_the_robot(tmp_path):
    """assign="gaze" stores the view at the neuron gaze_px ahead along the robot's heading, not under it."""
    m = with_view_rule(corridor_map(), "seen")
    h = leaf(tmp_path, '<LearnAppearance assign="gaze" gaze_px="60"/>', m)
    heading = math.pi / 2  # image angle: towards +x
    h.io.begin_tick(observation(0.0, head_stamp=0.0), estimate((100, 120), heading), features(3))
    h.tree.tick()
    pos = m.graph.positions()
    ahead = int(np.argmin(np.hypot(*(pos - (160, 120)).T)))
    assert m.appearance.count(ahead) == 1 and m.appearance.n_sets == 1


def test_view_gate_waits_for_a_turn(tmp_path):
    """With min_turn_deg, new head images are skipped until the odometry heading has turned that much."""
    m = with_view_rule(corridor_map(), "seen")
    h = leaf(tmp_path, '<LearnAppearance min_turn_deg="20" min_move_m="0.25"/>', m)
    for k, deg in enumerate([0, 5, 10, 15, 25]):
        h.io.begin_tick(odo_obs(0.1 * k, theta=math.radians(deg), head_stamp=0.1 * k), estimate((150, 120), 0.0),
                        features(10 + k))
        h.tree.tick()
    assert m.appearance.n_sets == 2


def test_tour_order_ends_after_its_viewpoints(tmp_path):
    """Explore with order="tour" gives viewpoints until the robot has stood at them, then fails (done)."""
    m = with_view_rule(corridor_map(), "seen")
    h = leaf(tmp_path, '<Explore spacing_px="40" coverage="1.0" order="tour" metric="path"/>', m)
    statuses = walk_to_viewpoints(h)
    assert statuses[-1] == Status.FAILURE and 3 <= len(statuses) <= 8


def test_explore_is_done_when_every_region_has_appearance(tmp_path):
    """With appearance_px, Explore fails (done) at once when every neuron lies near a stored view."""
    m = with_view_rule(corridor_map(), "seen")
    pos = m.graph.positions()
    for k, x in enumerate(range(20, 320, 30)):
        m.appearance.add(int(np.argmin(np.hypot(pos[:, 0] - x, pos[:, 1] - 120))), features(k))
    with_rule = leaf(tmp_path, '<Explore spacing_px="40" coverage="1.0" appearance_px="40"/>', m)
    with_rule.tick(observation(0.0), estimate((100, 120), 0.0))
    without = leaf(tmp_path, '<Explore spacing_px="40" coverage="1.0"/>', m)
    without.tick(observation(0.0), estimate((100, 120), 0.0))
    assert with_rule.tree.root.status == Status.FAILURE and without.tree.root.status == Status.SUCCESS


def test_views_rule_gives_standpoints_then_is_done(tmp_path):
    """With the views rule (both presets' default) Explore gives standpoints on a map without views, then fails (done)."""
    m = with_view_rule(corridor_map(), "views")
    h = leaf(tmp_path, '<Explore spacing_px="40" coverage="1.0" order="tour" metric="path"/>', m)
    statuses = walk_to_viewpoints(h, ticks=80)
    assert statuses[0] == Status.SUCCESS and statuses[-1] == Status.FAILURE and len(statuses) >= 3

"""Tests of the following leaves: PersonNear's hysteresis, SteerToPerson's steering, hand-over and back-out."""

from __future__ import annotations

import math

import numpy as np
import pytest
from py_trees.common import Status

from bt_fakes import Harness, corridor_map, estimate, observation, walk, write_tree
from nao_bt.bt.context import TreeContext
from nao_bt.bt.leaves.follow import segment_on_map
from nao_bt.geometry import CeilingCameraModel
from nao_bt.model.sensorimotor_map import SensorimotorMap

PX_PER_M = 42.0  # image scale of the test camera: a pinhole 2.7 m up with focal 42 * 2.7 px
CONTEXT = TreeContext(calibration=CeilingCameraModel("pinhole", PX_PER_M * 2.7, (160.0, 120.0), 2.7))


@pytest.fixture(scope="module")
def smap():
    """A map of a horizontal corridor, x 20-300 px, y 105-135 px."""
    return corridor_map()


@pytest.fixture(scope="module")
def l_map():
    """A map of an L-shaped corridor: along y = 120 from x 20 to 200, then down x = 200 to y 220."""
    pts = []
    for _ in range(6):
        for off in (-12.0, 0.0, 12.0):
            pts += [(20.0, 120.0 + off), (200.0 + off, 120.0 + off), (200.0 + off, 220.0),
                    (200.0 + off, 120.0 + off)]
    m = SensorimotorMap()
    m.learn_trajectory(walk(pts))
    return m


def steer(tmp_path, smap, attrs: str = "") -> Harness:
    """A harness ticking SetTargetPerson then SteerToPerson."""
    body = f'<ReactiveSequence><SetTargetPerson/><SteerToPerson {attrs}/></ReactiveSequence>'
    return Harness(write_tree(tmp_path, body), smap, context=CONTEXT)


def test_segment_on_map_accepts_a_line_along_the_corridor(smap):
    """A straight line inside the walked corridor lies on the map."""
    g = smap.graph
    assert segment_on_map(np.array([60.0, 120.0]), np.array([250.0, 118.0]), g.edge_ends[: g.n_edges],
                          g.positions(), 10.0)


def test_segment_on_map_rejects_a_line_leaving_the_corridor(smap):
    """A line that leaves the walked corridor (to y = 200 px) does not lie on the map."""
    g = smap.graph
    assert not segment_on_map(np.array([60.0, 120.0]), np.array([150.0, 200.0]), g.edge_ends[: g.n_edges],
                              g.positions(), 10.0)


def test_person_near_succeeds_within_the_stop_distance(tmp_path, smap):
    """PersonNear succeeds when the person is nearer than stop_m."""
    h = Harness(write_tree(tmp_path, '<Sequence><SetTargetPerson/><PersonNear stop_m="0.75" resume_m="0.9"/>'
                                     '</Sequence>'), smap, context=CONTEXT)
    h.tick(observation(0.0), estimate((100, 120), math.pi / 2, person_xy=(100 + 0.7 * PX_PER_M, 120)))
    assert h.tree.root.status == Status.SUCCESS


def test_person_near_keeps_succeeding_until_the_resume_distance(tmp_path, smap):
    """Once near, PersonNear still succeeds at 0.85 m and fails beyond resume_m (0.9 m)."""
    h = Harness(write_tree(tmp_path, '<Sequence><SetTargetPerson/><PersonNear stop_m="0.75" resume_m="0.9"/>'
                                     '</Sequence>'), smap, context=CONTEXT)
    statuses = []
    for d in (0.7, 0.85, 0.95):
        h.tick(observation(h.t), estimate((100, 120), math.pi / 2, person_xy=(100 + d * PX_PER_M, 120)))
        statuses.append(h.tree.root.status)
    assert statuses == [Status.SUCCESS, Status.SUCCESS, Status.FAILURE]


def test_person_near_fails_at_0_85_m_when_coming_from_afar(tmp_path, smap):
    """Without having been near, PersonNear fails at 0.85 m (beyond stop_m)."""
    h = Harness(write_tree(tmp_path, '<Sequence><SetTargetPerson/><PersonNear stop_m="0.75" resume_m="0.9"/>'
                                     '</Sequence>'), smap, context=CONTEXT)
    h.tick(observation(0.0), estimate((100, 120), math.pi / 2, person_xy=(100 + 0.85 * PX_PER_M, 120)))
    assert h.tree.root.status == Status.FAILURE


def test_steer_walks_forward_at_a_person_ahead(tmp_path, smap):
    """Facing a person 2 m ahead along the corridor, SteerToPerson walks forward at full speed."""
    h = steer(tmp_path, smap)
    cmd = h.tick(observation(0.0), estimate((60, 120), math.pi / 2, person_xy=(60 + 2 * PX_PER_M, 120)))
    assert cmd.x > 0.95 and abs(cmd.theta) < 0.05


def test_steer_turns_towards_a_person_to_the_left(tmp_path, smap):
    """A person 0.2 rad counter-clockwise of the heading gives a positive (counter-clockwise) turn."""
    h = steer(tmp_path, smap)
    # heading +x (image angle pi/2); a larger image angle points towards -y in the image
    a = math.pi / 2 + 0.2
    person = (60 + 60 * math.sin(a), 120 + 60 * math.cos(a))
    cmd = h.tick(observation(0.0), estimate((60, 120), math.pi / 2, person_xy=person))
    assert cmd.theta > 0.25 and cmd.x > 0.0


def test_steer_turns_on_the_spot_at_full_rate_for_a_person_behind(tmp_path, smap):
    """With the person behind the robot, SteerToPerson turns on the spot at the full turn rate."""
    h = steer(tmp_path, smap)
    cmd = h.tick(observation(0.0), estimate((200, 120), math.pi / 2, person_xy=(120, 120)))
    assert cmd.x == 0.0 and abs(cmd.theta) == 1.0


def test_steer_fails_for_a_person_beyond_max_distance(tmp_path, smap):
    """A person farther than max_distance_m is left to the map's DNF (FAILURE)."""
    h = steer(tmp_path, smap, 'max_distance_m="2.0"')
    h.tick(observation(0.0), estimate((30, 120), math.pi / 2, person_xy=(30 + 3 * PX_PER_M, 120)))
    assert h.tree.root.status == Status.FAILURE


def test_steer_backs_out_when_something_nearer_than_the_person_is_ahead(tmp_path, smap):
    """Sonars reading 0.4 m with the person 2 m away make SteerToPerson walk straight back."""
    h = steer(tmp_path, smap, 'backout_speed="1.0"')
    near = (0.2, 0.2)  # normalized: 0.3 + 0.5 * 0.2 = 0.4 m
    cmd = h.tick(observation(0.0, sonar=near), estimate((60, 120), math.pi / 2, person_xy=(60 + 2 * PX_PER_M, 120)))
    assert cmd.x == -1.0 and cmd.theta == 0.0


def test_steer_hands_over_when_something_is_ahead_without_back_out(tmp_path, smap):
    """With backout_speed 0, an obstacle nearer than the person makes SteerToPerson fail (the DNF leads)."""
    h = steer(tmp_path, smap, 'backout_speed="0"')
    h.tick(observation(0.0, sonar=(0.2, 0.2)), estimate((60, 120), math.pi / 2, person_xy=(60 + 2 * PX_PER_M, 120)))
    assert h.tree.root.status == Status.FAILURE


def test_steer_does_not_take_the_person_ahead_for_an_obstacle(tmp_path, smap):
    """The person 0.5 m ahead, seen by the sonars at 0.4 m, is not an obstacle: it walks on."""
    h = steer(tmp_path, smap, 'backout_speed="1.0"')
    cmd = h.tick(observation(0.0, sonar=(0.2, 0.2)),
                 estimate((60, 120), math.pi / 2, person_xy=(60 + 0.5 * PX_PER_M, 120)))
    assert cmd.x > 0.5


def test_steer_aims_round_the_corner_of_an_l_shaped_map(tmp_path, l_map):
    """With the person round the corner of the L, the robot heads along the corridor, not across the gap."""
    h = steer(tmp_path, l_map, 'max_distance_m="8.0"')
    # robot at the west end facing +x; person down the south arm: the straight line leaves the map
    cmd = h.tick(observation(0.0), estimate((60, 120), math.pi / 2, person_xy=(200, 215)))
    direct = math.atan2(200 - 60, 215 - 120)  # image angle of the straight line, about 0.97 rad
    assert direct < math.pi / 2 - 0.4  # the straight line is well off the heading
    assert h.tree.root.status == Status.RUNNING and cmd.x > 0.5 and abs(cmd.theta) < 0.5

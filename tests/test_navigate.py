"""Tests of NavigateDNF's handling of a lost robot estimate (nao_bt/bt/leaves/navigate.py)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from bt_fakes import Harness, corridor_map, estimate, observation, write_tree
from nao_bt.types import Odometry

TREE = '<Sequence><SetTargetPixel x="280" y="120"/><NavigateDNF/></Sequence>'


@pytest.fixture(scope="module")
def smap():
    """A corridor map shared by the tests (navigation does not change it)."""
    return corridor_map()


def tick(h, orientation_confidence, odo_x=0.0):
    """One tick with the robot at the corridor's west end facing east, odometry at odo_x metres."""
    obs = dataclasses.replace(observation(h.t), odometry=Odometry(odo_x, 0.0, 0.0))
    est = estimate((40.0, 120.0), math.pi / 2, t=h.t)
    est = dataclasses.replace(est, orientation_confidence=orientation_confidence)
    return h.tick(obs, est)


def test_unconfident_orientation_after_good_ticks_backs_off(tmp_path, smap):
    """An orientation confidence falling under min_orientation_confidence after good ticks makes the robot back off."""
    h = Harness(write_tree(tmp_path, TREE), smap)
    for k in range(20):
        tick(h, 1.0, odo_x=0.01 * k)
    cmd = tick(h, 0.05, odo_x=0.3)
    assert cmd.x < 0.0


def test_unconfident_orientation_from_the_start_stands_still(tmp_path, smap):
    """With the orientation never confident the robot neither walks nor backs off."""
    h = Harness(write_tree(tmp_path, TREE), smap)
    cmds = [tick(h, 0.05) for _ in range(10)]
    assert all(c.x == 0.0 and c.theta == 0.0 for c in cmds)


def test_loss_long_after_the_last_good_tick_does_not_back_off(tmp_path, smap):
    """A loss that starts more than BACKOFF_WINDOW after the last confident tick (a new trial) stands still."""
    h = Harness(write_tree(tmp_path, TREE), smap)
    for _ in range(5):
        tick(h, 1.0)
    h.t += 5.0  # the robot was placed elsewhere; the leaf keeps its memory
    cmd = tick(h, 0.05, odo_x=0.5)
    assert cmd.x == 0.0


def lose(h, person_xy, steps=20):
    """Walk ``steps`` good ticks, then one tick with the robot estimate lost; returns the weights before and after."""
    for k in range(steps):
        tick(h, 1.0, odo_x=0.01 * k)
    before = h.io.map.graph.weights().copy()
    obs = dataclasses.replace(observation(h.t), odometry=Odometry(0.3, 0.0, 0.0))
    est = dataclasses.replace(estimate((40.0, 120.0), math.pi / 2, person_xy=person_xy, t=h.t),
                              orientation_confidence=0.0)
    h.tick(obs, est)
    return before, h.io.map.graph.weights()


def test_loss_while_walking_lowers_the_connection_walked(tmp_path):
    """Losing the robot estimate while walking, no person near, lowers one connection to a fifth (Eq. 38, G = 0)."""
    h = Harness(write_tree(tmp_path, TREE), corridor_map())
    before, after = lose(h, None)
    changed = np.flatnonzero(after != before)
    assert changed.size == 1
    assert after[changed[0]] == pytest.approx(0.2 * before[changed[0]])


def test_loss_next_to_the_person_changes_no_weight(tmp_path):
    """A loss with the tracked person within loss_person_px of the robot (the person hides it) leaves the map alone."""
    h = Harness(write_tree(tmp_path, TREE), corridor_map())
    before, after = lose(h, (60.0, 120.0))
    assert np.array_equal(after, before)


ARBITRATION = (
    '<Sequence><SetTargetPixel x="280" y="120"/>'
    '<ReactiveFallback><SonarReflex adapt="false"/><NavigateDNF/></ReactiveFallback></Sequence>'
)


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_turn_on_the_spot_continues_the_reflexs_turn(tmp_path, side):
    """After a pre-emption that turned the robot (odometry) by 0.3 rad to one side, an in-place turn goes that side."""
    h = Harness(write_tree(tmp_path, ARBITRATION), corridor_map())

    def step(sonar, theta):
        obs = dataclasses.replace(observation(h.t, sonar), odometry=Odometry(0.0, 0.0, theta))
        return h.tick(obs, estimate((150.0, 120.0), -math.pi / 2, t=h.t))  # facing west, goal east

    for _ in range(10):
        step((1.0, 1.0), 0.0)
    step((0.05, 0.05), 0.0)  # the reflex fires and pre-empts the navigation
    step((0.05, 0.05), 0.3 * side)
    cmds = [step((1.0, 1.0), 0.3 * side) for _ in range(30)]
    turning = [c.theta for c in cmds if c.x == 0.0 and c.theta != 0.0]
    assert turning and all(math.copysign(1.0, t) == side for t in turning)


def _turns_with_goal_behind(tmp_path, hold: str) -> list[float]:
    """In-place turn commands with the goal straight behind and the heading estimate jittering across it."""
    tree = f'<Sequence><SetTargetPixel x="280" y="120"/><NavigateDNF hold_turn_side="{hold}"/></Sequence>'
    h = Harness(write_tree(tmp_path, tree), corridor_map())
    cmds = []
    for k in range(60):
        heading = -math.pi / 2 + (0.15 if k % 2 else -0.15)  # facing west, goal east: error near +-pi
        cmds.append(h.tick(observation(h.t), estimate((150.0, 120.0), heading, t=h.t)))
    return [c.theta for c in cmds if c.x == 0.0 and c.theta != 0.0]


def test_turn_on_the_spot_keeps_its_side_with_the_goal_behind(tmp_path):
    """hold_turn_side: with the heading error jittering across pi, every in-place turn command has one sign."""
    turning = _turns_with_goal_behind(tmp_path, "true")
    assert turning and len({math.copysign(1.0, t) for t in turning}) == 1


def test_without_hold_the_turn_side_follows_the_jitter(tmp_path):
    """hold_turn_side false: Eq. 26's side flips with a heading error jittering across pi."""
    turning = _turns_with_goal_behind(tmp_path, "false")
    assert len({math.copysign(1.0, t) for t in turning}) == 2


def _leaf_after_turning_near_a_wall(tmp_path, spare: str) -> str:
    """The acting leaf when readings of 0.23 (0.415 m: gamma > G > 0.8 gamma) arrive during an on-the-spot turn."""
    tree = ('<Sequence><SetTargetPixel x="280" y="120"/><ReactiveFallback>'
            f'<SonarReflex adapt="false" spare_turns="{spare}"/><NavigateDNF/></ReactiveFallback></Sequence>')
    h = Harness(write_tree(tmp_path, tree), corridor_map())

    def step(sonar):
        h.tick(observation(h.t, sonar), estimate((150.0, 120.0), -math.pi / 2, t=h.t))  # facing west, goal east
        return h.io.active_leaf

    for _ in range(20):
        step((1.0, 1.0))
    return step((0.23, 0.23))


def test_reflex_spares_an_on_the_spot_turn(tmp_path):
    """spare_turns true: a reading that fires the reflex but is not close enough to back off leaves the turn to NavigateDNF."""
    assert _leaf_after_turning_near_a_wall(tmp_path, "true") == "NavigateDNF"


def test_without_spare_turns_the_reflex_takes_over_the_turn(tmp_path):
    """spare_turns false: the same reading makes the reflex pre-empt the on-the-spot turn."""
    assert _leaf_after_turning_near_a_wall(tmp_path, "false") == "SonarReflex"

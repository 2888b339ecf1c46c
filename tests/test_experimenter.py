"""Tests of the experimenter's ground-truth actions (the leading person's pace and waits), nao_bt/experiment/experimenter.py."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from nao_bt.errors import ConfigError
from nao_bt.experiment.config import ProtocolConfig
from nao_bt.experiment.experimenter import leading_config, open_spot, waiting_person
from nao_bt.experiment.protocol import Protocol
from nao_bt.sim.occupancy import OccupancyGrid, RectFootprint
from nao_bt.sim.person import PersonConfig


def test_leading_pace_replaces_only_speed_and_pauses():
    """The leading person's walking parameters are the config's follow_* values; the rest stays."""
    cfg = ProtocolConfig(follow_speed_min=0.1, follow_speed_max=0.15, follow_pause_probability=0.9,
                         follow_pause_min=1.0, follow_pause_max=4.0)
    base = PersonConfig()
    lead = leading_config(base, cfg)
    assert (lead.speed_min, lead.speed_max, lead.pause_probability, lead.pause_min, lead.pause_max) == (
        0.1, 0.15, 0.9, 1.0, 4.0)
    assert lead.accel == base.accel and lead.height == base.height


class FakeWorld:
    """Ground truth with a movable robot and a record of set_person_walking calls."""

    def __init__(self) -> None:
        self.robot = (0.0, 0.0)
        self.calls: list[bool] = []

    def ground_truth(self):
        return type("GT", (), {"robot_x": self.robot[0], "robot_y": self.robot[1], "person_x": 2.0,
                               "person_y": 0.0})()

    def set_person_walking(self, walking: bool, at=None) -> None:
        self.calls.append(walking)


def test_leading_person_waits_for_a_robot_left_behind_and_walks_on_when_it_comes():
    """The person stops once the robot is over follow_wait_m away and walks again within follow_resume_m."""
    world = FakeWorld()
    waits = [0]
    tick = waiting_person(world, ProtocolConfig(follow_wait_m=1.5, follow_resume_m=1.0), waits)
    tick(None)  # robot 2 m behind: wait
    tick(None)  # still waiting: no second call
    world.robot = (1.2, 0.0)  # 0.8 m: walk on
    tick(None)
    assert world.calls == [False, True] and waits == [1]


def _walled_session() -> SimpleNamespace:
    """A stand-in session in a 6 x 3 m room split by a wall at x = 1.5 m into a big part and a 1.45 m pocket."""
    grid = OccupancyGrid((6.0, 3.0), [RectFootprint(1.5, 0.0, 0.1, 3.0, 0.0)])
    return SimpleNamespace(world=SimpleNamespace(occupancy=lambda kind: grid), rng=np.random.default_rng(3))


def test_open_spot_draws_starts_far_from_and_connected_to_the_point() -> None:
    """Every start open_spot draws lies at least the start distance from the point, with clearance, on its side."""
    s = _walled_session()
    starts = [open_spot(s, 0.45, 1.5, away_from=np.array([-1.5, 0.0])) for _ in range(50)]
    xy = np.array(starts)
    assert np.all(np.hypot(xy[:, 0] + 1.5, xy[:, 1]) >= 1.5) and np.all(xy[:, 0] < 1.45 - 0.45 + 0.05)


def test_open_spot_is_none_where_no_start_can_be_far_enough() -> None:
    """In a pocket too small for a start 1.5 m from the point, open_spot gives None instead of a spot too close."""
    assert open_spot(_walled_session(), 0.45, 1.5, away_from=np.array([2.3, 0.0])) is None


def _protocol_stand_in(room: tuple[float, float]) -> SimpleNamespace:
    """What Protocol._person_and_start reads, in an empty room of the given size [m]."""
    grid = OccupancyGrid(room)
    world = SimpleNamespace(occupancy=lambda kind: grid, t=0.0, config=SimpleNamespace(path="room.yaml"))
    session = SimpleNamespace(world=world, rng=np.random.default_rng(1), log=SimpleNamespace(events=[]))
    return SimpleNamespace(session=session, config=ProtocolConfig())


def test_a_cramped_room_lowers_the_clearances_until_the_start_is_far_enough() -> None:
    """In a 2.2 x 1.2 m room the pair comes from a lower clearance step, still min_start_distance apart."""
    p = _protocol_stand_in((2.2, 1.2))
    person, start = Protocol._person_and_start(p)
    (ev,) = p.session.log.events
    assert np.hypot(*(person - start)) >= p.config.min_start_distance and ev["level"] >= 1


def test_a_room_without_two_spots_far_enough_apart_is_a_config_error() -> None:
    """In a 1.2 x 1.2 m room no start lies 1.5 m from any person spot: a ConfigError naming the world file."""
    with pytest.raises(ConfigError, match="room.yaml"):
        Protocol._person_and_start(_protocol_stand_in((1.2, 1.2)))

"""Tests for nao_bt.sim.sonar: ray patterns, ranges, noise, dropouts and what the cones can see."""

from __future__ import annotations

import math
from typing import Callable

import numpy as np
import pybullet as p
import pytest

from nao_bt.errors import ConfigError
from nao_bt.sim.occupancy import OccupancyConfig, OccupancyGrid
from nao_bt.sim.mannequin import Person
from nao_bt.sim.person import PersonConfig
from nao_bt.sim.sonar import Sonars, SonarConfig, ray_directions

#: Sonar frames of a stand-in robot at the origin facing +x: 0.4 m up, 4 cm either side, 20 deg outwards.
LEFT = ((0.0, 0.04, 0.4), math.radians(20.0))
RIGHT = ((0.0, -0.04, 0.4), math.radians(-20.0))


def _provider(pos: tuple[float, float, float], yaw: float, pitch: float = 0.0) -> Callable:
    quat = np.array(p.getQuaternionFromEuler([0.0, pitch, yaw]))
    position = np.array(pos, dtype=float)
    return lambda: (position, quat)


def _box(cid: int, centre: tuple[float, float, float], half: tuple[float, float, float]) -> int:
    col = p.createCollisionShape(p.GEOM_BOX, halfExtents=list(half), physicsClientId=cid)
    return p.createMultiBody(0, col, -1, list(centre), physicsClientId=cid)


@pytest.fixture()
def client():
    cid = p.connect(p.DIRECT)
    floor = p.createMultiBody(0, p.createCollisionShape(p.GEOM_PLANE, physicsClientId=cid), physicsClientId=cid)
    yield cid, floor
    p.disconnect(cid)


def _sonars(cid: int, floor: int, config: SonarConfig | None = None, seed: int = 0, **kw) -> Sonars:
    return Sonars(cid, _provider(*LEFT, **kw), _provider(*RIGHT, **kw), config or SonarConfig(),
                  np.random.default_rng(seed), ignore_bodies=[floor])


def test_facing_a_wall_at_half_a_metre_reads_half_a_metre(client) -> None:
    """A sonar pointing straight at a wall 0.5 m away reads 0.5 m +- 3 cm."""
    cid, floor = client
    _box(cid, (0.55, 0.0, 0.5), (0.05, 2.0, 0.5))  # wall face at x = 0.5
    s = Sonars(cid, _provider((0.0, 0.04, 0.4), 0.0), _provider((0.0, -0.04, 0.4), 0.0), SonarConfig(),
               np.random.default_rng(1), ignore_bodies=floor)
    for _ in range(20):
        assert s.read() == pytest.approx([0.5, 0.5], abs=0.03)


def test_nothing_in_range_reads_the_maximum(client) -> None:
    """With only the (ignored) floor around, both sonars report exactly 2.55 m."""
    cid, floor = client
    assert _sonars(cid, floor, pitch=math.radians(10.0)).read().tolist() == [2.55, 2.55]


def test_wall_on_the_left_lowers_only_the_left_reading(client) -> None:
    """A wall 0.5 m to the left is seen by the left cone while the right one still reads its maximum."""
    cid, floor = client
    _box(cid, (1.0, 0.55, 0.5), (1.0, 0.05, 0.5))  # face at y = 0.5, from x = 0 to 2
    metres = _sonars(cid, floor).read()
    assert metres[0] < 1.0
    assert metres[1] == 2.55


def test_closer_than_the_minimum_reads_the_minimum(client) -> None:
    """An obstacle 10 cm in front reads the sensor's minimum of 0.25 m."""
    cid, floor = client
    _box(cid, (0.15, 0.0, 0.5), (0.05, 2.0, 0.5))
    assert _sonars(cid, floor).read().tolist() == [0.25, 0.25]


def test_floor_is_no_echo_only_when_ignored(client) -> None:
    """Cones tilted 20 deg down see the floor within range unless the floor body is ignored."""
    cid, floor = client
    down = math.radians(20.0)
    seen = Sonars(cid, _provider(*LEFT, pitch=down), _provider(*RIGHT, pitch=down), SonarConfig(noise_std=0.0),
                  np.random.default_rng(0))
    assert np.all(seen.read() < 1.0)
    ignored = _sonars(cid, floor, SonarConfig(noise_std=0.0), pitch=down)
    assert ignored.read().tolist() == [2.55, 2.55]


def test_ignored_body_is_seen_through(client) -> None:
    """A board of an ignored body in front hides nothing: the wall behind it is read."""
    cid, floor = client
    board = _box(cid, (0.3, 0.0, 0.4), (0.01, 0.5, 0.3))
    _box(cid, (1.05, 0.0, 0.5), (0.05, 2.0, 0.5))
    cfg = SonarConfig(noise_std=0.0)
    s = Sonars(cid, _provider((0.0, 0.0, 0.4), 0.0), _provider((0.0, 0.0, 0.4), 0.0), cfg,
               np.random.default_rng(0), ignore_bodies=[floor, board])
    assert s.read() == pytest.approx([1.0, 1.0], abs=1e-3)
    blocked = Sonars(cid, _provider((0.0, 0.0, 0.4), 0.0), _provider((0.0, 0.0, 0.4), 0.0), cfg,
                     np.random.default_rng(0), ignore_bodies=[floor])
    assert blocked.read() == pytest.approx([0.29, 0.29], abs=1e-3)


def test_cone_sees_an_obstacle_off_axis(client) -> None:
    """A post 25 deg off the beam axis is seen by a 60 deg cone but not by a 30 deg one."""
    cid, floor = client
    ang = math.radians(25.0)
    _box(cid, (0.8 * math.cos(ang), 0.8 * math.sin(ang), 0.4), (0.02, 0.02, 0.5))
    wide = Sonars(cid, _provider((0, 0, 0.4), 0.0), _provider((0, 0, 0.4), 0.0), SonarConfig(noise_std=0.0),
                  np.random.default_rng(0), floor)
    narrow = Sonars(cid, _provider((0, 0, 0.4), 0.0), _provider((0, 0, 0.4), 0.0),
                    SonarConfig(cone_deg=30.0, noise_std=0.0), np.random.default_rng(0), floor)
    assert 0.74 < wide.read()[0] < 0.86  # the post spans 0.78-0.82 m; 19 rays sample it coarsely
    assert narrow.read()[0] == 2.55


def test_sonar_sees_the_person(client) -> None:
    """The walking person's legs 0.7 m in front of the sonars give an echo near 0.7 m."""
    cid, floor = client
    grid = OccupancyGrid((4.0, 4.0), config=OccupancyConfig(0.05, 0.09))
    Person(cid, grid, PersonConfig(), np.random.default_rng(0), start_xy=np.array([0.7, 0.0]))
    metres = _sonars(cid, floor, SonarConfig(noise_std=0.0)).read()
    assert metres.min() == pytest.approx(0.7 - 0.065, abs=0.08)


def test_noise_has_the_configured_spread(client) -> None:
    """Readings of a wall scatter with about the configured standard deviation around the true distance."""
    cid, floor = client
    _box(cid, (1.05, 0.0, 0.5), (0.05, 2.0, 0.5))
    s = Sonars(cid, _provider((0, 0, 0.4), 0.0), _provider((0, 0, 0.4), 0.0), SonarConfig(noise_std=0.05),
               np.random.default_rng(3), floor)
    reads = np.array([s.read() for _ in range(300)])
    assert reads.mean() == pytest.approx(1.0, abs=0.01)
    assert reads.std() == pytest.approx(0.05, rel=0.2)


def test_dropout_reports_the_maximum(client) -> None:
    """With dropout probability 1 every echo is lost and the reading is the maximum."""
    cid, floor = client
    _box(cid, (0.55, 0.0, 0.5), (0.05, 2.0, 0.5))
    metres = _sonars(cid, floor, SonarConfig(dropout_prob=1.0)).read()
    assert metres.tolist() == [2.55, 2.55]


def test_same_seed_same_readings(client) -> None:
    """Two sonar sets with the same seed give identical noisy readings."""
    cid, floor = client
    _box(cid, (0.75, 0.0, 0.5), (0.05, 2.0, 0.5))
    a = [_sonars(cid, floor, seed=5).read() for _ in range(1)]
    b = [_sonars(cid, floor, seed=5).read() for _ in range(1)]
    assert np.array_equal(a, b)


@pytest.mark.parametrize("pattern", ["cone", "fan"])
def test_ray_directions_fill_the_cone(pattern: str) -> None:
    """Rays are unit vectors, one is on the axis, and the widest lies at half the opening angle."""
    d = ray_directions(SonarConfig(pattern=pattern, rays=19))
    assert d.shape == (19, 3)
    assert np.allclose(np.linalg.norm(d, axis=1), 1.0)
    off = np.degrees(np.arccos(np.clip(d[:, 0], -1, 1)))
    assert off.min() == pytest.approx(0.0, abs=1e-9)
    assert off.max() == pytest.approx(30.0, abs=1e-6)
    if pattern == "fan":
        assert np.allclose(d[:, 2], 0.0)
    else:
        assert np.ptp(d[:, 2]) > 0.5


def test_bad_sonar_config_is_rejected() -> None:
    """A minimum range above the maximum raises ConfigError naming the fields."""
    with pytest.raises(ConfigError, match="sonar.range_min"):
        SonarConfig(range_min=3.0)


class _StandInRobot:
    """A torso box with an 'arm' link in front of the chest, exposing body_id and link_pose like sim/nao.py's Nao."""

    def __init__(self, cid: int) -> None:
        torso = p.createCollisionShape(p.GEOM_BOX, halfExtents=[0.05, 0.1, 0.1], physicsClientId=cid)
        arm = p.createCollisionShape(p.GEOM_BOX, halfExtents=[0.01, 0.15, 0.1], physicsClientId=cid)
        self.body_id = p.createMultiBody(0, torso, -1, [0.0, 0.0, 0.4], linkMasses=[0.0],
                                         linkCollisionShapeIndices=[arm], linkVisualShapeIndices=[-1],
                                         linkPositions=[[0.15, 0.0, 0.0]], linkOrientations=[[0, 0, 0, 1]],
                                         linkInertialFramePositions=[[0, 0, 0]],
                                         linkInertialFrameOrientations=[[0, 0, 0, 1]], linkParentIndices=[0],
                                         linkJointTypes=[p.JOINT_FIXED], linkJointAxis=[[0, 0, 1]],
                                         physicsClientId=cid)
        self._frames = {"US3": _provider((0.04, 0.04, 0.4), 0.0), "US1": _provider((0.04, -0.04, 0.4), 0.0)}

    def link_pose(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        return self._frames[name]()


def test_sonars_on_a_robot_see_through_its_own_body(client) -> None:
    """Sonars.from_nao ignores the robot's own arm in front of the chest and reads the wall beyond it."""
    cid, floor = client
    robot = _StandInRobot(cid)
    _box(cid, (1.09, 0.0, 0.5), (0.05, 2.0, 0.5))  # wall face at x = 1.04, 1.0 m from the sonars
    s = Sonars.from_nao(cid, robot, SonarConfig(noise_std=0.0), np.random.default_rng(0), ignore_bodies=[floor])
    assert s.read() == pytest.approx([1.0, 1.0], abs=1e-3)


def test_seeing_through_an_ignored_body_into_nothing_is_no_echo(client) -> None:
    """A ray that passes an ignored board and then hits nothing reads exactly the maximum, with no noise added."""
    cid, floor = client
    readings = []
    for x in np.linspace(0.15, 1.9, 15):
        board = _box(cid, (float(x), 0.0, 0.4), (0.01, 1.5, 0.3))
        s = Sonars(cid, _provider(*LEFT), _provider(*RIGHT), SonarConfig(noise_std=0.05, dropout_prob=0.0),
                   np.random.default_rng(0), ignore_bodies=[floor, board])
        readings.append(s.read().tolist())
        p.removeBody(board, physicsClientId=cid)
    assert readings == [[2.55, 2.55]] * 15

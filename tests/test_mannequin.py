"""Tests for nao_bt.sim.mannequin: the person's pybullet body, its look and how it follows its walker."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pybullet as p
import pytest

from nao_bt.sim.mannequin import Person, build_mannequin
from nao_bt.sim.occupancy import PERSON_CLEARANCE, OccupancyConfig, OccupancyGrid
from nao_bt.sim.person import PersonConfig


@pytest.fixture()
def client():
    cid = p.connect(p.DIRECT)
    p.setGravity(0, 0, -9.81, physicsClientId=cid)
    yield cid
    p.disconnect(cid)


def _plane(cid: int) -> int:
    return p.createMultiBody(0, p.createCollisionShape(p.GEOM_PLANE, physicsClientId=cid), physicsClientId=cid)


def test_mannequin_follows_the_walker_and_has_no_mass(client: int, home_grid: OccupancyGrid) -> None:
    """The body has mass 0 and its base sits at the walker's pose after every step."""
    person = Person(client, home_grid, PersonConfig(), np.random.default_rng(0))
    for _ in range(20):
        person.step(0.1)
    pos, quat = p.getBasePositionAndOrientation(person.body_id, physicsClientId=client)
    x, y, yaw = person.pose()
    assert pos[:2] == pytest.approx((x, y), abs=1e-9)
    assert p.getEulerFromQuaternion(quat)[2] == pytest.approx(yaw, abs=1e-6)
    masses = [p.getDynamicsInfo(person.body_id, j, physicsClientId=client)[0] for j in range(-1, 7)]
    assert masses == [0.0] * 8


def test_mannequin_is_about_1_7_m_tall_with_wide_shoulders(client: int, home_grid: OccupancyGrid) -> None:
    """The mannequin's bounding box is 1.6-1.8 m high and at least 0.45 m across the shoulders."""
    person = Person(client, home_grid, PersonConfig(), np.random.default_rng(0), np.array([1.0, 0.0]))
    lo = np.full(3, np.inf)
    hi = np.full(3, -np.inf)
    for j in range(-1, p.getNumJoints(person.body_id, physicsClientId=client)):
        a, b = p.getAABB(person.body_id, j, physicsClientId=client)
        lo, hi = np.minimum(lo, a), np.maximum(hi, b)
    assert 1.6 <= hi[2] - lo[2] <= 1.8
    assert max(hi[0] - lo[0], hi[1] - lo[1]) >= 0.45


def test_rays_see_the_person(client: int, home_grid: OccupancyGrid) -> None:
    """A ray at leg height and one at torso height both hit the mannequin (the sonar can see it)."""
    person = Person(client, home_grid, PersonConfig(), np.random.default_rng(0), np.array([1.0, 0.0]))
    x, y, _ = person.pose()
    for z in (0.4, 1.2):
        hit = p.rayTest([x - 1.5, y - 0.1, z], [x + 1.5, y - 0.1, z], physicsClientId=client)[0]
        assert hit[0] == person.body_id


def test_person_walks_through_furniture_without_moving_it(client: int, tmp_path: Path) -> None:
    """A replayed walk straight through a loose 2 kg box leaves the box where it was."""
    _plane(client)
    col = p.createCollisionShape(p.GEOM_BOX, halfExtents=[0.2, 0.2, 0.2], physicsClientId=client)
    box = p.createMultiBody(2.0, col, -1, [0.0, 0.0, 0.2], physicsClientId=client)
    for _ in range(120):
        p.stepSimulation(physicsClientId=client)
    before = np.array(p.getBasePositionAndOrientation(box, physicsClientId=client)[0])
    csv_path = tmp_path / "walk.csv"
    csv_path.write_text("t,x,y\n0,-1.5,0\n3,1.5,0\n", encoding="utf-8")
    grid = OccupancyGrid((4.0, 4.0), config=OccupancyConfig(0.05, PERSON_CLEARANCE))
    person = Person(client, grid, PersonConfig(trajectory_csv=str(csv_path)), np.random.default_rng(0))
    for _ in range(int(3.5 * 240)):
        person.step(1.0 / 240.0)
        p.stepSimulation(physicsClientId=client)
    after = np.array(p.getBasePositionAndOrientation(box, physicsClientId=client)[0])
    assert person.pose()[0] == pytest.approx(1.5)
    assert np.linalg.norm(after - before) < 1e-3


def test_hidden_person_is_under_the_floor(client: int, home_grid: OccupancyGrid) -> None:
    """set_hidden(True) moves the mannequin below the floor and set_hidden(False) brings it back."""
    person = Person(client, home_grid, PersonConfig(), np.random.default_rng(0))
    person.set_hidden(True)
    assert p.getBasePositionAndOrientation(person.body_id, physicsClientId=client)[0][2] < -1.0
    person.set_hidden(False)
    assert p.getBasePositionAndOrientation(person.body_id, physicsClientId=client)[0][2] == pytest.approx(0.0)


def test_hair_colour_paints_the_head(client: int) -> None:
    """With hair_color the head link has that colour; without it the head has the skin colour."""
    hair = (0.1, 0.08, 0.06)
    for cfg, want in ((PersonConfig(hair_color=hair), hair), (PersonConfig(), PersonConfig().skin_color)):
        body = build_mannequin(client, cfg)
        head = [v for v in p.getVisualShapeData(body, physicsClientId=client) if v[1] == 6]
        assert head and np.allclose(head[0][7][:3], want)

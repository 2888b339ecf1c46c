"""Tests for the Nao's rigid physics proxy and its kinematic model: mass, shapes, invisibility, lazy posing, renders."""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pybullet as p
import pytest

from nao_bt.paths import WORLDS_DIR
from nao_bt.sim.cameras import grab, rotation_matrix
from nao_bt.sim.loader import load_world
from nao_bt.sim.world import World
from nao_bt.types import Command


@pytest.fixture
def world() -> Iterator[World]:
    w = World(load_world(WORLDS_DIR / "home.yaml"), seed=0)
    yield w
    w.close()


def test_proxy_has_the_robots_mass_and_the_torso_shapes(world: World) -> None:
    """The proxy weighs what all links of the URDF weigh and its box is the articulated torso's box."""
    kin = world.nao.kinematics
    links = sum(p.getDynamicsInfo(kin.body, k, physicsClientId=kin.client)[0]
                for k in range(-1, p.getNumJoints(kin.body, physicsClientId=kin.client)))
    assert p.getDynamicsInfo(world.nao.body_id, -1, physicsClientId=world.client)[0] == pytest.approx(links, rel=1e-9)
    assert p.getNumJoints(world.nao.body_id, physicsClientId=world.client) == 0
    proxy = np.array(p.getAABB(world.nao.body_id, -1, physicsClientId=world.client))
    torso = world.nao.link_aabbs()[0]
    np.testing.assert_allclose(proxy, torso, atol=0.002)  # the two differ by PyBullet's collision margin


def test_proxy_is_invisible_to_the_cameras(world: World) -> None:
    """A render of the world's client from above the robot draws no pixel of the proxy."""
    x, y, _ = world.nao.pose()
    view = p.computeViewMatrix([x, y, 2.0], [x, y, 0.0], [0.0, 1.0, 0.0])
    proj = p.computeProjectionMatrixFOV(30.0, 1.0, 0.1, 5.0)
    _, _, ids = grab(world.client, view, proj, 64, 64)
    assert not np.any(ids == world.nao.body_id)
    world.nao.sync_kinematics()
    _, _, ids = grab(world.nao.kinematics.client, view, proj, 64, 64)
    assert np.any(ids >= 0)  # the kinematic model, seen from the same place, is drawn


def test_kinematic_model_is_posed_only_when_read(world: World) -> None:
    """Ticks that read no link leave the kinematic model where it was; a read poses it at the proxy's torso frame."""
    kin = world.nao.kinematics
    world.set_camera_enabled("ceiling", False)
    world.read_sonars = lambda: np.zeros(2)  # the only per-tick link reader besides the cameras
    before = p.getBasePositionAndOrientation(kin.body, physicsClientId=kin.client)
    for _ in range(3):
        world.tick(Command(x=1.0))
    assert p.getBasePositionAndOrientation(kin.body, physicsClientId=kin.client) == before
    x, y, yaw = world.nao.pose()
    pos, _ = world.nao.link_pose("CameraTop")
    torso, _ = kin.link_pose(-1)
    np.testing.assert_allclose(torso, (x, y, world.nao.height), atol=1e-6)
    assert (pos[:2] - torso[:2]) @ np.array([math.cos(yaw), math.sin(yaw)]) == pytest.approx(0.05871, abs=2e-3)


def test_overlapping_robot_and_person_are_merged_by_depth(world: World) -> None:
    """With the person beside the robot their window is one, and the frame matches a full render (both drawn)."""
    x, y, _ = world.nao.pose()
    world.set_person_walking(False, at=(x, y + 0.45))
    obs = world.tick(Command(x=1.0))
    layers = world._ceiling_layers
    shared = [owners for _, owners in layers._windows() if len(owners) > 1]
    assert shared and {world.nao.body_id, world.person.body_id} <= {b for b, _ in shared[0]}
    full = world.ceiling.render()
    assert np.any(obs.ceiling_image != full, axis=2).mean() < 0.002
    empty = world.render_empty_ceiling()
    robot = world.ceiling.floor_to_pixel(np.array([world.nao.pose()[:2]]), z=0.5)[0].astype(int)
    patch = (slice(robot[1] - 2, robot[1] + 3), slice(robot[0] - 2, robot[0] + 3))
    assert np.any(obs.ceiling_image[patch] != empty[patch])  # the robot is in the frame


def test_head_camera_never_sees_the_robots_own_body(world: World) -> None:
    """Head frames walking, turning and carrying are the same with the articulated robot drawn in as without it."""
    nao, hc = world.nao, world.head
    bx, by, _ = world.object_position("bottle")
    seen = []
    for k, cmd in enumerate([Command(x=1.0)] * 4 + [Command(theta=1.0, y=1.0)] * 4 + [Command(grasp="bottle")]
                            + [Command(x=1.0, theta=-1.0)] * 4):
        if k == 8:
            world.teleport_robot(bx, by - 0.3, math.pi / 2)
        world.tick(cmd)
        pos, quat = nao.link_pose("CameraTop")
        eye, rot = np.asarray(pos), rotation_matrix(quat)
        view = p.computeViewMatrix(eye.tolist(), (eye + rot[:, 0]).tolist(), rot[:, 2].tolist())
        room = grab(world.client, view, hc._proj, 160, 120)
        body = grab(nao.kinematics.client, view, hc._proj, 160, 120)
        seen.append(int(np.sum((body[2] >= 0) & ((room[2] < 0) | (body[1] < room[1])))))
    assert world.holding == "bottle"
    assert seen == [0] * len(seen)

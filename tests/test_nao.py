"""Tests for nao_bt.sim.nao: speeds, blocking by static furniture, no lurch, odometry, determinism, grasp."""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import replace

import numpy as np
import pybullet as p
import pytest

from nao_bt.errors import ConfigError
from nao_bt.paths import NAO_URDF
from nao_bt.sim.config import RatesConfig
from nao_bt.sim.nao import Nao, WalkConfig
from nao_bt.types import Command, Odometry

#: Physics rates the walk engine is checked at: the worlds' default and PyBullet's default, [Hz].
RATES = (RatesConfig.physics_hz, 240.0)
QUIET = WalkConfig(heading_drift=0.0, speed_noise=0.0)


class Scene:
    """A DIRECT client with gravity, a floor plane and helpers to add static boxes and a Nao (rate in Hz)."""

    def __init__(self, rate: float = RatesConfig.physics_hz) -> None:
        self.dt = 1.0 / rate  # [s]
        self.c = p.connect(p.DIRECT)
        p.setGravity(0, 0, -9.81, physicsClientId=self.c)
        p.setTimeStep(self.dt, physicsClientId=self.c)
        shape = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=self.c)
        self.floor = p.createMultiBody(0, shape, physicsClientId=self.c)

    def box(self, half: tuple[float, float, float], centre: tuple[float, float, float], mass: float = 0.0) -> int:
        """Add a box (static when mass is 0) and return its body id."""
        shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=self.c)
        return p.createMultiBody(mass, shape, -1, centre, physicsClientId=self.c)

    def nao(self, config: WalkConfig = WalkConfig(), seed: int = 0, x: float = 0.0, y: float = 0.0,
            yaw: float = 0.0) -> Nao:
        """Add a Nao with its own seeded generator."""
        return Nao(self.c, NAO_URDF, x, y, yaw, config, np.random.default_rng(seed), floor_id=self.floor)

    def run(self, nao: Nao, cmd: Command, seconds: float) -> np.ndarray:
        """Walk with cmd; return the ground-truth pose after each step, shape (n, 3)."""
        nao.move_toward(cmd)
        out = np.empty((int(round(seconds / self.dt)), 3))
        for i in range(len(out)):
            nao.step(self.dt)
            p.stepSimulation(physicsClientId=self.c)
            out[i] = nao.pose()
        return out

    def close(self) -> None:
        """Disconnect the client."""
        p.disconnect(self.c)


@pytest.fixture
def scene(request: pytest.FixtureRequest) -> Iterator[Scene]:
    """A fresh scene (at the worlds' default rate, or the rate the test is parametrized with), closed after the test."""
    s = Scene(getattr(request, "param", RatesConfig.physics_hz))
    yield s
    s.close()


@pytest.mark.parametrize("scene", RATES, indirect=True)
def test_full_forward_speed(scene: Scene) -> None:
    """x = 1 walks at 0.1 m/s +- 10 % in free space (default noise)."""
    nao = scene.nao()
    scene.run(nao, Command(1.0, 0.0, 0.0), 1.0)  # past the acceleration ramp
    poses = scene.run(nao, Command(1.0, 0.0, 0.0), 4.0)
    speed = np.hypot(*(poses[-1, :2] - poses[0, :2])) / (4.0 - scene.dt)
    assert speed == pytest.approx(0.1, rel=0.1)


def test_forward_is_along_the_heading(scene: Scene) -> None:
    """x = 1 moves the robot along its own heading (here yaw = 90 deg, i.e. world +Y)."""
    nao = scene.nao(QUIET, yaw=math.pi / 2)
    poses = scene.run(nao, Command(1.0, 0.0, 0.0), 2.0)
    assert poses[-1, 1] > 0.1
    assert abs(poses[-1, 0]) < 0.005


def test_backward_walk(scene: Scene) -> None:
    """x = -1 walks backwards at the full speed."""
    nao = scene.nao(QUIET)
    scene.run(nao, Command(-1.0, 0.0, 0.0), 1.0)
    poses = scene.run(nao, Command(-1.0, 0.0, 0.0), 2.0)
    assert (poses[-1, 0] - poses[0, 0]) / 2.0 == pytest.approx(-0.1, rel=0.05)


def test_lateral_speed(scene: Scene) -> None:
    """y = 1 sidesteps to the left at 0.05 m/s."""
    nao = scene.nao(QUIET)
    scene.run(nao, Command(0.0, 1.0, 0.0), 1.0)
    poses = scene.run(nao, Command(0.0, 1.0, 0.0), 2.0)
    assert (poses[-1, 1] - poses[0, 1]) / 2.0 == pytest.approx(0.05, rel=0.05)


@pytest.mark.parametrize("scene", RATES, indirect=True)
def test_turn_rate(scene: Scene) -> None:
    """theta = 1 turns counter-clockwise at 0.6 rad/s +- 10 % (default noise)."""
    nao = scene.nao()
    scene.run(nao, Command(0.0, 0.0, 1.0), 1.0)
    poses = scene.run(nao, Command(0.0, 0.0, 1.0), 3.0)
    turned = np.sum(np.diff(np.unwrap(poses[:, 2])))
    assert turned / (3.0 - scene.dt) == pytest.approx(0.6, rel=0.1)


def test_clockwise_turn(scene: Scene) -> None:
    """theta = -1 turns clockwise and stays on the spot."""
    nao = scene.nao(QUIET)
    poses = scene.run(nao, Command(0.0, 0.0, -1.0), 2.0)
    assert np.unwrap(poses[:, 2])[-1] < -0.9
    assert np.hypot(*poses[-1, :2]) < 0.005


def test_command_is_clipped(scene: Scene) -> None:
    """Components beyond [-1, 1] are clipped: x = 5 walks no faster than x = 1."""
    nao = scene.nao(QUIET)
    scene.run(nao, Command(5.0, 0.0, 0.0), 1.0)
    poses = scene.run(nao, Command(5.0, 0.0, 0.0), 2.0)
    assert (poses[-1, 0] - poses[0, 0]) / 2.0 == pytest.approx(0.1, rel=0.05)


@pytest.mark.parametrize("scene", RATES, indirect=True)
def test_stops_at_a_wall(scene: Scene) -> None:
    """Driven at a static wall the robot stops at it (its front, 0.11 m ahead of the torso, touches the wall)."""
    face = 0.5
    wall = scene.box((0.1, 1.0, 0.5), (face + 0.1, 0.0, 0.5))
    nao = scene.nao(QUIET)
    poses = scene.run(nao, Command(1.0, 0.0, 0.0), 8.0)
    assert poses[:, 0].max() < face - 0.10
    assert poses[-1, 0] > face - 0.13
    assert np.ptp(poses[-round(1.0 / scene.dt):, 0]) < 0.002  # at rest against the wall (the last second)
    pos, _ = p.getBasePositionAndOrientation(wall, physicsClientId=scene.c)
    np.testing.assert_allclose(pos, (face + 0.1, 0.0, 0.5))


@pytest.mark.parametrize("scene", RATES, indirect=True)
def test_does_not_push_heavy_furniture(scene: Scene) -> None:
    """A 30 kg movable box on the floor is not pushed by the walking robot."""
    box = scene.box((0.2, 0.4, 0.3), (0.5, 0.0, 0.3), mass=30.0)
    nao = scene.nao(QUIET)
    scene.run(nao, Command(1.0, 0.0, 0.0), 6.0)
    pos, _ = p.getBasePositionAndOrientation(box, physicsClientId=scene.c)
    assert np.hypot(pos[0] - 0.5, pos[1]) < 0.005


@pytest.mark.parametrize("scene", RATES, indirect=True)
def test_does_not_fit_through_a_25_cm_gap(scene: Scene) -> None:
    """Driven at a 25 cm gap between two static boxes the robot stays in front of it."""
    gap = 0.25
    for s in (1.0, -1.0):
        scene.box((0.3, 0.3, 0.25), (1.0, s * (gap / 2 + 0.3), 0.25))
    nao = scene.nao(QUIET)
    poses = scene.run(nao, Command(1.0, 0.0, 0.0), 10.0)
    assert poses[:, 0].max() < 0.7 - 0.05


@pytest.mark.parametrize("scene", RATES, indirect=True)
def test_passes_a_40_cm_gap(scene: Scene) -> None:
    """The same layout with a 40 cm gap lets the robot through (the 25 cm block is about width)."""
    gap = 0.40
    for s in (1.0, -1.0):
        scene.box((0.3, 0.3, 0.25), (1.0, s * (gap / 2 + 0.3), 0.25))
    nao = scene.nao(QUIET)
    poses = scene.run(nao, Command(1.0, 0.0, 0.0), 16.0)
    assert poses[-1, 0] > 1.4


@pytest.mark.parametrize("scene", RATES, indirect=True)
def test_no_lurch_after_release(scene: Scene) -> None:
    """Blocked by a wall for 4 s and then released, the robot goes on at its normal speed, no faster."""
    wall = scene.box((0.1, 1.0, 0.5), (0.4, 0.0, 0.5))
    nao = scene.nao(QUIET)
    scene.run(nao, Command(1.0, 0.0, 0.0), 4.0)
    p.resetBasePositionAndOrientation(wall, (10.0, 0.0, 0.5), (0, 0, 0, 1), physicsClientId=scene.c)
    poses = scene.run(nao, Command(1.0, 0.0, 0.0), 2.0)
    step_speed = np.hypot(*np.diff(poses[:, :2], axis=0).T) / scene.dt
    assert step_speed.max() < 0.1 * 1.2
    assert step_speed[-round(0.25 / scene.dt):].mean() == pytest.approx(0.1, rel=0.05)


def test_odometry_tracks_but_drifts(scene: Scene) -> None:
    """Odometry follows an L-shaped walk to within 15 % of the distance, but not exactly."""
    nao = scene.nao(seed=3)
    a = scene.run(nao, Command(1.0, 0.0, 0.0), 5.0)
    scene.run(nao, Command(0.0, 0.0, 1.0), 2.6)
    b = scene.run(nao, Command(1.0, 0.0, 0.0), 5.0)
    true = np.array(b[-1])
    odo = nao.odometry()
    err = math.hypot(odo.x - true[0], odo.y - true[1])
    walked = np.hypot(*np.diff(np.vstack([a, b])[:, :2], axis=0).T).sum()
    assert err < 0.15 * walked
    assert err > 1e-4
    assert odo.theta == pytest.approx(true[2], abs=0.15)


def test_odometry_is_in_the_start_frame(scene: Scene) -> None:
    """Starting at yaw 90 deg and walking forward, odometry counts +x (forward), not world +Y."""
    nao = scene.nao(seed=1, x=0.3, y=-0.2, yaw=math.pi / 2)
    scene.run(nao, Command(1.0, 0.0, 0.0), 3.0)
    odo = nao.odometry()
    assert odo.x > 0.2
    assert abs(odo.y) < 0.05


def test_same_seed_same_trajectory() -> None:
    """Two scenes with the same seed give the same trajectory; another seed gives another."""
    runs = []
    for seed in (7, 7, 8):
        s = Scene()
        nao = s.nao(seed=seed)
        poses = np.vstack([s.run(nao, Command(1.0, 0.0, 0.3), 2.0), s.run(nao, Command(0.2, -0.5, -1.0), 1.0)])
        runs.append((poses, nao.odometry()))
        s.close()
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    assert runs[0][1] == runs[1][1]
    assert np.abs(runs[0][0] - runs[2][0]).max() > 1e-4


def test_random_commands_stay_finite_and_upright(scene: Scene) -> None:
    """Ten seconds of random commands near a wall give no NaN, a constant height and an upright torso."""
    scene.box((0.1, 1.0, 0.5), (0.5, 0.0, 0.5))
    nao = scene.nao(seed=2)
    rng = np.random.default_rng(5)
    for _ in range(20):
        scene.run(nao, Command(*rng.uniform(-1.5, 1.5, 3)), 0.5)
        pos, q = p.getBasePositionAndOrientation(nao.body_id, physicsClientId=scene.c)
        roll, pitch, _ = p.getEulerFromQuaternion(q)
        assert np.all(np.isfinite(pos)) and np.all(np.isfinite(list(nao.joint_positions().values())))
        assert abs(roll) < 0.02 and abs(pitch) < 0.02
        assert nao.link_pose("torso")[0][2] == pytest.approx(nao.height, abs=0.005)
    odo = nao.odometry()
    assert all(math.isfinite(v) for v in (odo.x, odo.y, odo.theta))


def test_nan_command_stands_still(scene: Scene) -> None:
    """A command with NaN components is treated as zero."""
    nao = scene.nao(QUIET)
    poses = scene.run(nao, Command(float("nan"), float("nan"), float("nan")), 1.0)
    assert np.all(np.isfinite(poses))
    assert np.abs(poses[-1]).max() < 1e-3


def test_feet_do_not_touch_the_floor(scene: Scene) -> None:
    """While walking the robot has no contact with the floor (leg/foot contacts are off, torso is held up)."""
    nao = scene.nao(QUIET)
    scene.run(nao, Command(1.0, 0.0, 0.0), 1.0)
    assert p.getContactPoints(nao.body_id, scene.floor, physicsClientId=scene.c) == ()


def test_feet_near_the_floor(scene: Scene) -> None:
    """Standing, both soles are on the floor plane (the torso height matches the posture)."""
    nao = scene.nao(QUIET)
    scene.run(nao, Command(), 0.2)
    for sole in ("l_sole", "r_sole"):
        assert nao.link_pose(sole)[0][2] == pytest.approx(0.0, abs=0.003)


def test_gait_moves_legs_only_when_walking(scene: Scene) -> None:
    """Knees swing while walking and rest in the stance posture when the command is zero."""
    nao = scene.nao(QUIET)
    knees = []
    nao.move_toward(Command(1.0, 0.0, 0.0))
    for _ in range(round(1.0 / scene.dt)):
        nao.step(scene.dt)
        p.stepSimulation(physicsClientId=scene.c)
        knees.append(nao.joint_positions()["LKneePitch"])
    assert np.ptp(knees[len(knees) // 2:]) > 0.2
    scene.run(nao, Command(), 1.0)
    still = []
    for _ in range(20):
        nao.step(scene.dt)
        p.stepSimulation(physicsClientId=scene.c)
        still.append(nao.joint_positions()["LKneePitch"])
    assert np.ptp(still) < 1e-3


def test_joint_positions_names(scene: Scene) -> None:
    """joint_positions() reports all 26 revolute joints by Aldebaran name, within their limits."""
    nao = scene.nao(QUIET)
    scene.run(nao, Command(1.0, 0.5, 0.5), 1.0)
    q = nao.joint_positions()
    assert len(q) == 26 and "LHipYawPitch" in q and "RHand" in q
    kin = nao.kinematics
    limits = {}
    for i in range(p.getNumJoints(kin.body, physicsClientId=kin.client)):
        info = p.getJointInfo(kin.body, i, physicsClientId=kin.client)
        limits[info[1].decode()] = (info[8], info[9])
    for name, angle in q.items():
        assert limits[name][0] - 1e-3 <= angle <= limits[name][1] + 1e-3, name


def test_link_pose_is_the_link_frame(scene: Scene) -> None:
    """link_pose('torso') is the torso frame (not the centre of mass) and CameraTop is 0.52 m up, ahead."""
    nao = scene.nao(QUIET, x=1.0, y=2.0, yaw=0.5)
    pos, q = nao.link_pose("torso")
    np.testing.assert_allclose(pos, (1.0, 2.0, nao.height), atol=1e-6)
    assert q.shape == (4,)
    cam, _ = nao.link_pose("CameraTop")
    assert cam[2] == pytest.approx(nao.height + 0.1265 + 0.06364, abs=1e-3)
    ahead = (cam[:2] - pos[:2]) @ np.array([math.cos(0.5), math.sin(0.5)])
    assert ahead == pytest.approx(0.05871, abs=1e-3)


def test_link_index_unknown_name(scene: Scene) -> None:
    """An unknown link name raises ValueError naming it."""
    nao = scene.nao()
    assert nao.link_index("torso") == -1
    with pytest.raises(ValueError, match="NoSuchLink"):
        nao.link_index("NoSuchLink")


def test_teleport_moves_and_keeps_odometry(scene: Scene) -> None:
    """teleport() puts the robot at the new pose at rest; odometry does not see the jump."""
    nao = scene.nao(QUIET)
    scene.run(nao, Command(1.0, 0.0, 0.0), 2.0)
    before = nao.odometry()
    nao.teleport(-1.0, 1.5, 2.0)
    assert nao.pose() == pytest.approx((-1.0, 1.5, 2.0), abs=1e-6)
    assert nao.odometry() == before
    poses = scene.run(nao, Command(), 1.0)
    np.testing.assert_allclose(poses[-1], (-1.0, 1.5, 2.0), atol=1e-3)
    assert nao.odometry().x == pytest.approx(before.x, abs=1e-3)


def test_reset_odometry(scene: Scene) -> None:
    """reset_odometry() starts a new odometry frame at the current pose."""
    nao = scene.nao(QUIET)
    scene.run(nao, Command(1.0, 0.0, 0.0), 2.0)
    nao.reset_odometry()
    assert nao.odometry() == Odometry()
    scene.run(nao, Command(1.0, 0.0, 0.0), 1.0)
    assert 0.07 < nao.odometry().x < 0.13


def test_grasp_carries_object(scene: Scene) -> None:
    """An attached object follows the hand upright while walking and turning, and falls when detached."""
    obj = scene.box((0.03, 0.03, 0.05), (0.3, -0.2, 0.05), mass=0.3)
    nao = scene.nao(QUIET)
    nao.attach(obj)
    assert nao.holding == obj
    scene.run(nao, Command(1.0, 0.0, 0.5), 2.0)
    hand, _ = nao.link_pose("r_gripper")
    pos, q = p.getBasePositionAndOrientation(obj, physicsClientId=scene.c)
    assert np.linalg.norm(np.array(pos) - hand) < 0.01
    assert pos[0] > 0.25
    up = np.array(p.getMatrixFromQuaternion(q)).reshape(3, 3)[:, 2]
    assert up[2] > 0.999  # carried upright
    nao.detach()
    assert nao.holding is None
    scene.run(nao, Command(), 1.0)
    pos, _ = p.getBasePositionAndOrientation(obj, physicsClientId=scene.c)
    assert pos[2] == pytest.approx(0.05, abs=0.01)


def test_grasp_rejects_static_body(scene: Scene) -> None:
    """attach() refuses a static (mass 0) body and a second object while holding one."""
    wall = scene.box((0.1, 0.1, 0.1), (1.0, 0.0, 0.1))
    obj = scene.box((0.03, 0.03, 0.05), (0.3, 0.0, 0.05), mass=0.3)
    nao = scene.nao()
    with pytest.raises(ValueError, match="static"):
        nao.attach(wall)
    nao.attach(obj)
    with pytest.raises(RuntimeError, match="already holding"):
        nao.attach(obj)


def test_walk_config_rejects_bad_values() -> None:
    """WalkConfig names the field of a non-positive speed or a negative noise."""
    with pytest.raises(ConfigError, match="max_forward_speed"):
        WalkConfig(max_forward_speed=0.0)
    with pytest.raises(ConfigError, match="heading_drift"):
        WalkConfig(heading_drift=-0.1)
    with pytest.raises(ConfigError, match="grasp_link"):
        replace(WalkConfig(), grasp_link="nose")


def test_missing_urdf_raises(scene: Scene, tmp_path) -> None:
    """A missing URDF path raises FileNotFoundError naming the file."""
    with pytest.raises(FileNotFoundError, match="nope.urdf"):
        Nao(scene.c, tmp_path / "nope.urdf", 0.0, 0.0, 0.0, WalkConfig(), np.random.default_rng(0))

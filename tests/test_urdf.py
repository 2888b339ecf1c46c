"""Tests for urdf/nao.urdf: loads in yourdfpy and PyBullet, Aldebaran's joints, limits, frames and sizes."""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pybullet as p
import pytest
import yourdfpy

from nao_bt.paths import NAO_URDF, URDF_DIR

# Aldebaran's documented Nao H25 V4/V5 joint ranges in degrees (written here from the documentation,
# independently of urdf/make_nao.py, which lists radians).
LIMITS_DEG = {
    "HeadYaw": (-119.5, 119.5), "HeadPitch": (-38.5, 29.5),
    "LShoulderPitch": (-119.5, 119.5), "LShoulderRoll": (-18.0, 76.0), "LElbowYaw": (-119.5, 119.5),
    "LElbowRoll": (-88.5, -2.0), "LWristYaw": (-104.5, 104.5),
    "RShoulderPitch": (-119.5, 119.5), "RShoulderRoll": (-76.0, 18.0), "RElbowYaw": (-119.5, 119.5),
    "RElbowRoll": (2.0, 88.5), "RWristYaw": (-104.5, 104.5),
    "LHipYawPitch": (-65.62, 42.44), "LHipRoll": (-21.74, 45.29), "LHipPitch": (-88.00, 27.73),
    "LKneePitch": (-5.29, 121.04), "LAnklePitch": (-68.15, 52.86), "LAnkleRoll": (-22.79, 44.06),
    "RHipYawPitch": (-65.62, 42.44), "RHipRoll": (-45.29, 21.74), "RHipPitch": (-88.00, 27.73),
    "RKneePitch": (-5.90, 121.47), "RAnklePitch": (-67.97, 53.40), "RAnkleRoll": (-44.06, 22.80),
}
HANDS = ("LHand", "RHand")


@pytest.fixture(scope="module")
def urdf() -> yourdfpy.URDF:
    """The robot parsed by yourdfpy."""
    return yourdfpy.URDF.load(str(NAO_URDF), build_scene_graph=True, load_meshes=False)


@pytest.fixture(scope="module")
def bullet():
    """The robot loaded in a PyBullet DIRECT client at the zero posture, torso frame at the origin."""
    c = p.connect(p.DIRECT)
    body = p.loadURDF(str(NAO_URDF), [0, 0, 0], flags=p.URDF_USE_INERTIA_FROM_FILE, physicsClientId=c)
    joints, links = {}, {"torso": -1}
    for i in range(p.getNumJoints(body, physicsClientId=c)):
        info = p.getJointInfo(body, i, physicsClientId=c)
        joints[info[1].decode()] = info
        links[info[12].decode()] = i
    yield c, body, joints, links
    p.disconnect(c)


def frame(bullet, name: str) -> tuple[np.ndarray, np.ndarray]:
    """World position (3,) and rotation matrix (3, 3) of a link frame at the zero posture."""
    c, body, _, links = bullet
    if links[name] == -1:
        return np.zeros(3), np.eye(3)
    st = p.getLinkState(body, links[name], computeForwardKinematics=True, physicsClientId=c)
    return np.array(st[4]), np.array(p.getMatrixFromQuaternion(st[5])).reshape(3, 3)


def test_yourdfpy_loads_and_validates(urdf: yourdfpy.URDF) -> None:
    """yourdfpy parses the file and its validate() accepts it."""
    assert urdf.validate()
    assert urdf.base_link == "torso"


def test_pybullet_loads_with_torso_base(bullet) -> None:
    """PyBullet's loader, which rejects a missing parent link, loads the robot with base link torso."""
    c, body, _, _ = bullet
    assert p.getBodyInfo(body, physicsClientId=c)[0].decode() == "torso"


def test_pybullet_check_catches_a_missing_parent(tmp_path: Path) -> None:
    """The PyBullet check is meaningful: a joint whose parent link does not exist is rejected."""
    broken = NAO_URDF.read_text().replace('<parent link="LThigh"/>', '<parent link="NoSuchLink"/>', 1)
    assert "NoSuchLink" in broken
    path = tmp_path / "broken.urdf"
    path.write_text(broken)
    c = p.connect(p.DIRECT)
    try:
        with pytest.raises(p.error):
            p.loadURDF(str(path), physicsClientId=c)
    finally:
        p.disconnect(c)


def test_all_aldebaran_joints_present(bullet) -> None:
    """The 26 revolute joints are exactly Aldebaran's names (25 DoF: RHipYawPitch shares LHipYawPitch's motor)."""
    _, _, joints, _ = bullet
    revolute = {n for n, info in joints.items() if info[2] == p.JOINT_REVOLUTE}
    assert revolute == set(LIMITS_DEG) | set(HANDS)
    assert len(revolute) == 26


def test_coupled_hip_counts_as_one_actuated_joint(urdf: yourdfpy.URDF) -> None:
    """RHipYawPitch mimics LHipYawPitch, so yourdfpy sees 25 actuated joints as on the real robot."""
    assert len(urdf.actuated_joint_names) == 25
    assert "RHipYawPitch" not in urdf.actuated_joint_names
    assert urdf.joint_map["RHipYawPitch"].mimic.joint == "LHipYawPitch"


@pytest.mark.parametrize("name", sorted(LIMITS_DEG))
def test_joint_limits_match_aldebaran(bullet, name: str) -> None:
    """Each joint's range equals Aldebaran's documented range (to 0.01 deg)."""
    _, _, joints, _ = bullet
    lo, hi = joints[name][8], joints[name][9]
    assert math.degrees(lo) == pytest.approx(LIMITS_DEG[name][0], abs=0.01)
    assert math.degrees(hi) == pytest.approx(LIMITS_DEG[name][1], abs=0.01)


def test_hands_open_from_zero_to_one(bullet) -> None:
    """LHand and RHand take Aldebaran's opening fraction 0 (closed) to 1 (open)."""
    _, _, joints, _ = bullet
    for name in HANDS:
        assert (joints[name][8], joints[name][9]) == (0.0, 1.0)


@pytest.mark.parametrize("name, expected", [
    ("Neck", (0.0, 0.0, 0.1265)),                      # NeckOffsetZ
    ("LShoulder", (0.0, 0.098, 0.100)),                # ShoulderOffsetY, ShoulderOffsetZ
    ("RShoulder", (0.0, -0.098, 0.100)),
    ("LElbow", (0.105, 0.113, 0.100)),                 # UpperArmLength, ElbowOffsetY
    ("RElbow", (0.105, -0.113, 0.100)),
    ("l_wrist", (0.16095, 0.113, 0.100)),              # LowerArmLength
    ("LPelvis", (0.0, 0.050, -0.085)),                 # HipOffsetY, HipOffsetZ
    ("RPelvis", (0.0, -0.050, -0.085)),
    ("LTibia", (0.0, 0.050, -0.185)),                  # ThighLength
    ("LAnkle", (0.0, 0.050, -0.2879)),                 # TibiaLength
    ("l_sole", (0.0, 0.050, -0.33309)),                # FootHeight
    ("r_sole", (0.0, -0.050, -0.33309)),
])
def test_kinematic_offsets(bullet, name: str, expected: tuple[float, float, float]) -> None:
    """Joint frames sit at Aldebaran's link offsets in the zero posture."""
    pos, _ = frame(bullet, name)
    np.testing.assert_allclose(pos, expected, atol=1e-6)


def test_grippers_at_hand_offset(bullet) -> None:
    """The grasp frames sit HandOffsetX = 57.75 mm ahead of and HandOffsetZ = 12.31 mm under the wrist."""
    for side, s in (("l", 1.0), ("r", -1.0)):
        pos, _ = frame(bullet, f"{side}_gripper")
        np.testing.assert_allclose(pos, (0.16095 + 0.05775, s * 0.113, 0.100 - 0.01231), atol=1e-6)


def test_camera_top_frame(bullet) -> None:
    """CameraTop sits at (0.05871, 0, 0.06364) from the Head frame, looking forward 1.2 deg down."""
    head, rh = frame(bullet, "Head")
    cam, rc = frame(bullet, "CameraTop")
    np.testing.assert_allclose(rh.T @ (cam - head), (0.05871, 0.0, 0.06364), atol=1e-6)
    forward = rc[:, 0]
    assert math.degrees(math.asin(-forward[2])) == pytest.approx(1.2, abs=1e-3)
    assert forward[1] == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("name, xyz, yaw_deg, pitch_deg", [
    ("US1", (0.0537, -0.0341, 0.0698), -20.0, -10.0),
    ("US2", (0.0477, -0.0416, 0.0509), -25.0, 15.0),
    ("US3", (0.0537, 0.0341, 0.0698), 20.0, -10.0),
    ("US4", (0.0477, 0.0416, 0.0509), 25.0, 15.0),
])
def test_sonar_frames(bullet, name: str, xyz, yaw_deg: float, pitch_deg: float) -> None:
    """Sonar frames sit on the chest at the documented positions; their x axis points at yaw, pitch."""
    pos, r = frame(bullet, name)
    np.testing.assert_allclose(pos, xyz, atol=1e-6)
    ax = r[:, 0]
    assert math.degrees(math.atan2(ax[1], ax[0])) == pytest.approx(yaw_deg, abs=1e-4)
    # URDF pitch: a positive angle about y turns the x axis downwards
    assert math.degrees(math.asin(-ax[2])) == pytest.approx(pitch_deg, abs=1e-4)


def test_total_mass_about_5_3_kg(bullet) -> None:
    """The link masses add up to about 5.3 kg (Aldebaran: 5.305 kg)."""
    c, body, _, links = bullet
    total = sum(p.getDynamicsInfo(body, i, physicsClientId=c)[0] for i in links.values())
    assert total == pytest.approx(5.305, abs=0.01)


def test_inertias_are_physical(urdf: yourdfpy.URDF) -> None:
    """Every link has a positive mass and principal moments that satisfy the triangle inequality."""
    for link in urdf.robot.links:
        assert link.inertial is not None, link.name
        assert link.inertial.mass > 0, link.name
        ixx, iyy, izz = np.diag(link.inertial.inertia)
        assert min(ixx, iyy, izz) > 0, link.name
        assert ixx + iyy >= izz * (1 - 1e-9) and iyy + izz >= ixx * (1 - 1e-9) and ixx + izz >= iyy * (1 - 1e-9)


def test_height_about_0_57_m(bullet) -> None:
    """Standing straight with the soles at z = 0, the robot (with its head marker) is about 0.57 m tall."""
    c, body, _, links = bullet
    sole_z = frame(bullet, "l_sole")[0][2]
    top = max(p.getAABB(body, i, physicsClientId=c)[1][2] for i in links.values())
    assert top - sole_z == pytest.approx(0.573, abs=0.01)


def test_collision_width_about_0_28_m(bullet) -> None:
    """The collision shapes (all on the torso) are about 0.28 m wide, so a 25 cm gap is too narrow."""
    c, body, _, _ = bullet
    shapes = p.getCollisionShapeData(body, -1, physicsClientId=c)
    ys = []
    for sh in shapes:
        geom, dims, pos = sh[2], sh[3], sh[5]
        half = dims[1] / 2 if geom == p.GEOM_BOX else dims[0]
        ys += [pos[1] - half, pos[1] + half]
    assert max(ys) - min(ys) == pytest.approx(0.28, abs=0.01)


def test_only_the_torso_collides(bullet) -> None:
    """Limb links have no collision shapes (they are animated kinematically; the torso carries the envelope)."""
    c, body, _, links = bullet
    for name, i in links.items():
        n_shapes = len(p.getCollisionShapeData(body, i, physicsClientId=c))
        assert (n_shapes > 0) == (name == "torso"), name


def _rgba_by_link(bullet) -> list[tuple[int, tuple[float, ...], tuple[float, ...]]]:
    """(link index, rgba, box dimensions) of every visual shape."""
    c, body, _, _ = bullet
    return [(v[1], tuple(round(x, 3) for x in v[7]), tuple(v[3])) for v in p.getVisualShapeData(body, physicsClientId=c)]


def test_head_marker_colours_and_size(bullet) -> None:
    """The head marker is a magenta front half and a cyan back half, together about 0.14 x 0.10 m."""
    _, _, _, links = bullet
    marker = [v for v in _rgba_by_link(bullet) if v[0] == links["head_marker"]]
    colours = sorted(v[1] for v in marker)
    assert colours == [(0.0, 1.0, 1.0, 1.0), (1.0, 0.0, 1.0, 1.0)]
    dims = np.array([v[2] for v in marker])
    assert dims[:, 0].sum() == pytest.approx(0.14, abs=1e-6)
    assert dims[:, 1].max() == pytest.approx(0.10, abs=1e-6)


def test_marker_front_is_magenta_and_on_top(bullet) -> None:
    """The magenta half lies ahead (+x) of the cyan half, above everything else on the robot."""
    c, body, _, links = bullet
    pos, r = frame(bullet, "head_marker")
    vis = [v for v in p.getVisualShapeData(body, physicsClientId=c) if v[1] == links["head_marker"]]
    front = [v for v in vis if tuple(round(x, 3) for x in v[7]) == (1.0, 0.0, 1.0, 1.0)][0]
    back = [v for v in vis if tuple(round(x, 3) for x in v[7]) == (0.0, 1.0, 1.0, 1.0)][0]
    assert front[5][0] > 0 > back[5][0]
    others_top = max(p.getAABB(body, i, physicsClientId=c)[1][2] for n, i in links.items() if n != "head_marker")
    assert pos[2] > frame(bullet, "Head")[0][2] + 0.11
    assert pos[2] >= others_top - 0.01


def test_no_other_part_uses_marker_or_shirt_colours(bullet) -> None:
    """Apart from the marker, every visual is a grey (R = G = B within 0.05): no magenta, cyan or orange."""
    _, _, _, links = bullet
    for link, rgba, _ in _rgba_by_link(bullet):
        if link == links["head_marker"]:
            continue
        assert max(rgba[:3]) - min(rgba[:3]) <= 0.05, (link, rgba)


def test_generated_file_is_up_to_date() -> None:
    """urdf/nao.urdf is exactly what urdf/make_nao.py writes (the tables are the source)."""
    spec = importlib.util.spec_from_file_location("make_nao", URDF_DIR / "make_nao.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules["make_nao"] = mod  # dataclasses look their module up while the class is built
    try:
        spec.loader.exec_module(mod)
        assert mod.urdf_text() == NAO_URDF.read_text()
    finally:
        del sys.modules["make_nao"]

"""Tests of nao_bt.viz: what the layers send, the loopback-only server, the replay page and the view CLI."""

from __future__ import annotations

import base64
import math
import re
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import umsgpack

from nao_bt.errors import ConfigError
from nao_bt.paths import NAO_URDF
from nao_bt.viz.canvas import MemoryCanvas
from nao_bt.viz.dnf_layer import DnfStyle
from nao_bt.viz.frame import VizFrame
from nao_bt.viz.map_layer import MapStyle, weight_colours
from nao_bt.viz.painter import Painter, PainterStyle
from nao_bt.viz.record import Recorder, RecordCanvas, TokenBucket, _decompose
from nao_bt.viz.scene import RobotModel

TINY_URDF = """<?xml version="1.0"?>
<robot name="tiny">
  <material name="grey"><color rgba="0.8 0.8 0.8 1"/></material>
  <link name="torso">
    <visual><origin xyz="0 0 0.05"/><geometry><box size="0.1 0.15 0.2"/></geometry><material name="grey"/></visual>
  </link>
  <link name="head">
    <visual><geometry><sphere radius="0.05"/></geometry>
      <material name="white"><color rgba="1 1 1 1"/></material></visual>
  </link>
  <link name="l_thigh">
    <visual><origin xyz="0 0 -0.05"/><geometry><cylinder radius="0.02" length="0.1"/></geometry></visual>
  </link>
  <link name="l_foot"/>
  <joint name="HeadYaw" type="revolute"><parent link="torso"/><child link="head"/><origin xyz="0 0 0.2"/>
    <axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <joint name="LHipPitch" type="revolute"><parent link="torso"/><child link="l_thigh"/><origin xyz="0 0.05 -0.1"/>
    <axis xyz="0 1 0"/><limit lower="-1.5" upper="0.5" effort="1" velocity="1"/></joint>
  <joint name="LFootFixed" type="fixed"><parent link="l_thigh"/><child link="l_foot"/><origin xyz="0 0 -0.1"/></joint>
</robot>
"""


@pytest.fixture(scope="module")
def tiny_urdf(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("urdf") / "tiny.urdf"
    path.write_text(TINY_URDF)
    return path


@pytest.fixture(scope="module")
def tiny_robot(tiny_urdf: Path) -> RobotModel:
    return RobotModel(tiny_urdf)


def square_map(weights: list[float] | None = None, version: int = 1, **kw: object) -> VizFrame:
    """A frame with a 4-neuron square map (edges 0-1, 1-2, 2-3, 3-0) and the robot at the origin."""
    nodes = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
    edges = np.array([[0, 1], [1, 2], [2, 3], [3, 0]])
    w = np.ones(4) if weights is None else np.asarray(weights, float)
    args: dict[str, object] = dict(t=0.0, robot_pose=(0.0, 0.0, 0.0), map_nodes_xy=nodes, map_edges=edges,
                                   map_weights=w, map_version=version, dnf_u=np.zeros(36))
    args.update(kw)
    return VizFrame(**args)  # type: ignore[arg-type]


def painter_for(robot: RobotModel | None, style: PainterStyle | None = None) -> tuple[Painter, MemoryCanvas]:
    canvas = MemoryCanvas()
    painter = Painter(canvas, None, robot, style)
    painter.setup()
    return painter, canvas


def vertex_colours(lowered: dict) -> np.ndarray:
    """The per-vertex colours of a lowered meshcat object, shape (n, 3)."""
    arr = lowered["geometries"][0]["data"]["attributes"]["color"]
    assert arr["type"] == "Float32Array"
    return np.frombuffer(arr["array"].data, np.float32).reshape(-1, 3)


# ------------------------------------------------------------------------------------- scene tree


def test_scene_tree_has_robot_map_and_dnf_paths_after_one_tick(tiny_robot: RobotModel) -> None:
    """After one frame the scene holds every robot link's visual, the map's nodes and edges, and 36 DNF bars."""
    painter, canvas = painter_for(tiny_robot)
    painter.draw(square_map(), clock=0.0)
    paths = canvas.paths()
    for link in ("torso", "head", "l_thigh"):
        assert f"/meshcat/robot/links/{link}/v0" in paths
    assert {"/meshcat/map/nodes", "/meshcat/map/edges"} <= paths
    bars = {p for p in paths if re.fullmatch(r"/meshcat/dnf/bars/bar\d\d/box", p)}
    assert len(bars) == 36


def test_link_transforms_follow_the_joints(tiny_robot: RobotModel) -> None:
    """Turning HeadYaw by 90 deg turns the head link's transform by 90 deg about z."""
    painter, canvas = painter_for(tiny_robot)
    painter.draw(square_map(robot_joints={"HeadYaw": math.pi / 2}), clock=0.0)
    head = canvas.transforms["/meshcat/robot/links/head"]
    np.testing.assert_allclose(head[:3, 0], [0.0, 1.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(head[:3, 3], [0.0, 0.0, 0.2], atol=1e-9)


def test_edge_whose_weight_dropped_changes_colour(tiny_robot: RobotModel) -> None:
    """Edge 0 is drawn green at c = 1 and red once its weight dropped to 0 (new map version)."""
    painter, canvas = painter_for(tiny_robot, PainterStyle(map=MapStyle(min_period_s=0.0)))
    painter.draw(square_map([1, 1, 1, 1], version=1), clock=0.0)
    before = vertex_colours(canvas.objects["/meshcat/map/edges"])
    painter.draw(square_map([0, 1, 1, 1], version=2, t=0.1), clock=0.1)
    after = vertex_colours(canvas.objects["/meshcat/map/edges"])
    np.testing.assert_allclose(before[0:2], [[0, 1, 0], [0, 1, 0]])
    np.testing.assert_allclose(after[0:2], [[1, 0, 0], [1, 0, 0]])
    np.testing.assert_allclose(after[2:], before[2:])


def test_weight_colours_run_red_yellow_green() -> None:
    """Weight 0 is red, 0.5 yellow and 1 green, as float32."""
    c = weight_colours(np.array([0.0, 0.5, 1.0]))
    assert c.dtype == np.float32
    np.testing.assert_allclose(c, [[1, 0, 0], [1, 1, 0], [0, 1, 0]])


def test_map_is_not_resent_while_its_version_stays(tiny_robot: RobotModel) -> None:
    """Ten frames with the same map_version send the edges once."""
    painter, canvas = painter_for(tiny_robot, PainterStyle(map=MapStyle(min_period_s=0.0)))
    for i in range(10):
        painter.draw(square_map(t=0.1 * i), clock=0.1 * i)
    assert [kind for kind, path in canvas.log if path == "/meshcat/map/edges"].count("put") == 1


def test_map_sends_are_throttled_but_the_last_change_arrives(tiny_robot: RobotModel) -> None:
    """A map changing every 0.1 s is sent at most every 0.5 s, and its final version still gets drawn."""
    painter, canvas = painter_for(tiny_robot, PainterStyle(map=MapStyle(min_period_s=0.5)))
    for i in range(20):  # versions 1..20 over 1.9 s
        painter.draw(square_map([1, 1, 1, 1 - 0.05 * i], version=i + 1, t=0.1 * i), clock=0.1 * i)
    sent = painter.map_layer.sends
    assert 3 <= sent <= 4
    painter.draw(square_map([1, 1, 1, 0.0], version=21, t=1.95), clock=1.95)  # held back by the throttle
    painter.draw(square_map([1, 1, 1, 0.0], version=21, t=2.6), clock=2.6)  # same map, throttle open again
    np.testing.assert_allclose(vertex_colours(canvas.objects["/meshcat/map/edges"])[6], [1, 0, 0])


def test_reward_brightens_neurons_and_targets_are_drawn(tiny_robot: RobotModel) -> None:
    """The neuron with the highest reward is the brightest, and target neurons get their own cloud."""
    painter, canvas = painter_for(tiny_robot)
    painter.draw(square_map(reward=np.array([0.0, 0.2, 1.0, 0.5]), targets=np.array([2])), clock=0.0)
    colours = vertex_colours(canvas.objects["/meshcat/map/nodes"])
    assert int(np.argmax(colours.sum(axis=1))) == 2
    assert canvas.visible["/meshcat/map/targets"] is True
    assert len(vertex_colours(canvas.objects["/meshcat/map/targets"])) == 1


def test_strongest_dnf_neuron_draws_the_tallest_bar_in_its_direction(tiny_robot: RobotModel) -> None:
    """Neuron 9 codes image angle 90 deg = world +X: its bar stands at (+radius, 0) and is u_9 * scale tall."""
    style = DnfStyle()
    painter, canvas = painter_for(tiny_robot, PainterStyle(dnf=style))
    u = np.full(36, -1.0)
    u[9] = 2.0
    painter.draw(square_map(robot_pose=(1.0, 2.0, 0.3), dnf_u=u), clock=0.0)
    bar = canvas.transforms["/meshcat/dnf/bars/bar09"]
    np.testing.assert_allclose(bar[:2, 3], [style.radius, 0.0], atol=1e-9)
    assert np.linalg.norm(bar[:3, 2]) == pytest.approx(style.min_height + 2.0 * style.bar_scale)
    other = canvas.transforms["/meshcat/dnf/bars/bar27"]
    assert np.linalg.norm(other[:3, 2]) == pytest.approx(style.min_height)
    np.testing.assert_allclose(canvas.transforms["/meshcat/dnf"][:2, 3], [1.0, 2.0])


def test_heading_arrow_points_along_desired_heading(tiny_robot: RobotModel) -> None:
    """The O^d arrow is turned to the frame's desired heading and hidden without one."""
    painter, canvas = painter_for(tiny_robot)
    painter.draw(square_map(desired_heading=0.7), clock=0.0)
    m = canvas.transforms["/meshcat/dnf/heading"]
    assert math.atan2(m[1, 0], m[0, 0]) == pytest.approx(0.7)
    assert canvas.visible["/meshcat/dnf/heading"] is True
    painter.draw(square_map(t=0.1), clock=0.1)
    assert canvas.visible["/meshcat/dnf/heading"] is False


def test_orientation_estimate_arrow_follows_o_p(tiny_robot: RobotModel) -> None:
    """The tracker's orientation O^p gets its own arrow, turned to the given world yaw."""
    painter, canvas = painter_for(tiny_robot)
    painter.draw(square_map(robot_heading_estimate=-0.4), clock=0.0)
    m = canvas.transforms["/meshcat/dnf/orientation"]
    assert math.atan2(m[1, 0], m[0, 0]) == pytest.approx(-0.4)
    assert canvas.visible["/meshcat/dnf/orientation"] is True


def test_distractor_is_drawn_where_it_stands_and_hidden_without_one(tiny_robot: RobotModel) -> None:
    """A frame with a distractor pose shows a second mannequin there; a frame without one hides it."""
    painter, canvas = painter_for(tiny_robot)
    painter.draw(square_map(person_pose=(0.5, 0.5, 0.0), distractor_pose=(-1.5, 2.0)), clock=0.0)
    assert canvas.visible["/meshcat/distractor"] is True and canvas.visible["/meshcat/person"] is True
    np.testing.assert_allclose(canvas.transforms["/meshcat/distractor"][:2, 3], [-1.5, 2.0])
    painter.draw(square_map(t=0.1, person_pose=(0.5, 0.5, 0.0)), clock=0.1)
    assert canvas.visible["/meshcat/distractor"] is False


def test_sonar_cone_tint_follows_reading(tiny_robot: RobotModel) -> None:
    """A 0.35 m reading shows the red 'near' fan, a 1.5 m reading the green 'far' fan, each as long as the reading."""
    painter, canvas = painter_for(tiny_robot)
    painter.draw(square_map(sonar_m=np.array([0.35, 1.5])), clock=0.0)
    left, right = painter.sonar_layer.path("left"), painter.sonar_layer.path("right")
    assert canvas.visible[f"/meshcat/{left}/near"] and not canvas.visible[f"/meshcat/{left}/far"]
    assert canvas.visible[f"/meshcat/{right}/far"] and not canvas.visible[f"/meshcat/{right}/near"]
    assert np.linalg.norm(canvas.transforms[f"/meshcat/{left}"][:3, 0]) == pytest.approx(0.35)


def test_label_shows_only_the_active_leaf(tiny_robot: RobotModel) -> None:
    """When the active leaf changes, the old leaf's label is hidden and the new one shown."""
    painter, canvas = painter_for(tiny_robot)
    painter.draw(square_map(active_leaf="Explore"), clock=0.0)
    painter.draw(square_map(active_leaf="Navigate", t=0.1), clock=0.1)
    assert canvas.visible["/meshcat/label/Navigate"] is True
    assert canvas.visible["/meshcat/label/Explore"] is False


def test_trajectories_keep_truth_and_estimate_apart(tiny_robot: RobotModel) -> None:
    """Walking 3 s gives chunks of the true and the estimated robot trail, in different colours."""
    painter, canvas = painter_for(tiny_robot, PainterStyle(traj_chunk_s=1.0))
    for i in range(31):
        t = 0.1 * i
        est = np.array([[0.1 * t + 0.05, 0.02]])
        painter.draw(square_map(t=t, robot_pose=(0.1 * t, 0.0, 0.0), robot_hyps=est), clock=t)
    truth = sorted(p for p in canvas.objects if p.startswith("/meshcat/traj/robot_truth/"))
    estimate = sorted(p for p in canvas.objects if p.startswith("/meshcat/traj/robot_estimate/"))
    assert len(truth) >= 3 and len(estimate) >= 3
    assert not np.allclose(vertex_colours(canvas.objects[truth[0]])[0], vertex_colours(canvas.objects[estimate[0]])[0])


def test_vizframe_rejects_edges_to_missing_neurons() -> None:
    """An edge naming neuron 4 of a 4-neuron map raises ValueError naming map_edges."""
    with pytest.raises(ValueError, match="map_edges"):
        square_map(map_edges=np.array([[0, 4]]), map_weights=np.array([1.0]))


def test_vizframe_rejects_a_dnf_of_the_wrong_size() -> None:
    """A DNF of 35 activations raises ValueError naming dnf_u."""
    with pytest.raises(ValueError, match="dnf_u"):
        square_map(dnf_u=np.zeros(35))


# ------------------------------------------------------------------------------------- robot model


def test_standing_height_puts_the_lowest_visual_on_the_floor(tiny_robot: RobotModel) -> None:
    """The tiny robot's thigh ends 0.2 m under the torso origin, so the torso stands 0.2 m high."""
    assert tiny_robot.base_height == pytest.approx(0.2)


@pytest.mark.skipif(not NAO_URDF.is_file(), reason="urdf/nao.urdf not generated yet")
def test_forward_kinematics_matches_yourdfpy() -> None:
    """Our FK of the Nao equals yourdfpy's get_transform for a random posture (mimic joints included)."""
    import yourdfpy

    model = RobotModel(NAO_URDF)
    urdf = yourdfpy.URDF.load(str(NAO_URDF), load_meshes=False, build_collision_scene_graph=False)
    rng = np.random.default_rng(1)
    q = {name: float(rng.uniform(-0.5, 0.5)) for name in urdf.actuated_joint_names}
    urdf.update_cfg(q)
    ours = model.link_transforms(q)
    for link in model.link_names:
        np.testing.assert_allclose(ours[link], urdf.get_transform(frame_to=link), atol=1e-9, err_msg=link)


def test_missing_urdf_raises_config_error(tmp_path: Path) -> None:
    """A URDF path that does not exist raises ConfigError naming the file."""
    with pytest.raises(ConfigError, match="nope.urdf"):
        RobotModel(tmp_path / "nope.urdf")


def test_furniture_boxes_match_the_simulator() -> None:
    """The viewer's furniture pieces are the simulator builder's, for every kind of furniture but the cylinder."""
    builder = pytest.importorskip("nao_bt.sim.builder")
    from nao_bt.sim.config import FURNITURE_KINDS, FurnitureConfig
    from nao_bt.viz.scene import furniture_boxes

    for kind in FURNITURE_KINDS:
        if kind == "cylinder":
            continue
        f = FurnitureConfig(name=kind, kind=kind, x=0.3, y=-0.2, yaw=0.5, size=(1.3, 0.7, 0.85))
        np.testing.assert_allclose(np.array(furniture_boxes(f)), np.array(builder.furniture_parts(f)), err_msg=kind)


# ------------------------------------------------------------------------------------- replay


def decode_page(html: str) -> list[dict]:
    """The meshcat commands embedded as base64 strings in a replay page."""
    blobs = re.findall(r'^"([A-Za-z0-9+/=]+)",?$', html, flags=re.M)
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


def test_recorded_html_is_self_contained(tiny_urdf: Path, tmp_path: Path) -> None:
    """The saved replay has no external src/href, inlines the viewer script, and leaves no temporary file."""
    rec = Recorder(None, tiny_urdf)
    for i in range(5):
        rec.update(square_map(t=0.1 * i))
    out = tmp_path / "replay.html"
    rec.save(out)
    html = out.read_text()
    assert not re.search(r"""(?:src|href)\s*=\s*["']?\s*(?:https?:)?//""", html, flags=re.I)
    assert "<script src" not in html.lower()
    assert "MeshCat.Viewer" in html
    assert [p.name for p in tmp_path.iterdir()] == ["replay.html"]


def test_replay_shows_a_replaced_map_from_the_time_it_changed(tiny_urdf: Path) -> None:
    """A map replaced at t = 3 s becomes version v1, visible from 3 s, while v0 is hidden from then on."""
    rec = Recorder(None, tiny_urdf)
    for i in range(41):
        t = 0.1 * i
        rec.update(square_map([1, 1, 1, 1] if t < 3.0 else [0, 1, 1, 1], version=1 if t < 3.0 else 2, t=t))
    cmds = decode_page(rec.html())
    objects = {c["path"] for c in cmds if c["type"] == "set_object"}
    assert {"/meshcat/map/edges/v0", "/meshcat/map/edges/v1"} <= objects
    anim = next(c for c in cmds if c["type"] == "set_animation")
    clips = {a["path"]: a["clip"] for a in anim["animations"]}
    vis1 = next(t for t in clips["/meshcat/map/edges/v1"]["tracks"] if t["name"] == ".visible")
    vis0 = next(t for t in clips["/meshcat/map/edges/v0"]["tracks"] if t["name"] == ".visible")
    assert vis1["values"] == [False, True] and vis1["times"][1] == pytest.approx(3.0)
    assert vis0["values"][-1] is False and vis0["times"][-1] == pytest.approx(3.0)


def test_replay_holds_a_still_object_until_it_moves() -> None:
    """An object still until 2 s and then moved gets a hold key just before the move (no slow glide)."""
    canvas = RecordCanvas()
    canvas.move("thing", np.eye(4))
    moved = np.eye(4)
    moved[0, 3] = 1.0
    for i in range(25):
        canvas.begin(0.1 * i)
        canvas.move("thing", moved if i >= 20 else np.eye(4))
    tracks = {t["name"]: t for a in canvas.commands()[-1]["animations"] for t in a["clip"]["tracks"]}
    times = np.frombuffer(tracks[".position"]["times"].data, np.float32)
    np.testing.assert_allclose(times, [0.0, 1.9, 2.0], atol=1e-6)


def test_decompose_recovers_rotation_and_scale() -> None:
    """_decompose of R_z(2.5) diag(1, 1, 3) + t gives t, the quaternion of 2.5 rad about z and scale (1, 1, 3)."""
    c, s = math.cos(2.5), math.sin(2.5)
    m = np.array([[c, -s, 0, 0.1], [s, c, 0, 0.2], [0, 0, 3.0, 0.3], [0, 0, 0, 1]])
    pos, quat, scale = _decompose(m)
    np.testing.assert_allclose(pos, [0.1, 0.2, 0.3])
    np.testing.assert_allclose(quat, [0, 0, math.sin(1.25), math.cos(1.25)], atol=1e-12)
    np.testing.assert_allclose(scale, [1, 1, 3])


def test_token_bucket_refills_at_its_rate() -> None:
    """A 100 B/s bucket of burst 100 B allows 100 B at once, then 50 B only after another 0.5 s."""
    bucket = TokenBucket(rate=100.0, burst=100.0)
    assert bucket.take(100, 0.0)
    assert not bucket.take(50, 0.2)
    assert bucket.take(50, 0.5)


# ------------------------------------------------------------------------------------- live server


def non_loopback_address() -> str | None:
    """An IPv4 address of this machine that is not loopback, or None."""
    try:
        import psutil
    except ImportError:
        return None
    for addrs in psutil.net_if_addrs().values():
        for a in addrs:
            if a.family == socket.AF_INET and not a.address.startswith("127."):
                return a.address
    return None


@pytest.fixture(scope="module")
def live_viewer(tiny_urdf: Path):  # noqa: ANN201
    from nao_bt.viz.viewer import Viewer

    viewer = Viewer(None, tiny_urdf, realtime=False, out=None)
    yield viewer
    viewer.close()


def test_server_listens_only_on_loopback(live_viewer) -> None:  # noqa: ANN001
    """Every listening socket of the server is bound to 127.0.0.1, and its ports refuse the LAN address."""
    psutil = pytest.importorskip("psutil")
    proc = psutil.Process(live_viewer.server.proc.pid)
    listening = [c for c in proc.net_connections(kind="inet") if c.status == psutil.CONN_LISTEN]
    assert len(listening) >= 2  # web page and ZeroMQ
    assert {c.laddr.ip for c in listening} == {"127.0.0.1"}
    other = non_loopback_address()
    if other is None:
        pytest.skip("this machine has no non-loopback IPv4 address to try")
    for c in listening:
        with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
            s.settimeout(2.0)
            assert s.connect_ex((other, c.laddr.port)) != 0


def test_live_scene_reaches_the_server(live_viewer) -> None:  # noqa: ANN001
    """After one update the server's scene holds the robot links, the map's edges and the DNF bars."""
    live_viewer.update(square_map())
    html = live_viewer.static_html()
    blobs = re.findall(r'data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"', html)
    paths = {umsgpack.unpackb(base64.b64decode(b)).get("path") for b in blobs}
    assert {"/meshcat/robot/links/torso/v0", "/meshcat/map/edges", "/meshcat/dnf/bars/bar00/box"} <= paths


def test_server_rejects_a_malformed_host() -> None:
    """A host with a port or a slash in it is refused with ConfigError before anything starts."""
    from nao_bt.viz.server import start_server

    with pytest.raises(ConfigError, match="host"):
        start_server("127.0.0.1:80")


# ------------------------------------------------------------------------------------- view CLI


@pytest.fixture(scope="module")
def saved_map(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, int]:
    """A map learned from a person walking an ellipse, saved; returns (path, neuron count)."""
    from nao_bt.model.persistence import save_map
    from nao_bt.model.sensorimotor_map import SensorimotorMap

    smap = SensorimotorMap()
    t = np.linspace(0.0, 6.0 * np.pi, 600)
    for p in np.column_stack([160 + 80 * np.cos(t), 120 + 60 * np.sin(t)]):
        smap.observe_person(p)
    path = tmp_path_factory.mktemp("map") / "map.npz"
    save_map(path, smap)
    return path, smap.n_neurons


def test_view_cli_writes_a_page_of_a_saved_map(saved_map: tuple[Path, int], tmp_path: Path) -> None:
    """`python -m nao_bt.view MAP --html OUT` writes a page holding the map's edges."""
    map_path, n_neurons = saved_map
    out = tmp_path / "map.html"
    res = subprocess.run([sys.executable, "-m", "nao_bt.view", str(map_path), "--html", str(out)],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    paths = {c.get("path") for c in decode_page(out.read_text())}
    assert "/meshcat/map/edges/v0" in paths
    assert f"{n_neurons} neurons" in res.stdout


def test_view_cli_serves_the_map_on_loopback(saved_map: tuple[Path, int]) -> None:
    """Without --html the view CLI serves the page on 127.0.0.1, prints its URL and exits after --seconds."""
    res = subprocess.run([sys.executable, "-m", "nao_bt.view", str(saved_map[0]), "--seconds", "0"],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert re.search(r"open http://127\.0\.0\.1:\d+/static/", res.stdout)


def test_view_cli_bad_map_exits_2_without_traceback(tmp_path: Path) -> None:
    """A map file that is not an .npz gives exit code 2 and a one-line error naming it."""
    bad = tmp_path / "bad.npz"
    bad.write_text("not a map")
    res = subprocess.run([sys.executable, "-m", "nao_bt.view", str(bad), "--html", str(tmp_path / "x.html")],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 2
    assert "bad.npz" in res.stderr and "Traceback" not in res.stderr
    assert not (tmp_path / "x.html").exists()


# ------------------------------------------------------------------------------------- encoding


def test_fast_pack_gives_umsgpack_bytes() -> None:
    """canvas.pack encodes a mixed command byte for byte as umsgpack.packb does."""
    from nao_bt.viz.canvas import pack

    obj = {"ints": [0, 127, 128, -1, -32, -33, 255, 256, 65536, -129, -32769, 2**33, -(2**33)],
           "floats": [0.5, -1e300], "text": ["", "x" * 31, "y" * 32, "z" * 300], "flags": [True, False, None],
           "raw": b"\x00\x01", "ext": [umsgpack.Ext(0x17, b"abcd"), umsgpack.Ext(0x17, b"q" * 300)],
           "nested": {str(i): list(range(i)) for i in range(18)}}
    assert pack(obj) == umsgpack.packb(obj)


def test_batch_frames_round_trip() -> None:
    """unpack_batch returns the (type, path, data) commands pack_batch packed, in order."""
    from nao_bt.viz.server import pack_batch, unpack_batch

    cmds = [(b"set_transform", b"/meshcat/a", b"\x01" * 70), (b"set_property", b"/meshcat/b", b"")]
    assert unpack_batch(pack_batch(cmds)) == [list(c) for c in cmds]


def test_unpack_batch_rejects_a_truncated_frame() -> None:
    """A batch cut short raises ValueError instead of running half a command."""
    from nao_bt.viz.server import pack_batch, unpack_batch

    blob = pack_batch([(b"set_transform", b"/meshcat/a", b"\x01" * 70)])
    with pytest.raises(ValueError, match="truncated"):
        unpack_batch(blob[:-1])


def test_place_on_floor_drops_points_the_camera_cannot_place() -> None:
    """A neuron mapped to NaN is dropped with its edges; the remaining edges are renumbered, weights kept in step."""
    from nao_bt.viz.frame import place_on_floor

    def to_floor(px: np.ndarray) -> np.ndarray:
        out = px / 100.0
        out[px[:, 0] > 500] = np.nan
        return out

    px = np.array([[0.0, 0.0], [900.0, 0.0], [100.0, 0.0], [200.0, 0.0]])
    edges = np.array([[0, 1], [1, 2], [2, 3], [0, 3]])
    xy, e, (r,), (c,) = place_on_floor(px, to_floor, edges, point_values=[np.arange(4.0)],
                                      edge_values=[np.array([0.1, 0.2, 0.3, 0.4])])
    np.testing.assert_allclose(xy, [[0, 0], [1, 0], [2, 0]])
    np.testing.assert_array_equal(e, [[1, 2], [0, 2]])
    np.testing.assert_allclose(c, [0.3, 0.4])
    np.testing.assert_allclose(r, [0.0, 2.0, 3.0])


def test_viewer_package_does_not_import_pybullet() -> None:
    """Importing the viewer, recorder and painter in a fresh interpreter leaves pybullet unimported."""
    code = ("import sys, nao_bt.viz.viewer, nao_bt.viz.record, nao_bt.viz.painter, nao_bt.viz.scene; "
            "print('pybullet' in sys.modules)")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "False"


# ------------------------------------------------------------------------------------- run-loop hook


class _Client:
    """Stands in for the py_trees blackboard client (exists / get)."""

    def __init__(self, values: dict) -> None:
        self.values = values

    def exists(self, key: str) -> bool:
        return key in self.values

    def get(self, key: str) -> object:
        return self.values[key]


class _Hyps:
    """Stands in for perception's Hypotheses (positions in pixels, weights, len)."""

    def __init__(self, positions: np.ndarray, weights: np.ndarray) -> None:
        self.positions, self.weights = positions, weights

    def __len__(self) -> int:
        return len(self.positions)


def fake_session(t: float = 1.0, plan_t: float = 1.0, weights: tuple[float, ...] = (1.0, 0.5)):  # noqa: ANN201
    """A Session-shaped object: a 3-neuron map in pixels, a fresh plan, a target and tracker estimates."""
    from types import SimpleNamespace

    from nao_bt.sim.config import RatesConfig, RoomConfig

    def to_floor(uv: np.ndarray) -> np.ndarray:  # 1 px = 1 cm, image centre at the origin, y up
        uv = np.asarray(uv, float).reshape(-1, 2)
        return np.column_stack([(uv[:, 0] - 160.0) / 100.0, -(uv[:, 1] - 120.0) / 100.0])

    config = SimpleNamespace(rates=RatesConfig(), room=RoomConfig(), furniture=(), objects=())
    gt = SimpleNamespace(robot_x=0.5, robot_y=0.2, robot_yaw=0.1, person_x=-1.0, person_y=0.3, person_yaw=0.0,
                         distractor_x=math.nan, distractor_y=math.nan, objects={"cup": (1.0, 1.0, 0.5)}, holding=None)
    nao = SimpleNamespace(joint_positions=lambda: {"HeadYaw": 0.2},
                          link_pose=lambda name: (np.array([0.5, 0.2, 0.31]), np.array([0, 0, 0, 1.0])))
    world = SimpleNamespace(t=t, config=config, ceiling=SimpleNamespace(pixel_to_floor=to_floor),
                            ground_truth=lambda: gt, nao=nao)
    graph = SimpleNamespace(positions=lambda: np.array([[160.0, 120.0], [260.0, 120.0], [160.0, 20.0]]),
                            edges=lambda: np.array([[0, 1], [0, 2]]), weights=lambda: np.array(weights))
    smap = SimpleNamespace(n_neurons=3, graph=graph)
    plan = SimpleNamespace(t=plan_t, reward=np.array([0.1, 0.2, 1.0]), u=np.linspace(-1, 1, 36),
                           desired_orientation=math.pi / 2)
    est = SimpleNamespace(robot=_Hyps(np.array([[210.0, 100.0]]), np.array([1.0])),
                          person=_Hyps(np.zeros((0, 2)), np.zeros(0)), robot_orientation=math.pi)
    io = SimpleNamespace(active_leaf="NavigateDNF", target=SimpleNamespace(node=2), client=_Client({"plan": plan}))
    return SimpleNamespace(world=world, observation=SimpleNamespace(sonar_m=np.array([0.5, 0.9])), estimate=est,
                           map=smap, io=io)


def test_run_hook_places_the_map_and_the_plan_on_the_floor() -> None:
    """The hook turns map pixels and hypotheses into metres, O^d and O^p into world yaws, and passes reward, target."""
    from nao_bt.viz.hook import RunViewer

    session = fake_session()
    hook = RunViewer(session.world, live=False, record=None)
    f = hook.frame(session)
    np.testing.assert_allclose(f.map_nodes_xy, [[0, 0], [1, 0], [0, 1]])
    np.testing.assert_allclose(f.robot_hyps, [[0.5, 0.2]])
    assert f.desired_heading == pytest.approx(0.0)  # image angle 90 deg = image +x = world +X
    assert f.robot_heading_estimate == pytest.approx(math.pi / 2)  # image angle 180 deg = image -y = world +Y
    np.testing.assert_allclose(f.reward, [0.1, 0.2, 1.0])
    np.testing.assert_array_equal(f.targets, [2])
    assert f.robot_z == pytest.approx(0.31) and f.active_leaf == "NavigateDNF"


def test_run_hook_bumps_map_version_only_when_the_map_changes() -> None:
    """Two ticks of the same map share a version; a changed weight gives a new one."""
    from nao_bt.viz.hook import RunViewer

    hook = RunViewer(fake_session().world, live=False, record=None)
    v1 = hook.frame(fake_session()).map_version
    v2 = hook.frame(fake_session(t=1.1, plan_t=1.1)).map_version
    v3 = hook.frame(fake_session(t=1.2, plan_t=1.2, weights=(0.0, 0.5))).map_version
    assert v1 == v2 and v3 != v2


def test_run_hook_hides_a_stale_plan() -> None:
    """A plan from 5 s ago (navigation not running) draws no DNF, no O^d and no reward."""
    from nao_bt.viz.hook import RunViewer

    session = fake_session(t=6.0, plan_t=1.0)
    f = RunViewer(session.world, live=False, record=None).frame(session)
    assert f.dnf_u is None and f.desired_heading is None and f.reward is None


def test_run_hook_writes_the_replay_on_close(tiny_urdf: Path, tmp_path: Path) -> None:
    """With record=FILE, close() writes a replay page holding the map's edges."""
    from nao_bt.viz.hook import RunViewer

    session = fake_session()
    hook = RunViewer(session.world, live=False, record=tmp_path / "run.html", urdf_path=tiny_urdf, out=None)
    hook.update(session)
    hook.close()
    paths = {c.get("path") for c in decode_page((tmp_path / "run.html").read_text())}
    assert "/meshcat/map/edges/v0" in paths

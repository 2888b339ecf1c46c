"""Tests for nao_bt.sim.cameras: ceiling fish-eye and pinhole models, floor<->pixel maps, head camera."""

from __future__ import annotations

import math

import numpy as np
import pybullet as p
import pytest

from nao_bt.errors import ConfigError
from nao_bt.sim.cameras import (
    CeilingCamera,
    CeilingCameraConfig,
    HeadCamera,
    HeadCameraConfig,
    render_view,
)

ROOM = (6.0, 5.0)
MARKER_HALF = (0.06, 0.06, 0.01)


def _box(cid: int, centre, half, rgb) -> int:
    col = p.createCollisionShape(p.GEOM_BOX, halfExtents=list(half), physicsClientId=cid)
    vis = p.createVisualShape(p.GEOM_BOX, halfExtents=list(half), rgbaColor=[*rgb, 1.0],
                              specularColor=[0, 0, 0], physicsClientId=cid)
    return p.createMultiBody(0, col, vis, list(centre), physicsClientId=cid)


@pytest.fixture(scope="module")
def scene():
    """A grey 6 x 5 m floor and one red marker tile that tests move around."""
    cid = p.connect(p.DIRECT)
    _box(cid, (0.0, 0.0, -0.01), (ROOM[0] / 2, ROOM[1] / 2, 0.01), (0.6, 0.6, 0.6))
    marker = _box(cid, (0.0, 0.0, MARKER_HALF[2]), MARKER_HALF, (1.0, 0.0, 0.0))
    yield cid, marker
    p.disconnect(cid)


def _move(cid: int, body: int, xyz) -> None:
    p.resetBasePositionAndOrientation(body, list(xyz), [0, 0, 0, 1], physicsClientId=cid)


def _red_centroid(img: np.ndarray) -> np.ndarray | None:
    r, g, b = (img[:, :, k].astype(int) for k in range(3))
    mask = (r > 120) & (g < 60) & (b < 60)
    if not mask.any():
        return None
    ys, xs = np.nonzero(mask)
    return np.array([xs.mean(), ys.mean()])


@pytest.mark.parametrize("model", ["fisheye", "pinhole"])
def test_ceiling_image_is_320x240_rgb(scene, model: str) -> None:
    """Both ceiling models render uint8 RGB images of shape (240, 320, 3)."""
    cid, _ = scene
    img = CeilingCamera(cid, CeilingCameraConfig(model=model), ROOM).render()
    assert img.shape == (240, 320, 3)
    assert img.dtype == np.uint8


@pytest.mark.parametrize("model", ["fisheye", "pinhole"])
def test_ceiling_image_shows_the_whole_floor(scene, model: str) -> None:
    """Marker tiles at the floor's corners and edge midpoints all appear in the image where the model says."""
    cid, marker = scene
    cam = CeilingCamera(cid, CeilingCameraConfig(model=model), ROOM)
    assert cam.floor_visible
    hw, hd = ROOM[0] / 2 - MARKER_HALF[0], ROOM[1] / 2 - MARKER_HALF[1]
    for x, y in [(-hw, -hd), (hw, -hd), (hw, hd), (-hw, hd), (0.0, hd), (0.0, -hd), (hw, 0.0), (-hw, 0.0)]:
        _move(cid, marker, (x, y, MARKER_HALF[2]))
        seen = _red_centroid(cam.render())
        assert seen is not None, (x, y)
        expected = cam.floor_to_pixel(np.array([[x, y]]), z=2 * MARKER_HALF[2])[0]
        assert np.hypot(*(seen - expected)) < 2.0, (x, y, seen, expected)
    _move(cid, marker, (0.0, 0.0, MARKER_HALF[2]))


@pytest.mark.parametrize("model", ["fisheye", "pinhole"])
def test_rendered_marker_lies_where_floor_to_pixel_predicts(scene, model: str) -> None:
    """A marker's centroid in the rendered image is within 1 px of floor_to_pixel at random floor points."""
    cid, marker = scene
    cam = CeilingCamera(cid, CeilingCameraConfig(model=model), ROOM)
    rng = np.random.default_rng(0)
    for x, y in rng.uniform([-2.6, -2.1], [2.6, 2.1], (4, 2)):
        _move(cid, marker, (x, y, MARKER_HALF[2]))
        seen = _red_centroid(cam.render())
        expected = cam.floor_to_pixel(np.array([[x, y]]), z=2 * MARKER_HALF[2])[0]
        assert seen is not None and np.hypot(*(seen - expected)) < 1.0, (x, y, seen, expected)
    _move(cid, marker, (0.0, 0.0, MARKER_HALF[2]))


def test_image_right_is_east_and_up_is_north(scene) -> None:
    """A marker east of the centre appears right of the image centre, one north of it above the centre."""
    cid, marker = scene
    cam = CeilingCamera(cid, CeilingCameraConfig(), ROOM)
    _move(cid, marker, (1.5, 0.0, MARKER_HALF[2]))
    east = _red_centroid(cam.render())
    _move(cid, marker, (0.0, 1.5, MARKER_HALF[2]))
    north = _red_centroid(cam.render())
    _move(cid, marker, (0.0, 0.0, MARKER_HALF[2]))
    assert east is not None and north is not None
    assert east[0] > 200 and abs(east[1] - 119.5) < 2
    assert north[1] < 60 and abs(north[0] - 159.5) < 2


@pytest.mark.parametrize("model", ["fisheye", "pinhole"])
@pytest.mark.parametrize("z", [0.0, 1.3])
def test_pixel_to_floor_inverts_floor_to_pixel(model: str, z: float) -> None:
    """pixel_to_floor(floor_to_pixel(xy, z), z) returns xy on the floor and at shirt height."""
    cam = CeilingCamera(0, CeilingCameraConfig(model=model), ROOM)
    xy = np.random.default_rng(1).uniform([-3.0, -2.5], [3.0, 2.5], (500, 2))
    back = cam.pixel_to_floor(cam.floor_to_pixel(xy, z), z)
    assert np.allclose(back, xy, atol=1e-9)


def test_fisheye_focal_length_follows_the_equidistant_model() -> None:
    """Points at equal angles from the axis land at equal radii: r = f * theta, unlike a pinhole."""
    cam = CeilingCamera(0, CeilingCameraConfig(model="fisheye"), ROOM)
    h = cam.config.height
    thetas = np.radians([10.0, 20.0, 40.0])
    uv = cam.floor_to_pixel(np.stack([h * np.tan(thetas), np.zeros(3)], 1))
    r = uv[:, 0] - 159.5
    assert r == pytest.approx(cam.focal * thetas, rel=1e-9)


def test_narrow_pinhole_does_not_show_the_floor() -> None:
    """A 60 deg pinhole at 2.7 m cannot show a 6 x 5 m floor; the automatic fit can."""
    narrow = CeilingCamera(0, CeilingCameraConfig(model="pinhole", fov_deg=60.0), ROOM)
    fitted = CeilingCamera(0, CeilingCameraConfig(model="pinhole"), ROOM)
    assert not narrow.floor_visible
    assert fitted.floor_visible
    corners = fitted.floor_to_pixel(np.array([[3.0, 2.5], [-3.0, -2.5]]))
    # The binding direction (depth here: 5/240 > 6/320) fills the image up to the margin.
    assert corners[0, 1] == pytest.approx(0.0, abs=0.03 * 120)


def test_ceiling_image_changes_when_something_moves(scene) -> None:
    """Moving the marker changes the ceiling image."""
    cid, marker = scene
    cam = CeilingCamera(cid, CeilingCameraConfig(), ROOM)
    a = cam.render()
    _move(cid, marker, (1.0, -1.0, MARKER_HALF[2]))
    b = cam.render()
    _move(cid, marker, (0.0, 0.0, MARKER_HALF[2]))
    assert np.abs(a.astype(int) - b.astype(int)).sum() > 1000


def _head(cid: int, pos, yaw: float, pitch: float = 0.0) -> HeadCamera:
    quat = np.array(p.getQuaternionFromEuler([0.0, pitch, yaw]))
    position = np.array(pos, dtype=float)
    return HeadCamera(cid, lambda: (position, quat), HeadCameraConfig())


def test_head_camera_looks_along_the_link_x_axis(scene) -> None:
    """A marker straight ahead of the frame's x axis (frame turned to face north) is at the image centre."""
    cid, marker = scene
    cam = _head(cid, (0.0, -1.0, 0.5), math.pi / 2)
    _move(cid, marker, (0.0, 0.0, 0.5))
    img = cam.render()
    _move(cid, marker, (0.0, 0.0, MARKER_HALF[2]))
    assert img.shape == (240, 320, 3) and img.dtype == np.uint8
    c = _red_centroid(img)
    assert c is not None and np.hypot(c[0] - 159.5, c[1] - 119.5) < 2.0


def test_head_camera_left_is_link_y_and_up_is_link_z(scene) -> None:
    """A marker on the frame's +y side appears in the left half, one on its +z side in the upper half."""
    cid, marker = scene
    cam = _head(cid, (-1.0, 0.0, 0.5), 0.0)
    _move(cid, marker, (0.0, 0.3, 0.5))
    left = _red_centroid(cam.render())
    _move(cid, marker, (0.0, 0.0, 0.8))
    up = _red_centroid(cam.render())
    _move(cid, marker, (0.0, 0.0, MARKER_HALF[2]))
    assert left is not None and left[0] < 120
    assert up is not None and up[1] < 80


@pytest.mark.parametrize(("azimuth", "visible"), [(27.0, True), (34.0, False)])
def test_head_camera_horizontal_field_is_60_9_deg(scene, azimuth: float, visible: bool) -> None:
    """A marker 27 deg off axis is inside the 60.9 deg view and one 34 deg off axis is outside it."""
    cid, marker = scene
    cam = _head(cid, (0.0, 0.0, 0.5), 0.0)
    a = math.radians(azimuth)
    _move(cid, marker, (1.5 * math.cos(a), -1.5 * math.sin(a), 0.5))
    seen = _red_centroid(cam.render())
    _move(cid, marker, (0.0, 0.0, MARKER_HALF[2]))
    assert (seen is not None) == visible


def test_render_view_has_the_requested_size(scene) -> None:
    """render_view returns an image of the requested width and height."""
    cid, _ = scene
    img = render_view(cid, [1.0, 1.0, 1.0], [0.0, 0.0, 0.0], [0.0, 0.0, 1.0], 50.0, 160, 120)
    assert img.shape == (120, 160, 3) and img.dtype == np.uint8


@pytest.mark.parametrize(
    ("make", "field"),
    [
        (lambda: CeilingCameraConfig(model="orthographic"), "ceiling_camera.model"),
        (lambda: CeilingCameraConfig(height=0.0), "ceiling_camera.height"),
        (lambda: CeilingCameraConfig(image_size=(0, 240)), "ceiling_camera.image_size"),
        (lambda: HeadCameraConfig(hfov_deg=200.0), "head_camera.hfov_deg"),
        (lambda: HeadCameraConfig(rate_hz=0.0), "head_camera.rate_hz"),
    ],
)
def test_bad_camera_config_is_rejected(make, field: str) -> None:
    """Invalid camera settings raise ConfigError naming the field."""
    with pytest.raises(ConfigError, match=field):
        make()



@pytest.mark.parametrize("model", ["fisheye", "pinhole"])
def test_remap_region_equals_a_full_remap(scene, model: str) -> None:
    """Redoing only the pixels that read a changed rectangle of the render gives exactly the full remap of the new render."""
    cid, _ = scene
    cam = CeilingCamera(cid, CeilingCameraConfig(model=model), ROOM)
    w, h = cam.render_size
    rng = np.random.default_rng(0)
    old = rng.integers(0, 256, (h, w, 3), dtype=np.uint8)
    out = cam.remap(old)
    for rect in [(w // 3, w // 3 + 30, h // 4, h // 4 + 20), (0, 9, 0, 7), (w - 17, w, h - 5, h)]:
        u0, u1, v0, v1 = rect
        new = old.copy()
        new[v0:v1, u0:u1] = rng.integers(0, 256, (v1 - v0, u1 - u0, 3), dtype=np.uint8)
        cam.remap_region(new, out, rect)
        assert np.array_equal(out, cam.remap(new))
        old = new

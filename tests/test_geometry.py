"""Tests of nao_bt.geometry: the ceiling camera's pixel <-> floor model (fish-eye and pinhole)."""

from __future__ import annotations

import ast
import math

import numpy as np
import pytest

from nao_bt import geometry
from nao_bt.geometry import CeilingCameraModel, lens_angle, lens_radius

H = 2.7  # camera height [m]
C = (159.5, 119.5)  # optical axis [px]
FISH = CeilingCameraModel("fisheye", 114.0, C, H)
PIN = CeilingCameraModel("pinhole", 100.0, C, H)
MODELS = [FISH, PIN]


def _ids(cam: CeilingCameraModel) -> str:
    return cam.model


# ------------------------------------------------------------------ independent scalar formulas
def expected_pixel(cam: CeilingCameraModel, x: float, y: float, z: float) -> tuple[float, float]:
    """Pixel of world point (x, y, z), written out per point: image +x = world +X, image +y = world -Y."""
    a, b = x, -y
    rho = math.hypot(a, b)
    theta = math.atan2(rho, H - z)
    r = cam.focal * (theta if cam.model == "fisheye" else math.tan(theta))
    if rho == 0.0:
        return C
    return C[0] + r * a / rho, C[1] + r * b / rho


def expected_floor_offset(cam: CeilingCameraModel, u: float, v: float) -> tuple[float, float]:
    """Image-axes floor offset of a floor pixel: rho = h tan(min(r / f, 1.55)) (fish-eye) or h r / f (pinhole)."""
    du, dv = u - C[0], v - C[1]
    r = math.hypot(du, dv)
    rho = H * math.tan(min(r / cam.focal, 1.55)) if cam.model == "fisheye" else H * r / cam.focal
    return du * rho / r, dv * rho / r


def expected_to_floor(cam: CeilingCameraModel, u: float, v: float, z: float) -> tuple[float, float]:
    """Floor pixel below a point at height z seen at (u, v), written out per point."""
    du, dv = u - C[0], v - C[1]
    r = math.hypot(du, dv)
    if cam.model == "fisheye":
        theta = min(r / cam.focal, math.pi / 2 - 1e-6)
        rho = (H - z) * math.tan(theta)
        r0 = cam.focal * math.atan(rho / H)
    else:
        r0 = r * (H - z) / H
    return C[0] + du * r0 / r, C[1] + dv * r0 / r


# ------------------------------------------------------------------ tests
def test_lens_angle_inverts_lens_radius() -> None:
    """lens_angle(lens_radius(theta)) is theta for both lens models up to 80 deg."""
    theta = np.linspace(0.0, math.radians(80.0), 50)
    for model in ("fisheye", "pinhole"):
        np.testing.assert_allclose(lens_angle(model, lens_radius(model, theta)), theta, rtol=0, atol=1e-12)


def test_unknown_lens_is_rejected() -> None:
    """A camera model other than fisheye or pinhole is a ValueError (an internal bug, not user input)."""
    with pytest.raises(ValueError, match="fisheye"):
        CeilingCameraModel("orthographic", 1.0, (0.0, 0.0), 2.0)


@pytest.mark.parametrize("cam", MODELS, ids=_ids)
@pytest.mark.parametrize("z", [0.0, 1.2])
def test_pixel_to_floor_inverts_floor_to_pixel(cam: CeilingCameraModel, z: float) -> None:
    """pixel_to_floor(floor_to_pixel(xy, z), z) returns xy on the floor and at shirt height."""
    xy = np.random.default_rng(1).uniform(-3.0, 3.0, (500, 2))
    np.testing.assert_allclose(cam.pixel_to_floor(cam.floor_to_pixel(xy, z), z), xy, atol=1e-9)


@pytest.mark.parametrize("cam", MODELS, ids=_ids)
def test_floor_to_pixel_matches_the_projection_formula(cam: CeilingCameraModel) -> None:
    """floor_to_pixel agrees with the projection written out per point, to 1e-12 relative."""
    rng = np.random.default_rng(2)
    xy, z = rng.uniform(-3.0, 3.0, (300, 2)), 0.575
    want = np.array([expected_pixel(cam, x, y, z) for x, y in xy])
    np.testing.assert_allclose(cam.floor_to_pixel(xy, z), want, rtol=1e-12, atol=1e-10)


def test_world_axes_map_to_image_axes() -> None:
    """World +X is image +x and world +Y is image -y."""
    (u, v), = FISH.floor_to_pixel(np.array([[1.0, 0.0]]))
    assert u > C[0] and v == pytest.approx(C[1])
    (u, v), = FISH.floor_to_pixel(np.array([[0.0, 1.0]]))
    assert u == pytest.approx(C[0]) and v < C[1]


def test_fisheye_pixels_at_or_beyond_90_degrees_see_no_floor() -> None:
    """pixel_to_floor gives nan just past pi/2 off axis and beyond, and a finite, far point just inside."""
    f = FISH.focal
    uv = np.array([[C[0] + f * (math.pi / 2 + 1e-9), C[1]], [C[0] + f * 1.7, C[1]],
                   [C[0] + f * (math.pi / 2 - 1e-3), C[1]]])
    xy = FISH.pixel_to_floor(uv)
    assert np.isnan(xy[0]).all() and np.isnan(xy[1]).all()
    assert xy[2, 0] == pytest.approx(H * math.tan(math.pi / 2 - 1e-3), rel=1e-6) and xy[2, 1] == 0.0


def test_floor_offset_caps_the_angle_at_1_55_rad() -> None:
    """A fish-eye pixel beyond 1.55 rad off axis counts as at 1.55 rad (finite floor offset)."""
    for r_over_f in (1.55, 1.6, math.pi / 2, 2.0):
        off = FISH.floor_offset(np.array([C[0] + FISH.focal * r_over_f, C[1]]))
        np.testing.assert_allclose(off, [H * math.tan(1.55), 0.0], rtol=1e-12)


@pytest.mark.parametrize("cam", MODELS, ids=_ids)
def test_floor_offset_matches_the_formula(cam: CeilingCameraModel) -> None:
    """floor_offset agrees with rho = h tan(r / f) (fish-eye) or h r / f (pinhole) per point, to 1e-12."""
    uv = np.random.default_rng(3).uniform(0.0, 320.0, (300, 2))
    want = np.array([expected_floor_offset(cam, u, v) for u, v in uv])
    np.testing.assert_allclose(cam.floor_offset(uv), want, rtol=1e-12, atol=1e-12)


def test_floor_offset_is_zero_on_the_axis() -> None:
    """The optical axis is the camera's foot point in both models."""
    for cam in MODELS:
        np.testing.assert_array_equal(cam.floor_offset(np.array(C)), [0.0, 0.0])


@pytest.mark.parametrize("cam", MODELS, ids=_ids)
def test_floor_distance_is_the_world_distance(cam: CeilingCameraModel) -> None:
    """floor_distance of two floor points' pixels equals their distance in the world."""
    rng = np.random.default_rng(4)
    a, b = rng.uniform(-2.5, 2.5, (50, 2)), rng.uniform(-2.5, 2.5, (50, 2))
    ua, ub = cam.floor_to_pixel(a), cam.floor_to_pixel(b)
    got = [cam.floor_distance(p, q) for p, q in zip(ua, ub)]
    np.testing.assert_allclose(got, np.hypot(*(a - b).T), atol=1e-9)


def test_floor_vector_points_from_the_first_pixel_to_the_second() -> None:
    """floor_vector is the second pixel's floor offset minus the first's, in image axes."""
    a, b = np.array([100.0, 80.0]), np.array([200.0, 150.0])
    np.testing.assert_allclose(PIN.floor_vector(a, b), (b - a) * H / PIN.focal, rtol=1e-12)


@pytest.mark.parametrize("cam", MODELS, ids=_ids)
def test_to_floor_matches_the_height_shift_formula(cam: CeilingCameraModel) -> None:
    """to_floor agrees with the height shift written out per point, to 1e-12 relative."""
    uv = np.random.default_rng(5).uniform(0.0, 320.0, (300, 2))
    want = np.array([expected_to_floor(cam, u, v, 1.2) for u, v in uv])
    np.testing.assert_allclose(cam.to_floor(uv, 1.2), want, rtol=1e-12, atol=1e-10)


@pytest.mark.parametrize("cam", MODELS, ids=_ids)
def test_from_floor_inverts_to_floor(cam: CeilingCameraModel) -> None:
    """from_floor(to_floor(uv, z), z) returns uv over the image (up to 80 deg off axis)."""
    uv = np.stack(np.meshgrid(np.linspace(5, 315, 9), np.linspace(5, 235, 7)), -1).reshape(-1, 2)
    uv = uv[np.hypot(*(uv - C).T) / cam.focal < math.radians(80.0)]
    assert len(uv) > 40
    np.testing.assert_allclose(cam.from_floor(cam.to_floor(uv, 1.2), 1.2), uv, atol=1e-9)


@pytest.mark.parametrize("cam", MODELS, ids=_ids)
def test_to_floor_agrees_with_the_world_projection(cam: CeilingCameraModel) -> None:
    """A point seen at height z moves to where floor_to_pixel puts the floor point below it."""
    xy = np.random.default_rng(6).uniform(-3.0, 3.0, (200, 2))
    np.testing.assert_allclose(cam.to_floor(cam.floor_to_pixel(xy, 1.2), 1.2), cam.floor_to_pixel(xy, 0.0),
                               atol=1e-9)


def test_to_floor_stays_finite_at_90_degrees() -> None:
    """A fish-eye pixel 90 deg or more off axis still gets a finite floor pixel (the angle is capped)."""
    uv = np.array([[C[0] + FISH.focal * math.pi / 2, C[1]], [C[0] + FISH.focal * 2.0, C[1]]])
    assert np.isfinite(FISH.to_floor(uv, 1.2)).all()


def test_pinhole_scales_offsets_by_the_depth_ratio() -> None:
    """In a pinhole camera a point 1.35 m up on a 2.7 m mount appears twice as far off centre as its floor point."""
    np.testing.assert_allclose(PIN.to_floor(np.array([[199.5, 119.5]]), 1.35), [[179.5, 119.5]])


def test_height_at_or_above_the_camera_is_rejected() -> None:
    """Planes or points at or above the camera are a ValueError in every method that takes a height."""
    with pytest.raises(ValueError, match="below the camera"):
        FISH.to_floor(np.zeros((1, 2)), 3.0)
    with pytest.raises(ValueError, match="below the camera"):
        FISH.from_floor(np.zeros((1, 2)), H)
    with pytest.raises(ValueError, match="not below the camera"):
        FISH.floor_to_pixel(np.zeros((1, 2)), H)
    with pytest.raises(ValueError, match="not below the camera"):
        FISH.pixel_to_floor(np.zeros((1, 2)), 3.0)


def test_pinhole_source_maps_a_fisheye_ray_to_the_pinhole_radius() -> None:
    """A fish-eye pixel at angle theta off axis is looked up at radius f' tan(theta) in the pinhole image."""
    mx, my = FISH.pinhole_source((320, 240), 100.0, (200.0, 150.0), math.radians(75.0))
    # pixel (259, 119) lies 99.5 px right of the axis, C[1] = 119.5 so 0.5 px above it
    du, dv = 259 - C[0], 119 - C[1]
    theta = math.hypot(du, dv) / FISH.focal
    scale = 100.0 * math.tan(theta) / math.hypot(du, dv)
    assert mx[119, 259] == pytest.approx(200.0 + scale * du) and my[119, 259] == pytest.approx(150.0 + scale * dv)


def test_pinhole_source_marks_rays_beyond_the_render() -> None:
    """Fish-eye pixels farther off axis than max_angle lie outside the pinhole image (-10)."""
    mx, my = FISH.pinhole_source((320, 240), 100.0, (200.0, 150.0), math.radians(40.0))
    far = math.hypot(0 - C[0], 0 - C[1]) / FISH.focal  # the corner, about 88 deg off axis
    assert far > math.radians(40.0) and mx[0, 0] == -10.0 and my[0, 0] == -10.0



def test_geometry_imports_only_numpy_and_the_shared_conventions() -> None:
    """nao_bt.geometry imports only numpy, the standard library's math and dataclasses, and nao_bt's shared modules."""
    tree = ast.parse(open(geometry.__file__).read())
    names = {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    names |= {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    assert names <= {"__future__", "math", "dataclasses", "numpy", "nao_bt.errors", "nao_bt.conventions"}

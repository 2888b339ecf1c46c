"""Rendered cameras: the fish-eye (or pinhole) ceiling camera, the Nao's head camera, and one-off views."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import cv2
import numpy as np
from nao_bt.sim._pybullet import pybullet as p

from nao_bt.conventions import IMAGE_HEIGHT, IMAGE_WIDTH
from nao_bt.errors import ConfigError
from nao_bt.geometry import PINHOLE, CeilingCameraModel, lens_angle, lens_radius

PoseProvider = Callable[[], tuple[np.ndarray, np.ndarray]]

#: Direction towards the light in the world frame (from above, a little from the south-east), [unit-less].
LIGHT_DIRECTION: tuple[float, float, float] = (0.4, -0.3, 1.0)

#: Where pybullet's TinyRenderer puts the optical axis of a W x H render, in pixel-centre coordinates
#: (pixel (i, j) centred at (i, j)): at (W/2, H/2 - 1), not at the symmetric ((W-1)/2, (H-1)/2). It samples
#: pixels at their corners, so the content sits +0.5 px in x and -0.5 px in y off the ideal model
#: (measured: +0.53, -0.54 px). The models below include this offset so they match the render exactly.
_TINY_OFFSET: tuple[float, float] = (0.5, -0.5)

#: The widest angle from the optical axis the intermediate pinhole render of the fish-eye covers, [rad].
_MAX_PINHOLE_THETA: float = math.radians(75.0)


def _check_size(size: tuple[int, int], where: str) -> tuple[int, int]:
    w, h = (int(v) for v in size)
    if w < 1 or h < 1:
        raise ConfigError(f"{where}: image size must be two positive integers, got {size}")
    return w, h


def rotation_matrix(quat: np.ndarray) -> np.ndarray:
    """Rotation matrix of a quaternion; its columns are the frame's x, y, z axes in the world.

    Args:
        quat: orientation (x, y, z, w), shape (4,).

    Returns:
        Shape (3, 3).
    """
    return np.asarray(p.getMatrixFromQuaternion([float(v) for v in quat]), dtype=float).reshape(3, 3)


def _get_image(client: int, view: list[float], proj: list[float], width: int, height: int, shadows: bool) -> np.ndarray:
    _, _, rgba, _, _ = p.getCameraImage(
        width,
        height,
        viewMatrix=view,
        projectionMatrix=proj,
        shadow=int(bool(shadows)),
        lightDirection=list(LIGHT_DIRECTION),
        renderer=p.ER_TINY_RENDERER,
        flags=p.ER_NO_SEGMENTATION_MASK,
        physicsClientId=client,
    )
    return np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3].copy()


@dataclass(frozen=True)
class RenderModel:
    """A moving body drawn from a model in a PyBullet client of its own (the Nao's articulated model).

    Attributes:
        client: the model's client.
        body: the model's body id there.
        sync: poses the model like the body it draws, now.
    """

    client: int
    body: int
    sync: Callable[[], None]


def grab(client: int, view: list[float], proj: list[float], width: int, height: int, shadows: bool = False,
         segmentation: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """One TinyRenderer render: RGB (h, w, 3) uint8, depth buffer (h, w) float32, body ids (h, w) int64 or None.

    Depth buffers of renders with the same view and projection matrices are comparable across clients.
    """
    _, _, rgba, depth, seg = p.getCameraImage(
        width, height, viewMatrix=view, projectionMatrix=proj, shadow=int(bool(shadows)),
        lightDirection=list(LIGHT_DIRECTION), renderer=p.ER_TINY_RENDERER,
        flags=0 if segmentation else p.ER_NO_SEGMENTATION_MASK, physicsClientId=client)
    rgb = np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3]
    z = np.asarray(depth, dtype=np.float32).reshape(height, width)
    ids = np.asarray(seg, dtype=np.int64).reshape(height, width) if segmentation else None
    return rgb, z, ids


def depth_merge(layers: list[tuple[np.ndarray, np.ndarray, np.ndarray]]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Renders of the same view in different clients, combined pixel by pixel: the nearest drawn body wins.

    Args:
        layers: (rgb (h, w, 3), depth (h, w), ids (h, w)) per render; ids < 0 where nothing was drawn.

    Returns:
        The combined (rgb, depth, ids); ids say only whether something was drawn (>= 0), not which body.
    """
    if len(layers) == 1:
        return layers[0]
    rgb, z, ids = (a.copy() for a in layers[0])
    for rgb2, z2, ids2 in layers[1:]:
        take = (ids2 >= 0) & ((ids < 0) | (z2 < z))
        rgb[take], z[take], ids[take] = rgb2[take], z2[take], ids2[take]
    return rgb, z, ids


def _render_with(client: int, overlays: list[RenderModel], view: list[float], proj: list[float], width: int,
                 height: int, shadows: bool) -> np.ndarray:
    """RGB render of a client with the overlays' models drawn in by depth, (h, w, 3) uint8."""
    if not overlays:
        return _get_image(client, view, proj, width, height, shadows)
    layers = [grab(client, view, proj, width, height, shadows)]
    for model in overlays:
        model.sync()
        layers.append(grab(model.client, view, proj, width, height, False))
    rgb = depth_merge(layers)[0]
    return np.ascontiguousarray(rgb)


def render_view(
    client: int,
    eye: np.ndarray,
    target: np.ndarray,
    up: np.ndarray,
    fov_deg: float,
    width: int = IMAGE_WIDTH,
    height: int = IMAGE_HEIGHT,
    near: float = 0.02,
    far: float = 20.0,
    aspect: float | None = None,
    shadows: bool = False,
) -> np.ndarray:
    """Render a pinhole view from any pose with the TinyRenderer (no segmentation mask).

    Args:
        client: pybullet physics client id.
        eye: camera position, shape (3,), [m].
        target: a point on the optical axis, shape (3,), [m].
        up: the world direction that appears up in the image, shape (3,).
        fov_deg: vertical field of view, [deg].
        width: image width, [px].
        height: image height, [px].
        near: near clipping distance, [m].
        far: far clipping distance, [m].
        aspect: horizontal/vertical extent ratio of the view; None means width / height (square pixels).
        shadows: render shadows (about twice as slow).

    Returns:
        RGB image, shape (height, width, 3), uint8, row 0 at the top.
    """
    view = p.computeViewMatrix([float(v) for v in eye], [float(v) for v in target], [float(v) for v in up])
    proj = p.computeProjectionMatrixFOV(float(fov_deg), float(aspect or width / height), float(near), float(far))
    return _get_image(client, view, proj, int(width), int(height), shadows)


# ---------------------------------------------------------------------------------------- ceiling camera
@dataclass(frozen=True)
class CeilingCameraConfig:
    """The ceiling camera above the room centre, looking straight down, image up = north.

    Attributes:
        model: "fisheye" (equidistant, r = f * theta, like the paper's camera) or "pinhole".
        height: camera height above the floor, [m].
        fov_deg: horizontal field of view of the output image, [deg]; None chooses the widest
            focal length that still shows the whole room floor (with `margin`).
        margin: fraction of the image half-size left around the floor when fitting, [1].
        rate_hz: frame rate, [Hz].
        image_size: output (width, height), [px].
        render_px_per_rad: fisheye only: focal length of the wide intermediate pinhole render, [px/rad]
            (its resolution at the image centre; the render's pixel count, and cost, grow with its square).
        near: near clipping distance, [m].
        far: far clipping distance, [m].
        shadows: render shadows (about twice as slow; off by default).
    """

    model: str = "fisheye"
    height: float = 2.7  # [m]
    fov_deg: float | None = None  # [deg]
    margin: float = 0.02  # [1]
    rate_hz: float = 10.0  # [Hz]
    image_size: tuple[int, int] = (IMAGE_WIDTH, IMAGE_HEIGHT)  # [px]
    render_px_per_rad: float = 100.0  # [px/rad]
    near: float = 0.1  # [m]
    far: float = 10.0  # [m]
    shadows: bool = False

    def __post_init__(self) -> None:
        if self.model not in ("fisheye", "pinhole"):
            raise ConfigError(f"ceiling_camera.model: expected 'fisheye' or 'pinhole', got {self.model!r}")
        for name in ("height", "rate_hz", "render_px_per_rad", "near", "far"):
            if not getattr(self, name) > 0:
                raise ConfigError(f"ceiling_camera.{name}: expected a number > 0, got {getattr(self, name)!r}")
        if self.fov_deg is not None and not 0 < self.fov_deg < (360.0 if self.model == "fisheye" else 170.0):
            raise ConfigError(f"ceiling_camera.fov_deg: expected a field of view in (0, 170) deg, got {self.fov_deg}")
        if not 0 <= self.margin < 0.5:
            raise ConfigError(f"ceiling_camera.margin: expected a fraction in [0, 0.5), got {self.margin}")
        if not self.far > self.near:
            raise ConfigError(f"ceiling_camera.far: expected > near {self.near}, got {self.far}")
        _check_size(self.image_size, "ceiling_camera.image_size")


class CeilingCamera:
    """Camera at (0, 0, height) looking down: image +x = world +X, image +y = world -Y.

    Pixel coordinates put the centre of pixel (column i, row j) at (i, j); the optical axis is at
    ((w-1)/2, (h-1)/2) for the fish-eye and at (w/2, h/2 - 1) for the pinhole (where the TinyRenderer
    puts it). The projection is ``camera_model`` (nao_bt.geometry.CeilingCameraModel): a point at angle
    theta from the axis maps to the radius r = f * theta (fisheye) or r = f * tan(theta) (pinhole).

    The fish-eye image is made by rendering a wide pinhole view once per frame and remapping it with
    maps computed once (cv2.remap); rays more than 75 deg off axis (the image corners) stay black.

    Attributes:
        config: the configuration.
        room_size: (W, D) of the room, [m].
        position: camera position, shape (3,), [m].
        focal: f of the output model, [px/rad] (fisheye) or [px] (pinhole).
        camera_model: the image's projection (lens model, focal, optical axis, height).
        fov_deg: horizontal field of view of the output image, [deg].
        floor_visible: True when the whole room floor lies inside the image.
        period: time between frames, [s].
        overlays: bodies drawn from models in clients of their own (the robot), merged into every
            render by depth (they cast no shadows on the room).
    """

    def __init__(self, client: int, config: CeilingCameraConfig, room_size: tuple[float, float]) -> None:
        """Fit the model to the room and precompute the fish-eye maps.

        Args:
            client: pybullet physics client id.
            config: camera configuration.
            room_size: room width W (x) and depth D (y), [m].
        """
        self.client = client
        self.config = config
        self.overlays: list[RenderModel] = []
        w, d = (float(v) for v in room_size)
        if not (w > 0 and d > 0):
            raise ValueError(f"ceiling camera: room size must be positive, got {room_size}")
        self.room_size = (w, d)
        self.position = np.array([0.0, 0.0, float(config.height)])
        self._w, self._h = _check_size(config.image_size, "ceiling_camera.image_size")
        fisheye = config.model == "fisheye"
        # The fish-eye remap defines its own, symmetric, centre; the pinhole image is the render itself.
        self._c = np.array([(self._w - 1) / 2.0, (self._h - 1) / 2.0])
        if not fisheye:
            self._c += _TINY_OFFSET
        self.period = 1.0 / config.rate_hz
        if config.fov_deg is None:
            self.focal = self._fit_focal()
        else:
            half = math.radians(config.fov_deg) / 2.0
            self.focal = (self._w / 2.0) / float(lens_radius(config.model, half))
        half_w = (self._w / 2.0) / self.focal
        self.fov_deg = math.degrees(2.0 * float(lens_angle(config.model, half_w)))
        centre = (float(self._c[0]), float(self._c[1]))
        self.camera_model = CeilingCameraModel(config.model, float(self.focal), centre, float(config.height))
        uv = self.floor_to_pixel(self._floor_border())
        self.floor_visible = bool(
            np.all((uv[:, 0] >= -0.5) & (uv[:, 0] <= self._w - 0.5) & (uv[:, 1] >= -0.5) & (uv[:, 1] <= self._h - 0.5))
        )
        self._view = p.computeViewMatrix(self.position.tolist(), [0.0, 0.0, 0.0], [0.0, 1.0, 0.0])
        if fisheye:
            self._setup_fisheye()
        else:
            vfov = math.degrees(2.0 * float(lens_angle(PINHOLE, (self._h / 2.0) / self.focal)))
            self._proj = p.computeProjectionMatrixFOV(vfov, self._w / self._h, config.near, config.far)
            self._render_size = (self._w, self._h)
            self._render_focal = self.focal
            self._render_c = self._c.copy()

    def __repr__(self) -> str:
        return (
            f"CeilingCamera(model={self.config.model}, height={self.config.height} m, "
            f"fov={self.fov_deg:.1f} deg, focal={self.focal:.1f}, floor_visible={self.floor_visible}, "
            f"render={self._render_size[0]}x{self._render_size[1]})"
        )

    def _floor_border(self) -> np.ndarray:
        """Points along the border of the room floor, shape (1604, 2), [m]."""
        w, d = self.room_size
        s = np.linspace(-0.5, 0.5, 401)
        return np.concatenate(
            [np.stack([s * w, np.full_like(s, -d / 2)], 1), np.stack([s * w, np.full_like(s, d / 2)], 1),
             np.stack([np.full_like(s, -w / 2), s * d], 1), np.stack([np.full_like(s, w / 2), s * d], 1)]
        )

    def _fit_focal(self) -> float:
        """Largest f that keeps every point of the floor's border inside the (margin-shrunk) image."""
        unit_model = CeilingCameraModel(self.config.model, 1.0, (float(self._c[0]), float(self._c[1])),
                                        float(self.config.height))
        unit = unit_model.unit_offsets(self._floor_border(), 0.0)  # pixel offset per unit focal length
        keep = 1.0 - self.config.margin
        with np.errstate(divide="ignore"):
            fx = (self._w / 2.0 - 0.5) * keep / np.abs(unit[:, 0])
            fy = (self._h / 2.0 - 0.5) * keep / np.abs(unit[:, 1])
        return float(min(fx.min(), fy.min()))

    def floor_to_pixel(self, xy: np.ndarray, z: float = 0.0) -> np.ndarray:
        """Image position of world points on the horizontal plane at height z (scoring and drawing only).

        Args:
            xy: world positions, shape (n, 2), [m].
            z: height of the plane, [m] (0 = floor; use ~1.3 for the person's shirt).

        Returns:
            Pixel positions (x right, y down), shape (n, 2), [px].
        """
        return self.camera_model.floor_to_pixel(xy, z)

    def pixel_to_floor(self, uv: np.ndarray, z: float = 0.0) -> np.ndarray:
        """World point on the plane at height z seen at the given pixels (exact inverse of floor_to_pixel).

        Args:
            uv: pixel positions, shape (n, 2), [px].
            z: height of the plane, [m].

        Returns:
            World positions, shape (n, 2), [m]; nan for fish-eye pixels 90 deg or more off axis.
        """
        return self.camera_model.pixel_to_floor(uv, z)

    def _setup_fisheye(self) -> None:
        fp = float(self.config.render_px_per_rad)
        tx = min((self._w / 2.0) / self.focal, _MAX_PINHOLE_THETA)
        ty = min((self._h / 2.0) / self.focal, _MAX_PINHOLE_THETA)
        wr = 2 * int(math.ceil(fp * lens_radius(PINHOLE, tx)))
        hr = 2 * int(math.ceil(fp * lens_radius(PINHOLE, ty)))
        self._render_size = (wr, hr)
        self._render_focal = fp
        self._render_c = np.array([(wr - 1) / 2.0 + _TINY_OFFSET[0], (hr - 1) / 2.0 + _TINY_OFFSET[1]])
        vfov = math.degrees(2.0 * float(lens_angle(PINHOLE, (hr / 2.0) / fp)))
        self._proj = p.computeProjectionMatrixFOV(vfov, wr / hr, self.config.near, self.config.far)
        render_c = (float(self._render_c[0]), float(self._render_c[1]))
        mx, my = self.camera_model.pinhole_source((self._w, self._h), fp, render_c, _MAX_PINHOLE_THETA)
        self._maps = cv2.convertMaps(mx.astype(np.float32), my.astype(np.float32), cv2.CV_16SC2)

    @property
    def render_size(self) -> tuple[int, int]:
        """(width, height) of the pinhole render behind the image, [px]."""
        return self._render_size

    @property
    def view_matrix(self) -> list[float]:
        """pybullet view matrix of the render (16 floats, column-major)."""
        return list(self._view)

    @property
    def projection_matrix(self) -> list[float]:
        """pybullet projection matrix of the render behind the image (16 floats, column-major)."""
        return list(self._proj)

    def render_wide(self) -> np.ndarray:
        """The pinhole render behind the image (the fish-eye's intermediate view, or the pinhole image).

        Returns:
            RGB image, shape (render height, render width, 3), uint8.
        """
        wr, hr = self._render_size
        return _render_with(self.client, self.overlays, self._view, self._proj, wr, hr, self.config.shadows)

    def remap(self, wide: np.ndarray) -> np.ndarray:
        """Turn an intermediate pinhole render into the fish-eye image (identity for the pinhole model).

        Args:
            wide: image from render_wide.

        Returns:
            RGB image, shape (height, width, 3), uint8.
        """
        if self.config.model != "fisheye":
            return wide
        return cv2.remap(wide, self._maps[0], self._maps[1], cv2.INTER_LINEAR,
                         borderMode=cv2.BORDER_CONSTANT, borderValue=(0, 0, 0))

    def remap_region(self, wide: np.ndarray, out: np.ndarray, rect: tuple[int, int, int, int]) -> None:
        """Redo ``remap`` in place for the image pixels that read any pixel of ``rect`` of the render.

        Every other pixel of ``out`` is left as it is: with ``out = remap(old)`` and ``wide`` differing
        from ``old`` only inside ``rect``, ``out`` becomes exactly ``remap(wide)``.

        Args:
            wide: the new intermediate render, shape (render height, render width, 3), uint8.
            out: the fish-eye image to update, shape (height, width, 3), uint8.
            rect: (u0, u1, v0, v1), the changed pixels [u0, u1) x [v0, v1) of the render, [px].
        """
        if self.config.model != "fisheye":
            u0, u1, v0, v1 = rect
            out[v0:v1, u0:u1] = wide[v0:v1, u0:u1]
            return
        lo, hi = self._region_tables()
        u0, u1, v0, v1 = rect
        t = self._REGION_TILE
        tiles = (slice(max(v0, 0) // t, (max(v1, 1) - 1) // t + 1), slice(max(u0, 0) // t, (max(u1, 1) - 1) // t + 1))
        x0, y0 = lo[0][tiles].min(), lo[1][tiles].min()
        x1, y1 = hi[0][tiles].max(), hi[1][tiles].max()
        if x0 > x1 or y0 > y1:
            return  # no image pixel reads this part of the render
        m1, m2 = self._maps[0][y0:y1 + 1, x0:x1 + 1], self._maps[1][y0:y1 + 1, x0:x1 + 1]
        out[y0:y1 + 1, x0:x1 + 1] = cv2.remap(wide, m1, m2, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT,
                                              borderValue=(0, 0, 0))

    #: Side of the render's tiles in remap_region's tables, [px].
    _REGION_TILE: int = 8

    def _region_tables(self) -> tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]:
        """Per tile of the render: lowest (x, y) and highest (x, y) image pixel reading it (made once).

        An image pixel whose bilinear source starts at render pixel (a, b) reads (a..a+1, b..b+1).
        """
        if getattr(self, "_tables", None) is None:
            wr, hr = self._render_size
            t = self._REGION_TILE
            nx, ny = -(-wr // t), -(-hr // t)
            src = self._maps[0].astype(np.int64)  # (h, w, 2): integer source (a, b)
            ys, xs = np.mgrid[0:self._h, 0:self._w]
            lo = (np.full((ny, nx), self._w, np.int64), np.full((ny, nx), self._h, np.int64))
            hi = (np.full((ny, nx), -1, np.int64), np.full((ny, nx), -1, np.int64))
            for da in (0, 1):
                for db in (0, 1):
                    a, b = src[..., 0] + da, src[..., 1] + db
                    ok = (a >= 0) & (a < wr) & (b >= 0) & (b < hr)
                    ti, tj = b[ok] // t, a[ok] // t
                    np.minimum.at(lo[0], (ti, tj), xs[ok])
                    np.minimum.at(lo[1], (ti, tj), ys[ok])
                    np.maximum.at(hi[0], (ti, tj), xs[ok])
                    np.maximum.at(hi[1], (ti, tj), ys[ok])
            self._tables = (lo, hi)
        return self._tables

    def render(self) -> np.ndarray:
        """Render a frame.

        Returns:
            RGB image, shape (height, width, 3) = (240, 320, 3) by default, uint8.
        """
        return self.remap(self.render_wide())


# ---------------------------------------------------------------------------------------- head camera
@dataclass(frozen=True)
class HeadCameraConfig:
    """The Nao's top head camera (CameraTop frame: x is the optical axis, z is image up).

    Attributes:
        hfov_deg: horizontal field of view, [deg] (Nao V5 top camera).
        vfov_deg: vertical field of view, [deg].
        rate_hz: frame rate, [Hz].
        image_size: (width, height), [px].
        near: near clipping distance, [m].
        far: far clipping distance, [m].
        shadows: render shadows (about twice as slow; off by default).
    """

    hfov_deg: float = 60.9  # [deg]
    vfov_deg: float = 47.6  # [deg]
    rate_hz: float = 10.0  # [Hz]
    image_size: tuple[int, int] = (IMAGE_WIDTH, IMAGE_HEIGHT)  # [px]
    near: float = 0.03  # [m]
    far: float = 10.0  # [m]
    shadows: bool = False

    def __post_init__(self) -> None:
        for name in ("hfov_deg", "vfov_deg"):
            if not 0 < getattr(self, name) < 170:
                raise ConfigError(
                    f"head_camera.{name}: expected a field of view in (0, 170) deg, got {getattr(self, name)!r}"
                )
        for name in ("rate_hz", "near", "far"):
            if not getattr(self, name) > 0:
                raise ConfigError(f"head_camera.{name}: expected a number > 0, got {getattr(self, name)!r}")
        if not self.far > self.near:
            raise ConfigError(f"head_camera.far: expected > near {self.near}, got {self.far}")
        _check_size(self.image_size, "head_camera.image_size")


class HeadCamera:
    """Pinhole camera carried by a moving frame (the Nao's CameraTop link).

    Attributes:
        config: the configuration.
        period: time between frames, [s].
    """

    def __init__(self, client: int, pose_provider: PoseProvider, config: HeadCameraConfig) -> None:
        """Args:
        client: pybullet physics client id.
        pose_provider: returns the camera frame's (position (3,) [m], quaternion xyzw (4,)) in the world.
        config: camera configuration.
        """
        self.client = client
        self.config = config
        self._pose = pose_provider
        self._w, self._h = _check_size(config.image_size, "head_camera.image_size")
        self.period = 1.0 / config.rate_hz
        aspect = math.tan(math.radians(config.hfov_deg) / 2) / math.tan(math.radians(config.vfov_deg) / 2)
        self._proj = p.computeProjectionMatrixFOV(config.vfov_deg, aspect, config.near, config.far)

    def __repr__(self) -> str:
        c = self.config
        return f"HeadCamera({self._w}x{self._h}, fov={c.hfov_deg}x{c.vfov_deg} deg, {c.rate_hz} Hz)"

    def render(self) -> np.ndarray:
        """Render a frame from the provider's current pose.

        Returns:
            RGB image, shape (height, width, 3), uint8.
        """
        pos, quat = self._pose()
        eye = np.asarray(pos, dtype=float).reshape(3)
        rot = rotation_matrix(quat)
        view = p.computeViewMatrix(eye.tolist(), (eye + rot[:, 0]).tolist(), rot[:, 2].tolist())
        return _get_image(self.client, view, self._proj, self._w, self._h, self.config.shadows)

"""Ceiling-camera geometry in numpy: floor points and pixels for the equidistant fish-eye and the pinhole."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: The lens models: "fisheye" (equidistant, r = f theta) and "pinhole" (r = f tan theta).
FISHEYE: str = "fisheye"
PINHOLE: str = "pinhole"
CAMERA_MODELS: tuple[str, ...] = (FISHEYE, PINHOLE)

#: pixel_to_floor: rays are cut at this angle from the axis; fish-eye pixels at pi/2 or more see no floor, [rad].
PIXEL_TO_FLOOR_MAX_ANGLE: float = math.pi / 2 - 1e-9
#: floor_offset: pixels farther off axis count as seen at this angle (89 deg: 48 camera heights away), [rad].
FLOOR_OFFSET_MAX_ANGLE: float = 1.55
#: to_floor / from_floor: pixels farther off axis count as seen at this angle, [rad].
HEIGHT_SHIFT_MAX_ANGLE: float = math.pi / 2 - 1e-6

#: Image radii below this count as the optical axis, where a radial scale takes its limit, [1] or [px].
_AXIS_RADIUS: float = 1e-12


def lens_radius(model: str, theta: np.ndarray | float) -> np.ndarray | float:
    """Image radius per unit focal length of a ray at angle theta from the optical axis.

    Args:
        model: "fisheye" (r / f = theta) or "pinhole" (r / f = tan(theta)).
        theta: angle from the optical axis, [rad].

    Returns:
        r / f, [1], same shape as theta.
    """
    if model == FISHEYE:
        return theta
    if model == PINHOLE:
        return np.tan(theta)
    raise ValueError(f"lens model: expected one of {CAMERA_MODELS}, got {model!r}")


def lens_angle(model: str, r: np.ndarray | float) -> np.ndarray | float:
    """Angle from the optical axis of the ray seen at image radius r per unit focal length (inverse of lens_radius).

    Args:
        model: "fisheye" (theta = r / f) or "pinhole" (theta = atan(r / f)).
        r: image radius over focal length, [1].

    Returns:
        theta, [rad], same shape as r.
    """
    if model == FISHEYE:
        return r
    if model == PINHOLE:
        return np.arctan(r)
    raise ValueError(f"lens model: expected one of {CAMERA_MODELS}, got {model!r}")


def _radial_scale(num: np.ndarray, den: np.ndarray, on_axis: float) -> np.ndarray:
    """num / den, and ``on_axis`` (the ratio's limit) where den is (near) 0."""
    return np.where(den > _AXIS_RADIUS, num / np.maximum(den, _AXIS_RADIUS), on_axis)


@dataclass(frozen=True)
class CeilingCameraModel:
    """A camera at (0, 0, height) above the room centre looking straight down: image +x = world +X, +y = world -Y.

    A point at camera-relative (a, b) = (x, -y) and depth height - z, at the horizontal distance
    rho = hypot(a, b) from the foot point, is seen at the angle theta = atan2(rho, height - z) from
    the optical axis and at the image radius r = focal * lens_radius(model, theta) from ``centre``,
    in the direction (a, b). The same parameters are what a real installation measures once
    (checkerboard, tape measure): knowledge about the sensor, which the robot may use.

    World-frame methods (floor_to_pixel, pixel_to_floor) are for rendering, scoring and drawing;
    image-frame methods (floor_offset, floor_distance, floor_vector, to_floor, from_floor) are what
    perception and the tree use.

    Attributes:
        model: "fisheye" (equidistant) or "pinhole".
        focal: focal length, [px/rad] (fisheye) or [px] (pinhole).
        centre: image position of the optical axis (cx, cy), [px].
        height: camera height above the floor, [m].
    """

    model: str
    focal: float  # [px/rad] or [px]
    centre: tuple[float, float]  # [px]
    height: float  # [m]

    def __post_init__(self) -> None:
        if self.model not in CAMERA_MODELS:
            raise ValueError(f"camera model: expected 'fisheye' or 'pinhole', got {self.model!r}")
        if not (self.focal > 0 and self.height > 0):
            raise ValueError(f"camera model: focal and height must be > 0, got {self.focal}, {self.height}")

    def _depth(self, z: float) -> float:
        """Depth of the plane at height z below the camera, [m]; ValueError unless it is below the camera."""
        depth = float(self.height) - float(z)
        if not depth > 0:
            raise ValueError(f"camera model: plane z={z} m is not below the camera at {self.height} m")
        return depth

    # ------------------------------------------------------------------ world frame (rendering, scoring)
    def unit_offsets(self, xy: np.ndarray, z: float = 0.0) -> np.ndarray:
        """Image offsets from the optical axis per unit focal length of world points on the plane at height z.

        Args:
            xy: world positions, shape (n, 2) (or anything that reshapes to it), [m].
            z: height of the plane, [m].

        Returns:
            Offsets (x right, y down) over focal, shape (n, 2), [1].
        """
        pts = np.asarray(xy, dtype=float).reshape(-1, 2)
        a, b = pts[:, 0], -pts[:, 1]
        depth = self._depth(z)
        rho = np.hypot(a, b)
        scale = _radial_scale(lens_radius(self.model, np.arctan2(rho, depth)), rho, 1.0 / depth)
        return np.stack([a * scale, b * scale], 1)

    def floor_to_pixel(self, xy: np.ndarray, z: float = 0.0) -> np.ndarray:
        """Image position of world points on the horizontal plane at height z.

        Args:
            xy: world positions, shape (n, 2), [m].
            z: height of the plane, [m] (0 = floor).

        Returns:
            Pixel positions (x right, y down), shape (n, 2), [px].
        """
        return np.asarray(self.centre, dtype=float) + self.focal * self.unit_offsets(xy, z)

    def pixel_to_floor(self, uv: np.ndarray, z: float = 0.0) -> np.ndarray:
        """World point on the plane at height z seen at the given pixels (inverse of floor_to_pixel).

        Args:
            uv: pixel positions, shape (n, 2), [px].
            z: height of the plane, [m].

        Returns:
            World positions, shape (n, 2), [m]; nan for pixels 90 deg or more off axis (fish-eye).
        """
        q = (np.asarray(uv, dtype=float).reshape(-1, 2) - np.asarray(self.centre, dtype=float)) / self.focal
        depth = self._depth(z)
        r = np.hypot(q[:, 0], q[:, 1])
        theta = lens_angle(self.model, r)
        with np.errstate(invalid="ignore"):
            rho = np.where(theta < math.pi / 2, depth * np.tan(np.minimum(theta, PIXEL_TO_FLOOR_MAX_ANGLE)), np.nan)
        scale = _radial_scale(rho, r, depth)
        a, b = q[:, 0] * scale, q[:, 1] * scale
        return np.stack([0.0 + a, 0.0 - b], 1)  # the foot point is the world origin

    # ------------------------------------------------------------------ image frame (perception, tree)
    def floor_offset(self, uv: np.ndarray) -> np.ndarray:
        """Floor position, relative to the camera's foot point, of floor points seen at uv, in image axes.

        A floor point seen at the image radius r lies at rho = height tan(theta) from the foot point,
        theta = lens_angle(r / focal) (at most FLOOR_OFFSET_MAX_ANGLE), in the direction of its pixel.
        The axes are the image's (x right, y down), so distances are true floor distances.

        Args:
            uv: floor-point pixels, shape (n, 2) or (2,), [px].

        Returns:
            Floor offsets, same shape, [m].
        """
        q = np.asarray(uv, dtype=float) - np.asarray(self.centre, dtype=float)
        r = np.hypot(q[..., 0], q[..., 1])[..., None]
        h, f = float(self.height), float(self.focal)
        rho = h * np.tan(np.minimum(lens_angle(self.model, r / f), FLOOR_OFFSET_MAX_ANGLE))
        return q * _radial_scale(rho, r, h / f)

    def floor_vector(self, uv_from: np.ndarray, uv_to: np.ndarray) -> np.ndarray:
        """Floor displacement from one floor-point pixel to another, image axes, shape (2,), [m].

        Args:
            uv_from: start pixel, shape (2,), [px].
            uv_to: end pixel, shape (2,), [px].
        """
        a, b = np.asarray(uv_from, dtype=float).reshape(2), np.asarray(uv_to, dtype=float).reshape(2)
        return self.floor_offset(b) - self.floor_offset(a)

    def floor_distance(self, uv_a: np.ndarray, uv_b: np.ndarray) -> float:
        """Floor distance between two floor-point pixels, [m].

        Args:
            uv_a: one pixel, shape (2,), [px].
            uv_b: the other pixel, shape (2,), [px].
        """
        a = self.floor_offset(np.asarray(uv_a, float).reshape(2))
        b = self.floor_offset(np.asarray(uv_b, float).reshape(2))
        return float(np.hypot(*(a - b)))

    def _move_depth(self, uv: np.ndarray, depth_from: float, depth_to: float) -> np.ndarray:
        """Pixel of the point at depth depth_to on the vertical line through the point at depth_from seen at uv."""
        uv = np.asarray(uv, float)
        c = np.asarray(self.centre, float)
        q = (uv - c) / self.focal
        r = np.hypot(q[..., 0], q[..., 1])[..., None]
        theta = np.minimum(lens_angle(self.model, r), HEIGHT_SHIFT_MAX_ANGLE)
        # rho = depth_from tan(theta); the moved point is seen at atan(rho / depth_to). (unit_offsets writes the
        # same angle as atan2(rho, depth); the two differ in the last bit, and each keeps its callers' results.)
        r_new = lens_radius(self.model, np.arctan(depth_from * np.tan(theta) / depth_to))
        scale = _radial_scale(r_new, r, depth_from / depth_to)
        return c + self.focal * q * scale

    def to_floor(self, uv: np.ndarray, z: float) -> np.ndarray:
        """Image position of the floor point under a point at height z seen at uv.

        Args:
            uv: image positions, shape (n, 2) or (2,), [px].
            z: height of the seen points above the floor, [m], below the camera.

        Returns:
            Image positions of the floor points below them, same shape, [px].
        """
        if not z < self.height:
            raise ValueError(f"camera model: height z={z} m must be below the camera at {self.height} m")
        return self._move_depth(uv, self.height - z, self.height)

    def from_floor(self, uv0: np.ndarray, z: float) -> np.ndarray:
        """Inverse of ``to_floor``: where a point at height z above a floor point seen at uv0 appears.

        Args:
            uv0: image positions of floor points, shape (n, 2) or (2,), [px].
            z: height above the floor, [m], below the camera.

        Returns:
            Image positions, same shape, [px].
        """
        if not z < self.height:
            raise ValueError(f"camera model: height z={z} m must be below the camera at {self.height} m")
        return self._move_depth(uv0, self.height, self.height - z)

    # ------------------------------------------------------------------ rendering
    def pinhole_source(self, size: tuple[int, int], focal: float, centre: tuple[float, float],
                       max_angle: float) -> tuple[np.ndarray, np.ndarray]:
        """Where each pixel of this camera's image lies in a pinhole image of the same view (maps for cv2.remap).

        Args:
            size: (width, height) of this camera's image, [px].
            focal: focal length of the pinhole image, [px].
            centre: optical axis in the pinhole image (cx, cy), [px].
            max_angle: rays farther than this from the axis are outside the pinhole image, [rad].

        Returns:
            (x, y) positions in the pinhole image, each shape (height, width), [px]; -10 outside it.
        """
        w, h = size
        u, v = np.meshgrid(np.arange(w, dtype=float), np.arange(h, dtype=float))
        du, dv = u - self.centre[0], v - self.centre[1]
        r = np.hypot(du, dv)
        theta = lens_angle(self.model, r / self.focal)
        ok = theta < max_angle
        tan_theta = lens_radius(PINHOLE, np.minimum(theta, max_angle))
        ratio = _radial_scale(tan_theta, r, 1.0 / self.focal)
        cx, cy = centre
        return np.where(ok, cx + focal * ratio * du, -10.0), np.where(ok, cy + focal * ratio * dv, -10.0)

"""Overlays: sonar cones tinted by reading, the active behaviour-tree leaf as a label, and trajectories."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Any

import meshcat.geometry as mg
import numpy as np

from nao_bt.conventions import SONAR_RANGE_MAX, SONAR_RANGE_MIN
from nao_bt.model.obstacle import normalize_sonar
from nao_bt.viz.canvas import Canvas
from nao_bt.viz.frame import VizFrame
from nao_bt.viz.map_layer import segments_object
from nao_bt.viz.scene import Part, material, transform

# ----------------------------------------------------------------------------------------------
# Sonar cones
# ----------------------------------------------------------------------------------------------

#: Cone tints: an obstacle inside the reflex zone, inside the reliable band, or nothing near, RGB in [0, 1].
SONAR_BANDS: dict[str, tuple[float, float, float]] = {
    "near": (1.0, 0.15, 0.1),
    "mid": (1.0, 0.85, 0.1),
    "far": (0.2, 0.85, 0.3),
}
#: Normalized reading (nao_bt.model.obstacle.normalize_sonar) under which a cone is "near" (about 0.42 m).
NEAR_READING: float = 0.25


def sonar_band(distance_m: float) -> str:
    """Which tint a reading gets: 'near' (reflex zone), 'mid' (0.42..0.8 m) or 'far' (nothing within 0.8 m)."""
    s = float(normalize_sonar(distance_m))
    if s <= NEAR_READING:
        return "near"
    return "mid" if s < 1.0 else "far"


def fan_geometry(half_angle: float, segments: int = 12) -> mg.TriangularMeshGeometry:
    """A flat circular sector of unit radius in the x-y plane, centred on +x.

    Args:
        half_angle: half the opening angle, [rad].
        segments: triangles in the fan.
    """
    a = np.linspace(-half_angle, half_angle, segments + 1)
    verts = np.vstack([[0.0, 0.0, 0.0], np.column_stack([np.cos(a), np.sin(a), np.zeros_like(a)])])
    faces = np.array([[0, i, i + 1] for i in range(1, segments + 1)])
    return mg.TriangularMeshGeometry(verts, faces)


@dataclass(frozen=True)
class SonarStyle:
    """Where the sonar cones are drawn when the URDF has no US1/US3 frames, and how wide.

    Attributes:
        half_angle: half the cone opening, [rad] (the Nao's sonars cover about 60 deg).
        fallback_offset: (x, y, z) of the left sonar on the torso, [m] (the right one mirrors y).
        fallback_yaw: outward turn of the left sonar, [rad] (the right one mirrors it).
        opacity: cone opacity, [1].
    """

    half_angle: float = math.radians(30.0)  # [rad]
    fallback_offset: tuple[float, float, float] = (0.054, 0.034, 0.07)  # [m]
    fallback_yaw: float = math.radians(20.0)  # [rad]
    opacity: float = 0.35  # [1]


class SonarLayer:
    """Draws ``robot/links/<frame>/sonar_left`` and ``sonar_right``: fans as long as the reading, tinted by band.

    The left cone hangs on the URDF's US3 frame and the right on US1 (Nao naming; index 0 = left as in
    docs/interfaces.md), or on the torso at a fixed offset when those frames are missing.
    """

    def __init__(self, link_names: tuple[str, ...], base_link: str, style: SonarStyle | None = None) -> None:
        self.style = style or SonarStyle()
        s = self.style
        ox, oy, oz = s.fallback_offset
        self.mounts: dict[str, tuple[str, np.ndarray]] = {}
        for side, frame, sign in (("left", "US3", 1.0), ("right", "US1", -1.0)):
            if frame in link_names:
                self.mounts[side] = (frame, np.eye(4))
            else:
                self.mounts[side] = (base_link, transform(ox, sign * oy, oz, sign * s.fallback_yaw))
        self._band: dict[str, str | None] = {"left": None, "right": None}

    def path(self, side: str) -> str:
        """Scene path of one cone's group."""
        return f"robot/links/{self.mounts[side][0]}/sonar_{side}"

    def parts(self) -> list[Part]:
        """One fan per band per side (paths relative to the scene root)."""
        out = []
        for side in ("left", "right"):
            for band, rgb in SONAR_BANDS.items():
                mesh = mg.Mesh(fan_geometry(self.style.half_angle), material(rgb, self.style.opacity))
                out.append(Part(f"{self.path(side)}/{band}", mesh, np.eye(4)))
        return out

    def draw(self, canvas: Canvas, frame: VizFrame) -> None:
        """Scale each cone to its reading and show the matching tint (hidden without readings)."""
        for i, side in enumerate(("left", "right")):
            path = self.path(side)
            if frame.sonar_m is None:
                canvas.show(path, False)
                continue
            d = float(np.clip(frame.sonar_m[i], SONAR_RANGE_MIN, SONAR_RANGE_MAX))
            m = self.mounts[side][1].copy()
            m[:3, :2] *= d
            canvas.show(path, True)
            canvas.move(path, m)
            band = sonar_band(float(frame.sonar_m[i]))
            for b in SONAR_BANDS:
                canvas.show(f"{path}/{b}", b == band)


# ----------------------------------------------------------------------------------------------
# Behaviour-tree leaf label
# ----------------------------------------------------------------------------------------------


class TextTexture(mg.Texture):
    """meshcat's ``_text`` texture: the viewer draws ``text`` onto a 256 x 256 canvas.

    Attributes:
        text: the string.
        font_size: font size, [px of the canvas].
        font_face: CSS font family.
    """

    def __init__(self, text: str, font_size: int = 64, font_face: str = "sans-serif") -> None:
        super().__init__()
        self.text = text
        self.font_size = font_size
        self.font_face = font_face

    def lower(self, object_data: Any) -> dict[str, Any]:
        return {"uuid": self.uuid, "type": "_text", "text": self.text, "font_size": self.font_size,
                "font_face": self.font_face}


class SpriteMaterial(mg.Material):
    """three.js SpriteMaterial showing a texture (a label that always faces the camera)."""

    def __init__(self, texture: mg.Texture, color: int = 0xFFFFFF) -> None:
        super().__init__()
        self.texture = texture
        self.color = color

    def lower(self, object_data: Any) -> dict[str, Any]:
        return {"uuid": self.uuid, "type": "SpriteMaterial", "color": self.color, "transparent": True,
                "depthTest": False, "map": self.texture.lower_in_object(object_data)}


class Sprite(mg.Object):
    """three.js Sprite (its geometry is ignored by the loader; a tiny box satisfies meshcat's format)."""

    _type = "Sprite"


def label_object(text: str) -> Sprite:
    """A camera-facing text label (black text on a transparent background)."""
    return Sprite(mg.Box([0.01, 0.01, 0.01]), SpriteMaterial(TextTexture(text)))


def _safe(name: str) -> str:
    """A scene-path-safe version of a leaf name."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name) or "_"


class LabelLayer:
    """Shows the active behaviour-tree leaf above the robot (``label/<leaf>``, one label per leaf seen).

    Attributes:
        height: label height above the floor, [m].
        size: label width and height, [m].
    """

    def __init__(self, height: float = 0.85, size: float = 1.2) -> None:
        self.height = height
        self.size = size
        self._made: set[str] = set()
        self._shown: str | None = None

    def draw(self, canvas: Canvas, frame: VizFrame) -> None:
        """Follow the robot; create the leaf's label the first time it is active, show only it."""
        if frame.robot_pose is None or not frame.active_leaf:
            canvas.show("label", False)
            return
        canvas.show("label", True)
        m = transform(frame.robot_pose[0], frame.robot_pose[1], self.height)
        m[:3, :3] *= self.size
        canvas.move("label", m)
        key = _safe(frame.active_leaf)
        if key not in self._made:
            canvas.put(f"label/{key}", label_object(frame.active_leaf))
            self._made.add(key)
        if key != self._shown:
            if self._shown is not None:
                canvas.show(f"label/{self._shown}", False)
            canvas.show(f"label/{key}", True)
            self._shown = key


# ----------------------------------------------------------------------------------------------
# Trajectories
# ----------------------------------------------------------------------------------------------

#: Trail colours, RGB in [0, 1]: ground truth saturated, estimates lighter.
TRAIL_RGB: dict[str, tuple[float, float, float]] = {
    "robot_truth": (0.05, 0.2, 0.85),
    "robot_estimate": (0.45, 0.75, 1.0),
    "person_truth": (0.75, 0.3, 0.0),
    "person_estimate": (1.0, 0.85, 0.35),
}
#: Trail heights above the floor, [m] (estimates slightly higher so both stay visible).
TRAIL_Z: dict[str, float] = {"robot_truth": 0.02, "robot_estimate": 0.024, "person_truth": 0.028,
                             "person_estimate": 0.032}


def weighted_mean(hyps: np.ndarray | None, weights: np.ndarray | None) -> np.ndarray | None:
    """The weighted mean of hypotheses (the estimate drawn as a trail), shape (2,), [m], or None."""
    if hyps is None or len(hyps) == 0:
        return None
    w = np.ones(len(hyps)) if weights is None else np.clip(weights, 0.0, None)
    total = float(w.sum())
    return hyps.mean(axis=0) if total <= 0 else (w[:, None] * hyps).sum(axis=0) / total


class TrajectoryLayer:
    """Trails of robot and person, ground truth and estimate, under ``traj/<name>/c<k>``.

    Points closer than ``min_step`` to the last one are dropped; every ``chunk_s`` the new points
    are sent as one more polyline chunk, so a long run sends each point once.

    Attributes:
        chunk_s: time between chunks, [s].
        min_step: smallest distance between kept points, [m].
        chunks: chunks sent per trail.
    """

    def __init__(self, chunk_s: float = 1.0, min_step: float = 0.01) -> None:
        self.chunk_s = chunk_s
        self.min_step = min_step
        self._points: dict[str, list[tuple[float, float]]] = {k: [] for k in TRAIL_RGB}
        self._last_point: dict[str, tuple[float, float] | None] = {k: None for k in TRAIL_RGB}
        self.chunks: dict[str, int] = {k: 0 for k in TRAIL_RGB}
        self._last_flush = -np.inf

    def add(self, frame: VizFrame) -> None:
        """Append the frame's positions to the trails."""
        samples = {
            "robot_truth": None if frame.robot_pose is None else frame.robot_pose[:2],
            "robot_estimate": weighted_mean(frame.robot_hyps, frame.robot_hyp_weights),
            "person_truth": None if frame.person_pose is None else frame.person_pose[:2],
            "person_estimate": weighted_mean(frame.person_hyps, frame.person_hyp_weights),
        }
        for name, p in samples.items():
            if p is None:
                continue
            pt = (float(p[0]), float(p[1]))
            last = self._points[name][-1] if self._points[name] else self._last_point[name]
            if last is None or math.hypot(pt[0] - last[0], pt[1] - last[1]) >= self.min_step:
                self._points[name].append(pt)

    def draw(self, canvas: Canvas, frame: VizFrame, clock: float, force: bool = False) -> None:
        """Add the frame's positions; every ``chunk_s`` (or when forced) send the new points as chunks."""
        self.add(frame)
        if not force and clock - self._last_flush < self.chunk_s:
            return
        self._last_flush = clock
        for name, pts in self._points.items():
            start = self._last_point[name]
            line = ([start] if start is not None else []) + pts
            if len(line) < 2:
                continue
            xyz = np.column_stack([np.asarray(line, float), np.full(len(line), TRAIL_Z[name])])
            seg = np.repeat(xyz, 2, axis=0)[1:-1]
            rgb = np.tile(np.asarray(TRAIL_RGB[name], np.float32), (len(seg), 1))
            canvas.put(f"traj/{name}/c{self.chunks[name]:05d}", segments_object(seg, rgb))
            self.chunks[name] += 1
            self._last_point[name] = line[-1]
            self._points[name] = []

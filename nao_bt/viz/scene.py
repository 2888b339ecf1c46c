"""Scene geometry as meshcat objects: room, furniture, objects, the person and the Nao from its URDF."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import meshcat.geometry as mg
import numpy as np

from nao_bt.errors import ConfigError

#: three.js texture wrap mode RepeatWrapping.
_REPEAT = 1000
#: The person's shirt colour the ceiling tracker looks for (docs/interfaces.md).
SHIRT_RGB: tuple[float, float, float] = (1.0, 0.45, 0.0)


def rgb_hex(rgb: Sequence[float]) -> int:
    """0xRRGGBB of a colour with components in [0, 1]."""
    r, g, b = (int(round(255 * min(1.0, max(0.0, float(c))))) for c in rgb[:3])
    return (r << 16) | (g << 8) | b


def material(rgb: Sequence[float], opacity: float = 1.0, texture: Path | None = None,
             repeat: tuple[float, float] = (1.0, 1.0)) -> mg.MeshPhongMaterial:
    """A Phong material of the given colour (optionally semi-transparent and textured).

    Args:
        rgb: colour, components in [0, 1].
        opacity: 1 opaque .. 0 invisible, [1].
        texture: a PNG (or JPEG) file multiplied with the colour, or None.
        repeat: how often the texture repeats across a face (u, v).

    Returns:
        The material.
    """
    tex = None
    if texture is not None:
        try:
            data = Path(texture).read_bytes()
        except OSError as exc:
            raise ConfigError(f"{texture}: cannot read texture ({exc})") from exc
        tex = mg.ImageTexture(mg.PngImage(data), wrap=[_REPEAT, _REPEAT], repeat=[float(repeat[0]), float(repeat[1])])
    return mg.MeshPhongMaterial(color=rgb_hex(rgb), opacity=float(opacity), map=tex, reflectivity=0.2)


def transform(x: float = 0.0, y: float = 0.0, z: float = 0.0, yaw: float = 0.0) -> np.ndarray:
    """A 4x4 transform: rotation ``yaw`` [rad] about Z, then translation (x, y, z) [m]."""
    c, s = math.cos(yaw), math.sin(yaw)
    m = np.eye(4)
    m[:2, :2] = [[c, -s], [s, c]]
    m[:3, 3] = (x, y, z)
    return m


#: Turns meshcat's cylinder axis (+Y, three.js convention) onto +Z (URDF and world convention).
Y_TO_Z = np.array([[1.0, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]])


@dataclass(frozen=True)
class Part:
    """One drawable piece: an object placed at a fixed transform under some scene path.

    Attributes:
        name: path suffix under the owner's path.
        obj: the meshcat object (geometry + material).
        matrix: 4x4 placement relative to the owner, [m].
    """

    name: str
    obj: mg.Object
    matrix: np.ndarray


def box_part(name: str, size: Sequence[float], centre: Sequence[float], rgb: Sequence[float], yaw: float = 0.0,
             opacity: float = 1.0, texture: Path | None = None, repeat: tuple[float, float] = (1.0, 1.0)) -> Part:
    """A box of ``size`` (x, y, z) [m] centred at ``centre`` (x, y, z) [m], turned by ``yaw`` [rad]."""
    mesh = mg.Mesh(mg.Box([float(v) for v in size]), material(rgb, opacity, texture, repeat))
    return Part(name, mesh, transform(*centre, yaw=yaw))


def cylinder_part(name: str, radius: float, height: float, centre: Sequence[float], rgb: Sequence[float],
                  opacity: float = 1.0, texture: Path | None = None) -> Part:
    """An upright cylinder (axis +Z) of ``radius`` and ``height`` [m] centred at ``centre`` [m]."""
    mesh = mg.Mesh(mg.Cylinder(float(height), float(radius)), material(rgb, opacity, texture))
    return Part(name, mesh, transform(*centre) @ Y_TO_Z)


# ----------------------------------------------------------------------------------------------
# Room, furniture, objects
# ----------------------------------------------------------------------------------------------


def room_parts(room: Any, wall_opacity: float = 0.35) -> list[Part]:
    """Floor and four walls of a nao_bt.sim.config.RoomConfig (walls see-through so the room stays visible).

    Args:
        room: the room (width, depth, wall_height, wall_thickness, colours, textures, texture_tile).
        wall_opacity: opacity of the walls, [1].

    Returns:
        Parts in world coordinates.
    """
    w, d, h, t = room.width, room.depth, room.wall_height, room.wall_thickness
    tile = max(float(getattr(room, "texture_tile", 1.0)), 1e-3)
    parts = [box_part("floor", (w, d, 0.01), (0.0, 0.0, -0.005), room.floor_colour,
                      texture=room.floor_texture, repeat=(w / tile, d / tile))]
    walls = {"north": ((w + 2 * t, t, h), (0.0, d / 2 + t / 2, h / 2)),
             "south": ((w + 2 * t, t, h), (0.0, -d / 2 - t / 2, h / 2)),
             "east": ((t, d, h), (w / 2 + t / 2, 0.0, h / 2)),
             "west": ((t, d, h), (-w / 2 - t / 2, 0.0, h / 2))}
    for name, (size, centre) in walls.items():
        parts.append(box_part(f"wall_{name}", size, centre, room.wall_colour, opacity=wall_opacity,
                              texture=room.wall_texture, repeat=(max(size[0], size[1]) / tile, h / tile)))
    return parts


def furniture_boxes(f: Any) -> list[tuple[tuple[float, float, float], tuple[float, float, float]]]:
    """The boxes a piece of furniture is made of: (half extents, centre) in its frame, origin on the floor, [m].

    The same pieces as nao_bt.sim.builder.furniture_parts (which imports pybullet, so the viewer
    cannot call it; tests/test_viz.py checks the two agree): tables have a top and four legs,
    chairs a seat, four legs and a back, sofas and armchairs a seat, a back and two arms, boxes
    and shelves one solid. The back of a seat is on the local +y side.

    Args:
        f: a nao_bt.sim.config.FurnitureConfig (kind, size).

    Returns:
        The boxes; a cylinder returns no boxes (see furniture_parts).
    """
    from nao_bt.sim.config import seat_height  # pure geometry, no pybullet

    L, D, H = f.size
    if f.kind == "cylinder":
        return []
    if f.kind == "table":
        top, leg, inset = min(0.04, 0.2 * H), min(0.05, 0.2 * L, 0.2 * D), 0.03
        lx, ly, lh = L / 2 - inset - leg / 2, D / 2 - inset - leg / 2, (H - top) / 2
        return [((L / 2, D / 2, top / 2), (0.0, 0.0, H - top / 2))] + [
            ((leg / 2, leg / 2, lh), (sx * lx, sy * ly, lh)) for sx in (-1, 1) for sy in (-1, 1)]
    if f.kind == "chair":
        hs = seat_height("chair", H)
        slab, leg = 0.04, min(0.04, 0.15 * L)
        lx, ly, lh = L / 2 - leg / 2, D / 2 - leg / 2, (hs - slab) / 2
        return ([((L / 2, D / 2, slab / 2), (0.0, 0.0, hs - slab / 2))]
                + [((leg / 2, leg / 2, lh), (sx * lx, sy * ly, lh)) for sx in (-1, 1) for sy in (-1, 1)]
                + [((L / 2, 0.02, (H - hs) / 2), (0.0, D / 2 - 0.02, hs + (H - hs) / 2))])
    if f.kind in ("sofa", "armchair"):
        hs = seat_height(f.kind, H)
        back, arm = min(0.22, 0.3 * D), min(0.15, 0.2 * L)
        arm_h = min(H, hs + 0.2)
        return ([((L / 2 - arm, (D - back) / 2, hs / 2), (0.0, -back / 2, hs / 2)),
                 ((L / 2, back / 2, H / 2), (0.0, D / 2 - back / 2, H / 2))]
                + [((arm / 2, (D - back) / 2, arm_h / 2), (sx * (L / 2 - arm / 2), -back / 2, arm_h / 2))
                   for sx in (-1, 1)])
    return [((L / 2, D / 2, H / 2), (0.0, 0.0, H / 2))]


def furniture_parts(f: Any) -> list[Part]:
    """Drawable pieces of one piece of furniture, in its own frame (place it with ``transform(f.x, f.y, 0, f.yaw)``).

    Args:
        f: a nao_bt.sim.config.FurnitureConfig (kind, size, colour, texture).

    Returns:
        Parts relative to the furniture frame: the boxes of furniture_boxes, or one upright cylinder.
    """
    L, D, H = f.size
    if f.kind == "cylinder":
        return [cylinder_part("body", L / 2, H, (0, 0, H / 2), f.colour, texture=f.texture)]
    parts = []
    for i, (half, centre) in enumerate(furniture_boxes(f)):
        size = tuple(2 * h for h in half)
        parts.append(box_part(f"part{i}", size, centre, f.colour, texture=f.texture))
    return parts


def object_parts(o: Any) -> list[Part]:
    """One nao_bt.sim.config.ObjectConfig in its own frame (origin at its centre)."""
    length, depth, height = o.size
    if o.shape == "cylinder":
        return [cylinder_part("body", length / 2, height, (0, 0, 0), o.colour, texture=o.texture)]
    return [box_part("body", (length, depth, height), (0, 0, 0), o.colour, texture=o.texture)]


def person_parts(height: float = 1.7, legs: tuple[float, float, float] = (0.25, 0.27, 0.45),
                 head: tuple[float, float, float] = (0.93, 0.78, 0.65)) -> list[Part]:
    """A mannequin with the tracked orange shirt, origin on the floor between the feet, facing +x.

    Args:
        height: standing height, [m].
        legs: trousers colour, RGB in [0, 1].
        head: head colour (skin or hair), RGB in [0, 1].
    """
    s = height / 1.7
    skin = head
    return [
        box_part("leg_l", (0.12 * s, 0.11 * s, 0.8 * s), (0, 0.065 * s, 0.4 * s), legs),
        box_part("leg_r", (0.12 * s, 0.11 * s, 0.8 * s), (0, -0.065 * s, 0.4 * s), legs),
        box_part("shirt", (0.22 * s, 0.4 * s, 0.6 * s), (0, 0, 1.1 * s), SHIRT_RGB),
        Part("head", mg.Mesh(mg.Sphere(0.11 * s), material(skin)), transform(0, 0, 1.55 * s)),
    ]


# ----------------------------------------------------------------------------------------------
# The robot from its URDF
# ----------------------------------------------------------------------------------------------


def _axis_rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """4x4 rotation by ``angle`` [rad] about the unit vector ``axis`` (Rodrigues)."""
    x, y, z = axis
    c, s = math.cos(angle), math.sin(angle)
    C = 1.0 - c
    m = np.eye(4)
    m[:3, :3] = [[c + x * x * C, x * y * C - z * s, x * z * C + y * s],
                 [y * x * C + z * s, c + y * y * C, y * z * C - x * s],
                 [z * x * C - y * s, z * y * C + x * s, c + z * z * C]]
    return m


@dataclass(frozen=True)
class _Joint:
    """A URDF joint reduced to what forward kinematics needs."""

    name: str
    parent: str
    child: str
    kind: str
    origin: np.ndarray
    axis: np.ndarray
    mimic: str | None
    multiplier: float
    offset: float


class RobotModel:
    """The Nao (or any URDF of primitives) as meshcat parts plus fast forward kinematics.

    The URDF is parsed with yourdfpy; forward kinematics is a small loop over the joints in tree
    order (about 0.1 ms for the Nao's 36 joints, against 1.5 ms through yourdfpy's scene graph),
    checked against yourdfpy's ``get_transform`` in tests/test_viz.py.

    Attributes:
        path: the URDF file.
        base_link: the root link (the torso).
        joint_names: names of the joints that move (revolute, continuous, prismatic; mimics included).
        link_names: links that carry visuals or are sonar frames (the ones drawn or looked up).
        base_height: torso height above the floor that stands the zero posture's lowest point on z = 0, [m].
    """

    def __init__(self, urdf_path: str | Path) -> None:
        import yourdfpy

        self.path = Path(urdf_path)
        if not self.path.is_file():
            raise ConfigError(f"{self.path}: URDF file not found")
        try:
            urdf = yourdfpy.URDF.load(str(self.path), load_meshes=False, build_scene_graph=False,
                                      build_collision_scene_graph=False)
        except Exception as exc:  # yourdfpy raises many kinds (lxml, ValueError, KeyError)
            raise ConfigError(f"{self.path}: cannot parse URDF ({exc.__class__.__name__}: {exc})") from exc
        self._urdf = urdf
        robot = urdf.robot
        links = {link.name for link in robot.links}
        children = {j.child for j in robot.joints}
        roots = sorted(links - children)
        if len(roots) != 1:
            raise ConfigError(f"{self.path}: expected one root link, found {roots or 'none (a cycle)'}")
        self.base_link = roots[0]
        for j in robot.joints:
            if j.parent not in links or j.child not in links:
                raise ConfigError(f"{self.path}: joint '{j.name}' connects unknown link "
                                  f"'{j.parent if j.parent not in links else j.child}'")
        self._joints = self._ordered_joints(robot)
        self.joint_names = tuple(j.name for j in self._joints if j.kind != "fixed")
        self._materials = {m.name: m for m in robot.materials if m.name}
        self._parts = self._build_parts(robot)
        self.link_names = tuple(sorted({p[0] for p in self._parts} | {n for n in links if n.startswith("US")}))
        self.base_height = self._standing_height()

    def _ordered_joints(self, robot: Any) -> list[_Joint]:
        """Joints sorted parent-before-child."""
        by_parent: dict[str, list[Any]] = {}
        for j in robot.joints:
            by_parent.setdefault(j.parent, []).append(j)
        out: list[_Joint] = []
        stack = [self.base_link]
        while stack:
            link = stack.pop()
            for j in by_parent.get(link, []):
                axis = np.array(j.axis if j.axis is not None else (1.0, 0.0, 0.0), float)
                norm = np.linalg.norm(axis)
                mim = j.mimic
                out.append(_Joint(j.name, j.parent, j.child, j.type,
                                  np.array(j.origin if j.origin is not None else np.eye(4), float),
                                  axis / norm if norm > 0 else axis,
                                  None if mim is None else mim.joint,
                                  1.0 if mim is None or mim.multiplier is None else float(mim.multiplier),
                                  0.0 if mim is None or mim.offset is None else float(mim.offset)))
                stack.append(j.child)
        return out

    def _colour(self, mat: Any) -> tuple[float, float, float, float]:
        """RGBA of a visual's material (a named material resolves through the robot's materials)."""
        if mat is not None and mat.color is None and mat.name in self._materials:
            mat = self._materials[mat.name]
        if mat is None or mat.color is None:
            return (0.7, 0.7, 0.7, 1.0)
        r, g, b, a = (float(v) for v in mat.color.rgba)
        return (r, g, b, a)

    def _build_parts(self, robot: Any) -> list[tuple[str, Part]]:
        """(link name, Part) for every visual with a box, cylinder or sphere (meshes are skipped)."""
        out: list[tuple[str, Part]] = []
        for link in robot.links:
            for i, vis in enumerate(link.visuals):
                geom = vis.geometry
                origin = np.array(vis.origin if vis.origin is not None else np.eye(4), float)
                r, g, b, a = self._colour(vis.material)
                mat = mg.MeshPhongMaterial(color=rgb_hex((r, g, b)), opacity=a, reflectivity=0.3)
                if geom.box is not None:
                    obj, m = mg.Mesh(mg.Box([float(v) for v in geom.box.size]), mat), origin
                elif geom.cylinder is not None:
                    obj = mg.Mesh(mg.Cylinder(float(geom.cylinder.length), float(geom.cylinder.radius)), mat)
                    m = origin @ Y_TO_Z
                elif geom.sphere is not None:
                    obj, m = mg.Mesh(mg.Sphere(float(geom.sphere.radius)), mat), origin
                else:
                    continue
                out.append((link.name, Part(f"v{i}", obj, m)))
        return out

    def parts(self) -> list[tuple[str, Part]]:
        """(link name, Part placed relative to that link) for every drawable visual."""
        return list(self._parts)

    def link_transforms(self, joints: Mapping[str, float] | None = None) -> dict[str, np.ndarray]:
        """Forward kinematics: every link's 4x4 pose relative to the base link.

        Args:
            joints: joint name -> position ([rad] or [m]); missing joints are at 0, unknown names ignored,
                mimic joints follow their leader.

        Returns:
            link name -> 4x4 matrix in the base link's frame, [m].
        """
        q = dict(joints or {})
        out = {self.base_link: np.eye(4)}
        for j in self._joints:
            m = out[j.parent] @ j.origin
            if j.kind != "fixed":
                value = q.get(j.mimic, 0.0) * j.multiplier + j.offset if j.mimic else q.get(j.name, 0.0)
                if j.kind == "prismatic":
                    slide = np.eye(4)
                    slide[:3, 3] = j.axis * value
                    m = m @ slide
                elif value != 0.0:
                    m = m @ _axis_rotation(j.axis, value)
            out[j.child] = m
        return out

    def _standing_height(self) -> float:
        """Torso height that puts the lowest visual point of the zero posture on the floor, [m]."""
        poses = self.link_transforms({})
        lowest = math.inf
        for link, part in self._parts:
            m = poses[link] @ part.matrix
            geom = part.obj.geometry
            if isinstance(geom, mg.Box):
                half = np.array(geom.lengths, float) / 2
            elif isinstance(geom, mg.Cylinder):
                half = np.array([geom.radiusBottom, geom.height / 2, geom.radiusBottom], float)
            else:
                half = np.full(3, float(geom.radius))
            corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
            z = (corners @ m[:3, :3].T + m[:3, 3])[:, 2]
            lowest = min(lowest, float(z.min()))
        return -lowest if math.isfinite(lowest) else 0.0

    def __repr__(self) -> str:
        return (f"RobotModel({str(self.path)!r}, base={self.base_link!r}, {len(self.joint_names)} joints, "
                f"{len(self._parts)} visuals)")

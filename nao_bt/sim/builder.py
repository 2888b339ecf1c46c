"""Build the room, the furniture and the objects of a WorldConfig as PyBullet bodies.

Visual shapes are triangle meshes with texture coordinates (PyBullet's own box has poor UVs), so
every face shows its texture upright; collision shapes are plain boxes and cylinders.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from nao_bt.sim._pybullet import pybullet as p

from nao_bt.sim.config import FurnitureConfig, ObjectConfig, RoomConfig, seat_height

#: Furniture textures repeat every this many metres on each face, [m].
FURNITURE_TILE: float = 0.5
#: Largest edge of the pieces the floor and wall visuals are cut into, [m].
ROOM_TILE: float = 1.0
#: Facets of a cylinder mesh (visual and footprint).
CYLINDER_SEGMENTS: int = 20


@dataclass(frozen=True)
class Mesh:
    """A triangle mesh for createVisualShape(GEOM_MESH).

    Attributes:
        vertices: corner positions, shape (n, 3), [m].
        indices: triangle corner indices, shape (3 m,), counter-clockwise seen from outside.
        uvs: texture coordinates, shape (n, 2), [1] (repeat outside [0, 1]).
        normals: outward unit normals, shape (n, 3).
    """

    vertices: np.ndarray
    indices: np.ndarray
    uvs: np.ndarray
    normals: np.ndarray

    @staticmethod
    def merge(meshes: list["Mesh"]) -> "Mesh":
        """One mesh holding all the given ones."""
        offsets = np.cumsum([0] + [len(m.vertices) for m in meshes[:-1]])
        return Mesh(np.concatenate([m.vertices for m in meshes]),
                    np.concatenate([m.indices + o for m, o in zip(meshes, offsets)]),
                    np.concatenate([m.uvs for m in meshes]),
                    np.concatenate([m.normals for m in meshes]))


# Box faces: outward normal, then the directions of u (right) and v (up) as seen from outside.
_FACES = (
    ((1, 0, 0), (0, 1, 0), (0, 0, 1)),
    ((-1, 0, 0), (0, -1, 0), (0, 0, 1)),
    ((0, 1, 0), (-1, 0, 0), (0, 0, 1)),
    ((0, -1, 0), (1, 0, 0), (0, 0, 1)),
    ((0, 0, 1), (1, 0, 0), (0, 1, 0)),
    ((0, 0, -1), (1, 0, 0), (0, -1, 0)),
)


def box_mesh(half: tuple[float, float, float], centre: tuple[float, float, float] = (0.0, 0.0, 0.0),
             tile: float | None = None) -> Mesh:
    """A box with its texture on each face.

    Args:
        half: half extents along x, y, z, [m].
        centre: the box centre in the body frame, [m].
        tile: metres per texture repeat (None: each face shows the whole texture once).

    Returns:
        The mesh (24 vertices, 12 triangles).
    """
    h = np.asarray(half, float)
    verts, uvs, normals, idx = [], [], [], []
    corners = ((-1, -1), (1, -1), (1, 1), (-1, 1))
    for n, u, v in _FACES:
        n_, u_, v_ = (np.asarray(a, float) for a in (n, u, v))
        su, sv = float(np.abs(u_) @ h), float(np.abs(v_) @ h)  # half size of the face along u and v
        k = len(verts)
        for a, b in corners:
            verts.append(np.asarray(centre) + n_ * h + a * u_ * h + b * v_ * h)
            if tile is None:
                uvs.append(((a + 1) / 2, (1 + b) / 2))
            else:
                uvs.append(((a + 1) * su / tile, (1 + b) * sv / tile))
            normals.append(n_)
        idx += [k, k + 1, k + 2, k, k + 2, k + 3]
    return Mesh(np.array(verts), np.array(idx, np.int32), np.array(uvs), np.array(normals))


def cylinder_mesh(radius: float, half_height: float, centre: tuple[float, float, float] = (0.0, 0.0, 0.0),
                  segments: int = CYLINDER_SEGMENTS, tile: float | None = None) -> Mesh:
    """An upright cylinder whose side carries the texture once around (a label) and flat caps.

    Args:
        radius: [m].
        half_height: [m].
        centre: centre in the body frame, [m].
        segments: facets around.
        tile: metres per texture repeat (None: the texture wraps once around the side).

    Returns:
        The mesh.
    """
    c = np.asarray(centre, float)
    a = np.linspace(0.0, 2.0 * np.pi, segments + 1)
    ring = np.stack([np.cos(a), np.sin(a)], axis=1)
    verts, uvs, normals, idx = [], [], [], []
    for i in range(segments + 1):  # side: a strip, the seam duplicated for the texture
        x, y = radius * ring[i]
        u = a[i] / (2 * np.pi) if tile is None else a[i] * radius / tile
        verts += [c + (x, y, -half_height), c + (x, y, half_height)]
        vtop = 1.0 if tile is None else 2 * half_height / tile
        uvs += [(u, 0.0), (u, vtop)]
        normals += [(ring[i][0], ring[i][1], 0.0)] * 2
    for i in range(segments):
        k = 2 * i
        idx += [k, k + 2, k + 3, k, k + 3, k + 1]
    for sign in (1.0, -1.0):  # caps: a fan around a centre vertex
        k0 = len(verts)
        verts.append(c + (0.0, 0.0, sign * half_height))
        uvs.append((0.5, 0.5))
        normals.append((0.0, 0.0, sign))
        for i in range(segments):
            x, y = ring[i]
            verts.append(c + (radius * x, radius * y, sign * half_height))
            s = 0.5 if tile is None else radius / tile
            uvs.append((0.5 + s * x, 0.5 + s * y))
            normals.append((0.0, 0.0, sign))
        for i in range(segments):
            j, k = k0 + 1 + i, k0 + 1 + (i + 1) % segments
            idx += [k0, j, k] if sign > 0 else [k0, k, j]
    return Mesh(np.array(verts, float), np.array(idx, np.int32), np.array(uvs, float), np.array(normals, float))


def tiled_quad(corner: tuple[float, float, float], along: tuple[float, float, float],
               up: tuple[float, float, float], tile: float, piece: float | None = None) -> Mesh:
    """A flat rectangle cut into pieces, facing along ``along x up``, its texture repeating every ``tile``.

    Args:
        corner: one corner, [m].
        along: the edge from that corner that runs along the texture's u axis, [m].
        up: the edge along the texture's v axis, [m].
        tile: metres per texture repeat, [m].
        piece: largest piece edge, [m] (None: ROOM_TILE).

    Returns:
        The mesh, counter-clockwise seen from the side the normal points to.
    """
    c, a, b = (np.asarray(v, float) for v in (corner, along, up))
    la, lb = float(np.linalg.norm(a)), float(np.linalg.norm(b))
    size = ROOM_TILE if piece is None else piece
    na, nb = max(1, int(math.ceil(la / size - 1e-9))), max(1, int(math.ceil(lb / size - 1e-9)))
    ga, gb = np.meshgrid(np.linspace(0.0, 1.0, na + 1), np.linspace(0.0, 1.0, nb + 1), indexing="ij")
    verts = c + ga.reshape(-1, 1) * a + gb.reshape(-1, 1) * b
    uvs = np.stack([ga.reshape(-1) * la / tile, gb.reshape(-1) * lb / tile], axis=1)
    normal = np.cross(a, b)
    normal /= np.linalg.norm(normal)
    idx = []
    for i in range(na):
        for j in range(nb):
            k0, k1 = i * (nb + 1) + j, (i + 1) * (nb + 1) + j
            idx += [k0, k1, k1 + 1, k0, k1 + 1, k0 + 1]
    return Mesh(verts, np.array(idx, np.int32), uvs, np.tile(normal, (len(verts), 1)))


def furniture_parts(piece: FurnitureConfig) -> list[tuple[tuple[float, float, float], tuple[float, float, float]]]:
    """The boxes a piece of furniture is made of, in its own frame (origin on the floor).

    Args:
        piece: the furniture; size = (length along local x, depth along local y, height).

    Returns:
        A list of (half extents, centre), [m]. The back of seats is on the local +y side.
    """
    L, D, H = piece.size
    if piece.kind in ("box", "shelf"):
        return [((L / 2, D / 2, H / 2), (0.0, 0.0, H / 2))]
    if piece.kind == "table":
        top, leg, inset = min(0.04, 0.2 * H), min(0.05, 0.2 * L, 0.2 * D), 0.03
        parts = [((L / 2, D / 2, top / 2), (0.0, 0.0, H - top / 2))]
        lx, ly, lh = L / 2 - inset - leg / 2, D / 2 - inset - leg / 2, (H - top) / 2
        parts += [((leg / 2, leg / 2, lh), (sx * lx, sy * ly, lh)) for sx in (-1, 1) for sy in (-1, 1)]
        return parts
    if piece.kind == "chair":
        hs = seat_height("chair", H)
        slab, leg = 0.04, min(0.04, 0.15 * L)
        parts = [((L / 2, D / 2, slab / 2), (0.0, 0.0, hs - slab / 2))]
        lx, ly, lh = L / 2 - leg / 2, D / 2 - leg / 2, (hs - slab) / 2
        parts += [((leg / 2, leg / 2, lh), (sx * lx, sy * ly, lh)) for sx in (-1, 1) for sy in (-1, 1)]
        parts.append(((L / 2, 0.02, (H - hs) / 2), (0.0, D / 2 - 0.02, hs + (H - hs) / 2)))
        return parts
    if piece.kind in ("sofa", "armchair"):
        hs = seat_height(piece.kind, H)
        back, arm = min(0.22, 0.3 * D), min(0.15, 0.2 * L)
        arm_h = min(H, hs + 0.2)
        parts = [((L / 2 - arm, (D - back) / 2, hs / 2), (0.0, -back / 2, hs / 2)),
                 ((L / 2, back / 2, H / 2), (0.0, D / 2 - back / 2, H / 2))]
        parts += [((arm / 2, (D - back) / 2, arm_h / 2), (sx * (L / 2 - arm / 2), -back / 2, arm_h / 2))
                  for sx in (-1, 1)]
        return parts
    raise ValueError(f"no parts for furniture kind {piece.kind!r}")


def _quat(yaw: float) -> tuple[float, float, float, float]:
    """Quaternion (x, y, z, w) of a rotation about Z by yaw [rad]."""
    return (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))


class SceneBuilder:
    """Creates the static scene in one PyBullet client and remembers the body ids.

    Attributes:
        client: the PyBullet client id.
        floor: body id of the floor.
        walls: body ids of the four walls.
        furniture: furniture name -> body id.
        objects: object name -> body id.
    """

    def __init__(self, client: int) -> None:
        """Args: client: a connected PyBullet client id."""
        self.client = client
        self.floor: int = -1
        self.walls: list[int] = []
        self.furniture: dict[str, int] = {}
        self.objects: dict[str, int] = {}
        self._textures: dict[Path, int] = {}

    def __repr__(self) -> str:
        return (f"SceneBuilder(client={self.client}, furniture={len(self.furniture)}, "
                f"objects={len(self.objects)})")

    def texture(self, path: Path | None) -> int | None:
        """Load a texture once per client; returns its id (None for no texture)."""
        if path is None:
            return None
        if path not in self._textures:
            self._textures[path] = p.loadTexture(str(path), physicsClientId=self.client)
        return self._textures[path]

    def _visual(self, mesh: Mesh, colour: tuple[float, float, float]) -> int:
        """A mesh visual shape."""
        return p.createVisualShape(p.GEOM_MESH, vertices=mesh.vertices.tolist(), indices=mesh.indices.tolist(),
                                   uvs=mesh.uvs.tolist(), normals=mesh.normals.tolist(),
                                   rgbaColor=[*colour, 1.0], physicsClientId=self.client)

    def _body(self, mass: float, collision: int, visual: int, pos: tuple[float, float, float], yaw: float,
              colour: tuple[float, float, float], texture: Path | None) -> int:
        """A single-link body; applies the texture and colour."""
        body = p.createMultiBody(baseMass=mass, baseCollisionShapeIndex=collision, baseVisualShapeIndex=visual,
                                 basePosition=pos, baseOrientation=_quat(yaw), physicsClientId=self.client)
        tex = self.texture(texture)
        if tex is not None:
            p.changeVisualShape(body, -1, textureUniqueId=tex, rgbaColor=[*colour, 1.0], physicsClientId=self.client)
        return body

    def build_room(self, room: RoomConfig) -> None:
        """The floor (a collision plane) and four walls outside the floor area.

        Their visuals are cut into tiles of about ROOM_TILE metres: TinyRenderer scans each
        triangle's screen bounding box, and a few huge triangles seen at a grazing angle cost more
        than many small ones. Walls show only their inner face and top (nothing looks from outside).
        """
        hw, hd = room.width / 2, room.depth / 2
        col = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=self.client)
        floor = tiled_quad((-hw, -hd, 0.0), (room.width, 0.0, 0.0), (0.0, room.depth, 0.0), room.texture_tile)
        self.floor = self._body(0.0, col, self._visual(floor, room.floor_colour), (0.0, 0.0, 0.0), 0.0,
                                room.floor_colour, room.floor_texture)
        t, H, tile = room.wall_thickness, room.wall_height, room.texture_tile
        # (collision half extents, centre), inner face (corner, along, up), top (corner, along, across)
        walls = (
            ((hw + t, t / 2, H / 2), (0.0, hd + t / 2, H / 2), ((-hw, hd, 0.0), (room.width, 0, 0), (0, 0, H)),
             ((-hw - t, hd, H), (room.width + 2 * t, 0, 0), (0, t, 0))),
            ((hw + t, t / 2, H / 2), (0.0, -hd - t / 2, H / 2), ((hw, -hd, 0.0), (-room.width, 0, 0), (0, 0, H)),
             ((-hw - t, -hd - t, H), (room.width + 2 * t, 0, 0), (0, t, 0))),
            ((t / 2, hd, H / 2), (hw + t / 2, 0.0, H / 2), ((hw, hd, 0.0), (0, -room.depth, 0), (0, 0, H)),
             ((hw, -hd, H), (t, 0, 0), (0, room.depth, 0))),
            ((t / 2, hd, H / 2), (-hw - t / 2, 0.0, H / 2), ((-hw, -hd, 0.0), (0, room.depth, 0), (0, 0, H)),
             ((-hw - t, -hd, H), (t, 0, 0), (0, room.depth, 0))),
        )
        for half, centre, inner, top in walls:
            col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=self.client)
            mesh = Mesh.merge([tiled_quad(*inner, tile), tiled_quad(*top, tile)])
            mesh = Mesh(mesh.vertices - np.asarray(centre), mesh.indices, mesh.uvs, mesh.normals)
            vis = self._visual(mesh, room.wall_colour)
            self.walls.append(self._body(0.0, col, vis, centre, 0.0, room.wall_colour, room.wall_texture))

    def build_furniture(self, piece: FurnitureConfig) -> int:
        """One piece of furniture, origin at the centre of its footprint on the floor."""
        if piece.kind == "cylinder":
            r, hh = piece.size[0] / 2, piece.size[2] / 2
            col = p.createCollisionShape(p.GEOM_CYLINDER, radius=r, height=2 * hh, collisionFramePosition=[0, 0, hh],
                                         physicsClientId=self.client)
            mesh = cylinder_mesh(r, hh, (0.0, 0.0, hh), tile=FURNITURE_TILE)
        else:
            parts = furniture_parts(piece)
            col = p.createCollisionShapeArray([p.GEOM_BOX] * len(parts), halfExtents=[h for h, _ in parts],
                                              collisionFramePositions=[c for _, c in parts],
                                              physicsClientId=self.client)
            mesh = Mesh.merge([box_mesh(h, c, tile=FURNITURE_TILE) for h, c in parts])
        mass = 0.0 if piece.static else piece.mass
        body = self._body(mass, col, self._visual(mesh, piece.colour), (piece.x, piece.y, 0.0), piece.yaw,
                          piece.colour, piece.texture)
        self.furniture[piece.name] = body
        return body

    def build_object(self, obj: ObjectConfig) -> int:
        """One object (mass 0: kinematic; the robot's hand moves a grasped one), origin at its centre."""
        if obj.shape == "cylinder":
            r, hh = obj.size[0] / 2, obj.size[2] / 2
            col = p.createCollisionShape(p.GEOM_CYLINDER, radius=r, height=2 * hh, physicsClientId=self.client)
            mesh = cylinder_mesh(r, hh)
        else:
            half = (obj.size[0] / 2, obj.size[1] / 2, obj.size[2] / 2)
            col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=self.client)
            mesh = box_mesh(half)
        body = self._body(0.0, col, self._visual(mesh, obj.colour), (obj.x, obj.y, obj.z), obj.yaw, obj.colour,
                          obj.texture)
        self.objects[obj.name] = body
        return body

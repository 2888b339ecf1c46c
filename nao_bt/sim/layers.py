"""Cheaper camera frames for World: a cached ceiling background with the moving bodies pasted on, head-frame reuse."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, Protocol

import numpy as np
from nao_bt.sim._pybullet import pybullet as p

from nao_bt.sim.cameras import CeilingCamera, RenderModel, depth_merge, grab


class World(Protocol):
    """What the layers read of nao_bt.sim.world.World (typed here so that layers does not import world).

    Attributes:
        client: the PyBullet physics client id.
        nao: the robot (body_id, holding, link_pose).
        person: the walking person, or None.
        ceiling: the ceiling camera.
        head: the head camera (config, render).
        movable_bodies: body ids of graspable objects and non-static furniture.
        render_copies: body id -> a function building the same visuals in another client (returning
            the new body's id), for the moving bodies whose windows may be rendered on their own.
        render_models: body id -> the model that draws it from a client of its own (the robot, whose
            body in the world's client is an invisible rigid proxy).
    """

    client: int
    nao: Any
    person: Any
    ceiling: CeilingCamera
    head: Any
    movable_bodies: list[int]
    render_copies: dict[int, Callable[[int], int]]
    render_models: dict[int, RenderModel]

#: Where hidden bodies wait during a render, relative to where they are, [m] (under the floor).
HIDDEN_DZ: float = -50.0


class Hide:
    """Context: shift the robot, what it holds and any extra bodies out of sight and hide the person."""

    def __init__(self, world: "World", extra: list[int] | None = None) -> None:
        bodies = [world.nao.body_id] + ([world.nao.holding] if world.nao.holding is not None else [])
        self.world = world
        self.shift = _Shifted(world.client, bodies + [b for b in (extra or []) if b not in bodies])

    def __enter__(self) -> None:
        self.shift.__enter__()
        self.was_hidden = [(q, q.hidden) for q in _people(self.world)]
        for q, _ in self.was_hidden:
            q.set_hidden(True)

    def __exit__(self, *exc: object) -> None:
        self.shift.__exit__(*exc)
        for q, was in self.was_hidden:  # a distractor that has not entered yet stays hidden
            q.set_hidden(was)


def _people(world: "World") -> list[Any]:
    """The world's person and distractor (whichever exist)."""
    return [q for q in (world.person, getattr(world, "distractor", None)) if q is not None]


def _pose(client: int, body: int) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Base position and orientation of a body."""
    pos, q = p.getBasePositionAndOrientation(body, physicsClientId=client)
    return tuple(pos), tuple(q)


def _same_pose(a: tuple[tuple[float, ...], tuple[float, ...]], b: tuple[tuple[float, ...], tuple[float, ...]],
               tol: float = 1e-4) -> bool:
    """Whether two poses agree within tol (metres and quaternion components)."""
    return all(abs(x - y) <= tol for x, y in zip(a[0] + a[1], b[0] + b[1]))


class _Shifted:
    """Context: move bodies 50 m down (keeping their velocities) and put them back on exit."""

    def __init__(self, client: int, bodies: list[int]) -> None:
        self.client, self.bodies = client, bodies
        self.saved: list[tuple[int, Any, Any, Any, Any]] = []

    def __enter__(self) -> None:
        for b in self.bodies:
            pos, q = p.getBasePositionAndOrientation(b, physicsClientId=self.client)
            lin, ang = p.getBaseVelocity(b, physicsClientId=self.client)
            self.saved.append((b, pos, q, lin, ang))
            p.resetBasePositionAndOrientation(b, (pos[0], pos[1], pos[2] + HIDDEN_DZ), q, physicsClientId=self.client)

    def __exit__(self, *exc: object) -> None:
        for b, pos, q, lin, ang in self.saved:
            p.resetBasePositionAndOrientation(b, pos, q, physicsClientId=self.client)
            p.resetBaseVelocity(b, lin, ang, physicsClientId=self.client)
        self.saved.clear()


class _Twin:
    """A moving body's visuals alone in a PyBullet client, posed like the body: a render copy or a render model.

    TinyRenderer's cost grows with every visual shape in the client (each one's vertices are transformed
    for every render, even off screen), so a window holding one body is cheapest rendered where that
    body is all there is. A render copy (World.render_copies) is built in a client of its own and posed
    with the original's base pose and joint angles; a render model (World.render_models, the robot's
    kinematic model) has its own client already and poses itself. Either renders the same pixels,
    depths and mask as the original does with the other bodies out of sight.

    Attributes:
        client: the twin's PyBullet client.
        body: the twin's body id there.
    """

    def __init__(self, client: int, body: int, sync: Callable[[], None], owned: bool) -> None:
        """Args: client, body: where the twin is; sync: poses it like the original; owned: close() disconnects client."""
        self.client, self.body, self._sync, self._owned = client, body, sync, owned

    @classmethod
    def copy_of(cls, source_client: int, source: int, build: Callable[[int], int]) -> "_Twin":
        """A render copy: build(client) makes the same visuals in a new DIRECT client, synced from the source."""
        client = p.connect(p.DIRECT)
        body = build(client)
        joints = [j for j in range(p.getNumJoints(source, physicsClientId=source_client))
                  if p.getJointInfo(source, j, physicsClientId=source_client)[2] != p.JOINT_FIXED]

        def sync() -> None:
            pos, q = p.getBasePositionAndOrientation(source, physicsClientId=source_client)
            p.resetBasePositionAndOrientation(body, pos, q, physicsClientId=client)
            if joints:
                states = p.getJointStates(source, joints, physicsClientId=source_client)
                p.resetJointStatesMultiDof(body, joints, [[st[0]] for st in states], physicsClientId=client)

        return cls(client, body, sync, owned=True)

    def sync(self) -> None:
        """Pose the twin like the original now."""
        self._sync()

    def close(self) -> None:
        """Disconnect the twin's client if it owns it (idempotent)."""
        if self._owned and self.client >= 0:
            try:
                p.disconnect(physicsClientId=self.client)
            except p.error:
                pass
        self.client = -1


class LayeredCeiling:
    """Ceiling frames from a cached render of the static room plus small renders of the moving bodies.

    The static room (floor, walls, static furniture, fixed objects) never changes, so its wide render
    and depth buffer are made once. Each frame renders only the windows of the wide image where a
    moving body (robot, person, movable objects) can appear, with the static bodies moved out of
    sight and the segmentation mask on, through an off-centre frustum that shows exactly that
    window; the moving bodies' pixels are copied over the cached image where they are nearer than
    the room (a table top still hides the robot under it). The composite is then remapped like
    CeilingCamera.render(). TinyRenderer's cost is per drawn pixel, so this is several times cheaper
    than a full render; it matches a full render except for about 0.3 % of pixels on the moving
    bodies' edges, where the two rasterizations round differently. The robot is drawn from its
    kinematic model (World.render_models) and the people from render copies (World.render_copies),
    each alone in its own client (_Twin): the same pixels, without the room's shapes to transform or
    move out of sight. A window holding several moving bodies renders each twin and, for the bodies
    without one (moved objects and furniture), the world's client with everything else moved out of
    sight, and keeps at each pixel the nearest body (cameras.depth_merge).

    Needs the ceiling camera's view_matrix, projection_matrix, render_size and remap(), and no
    shadows; World falls back to CeilingCamera.render() otherwise.

    Attributes:
        world: the world whose ceiling camera this renders.
        reused: windows served from the cache of a body that had not moved.
    """

    #: Margin added around a moving body's collision boxes, [m].
    PAD_M: float = 0.05
    #: Pixels added around every window, [px].
    PAD: int = 2
    #: A movable body counts as moved once its position or quaternion differs by more than this
    #: (resting objects settle by about 0.1 mm and 1e-3 in the quaternion), [m] and [1].
    SETTLE: float = 2e-3
    #: A moving body counts as still (its cached window render is reused) while its base pose and its
    #: links' boxes differ by at most this from that render's, [m] and [1].
    STILL: float = 1e-6

    def __init__(self, world: "World") -> None:
        """Args: world: the world (its ceiling camera, bodies and client)."""
        self.world = world
        cam = world.ceiling
        self._view, self._proj = list(cam.view_matrix), list(cam.projection_matrix)
        self._size: tuple[int, int] = tuple(cam.render_size)
        self._pv = (np.asarray(self._proj, float).reshape(4, 4).T @ np.asarray(self._view, float).reshape(4, 4).T)
        self._bg: tuple[np.ndarray, np.ndarray] | None = None
        self._rest: dict[int, tuple[tuple[float, ...], tuple[float, ...]]] = {}
        self._moving: set[int] = set()
        self._patches: dict[int, tuple[tuple[int, int, int, int], np.ndarray, Any]] = {}  # body -> window, state, grab
        self.reused = 0
        self._wide: np.ndarray | None = None  # the last composite before the remap
        self._out: np.ndarray | None = None  # the last frame (callers get copies)
        self._out_bg: np.ndarray | None = None  # the background they were made on
        self._last: dict[tuple[tuple[int, int, int, int], int], tuple[tuple[int, int, int, int], Any]] = {}
        self._twins: dict[int, _Twin] = {}
        self._box_cache: dict[int, tuple[Any, tuple[int, np.ndarray, np.ndarray, np.ndarray]]] = {}  # person -> key, box

    def __repr__(self) -> str:
        return f"LayeredCeiling(render={self._size[0]}x{self._size[1]}, cached={self._bg is not None})"

    def invalidate(self) -> None:
        """The static room changed (a body added, removed or moved by the experimenter): render it again next frame."""
        self._bg = None
        self._rest = {}
        self._wide = None

    @staticmethod
    def supported(cam: CeilingCamera) -> bool:
        """Whether a ceiling camera exposes what layering needs (and renders without shadows)."""
        return all(hasattr(cam, a) for a in ("view_matrix", "projection_matrix", "render_size", "remap")) \
            and not cam.config.shadows

    def _grab(self, proj: Any, w: int, h: int, segmentation: bool,
              client: int | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """One render (in the world's client, or ``client``): RGB (h, w, 3) uint8, depth (h, w) float32, body ids (h, w) or None."""
        return grab(self.world.client if client is None else client, self._view, proj, w, h,
                    segmentation=segmentation)

    def background(self) -> tuple[np.ndarray, np.ndarray]:
        """The room's wide render and depth buffer without the robot, the person and displaced movable bodies.

        Movable bodies (graspable objects, non-static furniture) at rest where the background saw them
        belong to it; once one has moved it is drawn with the moving bodies from then on (the
        background is rebuilt once, without it).
        """
        w = self.world
        displaced = {b for b, pose in self._rest.items() if not _same_pose(pose, _pose(w.client, b), self.SETTLE)}
        if self._bg is None or displaced:
            self._moving.update(displaced)
            with w.hidden(sorted(self._moving)):
                rgb, z, _ = self._grab(self._proj, *self._size, False)
            self._bg = (rgb.copy(), z.copy())
            self._rest = {b: _pose(w.client, b) for b in w.movable_bodies if b not in self._moving}
        return self._bg

    def _moving_bodies(self) -> list[int]:
        """The bodies drawn over the cached room: the robot, the people in the room, the moved bodies."""
        w = self.world
        return [w.nao.body_id] + [q.body_id for q in _people(w) if not q.hidden] + sorted(self._moving)

    def _boxes(self) -> list[tuple[int, np.ndarray, np.ndarray, np.ndarray]]:
        """Every moving body with the world-axis box holding it: (body, low (3,), high (3,), state), [m].

        Each box is the union of the body's links' collision boxes, padded by PAD_M (visual shapes
        may reach a little past the collision shapes); ``state`` (its base pose and its links' boxes)
        tells whether the body has moved since an earlier frame. A person whose pose_key is the one
        its box was read at keeps that box (its links are where they were).
        """
        w = self.world
        models = getattr(w, "render_models", {})
        keys = {q.body_id: getattr(q, "pose_key", None) for q in _people(w)}
        boxes = []
        for b in self._moving_bodies():
            key = keys.get(b)
            hit = self._box_cache.get(b)
            if key and hit is not None and hit[0] == key:
                boxes.append(hit[1])
                continue
            client, body = w.client, b
            if b in models:  # the robot: its articulated model's links, not the proxy's
                models[b].sync()
                client, body = models[b].client, models[b].body
            links = range(-1, p.getNumJoints(body, physicsClientId=client))
            aabbs = np.array([p.getAABB(body, k, physicsClientId=client) for k in links], float)  # (n, 2, 3)
            pos, q = _pose(client, body)
            state = np.concatenate([pos, q, aabbs.reshape(-1)])
            boxes.append((b, aabbs[:, 0].min(axis=0) - self.PAD_M, aabbs[:, 1].max(axis=0) + self.PAD_M, state))
            if key:
                self._box_cache[b] = (key, boxes[-1])
        return boxes

    def windows(self) -> list[tuple[int, int, int, int]]:
        """Pixel windows (u0, u1, v0, v1) of the wide render that the moving bodies can cover (merged)."""
        return [r for r, _ in self._windows()]

    def _windows(self) -> list[tuple[tuple[int, int, int, int], list[tuple[int, np.ndarray]]]]:
        """The merged windows, each with the (body, state) of the moving bodies it holds."""
        W, H = self._size
        rects: list[list[int]] = []
        owners: list[list[tuple[int, np.ndarray]]] = []
        for body, lo, hi, state in self._boxes():
            corners = np.array([[a, b, c, 1.0] for a in (lo[0], hi[0]) for b in (lo[1], hi[1]) for c in (lo[2], hi[2])])
            clip = corners @ self._pv.T
            if np.any(clip[:, 3] <= 1e-6):  # a corner at or above the camera: redraw everything
                return [((0, W, 0, H), [])]
            u = (clip[:, 0] / clip[:, 3] + 1.0) * 0.5 * W
            v = (1.0 - clip[:, 1] / clip[:, 3]) * 0.5 * H
            r = [max(0, int(math.floor(u.min())) - self.PAD), min(W, int(math.ceil(u.max())) + self.PAD),
                 max(0, int(math.floor(v.min())) - self.PAD), min(H, int(math.ceil(v.max())) + self.PAD)]
            if r[0] < r[1] and r[2] < r[3]:
                rects.append(r)
                owners.append([(body, state)])
        # merge overlapping windows so that no pixel is drawn twice
        return [(box, [o for k in members for o in owners[k]]) for box, members in _merge_groups(rects, bounded=False)]

    def _window_projection(self, u0: int, u1: int, v0: int, v1: int) -> list[float]:
        """Projection matrix (column-major, 16) showing only pixels [u0, u1) x [v0, v1) of the wide render."""
        W, H = self._size
        x0, x1 = 2.0 * u0 / W - 1.0, 2.0 * u1 / W - 1.0
        y0, y1 = 1.0 - 2.0 * v1 / H, 1.0 - 2.0 * v0 / H
        s = np.array([[2 / (x1 - x0), 0, 0, -(x1 + x0) / (x1 - x0)], [0, 2 / (y1 - y0), 0, -(y1 + y0) / (y1 - y0)],
                      [0, 0, 1, 0], [0, 0, 0, 1]])
        return (s @ np.asarray(self._proj, float).reshape(4, 4).T).T.reshape(-1).tolist()

    def render(self) -> np.ndarray:
        """A ceiling frame, shape (240, 320, 3), uint8 RGB.

        A window holding one body that has not moved since it was last rendered in the same window
        (its base pose and link boxes agree within STILL) is not rendered again: its cached render is
        pasted (nothing else can show in it: the room is cached and the other moving bodies' windows
        do not overlap it). A person standing while the robot walks costs nothing.
        """
        bg_rgb, bg_z = self.background()
        todo, patches = [], []
        for rect, owners in self._windows():
            hit = self._patches.get(owners[0][0]) if len(owners) == 1 else None
            if hit is not None and hit[0] == rect and hit[1].shape == owners[0][1].shape \
                    and np.all(np.abs(hit[1] - owners[0][1]) <= self.STILL):
                patches.append((rect, hit[2]))
            else:
                todo.append((rect, owners))
        self.reused += len(patches)
        plain: list[tuple[tuple[int, int, int, int], list[tuple[int, np.ndarray]], list[Any]]] = []
        for rect, owners in todo:
            u0, u1, v0, v1 = rect
            proj = self._window_projection(u0, u1, v0, v1)
            layers, rest = [], False
            for body in [b for b, _ in owners] or self._moving_bodies():  # no owners: the whole frame
                twin = self._twin(body)
                if twin is None:
                    rest = True
                    continue
                twin.sync()
                layers.append(self._grab(proj, u1 - u0, v1 - v0, True, twin.client))
            if rest:  # bodies without a twin (moved objects, furniture) are drawn in the world's client
                plain.append((rect, owners, layers))
            else:
                self._patch(rect, owners, depth_merge(layers), patches)
        if plain:
            w = self.world
            out = w.static_bodies + [b for b in w.movable_bodies if b not in self._moving]
            out += [q.body_id for q in _people(w) if self._twin(q.body_id) is not None]  # drawn from their copies
            with _Shifted(w.client, out):
                for rect, owners, layers in plain:
                    u0, u1, v0, v1 = rect
                    layers.append(self._grab(self._window_projection(u0, u1, v0, v1), u1 - u0, v1 - v0, True))
            for rect, owners, layers in plain:
                self._patch(rect, owners, depth_merge(layers), patches)
        return self._composite(bg_rgb, bg_z, patches)

    def _patch(self, rect: tuple[int, int, int, int], owners: list[tuple[int, np.ndarray]], grabbed: Any,
               patches: list[tuple[tuple[int, int, int, int], Any]]) -> None:
        """Add a window's render to the frame's patches (and to the cache when it holds one body)."""
        patches.append((rect, grabbed))
        if len(owners) == 1:
            self._patches[owners[0][0]] = (rect, owners[0][1], grabbed)

    def _twin(self, body: int) -> _Twin | None:
        """The render model or render copy of a body (a copy is made on first use), or None for a body without one."""
        twin = self._twins.get(body)
        if twin is None:
            model = getattr(self.world, "render_models", {}).get(body)
            if model is not None:
                twin = self._twins[body] = _Twin(model.client, model.body, model.sync, owned=False)
                return twin
            build = getattr(self.world, "render_copies", {}).get(body)
            if build is None:
                return None
            twin = self._twins[body] = _Twin.copy_of(self.world.client, body, build)
        return twin

    def close(self) -> None:
        """Disconnect the render copies' clients (idempotent)."""
        for twin in self._twins.values():
            twin.close()
        self._twins.clear()

    def _composite(self, bg_rgb: np.ndarray, bg_z: np.ndarray,
                   patches: list[tuple[tuple[int, int, int, int], Any]]) -> np.ndarray:
        """Paste the windows' renders over the room and remap, redoing only what changed since the last frame.

        A window is unchanged when the last frame pasted the same render (the same cached grab) at the
        same place; the last frame's other windows get the room back, the new ones are pasted, and only
        the image pixels that read them are remapped. The windows of one frame never overlap, so this
        gives exactly the frame a full composite and remap would. A new background redoes everything.
        """
        cam = self.world.ceiling
        now = {(rect, id(grab)): (rect, grab) for rect, grab in patches}
        full = self._wide is None or self._out_bg is not bg_rgb
        if full:
            self._wide = bg_rgb.copy()
            new, changed = list(now.values()), []
        else:
            gone = [rect for key, (rect, _) in self._last.items() if key not in now]
            for u0, u1, v0, v1 in gone:
                self._wide[v0:v1, u0:u1] = bg_rgb[v0:v1, u0:u1]
            new = [patch for key, patch in now.items() if key not in self._last]
            changed = gone + [rect for rect, _ in new]
        wide = self._wide
        for (u0, u1, v0, v1), (rgb, z, ids) in new:
            mask = (ids >= 0) & (z < bg_z[v0:v1, u0:u1])
            np.copyto(wide[v0:v1, u0:u1], rgb, where=mask[:, :, None])
        if full:
            self._out = cam.remap(wide)
            if self._out is wide:  # the pinhole model's remap is the identity
                self._out = wide.copy()
        else:
            for rect in _merge_overlapping(list(dict.fromkeys(changed))):
                cam.remap_region(wide, self._out, rect)
        self._out_bg, self._last = bg_rgb, now  # keeping the grabs alive keeps their ids theirs
        return self._out.copy()


def _merge_groups(rects: list[list[int]] | list[tuple[int, int, int, int]],
                  bounded: bool) -> list[tuple[tuple[int, int, int, int], list[int]]]:
    """Overlapping rectangles (u0, u1, v0, v1) replaced by their bounding boxes, pair by pair, in input order.

    Args:
        rects: the rectangles, [px].
        bounded: merge a pair only where its bounding box is no larger than the pair's areas added (a window's
            old and new place); False: every overlapping pair.

    Returns:
        Each merged box with the indices of the input rectangles it holds, in merge order.
    """
    out = [((r[0], r[1], r[2], r[3]), [k]) for k, r in enumerate(rects)]
    merged = True
    while merged:
        merged = False
        for i in range(len(out)):
            for j in range(i + 1, len(out)):
                (a, ia), (b, ib) = out[i], out[j]
                if not (a[0] < b[1] and b[0] < a[1] and a[2] < b[3] and b[2] < a[3]):
                    continue
                box = (min(a[0], b[0]), max(a[1], b[1]), min(a[2], b[2]), max(a[3], b[3]))
                if bounded and (box[1] - box[0]) * (box[3] - box[2]) > \
                        (a[1] - a[0]) * (a[3] - a[2]) + (b[1] - b[0]) * (b[3] - b[2]):
                    continue
                out[i] = (box, ia + ib)
                del out[j]
                merged = True
                break
            if merged:
                break
    return out


def _merge_overlapping(rects: list[tuple[int, int, int, int]]) -> list[tuple[int, int, int, int]]:
    """Rectangles (u0, u1, v0, v1), each overlapping pair replaced by its bounding box where that box is
    no larger than the pair's areas added (a window's old and new place): fewer remaps, no more pixels."""
    return [box for box, _ in _merge_groups(rects, bounded=True)]


class HeadFrameCache:
    """Reuses the last head frame when nothing it shows can have changed.

    A frame is reused when the camera and every movable body are exactly where they were (_TOL = 0),
    and the person is outside the camera's view (widened by 5 deg) both now and in the reused frame:
    the reused frame is then the frame a render would give, so which ticks were rendered before (a
    viewer reading frames the robot does not) never changes an image. (A standing Nao sways by about
    5e-7 m, so this rarely applies now that head frames are rendered only when read.)

    Attributes:
        world: the world whose head camera this renders.
        reused: frames served from the cache.
        rendered: frames rendered.
    """

    _TOL: float = 0.0  # [m] and [1]: exact

    def __init__(self, world: "World") -> None:
        """Args: world: the world (its head camera, robot and person)."""
        self.world = world
        self.reused = 0
        self.rendered = 0
        self._last: np.ndarray | None = None
        self._key: np.ndarray | None = None
        self._person_seen = True
        hc = world.head.config
        margin = math.radians(5.0)
        self._tan = (math.tan(math.radians(hc.hfov_deg) / 2 + margin), math.tan(math.radians(hc.vfov_deg) / 2 + margin))

    def __repr__(self) -> str:
        return f"HeadFrameCache(rendered={self.rendered}, reused={self.reused})"

    def _state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Camera position (3,), rotation (3, 3), and the flat state vector compared between frames."""
        pos, quat = self.world.nao.link_pose("CameraTop")
        moving = [p.getBasePositionAndOrientation(b, physicsClientId=self.world.client)
                  for b in self.world.movable_bodies]
        key = np.concatenate([pos, quat, *[np.concatenate([a, q]) for a, q in moving]]) if moving else \
            np.concatenate([pos, quat])
        rot = np.asarray(p.getMatrixFromQuaternion([float(v) for v in quat])).reshape(3, 3)
        return np.asarray(pos, float), rot, key

    def person_in_view(self, eye: np.ndarray, rot: np.ndarray) -> bool:
        """Whether any point of the person's (or the distractor's) bounding cylinder lies in the widened view frustum."""
        return any(self._one_in_view(q, eye, rot) for q in _people(self.world) if not q.hidden)

    def _one_in_view(self, person: Any, eye: np.ndarray, rot: np.ndarray) -> bool:
        """Whether one mannequin's bounding cylinder reaches into the widened view frustum."""
        x, y, _ = person.pose()
        r = 0.5 * person.config.shoulder_width + 0.1
        a = np.linspace(0.0, 2 * np.pi, 8, endpoint=False)
        ring = np.stack([x + r * np.cos(a), y + r * np.sin(a)], 1)
        pts = np.concatenate([np.column_stack([np.vstack([ring, [[x, y]]]), np.full(9, z)])
                              for z in (0.0, 0.5 * person.config.height, person.config.height)])
        local = (pts - eye) @ rot  # columns: forward (optical axis), left, up
        fwd = local[:, 0]
        if np.hypot(x - eye[0], y - eye[1]) < r + 0.3:
            return True
        inside = (fwd > 0) & (np.abs(local[:, 1]) <= fwd * self._tan[0]) & (np.abs(local[:, 2]) <= fwd * self._tan[1])
        return bool(np.any(inside))

    def invalidate(self) -> None:
        """The static room changed: the next frame is rendered, not reused."""
        self._last, self._key = None, None

    def render(self) -> np.ndarray:
        """A head frame, shape (240, 320, 3), uint8 RGB (a copy of the last one when nothing changed)."""
        eye, rot, key = self._state()
        seen = self.person_in_view(eye, rot)
        if (self._last is not None and not seen and not self._person_seen and self._key is not None
                and key.shape == self._key.shape and np.all(np.abs(key - self._key) <= self._TOL)):
            self.reused += 1
            return self._last.copy()
        img = self.world.head.render()
        self.rendered += 1
        self._last, self._key, self._person_seen = img.copy(), key, seen
        return img

"""The simulated home: one PyBullet client with room, furniture, objects, Nao, person, sonars and cameras."""

from __future__ import annotations

import math
import types
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import pybullet as p

from nao_bt.errors import ConfigError
from nao_bt.paths import NAO_URDF
from nao_bt.sim.builder import SceneBuilder
from nao_bt.sim.cameras import (LIGHT_DIRECTION, CeilingCamera, CeilingCameraConfig, HeadCamera, HeadCameraConfig,
                                render_view)
from nao_bt.sim.config import WorldConfig
from nao_bt.sim.nao import Nao, WalkConfig
from nao_bt.sim.occupancy import CircleFootprint, OccupancyConfig, OccupancyGrid, RectFootprint
from nao_bt.sim.person import Person, PersonConfig
from nao_bt.sim.sonar import Sonars, SonarConfig
from nao_bt.types import Command, Observation

#: Index of each component's random stream (SeedSequence spawn key); never renumber, only append.
STREAMS: dict[str, int] = {"robot": 0, "person": 1, "sonar": 2}
#: The hand reaches an object whose centre is at most this far (horizontally) from the torso, [m].
GRASP_REACH: float = 0.45
#: Mass given to graspable objects (Nao.attach holds only movable bodies), [kg].
GRASPABLE_MASS: float = 0.2
#: Where hidden bodies wait during a background render, [m].
_HIDDEN_Z: float = -50.0


@dataclass(frozen=True)
class GroundTruth:
    """The simulator's true state at one instant (for scoring and drawing only; the robot never sees it).

    Attributes:
        t: simulation time, [s].
        robot_x, robot_y: torso position on the floor, [m].
        robot_yaw: heading, counter-clockwise from +X, [rad].
        person_x, person_y: person position, [m] (nan without a person).
        person_yaw: person heading, [rad] (nan without a person).
        objects: object name -> centre (x, y, z), [m].
        holding: name of the object in the robot's hand, or None.
    """

    t: float
    robot_x: float
    robot_y: float
    robot_yaw: float
    person_x: float
    person_y: float
    person_yaw: float
    objects: Mapping[str, tuple[float, float, float]]
    holding: str | None


def component_rng(seed: int, component: str) -> np.random.Generator:
    """The random generator of one component: its own child of SeedSequence(seed).

    Args:
        seed: the run's seed.
        component: a key of STREAMS.

    Returns:
        A generator equal to the one SeedSequence(seed).spawn(n)[STREAMS[component]] gives.
    """
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(STREAMS[component],)))


def _as_config(cls: type, value: Any, where: str) -> Any:
    """A config dataclass from a loaded section (already an instance, or a mapping when the loader lacked cls)."""
    if isinstance(value, cls):
        return value
    try:
        return cls(**dict(value or {}))
    except TypeError as exc:
        raise ConfigError(f"{where}: {exc}") from None


class World:
    """A WorldConfig built in its own PyBullet client and advanced one control tick at a time.

    Physics runs at rates.physics_hz with Nao.step before each stepSimulation; the person (massless,
    moved kinematically, touching nothing) is stepped once per tick; each camera renders at most once
    per tick and only when its next frame is due.

    Attributes:
        config: the world.
        seed: the run's seed.
        client: the PyBullet client id.
        nao: the robot.
        person: the person, or None when disabled.
        ceiling: the ceiling camera.
        head: the head camera.
        sonars: the left and right sonar cones.
        t: simulation time, [s].
    """

    def __init__(self, config: WorldConfig, seed: int, gui: bool = False) -> None:
        """Build everything.

        Args:
            config: a world from load_world.
            seed: seed of every random stream of this world.
            gui: open PyBullet's window instead of DIRECT mode.
        """
        self.config = config
        self.seed = int(seed)
        self.client: int = p.connect(p.GUI if gui else p.DIRECT)
        self._closed = False
        try:
            self._build(gui)
        except BaseException:
            self.close()
            raise

    # ------------------------------------------------------------------------------------------ building
    def _build(self, gui: bool) -> None:
        cfg, c = self.config, self.client
        if gui:
            p.configureDebugVisualizer(p.COV_ENABLE_GUI, 0, physicsClientId=c)
            p.configureDebugVisualizer(p.COV_ENABLE_SHADOWS, 0, physicsClientId=c)
        self._dt = 1.0 / cfg.rates.physics_hz
        self._steps = cfg.rates.steps_per_tick
        p.setGravity(0.0, 0.0, -9.81, physicsClientId=c)
        p.setTimeStep(self._dt, physicsClientId=c)
        # TinyRenderer draws bodies in creation order and a depth-rejected fragment costs about half a
        # drawn one: create furniture and objects before the floor and walls they hide.
        self.scene = SceneBuilder(c)
        for piece in cfg.furniture:
            self.scene.build_furniture(piece)
        for obj in cfg.objects:
            self.scene.build_object(obj)
            if obj.graspable:  # Nao.attach holds only movable bodies: give graspable objects a small mass
                p.changeDynamics(self.scene.objects[obj.name], -1, mass=GRASPABLE_MASS, physicsClientId=c)
        self.scene.build_room(cfg.room)
        self._furniture_start = {n: self._base_xy_yaw(b) for n, b in self.scene.furniture.items()}

        room = (cfg.room.width, cfg.room.depth)
        rects = [RectFootprint(f.x, f.y, f.size[0], f.size[1], f.yaw) for f in cfg.furniture if f.kind != "cylinder"]
        rects += [RectFootprint(o.x, o.y, o.size[0], o.size[1], o.yaw)
                  for o in cfg.objects if o.support == "floor" and o.shape == "box"]
        circles = [CircleFootprint(f.x, f.y, f.size[0] / 2) for f in cfg.furniture if f.kind == "cylinder"]
        circles += [CircleFootprint(o.x, o.y, o.size[0] / 2)
                    for o in cfg.objects if o.support == "floor" and o.shape == "cylinder"]
        res = cfg.occupancy.cell_size
        self._grids = {
            "robot": OccupancyGrid(room, rects, circles, OccupancyConfig(res, cfg.robot.clearance)),
            "person": OccupancyGrid(room, rects, circles, OccupancyConfig(res, cfg.person.clearance)),
        }

        walk = _as_config(WalkConfig, cfg.robot.walk, f"{cfg.path}: robot.walk")
        self.nao = Nao(c, NAO_URDF, cfg.robot.x, cfg.robot.y, cfg.robot.yaw, walk, component_rng(self.seed, "robot"),
                       floor_id=self.scene.floor)
        self.sonars = Sonars.from_nao(c, self.nao, _as_config(SonarConfig, cfg.sonar, f"{cfg.path}: sonar"),
                                      component_rng(self.seed, "sonar"), ignore_bodies=[self.scene.floor])
        self.person: Person | None = None
        if cfg.person.enabled:
            pcfg = _as_config(PersonConfig, cfg.person.config, f"{cfg.path}: person")
            self.person = Person(c, self._grids["person"], pcfg, component_rng(self.seed, "person"))
        self.ceiling = CeilingCamera(c, _as_config(CeilingCameraConfig, cfg.ceiling.config, f"{cfg.path}: cameras.ceiling"),
                                     room)
        self.head = HeadCamera(c, lambda: self.nao.link_pose("CameraTop"),
                               _as_config(HeadCameraConfig, cfg.head.config, f"{cfg.path}: cameras.head"))
        self._tick = 0
        self.t = 0.0
        first = self._steps * self._dt  # the end of the first tick
        self._next_frame = {"ceiling": first, "head": first}
        self._stamp = {"ceiling": math.nan, "head": math.nan}
        self._holding: str | None = None
        graspable = {o.name for o in cfg.objects if o.graspable}
        movable = [b for n, b in self.scene.furniture.items() if not cfg.furniture_named(n).static]
        movable += [b for n, b in self.scene.objects.items() if n in graspable]
        static = [self.scene.floor, *self.scene.walls]
        static += [b for n, b in self.scene.furniture.items() if cfg.furniture_named(n).static]
        static += [b for n, b in self.scene.objects.items() if n not in graspable]
        self._static_bodies, self._movable_bodies = static, movable
        self._ceiling_layers = LayeredCeiling(self) if LayeredCeiling.supported(self.ceiling) else None
        self._head_cache = HeadFrameCache(self)

    def __repr__(self) -> str:
        x, y, yaw = self.nao.pose()
        return (f"World({self.config.name!r}, seed={self.seed}, t={self.t:.2f} s, robot=({x:.2f}, {y:.2f}, "
                f"{math.degrees(yaw):.0f} deg), person={'on' if self.person else 'off'}, "
                f"objects={len(self.scene.objects)})")

    # ------------------------------------------------------------------------------------------ running
    def tick(self, command: Command) -> Observation:
        """Advance one control period and sense.

        Args:
            command: moveToward fractions, and a grasp (object name) or release request.

        Returns:
            The observation at the end of the period; an image is None when its camera had no new frame.
        """
        self._check_open()
        if command.release and self.nao.holding is not None:
            self.nao.detach()
            self._holding = None
        if command.grasp is not None and self.nao.holding is None:
            self._try_grasp(command.grasp)
        self.nao.move_toward(command)
        for _ in range(self._steps):
            self.nao.step(self._dt)
            p.stepSimulation(physicsClientId=self.client)
        self._tick += 1
        self.t = self._tick * self._steps * self._dt
        if self.person is not None:
            self.person.step(self._steps * self._dt)
        ceiling_img = self._frame("ceiling", self.config.ceiling.enabled, self.render_ceiling)
        head_img = self._frame("head", self.config.head.enabled, self._head_cache.render)
        metres, norm = self.read_sonars()
        return Observation(t=self.t, ceiling_image=ceiling_img, ceiling_stamp=self._stamp["ceiling"],
                           head_image=head_img, head_stamp=self._stamp["head"], sonar_m=metres, sonar_norm=norm,
                           odometry=self.nao.odometry(), holding=self._holding)

    def _frame(self, which: str, enabled: bool, render: Any) -> np.ndarray | None:
        """Render a camera when its frame is due (at most once per tick)."""
        if not enabled or self.t + 1e-9 < self._next_frame[which]:
            return None
        period = 1.0 / (self.config.ceiling.rate_hz if which == "ceiling" else self.config.head.rate_hz)
        while self._next_frame[which] <= self.t + 1e-9:  # frames at the first tick, then every period
            self._next_frame[which] += period
        self._stamp[which] = self.t
        return render()

    def read_sonars(self) -> tuple[np.ndarray, np.ndarray]:
        """Left and right sonar readings now: metres (2,) and normalized (2,)."""
        metres, norm = self.sonars.read()
        return np.array(metres, float), np.array(norm, float)

    def _try_grasp(self, name: str) -> None:
        """Pick up a graspable object within reach of the torso; otherwise nothing happens."""
        obj = next((o for o in self.config.objects if o.name == name), None)
        if obj is None or not obj.graspable:
            return
        x, y, _ = self.nao.pose()
        ox, oy, _ = self.object_position(name)
        if math.hypot(ox - x, oy - y) <= GRASP_REACH:
            self.nao.attach(self.scene.objects[name])
            self._holding = name

    # ------------------------------------------------------------------------------------------ queries
    @property
    def object_names(self) -> tuple[str, ...]:
        """Names of the objects, in world-file order."""
        return tuple(o.name for o in self.config.objects)

    @property
    def holding(self) -> str | None:
        """Name of the object in the robot's hand, or None."""
        return self._holding

    def object_position(self, name: str) -> tuple[float, float, float]:
        """Centre of an object now, [m] (ConfigError for an unknown name)."""
        if name not in self.scene.objects:
            raise ConfigError(f"unknown object {name!r}; the world has {', '.join(self.object_names)}")
        pos, _ = p.getBasePositionAndOrientation(self.scene.objects[name], physicsClientId=self.client)
        return (float(pos[0]), float(pos[1]), float(pos[2]))

    def ground_truth(self) -> GroundTruth:
        """The true state now (scoring and drawing only)."""
        x, y, yaw = self.nao.pose()
        px, py, pyaw = self.person.pose() if self.person is not None else (math.nan,) * 3
        objects = types.MappingProxyType({n: self.object_position(n) for n in self.object_names})
        return GroundTruth(self.t, float(x), float(y), float(yaw), float(px), float(py), float(pyaw), objects,
                           self._holding)

    def occupancy(self, kind: Literal["robot", "person"]) -> OccupancyGrid:
        """The occupancy grid of the furniture inflated by the robot's or the person's clearance."""
        if kind not in self._grids:
            raise ConfigError(f"occupancy kind: expected 'robot' or 'person', got {kind!r}")
        return self._grids[kind]

    def furniture_moved(self) -> float:
        """Largest displacement of any piece of furniture since the start, [m] (yaw change counted at 1 m/rad)."""
        worst = 0.0
        for name, body in self.scene.furniture.items():
            x0, y0, z0, yaw0 = self._furniture_start[name]
            x, y, z, yaw = self._base_xy_yaw(body)
            dyaw = abs(math.remainder(yaw - yaw0, 2 * math.pi))
            worst = max(worst, math.dist((x, y, z), (x0, y0, z0)), dyaw)
        return worst

    def _base_xy_yaw(self, body: int) -> tuple[float, float, float, float]:
        pos, q = p.getBasePositionAndOrientation(body, physicsClientId=self.client)
        return (pos[0], pos[1], pos[2], p.getEulerFromQuaternion(q)[2])

    # ------------------------------------------------------------------------------------------ renders
    def render_ceiling(self) -> np.ndarray:
        """A ceiling frame now: the cached static room with the moving bodies drawn over it.

        Returns:
            RGB image, shape (240, 320, 3), uint8 (the same as ceiling.render(), at a fraction of the cost).
        """
        self._check_open()
        if self._ceiling_layers is None:
            return self.ceiling.render()
        return self._ceiling_layers.render()

    def render_empty_ceiling(self) -> np.ndarray:
        """A ceiling frame of the room with the robot and the person hidden (the tracker's background).

        Returns:
            RGB image like ceiling.render(), shape (240, 320, 3), uint8.
        """
        self._check_open()
        with self._hidden():
            return self.ceiling.render()

    def render_object_photo(self, name: str, distance: float = 0.8, angle_deg: float | None = None,
                            height: float | None = None) -> np.ndarray:
        """A photo of an object from a chosen viewpoint (robot and person hidden), as a query image.

        Args:
            name: the object.
            distance: horizontal distance from the object's centre to the camera, [m].
            angle_deg: direction from the object to the camera, counter-clockwise from +X, [deg];
                None: the direction closest to the object's front (its local -y side, the side a
                picture shows) from which the camera stands in free space and sees the object.
            height: camera height, [m]; None: the object's centre height (at least 0.1 m).

        Returns:
            RGB image with the head camera's size and field of view, shape (240, 320, 3), uint8.
        """
        self._check_open()
        if not distance > 0:
            raise ConfigError(f"render_object_photo distance: expected > 0 m, got {distance}")
        centre = np.array(self.object_position(name))
        z = max(0.1, centre[2]) if height is None else float(height)
        if angle_deg is None:
            eye = self._photo_viewpoint(name, centre, distance, z)
        else:
            a = math.radians(angle_deg)
            eye = np.array([centre[0] + distance * math.cos(a), centre[1] + distance * math.sin(a), z])
        hc = self.head.config
        aspect = math.tan(math.radians(hc.hfov_deg) / 2) / math.tan(math.radians(hc.vfov_deg) / 2)
        with self._hidden():
            return render_view(self.client, eye, centre, np.array([0.0, 0.0, 1.0]), hc.vfov_deg,
                               width=hc.image_size[0], height=hc.image_size[1], near=0.02, aspect=aspect)

    def _photo_viewpoint(self, name: str, centre: np.ndarray, distance: float, z: float) -> np.ndarray:
        """The free viewpoint nearest to the object's front (24 directions tried), shape (3,), [m]."""
        yaw = next(o.yaw for o in self.config.objects if o.name == name)
        front = yaw - math.pi / 2
        offsets = sorted(range(-12, 13), key=abs)
        grid = self.occupancy("person")
        body = self.scene.objects[name]
        for k in offsets:
            a = front + k * math.pi / 12
            eye = np.array([centre[0] + distance * math.cos(a), centre[1] + distance * math.sin(a), z])
            if not bool(grid.is_free(eye[None, :2])[0]):
                continue
            hit = p.rayTest(eye.tolist(), centre.tolist(), physicsClientId=self.client)[0]
            if hit[0] in (body, -1):
                return eye
        return np.array([centre[0] + distance * math.cos(front), centre[1] + distance * math.sin(front), z])

    def _hidden(self, extra: list[int] | None = None) -> "_Hide":
        """Context hiding the robot, its held object, the person and extra bodies."""
        return _Hide(self, extra)

    # ------------------------------------------------------------------------------------------ control
    def teleport_robot(self, x: float, y: float, yaw: float) -> None:
        """Put the robot at (x [m], y [m], yaw [rad]) at rest."""
        self._check_open()
        self.nao.teleport(x, y, yaw)

    def _check_open(self) -> None:
        if self._closed:
            raise ConfigError("World is closed")

    def close(self) -> None:
        """Disconnect the PyBullet client (idempotent)."""
        if not self._closed:
            self._closed = True
            try:
                p.disconnect(physicsClientId=self.client)
            except p.error:
                pass

    def __enter__(self) -> "World":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class _Hide:
    """Context: shift the robot, what it holds and any extra bodies out of sight and hide the person."""

    def __init__(self, world: World, extra: list[int] | None = None) -> None:
        bodies = [world.nao.body_id] + ([world.nao.holding] if world.nao.holding is not None else [])
        self.world = world
        self.shift = _Shifted(world.client, bodies + [b for b in (extra or []) if b not in bodies])

    def __enter__(self) -> None:
        self.shift.__enter__()
        if self.world.person is not None:
            self.world.person.set_hidden(True)

    def __exit__(self, *exc: object) -> None:
        self.shift.__exit__(*exc)
        if self.world.person is not None:
            self.world.person.set_hidden(False)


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
            p.resetBasePositionAndOrientation(b, (pos[0], pos[1], pos[2] + _HIDDEN_Z), q, physicsClientId=self.client)

    def __exit__(self, *exc: object) -> None:
        for b, pos, q, lin, ang in self.saved:
            p.resetBasePositionAndOrientation(b, pos, q, physicsClientId=self.client)
            p.resetBaseVelocity(b, lin, ang, physicsClientId=self.client)
        self.saved.clear()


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
    bodies' edges, where the two rasterizations round differently.

    Needs the ceiling camera's view_matrix, projection_matrix, render_size and remap(), and no
    shadows; World falls back to CeilingCamera.render() otherwise.

    Attributes:
        world: the world whose ceiling camera this renders.
    """

    #: Half-size of the box around the robot's torso that holds the whole robot, [m].
    ROBOT_HALF: float = 0.3
    #: Height of that box, [m].
    ROBOT_TOP: float = 0.7
    #: Pixels added around every window, [px].
    PAD: int = 2
    #: A movable body counts as moved once its position or quaternion differs by more than this
    #: (resting objects settle by about 0.1 mm and 1e-3 in the quaternion), [m] and [1].
    SETTLE: float = 2e-3

    def __init__(self, world: World) -> None:
        """Args: world: the world (its ceiling camera, bodies and client)."""
        self.world = world
        cam = world.ceiling
        self._view, self._proj = list(cam.view_matrix), list(cam.projection_matrix)
        self._size: tuple[int, int] = tuple(cam.render_size)
        self._pv = (np.asarray(self._proj, float).reshape(4, 4).T @ np.asarray(self._view, float).reshape(4, 4).T)
        self._bg: tuple[np.ndarray, np.ndarray] | None = None
        self._rest: dict[int, tuple[tuple[float, ...], tuple[float, ...]]] = {}
        self._moving: set[int] = set()

    def __repr__(self) -> str:
        return f"LayeredCeiling(render={self._size[0]}x{self._size[1]}, cached={self._bg is not None})"

    @staticmethod
    def supported(cam: CeilingCamera) -> bool:
        """Whether a ceiling camera exposes what layering needs (and renders without shadows)."""
        return all(hasattr(cam, a) for a in ("view_matrix", "projection_matrix", "render_size", "remap")) \
            and not cam.config.shadows

    def _grab(self, proj: Any, w: int, h: int, segmentation: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """One render: RGB (h, w, 3) uint8, depth (h, w) float32, body ids (h, w) or None."""
        _, _, rgba, depth, seg = p.getCameraImage(
            w, h, viewMatrix=self._view, projectionMatrix=proj, shadow=0, lightDirection=list(LIGHT_DIRECTION),
            renderer=p.ER_TINY_RENDERER, flags=0 if segmentation else p.ER_NO_SEGMENTATION_MASK,
            physicsClientId=self.world.client)
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(h, w, 4)[:, :, :3]
        z = np.asarray(depth, dtype=np.float32).reshape(h, w)
        ids = np.asarray(seg, dtype=np.int64).reshape(h, w) if segmentation else None
        return rgb, z, ids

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
            with w._hidden(sorted(self._moving)):
                rgb, z, _ = self._grab(self._proj, *self._size, False)
            self._bg = (rgb.copy(), z.copy())
            self._rest = {b: _pose(w.client, b) for b in w._movable_bodies if b not in self._moving}
        return self._bg

    def _boxes(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """World-axis boxes (low (3,), high (3,)) holding every moving body, [m]."""
        w = self.world
        x, y, _ = w.nao.pose()
        r = self.ROBOT_HALF
        boxes = [(np.array([x - r, y - r, 0.0]), np.array([x + r, y + r, self.ROBOT_TOP]))]
        if w.person is not None:
            px, py, _ = w.person.pose()
            pr = 0.5 * w.person.config.shoulder_width + 0.15
            boxes.append((np.array([px - pr, py - pr, 0.0]), np.array([px + pr, py + pr, w.person.config.height + 0.1])))
        for b in sorted(self._moving):
            lo, hi = p.getAABB(b, physicsClientId=w.client)
            boxes.append((np.asarray(lo), np.asarray(hi)))
        return boxes

    def windows(self) -> list[tuple[int, int, int, int]]:
        """Pixel windows (u0, u1, v0, v1) of the wide render that the moving bodies can cover (merged)."""
        W, H = self._size
        rects: list[list[int]] = []
        for lo, hi in self._boxes():
            corners = np.array([[a, b, c, 1.0] for a in (lo[0], hi[0]) for b in (lo[1], hi[1]) for c in (lo[2], hi[2])])
            clip = corners @ self._pv.T
            if np.any(clip[:, 3] <= 1e-6):  # a corner at or above the camera: redraw everything
                return [(0, W, 0, H)]
            u = (clip[:, 0] / clip[:, 3] + 1.0) * 0.5 * W
            v = (1.0 - clip[:, 1] / clip[:, 3]) * 0.5 * H
            r = [max(0, int(math.floor(u.min())) - self.PAD), min(W, int(math.ceil(u.max())) + self.PAD),
                 max(0, int(math.floor(v.min())) - self.PAD), min(H, int(math.ceil(v.max())) + self.PAD)]
            if r[0] < r[1] and r[2] < r[3]:
                rects.append(r)
        merged = True
        while merged:  # merge overlapping windows so that no pixel is drawn twice
            merged = False
            for i in range(len(rects)):
                for j in range(i + 1, len(rects)):
                    a, b = rects[i], rects[j]
                    if a[0] < b[1] and b[0] < a[1] and a[2] < b[3] and b[2] < a[3]:
                        rects[i] = [min(a[0], b[0]), max(a[1], b[1]), min(a[2], b[2]), max(a[3], b[3])]
                        del rects[j]
                        merged = True
                        break
                if merged:
                    break
        return [tuple(r) for r in rects]  # type: ignore[misc]

    def _window_projection(self, u0: int, u1: int, v0: int, v1: int) -> list[float]:
        """Projection matrix (column-major, 16) showing only pixels [u0, u1) x [v0, v1) of the wide render."""
        W, H = self._size
        x0, x1 = 2.0 * u0 / W - 1.0, 2.0 * u1 / W - 1.0
        y0, y1 = 1.0 - 2.0 * v1 / H, 1.0 - 2.0 * v0 / H
        s = np.array([[2 / (x1 - x0), 0, 0, -(x1 + x0) / (x1 - x0)], [0, 2 / (y1 - y0), 0, -(y1 + y0) / (y1 - y0)],
                      [0, 0, 1, 0], [0, 0, 0, 1]])
        return (s @ np.asarray(self._proj, float).reshape(4, 4).T).T.reshape(-1).tolist()

    def render(self) -> np.ndarray:
        """A ceiling frame, shape (240, 320, 3), uint8 RGB."""
        bg_rgb, bg_z = self.background()
        wide = bg_rgb.copy()
        windows = self.windows()
        w = self.world
        with _Shifted(w.client, w._static_bodies + [b for b in w._movable_bodies if b not in self._moving]):
            for u0, u1, v0, v1 in windows:
                rgb, z, ids = self._grab(self._window_projection(u0, u1, v0, v1), u1 - u0, v1 - v0, True)
                mask = (ids >= 0) & (z < bg_z[v0:v1, u0:u1])
                wide[v0:v1, u0:u1][mask] = rgb[mask]
        return self.world.ceiling.remap(wide)


class HeadFrameCache:
    """Reuses the last head frame when nothing it shows can have changed.

    A frame is reused when the camera has not moved (1e-4 m, 1e-4 in the quaternion), no movable
    body has moved, and the person is outside the camera's view (widened by 5 deg) both now and in
    the reused frame. While the robot stands and watches the person walk elsewhere, this saves the
    head render (the costliest part of a tick).

    Attributes:
        world: the world whose head camera this renders.
        reused: frames served from the cache.
        rendered: frames rendered.
    """

    _TOL: float = 1e-4

    def __init__(self, world: World) -> None:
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
                  for b in self.world._movable_bodies]
        key = np.concatenate([pos, quat, *[np.concatenate([a, q]) for a, q in moving]]) if moving else \
            np.concatenate([pos, quat])
        rot = np.asarray(p.getMatrixFromQuaternion([float(v) for v in quat])).reshape(3, 3)
        return np.asarray(pos, float), rot, key

    def person_in_view(self, eye: np.ndarray, rot: np.ndarray) -> bool:
        """Whether any point of the person's bounding cylinder lies in the (widened) view frustum."""
        person = self.world.person
        if person is None:
            return False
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

"""The simulated home: one PyBullet client with room, furniture, objects, Nao, person, sonars and cameras."""

from __future__ import annotations

import functools
import math
import types
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from nao_bt.sim._pybullet import pybullet as p

from nao_bt.errors import ConfigError
from nao_bt.paths import NAO_URDF
from nao_bt.sim.builder import SceneBuilder
from nao_bt.sim.cameras import (CeilingCamera, CeilingCameraConfig, HeadCamera, HeadCameraConfig, RenderModel,
                                 render_view)
from nao_bt.sim.config import WorldConfig
from nao_bt.sim.faults import FaultSchedule
from nao_bt.sim.layers import HeadFrameCache, Hide, LayeredCeiling
from nao_bt.sim.nao import Nao, WalkConfig
from nao_bt.sim.occupancy import CircleFootprint, OccupancyConfig, OccupancyGrid, RectFootprint
from nao_bt.sim.mannequin import Person, build_mannequin
from nao_bt.sim.person import PersonConfig, PersonWalker
from nao_bt.sim.sonar import Sonars, SonarConfig
from nao_bt.types import Command, HeadFrame, Observation

#: Index of each component's random stream (SeedSequence spawn key); never renumber, only append.
STREAMS: dict[str, int] = {"robot": 0, "person": 1, "sonar": 2, "distractor": 3, "faults": 4}
#: The hand reaches an object whose centre is at most this far (horizontally) from the torso, [m].
GRASP_REACH: float = 0.45
#: The walking person starts at least this far from the robot, [m] (if the free floor allows).
PERSON_START_DISTANCE: float = 1.0
#: Mass a grasped object gets (Nao.attach holds only movable bodies; resting objects are fixed), [kg].
GRASPABLE_MASS: float = 0.2
#: A released object is fixed again after lying still for this many ticks.
SETTLE_TICKS: int = 5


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
        distractor_x, distractor_y: the distractor's position, [m] (nan without one or before it entered).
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
    distractor_x: float = math.nan
    distractor_y: float = math.nan


class StandingPerson:
    """Walking logic of a person standing still (stands in for PersonWalker while paused).

    Attributes:
        x, y: position, [m].
        yaw: heading, [rad].
        speed: always 0, [m/s].
        distance_walked: always 0, [m] (the mannequin's legs stay together).
    """

    def __init__(self, x: float, y: float, yaw: float) -> None:
        self.x, self.y, self.yaw = float(x), float(y), float(yaw)
        self.speed = 0.0
        self.distance_walked = 0.0

    def __repr__(self) -> str:
        return f"StandingPerson(x={self.x:.2f}, y={self.y:.2f}, yaw={self.yaw:.2f})"

    def pose(self) -> tuple[float, float, float]:
        """Ground-truth pose (x [m], y [m], yaw [rad])."""
        return self.x, self.y, self.yaw

    def step(self, dt: float) -> None:
        """Stand still."""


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


def occupancy_grids(cfg: WorldConfig) -> dict[str, OccupancyGrid]:
    """The robot's and the person's occupancy grids of a world's furniture and floor objects."""
    room = (cfg.room.width, cfg.room.depth)
    rects = [RectFootprint(f.x, f.y, f.size[0], f.size[1], f.yaw) for f in cfg.furniture if f.kind != "cylinder"]
    rects += [RectFootprint(o.x, o.y, o.size[0], o.size[1], o.yaw)
              for o in cfg.objects if o.support == "floor" and o.shape == "box"]
    circles = [CircleFootprint(f.x, f.y, f.size[0] / 2) for f in cfg.furniture if f.kind == "cylinder"]
    circles += [CircleFootprint(o.x, o.y, o.size[0] / 2)
                for o in cfg.objects if o.support == "floor" and o.shape == "cylinder"]
    res = cfg.occupancy.cell_size
    return {"robot": OccupancyGrid(room, rects, circles, OccupancyConfig(res, cfg.robot.clearance)),
            "person": OccupancyGrid(room, rects, circles, OccupancyConfig(res, cfg.person.clearance))}


class World:
    """A WorldConfig built in its own PyBullet client and advanced one control tick at a time.

    Physics runs at rates.physics_hz with Nao.step before each stepSimulation; the person (massless,
    moved kinematically, touching nothing) is stepped once per tick; each camera renders at most once
    per tick and only when its next frame is due. The ceiling camera renders every due frame; the
    head camera's due frame is rendered only when a consumer reads it (Observation.head, a
    HeadFrame), at the pose of its tick; which ticks have a frame depends only on the rate.

    Attributes:
        config: the world.
        seed: the run's seed.
        client: the PyBullet client id.
        nao: the robot.
        person: the person, or None when disabled.
        distractor: the second person-like walker (person.distractor), or None when disabled.
        ceiling: the ceiling camera.
        head: the head camera.
        sonars: the left and right sonar cones.
        faults: the run's fault schedule (nao_bt.sim.faults), applied to every observation.
        render_copies: body id -> a function building the same visuals in another client (the people;
            the layered ceiling renders their windows from such copies).
        render_models: body id -> the model drawing it from a client of its own: the robot, whose body
            in this client is an invisible rigid proxy (Nao), is drawn from its kinematic model.
        static_bodies: bodies that never move (floor, walls, static furniture, fixed objects).
        movable_bodies: graspable objects and non-static furniture.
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
        for obj in cfg.objects:  # objects rest as fixed bodies (cheaper physics); grasping gives them mass
            self.scene.build_object(obj)
        self.scene.build_room(cfg.room)
        self._furniture_start = {n: self._base_xy_yaw(b) for n, b in self.scene.furniture.items()}

        self._grids = occupancy_grids(cfg)

        walk = _as_config(WalkConfig, cfg.robot.walk, f"{cfg.path}: robot.walk")
        self.nao = Nao(c, NAO_URDF, cfg.robot.x, cfg.robot.y, cfg.robot.yaw, walk, component_rng(self.seed, "robot"),
                       floor_id=self.scene.floor)
        self.sonars = Sonars.from_nao(c, self.nao, _as_config(SonarConfig, cfg.sonar, f"{cfg.path}: sonar"),
                                      component_rng(self.seed, "sonar"), ignore_bodies=[self.scene.floor])
        self.person: Person | None = None
        self._person_rng = component_rng(self.seed, "person")
        self._person_paused: Any = None  # the walking logic while the person stands still
        if cfg.person.enabled:
            pcfg = _as_config(PersonConfig, cfg.person.config, f"{cfg.path}: person")
            start = None
            if pcfg.trajectory_csv is None:  # start the person away from the robot (they never collide)
                for _ in range(100):
                    start = self._grids["person"].random_free_point(self._person_rng)
                    if math.hypot(start[0] - cfg.robot.x, start[1] - cfg.robot.y) >= PERSON_START_DISTANCE:
                        break
            self.person = Person(c, self._grids["person"], pcfg, self._person_rng, start_xy=start)
        self.distractor: Person | None = None
        self._distractor_in = False
        if cfg.person.enabled and pcfg.distractor.enabled:
            self._build_distractor(pcfg)
        self.ceiling = CeilingCamera(c, _as_config(CeilingCameraConfig, cfg.ceiling.config, f"{cfg.path}: cameras.ceiling"),
                                     (cfg.room.width, cfg.room.depth))
        self.head = HeadCamera(c, lambda: self.nao.link_pose("CameraTop"),
                               _as_config(HeadCameraConfig, cfg.head.config, f"{cfg.path}: cameras.head"))
        self._tick = 0
        self._scene_version = 0  # bumped by every tick, teleport and person placement (head frames expire)
        self.t = 0.0
        first = self._steps * self._dt  # the end of the first tick
        self._next_frame = {"ceiling": first, "head": first}
        self._camera_on = {"ceiling": cfg.ceiling.enabled, "head": cfg.head.enabled}
        self._stamp = {"ceiling": math.nan, "head": math.nan}
        self._holding: str | None = None
        self._falling: dict[int, int] = {}  # released objects not yet at rest -> ticks they have lain still
        graspable = {o.name for o in cfg.objects if o.graspable}
        movable = [b for n, b in self.scene.furniture.items() if not cfg.furniture_named(n).static]
        movable += [b for n, b in self.scene.objects.items() if n in graspable]
        static = [self.scene.floor, *self.scene.walls]
        static += [b for n, b in self.scene.furniture.items() if cfg.furniture_named(n).static]
        static += [b for n, b in self.scene.objects.items() if n not in graspable]
        self.static_bodies, self.movable_bodies = static, movable
        kin = self.nao.kinematics
        self.render_models: dict[int, RenderModel] = {
            self.nao.body_id: RenderModel(kin.client, kin.body, self.nao.sync_kinematics)}
        self.ceiling.overlays = list(self.render_models.values())  # full ceiling renders draw the robot too
        self.render_copies: dict[int, Callable[[int], int]] = {}
        for q in self.people:
            self.render_copies[q.body_id] = functools.partial(build_mannequin, config=q.config)
        self._ceiling_layers = LayeredCeiling(self) if LayeredCeiling.supported(self.ceiling) else None
        self._head_cache = HeadFrameCache(self)
        self.faults = FaultSchedule(cfg.faults, component_rng(self.seed, "faults"))  # applied at the end of tick

    def _build_distractor(self, pcfg: PersonConfig) -> None:
        """The second walker: its own random stream, start away from the person and the robot, hidden until it enters."""
        d = pcfg.distractor
        rng = component_rng(self.seed, "distractor")
        grid = self._grids["person"]
        others = [np.array([self.config.robot.x, self.config.robot.y])]
        if self.person is not None:
            others.append(np.array(self.person.pose()[:2]))
        start = grid.random_free_point(rng)
        for _ in range(100):
            if min(math.dist(start, o) for o in others) >= d.min_start_distance:
                break
            start = grid.random_free_point(rng)
        self.distractor = Person(self.client, grid, d.person_config(pcfg), rng, start_xy=start)
        self._distractor_enter = float(d.enter_time)
        self._distractor_in = d.enter_time <= 0.0
        self.distractor.set_hidden(not self._distractor_in)

    @property
    def people(self) -> list[Person]:
        """The person and the distractor, those that exist (renders hide and draw them all)."""
        return [q for q in (self.person, self.distractor) if q is not None]

    def distractor_pose(self) -> tuple[float, float, float] | None:
        """Ground-truth pose of the distractor (x [m], y [m], yaw [rad]) while it is in the room, else None.

        For scoring and drawing only; the robot never sees it.
        """
        if self.distractor is None or not self._distractor_in:
            return None
        return self.distractor.pose()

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
            held = self.nao.holding
            self.nao.detach()
            self.sonars.ignore_bodies = self.sonars.ignore_bodies - {held}
            self._holding = None
            self._falling[held] = 0
        if command.grasp is not None and self.nao.holding is None:
            self._try_grasp(command.grasp)
        self.nao.move_toward(command)
        for _ in range(self._steps):
            self.nao.step(self._dt)
            p.stepSimulation(physicsClientId=self.client)
        self._tick += 1
        self.t = self._tick * self._steps * self._dt
        if self._falling:
            self._settle_released()
        if self.person is not None:
            self.person.step(self._steps * self._dt)
        if self.distractor is not None:
            self._step_distractor()
        ceiling_img = self.render_ceiling() if self._due("ceiling") else None
        if ceiling_img is not None:
            self._stamp["ceiling"] = self.t
        self._scene_version += 1
        head = HeadFrame(self.t, self._head_render(self._scene_version)) if self._due("head") else HeadFrame(self._stamp["head"])
        metres = self.read_sonars()
        obs = Observation(t=self.t, ceiling_image=ceiling_img, ceiling_stamp=self._stamp["ceiling"],
                          head=head, sonar_m=metres, odometry=self.nao.odometry(), holding=self._holding)
        return self.faults.apply(self, obs)

    def _due(self, which: str) -> bool:
        """Whether a camera has a frame this tick (then its schedule moves on to the next one)."""
        if not self._camera_on[which] or self.t + 1e-9 < self._next_frame[which]:
            return False
        period = 1.0 / (self.config.ceiling.rate_hz if which == "ceiling" else self.config.head.rate_hz)
        while self._next_frame[which] <= self.t + 1e-9:  # frames at the first tick, then every period
            self._next_frame[which] += period
        return True

    def _head_render(self, version: int) -> Any:
        """The render callable of a head frame due now: it renders only while the scene is unchanged since."""
        def render() -> np.ndarray | None:
            if self._closed or self._scene_version != version:
                return None  # the world has stepped or been rearranged: that frame can no longer be taken
            self._stamp["head"] = self.t
            return self._head_cache.render()
        return render

    def _step_distractor(self) -> None:
        """Walk the distractor; it stays hidden under the floor (not walking) until its enter_time."""
        assert self.distractor is not None
        if not self._distractor_in:
            if self.t + 1e-9 < self._distractor_enter:
                return
            self._distractor_in = True
            self.distractor.set_hidden(False)
        self.distractor.step(self._steps * self._dt)

    def read_sonars(self) -> np.ndarray:
        """Left and right sonar distances now, shape (2,), [m]."""
        return np.array(self.sonars.read(), float)

    def _try_grasp(self, name: str) -> None:
        """Pick up a graspable object within reach of the torso; otherwise nothing happens."""
        obj = next((o for o in self.config.objects if o.name == name), None)
        if obj is None or not obj.graspable:
            return
        x, y, _ = self.nao.pose()
        ox, oy, _ = self.object_position(name)
        if math.hypot(ox - x, oy - y) <= GRASP_REACH:
            body = self.scene.objects[name]
            self._falling.pop(body, None)
            p.changeDynamics(body, -1, mass=GRASPABLE_MASS, lateralFriction=0.8, rollingFriction=0.002,
                             spinningFriction=0.002, physicsClientId=self.client)  # attach needs mass; no endless rolling
            self.nao.attach(body)
            self.sonars.ignore_bodies = self.sonars.ignore_bodies | {body}  # the chest sonars see past the hand
            self._holding = name

    def _settle_released(self) -> None:
        """Fix a released object again once it has lain still for SETTLE_TICKS ticks."""
        for body in list(self._falling):
            lin, ang = p.getBaseVelocity(body, physicsClientId=self.client)
            still = math.hypot(*lin) < 1e-3 and math.hypot(*ang) < 1e-2
            self._falling[body] = self._falling[body] + 1 if still else 0
            if self._falling[body] >= SETTLE_TICKS:
                p.changeDynamics(body, -1, mass=0.0, physicsClientId=self.client)
                del self._falling[body]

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
        """Centre of an object now, [m] (ValueError for an unknown name)."""
        if name not in self.scene.objects:
            raise ValueError(f"unknown object {name!r}; the world has {', '.join(self.object_names)}")
        pos, _ = p.getBasePositionAndOrientation(self.scene.objects[name], physicsClientId=self.client)
        return (float(pos[0]), float(pos[1]), float(pos[2]))

    def ground_truth(self) -> GroundTruth:
        """The true state now (scoring and drawing only)."""
        x, y, yaw = self.nao.pose()
        px, py, pyaw = self.person.pose() if self.person is not None else (math.nan,) * 3
        objects = types.MappingProxyType({n: self.object_position(n) for n in self.object_names})
        d = self.distractor_pose()
        dx, dy = (math.nan, math.nan) if d is None else (float(d[0]), float(d[1]))
        return GroundTruth(self.t, float(x), float(y), float(yaw), float(px), float(py), float(pyaw), objects,
                           self._holding, dx, dy)

    def occupancy(self, kind: Literal["robot", "person"]) -> OccupancyGrid:
        """The occupancy grid of the furniture inflated by the robot's or the person's clearance."""
        if kind not in self._grids:
            raise ValueError(f"occupancy kind: expected 'robot' or 'person', got {kind!r}")
        return self._grids[kind]

    def robot_touching(self) -> bool:
        """True if the robot's body touches furniture, a wall or an object (ground truth, for the collision metric)."""
        obstacles = set(self.scene.furniture.values()) | set(self.scene.walls) | set(self.scene.objects.values())
        held = self.scene.objects.get(self._holding) if self._holding is not None else None
        for contact in p.getContactPoints(bodyA=self.nao.body_id, physicsClientId=self.client):
            if contact[2] in obstacles and contact[2] != held:
                return True
        return False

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
        """A ceiling frame of the room with the robot and the person hidden (ground truth: tests and benchmarks only).

        Returns:
            RGB image like ceiling.render(), shape (240, 320, 3), uint8.
        """
        self._check_open()
        with self.hidden():
            return self.ceiling.render()

    def render_object_photo(self, name: str, distance: float = 0.8, angle_deg: float | None = 0.0,
                            height: float | None = None) -> np.ndarray:
        """A photo of an object from a chosen viewpoint (robot and person hidden), as a query image.

        Args:
            name: the object.
            distance: horizontal distance from the object's centre to the camera, [m].
            angle_deg: direction of the camera seen from the object, counter-clockwise from the object's
                front (its local -y side, the side a picture shows), [deg]; None means 0. If the camera
                would stand inside furniture, outside the room or not see the object, the nearest
                direction in 15 deg steps that works is taken.
            height: camera height, [m]; None: the object's centre height (at least 0.1 m).

        Returns:
            RGB image with the head camera's size and field of view, shape (240, 320, 3), uint8.
        """
        self._check_open()
        if not distance > 0:
            raise ValueError(f"render_object_photo distance: expected > 0 m, got {distance}")
        centre = np.array(self.object_position(name))
        z = max(0.1, centre[2]) if height is None else float(height)
        eye = self._photo_viewpoint(name, centre, distance, z, math.radians(angle_deg or 0.0))
        hc = self.head.config
        aspect = math.tan(math.radians(hc.hfov_deg) / 2) / math.tan(math.radians(hc.vfov_deg) / 2)
        with self.hidden():
            return render_view(self.client, eye, centre, np.array([0.0, 0.0, 1.0]), hc.vfov_deg,
                               width=hc.image_size[0], height=hc.image_size[1], near=0.02, aspect=aspect)

    def _photo_viewpoint(self, name: str, centre: np.ndarray, distance: float, z: float,
                         offset: float) -> np.ndarray:
        """The free viewpoint nearest to the requested direction (24 directions tried), shape (3,), [m]."""
        yaw = next(o.yaw for o in self.config.objects if o.name == name)
        wanted = yaw - math.pi / 2 + offset
        grid = self.occupancy("person")
        body = self.scene.objects[name]
        for k in sorted(range(-12, 13), key=lambda k: (abs(k), -k)):
            a = wanted + k * math.pi / 12
            eye = np.array([centre[0] + distance * math.cos(a), centre[1] + distance * math.sin(a), z])
            if not bool(grid.is_free(eye[None, :2])[0]):
                continue
            hit = p.rayTest(eye.tolist(), centre.tolist(), physicsClientId=self.client)[0]
            if hit[0] in (body, -1):
                return eye
        return np.array([centre[0] + distance * math.cos(wanted), centre[1] + distance * math.sin(wanted), z])

    def hidden(self, extra: list[int] | None = None) -> Hide:
        """Context hiding the robot, what it holds, the person and the extra bodies (for one render)."""
        return Hide(self, extra)

    # ------------------------------------------------------------------------------------------ control
    def set_camera_enabled(self, which: Literal["ceiling", "head"], enabled: bool) -> None:
        """Switch a camera's rendering on or off (on again: the next tick has a frame).

        Args:
            which: "ceiling" or "head".
            enabled: render it when due (True) or never (False).
        """
        if which not in self._camera_on:
            raise ValueError(f"set_camera_enabled: expected 'ceiling' or 'head', got {which!r}")
        if enabled and not self._camera_on[which]:
            self._next_frame[which] = self.t + self._steps * self._dt
        self._camera_on[which] = bool(enabled)

    def set_person_walking(self, walking: bool, at: tuple[float, float] | None = None) -> None:
        """Let the person walk, or make it stand still (optionally moved to a spot first).

        Standing, the person keeps its heading; walking again, it starts new random legs from where it
        stands (drawing from its own random stream), or a paused replay resumes where it was.

        Args:
            walking: True to walk, False to stand.
            at: where to stand, (x, y) [m] on the person's free floor; None: where it is.
        """
        self._check_open()
        if self.person is None:
            return
        self._scene_version += 1
        logic = self.person.logic
        if walking:
            if isinstance(logic, StandingPerson):
                paused, self._person_paused = self._person_paused, None
                if paused is not None and not isinstance(paused, PersonWalker) and at is None:
                    self.person.logic = paused  # a replay resumes where it was paused
                else:
                    if at is not None:
                        start = np.array(at, float)
                        self._check_person_spot(start)
                    else:  # from where it stands: a pose on a cell's border may lie in a blocked cell
                        start = self._grids["person"].nearest_free(np.array(logic.pose()[:2], float))
                    self.person.logic = PersonWalker(self._grids["person"], self.person.config, self._person_rng,
                                                     start_xy=start)
            self.person.step(0.0)
            return
        x, y, yaw = logic.pose()
        if at is not None:
            self._check_person_spot(np.array(at, float))
            x, y = float(at[0]), float(at[1])
        if not isinstance(logic, StandingPerson):
            self._person_paused = logic
        self.person.logic = StandingPerson(x, y, yaw)
        self.person.step(0.0)

    def _check_person_spot(self, xy: np.ndarray) -> None:
        if not bool(self._grids["person"].is_free(xy.reshape(1, 2))[0]):
            raise ValueError(f"set_person_walking: ({xy[0]:.2f}, {xy[1]:.2f}) m is not free floor for the person")

    def teleport_robot(self, x: float, y: float, yaw: float) -> None:
        """Put the robot at (x [m], y [m], yaw [rad]) at rest."""
        self._check_open()
        self._scene_version += 1
        self.nao.teleport(x, y, yaw)

    def _check_open(self) -> None:
        if self._closed:
            raise RuntimeError("World is closed")

    def close(self) -> None:
        """Disconnect the PyBullet client (idempotent)."""
        if not self._closed:
            self._closed = True
            if getattr(self, "_ceiling_layers", None) is not None:
                self._ceiling_layers.close()
            if getattr(self, "nao", None) is not None:
                self.nao.close()
            try:
                p.disconnect(physicsClientId=self.client)
            except p.error:
                pass

    def __enter__(self) -> "World":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

"""World file schema: the frozen dataclasses a world YAML becomes, its constants and shared footprint geometry."""

from __future__ import annotations

import dataclasses
import math
import types
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

#: Colours the trackers rely on (RGB in [0, 1]); nothing in a world may look like them.
RESERVED_COLOURS: dict[str, tuple[float, float, float]] = {
    "person shirt orange": (1.0, 0.45, 0.0),
    "robot marker magenta": (1.0, 0.0, 1.0),
    "robot marker cyan": (0.0, 1.0, 1.0),
}
#: A colour closer than this (Euclidean, RGB in [0, 1]) to a reserved colour is rejected, [1].
RESERVED_RGB_DISTANCE: float = 0.35
#: Hue half-widths around each reserved colour within which a saturated colour is rejected, [deg]; they
#: cover the tracker's HSV bands (nao_bt.perception.detect: orange 10-44, magenta 276-324, cyan 160-200 deg).
RESERVED_HUE_DEG: dict[str, float] = {"person shirt orange": 18.0, "robot marker magenta": 25.0,
                                      "robot marker cyan": 21.0}
#: Saturation above which (and value above RESERVED_VALUE) a colour in a reserved hue band is rejected, [1]
#: (the tracker's band starts at 110/255).
RESERVED_SATURATION: float = 0.43
RESERVED_VALUE: float = 0.2
#: A texture whose share of reserved-looking pixels exceeds this is rejected, [1].
RESERVED_TEXTURE_SHARE: float = 0.005

FURNITURE_KINDS = ("box", "cylinder", "table", "chair", "sofa", "armchair", "shelf")
OBJECT_SHAPES = ("box", "cylinder")
WALLS = ("north", "south", "east", "west")

# ----------------------------------------------------------------------------------------------
# Dataclasses owned by the world file
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class RoomConfig:
    """The empty room: floor and four walls.

    Attributes:
        width: extent along world X, [m]; the floor spans x in [-width/2, width/2].
        depth: extent along world Y, [m]; the floor spans y in [-depth/2, depth/2].
        wall_height: height of the walls, [m].
        wall_thickness: thickness of the walls (outside the floor area), [m].
        floor_colour: RGB in [0, 1] multiplied with the floor texture.
        wall_colour: RGB in [0, 1] multiplied with the wall texture.
        floor_texture: PNG under the world's folder, or None for a flat colour.
        wall_texture: PNG under the world's folder, or None.
        texture_tile: floor and wall textures repeat every this many metres, [m].
    """

    width: float = 5.0  # [m]
    depth: float = 6.0  # [m]
    wall_height: float = 1.2  # [m]
    wall_thickness: float = 0.1  # [m]
    floor_colour: tuple[float, float, float] = (0.8, 0.75, 0.7)  # [1]
    wall_colour: tuple[float, float, float] = (0.9, 0.9, 0.88)  # [1]
    floor_texture: Path | None = None
    wall_texture: Path | None = None
    texture_tile: float = 1.0  # [m]


@dataclass(frozen=True)
class FurnitureConfig:
    """One static piece of furniture.

    Attributes:
        name: unique name.
        kind: box | cylinder | table | chair | sofa | armchair | shelf (see worlds/README.md).
        x: centre of the footprint along X, [m].
        y: centre of the footprint along Y, [m].
        yaw: rotation about Z, counter-clockwise, [rad] (the file gives degrees).
        size: (length along the local x, depth along the local y, height), [m]; a cylinder has
            length == depth == its diameter.
        colour: RGB in [0, 1].
        texture: PNG under the world's folder, or None.
        static: True for a fixed body (mass 0); False gives it ``mass``.
        mass: mass of a non-static piece, [kg].
    """

    name: str
    kind: str
    x: float  # [m]
    y: float  # [m]
    yaw: float  # [rad]
    size: tuple[float, float, float]  # [m]
    colour: tuple[float, float, float] = (0.6, 0.6, 0.6)  # [1]
    texture: Path | None = None
    static: bool = True
    mass: float = 20.0  # [kg]

    def support_height(self) -> float:
        """Height of the surface an object stands on (table top, seat, top of a box), [m]."""
        if self.kind in ("chair", "sofa", "armchair"):
            return seat_height(self.kind, self.size[2])
        return self.size[2]

    def footprint(self) -> np.ndarray:
        """The footprint's corners in world metres, shape (4, 2) (a cylinder: 24 points)."""
        return footprint_polygon(self.kind == "cylinder", self.x, self.y, self.yaw, self.size[0], self.size[1])


@dataclass(frozen=True)
class ObjectPlacement:
    """Where an object stands: the world file's own placement or one of its candidates.

    Attributes:
        x: centre along X, [m].
        y: centre along Y, [m].
        z: centre height above the floor, [m].
        yaw: rotation about Z, [rad].
        support: "floor", "wall" or the name of the furniture it stands on.
    """

    x: float  # [m]
    y: float  # [m]
    z: float  # [m]
    yaw: float = 0.0  # [rad]
    support: str = "floor"


@dataclass(frozen=True)
class ObjectConfig:
    """A small textured object the head camera can recognise.

    Attributes:
        name: unique name.
        shape: box | cylinder.
        size: (length, depth, height) in the object's frame, [m]; a cylinder has length == depth.
        x: centre along X, [m].
        y: centre along Y, [m].
        z: centre height above the floor, [m] (derived from ``support`` unless on a wall).
        yaw: rotation about Z, [rad] (a wall object is turned to face the room).
        support: "floor", "wall" or the name of a piece of furniture it stands on.
        colour: RGB in [0, 1] multiplied with the texture.
        texture: PNG under the world's folder, or None.
        graspable: whether the robot may pick it up.
        candidates: every placement an experiment may give the object: the world file's own
            position (index 0) followed by its ``candidates:``; empty: only where it stands.
    """

    name: str
    shape: str
    size: tuple[float, float, float]  # [m]
    x: float  # [m]
    y: float  # [m]
    z: float  # [m]
    yaw: float = 0.0  # [rad]
    support: str = "floor"
    colour: tuple[float, float, float] = (1.0, 1.0, 1.0)  # [1]
    texture: Path | None = None
    graspable: bool = False
    candidates: tuple[ObjectPlacement, ...] = ()

    def footprint(self) -> np.ndarray:
        """The footprint's corners in world metres, shape (4, 2) or (24, 2) for a cylinder."""
        return footprint_polygon(self.shape == "cylinder", self.x, self.y, self.yaw, self.size[0], self.size[1])

    @property
    def placement(self) -> ObjectPlacement:
        """Where the object stands now."""
        return ObjectPlacement(self.x, self.y, self.z, self.yaw, self.support)

    @property
    def placements(self) -> tuple[ObjectPlacement, ...]:
        """Every placement it may be given (``candidates``; without them, where it stands)."""
        return self.candidates or (self.placement,)

    def placed(self, where: ObjectPlacement) -> "ObjectConfig":
        """The same object at another placement (its placements unchanged)."""
        return dataclasses.replace(self, x=where.x, y=where.y, z=where.z, yaw=where.yaw, support=where.support)


@dataclass(frozen=True)
class CameraSection:
    """A camera as the world runs it: its frame rate plus the camera module's own config.

    Attributes:
        enabled: render this camera at all.
        rate_hz: frames per simulated second, [Hz] (at most control_hz: one frame per tick at most).
        config: nao_bt.sim.cameras' CeilingCameraConfig / HeadCameraConfig (a plain mapping while
            that module is missing).
    """

    enabled: bool = True
    rate_hz: float = 10.0  # [Hz] (paper: 10 fps)
    config: Any = None


@dataclass(frozen=True)
class PersonSection:
    """The walking person.

    Attributes:
        enabled: put a person in the room.
        clearance: distance the person keeps from furniture on its occupancy grid, [m].
        trajectory_csv: recorded trajectory (time, x, y) to replay instead of wandering, or None.
        config: nao_bt.sim.person's PersonConfig (a plain mapping while that module is missing).
    """

    enabled: bool = True
    clearance: float = 0.09  # [m] (occupancy.PERSON_CLEARANCE)
    trajectory_csv: Path | None = None
    config: Any = None


@dataclass(frozen=True)
class RobotSection:
    """The Nao's start pose and walk engine.

    Attributes:
        x: start position along X, [m].
        y: start position along Y, [m].
        yaw: start heading, counter-clockwise from +X, [rad] (the file gives degrees).
        clearance: distance the robot keeps from furniture on its occupancy grid, [m].
        walk: nao_bt.sim.nao's WalkConfig (a plain mapping while that module is missing).
    """

    x: float = 0.0  # [m]
    y: float = 0.0  # [m]
    yaw: float = 0.0  # [rad]
    clearance: float = 0.17  # [m] (occupancy.ROBOT_CLEARANCE)
    walk: Any = None


@dataclass(frozen=True)
class RatesConfig:
    """Fixed rates of the simulation loop.

    Attributes:
        physics_hz: physics steps per simulated second, [Hz].
        control_hz: control ticks per simulated second, [Hz] (a multiple of it must be physics_hz).
    """

    physics_hz: float = 120.0  # [Hz] (PyBullet default 240 measures the same gait at twice the cost: bench_physics_rate.py)
    control_hz: float = 10.0  # [Hz] (paper: camera and control at 10 fps)

    @property
    def steps_per_tick(self) -> int:
        """Physics steps in one control tick."""
        return int(round(self.physics_hz / self.control_hz))

    @property
    def control_period(self) -> float:
        """Duration of one control tick, [s]."""
        return 1.0 / self.control_hz


@dataclass(frozen=True)
class OccupancySection:
    """Occupancy grids of the furniture for planning (robot and person).

    Attributes:
        cell_size: side of one grid cell, [m].
    """

    cell_size: float = 0.05  # [m]


@dataclass(frozen=True)
class NarrowPathTrial:
    """One narrow-path test (the paper's Figs. 7 and 8): the robot starts where the map's best route is one it cannot walk.

    Attributes:
        start: robot start (x [m], y [m], yaw [rad]) (the file gives the yaw in degrees).
        person: where the person stands, (x, y), [m].
        late_obstacle: run this test with the world's late_obstacle placed (after mapping).
    """

    start: tuple[float, float, float]
    person: tuple[float, float]
    late_obstacle: bool = False


@dataclass(frozen=True)
class WorldConfig:
    """A whole world file, validated.

    Attributes:
        path: the world file, resolved.
        name: the world's name.
        seed: default seed of a run in this world.
        room, furniture, objects: the scene.
        ceiling, head: the two cameras.
        person, robot: the agents.
        sonar: nao_bt.sim.sonar's SonarConfig (or a mapping while that module is missing).
        rates: physics and control rates.
        occupancy: occupancy-grid settings.
        starts: named robot start poses, name -> (x [m], y [m], yaw [rad]).
        narrow_path: the narrow-path tests (Figs. 7 and 8), in file order (empty: none).
        late_obstacle: a piece of furniture placed only after mapping, for the tests marked
            late_obstacle (the paper's Fig. 8 Test 4), or None.
        faults: faults injected during the run (nao_bt.sim.faults), in file order then --fault order.
    """

    path: Path
    name: str
    seed: int
    room: RoomConfig
    furniture: tuple[FurnitureConfig, ...]
    objects: tuple[ObjectConfig, ...]
    ceiling: CameraSection
    head: CameraSection
    person: PersonSection
    robot: RobotSection
    sonar: Any
    rates: RatesConfig
    occupancy: OccupancySection = field(default_factory=OccupancySection)
    starts: Mapping[str, tuple[float, float, float]] = field(default_factory=lambda: types.MappingProxyType({}))
    narrow_path: tuple[NarrowPathTrial, ...] = ()
    late_obstacle: FurnitureConfig | None = None
    faults: tuple["FaultConfig", ...] = ()

    def furniture_named(self, name: str) -> FurnitureConfig:
        """The piece of furniture with this name (KeyError if none)."""
        for f in self.furniture:
            if f.name == name:
                return f
        raise KeyError(name)


# ----------------------------------------------------------------------------------------------
# Faults (a world file's `faults:` list and nao_bt.run --fault; applied by nao_bt.sim.faults)
# ----------------------------------------------------------------------------------------------

#: Fault kind -> the keys it takes besides `kind` and `at`, with their defaults (None: required for
#: obstacle's x/y; for kidnap's x/y/yaw None means a random free spot). Units: duration [s], x, y, size,
#: height [m], yaw [deg in the file, rad in FaultConfig], theta_rate [rad/s], x_rate [m/s].
FAULT_KINDS: dict[str, dict[str, float | None]] = {
    "camera_dropout": {"duration": 2.0},
    "person_occluded": {"duration": 3.0, "size": 0.8},
    "sonar_dropout": {"duration": 3.0},
    "sonar_stuck": {"duration": 3.0},
    "kidnap": {"x": None, "y": None, "yaw": None},
    "obstacle": {"duration": 20.0, "x": None, "y": None, "size": 0.3, "height": 0.5},
    "odometry_bias": {"duration": math.inf, "theta_rate": 0.02, "x_rate": 0.0},
}
#: Keys an obstacle fault must give.
FAULT_REQUIRED: dict[str, tuple[str, ...]] = {"obstacle": ("x", "y")}
#: Longest fault duration or latest start a file may give, [s] (one simulated day).
FAULT_MAX_TIME_S: float = 86400.0


@dataclass(frozen=True)
class FaultConfig:
    """One fault injected into the run by the World (the robot only sees its effect on the sensors).

    Attributes:
        kind: a key of FAULT_KINDS.
        at: simulation time the fault begins, [s].
        duration: how long it lasts, [s] (0 for kidnap, which is instantaneous; inf: to the end).
        x, y: kidnap target or obstacle centre, [m]; None for a kidnap: a random free spot.
        yaw: kidnap heading, [rad]; None: random.
        size: obstacle side or occluder side, [m] (nan where unused).
        height: obstacle height, [m] (nan where unused).
        theta_rate: odometry heading drift, [rad/s].
        x_rate: odometry forward drift, [m/s].
    """

    kind: str
    at: float  # [s]
    duration: float = 0.0  # [s]
    x: float | None = None  # [m]
    y: float | None = None  # [m]
    yaw: float | None = None  # [rad]
    size: float = math.nan  # [m]
    height: float = math.nan  # [m]
    theta_rate: float = 0.0  # [rad/s]
    x_rate: float = 0.0  # [m/s]

    @property
    def end(self) -> float:
        """Time the fault ends, [s]."""
        return self.at + self.duration


# ----------------------------------------------------------------------------------------------
# Geometry shared with the builder
# ----------------------------------------------------------------------------------------------


def seat_height(kind: str, height: float) -> float:
    """Seat height of a chair, sofa or armchair of the given overall height, [m]."""
    return min(0.45, 0.55 * height) if kind == "chair" else min(0.42, 0.5 * height)


def footprint_polygon(round_: bool, x: float, y: float, yaw: float, length: float, depth: float) -> np.ndarray:
    """Corners of a rotated rectangle (or a 24-gon for a round footprint), shape (n, 2), [m]."""
    if round_:
        a = np.linspace(0.0, 2.0 * np.pi, 24, endpoint=False)
        local = np.stack([0.5 * length * np.cos(a), 0.5 * depth * np.sin(a)], axis=1)
    else:
        hx, hy = 0.5 * length, 0.5 * depth
        local = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
    c, s = math.cos(yaw), math.sin(yaw)
    rot = np.array([[c, -s], [s, c]])
    return local @ rot.T + np.array([x, y])


def distance_to_polygon(point: Sequence[float], poly: np.ndarray) -> float:
    """Distance from a point to a convex polygon, 0 inside, [m].

    Args:
        point: (x, y), [m].
        poly: corners in counter-clockwise order, shape (n, 2), [m].
    """
    p = np.asarray(point, float)
    a, b = poly, np.roll(poly, -1, axis=0)
    edge = b - a
    cross = edge[:, 0] * (p[1] - a[:, 1]) - edge[:, 1] * (p[0] - a[:, 0])
    if np.all(cross >= 0.0):
        return 0.0
    t = np.clip(np.einsum("ij,ij->i", p - a, edge) / np.einsum("ij,ij->i", edge, edge), 0.0, 1.0)
    closest = a + t[:, None] * edge
    return float(np.min(np.linalg.norm(closest - p, axis=1)))


def reserved_colour_mask(rgb: np.ndarray) -> np.ndarray:
    """Which colours look like a tracker colour (RESERVED_COLOURS).

    Args:
        rgb: colours in [0, 1], shape (..., 3).

    Returns:
        Boolean mask, shape (...,): True where a colour is within RESERVED_RGB_DISTANCE of a reserved
        colour, or within its hue band (RESERVED_HUE_DEG) with saturation above RESERVED_SATURATION and
        value above RESERVED_VALUE.
    """
    rgb = np.asarray(rgb, float)
    mx, mn = rgb.max(axis=-1), rgb.min(axis=-1)
    sat = np.where(mx > 0, (mx - mn) / np.maximum(mx, 1e-9), 0.0)
    hue = _hue_deg(rgb)
    mask = np.zeros(rgb.shape[:-1], bool)
    for name, ref in RESERVED_COLOURS.items():
        ref_a = np.asarray(ref)
        mask |= np.linalg.norm(rgb - ref_a, axis=-1) < RESERVED_RGB_DISTANCE
        dh = np.abs((hue - float(_hue_deg(ref_a)) + 180.0) % 360.0 - 180.0)
        mask |= (dh < RESERVED_HUE_DEG[name]) & (sat > RESERVED_SATURATION) & (mx > RESERVED_VALUE)
    return mask


def _hue_deg(rgb: np.ndarray) -> np.ndarray:
    """HSV hue of colours in [0, 1], shape (...,), [deg]."""
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    mx, mn = rgb.max(axis=-1), rgb.min(axis=-1)
    c = np.maximum(mx - mn, 1e-12)
    h = np.where(mx == r, ((g - b) / c) % 6.0, np.where(mx == g, (b - r) / c + 2.0, (r - g) / c + 4.0))
    return (60.0 * h) % 360.0

"""World files: load and validate a YAML world into frozen dataclasses (``load_world``)."""

from __future__ import annotations

import dataclasses
import difflib
import importlib
import math
import types
import typing
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from nao_bt.errors import ConfigError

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

    def footprint(self) -> np.ndarray:
        """The footprint's corners in world metres, shape (4, 2) or (24, 2) for a cylinder."""
        return footprint_polygon(self.shape == "cylinder", self.x, self.y, self.yaw, self.size[0], self.size[1])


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

    physics_hz: float = 240.0  # [Hz]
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
    """The paper's Fig. 7 trial: the robot starts on one side of a gap it cannot pass, the person stands on the other.

    Attributes:
        start: robot start (x [m], y [m], yaw [rad]) (the file gives the yaw in degrees).
        person: where the person stands, (x, y), [m].
    """

    start: tuple[float, float, float]
    person: tuple[float, float]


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
        narrow_path: the Fig. 7 trial, or None.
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
    narrow_path: NarrowPathTrial | None = None

    def furniture_named(self, name: str) -> FurnitureConfig:
        """The piece of furniture with this name (KeyError if none)."""
        for f in self.furniture:
            if f.name == name:
                return f
        raise KeyError(name)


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


# ----------------------------------------------------------------------------------------------
# Loading
# ----------------------------------------------------------------------------------------------

_EXTERNAL = {
    "ceiling": ("nao_bt.sim.cameras", "CeilingCameraConfig"),
    "head": ("nao_bt.sim.cameras", "HeadCameraConfig"),
    "person": ("nao_bt.sim.person", "PersonConfig"),
    "walk": ("nao_bt.sim.nao", "WalkConfig"),
    "sonar": ("nao_bt.sim.sonar", "SonarConfig"),
}


def external_config_class(section: str) -> type | None:
    """The config dataclass another sim module defines for a section, or None if not importable."""
    module, name = _EXTERNAL[section]
    try:
        cls = getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError):
        return None
    return cls if dataclasses.is_dataclass(cls) else None


class _Loader:
    """Validates one world file; every error names the file and the field path."""

    def __init__(self, path: Path) -> None:
        self.shown = str(path)
        self.path = path
        self.folder = path.resolve().parent

    def fail(self, where: str, msg: str) -> typing.NoReturn:
        """Raise a ConfigError for field path ``where``."""
        raise ConfigError(f"{self.shown}: {where}: {msg}" if where else f"{self.shown}: {msg}")

    # -- scalar checks -------------------------------------------------------------------------

    def mapping(self, value: Any, where: str, allowed: Sequence[str]) -> dict[str, Any]:
        """Check value is a mapping with only allowed keys (suggesting the closest name)."""
        if value is None:
            return {}
        if not isinstance(value, Mapping):
            self.fail(where, f"expected a mapping of {', '.join(allowed)}, got {_show(value)}")
        for key in value:
            if isinstance(key, bool):
                self.fail(_join(where, str(key)), "a key read as a boolean: YAML 1.1 turns on/off/yes/no "
                                                  "into true/false; quote it or use another name")
            if not isinstance(key, str) or key not in allowed:
                close = difflib.get_close_matches(str(key), list(allowed), n=1, cutoff=0.5)
                hint = f" (did you mean '{close[0]}'?)" if close else f" (expected one of: {', '.join(allowed)})"
                self.fail(_join(where, str(key)), f"unknown key{hint}")
        return dict(value)

    def number(self, value: Any, where: str, positive: bool = False, nonneg: bool = False) -> float:
        """Check value is a finite real number (optionally > 0 or >= 0)."""
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            self.fail(where, f"expected a number, got {_show(value)}")
        if positive and value <= 0:
            self.fail(where, f"expected a positive number, got {_show(value)}")
        if nonneg and value < 0:
            self.fail(where, f"expected a number >= 0, got {_show(value)}")
        return float(value)

    def integer(self, value: Any, where: str) -> int:
        """Check value is an integer."""
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(where, f"expected an integer, got {_show(value)}")
        return int(value)

    def boolean(self, value: Any, where: str) -> bool:
        """Check value is true or false."""
        if not isinstance(value, bool):
            self.fail(where, f"expected true or false, got {_show(value)}")
        return value

    def string(self, value: Any, where: str, choices: Sequence[str] | None = None) -> str:
        """Check value is a string (optionally one of choices)."""
        if not isinstance(value, str) or not value:
            self.fail(where, f"expected a non-empty string, got {_show(value)}")
        if choices is not None and value not in choices:
            close = difflib.get_close_matches(value, list(choices), n=1, cutoff=0.5)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            self.fail(where, f"expected one of {', '.join(choices)}, got {_show(value)}{hint}")
        return value

    def numbers(self, value: Any, where: str, n: int, positive: bool = False) -> tuple[float, ...]:
        """Check value is a list of n numbers (optionally all > 0)."""
        what = f"{n} positive numbers" if positive else f"{n} numbers"
        ok = isinstance(value, (list, tuple)) and len(value) == n and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value)
        if not ok or (positive and any(v <= 0 for v in value)):
            self.fail(where, f"expected {what}, got {_show(value)}")
        return tuple(float(v) for v in value)

    def colour(self, value: Any, where: str) -> tuple[float, float, float]:
        """Check value is an RGB triple in [0, 1] that does not look like a tracker colour."""
        rgb = self.numbers(value, where, 3)
        if any(not 0.0 <= c <= 1.0 for c in rgb):
            self.fail(where, f"expected 3 numbers in [0, 1] (RGB), got {_show(value)}")
        if reserved_colour_mask(np.asarray(rgb)):
            self.fail(where, f"colour {_show(value)} is too close to a colour reserved for the trackers "
                             f"({_reserved_text()}); pick another")
        return rgb

    def file(self, value: Any, where: str, confine: bool = True) -> Path:
        """Check value names an existing file, relative to the world file's folder (and inside it)."""
        rel = self.string(value, where)
        resolved = (self.folder / rel).resolve()
        if confine and not resolved.is_relative_to(self.folder):
            self.fail(where, f"path {rel!r} leaves the world's folder {self.folder}")
        if not resolved.is_file():
            self.fail(where, f"file {rel!r} does not exist (looked for {resolved})")
        return resolved

    def texture(self, value: Any, where: str, colour: Sequence[float]) -> Path | None:
        """Check a texture path (or null) and that the tinted texture avoids the tracker colours."""
        if value is None:
            return None
        path = self.file(value, where)
        import cv2  # local: only texture checks need OpenCV

        img = cv2.imread(str(path), cv2.IMREAD_COLOR)
        if img is None or img.size == 0:
            self.fail(where, f"{value!r} is not a readable image (PNG or JPEG expected)")
        rgb = img[..., ::-1].astype(float) / 255.0 * np.asarray(colour)
        share = float(np.mean(reserved_colour_mask(rgb)))
        if share > RESERVED_TEXTURE_SHARE:
            self.fail(where, f"{share:.1%} of the texture's pixels look like a tracker colour "
                             f"({_reserved_text()}); at most {RESERVED_TEXTURE_SHARE:.1%} allowed")
        return path

    # -- dataclasses of other modules ----------------------------------------------------------

    def external(self, section: str, raw: dict[str, Any], where: str) -> Any:
        """Build another module's config dataclass from the remaining keys of a section."""
        cls = external_config_class(section)
        if cls is None:
            return types.MappingProxyType(dict(raw))
        return self.dataclass_from(cls, raw, where)

    def dataclass_from(self, cls: type, raw: Mapping[str, Any], where: str) -> Any:
        """Build dataclass ``cls`` from a mapping, checking names and types from its type hints."""
        names = [f.name for f in dataclasses.fields(cls) if f.init]
        self.mapping(raw, where, names)
        hints = typing.get_type_hints(cls)
        kwargs = {k: self.coerce(v, hints.get(k, Any), _join(where, k)) for k, v in raw.items()}
        try:
            return cls(**kwargs)
        except (ValueError, TypeError, ConfigError) as exc:
            self.fail(where, str(exc))

    def coerce(self, value: Any, hint: Any, where: str) -> Any:
        """Check a value against a type hint; converts lists to tuples and strings to paths."""
        origin, args = typing.get_origin(hint), typing.get_args(hint)
        if origin in (typing.Union, types.UnionType):
            if value is None and type(None) in args:
                return None
            rest = [a for a in args if a is not type(None)]
            return self.coerce(value, rest[0], where) if len(rest) == 1 else value
        if origin is typing.Literal:
            return self.string(value, where, [str(a) for a in args])
        if origin is tuple:
            if not isinstance(value, (list, tuple)):
                self.fail(where, f"expected a list, got {_show(value)}")
            if len(args) == 2 and args[1] is Ellipsis:
                return tuple(self.coerce(v, args[0], f"{where}[{i}]") for i, v in enumerate(value))
            if len(value) != len(args):
                self.fail(where, f"expected a list of {len(args)} values, got {_show(value)}")
            return tuple(self.coerce(v, a, f"{where}[{i}]") for i, (v, a) in enumerate(zip(value, args)))
        if hint is float:
            return self.number(value, where)
        if hint is bool:
            return self.boolean(value, where)
        if hint is int:
            return self.integer(value, where)
        if hint is str:
            return self.string(value, where)
        if hint is Path:
            return self.file(value, where, confine=False)
        if isinstance(hint, type) and dataclasses.is_dataclass(hint):
            return self.dataclass_from(hint, value if isinstance(value, Mapping) else self.mapping(value, where, []),
                                       where)
        return value

    # -- sections ------------------------------------------------------------------------------

    def room(self, raw: Any) -> RoomConfig:
        """The room section."""
        keys = [f.name for f in dataclasses.fields(RoomConfig)]
        d = self.mapping(raw, "room", keys)
        if not d:
            self.fail("room", "missing: the world needs a room with width and depth")
        out: dict[str, Any] = {}
        for k in ("width", "depth", "wall_height", "wall_thickness", "texture_tile"):
            if k in d:
                out[k] = self.number(d[k], f"room.{k}", positive=True)
        for k in ("floor_colour", "wall_colour"):
            if k in d:
                out[k] = self.colour(d[k], f"room.{k}")
        defaults = RoomConfig()
        out["floor_texture"] = self.texture(d.get("floor_texture"), "room.floor_texture",
                                            out.get("floor_colour", defaults.floor_colour))
        out["wall_texture"] = self.texture(d.get("wall_texture"), "room.wall_texture",
                                           out.get("wall_colour", defaults.wall_colour))
        return RoomConfig(**out)

    def furniture(self, raw: Any, room: RoomConfig) -> tuple[FurnitureConfig, ...]:
        """The furniture list."""
        items = self.listing(raw, "furniture")
        keys = ["name", "kind", "position", "yaw", "size", "colour", "texture", "static", "mass"]
        out: list[FurnitureConfig] = []
        for i, item in enumerate(items):
            w = f"furniture[{i}]"
            d = self.mapping(item, w, keys)
            for req in ("name", "kind", "position", "size"):
                if req not in d:
                    self.fail(w, f"missing key '{req}'")
            name = self.string(d["name"], f"{w}.name")
            kind = self.string(d["kind"], f"{w}.kind", FURNITURE_KINDS)
            x, y = self.numbers(d["position"], f"{w}.position", 2)
            size = self.numbers(d["size"], f"{w}.size", 3, positive=True)
            if kind == "cylinder" and not math.isclose(size[0], size[1]):
                self.fail(f"{w}.size", f"a cylinder needs length == depth (its diameter), got {_show(d['size'])}")
            colour = self.colour(d["colour"], f"{w}.colour") if "colour" in d else FurnitureConfig.colour
            piece = FurnitureConfig(
                name=name, kind=kind, x=x, y=y, yaw=math.radians(self.number(d.get("yaw", 0.0), f"{w}.yaw")),
                size=size, colour=colour, texture=self.texture(d.get("texture"), f"{w}.texture", colour),
                static=self.boolean(d.get("static", True), f"{w}.static"),
                mass=self.number(d.get("mass", FurnitureConfig.mass), f"{w}.mass", positive=True))
            self.inside_room(piece.footprint(), room, f"{w}.position", f"furniture '{name}'")
            out.append(piece)
        self.unique([f.name for f in out], "furniture")
        return tuple(out)

    def objects(self, raw: Any, room: RoomConfig, furniture: Sequence[FurnitureConfig]) -> tuple[ObjectConfig, ...]:
        """The object list; z is derived from what each object stands on."""
        items = self.listing(raw, "objects")
        keys = ["name", "shape", "size", "position", "yaw", "support", "colour", "texture", "graspable"]
        by_name = {f.name: f for f in furniture}
        out: list[ObjectConfig] = []
        for i, item in enumerate(items):
            w = f"objects[{i}]"
            d = self.mapping(item, w, keys)
            for req in ("name", "shape", "size", "position"):
                if req not in d:
                    self.fail(w, f"missing key '{req}'")
            name = self.string(d["name"], f"{w}.name")
            shape = self.string(d["shape"], f"{w}.shape", OBJECT_SHAPES)
            size = self.numbers(d["size"], f"{w}.size", 3, positive=True)
            if shape == "cylinder" and not math.isclose(size[0], size[1]):
                self.fail(f"{w}.size", f"a cylinder needs length == depth (its diameter), got {_show(d['size'])}")
            on = self.string(d.get("support", "floor"), f"{w}.support", ["floor", "wall", *by_name])
            yaw = math.radians(self.number(d.get("yaw", 0.0), f"{w}.yaw"))
            if on == "wall":
                x, y, z = self.numbers(d["position"], f"{w}.position", 3)
                x, y, yaw = self.snap_to_wall(x, y, size, room, f"{w}.position")
                if not size[2] / 2 <= z <= room.wall_height - size[2] / 2:
                    self.fail(f"{w}.position", f"height {z} m puts the picture outside the wall "
                                               f"(0 to {room.wall_height} m)")
            else:
                x, y = self.numbers(d["position"], f"{w}.position", 2)
                base = 0.0 if on == "floor" else by_name[on].support_height()
                z = base + size[2] / 2
                if on != "floor" and distance_to_polygon((x, y), by_name[on].footprint()) > 0:
                    self.fail(f"{w}.position", f"({x}, {y}) is not on '{on}' (its footprint spans "
                                               f"{_show_box(by_name[on].footprint())})")
            colour = self.colour(d["colour"], f"{w}.colour") if "colour" in d else ObjectConfig.colour
            obj = ObjectConfig(name=name, shape=shape, size=size, x=x, y=y, z=z, yaw=yaw, support=on, colour=colour,
                               texture=self.texture(d.get("texture"), f"{w}.texture", colour),
                               graspable=self.boolean(d.get("graspable", False), f"{w}.graspable"))
            if on == "floor":
                self.inside_room(obj.footprint(), room, f"{w}.position", f"object '{name}'")
            out.append(obj)
        self.unique([o.name for o in out] + [f.name for f in furniture], "objects")
        return tuple(out)

    def snap_to_wall(self, x: float, y: float, size: Sequence[float], room: RoomConfig,
                     where: str) -> tuple[float, float, float]:
        """Move a wall object flat onto the nearest wall, facing the room; returns (x, y, yaw [rad])."""
        hw, hd = room.width / 2, room.depth / 2
        gaps = {"east": hw - x, "west": x + hw, "north": hd - y, "south": y + hd}
        wall = min(gaps, key=gaps.__getitem__)
        if gaps[wall] > 0.3:
            self.fail(where, f"({x}, {y}) is {gaps[wall]:.2f} m from the nearest wall; a wall object "
                             f"must be within 0.3 m of one")
        t = size[1] / 2  # the object's local y is its thickness; it faces along local -y
        if wall == "north":
            return x, hd - t, 0.0
        if wall == "south":
            return x, -hd + t, math.pi
        if wall == "east":
            return hw - t, y, -math.pi / 2
        return -hw + t, y, math.pi / 2

    def cameras(self, raw: Any) -> tuple[CameraSection, CameraSection]:
        """The cameras section: ceiling and head."""
        d = self.mapping(raw, "cameras", ["ceiling", "head"])
        return self.camera(d.get("ceiling"), "ceiling"), self.camera(d.get("head"), "head")

    def camera(self, raw: Any, which: str) -> CameraSection:
        """One camera: rate_hz and enabled are the world's; the rest goes to the camera's config."""
        where = f"cameras.{which}"
        cls = external_config_class(which)
        own = ["enabled", "rate_hz"]
        theirs = [f.name for f in dataclasses.fields(cls) if f.init] if cls else []
        d = self.mapping(raw, where, own + theirs) if cls else dict(self.mapping_any(raw, where))
        enabled = self.boolean(d.get("enabled", True), f"{where}.enabled")
        rate = self.number(d.get("rate_hz", CameraSection.rate_hz), f"{where}.rate_hz", positive=True)
        for k in own:
            if k not in theirs:
                d.pop(k, None)
        return CameraSection(enabled=enabled, rate_hz=rate, config=self.external(which, d, where))

    def person(self, raw: Any, room: RoomConfig) -> PersonSection:
        """The person section (a trajectory CSV is read and checked against the room now)."""
        cls = external_config_class("person")
        own = ["enabled", "clearance", "trajectory_csv"]
        theirs = [f.name for f in dataclasses.fields(cls) if f.init] if cls else []
        d = self.mapping(raw, "person", own + theirs) if cls else dict(self.mapping_any(raw, "person"))
        enabled = self.boolean(d.get("enabled", True), "person.enabled")
        clearance = self.number(d.get("clearance", PersonSection.clearance), "person.clearance", positive=True)
        csv = d.get("trajectory_csv")
        csv_path = None if csv is None else self.file(csv, "person.trajectory_csv", confine=False)
        if csv_path is not None:
            self.trajectory(csv_path, room)
        for k in own:
            if k not in theirs:
                d.pop(k, None)
        if "trajectory_csv" in theirs:
            d["trajectory_csv"] = None if csv_path is None else str(csv_path)
        if "clearance" in theirs:
            d["clearance"] = clearance
        return PersonSection(enabled=enabled, clearance=clearance, trajectory_csv=csv_path,
                             config=self.external("person", d, "person"))

    def trajectory(self, path: Path, room: RoomConfig) -> None:
        """Check a person trajectory CSV with nao_bt.sim.replay's reader (when that module is there)."""
        try:
            from nao_bt.sim.replay import load_trajectory
        except ImportError:
            return
        from nao_bt.errors import TrajectoryError

        try:
            load_trajectory(path, (room.width, room.depth))
        except TrajectoryError as exc:
            self.fail("person.trajectory_csv", str(exc))

    def robot(self, raw: Any, room: RoomConfig, furniture: Sequence[FurnitureConfig],
              objects: Sequence[ObjectConfig]) -> RobotSection:
        """The robot section; the start pose must be in the room and clear of furniture."""
        d = self.mapping(raw, "robot", ["x", "y", "yaw", "clearance", "walk"])
        x = self.number(d.get("x", 0.0), "robot.x")
        y = self.number(d.get("y", 0.0), "robot.y")
        yaw = math.radians(self.number(d.get("yaw", 0.0), "robot.yaw"))
        clearance = self.number(d.get("clearance", RobotSection.clearance), "robot.clearance", positive=True)
        self.clear_spot(x, y, clearance, room, furniture, objects, "robot", "robot", "start")
        walk_cfg = self.external("walk", dict(self.mapping_any(d.get("walk"), "robot.walk")), "robot.walk")
        return RobotSection(x=x, y=y, yaw=yaw, clearance=clearance, walk=walk_cfg)

    def clear_spot(self, x: float, y: float, clearance: float, room: RoomConfig, furniture: Sequence[FurnitureConfig],
                   objects: Sequence[ObjectConfig], where: str, who: str, what_spot: str) -> None:
        """Check (x, y) lies in the room and at least `clearance` from walls and footprints."""
        hw, hd = room.width / 2 - clearance, room.depth / 2 - clearance
        if not (-hw <= x <= hw and -hd <= y <= hd):
            field_ = where + (".x" if abs(x) > hw else ".y") if where == "robot" else where
            self.fail(field_, f"{what_spot} ({x}, {y}) is outside the room or within the {who} clearance "
                              f"{clearance} m of a wall (x must be in [{-hw:.2f}, {hw:.2f}], y in "
                              f"[{-hd:.2f}, {hd:.2f}])")
        obstacles = [(f"furniture '{f.name}'", f.footprint()) for f in furniture]
        obstacles += [(f"object '{o.name}'", o.footprint()) for o in objects if o.support == "floor"]
        for what, poly in obstacles:
            gap = distance_to_polygon((x, y), poly)
            if gap < clearance:
                self.fail(where, f"{what_spot} ({x}, {y}) is {'inside' if gap == 0 else f'{gap:.2f} m from'} "
                                 f"{what}; the {who} needs a clearance of {clearance} m")

    def pose(self, value: Any, where: str) -> tuple[float, float, float]:
        """A pose [x, y, yaw_deg] -> (x, y, yaw [rad])."""
        x, y, yaw = self.numbers(value, where, 3)
        return x, y, math.radians(yaw)

    def starts(self, raw: Any, room: RoomConfig, furniture: Sequence[FurnitureConfig],
               objects: Sequence[ObjectConfig], robot: RobotSection) -> Mapping[str, tuple[float, float, float]]:
        """Named robot start poses: name -> [x, y, yaw_deg], each clear like the robot's start."""
        d = self.mapping_any(raw, "starts")
        out: dict[str, tuple[float, float, float]] = {}
        for name, value in d.items():
            w = f"starts.{name}"
            pose = self.pose(value, w)
            self.clear_spot(pose[0], pose[1], robot.clearance, room, furniture, objects, w, "robot", "start")
            out[str(name)] = pose
        return types.MappingProxyType(out)

    def narrow_path(self, raw: Any, room: RoomConfig, furniture: Sequence[FurnitureConfig],
                    objects: Sequence[ObjectConfig], robot: RobotSection,
                    person: PersonSection) -> NarrowPathTrial | None:
        """The Fig. 7 trial: start [x, y, yaw_deg] clear for the robot, person [x, y] clear for the person."""
        if raw is None:
            return None
        d = self.mapping(raw, "narrow_path", ["start", "person"])
        for req in ("start", "person"):
            if req not in d:
                self.fail("narrow_path", f"missing key '{req}'")
        start = self.pose(d["start"], "narrow_path.start")
        self.clear_spot(start[0], start[1], robot.clearance, room, furniture, objects, "narrow_path.start",
                        "robot", "start")
        px, py = self.numbers(d["person"], "narrow_path.person", 2)
        self.clear_spot(px, py, person.clearance, room, furniture, objects, "narrow_path.person", "person",
                        "position")
        return NarrowPathTrial(start=start, person=(px, py))

    def sonar(self, raw: Any) -> Any:
        """The sonar section, handed whole to nao_bt.sim.sonar's SonarConfig."""
        cls = external_config_class("sonar")
        if cls is None:
            return types.MappingProxyType(dict(self.mapping_any(raw, "sonar")))
        return self.dataclass_from(cls, self.mapping_any(raw, "sonar"), "sonar")

    def rates(self, raw: Any, ceiling: CameraSection, head: CameraSection) -> RatesConfig:
        """The rates section; physics must be a whole multiple of control, cameras at most control."""
        d = self.mapping(raw, "rates", ["physics_hz", "control_hz"])
        rates = RatesConfig(
            physics_hz=self.number(d.get("physics_hz", RatesConfig.physics_hz), "rates.physics_hz", positive=True),
            control_hz=self.number(d.get("control_hz", RatesConfig.control_hz), "rates.control_hz", positive=True))
        ratio = rates.physics_hz / rates.control_hz
        if abs(ratio - round(ratio)) > 1e-9 or ratio < 1:
            self.fail("rates.physics_hz", f"expected a whole multiple of control_hz ({rates.control_hz}), "
                                          f"got {rates.physics_hz}")
        for cam, name in ((ceiling, "ceiling"), (head, "head")):
            if cam.rate_hz > rates.control_hz + 1e-9:
                self.fail(f"cameras.{name}.rate_hz", f"at most one frame per control tick: expected <= "
                                                     f"rates.control_hz ({rates.control_hz}), got {cam.rate_hz}")
        return rates

    # -- helpers -------------------------------------------------------------------------------

    def mapping_any(self, value: Any, where: str) -> Mapping[str, Any]:
        """Check value is a mapping (or null) without restricting its keys."""
        if value is None:
            return {}
        if not isinstance(value, Mapping):
            self.fail(where, f"expected a mapping, got {_show(value)}")
        return value

    def listing(self, value: Any, where: str) -> list[Any]:
        """Check value is a list (or null)."""
        if value is None:
            return []
        if not isinstance(value, list):
            self.fail(where, f"expected a list, got {_show(value)}")
        return value

    def unique(self, names: Sequence[str], where: str) -> None:
        """Check names are unique."""
        seen: set[str] = set()
        for n in names:
            if n in seen:
                self.fail(where, f"name '{n}' is used twice; names must be unique")
            seen.add(n)

    def inside_room(self, poly: np.ndarray, room: RoomConfig, where: str, what: str) -> None:
        """Check a footprint lies on the floor."""
        hw, hd = room.width / 2 + 1e-6, room.depth / 2 + 1e-6
        if np.any(np.abs(poly[:, 0]) > hw) or np.any(np.abs(poly[:, 1]) > hd):
            self.fail(where, f"{what} reaches outside the room (floor spans x in [{-room.width / 2}, "
                             f"{room.width / 2}], y in [{-room.depth / 2}, {room.depth / 2}] m)")


def load_world(path: str | Path) -> WorldConfig:
    """Read and validate a world file.

    Args:
        path: the YAML world file (see worlds/README.md for its fields).

    Returns:
        The validated world.

    Raises:
        ConfigError: the file is missing or unreadable, is not valid YAML (the message gives the
            line), or a field is unknown, of the wrong type or out of range (the message names
            the file and the field path, e.g. ``furniture[2].size``).
    """
    path = Path(path)
    ld = _Loader(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        ld.fail("", "world file not found")
    except (OSError, UnicodeDecodeError) as exc:
        ld.fail("", f"cannot read the world file ({exc.__class__.__name__}: {exc})")
    try:
        raw = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = f"line {mark.line + 1}, column {mark.column + 1}" if mark is not None else "unknown line"
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        ld.fail(line, f"YAML syntax error: {problem}")
    if raw is None:
        ld.fail("", "the file is empty; a world needs at least a room")
    top = ["name", "seed", "room", "furniture", "objects", "cameras", "person", "robot", "sonar", "rates",
           "occupancy", "starts", "narrow_path"]
    d = ld.mapping(raw, "", top)
    room = ld.room(d.get("room"))
    furniture = ld.furniture(d.get("furniture"), room)
    objects = ld.objects(d.get("objects"), room, furniture)
    ceiling, head = ld.cameras(d.get("cameras"))
    occ = ld.mapping(d.get("occupancy"), "occupancy", ["cell_size"])
    occupancy = OccupancySection(cell_size=ld.number(occ.get("cell_size", OccupancySection.cell_size),
                                                     "occupancy.cell_size", positive=True))
    person = ld.person(d.get("person"), room)
    robot = ld.robot(d.get("robot"), room, furniture, objects)
    return WorldConfig(
        path=path.resolve(),
        name=ld.string(d.get("name", path.stem), "name"),
        seed=ld.integer(d.get("seed", 0), "seed"),
        room=room, furniture=furniture, objects=objects, ceiling=ceiling, head=head,
        person=person, robot=robot,
        sonar=ld.sonar(d.get("sonar")),
        rates=ld.rates(d.get("rates"), ceiling, head),
        occupancy=occupancy,
        starts=ld.starts(d.get("starts"), room, furniture, objects, robot),
        narrow_path=ld.narrow_path(d.get("narrow_path"), room, furniture, objects, robot, person))


def _join(where: str, key: str) -> str:
    """Join a field path and a key: 'room' + 'width' -> 'room.width'."""
    return f"{where}.{key}" if where else key


def _show(value: Any) -> str:
    """A short rendering of a YAML value for messages."""
    text = "null" if value is None else repr(value) if isinstance(value, str) else str(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _show_box(poly: np.ndarray) -> str:
    """'x in [a, b], y in [c, d]' for a polygon, [m]."""
    lo, hi = poly.min(axis=0), poly.max(axis=0)
    return f"x in [{lo[0]:.2f}, {hi[0]:.2f}], y in [{lo[1]:.2f}, {hi[1]:.2f}]"


def _reserved_text() -> str:
    """The reserved colours, for messages."""
    return ", ".join(f"{k} {v}" for k, v in RESERVED_COLOURS.items())

"""Loading a world file: YAML through the safe loader, every section validated into nao_bt.sim.config's dataclasses."""

from __future__ import annotations

import dataclasses
import math
import stat
import types
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from nao_bt.limits import (ANGLE_DEG, CELL_SIZE_MAX_M, CELL_SIZE_MIN_M, CONTROL_HZ, CONTROL_HZ_MIN, GRID_CELLS,
                           IMAGE_FILE_BYTES, LENGTH_M, MASS_KG, PHYSICS_HZ, ROOM_SIDE_M, SEED_MAX, STEPS_PER_TICK,
                           TEXTURE_PIXELS, TEXTURE_TOTAL_PIXELS, WALL_HEIGHT_M, WORLD_FILE_BYTES, WORLD_STARTS)
from nao_bt.image_header import image_size
from nao_bt.quiet import quiet_stderr
from nao_bt.errors import ConfigError
from nao_bt.sim.config import (FURNITURE_KINDS, OBJECT_SHAPES, RESERVED_COLOURS, RESERVED_TEXTURE_SHARE, CameraSection,
                               FurnitureConfig, ObjectConfig, ObjectPlacement, OccupancySection, PersonSection,
                               RatesConfig, RobotSection, RoomConfig, WorldConfig, distance_to_polygon,
                               reserved_colour_mask)
from nao_bt.sim.config import FAULT_KINDS, FAULT_MAX_TIME_S, FAULT_REQUIRED, FaultConfig, footprint_polygon
from nao_bt.sim.fields import FieldReader, external_config_class, join_path, show_value
from nao_bt.sim.layout import check_placements_apart, late_obstacle, narrow_path_tests, object_candidates
from nao_bt.yaml_bounded import bounded_safe_load, yaml_error_where


class _Loader(FieldReader):
    """Validates one world file; every error names the file and the field path.

    Attributes:
        images: textures decoded so far, by resolved path (each file is checked once).
        texture_pixels: pixels of the distinct textures so far, [px].
    """

    def __init__(self, path: Path) -> None:
        super().__init__(path)
        self.images: dict[Path, np.ndarray] = {}
        self.texture_pixels = 0

    def colour(self, value: Any, where: str) -> tuple[float, float, float]:
        """Check value is an RGB triple in [0, 1] that does not look like a tracker colour."""
        rgb = self.numbers(value, where, 3)
        if any(not 0.0 <= c <= 1.0 for c in rgb):
            self.fail(where, f"expected 3 numbers in [0, 1] (RGB), got {show_value(value)}")
        if reserved_colour_mask(np.asarray(rgb)):
            self.fail(where, f"colour {show_value(value)} is too close to a colour reserved for the trackers "
                             f"({_reserved_text()}); pick another")
        return rgb

    def texture(self, value: Any, where: str, colour: Sequence[float]) -> Path | None:
        """Check a texture path (or null) and that the tinted texture avoids the tracker colours."""
        if value is None:
            return None
        path = self.file(value, where)
        img = self.image(path, where)
        step = max(1, math.ceil(math.sqrt(img.shape[0] * img.shape[1] / _SHARE_SAMPLE_PIXELS)))
        rgb = img[::step, ::step, ::-1].astype(float) / 255.0 * np.asarray(colour)
        share = float(np.mean(reserved_colour_mask(rgb)))
        if share > RESERVED_TEXTURE_SHARE:
            self.fail(where, f"{share:.1%} of the texture's pixels look like a tracker colour "
                             f"({_reserved_text()}); at most {RESERVED_TEXTURE_SHARE:.1%} allowed")
        return path

    def image(self, path: Path, where: str) -> np.ndarray:
        """Decode a texture as BGR uint8 after checking its file size and header (PNG or JPEG, at most TEXTURE_PIXELS)."""
        import cv2  # local: only texture checks need OpenCV

        if path in self.images:
            return self.images[path]
        shown = show_value(str(path.relative_to(self.folder)) if path.is_relative_to(self.folder) else str(path))
        try:
            size = path.stat().st_size
            if size > IMAGE_FILE_BYTES:
                self.fail(where, f"texture {shown} has {size} bytes, at most {IMAGE_FILE_BYTES} accepted")
            data = path.read_bytes()
        except OSError as exc:
            self.fail(where, f"cannot read texture {shown} ({exc.__class__.__name__}: {exc})")
        head = image_size(data)
        if head is None:
            self.fail(where, f"texture {shown} is not a PNG or JPEG image (or its header is damaged)")
        _, w, h = head
        if w < 1 or h < 1 or w * h > TEXTURE_PIXELS:
            self.fail(where, f"texture {shown} declares {w} x {h} pixels; at least 1 x 1 and at most "
                             f"{TEXTURE_PIXELS} pixels accepted")
        self.texture_pixels += w * h
        if self.texture_pixels > TEXTURE_TOTAL_PIXELS:
            self.fail(where, f"the world's distinct textures have more than {TEXTURE_TOTAL_PIXELS} pixels together")
        try:
            with quiet_stderr():  # libpng and libjpeg warn on fd 2
                img = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
        except cv2.error as exc:
            self.fail(where, f"texture {shown} cannot be decoded ({str(exc).strip().splitlines()[-1]})")
        if img is None or img.size == 0:
            self.fail(where, f"texture {shown} is not a readable image (PNG or JPEG expected)")
        self.images[path] = img
        return img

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
                out[k] = self.number(d[k], f"room.{k}", positive=True, hi=_ROOM_HI.get(k, LENGTH_M))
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
        out = [self.piece(item, f"furniture[{i}]", room) for i, item in enumerate(items)]
        self.unique([f.name for f in out], "furniture")
        return tuple(out)

    def piece(self, item: Any, w: str, room: RoomConfig) -> FurnitureConfig:
        """One piece of furniture (a furniture entry, or the late obstacle) at field path ``w``."""
        d = self.mapping(item, w, FURNITURE_KEYS)
        for req in ("name", "kind", "position", "size"):
            if req not in d:
                self.fail(w, f"missing key '{req}'")
        name = self.string(d["name"], f"{w}.name")
        kind = self.string(d["kind"], f"{w}.kind", FURNITURE_KINDS)
        x, y = self.numbers(d["position"], f"{w}.position", 2)
        size = self.numbers(d["size"], f"{w}.size", 3, positive=True, hi=LENGTH_M)
        if kind == "cylinder" and not math.isclose(size[0], size[1]):
            self.fail(f"{w}.size", f"a cylinder needs length == depth (its diameter), got {show_value(d['size'])}")
        colour = self.colour(d["colour"], f"{w}.colour") if "colour" in d else FurnitureConfig.colour
        piece = FurnitureConfig(
            name=name, kind=kind, x=x, y=y, yaw=math.radians(self.angle(d.get("yaw", 0.0), f"{w}.yaw")),
            size=size, colour=colour, texture=self.texture(d.get("texture"), f"{w}.texture", colour),
            static=self.boolean(d.get("static", True), f"{w}.static"),
            mass=self.number(d.get("mass", FurnitureConfig.mass), f"{w}.mass", positive=True, hi=MASS_KG))
        self.inside_room(piece.footprint(), room, f"{w}.position", f"furniture '{name}'")
        return piece

    def objects(self, raw: Any, room: RoomConfig, furniture: Sequence[FurnitureConfig]) -> tuple[ObjectConfig, ...]:
        """The object list; z is derived from what each object stands on; candidates checked like the position."""
        items = self.listing(raw, "objects")
        keys = ["name", "shape", "size", "position", "yaw", "support", "colour", "texture", "graspable", "candidates"]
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
            size = self.numbers(d["size"], f"{w}.size", 3, positive=True, hi=LENGTH_M)
            if shape == "cylinder" and not math.isclose(size[0], size[1]):
                self.fail(f"{w}.size", f"a cylinder needs length == depth (its diameter), got {show_value(d['size'])}")
            on = self.string(d.get("support", "floor"), f"{w}.support", ["floor", "wall", *by_name])
            yaw = math.radians(self.angle(d.get("yaw", 0.0), f"{w}.yaw"))
            here = self.object_place(d["position"], on, yaw, shape, size, f"{w}.position", room, by_name, name)
            colour = self.colour(d["colour"], f"{w}.colour") if "colour" in d else ObjectConfig.colour
            obj = ObjectConfig(name=name, shape=shape, size=size, x=here.x, y=here.y, z=here.z, yaw=here.yaw,
                               support=on, colour=colour, texture=self.texture(d.get("texture"), f"{w}.texture", colour),
                               graspable=self.boolean(d.get("graspable", False), f"{w}.graspable"))
            out.append(object_candidates(self, d.get("candidates"), obj, yaw, f"{w}.candidates", room, by_name))
        self.unique([o.name for o in out] + [f.name for f in furniture], "objects")
        check_placements_apart(self, out)
        return tuple(out)

    def object_place(self, position: Any, on: str, yaw: float, shape: str, size: Sequence[float], where: str,
                     room: RoomConfig, by_name: Mapping[str, FurnitureConfig], name: str) -> ObjectPlacement:
        """An object's placement: on the floor, on a wall (snapped flat onto it) or on a piece of furniture.

        Args:
            position: the file's [x, y] (a wall: [x, y, z]), [m].
            on: "floor", "wall" or a furniture name (already checked).
            yaw: the object's yaw, [rad] (a wall object is turned to face the room).
            shape: "box" or "cylinder".
            size: (length, depth, height), [m].
            where: the field path of ``position``.
            room: the room.
            by_name: the furniture by name.
            name: the object's name, for messages.
        """
        if on == "wall":
            x, y, z = self.numbers(position, where, 3)
            x, y, yaw = self.snap_to_wall(x, y, size, room, where)
            if not size[2] / 2 <= z <= room.wall_height - size[2] / 2:
                self.fail(where, f"height {z} m puts the picture outside the wall (0 to {room.wall_height} m)")
            return ObjectPlacement(x, y, z, yaw, on)
        x, y = self.numbers(position, where, 2)
        base = 0.0 if on == "floor" else by_name[on].support_height()
        if on != "floor" and distance_to_polygon((x, y), by_name[on].footprint()) > 0:
            self.fail(where, f"({x}, {y}) is not on '{on}' (its footprint spans {_show_box(by_name[on].footprint())})")
        if on == "floor":
            poly = footprint_polygon(shape == "cylinder", x, y, yaw, size[0], size[1])
            self.inside_room(poly, room, where, f"object '{name}'")
        return ObjectPlacement(x, y, base + size[2] / 2, yaw, on)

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
        rate = self.number(d.get("rate_hz", CameraSection.rate_hz), f"{where}.rate_hz", positive=True, hi=CONTROL_HZ)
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
        clearance = self.number(d.get("clearance", PersonSection.clearance), "person.clearance", positive=True, hi=LENGTH_M)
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
        yaw = math.radians(self.angle(d.get("yaw", 0.0), "robot.yaw"))
        clearance = self.number(d.get("clearance", RobotSection.clearance), "robot.clearance", positive=True, hi=LENGTH_M)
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
        obstacles += [(f"object '{o.name}'" + (f" at candidates[{k - 1}]" if k else ""), o.placed(pl).footprint())
                      for o in objects for k, pl in enumerate(o.placements) if pl.support == "floor"]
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
        if len(d) > WORLD_STARTS:
            self.fail("starts", f"{len(d)} starts, at most {WORLD_STARTS} accepted")
        out: dict[str, tuple[float, float, float]] = {}
        for name, value in d.items():
            w = f"starts.{self.string(name, 'starts') if isinstance(name, str) else name}"
            pose = self.pose(value, w)
            self.clear_spot(pose[0], pose[1], robot.clearance, room, furniture, objects, w, "robot", "start")
            out[str(name)] = pose
        return types.MappingProxyType(out)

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
            physics_hz=self.number(d.get("physics_hz", RatesConfig.physics_hz), "rates.physics_hz", positive=True,
                                   hi=PHYSICS_HZ),
            control_hz=self.number(d.get("control_hz", RatesConfig.control_hz), "rates.control_hz", positive=True,
                                   hi=CONTROL_HZ))
        if rates.control_hz < CONTROL_HZ_MIN:
            self.fail("rates.control_hz", f"expected at least {CONTROL_HZ_MIN} Hz, got {rates.control_hz}")
        ratio = rates.physics_hz / rates.control_hz
        if abs(ratio - round(ratio)) > 1e-9 or ratio < 1:
            self.fail("rates.physics_hz", f"expected a whole multiple of control_hz ({rates.control_hz}), "
                                          f"got {rates.physics_hz}")
        if ratio > STEPS_PER_TICK:
            self.fail("rates.physics_hz", f"{ratio:.0f} physics steps per control tick; at most {STEPS_PER_TICK} "
                                          "accepted")
        for cam, name in ((ceiling, "ceiling"), (head, "head")):
            if cam.rate_hz > rates.control_hz + 1e-9:
                self.fail(f"cameras.{name}.rate_hz", f"at most one frame per control tick: expected <= "
                                                     f"rates.control_hz ({rates.control_hz}), got {cam.rate_hz}")
        return rates

    def occupancy(self, raw: Any, room: RoomConfig) -> OccupancySection:
        """The occupancy section; the cell must be small enough to plan with and the grid of bounded size."""
        occ = self.mapping(raw, "occupancy", ["cell_size"])
        cell = self.number(occ.get("cell_size", OccupancySection.cell_size), "occupancy.cell_size", positive=True,
                           lo=CELL_SIZE_MIN_M, hi=CELL_SIZE_MAX_M)
        cells = math.ceil(room.width / cell) * math.ceil(room.depth / cell)
        if cells > GRID_CELLS:
            self.fail("occupancy.cell_size", f"{cell} m cells make a grid of {cells} cells over the "
                                             f"{room.width} x {room.depth} m room; at most {GRID_CELLS} accepted")
        return OccupancySection(cell_size=cell)

    # -- helpers -------------------------------------------------------------------------------

    def angle(self, value: Any, where: str) -> float:
        """Check value is an angle in degrees of magnitude at most ANGLE_DEG; returns degrees."""
        return self.number(value, where, hi=ANGLE_DEG, lo=-ANGLE_DEG)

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
    text = _read_world_text(path, ld)
    try:
        raw = bounded_safe_load(text)
    except yaml.YAMLError as exc:
        line, problem, syntax = yaml_error_where(exc)
        ld.fail(line, f"{'YAML syntax error' if syntax else 'YAML'}: {problem}")
    if raw is None:
        ld.fail("", "the file is empty; a world needs at least a room")
    top = ["name", "seed", "room", "furniture", "objects", "cameras", "person", "robot", "sonar", "rates",
           "occupancy", "starts", "narrow_path", "late_obstacle", "faults"]
    d = ld.mapping(raw, "", top)
    room = ld.room(d.get("room"))
    furniture = ld.furniture(d.get("furniture"), room)
    objects = ld.objects(d.get("objects"), room, furniture)
    ceiling, head = ld.cameras(d.get("cameras"))
    occupancy = ld.occupancy(d.get("occupancy"), room)
    person = ld.person(d.get("person"), room)
    robot = ld.robot(d.get("robot"), room, furniture, objects)
    obstacle = late_obstacle(ld, d.get("late_obstacle"), room, furniture, objects, robot)
    world = WorldConfig(
        path=path.resolve(),
        name=ld.string(d.get("name", path.stem), "name"),
        seed=ld.integer(d.get("seed", 0), "seed", lo=0, hi=SEED_MAX),
        room=room, furniture=furniture, objects=objects, ceiling=ceiling, head=head,
        person=person, robot=robot,
        sonar=ld.sonar(d.get("sonar")),
        rates=ld.rates(d.get("rates"), ceiling, head),
        occupancy=occupancy,
        starts=ld.starts(d.get("starts"), room, furniture, objects, robot),
        narrow_path=narrow_path_tests(ld, d.get("narrow_path"), room, furniture, objects, robot, person, obstacle),
        late_obstacle=obstacle)
    return _with_file_faults(ld, d.get("faults"), world)


# -- faults: a world file's `faults:` list and nao_bt.run --fault -------------------------------------

#: Longest --fault SPEC accepted, [characters].
FAULT_SPEC_MAX_CHARS: int = 500


def _fault(ld: _Loader, raw: Any, where: str, world: WorldConfig) -> FaultConfig:
    """One fault mapping {kind, at, ...} checked against FAULT_KINDS and the world (targets on free floor)."""
    d = ld.mapping_any(raw, where)
    kind = ld.string(d.get("kind"), join_path(where, "kind"), list(FAULT_KINDS))
    keys = FAULT_KINDS[kind]
    d = ld.mapping(d, where, ["kind", "at", *keys])
    if "at" not in d:
        ld.fail(where, f"missing key 'at' (the time the {kind} fault begins, s)")
    for req in FAULT_REQUIRED.get(kind, ()):
        if req not in d:
            ld.fail(where, f"missing key '{req}' (an {kind} fault needs x and y, m)")
    at = ld.number(d["at"], join_path(where, "at"), nonneg=True)
    if at > FAULT_MAX_TIME_S:
        ld.fail(join_path(where, "at"), f"expected at most {FAULT_MAX_TIME_S:.0f} s, got {at}")
    vals: dict[str, Any] = {}
    for key, default in keys.items():
        w = join_path(where, key)
        if key not in d or d[key] is None:
            vals[key] = default
            continue
        v = ld.number(d[key], w, positive=key in ("duration", "size", "height"))
        if key == "duration" and v > FAULT_MAX_TIME_S:
            ld.fail(w, f"expected at most {FAULT_MAX_TIME_S:.0f} s, got {v}")
        if key in ("size", "height") and v > 2.0:
            ld.fail(w, f"expected at most 2 m, got {v}")
        if key in ("theta_rate", "x_rate") and abs(v) > 1.0:
            ld.fail(w, f"expected a drift of at most 1 ({'rad' if key == 'theta_rate' else 'm'}/s), got {v}")
        vals[key] = math.radians(v) if key == "yaw" else v
    if kind == "kidnap" and (vals["x"] is None) != (vals["y"] is None):
        ld.fail(where, "a kidnap gives both x and y (m) or neither (a random free spot)")
    if kind == "kidnap" and vals["x"] is not None:
        ld.clear_spot(vals["x"], vals["y"], world.robot.clearance, world.room, world.furniture, world.objects,
                      where, "robot", "kidnap target")
    if kind == "obstacle":
        poly = footprint_polygon(False, vals["x"], vals["y"], 0.0, vals["size"], vals["size"])
        ld.inside_room(poly, world.room, where, "the obstacle")
    return FaultConfig(kind=kind, at=at, duration=0.0 if kind == "kidnap" else vals["duration"],
                       **{k: v for k, v in vals.items() if k != "duration"})


def _with_file_faults(ld: _Loader, raw: Any, world: WorldConfig) -> WorldConfig:
    """The world with its file's `faults:` list checked and attached."""
    items = ld.listing(raw, "faults")
    faults = tuple(_fault(ld, f, f"faults[{i}]", world) for i, f in enumerate(items))
    return dataclasses.replace(world, faults=faults) if faults else world


def parse_fault_spec(spec: str) -> dict[str, Any]:
    """A --fault SPEC 'kind:key=value,key=value' as a mapping (values as numbers where they parse).

    Raises:
        ConfigError: the spec is too long or not of the form kind[:key=value,...].
    """
    shown = spec if len(spec) <= 60 else spec[:57] + "..."
    if len(spec) > FAULT_SPEC_MAX_CHARS:
        raise ConfigError(f"--fault {shown!r}: expected at most {FAULT_SPEC_MAX_CHARS} characters, got {len(spec)}")
    kind, _, rest = spec.partition(":")
    out: dict[str, Any] = {"kind": kind.strip()}
    for part in filter(None, (x.strip() for x in rest.split(","))):
        key, eq, value = part.partition("=")
        if not eq or not key.strip():
            raise ConfigError(f"--fault {shown!r}: expected kind:key=value,key=value (e.g. camera_dropout:at=30,"
                              f"duration=2), got {part!r}")
        value = value.strip()
        try:
            out[key.strip()] = int(value) if value.lstrip("+-").isdigit() and len(value) < 20 else float(value)
        except ValueError:
            out[key.strip()] = None if value in ("null", "none", "") else value
    return out


def with_faults(world: WorldConfig, specs: Sequence[str]) -> WorldConfig:
    """The world with --fault SPECs added after its file's faults, each checked like a file's.

    Args:
        world: a world from load_world.
        specs: --fault values, e.g. ["camera_dropout:at=30,duration=2", "kidnap:at=40"].

    Returns:
        The world with ``faults`` extended (the same object when specs is empty).

    Raises:
        ConfigError: a spec is malformed, names an unknown kind or key, or gives a value out of range
            (the message names --fault, the spec and the key).
    """
    if not specs:
        return world
    added = []
    for spec in specs:
        ld = _Loader(world.path)
        ld.shown = f"--fault {spec if len(spec) <= 60 else spec[:57] + '...'!r}"
        added.append(_fault(ld, parse_fault_spec(spec), "", world))
    return dataclasses.replace(world, faults=world.faults + tuple(added))


#: Keys of a furniture entry (and of the late obstacle).
FURNITURE_KEYS: tuple[str, ...] = ("name", "kind", "position", "yaw", "size", "colour", "texture", "static", "mass")
#: A texture's reserved-colour share is measured on at most about this many pixels (an even grid of them), [px].
_SHARE_SAMPLE_PIXELS: int = 262_144
#: Upper bounds of the room's lengths that differ from LENGTH_M, [m].
_ROOM_HI: dict[str, float] = {"width": ROOM_SIDE_M, "depth": ROOM_SIDE_M, "wall_height": WALL_HEIGHT_M}


def _read_world_text(path: Path, ld: _Loader) -> str:
    """The world file's text, after checking it is a regular file of at most WORLD_FILE_BYTES."""
    try:
        st = path.stat()
    except FileNotFoundError:
        ld.fail("", "world file not found")
    except (OSError, ValueError) as exc:
        ld.fail("", f"cannot read the world file ({exc.__class__.__name__}: {exc})")
    if not stat.S_ISREG(st.st_mode):
        ld.fail("", "expected a regular YAML file, got a directory or special file")
    if st.st_size > WORLD_FILE_BYTES:
        ld.fail("", f"world file of {st.st_size} bytes is larger than the {WORLD_FILE_BYTES} bytes accepted")
    try:
        with path.open("rb") as f:
            data = f.read(WORLD_FILE_BYTES + 1)
    except OSError as exc:
        ld.fail("", f"cannot read the world file ({exc.__class__.__name__}: {exc})")
    if len(data) > WORLD_FILE_BYTES:
        ld.fail("", f"world file is larger than the {WORLD_FILE_BYTES} bytes accepted")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        ld.fail("", f"not UTF-8 text (byte {exc.start}: {exc.reason})")


def _show_box(poly: np.ndarray) -> str:
    """'x in [a, b], y in [c, d]' for a polygon, [m]."""
    lo, hi = poly.min(axis=0), poly.max(axis=0)
    return f"x in [{lo[0]:.2f}, {hi[0]:.2f}], y in [{lo[1]:.2f}, {hi[1]:.2f}]"


def _reserved_text() -> str:
    """The reserved colours, for messages."""
    return ", ".join(f"{k} {v}" for k, v in RESERVED_COLOURS.items())

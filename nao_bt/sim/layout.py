"""A world file's changing layout: objects' candidate placements, the narrow-path tests and the late obstacle."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from nao_bt.limits import WORLD_CANDIDATES
from nao_bt.sim.config import (FurnitureConfig, NarrowPathTrial, ObjectConfig, ObjectPlacement, PersonSection,
                               RobotSection, RoomConfig, distance_to_polygon)

#: Two placements of one object closer than this are the same placement, [m].
SAME_PLACEMENT_M: float = 0.01


def object_candidates(ld: Any, raw: Any, obj: ObjectConfig, yaw: float, where: str, room: RoomConfig,
                      by_name: Mapping[str, FurnitureConfig]) -> ObjectConfig:
    """An object with its ``candidates:`` list read and checked like its own position.

    A candidate is ``[x, y]`` (``[x, y, z]`` on a wall): the object's support and yaw at another
    position; or a mapping ``{support, position, yaw}``: support defaults to the object's, yaw (deg)
    to the object's, and position, on a piece of furniture, to the centre of its footprint.

    Args:
        ld: the world file's reader (nao_bt.sim.loader's _Loader).
        raw: the parsed ``candidates`` value (None: no candidates).
        obj: the object at its own placement.
        yaw: the object's yaw as the file gives it, [rad] (before a wall turns it).
        where: the field path, e.g. ``objects[2].candidates``.
        room: the room.
        by_name: the furniture by name.

    Returns:
        The object with ``candidates`` set: its own placement followed by the file's candidates
        (empty when the file lists none).
    """
    items = ld.listing(raw, where)
    if len(items) > WORLD_CANDIDATES:
        ld.fail(where, f"{len(items)} candidates, at most {WORLD_CANDIDATES} accepted")
    out: list[ObjectPlacement] = []
    for k, item in enumerate(items):
        w = f"{where}[{k}]"
        on, y_rad, position = obj.support, yaw, item
        if isinstance(item, Mapping):
            d = ld.mapping(item, w, ["support", "position", "yaw"])
            on = ld.string(d.get("support", obj.support), f"{w}.support", ["floor", "wall", *by_name])
            if "yaw" in d:
                y_rad = math.radians(ld.angle(d["yaw"], f"{w}.yaw"))
            if "position" in d:
                position = d["position"]
            elif on in by_name:
                position = [by_name[on].x, by_name[on].y]
            else:
                ld.fail(w, f"missing key 'position' (a candidate on the {on} needs one)")
            w_pos = f"{w}.position"
        else:
            w_pos = w
        here = ld.object_place(position, on, y_rad, obj.shape, obj.size, w_pos, room, by_name, obj.name)
        for j, other in enumerate((obj.placement, *out)):
            if other.support == here.support and math.dist((here.x, here.y, here.z),
                                                           (other.x, other.y, other.z)) < SAME_PLACEMENT_M:
                ld.fail(w, f"the same placement as {'the position' if j == 0 else f'candidates[{j - 1}]'}; "
                           "each candidate must be a different place")
        out.append(here)
    return dataclasses.replace(obj, candidates=(obj.placement, *out) if out else ())


def check_placements_apart(ld: Any, objects: Sequence[ObjectConfig]) -> None:
    """Check that no placement of one object can overlap any placement of another.

    Each placement is bounded by the sphere around the object's box (radius half its diagonal);
    two objects' spheres must not meet, whichever candidates an experiment gives them.

    Args:
        ld: the world file's reader (its fail names the file).
        objects: the objects with their candidates.
    """
    rows = [(i, k, (p.x, p.y, p.z), 0.5 * math.hypot(*o.size))
            for i, o in enumerate(objects) for k, p in enumerate(o.placements)]
    if len(rows) < 2:
        return
    owner = np.array([r[0] for r in rows])
    centre = np.array([r[2] for r in rows], float)
    radius = np.array([r[3] for r in rows], float)
    gap = np.linalg.norm(centre[:, None, :] - centre[None, :, :], axis=-1) - radius[:, None] - radius[None, :]
    bad = (gap < 0) & (owner[:, None] < owner[None, :])
    if not bad.any():
        return
    a, b = (int(v) for v in np.argwhere(bad)[0])
    (ia, ka), (ib, kb) = rows[a][:2], rows[b][:2]

    def field(i: int, k: int) -> str:
        return f"objects[{i}].position" if k == 0 else f"objects[{i}].candidates[{k - 1}]"

    ld.fail(field(ib, kb), f"object '{objects[ib].name}' there can touch object '{objects[ia].name}' at "
                           f"{field(ia, ka)} ({-gap[a, b]:.2f} m too close; each object's placements must keep "
                           "clear of every placement of the others)")


def late_obstacle(ld: Any, raw: Any, room: RoomConfig, furniture: Sequence[FurnitureConfig],
                  objects: Sequence[ObjectConfig], robot: RobotSection) -> FurnitureConfig | None:
    """The ``late_obstacle:`` entry: a piece of furniture (same keys), placed only after mapping.

    Its name must differ from every furniture and object name; it must not cover the robot's start
    (the protocol never places it there) nor any floor placement of an object.

    Args:
        ld: the world file's reader.
        raw: the parsed entry (None: no late obstacle).
        room, furniture, objects, robot: the world's sections read so far.
    """
    if raw is None:
        return None
    piece = ld.piece(raw, "late_obstacle", room)
    if piece.name in {f.name for f in furniture} | {o.name for o in objects}:
        ld.fail("late_obstacle.name", f"name '{piece.name}' is used twice; names must be unique")
    ld.clear_spot(robot.x, robot.y, robot.clearance, room, [piece], (), "late_obstacle", "robot",
                  "the robot's start")
    for o in objects:
        for k, pl in enumerate(o.placements):
            if pl.support == "floor" and distance_to_polygon((pl.x, pl.y), piece.footprint()) < 0.5 * max(o.size[:2]):
                at = "position" if k == 0 else f"candidates[{k - 1}]"
                ld.fail("late_obstacle.position", f"the obstacle covers object '{o.name}' at its {at} "
                                                  f"({pl.x}, {pl.y})")
    return piece


def narrow_path_tests(ld: Any, raw: Any, room: RoomConfig, furniture: Sequence[FurnitureConfig],
                      objects: Sequence[ObjectConfig], robot: RobotSection, person: PersonSection,
                      obstacle: FurnitureConfig | None) -> tuple[NarrowPathTrial, ...]:
    """The ``narrow_path:`` tests: a list of {start, person, late_obstacle} (one mapping: one test).

    start [x m, y m, yaw deg] must be clear for the robot and person [x m, y m] for the person, of
    the furniture, every floor placement of an object and, in a test marked ``late_obstacle: true``,
    of the late obstacle. A late obstacle needs a test marked for it, and such a test needs one.

    Args:
        ld: the world file's reader.
        raw: the parsed value (None: no tests).
        room, furniture, objects, robot, person: the world's sections.
        obstacle: the late obstacle, or None.
    """
    if raw is None:
        items: list[Any] = []
    elif isinstance(raw, Mapping):
        items = [raw]
    else:
        items = ld.listing(raw, "narrow_path")
    if len(items) > WORLD_CANDIDATES:
        ld.fail("narrow_path", f"{len(items)} tests, at most {WORLD_CANDIDATES} accepted")
    out: list[NarrowPathTrial] = []
    for i, item in enumerate(items):
        w = "narrow_path" if isinstance(raw, Mapping) else f"narrow_path[{i}]"
        d = ld.mapping(item, w, ["start", "person", "late_obstacle"])
        for req in ("start", "person"):
            if req not in d:
                ld.fail(w, f"missing key '{req}'")
        marked = ld.boolean(d.get("late_obstacle", False), f"{w}.late_obstacle")
        if marked and obstacle is None:
            ld.fail(f"{w}.late_obstacle", "the world has no late_obstacle to place")
        blocks = [*furniture, obstacle] if marked else list(furniture)
        start = ld.pose(d["start"], f"{w}.start")
        ld.clear_spot(start[0], start[1], robot.clearance, room, blocks, objects, f"{w}.start", "robot", "start")
        px, py = ld.numbers(d["person"], f"{w}.person", 2)
        ld.clear_spot(px, py, person.clearance, room, blocks, objects, f"{w}.person", "person", "position")
        out.append(NarrowPathTrial(start=start, person=(px, py), late_obstacle=marked))
    if obstacle is not None and not any(t.late_obstacle for t in out):
        ld.fail("late_obstacle", "no narrow_path test is marked 'late_obstacle: true' to run with it")
    return tuple(out)

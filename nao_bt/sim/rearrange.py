"""The experimenter rearranging a built World: objects moved to candidate placements, furniture added and taken away."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

import numpy as np

from nao_bt.sim._pybullet import pybullet as p

from nao_bt.sim.builder import _quat
from nao_bt.sim.config import FurnitureConfig, ObjectPlacement
from nao_bt.sim.person import PersonWalker
from nao_bt.sim.world import World, occupancy_grids


def place_objects(world: World, placements: Mapping[str, ObjectPlacement]) -> None:
    """Move objects to new placements (the experimenter's hand), updating the world's config and grids.

    Args:
        world: the built world.
        placements: object name -> where it stands now (e.g. one of ObjectConfig.placements).

    Raises:
        ValueError: an unknown object, or one the robot holds.
    """
    by_name = {o.name: o for o in world.config.objects}
    for name in placements:
        if name not in by_name:
            raise ValueError(f"place_objects: unknown object {name!r}; the world has {', '.join(by_name)}")
        if name == world.holding:
            raise ValueError(f"place_objects: the robot holds {name!r}")
    for name, where in placements.items():
        p.resetBasePositionAndOrientation(world.scene.objects[name], (where.x, where.y, where.z), _quat(where.yaw),
                                          physicsClientId=world.client)
    objects = tuple(o.placed(placements[o.name]) if o.name in placements else o for o in world.config.objects)
    world.config = dataclasses.replace(world.config, objects=objects)
    _layout_changed(world)


def add_furniture(world: World, piece: FurnitureConfig) -> int:
    """Put a new piece of furniture into the room (static unless piece.static is False).

    Args:
        world: the built world.
        piece: the piece (a name no body of the world has).

    Returns:
        Its body id.
    """
    if piece.name in world.scene.furniture or piece.name in world.scene.objects:
        raise ValueError(f"add_furniture: the world already has a body named {piece.name!r}")
    body = world.scene.build_furniture(piece)
    (world.static_bodies if piece.static else world.movable_bodies).append(body)
    world._furniture_start[piece.name] = world._base_xy_yaw(body)
    world.config = dataclasses.replace(world.config, furniture=(*world.config.furniture, piece))
    _layout_changed(world)
    return body


def remove_furniture(world: World, name: str) -> None:
    """Take a piece of furniture out of the room.

    Args:
        world: the built world.
        name: the piece's name.
    """
    if name not in world.scene.furniture:
        raise ValueError(f"remove_furniture: no furniture named {name!r}")
    body = world.scene.furniture.pop(name)
    for bodies in (world.static_bodies, world.movable_bodies):
        if body in bodies:
            bodies.remove(body)
    world._furniture_start.pop(name, None)
    p.removeBody(body, physicsClientId=world.client)
    world.config = dataclasses.replace(world.config, furniture=tuple(f for f in world.config.furniture
                                                                     if f.name != name))
    _layout_changed(world)


def _layout_changed(world: World) -> None:
    """After a rearrangement: new occupancy grids (walkers re-plan on them), fresh camera caches."""
    world._grids = occupancy_grids(world.config)
    grid = world._grids["person"]
    for q in world.people:
        if isinstance(q.logic, PersonWalker):  # a walking person goes on from where it is, on the new floor
            here = grid.nearest_free(np.array(q.pose()[:2], float))
            q.logic = PersonWalker(grid, q.logic.config, q.logic._rng, start_xy=here)
    if isinstance(world._person_paused, PersonWalker):
        world._person_paused = None  # a standing person walks on from where it stands (set_person_walking)
    if world._ceiling_layers is not None:
        world._ceiling_layers.invalidate()
    world._head_cache.invalidate()
    world._scene_version += 1

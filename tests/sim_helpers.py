"""Helpers shared by the simulator tests: a person's walk through the home as the tracker would report it."""

from __future__ import annotations

import math

import numpy as np

from nao_bt.sim.world import World


def person_walk_pixels(world: World, rng: np.random.Generator, legs: int = 50, step: float = 0.05) -> np.ndarray:
    """A person's walk between random free points, sampled every ``step`` metres, as ceiling pixels.

    Stands in for watching the person (the paper's map learning): the positions are what the
    tracker reports, the floor-point pixels below the person, here taken from the floor plan.

    Args:
        world: the simulated home.
        rng: random stream.
        legs: number of walking legs between random free points.
        step: spacing of the samples along the walk, [m].

    Returns:
        Pixel positions, shape (n, 2), [px].
    """
    grid = world.occupancy("person")
    here = grid.random_free_point(rng)
    points = []
    for _ in range(legs):
        goal = grid.random_free_point(rng, reachable_from=here)
        path = grid.shortest_path(here, goal)
        if path is None or len(path) < 2:
            continue
        for a, b in zip(path[:-1], path[1:]):
            n = max(1, int(math.ceil(np.linalg.norm(b - a) / step)))
            points.append(a + (b - a) * np.arange(n)[:, None] / n)
        here = goal
    return world.ceiling.floor_to_pixel(np.concatenate(points))

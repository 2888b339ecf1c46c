"""Shared test fixtures: a home-like occupancy grid for the person's walker and mannequin."""

from __future__ import annotations

import pytest

from nao_bt.sim.occupancy import PERSON_CLEARANCE, OccupancyConfig, OccupancyGrid, RectFootprint

ROOM = (6.0, 5.0)
#: A home-like layout: sofa, tea table 25 cm in front of it, armchair, shelf, dining table with chairs.
HOME = [
    RectFootprint(-1.6, 1.9, 2.0, 0.9, 0.0),
    RectFootprint(-1.6, 0.9, 1.2, 0.6, 0.0),
    RectFootprint(2.3, 1.8, 0.8, 0.8, 0.3),
    RectFootprint(2.75, -1.0, 0.45, 1.6, 0.0),
    RectFootprint(-1.0, -1.3, 1.6, 0.9, 0.0),
    RectFootprint(-1.0, -0.55, 0.45, 0.45, 0.0),
    RectFootprint(-1.0, -2.05, 0.45, 0.45, 0.0),
    RectFootprint(-2.1, -1.3, 0.45, 0.45, 0.0),
]


@pytest.fixture(scope="module")
def home_grid() -> OccupancyGrid:
    return OccupancyGrid(ROOM, HOME, config=OccupancyConfig(0.05, PERSON_CLEARANCE))

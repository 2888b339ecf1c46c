"""Tests for nao_bt.sim.occupancy: inflated free space, coordinates, shortest paths, coverage, drawing."""

from __future__ import annotations

import math

import numpy as np
import pytest

from nao_bt.sim.occupancy import (
    PERSON_CLEARANCE,
    ROBOT_CLEARANCE,
    CircleFootprint,
    OccupancyConfig,
    OccupancyGrid,
    RectFootprint,
)


def _barrier_with_gap(gap: float, offset: float, yaw: float = 0.0) -> list[RectFootprint]:
    """Two boards across a 3 x 3 m room, along the line x = 0 rotated by yaw, with a gap centred at offset."""
    length = 4.0
    boards = []
    for side in (-1.0, 1.0):
        centre_along = offset + side * (0.5 * gap + 0.5 * length)
        # The barrier runs along the direction (-sin yaw, cos yaw) through the origin.
        cx, cy = -math.sin(yaw) * centre_along, math.cos(yaw) * centre_along
        boards.append(RectFootprint(cx, cy, 0.1, length, yaw))
    return boards


def test_cells_closer_than_clearance_to_furniture_are_blocked() -> None:
    """A cell centre within the clearance of a box is blocked, one just beyond it is free."""
    g = OccupancyGrid((2.0, 2.0), [RectFootprint(0.0, 0.0, 0.4, 0.4, 0.0)], config=OccupancyConfig(0.05, 0.2))
    # Box edge at x = 0.2; clearance 0.2 -> free beyond x = 0.4.
    assert not g.is_free(np.array([0.375, 0.025]))
    assert g.is_free(np.array([0.425, 0.025]))


def test_walls_are_inflated_by_the_clearance() -> None:
    """Cells within the clearance of a wall are blocked and cells beyond it are free."""
    g = OccupancyGrid((2.0, 2.0), config=OccupancyConfig(0.05, 0.17))
    assert not g.is_free(np.array([-0.875, 0.0]))  # 0.125 m from the west wall
    assert g.is_free(np.array([-0.775, 0.0]))  # 0.225 m from it


def test_rotated_rectangle_blocks_its_own_area_only() -> None:
    """With zero clearance a 45-degree board blocks its diagonal but not the empty corner of its bounding box."""
    g = OccupancyGrid((2.0, 2.0), [RectFootprint(0.0, 0.0, 1.2, 0.1, math.pi / 4)], config=OccupancyConfig(0.05, 0.0))
    assert not g.is_free(np.array([0.3, 0.3]))
    assert g.is_free(np.array([0.3, -0.3]))


def test_circle_footprint_blocks_a_disc() -> None:
    """A disc of radius 0.3 with clearance 0.1 blocks 0.35 m from its centre and frees 0.45 m."""
    g = OccupancyGrid((2.0, 2.0), circles=[CircleFootprint(0.0, 0.0, 0.3)], config=OccupancyConfig(0.01, 0.1))
    assert not g.is_free(np.array([0.355, 0.005]))
    assert g.is_free(np.array([0.455, 0.005]))


def test_free_fraction_of_an_empty_room_is_the_shrunk_rectangle() -> None:
    """In an empty 4 x 3 m room the free fraction is (4 - 2c)(3 - 2c) / 12 for clearance c."""
    c = 0.2
    g = OccupancyGrid((4.0, 3.0), config=OccupancyConfig(0.05, c))
    assert g.free_fraction == pytest.approx((4.0 - 2 * c) * (3.0 - 2 * c) / 12.0, abs=0.01)


def test_world_and_cell_coordinates_round_trip() -> None:
    """cell_to_world(world_to_cell(p)) lies within half a cell of p, and the room's SW corner is cell (0, 0)."""
    g = OccupancyGrid((3.0, 2.0), config=OccupancyConfig(0.05, 0.1))
    pts = np.random.default_rng(0).uniform([-1.49, -0.99], [1.49, 0.99], (200, 2))
    back = g.cell_to_world(g.world_to_cell(pts))
    assert np.all(np.abs(back - pts) <= 0.025 + 1e-12)
    assert g.world_to_cell(np.array([-1.499, -0.999])).tolist() == [[0, 0]]
    assert g.shape == (40, 60)


@pytest.mark.parametrize("offset", [0.0, 0.0125, 0.025, 0.0371])
@pytest.mark.parametrize("yaw", [0.0, 0.5])
def test_person_passes_a_25cm_gap_the_robot_cannot(offset: float, yaw: float) -> None:
    """Through a 25 cm gap in a barrier the person's grid has a path and the robot's grid has none."""
    boards = _barrier_with_gap(0.25, offset, yaw)
    person = OccupancyGrid((3.0, 3.0), boards, config=OccupancyConfig(0.05, PERSON_CLEARANCE))
    robot = OccupancyGrid((3.0, 3.0), boards, config=OccupancyConfig(0.05, ROBOT_CLEARANCE))
    a = np.array([-1.0 * math.cos(yaw), -1.0 * math.sin(yaw)])
    path = person.shortest_path(a, -a)
    assert path is not None
    assert robot.shortest_path(a, -a) is None
    assert math.isinf(robot.path_length(a, -a))


def test_path_length_in_an_empty_room_is_the_straight_distance() -> None:
    """With nothing in the way the straightened path is as long as the straight line (within 1 %)."""
    g = OccupancyGrid((5.0, 4.0), config=OccupancyConfig(0.05, 0.17))
    a, b = np.array([-2.0, -1.3]), np.array([1.7, 1.2])
    assert g.path_length(a, b) == pytest.approx(float(np.hypot(*(b - a))), rel=0.01)


def test_path_goes_around_a_wall_through_free_space() -> None:
    """Around a wall the path stays in free cells and is about as long as the taut detour past its end."""
    wall = RectFootprint(0.0, -0.5, 0.1, 3.0, 0.0)  # from y = -2 to y = 1 in a 4 x 4 room
    g = OccupancyGrid((4.0, 4.0), [wall], config=OccupancyConfig(0.05, 0.2))
    a, b = np.array([-1.0, -1.0]), np.array([1.0, -1.0])
    path = g.shortest_path(a, b)
    assert path is not None
    assert all(g.segment_free(p, q) for p, q in zip(path[:-1], path[1:]))
    # Taut string: via the inflated corner region near (0, 1.2).
    corner = np.array([0.0, 1.0 + 0.2])
    detour = 2 * float(np.hypot(*(corner - a)))
    assert detour * 0.97 <= g.path_length(a, b) <= detour * 1.06


def test_goal_inside_furniture_is_reached_at_its_nearest_free_cell() -> None:
    """A goal inside a table still gets a path, ending exactly at the goal after the nearest free cell."""
    g = OccupancyGrid((4.0, 4.0), [RectFootprint(1.0, 0.0, 0.6, 0.6, 0.0)], config=OccupancyConfig(0.05, 0.17))
    path = g.shortest_path(np.array([-1.0, 0.0]), np.array([1.0, 0.0]))
    assert path is not None
    assert np.allclose(path[-1], [1.0, 0.0])
    assert g.is_free(path[-2])


def test_unreachable_goal_gives_no_path() -> None:
    """A goal enclosed by a ring of furniture is unreachable: no path and infinite length."""
    ring = [RectFootprint(0.0, 0.6, 1.3, 0.1), RectFootprint(0.0, -0.6, 1.3, 0.1),
            RectFootprint(0.6, 0.0, 0.1, 1.3), RectFootprint(-0.6, 0.0, 0.1, 1.3)]
    g = OccupancyGrid((4.0, 4.0), ring, config=OccupancyConfig(0.05, 0.1))
    assert g.shortest_path(np.array([-1.5, -1.5]), np.array([0.0, 0.0])) is None
    assert math.isinf(g.path_length(np.array([-1.5, -1.5]), np.array([0.0, 0.0])))


def test_random_free_point_is_free_reachable_and_seeded() -> None:
    """Random points are free, in the requested component, and repeat for the same seed."""
    ring = [RectFootprint(0.0, 0.6, 1.3, 0.1), RectFootprint(0.0, -0.6, 1.3, 0.1),
            RectFootprint(0.6, 0.0, 0.1, 1.3), RectFootprint(-0.6, 0.0, 0.1, 1.3)]
    g = OccupancyGrid((4.0, 4.0), ring, config=OccupancyConfig(0.05, 0.1))
    inner = g.reachable_mask(np.array([0.0, 0.0]))
    pts = np.array([g.random_free_point(np.random.default_rng(s), reachable_from=np.zeros(2)) for s in range(30)])
    assert g.is_free(pts).all()
    assert np.all(np.abs(pts) < 0.6)
    assert inner.sum() < g.free.sum()
    a = g.random_free_point(np.random.default_rng(7))
    b = g.random_free_point(np.random.default_rng(7))
    assert np.array_equal(a, b)


def test_coverage_of_one_point_is_a_disc() -> None:
    """One visited point in an empty room covers about pi r^2 of the free area."""
    g = OccupancyGrid((4.0, 4.0), config=OccupancyConfig(0.05, 0.0))
    frac = g.coverage_fraction(np.array([[0.0, 0.0]]), 0.5)
    assert frac == pytest.approx(math.pi * 0.25 / 16.0, rel=0.2)


def test_image_is_north_up_with_footprints_black() -> None:
    """to_image puts a box at the north wall in the top rows, black, the wall band grey and free floor white."""
    g = OccupancyGrid((2.0, 1.0), [RectFootprint(0.0, 0.4, 0.4, 0.2, 0.0)], config=OccupancyConfig(0.05, 0.1))
    img = g.to_image(scale=2)
    assert img.shape == (40, 80, 3) and img.dtype == np.uint8
    assert img[2, 40, 0] == 0  # near the top = north
    assert img[39, 40, 0] == 170  # bottom row = south wall's clearance band
    assert img[30, 40, 0] == 255


@pytest.mark.parametrize(
    "kwargs",
    [
        {"room_size": (0.0, 3.0)},
        {"room_size": (3.0, 3.0), "rectangles": [(0.0, 0.0, -1.0, 1.0, 0.0)]},
        {"room_size": (3.0, 3.0), "circles": [(0.0, 0.0, 0.0)]},
        {"room_size": (3.0, 3.0), "config": OccupancyConfig(resolution=0.0)},
    ],
)
def test_bad_geometry_raises_value_error(kwargs: dict) -> None:
    """Non-positive room sizes, footprint sizes or resolution (from our own code) raise ValueError naming the field."""
    with pytest.raises(ValueError, match="occupancy"):
        OccupancyGrid(**kwargs)

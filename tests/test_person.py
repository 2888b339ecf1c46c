"""Tests for nao_bt.sim.person: the random walker, the person and distractor configuration, favourite places."""

from __future__ import annotations

import math

import numpy as np
import pytest

from nao_bt.errors import ConfigError
from nao_bt.sim.occupancy import PERSON_CLEARANCE, OccupancyConfig, OccupancyGrid, RectFootprint
from nao_bt.sim.person import DistractorConfig, Favourite, PersonConfig, PersonWalker


def _walk(
    grid: OccupancyGrid, seconds: float, seed: int, dt: float = 0.1, **cfg: float
) -> tuple[np.ndarray, PersonWalker]:
    """Walk for a while; returns rows (x, y, yaw, speed) every dt and the walker."""
    w = PersonWalker(grid, PersonConfig(**cfg), np.random.default_rng(seed))
    poses = np.empty((int(round(seconds / dt)) + 1, 4))
    poses[0] = (*w.pose(), w.speed)
    for k in range(1, len(poses)):
        w.step(dt)
        poses[k] = (*w.pose(), w.speed)
    return poses, w


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_person_covers_90_percent_of_reachable_floor_in_5_minutes(home_grid: OccupancyGrid, seed: int) -> None:
    """In 5 simulated minutes the walker passes within 0.5 m of >= 90 % of the free cells a person can reach."""
    poses, _ = _walk(home_grid, 300.0, seed)
    reach = home_grid.reachable_mask(poses[0, :2])
    assert home_grid.coverage_fraction(poses[:, :2], 0.5, reach) >= 0.90


def test_person_walks_at_0_6_to_1_2_m_per_s_and_pauses(home_grid: OccupancyGrid) -> None:
    """The speed never exceeds 1.2 m/s, cruises above 0.6 m/s, and the person also stands still."""
    poses, _ = _walk(home_grid, 120.0, 3)
    step_speed = np.hypot(*np.diff(poses[:, :2], axis=0).T) / 0.1
    assert step_speed.max() <= 1.2 + 1e-9
    assert np.percentile(step_speed[step_speed > 0.05], 75) >= 0.6
    assert np.mean(step_speed < 1e-9) > 0.05


def test_turn_rate_is_limited(home_grid: OccupancyGrid) -> None:
    """Heading changes by at most turn_rate_max * dt per step."""
    poses, _ = _walk(home_grid, 60.0, 4, turn_rate_max=2.0)
    dyaw = np.abs((np.diff(poses[:, 2]) + math.pi) % (2 * math.pi) - math.pi)
    assert dyaw.max() <= 2.0 * 0.1 + 1e-9


def test_person_keeps_out_of_furniture(home_grid: OccupancyGrid) -> None:
    """Over two minutes no position lies inside a furniture footprint or outside the room."""
    poses, _ = _walk(home_grid, 120.0, 5)
    cells = home_grid.world_to_cell(poses[:, :2])
    dist = home_grid.distance_field[cells[:, 1], cells[:, 0]]
    assert dist.min() > -0.01


def test_walker_is_deterministic_for_a_seed(home_grid: OccupancyGrid) -> None:
    """Two walkers with the same seed follow the same trajectory, another seed differs."""
    a, _ = _walk(home_grid, 20.0, 9)
    b, _ = _walk(home_grid, 20.0, 9)
    c, _ = _walk(home_grid, 20.0, 10)
    assert np.array_equal(a, b)
    assert not np.allclose(a, c)


def test_person_walks_through_the_25cm_gap() -> None:
    """With a barrier whose only opening is 25 cm wide, the person crosses it through the opening."""
    boards = [RectFootprint(0.0, 1.225, 0.1, 2.2, 0.0), RectFootprint(0.0, -1.225, 0.1, 2.2, 0.0)]
    grid = OccupancyGrid((4.0, 2.5), boards, config=OccupancyConfig(0.05, PERSON_CLEARANCE))
    w = PersonWalker(grid, PersonConfig(pause_probability=0.0), np.random.default_rng(0), np.array([-1.2, 0.3]))
    prev = np.array(w.pose()[:2])
    crossed_at = None
    for _ in range(1200):
        w.step(0.05)
        cur = np.array(w.pose()[:2])
        if prev[0] < 0.0 <= cur[0]:
            crossed_at = prev[1] + (cur[1] - prev[1]) * (0.0 - prev[0]) / (cur[0] - prev[0])
            break
        prev = cur
    assert crossed_at is not None
    assert abs(crossed_at) < 0.125


def test_start_in_furniture_is_rejected(home_grid: OccupancyGrid) -> None:
    """A start position inside the sofa raises ConfigError naming the position."""
    with pytest.raises(ConfigError, match="not free"):
        PersonWalker(home_grid, PersonConfig(), np.random.default_rng(0), np.array([-1.6, 1.9]))


def test_bad_config_is_rejected() -> None:
    """A speed range with max below min raises ConfigError naming the field."""
    with pytest.raises(ConfigError, match="person.speed_max"):
        PersonConfig(speed_min=1.0, speed_max=0.5)




# ---------------------------------------------------------------------------------------- distractor
def test_distractor_config_walks_at_random_with_its_own_look() -> None:
    """The distractor's PersonConfig keeps the person's walk but has its colours, speeds and no replay."""
    person = PersonConfig(trajectory_csv="walk.csv", replay_loop=True)
    d = DistractorConfig(enabled=True, trousers_color=(0.3, 0.6, 0.3), speed_min=0.4, speed_max=0.7)
    cfg = d.person_config(person)
    assert cfg.trajectory_csv is None and not cfg.replay_loop and not cfg.distractor.enabled
    assert cfg.trousers_color == (0.3, 0.6, 0.3) and cfg.hair_color == d.hair_color
    assert (cfg.speed_min, cfg.speed_max) == (0.4, 0.7)
    assert cfg.shirt_color == person.shirt_color and cfg.stride_length == person.stride_length


def test_distractor_with_only_a_slower_top_speed_gets_a_valid_range() -> None:
    """Only speed_max below the person's speed_min gives the range [speed_max, speed_max]."""
    cfg = DistractorConfig(speed_max=0.4).person_config(PersonConfig())
    assert (cfg.speed_min, cfg.speed_max) == (0.4, 0.4)


def test_bad_distractor_config_names_the_field() -> None:
    """A negative entry time or a colour outside [0, 1] raises ConfigError naming the field."""
    with pytest.raises(ConfigError, match="person.distractor.enter_time"):
        DistractorConfig(enter_time=-1.0)
    with pytest.raises(ConfigError, match="person.distractor.hair_color"):
        DistractorConfig(hair_color=(0.1, 0.1, 1.5))



# ---------------------------------------------------------------------------------------- favourites
GAP = (-1.6, 1.325)  # middle of the test layout's 25 cm sofa/tea-table gap [m]


def _gap_visits(poses: np.ndarray) -> int:
    """Separate visits to within 0.15 m of the gap's middle."""
    inside = np.hypot(poses[:, 0] - GAP[0], poses[:, 1] - GAP[1]) < 0.15
    return int(np.sum(inside[1:] & ~inside[:-1]) + inside[0])


def test_favourite_place_is_visited_more_often(home_grid: OccupancyGrid) -> None:
    """With a favourite in the gap (weight 0.3) the walker goes there several times and more often than without."""
    fav = (Favourite(GAP, 0.3, 0.1),)
    with_fav = sum(_gap_visits(_walk(home_grid, 120.0, s, favourites=fav)[0]) for s in (0, 1))
    without = sum(_gap_visits(_walk(home_grid, 120.0, s)[0]) for s in (0, 1))
    assert with_fav >= 4 and with_fav > without


def test_favourite_destinations_lie_near_the_place(home_grid: OccupancyGrid) -> None:
    """With weight 1 every leg that does not start at the place ends within its radius of it."""
    w = PersonWalker(home_grid, PersonConfig(favourites=(Favourite((1.0, -2.0), 1.0, 0.2),)),
                     np.random.default_rng(4))
    goals = []
    for _ in range(600):
        w.step(0.1)
        if not goals or not np.array_equal(goals[-1], w.goal):
            goals.append(w.goal.copy())
    near = [np.hypot(g[0] - 1.0, g[1] + 2.0) <= 0.2 + 1e-9 for g in goals]
    assert sum(near) >= len(goals) // 2 and len(goals) >= 4


def test_favourite_weights_over_one_are_rejected() -> None:
    """Favourite weights summing to more than 1, or a weight outside [0, 1], raise ConfigError naming favourites."""
    with pytest.raises(ConfigError, match="person.favourites"):
        PersonConfig(favourites=(Favourite((0.0, 0.0), 0.6), Favourite((1.0, 0.0), 0.6)))
    with pytest.raises(ConfigError, match="person.favourites: weight"):
        Favourite((0.0, 0.0), 1.5)

"""Tests for nao_bt.sim.person: the random walker, CSV replay and the pybullet mannequin."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pybullet as p
import pytest

from nao_bt.errors import ConfigError, TrajectoryError
from nao_bt.sim.occupancy import PERSON_CLEARANCE, OccupancyConfig, OccupancyGrid, RectFootprint
from nao_bt.sim.person import (DistractorConfig, Favourite, Person, PersonConfig, PersonWalker, TrajectoryReplay, build_mannequin,
                               load_trajectory)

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


# ---------------------------------------------------------------------------------------- replay
def _csv(tmp_path: Path, text: str) -> Path:
    f = tmp_path / "traj.csv"
    f.write_text(text, encoding="utf-8")
    return f


def test_replay_interpolates_and_holds_the_end(tmp_path: Path) -> None:
    """Replay is linear between rows, faces the direction of motion and stays at the last point."""
    t, xy = load_trajectory(_csv(tmp_path, "t,x,y\n0,0,0\n2,1,0\n4,1,2\n"))
    r = TrajectoryReplay(t, xy)
    r.step(1.0)
    assert r.pose()[:2] == pytest.approx((0.5, 0.0))
    assert r.pose()[2] == pytest.approx(0.0)
    r.step(2.0)
    assert r.pose()[:2] == pytest.approx((1.0, 1.0))
    assert r.pose()[2] == pytest.approx(math.pi / 2)
    r.step(10.0)
    assert r.pose()[:2] == pytest.approx((1.0, 2.0))


def test_replay_loops_when_asked(tmp_path: Path) -> None:
    """With loop on, time past the end starts again from the first row."""
    t, xy = load_trajectory(_csv(tmp_path, "# recorded\nt,x,y\n0,0,0\n\n2,1,0\n"))
    r = TrajectoryReplay(t, xy, loop=True)
    r.step(2.5)
    assert r.pose()[:2] == pytest.approx((0.25, 0.0))


@pytest.mark.parametrize(
    ("text", "pattern"),
    [
        ("", "empty"),
        ("time,x,y\n0,0,0\n", r":1: expected the header"),
        ("t,x,y\n", "no data rows"),
        ("t,x,y\n0,0,0\n1,abc,0\n", r":3: expected numbers"),
        ("t,x,y\n0,0,0\n1,0\n", r":3: expected 3 values"),
        ("t,x,y\n0,0,0\n0,1,0\n", r":3: time 0.0 s is not after"),
        ("t,x,y\n0,0,nan\n", r":2: expected finite"),
        ("t,x,y\n0,9,0\n", r":2: point .* outside the room"),
    ],
)
def test_bad_trajectory_csv_names_file_and_line(tmp_path: Path, text: str, pattern: str) -> None:
    """Bad trajectory files raise TrajectoryError naming the file and the offending line."""
    f = _csv(tmp_path, text)
    with pytest.raises(TrajectoryError, match=pattern) as info:
        load_trajectory(f, room_size=ROOM)
    assert str(f) in str(info.value)


def test_missing_trajectory_file_is_reported(tmp_path: Path) -> None:
    """A trajectory path that does not exist raises TrajectoryError with the path."""
    with pytest.raises(TrajectoryError, match="nope.csv"):
        load_trajectory(tmp_path / "nope.csv")


# ---------------------------------------------------------------------------------------- pybullet body
@pytest.fixture()
def client():
    cid = p.connect(p.DIRECT)
    p.setGravity(0, 0, -9.81, physicsClientId=cid)
    yield cid
    p.disconnect(cid)


def _plane(cid: int) -> int:
    return p.createMultiBody(0, p.createCollisionShape(p.GEOM_PLANE, physicsClientId=cid), physicsClientId=cid)


def test_mannequin_follows_the_walker_and_has_no_mass(client: int, home_grid: OccupancyGrid) -> None:
    """The body has mass 0 and its base sits at the walker's pose after every step."""
    person = Person(client, home_grid, PersonConfig(), np.random.default_rng(0))
    for _ in range(20):
        person.step(0.1)
    pos, quat = p.getBasePositionAndOrientation(person.body_id, physicsClientId=client)
    x, y, yaw = person.pose()
    assert pos[:2] == pytest.approx((x, y), abs=1e-9)
    assert p.getEulerFromQuaternion(quat)[2] == pytest.approx(yaw, abs=1e-6)
    masses = [p.getDynamicsInfo(person.body_id, j, physicsClientId=client)[0] for j in range(-1, 7)]
    assert masses == [0.0] * 8


def test_mannequin_is_about_1_7_m_tall_with_wide_shoulders(client: int, home_grid: OccupancyGrid) -> None:
    """The mannequin's bounding box is 1.6-1.8 m high and at least 0.45 m across the shoulders."""
    person = Person(client, home_grid, PersonConfig(), np.random.default_rng(0), np.array([1.0, 0.0]))
    lo = np.full(3, np.inf)
    hi = np.full(3, -np.inf)
    for j in range(-1, p.getNumJoints(person.body_id, physicsClientId=client)):
        a, b = p.getAABB(person.body_id, j, physicsClientId=client)
        lo, hi = np.minimum(lo, a), np.maximum(hi, b)
    assert 1.6 <= hi[2] - lo[2] <= 1.8
    assert max(hi[0] - lo[0], hi[1] - lo[1]) >= 0.45


def test_rays_see_the_person(client: int, home_grid: OccupancyGrid) -> None:
    """A ray at leg height and one at torso height both hit the mannequin (the sonar can see it)."""
    person = Person(client, home_grid, PersonConfig(), np.random.default_rng(0), np.array([1.0, 0.0]))
    x, y, _ = person.pose()
    for z in (0.4, 1.2):
        hit = p.rayTest([x - 1.5, y - 0.1, z], [x + 1.5, y - 0.1, z], physicsClientId=client)[0]
        assert hit[0] == person.body_id


def test_person_walks_through_furniture_without_moving_it(client: int, tmp_path: Path) -> None:
    """A replayed walk straight through a loose 2 kg box leaves the box where it was."""
    _plane(client)
    col = p.createCollisionShape(p.GEOM_BOX, halfExtents=[0.2, 0.2, 0.2], physicsClientId=client)
    box = p.createMultiBody(2.0, col, -1, [0.0, 0.0, 0.2], physicsClientId=client)
    for _ in range(120):
        p.stepSimulation(physicsClientId=client)
    before = np.array(p.getBasePositionAndOrientation(box, physicsClientId=client)[0])
    csv_path = _csv(tmp_path, "t,x,y\n0,-1.5,0\n3,1.5,0\n")
    grid = OccupancyGrid((4.0, 4.0), config=OccupancyConfig(0.05, PERSON_CLEARANCE))
    person = Person(client, grid, PersonConfig(trajectory_csv=str(csv_path)), np.random.default_rng(0))
    for _ in range(int(3.5 * 240)):
        person.step(1.0 / 240.0)
        p.stepSimulation(physicsClientId=client)
    after = np.array(p.getBasePositionAndOrientation(box, physicsClientId=client)[0])
    assert person.pose()[0] == pytest.approx(1.5)
    assert np.linalg.norm(after - before) < 1e-3


def test_hidden_person_is_under_the_floor(client: int, home_grid: OccupancyGrid) -> None:
    """set_hidden(True) moves the mannequin below the floor and set_hidden(False) brings it back."""
    person = Person(client, home_grid, PersonConfig(), np.random.default_rng(0))
    person.set_hidden(True)
    assert p.getBasePositionAndOrientation(person.body_id, physicsClientId=client)[0][2] < -1.0
    person.set_hidden(False)
    assert p.getBasePositionAndOrientation(person.body_id, physicsClientId=client)[0][2] == pytest.approx(0.0)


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


def test_hair_colour_paints_the_head(client: int) -> None:
    """With hair_color the head link has that colour; without it the head has the skin colour."""
    hair = (0.1, 0.08, 0.06)
    for cfg, want in ((PersonConfig(hair_color=hair), hair), (PersonConfig(), PersonConfig().skin_color)):
        body = build_mannequin(client, cfg)
        head = [v for v in p.getVisualShapeData(body, physicsClientId=client) if v[1] == 6]
        assert head and np.allclose(head[0][7][:3], want)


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

"""Tests for nao_bt.sim.world: building the home world, ticking it, sensing, renders and ground truth."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator

import cv2
import numpy as np
import pybullet as p
import pytest

from nao_bt.paths import WORLDS_DIR
from nao_bt.sim.config import CameraSection, WorldConfig
from nao_bt.sim.loader import load_world
from nao_bt.sim.layers import _merge_overlapping
from nao_bt.sim.world import STREAMS, World, component_rng
from nao_bt.types import Command

HOME = WORLDS_DIR / "home.yaml"


@pytest.fixture(scope="module")
def home_config() -> WorldConfig:
    return load_world(HOME)


@pytest.fixture(scope="module")
def walked(home_config: WorldConfig) -> Iterator[tuple[World, list, list]]:
    """The home world after 10 simulated seconds of the robot walking (forward, turning) and the person walking.

    Cameras are off here to keep the test fast; test_images_shapes_and_change_when_robot_moves renders.
    """
    off = dataclasses.replace(home_config, ceiling=dataclasses.replace(home_config.ceiling, enabled=False),
                              head=dataclasses.replace(home_config.head, enabled=False))
    world = World(off, seed=3)
    truths, observations = [world.ground_truth()], []
    for k in range(100):
        observations.append(world.tick(Command(x=1.0, theta=0.4 if k < 50 else -0.4)))
        truths.append(world.ground_truth())
    yield world, truths, observations
    world.close()


@pytest.fixture()
def fresh(home_config: WorldConfig) -> Iterator[World]:
    world = World(home_config, seed=0)
    yield world
    world.close()


def test_ten_seconds_without_nan(walked: tuple[World, list, list]) -> None:
    """Ten simulated seconds of walking keep every ground-truth value finite."""
    _, truths, _ = walked
    values = np.array([[g.robot_x, g.robot_y, g.robot_yaw, g.person_x, g.person_y, g.person_yaw] for g in truths])
    assert np.all(np.isfinite(values))
    assert all(np.all(np.isfinite(v)) for g in truths for v in g.objects.values())


def test_no_furniture_moved(walked: tuple[World, list, list]) -> None:
    """Walking robot and person leave every piece of furniture where it was."""
    world, _, _ = walked
    assert world.furniture_moved() < 1e-6


def test_robot_and_person_moved(walked: tuple[World, list, list]) -> None:
    """Both the robot (about 0.1 m/s) and the person (0.6-1.2 m/s when walking) moved in 10 s."""
    _, truths, _ = walked
    robot_path = sum(math.hypot(b.robot_x - a.robot_x, b.robot_y - a.robot_y) for a, b in zip(truths, truths[1:]))
    person_path = sum(math.hypot(b.person_x - a.person_x, b.person_y - a.person_y) for a, b in zip(truths, truths[1:]))
    assert 0.3 < robot_path < 1.5
    assert person_path > 2.0


def test_robot_stays_in_room(walked: tuple[World, list, list], home_config: WorldConfig) -> None:
    """The robot never leaves the floor (no explosion, walls hold)."""
    _, truths, _ = walked
    hw, hd = home_config.room.width / 2, home_config.room.depth / 2
    assert all(abs(g.robot_x) < hw and abs(g.robot_y) < hd for g in truths)


def test_observation_time_and_sonars(walked: tuple[World, list, list]) -> None:
    """Each tick advances 0.1 s; sonars give two readings; disabled cameras give no images."""
    _, _, obs = walked
    assert [o.t for o in obs[:3]] == pytest.approx([0.1, 0.2, 0.3])
    assert all(o.sonar_m.shape == (2,) and np.all((o.sonar_m >= 0.25) & (o.sonar_m <= 2.55)) for o in obs)
    assert all(o.ceiling_image is None and o.head_image is None for o in obs)


def test_images_shapes_and_change_when_robot_moves(fresh: World) -> None:
    """Both images are 240x320x3 uint8, stamped with the tick time, and change when the robot moves."""
    first = fresh.tick(Command(x=1.0, theta=0.5))
    first.head.get()  # a head frame is rendered when read, while the world is at its tick
    for _ in range(5):
        last = fresh.tick(Command(x=1.0, theta=0.5))
    last.head.get()
    for o in (first, last):
        assert o.ceiling_image.shape == (240, 320, 3) and o.ceiling_image.dtype == np.uint8
        assert o.head_image.shape == (240, 320, 3) and o.head_image.dtype == np.uint8
    assert last.ceiling_stamp == pytest.approx(last.t) and last.head_stamp == pytest.approx(last.t)
    fresh.person.set_hidden(True)  # only the robot's motion may explain the difference
    try:
        head_a, ceil_a = fresh.head.render(), fresh.render_ceiling()
        fresh.teleport_robot(fresh.config.robot.x - 0.3, fresh.config.robot.y, 0.5)
        head_b, ceil_b = fresh.head.render(), fresh.render_ceiling()
    finally:
        fresh.person.set_hidden(False)
    assert np.abs(head_a.astype(int) - head_b.astype(int)).mean() > 2.0
    assert np.any(ceil_a != ceil_b, axis=2).sum() > 20


def test_slower_camera_renders_every_other_tick(home_config: WorldConfig) -> None:
    """A 5 Hz ceiling camera with 10 Hz control gives a frame on every second tick and None between."""
    slow = dataclasses.replace(home_config, ceiling=CameraSection(enabled=True, rate_hz=5.0,
                                                                  config=home_config.ceiling.config))
    with World(slow, seed=0) as world:
        got = [world.tick(Command()).ceiling_image is not None for _ in range(6)]
    assert got == [True, False, True, False, True, False]


def test_fisheye_shows_whole_floor(fresh: World, home_config: WorldConfig) -> None:
    """All four floor corners of the home project inside the fish-eye ceiling image."""
    hw, hd = home_config.room.width / 2, home_config.room.depth / 2
    corners = np.array([[-hw, -hd], [hw, -hd], [hw, hd], [-hw, hd]])
    uv = fresh.ceiling.floor_to_pixel(corners)
    assert np.all((uv[:, 0] >= 0) & (uv[:, 0] <= 319) & (uv[:, 1] >= 0) & (uv[:, 1] <= 239))
    assert home_config.ceiling.config.model == "fisheye"


def test_layered_ceiling_matches_full_render(fresh: World) -> None:
    """The composited ceiling frame equals a full render except for at most 1 % of pixels (edge rounding)."""
    for _ in range(5):
        fresh.tick(Command(x=1.0))
    fast, full = fresh.render_ceiling(), fresh.ceiling.render()
    differ = np.any(fast != full, axis=2).mean()
    assert differ < 0.01


def test_layered_ceiling_renders_the_person_from_its_copy_pixel_for_pixel(fresh: World) -> None:
    """A window rendered from the person's render copy gives the pixels the world's own client gives."""
    layers = fresh._ceiling_layers
    fresh.set_person_walking(True)
    frames = [fresh.tick(Command(x=1.0, theta=0.3)).ceiling_image for _ in range(4)]
    assert {fresh.nao.body_id, fresh.person.body_id} <= set(layers._twins)
    copies, fresh.render_copies = fresh.render_copies, {}
    try:
        layers._patches.clear()
        layers._twins, twins = {fresh.nao.body_id: layers._twins[fresh.nao.body_id]}, layers._twins
        own = fresh.render_ceiling()
    finally:
        fresh.render_copies = copies
        layers._twins = twins
    assert np.array_equal(frames[-1], own)


def test_layered_ceiling_reuses_a_standing_persons_window(fresh: World) -> None:
    """While the person stands and the robot walks, the person's window is not rendered again and the frame is unchanged by it."""
    layers = fresh._ceiling_layers
    fresh.set_person_walking(False)
    fresh.tick(Command(x=1.0))
    before = layers.reused
    for _ in range(3):
        obs = fresh.tick(Command(x=1.0))
    assert layers.reused - before >= 3
    layers._patches.clear()
    assert np.array_equal(obs.ceiling_image, fresh.render_ceiling())


def test_layered_ceiling_redraws_a_person_who_walks_on(fresh: World) -> None:
    """Once the standing person walks again, the cached window is not reused: the frame equals an uncached one."""
    layers = fresh._ceiling_layers
    fresh.set_person_walking(False)
    for _ in range(2):
        fresh.tick(Command())
    fresh.set_person_walking(True)
    for _ in range(3):
        obs = fresh.tick(Command())
    layers._patches.clear()
    assert np.array_equal(obs.ceiling_image, fresh.render_ceiling())


def test_robot_hidden_under_table_top_in_ceiling_view(fresh: World) -> None:
    """A robot standing under the dining table is hidden by its top, as in a full render."""
    table = fresh.config.furniture_named("dining_table")
    fresh.teleport_robot(table.x, table.y, 0.0)
    fresh.tick(Command())
    fast, full = fresh.render_ceiling(), fresh.ceiling.render()
    assert np.any(fast != full, axis=2).mean() < 0.01
    uv = fresh.ceiling.floor_to_pixel(np.array([[table.x, table.y]]), z=table.size[2])[0].astype(int)
    patch_fast = fast[uv[1] - 3:uv[1] + 4, uv[0] - 3:uv[0] + 4]
    empty = fresh.render_empty_ceiling()[uv[1] - 3:uv[1] + 4, uv[0] - 3:uv[0] + 4]
    assert np.array_equal(patch_fast, empty)


def _orange(img: np.ndarray) -> np.ndarray:
    """Pixels in the shirt's hue band (OpenCV hue 5-22, saturation >= 110)."""
    hsv = cv2.cvtColor(img, cv2.COLOR_RGB2HSV)
    return (hsv[..., 0] >= 5) & (hsv[..., 0] <= 22) & (hsv[..., 1] >= 110) & (hsv[..., 2] >= 60)


def test_empty_ceiling_has_no_person(fresh: World) -> None:
    """Around the person's shirt the normal frame is orange and the background render is not."""
    fresh.tick(Command())
    g = fresh.ground_truth()
    u, v = fresh.ceiling.floor_to_pixel(np.array([[g.person_x, g.person_y]]), z=1.3)[0].astype(int)
    window = (slice(max(0, v - 8), v + 9), slice(max(0, u - 8), u + 9))
    assert _orange(fresh.render_ceiling())[window].sum() > 20
    assert _orange(fresh.render_empty_ceiling())[window].sum() == 0


def test_empty_render_restores_bodies(fresh: World) -> None:
    """After a background render, robot and person are back where they were."""
    fresh.tick(Command())
    before = fresh.ground_truth()
    fresh.render_empty_ceiling()
    after = fresh.ground_truth()
    assert (after.robot_x, after.robot_y, after.person_x, after.person_y) == \
        (before.robot_x, before.robot_y, before.person_x, before.person_y)


def test_object_photos_are_distinct(fresh: World) -> None:
    """Each object's photo matches a farther photo of the same object better than any other object's (SIFT)."""
    sift = cv2.SIFT_create()
    matcher = cv2.BFMatcher(cv2.NORM_L2)

    def features(img: np.ndarray) -> np.ndarray:
        _, des = sift.detectAndCompute(cv2.cvtColor(img, cv2.COLOR_RGB2GRAY), None)
        return des if des is not None else np.zeros((0, 128), np.float32)

    names = fresh.object_names
    # photograph each object from about 2.5 times its size, then 25 % further away
    dist = {o.name: float(np.clip(2.5 * max(o.size), 0.35, 1.0)) for o in fresh.config.objects}
    near = {n: features(fresh.render_object_photo(n, distance=dist[n])) for n in names}
    far = {n: features(fresh.render_object_photo(n, distance=1.25 * dist[n])) for n in names}

    def good(a: np.ndarray, b: np.ndarray) -> int:
        if len(a) < 2 or len(b) < 2:
            return 0
        return sum(1 for m in matcher.knnMatch(a, b, k=2) if len(m) == 2 and m[0].distance < 0.75 * m[1].distance)

    assert len(names) >= 6
    for n in names:
        scores = {m: good(near[n], far[m]) for m in names}
        assert max(scores, key=scores.__getitem__) == n, (n, scores)


def test_object_photo_unknown_name(fresh: World) -> None:
    """Asking for a photo of an object that does not exist raises ValueError listing the objects."""
    with pytest.raises(ValueError, match="unknown object 'unicorn'.*book"):
        fresh.render_object_photo("unicorn")


def test_grasp_within_reach_and_release(fresh: World) -> None:
    """A grasp next to the bottle picks it up (sonars ignore it); release lets go; out of reach nothing happens."""
    bottle = fresh.object_position("bottle")
    fresh.teleport_robot(bottle[0], bottle[1] - 1.2, math.pi / 2)
    assert fresh.tick(Command(grasp="bottle")).holding is None
    fresh.teleport_robot(bottle[0], bottle[1] - 0.4, math.pi / 2)
    obs = fresh.tick(Command(grasp="bottle"))
    assert obs.holding == "bottle" and fresh.ground_truth().holding == "bottle"
    assert fresh.scene.objects["bottle"] in fresh.sonars.ignore_bodies  # the sonars see past the hand
    assert fresh.tick(Command(release=True)).holding is None
    assert fresh.scene.objects["bottle"] not in fresh.sonars.ignore_bodies


def test_gap_open_for_person_closed_for_robot(fresh: World) -> None:
    """The middle of the 25 cm sofa/tea-table gap is free on the person's grid and blocked on the robot's."""
    sofa, table = fresh.config.furniture_named("sofa"), fresh.config.furniture_named("tea_table")
    mid = np.array([[table.x, 0.5 * ((sofa.y - sofa.size[1] / 2) + (table.y + table.size[1] / 2))]])
    assert bool(fresh.occupancy("person").is_free(mid)[0])
    assert not bool(fresh.occupancy("robot").is_free(mid)[0])


def test_occupancy_kind_checked(fresh: World) -> None:
    """An unknown occupancy kind raises ValueError."""
    with pytest.raises(ValueError, match="robot' or 'person"):
        fresh.occupancy("cat")  # type: ignore[arg-type]


def test_same_seed_same_run(home_config: WorldConfig) -> None:
    """Two worlds with one seed give identical ground truth after 2 s; another seed starts the person elsewhere."""
    off = dataclasses.replace(home_config, ceiling=dataclasses.replace(home_config.ceiling, enabled=False),
                              head=dataclasses.replace(home_config.head, enabled=False))

    def run(seed: int) -> tuple[float, ...]:
        with World(off, seed=seed) as w:
            for _ in range(20):
                w.tick(Command(x=0.5, theta=0.2))
            g = w.ground_truth()
            return (g.robot_x, g.robot_y, g.robot_yaw, g.person_x, g.person_y)

    a, b, c = run(5), run(5), run(6)
    assert a == b
    assert a != c


def test_component_streams_are_spawned_children() -> None:
    """Each component's generator is child STREAMS[name] of SeedSequence(seed), so streams are independent."""
    children = np.random.SeedSequence(42).spawn(len(STREAMS))
    for name, k in STREAMS.items():
        expect = np.random.default_rng(children[k]).random(4)
        assert np.array_equal(component_rng(42, name).random(4), expect)


def test_close_disconnects_and_is_idempotent(home_config: WorldConfig) -> None:
    """Leaving the context disconnects the client; close() twice is harmless; ticking after raises."""
    with World(home_config, seed=0) as w:
        client = w.client
    assert p.getConnectionInfo(physicsClientId=client)["isConnected"] == 0
    w.close()
    with pytest.raises(RuntimeError, match="closed"):
        w.tick(Command())


def test_person_stands_where_told_and_walks_again(fresh: World) -> None:
    """set_person_walking(False, at) parks the person there for good; walking again moves it on."""
    spot = (0.0, 0.3)
    fresh.set_person_walking(False, at=spot)
    for _ in range(10):
        fresh.tick(Command())
    g = fresh.ground_truth()
    assert (g.person_x, g.person_y) == pytest.approx(spot)
    fresh.set_person_walking(True)
    for _ in range(30):
        fresh.tick(Command())
    g = fresh.ground_truth()
    assert math.hypot(g.person_x - spot[0], g.person_y - spot[1]) > 0.3


def test_person_standing_on_blocked_floor_walks_on_from_the_nearest_free_spot(fresh: World) -> None:
    """A standing person whose pose lies in a blocked cell walks on from the nearest free cell instead of failing."""
    from nao_bt.sim.world import StandingPerson

    sofa = fresh.config.furniture_named("sofa")
    fresh.set_person_walking(False)
    fresh.person.logic = StandingPerson(float(sofa.x), float(sofa.y), 0.0)  # as if pushed into the sofa
    fresh.set_person_walking(True)
    g = fresh.ground_truth()
    assert bool(fresh.occupancy("person").is_free(np.array([[g.person_x, g.person_y]]))[0])


def test_person_cannot_stand_in_furniture(fresh: World) -> None:
    """Parking the person inside the sofa raises ValueError."""
    sofa = fresh.config.furniture_named("sofa")
    with pytest.raises(ValueError, match="not free floor"):
        fresh.set_person_walking(False, at=(sofa.x, sofa.y))


def test_head_frame_is_rendered_only_when_read(fresh: World) -> None:
    """A head frame nobody reads is never rendered; one read twice is rendered once; an unread one expires with the tick."""
    before = fresh._head_cache.rendered + fresh._head_cache.reused
    unread = fresh.tick(Command())
    assert fresh._head_cache.rendered + fresh._head_cache.reused == before
    read = fresh.tick(Command())
    img = read.head.get()
    assert read.head.get() is img and read.head_stamp == pytest.approx(read.t)
    assert fresh._head_cache.rendered + fresh._head_cache.reused == before + 1
    assert unread.head.due and unread.head.get() is None


def test_head_frame_expires_when_the_robot_is_placed(fresh: World) -> None:
    """A due head frame not yet read when the experimenter moves the robot can no longer be taken."""
    obs = fresh.tick(Command())
    fresh.teleport_robot(fresh.config.robot.x, fresh.config.robot.y, 1.0)
    assert obs.head.get() is None


def test_head_stamp_of_a_tick_without_a_frame_is_the_newest_taken(home_config: WorldConfig) -> None:
    """With a 5 Hz head camera a tick between frames has no image and the stamp of the newest image taken."""
    slow = dataclasses.replace(home_config, head=CameraSection(enabled=True, rate_hz=5.0, config=home_config.head.config))
    with World(slow, seed=0) as world:
        a = world.tick(Command())
        a.head.get()
        b = world.tick(Command())
        c = world.tick(Command())
    assert b.head.get() is None and b.head_stamp == pytest.approx(a.t)
    assert c.head.due and c.head_stamp == pytest.approx(c.t)


def test_camera_switch(fresh: World) -> None:
    """A head camera switched off gives no frames; switched on, the next tick has one."""
    fresh.set_camera_enabled("head", False)
    assert fresh.tick(Command()).head_image is None
    assert fresh.tick(Command()).ceiling_image is not None
    fresh.set_camera_enabled("head", True)
    assert fresh.tick(Command()).head_image is not None


def test_narrow_path_trial_needs_the_gap(fresh: World) -> None:
    """In the home's Fig. 7 trial the person's way through the gap is about half the robot's way around."""
    trial = fresh.config.narrow_path[0]
    start, goal = np.array(trial.start[:2]), np.array(trial.person)
    person_way = fresh.occupancy("person").path_length(start, goal)
    robot_way = fresh.occupancy("robot").path_length(start, goal)
    assert person_way < 2.0 and robot_way > 1.5 * person_way and math.isfinite(robot_way)


def test_object_photo_angle_changes_view(fresh: World) -> None:
    """Photos of the book from 0 and 30 deg off its front differ, and a photo is repeatable."""
    a = fresh.render_object_photo("book", distance=0.6)
    b = fresh.render_object_photo("book", distance=0.6, angle_deg=30.0)
    assert np.array_equal(a, fresh.render_object_photo("book", distance=0.6))
    assert np.abs(a.astype(int) - b.astype(int)).mean() > 5.0


def test_person_starts_away_from_robot(home_config: WorldConfig) -> None:
    """For several seeds the person starts at least 1 m from the robot's start."""
    off = dataclasses.replace(home_config, ceiling=dataclasses.replace(home_config.ceiling, enabled=False),
                              head=dataclasses.replace(home_config.head, enabled=False))
    for seed in range(4):
        with World(off, seed=seed) as w:
            g = w.ground_truth()
            assert math.hypot(g.person_x - g.robot_x, g.person_y - g.robot_y) >= 1.0


def test_robot_marker_visible_from_ceiling(fresh: World) -> None:
    """Wherever the robot can stand (12 random free spots, near walls too), its magenta and cyan marker shows."""
    grid = fresh.occupancy("robot")
    rng = np.random.default_rng(1)
    fresh.set_person_walking(False, at=(-2.0, -2.5))
    for _ in range(12):
        x, y = grid.random_free_point(rng)
        fresh.teleport_robot(float(x), float(y), float(rng.uniform(-math.pi, math.pi)))
        hsv = cv2.cvtColor(fresh.render_ceiling(), cv2.COLOR_RGB2HSV)
        u, v = fresh.ceiling.floor_to_pixel(np.array([[x, y]]), z=0.57)[0].astype(int)
        window = hsv[max(0, v - 10):v + 11, max(0, u - 10):u + 11].reshape(-1, 3)
        sat = window[:, 1] >= 110
        magenta = np.sum(sat & (window[:, 0] >= 138) & (window[:, 0] <= 162))
        cyan = np.sum(sat & (window[:, 0] >= 80) & (window[:, 0] <= 100))
        assert magenta > 0 and cyan > 0, (x, y)


def test_person_in_view_near_walls(fresh: World) -> None:
    """At 1.0 m (the shirt's lower part) the person is inside the ceiling image on all of its free floor."""
    grid = fresh.occupancy("person")
    iy, ix = np.nonzero(grid.free)
    uv = fresh.ceiling.floor_to_pixel(grid.cell_to_world(np.stack([ix, iy], 1)), z=1.0)
    assert np.all((uv[:, 0] >= 0) & (uv[:, 0] <= 319) & (uv[:, 1] >= 0) & (uv[:, 1] <= 239))


def test_person_replays_trajectory(tmp_path, home_config: WorldConfig) -> None:
    """With a trajectory CSV the person is where the CSV says at the CSV's times."""
    csv = tmp_path / "walk.csv"
    csv.write_text("t,x,y\n0,0.0,0.0\n2,1.0,0.0\n", encoding="utf-8")
    off = dataclasses.replace(
        home_config, ceiling=dataclasses.replace(home_config.ceiling, enabled=False),
        head=dataclasses.replace(home_config.head, enabled=False),
        person=dataclasses.replace(home_config.person, trajectory_csv=csv,
                                   config=dataclasses.replace(home_config.person.config, trajectory_csv=str(csv))))
    with World(off, seed=0) as w:
        for _ in range(10):
            w.tick(Command())
        g = w.ground_truth()
    assert (g.person_x, g.person_y) == pytest.approx((0.5, 0.0), abs=1e-6)


def test_released_object_falls_and_rests(fresh: World) -> None:
    """A released bottle falls to the floor, comes to rest and is a fixed body again."""
    bottle = fresh.object_position("bottle")
    fresh.teleport_robot(bottle[0], bottle[1] - 0.4, math.pi / 2)
    fresh.tick(Command(grasp="bottle"))
    for _ in range(3):
        fresh.tick(Command(x=-1.0))  # step back from the table so the bottle drops on the floor
    fresh.tick(Command(release=True))
    for _ in range(30):
        fresh.tick(Command())
    z = fresh.object_position("bottle")[2]
    body = fresh.scene.objects["bottle"]
    assert z < 0.3
    assert p.getDynamicsInfo(body, -1, physicsClientId=fresh.client)[0] == 0.0


def test_robot_touching_reports_contact_with_a_wall() -> None:
    """robot_touching is False in the open and True once the robot is driven into a wall."""
    from nao_bt.paths import HOME_WORLD
    from nao_bt.sim.loader import load_world
    from nao_bt.sim.world import World
    from nao_bt.types import Command

    with World(load_world(HOME_WORLD), seed=3) as world:
        world.set_camera_enabled("ceiling", False)
        world.set_camera_enabled("head", False)
        hw = world.config.room.width / 2
        world.teleport_robot(hw - 0.6, -0.4, 0.0)  # open floor by the east wall, facing it
        world.tick(Command())
        assert not world.robot_touching()
        for _ in range(80):  # 8 s at full speed: 0.8 m, more than the 0.45 m to the wall
            world.tick(Command(x=1.0))
        assert world.robot_touching()


# ------------------------------------------------------------------------------------ person.distractor
def _quiet(cfg: WorldConfig) -> WorldConfig:
    """The world with both cameras off (fast ticks)."""
    return dataclasses.replace(cfg, ceiling=dataclasses.replace(cfg.ceiling, enabled=False),
                               head=dataclasses.replace(cfg.head, enabled=False))


@pytest.fixture(scope="module")
def with_distractor(home_config: WorldConfig) -> dict:
    """Seed 5, 12 s in worlds/home.yaml and in worlds/home_distractor.yaml: the person's and distractor's poses."""
    out: dict = {}
    for name, cfg in (("plain", home_config), ("distractor", load_world(WORLDS_DIR / "home_distractor.yaml"))):
        world = World(_quiet(cfg), seed=5)
        try:
            person, distractor, gt = [], [], []
            for _ in range(120):
                world.tick(Command())
                person.append(world.person.pose())
                distractor.append(world.distractor_pose())
                gt.append(world.ground_truth())
            out[name] = {"person": np.array(person), "distractor": distractor, "gt": gt,
                         "body": None if world.distractor is None else world.distractor.body_id,
                         "enter": cfg.person.config.distractor.enter_time}
        finally:
            world.close()
    return out


def test_distractor_does_not_change_the_persons_walk(with_distractor: dict) -> None:
    """For the same seed the person walks exactly the same path with and without the distractor."""
    np.testing.assert_array_equal(with_distractor["plain"]["person"], with_distractor["distractor"]["person"])


def test_distractor_enters_at_its_time_and_walks_its_own_path(with_distractor: dict) -> None:
    """No distractor pose before enter_time; afterwards it moves, elsewhere than the person."""
    run = with_distractor["distractor"]
    t = 0.1 * np.arange(1, 121)
    before = [d for d, tt in zip(run["distractor"], t) if tt < run["enter"] - 1e-6]
    after = np.array([d for d, tt in zip(run["distractor"], t) if tt >= run["enter"] + 1e-6])
    assert before and all(d is None for d in before)
    assert np.hypot(*(after[-1, :2] - after[0, :2])) > 0.5
    person = run["person"][t >= run["enter"] + 1e-6]
    assert np.hypot(*(after[:, :2] - person[:, :2]).T).mean() > 0.3


def test_distractor_in_ground_truth_only_when_there(with_distractor: dict) -> None:
    """GroundTruth carries the distractor's position (nan without one or before it entered)."""
    run, plain = with_distractor["distractor"], with_distractor["plain"]
    assert math.isnan(plain["gt"][-1].distractor_x) and plain["body"] is None
    assert math.isnan(run["gt"][0].distractor_x)
    last = run["gt"][-1]
    assert (last.distractor_x, last.distractor_y) == pytest.approx(run["distractor"][-1][:2])


def test_distractor_is_seen_by_the_ceiling_camera_but_not_in_the_background(home_config: WorldConfig) -> None:
    """Once in, the distractor's shirt is in the ceiling frame; the empty-room background does not show it."""
    cfg = load_world(WORLDS_DIR / "home_distractor.yaml")
    pcfg = cfg.person.config
    pcfg = dataclasses.replace(pcfg, distractor=dataclasses.replace(pcfg.distractor, enter_time=0.0))
    cfg = dataclasses.replace(cfg, person=dataclasses.replace(cfg.person, enabled=True, config=pcfg),
                              head=dataclasses.replace(cfg.head, enabled=False))
    world = World(cfg, seed=2)
    try:
        world.set_person_walking(False, at=(-1.4, -0.2))
        frame = world.tick(Command()).ceiling_image
        empty = world.render_empty_ceiling()
        d = world.distractor_pose()
        u, v = np.round(world.ceiling.floor_to_pixel(np.array([d[:2]]), 1.2)[0]).astype(int)
        hsv = cv2.cvtColor(frame, cv2.COLOR_RGB2HSV)[v - 3:v + 4, u - 3:u + 4]
        orange = (hsv[..., 0] <= 22) & (hsv[..., 1] >= 110)
        assert orange.mean() > 0.3
        hsv_empty = cv2.cvtColor(empty, cv2.COLOR_RGB2HSV)[v - 3:v + 4, u - 3:u + 4]
        assert ((hsv_empty[..., 0] <= 22) & (hsv_empty[..., 1] >= 110)).mean() == 0.0
        assert world.distractor_pose() is not None  # still in the room after the empty render
    finally:
        world.close()


def _pixels(rects: list[tuple[int, int, int, int]]) -> np.ndarray:
    """Mask (20, 20) of the pixels the rectangles (u0, u1, v0, v1) cover."""
    m = np.zeros((20, 20), bool)
    for u0, u1, v0, v1 in rects:
        m[v0:v1, u0:u1] = True
    return m


def test_merged_remap_regions_cover_every_changed_pixel_without_growing() -> None:
    """Merging overlapping regions keeps every pixel covered and covers no more pixels than the regions' areas added."""
    rects = [(2, 8, 2, 8), (3, 9, 3, 9), (12, 15, 12, 15), (0, 2, 18, 20)]
    merged = _merge_overlapping(rects)
    assert len(merged) == 3
    assert np.all(_pixels(merged) >= _pixels(rects))
    area = sum((u1 - u0) * (v1 - v0) for u0, u1, v0, v1 in merged)
    assert area <= sum((u1 - u0) * (v1 - v0) for u0, u1, v0, v1 in rects)


def test_standing_robot_keeps_its_joint_version(fresh: World) -> None:
    """A robot at rest does not re-pose its kinematic model's joints every physics step (the gait's inputs are unchanged)."""
    for _ in range(3):
        fresh.tick(Command())
    version = fresh.nao._state
    fresh.tick(Command())
    assert fresh.nao._state == version
    fresh.tick(Command(x=1.0))
    assert fresh.nao._state > version


def test_standing_person_is_not_reposed(fresh: World) -> None:
    """A standing person's mannequin keeps its pose key from tick to tick; walking on changes it."""
    fresh.set_person_walking(False)
    key = fresh.person.pose_key
    fresh.tick(Command())
    assert fresh.person.pose_key == key
    fresh.set_person_walking(True)
    for _ in range(3):
        fresh.tick(Command())
    assert fresh.person.pose_key != key

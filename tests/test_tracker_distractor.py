"""Tests of the ceiling tracker against the rendered second-person distractor (worlds/home_distractor.yaml)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from nao_bt.paths import WORLDS_DIR
from nao_bt.perception.calibration import CeilingCalibration
from nao_bt.perception.tracker import CeilingTracker, TrackerConfig
from nao_bt.sim.loader import load_world
from nao_bt.sim.replay import TrajectoryReplay
from nao_bt.sim.world import World
from nao_bt.types import Command

SECONDS = 9.5  # [s]
PERSON_Z = 1.2  # [m] height the shirt blob is seen at


def _person_path() -> tuple[np.ndarray, np.ndarray]:
    """The person walks east at 0.4 m/s, stands facing the distractor for 2 s, then walks on east past it."""
    t = np.array([0.0, 3.4, 5.5, 9.1, 20.0])
    xy = np.array([[-1.5, 0.3], [-0.15, 0.3], [-0.15, 0.3], [1.3, 0.3], [1.3, 0.3]])
    return t, xy


def _distractor_path() -> tuple[np.ndarray, np.ndarray]:
    """The distractor (entering at 1 s) walks west, stands 0.3 m from the person, then walks on west past it."""
    t = np.array([0.0, 1.0, 3.6, 5.5, 9.0, 20.0])
    xy = np.array([[1.2, 0.35], [1.2, 0.35], [0.15, 0.35], [0.15, 0.35], [-1.25, 0.35], [-1.25, 0.35]])
    return t, xy


@pytest.fixture(scope="module")
def meeting() -> dict:
    """9.5 s of fish-eye frames: the two meet, stand merged into one blob for 2 s, then pass through each other.

    Standing still, the two lose their motion: when they walk on, each leaves the blob on the side the other
    stood, so the position alone points at the wrong one.
    """
    cfg = load_world(WORLDS_DIR / "home_distractor.yaml")
    pcfg = cfg.person.config
    pcfg = dataclasses.replace(pcfg, distractor=dataclasses.replace(pcfg.distractor, enter_time=1.0))
    cfg = dataclasses.replace(cfg, person=dataclasses.replace(cfg.person, config=pcfg),
                              head=dataclasses.replace(cfg.head, enabled=False))
    world = World(cfg, seed=0)
    try:
        world.person.logic = TrajectoryReplay(*_person_path())
        world.distractor.logic = TrajectoryReplay(*_distractor_path())
        world.person.step(0.0)
        world.distractor.step(0.0)
        cam = world.ceiling
        frames, t, person, distractor = [], [], [], []
        for _ in range(int(SECONDS * 10)):
            obs = world.tick(Command())
            g = world.ground_truth()
            frames.append(obs.ceiling_image)
            t.append(obs.ceiling_stamp)
            person.append(cam.floor_to_pixel(np.array([[g.person_x, g.person_y]]), 0.0)[0])
            distractor.append(cam.floor_to_pixel(np.array([[g.distractor_x, g.distractor_y]]), 0.0)[0])
        centre = cam.floor_to_pixel(np.zeros((1, 2)))[0]
        cal = CeilingCalibration(cam.config.model, float(cam.focal), (float(centre[0]), float(centre[1])),
                                 float(cam.config.height))
    finally:
        world.close()
    return {"frames": frames, "t": np.asarray(t), "person": np.asarray(person),
            "distractor": np.asarray(distractor), "calibration": cal}


def _track(meeting: dict, config: TrackerConfig) -> np.ndarray:
    """The person's best hypothesis per frame, shape (n, 2), [px]."""
    tracker = CeilingTracker(config, np.random.default_rng(0))
    out = []
    for f, t in zip(meeting["frames"], meeting["t"]):
        out.append(tracker.update(f, float(t)).person.best())
    return np.asarray(out)


def _longest_capture(meeting: dict, best: np.ndarray) -> float:
    """Longest run of frames with the track within 10 px of the distractor and 20 px from the person, [s]."""
    with np.errstate(invalid="ignore"):
        on = (np.linalg.norm(best - meeting["distractor"], axis=1) < 10.0) & (
            np.linalg.norm(best - meeting["person"], axis=1) > 20.0)
    longest = cur = 0
    for c in on:
        cur = cur + 1 if c else 0
        longest = max(longest, cur)
    return 0.1 * longest


def test_scene_really_merges_and_parts(meeting: dict) -> None:
    """The scene is the hard case: the two stand within 20 px (one blob) and end more than 60 px apart."""
    d = np.linalg.norm(meeting["person"] - meeting["distractor"], axis=1)
    t = meeting["t"]
    assert np.nanmax(d[(t > 4.0) & (t < 5.4)]) < 20.0
    assert d[-1] > 60.0


def test_person_track_is_not_captured_by_the_distractor(meeting: dict) -> None:
    """Through meeting, standing merged and passing, the track never sits on the distractor for more than 0.5 s."""
    best = _track(meeting, TrackerConfig(calibration=meeting["calibration"]))
    assert _longest_capture(meeting, best) <= 0.5


def test_person_track_ends_on_the_person(meeting: dict) -> None:
    """In the last 1.5 s, after they parted, the track is within 6 px of the person (floor pixels)."""
    best = _track(meeting, TrackerConfig(calibration=meeting["calibration"]))
    late = meeting["t"] >= SECONDS - 1.5
    assert np.linalg.norm(best[late] - meeting["person"][late], axis=1).max() < 6.0

"""Tests of nao_bt.perception.tracker on synthetic scenes (behaviours) and, when available, on World renders."""

from __future__ import annotations

from collections.abc import Callable

import cv2
import numpy as np
import pytest

import synthetic_ceiling as sc
from nao_bt.conventions import wrap_angle
from nao_bt.errors import ImageError
from nao_bt.perception.tracker import CeilingTracker, Hypotheses, TrackerConfig

DT = 0.1  # [s], the paper's 10 fps


@pytest.fixture(scope="module")
def bg() -> np.ndarray:
    return sc.background(seed=1)


Scene = Callable[[float], dict]


def _run(bg: np.ndarray, scene: Scene, duration: float, seed: int = 0) -> list[tuple[float, dict, object]]:
    """Render a synthetic scene at 10 Hz and track it; returns (t, truth, estimate) per frame."""
    tracker = CeilingTracker(TrackerConfig(), np.random.default_rng(seed), bg)
    out = []
    for k in range(int(round(duration / DT))):
        t = k * DT
        truth = scene(t)
        img = sc.render(bg, person=truth.get("person"), robot=truth.get("robot"),
                        distractor=truth.get("distractor"))
        out.append((t, truth, tracker.update(img, t)))
    return out


def _err(est: Hypotheses, xy: tuple) -> float:
    return float(np.linalg.norm(est.best() - np.asarray(xy[:2])))


def _walk(t: float) -> dict:
    """Person walking +x at 30 px/s; robot walking +x at 10 px/s (image angle 90 deg)."""
    return {"person": (40 + 30 * t, 120.0, 0.0), "robot": (100 + 10 * t, 60.0, np.pi / 2)}


def test_hypotheses_best_is_the_heaviest() -> None:
    """best() returns the position of the hypothesis with the largest weight, and None when empty."""
    h = Hypotheses(np.array([[1.0, 2.0], [3.0, 4.0]]), np.array([0.3, 0.7]), 0.5)
    np.testing.assert_array_equal(h.best(), [3.0, 4.0])
    assert Hypotheses(np.zeros((0, 2)), np.zeros(0), 0.0).best() is None


def test_tracks_both_agents_and_the_orientation(bg: np.ndarray) -> None:
    """On a walking scene the errors are under 2 px and the robot's image angle is 90 deg within 5 deg."""
    frames = _run(bg, _walk, 4.0)[5:]
    assert max(_err(e.person, tr["person"]) for _, tr, e in frames) < 2.0
    assert max(_err(e.robot, tr["robot"]) for _, tr, e in frames) < 2.0
    assert max(abs(np.degrees(wrap_angle(e.robot_orientation - np.pi / 2))) for _, _, e in frames) < 5.0


def test_weights_sum_to_one_and_at_most_five_hypotheses(bg: np.ndarray) -> None:
    """Every estimate has 1..5 hypotheses per agent whose weights sum to 1, confidence in [0, 1]."""
    for _, _, e in _run(bg, _walk, 2.0):
        for h in (e.person, e.robot):
            assert 1 <= len(h) <= 5
            assert abs(h.weights.sum() - 1.0) < 1e-9
            assert 0.0 <= h.confidence <= 1.0


def test_occlusion_lowers_confidence_and_spreads_then_recovers(bg: np.ndarray) -> None:
    """Through a 2 s occlusion the person's confidence falls and the cloud spreads; 1 s after, error < 4 px."""

    def scene(t: float) -> dict:
        s = _walk(t)
        if 3.0 <= t < 5.0:
            s["person"] = None
        return s

    frames = _run(bg, scene, 6.5)
    by_t = {round(t, 1): (tr, e) for t, tr, e in frames}
    seen, hidden = by_t[2.9][1].person, by_t[4.9][1].person
    assert hidden.confidence < 0.5 * seen.confidence
    assert len(hidden) > len(seen)
    truth = (40 + 30 * 6.0, 120.0)
    assert all(_err(by_t[round(t, 1)][1].person, (40 + 30 * t, 120.0)) < 4.0 for t in np.arange(6.0, 6.45, 0.1))
    assert _err(by_t[6.0][1].person, truth) < 4.0


def test_kidnapped_robot_is_reacquired_within_one_second(bg: np.ndarray) -> None:
    """After the robot is moved 200 px at t = 3 s the estimate is within 4 px and the heading right by t = 4 s."""

    def scene(t: float) -> dict:
        s = _walk(t)
        if t >= 3.0:
            s["robot"] = (260.0, 200.0 - 5 * (t - 3.0), np.pi)  # now walking -y (image angle 180 deg)
        return s

    frames = _run(bg, scene, 4.5)
    after = [(t, tr, e) for t, tr, e in frames if t >= 3.95]
    assert all(_err(e.robot, tr["robot"]) < 4.0 for _, tr, e in after)
    assert all(abs(np.degrees(wrap_angle(e.robot_orientation - np.pi))) < 10.0 for _, _, e in after)


def test_static_distractor_does_not_capture_the_person(bg: np.ndarray) -> None:
    """A second orange person standing on the path is passed; 1 s after the blobs separate the error is < 4 px."""

    def scene(t: float) -> dict:
        s = _walk(t)
        s["distractor"] = (200.0, 125.0, 0.0)
        return s

    frames = _run(bg, scene, 8.0)
    late = [(t, tr, e) for t, tr, e in frames if t >= 7.0]  # blobs separate at about t = 6.1 s
    assert all(_err(e.person, tr["person"]) < 4.0 for _, tr, e in late)


def test_crossing_distractor_does_not_capture_the_person(bg: np.ndarray) -> None:
    """A second orange person walking the other way through the person leaves the track on the person."""

    def scene(t: float) -> dict:
        s = _walk(t)
        s["distractor"] = (280.0 - 30 * t, 120.0 + (t - 4.0) * 8.0, 0.0)
        return s

    frames = _run(bg, scene, 6.5)
    late = [(t, tr, e) for t, tr, e in frames if t >= 5.0]
    assert all(_err(e.person, tr["person"]) < 4.0 for _, tr, e in late)


def test_predict_only_frames_keep_the_estimate_moving(bg: np.ndarray) -> None:
    """With image None the person's estimate moves on along its velocity."""
    tracker = CeilingTracker(TrackerConfig(), np.random.default_rng(0), bg)
    for k in range(30):
        e = tracker.update(sc.render(bg, person=_walk(k * DT)["person"]), k * DT)
    x0 = e.person.best()[0]
    e = tracker.update(None, 3.3)
    assert e.person.best()[0] - x0 > 5.0


def test_same_seed_same_estimates(bg: np.ndarray) -> None:
    """Two trackers with equally seeded generators give identical estimates."""
    a = _run(bg, _walk, 1.0, seed=4)
    b = _run(bg, _walk, 1.0, seed=4)
    for (_, _, ea), (_, _, eb) in zip(a, b):
        np.testing.assert_array_equal(ea.person.positions, eb.person.positions)


def test_never_seen_agent_has_no_hypotheses(bg: np.ndarray) -> None:
    """In an empty room both agents have no hypotheses, zero confidence and an unknown orientation."""
    tracker = CeilingTracker(TrackerConfig(), np.random.default_rng(0), bg)
    e = tracker.update(bg.copy(), 0.0)
    assert len(e.person) == 0 and len(e.robot) == 0 and e.person.confidence == 0.0
    assert np.isnan(e.robot_orientation)


def test_bad_frame_raises_image_error(bg: np.ndarray) -> None:
    """A grey frame is rejected with ImageError rather than crashing inside OpenCV."""
    tracker = CeilingTracker(TrackerConfig(), np.random.default_rng(0), bg)
    with pytest.raises(ImageError):
        tracker.update(np.zeros((240, 320), np.uint8), 0.0)


# ------------------------------------------------------------------------------------ rendered worlds
# The recording and scoring code is the benchmark's (benchmarks/bench_tracker.py), run here on a short
# sequence: 10 s, a staged 2 s occlusion of the person from t = 3 s, the robot kidnapped at t = 6 s.

def _bench():
    import importlib.util
    import sys
    from pathlib import Path

    if "bench_tracker" in sys.modules:
        return sys.modules["bench_tracker"]
    path = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_tracker.py"
    spec = importlib.util.spec_from_file_location("bench_tracker", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules["bench_tracker"] = mod  # dataclasses look their module up there
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module", params=["fisheye", "pinhole"])
def rendered(request: pytest.FixtureRequest) -> tuple:
    pytest.importorskip("pybullet")
    bench = _bench()
    rec = bench.record(request.param, seconds=10.0, seed=0, kidnap_every=6.0, occlude_every=6.0)
    seen = bench.score(rec, bench.track(rec, calibrated=False), calibrated=False)
    floor = bench.score(rec, bench.track(rec, calibrated=True), calibrated=True)
    return rec, seen, floor


def test_rendered_position_errors_within_bounds(rendered: tuple) -> None:
    """On rendered frames the position error while visible has median <= 4 px and p95 <= 10 px for both agents."""
    _, seen, _ = rendered
    assert seen["person_median"] <= 4.0 and seen["person_p95"] <= 10.0
    assert seen["robot_median"] <= 4.0 and seen["robot_p95"] <= 10.0


def test_rendered_floor_positions_within_bounds(rendered: tuple) -> None:
    """With the calibration, floor-point positions meet the same bounds against floor_to_pixel at z = 0."""
    _, _, floor = rendered
    assert floor["person_median"] <= 4.0 and floor["person_p95"] <= 10.0
    assert floor["robot_median"] <= 4.0 and floor["robot_p95"] <= 10.0


def test_rendered_orientation_error_within_bounds(rendered: tuple) -> None:
    """The robot's image-angle orientation has a median error of at most 10 deg."""
    _, seen, floor = rendered
    assert seen["orient_median"] <= 10.0 and floor["orient_median"] <= 10.0


def test_rendered_occlusion_is_survived(rendered: tuple) -> None:
    """Through a staged 2 s occlusion the person is within 10 px again at most 1 s after it ends."""
    rec, seen, _ = rendered
    assert rec.occlusions, "the recording should contain a staged occlusion"
    assert seen["occlusion_reacquire_max"] <= 1.0


def test_rendered_kidnapped_robot_is_reacquired(rendered: tuple) -> None:
    """After the robot is teleported, position (10 px) and heading (20 deg) are right again within 1 s."""
    rec, seen, floor = rendered
    assert rec.kidnaps, "the recording should contain a kidnapping"
    assert seen["kidnap_reacquire_max"] <= 1.0 and floor["kidnap_reacquire_max"] <= 1.0


def test_calibration_agrees_with_the_rendering_camera(rendered: tuple) -> None:
    """The tracker's calibration moves a point seen at 1.2 m to exactly where the camera shows its floor point."""
    rec, _, _ = rendered
    bench = _bench()
    world = bench._world(rec.model, seed=0)
    try:
        xy = np.array([[-2.0, -1.5], [0.3, 0.2], [1.8, 1.4]])
        seen = world.ceiling.floor_to_pixel(xy, 1.2)
        np.testing.assert_allclose(rec.calibration.to_floor(seen, 1.2), world.ceiling.floor_to_pixel(xy, 0.0),
                                   atol=1e-6)
    finally:
        world.close()


def _moved_person_run(bg: np.ndarray, config: TrackerConfig) -> list[tuple[float, object]]:
    """The person walks for 4 s, then stands 150 px away with a dark head (seen from the side): (t, estimate)."""
    tracker = CeilingTracker(config, np.random.default_rng(0), bg)
    out = []
    for k in range(80):
        t = k * DT
        if t < 4.0:
            img = sc.render(bg, person=(60 + 20 * t, 120.0, 0.0))
        else:
            img = sc.render(bg, person=(260.0, 60.0, 0.0))
            cv2.circle(img, (260, 60), 5, (40, 30, 30), -1)  # the head no longer looks as it did
        out.append((t, tracker.update(img, t)))
    return out


def test_without_the_lone_cue_a_person_who_looks_different_is_reacquired(bg: np.ndarray) -> None:
    """With solo_lone_cue off, the only person blob is taken again within 1 s though its look changed."""
    late = [e for t, e in _moved_person_run(bg, TrackerConfig(solo_lone_cue=False)) if t >= 5.0]
    assert all(_err(e.person, (260.0, 60.0)) < 4.0 and e.person.confidence > 0.5 for e in late)


def test_by_default_a_lone_blob_that_looks_unlike_the_person_is_not_taken(bg: np.ndarray) -> None:
    """By default (solo_lone_cue on) a lone blob whose look differs from the person's model is never the person."""
    late = [e for t, e in _moved_person_run(bg, TrackerConfig()) if t >= 7.0]
    assert all(e.person.confidence < 0.1 for e in late)

"""Tests of nao_bt.perception.tracker without a given background: learning the room, lighting changes, dropouts."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

import synthetic_ceiling as sc
from nao_bt.perception.background import BackgroundConfig
from nao_bt.perception.tracker import CeilingTracker, TrackerConfig

DT = 0.1  # [s], the paper's 10 fps
CHANGE = 3.0  # [s], when the light changes


@pytest.fixture(scope="module")
def bg() -> np.ndarray:
    """A room without agent colours (as the world loader requires): the table is grey-brown."""
    return sc.background(seed=5, table=(110, 100, 95))


def _walk(t: float) -> dict:
    """Person walking +x at 25 px/s on a wavy line through the image centre; robot walking +x at 10 px/s."""
    return {"person": (60 + 25 * t, 120 + 25 * np.sin(0.8 * t), 0.3), "robot": (90 + 10 * t, 60.0, np.pi / 2)}


def _run(bg: np.ndarray, duration: float, light: Callable[[float, np.ndarray], np.ndarray] | None = None,
         scene: Callable[[float], dict] = _walk, seed: int = 0) -> list[tuple[float, dict, object, float, float]]:
    """Track a synthetic scene from nothing (no background given).

    Returns:
        Per frame: t, truth, estimate, foreground share and the share of pixels away from the agents that
        differ from the background (waiting to be absorbed), both [1].
    """
    tracker = CeilingTracker(TrackerConfig(), np.random.default_rng(seed))
    out = []
    for k in range(int(round(duration / DT))):
        t = k * DT
        truth = scene(t)
        img = sc.render(bg, person=truth.get("person"), robot=truth.get("robot"))
        if light is not None:
            img = light(t, img)
        e = tracker.update(img, t)
        fg = float(tracker.last_detections.foreground.mean())
        out.append((t, truth, e, fg, tracker.background.waiting / fg_size(img)))
    return out


def fg_size(img: np.ndarray) -> int:
    return img.shape[0] * img.shape[1]


def _err(h, xy) -> float:
    b = h.best()
    return np.inf if b is None else float(np.linalg.norm(b - np.asarray(xy[:2])))


def _lamp_on(bg: np.ndarray) -> Callable[[float, np.ndarray], np.ndarray]:
    """A lamp (+60 % at its centre) switched on at CHANGE right where the person walks then."""
    gain = sc.lamp(bg.shape, _walk(CHANGE + 1.0)["person"][:2])
    return lambda t, img: sc.relight(img, gain) if t >= CHANGE else img


LIGHTS = {
    "30 % brighter": lambda t, img: sc.relight(img, 1.3) if t >= CHANGE else img,
    "30 % darker": lambda t, img: sc.relight(img, 0.7) if t >= CHANGE else img,
}


def test_both_agents_are_found_in_the_first_frame_without_a_background(bg: np.ndarray) -> None:
    """With no background given, from the first frame the person is within 3 px and the robot within 2 px."""
    frames = _run(bg, 1.0)
    assert all(_err(e.person, tr["person"]) < 3.0 for _, tr, e, _, _ in frames)
    assert all(_err(e.robot, tr["robot"]) < 2.0 for _, tr, e, _, _ in frames)


def test_the_room_behind_the_agents_is_learnt_once_they_moved(bg: np.ndarray) -> None:
    """After 3 s of walking the foreground is at most twice the agents' own area (no ghosts of the first frame)."""
    frames = _run(bg, 3.0)
    agents = (sc.render(bg, **{k: v for k, v in _walk(2.9).items()}) != bg).any(axis=2).mean()
    assert frames[0][3] == 1.0
    assert frames[-1][3] <= 2.0 * agents


@pytest.mark.parametrize("name", sorted(LIGHTS) + ["lamp on"])
def test_person_and_robot_tracks_survive_a_lighting_change(bg: np.ndarray, name: str) -> None:
    """Through a +30 % or -30 % brightness step or a lamp switched on, the person stays within 4 px, the robot 2 px."""
    light = _lamp_on(bg) if name == "lamp on" else LIGHTS[name]
    frames = [f for f in _run(bg, CHANGE + 3.0, light) if f[0] >= 1.0]
    assert max(_err(e.person, tr["person"]) for _, tr, e, _, _ in frames) < 4.0
    assert max(_err(e.robot, tr["robot"]) for _, tr, e, _, _ in frames) < 2.0


@pytest.mark.parametrize("name", sorted(LIGHTS))
def test_a_global_brightness_step_needs_no_relearning(bg: np.ndarray, name: str) -> None:
    """From the frame of a +30 % or -30 % step on, under 0.5 % of the image differs away from the agents."""
    frames = _run(bg, CHANGE + 1.0, LIGHTS[name])
    assert max(w for t, _, _, _, w in frames if t >= CHANGE) <= 0.005


def test_a_lamp_is_absorbed_within_a_second(bg: np.ndarray) -> None:
    """A lamp over 9 % of the image differs away from the agents at first; 1 s later less than a quarter of that."""
    frames = _run(bg, CHANGE + 1.5, _lamp_on(bg))
    peak = max(w for t, _, _, _, w in frames if t >= CHANGE)
    assert peak > 0.05
    assert max(w for t, _, _, _, w in frames if t >= CHANGE + 1.0) < 0.25 * peak


def test_a_two_second_dropout_is_survived(bg: np.ndarray) -> None:
    """After 2 s without frames (None), both agents are within 4 px again 0.3 s after frames return."""
    tracker = CeilingTracker(TrackerConfig(), np.random.default_rng(0))
    errs = []
    for k in range(60):
        t = k * DT
        truth = _walk(t)
        dropped = 2.0 <= t < 4.0
        e = tracker.update(None if dropped else sc.render(bg, **truth), t)
        if t >= 4.3:
            errs.append((_err(e.person, truth["person"]), _err(e.robot, truth["robot"])))
    assert max(p for p, _ in errs) < 4.0 and max(r for _, r in errs) < 4.0


def test_agent_coloured_furniture_seen_from_the_start_is_learnt() -> None:
    """A brown table (the shirt's hue) found as a person candidate in the first frame is learnt and dropped."""
    room = sc.background(seed=5)
    cfg = TrackerConfig(background=BackgroundConfig(absorb_colour_frames=30))
    tracker = CeilingTracker(cfg, np.random.default_rng(0))
    counts = []
    for k in range(40):
        t = k * DT
        truth = {"person": _walk(t)["person"], "robot": (150 + 10 * t, 60.0, np.pi / 2)}
        e = tracker.update(sc.render(room, **truth), t)
        counts.append(len(tracker.last_detections.person))
    assert counts[0] > 1 and counts[-1] == 1
    assert _err(e.person, truth["person"]) < 3.0

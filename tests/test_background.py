"""Tests of nao_bt.perception.background: a background learnt from frames that follows the light."""

from __future__ import annotations

import numpy as np
import pytest

import synthetic_ceiling as sc
from nao_bt.perception.background import BackgroundConfig, BackgroundModel

THRESHOLD = 25  # [0..255], the detector's difference threshold


@pytest.fixture(scope="module")
def room() -> np.ndarray:
    return sc.background(seed=2)


def _nobody(shape: tuple[int, ...]) -> np.ndarray:
    return np.zeros(shape[:2], bool)


def _learn(model: BackgroundModel, img: np.ndarray, keep_out: np.ndarray | None = None,
           colour: np.ndarray | None = None) -> np.ndarray:
    """One learning step of the model on a frame; returns the frame's foreground (bool)."""
    fg = model.foreground(img, THRESHOLD) > 0
    keep = _nobody(img.shape) if keep_out is None else keep_out
    model.learn(img, fg, keep, _nobody(img.shape) if colour is None else colour, blend=False)
    return fg


def test_unknown_pixels_are_foreground(room: np.ndarray) -> None:
    """A model that knows no pixel yet calls the whole frame foreground, even the frame it started from."""
    model = BackgroundModel(room, known=np.zeros(room.shape[:2], bool))
    assert (model.foreground(room, THRESHOLD) > 0).all()


def test_first_sight_fills_only_outside_the_keep_out(room: np.ndarray) -> None:
    """Learning fills unknown pixels outside the keep-out at once and leaves the keep-out unknown."""
    model = BackgroundModel(room, known=np.zeros(room.shape[:2], bool))
    keep = _nobody(room.shape)
    keep[100:140, 50:90] = True
    _learn(model, room, keep)
    fg = model.foreground(room, THRESHOLD) > 0
    assert fg[keep].all() and not fg[~keep].any()


@pytest.mark.parametrize("gain", [0.7, 1.3])
def test_gain_estimate_matches_a_global_brightness_change(room: np.ndarray, gain: float) -> None:
    """With both agents in view, the estimated per-channel gain of a 0.7 / 1.3 brighter frame is within 0.02."""
    img = sc.relight(sc.render(room, person=(150.0, 120.0, 0.3), robot=(80.0, 60.0, 1.0)), gain)
    np.testing.assert_allclose(BackgroundModel(room).estimate_gain(img), gain, atol=0.02)


@pytest.mark.parametrize("gain", [0.7, 1.3])
def test_following_the_light_removes_a_global_change_from_the_foreground(room: np.ndarray, gain: float) -> None:
    """After follow_light a frame 30 % darker or brighter (clipped) has under 1 % foreground pixels."""
    model = BackgroundModel(room)
    img = sc.relight(room, gain)
    assert (model.foreground(img, THRESHOLD) > 0).mean() > 0.5
    assert model.follow_light(img)
    assert (model.foreground(img, THRESHOLD) > 0).mean() < 0.01


def test_unchanged_light_leaves_the_background_alone(room: np.ndarray) -> None:
    """A frame with the agents in it but the same light does not rescale the background."""
    model = BackgroundModel(room)
    assert not model.follow_light(sc.render(room, person=(150.0, 120.0, 0.3), robot=(80.0, 60.0, 1.0)))
    assert not model.relit


def test_a_lamp_is_absorbed_after_absorb_frames(room: np.ndarray) -> None:
    """A lamp switched on stays foreground for absorb_frames - 1 frames and is background from the next."""
    cfg = BackgroundConfig()
    model = BackgroundModel(room, config=cfg)
    lit = sc.relight(room, sc.lamp(room.shape, (160.0, 120.0)))
    for _ in range(cfg.absorb_frames - 1):
        assert _learn(model, lit)[120, 160]
    _learn(model, lit)
    assert (model.foreground(lit, THRESHOLD) > 0).mean() < 0.001


def test_a_lamp_near_an_agent_is_not_absorbed_where_the_agent_is(room: np.ndarray) -> None:
    """Pixels inside the keep-out never join the background, however long they differ."""
    model = BackgroundModel(room)
    lit = sc.relight(room, sc.lamp(room.shape, (160.0, 120.0)))
    keep = _nobody(room.shape)
    keep[110:130, 150:170] = True
    for _ in range(3 * model.config.absorb_frames):
        fg = model.foreground(lit, THRESHOLD) > 0
        model.learn(lit, fg, keep, _nobody(room.shape), blend=True)
    fg = model.foreground(lit, THRESHOLD) > 0
    assert fg[120, 160] and not fg[~keep].any()


def test_agent_colours_are_absorbed_only_after_the_longer_wait(room: np.ndarray) -> None:
    """An agent-coloured change is still foreground after absorb_frames and gone after absorb_colour_frames."""
    cfg = BackgroundConfig(absorb_frames=3, absorb_colour_frames=12)
    model = BackgroundModel(room, config=cfg)
    img = room.copy()
    img[20:30, 150:170] = (240, 110, 10)  # an orange cushion put down
    colour = _nobody(room.shape)
    colour[18:32, 148:172] = True
    for _ in range(cfg.absorb_frames + 1):
        _learn(model, img, colour=colour)
    assert (model.foreground(img, THRESHOLD) > 0)[25, 160]
    for _ in range(cfg.absorb_colour_frames):
        _learn(model, img, colour=colour)
    assert not (model.foreground(img, THRESHOLD) > 0)[25, 160]


def test_a_change_over_most_of_the_image_is_relearnt_at_once(room: np.ndarray) -> None:
    """A change that is not a gain (light from one side) over most of the image is learnt from one frame."""
    model = BackgroundModel(room)
    side = np.linspace(0.5, 1.6, room.shape[1], dtype=np.float32)[None, :, None]
    img = sc.relight(room, side)
    _learn(model, img)
    assert model.relearned == 1
    assert (model.foreground(img, THRESHOLD) > 0).mean() < 0.001


def test_absorbed_light_is_kept_in_the_illumination_but_a_moved_object_is_not(room: np.ndarray) -> None:
    """After a lamp and a new green box are absorbed, illumination is the lamp's gain there and 1 on the box."""
    model = BackgroundModel(room)
    gain = sc.lamp(room.shape, (160.0, 120.0), peak=0.4)
    img = sc.relight(room, gain)
    img[20:40, 250:280] = (20, 200, 20)
    for _ in range(model.config.absorb_frames):
        _learn(model, img)
    np.testing.assert_allclose(model.illumination[120, 160], gain[120, 160, 0], atol=0.05)
    np.testing.assert_allclose(model.illumination[30, 265], 1.0)


def test_nothing_outside_the_simulator_uses_the_empty_room_render() -> None:
    """No module of nao_bt outside nao_bt/sim calls World.render_empty_ceiling (the background is learnt)."""
    from pathlib import Path

    root = Path(__file__).resolve().parents[1] / "nao_bt"
    users = [p.relative_to(root).as_posix() for p in root.rglob("*.py")
             if p.relative_to(root).parts[0] != "sim" and "render_empty_ceiling" in p.read_text(encoding="utf-8")]
    assert users == []


@pytest.mark.parametrize("threshold", [1, 25, 200])
def test_foreground_is_a_channel_difference_of_at_least_the_threshold(room: np.ndarray, threshold: int) -> None:
    """A pixel is foreground exactly when some channel differs from the background by the threshold or more."""
    rng = np.random.default_rng(5)
    frame = rng.integers(0, 256, room.shape, dtype=np.uint8)
    model = BackgroundModel(room)
    diff = np.abs(frame.astype(int) - room.astype(int)).max(axis=2)
    assert np.array_equal(model.foreground(frame, threshold) > 0, diff >= threshold)


def test_foreground_of_a_frame_is_not_changed_by_the_next_frame(room: np.ndarray) -> None:
    """The mask returned for one frame stays as it was after the foreground of another frame is taken."""
    model = BackgroundModel(room)
    other = np.clip(room.astype(int) + 60, 0, 255).astype(np.uint8)
    first = model.foreground(room, THRESHOLD).copy()
    kept = model.foreground(room, THRESHOLD)
    model.foreground(other, THRESHOLD)
    assert np.array_equal(kept, first)


def test_blending_moves_the_background_towards_the_frame_by_the_rate(room: np.ndarray) -> None:
    """One blend at rate a moves a background value b towards the frame's f to (1 - a) b + a f, to the nearest level."""
    model = BackgroundModel(room, rate=0.5)
    frame = np.full(room.shape, 200, np.uint8)
    nobody = _nobody(room.shape)
    model.learn(frame, nobody, nobody, nobody, blend=True)
    expected = np.rint(0.5 * room.astype(float) + 0.5 * 200.0)
    got = model.foreground(np.clip(expected, 0, 255).astype(np.uint8), 1)
    assert not got.any()

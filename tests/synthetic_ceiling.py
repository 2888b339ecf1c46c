"""Synthetic ceiling-camera scenes drawn with OpenCV (4x supersampled) for perception tests without the simulator."""

from __future__ import annotations

import cv2
import numpy as np

SS = 4  # supersampling factor


def _pt(xy: np.ndarray | tuple[float, float]) -> tuple[int, int]:
    """Pixel-centre coordinates (x, y) [px] to the supersampled integer grid."""
    return int(round((xy[0] + 0.5) * SS - 0.5)), int(round((xy[1] + 0.5) * SS - 0.5))


def background(seed: int = 0, w: int = 320, h: int = 240, orange_furniture: bool = False,
               table: tuple[int, int, int] = (140, 90, 50)) -> np.ndarray:
    """An empty room: floor, three pieces of furniture, a lighting gradient and sensor noise.

    Args:
        seed: noise seed.
        w, h: image size, [px].
        orange_furniture: add an orange-ish cushion (a colour the detector must reject by the background).
        table: RGB colour of the top-left table (the default brown has the shirt's hue and saturation).

    Returns:
        The image, shape (h, w, 3), uint8 RGB.
    """
    rng = np.random.default_rng(seed)
    img = np.zeros((h * SS, w * SS, 3), np.uint8)
    img[:] = (150, 140, 120)
    cv2.rectangle(img, _pt((40, 30)), _pt((110, 80)), table, -1)
    cv2.rectangle(img, _pt((200, 150)), _pt((300, 190)), (90, 90, 100), -1)
    cv2.rectangle(img, _pt((220, 20)), _pt((260, 100)), (60, 70, 120), -1)
    if orange_furniture:
        cv2.rectangle(img, _pt((120, 180)), _pt((150, 200)), (240, 110, 10), -1)
    small = cv2.resize(img, (w, h), interpolation=cv2.INTER_AREA).astype(np.float32)
    shade = np.linspace(0.8, 1.1, w)[None, :, None] * np.linspace(0.9, 1.05, h)[:, None, None]
    return np.clip(small * shade + rng.normal(0, 2, small.shape), 0, 255).astype(np.uint8)


def render(
    bg: np.ndarray,
    person: tuple[float, float, float] | None = None,
    robot: tuple[float, float, float] | None = None,
    distractor: tuple[float, float, float] | None = None,
    light: float = 1.0,
) -> np.ndarray:
    """Draw agents over a background.

    Args:
        bg: the empty room, shape (h, w, 3), uint8 RGB.
        person: (x, y [px], body axis angle [rad]) of the person seen from above (orange shoulders, skin head).
        robot: (x, y [px], image angle [rad]) of the robot: grey body with a 7 x 5 px head marker, magenta
            front half and cyan back half.
        distractor: a second person, like ``person``.
        light: brightness factor of the agents (shading), [1].

    Returns:
        The frame, shape (h, w, 3), uint8 RGB.
    """
    h, w = bg.shape[:2]
    layer = np.zeros((h * SS, w * SS, 3), np.uint8)
    alpha = np.zeros((h * SS, w * SS), np.uint8)
    shirt = (int(230 * light), int(104 * light), 0)
    skin = (int(220 * light), int(180 * light), int(150 * light))
    for agent in (person, distractor):
        if agent is None:
            continue
        x, y, axis = agent
        for im, col in ((layer, shirt), (alpha, 255)):
            cv2.ellipse(im, _pt((x, y)), (12 * SS, 7 * SS), float(np.degrees(axis)), 0, 360, col, -1)
        for im, col in ((layer, skin), (alpha, 255)):
            cv2.circle(im, _pt((x, y)), 5 * SS, col, -1)
    if robot is not None:
        x, y, a = robot
        f = np.array([np.sin(a), np.cos(a)])  # image direction of the robot's front
        r = np.array([f[1], -f[0]])
        body = (int(200 * light), int(200 * light), int(205 * light))
        for im, col in ((layer, body), (alpha, 255)):
            cv2.ellipse(im, _pt((x, y)), (8 * SS, 6 * SS), float(np.degrees(np.arctan2(f[1], f[0]))), 0, 360, col, -1)
        for sign, rgb in ((1.0, (255, 0, 255)), (-1.0, (0, 255, 255))):
            cen = np.array([x, y]) + sign * 1.75 * f
            corners = [cen + 1.75 * f * u + 2.5 * r * v for u, v in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
            poly = np.array([_pt(c) for c in corners], np.int32)
            cv2.fillConvexPoly(layer, poly, tuple(int(v * light) for v in rgb))
            cv2.fillConvexPoly(alpha, poly, 255)
    lay = cv2.resize(layer, (w, h), interpolation=cv2.INTER_AREA).astype(np.float32)
    al = cv2.resize(alpha, (w, h), interpolation=cv2.INTER_AREA).astype(np.float32)[..., None] / 255.0
    return np.clip(bg.astype(np.float32) * (1.0 - al) + lay, 0, 255).astype(np.uint8)


def relight(img: np.ndarray, gain: float | np.ndarray) -> np.ndarray:
    """The frame under another light: scaled by a gain (a number, or per pixel of shape (h, w, 1)) and clipped."""
    return np.clip(img.astype(np.float32) * gain, 0, 255).astype(np.uint8)


def lamp(shape: tuple[int, ...], centre: tuple[float, float], sigma: float = 40.0, peak: float = 0.6) -> np.ndarray:
    """A lamp's radial gain 1 + peak exp(-r^2 / 2 sigma^2), shape (h, w, 1) (centre and sigma in [px])."""
    yy, xx = np.mgrid[: shape[0], : shape[1]]
    r2 = (xx - centre[0]) ** 2 + (yy - centre[1]) ** 2
    return (1.0 + peak * np.exp(-r2 / (2.0 * sigma**2)))[..., None].astype(np.float32)

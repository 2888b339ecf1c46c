"""Colour blobs against a background of the room: candidate detections of the person and the robot's head marker."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from nao_bt.conventions import image_angle
from nao_bt.errors import ImageError
from nao_bt.perception.background import BackgroundModel, check_image

__all__ = ["BackgroundModel", "Blobs", "Detections", "DetectorConfig", "HueBand", "Markers", "check_image", "detect"]


@dataclass(frozen=True)
class HueBand:
    """A colour class as a band in OpenCV's HSV space (hue 0..179, saturation and value 0..255).

    Attributes:
        hue_lo: lowest hue of the band, [OpenCV hue units, 2 deg each].
        hue_hi: highest hue of the band, [OpenCV hue units].
        sat_min: saturation under which a pixel is not this colour, [0..255].
        sat_full: saturation from which a pixel counts fully (soft weight 1), [0..255].
        val_min: value (brightness) under which a pixel is not this colour, [0..255].
    """

    hue_lo: int  # [OpenCV hue, 2 deg]
    hue_hi: int  # [OpenCV hue, 2 deg]
    sat_min: int = 110  # [0..255]
    sat_full: int = 200  # [0..255]
    val_min: int = 40  # [0..255]


@dataclass(frozen=True)
class DetectorConfig:
    """What the detector looks for: colours of the person's shirt and the two marker halves, sizes, background cue.

    Orange RGB (1, 0.45, 0) has OpenCV hue 13, magenta (1, 0, 1) 150, cyan (0, 1, 1) 90; shading by the
    renderer's lighting changes value and a little saturation, not hue.

    Attributes:
        orange: colour band of the person's shirt.
        magenta: colour band of the front half of the robot's head marker.
        cyan: colour band of the back half of the robot's head marker.
        diff_threshold: smallest per-channel difference to the background that counts as foreground, [0..255].
        person_area: smallest and largest plausible shirt blob, [px^2].
        marker_half_area: smallest and largest plausible area of one marker half, [px^2].
        marker_pair_distance: largest distance between a magenta and a cyan centroid of one marker, [px].
        max_blobs: at most this many blobs per colour are reported (largest first), [1].
    """

    orange: HueBand = field(default_factory=lambda: HueBand(5, 22))
    magenta: HueBand = field(default_factory=lambda: HueBand(138, 162))
    cyan: HueBand = field(default_factory=lambda: HueBand(80, 100))
    diff_threshold: int = 25  # [0..255]
    person_area: tuple[float, float] = (25.0, 6000.0)  # [px^2]
    marker_half_area: tuple[float, float] = (1.5, 400.0)  # [px^2]
    marker_pair_distance: float = 14.0  # [px]
    max_blobs: int = 8  # [1]


@dataclass(frozen=True)
class Blobs:
    """Connected regions of one colour class, largest first.

    Attributes:
        centroids: subpixel centroids weighted by colour membership, shape (n, 2), [px] (x right, y down).
        areas: summed soft membership of each blob (about its pixel count), shape (n,), [px^2].
        scores: how much each blob looks like the colour and size expected, shape (n,), in [0, 1].
        truncated: whether each blob touches the image border or the unlit fish-eye corners (so part of
            the agent may be outside the view and the centroid biased inwards), shape (n,), bool.
    """

    centroids: np.ndarray
    areas: np.ndarray
    scores: np.ndarray
    truncated: np.ndarray

    def __len__(self) -> int:
        return int(self.centroids.shape[0])

    def __repr__(self) -> str:
        return f"Blobs(n={len(self)}, areas={np.round(self.areas, 1).tolist()})"


@dataclass(frozen=True)
class Markers:
    """Robot head-marker candidates built from magenta/cyan blobs (pairs, or one half alone).

    Attributes:
        centres: marker centres (midpoint of the two halves, or the lone half's centroid), shape (n, 2), [px].
        orientations: image angle from the cyan to the magenta centroid, shape (n,), [rad]; nan for a lone half.
        separations: distance between the two half centroids, shape (n,), [px]; 0 for a lone half.
        scores: plausibility of each candidate, shape (n,), in [0, 1] (pairs score higher than lone halves).
        fronts: magenta centroids, shape (n, 2), [px]; nan where the candidate has no magenta half.
        backs: cyan centroids, shape (n, 2), [px]; nan where the candidate has no cyan half.
        areas: summed area of the candidate's halves, shape (n,), [px^2].
    """

    centres: np.ndarray
    orientations: np.ndarray
    separations: np.ndarray
    scores: np.ndarray
    fronts: np.ndarray
    backs: np.ndarray
    areas: np.ndarray

    def __len__(self) -> int:
        return int(self.centres.shape[0])

    def __repr__(self) -> str:
        return f"Markers(n={len(self)}, scores={np.round(self.scores, 2).tolist()})"


@dataclass(frozen=True)
class Detections:
    """Everything found in one ceiling image.

    Attributes:
        person: orange (shirt) blobs.
        magenta: magenta blobs (front of the robot's marker).
        cyan: cyan blobs (back of the robot's marker).
        markers: robot-marker candidates assembled from the two colours.
        foreground: boolean mask of pixels that differ from the background, shape (h, w).
        agent_colour: boolean mask of pixels with any agent colour, shape (h, w) (kept out of background
            learning): over the whole frame when asked for, else only inside the foreground's bounding box.
        window: a box (x, y, w, h) [px] that holds every True pixel of ``foreground`` (detect gives the
            foreground's bounding box, cv2.boundingRect); w = h = 0: no foreground.
    """

    person: Blobs
    magenta: Blobs
    cyan: Blobs
    markers: Markers
    foreground: np.ndarray
    agent_colour: np.ndarray
    window: tuple[int, int, int, int] = (0, 0, 0, 0)


def _empty_blobs() -> Blobs:
    return Blobs(np.zeros((0, 2)), np.zeros(0), np.zeros(0), np.zeros(0, bool))


def _empty_markers() -> Markers:
    z2, z1 = np.zeros((0, 2)), np.zeros(0)
    return Markers(z2, z1, z1, z1, z2, z2, z1)


def _colour_mask(hsv: np.ndarray, band: HueBand) -> np.ndarray:
    """Pixels in a colour band, shape (h, w), uint8 (255 inside)."""
    return cv2.inRange(hsv, (band.hue_lo, band.sat_min, band.val_min), (band.hue_hi, 255, 255))


@functools.lru_cache(maxsize=16)
def _membership(sat_min: int, sat_full: int) -> np.ndarray:
    """Soft colour membership of each saturation 0..255 (see _blobs), shape (256,), float64, read-only."""
    span = float(max(sat_full - sat_min, 1))
    w = np.minimum((np.arange(256).astype(np.float64) - sat_min + 1.0) / span, 1.0)
    w.flags.writeable = False
    return w


def _blobs(mask: np.ndarray, sat: np.ndarray, band: HueBand, area_range: tuple[float, float],
           max_blobs: int, edge: np.ndarray, offset: tuple[int, int] = (0, 0)) -> Blobs:
    """Connected components of a colour mask with centroids weighted by soft colour membership.

    A pixel's membership rises linearly with saturation from the band's ``sat_min`` to ``sat_full``, so pixels
    only partly covered by the agent (blended with the floor at a blob's rim) count partly. The arrays may be
    a window of the frame whose top-left corner is at ``offset`` (x, y) [px].
    """
    x0, y0, w, h = cv2.boundingRect(mask)
    if w == 0 or h == 0:
        return _empty_blobs()
    win = (slice(y0, y0 + h), slice(x0, x0 + w))
    mask = mask[win]
    n, labels = cv2.connectedComponents(mask, connectivity=8)
    pts = cv2.findNonZero(mask).reshape(-1, 2)
    on = mask != 0  # the same pixels, in the same (row-major) order as pts
    lab = labels[on]
    w = _membership(band.sat_min, band.sat_full)[sat[win][on]]
    mass = np.bincount(lab, weights=w, minlength=n)[1:]
    cx = np.bincount(lab, weights=w * pts[:, 0], minlength=n)[1:]
    cy = np.bincount(lab, weights=w * pts[:, 1], minlength=n)[1:]
    count = np.bincount(lab, minlength=n)[1:]
    at_edge = np.bincount(lab, weights=edge[win][on], minlength=n)[1:] > 0
    # The few blobs in scalars (numpy's per-call cost exceeds the arithmetic).
    ml, xl, yl, cl = mass.tolist(), cx.tolist(), cy.tolist(), count.tolist()
    lo, hi = area_range
    top = hi * 1.5
    kept = [k for k, m in enumerate(ml) if m >= lo and m <= top]
    if not kept:
        return _empty_blobs()
    if len(kept) > 1 or max_blobs < 1:
        order = np.argsort(-np.array([ml[k] for k in kept]))[:max_blobs].tolist()
        kept = [kept[o] for o in order]
    ox, oy = x0 + offset[0], y0 + offset[1]
    cent = np.array([(xl[k] / ml[k] + ox, yl[k] / ml[k] + oy) for k in kept]).reshape(-1, 2)
    # Score: purity (membership per pixel) times a penalty for blobs above the largest plausible area.
    scores = [min(max(ml[k] / max(cl[k], 1.0) * (1.0 if ml[k] <= hi else hi / ml[k]), 0.0), 1.0) for k in kept]
    return Blobs(cent, np.array([ml[k] for k in kept]), np.array(scores), at_edge[kept])


def _markers(magenta: Blobs, cyan: Blobs, max_pair: float) -> Markers:
    """Pair each magenta blob with its nearest cyan blob; unpaired halves become weak candidates."""
    nm, nc = len(magenta), len(cyan)
    if nm == 0 and nc == 0:
        return _empty_markers()
    nan = float("nan")
    mc, cc = magenta.centroids.tolist(), cyan.centroids.tolist()
    m_area, c_area = magenta.areas.tolist(), cyan.areas.tolist()
    m_score, c_score = magenta.scores.tolist(), cyan.scores.tolist()
    # One row per candidate: centre x, y; front x, y; back x, y; separation; score; area.
    rows: list[tuple[float, ...]] = []
    used_c = [False] * nc
    used_m = [False] * nm
    if nm and nc:
        diff = magenta.centroids[:, None, :] - cyan.centroids[None, :, :]
        d = np.sqrt((diff * diff).sum(axis=2))  # = np.linalg.norm(diff, axis=2)
        dl = d.ravel().tolist()
        # Greedy: closest pairs first.
        for flat in (np.argsort(d, axis=None).tolist() if len(dl) > 1 else (0,)):
            i, j = divmod(flat, nc)
            if dl[flat] > max_pair:
                break
            if used_m[i] or used_c[j]:
                continue
            used_m[i] = used_c[j] = True
            (mx, my), (cx, cy) = mc[i], cc[j]
            ma, ca = m_area[i], c_area[j]
            balance = min(ma, ca) / max(ma, ca)
            score = min(max(0.5 + 0.5 * balance, 0.0), 1.0) * math.sqrt(m_score[i] * c_score[j])
            # Area-weighted midpoint would drift when one half is partly hidden; the plain midpoint does not.
            rows.append((0.5 * (mx + cx), 0.5 * (my + cy), mx, my, cx, cy, dl[flat], score, ma + ca))
    for i in range(nm):
        if not used_m[i]:
            rows.append((mc[i][0], mc[i][1], mc[i][0], mc[i][1], nan, nan, 0.0, 0.4 * m_score[i], m_area[i]))
    for j in range(nc):
        if not used_c[j]:
            rows.append((cc[j][0], cc[j][1], nan, nan, cc[j][0], cc[j][1], 0.0, 0.4 * c_score[j], c_area[j]))
    a = np.array(rows)
    if a.shape[0] > 1:
        a = a[np.argsort(-a[:, 7], kind="stable")]
    angles = image_angle(a[:, 2] - a[:, 4], a[:, 3] - a[:, 5])  # nan for a lone half (no front or no back)
    return Markers(a[:, 0:2], angles, a[:, 6], a[:, 7], a[:, 2:4], a[:, 4:6], a[:, 8])


def detect(image: np.ndarray, background: BackgroundModel, config: DetectorConfig,
           colour_mask: bool = False) -> Detections:
    """Find shirt blobs and head-marker candidates in one ceiling image.

    A pixel belongs to a colour class when its HSV value falls in the class's band and it differs from the
    background by at least ``config.diff_threshold`` in some channel.

    Args:
        image: ceiling-camera frame, shape (h, w, 3), uint8 RGB, same shape as the background.
        background: the model of the room without the agents.
        config: colours and sizes to look for.
        colour_mask: return the mask of agent-coloured pixels over the whole frame, not only inside the
            foreground's bounding box (for background learning; costs about 0.5 ms).

    Returns:
        The detections of this frame.

    Raises:
        ImageError: when the image is not RGB uint8 or its shape differs from the background's.
    """
    check_image(image)
    if image.shape != background.shape:
        raise ImageError(f"image: expected shape {background.shape} like the background, got {image.shape}")
    fg = background.foreground(image, config.diff_threshold)
    bands = (config.orange, config.magenta, config.cyan)
    any_colour = None
    hsv_full = None
    if colour_mask:
        hsv_full = cv2.cvtColor(image, cv2.COLOR_RGB2HSV)
        m = [_colour_mask(hsv_full, band) for band in bands]
        any_colour = cv2.bitwise_or(cv2.bitwise_or(m[0], m[1]), m[2]) > 0
    # Colour work only inside the foreground's bounding box.
    x, y, w, h = cv2.boundingRect(fg)
    if w == 0 or h == 0:
        if any_colour is None:
            any_colour = np.zeros(fg.shape, bool)
        return Detections(_empty_blobs(), _empty_blobs(), _empty_blobs(), _empty_markers(), fg > 0, any_colour,
                          (x, y, w, h))
    win = (slice(y, y + h), slice(x, x + w))
    hsv = cv2.cvtColor(image[win], cv2.COLOR_RGB2HSV) if hsv_full is None else hsv_full[win]
    sat = hsv[..., 1]
    fg_win = fg[win]
    col = [_colour_mask(hsv, band) for band in bands]
    if any_colour is None:
        any_colour = np.zeros(fg.shape, bool)
        any_colour[win] = cv2.bitwise_or(cv2.bitwise_or(col[0], col[1]), col[2]) > 0
    both = [cv2.bitwise_and(c, fg_win) for c in col]
    e = background.edge[win]
    o = (x, y)
    person = _blobs(both[0], sat, config.orange, config.person_area, config.max_blobs, e, o)
    magenta = _blobs(both[1], sat, config.magenta, config.marker_half_area, config.max_blobs, e, o)
    cyan = _blobs(both[2], sat, config.cyan, config.marker_half_area, config.max_blobs, e, o)
    markers = _markers(magenta, cyan, config.marker_pair_distance)
    return Detections(person, magenta, cyan, markers, fg > 0, any_colour, (x, y, w, h))

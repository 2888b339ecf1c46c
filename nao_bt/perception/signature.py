"""Colour signatures of person blobs in ceiling images: what a person looks like around the shirt, to tell two apart."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from nao_bt.perception.detect import Detections


@dataclass(frozen=True)
class SignatureConfig:
    """How a person blob's colour signature is taken and how the tracked person's model learns.

    The shirt colour is what every candidate shares, so the signature leaves it out and keeps what else
    the ceiling sees of the person: the head (skin or hair, right in the middle of the shirt from above),
    the forearms and, off-axis, the trousers.

    Attributes:
        bins: histogram bins per RGB channel, [1] (bins^3 cells).
        radius_factor: the signature's disc has this many times the radius of a disc of the blob's area, [1].
        radius_min: smallest disc radius, [px].
        min_pixels: a signature needs at least this many non-shirt foreground pixels, else it is unknown, [px].
        learn_rate: blending of a new signature into the model once the running mean's weight 1/n falls below it, [1].
        ready_after: the model is used once it has learned from this many unambiguous frames, [frames].
        isolation: a blob counts as unambiguous when no other shirt blob is nearer than this many disc radii
            (both discs' radii added), [1].
        min_model_distance: the signatures are used only while the person's and the others' models are at
            least this far apart (Bhattacharyya): two people who look alike are told apart by motion alone, [1].
        saturated: under a changed light pixels with a channel at or above this are left out: clipped, their
            colour cannot be relit, [0..255].
        light_ring: under a changed light, the light at a blob is measured in a ring this wide around its
            disc (median of frame / reference per channel), [px].
        light_min_pixels: fewer usable ring pixels than this: the light at the blob is taken as the reference, [px].
    """

    bins: int = 4  # [1]
    radius_factor: float = 1.6  # [1]
    radius_min: float = 6.0  # [px]
    min_pixels: int = 12  # [px]
    learn_rate: float = 0.03  # [1]
    ready_after: int = 10  # [frames]
    isolation: float = 1.2  # [1]
    min_model_distance: float = 0.35  # [1]
    saturated: int = 250  # [0..255]
    light_ring: float = 6.0  # [px]
    light_min_pixels: int = 12  # [px]


@dataclass(frozen=True)
class ReferenceLight:
    """The room without the agents and the light it was seen in, for comparing a frame taken under another light.

    Attributes:
        image: the room without the agents (the background), shape (h, w, 3), float32, [0..255].
        illumination: the light ``image`` was seen in relative to the reference light (when the signatures
            started), per pixel and channel, shape (h, w, 3), [1]; None: the reference light everywhere.
        known: pixels of ``image`` that show the room, shape (h, w), bool.
        threshold: smallest channel difference to the relit room that counts as the person, [0..255].
    """

    image: np.ndarray
    illumination: np.ndarray | None
    known: np.ndarray
    threshold: int


def bhattacharyya(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Bhattacharyya distance sqrt(1 - sum sqrt(p q)) between normalized histograms.

    Args:
        p: histograms, shape (..., k), each summing to 1.
        q: a histogram, shape (k,), summing to 1.

    Returns:
        Distances in [0, 1], shape (...,) (0: identical, 1: no overlap).
    """
    bc = np.sqrt(np.maximum(p, 0.0) * np.maximum(q, 0.0)).sum(axis=-1)
    return np.sqrt(np.minimum(np.maximum(1.0 - bc, 0.0), 1.0))  # = np.clip(1 - bc, 0, 1), NaN kept


def blob_signatures(image: np.ndarray, det: Detections, config: SignatureConfig,
                    light: ReferenceLight | None = None, room: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Colour histograms of the non-shirt foreground around each person blob.

    Each blob's pixels are the foreground pixels within its disc that are nearer to its centroid than to any
    other person blob's (so a neighbour does not leak in) and are not of an agent colour (shirt, marker).
    Under a changed light (``light`` given) the light at each blob is measured in a ring around its disc
    relative to the reference; the disc's pixels are foreground when they differ from the reference room
    under that light, and are divided by it (unclipped ones only), so a person looks the same under a lamp
    or a brighter light.

    Args:
        image: the ceiling frame, shape (h, w, 3), uint8 RGB.
        det: its detections (person blobs and foreground mask).
        config: signature parameters.
        light: the room and its light; None: the room is known everywhere and the light has not changed
            (use det.foreground).
        room: without ``light``, the pixels known to show the room, shape (h, w), bool: foreground pixels outside
            it are left out (not known to be the person); None: every pixel.

    Returns:
        histograms, shape (n, bins^3), each summing to 1 (zeros when unknown); and whether each is known
        (enough pixels), shape (n,), bool.
    """
    blobs = det.person
    n, k = len(blobs), config.bins**3
    hists = np.zeros((n, k))
    known = np.zeros(n, bool)
    if n == 0:
        return hists, known
    h, w = image.shape[:2]
    radii = np.maximum(config.radius_factor * np.sqrt(blobs.areas / np.pi), config.radius_min)
    step = 256 // config.bins
    for i in range(n):
        cx, cy = blobs.centroids[i]
        r = radii[i]
        reach = r if light is None else r + config.light_ring
        x0, x1 = max(int(cx - reach), 0), min(int(cx + reach) + 1, w)
        y0, y1 = max(int(cy - reach), 0), min(int(cy + reach) + 1, h)
        if x1 <= x0 or y1 <= y0:
            continue
        yy, xx = np.arange(y0, y1)[:, None], np.arange(x0, x1)[None, :]
        d2 = (xx - cx) ** 2 + (yy - cy) ** 2
        nearer = None  # None: no other blob (every pixel is nearer to this one)
        for j in range(n):
            if j != i:
                ox, oy = blobs.centroids[j]
                closer = d2 < (xx - ox) ** 2 + (yy - oy) ** 2
                nearer = closer if nearer is None else nearer & closer
        win = image[y0:y1, x0:x1]
        hsv = cv2.cvtColor(win, cv2.COLOR_RGB2HSV)
        # Agent colours (saturated orange, magenta, cyan) are left out: shared by every candidate, or the robot.
        agent = cv2.inRange(hsv, (0, 110, 40), (24, 255, 255)) | cv2.inRange(hsv, (78, 110, 40), (102, 255, 255)) \
            | cv2.inRange(hsv, (136, 110, 40), (180, 255, 255))
        mask = (d2 <= r * r) & (agent == 0)
        if nearer is not None:
            mask &= nearer
        if light is None:
            mask &= det.foreground[y0:y1, x0:x1]
            if room is not None:
                mask &= room[y0:y1, x0:x1]
            px = win[mask]
        else:
            ref = light.image[y0:y1, x0:x1]
            if light.illumination is not None:
                ref = ref / light.illumination[y0:y1, x0:x1]
            seen = light.known[y0:y1, x0:x1] & (ref.min(axis=2) >= 1.0)  # the room, relit
            ring = (d2 > r * r) & (agent == 0) & seen & (win.max(axis=2) < config.saturated)
            if nearer is not None:
                ring &= nearer
            gain = np.ones(3, np.float32)
            if int(ring.sum()) >= config.light_min_pixels:
                gain = np.median(win[ring] / ref[ring], axis=0).astype(np.float32)
            differs = (np.abs(win - ref * gain) >= light.threshold).any(axis=2)
            mask &= seen & differs & (win.max(axis=2) < config.saturated)
            px = np.clip(win[mask] / np.maximum(gain, 1e-3), 0.0, 255.0)
        if px.shape[0] < config.min_pixels:
            continue
        # Cell (q0 * bins + q1) * bins + q2 of the channels' bins q, as one integer product.
        idx = (px // step).astype(np.int64) @ np.array([config.bins * config.bins, config.bins, 1])
        hist = np.bincount(idx, minlength=k).astype(np.float64)
        hists[i] = hist / hist.sum()
        known[i] = True
    return hists, known


class SignatureModel:
    """The tracked person's colour signature, learned while the person is unambiguous.

    Attributes:
        config: signature parameters.
        histogram: the model, shape (bins^3,), summing to 1 once anything was learned.
        samples: how many signatures it learned from.
    """

    def __init__(self, config: SignatureConfig) -> None:
        """Args: config: signature parameters."""
        self.config = config
        self.histogram = np.zeros(config.bins**3)
        self.samples = 0

    def __repr__(self) -> str:
        return f"SignatureModel(samples={self.samples}, ready={self.ready})"

    @property
    def ready(self) -> bool:
        """Whether the model has seen enough unambiguous frames to be used."""
        return self.samples >= self.config.ready_after

    def distances(self, hists: np.ndarray, known: np.ndarray) -> np.ndarray:
        """Bhattacharyya distance of each signature to the model, shape (n,); nan when unknown or not ready."""
        out = np.full(hists.shape[0], np.nan)
        if self.ready and hists.shape[0]:
            out[known] = bhattacharyya(hists[known], self.histogram)
        return out

    def learn(self, hist: np.ndarray) -> None:
        """Blend one signature in: a running mean while 1/samples exceeds learn_rate, then an exponential average.

        Args:
            hist: a signature, shape (bins^3,), summing to 1.
        """
        self.samples += 1
        a = max(1.0 / self.samples, self.config.learn_rate)
        self.histogram = (1.0 - a) * self.histogram + a * hist

    def reset(self) -> None:
        """Forget the model."""
        self.histogram[:] = 0.0
        self.samples = 0


def isolated(det: Detections, config: SignatureConfig) -> np.ndarray:
    """Whether each person blob is far from every other one (its signature is then unambiguous), shape (n,)."""
    blobs = det.person
    n = len(blobs)
    if n <= 1:
        return np.ones(n, bool)
    radii = np.maximum(config.radius_factor * np.sqrt(blobs.areas / np.pi), config.radius_min)
    d = np.linalg.norm(blobs.centroids[:, None, :] - blobs.centroids[None, :, :], axis=2)
    need = config.isolation * (radii[:, None] + radii[None, :])
    np.fill_diagonal(d, np.inf)
    return (d > need).all(axis=1)

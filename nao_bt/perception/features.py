"""Head-camera appearance features (SIFT or ORB), query images, and OpenCV matching against the appearance memory."""

from __future__ import annotations

import hashlib
import os
import stat
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from nao_bt.errors import ConfigError, ImageError
from nao_bt.image_header import image_size
from nao_bt.limits import IMAGE_FILE_BYTES, QUERY_DECODE_PIXELS, QUERY_MAX_SIDE
from nao_bt.model.appearance import AppearanceMemory
from nao_bt.model.descriptors import FeatureSet
from nao_bt.model.matching import match_scores
from nao_bt.quiet import quiet_stderr

#: Descriptor length of each kind: SIFT 128 floats, ORB 32 bytes (256 bits).
DESCRIPTOR_DIM: dict[str, int] = {"sift": 128, "orb": 32}


@dataclass(frozen=True)
class FeatureConfig:
    """Keypoint extraction and matching (Sections 4.1.2 and 5; SURF is not in OpenCV 5, SIFT stands in).

    Attributes:
        kind: "sift" (default, float descriptors, L2) or "orb" (binary, Hamming; about 6x faster).
        n_features: strongest keypoints kept per image (the memory keeps 64 per set), [1].
        ratio: Lowe's ratio test, nearest < ratio * second nearest, [1].
        sift_contrast_threshold: SIFT's contrast threshold (OpenCV default 0.04; lower finds more on renders), [1].
        orb_fast_threshold: ORB's FAST threshold, [grey levels].
        min_features: a query with fewer keypoints is "featureless" (no match), [1].
        geometric_verification: re-check the best candidate sets with a RANSAC homography.
        verify_top: how many best-scoring neurons are re-checked geometrically, [1].
        ransac_threshold: RANSAC reprojection threshold, [px].
        min_inliers: a verified set needs at least this many inliers to count, [1].
    """

    kind: str = "sift"
    n_features: int = 64  # [1]
    ratio: float = 0.75  # [1] Lowe (2004)
    sift_contrast_threshold: float = 0.03  # [1]
    orb_fast_threshold: int = 12  # [grey levels]
    min_features: int = 5  # [1]
    geometric_verification: bool = False
    verify_top: int = 10  # [1]
    ransac_threshold: float = 5.0  # [px]
    min_inliers: int = 6  # [1]

    def __post_init__(self) -> None:
        if self.kind not in DESCRIPTOR_DIM:
            raise ConfigError(f"features.kind: expected one of {sorted(DESCRIPTOR_DIM)}, got {self.kind!r}")
        for name, ok, want in (
            ("n_features", self.n_features >= 2, ">= 2"),
            ("ratio", 0.0 < self.ratio <= 1.0, "in (0, 1]"),
            ("min_features", self.min_features >= 2, ">= 2"),
            ("verify_top", self.verify_top >= 1, ">= 1"),
            ("ransac_threshold", self.ransac_threshold > 0, "> 0"),
            ("min_inliers", self.min_inliers >= 4, ">= 4 (a homography needs 4 points)"),
        ):
            if not ok:
                raise ConfigError(f"features.{name}: expected {want}, got {getattr(self, name)!r}")


class FeatureExtractor:
    """Keypoints and descriptors of camera images, strongest first.

    Attributes:
        config: what to extract.
    """

    def __init__(self, config: FeatureConfig | None = None) -> None:
        """Create the OpenCV detector.

        Args:
            config: extraction parameters (defaults: SIFT, 64 keypoints).
        """
        self.config = config if config is not None else FeatureConfig()
        c = self.config
        if c.kind == "sift":
            self._detector = cv2.SIFT_create(nfeatures=c.n_features, contrastThreshold=c.sift_contrast_threshold)
        else:
            self._detector = cv2.ORB_create(nfeatures=c.n_features, fastThreshold=c.orb_fast_threshold,
                                            edgeThreshold=15, patchSize=15)

    def __repr__(self) -> str:
        return f"FeatureExtractor(kind={self.config.kind!r}, n_features={self.config.n_features})"

    def extract(self, image: np.ndarray) -> FeatureSet:
        """Keypoints of one image, strongest response first, at most ``n_features``.

        Args:
            image: RGB image, shape (h, w, 3), uint8, or grayscale (h, w), uint8.

        Returns:
            The feature set (zero keypoints for a featureless image).

        Raises:
            ImageError: when the array is not a non-empty uint8 grey or RGB image.
        """
        grey = _to_grey(image)
        kps, desc = self._detector.detectAndCompute(grey, None)
        kind = self.config.kind
        if desc is None or len(kps) == 0:
            return FeatureSet.empty(kind, DESCRIPTOR_DIM[kind])
        order = np.argsort([-k.response for k in kps], kind="stable")[: self.config.n_features]
        pts = np.array([kps[i].pt for i in order], np.float32).reshape(-1, 2)
        d = desc[order].astype(np.float32 if kind == "sift" else np.uint8)
        return FeatureSet(pts, d, kind)


def _to_grey(image: np.ndarray) -> np.ndarray:
    if not isinstance(image, np.ndarray) or image.dtype != np.uint8:
        raise ImageError(f"image: expected a uint8 array, got {getattr(image, 'dtype', type(image).__name__)}")
    if image.ndim == 2:
        grey = image
    elif image.ndim == 3 and image.shape[2] == 3:
        grey = cv2.cvtColor(image, cv2.COLOR_RGB2GRAY)
    else:
        raise ImageError(f"image: expected shape (h, w) or (h, w, 3), got {image.shape}")
    if grey.size == 0:
        raise ImageError(f"image: empty, shape {image.shape}")
    return np.ascontiguousarray(grey)


def load_query_image(path: str | os.PathLike[str]) -> np.ndarray:
    """Read a user's PNG or JPEG as an RGB image, downscaled to at most QUERY_MAX_SIDE pixels on its longer side.

    The file size (IMAGE_FILE_BYTES) and the pixel count its header declares (QUERY_DECODE_PIXELS) are
    checked before decoding; a photo larger than QUERY_MAX_SIDE (e.g. 4000 x 3000) is shrunk with area
    averaging, aspect ratio kept, so feature extraction stays fast and small. Grey images are expanded
    to RGB, an alpha channel is composited over white, 16-bit images are scaled to 8 bits.

    Args:
        path: the image file.

    Returns:
        RGB image, shape (h, w, 3), uint8, max(h, w) <= QUERY_MAX_SIDE.

    Raises:
        ImageError: the file is missing, a directory, empty, too large, not a PNG or JPEG, not
            decodable, or has no pixels.
    """
    p = Path(path)
    try:
        st = p.stat()
    except FileNotFoundError:
        raise ImageError(f"{p}: query image not found") from None
    except (OSError, ValueError) as exc:
        raise ImageError(f"{str(p)[:200]}: cannot read the query image ({exc.__class__.__name__})") from None
    if not stat.S_ISREG(st.st_mode):
        raise ImageError(f"{p}: expected an image file, got a directory or special file")
    if st.st_size > IMAGE_FILE_BYTES:
        raise ImageError(f"{p}: image file of {st.st_size} bytes, at most {IMAGE_FILE_BYTES} accepted")
    try:
        with p.open("rb") as f:
            data = f.read(IMAGE_FILE_BYTES + 1)
    except OSError as exc:
        raise ImageError(f"{p}: cannot read the query image ({exc.strerror or exc})") from None
    if not data:
        raise ImageError(f"{p}: empty file, expected a PNG or JPEG image")
    if len(data) > IMAGE_FILE_BYTES:
        raise ImageError(f"{p}: image file larger than {IMAGE_FILE_BYTES} bytes")
    head = image_size(data)
    if head is None:
        raise ImageError(f"{p}: not a readable image, expected a PNG or JPEG file")
    _, w, h = head
    if w < 1 or h < 1:
        raise ImageError(f"{p}: image has no pixels, header says {w} x {h}")
    if w * h > QUERY_DECODE_PIXELS:
        raise ImageError(f"{p}: image of {w} x {h} pixels, at most {QUERY_DECODE_PIXELS} pixels accepted")
    try:
        with quiet_stderr():  # libpng and libjpeg write warnings straight to fd 2
            img = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_UNCHANGED)
    except cv2.error:
        img = None
    if img is None:
        raise ImageError(f"{p}: not a readable image, expected a PNG or JPEG file")
    if img.size == 0 or img.shape[0] == 0 or img.shape[1] == 0:
        raise ImageError(f"{p}: image has no pixels, shape {img.shape}")
    if img.dtype == np.uint16:
        img = (img >> 8).astype(np.uint8)
    elif img.dtype != np.uint8:
        raise ImageError(f"{p}: unsupported pixel type {img.dtype}, expected 8- or 16-bit")
    longest = max(img.shape[0], img.shape[1])
    if longest > QUERY_MAX_SIDE:
        scale = QUERY_MAX_SIDE / longest
        size = (max(1, round(img.shape[1] * scale)), max(1, round(img.shape[0] * scale)))
        img = cv2.resize(img, size, interpolation=cv2.INTER_AREA)
    if img.ndim == 2:
        return cv2.cvtColor(img, cv2.COLOR_GRAY2RGB)
    if img.shape[2] == 4:
        a = img[:, :, 3:4].astype(np.float32) / 255.0
        bgr = img[:, :, :3].astype(np.float32) * a + 255.0 * (1.0 - a)
        img = np.clip(np.rint(bgr), 0, 255).astype(np.uint8)
    elif img.shape[2] != 3:
        raise ImageError(f"{p}: expected 1, 3 or 4 channels, got {img.shape[2]}")
    return cv2.cvtColor(img, cv2.COLOR_BGR2RGB)


# --------------------------------------------------------------------------------------------- matchers
def _norm(binary: bool) -> int:
    return cv2.NORM_HAMMING if binary else cv2.NORM_L2


def _ratio_good(knn: tuple, ratio: float) -> list:
    """The first neighbour of every pair that passes the ratio test."""
    return [m[0] for m in knn if len(m) == 2 and m[0].distance < ratio * m[1].distance]


class OpenCVSetMatcher:
    """The model's SetMatcher implemented with cv2.BFMatcher.knnMatch(k=2) per stored set (exact).

    Counts the query descriptors whose nearest stored descriptor within a set is closer than
    ``ratio`` times the second nearest. Exact but one OpenCV call per set: use it to check other
    matchers and for small memories; ``FlannSetMatcher`` is the fast one.
    """

    def __call__(self, query: np.ndarray, sets: np.ndarray, lengths: np.ndarray, ratio: float,
                 norms: np.ndarray | None = None) -> np.ndarray:
        """Args: query (q, d); sets (S, K, d) padded; lengths (S,); ratio; norms ignored.
        Returns: counts, shape (S,), int64."""
        counts = np.zeros(sets.shape[0], np.int64)
        if query.shape[0] == 0:
            return counts
        bf = cv2.BFMatcher(_norm(query.dtype == np.uint8))
        for s in range(sets.shape[0]):
            n = int(lengths[s])
            if n < 2:
                continue
            counts[s] = len(_ratio_good(bf.knnMatch(query, sets[s, :n], k=2), ratio))
        return counts

    def __repr__(self) -> str:
        return "OpenCVSetMatcher()"


class FlannSetMatcher:
    """Approximate SetMatcher: one FLANN index over every stored descriptor, rebuilt when the memory changes.

    For each query descriptor the ``k`` nearest stored descriptors over all sets are found (KD-trees for
    SIFT, LSH for ORB). Within each set, the two nearest among those give Lowe's test; a set with only one
    of them is tested against the k-th distance, a lower bound of its true second nearest (so a match that
    passes is a true pass). The index is cached under a fingerprint of the stored arrays (shape, lengths and
    a hash of every set's first and last rows).

    Attributes:
        k: neighbours retrieved per query descriptor, [1].
        checks: FLANN leaf checks (accuracy against speed), [1].
        trees: KD-trees of the SIFT index, [1].
        builds: how often the index was (re)built.
    """

    def __init__(self, k: int = 32, checks: int = 64, trees: int = 4) -> None:
        self.k = int(k)
        self.checks = int(checks)
        self.trees = int(trees)
        self.builds = 0
        self._key: bytes | None = None
        self._index: cv2.flann.Index | None = None
        self._owner = np.zeros(0, np.int64)

    def __repr__(self) -> str:
        return f"FlannSetMatcher(k={self.k}, checks={self.checks}, builds={self.builds})"

    def _fingerprint(self, sets: np.ndarray, lengths: np.ndarray) -> bytes:
        h = hashlib.blake2b(digest_size=16)
        h.update(repr((sets.shape, sets.dtype.str)).encode())
        h.update(np.ascontiguousarray(lengths, np.int64).tobytes())
        if sets.shape[0]:
            last = np.maximum(np.asarray(lengths, np.int64) - 1, 0)
            h.update(np.ascontiguousarray(sets[:, 0]).tobytes())
            h.update(np.ascontiguousarray(sets[np.arange(sets.shape[0]), last]).tobytes())
        return h.digest()

    def _build(self, sets: np.ndarray, lengths: np.ndarray) -> None:
        valid = np.arange(sets.shape[1])[None, :] < np.asarray(lengths)[:, None]
        flat = np.ascontiguousarray(sets[valid])
        self._owner = np.nonzero(valid)[0].astype(np.int64)
        if sets.dtype == np.uint8:
            params = dict(algorithm=6, table_number=8, key_size=16, multi_probe_level=1)  # LSH
        else:
            params = dict(algorithm=1, trees=self.trees)  # randomized KD-trees
        self._index = cv2.flann_Index(flat, params)
        self.builds += 1

    def __call__(self, query: np.ndarray, sets: np.ndarray, lengths: np.ndarray, ratio: float,
                 norms: np.ndarray | None = None) -> np.ndarray:
        """Args: query (q, d); sets (S, K, d) padded; lengths (S,); ratio; norms ignored.
        Returns: counts, shape (S,), int64."""
        n_sets = sets.shape[0]
        counts = np.zeros(n_sets, np.int64)
        if query.shape[0] == 0 or n_sets == 0 or int(np.sum(lengths)) < 2:
            return counts
        key = self._fingerprint(sets, lengths)
        if key != self._key or self._index is None:
            self._build(sets, lengths)
            self._key = key
        binary = query.dtype == np.uint8
        k = int(min(self.k, self._owner.size))
        idx, dist = self._index.knnSearch(np.ascontiguousarray(query), k, params=dict(checks=self.checks))
        idx = np.asarray(idx, np.int64).reshape(query.shape[0], k)
        dist = np.asarray(dist, np.float64).reshape(query.shape[0], k)
        ok = idx >= 0
        dist = np.where(ok, dist if binary else np.sqrt(np.maximum(dist, 0.0)), np.inf)  # L2 comes squared
        owner = np.where(ok, self._owner[np.maximum(idx, 0)], -1)
        q_idx = np.repeat(np.arange(query.shape[0]), k)
        s_idx, d = owner.ravel(), dist.ravel()
        keep = s_idx >= 0
        q_idx, s_idx, d = q_idx[keep], s_idx[keep], d[keep]
        kth = np.max(np.where(ok, dist, -np.inf), axis=1)  # lower bound of any unseen distance
        order = np.lexsort((d, s_idx, q_idx))
        q_idx, s_idx, d = q_idx[order], s_idx[order], d[order]
        first = np.r_[True, (q_idx[1:] != q_idx[:-1]) | (s_idx[1:] != s_idx[:-1])]
        pos = np.flatnonzero(first)
        has_second = np.r_[pos[1:] > pos[:-1] + 1, pos[-1] < q_idx.size - 1] if pos.size else np.zeros(0, bool)
        d1 = d[pos]
        d2 = np.where(has_second, d[np.minimum(pos + 1, d.size - 1)], kth[q_idx[pos]])
        passed = d1 < ratio * d2
        np.add.at(counts, s_idx[pos][passed], 1)
        return counts


# ------------------------------------------------------------------------------------------ Eq. 28 helper
@dataclass(frozen=True)
class AppearanceMatch:
    """Result of matching a query image against the appearance memory (Eq. 28).

    Attributes:
        scores: goodness of match m_i of every neuron, shape (n_neurons,), in [0, 1].
        n_query_features: keypoints found in the query, [1].
        no_match: True when nothing matched (featureless query, empty memory, or all scores 0).
        reason: why there is no match ("" when there is one).
    """

    scores: np.ndarray
    n_query_features: int
    no_match: bool
    reason: str = ""

    def best(self) -> int:
        """Index of the best-matching neuron, or -1 for no match."""
        return -1 if self.no_match else int(np.argmax(self.scores))

    def __repr__(self) -> str:
        if self.no_match:
            return f"AppearanceMatch(no match: {self.reason}, query features={self.n_query_features})"
        return (f"AppearanceMatch(best={self.best()}, score={self.scores.max():.3f}, "
                f"query features={self.n_query_features})")


def _verify(query: FeatureSet, stored: FeatureSet, config: FeatureConfig) -> int:
    """Inliers of a RANSAC homography between ratio-test matches of a query and one stored set (0 if none)."""
    if len(stored) < 2 or len(query) < 2:
        return 0
    bf = cv2.BFMatcher(_norm(query.metric == "hamming"))
    good = _ratio_good(bf.knnMatch(query.descriptors, stored.descriptors, k=2), config.ratio)
    if len(good) < config.min_inliers:
        return 0
    src = query.keypoints[[m.queryIdx for m in good]].reshape(-1, 1, 2)
    dst = stored.keypoints[[m.trainIdx for m in good]].reshape(-1, 1, 2)
    _, mask = cv2.findHomography(src, dst, cv2.RANSAC, config.ransac_threshold)
    inliers = 0 if mask is None else int(mask.sum())
    return inliers if inliers >= config.min_inliers else 0


def score_memory(
    memory: AppearanceMemory,
    query: FeatureSet,
    n_neurons: int,
    config: FeatureConfig | None = None,
    matcher: object | None = None,
) -> AppearanceMatch:
    """Goodness of match of a query's features with every neuron's appearance memory (Eq. 28).

    Stage 1 counts ratio-test matches of the query against every stored set
    (``nao_bt.model.matching.match_scores`` with the given matcher; a neuron scores its best set divided
    by the query's keypoints). With ``geometric_verification`` the ``verify_top`` best neurons are
    re-scored by RANSAC-homography inliers of their best set (divided by the query's keypoints), and the
    others get 0.

    Args:
        memory: the appearance memory of the map.
        query: features of the target's image.
        n_neurons: number of neurons of the spatial memory.
        config: matching parameters (ratio, verification).
        matcher: a SetMatcher (default: the model's numpy matcher; ``FlannSetMatcher()`` is faster on big maps).

    Returns:
        The match; ``no_match`` with a reason when the query is featureless or nothing matched.
    """
    cfg = config if config is not None else FeatureConfig()
    n = int(n_neurons)
    zeros = np.zeros(max(n, 0))
    if len(query) < cfg.min_features:
        return AppearanceMatch(zeros, len(query), True,
                               f"featureless query: {len(query)} keypoints, expected at least {cfg.min_features}")
    if memory.n_sets == 0:
        return AppearanceMatch(zeros, len(query), True, "the appearance memory is empty")
    scores = match_scores(memory, query, n, ratio=cfg.ratio, matcher=matcher)
    if cfg.geometric_verification and scores.max() > 0:
        top = np.argsort(-scores, kind="stable")[: cfg.verify_top]
        top = top[scores[top] > 0]
        verified = np.zeros_like(scores)
        for i in top:
            verified[i] = max((_verify(query, s, cfg) for s in memory.sets_of(int(i))), default=0) / len(query)
        scores = verified
    if scores.size == 0 or scores.max() <= 0:
        return AppearanceMatch(np.zeros_like(scores), len(query), True, "no stored feature matched the query")
    return AppearanceMatch(scores, len(query), False)

"""Keypoint feature sets and the descriptor matching primitives under Eq. 28 (Lowe's ratio test)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np


#: Descriptor dtype of the kinds we know; other kinds may use float32 (L2) or uint8 (Hamming).
KIND_DTYPES: dict[str, np.dtype] = {
    "sift": np.dtype(np.float32),
    "surf": np.dtype(np.float32),
    "orb": np.dtype(np.uint8),
}
_DTYPES = (np.dtype(np.float32), np.dtype(np.uint8))


@dataclass(frozen=True)
class FeatureSet:
    """Keypoints and descriptors of one camera image.

    Float32 descriptors (SIFT/SURF-like) are compared by Euclidean distance, uint8 descriptors
    (ORB-like, packed bits) by Hamming distance. The arrays are copied and made read-only.

    Attributes:
        keypoints: keypoint positions in the image, shape (n, 2), float32, [px].
        descriptors: one descriptor per keypoint, shape (n, d), float32 or uint8.
        kind: the descriptor's name ("sift", "orb", ...), [str].
    """

    keypoints: np.ndarray
    descriptors: np.ndarray
    kind: str = "sift"

    def __post_init__(self) -> None:
        if not isinstance(self.kind, str) or not self.kind:
            raise ValueError(f"FeatureSet.kind: expected a non-empty string, got {self.kind!r}")
        desc = np.asarray(self.descriptors)
        if desc.ndim != 2 or desc.shape[1] == 0:
            raise ValueError(f"FeatureSet.descriptors: expected shape (n, d) with d > 0, got {desc.shape}")
        want = KIND_DTYPES.get(self.kind)
        if desc.dtype not in _DTYPES or (want is not None and desc.dtype != want):
            expected = want if want is not None else "float32 or uint8"
            raise ValueError(
                f"FeatureSet.descriptors: expected dtype {expected} for kind {self.kind!r}, got {desc.dtype}"
            )
        if desc.dtype == np.float32 and not np.all(np.isfinite(desc)):
            raise ValueError("FeatureSet.descriptors: expected finite values, got NaN or inf")
        kp = np.asarray(self.keypoints)
        if kp.shape != (desc.shape[0], 2):
            raise ValueError(
                f"FeatureSet.keypoints: expected shape ({desc.shape[0]}, 2) to match the descriptors, "
                f"got {kp.shape}"
            )
        if kp.dtype != np.float32:
            if not np.issubdtype(kp.dtype, np.number):
                raise ValueError(f"FeatureSet.keypoints: expected float32 pixels, got {kp.dtype}")
            kp = kp.astype(np.float32)
        if not np.all(np.isfinite(kp)):
            raise ValueError("FeatureSet.keypoints: expected finite values, got NaN or inf")
        kp = np.array(kp, dtype=np.float32, order="C")
        desc = np.array(desc, order="C")
        kp.flags.writeable = False
        desc.flags.writeable = False
        object.__setattr__(self, "keypoints", kp)
        object.__setattr__(self, "descriptors", desc)

    @classmethod
    def empty(cls, kind: str = "sift", dim: int = 128, dtype: np.dtype | type | None = None) -> FeatureSet:
        """A set without keypoints (a featureless image).

        Args:
            kind: descriptor name; its dtype comes from ``KIND_DTYPES`` unless ``dtype`` is given.
            dim: descriptor length d (bytes for binary descriptors).
            dtype: descriptor dtype for kinds not in ``KIND_DTYPES``.

        Returns:
            A FeatureSet with zero keypoints.
        """
        dt = np.dtype(dtype) if dtype is not None else KIND_DTYPES.get(kind)
        if dt is None:
            raise ValueError(f"FeatureSet.empty: unknown kind {kind!r}; pass dtype float32 or uint8")
        return cls(np.zeros((0, 2), np.float32), np.zeros((0, int(dim)), dt), kind)

    def __len__(self) -> int:
        return int(self.descriptors.shape[0])

    @property
    def dim(self) -> int:
        """Descriptor length d."""
        return int(self.descriptors.shape[1])

    @property
    def metric(self) -> str:
        """"l2" for float descriptors, "hamming" for binary ones."""
        return "hamming" if self.descriptors.dtype == np.uint8 else "l2"

    def __repr__(self) -> str:
        return f"FeatureSet(kind={self.kind!r}, n={len(self)}, dim={self.dim}, metric={self.metric})"


# ----------------------------------------------------------------------------- matching


class SetMatcher(Protocol):
    """Counts, for each stored set, the query descriptors that pass Lowe's ratio test against it.

    A plug-in (e.g. OpenCV's BFMatcher.knnMatch(k=2) per set) must return the same counts.
    """

    def __call__(
        self, query: np.ndarray, sets: np.ndarray, lengths: np.ndarray, ratio: float
    ) -> np.ndarray:
        """Args: query (q, d); sets (S, K, d) padded, same dtype; lengths (S,) valid rows of each
        set (>= 2); ratio in (0, 1]. Returns: counts, shape (S,), int64, in [0, q]."""
        ...


def _unpack(bits: np.ndarray) -> np.ndarray:
    return np.unpackbits(bits, axis=-1).astype(np.float32)


#: Squared L2 distances at most this fraction of the query descriptor's squared norm are taken as 0, [1].
#: The float32 expansion ||a||^2 - 2 a.b + ||b||^2 leaves a rounding error of about 1e-6 of the norms that
#: depends on where a row sits in the matrix product; without the snap, two stored copies of one
#: descriptor need not tie, and whether a view seen at two places matches either depends on the BLAS build.
ROUNDING_TOLERANCE: float = 1e-5


def descriptor_norms(sets: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """Squared norms (float descriptors) or popcounts (binary) of stored rows, inf for padding.

    Args:
        sets: stored sets, shape (S, K, d), float32 or uint8.
        lengths: valid rows of each set, shape (S,).

    Returns:
        Shape (S, K), float32.
    """
    if sets.dtype == np.uint8:
        norms = np.unpackbits(sets, axis=-1).sum(axis=-1, dtype=np.float32)
    else:
        norms = np.einsum("skd,skd->sk", sets, sets, dtype=np.float32)
    valid = np.arange(sets.shape[1])[None, :] < np.asarray(lengths)[:, None]
    return np.where(valid, norms, np.float32(np.inf)).astype(np.float32)


def numpy_matcher(
    query: np.ndarray,
    sets: np.ndarray,
    lengths: np.ndarray,
    ratio: float,
    norms: np.ndarray | None = None,
    chunk: int = 8192,
) -> np.ndarray:
    """The default SetMatcher: brute force with one matrix product per chunk of stored descriptors.

    Squared L2 distances are ||a||^2 - 2 a.b + ||b||^2 (float32 matmul); Hamming distances of
    packed bits are popcount(a) + popcount(b) - 2 a.b on unpacked 0/1 bits. Padding rows get an
    infinite distance. The best and second-best distance of every query descriptor within every
    set are kept in one pass over the set's rows (ties count: a descriptor stored twice is
    ambiguous and fails the test).

    Args:
        query: query descriptors, shape (q, d), float32 or uint8.
        sets: stored sets, shape (S, K, d), same dtype, rows past ``lengths`` are padding.
        lengths: valid rows of each set, shape (S,), each >= 2.
        ratio: Lowe's ratio.
        norms: ``descriptor_norms(sets, lengths)`` if already known (the memory keeps them).
        chunk: stored descriptors per matrix product (memory bound), [1].

    Returns:
        counts, shape (S,), int64.
    """
    n_sets = sets.shape[0]
    if query.shape[0] == 0 or n_sets == 0 or int(np.max(lengths)) < 2:
        return np.zeros(n_sets, np.int64)  # no set can have a second nearest neighbour
    b1, b2 = set_best_two(query, sets, lengths, norms, chunk)
    thresh = np.float32(ratio if query.dtype == np.uint8 else ratio * ratio)  # Hamming, or squared L2
    return np.count_nonzero(b1 < thresh * b2, axis=1).astype(np.int64)


def set_best_two(
    query: np.ndarray,
    sets: np.ndarray,
    lengths: np.ndarray,
    norms: np.ndarray | None = None,
    chunk: int = 8192,
) -> tuple[np.ndarray, np.ndarray]:
    """Nearest and second-nearest distance of every query descriptor within every stored set.

    Distances are squared L2 for float descriptors and Hamming distances for packed bits
    (the kernel of ``numpy_matcher``). A set with one row has an infinite second distance.

    Args:
        query: query descriptors, shape (q, d), float32 or uint8.
        sets: stored sets, shape (S, K, d), same dtype, rows past ``lengths`` are padding.
        lengths: valid rows of each set, shape (S,).
        norms: ``descriptor_norms(sets, lengths)`` if already known.
        chunk: stored descriptors per matrix product (memory bound), [1].

    Returns:
        (b1, b2), each shape (S, q), float32, [squared px-free descriptor units or bits].
    """
    n_sets, k_max, dim = sets.shape
    nq = query.shape[0]
    b1_all = np.full((n_sets, nq), np.inf, np.float32)
    b2_all = np.full((n_sets, nq), np.inf, np.float32)
    if nq == 0 or n_sets == 0:
        return b1_all, b2_all
    if query.dtype != sets.dtype or query.shape[1] != dim:
        raise ValueError(
            f"query: expected {sets.dtype} descriptors of length {dim} like the stored sets, "
            f"got {query.dtype} of length {query.shape[1]}"
        )
    lengths = np.asarray(lengths)
    k_used = int(lengths.max())
    if k_used < k_max:  # rows past every set's length are padding only
        sets = sets[:, :k_used]
        norms = None if norms is None else norms[:, :k_used]
        k_max = k_used
    if k_max < 1:
        return b1_all, b2_all
    binary = query.dtype == np.uint8
    q = _unpack(query) if binary else np.ascontiguousarray(query, np.float32)
    qn = q.sum(axis=1) if binary else np.einsum("ij,ij->i", q, q)
    q_t = np.ascontiguousarray((-2.0 * q).T, np.float32)  # (d', q): s @ q_t = -2 a.b
    bn = descriptor_norms(sets, lengths) if norms is None else norms
    step = max(1, chunk // k_max)
    buf = np.empty((step * k_max, nq), np.float32)
    tmp = np.empty((step, nq), np.float32)
    for a in range(0, n_sets, step):
        b = min(n_sets, a + step)
        w = b - a
        block = sets[a:b].reshape(-1, dim)
        s = _unpack(block) if binary else block
        dist = buf[: w * k_max]
        np.matmul(s, q_t, out=dist)
        dist += bn[a:b].reshape(-1, 1)
        d3 = dist.reshape(w, k_max, nq)
        b1, b2, t = b1_all[a:b], b2_all[a:b], tmp[:w]
        if k_max == 1:
            b1[...] = d3[:, 0, :]
        else:
            np.minimum(d3[:, 0, :], d3[:, 1, :], out=b1)
            np.maximum(d3[:, 0, :], d3[:, 1, :], out=b2)
        for k in range(2, k_max):
            x = d3[:, k, :]
            np.maximum(b1, x, out=t)
            np.minimum(b2, t, out=b2)
            np.minimum(b1, x, out=b1)
        b1 += qn[None, :]
        np.maximum(b1, 0.0, out=b1)
        b2 += qn[None, :]
        if not binary:  # rounding noise of the float32 expansion: copies of one descriptor tie exactly
            tol = np.float32(ROUNDING_TOLERANCE) * qn[None, :]
            b1[b1 <= tol] = 0.0
            b2[b2 <= tol] = 0.0
    return b1_all, b2_all


def keypoint_matches(query: FeatureSet, view: FeatureSet, ratio: float = 0.75) -> tuple[np.ndarray, np.ndarray]:
    """Which keypoints of a view show the query: Lowe's ratio test of every query descriptor in one image.

    A query descriptor matches the view's nearest descriptor when that is closer than ``ratio``
    times the second nearest (squared L2 against ratio^2 for float descriptors, Hamming for
    packed bits; ties fail). Used to find an object in the current head image (where it is
    seen, not only which neuron saw it).

    Args:
        query: features of the object's picture.
        view: features of the current camera image.
        ratio: Lowe's ratio, in (0, 1].

    Returns:
        (query_index, view_index), each shape (k,), int64: the k matched pairs (empty when either
        set has fewer than 2 keypoints or the descriptors differ in kind or length).
    """
    if not isinstance(query, FeatureSet) or not isinstance(view, FeatureSet):
        raise TypeError("keypoint_matches: expected two FeatureSets")
    if not 0.0 < ratio <= 1.0:
        raise ValueError(f"ratio: expected a number in (0, 1], got {ratio!r}")
    none = (np.zeros(0, np.int64), np.zeros(0, np.int64))
    if len(query) == 0 or len(view) < 2 or query.kind != view.kind or query.dim != view.dim:
        return none
    binary = query.metric == "hamming"
    q = _unpack(query.descriptors) if binary else query.descriptors.astype(np.float32)
    v = _unpack(view.descriptors) if binary else view.descriptors.astype(np.float32)
    if binary:  # Hamming distance of 0/1 vectors: |a| + |b| - 2 a.b
        d = q.sum(1)[:, None] + v.sum(1)[None, :] - 2.0 * (q @ v.T)
    else:  # squared L2
        d = np.einsum("ij,ij->i", q, q)[:, None] + np.einsum("ij,ij->i", v, v)[None, :] - 2.0 * (q @ v.T)
        np.maximum(d, 0.0, out=d)
    two = np.partition(d, 1, axis=1)[:, :2]
    thresh = ratio if binary else ratio * ratio
    ok = two[:, 0] < thresh * two[:, 1]
    qi = np.flatnonzero(ok).astype(np.int64)
    return qi, np.argmin(d[qi], axis=1).astype(np.int64)

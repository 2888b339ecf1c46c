"""Appearance memory (Eqs. 13, 28): keypoint feature sets stored per neuron, and matching a query."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from nao_bt.errors import ConfigError, MapFileError

#: Descriptor dtype of the kinds we know; other kinds may use float32 (L2) or uint8 (Hamming).
KIND_DTYPES: dict[str, np.dtype] = {
    "sift": np.dtype(np.float32),
    "surf": np.dtype(np.float32),
    "orb": np.dtype(np.uint8),
}
_DTYPES = (np.dtype(np.float32), np.dtype(np.uint8))
FORMAT_VERSION = 1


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
            raise ConfigError(f"FeatureSet.kind: expected a non-empty string, got {self.kind!r}")
        desc = np.asarray(self.descriptors)
        if desc.ndim != 2 or desc.shape[1] == 0:
            raise ConfigError(f"FeatureSet.descriptors: expected shape (n, d) with d > 0, got {desc.shape}")
        want = KIND_DTYPES.get(self.kind)
        if desc.dtype not in _DTYPES or (want is not None and desc.dtype != want):
            expected = want if want is not None else "float32 or uint8"
            raise ConfigError(
                f"FeatureSet.descriptors: expected dtype {expected} for kind {self.kind!r}, got {desc.dtype}"
            )
        if desc.dtype == np.float32 and not np.all(np.isfinite(desc)):
            raise ConfigError("FeatureSet.descriptors: expected finite values, got NaN or inf")
        kp = np.asarray(self.keypoints)
        if kp.shape != (desc.shape[0], 2):
            raise ConfigError(
                f"FeatureSet.keypoints: expected shape ({desc.shape[0]}, 2) to match the descriptors, "
                f"got {kp.shape}"
            )
        if kp.dtype != np.float32:
            if not np.issubdtype(kp.dtype, np.number):
                raise ConfigError(f"FeatureSet.keypoints: expected float32 pixels, got {kp.dtype}")
            kp = kp.astype(np.float32)
        if not np.all(np.isfinite(kp)):
            raise ConfigError("FeatureSet.keypoints: expected finite values, got NaN or inf")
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
            raise ConfigError(f"FeatureSet.empty: unknown kind {kind!r}; pass dtype float32 or uint8")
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


@dataclass(frozen=True)
class AppearanceConfig:
    """Parameters of the appearance memory (Sections 4.1.2 and 5).

    Attributes:
        capacity: feature sets kept per neuron, the oldest evicted first (paper: 64), [sets].
        ratio: Lowe's ratio for a match, nearest < ratio * second nearest distance, [1].
        min_features: fewest descriptors a set needs to be stored (the ratio test needs >= 2), [1].
        max_features_per_set: descriptors kept of each set, the first ones (perception orders them
            strongest first), [1].
        max_descriptors_per_neuron: descriptors kept per neuron over all its sets; the oldest sets
            are evicted beyond it (keeps matching within budget), [1].
        dedup_fraction: a new set is not stored when at least this fraction of its descriptors
            match one set already stored at the neuron (that set is refreshed instead), [1].
        place_radius: ``place_match_scores``: neurons closer than this are one place for Lowe's
            test (2 sigma of Eq. 1), [px].
    """

    capacity: int = 64  # [sets] paper, Section 4.1.2
    ratio: float = 0.75  # [1] Lowe (2004)
    min_features: int = 5  # [1]
    max_features_per_set: int = 64  # [1]
    max_descriptors_per_neuron: int = 640  # [1]
    dedup_fraction: float = 0.5  # [1]
    place_radius: float = 40.0  # [px]

    def __post_init__(self) -> None:
        checks = [
            ("capacity", self.capacity >= 1, ">= 1"),
            ("ratio", 0.0 < self.ratio <= 1.0, "in (0, 1]"),
            ("min_features", self.min_features >= 2, ">= 2"),
            ("max_features_per_set", self.max_features_per_set >= self.min_features, ">= min_features"),
            (
                "max_descriptors_per_neuron",
                self.max_descriptors_per_neuron >= self.max_features_per_set,
                ">= max_features_per_set",
            ),
            ("dedup_fraction", 0.0 < self.dedup_fraction <= 1.0, "in (0, 1] (1 = only exact repeats)"),
            ("place_radius", self.place_radius >= 0.0, ">= 0 px"),
        ]
        for name, ok, want in checks:
            if not ok:
                raise ConfigError(f"AppearanceConfig.{name}: expected {want}, got {getattr(self, name)!r}")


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
        raise ConfigError(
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
    return b1_all, b2_all


# ----------------------------------------------------------------------------- memory


class AppearanceMemory:
    """Per-neuron ring buffers of the feature sets seen there (Eq. 13).

    Storage is a pool of fixed-size slots (one set each, padded to ``max_features_per_set``
    rows), kept contiguous so that matching runs over one array without copying.

    Attributes:
        config: the memory's parameters.
        kind: descriptor kind of the stored sets ("" until the first set is stored).
        n_neurons: length of the neuron masks and score vectors (largest neuron index + 1 seen,
            or the size given to ``reindex``).
        n_sets: feature sets stored over all neurons.
        n_skipped: sets not stored because they repeated a stored view (deduplication).
    """

    def __init__(self, capacity: int = 64, config: AppearanceConfig | None = None) -> None:
        """Args: capacity: sets per neuron (ignored when ``config`` is given); config: parameters."""
        self.config = config if config is not None else AppearanceConfig(capacity=capacity)
        self.kind = ""
        self.n_neurons = 0
        self.n_sets = 0
        self.n_skipped = 0
        self._stamp_counter = 0
        self._dim = 0
        self._dtype = np.dtype(np.float32)
        self._alloc(0)

    # -- storage ---------------------------------------------------------------------------------

    def _alloc(self, slots: int) -> None:
        k = self.config.max_features_per_set
        self._desc = np.zeros((slots, k, self._dim), self._dtype)
        self._kp = np.zeros((slots, k, 2), np.float32)
        self._len = np.zeros(slots, np.int64)
        self._owner = np.zeros(slots, np.int64)
        self._stamp = np.zeros(slots, np.int64)
        self._norm = np.zeros((slots, k), np.float32)  # descriptor_norms of each slot

    def _grow(self, need: int) -> None:
        if need <= self._len.shape[0]:
            return
        n = self.n_sets
        old = self._arrays()
        self._alloc(max(need, 2 * self._len.shape[0], 16))
        for dst, src in zip(self._arrays(), old):
            dst[:n] = src[:n]

    def _arrays(self) -> tuple[np.ndarray, ...]:
        return (self._desc, self._kp, self._len, self._owner, self._stamp, self._norm)

    def _keep(self, keep: np.ndarray) -> None:
        """Keep only the used slots where ``keep`` (shape (n_sets,)) is True, compacted in order."""
        idx = np.flatnonzero(keep)
        m = idx.size
        for arr in self._arrays():
            arr[:m] = arr[idx]
        self.n_sets = m

    def _slots_of(self, neuron: int) -> np.ndarray:
        return np.flatnonzero(self._owner[: self.n_sets] == neuron)

    # -- public ----------------------------------------------------------------------------------

    def add(self, neuron: int, features: FeatureSet) -> bool:
        """Store the features seen at a neuron (Eq. 13: v^r_i* <- k_new).

        Only the first ``max_features_per_set`` descriptors are kept. A set with fewer than
        ``min_features`` descriptors is not stored. A set whose descriptors match one stored set
        of that neuron for at least ``dedup_fraction`` of them is a repeated view: it is not
        stored, but that stored set counts as seen now (it becomes the newest). Beyond
        ``capacity`` sets or ``max_descriptors_per_neuron`` descriptors the oldest sets go.

        Args:
            neuron: index of the winner neuron i*, >= 0.
            features: the features extracted from the robot camera's image.

        Returns:
            True if the set was stored as a new view.
        """
        if not isinstance(features, FeatureSet):
            raise ConfigError(f"features: expected a FeatureSet, got {type(features).__name__}")
        neuron = int(neuron)
        if neuron < 0:
            raise ConfigError(f"neuron: expected an index >= 0, got {neuron}")
        cfg = self.config
        if len(features) < cfg.min_features:
            return False
        self._check_kind(features)
        self.n_neurons = max(self.n_neurons, neuron + 1)
        desc = features.descriptors[: cfg.max_features_per_set]
        kp = features.keypoints[: cfg.max_features_per_set]
        own = self._slots_of(neuron)
        if own.size:
            counts = numpy_matcher(desc, self._desc[own], self._len[own], cfg.ratio, self._norm[own])
            best = int(np.argmax(counts))
            if counts[best] >= cfg.dedup_fraction * desc.shape[0]:
                self._stamp_counter += 1
                self._stamp[own[best]] = self._stamp_counter
                self.n_skipped += 1
                return False
        # Evict the oldest sets of this neuron until the new one fits.
        total = int(self._len[own].sum())
        order = own[np.argsort(self._stamp[own], kind="stable")]
        drop = 0
        while drop < order.size and (
            order.size - drop + 1 > cfg.capacity or total + desc.shape[0] > cfg.max_descriptors_per_neuron
        ):
            total -= int(self._len[order[drop]])
            drop += 1
        if drop:
            keep = np.ones(self.n_sets, bool)
            keep[order[:drop]] = False
            self._keep(keep)
        self._grow(self.n_sets + 1)
        s = self.n_sets
        n = desc.shape[0]
        self._desc[s] = 0
        self._kp[s] = 0.0
        self._desc[s, :n] = desc
        self._kp[s, :n] = kp
        self._len[s] = n
        self._owner[s] = neuron
        self._norm[s] = descriptor_norms(self._desc[s : s + 1], self._len[s : s + 1])[0]
        self._stamp_counter += 1
        self._stamp[s] = self._stamp_counter
        self.n_sets += 1
        return True

    def _check_kind(self, features: FeatureSet) -> None:
        if not self.kind:
            self.kind = features.kind
            self._dim = features.dim
            self._dtype = features.descriptors.dtype
            self._alloc(0)
            return
        if features.kind != self.kind or features.dim != self._dim:
            raise ConfigError(
                f"features: expected kind {self.kind!r} with {self._dim}-long descriptors like the "
                f"stored ones, got {features.kind!r} with {features.dim}"
            )

    def count(self, neuron: int) -> int:
        """Number of feature sets stored at a neuron."""
        return int(np.count_nonzero(self._owner[: self.n_sets] == int(neuron)))

    def n_descriptors(self) -> int:
        """Descriptors stored over all neurons."""
        return int(self._len[: self.n_sets].sum())

    def neurons_with_appearance(self, n_neurons: int | None = None) -> np.ndarray:
        """Which neurons have at least one stored set.

        Args:
            n_neurons: length of the mask (default ``self.n_neurons``).

        Returns:
            Boolean mask, shape (n_neurons,).
        """
        n = self.n_neurons if n_neurons is None else int(n_neurons)
        owners = self._owner[: self.n_sets]
        return np.bincount(owners[owners < n], minlength=n)[:n] > 0

    def sets_of(self, neuron: int) -> list[FeatureSet]:
        """The feature sets stored at a neuron, oldest first (as stored, i.e. capped)."""
        own = self._slots_of(int(neuron))
        own = own[np.argsort(self._stamp[own], kind="stable")]
        return [
            FeatureSet(self._kp[s, : self._len[s]], self._desc[s, : self._len[s]], self.kind) for s in own
        ]

    def reindex(self, old_to_new: np.ndarray, n_new: int | None = None) -> None:
        """Follow the spatial memory when neurons are removed or renumbered.

        Args:
            old_to_new: new index of every old neuron, shape (m_old,), int, -1 for removed ones.
                Old neurons beyond its length are treated as removed.
            n_new: number of neurons after the change (default: max(old_to_new) + 1).
        """
        m = np.asarray(old_to_new)
        if m.ndim != 1 or (m.size and not np.issubdtype(m.dtype, np.integer)) or (m.size and m.min() < -1):
            raise ConfigError(f"old_to_new: expected an int vector with values >= -1, got {m.dtype} {m.shape}")
        m = m.astype(np.int64)
        owners = self._owner[: self.n_sets]
        new = np.where(owners < m.size, m[np.minimum(owners, max(m.size - 1, 0))] if m.size else -1, -1)
        self._owner[: self.n_sets] = new
        self._keep(new >= 0)
        self.n_neurons = int(n_new) if n_new is not None else (int(m.max()) + 1 if m.size else 0)
        self._enforce_limits()

    def _enforce_limits(self) -> None:
        """Evict the oldest sets of any neuron over its limits (after neurons were merged)."""
        n = self.n_sets
        if n == 0:
            return
        cfg = self.config
        order = np.lexsort((-self._stamp[:n], self._owner[:n]))  # by owner, newest first
        own = self._owner[order]
        start = np.r_[0, np.flatnonzero(np.diff(own)) + 1]
        rank = np.arange(n) - np.repeat(start, np.diff(np.r_[start, n]))
        cum = np.cumsum(self._len[order])
        cum -= np.repeat(np.r_[0, cum[start[1:] - 1]], np.diff(np.r_[start, n]))
        ok = (rank < cfg.capacity) & (cum <= cfg.max_descriptors_per_neuron)
        if ok.all():
            return
        keep = np.zeros(n, bool)
        keep[order[ok]] = True
        self._keep(keep)

    # -- persistence -----------------------------------------------------------------------------

    def to_arrays(self) -> dict[str, np.ndarray]:
        """The memory as plain arrays for an .npz (no pickle needed).

        Returns:
            appearance_version (int64 scalar), appearance_kind (str scalar), appearance_dtype
            (str scalar), appearance_dim (int64 scalar), appearance_n_neurons (int64 scalar),
            appearance_descriptors (N, d) concatenated over sets oldest first,
            appearance_keypoints (N, 2) float32, appearance_offsets (S + 1,) int64 row offsets of
            the sets, appearance_owner (S,) int64 neuron of each set.
        """
        n = self.n_sets
        order = np.argsort(self._stamp[:n], kind="stable")
        lens = self._len[:n][order]
        valid = np.arange(self.config.max_features_per_set)[None, :] < lens[:, None]
        total = int(lens.sum())
        return {
            "appearance_version": np.array(FORMAT_VERSION, np.int64),
            "appearance_kind": np.array(self.kind),
            "appearance_dtype": np.array(self._dtype.name),
            "appearance_dim": np.array(self._dim, np.int64),
            "appearance_n_neurons": np.array(self.n_neurons, np.int64),
            "appearance_descriptors": self._desc[:n][order][valid].reshape(total, self._dim),
            "appearance_keypoints": self._kp[:n][order][valid].reshape(total, 2),
            "appearance_offsets": np.r_[0, np.cumsum(lens)].astype(np.int64),
            "appearance_owner": self._owner[:n][order].copy(),
        }

    @classmethod
    def from_arrays(
        cls, arrays: dict[str, np.ndarray], config: AppearanceConfig | None = None
    ) -> AppearanceMemory:
        """Rebuild a memory saved with ``to_arrays``.

        Args:
            arrays: mapping with the keys of ``to_arrays`` (e.g. an opened .npz).
            config: parameters (defaults if None); the limits apply to the loaded sets.

        Returns:
            The memory, with the same sets in the same order (stamps renumbered).

        Raises:
            MapFileError: a key is missing or an array has the wrong shape, dtype or values.
        """
        def get(key: str) -> np.ndarray:
            if key not in arrays:
                raise MapFileError(f"appearance memory: missing array {key!r}")
            return np.asarray(arrays[key])

        def scalar_int(key: str) -> int:
            a = get(key)
            if a.shape != () or not np.issubdtype(a.dtype, np.integer):
                raise MapFileError(f"appearance memory: {key!r} expected an integer scalar, got {a.dtype} {a.shape}")
            return int(a)

        version = scalar_int("appearance_version")
        if version != FORMAT_VERSION:
            raise MapFileError(f"appearance memory: expected format version {FORMAT_VERSION}, got {version}")
        kind_a, dtype_a = get("appearance_kind"), get("appearance_dtype")
        if kind_a.shape != () or kind_a.dtype.kind != "U" or dtype_a.shape != () or dtype_a.dtype.kind != "U":
            raise MapFileError("appearance memory: 'appearance_kind' and 'appearance_dtype' expected string scalars")
        kind, dtype_name = str(kind_a), str(dtype_a)
        if dtype_name not in ("float32", "uint8"):
            raise MapFileError(f"appearance memory: 'appearance_dtype' expected float32 or uint8, got {dtype_name!r}")
        dim = scalar_int("appearance_dim")
        n_neurons = scalar_int("appearance_n_neurons")
        desc, kp = get("appearance_descriptors"), get("appearance_keypoints")
        offsets, owner = get("appearance_offsets"), get("appearance_owner")
        if desc.dtype != np.dtype(dtype_name) or desc.ndim != 2 or (desc.shape[0] and desc.shape[1] != dim):
            raise MapFileError(
                f"appearance memory: 'appearance_descriptors' expected {dtype_name} (N, {dim}), "
                f"got {desc.dtype} {desc.shape}"
            )
        if kp.dtype != np.float32 or kp.shape != (desc.shape[0], 2) or not np.all(np.isfinite(kp)):
            raise MapFileError(
                f"appearance memory: 'appearance_keypoints' expected finite float32 ({desc.shape[0]}, 2), "
                f"got {kp.dtype} {kp.shape}"
            )
        if (
            offsets.ndim != 1
            or offsets.size < 1
            or not np.issubdtype(offsets.dtype, np.integer)
            or offsets[0] != 0
            or offsets[-1] != desc.shape[0]
            or np.any(np.diff(offsets) < 0)
        ):
            raise MapFileError(
                "appearance memory: 'appearance_offsets' expected non-decreasing ints from 0 to the "
                "number of descriptors"
            )
        if owner.shape != (offsets.size - 1,) or not np.issubdtype(owner.dtype, np.integer) or (
            owner.size and (owner.min() < 0 or owner.max() >= max(n_neurons, 1))
        ):
            raise MapFileError(
                f"appearance memory: 'appearance_owner' expected {offsets.size - 1} ints in "
                f"[0, {n_neurons}), got {owner.dtype} {owner.shape}"
            )
        if dtype_name == "float32" and not np.all(np.isfinite(desc)):
            raise MapFileError("appearance memory: 'appearance_descriptors' expected finite values")
        if kind and (KIND_DTYPES.get(kind, np.dtype(dtype_name)) != np.dtype(dtype_name) or dim < 1):
            raise MapFileError(
                f"appearance memory: kind {kind!r} does not fit dtype {dtype_name} and dim {dim}"
            )
        if not kind and owner.size:
            raise MapFileError("appearance memory: 'appearance_kind' is empty but sets are stored")
        mem = cls(config=config)
        mem.n_neurons = n_neurons
        if not kind:
            return mem
        mem.kind, mem._dim, mem._dtype = kind, dim, np.dtype(dtype_name)
        k = mem.config.max_features_per_set
        lens = np.diff(offsets).astype(np.int64)
        stored = np.flatnonzero(lens >= mem.config.min_features)
        n_sets = stored.size
        mem._alloc(n_sets)
        slot_of_set = np.full(lens.size, -1, np.int64)
        slot_of_set[stored] = np.arange(n_sets)
        row_set = np.repeat(np.arange(lens.size), lens)
        row_pos = np.arange(desc.shape[0]) - np.repeat(offsets[:-1].astype(np.int64), lens)
        take = (slot_of_set[row_set] >= 0) & (row_pos < k)
        mem._desc[slot_of_set[row_set[take]], row_pos[take]] = desc[take]
        mem._kp[slot_of_set[row_set[take]], row_pos[take]] = kp[take]
        mem._len[:] = np.minimum(lens[stored], k)
        mem._owner[:] = owner[stored]
        mem._stamp[:] = np.arange(1, n_sets + 1)
        mem._norm[:] = descriptor_norms(mem._desc, mem._len)
        mem._stamp_counter = n_sets
        mem.n_sets = n_sets
        mem._enforce_limits()
        return mem

    def _arrays_for_matching(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        n = self.n_sets
        return self._desc[:n], self._len[:n], self._owner[:n], self._norm[:n]

    def __repr__(self) -> str:
        return (
            f"AppearanceMemory(kind={self.kind!r}, neurons_with_sets="
            f"{int(self.neurons_with_appearance().sum())}/{self.n_neurons}, sets={self.n_sets}, "
            f"descriptors={self.n_descriptors()}, skipped_repeats={self.n_skipped}, "
            f"capacity={self.config.capacity})"
        )


def _check_query_like_memory(query: FeatureSet, memory: AppearanceMemory) -> None:
    """Raise ConfigError unless the query's descriptors have the memory's kind and length."""
    if query.kind != memory.kind or query.dim != memory._dim:
        raise ConfigError(
            f"query: expected kind {memory.kind!r} with {memory._dim}-long descriptors like the memory, "
            f"got {query.kind!r} with {query.dim}"
        )


def match_scores(
    memory: AppearanceMemory,
    query: FeatureSet,
    n_neurons: int,
    ratio: float = 0.75,
    matcher: SetMatcher | None = None,
) -> np.ndarray:
    """Goodness of match between a query's features and every neuron's appearance (Eq. 28).

    For every stored set, the query descriptors passing Lowe's ratio test against that set (one
    image: nearest < ratio * second nearest) are counted; a neuron scores the best of its sets,
    divided by the number of query descriptors.

    Args:
        memory: the appearance memory.
        query: features of the target object's image.
        n_neurons: number of neurons m of the spatial memory.
        ratio: Lowe's ratio.
        matcher: a SetMatcher (default ``numpy_matcher``).

    Returns:
        m, shape (n_neurons,), in [0, 1]; all zeros for an empty query or an empty memory
        (explicit "no match").
    """
    if not isinstance(query, FeatureSet):
        raise ConfigError(f"query: expected a FeatureSet, got {type(query).__name__}")
    n = int(n_neurons)
    if n < 0:
        raise ConfigError(f"n_neurons: expected >= 0, got {n_neurons}")
    scores = np.zeros(n)
    if len(query) == 0 or memory.n_sets == 0 or n == 0:
        return scores
    _check_query_like_memory(query, memory)
    sets, lengths, owner, norms = memory._arrays_for_matching()
    inside = owner < n
    if matcher is None:
        counts = numpy_matcher(query.descriptors, sets, lengths, float(ratio), norms)
    else:
        counts = matcher(query.descriptors, sets, lengths, float(ratio))
    best = np.zeros(n, np.int64)
    np.maximum.at(best, owner[inside], np.asarray(counts, np.int64)[inside])
    return best / float(len(query))


def place_match_scores(
    memory: AppearanceMemory,
    query: FeatureSet,
    positions: np.ndarray,
    place_radius: float = 40.0,
    ratio: float = 0.75,
) -> np.ndarray:
    """Goodness of match of every neuron with a query (Eq. 28), Lowe's test taken across places.

    A query descriptor matches neuron i when its nearest descriptor stored at i (over all of i's
    sets) is closer than ``ratio`` times its nearest descriptor stored at any neuron farther than
    ``place_radius`` from i. This is Lowe's (2004) rule of comparing with the nearest neighbour
    from a *different object*, with "object" read as "place": what is seen everywhere (floor,
    walls, a patterned sofa, the walking person) is ambiguous and does not count, and views of
    one object stored at neighbouring neurons do not reject each other. A neuron with no stored
    set farther than ``place_radius`` (a memory confined to one place) falls back to the
    per-set test of ``match_scores``. m_i = matched query descriptors / query descriptors.

    Args:
        memory: the appearance memory.
        query: features of the target object's image.
        positions: neuron positions v^c, shape (m, 2), [px].
        place_radius: neurons closer than this count as the same place, [px].
        ratio: Lowe's ratio.

    Returns:
        m, shape (m,), in [0, 1]; all zeros for an empty query or an empty memory.
    """
    if not isinstance(query, FeatureSet):
        raise ConfigError(f"query: expected a FeatureSet, got {type(query).__name__}")
    pos = np.asarray(positions, dtype=float)
    if pos.ndim != 2 or pos.shape[1] != 2:
        raise ConfigError(f"positions: expected shape (m, 2), got {pos.shape}")
    if not place_radius >= 0.0:
        raise ConfigError(f"place_radius: expected >= 0 px, got {place_radius!r}")
    n = pos.shape[0]
    scores = np.zeros(n)
    if len(query) == 0 or memory.n_sets == 0 or n == 0:
        return scores
    _check_query_like_memory(query, memory)
    sets, lengths, owner, norms = memory._arrays_for_matching()
    inside = owner < n
    if not np.any(inside):
        return scores
    sets, lengths, owner, norms = sets[inside], lengths[inside], owner[inside], norms[inside]
    b1, b2 = set_best_two(query.descriptors, sets, lengths, norms)  # (S, q) each
    binary = query.metric == "hamming"
    thresh = np.float32(ratio if binary else ratio * ratio)
    nq = len(query)
    have = np.unique(owner)
    col = np.searchsorted(have, owner)
    near = np.full((have.size, nq), np.inf, np.float32)  # nearest stored descriptor per (place, query)
    np.minimum.at(near, col, b1)
    per_set = np.zeros(have.size, np.int64)  # fallback: best per-set ratio-test count of each place
    np.maximum.at(per_set, col, np.count_nonzero(b1 < thresh * b2, axis=1) * (lengths >= 2))
    p = pos[have]
    far = np.hypot(p[:, None, 0] - p[None, :, 0], p[:, None, 1] - p[None, :, 1]) > place_radius  # (a, a)
    counts = np.zeros(have.size, np.int64)
    step = max(1, 2_000_000 // max(1, have.size * nq))
    for a in range(0, have.size, step):
        b = min(have.size, a + step)
        ref = np.where(far[a:b, :, None], near[None, :, :], np.inf).min(axis=1)  # (chunk, q)
        counts[a:b] = np.count_nonzero(near[a:b] < thresh * ref, axis=1)
    alone = ~far.any(axis=1)
    counts[alone] = per_set[alone]
    scores[have] = counts / float(nq)
    return scores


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
        raise ConfigError("keypoint_matches: expected two FeatureSets")
    if not 0.0 < ratio <= 1.0:
        raise ConfigError(f"ratio: expected a number in (0, 1], got {ratio!r}")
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

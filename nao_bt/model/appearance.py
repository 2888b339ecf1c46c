"""Appearance memory (Eq. 13): per-neuron ring buffers of the keypoint feature sets seen there."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from nao_bt.errors import ConfigError, MapFileError
from nao_bt.model.descriptors import KIND_DTYPES, FeatureSet, descriptor_norms, numpy_matcher

FORMAT_VERSION = 1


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
        dedup: skip a new set that repeats a stored one (``dedup_fraction``); False: every set is
            stored, Eq. 13 as printed (the buffer keeps the last ``capacity`` sets, repeats included).
        match: the form of Eq. 28 (``SensorimotorMap.object_match``): "pooled" (as printed: Lowe's
            test against all of a neuron's stored features as one set, ``matching.pooled_match_scores``),
            "per_set" (the best single stored set, ``matching.match_scores``) or "place" (Lowe's test
            against the nearest feature stored at another place, ``matching.place_match_scores``).
        match_fraction: Eq. 28's m_i is the fraction of the query's descriptors that match; False:
            their number, as printed ("the more visual keypoints ... match, the higher").
    """

    capacity: int = 64  # [sets] paper, Section 4.1.2
    ratio: float = 0.75  # [1] Lowe (2004)
    min_features: int = 5  # [1]
    max_features_per_set: int = 64  # [1]
    max_descriptors_per_neuron: int = 640  # [1]
    dedup_fraction: float = 0.5  # [1]
    place_radius: float = 40.0  # [px]
    dedup: bool = True
    match: Literal["pooled", "per_set", "place"] = "place"
    match_fraction: bool = True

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
        checks += [(name, isinstance(getattr(self, name), bool), "true or false")
                   for name in ("dedup", "match_fraction")]
        checks.append(("match", self.match in ("pooled", "per_set", "place"), "'pooled', 'per_set' or 'place'"))
        for name, ok, want in checks:
            if not ok:
                raise ConfigError(f"AppearanceConfig.{name}: expected {want}, got {getattr(self, name)!r}")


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
            raise TypeError(f"features: expected a FeatureSet, got {type(features).__name__}")
        neuron = int(neuron)
        if neuron < 0:
            raise ValueError(f"neuron: expected an index >= 0, got {neuron}")
        cfg = self.config
        if len(features) < cfg.min_features:
            return False
        self._check_kind(features)
        self.n_neurons = max(self.n_neurons, neuron + 1)
        desc = features.descriptors[: cfg.max_features_per_set]
        kp = features.keypoints[: cfg.max_features_per_set]
        own = self._slots_of(neuron)
        if own.size and cfg.dedup:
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
            raise ConfigError(  # a map learned with other features than the run's: bad input
                f"features: expected kind {self.kind!r} with {self._dim}-long descriptors like the map's "
                f"stored ones, got {features.kind!r} with {features.dim} (the map was learned with other features)"
            )

    def count(self, neuron: int) -> int:
        """Number of feature sets stored at a neuron."""
        return int(np.count_nonzero(self._owner[: self.n_sets] == int(neuron)))

    def n_descriptors(self) -> int:
        """Descriptors stored over all neurons."""
        return int(self._len[: self.n_sets].sum())

    def counts(self, n_neurons: int) -> np.ndarray:
        """Stored sets per neuron, shape (n_neurons,), int64 (sets of neurons >= n_neurons are left out)."""
        owners = self._owner[: self.n_sets]
        return np.bincount(owners[owners < n_neurons], minlength=n_neurons)[:n_neurons]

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
            raise ValueError(f"old_to_new: expected an int vector with values >= -1, got {m.dtype} {m.shape}")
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

    @property
    def dim(self) -> int:
        """Descriptor length d of the stored sets (0 until the first set is stored)."""
        return self._dim

    def matching_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The stored sets as the matchers of ``nao_bt.model.matching`` read them (views, not copies).

        Returns:
            (sets, lengths, owner, norms): descriptors, shape (S, K, d), padded past ``lengths``;
            valid rows of each set, shape (S,), int64; neuron of each set, shape (S,), int64;
            ``descriptor_norms`` of each slot, shape (S, K), float32. Callers must not write to them.
        """
        n = self.n_sets
        return self._desc[:n], self._len[:n], self._owner[:n], self._norm[:n]

    def __repr__(self) -> str:
        return (
            f"AppearanceMemory(kind={self.kind!r}, neurons_with_sets="
            f"{int(self.neurons_with_appearance().sum())}/{self.n_neurons}, sets={self.n_sets}, "
            f"descriptors={self.n_descriptors()}, skipped_repeats={self.n_skipped}, "
            f"capacity={self.config.capacity})"
        )

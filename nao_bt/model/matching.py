"""Goodness of match of every neuron with a query image (Eq. 28): pooled as printed, per stored set, and across places."""

from __future__ import annotations

import numpy as np

from nao_bt.errors import ConfigError
from nao_bt.model.appearance import AppearanceMemory
from nao_bt.model.descriptors import FeatureSet, SetMatcher, numpy_matcher, set_best_two


def _check_query_like_memory(query: FeatureSet, memory: AppearanceMemory) -> None:
    """Raise ConfigError unless the query's descriptors have the memory's kind and length (a map learned
    with other features than the run's is bad input, not a bug)."""
    if query.kind != memory.kind or query.dim != memory.dim:
        raise ConfigError(
            f"query: expected kind {memory.kind!r} with {memory.dim}-long descriptors like the map's appearance "
            f"memory, got {query.kind!r} with {query.dim} (the map was learned with other features)"
        )


def _stored_sets(memory: AppearanceMemory, query: FeatureSet, n: int) -> tuple[np.ndarray, ...] | None:
    """The memory's sets to match the query against, or None when there is nothing to match.

    Args:
        memory: the appearance memory.
        query: the query's features (checked to be a FeatureSet like the memory's).
        n: number of neurons; sets of neurons >= n are left out.

    Returns:
        (sets, lengths, owner, norms) of the sets owned by neurons below n (see
        ``AppearanceMemory.matching_arrays``), or None for an empty query, memory or map.
    """
    if not isinstance(query, FeatureSet):
        raise TypeError(f"query: expected a FeatureSet, got {type(query).__name__}")
    if len(query) == 0 or memory.n_sets == 0 or n == 0:
        return None
    _check_query_like_memory(query, memory)
    sets, lengths, owner, norms = memory.matching_arrays()
    inside = owner < n
    if not np.any(inside):
        return None
    return sets[inside], lengths[inside], owner[inside], norms[inside]


def _neuron_best_two(
    memory: AppearanceMemory, query: FeatureSet, n: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
    """Per-set best two distances and the nearest stored descriptor per neuron, or None (nothing to match).

    Returns:
        (b1, b2) per (set, query) from ``set_best_two``, shape (S, q) each; the sets' lengths (S,);
        ``have``, the neurons with stored sets (a,); ``col``, each set's index into ``have`` (S,);
        ``near``, the nearest distance over each neuron's descriptors per query descriptor (a, q).
    """
    stored = _stored_sets(memory, query, n)
    if stored is None:
        return None
    sets, lengths, owner, norms = stored
    b1, b2 = set_best_two(query.descriptors, sets, lengths, norms)
    have, col = np.unique(owner, return_inverse=True)
    near = np.full((have.size, len(query)), np.inf, np.float32)
    np.minimum.at(near, col, b1)
    return b1, b2, lengths, have, col, near


def _threshold(query: FeatureSet, ratio: float) -> np.float32:
    """Lowe's ratio on the distances set_best_two returns (squared for L2, plain for Hamming)."""
    return np.float32(ratio if query.metric == "hamming" else ratio * ratio)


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
    n = int(n_neurons)
    if n < 0:
        raise ValueError(f"n_neurons: expected >= 0, got {n_neurons}")
    stored = _stored_sets(memory, query, n)
    if stored is None:
        return np.zeros(n)
    sets, lengths, owner, norms = stored
    if matcher is None:
        counts = numpy_matcher(query.descriptors, sets, lengths, float(ratio), norms)
    else:
        counts = matcher(query.descriptors, sets, lengths, float(ratio))
    best = np.zeros(n, np.int64)
    np.maximum.at(best, owner, np.asarray(counts, np.int64))
    return best / float(len(query))


def pooled_match_scores(
    memory: AppearanceMemory,
    query: FeatureSet,
    n_neurons: int,
    ratio: float = 0.75,
) -> np.ndarray:
    """Goodness of match of every neuron with a query (Eq. 28 as printed): one ratio test per neuron.

    m_i = feature_match(v^r_i, v_obj) with v^r_i all the features stored at neuron i (Eq. 13's
    buffer) taken as one set: a query descriptor matches neuron i when its nearest descriptor among
    all of i's stored descriptors is closer than ``ratio`` times its second nearest among them
    (Lowe's test; ties count, so a keypoint stored in two views of one neuron is ambiguous).

    Args:
        memory: the appearance memory.
        query: features of the target object's image.
        n_neurons: number of neurons m of the spatial memory.
        ratio: Lowe's ratio.

    Returns:
        m, shape (n_neurons,), in [0, 1] (matched query descriptors / query descriptors); all zeros
        for an empty query or an empty memory.
    """
    n = int(n_neurons)
    if n < 0:
        raise ValueError(f"n_neurons: expected >= 0, got {n_neurons}")
    scores = np.zeros(n)
    best = _neuron_best_two(memory, query, n)
    if best is None:
        return scores
    b1, b2, _, have, col, first = best  # first: nearest over the neuron's pooled descriptors
    nq = len(query)
    at_min = b1 == first[col]  # (S, q): this set holds the neuron's nearest descriptor
    ties = np.zeros((have.size, nq), np.int64)
    np.add.at(ties, col, at_min)
    other = np.full((have.size, nq), np.inf, np.float32)  # nearest in the neuron's other sets
    np.minimum.at(other, col, np.where(at_min, np.inf, b1))
    own2 = np.full((have.size, nq), np.inf, np.float32)  # second nearest in the set holding the nearest
    np.minimum.at(own2, col, np.where(at_min, b2, np.inf))
    second = np.where(ties >= 2, first, np.minimum(other, own2))
    scores[have] = np.count_nonzero(first < _threshold(query, ratio) * second, axis=1) / float(nq)
    return scores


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
    pos = np.asarray(positions, dtype=float)
    if pos.ndim != 2 or pos.shape[1] != 2:
        raise ValueError(f"positions: expected shape (m, 2), got {pos.shape}")
    if not place_radius >= 0.0:
        raise ValueError(f"place_radius: expected >= 0 px, got {place_radius!r}")
    n = pos.shape[0]
    scores = np.zeros(n)
    best = _neuron_best_two(memory, query, n)
    if best is None:
        return scores
    b1, b2, lengths, have, col, near = best  # near: nearest stored descriptor per (place, query)
    thresh = _threshold(query, ratio)
    nq = len(query)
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

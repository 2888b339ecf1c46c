"""Planning an exploration tour on the map: walking distances, open floor, viewpoints that see every neuron."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra


def path_distances(positions: np.ndarray, edges: np.ndarray, weights: np.ndarray,
                   source: int | Sequence[int]) -> np.ndarray:
    """Walking distance along the map's connections from one neuron (or several) to every neuron.

    A connection of length l and weight c counts as l / c, so one the robot found hard (Eq. 38
    lowered c) is avoided as the reward spreading of Eq. 31 avoids it.

    Args:
        positions: neuron positions, shape (m, 2), [px].
        edges: connections (i, j), shape (E, 2), int.
        weights: connection weights c, shape (E,); connections with c = 0 (blocked) are not walked.
        source: the start neuron, or a sequence of k start neurons.

    Returns:
        Distances, shape (m,) for one source or (k, m), [px] (weighted); inf where the
        connections do not reach.
    """
    m = positions.shape[0]
    c = np.asarray(weights, dtype=float)
    keep = c > 0.0
    e = np.asarray(edges, dtype=np.int64).reshape(-1, 2)[keep]
    length = np.hypot(*(positions[e[:, 0]] - positions[e[:, 1]]).T) / c[keep] + 1e-9  # 0 would drop the edge
    graph = csr_matrix((length, (e[:, 0], e[:, 1])), shape=(m, m))
    if isinstance(source, (int, np.integer)):
        return dijkstra(graph, directed=False, indices=int(source))
    return dijkstra(graph, directed=False, indices=np.asarray(source, dtype=np.int64)).reshape(len(source), m)


def open_sectors(positions: np.ndarray, radius: float, sectors: int = 8) -> np.ndarray:
    """How many of ``sectors`` equal directions around each neuron hold another neuron within ``radius``.

    A neuron the person walked all around (open floor) has neighbours in every direction; one at
    a wall, beside furniture or in a narrow passage has empty directions.

    Args:
        positions: neuron positions, shape (m, 2), [px].
        radius: how far to look, [px].
        sectors: number of directions, [1].

    Returns:
        Occupied sectors per neuron, shape (m,), int, in [0, sectors].
    """
    dx = positions[None, :, 0] - positions[:, None, 0]
    dy = positions[None, :, 1] - positions[:, None, 1]
    close = (np.hypot(dx, dy) <= radius) & ~np.eye(positions.shape[0], dtype=bool)
    k = (np.floor((np.arctan2(dx, dy) + np.pi) / (2.0 * np.pi) * sectors).astype(np.int64)) % sectors
    occupied = np.zeros((positions.shape[0], sectors), dtype=bool)
    rows, cols = np.nonzero(close)
    occupied[rows, k[rows, cols]] = True
    return occupied.sum(axis=1)


def plan_tour(positions: np.ndarray, walk: Any, start: int, todo: np.ndarray, radius: float,
              min_open: int = 7, allowed: np.ndarray | None = None, sees: np.ndarray | None = None) -> list[int]:
    """Viewpoints that see every neuron still to visit, in a short walking order from the start.

    Viewpoints: greedy set cover, repeatedly the reachable neuron with the most uncovered neurons
    within ``radius`` (straight line, as a look-around sees them), taken among neurons in open
    floor (``open_sectors`` >= ``min_open`` of 8 within ``radius``: room to turn on the spot, and
    not a pocket between chairs) while they can still see something new, then among all.
    Order: nearest neighbour by walking distance from ``start``, improved by 2-opt moves of the
    open path.

    Args:
        positions: neuron positions, shape (m, 2), [px].
        walk: ``walk(sources)`` -> walking distances of shape (len(sources), m), [px].
        start: the neuron the robot stands at.
        todo: which neurons still need to be seen, shape (m,), bool.
        radius: what a look-around sees, [px].
        min_open: occupied directions (of 8) a preferred viewpoint needs, [1].
        allowed: which neurons may be viewpoints, shape (m,), bool (None: all).
        sees: which neurons a look-around at each neuron sees, shape (m, m), bool (None: those within
            ``radius``; e.g. view_coverage.gaze_cover).

    Returns:
        Viewpoint neurons in walking order (empty if nothing is left).
    """
    reach = np.isfinite(walk([start])[0])
    need = np.asarray(todo, dtype=bool) & reach
    if allowed is not None:
        reach = reach & np.asarray(allowed, dtype=bool)
    near = (np.hypot(positions[:, None, 0] - positions[None, :, 0],
                     positions[:, None, 1] - positions[None, :, 1]) <= radius if sees is None
            else np.asarray(sees, dtype=bool))  # (m, m)
    roomy = reach & (open_sectors(positions, radius) >= min_open)
    views: list[int] = []
    while need.any():
        gain = (near & need[None, :]).sum(axis=1)
        pick = roomy if np.any(gain[roomy] > 0) else reach
        gain = np.where(pick, gain, -1)
        best = int(np.argmax(gain))
        if gain[best] <= 0:
            break
        views.append(best)
        need &= ~near[best]
    if len(views) < 2:
        return views
    nodes = [start, *views]
    d = walk(nodes)[:, nodes]  # (k + 1, k + 1)
    d = np.minimum(d, d.T)
    order, left = [0], set(range(1, len(nodes)))
    while left:
        nxt = min(left, key=lambda j: (d[order[-1], j], j))
        order.append(nxt)
        left.remove(nxt)
    improved = True
    while improved:  # 2-opt on the open path (the start stays first, the end is free)
        improved = False
        for i in range(1, len(order) - 1):
            for j in range(i + 1, len(order)):
                a, b = order[i - 1], order[i]
                c_, e_ = order[j], order[j + 1] if j + 1 < len(order) else None
                old = d[a, b] + (d[c_, e_] if e_ is not None else 0.0)
                new = d[a, c_] + (d[b, e_] if e_ is not None else 0.0)
                if new < old - 1e-9:
                    order[i : j + 1] = order[i : j + 1][::-1]
                    improved = True
    return [nodes[k] for k in order[1:]]


def appearance_coverage(positions: np.ndarray, has_appearance: np.ndarray, radius: float) -> float:
    """Fraction of neurons within ``radius`` of a neuron with stored appearance (itself included).

    Args:
        positions: neuron positions, shape (m, 2), [px].
        has_appearance: which neurons hold a view, shape (m,), bool.
        radius: how near the view's neuron must be, [px].

    Returns:
        The fraction in [0, 1] (0 for an empty map).
    """
    pos = np.asarray(positions, dtype=float).reshape(-1, 2)
    has = np.asarray(has_appearance, dtype=bool)
    if pos.shape[0] == 0 or not has.any():
        return 0.0
    src = pos[has]
    d2 = ((pos[:, None, :] - src[None, :, :]) ** 2).sum(-1)
    return float(np.mean(d2.min(axis=1) <= radius * radius))

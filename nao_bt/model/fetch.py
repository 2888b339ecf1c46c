"""Where a seen object is and where to stand to reach it: bearing rays, and approach points on the map's free floor."""

from __future__ import annotations

import numpy as np


def ray_directions(angles: np.ndarray) -> np.ndarray:
    """Unit floor directions of image angles (from image +y towards +x, the convention of Eqs. 15 and 24).

    Args:
        angles: image angles, shape (k,), [rad].

    Returns:
        Directions (dx, dy) in image axes, shape (k, 2), [1].
    """
    a = np.asarray(angles, dtype=float).reshape(-1)
    return np.stack([np.sin(a), np.cos(a)], axis=1)


def ray_offsets(origin: np.ndarray, angle: float, point: np.ndarray) -> tuple[float, float]:
    """Where a point lies relative to a ray: distance along it and signed distance across it.

    Args:
        origin: the ray's start, shape (2,), [m].
        angle: the ray's image angle, [rad].
        point: the point, shape (2,), [m].

    Returns:
        (along, across), [m]: along > 0 ahead of the origin; across > 0 to the ray's left in image axes.
    """
    d = ray_directions(np.array([angle]))[0]
    rel = np.asarray(point, dtype=float).reshape(2) - np.asarray(origin, dtype=float).reshape(2)
    return float(rel @ d), float(d[0] * rel[1] - d[1] * rel[0])


def merge_rays(origins: np.ndarray, angles: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One ray per viewpoint: sightings whose origins lie within ``radius`` of a viewpoint's first one are merged.

    Rays from one spot only cross at that spot, so many of them (the robot turning, or standing
    while the bearing jitters) would pull a least-squares point onto the robot; merged, they
    give one bearing from there and leave the range to the prior or to other viewpoints.

    Args:
        origins: where the robot stood at each sighting, shape (k, 2), [m].
        angles: image angle of each ray, shape (k,), [rad].
        radius: sightings this near a viewpoint belong to it, [m].

    Returns:
        (origins, angles, counts): the mean origin and circular mean angle of each viewpoint,
        shapes (v, 2) and (v,), and its number of sightings, shape (v,).
    """
    p = np.asarray(origins, dtype=float).reshape(-1, 2)
    a = np.asarray(angles, dtype=float).reshape(-1)
    label = np.full(len(p), -1)
    firsts: list[int] = []
    for i in range(len(p)):
        for v, j in enumerate(firsts):
            if np.hypot(*(p[i] - p[j])) <= radius:
                label[i] = v
                break
        else:
            label[i] = len(firsts)
            firsts.append(i)
    v = len(firsts)
    counts = np.bincount(label, minlength=v).astype(float)
    mean_p = np.stack([np.bincount(label, p[:, 0], v), np.bincount(label, p[:, 1], v)], axis=1) / np.maximum(
        counts, 1.0)[:, None]
    mean_a = np.arctan2(np.bincount(label, np.sin(a), v), np.bincount(label, np.cos(a), v))
    return mean_p, mean_a, counts


def locate_from_bearings(origins: np.ndarray, angles: np.ndarray, prior: np.ndarray, prior_sigma: float,
                         bearing_sigma: float, min_sigma: float) -> np.ndarray:
    """The floor point nearest to every sighting ray, drawn towards a prior (weighted least squares).

    Each sighting is a ray from where the robot stood along the direction it saw the object in
    (its heading plus the head-image bearing). The point x minimizes
    sum_i (n_i . (x - p_i))^2 / s_i^2 + |x - prior|^2 / prior_sigma^2, with n_i the ray's normal and
    s_i = max(min_sigma, r_i * bearing_sigma) its sideways spread at the prior's range r_i, so
    rays that cross fix the point and a single ray (or parallel ones) leave its range to the prior.

    Args:
        origins: where the robot stood at each sighting, shape (k, 2), [m] (k may be 0).
        angles: image angle of each ray, shape (k,), [rad].
        prior: where the object was believed to be before (e.g. the target node), shape (2,), [m].
        prior_sigma: spread of the prior, [m] (> 0).
        bearing_sigma: spread of a bearing, [rad].
        min_sigma: smallest sideways spread of a ray, [m] (> 0).

    Returns:
        The object's position, shape (2,), [m].
    """
    p = np.asarray(origins, dtype=float).reshape(-1, 2)
    prior = np.asarray(prior, dtype=float).reshape(2)
    d = ray_directions(angles)
    n = np.stack([-d[:, 1], d[:, 0]], axis=1)  # normals, shape (k, 2)
    r = np.hypot(*(prior - p).T) if len(p) else np.zeros(0)
    w = 1.0 / np.maximum(min_sigma, r * bearing_sigma) ** 2
    a = np.einsum("k,ki,kj->ij", w, n, n) + np.eye(2) / prior_sigma**2
    b = np.einsum("k,ki,k->i", w, n, np.einsum("ki,ki->k", n, p)) + prior / prior_sigma**2
    return np.linalg.solve(a, b)


def free_floor_points(positions: np.ndarray, edges: np.ndarray, weights: np.ndarray, min_weight: float,
                      spacing: float) -> np.ndarray:
    """Points on the map's free floor: its connected neurons and points every ``spacing`` along its connections.

    The map's neurons and connections lie where the person walked (Eqs. 1-12), so they trace
    the free floor round the furniture; connections the reflex lowered below ``min_weight``
    (Eqs. 37-38: the robot was blocked there) are left out, and so are neurons left without one.

    Args:
        positions: neuron positions, shape (m, 2), [px] or [m].
        edges: connections, shape (e, 2), neuron indices.
        weights: connection weights c, shape (e,), [1].
        min_weight: connections with a lower weight are left out, [1].
        spacing: largest distance between points along a connection, in the unit of ``positions`` (> 0).

    Returns:
        The points, shape (n, 2), in the unit of ``positions``: the kept neurons first (all of them
        when no connection is kept).
    """
    pos = np.asarray(positions, dtype=float).reshape(-1, 2)
    e = np.asarray(edges, dtype=int).reshape(-1, 2)[np.asarray(weights, dtype=float).reshape(-1) >= min_weight]
    if len(e) == 0:
        return pos
    a, b = pos[e[:, 0]], pos[e[:, 1]]
    steps = np.maximum(1, np.ceil(np.hypot(*(b - a).T) / spacing).astype(int))
    owner = np.repeat(np.arange(len(e)), steps - 1)  # one row per inner point
    first = np.cumsum(steps - 1) - (steps - 1)  # each connection's first row
    frac = (np.arange(len(owner)) - first[owner] + 1) / steps[owner]
    inner = a[owner] + frac[:, None] * (b[owner] - a[owner])
    return np.vstack([pos[np.unique(e)], inner])


def rank_approach_points(points: np.ndarray, obj: np.ndarray, tried: np.ndarray, exclude_m: float,
                         min_standoff_m: float, seen_from: np.ndarray | None = None,
                         side_m: float = 0.0) -> np.ndarray:
    """Free-floor points to walk to for reaching an object, nearest to the object first.

    The free floor nearest to an object on a piece of furniture is beside the side of the
    furniture nearest to the object, so ranking by floor distance d picks that side. An object
    may be recognizable from one side only (a book's cover), and the grasp needs it confirmed
    in the head image, so with ``seen_from`` (the direction from the object to where it was
    seen) a point on another side costs more: d + side_m * (1 - cos a) / 2, a the angle between
    the point's direction from the object and ``seen_from`` (the far side costs ``side_m``
    more). Points nearer than ``min_standoff_m`` to the object (on its support, where the map
    drifted) and points within ``exclude_m`` of one already tried are left out.

    Args:
        points: candidate floor points, shape (n, 2), [m].
        obj: the object's floor position, shape (2,), [m].
        tried: approach points already tried, shape (j, 2), [m] (j may be 0).
        exclude_m: radius round a tried point, [m].
        min_standoff_m: nearest a candidate may be to the object, [m].
        seen_from: unit direction from the object towards where it was seen, shape (2,), or None.
        side_m: the far side's extra cost, [m].

    Returns:
        Indices into ``points``, best first, shape (q,) (q may be 0).
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    rel = pts - np.asarray(obj, dtype=float).reshape(2)
    d = np.hypot(*rel.T)
    cost = d.copy()
    if seen_from is not None and side_m > 0.0:
        cos = rel @ np.asarray(seen_from, dtype=float).reshape(2) / np.maximum(d, 1e-9)
        cost += side_m * 0.5 * (1.0 - cos)
    ok = d >= min_standoff_m
    t = np.asarray(tried, dtype=float).reshape(-1, 2)
    if len(t):
        near_tried = np.hypot(pts[:, None, 0] - t[None, :, 0], pts[:, None, 1] - t[None, :, 1]).min(axis=1)
        ok &= near_tried >= exclude_m
    idx = np.flatnonzero(ok)
    return idx[np.argsort(cost[idx], kind="stable")]


def seen_direction(obj: np.ndarray, origins: np.ndarray) -> np.ndarray | None:
    """Unit direction from an object towards where it was seen from (the mean of the unit directions).

    Args:
        obj: the object's floor position, shape (2,), [m].
        origins: where the robot stood at the sightings, shape (k, 2), [m].

    Returns:
        Shape (2,), or None without sightings or when they surround the object evenly.
    """
    rel = np.asarray(origins, dtype=float).reshape(-1, 2) - np.asarray(obj, dtype=float).reshape(2)
    n = np.hypot(*rel.T)
    rel = rel[n > 1e-9] / n[n > 1e-9, None]
    if len(rel) == 0:
        return None
    m = rel.mean(axis=0)
    norm = float(np.hypot(*m))
    return m / norm if norm > 1e-6 else None


def in_reach_cone(bearing: float, cone: float) -> bool:
    """Whether a bearing lies within the hand's reach cone straight ahead.

    Args:
        bearing: the object's direction, counter-clockwise from straight ahead, [rad].
        cone: half-width of the cone, [rad].
    """
    return bool(np.isfinite(bearing) and abs(bearing) <= cone)


def stalled(times: np.ndarray, distances: np.ndarray, window_s: float, min_progress_m: float) -> bool:
    """Whether a walk has stopped getting nearer its goal: the nearest distance so far shrank by less
    than ``min_progress_m`` over the last ``window_s``.

    A walk held in one place (the sonar reflex and the navigation taking turns, or a goal behind
    furniture the map leads into) keeps its nearest distance; a detour may walk away for a while,
    but over a long enough window it gets nearer than before. Without ``window_s`` of history
    (or with no finite distance before the window) nothing is stalled yet.

    Args:
        times: when each distance was measured, shape (k,), increasing, [s].
        distances: the robot's distance to the goal, shape (k,), [m] (nan where unknown).
        window_s: the window, [s] (> 0).
        min_progress_m: least shrinking of the nearest distance over the window, [m].

    Returns:
        True when stalled.
    """
    t = np.asarray(times, dtype=float).reshape(-1)
    d = np.asarray(distances, dtype=float).reshape(-1)
    if len(t) == 0 or t[-1] - t[0] < window_s:
        return False
    before = d[t <= t[-1] - window_s]
    before = before[np.isfinite(before)]
    finite = d[np.isfinite(d)]
    if len(before) == 0:
        return False
    return bool(before.min() - finite.min() < min_progress_m)

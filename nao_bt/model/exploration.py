"""Learning the map from the robot's own walking: when to sample, when the map stopped growing, where is new."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from nao_bt.conventions import wrap_angle
from nao_bt.errors import ConfigError
from nao_bt.model.map_growth import GrowthWatch, check_growth_fields


@dataclass(frozen=True)
class RobotLearningConfig:
    """Learning the map from the robot's tracked positions (beyond the paper, its future work).

    Attributes:
        sample_spacing_px: a robot position is learned only once the estimate moved this far from the
            last one learned, [px]. The person walks 0.6-1.2 m/s, about 2.5-5 px between 10 Hz frames;
            the robot walks 0.1 m/s (0.4 px per frame), so at every frame a neuron wins some 40 times
            per pass and its other edges age past age_m (Eq. 12) while the robot turns on the spot:
            learned from every frame, a recorded walk gave a chain (mean degree 1.9), with 2 px a mesh
            (mean degree 4.0, docs/robot_map.md). 2 px is about the slowest walking person's spacing.
        quiet_seconds: the map counts as no longer growing once it gained no neuron and no walked
            connection (one whose action weights got their first transition, Eqs. 15-20) for this much
            tracked time, [s] (time during which the ceiling camera saw the robot confidently) ...
        track_cell_px: ... and the robot's own track, counted in square cells of this side, [px], ...
        track_growth: ... grew by at most this fraction of its cells over the last quiet_seconds, [1].
        min_neurons: never done with fewer neurons than this, [neurons].
    """

    sample_spacing_px: float = 2.0  # [px]
    quiet_seconds: float = 60.0  # [s]
    track_cell_px: float = 20.0  # [px] (the GWR's sigma)
    track_growth: float = 0.02  # [1]
    min_neurons: int = 10  # [neurons]

    def __post_init__(self) -> None:
        n = type(self).__name__
        v = self.sample_spacing_px
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0.0:
            raise ConfigError(f"{n}.sample_spacing_px: expected a finite number >= 0, got {v!r}")
        check_growth_fields(n, self.quiet_seconds, self.track_cell_px, self.track_growth, self.min_neurons)


class RobotMapLearner:
    """Feeds the robot's tracked positions to a map (observe_robot) and decides when the map stopped growing.

    Each call of ``step`` stands for one new ceiling image. While the robot is tracked, the time
    since the previous tracked image counts as walking time, the position's track cell is marked,
    and the position is learned once it lies ``sample_spacing_px`` from the last one learned. A
    call without a position (robot not tracked) ends the track: the map forgets the last winner,
    so no transition is learned across the gap. The map grows when a sample inserts a neuron or
    raises the number of walked connections (SensorimotorMap.walked_connections) above what it
    was after the previous sample. ``stopped`` is the stop rule: at least ``min_neurons`` neurons,
    no growth for ``quiet_seconds`` of walking time, and the track's cells grew by at most
    ``track_growth`` (relative) over those seconds.

    Attributes:
        config: the parameters.
        watch: the tracked time, the time of the last growth and the track's cells (map_growth.GrowthWatch).
        walked_s: tracked time so far, [s].
        last_growth_s: walking time the map last grew (0 at the start), [s].
        samples: positions learned.
        insertions: neurons inserted by those samples.
        walked: walked connections after the last sample.
        cells: track cells the robot's estimate has been in, (column, row) pairs.
        last_xi: the last position learned, shape (2,), [px], or None (start, or after a gap).
        last_t: time of the previous tracked image, [s], or None after a gap.
    """

    def __init__(self, config: RobotLearningConfig | None = None) -> None:
        self.config = config if config is not None else RobotLearningConfig()
        self.watch = GrowthWatch(self.config.track_cell_px)
        self.samples = 0
        self.insertions = 0
        self.walked = -1
        self.last_xi: np.ndarray | None = None

    def __repr__(self) -> str:
        return (f"RobotMapLearner(walked={self.walked_s:.1f} s, samples={self.samples}, insertions={self.insertions}, "
                f"quiet={self.quiet_s:.1f} s, cells={len(self.cells)})")

    @property
    def walked_s(self) -> float:
        """Tracked time so far, [s]."""
        return self.watch.walked_s

    @property
    def last_growth_s(self) -> float:
        """Walking time the map last grew (0 at the start), [s]."""
        return self.watch.last_growth_s

    @property
    def cells(self) -> set[tuple[int, int]]:
        """Track cells the robot's estimate has been in, (column, row) pairs."""
        return self.watch.cells

    @property
    def last_t(self) -> float | None:
        """Time of the previous tracked image, [s], or None after a gap."""
        return self.watch.last_t

    def step(self, smap: Any, xi: np.ndarray | None, t: float) -> Any:
        """One ceiling image: learn the robot's position if it moved far enough, or end the track.

        Args:
            smap: the SensorimotorMap to grow (its observe_robot and forget_robot).
            xi: the robot's position, shape (2,), [px], or None when it is not tracked.
            t: the image's time, [s].

        Returns:
            The gwr.GWRStep of the learned sample, or None (no sample).
        """
        if xi is None:
            smap.forget_robot()
            self.watch.see(None, t)
            self.last_xi = None
            return None
        xi = np.asarray(xi, dtype=float).reshape(2)
        self.watch.see(xi, t)
        if self.last_xi is not None and math.hypot(*(xi - self.last_xi)) < self.config.sample_spacing_px:
            return None
        step = smap.observe_robot(xi)
        self.last_xi = xi
        self.samples += 1
        walked = int(np.count_nonzero(smap.walked_connections()))
        if step.inserted or walked > self.walked:
            self.watch.grew()
        self.insertions += int(step.inserted)
        self.walked = walked
        return step

    @property
    def quiet_s(self) -> float:
        """Walking time since the map last grew (a neuron, or a walked connection), [s]."""
        return self.watch.quiet_s

    def cells_at(self, walked_s: float) -> int:
        """Track cells marked up to a walking time, [cells] (0 before the first)."""
        return self.watch.cells_at(walked_s)

    @property
    def track_growth(self) -> float:
        """Relative growth of the track's cells over the last quiet_seconds of walking, [1] (inf from none)."""
        return self.watch.track_growth(self.config.quiet_seconds)

    def stopped(self, n_neurons: int) -> bool:
        """The stop rule: enough neurons, no growth for quiet_seconds of walking, the track no longer growing."""
        cfg = self.config
        return self.watch.settled(n_neurons, cfg.min_neurons, cfg.quiet_seconds, cfg.track_growth)


def ray_points(origin: np.ndarray, angles: np.ndarray, length: float, n: int) -> np.ndarray:
    """Points along rays from an origin: n points at length / n, 2 length / n, ..., length.

    Args:
        origin: the start, shape (2,), in image axes (x right, y down), [m].
        angles: ray directions as image angles (from +y towards +x), shape (k,), [rad].
        length: ray length, [m].
        n: points per ray, [1].

    Returns:
        Shape (k, n, 2), [m].
    """
    a = np.asarray(angles, dtype=float).reshape(-1, 1)
    d = length * np.arange(1, n + 1) / n
    return np.asarray(origin, dtype=float).reshape(1, 1, 2) + np.stack([np.sin(a) * d, np.cos(a) * d], axis=-1)


def familiarity(points: np.ndarray, neurons: np.ndarray, counters: np.ndarray, h0: float, width: float,
                counter_weight: float = 0.5) -> np.ndarray:
    """How well known the floor at each point is: max_i exp(-d_i^2 / (2 width^2)) (1 - counter_weight h_i / h0).

    A point far from every neuron is unknown (0); near a neuron it is known, more so the more often
    the neuron won (its firing counter h_i fell from h0 towards mu h0, Eqs. 10-11).

    Args:
        points: where to ask, shape (..., 2), [m] (or [px], in the neurons' units).
        neurons: neuron positions, shape (m, 2), same units.
        counters: firing counters h_i, shape (m,), [1].
        h0: a new neuron's counter, [1].
        width: the Gaussian's width, same units as the points.
        counter_weight: how much an unhabituated neuron counts as less known, in [0, 1], [1].

    Returns:
        Shape (...), in [0, 1].
    """
    pts = np.asarray(points, dtype=float)
    pos = np.asarray(neurons, dtype=float).reshape(-1, 2)
    if pos.shape[0] == 0:
        return np.zeros(pts.shape[:-1])
    known = 1.0 - counter_weight * np.clip(np.asarray(counters, dtype=float) / h0, 0.0, 1.0)
    d2 = ((pts[..., None, :] - pos) ** 2).sum(-1)
    return (np.exp(-d2 / (2.0 * width * width)) * known).max(axis=-1)


def free_points(points: np.ndarray, obstacles: np.ndarray, clearance: float) -> np.ndarray:
    """Which ray points lie before the first one within ``clearance`` of a remembered obstacle.

    Args:
        points: ray points, shape (k, n, 2), [m], nearest first along each ray.
        obstacles: obstacle points, shape (q, 2), [m].
        clearance: how near an obstacle a point is blocked, [m].

    Returns:
        Shape (k, n), bool: True up to (not including) a ray's first blocked point.
    """
    pts = np.asarray(points, dtype=float)
    obs = np.asarray(obstacles, dtype=float).reshape(-1, 2)
    if obs.shape[0] == 0:
        return np.ones(pts.shape[:2], dtype=bool)
    d2 = ((pts[:, :, None, :] - obs) ** 2).sum(-1).min(axis=-1)
    blocked = d2 <= clearance * clearance
    return np.cumsum(blocked, axis=1) == 0


def novelty_scores(origin: np.ndarray, angles: np.ndarray, heading: float, neurons: np.ndarray,
                   counters: np.ndarray, h0: float, obstacles: np.ndarray, length: float, n: int, width: float,
                   clearance: float, turn_cost: float, open_weight: float = 0.0,
                   unwalked: np.ndarray | None = None, unwalked_weight: float = 0.0) -> np.ndarray:
    """Score of each heading for walking into new floor: unknown floor reachable along it, open floor, turning.

    score_k = (1 / n) sum over the free points p of ray k of (novelty(p) + open_weight)
    - turn_cost |wrap(angle_k - heading)| / pi, the free points being those before the first one within
    ``clearance`` of a remembered obstacle; novelty(p) = max(1 - familiarity(p), unwalked_weight
    max_j exp(-|p - u_j|^2 / (2 width^2))), u_j the midpoints of connections not walked yet. Unknown
    floor comes first, then connections the robot has not walked along; where everything in reach
    is known, ``open_weight`` leads towards the longest free way (out of a pocket).

    Args:
        origin: the robot's position, shape (2,), [m] (floor offsets in image axes).
        angles: candidate headings, image angles, shape (k,), [rad].
        heading: the robot's heading O^p, image angle, [rad]; nan: no turning cost.
        neurons: neuron positions, shape (m, 2), [m].
        counters: their firing counters, shape (m,), [1].
        h0: a new neuron's counter, [1].
        obstacles: remembered obstacle points, shape (q, 2), [m].
        length: how far ahead to look, [m].
        n: points per ray, [1].
        width: familiarity width, [m].
        clearance: obstacle clearance, [m].
        turn_cost: score lost for turning round (pi), [1].
        open_weight: score of a free point besides its novelty, [1].
        unwalked: midpoints of the connections not walked yet, shape (u, 2), [m], or None.
        unwalked_weight: novelty of floor on such a connection, [1].

    Returns:
        Shape (k,), [1]; the best heading has the largest score.
    """
    pts = ray_points(origin, angles, length, n)
    novel = 1.0 - familiarity(pts, neurons, counters, h0, width)
    if unwalked is not None and np.asarray(unwalked).size and unwalked_weight > 0.0:
        mids = np.asarray(unwalked, dtype=float).reshape(-1, 2)
        near = np.exp(-((pts[..., None, :] - mids) ** 2).sum(-1) / (2.0 * width * width)).max(axis=-1)
        novel = np.maximum(novel, unwalked_weight * near)
    free = free_points(pts, obstacles, clearance)
    score = ((novel + open_weight) * free).sum(axis=1) / n
    if math.isfinite(heading):
        turn = np.abs(wrap_angle(np.asarray(angles, dtype=float) - heading))
        score = score - turn_cost * turn / np.pi
    return score


class ObstacleMemory:
    """Where the sonars saw something, less where the robot's own body has been (floor offsets, image axes, [m]).

    A sonar reading d says something lies d away somewhere across the sonar's cone, so a reading
    stores points at d across the cone. The robot's own track proves the floor under its body free:
    a point within ``body_radius`` of a track point is dropped (when stored after the track passed
    there, or when the track passes it later), so a way the robot walked is never blocked by a
    reading taken at an angle.

    Attributes:
        body_radius: the robot's half width and a margin, [m].
        spacing: points (obstacle and track) nearer than this to a stored one are not stored again, [m].
        obstacles: obstacle points, shape (q, 2), [m].
        track: the robot's positions, at least ``spacing`` apart, shape (t, 2), [m].
    """

    def __init__(self, body_radius: float = 0.15, spacing: float = 0.1) -> None:
        self.body_radius = float(body_radius)
        self.spacing = float(spacing)
        self.obstacles = np.zeros((0, 2))
        self.track = np.zeros((0, 2))

    def __repr__(self) -> str:
        return f"ObstacleMemory({self.obstacles.shape[0]} obstacle points, {self.track.shape[0]} track points)"

    @staticmethod
    def _far(points: np.ndarray, stored: np.ndarray, radius: float) -> np.ndarray:
        """Which of points (p, 2) lie farther than radius from every stored point (s, 2)."""
        if stored.shape[0] == 0 or points.shape[0] == 0:
            return np.ones(points.shape[0], dtype=bool)
        d2 = ((points[:, None, :] - stored[None, :, :]) ** 2).sum(-1).min(axis=1)
        return d2 > radius * radius

    def walked(self, here: np.ndarray) -> None:
        """The robot stands at ``here`` (shape (2,), [m]): extend the track, drop obstacle points under its body."""
        p = np.asarray(here, dtype=float).reshape(1, 2)
        if self._far(p, self.track, self.spacing)[0]:
            self.track = np.vstack([self.track, p])
        if self.obstacles.shape[0]:
            self.obstacles = self.obstacles[self._far(self.obstacles, p, self.body_radius)]

    def saw(self, here: np.ndarray, directions: np.ndarray, distance: float) -> int:
        """Store obstacle points ``distance`` away from ``here`` along ``directions``.

        Args:
            here: the robot's position, shape (2,), [m].
            directions: image angles across the sonar's cone, shape (k,), [rad].
            distance: the reading, [m].

        Returns:
            How many new points were stored.
        """
        a = np.asarray(directions, dtype=float).reshape(-1)
        pts = np.asarray(here, dtype=float).reshape(1, 2) + distance * np.stack([np.sin(a), np.cos(a)], axis=1)
        pts = pts[self._far(pts, self.track, self.body_radius)]
        added = 0
        for p in pts:
            if self._far(p.reshape(1, 2), self.obstacles, self.spacing)[0]:
                self.obstacles = np.vstack([self.obstacles, p])
                added += 1
        return added

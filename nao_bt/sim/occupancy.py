"""Occupancy grid of the room floor inflated by a clearance radius, with shortest paths on it."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable, Sequence

import numpy as np
from scipy import ndimage
from scipy.sparse import coo_matrix, csr_matrix
from scipy.sparse.csgraph import dijkstra

from nao_bt.errors import ConfigError

#: Clearance that closes the paper's 25 cm sofa / tea-table gap for the Nao (0.28 m wide robot), [m].
ROBOT_CLEARANCE: float = 0.17
#: Clearance of a person squeezing through tight spots, [m]. 0.09 rather than 0.10: a 25 cm gap then leaves a
#: 7 cm free band, wider than a 5 cm cell in every orientation, so the gap is open whatever the grid alignment.
PERSON_CLEARANCE: float = 0.09

# The 8 neighbour offsets (dx, dy) in cells; the first four are enough to build an undirected graph.
_HALF_OFFSETS: tuple[tuple[int, int], ...] = ((1, 0), (0, 1), (1, 1), (1, -1))


@dataclass(frozen=True)
class RectFootprint:
    """An oriented rectangle on the floor (a piece of furniture seen from above).

    Attributes:
        cx: centre x, [m].
        cy: centre y, [m].
        sx: full size along the rectangle's own x axis, [m].
        sy: full size along the rectangle's own y axis, [m].
        yaw: rotation of the rectangle's x axis from world +X, counter-clockwise, [rad].
    """

    cx: float  # [m]
    cy: float  # [m]
    sx: float  # [m]
    sy: float  # [m]
    yaw: float = 0.0  # [rad]


@dataclass(frozen=True)
class CircleFootprint:
    """A disc on the floor (a round table, a plant pot).

    Attributes:
        cx: centre x, [m].
        cy: centre y, [m].
        r: radius, [m].
    """

    cx: float  # [m]
    cy: float  # [m]
    r: float  # [m]


@dataclass(frozen=True)
class OccupancyConfig:
    """How fine the grid is and how far from furniture and walls a cell must be to count as free.

    Attributes:
        resolution: cell edge length, [m].
        clearance: a cell is free when its centre is more than this far from every footprint and wall, [m].
    """

    resolution: float = 0.05  # [m]
    clearance: float = ROBOT_CLEARANCE  # [m]


def _as_rect(r: RectFootprint | Sequence[float], i: int) -> RectFootprint:
    rect = r if isinstance(r, RectFootprint) else RectFootprint(*(float(v) for v in r))
    if not (rect.sx > 0 and rect.sy > 0):
        raise ValueError(f"occupancy rectangles[{i}]: sizes sx, sy must be > 0, got {rect.sx}, {rect.sy}")
    return rect


def _as_circle(c: CircleFootprint | Sequence[float], i: int) -> CircleFootprint:
    circ = c if isinstance(c, CircleFootprint) else CircleFootprint(*(float(v) for v in c))
    if not circ.r > 0:
        raise ValueError(f"occupancy circles[{i}]: radius r must be > 0, got {circ.r}")
    return circ


def rect_distance(points: np.ndarray, rect: RectFootprint) -> np.ndarray:
    """Euclidean distance from points to an oriented rectangle (0 inside it).

    Args:
        points: positions, shape (n, 2), [m].
        rect: the rectangle.

    Returns:
        Distances, shape (n,), [m].
    """
    c, s = math.cos(rect.yaw), math.sin(rect.yaw)
    dx = points[:, 0] - rect.cx
    dy = points[:, 1] - rect.cy
    lx = np.abs(c * dx + s * dy) - 0.5 * rect.sx
    ly = np.abs(-s * dx + c * dy) - 0.5 * rect.sy
    return np.hypot(np.maximum(lx, 0.0), np.maximum(ly, 0.0))


class OccupancyGrid:
    """Boolean free-space grid of a rectangular room for a body of a given clearance radius.

    The room floor spans x in [-W/2, W/2], y in [-D/2, D/2]. Cell (ix, iy) covers
    x in [-W/2 + ix*res, -W/2 + (ix+1)*res) and likewise in y; arrays are indexed [iy, ix].
    A cell is free when the exact distance from its centre to every footprint and to the walls
    is larger than the clearance. Paths are 8-connected through free cells (diagonal steps are
    allowed even past a blocked corner: the clearance is already in the free test).

    Attributes:
        room_size: (W, D), [m].
        resolution: cell edge, [m].
        clearance: inflation radius, [m].
        shape: (ny, nx), [cells].
        free: free cells, shape (ny, nx), bool (a copy; the grid itself never changes).
    """

    def __init__(
        self,
        room_size: tuple[float, float],
        rectangles: Iterable[RectFootprint | Sequence[float]] = (),
        circles: Iterable[CircleFootprint | Sequence[float]] = (),
        config: OccupancyConfig | None = None,
    ) -> None:
        """Rasterize the footprints.

        Args:
            room_size: room width W (along x) and depth D (along y), [m].
            rectangles: oriented rectangles (cx, cy, sx, sy, yaw) in [m, m, m, m, rad].
            circles: discs (cx, cy, r) in [m].
            config: resolution and clearance; defaults to the robot's clearance.
        """
        cfg = config if config is not None else OccupancyConfig()
        w, d = (float(v) for v in room_size)
        if not (w > 0 and d > 0):
            raise ValueError(f"occupancy room_size: both sides must be > 0, got {room_size}")
        if not cfg.resolution > 0:
            raise ValueError(f"occupancy resolution must be > 0, got {cfg.resolution}")
        if cfg.clearance < 0:
            raise ValueError(f"occupancy clearance must be >= 0, got {cfg.clearance}")
        self.room_size: tuple[float, float] = (w, d)
        self.resolution: float = float(cfg.resolution)
        self.clearance: float = float(cfg.clearance)
        self._rects = tuple(_as_rect(r, i) for i, r in enumerate(rectangles))
        self._circles = tuple(_as_circle(c, i) for i, c in enumerate(circles))
        nx = int(math.ceil(w / self.resolution - 1e-9))
        ny = int(math.ceil(d / self.resolution - 1e-9))
        self.shape: tuple[int, int] = (ny, nx)
        self._origin = np.array([-0.5 * w, -0.5 * d])
        centres = self.cell_to_world(np.stack(np.meshgrid(np.arange(nx), np.arange(ny)), -1).reshape(-1, 2))
        dist = np.minimum.reduce(
            [
                centres[:, 0] + 0.5 * w,
                0.5 * w - centres[:, 0],
                centres[:, 1] + 0.5 * d,
                0.5 * d - centres[:, 1],
            ]
        )
        for rect in self._rects:
            dist = np.minimum(dist, rect_distance(centres, rect))
        for circ in self._circles:
            dist = np.minimum(dist, np.hypot(centres[:, 0] - circ.cx, centres[:, 1] - circ.cy) - circ.r)
        self._dist = dist.reshape(ny, nx)
        self._free = self._dist > self.clearance
        self._graph: csr_matrix | None = None
        self._node_of: np.ndarray | None = None
        self._cell_of: np.ndarray | None = None
        self._labels: np.ndarray | None = None

    def __repr__(self) -> str:
        return (
            f"OccupancyGrid(room={self.room_size[0]:.2f}x{self.room_size[1]:.2f} m, res={self.resolution} m, "
            f"clearance={self.clearance} m, shape={self.shape}, free={self.free_fraction:.1%})"
        )

    # ----------------------------------------------------------------- coordinates
    def world_to_cell(self, xy: np.ndarray) -> np.ndarray:
        """Cell indices containing world points (may lie outside the grid).

        Args:
            xy: positions, shape (n, 2), [m].

        Returns:
            Indices (ix, iy), shape (n, 2), int.
        """
        p = np.asarray(xy, dtype=float).reshape(-1, 2)
        return np.floor((p - self._origin) / self.resolution).astype(np.int64)

    def cell_to_world(self, cells: np.ndarray) -> np.ndarray:
        """Centres of cells.

        Args:
            cells: indices (ix, iy), shape (n, 2), int.

        Returns:
            Positions, shape (n, 2), [m].
        """
        c = np.asarray(cells, dtype=float).reshape(-1, 2)
        return self._origin + (c + 0.5) * self.resolution

    def _inside(self, cells: np.ndarray) -> np.ndarray:
        ny, nx = self.shape
        return (cells[:, 0] >= 0) & (cells[:, 0] < nx) & (cells[:, 1] >= 0) & (cells[:, 1] < ny)

    # ----------------------------------------------------------------- queries
    @property
    def free(self) -> np.ndarray:
        """Free cells, shape (ny, nx), bool, indexed [iy, ix] (a copy)."""
        return self._free.copy()

    @property
    def distance_field(self) -> np.ndarray:
        """Distance from each cell centre to the nearest footprint or wall, shape (ny, nx), [m] (a copy)."""
        return self._dist.copy()

    @property
    def free_fraction(self) -> float:
        """Fraction of the room's cells that are free, [1]."""
        return float(self._free.mean())

    def is_free(self, xy: np.ndarray) -> np.ndarray:
        """Whether world points fall in free cells (points outside the room are not free).

        Args:
            xy: positions, shape (n, 2) or (2,), [m].

        Returns:
            Shape (n,) bool, or a bool for a single point.
        """
        arr = np.asarray(xy, dtype=float)
        cells = self.world_to_cell(arr)
        ok = self._inside(cells)
        out = np.zeros(len(cells), dtype=bool)
        out[ok] = self._free[cells[ok, 1], cells[ok, 0]]
        return bool(out[0]) if arr.ndim == 1 else out

    def segment_free(self, a: np.ndarray, b: np.ndarray) -> bool:
        """Whether the straight segment from a to b stays in free cells (sampled every res/2).

        Args:
            a: start, shape (2,), [m].
            b: end, shape (2,), [m].

        Returns:
            True when every sample is free.
        """
        return bool(self._segments_free(np.asarray(a, float), np.asarray(b, float).reshape(1, 2))[0])

    def _segments_free(self, a: np.ndarray, ends: np.ndarray) -> np.ndarray:
        """Free test of the segments from one point a to many ends, shape (m,) bool."""
        length = float(np.max(np.hypot(*(ends - a).T))) if len(ends) else 0.0
        k = max(2, int(math.ceil(length / (0.5 * self.resolution))) + 1)
        t = np.linspace(0.0, 1.0, k)
        pts = a + (ends - a)[:, None, :] * t[None, :, None]
        return self.is_free(pts.reshape(-1, 2)).reshape(len(ends), k).all(axis=1)

    def _component_labels(self) -> np.ndarray:
        if self._labels is None:
            self._labels, _ = ndimage.label(self._free, structure=np.ones((3, 3), dtype=bool))
        return self._labels

    def reachable_mask(self, xy: np.ndarray) -> np.ndarray:
        """Free cells connected (8-neighbourhood) to the cell of a point.

        Args:
            xy: position, shape (2,), [m].

        Returns:
            Shape (ny, nx) bool; all False when the point's cell is not free.
        """
        cell = self.world_to_cell(xy)[0]
        if not (self._inside(cell[None])[0] and self._free[cell[1], cell[0]]):
            return np.zeros(self.shape, dtype=bool)
        labels = self._component_labels()
        return labels == labels[cell[1], cell[0]]

    def nearest_free(self, xy: np.ndarray) -> np.ndarray:
        """Centre of the free cell nearest to a point (the point's own cell when free).

        Args:
            xy: position, shape (2,), [m].

        Returns:
            Position, shape (2,), [m].

        Raises:
            ConfigError: the grid has no free cell at all.
        """
        if not self._free.any():
            raise ConfigError(f"{self!r} has no free cell")
        p = np.asarray(xy, dtype=float).reshape(2)
        if self.is_free(p):
            return self.cell_to_world(self.world_to_cell(p))[0]
        iy, ix = np.nonzero(self._free)
        centres = self.cell_to_world(np.stack([ix, iy], 1))
        return centres[int(np.argmin(np.hypot(*(centres - p).T)))]

    def random_free_point(self, rng: np.random.Generator, reachable_from: np.ndarray | None = None) -> np.ndarray:
        """A uniformly drawn free cell centre.

        Args:
            rng: random generator.
            reachable_from: if given, draw only among cells connected to this position, shape (2,), [m].

        Returns:
            Position, shape (2,), [m].

        Raises:
            ConfigError: there is no candidate cell.
        """
        mask = self._free if reachable_from is None else self.reachable_mask(reachable_from)
        iy, ix = np.nonzero(mask)
        if len(ix) == 0:
            raise ConfigError(f"{self!r}: no free cell to draw from")
        k = int(rng.integers(len(ix)))
        return self.cell_to_world(np.array([[ix[k], iy[k]]]))[0]

    def coverage_fraction(self, points: np.ndarray, radius: float, mask: np.ndarray | None = None) -> float:
        """Fraction of the masked cells whose centre lies within a radius of any of the points.

        Args:
            points: visited positions, shape (n, 2), [m].
            radius: visiting radius, [m].
            mask: cells to count, shape (ny, nx) bool; defaults to the free cells.

        Returns:
            Covered fraction in [0, 1], [1].
        """
        m = self._free if mask is None else np.asarray(mask, dtype=bool)
        if not m.any():
            return 0.0
        cells = self.world_to_cell(np.asarray(points, dtype=float).reshape(-1, 2))
        cells = cells[self._inside(cells)]
        hit = np.zeros(self.shape, dtype=bool)
        hit[cells[:, 1], cells[:, 0]] = True
        if not hit.any():
            return 0.0
        # Distance from each cell centre to the nearest cell centre that holds a point; a point can sit
        # up to res/sqrt(2) off its own centre, which the tolerance below accepts.
        d = ndimage.distance_transform_edt(~hit) * self.resolution
        near = d <= radius + 0.5 * math.sqrt(2.0) * self.resolution
        return float((near & m).sum() / m.sum())

    # ----------------------------------------------------------------- graph search
    def _build_graph(self) -> None:
        ny, nx = self.shape
        flat_free = self._free.ravel()
        node_of = np.full(ny * nx, -1, dtype=np.int64)
        cell_of = np.flatnonzero(flat_free)
        node_of[cell_of] = np.arange(len(cell_of))
        rows, cols, wts = [], [], []
        iy, ix = np.divmod(cell_of, nx)
        for dx, dy in _HALF_OFFSETS:
            jx, jy = ix + dx, iy + dy
            ok = (jx >= 0) & (jx < nx) & (jy >= 0) & (jy < ny)
            tgt = np.full(len(cell_of), -1, dtype=np.int64)
            tgt[ok] = node_of[jy[ok] * nx + jx[ok]]
            ok &= tgt >= 0
            rows.append(np.flatnonzero(ok))
            cols.append(tgt[ok])
            wts.append(np.full(int(ok.sum()), self.resolution * math.hypot(dx, dy)))
        r, c, w = np.concatenate(rows), np.concatenate(cols), np.concatenate(wts)
        n = len(cell_of)
        self._graph = coo_matrix((w, (r, c)), shape=(n, n)).tocsr()
        self._node_of = node_of
        self._cell_of = cell_of

    def _snap(self, xy: np.ndarray) -> tuple[np.ndarray, int]:
        """Nearest free cell centre of a point and its graph node."""
        c = self.nearest_free(xy)
        cell = self.world_to_cell(c)[0]
        assert self._node_of is not None
        return c, int(self._node_of[cell[1] * self.shape[1] + cell[0]])

    def shortest_path(self, start_xy: np.ndarray, goal_xy: np.ndarray, shortcut: bool = True) -> np.ndarray | None:
        """Shortest 8-connected path through free cells, optionally straightened by line of sight.

        A start or goal outside free space is joined by a straight segment to its nearest free cell
        (an object on a table is reached at the table's edge). Dijkstra from scipy.sparse.csgraph.

        Args:
            start_xy: start, shape (2,), [m].
            goal_xy: goal, shape (2,), [m].
            shortcut: drop vertices that are visible from an earlier one (any-angle path).

        Returns:
            Waypoints from start_xy to goal_xy, shape (n, 2), [m]; None when no path connects them.
        """
        if self._graph is None:
            self._build_graph()
        assert self._graph is not None and self._cell_of is not None
        start = np.asarray(start_xy, dtype=float).reshape(2)
        goal = np.asarray(goal_xy, dtype=float).reshape(2)
        s_xy, s = self._snap(start)
        g_xy, g = self._snap(goal)
        labels = self._component_labels()
        cs, cg = self.world_to_cell(s_xy)[0], self.world_to_cell(g_xy)[0]
        if labels[cs[1], cs[0]] != labels[cg[1], cg[0]]:
            return None
        _, pred = dijkstra(self._graph, directed=False, indices=s, return_predecessors=True, min_only=False)
        nodes = [g]
        while nodes[-1] != s:
            prev = int(pred[nodes[-1]])
            if prev < 0:
                return None
            nodes.append(prev)
        nodes.reverse()
        flat = self._cell_of[np.asarray(nodes)]
        iy, ix = np.divmod(flat, self.shape[1])
        cells_xy = self.cell_to_world(np.stack([ix, iy], 1))
        pts = np.vstack([start, cells_xy, goal])
        # Drop duplicates (start inside its own snapped cell centre etc.).
        keep = np.ones(len(pts), dtype=bool)
        keep[1:] = np.hypot(*np.diff(pts, axis=0).T) > 1e-9
        pts = pts[keep]
        if len(pts) == 1:
            pts = np.vstack([pts, pts])
        return self._shortcut(pts) if shortcut else pts

    def _shortcut(self, pts: np.ndarray) -> np.ndarray:
        """Greedy line-of-sight straightening: from each kept vertex jump to the farthest visible one."""
        out = [0]
        i, n = 0, len(pts)
        while i < n - 1:
            cand = np.arange(i + 1, n)
            ok = self._segments_free(pts[i], pts[cand])
            ok[0] = True  # the next vertex is always reachable along the grid path
            j = int(cand[np.flatnonzero(ok)[-1]])
            out.append(j)
            i = j
        return pts[np.asarray(out)].copy()

    def path_length(self, start_xy: np.ndarray, goal_xy: np.ndarray) -> float:
        """Length of the straightened shortest path (the l of SPL).

        Args:
            start_xy: start, shape (2,), [m].
            goal_xy: goal, shape (2,), [m].

        Returns:
            Length, [m]; math.inf when unreachable.
        """
        path = self.shortest_path(start_xy, goal_xy, shortcut=True)
        if path is None:
            return math.inf
        return float(np.hypot(*np.diff(path, axis=0).T).sum())

    def path_length_to_region(self, start_xy: np.ndarray, goal_xy: np.ndarray, radius: float) -> float:
        """Length of the shortest path from a start to the success region: the free points within ``radius`` of a goal.

        The 8-connected shortest path (Dijkstra) runs from the start's cell to the nearest free cell
        whose centre lies within ``radius`` of the goal, and is straightened by line of sight (as
        ``shortest_path``); from each of its vertices whose straight line towards the goal is free
        up to the disc, the path may instead end where that line enters the disc (length to the
        vertex plus its distance to the goal minus ``radius``). The shortest of these is l (Habitat's SPL against
        the success region, not the goal's centre). A start within ``radius`` gives 0.

        Args:
            start_xy: start, shape (2,), [m].
            goal_xy: goal, shape (2,), [m].
            radius: success radius around the goal, [m] (>= 0).

        Returns:
            Length, [m]; math.inf when no free cell of the region is connected to the start (a
            region without free cells falls back to ``path_length`` to the goal).
        """
        start = np.asarray(start_xy, dtype=float).reshape(2)
        goal = np.asarray(goal_xy, dtype=float).reshape(2)
        if float(np.hypot(*(start - goal))) <= radius:
            return 0.0
        if self._graph is None:
            self._build_graph()
        assert self._graph is not None and self._cell_of is not None and self._node_of is not None
        cells_xy = self.cell_to_world(np.stack(np.divmod(self._cell_of, self.shape[1])[::-1], 1))
        in_region = np.hypot(*(cells_xy - goal).T) <= radius
        if not in_region.any():
            return self.path_length(start, goal)
        s_xy, s = self._snap(start)
        dist, pred = dijkstra(self._graph, directed=False, indices=s, return_predecessors=True)
        reach = np.where(in_region, dist, np.inf)
        end = int(np.argmin(reach))
        if not math.isfinite(float(reach[end])):
            return math.inf
        nodes = [end]
        while nodes[-1] != s:
            nodes.append(int(pred[nodes[-1]]))
        pts = np.vstack([start, cells_xy[np.asarray(nodes[::-1])]])
        keep = np.ones(len(pts), dtype=bool)
        keep[1:] = np.hypot(*np.diff(pts, axis=0).T) > 1e-9
        pts = self._shortcut(pts[keep]) if keep.sum() > 1 else pts[:1]
        along = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])
        to_goal = np.hypot(*(pts - goal).T)
        best = float(along[-1])
        for k in np.flatnonzero(along + to_goal - radius < best):  # only vertices whose straight leg could be shorter
            if to_goal[k] <= radius:
                best = min(best, float(along[k]))
                continue
            entry = goal + (pts[k] - goal) * (radius / to_goal[k])
            if self.segment_free(pts[k], entry):
                best = min(best, float(along[k] + to_goal[k] - radius))
        return best

    # ----------------------------------------------------------------- drawing
    def to_image(self, scale: int = 1) -> np.ndarray:
        """Picture of the grid, north up: free white, clearance band grey, footprints and walls black.

        Args:
            scale: pixels per cell edge, >= 1.

        Returns:
            RGB image, shape (ny*scale, nx*scale, 3), uint8.
        """
        if int(scale) < 1:
            raise ValueError(f"occupancy to_image scale must be >= 1, got {scale}")
        img = np.full(self.shape, 170, dtype=np.uint8)
        img[self._free] = 255
        img[self._dist <= 0.0] = 0
        img = np.repeat(np.repeat(img[::-1], int(scale), axis=0), int(scale), axis=1)
        return np.repeat(img[:, :, None], 3, axis=2)

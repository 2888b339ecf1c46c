"""Storage of the spatial memory: neurons, undirected edges, connection weights and per-direction action weights."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp


class Graph:
    """Neurons and edges in capacity-doubling preallocated arrays (amortized O(1) insertion).

    Neuron i has a position (x_i, y_i) in ceiling-image pixels and a firing counter h_i.
    An undirected edge is stored once, as a row with ends (i, j), i < j, an age, a connection
    weight c in [0, 1] (created at 1) and two rows of Sigma-Pi action weights: ``w_fwd`` for the
    transition i -> j and ``w_bwd`` for j -> i, each of length n_actions. Memory grows with the
    number of edges, never with n_actions * m^2.

    Positions are stored as rows (x, y, x^2 + y^2) so that the nearest-neuron search is one
    matrix-vector product (||v - xi||^2 = |v|^2 - 2 v.xi + |xi|^2). The live prefix of the arrays
    (``pos[:m]``, ``edge_ends[:E]``, ...) is public for the model's hot loops, which change
    positions only through set_position() (or the memoryviews of views(), keeping column 2 equal
    to x^2 + y^2) and the structure only through the methods below. Everyone else reads copies:
    positions(), edges(), weights(), ...

    Attributes:
        n_actions: action weights per directed edge (DNF neurons), [1].
        pos: neuron rows (x, y, x^2 + y^2), shape (capacity, 3), [px, px, px^2].
        h: firing counters, capacity >= m, [1].
        edge_ends: edge ends (i, j), i < j, shape (capacity, 2), int64.
        edge_age: edge ages, capacity >= E, int64, [steps].
        edge_c: connection weights, capacity >= E, in [0, 1].
        w_fwd, w_bwd: action weights, shape (capacity, n_actions), [1].
        nbr: per neuron, a dict neighbour -> edge row (the edge lookup).
        version: increases at every change of neurons, edges or connection weights.
    """

    def __init__(self, n_actions: int = 36, capacity: int = 64) -> None:
        """Create an empty graph.

        Args:
            n_actions: action weights per directed edge, [1].
            capacity: neurons preallocated (edges get 4 times as many), [1].
        """
        cap = max(int(capacity), 2)
        self.n_actions = int(n_actions)
        self.pos = np.zeros((cap, 3))
        self.h = np.zeros(cap)
        ecap = 4 * cap
        self.edge_ends = np.zeros((ecap, 2), dtype=np.int64)
        self.edge_age = np.zeros(ecap, dtype=np.int64)
        self.edge_c = np.zeros(ecap)
        self.w_fwd = np.zeros((ecap, self.n_actions))
        self.w_bwd = np.zeros((ecap, self.n_actions))
        self.nbr: list[dict[int, int]] = []
        self._m = 0
        self._e = 0
        self.version = 0
        self._csr_cache: tuple[int, sp.csr_matrix] | None = None
        self._views: tuple[memoryview, memoryview, memoryview] | None = None

    # ------------------------------------------------------------------ sizes
    @property
    def n_neurons(self) -> int:
        """Number of neurons m."""
        return self._m

    @property
    def n_edges(self) -> int:
        """Number of undirected edges E."""
        return self._e

    def __len__(self) -> int:
        return self._m

    def __repr__(self) -> str:
        return f"Graph(neurons={self._m}, edges={self._e}, n_actions={self.n_actions})"

    # ------------------------------------------------------------ neurons
    @property
    def capacity(self) -> int:
        """Neurons that fit before the arrays grow."""
        return self.pos.shape[0]

    @property
    def x(self) -> np.ndarray:
        """Neuron x positions, shape (m,), [px] (a strided view; do not write)."""
        return self.pos[: self._m, 0]

    @property
    def y(self) -> np.ndarray:
        """Neuron y positions, shape (m,), [px] (a strided view; do not write)."""
        return self.pos[: self._m, 1]

    def views(self) -> tuple[memoryview, memoryview, memoryview]:
        """Flat memoryviews (pos, h, edge_age) for fast scalar access in hot loops.

        pos[3 i + k] is column k of neuron i. Valid until the next add_neuron/add_edge (which
        may reallocate); fetch them again after those.
        """
        if self._views is None:
            self._views = (memoryview(self.pos.reshape(-1)), memoryview(self.h), memoryview(self.edge_age))
        return self._views

    def set_position(self, i: int, x: float, y: float) -> None:
        """Move neuron i to (x, y), [px]."""
        self.pos[i, 0] = x
        self.pos[i, 1] = y
        self.pos[i, 2] = x * x + y * y
        self.version += 1

    def _grow_neurons(self) -> None:
        cap = 2 * self.pos.shape[0]
        for name in ("pos", "h"):
            old = getattr(self, name)
            new = np.zeros((cap,) + old.shape[1:])
            new[: self._m] = old[: self._m]
            setattr(self, name, new)
        self._views = None

    def add_neuron(self, x: float, y: float, h: float) -> int:
        """Append a neuron without edges.

        Args:
            x, y: position, [px].
            h: firing counter, [1].

        Returns:
            The new neuron's index.
        """
        if self._m == self.pos.shape[0]:
            self._grow_neurons()
        i = self._m
        self.pos[i, 0] = x
        self.pos[i, 1] = y
        self.pos[i, 2] = x * x + y * y
        self.h[i] = h
        self.nbr.append({})
        self._m += 1
        self.version += 1
        return i

    # -------------------------------------------------------------- edges
    def _grow_edges(self) -> None:
        cap = 2 * self.edge_age.shape[0]
        e = self._e
        for name in ("edge_ends", "edge_age", "edge_c", "w_fwd", "w_bwd"):
            old = getattr(self, name)
            new = np.zeros((cap,) + old.shape[1:], dtype=old.dtype)
            new[:e] = old[:e]
            setattr(self, name, new)
        self._views = None

    def edge_row(self, i: int, j: int) -> int:
        """Row of edge {i, j}, or -1 when they are not connected."""
        return self.nbr[i].get(j, -1)

    def add_edge(self, i: int, j: int, age: int = 0, c: float = 1.0) -> int:
        """Connect i and j (new edge: age ``age``, weight ``c``, zero action weights).

        If the edge exists its row is returned unchanged.

        Args:
            i, j: distinct neuron indices.
            age: initial age, [steps].
            c: initial connection weight in [0, 1].

        Returns:
            The edge's row.
        """
        if i == j:
            raise ValueError(f"add_edge: a neuron cannot connect to itself (i = j = {i})")
        if not (0 <= i < self._m and 0 <= j < self._m):
            raise IndexError(f"add_edge: neurons ({i}, {j}) outside 0..{self._m - 1}")
        row = self.nbr[i].get(j)
        if row is not None:
            return row
        if self._e == self.edge_age.shape[0]:
            self._grow_edges()
        if i > j:
            i, j = j, i
        row = self._e
        self.edge_ends[row, 0] = i
        self.edge_ends[row, 1] = j
        self.edge_age[row] = age
        self.edge_c[row] = c
        self.w_fwd[row] = 0.0
        self.w_bwd[row] = 0.0
        self.nbr[i][j] = row
        self.nbr[j][i] = row
        self._e += 1
        self.version += 1
        return row

    def remove_edge_row(self, row: int) -> tuple[int, int]:
        """Remove the edge in ``row`` by moving the last edge into its place (O(1)).

        Args:
            row: edge row in 0..E-1.

        Returns:
            The removed edge's ends (i, j).
        """
        last = self._e - 1
        i, j = int(self.edge_ends[row, 0]), int(self.edge_ends[row, 1])
        del self.nbr[i][j]
        del self.nbr[j][i]
        if row != last:
            a, b = int(self.edge_ends[last, 0]), int(self.edge_ends[last, 1])
            self.edge_ends[row] = self.edge_ends[last]
            self.edge_age[row] = self.edge_age[last]
            self.edge_c[row] = self.edge_c[last]
            self.w_fwd[row] = self.w_fwd[last]
            self.w_bwd[row] = self.w_bwd[last]
            self.nbr[a][b] = row
            self.nbr[b][a] = row
        self._e = last
        self.version += 1
        return i, j

    def remove_edge(self, i: int, j: int) -> bool:
        """Remove edge {i, j} if present; True when something was removed."""
        row = self.nbr[i].get(j)
        if row is None:
            return False
        self.remove_edge_row(row)
        return True

    # ------------------------------------------------------ neuron removal
    def remove_neurons(self, dead: np.ndarray) -> np.ndarray:
        """Remove neurons (and their edges), compacting the arrays in order.

        Args:
            dead: indices of the neurons to remove, any order, shape (k,).

        Returns:
            old_to_new, shape (m_old,), int64: the new index of each old neuron, -1 if removed.
            Surviving neurons keep their order, so every edge keeps i < j.
        """
        m = self._m
        keep = np.ones(m, dtype=bool)
        keep[np.asarray(dead, dtype=np.int64)] = False
        old_to_new = np.full(m, -1, dtype=np.int64)
        old_to_new[keep] = np.arange(int(keep.sum()))
        e = self._e
        ends = self.edge_ends[:e]
        ekeep = keep[ends[:, 0]] & keep[ends[:, 1]]
        n_new = int(keep.sum())
        ne = int(ekeep.sum())
        for name in ("pos", "h"):
            arr = getattr(self, name)
            arr[:n_new] = arr[:m][keep]
        new_ends = old_to_new[ends[ekeep]]
        self.edge_ends[:ne] = new_ends
        for name in ("edge_age", "edge_c", "w_fwd", "w_bwd"):
            arr = getattr(self, name)
            arr[:ne] = arr[:e][ekeep]
        self._m = n_new
        self._e = ne
        self._rebuild_lookup()
        self.version += 1
        return old_to_new

    def _rebuild_lookup(self) -> None:
        nbr: list[dict[int, int]] = [{} for _ in range(self._m)]
        for row, (i, j) in enumerate(self.edge_ends[: self._e].tolist()):
            nbr[i][j] = row
            nbr[j][i] = row
        self.nbr = nbr

    def degree(self, i: int) -> int:
        """Number of neighbours of neuron i."""
        return len(self.nbr[i])

    # ------------------------------------------------------------ weights
    def set_weights(self, rows: np.ndarray, c: np.ndarray) -> None:
        """Set connection weights of some edges, clipped to [0, 1].

        Args:
            rows: edge rows, shape (k,).
            c: new weights, shape (k,) or scalar; NaN is rejected.
        """
        c = np.asarray(c, dtype=float)
        if np.isnan(c).any():
            raise ValueError("set_weights: connection weights must not be NaN")
        rows = np.asarray(rows, dtype=np.int64)
        if rows.size and (rows.min() < 0 or rows.max() >= self._e):
            raise IndexError(f"set_weights: rows outside 0..{self._e - 1}")
        self.edge_c[rows] = np.clip(c, 0.0, 1.0)
        self.version += 1

    # ------------------------------------------------------- read access
    def positions(self) -> np.ndarray:
        """Neuron positions, shape (m, 2), [px] (a copy)."""
        return self.pos[: self._m, :2].copy()

    def counters(self) -> np.ndarray:
        """Firing counters, shape (m,), [1] (a copy)."""
        return self.h[: self._m].copy()

    def edges(self) -> np.ndarray:
        """Edge ends (i, j) with i < j, shape (E, 2), int64 (a copy)."""
        return self.edge_ends[: self._e].copy()

    def weights(self) -> np.ndarray:
        """Connection weights c, shape (E,), in [0, 1] (a copy)."""
        return self.edge_c[: self._e].copy()

    def ages(self) -> np.ndarray:
        """Edge ages, shape (E,), int64, [steps] (a copy)."""
        return self.edge_age[: self._e].copy()

    def action_weights(self) -> tuple[np.ndarray, np.ndarray]:
        """Action weights (w_fwd for i -> j, w_bwd for j -> i), each shape (E, n_actions) (copies)."""
        return self.w_fwd[: self._e].copy(), self.w_bwd[: self._e].copy()

    def neighbours(self, i: int) -> np.ndarray:
        """Neighbours of neuron i, shape (deg,), int64."""
        return np.fromiter(self.nbr[i].keys(), dtype=np.int64, count=len(self.nbr[i]))

    def adjacency(self) -> sp.csr_matrix:
        """Symmetric CSR matrix (m, m) with the connection weight c at (i, j) and (j, i).

        Cached until the graph changes (``version``); do not modify the result.
        Zero weights are stored explicitly so that the structure is the whole graph.
        """
        if self._csr_cache is not None and self._csr_cache[0] == self.version:
            return self._csr_cache[1]
        e, m = self._e, self._m
        ends = self.edge_ends[:e]
        rows = np.concatenate((ends[:, 0], ends[:, 1]))
        cols = np.concatenate((ends[:, 1], ends[:, 0]))
        data = np.concatenate((self.edge_c[:e], self.edge_c[:e]))
        order = np.lexsort((cols, rows))
        indptr = np.zeros(m + 1, dtype=np.int64)
        np.cumsum(np.bincount(rows, minlength=m), out=indptr[1:])
        mat = sp.csr_matrix((data[order], cols[order], indptr), shape=(m, m))
        self._csr_cache = (self.version, mat)
        return mat

    # ------------------------------------------------------- bulk loading
    @classmethod
    def from_arrays(cls, positions: np.ndarray, counters: np.ndarray, edges: np.ndarray, ages: np.ndarray,
                    c: np.ndarray, w_fwd: np.ndarray, w_bwd: np.ndarray) -> "Graph":
        """Build a graph from arrays (as returned by the read accessors); the caller validates them.

        Args:
            positions: shape (m, 2), [px].
            counters: shape (m,), [1].
            edges: shape (E, 2), int, i < j, no duplicates.
            ages: shape (E,), int, [steps].
            c: shape (E,), in [0, 1].
            w_fwd, w_bwd: shape (E, n_actions).

        Returns:
            The graph.
        """
        m, e = positions.shape[0], edges.shape[0]
        g = cls(n_actions=w_fwd.shape[1], capacity=max(2 * m, 64))
        while g.edge_age.shape[0] < e:
            g._grow_edges()
        g.pos[:m, :2] = positions
        g.pos[:m, 2] = positions[:, 0] * positions[:, 0] + positions[:, 1] * positions[:, 1]
        g.h[:m] = counters
        g.edge_ends[:e] = edges
        g.edge_age[:e] = ages
        g.edge_c[:e] = c
        g.w_fwd[:e] = w_fwd
        g.w_bwd[:e] = w_bwd
        g._m, g._e = m, e
        g._rebuild_lookup()
        g.version = 1
        return g

"""Spatial memory: a Growing When Required network on ceiling-image positions (Eqs. 1-12)."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from nao_bt.model.config import GWRConfig
from nao_bt.model.graph import Graph


def activity(positions: np.ndarray, xi: np.ndarray, sigma: float) -> np.ndarray:
    """Map activity of Eq. 1: s_i = exp(-||v_i - xi||^2 / (2 sigma^2)).

    Args:
        positions: neuron positions v_i, shape (m, 2), [px].
        xi: the observed position, shape (2,), [px].
        sigma: width, [px].

    Returns:
        Activities, shape (m,), in (0, 1].
    """
    d = np.asarray(positions, dtype=float) - np.asarray(xi, dtype=float)
    return np.exp(-np.einsum("ij,ij->i", d, d) / (2.0 * sigma * sigma))


def weighted_activity(graph: Graph, positions: np.ndarray, weights: np.ndarray, sigma: float) -> np.ndarray:
    """Eq. 1 summed over weighted position hypotheses: a_i = sum_s w_s exp(-||v_i - xi_s||^2 / (2 sigma^2)).

    This is the robot activity s^r (Eq. 1 over the tracker's hypotheses) and, with a target's
    hypotheses, the goodness of match of Eq. 27. Distances use the graph's |v|^2 column:
    ||v - xi||^2 = |v|^2 - 2 v.xi + |xi|^2, one (m, 2) x (2, n) product.

    Args:
        graph: the spatial memory.
        positions: hypotheses xi_s, shape (n, 2), [px]; finite.
        weights: their weights w_s, shape (n,), non-negative.
        sigma: width, [px].

    Returns:
        Shape (m,), in [0, sum(w)]; zeros when there is no hypothesis.
    """
    xi = np.asarray(positions, dtype=float).reshape(-1, 2)
    w = np.asarray(weights, dtype=float).reshape(-1)
    if w.shape[0] != xi.shape[0]:
        raise ValueError(f"weighted_activity: {xi.shape[0]} positions but {w.shape[0]} weights")
    if not (np.isfinite(xi).all() and np.isfinite(w).all()) or (w.size and w.min() < 0.0):
        raise ValueError("weighted_activity: positions and weights must be finite, weights >= 0")
    m = graph.n_neurons
    if m == 0 or xi.shape[0] == 0:
        return np.zeros(m)
    pos = graph.pos[:m]
    d2 = pos[:, :2] @ (-2.0 * xi.T)
    d2 += pos[:, 2:3]
    d2 += (xi * xi).sum(axis=1)
    np.maximum(d2, 0.0, out=d2)
    d2 *= -1.0 / (2.0 * sigma * sigma)
    np.exp(d2, out=d2)
    return d2 @ w


@dataclass(frozen=True, slots=True)
class GWRStep:
    """What one GWR update did.

    Attributes:
        winner: the winner i* (Eq. 2), an index valid after the step.
        second: the second winner i** (Eq. 3), or -1 while the network has one neuron.
        activity: the winner's activity s_i* before the update (Eq. 1), [1].
        inserted: whether a neuron was added (Eqs. 4-7, or one of the first two samples).
        new_neuron: index of the added neuron, or -1.
        removed: whether neurons were removed (isolated after edge ageing).
        old_to_new: when removed, the new index of every old neuron (-1 = removed), shape (m_old,);
            otherwise None.
    """

    winner: int
    second: int
    activity: float
    inserted: bool
    new_neuron: int
    removed: bool
    old_to_new: np.ndarray | None


class GWR:
    """Growing When Required network (Marsland et al. 2002) as specified by Eqs. 1-12.

    One update with sample xi:
      1. winner i* and second winner i** by distance (Eqs. 1-3);
      2. if s_i* < a_t and h_i* < h_t: new neuron r at (v_i* + xi) / 2 with h_r = h0, edges r-i*
         and r-i** (age 0, c = 1), edge i*-i** removed (Eqs. 4-7); otherwise the edge i*-i** is
         created or its age reset to 0, and i* and its neighbours move towards xi (Eqs. 8-9);
      3. firing counters of i* and its neighbours decay towards mu h0 (Eqs. 10-11; not those of a
         neuron added in this step);
      4. the edges of i* age by one (Eq. 12); edges older than age_max are removed, then neurons
         left without edges.
    The first two samples create the first two neurons, joined by an edge.

    Attributes:
        config: Table A1 parameters.
        graph: the neurons and edges (shared with the action memory).
        n_samples: samples seen so far.
    """

    def __init__(self, config: GWRConfig | None = None, graph: Graph | None = None, n_actions: int = 36) -> None:
        """Create an empty network (or wrap an existing graph).

        Args:
            config: parameters (Table A1 defaults).
            graph: an existing graph to continue learning on, or None for an empty one.
            n_actions: action weights per directed edge for a new graph, [1].
        """
        self.config = config if config is not None else GWRConfig()
        self.graph = graph if graph is not None else Graph(n_actions, self.config.initial_capacity)
        self.n_samples = 0
        self._d = np.empty(0)
        self._q = np.array([0.0, 0.0, 1.0])
        self._refresh_consts()

    def _refresh_consts(self) -> None:
        c = self.config
        self._inv2s2 = 1.0 / (2.0 * c.sigma * c.sigma)
        self._target = c.mu * c.h0

    def __repr__(self) -> str:
        return f"GWR(neurons={self.graph.n_neurons}, edges={self.graph.n_edges}, samples={self.n_samples})"

    # ----------------------------------------------------------- search
    def nearest_two(self, px: float, py: float) -> tuple[int, float, int, float]:
        """Winner and second winner (Eqs. 2-3) by brute force: one matrix-vector product.

        ||v_i - xi||^2 = |v_i|^2 - 2 v_i.xi + |xi|^2 with |v_i|^2 kept in the graph's third column.

        Args:
            px, py: the sample, [px].

        Returns:
            (i*, squared distance of i*, i**, squared distance of i**); i** = -1 when m < 2. [px^2]
        """
        g = self.graph
        m = g.n_neurons
        if self._d.shape[0] < g.capacity:
            self._d = np.empty(g.capacity)
        q = self._q
        q[0] = -2.0 * px
        q[1] = -2.0 * py
        d = self._d[:m]
        np.dot(g.pos[:m], q, out=d)
        i1 = int(d.argmin())
        p2 = px * px + py * py
        d1 = max(float(d[i1]) + p2, 0.0)
        if m < 2:
            return i1, d1, -1, math.inf
        d[i1] = math.inf
        i2 = int(d.argmin())
        return i1, d1, i2, max(float(d[i2]) + p2, 0.0)

    # ----------------------------------------------------------- update
    def update(self, xi: np.ndarray) -> GWRStep:
        """Learn one position sample (Eqs. 1-12).

        Args:
            xi: the person's (or robot's) position, shape (2,), [px]; must be finite.

        Returns:
            What the step did (GWRStep).
        """
        xi = np.asarray(xi, dtype=float).reshape(-1)
        if xi.shape != (2,) or not np.isfinite(xi).all():
            raise ValueError(f"GWR.update: expected a finite position of shape (2,), got {xi!r}")
        w, s2, a, new, o2n = self.update_xy(float(xi[0]), float(xi[1]))
        return GWRStep(w, s2, a, new >= 0, new, o2n is not None, o2n)

    def update_xy(self, px: float, py: float) -> tuple[int, int, float, int, np.ndarray | None]:
        """The fast form of update() for loops: no checks, plain tuple.

        Args:
            px, py: the sample, finite, [px].

        Returns:
            (winner, second winner, winner activity, new neuron or -1, old_to_new or None).
        """
        g = self.graph
        cfg = self.config
        self.n_samples += 1
        if g.n_neurons < 2:
            r = g.add_neuron(px, py, cfg.h0)
            if r == 1:
                g.add_edge(0, 1)
            return r, (0 if r == 1 else -1), 1.0, r, None
        i1, d1, i2, _ = self.nearest_two(px, py)
        act = math.exp(-d1 * self._inv2s2)
        nbr = g.nbr
        pm, hm, agem = g.views()
        h1 = hm[i1]
        new = -1
        if act < cfg.a_t and h1 < cfg.h_t:
            # Eqs. 4-7: a new neuron halfway between the winner and the sample.
            b = 3 * i1
            new = g.add_neuron(0.5 * (pm[b] + px), 0.5 * (pm[b + 1] + py), cfg.h0)
            g.add_edge(new, i1)
            g.add_edge(new, i2)
            g.remove_edge(i1, i2)
            pm, hm, agem = g.views()
        else:
            row = nbr[i1].get(i2)
            if row is None:
                g.add_edge(i1, i2)
                pm, hm, agem = g.views()
            else:
                agem[row] = 0
            # Eq. 8 (winner).
            k = cfg.eps_b * h1
            b = 3 * i1
            nx = pm[b] + k * (px - pm[b])
            ny = pm[b + 1] + k * (py - pm[b + 1])
            pm[b] = nx
            pm[b + 1] = ny
            pm[b + 2] = nx * nx + ny * ny
        # Eq. 10 (winner's counter).
        tgt = self._target
        hm[i1] = h1 + cfg.tau_b * (tgt - h1)
        en = cfg.eps_n if new < 0 else 0.0
        tn = cfg.tau_n
        amax = cfg.age_max
        old: list[int] = []
        for n, row in nbr[i1].items():
            if n != new:
                hn = hm[n]
                if en:
                    # Eq. 9 (neighbours), with the counter before this step's decay.
                    k = en * hn
                    b = 3 * n
                    nx = pm[b] + k * (px - pm[b])
                    ny = pm[b + 1] + k * (py - pm[b + 1])
                    pm[b] = nx
                    pm[b + 1] = ny
                    pm[b + 2] = nx * nx + ny * ny
                # Eq. 11 (neighbours' counters).
                hm[n] = hn + tn * (tgt - hn)
            # Eq. 12: age the winner's edges.
            a = agem[row] + 1
            agem[row] = a
            if a > amax:
                old.append(row)
        g.version += 1
        if not old:
            return i1, i2, act, new, None
        return self._drop_edges(old, i1, i2, act, new)

    def _drop_edges(self, rows: list[int], i1: int, i2: int, act: float, new: int
                    ) -> tuple[int, int, float, int, np.ndarray | None]:
        """Remove aged edges, then neurons left without edges; remap the step's indices."""
        g = self.graph
        ends = [(int(g.edge_ends[r, 0]), int(g.edge_ends[r, 1])) for r in rows]
        for a, b in ends:
            g.remove_edge(a, b)
        dead = sorted({n for ab in ends for n in ab if g.degree(n) == 0})
        if not dead:
            return i1, i2, act, new, None
        o2n = g.remove_neurons(np.asarray(dead, dtype=np.int64))
        return (int(o2n[i1]), int(o2n[i2]), act, int(o2n[new]) if new >= 0 else -1, o2n)

    # ------------------------------------------------------------ batch
    def learn(self, trajectory: np.ndarray, callback: Callable[[int], None] | None = None,
              every: int = 1000) -> int:
        """Learn a whole trajectory, sample by sample.

        Args:
            trajectory: positions, shape (n, 2), [px]; must be finite.
            callback: called with the number of samples done since the last call (e.g. a tqdm
                bar's update), every ``every`` samples and at the end.
            every: samples between callback calls.

        Returns:
            The number of neurons at the end.
        """
        traj = np.asarray(trajectory, dtype=float)
        if traj.ndim != 2 or traj.shape[1] != 2:
            raise ValueError(f"GWR.learn: expected positions of shape (n, 2), got {traj.shape}")
        if not np.isfinite(traj).all():
            raise ValueError("GWR.learn: the trajectory contains NaN or infinite positions")
        step = self.update_xy
        done = 0
        for k, (px, py) in enumerate(traj.tolist()):
            step(px, py)
            if callback is not None and (k + 1) % every == 0:
                callback(k + 1 - done)
                done = k + 1
        if callback is not None and done < len(traj):
            callback(len(traj) - done)
        return self.graph.n_neurons

"""Action memory: Sigma-Pi weights per directed edge, learned from observed transitions (Eqs. 14-20)."""

from __future__ import annotations

import math

import numpy as np
from scipy.special import i0e

from nao_bt.conventions import image_angle
from nao_bt.model.config import ActionConfig
from nao_bt.model.graph import Graph


def connection_orientation(dx: np.ndarray | float, dy: np.ndarray | float) -> np.ndarray | float:
    """Orientation o_{i1 i2} of a connection (Eq. 15) in the image-angle convention.

    Eq. 15 writes o = arcsin(dx / sqrt(dx^2 + dy^2)), replaced by pi - o when dy < 0; that is
    the angle from +y towards +x, equal (mod 2 pi) to atan2(dx, dy) = image_angle(dx, dy).

    Args:
        dx: x_{i2} - x_{i1}, [px].
        dy: y_{i2} - y_{i1}, [px].

    Returns:
        The orientation in (-pi, pi], [rad].
    """
    return image_angle(dx, dy)


def connection_orientation_paper(dx: np.ndarray | float, dy: np.ndarray | float) -> np.ndarray:
    """Eq. 15 exactly as printed (arcsin form), in [-pi/2, 3 pi/2), [rad]; for checking only."""
    dx = np.asarray(dx, dtype=float)
    dy = np.asarray(dy, dtype=float)
    o = np.arcsin(dx / np.hypot(dx, dy))
    return np.where(dy < 0, np.pi - o, o)


def direction_angles(n: int) -> np.ndarray:
    """Preferred directions theta_k = 2 pi k / n of the DNF neurons (10 k deg for n = 36), [rad]."""
    return 2.0 * np.pi * np.arange(n) / n


def von_mises_bump(o: np.ndarray | float, kappa: float, n: int = 36) -> np.ndarray:
    """Circular normal bumps over the DNF directions (Eqs. 17-19).

    p_k = exp(kappa cos(theta_k - o)) / (2 pi I_0(kappa)); Eq. 19's J_0 (the integral
    (1/pi) int_0^pi exp(kappa cos t) dt) is the modified Bessel function I_0. Computed with the
    scaled i0e for large kappa: p_k = exp(kappa (cos(theta_k - o) - 1)) / (2 pi i0e(kappa)).

    Args:
        o: bump centre(s), scalar or shape (b,), [rad].
        kappa: concentration, [1].
        n: number of directions, [1].

    Returns:
        Shape (n,) for a scalar o, else (b, n), [1 / rad] (a density over the circle).
    """
    theta = direction_angles(n)
    o_arr = np.asarray(o, dtype=float)
    cos = np.cos(theta - o_arr[..., None])
    return np.exp(kappa * (cos - 1.0)) / (2.0 * np.pi * i0e(kappa))


class ActionMemory:
    """Sigma-Pi weights w_{k, i1, i2} stored per directed edge of a Graph (Eqs. 14-20).

    For an edge row (i, j), i < j, ``graph.w_fwd[row]`` holds w_{., i, j} (moving i -> j) and
    ``graph.w_bwd[row]`` holds w_{., j, i}. New edges start at zero weights.

    Attributes:
        config: kappa, eta, number of directions.
        graph: the shared spatial memory.
        theta: DNF directions, shape (n,), [rad].
        n_learned: connection updates so far (one per transition, or one per winner connection with
            ``config.learn_all_winner_edges``).
    """

    def __init__(self, graph: Graph, config: ActionConfig | None = None) -> None:
        """Attach an action memory to a graph.

        Args:
            graph: the spatial memory whose edges carry the weights (n_actions must match).
            config: parameters (kappa = 8, eta = 0.2).
        """
        self.config = config if config is not None else ActionConfig()
        if graph.n_actions != self.config.n_directions:
            raise ValueError(f"ActionMemory: graph has {graph.n_actions} action weights per edge, "
                             f"config wants {self.config.n_directions}")
        self.graph = graph
        self.theta = direction_angles(self.config.n_directions)
        self._cos_t = np.cos(self.theta)
        self._sin_t = np.sin(self.theta)
        self._norm = 1.0 / (2.0 * math.pi * float(i0e(self.config.kappa)))
        self.n_learned = 0

    def __repr__(self) -> str:
        return (f"ActionMemory(edges={self.graph.n_edges}, kappa={self.config.kappa}, "
                f"eta={self.config.eta}, learned={self.n_learned})")

    def _bumps(self, ux: np.ndarray | float, uy: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """Target bumps of Eqs. 17-18 for connections with unit direction (ux, uy) = (dx, dy) / r.

        Args:
            ux: dx / r of each connection a -> b, scalar or shape (k,), [1].
            uy: dy / r, same shape, [1].

        Returns:
            (p at o_ab, p at o_ab + pi), each shape (n,) for scalars or (k, n), [1 / rad].
        """
        # cos(theta_k - o_ab) with o_ab = atan2(dx, dy): cos theta cos o + sin theta sin o.
        c = np.multiply.outer(uy, self._cos_t) + np.multiply.outer(ux, self._sin_t)
        kappa = self.config.kappa
        return np.exp(kappa * (c - 1.0)) * self._norm, np.exp(kappa * (-c - 1.0)) * self._norm

    def learn_transition(self, i1: int, i2: int) -> bool:
        """Learn an observed transition i1 -> i2 on both directed edges at once (Eqs. 15-20).

        The connection's orientation o_{i1 i2} (Eq. 15) and the opposite o_{i2 i1} = o + pi
        (Eq. 16) give target bumps p (Eqs. 17-18); both weight vectors move towards them with
        Delta w = eta (p - w) (Eq. 20).

        Args:
            i1: the previous winner.
            i2: the current winner.

        Returns:
            True when i1 != i2 are connected and the weights were updated.
        """
        g = self.graph
        if i1 == i2:
            return False
        row = g.nbr[i1].get(i2)
        if row is None:
            return False
        a, b = int(g.edge_ends[row, 0]), int(g.edge_ends[row, 1])
        pos = g.pos
        dx = float(pos[b, 0] - pos[a, 0])
        dy = float(pos[b, 1] - pos[a, 1])
        r = math.hypot(dx, dy)
        if r == 0.0:
            return False
        p_fwd, p_bwd = self._bumps(dx / r, dy / r)
        eta = self.config.eta
        wf = g.w_fwd[row]
        wb = g.w_bwd[row]
        wf += eta * (p_fwd - wf)
        wb += eta * (p_bwd - wb)
        self.n_learned += 1
        return True

    def learn_winner_edges(self, winner: int) -> int:
        """Eq. 20 as printed: every connection c_{i1 i*} of the winner i* learns (Eqs. 15-20).

        Each connection learns the bumps at its own orientation o_{i1 i*} and o_{i* i1} from the
        neuron positions (Eqs. 15-18 contain no walking direction), both directions at once.

        Args:
            winner: the person's winner neuron i*.

        Returns:
            The number of connections updated (0 for an isolated or unknown neuron).
        """
        g = self.graph
        if not 0 <= winner < len(g.nbr) or not g.nbr[winner]:
            return 0
        rows = np.fromiter(g.nbr[winner].values(), dtype=np.int64, count=len(g.nbr[winner]))
        ends = g.edge_ends[rows]
        d = g.pos[ends[:, 1], :2] - g.pos[ends[:, 0], :2]  # (k, 2): dx, dy from the row's a to b, [px]
        r = np.hypot(d[:, 0], d[:, 1])
        ok = r > 0.0
        rows, d, r = rows[ok], d[ok], r[ok]
        if rows.size == 0:
            return 0
        p_fwd, p_bwd = self._bumps(d[:, 0] / r, d[:, 1] / r)
        eta = self.config.eta
        wf, wb = g.w_fwd[rows], g.w_bwd[rows]
        g.w_fwd[rows] = wf + eta * (p_fwd - wf)
        g.w_bwd[rows] = wb + eta * (p_bwd - wb)
        self.n_learned += int(rows.size)
        return int(rows.size)

    def learn_sample(self, prev: int, winner: int) -> None:
        """Action learning for one person sample: the winner's edges or the transition prev -> winner.

        With ``config.learn_all_winner_edges`` every connection of the winner learns
        (``learn_winner_edges``); otherwise the transition from the previous winner, when there is
        one (prev >= 0) and it differs (``learn_transition``).

        Args:
            prev: the previous sample's winner, or -1 (a new track).
            winner: this sample's winner.
        """
        if self.config.learn_all_winner_edges:
            self.learn_winner_edges(winner)
        elif prev >= 0 and prev != winner:
            self.learn_transition(prev, winner)

    def action_input(self, s_r: np.ndarray, q_d: np.ndarray, r: np.ndarray | None = None) -> np.ndarray:
        """Input to the action layer, Eq. 14, summed over directed edges only.

        I_k = sum over edges (i, j) of w_{k,i,j} s_i q_j + w_{k,j,i} s_j q_i. With a reward r and
        ``config.uphill_only``, a directed edge i1 -> i2 counts only when r_i2 > r_i1 (a step
        towards the goal). Only the edges whose products are non-zero enter the matrix product.

        Args:
            s_r: the robot's map activity s^r, shape (m,), [1].
            q_d: the desired next state q^d, shape (m,), in [0, 1].
            r: the spread reward, shape (m,), or None (no gating).

        Returns:
            I, shape (n_directions,), [1].
        """
        g = self.graph
        m, e = g.n_neurons, g.n_edges
        s_r = np.asarray(s_r, dtype=float)
        q_d = np.asarray(q_d, dtype=float)
        if s_r.shape != (m,) or q_d.shape != (m,):
            raise ValueError(f"action_input: expected s_r and q_d of shape ({m},), got {s_r.shape}, {q_d.shape}")
        ends = g.edge_ends[:e]
        a, b = ends[:, 0], ends[:, 1]
        fwd = s_r[a] * q_d[b]
        bwd = s_r[b] * q_d[a]
        if r is not None and self.config.uphill_only:
            r = np.asarray(r, dtype=float)
            if r.shape != (m,):
                raise ValueError(f"action_input: expected r of shape ({m},), got {r.shape}")
            ra, rb = r[a], r[b]
            fwd = np.where(rb > ra, fwd, 0.0)
            bwd = np.where(ra > rb, bwd, 0.0)
        out = np.zeros(self.config.n_directions)
        nf = np.flatnonzero(fwd)
        if nf.size:
            out += fwd[nf] @ g.w_fwd[nf]
        nb = np.flatnonzero(bwd)
        if nb.size:
            out += bwd[nb] @ g.w_bwd[nb]
        return out

    def preferred_direction(self, i1: int, i2: int) -> float:
        """Direction coded by w_{., i1, i2} (vector average over theta_k), [rad], nan if unlearned."""
        g = self.graph
        row = g.nbr[i1].get(i2)
        if row is None:
            return math.nan
        w = g.w_fwd[row] if i1 < i2 else g.w_bwd[row]
        vx = float(w @ self._sin_t)
        vy = float(w @ self._cos_t)
        if vx == 0.0 and vy == 0.0:
            return math.nan
        return math.atan2(vx, vy)

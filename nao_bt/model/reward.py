"""Planning by reward spreading (Eqs. 27-34): goodness of match, initial reward, spreading and q^d."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

from nao_bt.errors import ConfigError

Combine = Literal["max", "sum"]


@dataclass(frozen=True)
class PlanningConfig:
    """Parameters of planning by reward spreading (Section 5).

    Attributes:
        sigma: width of the Gaussian match between a neuron and a target hypothesis (Eq. 27;
            the paper's sigma of Table A1), [px].
        robot_sigma: width of the robot activity s^r (Eq. 1 over the robot's hypotheses) used for
            planning, [px]; 0: GWRConfig.sigma. A departure: 20 px is 0.48 m in this ceiling camera
            (0.18 m in the paper's), wide enough for s^r to pull the robot along a neighbour's way.
        temperature: softmax temperature relative to the largest match (Eq. 29 with
            ``relative_softmax``), [1].
        relative_softmax: Eq. 29 relative to the best match, m~ = exp((m / max m - 1) / temperature)
            (our fix for the flattening of the plain softmax on large maps); False: Eq. 29 as
            printed, e^{m_i} / sum e^{m_i'}.
        threshold: initial-reward threshold on the normalized match (Eq. 30), [1].
        discount: spreading discount lambda (Eq. 31; not given in the paper), [1], in (0, 1).
        active_threshold: robot activity s^r above which a neuron belongs to the robot's
            group alpha (Eq. 34; not given in the paper), [1].
        relative_alpha: the threshold of alpha is ``active_threshold`` times the largest s^r (so
            alpha holds the robot's nearest neurons wherever it stands); False: ``active_threshold``
            itself, so a robot farther than about 2.1 robot_sigma from every neuron has an empty
            alpha, q^d = 0 and no heading.
        combine: how the spreads of several seeds are combined: "max" (one Dijkstra run from a
            virtual source, our default) or "sum" (Eq. 33 as written, one run per seed).
        exclude_alpha: give q^d only to neighbours of alpha outside alpha (the paper's "next possible
            position"; off by default: Eq. 34 as written also rates alpha's own neurons).
        softmax_next_state: read q^d out with a softmax over the neurons Eq. 34 rates (the text
            after Eq. 34: "uses a soft-max function to retrieve those with highest reward value");
            False: q^d scaled by its maximum only.
        next_state_temperature: temperature of that softmax on q^d scaled to [0, 1], [1].
    """

    sigma: float = 20.0  # [px] Table A1
    robot_sigma: float = 12.0  # [px] our choice, 0 = GWRConfig.sigma (docs/model.md, Departures)
    temperature: float = 0.2  # [1] relative to max(m)
    threshold: float = 0.1  # [1] on m~ in (0, 1]
    discount: float = 0.9  # [1] lambda
    active_threshold: float = 0.1  # [1] on s^r (times max s^r with relative_alpha)
    relative_alpha: bool = True
    combine: Combine = "max"
    exclude_alpha: bool = False
    relative_softmax: bool = True
    softmax_next_state: bool = False
    next_state_temperature: float = 1.0  # [1] on q^d in [0, 1]

    def __post_init__(self) -> None:
        if not self.sigma > 0:
            raise ConfigError(f"PlanningConfig.sigma: expected > 0 px, got {self.sigma!r}")
        if not self.robot_sigma >= 0:
            raise ConfigError(f"PlanningConfig.robot_sigma: expected >= 0 px (0: GWRConfig.sigma), "
                              f"got {self.robot_sigma!r}")
        if not self.temperature > 0:
            raise ConfigError(f"PlanningConfig.temperature: expected > 0, got {self.temperature!r}")
        if not 0.0 <= self.threshold < 1.0:
            raise ConfigError(f"PlanningConfig.threshold: expected in [0, 1), got {self.threshold!r}")
        if not 0.0 < self.discount < 1.0:
            raise ConfigError(f"PlanningConfig.discount: expected in (0, 1), got {self.discount!r}")
        if not 0.0 <= self.active_threshold < 1.0:
            raise ConfigError(
                f"PlanningConfig.active_threshold: expected in [0, 1), got {self.active_threshold!r}"
            )
        if self.combine not in ("max", "sum"):
            raise ConfigError(f"PlanningConfig.combine: expected 'max' or 'sum', got {self.combine!r}")
        for name in ("relative_alpha", "exclude_alpha", "relative_softmax", "softmax_next_state"):
            if not isinstance(getattr(self, name), bool):
                raise ConfigError(f"PlanningConfig.{name}: expected true or false, got {getattr(self, name)!r}")
        if not self.next_state_temperature > 0:
            raise ConfigError(f"PlanningConfig.next_state_temperature: expected > 0, got "
                              f"{self.next_state_temperature!r}")


# ----------------------------------------------------------------------------- validation helpers


def _vector(name: str, x: np.ndarray, n: int | None = None) -> np.ndarray:
    a = np.asarray(x, dtype=np.float64)
    if a.ndim != 1 or (n is not None and a.shape[0] != n):
        want = f"({n},)" if n is not None else "(n,)"
        raise ValueError(f"{name}: expected shape {want}, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name}: expected finite values, got NaN or inf")
    return a


def _points(name: str, x: np.ndarray) -> np.ndarray:
    a = np.asarray(x, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != 2:
        raise ValueError(f"{name}: expected shape (n, 2) in px, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name}: expected finite values, got NaN or inf")
    return a


def _graph(n_nodes: int, edges: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    e = np.asarray(edges)
    if e.ndim != 2 or e.shape[1] != 2 or (e.size and not np.issubdtype(e.dtype, np.integer)):
        raise ValueError(f"edges: expected integer shape (E, 2), got {e.dtype} {e.shape}")
    e = e.astype(np.int64, copy=False).reshape(-1, 2)
    if e.size and (e.min() < 0 or e.max() >= n_nodes):
        raise ValueError(f"edges: expected node indices in [0, {n_nodes}), got [{e.min()}, {e.max()}]")
    w = _vector("c", c, e.shape[0])
    if w.size and (w.min() < 0.0 or w.max() > 1.0):
        raise ValueError(f"c: expected connection weights in [0, 1], got [{w.min()}, {w.max()}]")
    return e, w


# ----------------------------------------------------------------------------- Eqs. 27-30


def goodness_from_hypotheses(
    positions: np.ndarray, hyp_xy: np.ndarray, hyp_w: np.ndarray, sigma: float = 20.0
) -> np.ndarray:
    """Goodness of match of every neuron with a weighted list of target hypotheses (Eq. 27).

    m_i = sum_s w_s exp(-||v_i - xi_s||^2 / (2 sigma^2)).

    Args:
        positions: neuron positions v^c, shape (m, 2), in pixels.
        hyp_xy: target hypotheses xi_s, shape (n, 2), in pixels.
        hyp_w: hypothesis weights w_s, shape (n,), non-negative (the paper's sum to 1).
        sigma: Gaussian width, [px].

    Returns:
        The match m, shape (m,), in [0, sum(w)]; zeros when there is no hypothesis.
    """
    v = _points("positions", positions)
    xi = _points("hyp_xy", hyp_xy)
    w = _vector("hyp_w", hyp_w, xi.shape[0])
    if w.size and w.min() < 0:
        raise ValueError(f"hyp_w: expected non-negative weights, got min {w.min()}")
    if not sigma > 0:
        raise ValueError(f"sigma: expected > 0 px, got {sigma!r}")
    if v.shape[0] == 0 or xi.shape[0] == 0:
        return np.zeros(v.shape[0])
    d2 = (
        (v[:, 0:1] - xi[None, :, 0]) ** 2 + (v[:, 1:2] - xi[None, :, 1]) ** 2
    )  # (m, n) squared distances
    return np.exp(d2 * (-0.5 / sigma**2)) @ w


def goodness_from_appearance(scores: np.ndarray) -> np.ndarray:
    """Goodness of match from appearance-memory scores (Eq. 28).

    The feature match itself is ``nao_bt.model.matching.match_scores``; this only checks and
    copies its result so that both kinds of target enter Eq. 29 the same way.

    Args:
        scores: match score of every neuron, shape (m,), non-negative (0 = no matched feature).

    Returns:
        The match m, shape (m,), a float copy.
    """
    m = _vector("scores", scores)
    if m.size and m.min() < 0:
        raise ValueError(f"scores: expected non-negative match scores, got min {m.min()}")
    return m.copy()


def softmax_match(m: np.ndarray, temperature: float = 0.2, relative: bool = True) -> np.ndarray:
    """Normalize the match signals with a softmax (Eq. 29); PlanningConfig.relative_softmax chooses the form.

    The plain softmax e^{m_i} / sum e^{m_i'} gives every neuron about 1/m when there are many
    neurons and m_i <= 1, so no fixed threshold in Eq. 30 works. With ``relative=True`` (our
    default) the exponent is scaled by the largest match and the result by its maximum:
    m~_i = exp((m_i / max(m) - 1) / temperature), so the best neuron gets 1 and the others their
    softmax ratio to it, independent of the number of neurons and of the scale of m.

    Args:
        m: goodness of match, shape (m,), non-negative.
        temperature: softmax temperature, relative to max(m) when ``relative``, [1].
        relative: False computes Eq. 29 exactly as printed (temperature 1, divided by the sum).

    Returns:
        m~, shape (m,), in [0, 1]; all zeros when no neuron matches (max(m) <= 0), so that "no
        match" never becomes a uniform target.
    """
    mm = _vector("m", m)
    if not temperature > 0:
        raise ValueError(f"temperature: expected > 0, got {temperature!r}")
    if mm.size == 0:
        return mm.copy()
    top = float(mm.max())
    if top <= 0.0:
        return np.zeros_like(mm)
    if not relative:
        z = np.exp(mm - top)
        return z / z.sum()
    return np.exp((mm / top - 1.0) / temperature)


def threshold_reward(m_tilde: np.ndarray, threshold: float = 0.1) -> np.ndarray:
    """Initial reward with a threshold filter (Eq. 30): r_i(0) = m~_i if m~_i > threshold, else 0.

    Args:
        m_tilde: normalized match, shape (m,).
        threshold: threshold_m, [1].

    Returns:
        r(0), shape (m,); the neurons with r(0) > 0 are the seeds of the spreading.
    """
    mt = _vector("m_tilde", m_tilde)
    return np.where(mt > threshold, mt, 0.0)


def initial_reward(m: np.ndarray, config: PlanningConfig | None = None) -> np.ndarray:
    """Eqs. 29 and 30 in one call: the initial reward r(0) from the match m.

    Args:
        m: goodness of match, shape (m,).
        config: planning parameters (defaults if None).

    Returns:
        r(0), shape (m,), in [0, 1].
    """
    cfg = config or PlanningConfig()
    return threshold_reward(softmax_match(m, cfg.temperature, cfg.relative_softmax), cfg.threshold)


# ----------------------------------------------------------------------------- Eqs. 31-33


def _edge_lengths(
    e: np.ndarray, w: np.ndarray, lam: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rows < columns and length -log(lam c) > 0 of the edges that carry reward (c > 0).

    Each undirected connection must appear once (a duplicate's lengths would add up).
    """
    keep = w > 0.0
    rows = np.minimum(e[keep, 0], e[keep, 1])
    cols = np.maximum(e[keep, 0], e[keep, 1])
    length = -np.log(lam * w[keep])
    return rows, cols, length


def _symmetric_csr(
    n_nodes: int,
    rows: np.ndarray,
    cols: np.ndarray,
    length: np.ndarray,
    source_to: np.ndarray | None = None,
    source_length: np.ndarray | None = None,
) -> sp.csr_array:
    """Directed CSR matrix holding each undirected edge in both directions (built without COO sorting).

    Args:
        n_nodes: number of neurons m.
        rows, cols: edge ends, shape (E,) each.
        length: edge lengths, shape (E,), > 0.
        source_to: if given, an extra node m (the virtual source) with edges to these nodes.
        source_length: lengths of the virtual source's edges, shape like source_to, > 0.

    Returns:
        A (m, m) matrix, or (m + 1, m + 1) with the virtual source as its last row.
    """
    src = np.concatenate([rows, cols])
    dst = np.concatenate([cols, rows])
    val = np.concatenate([length, length])
    # numpy sorts 16-bit integers with a radix sort: much faster than a comparison sort here.
    key = src.astype(np.uint16) if n_nodes <= np.iinfo(np.uint16).max else src
    order = np.argsort(key, kind="stable")
    counts = np.bincount(src, minlength=n_nodes)
    n = n_nodes
    indices, data = dst[order], val[order]
    if source_to is not None:
        n = n_nodes + 1
        counts = np.append(counts, source_to.size)
        indices = np.concatenate([indices, source_to])
        data = np.concatenate([data, np.asarray(source_length, dtype=float)])
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(counts, out=indptr[1:])
    return sp.csr_array((data, indices.astype(np.int32), indptr), shape=(n, n))


def spread_reward(
    n_nodes: int,
    edges: np.ndarray,
    c: np.ndarray,
    r0: np.ndarray,
    lam: float = 0.9,
    combine: Combine = "max",
) -> np.ndarray:
    """Spread the initial reward over the graph (Eqs. 31-33).

    Eq. 31's wave, which sets r_j = lambda c_ij r_i whenever that increases r_j, converges to
    r_j^p = r0_p * max over paths p -> j of prod(lambda c): a shortest path with edge length
    -log(lambda c). It is computed with Dijkstra. With ``combine="sum"`` the seeds spread
    separately and are summed (Eq. 33 as written, one Dijkstra per seed); with "max" (default)
    one Dijkstra from a virtual source joined to seed p by length -log(r0_p / max r0) gives
    max_p r_j^p in a single run, whatever the number of seeds. Edges with c = 0 carry nothing.

    Args:
        n_nodes: number of neurons m.
        edges: undirected connections, shape (E, 2), int node indices, each pair once (either order).
        c: connection weights, shape (E,), in [0, 1].
        r0: initial reward r(0), shape (m,), non-negative.
        lam: discount factor lambda, in (0, 1).
        combine: "max" or "sum" over seeds.

    Returns:
        The reward r, shape (m,), non-negative; 0 where no seed can be reached.
    """
    e, w = _graph(n_nodes, edges, c)
    r0 = _vector("r0", r0, n_nodes)
    if r0.size and r0.min() < 0:
        raise ValueError(f"r0: expected non-negative initial reward, got min {r0.min()}")
    if not 0.0 < lam < 1.0:
        raise ValueError(f"lam: expected discount in (0, 1), got {lam!r}")
    seeds = np.flatnonzero(r0 > 0.0)
    if seeds.size == 0:
        return np.zeros(n_nodes)
    rows, cols, length = _edge_lengths(e, w, lam)
    if combine == "sum":
        g = _symmetric_csr(n_nodes, rows, cols, length)
        dist = dijkstra(g, directed=True, indices=seeds)
        return (r0[seeds, None] * np.exp(-dist.reshape(seeds.size, n_nodes))).sum(axis=0)
    if combine != "max":
        raise ValueError(f"combine: expected 'max' or 'sum', got {combine!r}")
    top = float(r0[seeds].max())
    # A virtual source, node n_nodes, with one directed edge to each seed.
    # Offset so no length is 0 (an explicit 0 would be ignored as "no edge"); subtracted again.
    offset = 1.0
    g = _symmetric_csr(n_nodes, rows, cols, length, source_to=seeds,
                       source_length=offset - np.log(r0[seeds] / top))
    dist = dijkstra(g, directed=True, indices=n_nodes)
    return top * np.exp(-(dist[:n_nodes] - offset))


def spread_reward_wave(
    n_nodes: int, edges: np.ndarray, c: np.ndarray, r0: np.ndarray, lam: float = 0.9
) -> np.ndarray:
    """Reference implementation of Eqs. 31-33 as the paper describes them (slow, for tests).

    Each seed p spreads separately as a wave: on every step each neuron on the front offers
    lambda c_ij r_i^p to its neighbours, which take it only when it increases their reward and
    then form the next front; the separate spreads are summed (Eq. 33).

    Args:
        n_nodes: number of neurons m.
        edges: undirected connections, shape (E, 2), int node indices.
        c: connection weights, shape (E,), in [0, 1].
        r0: initial reward r(0), shape (m,), non-negative.
        lam: discount factor lambda, in (0, 1).

    Returns:
        The reward r, shape (m,).
    """
    e, w = _graph(n_nodes, edges, c)
    r0 = _vector("r0", r0, n_nodes)
    src = np.concatenate([e[:, 0], e[:, 1]])
    dst = np.concatenate([e[:, 1], e[:, 0]])
    gain = lam * np.concatenate([w, w])
    total = np.zeros(n_nodes)
    for p in np.flatnonzero(r0 > 0.0):
        r = np.zeros(n_nodes)
        r[p] = r0[p]
        front = np.zeros(n_nodes, dtype=bool)
        front[p] = True
        while front.any():
            on = front[src]
            offer = np.zeros(n_nodes)
            np.maximum.at(offer, dst[on], gain[on] * r[src[on]])
            front = offer > r
            r = np.where(front, offer, r)
        total += r
    return total


# ----------------------------------------------------------------------------- Eq. 34


def desired_next_state(
    edges: np.ndarray,
    c: np.ndarray,
    s_r: np.ndarray,
    r: np.ndarray,
    active_threshold: float = 0.1,
    exclude_alpha: bool = False,
    softmax_temperature: float | None = None,
    relative_alpha: bool = False,
) -> np.ndarray:
    """Activity of the desired next state q^d (Eq. 34), scaled to [0, 1] by its maximum.

    q^d_i2 = sum over i1 in alpha, (i1, i2) connected, of c_i1i2 s^r_i1 r_i2, where alpha is the
    set of neurons with robot activity s^r above ``active_threshold`` (with ``relative_alpha``:
    above ``active_threshold`` times the largest s^r, so that alpha is never empty while some
    neuron has s^r > 0); both directions of every
    undirected connection count. As written, a neuron of alpha that neighbours other neurons of
    alpha is rated too, and with a wide alpha the robot's own neuron can get the largest q^d;
    ``exclude_alpha`` keeps q^d to the neighbours outside alpha. With ``softmax_temperature``
    the scaled q^d is read out by a softmax over the neurons Eq. 34 rates (those connected to
    alpha by a connection with c > 0, outside alpha with ``exclude_alpha``):
    exp(q_i / T) / sum_j exp(q_j / T), the text's "soft-max function to retrieve those with
    highest reward value"; it sums to 1 over them, and a rated neuron without reward keeps a share.

    Args:
        edges: undirected connections, shape (E, 2), int node indices.
        c: connection weights, shape (E,), in [0, 1].
        s_r: robot activity s^r of every neuron (Eq. 1), shape (m,), in [0, 1].
        r: reward of every neuron (Eq. 33), shape (m,), non-negative.
        active_threshold: activity above which a neuron belongs to alpha, [1].
        exclude_alpha: set q^d of alpha's own neurons to 0.
        softmax_temperature: temperature T of the softmax read-out, [1]; None: scaled q^d.
        relative_alpha: scale ``active_threshold`` by the largest s^r.

    Returns:
        q^d, shape (m,), in [0, 1]; all zeros when no neighbour of alpha has reward.
    """
    s = _vector("s_r", s_r)
    n = s.shape[0]
    e, w = _graph(n, edges, c)
    rr = _vector("r", r, n)
    threshold = active_threshold * float(s.max(initial=0.0)) if relative_alpha else active_threshold
    act = np.where(s > threshold, s, 0.0)
    i, j = e[:, 0], e[:, 1]
    drive = np.bincount(j, weights=w * act[i], minlength=n) + np.bincount(
        i, weights=w * act[j], minlength=n
    )
    q = drive * rr
    rated = drive > 0.0
    if exclude_alpha:
        q[act > 0.0] = 0.0
        rated &= act <= 0.0
    top = q.max() if n else 0.0
    if not top > 0.0:
        return np.zeros(n)
    q /= top
    if softmax_temperature is None:
        return q
    if not softmax_temperature > 0:
        raise ValueError(f"softmax_temperature: expected > 0, got {softmax_temperature!r}")
    z = np.where(rated, np.exp((q - 1.0) / softmax_temperature), 0.0)
    return z / z.sum()


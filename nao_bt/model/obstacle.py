"""Obstacle interaction (Eqs. 35-39): sonar normalization, sonar signal G, reflex command, weight adaptation."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nao_bt.errors import ConfigError


@dataclass(frozen=True)
class ObstacleConfig:
    """Parameters of the obstacle interaction model (Section 5.1, Table A3).

    Attributes:
        sonar_min: distance at and under which a normalized sonar reading is 0 (the near end of the
            band in which the Nao's sonars are reliable, paper Section 6), [m].
        sonar_max: distance at and beyond which a normalized sonar reading is 1 (the far end), [m].
        a: amplitude of G (Eq. 35), [1].
        b: slope of G (Eq. 35), [1 per unit of normalized reading].
        c: offset of G on s1 + s2 (Eq. 35), [1].
        gamma: G under which the reflex fires and the blocked connection is lowered, [1].
        c_o: reflex turn rate (Eq. 36), normalized moveToward theta, [1].
        e: robot activity s^r above which a connection's weight recovers (Eq. 39), [1].
        tau_1: learning rate of the blocked connection per walking step (Eq. 38; Table A3: 0.3),
            [1 per step].
        tau_2: recovery learning rate per walking step, smaller than tau_1 (Eq. 39; Table A3: 0.05),
            [1 per step].
        step_period: duration of the paper's "step" (one Nao walking step) over which tau_1 and
            tau_2 are defined; a call covering dt seconds applies 1 - (1 - tau)^(dt / step_period), [s].
        winner_only: Eq. 37 looks only at the connections of the robot's most active neuron (False:
            the product over every connection, as printed; see ``blocked_connection``).
        view_half_angle: Eq. 37 lowers only a connection pointing within this angle of the robot's
            heading, when the heading is known (the sonars' field of view), [rad].
        release: G above which a reflex that has fired hands control back (hysteresis: it fires at
            G < gamma and keeps turning until G > release), [1].
        backward_fraction: G / gamma under which the robot also walks backwards (paper: 0.8), [1].
        backward_speed: forward speed fraction while backing off (negative = backwards; not in the
            paper, "slowly"), normalized moveToward x, [1].
        recover_up_only: Eq. 39 only raises weights (c < G), never lowers them, and Eq. 38 in
            ``adapt_activation`` only lowers (False: as printed, c moves towards G either way, so
            near a wall, gamma < G < 1, Eq. 39 lowers every connection around the robot alike).
        compound: Eq. 38's target is G times the blocked connection's weight when the reflex fired
            (``activation_target``), so repeated blocks of one connection compound (False: G, as
            printed: with the reflex firing at G of about 0.4, a weight never falls under that).
        min_block_steps: the tick on which the reflex fires applies Eq. 38 for at least this many
            walking steps (``step_period``), later ticks of the activation their own duration; an
            activation is at least one step against the obstacle (0: the tick's duration only), [steps].
        hold_activation: Eqs. 36-37 are evaluated once, when the reflex fires, and held for the
            activation: the turn side (a tie of the normalized readings broken by the raw
            distances) and the blocked connection with the q^d of that moment (``reflex.Reflex``);
            False: both re-evaluated on every reading with G < gamma, as printed (Eq. 36's "else"
            turns right on a tie; Eq. 37 from the current s^r and the reward held since the onset).
        weighted_argmax: Eq. 37 ranks each directed connection by c s^r_i1 q^d_i2, its term in
            Eq. 34's sum, instead of s^r_i1 q^d_i2 (False: as printed; the argmax then ignores c, so
            once the blocked connection is at 0 every later block lowers it again, while the
            other connections into the same neuron keep its q^d, and the robot's heading, as before).
        recover_in_view: Eq. 39 raises only connections the sonars look along: from an end with
            s^r > e towards the other end within ``view_half_angle`` of the robot's heading, when the
            heading is known (False: every connection around the robot, as printed; a robot turning
            on the spot beside a blocked gap then recovered the gap's connections while it faced
            the free side, as fast as the reflex lowered them when it faced the gap).
    """

    sonar_min: float = 0.3  # [m] paper, Section 6
    sonar_max: float = 0.8  # [m] paper, Section 6
    a: float = 1.0  # [1] Table A3
    b: float = 10.0  # [1] Table A3
    c: float = 0.5  # [1] Table A3
    gamma: float = 0.45  # [1] Table A3
    c_o: float = 0.25  # [1] Table A3, normalized turn rate
    e: float = 0.3  # [1] Table A3, threshold on s^r
    tau_1: float = 0.8  # [1 per step] Table A3: 0.3; ours: one step against an obstacle takes c 80 % of the way to G
    tau_2: float = 0.003  # [1 per step] Table A3: 0.05; ours: about 6 minutes of clear readings from 0 to 0.9
    step_period: float = 0.5  # [s] one walking step (the sim's gait: 1 Hz cycle, two steps)
    winner_only: bool = False  # True: Eq. 37 from the robot's most active neuron only
    view_half_angle: float = 1.0  # [rad] about 57 deg: two 60 deg cones aimed 20-25 deg out (our choice)
    release: float = 0.8  # [1] a firing reflex hands back control once G > release (our choice)
    backward_fraction: float = 0.8  # [1] paper, Section 5.1
    backward_speed: float = -0.2  # [1] our choice
    recover_up_only: bool = True  # our choice (docs/model.md, Obstacle interaction)
    compound: bool = True  # our choice (docs/model.md, Obstacle interaction)
    min_block_steps: float = 1.0  # [steps] our choice (docs/model.md, Obstacle interaction)
    hold_activation: bool = True  # our choice (docs/model.md, Obstacle interaction)
    weighted_argmax: bool = True  # our choice (docs/model.md, Obstacle interaction)
    recover_in_view: bool = True  # our choice (docs/model.md, Obstacle interaction)

    def __post_init__(self) -> None:
        checks = [
            ("sonar_min", 0.0 <= self.sonar_min < self.sonar_max, "in [0, sonar_max) m"),
            ("sonar_max", self.sonar_max < math.inf, "finite, m"),
            ("a", 0.0 < self.a <= 1.0, "in (0, 1] (G is compared with weights in [0, 1])"),
            ("b", self.b > 0.0, "> 0"),
            ("gamma", 0.0 < self.gamma < self.a, "in (0, a)"),
            ("c_o", 0.0 <= self.c_o <= 1.0, "in [0, 1]"),
            ("e", 0.0 <= self.e < 1.0, "in [0, 1)"),
            ("tau_1", 0.0 < self.tau_1 <= 1.0, "in (0, 1]"),
            ("tau_2", 0.0 < self.tau_2 <= 1.0, "in (0, 1]"),
            ("step_period", self.step_period > 0.0, "> 0 s"),
            ("view_half_angle", 0.0 < self.view_half_angle <= math.pi, "in (0, pi] rad"),
            ("release", self.gamma <= self.release < self.a, "in [gamma, a)"),
            ("backward_fraction", 0.0 <= self.backward_fraction <= 1.0, "in [0, 1]"),
            ("backward_speed", -1.0 <= self.backward_speed <= 0.0, "in [-1, 0]"),
            ("min_block_steps", 0.0 <= self.min_block_steps <= 10.0, "in [0, 10] steps"),
        ]
        for name, ok, want in checks:
            if not ok:
                raise ConfigError(f"ObstacleConfig.{name}: expected {want}, got {getattr(self, name)!r}")
        if not np.isfinite(self.c):
            raise ConfigError(f"ObstacleConfig.c: expected a finite number, got {self.c!r}")
        for name in ("winner_only", "recover_up_only", "compound", "hold_activation", "recover_in_view",
                     "weighted_argmax"):
            if not isinstance(getattr(self, name), bool):
                raise ConfigError(f"ObstacleConfig.{name}: expected true or false, got {getattr(self, name)!r}")


def normalize_sonar(distance_m: np.ndarray | float, config: ObstacleConfig | None = None) -> np.ndarray:
    """Normalized sonar reading for Eq. 35: 0 at or under sonar_min, 1 at sonar_max and beyond.

    s = clip((d - sonar_min) / (sonar_max - sonar_min), 0, 1). With the paper's G(s1, s2) (a = 1,
    b = 10, c = 0.5) and gamma = 0.45 the reflex then fires when the mean distance is under about 0.42 m.

    Args:
        distance_m: sonar distance(s), any shape, [m].
        config: parameters (defaults if None).

    Returns:
        The normalized reading(s), same shape, in [0, 1], [1].
    """
    cfg = config or ObstacleConfig()
    span = cfg.sonar_max - cfg.sonar_min
    return np.clip((np.asarray(distance_m, dtype=float) - cfg.sonar_min) / span, 0.0, 1.0)


def _reading(name: str, s: float) -> float:
    v = float(s)
    if not (0.0 <= v <= 1.0):
        raise ValueError(f"{name}: expected a normalized sonar reading in [0, 1], got {s!r}")
    return v


def obstacle_signal(s1: float, s2: float, config: ObstacleConfig | None = None) -> float:
    """The sonar signal G (Eq. 35): G = a / (1 + exp(-b (s1 + s2 - c))).

    Args:
        s1: left normalized sonar reading (``normalize_sonar``), [1] in [0, 1].
        s2: right normalized sonar reading, [1] in [0, 1].
        config: parameters (Table A3 defaults if None).

    Returns:
        G in (0, a): small when an obstacle is close, near a when the way is clear.
    """
    cfg = config or ObstacleConfig()
    x = _reading("s1", s1) + _reading("s2", s2) - cfg.c
    return float(cfg.a / (1.0 + np.exp(-cfg.b * x)))


def reflex_active(G: float, config: ObstacleConfig | None = None) -> bool:
    """Whether the reflex fires and the blocked connection adapts: G < gamma (Eqs. 36-38)."""
    cfg = config or ObstacleConfig()
    return bool(G < cfg.gamma)


def reflex_command(
    s1: float, s2: float, G: float, config: ObstacleConfig | None = None
) -> tuple[float, float]:
    """The reflex's walking command (Eq. 36, and backing off when G < 0.8 gamma).

    The paper writes Delta O = -c_o if s1 > s2 else +c_o with its Eq. 26 sign, in which a negative
    Delta O turns towards larger orientation angles; in this project theta > 0 is counter-clockwise
    (towards larger image angles), so theta = -Delta O: the robot turns left (theta = +c_o) when the
    left reading s1 is larger (freer), and right otherwise (also on a tie, the paper's "else").

    Args:
        s1: left normalized sonar reading, [1] in [0, 1].
        s2: right normalized sonar reading, [1] in [0, 1].
        G: the sonar signal of Eq. 35, [1].
        config: parameters (Table A3 defaults if None).

    Returns:
        (forward, turn): moveToward x and theta fractions, [1]; (0, 0) when G >= gamma (no reflex),
        forward = backward_speed when G < backward_fraction * gamma, else 0 (turn on the spot).
    """
    cfg = config or ObstacleConfig()
    left, right = _reading("s1", s1), _reading("s2", s2)
    if not G < cfg.gamma:
        return 0.0, 0.0
    turn = cfg.c_o if left > right else -cfg.c_o
    forward = cfg.backward_speed if G < cfg.backward_fraction * cfg.gamma else 0.0
    return float(forward), float(turn)


def _edges(edges: np.ndarray, n: int | None = None) -> np.ndarray:
    e = np.asarray(edges)
    if e.ndim != 2 or e.shape[1] != 2 or (e.size and not np.issubdtype(e.dtype, np.integer)):
        raise ValueError(f"edges: expected integer shape (E, 2), got {e.dtype} {e.shape}")
    if n is not None and e.size and (e.min() < 0 or e.max() >= n):
        raise ValueError(f"edges: expected node indices in [0, {n}), got [{e.min()}, {e.max()}]")
    return e.reshape(-1, 2)


def _activity(name: str, x: np.ndarray) -> np.ndarray:
    a = np.asarray(x, dtype=np.float64)
    if a.ndim != 1 or not np.all(np.isfinite(a)):
        raise ValueError(f"{name}: expected a finite vector of shape (m,), got shape {a.shape}")
    return a


def _weights(c: np.ndarray, n_edges: int | None = None) -> np.ndarray:
    w = np.array(c, dtype=np.float64)  # a copy: callers' arrays are never changed
    if w.ndim != 1 or (n_edges is not None and w.shape[0] != n_edges):
        raise ValueError(f"c: expected shape ({n_edges if n_edges is not None else 'E'},), got {w.shape}")
    if not np.all(np.isfinite(w)):
        raise ValueError("c: expected finite connection weights, got NaN or inf")
    return w


def in_view(edges: np.ndarray, positions: np.ndarray, heading: float, half_angle: float) -> tuple[np.ndarray, np.ndarray]:
    """Which directions of each connection point within ``half_angle`` of the robot's heading.

    Args:
        edges: undirected connections, shape (E, 2), int node indices.
        positions: neuron positions, shape (m, 2), [px].
        heading: the robot's orientation O^p, image angle (Eq. 15 convention), [rad].
        half_angle: largest angle between a direction and the heading, [rad].

    Returns:
        (forward, backward): bool arrays of shape (E,), True where edges[k, 0] -> edges[k, 1]
        (forward) or edges[k, 1] -> edges[k, 0] (backward) lies in view.
    """
    e = _edges(edges)
    pos = np.asarray(positions, dtype=np.float64)
    d = pos[e[:, 1]] - pos[e[:, 0]]
    ang = np.arctan2(d[:, 0], d[:, 1])  # i1 -> i2 (Eq. 15); i2 -> i1 is ang + pi
    cos_lim = math.cos(half_angle)
    return np.cos(ang - heading) >= cos_lim, np.cos(ang + math.pi - heading) >= cos_lim


def blocked_connection(
    edges: np.ndarray,
    s_r: np.ndarray,
    q_d: np.ndarray,
    winner_only: bool = False,
    positions: np.ndarray | None = None,
    heading: float = math.nan,
    half_angle: float = math.pi,
    c: np.ndarray | None = None,
) -> int:
    """The connection along the current travelling direction (Eq. 37).

    (i1, i2*) = argmax over directed connections of s^r_i1 q^d_i2, both directions of every
    undirected connection considered. This is the connection that feeds the action layer most
    (Eq. 14 sums s^r_i1 q^d_i2 over the same pairs), so lowering it turns the robot away. With
    ``positions`` and a finite ``heading``, only connections i1 -> i2 pointing within
    ``half_angle`` of the robot's heading count: the sonars report what is in front of the robot;
    without the test, where neurons lie closer together than the width of s^r, the product also
    picked connections of the way round the obstacle (to the robot's side, near the goal, so with a
    large q^d). ``winner_only`` restricts i1 to the robot's most active neuron. With weights ``c``
    each product is multiplied by its connection's weight (its term in Eq. 34's q^d), so a
    connection already at 0 is not chosen again while another one still leads into the same neuron.

    Args:
        edges: undirected connections, shape (E, 2), int node indices.
        s_r: robot activity (Eq. 1), shape (m,).
        q_d: desired next state (Eq. 34), shape (m,).
        winner_only: consider only connections of the neuron with the largest s^r (False: Eq. 37 as
            printed, every directed connection).
        positions: neuron positions, shape (m, 2), [px]; None: no direction test.
        heading: the robot's orientation O^p, image angle (Eq. 15 convention), [rad]; nan: no test.
        half_angle: largest angle between a connection i1 -> i2 and the heading, [rad].
        c: connection weights, shape (E,), in [0, 1]; None: the products as printed.

    Returns:
        The index of that connection in ``edges``, or -1 when every product is 0 (no travelling
        direction: nothing to lower).
    """
    s = _activity("s_r", s_r)
    q = _activity("q_d", q_d)
    if q.shape != s.shape:
        raise ValueError(f"q_d: expected shape {s.shape} like s_r, got {q.shape}")
    e = _edges(edges, s.shape[0])
    if e.shape[0] == 0:
        return -1
    if winner_only and s.size:
        s = np.where(np.arange(s.shape[0]) == int(np.argmax(s)), s, 0.0)
    fwd = s[e[:, 0]] * q[e[:, 1]]
    bwd = s[e[:, 1]] * q[e[:, 0]]
    if c is not None:
        w = _weights(c, e.shape[0])
        fwd, bwd = fwd * w, bwd * w
    if positions is not None and math.isfinite(heading):
        pos = np.asarray(positions, dtype=np.float64)
        if pos.shape != (s.shape[0], 2):
            raise ValueError(f"positions: expected shape ({s.shape[0]}, 2) in px, got {pos.shape}")
        ahead, behind = in_view(e, pos, heading, half_angle)
        fwd = np.where(ahead, fwd, 0.0)
        bwd = np.where(behind, bwd, 0.0)
    score = np.maximum(fwd, bwd)
    k = int(np.argmax(score))
    return k if score[k] > 0.0 else -1


def adapt_blocked(c: np.ndarray, edge: int, G: float, tau_1: float = 0.3) -> np.ndarray:
    """Lower the blocked connection towards G (Eq. 38): c += tau_1 (G - c) on that edge only.

    Args:
        c: connection weights, shape (E,), in [0, 1].
        edge: index from ``blocked_connection``; -1 changes nothing.
        G: the sonar signal of Eq. 35, [1].
        tau_1: learning rate, [1].

    Returns:
        The new weights, shape (E,), clipped to [0, 1] (a new array).
    """
    w = _weights(c)
    if edge == -1:
        return np.clip(w, 0.0, 1.0)
    if not 0 <= edge < w.shape[0]:
        raise ValueError(f"edge: expected an index in [0, {w.shape[0]}) or -1, got {edge}")
    w[edge] += tau_1 * (float(G) - w[edge])
    return np.clip(w, 0.0, 1.0)


def recover(
    c: np.ndarray,
    edges: np.ndarray,
    s_r: np.ndarray,
    G: float,
    e: float = 0.3,
    tau_2: float = 0.05,
    up_only: bool = False,
    positions: np.ndarray | None = None,
    heading: float = math.nan,
    half_angle: float = math.pi,
) -> np.ndarray:
    """Move the connections around the robot towards G (Eq. 39): c += tau_2 (G - c).

    Every connection with an end neuron whose robot activity s^r exceeds e adapts (the
    connections are undirected, so either end may be the paper's i1). With ``up_only`` only
    connections weaker than G change (a recovery, never a lowering). With ``positions`` and a
    finite ``heading`` a connection adapts only from an end with s^r > e whose way to the other end
    points within ``half_angle`` of the heading (the sonars read along it).

    Args:
        c: connection weights, shape (E,), in [0, 1].
        edges: undirected connections, shape (E, 2), int node indices.
        s_r: robot activity (Eq. 1), shape (m,).
        G: the sonar signal of Eq. 35, [1].
        e: activity threshold, [1].
        tau_2: learning rate, [1].
        up_only: change only weights below G.
        positions: neuron positions, shape (m, 2), [px]; None: no direction test.
        heading: the robot's orientation O^p, image angle, [rad]; nan: no direction test.
        half_angle: largest angle between a connection's direction and the heading, [rad].

    Returns:
        The new weights, shape (E,), clipped to [0, 1] (a new array).
    """
    s = _activity("s_r", s_r)
    ed = _edges(edges, s.shape[0])
    w = _weights(c, ed.shape[0])
    if positions is not None and math.isfinite(heading):
        pos = np.asarray(positions, dtype=np.float64)
        if pos.shape != (s.shape[0], 2):
            raise ValueError(f"positions: expected shape ({s.shape[0]}, 2) in px, got {pos.shape}")
        ahead, behind = in_view(ed, pos, heading, half_angle)
        near = ((s[ed[:, 0]] > e) & ahead) | ((s[ed[:, 1]] > e) & behind)
    else:
        near = (s[ed[:, 0]] > e) | (s[ed[:, 1]] > e)
    if up_only:
        near &= w < float(G)
    w[near] += tau_2 * (float(G) - w[near])
    return np.clip(w, 0.0, 1.0)


def rate_for(tau: float, dt: float | None, step_period: float) -> float:
    """A learning rate per walking step as the rate of one call covering dt seconds.

    Applying c += r (G - c) n times with r = 1 - (1 - tau)^(1/n) moves c as far as one step of tau,
    so the adaptation depends on time, not on how often the control loop runs.

    Args:
        tau: learning rate per step, [1] in (0, 1].
        dt: time covered by the call, [s]; None: one step (tau itself).
        step_period: duration of one step, [s].

    Returns:
        The rate for the call, [1] in [0, 1].
    """
    if dt is None:
        return float(tau)
    t = float(dt)
    if not (np.isfinite(t) and t >= 0.0):
        raise ValueError(f"dt: expected a finite time >= 0 s, got {dt!r}")
    if tau >= 1.0:
        return 1.0 if t > 0.0 else 0.0
    return float(-np.expm1(np.log1p(-tau) * t / step_period))


def activation_target(G: float, onset_weight: float, config: ObstacleConfig | None = None) -> float:
    """The value Eq. 38 moves the blocked connection towards during one reflex activation.

    As printed the target is G. With ``config.compound`` it is G times the connection's weight
    when this activation began, so each new block of the same connection lowers it further
    (1 -> G -> G^2 ...): the reflex fires at G of about 0.4, and a connection the robot is blocked
    on again and again would otherwise stay at about 0.4, not enough to make a detour win.

    Args:
        G: the sonar signal of Eq. 35, [1].
        onset_weight: the blocked connection's weight c when the reflex fired, [1] in [0, 1].
        config: parameters (Table A3 defaults if None).

    Returns:
        The target weight, [1] in [0, 1].
    """
    cfg = config or ObstacleConfig()
    c0 = float(onset_weight)
    if not (0.0 <= c0 <= 1.0):
        raise ValueError(f"onset_weight: expected a connection weight in [0, 1], got {onset_weight!r}")
    return float(np.clip(G * c0 if cfg.compound else G, 0.0, 1.0))


def adapt_activation(
    c: np.ndarray,
    edges: np.ndarray,
    s_r: np.ndarray,
    G: float,
    edge: int,
    onset_weight: float,
    config: ObstacleConfig | None = None,
    dt: float | None = None,
    positions: np.ndarray | None = None,
    heading: float = math.nan,
) -> np.ndarray:
    """One reading's adaptation when the blocked connection is fixed for the whole reflex activation.

    When G < gamma, Eq. 38 moves connection ``edge`` (chosen by ``blocked_connection`` when the
    reflex fired) towards ``activation_target`` (never upwards with ``recover_up_only``: a weight
    already under the target, lowered meanwhile by something else, stays); when G > gamma, Eq. 39
    (``recover``; with ``recover_in_view``, ``positions`` and a finite ``heading``, only the
    connections in the sonars' view).

    Args:
        c: connection weights, shape (E,), in [0, 1].
        edges: undirected connections, shape (E, 2), int node indices.
        s_r: robot activity (Eq. 1), shape (m,).
        G: the sonar signal of Eq. 35, [1].
        edge: the blocked connection's index, or -1 (nothing to lower).
        onset_weight: that connection's weight when the reflex fired, [1].
        config: parameters (Table A3 defaults if None).
        dt: time the reading stands for, [s]; None: one walking step.
        positions: neuron positions, shape (m, 2), [px], for ``recover_in_view``; None: no test.
        heading: the robot's orientation O^p, image angle, [rad]; nan: no test.

    Returns:
        The new weights, shape (E,), in [0, 1] (a new array).
    """
    cfg = config or ObstacleConfig()
    if G < cfg.gamma:
        rate = rate_for(cfg.tau_1, dt, cfg.step_period)
        target = activation_target(G, onset_weight, cfg)
        if cfg.recover_up_only and 0 <= edge < np.asarray(c).shape[0]:
            target = min(target, float(np.asarray(c, dtype=float)[edge]))  # Eq. 38 only lowers
        return adapt_blocked(c, edge, target, rate)
    if G > cfg.gamma:
        rate = rate_for(cfg.tau_2, dt, cfg.step_period)
        view = positions if cfg.recover_in_view else None
        return recover(c, edges, s_r, G, cfg.e, rate, cfg.recover_up_only, view, heading, cfg.view_half_angle)
    return np.clip(_weights(c), 0.0, 1.0)

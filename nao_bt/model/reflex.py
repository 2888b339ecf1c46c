"""The sonar reflex (Eqs. 35-36) and the map adaptation it drives (Eqs. 37-39), one control tick at a time."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from nao_bt.model import obstacle as obs
from nao_bt.model.obstacle import ObstacleConfig
from nao_bt.model.sensorimotor_map import SensorimotorMap

#: A planning tick at most this many control periods old gives the travelling direction for Eq. 37.
PLAN_MAX_AGE_PERIODS: float = 2.0
#: The reflex's parameters without a map.
_DEFAULT_OBSTACLE = ObstacleConfig()


@dataclass(frozen=True)
class ReflexStep:
    """What one reflex tick decided.

    Attributes:
        G: the sonar signal of Eq. 35, [1].
        s1: left normalized sonar reading, [1] in [0, 1].
        s2: right normalized sonar reading, [1] in [0, 1].
        firing: G < gamma (Eq. 36): the reflex fires and the held connection is lowered.
        holding: an activation that began on an earlier tick goes on: G < ObstacleConfig.release
            (hysteresis; also True while firing again).
        forward: moveToward x of the reflex command, [1] (negative: backing off; 0 while only holding).
        turn: moveToward theta of the reflex command, [1] (the side chosen at onset times c_o).
        threshold: what G was compared with: gamma while firing, release while only holding, [1].
        blocked_edge: the connection held for this activation (Eq. 37), or -1.
        lowered: Eq. 38 lowered the held connection on this tick.
        events: (name, data) pairs to record: ("reflex_on", G, s1, s2, edge, c0) on the tick an
            activation begins, ("reflex_off", duration [s], lowered, G) on the tick it ends.
    """

    G: float
    s1: float
    s2: float
    firing: bool
    holding: bool
    forward: float
    turn: float
    threshold: float
    blocked_edge: int
    lowered: bool
    events: tuple[tuple[str, dict[str, Any]], ...] = field(default=())

    @property
    def active(self) -> bool:
        """The reflex has control this tick (firing or holding)."""
        return self.firing or self.holding


class Reflex:
    """The obstacle reflex with its activation state; adapts a map's connection weights when given one.

    Each tick: s1, s2 from the sonar distances (``obstacle.normalize_sonar``), G (Eq. 35) and the
    reflex command (Eq. 36, backing off under 0.8 gamma). With a map and robot hypotheses, and
    ``adapt``: on the tick the reflex fires, Eq. 37 picks the connection along the travelling
    direction (the robot activity now times q^d from the reward of the last planning tick, if that
    is at most PLAN_MAX_AGE_PERIODS control periods old; only connections in the sonars' view) and
    holds it, with its weight c0 at that moment, for the whole activation; while G < gamma that
    connection moves towards G c0 (Eq. 38, ``obstacle.adapt_activation``), and when G > gamma the
    connections around the robot recover towards G (Eq. 39). Rates scale to the control period;
    the firing tick counts as at least ``ObstacleConfig.min_block_steps`` walking steps. Without a
    map the reflex commands and adapts nothing.

    Once fired, the reflex keeps control until G rises above ``ObstacleConfig.release``
    (hysteresis), turning the whole time to the side chosen when it fired (the freer sonar; a tie of
    the normalized readings is broken by the raw distances), walking backwards only while
    G < 0.8 gamma. With ``ObstacleConfig.hold_activation`` false, every tick with G < gamma
    re-evaluates Eq. 36's side (``obstacle.reflex_command``) and Eq. 37's connection (the robot
    activity now, q^d from the reward held since the onset), as printed.

    Attributes:
        active_since: time the current activation began, [s], or None while clear.
        n_lowered: Eq. 38 updates made during the current activation.
        last_G: the sonar signal of the last tick, [1].
        travel_q_d: q^d (Eq. 34) when the reflex fired (or, without hold_activation, on this tick),
            for Eq. 37, shape (m,), or None (clear, or no recent planning tick: nothing is lowered).
        travel_r: the reward of the planning tick used at the onset, shape (m,), or None.
        turn_sign: side of the current activation's turn, +1 left, -1 right (0 before the first).
        blocked_edge: the connection Eq. 37 chose when the reflex fired, or -1.
        onset_weight: that connection's weight when the reflex fired, [1].
    """

    def __init__(self) -> None:
        self.active_since: float | None = None
        self.n_lowered = 0
        self.last_G = float("nan")
        self.travel_q_d: np.ndarray | None = None
        self.travel_r: np.ndarray | None = None
        self.turn_sign = 0.0
        self.blocked_edge = -1
        self.onset_weight = 1.0

    def step(
        self,
        sonar_m: np.ndarray,
        now: float,
        control_period: float,
        smap: SensorimotorMap | None = None,
        robot: Any = None,
        heading: float = math.nan,
        plan_reward: np.ndarray | None = None,
        plan_t: float = -math.inf,
        adapt: bool = True,
    ) -> ReflexStep:
        """One control tick of the reflex and of the adaptation it drives.

        Args:
            sonar_m: left and right sonar distances, shape (2,), [m].
            now: time of this tick, [s].
            control_period: time one tick stands for, [s].
            smap: the map to adapt, or None (command only; ObstacleConfig defaults).
            robot: the robot's hypotheses (positions (n, 2) [px] and weights (n,)), or None.
            heading: the robot's orientation O^p, image angle, [rad].
            plan_reward: the spread reward r of the last planning tick, shape (m,), or None.
            plan_t: time of that planning tick, [s].
            adapt: adapt the map's weights (Eqs. 37-39).

        Returns:
            The tick's G, command, held connection and events.
        """
        cfg = smap.config.obstacle if smap is not None else _DEFAULT_OBSTACLE
        metres = np.asarray(sonar_m, dtype=float).reshape(2)
        sonar = np.clip(obs.normalize_sonar(metres, cfg), 0.0, 1.0)
        s1, s2 = float(sonar[0]), float(sonar[1])
        can_adapt = adapt and smap is not None and smap.n_neurons > 0 and robot is not None and len(robot) > 0
        G = obs.obstacle_signal(s1, s2, cfg)
        firing = obs.reflex_active(G, cfg)
        forward, _ = obs.reflex_command(s1, s2, G, cfg)
        lowered = False
        if can_adapt:
            assert smap is not None
            s_r = smap.robot_activity(robot)
            n_e = smap.graph.n_edges
            dt = control_period
            if firing and self.active_since is None:
                self._choose_blocked(smap, s_r, heading, plan_reward, plan_t, now, control_period)
                dt = max(dt, cfg.min_block_steps * cfg.step_period)  # at least one step against it
            elif firing and not cfg.hold_activation:
                self._rechoose_blocked(smap, s_r, heading)
            if n_e:
                edge = self.blocked_edge if firing and self.blocked_edge < n_e else -1
                smap.adapt_to_obstacle(s_r, G, edge, self.onset_weight, dt, heading)
                if edge >= 0:
                    self.n_lowered += 1
                    lowered = True
        self.last_G = G
        holding = self.active_since is not None and G < cfg.release
        if firing or holding:
            events: tuple[tuple[str, dict[str, Any]], ...] = ()
            if firing and not cfg.hold_activation:
                self.turn_sign = 1.0 if s1 > s2 else -1.0  # Eq. 36 on this reading
            if self.active_since is None:
                self.active_since = now
                if cfg.hold_activation:
                    self.turn_sign = self._turn_sign(s1, s2, metres)
                events = (("reflex_on", {"G": G, "s1": s1, "s2": s2, "edge": self.blocked_edge,
                                         "c0": self.onset_weight}),)
            return ReflexStep(G, s1, s2, firing, holding, forward if firing else 0.0,
                              self.turn_sign * cfg.c_o, cfg.gamma if firing else cfg.release, self.blocked_edge,
                              lowered, events)
        events = ()
        if self.active_since is not None:
            events = (("reflex_off", {"duration": now - self.active_since, "lowered": self.n_lowered, "G": G}),)
            self.active_since = None
            self.n_lowered = 0
        self.travel_q_d = None
        self.travel_r = None
        self.blocked_edge = -1
        return ReflexStep(G, s1, s2, False, False, 0.0, 0.0, cfg.gamma, -1, lowered, events)

    @staticmethod
    def backs_off(sonar_m: np.ndarray, smap: SensorimotorMap | None = None) -> bool:
        """Whether the readings are close enough for the reflex to walk backwards: G < backward_fraction gamma.

        Args:
            sonar_m: left and right sonar distances, shape (2,), [m].
            smap: the map whose ObstacleConfig applies, or None (defaults).
        """
        cfg = smap.config.obstacle if smap is not None else _DEFAULT_OBSTACLE
        s = np.clip(obs.normalize_sonar(np.asarray(sonar_m, dtype=float).reshape(2), cfg), 0.0, 1.0)
        return bool(obs.obstacle_signal(float(s[0]), float(s[1]), cfg) < cfg.backward_fraction * cfg.gamma)

    @staticmethod
    def _turn_sign(s1: float, s2: float, metres: np.ndarray) -> float:
        """Eq. 36's side, +1 (left, counter-clockwise) or -1: the freer sonar; on a tie of the normalized
        readings (both under sonar_min or both beyond sonar_max) the raw distances decide, right if equal."""
        if s1 != s2:
            return 1.0 if s1 > s2 else -1.0
        return 1.0 if float(metres[0]) > float(metres[1]) else -1.0

    def _choose_blocked(self, smap: SensorimotorMap, s_r: np.ndarray, heading: float,
                        plan_reward: np.ndarray | None, plan_t: float, now: float, control_period: float) -> None:
        """Eq. 37 when the reflex fires: the connection along the travelling direction, in the sonars'
        view, held (with its weight now) for the whole activation; -1 without a travelling direction."""
        fresh = (plan_reward is not None and plan_reward.shape == s_r.shape
                 and not now - plan_t > PLAN_MAX_AGE_PERIODS * control_period + 1e-9)
        self.travel_r = plan_reward if fresh else None
        self.travel_q_d = smap.travel_q_d(s_r, plan_reward) if fresh else None
        self.blocked_edge, self.onset_weight = -1, 1.0
        g = smap.graph
        if self.travel_q_d is None or g.n_edges == 0:
            return
        self.blocked_edge = smap.blocked_connection(s_r, self.travel_q_d, heading)
        if self.blocked_edge >= 0:
            self.onset_weight = float(g.edge_c[self.blocked_edge])


    def _rechoose_blocked(self, smap: SensorimotorMap, s_r: np.ndarray, heading: float) -> None:
        """Eq. 37 on a later firing tick (hold_activation false): q^d from the onset's reward with the
        robot activity and weights now; a newly chosen connection takes its weight now as c0."""
        g = smap.graph
        if self.travel_r is None or self.travel_r.shape != s_r.shape or g.n_edges == 0:
            return
        self.travel_q_d = smap.travel_q_d(s_r, self.travel_r)
        edge = smap.blocked_connection(s_r, self.travel_q_d, heading)
        if edge != self.blocked_edge:
            self.blocked_edge = edge
            self.onset_weight = float(g.edge_c[edge]) if edge >= 0 else 1.0

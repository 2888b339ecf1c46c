"""SonarReflex: the obstacle reflex (Eqs. 35-36, backing off under 0.8 gamma) and map adaptation (Eqs. 37-39)."""

from __future__ import annotations

from typing import Any

import numpy as np
from py_trees.common import Status

from nao_bt.bt import blackboard as bbk
from nao_bt.bt.context import TreeContext
from nao_bt.bt.leaves.base import NaoLeaf
from nao_bt.bt.ports import ESTIMATE_IN, MAP_IN, OBSERVATION_IN, PLAN_IN
from nao_bt.bt.registry import Port, register
from nao_bt.model import obstacle as obstacle_model
from nao_bt.model import reward as reward_model
from nao_bt.model.config import MapConfig
from nao_bt.types import Command


_DEFAULT_OBSTACLE = MapConfig().obstacle


@register(
    "SonarReflex",
    ports=(
        Port(
            "adapt",
            "bool",
            True,
            description="adapt connection weights: Eqs. 37-38 while firing, Eq. 39 while clear",
        ),
        OBSERVATION_IN,
        ESTIMATE_IN,
        MAP_IN,
        PLAN_IN,
    ),
)
class SonarReflex(NaoLeaf):
    """The reflex guard: RUNNING (turning away, backing off) while G < gamma, FAILURE while clear.

    Put it first under a ReactiveFallback, above the navigation: it is then evaluated every
    tick, and on the tick it fires the Selector stops (terminates) the running navigation.
    Each tick it also adapts the map (with ``adapt``): when the reflex fires, Eq. 37 picks the
    connection along the travelling direction (the robot activity now times q^d from the reward of
    the last navigation Plan; only connections in the sonars' view) and holds it, with its weight
    at that moment c0, for the whole activation; while G < gamma that connection moves towards
    G c0 (Eq. 38 with ``ObstacleConfig.compound``: repeated blocks compound); when G > gamma the
    connections around the robot recover towards G (Eq. 39, upwards only with
    ``ObstacleConfig.recover_up_only``). Both scale their rates to the control period
    (ObstacleConfig.step_period); the tick on which the reflex fires counts as at least
    ``ObstacleConfig.min_block_steps`` walking steps for Eq. 38. So no separate always-running
    obstacle-memory leaf is needed: being first under the ReactiveFallback, this leaf is ticked on
    every tick of the arbitration.

    Once fired, the reflex keeps control until G rises above ``ObstacleConfig.release`` (0.8;
    hysteresis: released at gamma, the robot hovered at the 0.42 m threshold, the reflex and the
    navigation taking turns every tick or two), turning the whole time to the side chosen when it
    fired (Eq. 36; a tie of the normalized readings is broken by the raw distances), walking
    backwards only while G < 0.8 gamma. Eqs. 38-39 follow G itself: Eq. 38 while G < gamma.

    The blocked connection is held for the whole activation: q^d recomputed with the lowered
    weight, or the heading changed by the reflex's turn, would point Eq. 37 at the next-best
    connection on the following ticks, and the reflex would lower the way around the obstacle too.

    Attributes:
        active_since: simulated time the reflex fired, or None while clear.
        n_lowered: Eq. 38 updates made during the current activation.
        last_G: the sonar signal of the last tick, [1].
        travel_q_d: q^d (Eq. 34) when the reflex fired, for Eq. 37, shape (m,), or None (clear, or
            no navigation step just before: nothing is lowered).
        turn_sign: side of the current activation's turn, +1 left, -1 right (0 before the first).
        blocked_edge: the connection Eq. 37 chose when the reflex fired, or -1.
        onset_weight: that connection's weight when the reflex fired, [1].
    """

    def __init__(self, name: str, ports: dict[str, Any], context: TreeContext) -> None:
        super().__init__(name, ports, context)
        self.active_since: float | None = None
        self.n_lowered = 0
        self.last_G = float("nan")
        self.travel_q_d: np.ndarray | None = None
        self.turn_sign = 0.0
        self.blocked_edge = -1
        self.onset_weight = 1.0

    def update(self) -> Status:
        """Fire or stand aside; adapt the map."""
        obs = self.get(bbk.OBSERVATION)
        if obs is None:
            self.feedback_message = "no sonar reading"
            return Status.FAILURE
        smap = self.get(bbk.MAP)
        cfg = smap.config.obstacle if smap is not None else _DEFAULT_OBSTACLE
        sonar = np.clip(np.asarray(obs.sonar_norm, dtype=float).reshape(2), 0.0, 1.0)
        s1, s2 = float(sonar[0]), float(sonar[1])
        est = self.get(bbk.ESTIMATE)
        can_adapt = (
            self.port("adapt") and smap is not None and smap.n_neurons > 0 and est is not None and len(est.robot) > 0
        )
        G = obstacle_model.obstacle_signal(s1, s2, cfg)
        firing = obstacle_model.reflex_active(G, cfg)
        forward, turn = obstacle_model.reflex_command(s1, s2, G, cfg)
        if can_adapt:
            s_r = smap.robot_activity(est.robot)
            g = smap.graph
            n_e = g.n_edges
            dt = self.context.control_period
            if firing and self.active_since is None:
                self._choose_blocked(smap, s_r, float(est.robot_orientation))
                dt = max(dt, cfg.min_block_steps * cfg.step_period)  # at least one step against it
            if n_e:
                edge = self.blocked_edge if firing and self.blocked_edge < n_e else -1
                new_c = obstacle_model.adapt_activation(
                    g.edge_c[:n_e], g.edge_ends[:n_e], s_r, G, edge, self.onset_weight, cfg, dt
                )
                g.set_weights(np.arange(n_e), new_c)
                if edge >= 0:
                    self.n_lowered += 1
        self.last_G = G
        now = self.now()
        holding = self.active_since is not None and G < cfg.release
        if firing or holding:
            if self.active_since is None:
                self.active_since = now
                self.turn_sign = self._turn_sign(s1, s2, np.asarray(obs.sonar_m, dtype=float).reshape(2))
                self.event("reflex_on", G=G, s1=s1, s2=s2, edge=self.blocked_edge, c0=self.onset_weight)
            self.act(Command(x=forward if firing else 0.0, y=0.0, theta=self.turn_sign * cfg.c_o))
            self.feedback_message = f"G={G:.2f} < {cfg.gamma if firing else cfg.release:.2f}"
            return Status.RUNNING
        if self.active_since is not None:
            self.event("reflex_off", duration=now - self.active_since, lowered=self.n_lowered, G=G)
            self.active_since = None
            self.n_lowered = 0
        self.travel_q_d = None
        self.blocked_edge = -1
        self.feedback_message = f"clear (G={G:.2f})"
        return Status.FAILURE

    @staticmethod
    def _turn_sign(s1: float, s2: float, metres: np.ndarray) -> float:
        """Eq. 36's side, +1 (left, counter-clockwise) or -1: the freer sonar; on a tie of the normalized
        readings (both under 0.3 m or both beyond 0.8 m) the raw distances decide, right if equal."""
        if s1 != s2:
            return 1.0 if s1 > s2 else -1.0
        return 1.0 if float(metres[0]) > float(metres[1]) else -1.0

    def _choose_blocked(self, smap: Any, s_r: np.ndarray, heading: float) -> None:
        """Eq. 37 when the reflex fires: the connection along the travelling direction, in the sonars'
        view, held (with its weight now) for the whole activation; -1 without a travelling direction."""
        self.travel_q_d = self._onset_q_d(smap, s_r)
        self.blocked_edge, self.onset_weight = -1, 1.0
        g = smap.graph
        if self.travel_q_d is None or g.n_edges == 0:
            return
        oc = smap.config.obstacle
        self.blocked_edge = obstacle_model.blocked_connection(
            g.edge_ends[: g.n_edges], s_r, self.travel_q_d, oc.winner_only, g.positions(), heading,
            oc.view_half_angle,
        )
        if self.blocked_edge >= 0:
            self.onset_weight = float(g.edge_c[self.blocked_edge])

    def _onset_q_d(self, smap: Any, s_r: np.ndarray) -> np.ndarray | None:
        """q^d (Eq. 34) now, from the reward of the last navigation step, or None if navigation did not
        run on this tick or the one before (no travelling direction)."""
        plan = self.get(bbk.PLAN)
        if plan is None or plan.reward.shape != s_r.shape:
            return None
        if self.now() - plan.t > 2.0 * self.context.control_period + 1e-9:
            return None
        g = smap.graph
        return reward_model.desired_next_state(
            g.edges(), g.weights(), s_r, plan.reward, smap.config.planning.active_threshold
        )

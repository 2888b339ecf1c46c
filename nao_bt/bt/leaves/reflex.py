"""SonarReflex: the obstacle reflex (Eqs. 35-36, backing off under 0.8 gamma) and map adaptation (Eqs. 37-39)."""

from __future__ import annotations

from typing import Any

import numpy as np
from py_trees.common import Status

from nao_bt.bt import blackboard as bbk
from nao_bt.bt.context import TreeContext
from nao_bt.bt.leaves.base import NaoLeaf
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
    ),
)
class SonarReflex(NaoLeaf):
    """The reflex guard: RUNNING (turning away, backing off) while G < gamma, FAILURE while clear.

    Put it first under a ReactiveFallback, above the navigation: it is then evaluated every
    tick, and on the tick it fires the Selector stops (terminates) the running navigation.
    Each tick it also adapts the map (with ``adapt``): when G < gamma the connection along the
    travelling direction (Eq. 37: the robot activity now times q^d from the reward of the last
    navigation Plan, taken when the reflex fired; only connections in the sonars' view) moves
    towards G (Eq. 38); when G > gamma the connections around the robot recover towards G
    (Eq. 39). Both scale their rates to the control period (ObstacleConfig.step_period). So no separate always-running obstacle-memory leaf is needed: being first under
    the ReactiveFallback, this leaf is ticked on every tick of the arbitration.

    Once fired, the reflex keeps control until G rises above ``ObstacleConfig.release`` (0.8;
    hysteresis: released at gamma, the robot hovered at the 0.42 m threshold, the reflex and the
    navigation taking turns every tick or two), turning the whole time to the side chosen when it
    fired (Eq. 36; a tie of the normalized readings is broken by the raw distances), walking
    backwards only while G < 0.8 gamma. Eqs. 38-39 follow G itself: Eq. 38 while G < gamma.

    The travelling direction is held for the whole activation: q^d recomputed with the lowered
    weight would point Eq. 37 at the next-best connection on the following tick, and the reflex
    would lower the way around the obstacle as well.

    Attributes:
        active_since: simulated time the reflex fired, or None while clear.
        n_lowered: Eq. 38 updates made during the current activation.
        last_G: the sonar signal of the last tick, [1].
        travel_q_d: q^d (Eq. 34) when the reflex fired, for Eq. 37, shape (m,), or None (clear, or
            no navigation step just before: nothing is lowered).
        turn_sign: side of the current activation's turn, +1 left, -1 right (0 before the first).
    """

    READS = NaoLeaf.READS + (bbk.PLAN,)

    def __init__(self, name: str, ports: dict[str, Any], context: TreeContext) -> None:
        super().__init__(name, ports, context)
        self.active_since: float | None = None
        self.n_lowered = 0
        self.last_G = float("nan")
        self.travel_q_d: np.ndarray | None = None
        self.turn_sign = 0.0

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
        if can_adapt:
            s_r = smap.robot_activity(est.robot)
            if obstacle_model.reflex_active(obstacle_model.obstacle_signal(s1, s2, cfg), cfg):
                if self.active_since is None:
                    self.travel_q_d = self._onset_q_d(smap, s_r)
                q_d = self.travel_q_d if self.travel_q_d is not None else np.zeros_like(s_r)
            else:
                q_d = np.zeros_like(s_r)  # Eq. 39 needs no travelling direction
            step = smap.interact(sonar, s_r, q_d, self.context.control_period, float(est.robot_orientation))
            G, firing, forward, turn = step.G, step.reflex, step.forward, step.turn
            if firing and step.blocked_edge >= 0:
                self.n_lowered += 1
        else:
            G = obstacle_model.obstacle_signal(s1, s2, cfg)
            firing = obstacle_model.reflex_active(G, cfg)
            forward, turn = obstacle_model.reflex_command(s1, s2, G, cfg)
        self.last_G = G
        now = self.now()
        holding = self.active_since is not None and G < cfg.release
        if firing or holding:
            if self.active_since is None:
                self.active_since = now
                self.turn_sign = self._turn_sign(s1, s2, np.asarray(obs.sonar_m, dtype=float).reshape(2))
                self.event("reflex_on", G=G, s1=s1, s2=s2)
            self.act(Command(x=forward if firing else 0.0, y=0.0, theta=self.turn_sign * cfg.c_o))
            self.feedback_message = f"G={G:.2f} < {cfg.gamma if firing else cfg.release:.2f}"
            return Status.RUNNING
        if self.active_since is not None:
            self.event("reflex_off", duration=now - self.active_since, lowered=self.n_lowered, G=G)
            self.active_since = None
            self.n_lowered = 0
        self.travel_q_d = None
        self.feedback_message = f"clear (G={G:.2f})"
        return Status.FAILURE

    @staticmethod
    def _turn_sign(s1: float, s2: float, metres: np.ndarray) -> float:
        """Eq. 36's side, +1 (left, counter-clockwise) or -1: the freer sonar; on a tie of the normalized
        readings (both under 0.3 m or both beyond 0.8 m) the raw distances decide, right if equal."""
        if s1 != s2:
            return 1.0 if s1 > s2 else -1.0
        return 1.0 if float(metres[0]) > float(metres[1]) else -1.0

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

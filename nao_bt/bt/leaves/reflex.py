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
    travelling direction (Eq. 37, from the robot activity now and the reward of the last
    navigation Plan) moves towards G (Eq. 38); when G > gamma the connections around the robot
    recover towards G (Eq. 39). So no separate always-running obstacle-memory leaf is needed:
    being first under the ReactiveFallback, this leaf is ticked on every tick of the arbitration.

    Attributes:
        active_since: simulated time the reflex fired, or None while clear.
        n_lowered: Eq. 38 updates made during the current activation.
        last_G: the sonar signal of the last tick, [1].
    """

    READS = NaoLeaf.READS + (bbk.PLAN,)

    def __init__(self, name: str, ports: dict[str, Any], context: TreeContext) -> None:
        super().__init__(name, ports, context)
        self.active_since: float | None = None
        self.n_lowered = 0
        self.last_G = float("nan")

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
            plan = self.get(bbk.PLAN)
            if plan is not None and plan.reward.shape == s_r.shape:
                g = smap.graph
                q_d = reward_model.desired_next_state(
                    g.edges(), g.weights(), s_r, plan.reward, smap.config.planning.active_threshold
                )
            else:
                q_d = np.zeros_like(s_r)  # not navigating: no travelling direction (Eq. 39 still applies)
            step = smap.interact(sonar, s_r, q_d)
            G, firing, forward, turn = step.G, step.reflex, step.forward, step.turn
            if firing and step.blocked_edge >= 0:
                self.n_lowered += 1
        else:
            G = obstacle_model.obstacle_signal(s1, s2, cfg)
            firing = obstacle_model.reflex_active(G, cfg)
            forward, turn = obstacle_model.reflex_command(s1, s2, G, cfg)
        self.last_G = G
        now = self.now()
        if firing:
            if self.active_since is None:
                self.active_since = now
                self.event("reflex_on", G=G, s1=s1, s2=s2)
            self.act(Command(x=forward, y=0.0, theta=turn))
            self.feedback_message = f"G={G:.2f} < gamma={cfg.gamma:.2f}"
            return Status.RUNNING
        if self.active_since is not None:
            self.event("reflex_off", duration=now - self.active_since, lowered=self.n_lowered, G=G)
            self.active_since = None
            self.n_lowered = 0
        self.feedback_message = f"clear (G={G:.2f})"
        return Status.FAILURE

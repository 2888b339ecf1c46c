"""SonarReflex: the obstacle reflex (Eqs. 35-36, backing off under 0.8 gamma) and map adaptation (Eqs. 37-39)."""

from __future__ import annotations

import math
from typing import Any

from py_trees.common import Status

from nao_bt.bt import blackboard as bbk
from nao_bt.bt.context import TreeContext
from nao_bt.bt.leaves.base import NaoLeaf
from nao_bt.bt.ports import ESTIMATE_IN, MAP_IN, OBSERVATION_IN, PLAN_IN
from nao_bt.bt.registry import Port, register
from nao_bt.model.reflex import Reflex
from nao_bt.types import Command


@register(
    "SonarReflex",
    ports=(
        Port(
            "adapt",
            "bool",
            True,
            description="adapt connection weights: Eqs. 37-38 while firing, Eq. 39 while clear",
        ),
        Port(
            "spare_turns",
            "bool",
            False,
            description="while the navigation turns the robot on the spot (its last Plan's command: no "
            "forward motion, a turn) the reflex stands aside unless the readings are close enough to back off",
        ),
        OBSERVATION_IN,
        ESTIMATE_IN,
        MAP_IN,
        PLAN_IN,
    ),
)
class SonarReflex(NaoLeaf):
    """The reflex guard: RUNNING (turning away, backing off) while the reflex has control, FAILURE while clear.

    Put it first under a ReactiveFallback, above the navigation: it is then evaluated every
    tick, and on the tick it fires the Selector stops (terminates) the running navigation.
    Each tick it hands the sonar distances, the robot estimate, the map and the last navigation
    Plan's reward to ``nao_bt.model.reflex.Reflex.step`` (Eqs. 35-39: G, the reflex command, the
    connection held for the activation, Eq. 38 while G < gamma and Eq. 39 while clear; with
    ``adapt`` false, or without a map, nothing is adapted), writes its command while the reflex has
    control (fired, and G not yet above ``ObstacleConfig.release``) and records its reflex_on and
    reflex_off events. So no separate always-running obstacle-memory leaf is needed: being first
    under the ReactiveFallback, this leaf is ticked on every tick of the arbitration. With
    ``spare_turns``, while the reflex is clear and the navigation's step on the previous tick (its
    Plan) turned the robot on the spot, the reflex neither fires nor adapts unless G < backward_fraction gamma: a turn on
    the spot walks into nothing, and in a corridor narrower than the sonars' reach a reflex that
    fired on the side walls turned the robot back every time it turned round.

    Attributes:
        reflex: the model's reflex with its activation state (one per leaf).
    """

    def __init__(self, name: str, ports: dict[str, Any], context: TreeContext) -> None:
        super().__init__(name, ports, context)
        self.reflex = Reflex()

    def update(self) -> Status:
        """Fire or stand aside; adapt the map."""
        obs = self.get(bbk.OBSERVATION)
        if obs is None:
            self.feedback_message = "no sonar reading"
            return Status.FAILURE
        est = self.get(bbk.ESTIMATE)
        plan = self.get(bbk.PLAN)
        smap = self.get(bbk.MAP)
        spare = self.port("spare_turns") and self.reflex.active_since is None
        if spare and self._navigation_turning_on_the_spot(plan):
            if not self.reflex.backs_off(obs.sonar_m, smap):
                self.feedback_message = "standing aside: the robot turns on the spot"
                return Status.FAILURE
        step = self.reflex.step(
            obs.sonar_m,
            self.now(),
            self.context.control_period,
            smap=smap,
            robot=None if est is None else est.robot,
            heading=math.nan if est is None else float(est.robot_orientation),
            plan_reward=None if plan is None else plan.reward,
            plan_t=-math.inf if plan is None else plan.t,
            adapt=self.port("adapt"),
        )
        for name, data in step.events:
            self.event(name, **data)
        if step.active:
            self.act(Command(x=step.forward, y=0.0, theta=step.turn))
            self.feedback_message = f"G={step.G:.2f} < {step.threshold:.2f}"
            return Status.RUNNING
        self.feedback_message = f"clear (G={step.G:.2f})"
        return Status.FAILURE

    def _navigation_turning_on_the_spot(self, plan: Any) -> bool:
        """The navigation's step on the previous tick (its Plan) turned the robot without forward motion."""
        if plan is None or not self.now() - plan.t <= 1.5 * self.context.control_period + 1e-9:
            return False
        return bool(plan.command.x == 0.0 and plan.command.theta != 0.0)

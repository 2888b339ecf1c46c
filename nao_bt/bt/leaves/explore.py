"""Explore: pick the nearest map neuron whose appearance is still unknown as the next target."""

from __future__ import annotations

from typing import Any

import numpy as np
from py_trees.common import Status

from nao_bt.bt import blackboard as bbk
from nao_bt.bt.context import TreeContext
from nao_bt.bt.leaves.targets import TargetLeaf
from nao_bt.bt.registry import Port, register
from nao_bt.model.sensorimotor_map import PersonTarget


@register(
    "Explore",
    ports=(
        Port(
            "coverage",
            "float",
            0.9,
            description="done when this fraction of neurons has appearance",
            minimum=0.0,
            maximum=1.0,
        ),
        Port("max_targets", "int", -1, description="done after choosing this many targets (-1: no limit)", minimum=-1),
    ),
)
class Explore(TargetLeaf):
    """Sets as target the nearest neuron without stored appearance that was not tried yet; SUCCESS.

    "Nearest" is the straight-line distance in the ceiling image from the robot's best position
    hypothesis. FAILURE (exploring is done) when the fraction of neurons with appearance reaches
    ``coverage``, when every neuron without appearance was tried, or after ``max_targets``.
    Use it under KeepRunningUntilFailure with the navigation after it; a neuron is tried once,
    so an unreachable one is not chosen again.

    Attributes:
        tried: neurons already chosen as targets.
        chosen: number of targets chosen.
    """

    def __init__(self, name: str, ports: dict[str, Any], context: TreeContext) -> None:
        super().__init__(name, ports, context)
        self.tried: set[int] = set()
        self.chosen = 0

    def update(self) -> Status:
        """Choose the next neuron to visit."""
        smap = self.map_or_fail()
        est = self.get(bbk.ESTIMATE)
        if smap is None or est is None or len(est.robot) == 0:
            self.feedback_message = "no map" if smap is None else "robot not localized"
            return Status.FAILURE
        n = smap.n_neurons
        have = smap.appearance.neurons_with_appearance(n)
        frac = float(have.mean()) if n else 0.0
        limit = self.port("max_targets")
        todo = np.flatnonzero(~have)
        todo = todo[~np.isin(todo, np.fromiter(self.tried, dtype=np.int64, count=len(self.tried)))]
        if frac >= self.port("coverage") or todo.size == 0 or (limit >= 0 and self.chosen >= limit):
            self.event("explore_done", coverage=frac, targets=self.chosen)
            self.feedback_message = f"done: {100 * frac:.0f} % of neurons have appearance"
            return Status.FAILURE
        pos = smap.graph.positions()
        d = np.hypot(*(pos[todo] - est.robot.best()).T)
        node = int(todo[int(np.argmin(d))])
        self.tried.add(node)
        self.chosen += 1
        xy = pos[node]
        match = smap.goodness(PersonTarget(xy.reshape(1, 2), np.ones(1)))
        status = self.post("explore", f"neuron {node}", match, xy)
        self.feedback_message = f"neuron {node} ({100 * frac:.0f} % covered)"
        return status

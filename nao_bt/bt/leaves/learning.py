"""Learning leaves: ObservePerson grows the map from the person (Eqs. 1-20), LearnAppearance stores views (Eq. 13)."""

from __future__ import annotations

from typing import Any

import numpy as np
from py_trees.common import Status

from nao_bt.bt import blackboard as bbk
from nao_bt.bt.context import TreeContext
from nao_bt.bt.leaves.base import NaoLeaf
from nao_bt.bt.registry import Port, register
from nao_bt.types import STOP


@register(
    "ObservePerson",
    ports=(
        Port(
            "min_confidence",
            "float",
            0.5,
            description="learn only from person estimates at least this confident",
            minimum=0.0,
            maximum=1.0,
        ),
        Port(
            "quiet_seconds",
            "float",
            60.0,
            description="done when no neuron was inserted for this long",
            minimum=0.0,
            unit="s",
        ),
        Port("max_seconds", "float", 900.0, description="time budget; done when it runs out", minimum=0.0, unit="s"),
        Port("min_neurons", "int", 10, description="not done before the map has this many neurons", minimum=2),
    ),
)
class ObservePerson(NaoLeaf):
    """Watches the person and feeds each new position estimate to the map (GWR, Eqs. 1-12; actions, Eqs. 15-20).

    The robot stands still. One sample per new ceiling image (observation.ceiling_stamp; the
    estimate's time when there is no stamp), so predictions between frames are not learned;
    when the person is lost the map forgets the previous winner, so no transition is learned
    across the gap. SUCCESS once the map has at least ``min_neurons`` and either no
    neuron was inserted for ``quiet_seconds`` or ``max_seconds`` passed; FAILURE if the budget
    ran out with fewer neurons. Without a map on the blackboard it starts one from the
    context's map_factory.

    Attributes:
        start: simulated time learning began, [s].
        last_insert: simulated time of the last neuron insertion, [s].
        samples: samples learned in this run.
        last_t: stamp of the last ceiling image (or estimate) learned from, [s].
    """

    WRITES = (bbk.MAP,)

    def __init__(self, name: str, ports: dict[str, Any], context: TreeContext) -> None:
        super().__init__(name, ports, context)
        self.start = 0.0
        self.last_insert = 0.0
        self.samples = 0
        self.last_t = float("nan")

    def initialise(self) -> None:
        """Start the learning clock."""
        self.start = self.last_insert = self.now()
        self.samples = 0
        self.last_t = float("nan")
        self.event("observe_start")

    def _map(self) -> Any:
        smap = self.get(bbk.MAP)
        if smap is None and self.context.map_factory is not None:
            smap = self.context.map_factory()
            self.bb.set(bbk.MAP, smap)
        return smap

    def update(self) -> Status:
        """Learn from this tick's person estimate; decide whether the map has stopped growing."""
        smap = self._map()
        if smap is None:
            self.feedback_message = "no map and no map_factory in the context"
            return Status.FAILURE
        self.act(STOP)
        now = self.now()
        est = self.get(bbk.ESTIMATE)
        obs = self.get(bbk.OBSERVATION)
        stamp = float(obs.ceiling_stamp) if obs is not None else float("nan")
        if est is not None and not np.isfinite(stamp):
            stamp = float(est.t)
        if est is not None and stamp != self.last_t:
            self.last_t = stamp
            person = est.person
            if len(person) > 0 and person.confidence >= self.port("min_confidence"):
                step = smap.observe_person(person.best())
                self.samples += 1
                if step.inserted:
                    self.last_insert = now
            else:
                smap.forget_person()
        n = smap.n_neurons
        quiet = now - self.last_insert
        self.feedback_message = f"{n} neurons, {self.samples} samples, quiet {quiet:.0f} s"
        enough = n >= self.port("min_neurons")
        if enough and quiet >= self.port("quiet_seconds"):
            return self._done("quiet", smap)
        if now - self.start >= self.port("max_seconds"):
            if enough:
                return self._done("budget", smap)
            self.event("map_failed", neurons=n, samples=self.samples)
            return Status.FAILURE
        return Status.RUNNING

    def _done(self, reason: str, smap: Any) -> Status:
        self.event("map_learned", reason=reason, neurons=smap.n_neurons, edges=smap.n_edges, samples=self.samples)
        return Status.SUCCESS


@register(
    "LearnAppearance",
    ports=(
        Port(
            "min_confidence",
            "float",
            0.3,
            description="store views only while the robot estimate is this confident",
            minimum=0.0,
            maximum=1.0,
        ),
    ),
)
class LearnAppearance(NaoLeaf):
    """Stores each new head-camera feature set at the robot's current neuron (Eq. 13); always RUNNING.

    Run it beside the walking behaviour under a Parallel (success_count="1"): it never finishes
    by itself and does not command the body. Features come from /nao/features (the run loop
    extracts them when a head image is new) or, if that is None and the context has an
    extractor, from the observation's head image.

    Attributes:
        stored: feature sets stored since the start.
        offered: feature sets offered since the start.
        last_stamp: time stamp of the last head image used, [s].
    """

    def __init__(self, name: str, ports: dict[str, Any], context: TreeContext) -> None:
        super().__init__(name, ports, context)
        self.stored = 0
        self.offered = 0
        self.last_stamp = float("nan")

    def initialise(self) -> None:
        """Reset the counters."""
        self.stored = 0
        self.offered = 0

    def update(self) -> Status:
        """Store this tick's view, if there is a new one."""
        smap = self.get(bbk.MAP)
        est = self.get(bbk.ESTIMATE)
        obs = self.get(bbk.OBSERVATION)
        if smap is None or est is None or obs is None:
            return Status.RUNNING
        stamp = float(obs.head_stamp)
        if stamp == self.last_stamp:
            return Status.RUNNING
        features = self.get(bbk.FEATURES)
        if features is None and obs.head_image is not None and self.context.extractor is not None:
            features = self.context.extractor.extract(obs.head_image)
        if features is None:
            return Status.RUNNING
        self.last_stamp = stamp
        robot = est.robot
        if len(robot) == 0 or robot.confidence < self.port("min_confidence"):
            return Status.RUNNING
        self.offered += 1
        if smap.observe_appearance(robot, features) >= 0:
            self.stored += 1
        self.feedback_message = f"stored {self.stored} of {self.offered} views"
        return Status.RUNNING

    def terminate(self, new_status: Status) -> None:
        """Report how many views were stored."""
        if self.offered:
            self.event("appearance_learned", stored=self.stored, offered=self.offered)
            self.offered = 0


@register(
    "HaveMap",
    kind="condition",
    ports=(Port("min_neurons", "int", 10, description="neurons the map needs to count as learned", minimum=1),),
)
class HaveMap(NaoLeaf):
    """SUCCESS when the blackboard holds a map with at least min_neurons neurons (e.g. one loaded with --map)."""

    def update(self) -> Status:
        """Check the map."""
        smap = self.get(bbk.MAP)
        n = 0 if smap is None else smap.n_neurons
        self.feedback_message = f"{n} neurons"
        return Status.SUCCESS if n >= self.port("min_neurons") else Status.FAILURE

"""Learning leaves: ObservePerson grows the map from the person (Eqs. 1-20), LearnAppearance stores views (Eq. 13)."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
from py_trees.common import Status

from nao_bt.bt import blackboard as bbk
from nao_bt.bt.context import TreeContext
from nao_bt.bt.leaves.base import NaoLeaf
from nao_bt.bt.ports import (
    ESTIMATE_IN,
    FEATURES_IN,
    MAP_IN,
    MAP_INOUT,
    OBSERVATION_IN,
    PERSON_MIN_CONFIDENCE_TO_LEARN,
    ROBOT_MIN_CONFIDENCE_FOR_VIEWS,
)
from nao_bt.bt.registry import Port, register
from nao_bt.model.map_growth import STOP_RULES, GrowthWatch, person_map_done
from nao_bt.types import STOP


class MapObserver(NaoLeaf):
    """Base of the leaves that grow the map from the ceiling tracker (ObservePerson, ObserveRobot).

    Attributes:
        last_t: stamp of the last ceiling image learned from, [s].
    """

    def __init__(self, name: str, ports: dict[str, Any], context: TreeContext) -> None:
        super().__init__(name, ports, context)
        self.last_t = float("nan")

    def _map(self) -> Any:
        """The map on the blackboard, or a new one from the context's map_factory (None without either)."""
        smap = self.get(bbk.MAP)
        if smap is None and self.context.map_factory is not None:
            smap = self.context.map_factory()
            self.bb.set(bbk.MAP, smap)
        return smap

    def _new_image(self, est: Any, obs: Any) -> bool:
        """True (once) for each new ceiling image: observation.ceiling_stamp, or the estimate's time without one."""
        stamp = float(obs.ceiling_stamp) if obs is not None else float("nan")
        if est is not None and not np.isfinite(stamp):
            stamp = float(est.t)
        if est is None or stamp == self.last_t:
            return False
        self.last_t = stamp
        return True


@register(
    "ObservePerson",
    ports=(
        PERSON_MIN_CONFIDENCE_TO_LEARN,
        Port("max_seconds", "float", 900.0, description="time budget; done when it runs out", minimum=0.0, unit="s"),
        MAP_INOUT,
        ESTIMATE_IN,
        OBSERVATION_IN,
    ),
)
class ObservePerson(MapObserver):
    """Watches the person and feeds each new position estimate to the map (GWR, Eqs. 1-12; actions, Eqs. 15-20).

    The robot stands still. One sample per new ceiling image (observation.ceiling_stamp; the
    estimate's time when there is no stamp), so predictions between frames are not learned;
    when the person is lost the map forgets the previous winner, so no transition is learned
    across the gap. Whether the map has stopped growing is the model's decision
    (map_growth.person_map_done with the map's MapConfig.person_learning): SUCCESS (reason
    "quiet") when it says so, SUCCESS (reason "budget") once ``max_seconds`` passed with at least
    person_learning.min_neurons neurons, FAILURE if the budget ran out with fewer. Without a map
    on the blackboard it starts one from the context's map_factory.

    Attributes:
        start: simulated time learning began, [s].
        last_insert: simulated time of the last neuron insertion, [s].
        samples: samples learned in this run.
        watch: the person's tracked time and track (map_growth.GrowthWatch), or None before the first tick.
        rules: every stop rule but "budget", each with the map's other person_learning values.
        rules_met: the rules that would have ended learning by now (a "stop_rule_met" event each, the
            first time).
        last_t: stamp of the last ceiling image (or estimate) learned from, [s].
    """

    def __init__(self, name: str, ports: dict[str, Any], context: TreeContext) -> None:
        super().__init__(name, ports, context)
        self.start = 0.0
        self.last_insert = 0.0
        self.samples = 0
        self.watch: GrowthWatch | None = None
        self.rules: list[tuple[str, Any]] = []
        self.rules_met: set[str] = set()

    def initialise(self) -> None:
        """Start the learning clock."""
        self.start = self.last_insert = self.now()
        self.samples = 0
        self.watch = None
        self.rules_met = set()
        self.last_t = float("nan")
        self.event("observe_start")

    def update(self) -> Status:
        """Learn from this tick's person estimate; ask the model whether the map has stopped growing."""
        smap = self._map()
        if smap is None:
            self.feedback_message = "no map and no map_factory in the context"
            return Status.FAILURE
        cfg = smap.config.person_learning
        if self.watch is None:
            self.watch = GrowthWatch(cfg.track_cell_px)
            self.rules = [(r, dataclasses.replace(cfg, stop_rule=r)) for r in STOP_RULES if r != "budget"]
        self.act(STOP)
        now = self.now()
        est = self.get(bbk.ESTIMATE)
        if self._new_image(est, self.get(bbk.OBSERVATION)):
            person = est.person
            if len(person) > 0 and person.confidence >= self.port("min_confidence"):
                xi = person.best()
                self.watch.see(xi, self.last_t)
                step = smap.observe_person(xi)
                self.samples += 1
                if step.inserted:
                    self.last_insert = now
                    self.watch.grew()
            else:
                smap.forget_person()
                self.watch.see(None, self.last_t)
        n = smap.n_neurons
        quiet = now - self.last_insert
        self.feedback_message = f"{n} neurons, {self.samples} samples, quiet {quiet:.0f} s"
        for rule, rule_cfg in self.rules:  # which rules would have ended learning by now (for the record)
            if rule not in self.rules_met and person_map_done(rule_cfg, self.watch, n, quiet):
                self.rules_met.add(rule)
                self.event("stop_rule_met", rule=rule, watch_s=round(now - self.start, 1), neurons=n)
        if person_map_done(cfg, self.watch, n, quiet):
            return self._done("quiet", smap)
        if now - self.start >= self.port("max_seconds"):
            if n >= cfg.min_neurons:
                return self._done("budget", smap)
            self.event("map_failed", neurons=n, samples=self.samples)
            return Status.FAILURE
        return Status.RUNNING

    def _done(self, reason: str, smap: Any) -> Status:
        w = self.watch
        self.event("map_learned", reason=reason, neurons=smap.n_neurons, edges=smap.n_edges, samples=self.samples,
                   rule=smap.config.person_learning.stop_rule, tracked_s=round(w.walked_s, 1) if w else 0.0,
                   track_cells=len(w.cells) if w else 0)
        return Status.SUCCESS


@register(
    "LearnAppearance",
    ports=(
        ROBOT_MIN_CONFIDENCE_FOR_VIEWS,
        Port(
            "assign",
            "enum",
            "robot",
            choices=("robot", "gaze"),
            description="store a view at the robot's neuron (Eq. 13) or at the neuron it looks at",
        ),
        Port(
            "gaze_px",
            "float",
            40.0,
            description="with assign=gaze: distance ahead of the robot of the point looked at",
            minimum=0.0,
            unit="px",
        ),
        Port(
            "min_turn_deg",
            "float",
            0.0,
            description="a new view only after the heading changed this much (or the robot moved)",
            minimum=0.0,
            unit="deg",
        ),
        Port(
            "min_move_m",
            "float",
            0.0,
            description="a new view only after the robot walked this far (or turned); 0 and 0: every image",
            minimum=0.0,
            unit="m",
        ),
        MAP_IN,
        ESTIMATE_IN,
        OBSERVATION_IN,
        FEATURES_IN,
    ),
)
class LearnAppearance(NaoLeaf):
    """Stores head-camera feature sets in the appearance memory while the robot walks (Eq. 13); always RUNNING.

    Run it beside the walking behaviour under a Parallel (success_count="1"): it never finishes
    by itself and does not command the body. Features come from /nao/features (the run loop
    extracts them when a head image is new) or, if that is None and the context has an
    extractor, from the observation's head image.

    Where a view goes (``assign``): "robot" is Eq. 13, the neuron nearest the robot's position.
    "gaze" (our extension) is the neuron nearest the point ``gaze_px`` ahead of the robot along
    its heading O^p from the ceiling tracker: what fills the head camera's view lies ahead of the
    robot, not under it, so an object's features are anchored near the object. The view is
    skipped while O^p is unknown.

    Which images become views: a new head image (new stamp) is taken only once the odometry says
    the robot turned at least ``min_turn_deg`` or walked ``min_move_m`` since the last view taken
    (both 0: every image), so a robot turning on the spot stores one view per step of heading and
    the feature extraction runs only then; the memory's own repeat check (AppearanceConfig.
    dedup_fraction) drops views that repeat one stored at the same neuron.

    Attributes:
        stored: feature sets stored since the start.
        offered: feature sets offered to the memory since the start.
        last_stamp: time stamp of the last head image looked at, [s].
        last_pose: odometry (x [m], y [m], theta [rad]) of the last view taken, or None.
    """

    def __init__(self, name: str, ports: dict[str, Any], context: TreeContext) -> None:
        super().__init__(name, ports, context)
        self.stored = 0
        self.offered = 0
        self.last_stamp = float("nan")
        self.last_pose: tuple[float, float, float] | None = None

    def initialise(self) -> None:
        """Reset the counters."""
        self.stored = 0
        self.offered = 0
        self.last_pose = None

    def _view_is_new(self, obs: Any) -> bool:
        """True when the robot turned or walked enough since the last view (odometry)."""
        if self.last_pose is None:
            return True
        odo = obs.odometry
        x0, y0, th0 = self.last_pose
        turned = abs(math.degrees(math.remainder(odo.theta - th0, 2.0 * math.pi)))
        moved = math.hypot(odo.x - x0, odo.y - y0)
        turn, move = self.port("min_turn_deg"), self.port("min_move_m")
        if turn <= 0.0 and move <= 0.0:
            return True
        return (turn > 0.0 and turned >= turn) or (move > 0.0 and moved >= move)

    def _where(self, est: Any) -> Any:
        """The hypotheses whose winner neuron receives the view, or None to skip it."""
        if self.port("assign") == "robot":
            return est.robot
        heading = float(est.robot_orientation)
        if not math.isfinite(heading):
            return None
        gaze = est.robot.best() + self.port("gaze_px") * np.array([math.sin(heading), math.cos(heading)])
        return gaze.reshape(1, 2), np.ones(1)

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
        robot = est.robot
        if len(robot) == 0 or robot.confidence < self.port("min_confidence") or not self._view_is_new(obs):
            return Status.RUNNING
        where = self._where(est)
        if where is None:
            return Status.RUNNING
        features = self.get(bbk.FEATURES)
        if features is None and self.context.extractor is not None:
            features = obs.head.features(self.context.extractor)  # renders and extracts only now, once per frame
        if features is None:
            return Status.RUNNING
        self.last_stamp = stamp
        odo = obs.odometry
        self.last_pose = (float(odo.x), float(odo.y), float(odo.theta))
        self.offered += 1
        if smap.observe_appearance(where, features) >= 0:
            self.stored += 1
        self.feedback_message = f"stored {self.stored} of {self.offered} views"
        return Status.RUNNING

    def terminate(self, new_status: Status) -> None:
        """Report how many views were stored."""
        if self.offered:
            smap = self.get(bbk.MAP)
            have = 0 if smap is None else int(smap.appearance.neurons_with_appearance(smap.n_neurons).sum())
            self.event("appearance_learned", stored=self.stored, offered=self.offered, neurons_with_appearance=have)
            self.offered = 0


@register(
    "HaveMap",
    kind="condition",
    ports=(Port("min_neurons", "int", 10, description="neurons the map needs to count as learned", minimum=1), MAP_IN),
)
class HaveMap(NaoLeaf):
    """SUCCESS when the blackboard holds a map with at least min_neurons neurons (e.g. one loaded with --map)."""

    def update(self) -> Status:
        """Check the map."""
        smap = self.get(bbk.MAP)
        n = 0 if smap is None else smap.n_neurons
        self.feedback_message = f"{n} neurons"
        return Status.SUCCESS if n >= self.port("min_neurons") else Status.FAILURE

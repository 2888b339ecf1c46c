"""Fetch leaves: watch for the object while walking, choose where to stand to reach it, back off after a miss."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from py_trees.common import Status

from nao_bt.bt import blackboard as bbk
from nao_bt.bt.leaves.approach_object import EYE_PORTS, ObjectEye, estimated_range, robot_floor
from nao_bt.bt.blackboard import ObjectMemory
from nao_bt.bt.context import TreeContext
from nao_bt.bt.leaves.base import NaoLeaf
from nao_bt.bt.leaves.targets import TargetLeaf
from nao_bt.bt.ports import ESTIMATE_IN, OBSERVATION_IN, TARGET_IN
from nao_bt.bt.registry import Port, register
from nao_bt.model.fetch import free_floor_points, rank_approach_points, seen_direction, stalled
from nao_bt.model.sensorimotor_map import PersonTarget
from nao_bt.types import Command

@register(
    "WatchObject",
    kind="condition",
    ports=EYE_PORTS + (
        Port("max_distance_m", "float", 1.5, description="SUCCESS when the object's estimated position is at most "
             "this far from the robot", minimum=0.0, unit="m"),
        Port("seen_within_s", "float", 1.0, description="... and it was seen this recently (0: the estimate alone)",
             minimum=0.0, unit="s"),
        TARGET_IN,
    ),
)
class WatchObject(NaoLeaf):
    """Looks for the queried object in the head image while another leaf walks; SUCCESS once it is near.

    Every ``look_period_s`` ObjectEye matches the newest head image (sightings and the position
    estimate go to /nao/object_memory). SUCCESS when the object's estimated position is within
    ``max_distance_m`` of the robot (ceiling estimate, floor distance) and, with
    ``seen_within_s`` > 0, the last sighting is that recent; FAILURE otherwise, so under a
    ReactiveFallback before the navigation it ends a walk as soon as the object is in reach of
    the next step.

    Attributes:
        eye: the ObjectEye.
    """

    def __init__(self, name: str, ports: dict[str, Any], context: TreeContext) -> None:
        super().__init__(name, ports, context)
        self.eye = ObjectEye(self)

    def update(self) -> Status:
        """Look (if due), then compare the estimate with the robot's position."""
        obs = self.get(bbk.OBSERVATION)
        if obs is None or self.eye.query()[1] is None:
            return Status.FAILURE
        t = self.now()
        self.eye.look(obs)
        mem = self.eye.memory()
        last = mem.last()
        within = self.port("seen_within_s")
        if within > 0 and (last is None or t - last.t > within):
            return Status.FAILURE
        d = estimated_range(self, mem)
        self.feedback_message = f"object estimated {d:.2f} m away"
        if math.isfinite(d) and d <= self.port("max_distance_m"):
            self.event("object_near", estimated_m=round(d, 2))
            return Status.SUCCESS
        return Status.FAILURE


@register(
    "LocateObject",
    ports=EYE_PORTS + (
        Port("direct_within_s", "float", 2.0, description="first attempt: with a sighting this recent, the goal is "
             "where the robot stands (ApproachSeenObject walks straight at the object as seen); 0: off",
             minimum=0.0, unit="s"),
        Port("min_weight", "float", 0.3, description="approach points lie on connections at least this strong",
             minimum=0.0, maximum=1.0, unit="1"),
        Port("spacing_px", "float", 5.0, description="approach points every this along a connection", minimum=0.5,
             unit="px"),
        Port("standoff_m", "float", 0.3, description="approach points at least this far from the object (nearer: "
             "on its support)", minimum=0.0, unit="m"),
        Port("exclude_m", "float", 0.4, description="an approach point this near one already tried is not tried "
             "again", minimum=0.0, unit="m"),
        Port("side_m", "float", 0.5, description="extra cost of an approach point on the far side of the object "
             "from where it was seen (it may be recognizable from one side only); 0: distance alone", minimum=0.0,
             unit="m"),
    ),
)
class LocateObject(TargetLeaf):
    """Marks where to stand to reach the object: the map's free floor nearest to where it was seen.

    On the first attempt, with a sighting at most ``direct_within_s`` old, the goal is where the
    robot stands: ApproachSeenObject then walks straight at the object as seen, arriving at the
    side of its support that faces the robot, from which it is recognizable. Otherwise (and on
    every retry, where the place the last attempt ended counts as tried) it ranks the map's
    free floor (neurons and points along connections at least ``min_weight`` strong) by floor
    distance to the object's estimated position (ObjectEye's rays and the target node;
    ``model.fetch.rank_approach_points``: the side of the furniture nearest to the object
    first, a side other than the one it was seen from costing up to ``side_m`` more), leaving
    out points within ``exclude_m`` of those tried, and marks the best as the goal (a Target of
    kind "approach", Eq. 27 with one hypothesis there) and as tried. Never seen yet: the target
    node stands for the object (a blind approach point: ApproachSeenObject looks around there),
    and the node is remembered as missed (SetTargetObject skip_missed leaves it out if the whole
    attempt fails). FAILURE without a map, calibration, robot position or target node, and when
    no approach point is left. Never RUNNING.

    Attributes:
        eye: the ObjectEye.
    """

    def __init__(self, name: str, ports: dict[str, Any], context: TreeContext) -> None:
        super().__init__(name, ports, context)
        self.eye = ObjectEye(self)

    def update(self) -> Status:
        """SUCCESS when the approach target is set; FAILURE as above."""
        obs, smap, cal = self.get(bbk.OBSERVATION), self.map_or_fail(), self.context.calibration
        here = robot_floor(self)
        if obs is None or smap is None or cal is None or here is None or self.eye.query()[1] is None:
            self.feedback_message = "no observation, map, calibration, robot position or query"
            return Status.FAILURE
        mem = self.eye.memory()
        target = self.get(bbk.TARGET)
        if target is not None and target.kind == "object":
            mem.prior = np.asarray(cal.floor_offset(np.asarray(target.position, float)), float)
        self.eye.look(obs)
        last = mem.last()
        label = str(getattr(mem.query, "label", "object"))
        if mem.tried:  # a retry: where the last attempt ended (backed off from) counts as tried
            mem.tried.append(here.copy())
        elif self.port("direct_within_s") > 0.0 and last is not None and self.now() - last.t <= self.port(
                "direct_within_s"):
            mem.tried.append(here.copy())
            xy = np.asarray(self.get(bbk.ESTIMATE).robot.best(), float)
            self.event("approach_point", x=round(float(xy[0]), 1), y=round(float(xy[1]), 1), direct=True,
                       attempt=1, sightings=len(mem.sightings))
            return self.post("approach", label, smap.goodness(PersonTarget(xy.reshape(1, 2), np.ones(1))), xy)
        blind = mem.estimate is None
        centre = mem.prior if blind else mem.estimate
        if centre is None:
            self.feedback_message = "no object target node and no sighting"
            return Status.FAILURE
        if blind and target is not None and target.kind == "object":
            mem.missed.append(np.asarray(target.position, float).copy())
        return self._mark_approach(smap, cal, mem, centre, blind, label)

    def _mark_approach(self, smap: Any, cal: Any, mem: ObjectMemory, centre: np.ndarray, blind: bool,
                       label: str) -> Status:
        """Choose the best untried approach point round ``centre`` (floor offset, [m]) and post it as the target."""
        pts_px = free_floor_points(smap.graph.positions(), smap.graph.edges(), smap.graph.weights(),
                                   self.port("min_weight"), self.port("spacing_px"))
        pts_m = np.asarray(cal.floor_offset(pts_px), float)
        origins = np.array([s.origin for s in mem.sightings if s.origin is not None]).reshape(-1, 2)
        order = rank_approach_points(pts_m, centre, np.array(mem.tried).reshape(-1, 2), self.port("exclude_m"),
                                     self.port("standoff_m"), seen_direction(centre, origins), self.port("side_m"))
        if len(order) == 0:
            self.event("no_approach_point", tried=len(mem.tried))
            self.feedback_message = "no approach point left"
            return Status.FAILURE
        k = int(order[0])
        mem.tried.append(pts_m[k].copy())
        xy = pts_px[k]
        self.event("approach_point", x=round(float(xy[0]), 1), y=round(float(xy[1]), 1), blind=blind,
                   to_object_m=round(float(np.hypot(*(pts_m[k] - centre))), 2), attempt=len(mem.tried),
                   sightings=len(mem.sightings))
        return self.post("approach", label, smap.goodness(PersonTarget(xy.reshape(1, 2), np.ones(1))), xy)


@register(
    "Progressing",
    kind="condition",
    ports=(
        Port("window_s", "float", 30.0, description="FAILURE when the robot's nearest distance to the target so "
             "far shrank by less than min_progress_m over this long", minimum=0.1, unit="s"),
        Port("min_progress_m", "float", 0.3, description="least shrinking of the nearest distance over the window "
             "(0: never FAILURE)", minimum=0.0, unit="m"),
        TARGET_IN,
        ESTIMATE_IN,
    ),
)
class Progressing(NaoLeaf):
    """SUCCESS while the walk to /nao/target gets nearer to it; FAILURE once it is stalled (model.fetch.stalled).

    Keeps the robot's floor distance to the target (ceiling estimate, calibration; ticks without
    a confident robot position count as unknown) since the target was set, and starts afresh
    for each new target (another kind, node or time set). FAILURE also without a target. Under
    a ReactiveSequence above a walk it ends a walk that the sonar reflex and the navigation
    hold in one place, so the tree can try another goal near the object instead of waiting.

    Attributes:
        key: the target the history belongs to (kind, node, time set), or None.
        times: when each distance was measured, [s].
        distances: the robot's floor distance to the target then, [m] (nan: not localized).
    """

    def __init__(self, name: str, ports: dict[str, Any], context: TreeContext) -> None:
        super().__init__(name, ports, context)
        self.key: tuple[str, int, float] | None = None
        self.times: list[float] = []
        self.distances: list[float] = []

    def update(self) -> Status:
        """Add this tick's distance; SUCCESS unless stalled."""
        target, cal = self.get(bbk.TARGET), self.context.calibration
        if target is None or cal is None:
            self.feedback_message = "no target or calibration"
            return Status.FAILURE
        key = (str(target.kind), int(target.node), float(target.t))
        if key != self.key:
            self.key, self.times, self.distances = key, [], []
        here = robot_floor(self)
        goal = np.asarray(cal.floor_offset(np.asarray(target.position, float)), float)
        self.times.append(self.now())
        self.distances.append(math.nan if here is None else float(np.hypot(*(goal - here))))
        if stalled(np.array(self.times), np.array(self.distances), self.port("window_s"),
                   self.port("min_progress_m")):
            self.event("walk_stalled", nearest_m=round(float(np.nanmin(self.distances)), 2),
                       window_s=self.port("window_s"))
            self.feedback_message = "stalled"
            return Status.FAILURE
        return Status.SUCCESS


@register(
    "BackOff",
    ports=(
        Port("seconds", "float", 3.0, description="walk backwards this long", minimum=0.0, unit="s"),
        Port("speed", "float", 0.5, description="backward command (moveToward -x)", minimum=0.0, maximum=1.0),
        OBSERVATION_IN,
    ),
)
class BackOff(NaoLeaf):
    """Walks straight backwards for ``seconds`` (away from the support after a missed grasp), then SUCCESS.

    Attributes:
        start: simulated time it began, [s].
    """

    def initialise(self) -> None:
        """Start backing off."""
        self.start = self.now()

    def update(self) -> Status:
        """RUNNING (walking backwards) until ``seconds`` have passed."""
        if self.now() - self.start >= self.port("seconds"):
            self.act(Command())
            return Status.SUCCESS
        self.act(Command(x=-self.port("speed")))
        return Status.RUNNING

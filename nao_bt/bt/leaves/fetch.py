"""Fetch leaves: watch for the object while walking, locate it and choose where to stand, back off after a miss."""

from __future__ import annotations

import math

import numpy as np
from py_trees.common import Status

from nao_bt.bt import blackboard as bbk
from nao_bt.bt.leaves.approach_object import EYE_PORTS, ObjectEye, estimated_range, robot_floor
from nao_bt.bt.leaves.base import NaoLeaf
from nao_bt.bt.leaves.targets import TargetLeaf
from nao_bt.bt.ports import OBSERVATION_IN, TARGET_IN
from nao_bt.bt.registry import Port, register
from nao_bt.conventions import MOVE_TOWARD_FULL_TURN_RATE
from nao_bt.model.fetch import free_floor_points, rank_approach_points, seen_direction
from nao_bt.model.sensorimotor_map import PersonTarget
from nao_bt.types import Command

#: A missed target node is the same place as a later one within this, [px].
SAME_NODE_PX: float = 1.0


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

    def __init__(self, name: str, ports: dict, context) -> None:  # type: ignore[no-untyped-def]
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
        Port("search_deg", "float", 400.0, description="turn on the spot at most this far looking for it (FAILURE)",
             minimum=0.0, unit="deg"),
        Port("search_turn", "float", 0.8, description="turn command while looking", minimum=0.05, maximum=1.0),
        Port("min_weight", "float", 0.3, description="approach points lie on connections at least this strong",
             minimum=0.0, maximum=1.0, unit="1"),
        Port("spacing_px", "float", 5.0, description="approach points every this along a connection", minimum=0.5,
             unit="px"),
        Port("standoff_m", "float", 0.3, description="approach points at least this far from the object (nearer: "
             "on its support)", minimum=0.0, unit="m"),
        Port("exclude_m", "float", 0.4, description="an approach point this near one already tried is not tried "
             "again", minimum=0.0, unit="m"),
        Port("direct_within_s", "float", 2.0, description="first attempt: with a sighting this recent, the goal is "
             "where the robot stands (ApproachSeenObject walks straight at the object as seen); 0: off",
             minimum=0.0, unit="s"),
        Port("side_m", "float", 0.5, description="extra cost of an approach point on the far side of the object "
             "from where it was seen (it may be recognizable from one side only); 0: distance alone", minimum=0.0,
             unit="m"),
    ),
)
class LocateObject(TargetLeaf):
    """Finds the object in the head image, estimates where it is, and marks where to stand to reach it.

    On the first attempt, with a sighting at most ``direct_within_s`` old, the goal is where the
    robot stands: ApproachSeenObject then walks straight at the object as seen, arriving at the
    side of its support that faces the robot, from which it is recognizable. On a retry the
    place the last attempt ended counts as tried, and the goal is an approach point:
    without an estimate of the object's position (no sighting yet) it turns on the spot until
    ObjectEye confirms one (an object may be recognizable from one side only, so an estimate
    from an earlier sighting is used as it is; ApproachSeenObject looks again). Then it ranks the map's free floor
    (neurons and points along connections at least ``min_weight`` strong) by floor distance to
    the object's estimated position (``model.fetch.rank_approach_points``: the side of the
    furniture nearest to the object first; a side other than the one it was seen from costs up
    to ``side_m`` more), leaving out points within ``exclude_m`` of those
    tried before, and marks the best as the goal (a Target of kind "approach", Eq. 27 with one
    hypothesis there) and as tried. FAILURE after ``search_deg`` without a sighting (the target
    node is remembered as missed: SetTargetObject skip_missed leaves it out), at once at a
    missed target node, and when no approach point is left.

    Attributes:
        eye: the ObjectEye.
        turned: angle turned while searching, [rad].
        last_t: time of the previous tick, [s].
    """

    def initialise(self) -> None:
        """Start a search."""
        self.eye = getattr(self, "eye", None) or ObjectEye(self)
        self.turned = 0.0
        self.last_t = self.now()
        self.first_tick = True

    def _target_node_missed(self, mem) -> bool:  # type: ignore[no-untyped-def]
        target = self.get(bbk.TARGET)
        if target is None or target.kind != "object":
            return False
        return any(float(np.hypot(*(m - target.position))) <= SAME_NODE_PX for m in mem.missed)

    def update(self) -> Status:
        """RUNNING while looking; SUCCESS when the approach target is set; FAILURE as above."""
        obs, smap = self.get(bbk.OBSERVATION), self.map_or_fail()
        cal = self.context.calibration
        if obs is None or smap is None or cal is None or self.eye.query()[1] is None:
            self.feedback_message = "no observation, map, calibration or query"
            return Status.FAILURE
        mem = self.eye.memory()
        if self._target_node_missed(mem):
            self.feedback_message = "not seen at this target node before"
            return Status.FAILURE
        t = self.now()
        dt, self.last_t = max(0.0, t - self.last_t), t
        self.eye.look(obs)
        here = robot_floor(self)
        if self.first_tick and here is not None:
            self.first_tick = False
            last = mem.last()
            if mem.tried:  # a retry: where the last attempt ended (backed off from) counts as tried
                mem.tried.append(here.copy())
            elif self.port("direct_within_s") > 0.0 and last is not None and t - last.t <= self.port("direct_within_s"):
                mem.tried.append(here.copy())
                xy = np.asarray(self.get(bbk.ESTIMATE).robot.best(), float)
                self.event("approach_point", x=round(float(xy[0]), 1), y=round(float(xy[1]), 1), direct=True,
                           attempt=1, sightings=len(mem.sightings))
                match = smap.goodness(PersonTarget(xy.reshape(1, 2), np.ones(1)))
                return self.post("approach", str(getattr(mem.query, "label", "object")), match, xy)
        if mem.estimate is None:
            if self.turned >= math.radians(self.port("search_deg")):
                target = self.get(bbk.TARGET)
                if target is not None and target.kind == "object":
                    mem.missed.append(np.asarray(target.position, float).copy())
                self.event("object_not_seen", turned_deg=round(math.degrees(self.turned)))
                self.feedback_message = "not seen after a whole turn"
                return Status.FAILURE
            direction = 1.0
            self.turned += self.port("search_turn") * MOVE_TOWARD_FULL_TURN_RATE * dt
            self.act(Command(theta=direction * self.port("search_turn")))
            self.feedback_message = f"looking for it: turned {math.degrees(self.turned):.0f} deg"
            return Status.RUNNING
        self.act(Command())
        return self._mark_approach(smap, cal, mem)

    def _mark_approach(self, smap, cal, mem) -> Status:  # type: ignore[no-untyped-def]
        """Choose the best untried approach point and post it as the target."""
        pts_px = free_floor_points(smap.graph.positions(), smap.graph.edges(), smap.graph.weights(),
                                   self.port("min_weight"), self.port("spacing_px"))
        pts_m = np.asarray(cal.floor_offset(pts_px), float)
        origins = np.array([s.origin for s in mem.sightings if s.origin is not None]).reshape(-1, 2)
        order = rank_approach_points(pts_m, mem.estimate, np.array(mem.tried).reshape(-1, 2),
                                     self.port("exclude_m"), self.port("standoff_m"),
                                     seen_direction(mem.estimate, origins), self.port("side_m"))
        if len(order) == 0:
            self.event("no_approach_point", tried=len(mem.tried))
            self.feedback_message = "no approach point left"
            return Status.FAILURE
        k = int(order[0])
        mem.tried.append(pts_m[k].copy())
        xy = pts_px[k]
        self.event("approach_point", x=round(float(xy[0]), 1), y=round(float(xy[1]), 1),
                   to_object_m=round(float(np.hypot(*(pts_m[k] - mem.estimate))), 2), attempt=len(mem.tried),
                   sightings=len(mem.sightings))
        match = smap.goodness(PersonTarget(xy.reshape(1, 2), np.ones(1)))
        return self.post("approach", str(getattr(mem.query, "label", "object")), match, xy)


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

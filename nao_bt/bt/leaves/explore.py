"""Explore: choose where to look next (the nearest neuron not seen yet) and look around on the spot."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from py_trees.common import Status

from nao_bt.bt import blackboard as bbk
from nao_bt.bt.context import TreeContext
from nao_bt.bt.leaves.base import NaoLeaf
from nao_bt.bt.leaves.targets import TargetLeaf
from nao_bt.bt.ports import ESTIMATE_IN, OBSERVATION_IN
from nao_bt.bt.registry import Port, register
from nao_bt.model.sensorimotor_map import PersonTarget
from nao_bt.model.tour import appearance_coverage, open_sectors, path_distances, plan_tour
from nao_bt.model.view_coverage import gaze_cover, lacking_views, views_left
from nao_bt.types import Command


@register(
    "Explore",
    ports=(
        Port(
            "coverage",
            "float",
            0.9,
            description="done when this fraction of neurons has appearance (or is seen, with spacing_px)",
            minimum=0.0,
            maximum=1.0,
        ),
        Port("max_targets", "int", -1, description="done after choosing this many targets (-1: no limit)", minimum=-1),
        Port(
            "appearance_px",
            "float",
            0.0,
            description="also done when the coverage fraction of neurons lies this close to a neuron with stored "
            "appearance (every region has appearance; 0: off)",
            minimum=0.0,
            unit="px",
        ),
        Port(
            "spacing_px",
            "float",
            0.0,
            description="viewpoint mode: neurons this close to where the robot looked around count as seen",
            minimum=0.0,
            unit="px",
        ),
        Port(
            "metric",
            "enum",
            "straight",
            choices=("straight", "path"),
            description="nearest by straight line in the image or by walking along the map's connections",
        ),
        Port(
            "order",
            "enum",
            "nearest",
            choices=("nearest", "tour"),
            description="viewpoint mode: the nearest neuron still to visit, or a tour planned once (plan_tour)",
        ),
        Port(
            "gaze_px",
            "float",
            40.0,
            description="view_exploration done_rule views: how far ahead of the robot its views are stored "
            "(LearnAppearance's gaze_px; 0: at its own neuron)",
            minimum=0.0,
            unit="px",
        ),
        ESTIMATE_IN,
    ),
)
class Explore(TargetLeaf):
    """Sets as target the nearest neuron still to visit that was not tried yet; SUCCESS.

    Two modes. With ``spacing_px`` = 0 a neuron is still to visit while it has no stored
    appearance. With ``spacing_px`` > 0 (viewpoint mode, for a robot that looks around where it
    stops, see LookAround) a tick first marks the neurons within ``spacing_px`` of the robot as
    seen if the robot got to the previous target (within ``spacing_px`` / 2) or on the first
    tick; if it did not (the walk was given up), the neurons within ``spacing_px`` / 2 of that
    target count as tried, so a pocket the robot cannot enter is not tried again neuron by neuron.
    A neuron is still to visit while it is not seen: the targets become viewpoints about
    ``spacing_px`` apart instead of every neuron. With ``order="tour"`` the viewpoints are planned
    once (``plan_tour``: a greedy cover of the neurons still to see, ordered for a short walk) and
    visited in that order, a viewpoint being skipped once nothing within ``spacing_px`` of it is
    left to see; the tour is planned again when it runs out. "Nearest" is measured from the robot's
    best position hypothesis, as a straight line in the ceiling image or (``metric="path"``) along
    the map's connections from the robot's neuron, so the tour does not jump across furniture;
    a neuron the connections do not reach is never chosen in that case. FAILURE (exploring is
    done) when the fraction of neurons with appearance (seen, in viewpoint mode) reaches
    ``coverage``, with ``appearance_px`` > 0 also when that fraction of neurons lies within
    ``appearance_px`` of a neuron with a stored view (``appearance_coverage``: every region of the
    map has appearance), when nothing is left to try, or after ``max_targets``. Use it under
    KeepRunningUntilFailure with the navigation after it; a neuron is tried once, so an
    unreachable one is not chosen again.

    The map's ``MapConfig.view_exploration.done_rule`` decides which of this is used. "seen" is the
    above. "views" (nao_bt.model.view_coverage) drives the robot to the neurons lacking views (fewer
    than ``min_views`` stored views) and needs ``spacing_px`` > 0: first the viewpoint tour above
    over the neurons that lack views and were not seen (a neuron already holding a view needs no
    visit); once none is left, standpoints for the neurons still lacking views: neurons in open floor
    (``open_sectors`` >= 7 of 8 within max(spacing_px, gaze_px); all neurons in a map without open
    floor), reachable along the connections, not chosen before, whose look-around gives views
    to the neurons ``gaze_cover`` names (nearest the points ``gaze_px`` round it), planned as a tour
    (``plan_tour`` with that cover). FAILURE (done) once neither is left: no unseen neuron lacking
    views, and no lacking neuron that an untried standpoint would give a view (``views_left``); or
    after ``max_targets``.

    Attributes:
        tried: neurons already chosen as targets.
        chosen: number of targets chosen.
        seen: viewpoint mode: which neurons were within spacing_px of a place the robot stood,
            shape (m,), bool (grows with the map).
        last_target: position of the previous target, shape (2,), [px], or None.
        tour: viewpoints still ahead in the planned tour (order="tour").
        stand_tour: done_rule "views": standpoints still ahead in their planned tour.
    """

    def __init__(self, name: str, ports: dict[str, Any], context: TreeContext) -> None:
        super().__init__(name, ports, context)
        self.tried: set[int] = set()
        self.chosen = 0
        self.seen = np.zeros(0, dtype=bool)
        self.last_target: np.ndarray | None = None
        self.tour: list[int] = []
        self.stand_tour: list[int] = []

    def _done_mask(self, smap: Any, here: np.ndarray) -> np.ndarray:
        """Which neurons need no visit: with appearance, or seen (viewpoint mode)."""
        n = smap.n_neurons
        spacing = self.port("spacing_px")
        if spacing <= 0.0:
            return smap.appearance.neurons_with_appearance(n)
        if self.seen.size != n:  # the map grew or shrank (GWR): keep what fits, the rest is unseen
            old = self.seen
            self.seen = np.zeros(n, dtype=bool)
            self.seen[: min(n, old.size)] = old[:n]
        pos = smap.graph.positions()
        last = self.last_target
        if last is None or np.hypot(*(here - last)) <= 0.5 * spacing:
            self.seen |= np.hypot(*(pos - here).T) <= spacing
        else:  # the previous target was not reached: skip its surroundings
            self.tried.update(int(i) for i in np.flatnonzero(np.hypot(*(pos - last).T) <= 0.5 * spacing))
        return self.seen.copy()

    def _walk(self, smap: Any) -> Any:
        """walk(sources) -> distances (k, m) by the port's metric."""
        pos = smap.graph.positions()
        if self.port("metric") == "straight":
            return lambda src: np.hypot(pos[np.asarray(src)][:, None, 0] - pos[None, :, 0],
                                        pos[np.asarray(src)][:, None, 1] - pos[None, :, 1])
        g = smap.graph
        edges, weights = g.edges(), g.weights()
        return lambda src: path_distances(pos, edges, weights, list(src))

    def _distances(self, smap: Any, here: np.ndarray) -> np.ndarray:
        pos = smap.graph.positions()
        straight = np.hypot(*(pos - here).T)
        if self.port("metric") == "straight":
            return straight
        g = smap.graph
        return path_distances(pos, g.edges(), g.weights(), int(np.argmin(straight)))

    def _next_on_tour(self, smap: Any, here: np.ndarray, need: np.ndarray) -> int | None:
        """The next planned viewpoint that still sees something to see (planning again if none)."""
        pos = smap.graph.positions()
        radius = self.port("spacing_px")
        for attempt in range(2):
            while self.tour:
                v = self.tour.pop(0)
                if v < pos.shape[0] and v not in self.tried and np.any(need & (np.hypot(*(pos - pos[v]).T) <= radius)):
                    return v
            if attempt == 0:
                start = int(np.argmin(np.hypot(*(pos - here).T)))
                allowed = np.ones(pos.shape[0], dtype=bool)
                allowed[[i for i in self.tried if i < pos.shape[0]]] = False
                self.tour = plan_tour(pos, self._walk(smap), start, need, radius, allowed=allowed)
                if not self.tour:  # the robot's neuron is cut off (blocked connections): plan by straight lines
                    line = lambda src: np.hypot(pos[np.asarray(src)][:, None, 0] - pos[None, :, 0],  # noqa: E731
                                                pos[np.asarray(src)][:, None, 1] - pos[None, :, 1])
                    self.tour = plan_tour(pos, line, start, need, radius, allowed=allowed)
        return None

    def update(self) -> Status:
        """Choose the next neuron to visit."""
        smap = self.map_or_fail()
        est = self.get(bbk.ESTIMATE)
        if smap is None or est is None or len(est.robot) == 0:
            self.feedback_message = "no map" if smap is None else "robot not localized"
            return Status.FAILURE
        here = est.robot.best()
        if smap.config.view_exploration.done_rule == "views":
            return self._update_views(smap, here)
        n = smap.n_neurons
        done = self._done_mask(smap, here)
        frac = float(done.mean()) if n else 0.0
        limit = self.port("max_targets")
        tried = np.fromiter(self.tried, dtype=np.int64, count=len(self.tried))
        todo = np.flatnonzero(~done)
        todo = todo[~np.isin(todo, tried)]
        node: int | None = None
        if todo.size and self.port("order") == "tour" and self.port("spacing_px") > 0.0:
            need = np.zeros(n, dtype=bool)
            need[todo] = True
            node = self._next_on_tour(smap, here, need)
            todo = todo[:0] if node is None else todo
        elif todo.size:
            d = self._distances(smap, here)[todo]
            todo, d = todo[np.isfinite(d)], d[np.isfinite(d)]
            node = int(todo[int(np.argmin(d))]) if todo.size else None
        radius = self.port("appearance_px")
        regions = appearance_coverage(smap.graph.positions(), smap.appearance.neurons_with_appearance(n), radius)
        if (frac >= self.port("coverage") or (radius > 0.0 and regions >= self.port("coverage")) or node is None
                or (limit >= 0 and self.chosen >= limit)):
            self.event("explore_done", coverage=frac, appearance_coverage=round(regions, 3), targets=self.chosen)
            self.feedback_message = f"done: {100 * frac:.0f} % of neurons covered"
            return Status.FAILURE
        self.tried.add(node)
        self.chosen += 1
        xy = smap.graph.positions()[node]
        self.last_target = xy.copy()
        match = smap.goodness(PersonTarget(xy.reshape(1, 2), np.ones(1)))
        status = self.post("explore", f"neuron {node}", match, xy)
        self.feedback_message = f"neuron {node} ({100 * frac:.0f} % covered)"
        return status

    def _update_views(self, smap: Any, here: np.ndarray) -> Status:
        """done_rule "views": the next standpoint that gives a view to a neuron lacking one, or FAILURE (done)."""
        cfg = smap.config.view_exploration
        n = smap.n_neurons
        pos = smap.graph.positions()
        lack = lacking_views(smap.appearance.counts(n), cfg.min_views)
        start = int(np.argmin(np.hypot(*(pos - here).T)))
        walk = self._walk(smap)
        reach = np.isfinite(walk([start])[0])
        if np.count_nonzero(reach) <= 1:  # the robot's neuron is cut off (blocked connections): straight lines
            walk = lambda src: np.hypot(pos[np.asarray(src)][:, None, 0] - pos[None, :, 0],  # noqa: E731
                                        pos[np.asarray(src)][:, None, 1] - pos[None, :, 1])
            reach = np.ones(n, dtype=bool)
        seen = self._done_mask(smap, here)  # where the robot looked around; a standpoint not reached is tried
        tried = np.zeros(n, dtype=bool)
        tried[[i for i in self.tried if i < n]] = True
        node: int | None = None
        limit = self.port("max_targets")
        over = limit >= 0 and self.chosen >= limit
        need = lack & ~seen & ~tried
        if need.any() and not over:  # first: viewpoints as the seen rule's, for the unseen neurons lacking views
            node = self._next_on_tour(smap, here, need)
        allowed = reach & ~tried  # then: standpoints whose look-around gives a lacking neuron a view
        radius = max(self.port("spacing_px"), self.port("gaze_px"))
        open_floor = open_sectors(pos, radius) >= 7
        if open_floor.any():  # standpoints only in open floor (a map without any: all neurons)
            allowed &= open_floor
        cover = gaze_cover(pos, self.port("gaze_px"), cfg.headings)
        left = views_left(lack, cover, allowed)
        if node is None and left.any() and not over:
            for attempt in range(2):
                while self.stand_tour and node is None:
                    v = self.stand_tour.pop(0)
                    if v < n and allowed[v] and np.any(cover[v] & left):
                        node = v
                if node is not None or attempt == 1:
                    break
                self.stand_tour = plan_tour(pos, walk, start, left, radius, allowed=allowed, sees=cover)
        if node is None:
            self.event("explore_done", rule="views", neurons=n, lacking=int(lack.sum()), left=int(left.sum()),
                       targets=self.chosen)
            self.feedback_message = f"done: {n - int(lack.sum())} of {n} neurons hold views"
            return Status.FAILURE
        self.tried.add(node)
        self.chosen += 1
        xy = pos[node]
        self.last_target = xy.copy()
        match = smap.goodness(PersonTarget(xy.reshape(1, 2), np.ones(1)))
        status = self.post("explore", f"neuron {node}", match, xy)
        self.feedback_message = f"standpoint {node} ({int(left.sum())} neurons still to give views)"
        return status


@register(
    "LookAround",
    ports=(
        Port("angle_deg", "float", 360.0, description="how far to turn on the spot", minimum=0.0, unit="deg"),
        Port(
            "turn",
            "float",
            1.0,
            description="turn-rate fraction of moveToward (positive: counter-clockwise)",
            minimum=-1.0,
            maximum=1.0,
        ),
        Port(
            "max_seconds",
            "float",
            30.0,
            description="give up (SUCCESS) after this long even if the odometry says less",
            minimum=0.0,
            unit="s",
        ),
        OBSERVATION_IN,
    ),
)
class LookAround(NaoLeaf):
    """Turns on the spot through ``angle_deg`` so the head camera sweeps the room; then SUCCESS.

    The Nao's head camera sees 61 deg; a whole turn shows everything around the place the
    robot stands. The angle turned is summed from the odometry's heading (the robot's own
    sense, not the ceiling tracker). It also succeeds after ``max_seconds`` (a blocked turn)
    and fails without odometry.

    Attributes:
        turned: angle turned since the leaf started, [rad].
        start: simulated time the turn began, [s].
        last_theta: odometry heading at the previous tick, [rad], or None.
    """

    def __init__(self, name: str, ports: dict[str, Any], context: TreeContext) -> None:
        super().__init__(name, ports, context)
        self.turned = 0.0
        self.start = 0.0
        self.last_theta: float | None = None

    def initialise(self) -> None:
        """Start a new turn."""
        self.turned = 0.0
        self.start = self.now()
        self.last_theta = None

    def update(self) -> Status:
        """Keep turning until the angle is done."""
        obs = self.get(bbk.OBSERVATION)
        if obs is None:
            self.feedback_message = "no observation"
            return Status.FAILURE
        theta = float(obs.odometry.theta)
        if self.last_theta is not None:
            self.turned += abs(math.remainder(theta - self.last_theta, 2.0 * math.pi))
        self.last_theta = theta
        goal = math.radians(self.port("angle_deg"))
        if self.turned >= goal or self.now() - self.start >= self.port("max_seconds"):
            self.event("looked_around", degrees=round(math.degrees(self.turned), 1))
            self.feedback_message = f"turned {math.degrees(self.turned):.0f} deg"
            return Status.SUCCESS
        self.act(Command(theta=self.port("turn")))
        self.feedback_message = f"turned {math.degrees(self.turned):.0f} of {self.port('angle_deg'):.0f} deg"
        return Status.RUNNING

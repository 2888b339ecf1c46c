"""Explore: choose where to look next (the nearest neuron not seen yet) and look around on the spot."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from py_trees.common import Status
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from nao_bt.bt import blackboard as bbk
from nao_bt.bt.context import TreeContext
from nao_bt.bt.leaves.base import NaoLeaf
from nao_bt.bt.leaves.targets import TargetLeaf
from nao_bt.bt.registry import Port, register
from nao_bt.model.sensorimotor_map import PersonTarget
from nao_bt.types import Command


def path_distances(positions: np.ndarray, edges: np.ndarray, weights: np.ndarray, source: int) -> np.ndarray:
    """Walking distance along the map's connections from one neuron to every neuron.

    A connection of length l and weight c counts as l / c, so one the robot found hard (Eq. 38
    lowered c) is avoided as the reward spreading of Eq. 31 avoids it.

    Args:
        positions: neuron positions, shape (m, 2), [px].
        edges: connections (i, j), shape (E, 2), int.
        weights: connection weights c, shape (E,); connections with c = 0 (blocked) are not walked.
        source: the start neuron.

    Returns:
        Distances, shape (m,), [px] (weighted); inf for neurons the connections do not reach.
    """
    m = positions.shape[0]
    c = np.asarray(weights, dtype=float)
    keep = c > 0.0
    e = np.asarray(edges, dtype=np.int64).reshape(-1, 2)[keep]
    length = np.hypot(*(positions[e[:, 0]] - positions[e[:, 1]]).T) / c[keep] + 1e-9  # 0 would drop the edge
    graph = csr_matrix((length, (e[:, 0], e[:, 1])), shape=(m, m))
    return dijkstra(graph, directed=False, indices=int(source))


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
    ``spacing_px`` apart instead of every neuron. "Nearest" is measured from the robot's
    best position hypothesis, as a straight line in the ceiling image or (``metric="path"``) along
    the map's connections from the robot's neuron, so the tour does not jump across furniture;
    a neuron the connections do not reach is never chosen in that case. FAILURE (exploring is
    done) when the fraction of neurons with appearance (seen, in viewpoint mode) reaches
    ``coverage``, when nothing is left to try, or after ``max_targets``. Use it under
    KeepRunningUntilFailure with the navigation after it; a neuron is tried once, so an
    unreachable one is not chosen again.

    Attributes:
        tried: neurons already chosen as targets.
        chosen: number of targets chosen.
        seen: viewpoint mode: which neurons were within spacing_px of a place the robot stood,
            shape (m,), bool (grows with the map).
        last_target: position of the previous target, shape (2,), [px], or None.
    """

    def __init__(self, name: str, ports: dict[str, Any], context: TreeContext) -> None:
        super().__init__(name, ports, context)
        self.tried: set[int] = set()
        self.chosen = 0
        self.seen = np.zeros(0, dtype=bool)
        self.last_target: np.ndarray | None = None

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

    def _distances(self, smap: Any, here: np.ndarray) -> np.ndarray:
        pos = smap.graph.positions()
        straight = np.hypot(*(pos - here).T)
        if self.port("metric") == "straight":
            return straight
        g = smap.graph
        return path_distances(pos, g.edges(), g.weights(), int(np.argmin(straight)))

    def update(self) -> Status:
        """Choose the next neuron to visit."""
        smap = self.map_or_fail()
        est = self.get(bbk.ESTIMATE)
        if smap is None or est is None or len(est.robot) == 0:
            self.feedback_message = "no map" if smap is None else "robot not localized"
            return Status.FAILURE
        here = est.robot.best()
        n = smap.n_neurons
        done = self._done_mask(smap, here)
        frac = float(done.mean()) if n else 0.0
        limit = self.port("max_targets")
        todo = np.flatnonzero(~done)
        todo = todo[~np.isin(todo, np.fromiter(self.tried, dtype=np.int64, count=len(self.tried)))]
        d = self._distances(smap, here)[todo]
        todo, d = todo[np.isfinite(d)], d[np.isfinite(d)]
        if frac >= self.port("coverage") or todo.size == 0 or (limit >= 0 and self.chosen >= limit):
            self.event("explore_done", coverage=frac, targets=self.chosen)
            self.feedback_message = f"done: {100 * frac:.0f} % of neurons covered"
            return Status.FAILURE
        node = int(todo[int(np.argmin(d))])
        self.tried.add(node)
        self.chosen += 1
        xy = smap.graph.positions()[node]
        self.last_target = xy.copy()
        match = smap.goodness(PersonTarget(xy.reshape(1, 2), np.ones(1)))
        status = self.post("explore", f"neuron {node}", match, xy)
        self.feedback_message = f"neuron {node} ({100 * frac:.0f} % covered)"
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

"""Blackboard keys under /nao and the run loop's side of them (inputs in, command out)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import py_trees

from nao_bt.conventions import wrap_angle
from nao_bt.types import STOP, Command

NAMESPACE = "/nao"

OBSERVATION = "observation"  # nao_bt.types.Observation of this tick (run loop writes)
ESTIMATE = "estimate"  # perception TrackEstimate of this tick (run loop writes)
FEATURES = "features"  # FeatureSet of the newest head image, or None (run loop writes)
MAP = "map"  # SensorimotorMap (run loop or ObservePerson writes; leaves adapt it in place)
TARGET = "target"  # Target being approached, or None (target leaves write)
COMMAND = "command"  # Command for the walk engine (leaves write, run loop reads)
ACTIVE_LEAF = "active_leaf"  # name of the leaf that acted this tick (leaves write)
EVENTS = "events"  # list of event dicts for the metrics (leaves append)

# Keys beyond docs/interfaces.md's list, used by the trees in trees/:
PLAN = "plan"  # Plan of the navigation's last step (NavigateDNF writes, SonarReflex reads for Eq. 37)
PHASE = "phase"  # name of the protocol phase running (Phase writes)
REQUEST = "request"  # dict asking the run loop to place the robot, or None (RequestPlacement writes,
#                      the run loop answers by setting it to None)
QUERY = "query"  # Query: the object being looked for (NextQuery or the run loop writes)
QUERIES = "queries"  # list of Query still to look for (the run loop writes, NextQuery pops)
OBJECT_MEMORY = "object_memory"  # ObjectMemory: what the head camera saw of the query (the fetch leaves write)

ALL_KEYS: tuple[str, ...] = (
    OBSERVATION, ESTIMATE, FEATURES, MAP, TARGET, COMMAND, ACTIVE_LEAF, EVENTS, PLAN, PHASE, REQUEST, QUERY, QUERIES,
    OBJECT_MEMORY,
)


def key(name: str) -> str:
    """Absolute blackboard key of a /nao key, e.g. "/nao/command"."""
    return name if name.startswith("/") else f"{NAMESPACE}/{name}"


@dataclass(frozen=True)
class Target:
    """A navigation goal marked in the map (what the target leaves leave on the blackboard).

    Attributes:
        kind: "person", "object" or "pixel".
        label: what it is (e.g. the query image's file name), for logs.
        match: goodness of match m of every map neuron (Eq. 27 or 28), shape (n,), [1];
            n is the map's neuron count when the target was set. SensorimotorMap.plan takes it.
        reward: initial reward r^p(0) of every neuron (Eqs. 29-30), shape (n,), [1].
        position: where the goal is, shape (2,), ceiling-image pixels: the person's weighted
            mean position, the pixel, or the target node's position for an object.
        node: index of the target node (the neuron with the highest initial reward).
        t: simulated time the target was set, [s].
    """

    kind: str
    label: str
    match: np.ndarray
    reward: np.ndarray
    position: np.ndarray
    node: int
    t: float = 0.0

    def __repr__(self) -> str:
        x, y = (float(v) for v in self.position)
        return f"Target({self.kind} {self.label!r} at ({x:.1f}, {y:.1f}) px, node {self.node}, t={self.t:.2f} s)"


@dataclass(frozen=True)
class Query:
    """An object to look for, given by its picture (Eq. 28).

    Attributes:
        label: the object's name (used by PickUp and in the metrics).
        features: FeatureSet of the query image (keypoints (n, 2) px, descriptors (n, d)).
    """

    label: str
    features: Any

    def __repr__(self) -> str:
        n = getattr(getattr(self.features, "descriptors", None), "shape", ("?",))[0]
        return f"Query({self.label!r}, {n} features)"


@dataclass(frozen=True)
class Sighting:
    """One confirmed sighting of the queried object in the head image (two agreeing matches).

    Attributes:
        t: simulated time of the head image, [s].
        bearing: the object's direction, counter-clockwise from straight ahead, [rad].
        heading: odometry heading then, [rad] (carries the bearing along while the robot turns).
        origin: the robot's floor position then (ceiling calibration's floor offset), shape (2,), [m],
            or None while the robot was not localized.
        angle: the ray's image angle, O^p + bearing (Eqs. 15 and 24's convention), [rad]; nan without O^p.
        matches: ratio-test matches with the query, [1].
    """

    t: float
    bearing: float
    heading: float
    origin: np.ndarray | None
    angle: float
    matches: int

    def bearing_now(self, heading: float) -> float:
        """The bearing carried to the odometry heading ``heading`` [rad]: where the object is now, [rad]."""
        return float(wrap_angle(self.bearing - (heading - self.heading)))


@dataclass
class ObjectMemory:
    """What the fetch leaves know of the object being fetched (one per query; the leaves start a new one).

    Attributes:
        query: the Query it is about.
        sightings: confirmed sightings, oldest first.
        tried: approach points walked to so far, floor offsets, [m] (each shape (2,)).
        missed: target nodes at which the object was not seen after a whole turn, [px] (each shape (2,)).
        prior: floor position (offset, [m]) of the latest object target node, the estimate's prior, or None.
        estimate: the object's floor position (offset, [m]) from the sightings, or None.
    """

    query: Any
    sightings: list[Sighting] = field(default_factory=list)
    tried: list[np.ndarray] = field(default_factory=list)
    missed: list[np.ndarray] = field(default_factory=list)
    prior: np.ndarray | None = None
    estimate: np.ndarray | None = None

    def last(self) -> Sighting | None:
        """The latest sighting, or None."""
        return self.sightings[-1] if self.sightings else None


@dataclass(frozen=True)
class Plan:
    """What the navigation computed on its last step (for the reflex's Eq. 37 and for drawing).

    Attributes:
        t: simulated time of the step, [s].
        s_r: robot activity of every neuron (Eq. 1 over the robot hypotheses), shape (m,), [1].
        reward: reward of every neuron after spreading (Eq. 33), shape (m,), [1].
        q_d: desired next state (Eq. 34), shape (m,), in [0, 1].
        u: DNF membrane potentials (Eq. 21), shape (36,), [1].
        desired_orientation: O^d (Eq. 25), image angle, [rad]; nan when the field is flat.
        command: the Command sent.
    """

    t: float
    s_r: np.ndarray
    reward: np.ndarray
    q_d: np.ndarray
    u: np.ndarray
    desired_orientation: float
    command: Command

    def __repr__(self) -> str:
        od = np.degrees(self.desired_orientation)
        return f"Plan(t={self.t:.2f} s, {self.s_r.shape[0]} neurons, O^d={od:.0f} deg, {self.command})"


@dataclass
class RunLoopIO:
    """The run loop's handle on the blackboard: post this tick's inputs, read the command.

    Usage per control tick::

        io.begin_tick(observation, estimate, features)
        tree.tick()
        command = io.command

    Attributes:
        client: the py_trees blackboard client (namespace /nao, write access to every key).
    """

    client: py_trees.blackboard.Client = field(init=False)

    def __post_init__(self) -> None:
        self.client = py_trees.blackboard.Client(name="run_loop", namespace=NAMESPACE)
        for k in ALL_KEYS:
            self.client.register_key(key=k, access=py_trees.common.Access.WRITE)

    def reset(self, sensorimotor_map: Any = None) -> None:
        """Set every key to its start value (no observation, no target, STOP, no events).

        Args:
            sensorimotor_map: the map to start from, or None (ObservePerson then makes one).
        """
        self.client.set(OBSERVATION, None)
        self.client.set(ESTIMATE, None)
        self.client.set(FEATURES, None)
        self.client.set(MAP, sensorimotor_map)
        self.client.set(TARGET, None)
        self.client.set(COMMAND, STOP)
        self.client.set(ACTIVE_LEAF, "")
        self.client.set(EVENTS, [])
        self.client.set(PLAN, None)
        self.client.set(PHASE, "")
        self.client.set(REQUEST, None)
        self.client.set(QUERY, None)
        self.client.set(QUERIES, [])
        self.client.set(OBJECT_MEMORY, None)

    def begin_tick(self, observation: Any, estimate: Any, features: Any = None) -> None:
        """Post this tick's inputs and reset the outputs (command STOP, no active leaf).

        Args:
            observation: the tick's nao_bt.types.Observation.
            estimate: the tracker's TrackEstimate for this tick.
            features: FeatureSet of the head image taken this tick, or None if none is new.
        """
        if not self.client.exists(EVENTS):
            self.reset()
        self.client.set(OBSERVATION, observation)
        self.client.set(ESTIMATE, estimate)
        self.client.set(FEATURES, features)
        self.client.set(COMMAND, STOP)
        self.client.set(ACTIVE_LEAF, "")

    @property
    def command(self) -> Command:
        """The command the tree left this tick (STOP if none)."""
        cmd = self.client.get(COMMAND)
        return cmd if isinstance(cmd, Command) else STOP

    @property
    def active_leaf(self) -> str:
        """Name of the leaf that acted this tick ("" if none)."""
        return str(self.client.get(ACTIVE_LEAF) or "")

    @property
    def map(self) -> Any:
        """The sensorimotor map on the blackboard (None if none yet)."""
        return self.client.get(MAP) if self.client.exists(MAP) else None

    @map.setter
    def map(self, value: Any) -> None:
        self.client.set(MAP, value)

    @property
    def target(self) -> Target | None:
        """The current target (None if none)."""
        return self.client.get(TARGET) if self.client.exists(TARGET) else None

    @property
    def request(self) -> dict[str, Any] | None:
        """A pending request from the tree (e.g. {"kind": "place_robot", "start": ...}), or None."""
        return self.client.get(REQUEST) if self.client.exists(REQUEST) else None

    def answer_request(self) -> None:
        """Tell the tree that its pending request has been carried out."""
        self.client.set(REQUEST, None)

    def clear_target(self) -> None:
        """Forget the current target (a failed search must not leave the last one for the next trial)."""
        self.client.set(TARGET, None)

    def set_query(self, query: Query | None) -> None:
        """Give the object being looked for now (/nao/query), or None for none."""
        self.client.set(QUERY, query)

    def set_queries(self, queries: list[Query]) -> None:
        """Give the objects to look for, in order (NextQuery pops them into /nao/query)."""
        self.client.set(QUERIES, list(queries))

    def drain_events(self) -> list[dict[str, Any]]:
        """Events appended since the last call (and forget them)."""
        events = list(self.client.get(EVENTS) or [])
        self.client.set(EVENTS, [])
        return events

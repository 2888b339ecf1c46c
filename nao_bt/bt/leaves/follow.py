"""Following leaves: PersonNear (stop / resume hysteresis) and SteerToPerson (walk straight at a person in view)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from py_trees.common import Status

from nao_bt.bt import blackboard as bbk
from nao_bt.bt.context import TreeContext
from nao_bt.bt.leaves.base import NaoLeaf
from nao_bt.bt.ports import (
    ESTIMATE_IN,
    FOLLOW_REFLEX_SECONDS,
    MAP_IN,
    OBSERVATION_IN,
    ROBOT_MIN_CONFIDENCE_AT_GOAL,
    TARGET_IN,
    TRACK_MIN_CONFIDENCE_TO_STEER,
)
from nao_bt.bt.registry import Port, register
from nao_bt.conventions import image_angle, wrap_angle
from nao_bt.types import Command


def segment_on_map(a: np.ndarray, b: np.ndarray, ends: np.ndarray, positions: np.ndarray, tol: float,
                   step: float = 4.0) -> bool:
    """Whether the straight line a-b stays within ``tol`` of the map's connections everywhere.

    The map's connections cover the floor the person walked; a line that leaves them crosses
    furniture or a wall the map walks round.

    Args:
        a: start, shape (2,), [px].
        b: end, shape (2,), [px].
        ends: connections as neuron index pairs, shape (e, 2).
        positions: neuron positions, shape (m, 2), [px].
        tol: largest distance of a point of the line from the nearest connection, [px].
        step: spacing of the points checked along the line, [px].

    Returns:
        True when every checked point is within ``tol`` of a connection (False without connections).
    """
    ends = np.asarray(ends, dtype=int).reshape(-1, 2)
    if ends.shape[0] == 0:
        return False
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    n = max(int(math.ceil(float(np.hypot(*(b - a))) / step)), 1)
    pts = a + (b - a) * (np.arange(n + 1) / n)[:, None]  # (k, 2)
    p0, p1 = positions[ends[:, 0]], positions[ends[:, 1]]  # (e, 2)
    seg = p1 - p0
    len2 = np.maximum(np.einsum("ij,ij->i", seg, seg), 1e-12)
    rel = pts[:, None, :] - p0[None, :, :]  # (k, e, 2)
    s = np.clip(np.einsum("kej,ej->ke", rel, seg) / len2, 0.0, 1.0)
    d = np.hypot(*(rel - s[..., None] * seg[None, :, :]).transpose(2, 0, 1))  # (k, e)
    return bool(np.all(d.min(axis=1) <= tol))


@register(
    "PersonNear",
    kind="condition",
    ports=(
        Port("stop_m", "float", 0.75, description="SUCCESS once the target is this near on the floor",
             minimum=0.0, unit="m"),
        Port("resume_m", "float", 0.9, description="... and keeps succeeding until it is farther than this",
             minimum=0.0, unit="m"),
        ROBOT_MIN_CONFIDENCE_AT_GOAL,
        TARGET_IN,
        ESTIMATE_IN,
    ),
)
class PersonNear(NaoLeaf):
    """SUCCESS while the target (the person) is near: within ``stop_m``, then until beyond ``resume_m``.

    The hysteresis keeps a robot standing by a person who sways about the stop distance from
    starting and stopping every tick, and lets it walk again as soon as the person has moved a
    step away. Distances are floor distances from the ceiling estimates (robot's best hypothesis
    to the target position, through TreeContext.calibration: RuntimeError without one). FAILURE
    without a target or a confident robot estimate.

    Attributes:
        near: the last tick's answer.
    """

    def __init__(self, name: str, ports: dict[str, Any], context: TreeContext) -> None:
        super().__init__(name, ports, context)
        self.near = False

    def update(self) -> Status:
        """Compare the floor distance with stop_m / resume_m."""
        target = self.get(bbk.TARGET)
        est = self.get(bbk.ESTIMATE)
        if target is None or est is None or len(est.robot) == 0 or est.robot.confidence < self.port("min_confidence"):
            self.near = False
            self.feedback_message = "no target or robot estimate"
            return Status.FAILURE
        v = self.context.require_calibration(self.name).floor_vector(est.robot.best(), target.position)
        d = float(np.hypot(*v))
        limit = self.port("resume_m") if self.near else self.port("stop_m")
        self.near = d <= limit
        self.feedback_message = f"{d:.2f} m ({'near' if self.near else 'away'})"
        return Status.SUCCESS if self.near else Status.FAILURE


@register(
    "SteerToPerson",
    ports=(
        Port("speed", "float", 1.0, description="forward speed while facing the person (moveToward x)",
             minimum=0.0, maximum=1.0),
        Port("max_distance_m", "float", 8.0, description="FAILURE (leave it to the map) when the person is "
             "farther than this on the floor", minimum=0.0, unit="m"),
        Port("turn_gain", "float", 2.0, description="turn command per radian of bearing error (clipped to 1)",
             minimum=0.0, unit="1/rad"),
        Port("turn_in_place", "float", 0.8, description="turn on the spot while the person's bearing is larger "
             "than this either way", minimum=0.0, maximum=math.pi, unit="rad"),
        Port("corridor_px", "float", 6.0, description="the line to the person must stay this near the map's "
             "connections", minimum=0.0, unit="px"),
        Port("min_weight", "float", 0.3, description="connections weaker than this (blocked ways) do not count",
             minimum=0.0, maximum=1.0),
        Port("blocked_sonar_m", "float", 0.5, description="a mean sonar reading under this, with the person "
             "farther than it by blocked_margin_m, means something else is ahead", minimum=0.0, unit="m"),
        Port("blocked_margin_m", "float", 0.4, description="see blocked_sonar_m", minimum=0.0, unit="m"),
        Port("handover_seconds", "float", 1.5, description="after something else was ahead, leave the way to "
             "the map for this long", minimum=0.0, unit="s"),
        Port("backout_speed", "float", 1.0, description="while handing over (handover_seconds), walk straight "
             "back at this speed instead of failing; 0: fail (the DNF leads)", minimum=0.0, maximum=1.0),
        FOLLOW_REFLEX_SECONDS,
        TRACK_MIN_CONFIDENCE_TO_STEER,
        OBSERVATION_IN,
        ESTIMATE_IN,
        MAP_IN,
        TARGET_IN,
    ),
)
class SteerToPerson(NaoLeaf):
    """Walks straight at the tracked person, or at the map node nearest them in plain view; else FAILURE (for the DNF).

    RUNNING while the robot and the person are confidently tracked and the person is within
    ``max_distance_m`` (floor distances through TreeContext.calibration: RuntimeError without
    one). It walks at the person when the straight line to them lies on the map (within
    ``corridor_px`` of connections of weight at least ``min_weight``), otherwise at the neuron
    with the most spread reward (Eqs. 29-33 from the person target's r(0)) among those to which
    the line lies on the map (the map leads round furniture: a pure-pursuit lookahead on the
    map's graph); FAILURE when there is none. It turns at ``turn_gain`` times the bearing error,
    clipped to the full moveToward turn (conventions.MOVE_TOWARD_FULL_TURN_RATE, 0.6 rad/s,
    where Eq. 26's c_o = 0.3 gives 0.18 rad/s), and walks forward at ``speed`` times
    cos(bearing) unless the bearing exceeds ``turn_in_place``; after a pre-emption during which
    the robot turned (the reflex, seen in the odometry) an on-the-spot turn keeps that side for
    ``follow_reflex_seconds``, as NavigateDNF does. When the sonars see something nearer than
    the person (mean under ``blocked_sonar_m`` and at least ``blocked_margin_m`` nearer than the
    person's estimate), it walks straight back at ``backout_speed`` for ``handover_seconds``
    (with ``backout_speed`` 0 it fails for that long instead and the reflex and NavigateDNF take
    over). It writes no Plan, so the reflex lowers no connection for a walk the DNF did not
    plan.

    Attributes:
        blocked_until: simulated time until which it backs out (or hands over), [s].
        turn_side: +1 / -1: the side an on-the-spot turn takes after a pre-emption; 0: the shorter way.
        turn_side_until: simulated time until which turn_side applies, [s].
    """

    #: odometry turn during a pre-emption from which on an on-the-spot turn keeps that side, [rad].
    MIN_REFLEX_TURN = 0.05

    def __init__(self, name: str, ports: dict[str, Any], context: TreeContext) -> None:
        super().__init__(name, ports, context)
        self.blocked_until = -math.inf
        self.turn_side = 0.0
        self.turn_side_until = -math.inf
        self._cancel: tuple[float, float] | None = None

    def initialise(self) -> None:
        """After a pre-emption during which the robot turned (the reflex, by odometry), keep turning that way."""
        obs = self.get(bbk.OBSERVATION)
        seconds = self.port("follow_reflex_seconds")
        if obs is not None and self._cancel is not None and seconds > 0.0:
            theta0, t0 = self._cancel
            turned = float(wrap_angle(float(obs.odometry.theta) - theta0))
            if abs(turned) >= self.MIN_REFLEX_TURN and self.now() - t0 <= seconds:
                self.turn_side = 1.0 if turned > 0.0 else -1.0
                self.turn_side_until = self.now() + seconds
        self._cancel = None

    def terminate(self, new_status: Status) -> None:
        """Remember the odometry heading when pre-empted while running."""
        if new_status == Status.INVALID and self.status == Status.RUNNING:
            obs = self.get(bbk.OBSERVATION)
            if obs is not None:
                self._cancel = (float(obs.odometry.theta), self.now())

    def fail(self, reason: str) -> Status:
        self.feedback_message = reason
        return Status.FAILURE

    def update(self) -> Status:
        """Check the way and steer."""
        est = self.get(bbk.ESTIMATE)
        smap = self.get(bbk.MAP)
        obs = self.get(bbk.OBSERVATION)
        conf = self.port("min_confidence")
        if est is None or smap is None or obs is None:
            return self.fail("no estimate, map or observation")
        if len(est.robot) == 0 or est.robot.confidence < conf or len(est.person) == 0 or est.person.confidence < conf:
            return self.fail("robot or person not tracked")
        o_p = float(est.robot_orientation)
        if not math.isfinite(o_p) or float(getattr(est, "orientation_confidence", 1.0)) < 0.2:
            return self.fail("no orientation")
        robot, person = est.robot.best(), est.person.best()
        calibration = self.context.require_calibration(self.name)
        v = calibration.floor_vector(robot, person)
        d = float(np.hypot(*v))
        now = self.now()
        if now < self.blocked_until:
            if self.port("backout_speed") > 0.0:
                self.act(Command(x=-self.port("backout_speed"), y=0.0, theta=0.0))
                self.feedback_message = "something else ahead: backing out"
                return Status.RUNNING
            return self.fail("something else ahead: the map leads")
        if d > self.port("max_distance_m"):
            return self.fail(f"person {d:.2f} m away: the map leads")
        aim, what = self.aim(smap, robot, person)
        if aim is None:
            return self.fail("no node in plain view leads to the person")
        v = calibration.floor_vector(robot, aim)
        err = float(wrap_angle(float(image_angle(v[0], v[1])) - o_p))
        turn = max(-1.0, min(1.0, self.port("turn_gain") * err))
        if abs(err) > self.port("turn_in_place"):
            forward = 0.0
            if self.turn_side != 0.0 and now < self.turn_side_until:
                turn = self.turn_side  # on round the way the reflex turned, not back across the obstacle
        else:
            forward = self.port("speed") * max(0.0, math.cos(err))
            self.turn_side = 0.0
        sonar = float(np.mean(np.asarray(obs.sonar_m, dtype=float)))
        if sonar < self.port("blocked_sonar_m") and d > sonar + self.port("blocked_margin_m"):
            self.blocked_until = now + self.port("handover_seconds")
            if self.port("backout_speed") > 0.0:
                self.act(Command(x=-self.port("backout_speed"), y=0.0, theta=0.0))
                self.feedback_message = "something else ahead: backing out"
                return Status.RUNNING
            return self.fail("something else ahead: the map leads")
        self.act(Command(x=forward, y=0.0, theta=turn))
        self.feedback_message = f"person {d:.2f} m, to the {what}, bearing {math.degrees(err):.0f} deg"
        return Status.RUNNING

    def aim(self, smap: Any, robot: np.ndarray, person: np.ndarray) -> tuple[np.ndarray | None, str]:
        """Where to walk: the person when the straight line to them lies on the map, else the neuron
        with the most reward (Eqs. 29-33 from the target's r(0)) to which the line lies on the map.

        Args:
            smap: the sensorimotor map.
            robot: the robot's best position, shape (2,), [px].
            person: the person's best position, shape (2,), [px].

        Returns:
            (the point, [px], shape (2,), and "person" or "node"), or (None, "") when no neuron in
            plain view has reward (or there is no target).
        """
        g = smap.graph
        c = g.edge_c[: g.n_edges]
        edges = g.edge_ends[: g.n_edges]
        ends = edges[c >= self.port("min_weight")]
        pos = g.positions()
        tol = self.port("corridor_px")
        if segment_on_map(robot, person, ends, pos, tol):
            return np.asarray(person, dtype=float), "person"
        target = self.get(bbk.TARGET)
        if target is None or target.reward.shape[0] != g.n_neurons:
            return None, ""
        r = smap.spread_reward(target.reward)
        for j in np.argsort(-r):
            if r[j] <= 0.0:
                break
            if segment_on_map(robot, pos[j], ends, pos, tol):
                return pos[j].copy(), "node"
        return None, ""

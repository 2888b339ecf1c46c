"""NavigateDNF: map-guided walking, reward spreading to q^d, the Sigma-Pi input and the ring DNF each tick."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from py_trees.common import Status

from nao_bt.bt import blackboard as bbk
from nao_bt.bt.blackboard import Plan
from nao_bt.bt.context import TreeContext
from nao_bt.bt.leaves.base import NaoLeaf
from nao_bt.bt.ports import (
    ESTIMATE_IN,
    FOLLOW_REFLEX_SECONDS,
    MAP_IN,
    OBSERVATION_IN,
    PLAN_OUT,
    ROBOT_MIN_CONFIDENCE_TO_WALK,
    TARGET_IN,
)
from nao_bt.bt.registry import Port, register
from nao_bt.conventions import wrap_angle
from nao_bt.model.sensorimotor_map import PlanResult
from nao_bt.types import STOP, Command


@register(
    "NavigateDNF",
    ports=(
        Port(
            "speed",
            "float",
            1.0,
            description="forward speed while heading roughly right (moveToward x)",
            minimum=0.0,
            maximum=1.0,
        ),
        Port(
            "goal_distance",
            "float",
            30.0,
            description="SUCCESS within this distance of the target; 0: never (follow)",
            minimum=0.0,
            unit="px",
        ),
        Port(
            "turn_in_place",
            "float",
            1.2,
            description="turn on the spot while the heading error O^d - O^p is larger than this either way",
            minimum=0.0,
            maximum=math.pi,
            unit="rad",
        ),
        Port(
            "hold_turn_side",
            "bool",
            True,
            description="an on-the-spot turn keeps the side it began with until the heading is within "
            "turn_in_place of O^d (false: Eq. 26's side on every tick)",
        ),
        ROBOT_MIN_CONFIDENCE_TO_WALK,
        FOLLOW_REFLEX_SECONDS,
        Port(
            "min_orientation_confidence",
            "float",
            0.2,
            description="treat the robot estimate as lost while the orientation confidence is lower",
            minimum=0.0,
            maximum=1.0,
        ),
        Port(
            "adapt_on_loss",
            "bool",
            True,
            description="a loss of the robot estimate while walking, with the person farther than "
            "loss_person_px, lowers the connection walked (one step of Eq. 38 with G = 0)",
        ),
        Port(
            "loss_person_px",
            "float",
            50.0,
            description="no adaptation on a loss while the tracked person is nearer the robot than this",
            minimum=0.0,
            unit="px",
        ),
        Port(
            "lost_backoff",
            "float",
            0.5,
            description="back towards the last place the ceiling camera saw the robot at this speed (odometry)",
            minimum=0.0,
            maximum=1.0,
        ),
        Port(
            "lost_backoff_seconds",
            "float",
            10.0,
            description="longest backing-off per loss of the robot estimate (then stand still)",
            minimum=0.0,
            unit="s",
        ),
        Port(
            "no_route_seconds",
            "float",
            3.0,
            description="FAILURE after q^d has been zero this long (no reward near the robot)",
            minimum=0.0,
            unit="s",
        ),
        MAP_IN,
        TARGET_IN,
        ESTIMATE_IN,
        OBSERVATION_IN,
        PLAN_OUT,
    ),
)
class NavigateDNF(NaoLeaf):
    """Walks to the target with SensorimotorMap.plan: reward and q^d (Eqs. 29-34), Eq. 14, the DNF (Eqs. 21-26).

    Each tick it calls SensorimotorMap.plan (the robot activity s^r over its hypotheses, of width
    PlanningConfig.robot_sigma, the target's reward spread over the weighted graph, q^d, the
    Sigma-Pi input I, one step of the map's DNF and the turn command of Eq. 26). It walks forward at ``speed`` while the field has a bump and the heading error
    is under ``turn_in_place`` (turning on the spot otherwise), and leaves a Plan on the
    blackboard for the reflex (Eq. 37) and the viewer. When it resumes after a pre-emption during
    which the robot turned (the reflex turning away from an obstacle, seen in the odometry), an
    on-the-spot turn goes on the same way for up to ``follow_reflex_seconds`` instead of Eq. 26's
    shorter way back across the obstacle (reflex and plan otherwise turn against each other).
    With ``hold_turn_side`` any on-the-spot turn keeps the side it began with until the heading is
    within ``turn_in_place`` of O^d: with O^d nearly behind the robot, Eq. 26's shorter side flips
    with the noise of O^d and O^p, and the robot turned left and right on the spot for a whole trial.
    When the robot estimate becomes unconfident after it had been good (the ceiling camera lost
    the robot, typically under a table top that its forward sonars do not see; also when only the
    orientation is unconfident, ``min_orientation_confidence``: with the head marker hidden under a
    table edge the tracker's heading filter drifts at several rad/s while the position stays), it walks
    backwards at ``lost_backoff``, steering by odometry so that its back points at the odometry
    pose of the last tick with a confident estimate (then straight back), for at most
    ``lost_backoff_seconds`` (a back-up recovery as in Nav2); otherwise it stands still while the
    estimate is poor. The loss bookkeeping survives a pre-emption by the reflex (the leaf lives as
    long as its tree). A loss while walking, with the tracked person farther than
    ``loss_person_px`` (the approached person also hides the robot from the ceiling camera), lowers
    the connection walked (``adapt_on_loss``: SensorimotorMap.lower_walked).
    RUNNING until the robot is within ``goal_distance`` of the target (SUCCESS); FAILURE without
    a map or a target, or when q^d stays zero (no route). terminate() resets the field, so a
    pre-empted navigation starts from rest when it resumes; it writes no command, because the
    behaviour that pre-empted it has already written its own this tick.

    Attributes:
        no_route_since: simulated time since which q^d has been zero, or None.
        lost_since: simulated time since which the robot estimate has been unconfident, or None.
        was_localized: the robot estimate was confident at some tick of this navigation.
        seen_odometry: odometry (x, y) [m] at the last tick with a confident estimate, or None.
        seen_t: simulated time of that tick, [s], or None.
        backoff_allowed: the current loss began within BACKOFF_WINDOW of seen_t (so it backs off).
        turn_side: +1 / -1: the side an in-place turn takes (the way the robot turned, by odometry,
            while a reflex or another branch had pre-empted the navigation); 0: Eq. 26's side.
        turn_side_until: simulated time until which turn_side applies, [s].
    """

    #: robot-estimate confidence at which the odometry pose is remembered as "seen here".
    SEEN_CONFIDENCE = 0.5
    #: a loss starting later than this after the last "seen here" tick does not back off, [s]
    #: (e.g. the first ticks of a trial after the robot was placed elsewhere).
    BACKOFF_WINDOW = 1.0
    #: odometry turn during a pre-emption from which on the robot keeps turning that way, [rad].
    MIN_REFLEX_TURN = 0.05

    def __init__(self, name: str, ports: dict[str, Any], context: TreeContext) -> None:
        super().__init__(name, ports, context)
        self.no_route_since: float | None = None
        self.lost_since: float | None = None
        self.was_localized = False
        self.seen_odometry: tuple[float, float] | None = None
        self.seen_t: float | None = None
        self.backoff_allowed = False
        self._last_o_p = math.nan
        self._last_plan: tuple[PlanResult, float, np.ndarray, bool] | None = None
        self._cancel_theta: float | None = None
        self._cancel_t = -math.inf
        self.turn_side = 0.0
        self.turn_side_until = -math.inf
        self._map: Any = None

    def initialise(self) -> None:
        """Start from a field at rest."""
        self._map = self.get(bbk.MAP)
        if self._map is not None:
            self._map.dnf.reset()
        self.no_route_since = None
        if self.turn_side_until == math.inf:
            self.turn_side = 0.0  # a side held by hold_turn_side ends with the navigation it began in
        obs = self.get(bbk.OBSERVATION)
        if obs is not None and self._cancel_theta is not None and self.port("follow_reflex_seconds") > 0.0:
            turned = float(wrap_angle(float(obs.odometry.theta) - self._cancel_theta))
            recent = self.now() - self._cancel_t <= self.port("follow_reflex_seconds")
            if abs(turned) >= self.MIN_REFLEX_TURN and recent:
                self.turn_side = 1.0 if turned > 0.0 else -1.0
                self.turn_side_until = self.now() + self.port("follow_reflex_seconds")
        self._cancel_theta = None
        self.event("nav_start")

    def fail(self, reason: str) -> Status:
        self.feedback_message = reason
        self.event("nav_fail", reason=reason)
        return Status.FAILURE

    def update(self) -> Status:
        """One planning and control step."""
        smap = self.get(bbk.MAP)
        target = self.get(bbk.TARGET)
        est = self.get(bbk.ESTIMATE)
        if smap is None or smap.n_neurons == 0:
            return self.fail("no map")
        if target is None:
            return self.fail("no target")
        if target.match.shape[0] != smap.n_neurons:
            return self.fail("the map changed since the target was set")
        self._map = smap
        robot = None if est is None else est.robot
        o_p = math.nan if est is None else float(est.robot_orientation)
        o_conf = 1.0 if est is None else float(getattr(est, "orientation_confidence", 1.0))
        if (
            robot is None
            or len(robot) == 0
            or robot.confidence < self.port("min_confidence")
            or not math.isfinite(o_p)
            or o_conf < self.port("min_orientation_confidence")
        ):
            now = self.now()
            if self.lost_since is None:
                self.lost_since = now
                # back off only from a loss that follows a good tick (not at a trial's start)
                self.backoff_allowed = self.seen_t is not None and now - self.seen_t <= self.BACKOFF_WINDOW
                if self.backoff_allowed:
                    self.adapt_on_loss(smap, est)
            back = self.back_off_command() if self.backoff_allowed else None
            if back is not None and now - self.lost_since < self.port("lost_backoff_seconds"):
                self.act(back)
                self.feedback_message = "robot estimate lost: backing off"
            else:
                self.act(STOP)
                self.feedback_message = "waiting for the robot estimate"
            return Status.RUNNING
        self.lost_since = None
        self.was_localized = True
        self._last_o_p = o_p
        obs = self.get(bbk.OBSERVATION)
        if obs is not None and robot.confidence >= self.SEEN_CONFIDENCE:
            self.seen_odometry = (float(obs.odometry.x), float(obs.odometry.y))
            self.seen_t = self.now()
        goal = self.port("goal_distance")
        if goal > 0.0 and float(np.hypot(*(robot.best() - target.position))) <= goal:
            self.act(STOP)
            self.event("goal_reached", kind=target.kind, label=target.label)
            self.feedback_message = "goal reached"
            return Status.SUCCESS
        result = smap.plan(robot, target.match, o_p)
        now = self.now()
        if not np.any(result.q_d > 0.0):
            if self.no_route_since is None:
                self.no_route_since = now
            if now - self.no_route_since >= self.port("no_route_seconds"):
                return self.fail("no route: no reward next to the robot")
        else:
            self.no_route_since = None
        o_d = result.o_d
        turn = result.turn
        if math.isfinite(o_d) and abs(float(wrap_angle(o_d - o_p))) <= self.port("turn_in_place"):
            forward = self.port("speed")
            self.turn_side = 0.0  # heading roughly right again: the reflex's side no longer matters
        else:
            forward = 0.0
            if self.turn_side != 0.0 and now < self.turn_side_until and math.isfinite(o_d):
                turn = self.turn_side * smap.config.dnf.c_o  # on round the way the reflex turned
            elif self.port("hold_turn_side") and math.isfinite(o_d) and turn != 0.0:
                self.turn_side = 1.0 if turn > 0.0 else -1.0  # keep this side until the heading is right
                self.turn_side_until = math.inf
        cmd = Command(x=forward, y=0.0, theta=turn)
        self.act(cmd)
        self._last_plan = (result, o_p, robot.best().copy(), forward > 0.0)
        self.bb.set(bbk.PLAN, Plan(now, result.s_r, result.r, result.q_d, result.u, o_d, cmd))
        self.feedback_message = "no bump yet" if not math.isfinite(o_d) else f"O^d {math.degrees(o_d):.0f} deg"
        return Status.RUNNING

    def adapt_on_loss(self, smap: Any, est: Any) -> int:
        """Lower the connection the robot was walking when the ceiling camera lost it.

        SensorimotorMap.lower_walked with the last plan's s^r, q^d and O^p (Eq. 37's connection,
        one walking step of Eq. 38 towards G = 0): the robot walked under something its sonars do
        not see. Nothing changes when the last plan did not walk forward, or when the tracked person is
        within ``loss_person_px`` of the robot (the person hides the robot from the camera: no
        difficulty of the way).

        Returns:
            The lowered connection's index, or -1.
        """
        if not self.port("adapt_on_loss") or self._last_plan is None:
            return -1
        plan, o_p, robot_xy, walking = self._last_plan
        if not walking:
            return -1
        person = None if est is None else est.person
        if person is not None and len(person) > 0:
            if float(np.hypot(*(np.asarray(person.best(), dtype=float) - robot_xy))) < self.port("loss_person_px"):
                return -1
        edge = smap.lower_walked(plan.s_r, plan.q_d, o_p)
        if edge >= 0:
            self.event("loss_lowered", edge=edge, c=float(smap.graph.edge_c[edge]))
        return edge

    def back_off_command(self) -> Command | None:
        """Walk backwards towards the last odometry pose with a confident estimate (straight back once
        there: a robot half under a table edge may still be unseen); None when never localized."""
        obs = self.get(bbk.OBSERVATION)
        if not self.was_localized or self.seen_odometry is None or obs is None:
            return None
        odo = obs.odometry
        dx, dy = self.seen_odometry[0] - float(odo.x), self.seen_odometry[1] - float(odo.y)
        if math.hypot(dx, dy) < 0.03:
            return Command(x=-self.port("lost_backoff"), y=0.0, theta=0.0)
        # Angle of the goal from the robot's back, counter-clockwise positive.
        err = float(wrap_angle(math.atan2(dy, dx) - float(odo.theta) - math.pi))
        turn = max(-1.0, min(1.0, err / 0.5)) * 0.5
        return Command(x=-self.port("lost_backoff") * max(0.0, math.cos(err)), y=0.0, theta=turn)

    def terminate(self, new_status: Status) -> None:
        """Reset the field; record a cancellation (INVALID while running: reflex, goal check or timeout)."""
        if self._map is not None:
            self._map.dnf.reset()
        if new_status == Status.INVALID and self.status == Status.RUNNING:
            self.event("nav_cancelled")
            obs = self.get(bbk.OBSERVATION)
            if obs is not None:
                self._cancel_theta, self._cancel_t = float(obs.odometry.theta), self.now()

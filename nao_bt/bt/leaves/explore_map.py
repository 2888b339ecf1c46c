"""Learning the map from the robot's own walking: ObserveRobot grows it, Wander walks towards new floor."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from py_trees.common import Status

from nao_bt.bt import blackboard as bbk
from nao_bt.bt.context import TreeContext
from nao_bt.bt.leaves.base import NaoLeaf
from nao_bt.bt.leaves.learning import MapObserver
from nao_bt.bt.ports import (
    ESTIMATE_IN,
    MAP_IN,
    MAP_INOUT,
    OBSERVATION_IN,
    ROBOT_MIN_CONFIDENCE_TO_LEARN,
    ROBOT_MIN_CONFIDENCE_TO_STEER,
)
from nao_bt.bt.registry import Port, register
from nao_bt.conventions import wrap_angle
from nao_bt.model.exploration import ObstacleMemory, RobotMapLearner, novelty_scores
from nao_bt.types import Command

#: Obstacle points across a sonar's cone are at most this far apart in angle, [deg].
OBSTACLE_ARC_STEP_DEG: float = 20.0
#: Wander turns only on an orientation estimate at least this confident, [1].
ORIENTATION_MIN_CONFIDENCE: float = 0.2


@register(
    "ObserveRobot",
    ports=(
        ROBOT_MIN_CONFIDENCE_TO_LEARN,
        Port("max_seconds", "float", 900.0, description="time budget; done when it runs out", minimum=0.0, unit="s"),
        MAP_INOUT,
        ESTIMATE_IN,
        OBSERVATION_IN,
    ),
)
class ObserveRobot(MapObserver):
    """Feeds the robot's own tracked position to the map (GWR, Eqs. 1-12; actions, Eqs. 15-20) while it walks.

    It does not command the body: run it beside the walking behaviour under a Parallel. One call
    of the model's RobotMapLearner per new ceiling image (observation.ceiling_stamp; the estimate's
    time without a stamp): the robot's best hypothesis when the robot estimate is at least
    ``min_confidence``, else none (the map forgets the robot's last winner). It learns on the map
    on the blackboard (a loaded or a person's map: the combined mode), or starts one from the
    context's map_factory. SUCCESS when the stop rule of MapConfig.robot_learning says the map
    stopped growing (event ``map_learned``, reason "quiet") or ``max_seconds`` passed with at least
    robot_learning.min_neurons neurons (reason "budget"); FAILURE when the budget ran out with fewer.

    Attributes:
        learner: the model's learner and stop rule, made on the first tick with a map.
        start: simulated time learning began, [s].
        last_t: stamp of the last ceiling image looked at, [s].
    """

    def __init__(self, name: str, ports: dict[str, Any], context: TreeContext) -> None:
        super().__init__(name, ports, context)
        self.learner: RobotMapLearner | None = None
        self.start = 0.0

    def initialise(self) -> None:
        """Start the learning clock and a new learner."""
        self.start = self.now()
        self.learner = None
        self.last_t = float("nan")
        self.event("observe_robot_start")

    def update(self) -> Status:
        """Learn from this tick's robot estimate; decide whether the map stopped growing."""
        smap = self._map()
        if smap is None:
            self.feedback_message = "no map and no map_factory in the context"
            return Status.FAILURE
        if self.learner is None:
            self.learner = RobotMapLearner(smap.config.robot_learning)
        learner = self.learner
        est = self.get(bbk.ESTIMATE)
        if self._new_image(est, self.get(bbk.OBSERVATION)):
            robot = est.robot
            seen = len(robot) > 0 and robot.confidence >= self.port("min_confidence")
            learner.step(smap, robot.best() if seen else None, self.last_t)
        n = smap.n_neurons
        self.feedback_message = (f"{n} neurons, {learner.samples} samples, quiet {learner.quiet_s:.0f} s, "
                                 f"{len(learner.cells)} track cells")
        if learner.stopped(n):
            return self._done("quiet", smap)
        if self.now() - self.start >= self.port("max_seconds"):
            if n >= learner.config.min_neurons:
                return self._done("budget", smap)
            self.event("map_failed", neurons=n, samples=learner.samples)
            return Status.FAILURE
        return Status.RUNNING

    def _done(self, reason: str, smap: Any) -> Status:
        lr = self.learner
        assert lr is not None
        self.event("map_learned", reason=reason, source="robot", neurons=smap.n_neurons, edges=smap.n_edges,
                   samples=lr.samples, insertions=lr.insertions, walked_connections=lr.walked, walked_s=round(lr.walked_s, 1),
                   track_cells=len(lr.cells))
        return Status.SUCCESS


@register(
    "Wander",
    ports=(
        Port("speed", "float", 1.0, description="forward speed while facing the chosen heading (moveToward x)",
             minimum=0.0, maximum=1.0),
        Port("headings", "int", 24, description="candidate headings, evenly spaced round the circle", minimum=4),
        Port("lookahead_m", "float", 3.0, description="how far along each heading the floor is rated",
             minimum=0.1, unit="m"),
        Port("width_m", "float", 0.5, description="floor within about this of a neuron counts as known",
             minimum=0.01, unit="m"),
        Port("clearance_m", "float", 0.25, description="a heading is blocked from where it passes this near a "
             "remembered obstacle", minimum=0.0, unit="m"),
        Port("ray_points", "int", 12, description="points rated along each heading, evenly spaced", minimum=1),
        Port("obstacle_m", "float", 0.45, description="remember an obstacle where a sonar reads under this",
             minimum=0.0, unit="m"),
        Port("sonar_yaw_deg", "float", 20.0, description="the sonars look this far left and right of the heading",
             minimum=0.0, maximum=90.0, unit="deg"),
        Port("sonar_cone_deg", "float", 60.0, description="each sonar's opening angle: a reading is taken to be "
             "anywhere across it", minimum=0.0, maximum=180.0, unit="deg"),
        Port("decide_seconds", "float", 8.0, description="choose a heading again after this long",
             minimum=0.1, unit="s"),
        Port("open_weight", "float", 0.2, description="score of free floor besides its novelty (leads out of "
             "pockets where everything is known)", minimum=0.0),
        Port("unwalked_weight", "float", 0.7, description="novelty of floor on a connection the robot has not "
             "walked along yet (no action weights)", minimum=0.0, maximum=1.0),
        Port("body_radius_m", "float", 0.2, description="obstacle points this near the robot's own track are "
             "dropped (its body was there)", minimum=0.0, unit="m"),
        Port("turn_cost", "float", 0.1, description="score lost by a heading straight behind the robot",
             minimum=0.0),
        Port("turn_gain", "float", 2.0, description="turn command per radian of heading error (clipped to 1)",
             minimum=0.0, unit="1/rad"),
        Port("turn_in_place", "float", 0.8, description="turn on the spot while the heading error is larger",
             minimum=0.0, maximum=3.14159, unit="rad"),
        ROBOT_MIN_CONFIDENCE_TO_STEER,
        MAP_IN,
        ESTIMATE_IN,
        OBSERVATION_IN,
    ),
)
class Wander(NaoLeaf):
    """Walks towards floor the map does not know yet; always RUNNING (put the sonar reflex above it).

    A novelty drive from what the robot senses only: its position and heading O^p from the ceiling
    tracker, its sonars and the map it is learning. Where a sonar reads under `obstacle_m`, points
    that far across the sonar's cone (`sonar_cone_deg` wide, its axis `sonar_yaw_deg` either side
    of O^p) are remembered as obstacles; when the reflex pre-empts it, the nearer sonar's reading
    (what made the reflex fire) is remembered too. Obstacle points within `body_radius_m` of the
    robot's own track are dropped: its body was there (model: `exploration.ObstacleMemory`; floor
    positions through TreeContext.calibration, RuntimeError without one). On start, after a
    pre-emption, every `decide_seconds` and whenever a new obstacle point was stored, it rates
    `headings` directions by `exploration.novelty_scores` and takes the best: the unknown floor
    (far from the map's neurons, a Gaussian of width `width_m` weighted by their firing counters)
    at `ray_points` points within `lookahead_m`, up to the first point within `clearance_m` of an
    obstacle, or `unwalked_weight` near the middle of a connection the robot has not walked along yet
    (its action weights unlearned), plus `open_weight` per free point, less `turn_cost` for turning round. It turns
    towards it (`turn_gain` times the error, on the spot beyond `turn_in_place`) and walks at
    `speed` times the cosine of the error. While the robot estimate or its orientation is
    unconfident it walks straight on. Events: `wander_heading` (heading [deg], score) per choice.

    Attributes:
        goal: the chosen heading, image angle, [rad]; nan before the first choice.
        decided_at: simulated time of the last choice, [s].
        memory: the remembered obstacle points and the robot's track (floor offsets in image axes, [m]).
        choices: headings chosen so far.
    """

    def __init__(self, name: str, ports: dict[str, Any], context: TreeContext) -> None:
        super().__init__(name, ports, context)
        self.goal = math.nan
        self.decided_at = -math.inf
        self.memory = ObstacleMemory(self.port("body_radius_m"))
        self.choices = 0

    def initialise(self) -> None:
        """Choose a new heading on the next tick (start, or back after the reflex)."""
        self.goal = math.nan

    def terminate(self, new_status: Status) -> None:
        """Pre-empted by the reflex: remember the obstacle the nearer sonar sees now (it made the reflex fire)."""
        if new_status != Status.INVALID or self.status != Status.RUNNING:
            return
        obs, est = self.get(bbk.OBSERVATION), self.get(bbk.ESTIMATE)
        if obs is None or not self._tracked(est):
            return
        here = self.context.require_calibration(self.name).floor_offset(est.robot.best())
        sonar = np.asarray(obs.sonar_m, dtype=float).reshape(2)
        self._remember(sonar, here, float(est.robot_orientation), nearer_only=True)

    def _tracked(self, est: Any) -> bool:
        """The robot estimate and its orientation are confident enough to steer by."""
        return (est is not None and len(est.robot) > 0 and est.robot.confidence >= self.port("min_confidence")
                and math.isfinite(float(est.robot_orientation))
                and float(est.orientation_confidence) >= ORIENTATION_MIN_CONFIDENCE)

    def _remember(self, sonar_m: np.ndarray, here: np.ndarray, heading: float, nearer_only: bool = False) -> bool:
        """Note where the robot stands and what its sonars see (readings under ``obstacle_m``, or with
        ``nearer_only`` the nearer reading whatever it is), across each sonar's cone; True if a point is new."""
        self.memory.walked(here)
        yaw = math.radians(self.port("sonar_yaw_deg"))
        half = math.radians(self.port("sonar_cone_deg")) / 2.0
        steps = max(1, int(math.ceil(2.0 * half / math.radians(OBSTACLE_ARC_STEP_DEG))))
        offsets = np.linspace(-half, half, steps + 1)
        readings = np.asarray(sonar_m, dtype=float).reshape(2)
        limit = self.port("obstacle_m")
        new = 0
        for k, (d, side) in enumerate(zip(readings, (1.0, -1.0))):
            if not math.isfinite(d) or (k != int(np.argmin(readings)) if nearer_only else d >= limit):
                continue
            new += self.memory.saw(here, heading + side * yaw + offsets, float(d))  # left sonar first: counter-clockwise
        return new > 0

    def _decide(self, smap: Any, here: np.ndarray, heading: float, calibration: Any) -> None:
        k = self.port("headings")
        angles = 2.0 * np.pi * np.arange(k) / k
        unwalked = np.zeros((0, 2))
        if smap is not None and smap.n_neurons:
            g = smap.graph
            neurons = calibration.floor_offset(g.positions())
            counters, h0 = g.counters(), smap.config.gwr.h0
            ends = g.edges()[~smap.walked_connections()]
            if ends.shape[0]:
                unwalked = 0.5 * (neurons[ends[:, 0]] + neurons[ends[:, 1]])
        else:
            neurons, counters, h0 = np.zeros((0, 2)), np.zeros(0), 1.0
        score = novelty_scores(here, angles, heading, neurons, counters, h0, self.memory.obstacles,
                               self.port("lookahead_m"), self.port("ray_points"), self.port("width_m"), self.port("clearance_m"),
                               self.port("turn_cost"), self.port("open_weight"),
                               unwalked, self.port("unwalked_weight"))
        best = int(np.argmax(score))
        self.goal = float(wrap_angle(angles[best]))
        self.decided_at = self.now()
        self.choices += 1
        self.event("wander_heading", heading_deg=round(math.degrees(self.goal), 1), score=round(float(score[best]), 3))

    def update(self) -> Status:
        """Choose a heading when due and steer towards it."""
        obs = self.get(bbk.OBSERVATION)
        est = self.get(bbk.ESTIMATE)
        speed = self.port("speed")
        if obs is None:
            self.feedback_message = "no observation"
            return Status.RUNNING
        if not self._tracked(est):
            self.act(Command(x=speed))
            self.feedback_message = "not tracked: straight on"
            return Status.RUNNING
        calibration = self.context.require_calibration(self.name)
        here = calibration.floor_offset(est.robot.best())
        o_p = float(est.robot_orientation)
        seen_new = self._remember(obs.sonar_m, here, o_p)
        if seen_new or not math.isfinite(self.goal) or self.now() - self.decided_at >= self.port("decide_seconds"):
            self._decide(self.get(bbk.MAP), here, o_p, calibration)
        err = float(wrap_angle(self.goal - o_p))
        turn = max(-1.0, min(1.0, self.port("turn_gain") * err))
        forward = 0.0 if abs(err) > self.port("turn_in_place") else speed * max(0.0, math.cos(err))
        self.act(Command(x=forward, y=0.0, theta=turn))
        self.feedback_message = (f"heading {math.degrees(self.goal):.0f} deg, error {math.degrees(err):.0f} deg, "
                                 f"{self.memory.obstacles.shape[0]} obstacle points")
        return Status.RUNNING

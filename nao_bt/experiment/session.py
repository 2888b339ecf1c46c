"""The run loop: world -> observation -> perception -> tree -> command, one control tick at a time."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import py_trees
from py_trees.common import Status

from nao_bt.bt.blackboard import RunLoopIO
from nao_bt.conventions import image_angle_to_yaw
from nao_bt.experiment.pacing import Pacer
from nao_bt.perception.calibration import CeilingCalibration
from nao_bt.perception.features import FeatureConfig, FeatureExtractor
from nao_bt.perception.tracker import CeilingTracker, TrackerConfig, TrackEstimate
from nao_bt.sim.world import World
from nao_bt.stop import StopFlag
from nao_bt.types import STOP, Command, Observation

#: Columns of trajectory.csv, in order.
TRAJECTORY_COLUMNS: tuple[str, ...] = (
    "t", "phase", "robot_x", "robot_y", "robot_yaw", "est_robot_u", "est_robot_v", "est_robot_x", "est_robot_y",
    "est_robot_yaw", "person_x", "person_y", "est_person_u", "est_person_v", "distractor_x", "distractor_y", "cmd_x", "cmd_y", "cmd_theta",
    "sonar_left", "sonar_right", "touching", "active_leaf",
)


def ceiling_calibration(world: World) -> CeilingCalibration:
    """The ceiling camera's calibration as an installer would measure it once (model, focal, centre, height).

    This is knowledge about the sensor, not about the agents: it lets the tracker move the shirt and the
    head marker, seen at different heights, to the pixel of the floor point below them. The simulated
    camera's own projection is that calibration.
    """
    return world.ceiling.camera_model


@dataclass
class RunLog:
    """What a run recorded: one row per control tick and the tree's events.

    Attributes:
        rows: trajectory rows, each a tuple in TRAJECTORY_COLUMNS order.
        events: event dicts the leaves appended (trial starts and ends, reflex activations, ...).
        last_ceiling: the newest ceiling image, shape (240, 320, 3), or None.
    """

    rows: list[tuple[Any, ...]] = field(default_factory=list)
    events: list[dict[str, Any]] = field(default_factory=list)
    last_ceiling: np.ndarray | None = None

    def column(self, name: str, start: int = 0, stop: int | None = None) -> np.ndarray:
        """One numeric column of the rows [start:stop] as an array."""
        i = TRAJECTORY_COLUMNS.index(name)
        return np.array([r[i] for r in self.rows[start:stop]], dtype=float)


class Session:
    """A world, the robot's perception and a blackboard, ticked together.

    The session is the only place where simulator and robot meet: it hands each Observation to
    the tracker and the feature extractor, posts the results on the blackboard, ticks the tree,
    answers the tree's requests to the experimenter (placing the robot) and sends the command
    to the walk engine. Ground truth is logged beside the estimates, for scoring only.

    Attributes:
        world: the simulated home.
        tracker: the ceiling-camera tracker (sees only ceiling images).
        extractor: head-camera feature extractor.
        io: the run loop's blackboard handle.
        log: everything recorded so far.
        pacer: the wall-clock schedule of the ticks with ``realtime`` (its ``late`` counts missed slots).
        rng: the experimenter's random stream (random start poses).
        phase: label of the phase now running (for the log).
        stop: a stop request checked before every tick (a signal: the tick raises StopRequested), or None.
    """

    def __init__(self, world: World, seed: int, sensorimotor_map: Any = None,
                 viewer: Any = None, realtime: bool = False, features: FeatureConfig | None = None) -> None:
        """Set up perception on a built world.

        Args:
            world: the world (already built).
            seed: the run's seed (tracker and experimenter streams derive from it).
            sensorimotor_map: a map to start from, or None.
            viewer: an object with ``update(session)`` called every tick, or None.
            realtime: pace ticks to the wall clock (one control period each, on a fixed schedule).
            features: feature extractor settings (None: SIFT defaults).
        """
        self.world = world
        seq = np.random.SeedSequence(seed, spawn_key=(100,))
        tracker_seq, exp_seq = seq.spawn(2)
        self.tracker = CeilingTracker(TrackerConfig(calibration=ceiling_calibration(world)),
                                      np.random.default_rng(tracker_seq))
        self.extractor = FeatureExtractor(features or FeatureConfig())
        self.rng = np.random.default_rng(exp_seq)
        self.io = RunLoopIO()
        self.io.reset(sensorimotor_map)
        self.log = RunLog()
        self.viewer = viewer
        self.realtime = realtime
        self.pacer = Pacer(world.config.rates.control_period)
        self.phase = ""
        self.command: Command = STOP
        self.estimate: TrackEstimate | None = None
        self.observation: Observation | None = None
        self.on_request: Callable[[dict[str, Any]], None] | None = None
        self.stop: StopFlag | None = None

    def __repr__(self) -> str:
        return f"Session(t={self.world.t:.1f} s, phase={self.phase!r}, rows={len(self.log.rows)})"

    @property
    def map(self) -> Any:
        """The sensorimotor map on the blackboard."""
        return self.io.map

    def tick(self, tree: py_trees.trees.BehaviourTree | None = None, command: Command | None = None,
             record: bool = True) -> Status | None:
        """One control tick, the only place the world is stepped: world -> tracker -> tree -> log.

        The world steps with the session's command, the tracker sees the observation (every
        tick, with or without a tree); with a tree, the observation and estimate are posted on
        the blackboard, the tree ticks, its request is answered and its command is kept for the
        next tick. With ``record`` the tick's trajectory row is appended to the log. The viewer
        sees every tick; with ``realtime`` the tick then waits for its slot on the wall clock.

        Args:
            tree: the behaviour tree (already set up), or None: the experimenter drives (settling
                after a placement, the oracle) and nothing is posted on the blackboard.
            command: the command to send from this tick on (replaces the session's), or None
                to send the session's command (the tree's command of the last tick).
            record: append this tick's row (phase, ground truth, estimates, command) to the log.

        Returns:
            The root's status after the tick, or None without a tree.

        Raises:
            StopRequested: before stepping, if ``stop`` holds a request (the last tick is complete).
        """
        if self.stop is not None:
            self.stop.check()
        if command is not None:
            self.command = command
        obs = self.world.tick(self.command)
        self.log.events.extend(self.world.faults.drain_events())
        est = self.tracker.update(obs.ceiling_image, obs.t)
        if obs.ceiling_image is not None:
            self.log.last_ceiling = obs.ceiling_image
        status = None
        if tree is not None:
            self.io.begin_tick(obs, est, None)  # leaves extract head features only when they need them
            tree.tick()
            req = self.io.request
            if req is not None:
                self._answer(req)
            self.command = self.io.command.clipped()
            self.log.events.extend(self.io.drain_events())
            status = tree.root.status
        self.observation, self.estimate = obs, est
        if record:
            self._record(obs, est)
        if self.viewer is not None:
            self.viewer.update(self)
        if self.realtime:
            self.pacer.wait()
        return status

    def run(self, tree: py_trees.trees.BehaviourTree, max_time: float,
            on_tick: Callable[["Session"], None] | None = None) -> Status:
        """Tick ``tree`` until its root succeeds or fails, or ``max_time`` simulated seconds pass.

        Args:
            tree: the behaviour tree (set up here).
            max_time: time budget, [s] of simulated time.
            on_tick: called after every tick (progress display).

        Returns:
            The root's final status (RUNNING if the budget ran out).
        """
        tree.setup()
        self.pacer.restart()  # setting the tree up is no late tick
        t_end = self.world.t + max_time
        status = Status.RUNNING
        while self.world.t < t_end - 1e-9:
            status = self.tick(tree)
            if on_tick is not None:
                on_tick(self)
            if status in (Status.SUCCESS, Status.FAILURE):
                break
        if status == Status.RUNNING:
            tree.interrupt()
        self.command = STOP
        return status

    def _answer(self, req: dict[str, Any]) -> None:
        """Carry out a request of the tree to the experimenter (placing the robot)."""
        if self.on_request is not None:
            self.on_request(req)
        elif req.get("kind") == "place_robot":
            self.place_robot(str(req.get("start", "random")))
        self.io.answer_request()

    def place_robot(self, start: str = "random") -> tuple[float, float, float]:
        """Put the robot at a named start of the world or at a random free pose (the experimenter's hand).

        Args:
            start: a start name from the world file's trials, or "random".

        Returns:
            The pose (x, y, yaw), [m, m, rad].
        """
        starts = getattr(self.world.config, "starts", {}) or {}
        if start in starts:
            x, y, yaw = starts[start]
        else:
            grid = self.world.occupancy("robot")
            x, y = grid.random_free_point(self.rng)
            yaw = float(self.rng.uniform(-math.pi, math.pi))
        self.world.teleport_robot(float(x), float(y), float(yaw))
        self.command = STOP
        return float(x), float(y), float(yaw)

    def _record(self, obs: Observation, est: TrackEstimate) -> None:
        """Append the tick's trajectory row (TRAJECTORY_COLUMNS) with the session's phase and command."""
        gt = self.world.ground_truth()
        rb, pb = est.robot.best(), est.person.best()
        ru, rv = (math.nan, math.nan) if rb is None else (float(rb[0]), float(rb[1]))
        pu, pv = (math.nan, math.nan) if pb is None else (float(pb[0]), float(pb[1]))
        if rb is None:
            rx, ry = math.nan, math.nan
        else:
            rx, ry = (float(v) for v in self.world.ceiling.pixel_to_floor(np.array([[ru, rv]]))[0])
        ryaw = float(image_angle_to_yaw(est.robot_orientation)) if math.isfinite(est.robot_orientation) else math.nan
        c = self.command
        self.log.rows.append((
            round(obs.t, 4), self.phase, gt.robot_x, gt.robot_y, gt.robot_yaw, ru, rv, rx, ry, ryaw,
            gt.person_x, gt.person_y, pu, pv, gt.distractor_x, gt.distractor_y, c.x, c.y, c.theta,
            float(obs.sonar_m[0]), float(obs.sonar_m[1]), int(self.world.robot_touching()), self.io.active_leaf,
        ))

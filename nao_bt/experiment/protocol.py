"""The paper's experiments in order: learn the map, explore, go to the person, find objects, the narrow path, follow."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from py_trees.common import Status

from nao_bt.bt.blackboard import Query
from nao_bt.bt.context import TreeContext
from nao_bt.bt.xml_loader import load_tree
from nao_bt.experiment.config import ProtocolConfig
from nao_bt.experiment.experimenter import drive_oracle, leading_config, open_spot, random_start, settle, waiting_person
from nao_bt.experiment.metrics import TrialResult
from nao_bt.experiment.session import Session
from nao_bt.experiment.trial_scoring import (
    GOAL_SUCCESS_M,
    OBJECT_NODE_RADIUS_PX,
    PERSON_SUCCESS_M,
    fetch_stages,
    follow_figures,
    map_coverage,
    score_walk,
    walked_path,
)
from nao_bt.model.config import MapConfig
from nao_bt.model.sensorimotor_map import SensorimotorMap
from nao_bt.paths import TREES_DIR
from nao_bt.types import STOP

#: go_to_person: the person stands at least this far from furniture and walls (open floor), [m]. In a
#: corner the robot's sonar reflex (0.42 m to anything) keeps it out of PERSON_SUCCESS_M.
PERSON_MIN_CLEARANCE_M: float = 0.5
#: go_to_person: the robot starts at least this far from furniture and walls, [m] (its reflex, at a mean
#: sonar reading of 0.42 m, does not fire at the start; in a niche it can turn between reflex and plan).
START_MIN_CLEARANCE_M: float = 0.45
#: find_object: longest walk towards the target node, [s] simulated (success is the target node, not the walk).
OBJECT_APPROACH_TIME_S: float = 60.0
#: Tasks run by a Protocol method of the same name that the default protocol leaves out.
EXTRA_PHASES: tuple[str, ...] = ("fetch_object",)
#: Phases of the default protocol, in order.
PHASES: tuple[str, ...] = ("learn_map", "explore", "go_to_person", "find_object", "narrow_path", "follow_person")


@dataclass
class ProtocolResult:
    """What the protocol measured.

    Attributes:
        map: map-learning figures (neurons, edges, coverage, time).
        trials: every scored navigation trial.
        follow: follow_person figures (mean and max distance).
        extra: anything else per phase (object target-node errors, oracle times).
        interrupted: True if Ctrl-C stopped the run.
    """

    map: dict[str, Any] = field(default_factory=dict)
    trials: list[TrialResult] = field(default_factory=list)
    follow: dict[str, Any] = field(default_factory=dict)
    extra: dict[str, Any] = field(default_factory=dict)
    interrupted: bool = False


def tree_path(task: str) -> Path:
    """The tree file of a task name (trees/<task>.xml) or the path itself if it is a file."""
    p = Path(task)
    if p.suffix == ".xml":
        return p
    return TREES_DIR / f"{task}.xml"


class Protocol:
    """Runs the paper's experiments on a Session and scores them against ground truth.

    The experimenter's actions (placing the robot at a start, asking the person to stand or walk,
    showing a picture) are done here; everything the robot decides comes from the trees.

    Attributes:
        session: the run loop.
        config: durations and counts.
        result: what was measured so far.
        on_tick: progress callback, called after every tick.
        map_config: the configuration a map learned in this run is made with (MapConfig() by default).
    """

    def __init__(self, session: Session, config: ProtocolConfig | None = None,
                 on_tick: Callable[[Session], None] | None = None, map_config: MapConfig | None = None) -> None:
        self.session = session
        self.config = config or ProtocolConfig()
        self.map_config = map_config or MapConfig()
        self.result = ProtocolResult()
        self.on_tick = on_tick
        self.context = TreeContext(
            extractor=session.extractor,
            map_factory=lambda: SensorimotorMap(self.map_config),
            control_period=session.world.config.rates.control_period,
            clock=lambda: session.world.t,
            calibration=session.tracker.config.calibration,
        )
        self.trajectories: dict[str, np.ndarray] = {}
        self.goals: dict[str, np.ndarray] = {}

    # ------------------------------------------------------------------ helpers
    def _tree(self, task: str, main: str | None = None) -> Any:
        return load_tree(tree_path(task), self.context, main_tree=main)

    def _run(self, task: str, max_time: float, phase: str, main: str | None = None) -> Status:
        self.session.phase = phase
        return self.session.run(self._tree(task, main), max_time, self.on_tick)

    def _random_start(self, goal_xy: np.ndarray) -> None:
        random_start(self.session, goal_xy, self.config.min_start_distance)

    def _settle(self, seconds: float = 1.0) -> None:
        """Let the tracker see the robot after it was placed (stand still)."""
        settle(self.session, seconds)

    def _score(self, task: str, start_row: int, goal_xy: np.ndarray, success_m: float,
               duration: float, success: bool | None = None) -> TrialResult:
        world = self.session.world
        walked = walked_path(self.session.log, start_row)
        res = score_walk(self.session, task, walked, start_row, goal_xy, success_m, duration, success)
        self.result.trials.append(res)
        pix = world.ceiling.floor_to_pixel(walked) if len(walked) else np.zeros((0, 2))
        name = f"{task} #{sum(1 for t in self.result.trials if t.task == task)}"
        self.trajectories[name] = pix
        self.goals[name] = world.ceiling.floor_to_pixel(np.asarray(goal_xy, float).reshape(1, 2))[0]
        return res

    # ------------------------------------------------------------------ phases
    def learn_map(self) -> None:
        """Watch the person walk until the map stops growing (or the time budget ends)."""
        world = self.session.world
        world.set_person_walking(True)
        t0 = world.t
        status = self._run("learn_map", self.config.learn_time, "learn_map")
        smap = self.session.map
        self.result.map = {
            "neurons": 0 if smap is None else int(smap.n_neurons),
            "edges": 0 if smap is None else int(smap.n_edges),
            "watch_time_s": round(world.t - t0, 2),
            "stopped_growing": status == Status.SUCCESS,
            "coverage": self.coverage(),
        }

    def coverage(self) -> float:
        """Fraction of the person's free floor within 2 sigma of a neuron (pixel space), [1]."""
        return map_coverage(self.session.world, self.session.map)

    def explore(self) -> None:
        """Walk to the parts of the map with no appearance yet, learning what they look like."""
        world = self.session.world
        t0, n_ev = world.t, len(self.session.log.events)
        status = self._run("explore", self.config.explore_time, "explore")
        smap = self.session.map
        n = 0 if smap is None else int(np.count_nonzero(smap.appearance.neurons_with_appearance(smap.n_neurons)))
        events = self.session.log.events[n_ev:]
        self.result.extra["explore"] = {
            "neurons_with_appearance": n, "neurons": 0 if smap is None else int(smap.n_neurons),
            "sets": 0 if smap is None else int(smap.appearance.n_sets), "time_s": round(world.t - t0, 1),
            "look_arounds": sum(1 for e in events if e.get("event") == "looked_around"),
            "finished": status != Status.RUNNING,
        }

    def _open_spot(self, min_clearance: float, away_from: np.ndarray | None = None) -> np.ndarray:
        """A random free spot at least min_clearance [m] from furniture and walls (and, with away_from,
        at least min_start_distance from that point and connected to it); any free spot after 200 draws."""
        return open_spot(self.session, min_clearance, self.config.min_start_distance, away_from)

    def go_to_person(self) -> None:
        """Navigate to the standing person from random starts.

        The person stands at a random spot of open floor (PERSON_MIN_CLEARANCE_M from furniture and
        walls); the robot starts at a random spot START_MIN_CLEARANCE_M from them (its sonar reflex
        does not fire at the start) at least min_start_distance from the person, facing a random
        direction. A trial succeeds when the tree ends it
        (GoalReached or TargetInSonarRange) with the robot within PERSON_SUCCESS_M of the person;
        a timed-out trial fails wherever it ends (Habitat's success needs the stop).
        """
        world = self.session.world
        for _ in range(self.config.person_trials):
            px, py = self._open_spot(PERSON_MIN_CLEARANCE_M)
            world.set_person_walking(False, at=(float(px), float(py)))
            sx, sy = self._open_spot(START_MIN_CLEARANCE_M, away_from=np.array([px, py]))
            world.teleport_robot(float(sx), float(sy), float(self.session.rng.uniform(-math.pi, math.pi)))
            self.session.command = STOP
            self._settle()
            row, t0 = len(self.session.log.rows), world.t
            status = self._run("go_to_person", self.config.trial_time, "go_to_person", main="GoToPerson")
            gt = world.ground_truth()
            self._score("go_to_person", row, np.array([gt.person_x, gt.person_y]), PERSON_SUCCESS_M,
                        world.t - t0, success=None if status == Status.SUCCESS else False)
        world.set_person_walking(True)

    def find_object(self) -> None:
        """Show a photo of each object from a new viewpoint; the robot finds and approaches it (Figure 6B).

        Per trial: a photo (World.render_object_photo, 0.5-1.0 m away, -40..40 deg off the object's
        front), the robot placed at a random start at least min_start_distance from the object, the
        target cleared, then trees/find_object.xml's FindObject (SetTargetObject, Approach) for at
        most OBJECT_APPROACH_TIME_S. Success is the paper's: the target node (Eqs. 28-30) lies
        within OBJECT_NODE_RADIUS_PX of the object's floor point in the ceiling image; the walk
        itself does not count (``reached`` records whether the robot got to the target node).
        """
        world, session = self.session.world, self.session
        per: dict[str, list[float]] = {}
        details: list[dict[str, Any]] = []
        for name in world.object_names:
            for _ in range(self.config.object_trials):
                photo = world.render_object_photo(name, distance=float(session.rng.uniform(0.5, 1.0)),
                                                  angle_deg=float(session.rng.uniform(-40.0, 40.0)))
                feats = session.extractor.extract(photo)
                session.io.set_queries([Query(name, feats)])
                goal = np.array(world.object_position(name)[:2])
                self._random_start(goal)
                self._settle()
                row, t0, n_ev = len(session.log.rows), world.t, len(session.log.events)
                session.io.clear_target()  # a failed search must not leave the last target
                session.io.set_query(Query(name, feats))
                status = self._run("find_object", min(self.config.trial_time, OBJECT_APPROACH_TIME_S),
                                   "find_object", main="FindObject")
                target = session.io.target
                if target is not None and target.kind != "object":
                    target = None
                obj_px = world.ceiling.floor_to_pixel(goal.reshape(1, 2))[0]
                err = math.inf if target is None else float(np.linalg.norm(np.asarray(target.position) - obj_px))
                per.setdefault(name, []).append(err)
                found = [e for e in session.log.events[n_ev:] if e.get("event") == "object_match"]
                details.append({"object": name, "error_px": round(err, 1), "keypoints": len(feats),
                                "score": found[-1]["score"] if found else 0.0, "reached": status == Status.SUCCESS,
                                "time_s": round(world.t - t0, 1)})
                self._score(f"find_object:{name}", row, goal, GOAL_SUCCESS_M + 0.3, world.t - t0,
                            success=err <= OBJECT_NODE_RADIUS_PX)
        self.result.extra["object_node_error_px"] = {k: [round(e, 1) for e in v] for k, v in per.items()}
        self.result.extra["find_object"] = {
            "success_rate": {k: sum(e <= OBJECT_NODE_RADIUS_PX for e in v) / len(v) for k, v in per.items()},
            "trials": details,
        }

    def fetch_object(self) -> None:
        """Fetch each graspable object and bring it to the standing person (the paper's demonstration video).

        A map without appearance is explored first (explore). Per object (object_trials each,
        world-file order; a fetched object stays where it was put down): a photo as in
        find_object, the person standing at a random spot of open floor, the robot at a random
        start at least min_start_distance from the object, then trees/fetch_object.xml's
        FetchObject for at most fetch_time. Every stage is scored from the events and ground
        truth: ``found`` (target node within OBJECT_NODE_RADIUS_PX of the object),
        ``node_reached`` (the tree's NearObject succeeded: the walk ended within 40 px of the
        target node, or with the object seen within 2.5 m), ``seen`` (the head camera confirmed
        the query), ``close`` (the approach closed in), ``grasped`` (the hand holds the object),
        ``at_person`` (the go-to-person trial succeeded) and ``delivered`` (put down with the
        robot within PERSON_SUCCESS_M of the person); ``reach_m`` is the robot's distance to the
        object when the first grasp began, and the counts of approach points, grasps, refused
        grasps, blocked approaches and missed places
        come with each trial (fetch_stages).
        """
        world, session = self.session.world, self.session
        if session.map is not None and session.map.appearance.n_sets == 0:
            self.explore()  # a map from watching the person only: learn what the room looks like first
        names = [o.name for o in world.config.objects if o.graspable]
        details: list[dict[str, Any]] = []
        for name in names:
            for _ in range(self.config.object_trials):
                photo = world.render_object_photo(name, distance=float(session.rng.uniform(0.5, 1.0)),
                                                  angle_deg=float(session.rng.uniform(-40.0, 40.0)))
                query = Query(name, session.extractor.extract(photo))
                px, py = self._open_spot(PERSON_MIN_CLEARANCE_M)
                world.set_person_walking(False, at=(float(px), float(py)))
                goal = np.array(world.object_position(name)[:2])
                self._random_start(goal)
                self._settle()
                row, t0, n_ev = len(session.log.rows), world.t, len(session.log.events)
                session.io.clear_target()
                session.io.set_query(query)
                self._run("fetch_object", self.config.fetch_time, "fetch_object", main="FetchObject")
                details.append(fetch_stages(session, name, goal, row, n_ev, world.t - t0))
        world.set_person_walking(True)
        stages = ("found", "node_reached", "seen", "close", "grasped", "at_person", "delivered")
        self.result.extra["fetch_object"] = {
            "stage_success": {k: round(float(np.mean([d[k] for d in details])), 3) if details else math.nan
                              for k in stages},
            "trials": details,
        }

    def narrow_path(self) -> None:
        """Repeat the trial whose learned route runs through the 25 cm gap until the map has adapted."""
        world, session = self.session.world, self.session
        trial = world.config.narrow_path
        if trial is None:
            self.result.extra["narrow_path"] = "the world defines no narrow_path trial"
            return
        goal = np.array(trial.person, float)
        world.set_person_walking(False, at=(float(goal[0]), float(goal[1])))
        times: list[float] = []
        lowered: list[dict[str, float]] = []  # after each trial: connections "i-j" with c < 0.95
        for _ in range(self.config.narrow_trials):
            world.teleport_robot(*trial.start)
            session.command = STOP
            self._settle()
            row, t0 = len(session.log.rows), world.t
            self._run("go_to_person", self.config.trial_time, "narrow_path", main="GoToPerson")
            res = self._score("narrow_path", row, goal, PERSON_SUCCESS_M, world.t - t0)
            times.append(res.time_to_goal if res.success else math.nan)
            if session.map is not None:
                c, e = session.map.graph.weights(), session.map.graph.edges()
                lowered.append({f"{e[k, 0]}-{e[k, 1]}": round(float(c[k]), 3) for k in np.flatnonzero(c < 0.95)})
        world.teleport_robot(*trial.start)
        self._settle()
        row, t0 = len(session.log.rows), world.t
        oracle_time = self.oracle(goal, self.config.trial_time, PERSON_SUCCESS_M)
        self._score("narrow_path_oracle", row, goal, PERSON_SUCCESS_M, world.t - t0)
        self.result.extra["narrow_path"] = {"trial_times_s": times, "oracle_time_s": oracle_time,
                                            "lowered_weights": lowered}
        world.set_person_walking(True)

    def oracle(self, goal: np.ndarray, max_time: float, success_m: float = GOAL_SUCCESS_M) -> float:
        """Drive along the robot-feasible shortest path with ground truth (the paper's 'manual control').

        Args:
            goal: goal position, shape (2,), [m].
            max_time: time budget, [s] simulated.
            success_m: stop within this distance of the goal, [m].

        Returns:
            Time to reach the goal, [s] (nan if not reached within max_time).
        """
        return drive_oracle(self.session, goal, max_time, success_m)

    def follow_person(self) -> None:
        """Follow the walking person for follow_time, re-planning every tick; report the distances.

        With ``follow_lead`` the person leads: it walks random legs at follow_speed_min..max and
        stops often (the walker's own parameters, swapped for the phase through Person.config and
        World.set_person_walking, restored afterwards), and with follow_wait_m > 0 it waits while
        the robot is more than follow_wait_m behind until it is within follow_resume_m (a leading
        person looks back); otherwise it walks as while the map is learned. Reported: the figures
        of follow_figures (ground truth, torso to person centre, every tick: mean and max
        distance, the standing-still baseline, i.e. the mean distance from the robot's start point
        to the same walk of the person, which does not depend on the robot unless the person
        waits; the share of ticks within 0.5 m; the stops and their distance; the speeds).
        """
        world, session = self.session.world, self.session
        person = world.person
        saved = None
        if self.config.follow_lead and person is not None and person.config.trajectory_csv is None:
            saved = person.config
            person.config = leading_config(saved, self.config)
            world.set_person_walking(False)  # the next legs start from where the person stands, at the new pace
        world.set_person_walking(True)
        row = len(session.log.rows)
        waits = [0]
        on_tick = self.on_tick
        if saved is not None and self.config.follow_wait_m > 0:
            on_tick = waiting_person(world, self.config, waits, self.on_tick)
        try:
            session.phase = "follow_person"
            session.run(self._tree("follow_person"), self.config.follow_time, on_tick)
        finally:
            if saved is not None:
                person.config = saved
                world.set_person_walking(False)
                world.set_person_walking(True)
        self.result.follow = follow_figures(session.log, row, world.config.rates.control_period)
        self.result.follow["person_leads"] = saved is not None
        self.result.follow["person_waits"] = waits[0]

    def run_task(self, task: str, query_image: np.ndarray | None = None, max_time: float | None = None,
                 query_label: str = "query") -> ProtocolResult:
        """Run one task: a protocol phase by name, or any tree file (learning a map first if needed).

        Args:
            task: a phase name or a tree file path.
            query_image: the picture for find_object/fetch_object (RGB image), or None.
            max_time: time budget, [s] simulated (None: the phase's default).
            query_label: the query's name; PickUp asks the hand for the object of this name
                (e.g. the query image's file stem, "book" for book.png).
        """
        session = self.session
        try:
            if task == "learn_map":
                if max_time is not None:
                    self.config = dataclasses.replace(self.config, learn_time=max_time)
                self.learn_map()
                return self.result
            if session.map is None:
                self.learn_map()
            if query_image is not None:
                session.io.set_query(Query(query_label, session.extractor.extract(query_image)))
                if Path(task).stem in ("find_object", "fetch_object") and session.map.appearance.n_sets == 0:
                    self.explore()  # a map learned only by watching has no appearance to match the query with
            if task in PHASES + EXTRA_PHASES and query_image is None:
                getattr(self, task)()
                return self.result
            row, t0 = len(session.log.rows), session.world.t
            main = "FindObject" if task == "find_object" else None
            status = self._run(task, max_time or self.config.trial_time, Path(task).stem, main=main)
            self.result.extra[Path(task).stem] = {"status": status.name, "time_s": round(session.world.t - t0, 3),
                                                  "ticks": len(session.log.rows) - row}
        except KeyboardInterrupt:
            self.result.interrupted = True
        return self.result

    def run(self, phases: tuple[str, ...] = PHASES) -> ProtocolResult:
        """Run the phases in order; Ctrl-C ends the run and keeps what was measured."""
        try:
            for phase in phases:
                if phase != "learn_map" and self.session.map is None:
                    self.learn_map()
                getattr(self, phase)()
        except KeyboardInterrupt:
            self.result.interrupted = True
        return self.result

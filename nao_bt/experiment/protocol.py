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
from nao_bt.conventions import MOVE_TOWARD_FULL_SPEED, MOVE_TOWARD_FULL_TURN_RATE
from nao_bt.errors import ConfigError
from nao_bt.experiment.adaptation import run_narrow_path
from nao_bt.experiment.config import ProtocolConfig
from nao_bt.experiment.experimenter import (
    WALK_ENGINE_LIMITS,
    DriveLimits,
    drive_oracle,
    leading_config,
    open_spot,
    random_start,
    robot_limits,
    settle,
    waiting_person,
)
from nao_bt.experiment.metrics import TrialResult
from nao_bt.experiment.object_finding import run_object_finding
from nao_bt.experiment.session import Session
from nao_bt.experiment.trial_scoring import (
    GOAL_SUCCESS_M,
    PERSON_SUCCESS_M,
    coverage_recorder,
    coverage_sample,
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
#: go_to_person: (person, start) clearances from furniture and walls tried in turn, [m]: the rules above,
#: then smaller ones for rooms where no two spots with those clearances lie min_start_distance apart.
SPOT_CLEARANCES: tuple[tuple[float, float], ...] = ((PERSON_MIN_CLEARANCE_M, START_MIN_CLEARANCE_M), (0.4, 0.35),
                                                    (0.3, 0.25), (0.0, 0.0))
#: go_to_person: person spots drawn at each step of SPOT_CLEARANCES before the next step is tried, [1].
PAIR_DRAWS: int = 50
#: Tasks run by a Protocol method of the same name that the default protocol leaves out.
EXTRA_PHASES: tuple[str, ...] = ("fetch_object", "explore_map")
#: Phases that make (or refine) the map themselves: no map is learned from the person before them.
MAP_PHASES: tuple[str, ...] = ("learn_map", "explore_map")
#: The ProtocolConfig field that run_task's max_time (nao_bt.run --time) sets for a phase run alone.
PHASE_TIME_FIELD: dict[str, str] = {"learn_map": "learn_time", "explore_map": "explore_map_time",
                                    "explore": "explore_time", "go_to_person": "trial_time",
                                    "find_object": "trial_time", "narrow_path": "trial_time",
                                    "fetch_object": "fetch_time", "follow_person": "follow_time",
                                    "follow_person_steer": "follow_time"}
#: Phases of the default protocol, in order.
PHASES: tuple[str, ...] = ("learn_map", "explore", "go_to_person", "find_object", "narrow_path", "follow_person",
                           "follow_person_steer")


@dataclass
class ProtocolResult:
    """What the protocol measured.

    Attributes:
        map: map-learning figures (neurons, edges, coverage, time).
        trials: every scored navigation trial.
        follow: follow_person figures (the paper's DNF-only following, trees/follow_person.xml).
        follow_steer: follow_person_steer figures (our following with SteerToPerson,
            trees/follow_person_steer.xml).
        extra: anything else per phase (object target-node errors, oracle times).
        interrupted: True if Ctrl-C stopped the run.
    """

    map: dict[str, Any] = field(default_factory=dict)
    trials: list[TrialResult] = field(default_factory=list)
    follow: dict[str, Any] = field(default_factory=dict)
    follow_steer: dict[str, Any] = field(default_factory=dict)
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

    def _run(self, task: str, max_time: float, phase: str, main: str | None = None,
             on_tick: Callable[[Session], None] | None = None) -> Status:
        self.session.phase = phase
        return self.session.run(self._tree(task, main), max_time, on_tick or self.on_tick)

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
        samples: list[dict[str, Any]] = []
        on_tick = coverage_recorder(self.session, self.config.coverage_every, samples, self.on_tick)
        status = self._run("learn_map", self.config.learn_time, "learn_map", on_tick=on_tick)
        smap = self.session.map
        samples.append(coverage_sample(world, smap, world.t - t0))
        self.result.map = {
            "neurons": 0 if smap is None else int(smap.n_neurons),
            "edges": 0 if smap is None else int(smap.n_edges),
            "watch_time_s": round(world.t - t0, 2),
            "stopped_growing": status == Status.SUCCESS,
            "stop_rule": None if smap is None else smap.config.person_learning.stop_rule,
            "coverage": self.coverage(),
            "learned_from": "person",
            "coverage_over_time": samples,
        }

    def explore_map(self) -> None:
        """Let the robot learn the map from its own walking, the person standing still (trees/explore_map.xml).

        The person stands where it is for the whole phase (a person who never walks); the robot
        starts where it stands. A map already on the blackboard (loaded with --map, or learned from
        the person earlier in the run) is refined: the combined mode. The map's coverage is recorded
        every coverage_every seconds. Results go to extra["explore_map"] (learned_from: "robot",
        "person, then robot" or "the given map, then robot", the stop reason, the coverage over time, what the map was at the
        start) and, when no map was learned from the person in this run, to ``map`` as well.
        """
        world, session = self.session.world, self.session
        world.set_person_walking(False)
        start = coverage_sample(world, session.map, 0.0)
        refined = session.map is not None and session.map.n_neurons > 0
        t0, n_ev = world.t, len(session.log.events)
        samples: list[dict[str, Any]] = []
        on_tick = coverage_recorder(session, self.config.coverage_every, samples, self.on_tick)
        try:
            status = self._run("explore_map", self.config.explore_map_time, "explore_map", on_tick=on_tick)
        finally:
            world.set_person_walking(True)
        smap = session.map
        samples.append(coverage_sample(world, smap, world.t - t0))
        done = [e for e in session.log.events[n_ev:] if e.get("event") in ("map_learned", "map_failed")]
        figures = {
            "neurons": 0 if smap is None else int(smap.n_neurons),
            "edges": 0 if smap is None else int(smap.n_edges),
            "watch_time_s": round(world.t - t0, 2),
            "stopped_growing": bool(done and done[-1].get("reason") == "quiet"),
            "coverage": self.coverage(),
            "learned_from": ("robot" if not refined else "person, then robot"
                             if self.result.map.get("learned_from") == "person" else "the given map, then robot"),
        }
        self.result.extra["explore_map"] = {
            **figures, "status": status.name, "robot_coverage": map_coverage(world, smap, "robot"),
            "stop": done[-1] if done else None, "start": start, "coverage_over_time": samples,
        }
        if not self.result.map:
            self.result.map = {**figures, "coverage_over_time": samples}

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
            "done_rule": None if smap is None else smap.config.view_exploration.done_rule,
            "done": next((e for e in reversed(events) if e.get("event") == "explore_done"), None),
        }

    def _person_and_start(self) -> tuple[np.ndarray, np.ndarray]:
        """A person spot and a robot start at least min_start_distance from the person, connected to it.

        The first step of SPOT_CLEARANCES that allows such a pair is used: the person first
        PERSON_MIN_CLEARANCE_M from furniture and walls and the start START_MIN_CLEARANCE_M from them,
        then, in a room too cluttered for that, smaller clearances (the robot's grid keeps its own);
        at each step the person is drawn again (PAIR_DRAWS times) until a start exists. The step used
        is logged as a ``trial_spots`` event.

        Raises:
            ConfigError: no pair exists even on the plain grid (the world has no two connected spots
                min_start_distance apart).
        """
        s = self.session
        for level, (person_clearance, start_clearance) in enumerate(SPOT_CLEARANCES):
            for _ in range(PAIR_DRAWS):
                person = open_spot(s, person_clearance, self.config.min_start_distance)
                if person is None:
                    break
                start = open_spot(s, start_clearance, self.config.min_start_distance, away_from=person)
                if start is not None:
                    s.log.events.append({"t": s.world.t, "leaf": "experimenter", "event": "trial_spots",
                                         "level": level, "person_clearance_m": person_clearance,
                                         "start_clearance_m": start_clearance})
                    return person, start
        raise ConfigError(f"{s.world.config.path}: no two connected free spots {self.config.min_start_distance} m "
                          f"apart for a go_to_person trial (person and start drawn {PAIR_DRAWS} times at each "
                          f"of the clearances {SPOT_CLEARANCES} m)")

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
            (px, py), (sx, sy) = self._person_and_start()
            world.set_person_walking(False, at=(float(px), float(py)))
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
        """Show a photo of each object, in experiments that move the objects (Section 6.3, Figure 6B).

        object_experiments experiments, each placing every object at one of its candidate placements
        and exploring afresh (the first keeps the world file's placements and the explore phase's
        views), then object_trials photos per object; success is the target node within 30 px and
        within 0.5 m of the object (nao_bt.experiment.object_finding.run_object_finding).
        """
        run_object_finding(self)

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
        ``at_person`` (the go-to-person trial succeeded) and ``delivered`` (put down, the
        object within PERSON_SUCCESS_M of the person); ``reach_m`` is the robot's distance to the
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
                spot = open_spot(session, PERSON_MIN_CLEARANCE_M, self.config.min_start_distance)
                px, py = spot if spot is not None else world.occupancy("robot").random_free_point(session.rng)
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
        """Every narrow-path test of the world, then its late obstacle and the recovery (Section 6.4, Figure 8).

        Per test: normal navigation, first and second adaptation, and manual control
        (nao_bt.experiment.adaptation.run_narrow_path).
        """
        run_narrow_path(self)

    def _oracle_trial(self, start: tuple[float, float, float], goal: np.ndarray, task: str,
                      limits: DriveLimits, phase: str) -> float:
        """Place the robot at ``start``, drive the oracle to within PERSON_SUCCESS_M of ``goal``, score it as ``task``.

        Args:
            start: the robot's start pose (x, y, yaw), [m, m, rad].
            goal: the goal, shape (2,), [m].
            task: the scored trial's task name.
            limits: the oracle's largest commands.
            phase: the phase label of its logged ticks.

        Returns:
            The oracle's time, [s] (nan if it did not arrive within trial_time).
        """
        world = self.session.world
        world.teleport_robot(*start)
        self._settle()
        row, t0 = len(self.session.log.rows), world.t
        took = self.oracle(goal, self.config.trial_time, PERSON_SUCCESS_M, limits, phase=phase)
        self._score(task, row, goal, PERSON_SUCCESS_M, world.t - t0)
        return took

    def oracle(self, goal: np.ndarray, max_time: float, success_m: float = GOAL_SUCCESS_M,
               limits: DriveLimits = WALK_ENGINE_LIMITS, phase: str = "oracle") -> float:
        """Drive along the robot-feasible shortest path with ground truth (the paper's 'manual control').

        Args:
            goal: goal position, shape (2,), [m].
            max_time: time budget, [s] simulated.
            success_m: stop within this distance of the goal, [m].
            limits: the largest commands (WALK_ENGINE_LIMITS, or robot_limits: the robot's own).
            phase: the phase label of the logged ticks.

        Returns:
            Time to reach the goal, [s] (nan if not reached within max_time).
        """
        return drive_oracle(self.session, goal, max_time, success_m, limits, phase)

    def follow_person(self) -> None:
        """The paper's following (trees/follow_person.xml, NavigateDNF re-planned every tick); see _follow."""
        self.result.follow = self._follow("follow_person")

    def follow_person_steer(self) -> None:
        """Our following with SteerToPerson (trees/follow_person_steer.xml); see _follow."""
        self.result.follow_steer = self._follow("follow_person_steer")

    def _follow(self, task: str) -> dict[str, Any]:
        """Follow the walking person for follow_time with a follow tree; return the distances.

        With ``follow_lead`` the person leads: it walks random legs at follow_speed_min..max and
        stops often (the walker's own parameters, swapped for the phase through Person.config and
        World.set_person_walking, restored afterwards), and with follow_wait_m > 0 it waits while
        the robot is more than follow_wait_m behind until it is within follow_resume_m (a leading
        person looks back); otherwise it walks as while the map is learned. Reported: the figures
        of follow_figures (ground truth, torso to person centre, every tick: mean and max
        distance, the standing-still baseline, i.e. the mean distance from the robot's start point
        to the same walk of the person, which does not depend on the robot unless the person
        waits; the share of ticks within 0.5 m; the stops and their distance; the speeds).

        Args:
            task: the follow tree's task name (trees/<task>.xml).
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
            session.phase = task
            session.run(self._tree(task), self.config.follow_time, on_tick)
        finally:
            if saved is not None:
                person.config = saved
                world.set_person_walking(False)
                world.set_person_walking(True)
        figures = follow_figures(session.log, row, world.config.rates.control_period)
        figures["tree"] = f"trees/{task}.xml"
        figures["person_leads"] = saved is not None
        figures["person_waits"] = waits[0]
        return figures

    def run_task(self, task: str, query_image: np.ndarray | None = None, max_time: float | None = None,
                 query_label: str = "query") -> ProtocolResult:
        """Run one task: a protocol phase by name, or any tree file (learning a map first if needed).

        Args:
            task: a phase name or a tree file path.
            query_image: the picture for find_object/fetch_object (RGB image), or None.
            max_time: time budget, [s] simulated (None: the phase's default): of a tree file, or the
                phase's PHASE_TIME_FIELD (learn_map, explore_map and explore: the phase; go_to_person, find_object
                and narrow_path: each trial; fetch_object: each fetch; the follow phases: the follow).
            query_label: the query's name; PickUp asks the hand for the object of this name
                (e.g. the query image's file stem, "book" for book.png).
        """
        session = self.session
        try:
            if max_time is not None and task in PHASE_TIME_FIELD:
                self.config = dataclasses.replace(self.config, **{PHASE_TIME_FIELD[task]: max_time})
            if task == "learn_map":
                self.learn_map()
                return self.result
            if task == "explore_map":
                self.explore_map()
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
                if phase not in MAP_PHASES and self.session.map is None:
                    self.learn_map()
                getattr(self, phase)()
        except KeyboardInterrupt:
            self.result.interrupted = True
        return self.result

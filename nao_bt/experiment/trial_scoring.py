"""Scoring the protocol's trials against ground truth: walks, fetch stages, follow figures and map coverage."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from nao_bt.experiment.metrics import TrialResult, score_trial
from nao_bt.experiment.session import TRAJECTORY_COLUMNS, Session

#: The paper's object criterion: the target node lies within this of the object, [px].
OBJECT_NODE_RADIUS_PX: float = 30.0
#: Success distance to the person (Habitat-style), [m], centre to centre: the issue's "within 0.5 m
#: of a person" measured from the robot's torso centre to the person's body edge, the person's
#: body counted as a 0.25 m radius (the sonar reflex keeps the robot about 0.55-0.6 m from the
#: person's centre, so 0.5 m centre to centre cannot be reached without touching).
PERSON_SUCCESS_M: float = 0.75
#: Success distance to a pixel goal, [m].
GOAL_SUCCESS_M: float = 0.4


def walked_path(log: Any, row: int) -> np.ndarray:
    """The robot's ground-truth positions from a row of the trajectory log on.

    Args:
        log: the session's RunLog.
        row: first row of the trial.

    Returns:
        Positions, shape (n, 2), [m].
    """
    return np.stack([log.column("robot_x", row), log.column("robot_y", row)], axis=1)


def score_walk(session: Session, task: str, walked: np.ndarray, start_row: int, goal_xy: np.ndarray,
               success_m: float, duration: float, success: bool | None = None) -> TrialResult:
    """Score one navigation trial: Habitat's success, SPL and SoftSPL, collisions and reflex activations.

    SPL's l is the shortest robot-feasible path from the start to the success region, the free floor
    within ``success_m`` of the goal (OccupancyGrid.path_length_to_region on the robot's grid), not
    to the goal's centre: a trial that stops at the region's edge after the shortest way scores 1.

    Args:
        session: the run loop (its world gives the robot's shortest path, its log the events).
        task: the trial's task name.
        walked: the robot's positions during the trial (``walked_path``), shape (n, 2), [m].
        start_row: first log row of the trial.
        goal_xy: goal position, shape (2,), [m].
        success_m: success distance to the goal, [m].
        duration: the trial's time, [s] simulated.
        success: the success decided elsewhere, or None to use the distance at the end.

    Returns:
        The TrialResult (the shortest path falls back to the straight line to the region when no free
        cell of it is reachable).
    """
    world, log = session.world, session.log
    grid = world.occupancy("robot")
    shortest = grid.path_length_to_region(walked[0], np.asarray(goal_xy, float), success_m) if len(walked) else 0.0
    if not math.isfinite(shortest):
        shortest = max(0.0, float(np.linalg.norm(walked[0] - goal_xy)) - success_m)
    t0 = log.rows[start_row][0] if start_row < len(log.rows) else 0.0
    reflex = sum(1 for e in log.events if e.get("event") == "reflex_on" and e.get("t", 0.0) >= t0)
    touching = log.column("touching", start_row)
    collisions = int(np.count_nonzero(np.diff(np.concatenate([[0.0], touching])) > 0))  # contact onsets
    return score_trial(task, walked, goal_xy, shortest, success_m, duration,
                       collisions=collisions, reflex_activations=reflex, success=success)


def fetch_stages(session: Session, name: str, goal: np.ndarray, row: int, n_ev: int,
                 duration: float) -> dict[str, Any]:
    """Score one fetch trial's stages from its events and the logged ground truth (see Protocol.fetch_object).

    Args:
        session: the run loop (log, events, map and world after the trial).
        name: the fetched object's name.
        goal: the object's floor position at the start, shape (2,), [m].
        row: first log row of the trial.
        n_ev: number of events logged before the trial.
        duration: the trial's time, [s] simulated.

    Returns:
        object, node_error_px, found, node_reached, seen, close, reach_m, grasped, at_person,
        delivered (released, and the object's centre within PERSON_SUCCESS_M of the person's, on the
        floor), robot_to_person_m, object_to_person_m, time_s, and the counts approach_points (LocateObject's
        approach_point events), grasps (grasp_start), grasps_refused (grasp_refused: PickUp saw no
        recent sighting in front), blocked (object_blocked) and places_missed (object_not_seen).
    """
    world = session.world
    events = session.log.events[n_ev:]

    def first(kind: str, **match: Any) -> dict[str, Any] | None:
        return next((e for e in events if e.get("event") == kind
                     and all(e.get(k) == v for k, v in match.items())), None)

    smap = session.map
    match = first("object_match")
    err = math.inf
    if match is not None and smap is not None and 0 <= match["node"] < smap.n_neurons:
        obj_px = world.ceiling.floor_to_pixel(goal.reshape(1, 2))[0]
        err = float(np.linalg.norm(smap.graph.positions()[match["node"]] - obj_px))
    find_end = first("trial_end", label="find_object")
    person_end = first("trial_end", label="go_to_person")
    times = session.log.column("t", row)
    grasp = first("grasp_start")
    reach = math.nan
    if grasp is not None and len(times):
        k = row + int(np.searchsorted(times, grasp["t"]))
        k = min(k, len(session.log.rows) - 1)
        rx, ry = session.log.column("robot_x", k, k + 1)[0], session.log.column("robot_y", k, k + 1)[0]
        reach = float(math.hypot(rx - goal[0], ry - goal[1]))
    gt = world.ground_truth()
    released = first("released") is not None and first("grasped") is not None
    at_person = math.hypot(gt.robot_x - gt.person_x, gt.robot_y - gt.person_y)
    ox, oy, _ = gt.objects[name]
    object_to_person = math.hypot(ox - gt.person_x, oy - gt.person_y)
    return {
        "object": name, "node_error_px": round(err, 1), "found": err <= OBJECT_NODE_RADIUS_PX,
        "node_reached": find_end is not None and find_end["status"] == "SUCCESS",
        "seen": first("object_seen") is not None, "close": first("object_reached") is not None,
        "reach_m": round(reach, 3), "grasped": first("grasped") is not None,
        "at_person": person_end is not None and person_end["status"] == "SUCCESS",
        "delivered": released and gt.holding is None and object_to_person <= PERSON_SUCCESS_M,
        "robot_to_person_m": round(at_person, 2), "object_to_person_m": round(object_to_person, 2),
        "time_s": round(duration, 1),
        **{key: sum(1 for e in events if e.get("event") == kind) for key, kind in (
            ("approach_points", "approach_point"), ("grasps", "grasp_start"), ("grasps_refused", "grasp_refused"),
            ("blocked", "object_blocked"), ("places_missed", "object_not_seen"))},
    }


def follow_figures(log: Any, row: int, period: float) -> dict[str, Any]:
    """Distances of a follow_person run from the trajectory log (ground truth).

    Args:
        log: the session's TrajectoryLog.
        row: first row of the run.
        period: control period, [s].

    Returns:
        mean_distance_m, max_distance_m, standing_baseline_m (mean distance from the robot's first
        logged position to the person), near_fraction (ticks closer than 0.5 m), stops and
        stop_distance_m (how often the follow tree's StandStill took over, and the median distance
        then), person_speed_mps, robot_speed_mps and duration_s.
    """
    rx, ry = log.column("robot_x", row), log.column("robot_y", row)
    px, py = log.column("person_x", row), log.column("person_y", row)
    if len(rx) == 0:
        return {"mean_distance_m": math.nan, "max_distance_m": math.nan, "standing_baseline_m": math.nan,
                "near_fraction": math.nan, "stops": 0, "stop_distance_m": math.nan, "person_speed_mps": math.nan,
                "robot_speed_mps": math.nan,
                "duration_s": 0.0}
    d = np.hypot(rx - px, ry - py)
    still = np.hypot(rx[0] - px, ry[0] - py)
    col = TRAJECTORY_COLUMNS.index("active_leaf")
    standing = np.array([r[col] == "StandStill" for r in log.rows[row:]], dtype=bool)
    stops = np.flatnonzero(standing[1:] & ~standing[:-1]) + 1  # ticks where the robot stopped near the person
    duration = len(d) * period

    def walked(x: np.ndarray, y: np.ndarray) -> float:
        return float(np.nansum(np.hypot(np.diff(x), np.diff(y))))

    return {"mean_distance_m": float(np.nanmean(d)), "max_distance_m": float(np.nanmax(d)),
            "standing_baseline_m": float(np.nanmean(still)), "near_fraction": float(np.mean(d < 0.5)),
            "stops": int(stops.size), "stop_distance_m": float(np.median(d[stops])) if stops.size else math.nan,
            "person_speed_mps": walked(px, py) / duration, "robot_speed_mps": walked(rx, ry) / duration,
            "duration_s": float(duration)}


def map_coverage(world: Any, smap: Any, kind: str = "person", sigmas: float = 2.0) -> float:
    """Fraction of the person's (or the robot's) free floor within 2 sigma of a neuron (pixel space).

    Args:
        world: the simulated home (its occupancy grids and ceiling camera).
        smap: the SensorimotorMap, or None.
        kind: whose free floor: "person" (the map-learning figure) or "robot" (where the robot fits).
        sigmas: the radius in GWRConfig.sigma (2: the map-learning figure), [1].

    Returns:
        The fraction, [1] (0 without a map or neurons).
    """
    if smap is None or smap.n_neurons == 0:
        return 0.0
    grid = world.occupancy(kind)
    cells = np.argwhere(grid.free)[:, ::-1]  # (iy, ix) rows -> (ix, iy), as cell_to_world takes them
    pts = grid.cell_to_world(cells)
    uv = world.ceiling.floor_to_pixel(pts)
    pos = smap.graph.positions()
    sigma = smap.config.gwr.sigma
    d2 = ((uv[:, None, :] - pos[None, :, :]) ** 2).sum(-1).min(axis=1) if len(uv) else np.zeros(0)
    return float(np.mean(d2 <= (sigmas * sigma) ** 2)) if len(d2) else 0.0


def coverage_sample(world: Any, smap: Any, t: float) -> dict[str, Any]:
    """The map's size and coverage now (ground truth, for scoring): one row of a coverage-over-time record.

    Args:
        world: the simulated home.
        smap: the SensorimotorMap, or None.
        t: time since the phase began, [s].

    Returns:
        t [s], neurons, edges, coverage (of the person's free floor, map_coverage) and robot_coverage
        (of the robot's free floor), [1].
    """
    return {"t": round(float(t), 2), "neurons": 0 if smap is None else int(smap.n_neurons),
            "edges": 0 if smap is None else int(smap.n_edges), "coverage": round(map_coverage(world, smap), 4),
            "robot_coverage": round(map_coverage(world, smap, "robot"), 4)}


def coverage_recorder(session: Any, every: float, samples: list[dict[str, Any]],
                      on_tick: Callable[[Any], None] | None = None) -> Callable[[Any], None]:
    """A tick callback that appends a coverage_sample to ``samples`` every ``every`` simulated seconds.

    The first sample is taken now (the map the phase starts from); the caller adds the last one
    when the phase ends.

    Args:
        session: the run loop (its world and the map on its blackboard).
        every: time between samples, [s] simulated (> 0).
        samples: where the samples go (appended in place).
        on_tick: a further callback to call every tick, or None.

    Returns:
        The callback.
    """
    world = session.world
    t0 = world.t
    samples.append(coverage_sample(world, session.map, 0.0))
    due = [t0 + every]

    def tick(s: Any) -> None:
        if world.t >= due[0] - 1e-9:
            samples.append(coverage_sample(world, s.map, world.t - t0))
            due[0] += every
        if on_tick is not None:
            on_tick(s)

    return tick

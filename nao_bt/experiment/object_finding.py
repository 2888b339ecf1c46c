"""Object finding as in the paper's Section 6.3: experiments that move every object, explore afresh and show each photo."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from py_trees.common import Status

from nao_bt.bt.blackboard import Query
from nao_bt.experiment.trial_scoring import GOAL_SUCCESS_M, OBJECT_NODE_RADIUS_PX
from nao_bt.model.appearance import AppearanceMemory
from nao_bt.sim.rearrange import place_objects
from nao_bt.types import STOP

#: The metric criterion beside the paper's 30 px: the target node's floor point lies within this of the
#: object's floor point (ground truth through the ceiling camera), [m]. 30 px is about 0.7 m of floor.
OBJECT_FLOOR_RADIUS_M: float = 0.5
#: find_object: longest walk towards the target node, [s] simulated (success is the target node, not the walk).
OBJECT_APPROACH_TIME_S: float = 60.0


def placement_schedule(counts: Sequence[int], experiments: int, rng: np.random.Generator) -> np.ndarray:
    """Which placement each object gets in each experiment.

    Experiment 0 keeps every object where the world file puts it (placement 0, where the protocol's
    explore phase saw it). Later experiments walk, per object, through random permutations of its
    placements drawn from ``rng`` (objects in order, one permutation at a time), so that every object
    with more than one placement stands somewhere else than in the experiment before.

    Args:
        counts: number of placements of each object (ObjectConfig.placements), each >= 1.
        experiments: number of experiments, E >= 0.
        rng: the run's random stream.

    Returns:
        Placement indices, shape (E, len(counts)), int.
    """
    out = np.zeros((experiments, len(counts)), dtype=int)
    for j, n in enumerate(counts):
        if n < 2 or experiments < 2:
            continue
        seq = [0]
        while len(seq) < experiments:
            perm = rng.permutation(n)
            if perm[0] == seq[-1]:
                perm = np.roll(perm, -1)
            seq.extend(int(v) for v in perm)
        out[:, j] = seq[:experiments]
    return out


def run_object_finding(protocol: Any) -> None:
    """The find_object phase: ProtocolConfig.object_experiments experiments (the paper: 20).

    Each experiment places every object at its scheduled placement (placement_schedule; the first
    keeps the file's), and from the second on puts the robot back at its start, forgets every view
    (a new appearance memory) and explores again (Protocol.explore). Then, object_trials times per
    object, a photo (World.render_object_photo, 0.5-1.0 m away, -40..40 deg off the object's front),
    the robot at a random start at least min_start_distance from the object, and
    trees/find_object.xml's FindObject for at most OBJECT_APPROACH_TIME_S. Success is the paper's:
    the target node (Eqs. 28-30) lies within OBJECT_NODE_RADIUS_PX of the object's floor point in the
    ceiling image; and, metric, its floor point within OBJECT_FLOOR_RADIUS_M of the object's. The
    walk itself does not count (``reached``). Afterwards every object is put back at placement 0.

    Args:
        protocol: the running nao_bt.experiment.protocol.Protocol (its session, config, result).
    """
    session, cfg = protocol.session, protocol.config
    world = session.world
    objects = world.config.objects
    schedule = placement_schedule([len(o.placements) for o in objects], cfg.object_experiments, session.rng)
    explore_record = protocol.result.extra.get("explore")
    details: list[dict[str, Any]] = []
    experiments: list[dict[str, Any]] = []
    for k, row in enumerate(schedule):
        placed = {o.name: o.placements[int(i)] for o, i in zip(objects, row)}
        explored = None
        if k > 0:
            world.teleport_robot(world.config.robot.x, world.config.robot.y, world.config.robot.yaw)
            session.command = STOP
            place_objects(world, placed)
            forget_views(session.map)
        if k > 0 or (session.map is not None and session.map.appearance.n_sets == 0):
            protocol.explore()
            explored = protocol.result.extra.get("explore")
        experiments.append({"experiment": k, "explore": explored,
                            "placements": {n: [round(p.x, 3), round(p.y, 3), round(p.z, 3), p.support, int(i)]
                                           for (n, p), i in zip(placed.items(), row)}})
        for name in world.object_names:
            for _ in range(cfg.object_trials):
                details.append(dict(object_trial(protocol, name), experiment=k))
    if schedule.size and np.any(schedule[-1] != 0):  # tidy up: the later phases see the room as the file has it
        world.teleport_robot(world.config.robot.x, world.config.robot.y, world.config.robot.yaw)
        session.command = STOP
        place_objects(world, {o.name: o.placements[0] for o in objects})
    if explore_record is not None:
        protocol.result.extra["explore"] = explore_record  # the explore phase's own figures
    per: dict[str, list[float]] = {}
    for d in details:
        per.setdefault(d["object"], []).append(d["error_px"])
    protocol.result.extra["object_node_error_px"] = per
    protocol.result.extra["find_object"] = {
        "success_rate": {n: sum(d["found_px"] for d in details if d["object"] == n) / len(v) for n, v in per.items()},
        "success_rate_m": {n: sum(d["found_m"] for d in details if d["object"] == n) / len(v) for n, v in per.items()},
        "radius_px": OBJECT_NODE_RADIUS_PX, "radius_m": OBJECT_FLOOR_RADIUS_M,
        "summary": object_summary(details), "experiments": experiments, "trials": details,
    }


def forget_views(smap: Any) -> None:
    """Give the map a new, empty appearance memory (a fresh exploration; the spatial map is kept)."""
    if smap is not None:
        smap.appearance = AppearanceMemory(config=smap.config.appearance)


def object_trial(protocol: Any, name: str) -> dict[str, Any]:
    """One photo of one object shown to the robot; scored in pixels and metres (see run_object_finding).

    Args:
        protocol: the running Protocol.
        name: the object.

    Returns:
        object, error_px, error_m, found_px, found_m, keypoints, score, reached, time_s.
    """
    session = protocol.session
    world = session.world
    photo = world.render_object_photo(name, distance=float(session.rng.uniform(0.5, 1.0)),
                                      angle_deg=float(session.rng.uniform(-40.0, 40.0)))
    feats = session.extractor.extract(photo)
    session.io.set_queries([Query(name, feats)])
    goal = np.array(world.object_position(name)[:2])
    protocol._random_start(goal)
    protocol._settle()
    row, t0, n_ev = len(session.log.rows), world.t, len(session.log.events)
    session.io.clear_target()  # a failed search must not leave the last target
    session.io.set_query(Query(name, feats))
    status = protocol._run("find_object", min(protocol.config.trial_time, OBJECT_APPROACH_TIME_S), "find_object",
                           main="FindObject")
    target = session.io.target
    if target is not None and target.kind != "object":
        target = None
    err_px = err_m = math.inf
    if target is not None:
        uv = np.asarray(target.position, float).reshape(1, 2)
        err_px = float(np.linalg.norm(uv[0] - world.ceiling.floor_to_pixel(goal.reshape(1, 2))[0]))
        floor = world.ceiling.pixel_to_floor(uv)[0]
        err_m = float(np.hypot(*(floor - goal))) if np.all(np.isfinite(floor)) else math.inf
    found = [e for e in session.log.events[n_ev:] if e.get("event") == "object_match"]
    protocol._score(f"find_object:{name}", row, goal, GOAL_SUCCESS_M + 0.3, world.t - t0,
                    success=err_px <= OBJECT_NODE_RADIUS_PX)
    return {"object": name, "error_px": round(err_px, 1), "error_m": round(err_m, 3),
            "found_px": err_px <= OBJECT_NODE_RADIUS_PX, "found_m": err_m <= OBJECT_FLOOR_RADIUS_M,
            "keypoints": len(feats), "score": found[-1]["score"] if found else 0.0,
            "reached": status == Status.SUCCESS, "time_s": round(world.t - t0, 1)}


def object_summary(details: Sequence[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Success per object (and over all, key "all") at both radii, with 95 % Wilson intervals.

    Args:
        details: object trials (object_trial's dicts).

    Returns:
        name -> {trials, found_px, rate_px, ci_px [low, high], found_m, rate_m, ci_m}.
    """
    from nao_bt.experiment.sweep.tables import wilson  # here: the sweep package imports the protocol

    names = list(dict.fromkeys(d["object"] for d in details))
    out: dict[str, dict[str, Any]] = {}
    for name in [*names, "all"]:
        ds = [d for d in details if name in ("all", d["object"])]
        n = len(ds)
        row: dict[str, Any] = {"trials": n}
        for unit in ("px", "m"):
            k = sum(bool(d[f"found_{unit}"]) for d in ds)
            row[f"found_{unit}"] = k
            row[f"rate_{unit}"] = k / n if n else math.nan
            row[f"ci_{unit}"] = list(wilson(k, n))
        out[name] = row
    return out

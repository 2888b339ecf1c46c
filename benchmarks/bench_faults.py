"""Faults: one go_to_person trial per fault on one map and one start, and how long the robot takes to recover.

    PYTHONPATH=. python benchmarks/bench_faults.py [--world worlds/home.yaml] [--seed 1]

The map is learned from a synthetic walk (benchmarks/bench_soak.py's walk_pixels; a fresh copy per
trial, since the reflex adapts it). Every trial starts the robot at START facing west, the person
standing at PERSON_AT (2.7 m away), and runs trees/go_to_person.xml (GoToPerson) for at most --budget
simulated seconds; the faults are given as --fault would give them (times from the world's t = 0; the
trial starts at 0.5 s). The obstacle is put where the fault-free trial's robot was at 12 s (on the path
the map led it along). Recovery, from the run's own log: the tracker's estimate back within 0.2 m of
the truth (robot, person) after the fault ends; for the obstacle, the connections whose weight the
reflex lowered while the box stood (Eq. 38), how far they were from it, and how far they came back after
it was removed (Eq. 39), with the robot standing at them after the trial. Two more rows stand the robot
at a wall with the reflex running through a sonar dropout and a stuck sonar (no trial). One line per fault.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path
from typing import Any

import numpy as np
from py_trees.common import Status

from bench_soak import walk_pixels
from nao_bt.bt.xml_loader import load_tree
from nao_bt.experiment.protocol import Protocol, ProtocolConfig, tree_path
from nao_bt.experiment.session import TRAJECTORY_COLUMNS, Session
from nao_bt.experiment.trial_scoring import PERSON_SUCCESS_M
from nao_bt.model.config import MapConfig
from nao_bt.model.reflex import Reflex
from nao_bt.model.sensorimotor_map import SensorimotorMap
from nao_bt.sim.loader import load_world, with_faults
from nao_bt.sim.world import World
from nao_bt.types import STOP

START = (1.2, -0.4, math.pi)  # [m, m, rad]
PERSON_AT = (-1.2, 0.9)  # [m]
RECOVERED_M = 0.2  # [m] an estimate this close to the truth counts as re-acquired
RECOVERED_WEIGHT = 0.9  # a lowered connection has recovered at this fraction of its weight before the box
RECOVER_MAX_S = 900.0  # [s] longest the robot stands at a lowered connection waiting for it to recover
FAULTS: dict[str, str] = {
    "none": "",
    "camera_dropout": "camera_dropout:at=8,duration=2",
    "person_occluded": "person_occluded:at=8,duration=3",
    "sonar_dropout": "sonar_dropout:at=24,duration=3",
    "sonar_stuck": "sonar_stuck:at=24,duration=3",
    "kidnap": "kidnap:at=8,x=1.8,y=-1.2,yaw=0",
    "obstacle": "obstacle:at=5,duration=20,x={x:.2f},y={y:.2f}",
    "odometry_bias": "odometry_bias:at=0,theta_rate=0.05,x_rate=0.01",
    "sonar_dropout_at_wall": "sonar_dropout:at=1,duration=2",
    "sonar_stuck_at_wall": "sonar_stuck:at=1,duration=2",
}
#: The robot's pose for the two at-wall rows: facing the east wall 0.4 m away (the reflex fires), [m, m, rad];
#: the stuck row carries it to OPEN_FLOOR 0.5 s into the fault.
AT_WALL = (2.1, 0.0, 0.0)
OPEN_FLOOR = (0.0, 0.3, math.pi / 2)


def stand_until_recovered(s: Session, smap: SensorimotorMap, edges: np.ndarray, target: np.ndarray) -> list[float]:
    """Stand the robot at each lowered connection's middle until its weight is back to target (Eq. 39).

    The reflex runs on every reading exactly as the SonarReflex leaf runs it (Reflex.step with the
    tracker's robot hypotheses), without a tree: the robot stands still with clear sonars.

    Returns:
        Per edge, the simulated time from the start of standing until it had recovered, [s] (nan if not
        within RECOVER_MAX_S or no free spot; standing at one connection also recovers its neighbours).
    """
    world, out = s.world, []
    grid, start = world.occupancy("robot"), world.t
    for e, goal in zip(edges, target):
        ends = world.ceiling.pixel_to_floor(smap.graph.positions()[smap.graph.edges()[e]])
        mid = ends.mean(axis=0)
        if not bool(grid.is_free(mid[None])[0]):
            out.append(math.nan)
            continue
        if smap.graph.weights()[e] >= goal:
            out.append(world.t - start)
            continue
        world.teleport_robot(float(mid[0]), float(mid[1]), 0.0)
        reflex, t0, dt = Reflex(), world.t, world.config.rates.control_period
        while world.t < t0 + RECOVER_MAX_S and smap.graph.weights()[e] < goal:
            s.tick(command=STOP, record=False)
            reflex.step(s.observation.sonar_m, world.t, dt, smap=smap, robot=s.estimate.robot,
                        heading=float(s.estimate.robot_orientation))
        out.append(world.t - start if smap.graph.weights()[e] >= goal else math.nan)
    return out


def at_wall(cfg: Any, spec: str, seed: int) -> dict[str, Any]:
    """The robot stands facing a wall with the reflex running (Reflex.step as the SonarReflex leaf runs it)
    through a sonar fault; a stuck sonar's robot is carried to open floor 0.5 s into it."""
    world = World(with_faults(cfg, [spec]), seed=seed)
    try:
        world.set_camera_enabled("head", False)
        s = Session(world, seed=seed)
        world.teleport_robot(*AT_WALL)
        reflex, dt, rows = Reflex(), world.config.rates.control_period, []
        f = world.config.faults[0]
        while world.t < f.end + 2.0:
            if abs(world.t - (f.at + 0.5)) < dt / 2 and f.kind == "sonar_stuck":
                world.teleport_robot(*OPEN_FLOOR)
            s.tick(command=STOP, record=False)
            rows.append((world.t, reflex.step(s.observation.sonar_m, world.t, dt).active))
        return {"rows": rows, "fault": f, "events": list(s.log.events)}
    finally:
        world.close()


def describe_at_wall(r: dict[str, Any]) -> tuple[str, str]:
    """What the reflex did through the fault and when it was back to the live readings."""
    f, rows = r["fault"], r["rows"]
    before = [on for t, on in rows if t < f.at - 1e-9]
    during = [on for t, on in rows if f.at <= t < f.end - 1e-9]
    after = [(t, on) for t, on in rows if t >= f.end - 1e-9]
    if f.kind == "sonar_dropout":
        back = next((t - f.end for t, on in after if on), math.nan)
        return (f"at a wall: reflex on {sum(before)} of {len(before)} ticks before, {sum(during)} of {len(during)} "
                f"during the dropout (no echo)",
                f"fires again {back:.1f} s after the sonars are back")
    off = next((t - f.end for t, on in after if not on), math.nan)
    return (f"frozen at a wall, then carried to open floor: reflex held on {sum(during)} of {len(during)} ticks "
            f"while stuck", f"lets go {off:.1f} s after the sonar is freed")


def trial(cfg: Any, walk: np.ndarray, spec: str, seed: int, budget: float) -> dict[str, Any]:
    """One go_to_person trial with the fault ``spec`` (or none); the log, events and per-tick weights.

    After an obstacle trial the robot also stands at each connection the reflex lowered until it recovers.
    """
    world = World(with_faults(cfg, [spec] if spec else []), seed=seed)
    try:
        world.set_camera_enabled("head", False)
        world.set_person_walking(False, at=PERSON_AT)
        smap = SensorimotorMap(MapConfig())
        smap.learn_trajectory(walk)
        s = Session(world, seed=seed, sensorimotor_map=smap)
        protocol = Protocol(s, ProtocolConfig(trial_time=budget))
        world.teleport_robot(*START)
        for _ in range(5):
            s.tick(command=STOP, record=False)
        tree = load_tree(tree_path("go_to_person"), protocol.context, main_tree="GoToPerson")
        tree.setup()
        t0, wall0 = world.t, time.perf_counter()
        status, weights = Status.RUNNING, []
        while world.t < t0 + budget - 1e-9 and status == Status.RUNNING:
            status = s.tick(tree)
            weights.append(np.array(smap.graph.weights(), float))
        tree.interrupt()
        gt = world.ground_truth()
        d = math.hypot(gt.robot_x - gt.person_x, gt.robot_y - gt.person_y)
        took, wall = world.t - t0, time.perf_counter() - wall0
        nodes = world.ceiling.pixel_to_floor(smap.graph.positions()[:, :2])
        w = np.stack(weights)
        lowered = np.flatnonzero(w.min(axis=0) < w[0] - 0.01)
        recovered = (stand_until_recovered(s, smap, lowered, RECOVERED_WEIGHT * w[0, lowered])
                     if spec.startswith("obstacle") else [])
        return {"lowered": lowered, "recovered_s": recovered,"status": status, "success": status == Status.SUCCESS and d <= PERSON_SUCCESS_M, "distance": d,
                "time": took, "wall": wall, "events": list(s.log.events),
                "rows": list(s.log.rows), "weights": w, "edges": smap.graph.edges(),
                "nodes": nodes, "pixel_to_floor": world.ceiling.pixel_to_floor,
                "floor_to_pixel": world.ceiling.floor_to_pixel}
    finally:
        world.close()


def _col(rows: list[tuple[Any, ...]], name: str) -> np.ndarray:
    i = TRAJECTORY_COLUMNS.index(name)
    return np.array([r[i] for r in rows], float)


def errors(r: dict[str, Any]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per logged tick: time [s], robot estimate error [m], person estimate error [m] (inf without one)."""
    rows = r["rows"]
    t = _col(rows, "t")
    er = np.hypot(_col(rows, "est_robot_x") - _col(rows, "robot_x"), _col(rows, "est_robot_y") - _col(rows, "robot_y"))
    uv = np.stack([_col(rows, "est_person_u"), _col(rows, "est_person_v")], axis=1)
    ok = np.all(np.isfinite(uv), axis=1)
    pxy = np.full((len(rows), 2), np.nan)
    if ok.any():
        pxy[ok] = r["pixel_to_floor"](uv[ok])
    ep = np.hypot(pxy[:, 0] - _col(rows, "person_x"), pxy[:, 1] - _col(rows, "person_y"))
    return t, np.nan_to_num(er, nan=np.inf), np.nan_to_num(ep, nan=np.inf)


def recovery(t: np.ndarray, err: np.ndarray, after: float) -> float:
    """Time from ``after`` until the error is first under RECOVERED_M, [s] (nan if never)."""
    k = np.flatnonzero((t >= after - 1e-9) & (err < RECOVERED_M))
    return float(t[k[0]] - after) if k.size else math.nan


def fault_times(r: dict[str, Any]) -> tuple[float, float]:
    """Start and end of the trial's fault, [s] (end = start for a kidnap)."""
    start = next((e["t"] for e in r["events"] if e["event"] == "fault_start"), math.nan)
    end = next((e["t"] for e in r["events"] if e["event"] == "fault_end"), start)
    return start, end


def describe(kind: str, r: dict[str, Any], spec: str) -> tuple[str, str]:
    """What the robot did and how long it took to recover, for one fault's trial."""
    t, er, ep = errors(r)
    reflex = [e for e in r["events"] if e["event"] == "reflex_on"]
    if kind == "none":
        return "baseline", "-"
    a, b = fault_times(r)
    if math.isnan(a):
        return "the trial ended before the fault began", "-"
    during = sum(1 for e in reflex if a <= e["t"] < b + 1e-9)
    inside = (t >= a) & (t < b)
    if kind == "camera_dropout":
        x, y = _col(r["rows"], "robot_x"), _col(r["rows"], "robot_y")
        k = np.flatnonzero(inside)
        walked = float(np.sum(np.hypot(np.diff(x[k]), np.diff(y[k])))) if k.size > 1 else 0.0
        return (f"walks {walked:.2f} m on the tracker's prediction (worst error robot {er[inside].max():.2f} m, "
                f"person {ep[inside].max():.2f} m)",
                f"robot {recovery(t, er, b):.1f} s, person {recovery(t, ep, b):.1f} s after frames return")
    if kind == "person_occluded":
        return (f"the person track drifts (worst {ep[inside].max():.2f} m off) while the box covers the person",
                f"person {recovery(t, ep, b):.1f} s after the box is lifted")
    if kind == "kidnap":
        to = next(e["to"] for e in r["events"] if e["event"] == "fault_start")
        return (f"carried to ({to[0]:.2f}, {to[1]:.2f}); re-plans from there and stops "
                f"{r['time'] + 0.5 - a:.1f} s after being put down",
                f"robot track {recovery(t, er, a + 0.1):.1f} s after being put down")
    if kind in ("sonar_dropout", "sonar_stuck"):
        after = [e for e in reflex if e["t"] >= b]
        sl, sr = _col(r["rows"], "sonar_left"), _col(r["rows"], "sonar_right")
        k = np.flatnonzero(inside)
        seen = f"sonars read {min(sl[k].min(), sr[k].min()):.2f}-{max(sl[k].max(), sr[k].max()):.2f} m" if k.size \
            else "the trial ended before it"
        dist = np.hypot(_col(r["rows"], "robot_x") - _col(r["rows"], "person_x"),
                        _col(r["rows"], "robot_y") - _col(r["rows"], "person_y"))
        closest = f", closest to the person {dist[k].min():.2f} m" if k.size else ""
        return (f"{seen} during the fault{closest}; reflex activations during it {during}, after it {len(after)}",
                "readings live again on the next tick (0.1 s)")
    if kind == "obstacle":
        w, edges, nodes = r["weights"], r["edges"], r["nodes"]
        xy = np.array([float(v.split("=")[1]) for v in spec.split(",")[2:4]])
        tt = t[: len(w)]
        k_rm = max(int(np.searchsorted(tt, b)), 1)
        lowered = r["lowered"]
        if lowered.size == 0:
            return f"reflex fired {during} times while the box stood; no connection weight lowered", "-"
        gap = np.linalg.norm(nodes[edges[lowered]].mean(axis=1) - xy, axis=1)
        lowest = w[:k_rm, lowered].min(axis=0)
        rec = ", ".join(f"not within {RECOVER_MAX_S:.0f} s (or no free spot)" if math.isnan(x) else f"{x:.0f} s" for x in r["recovered_s"])
        return (f"reflex fired {during} times while the box stood; {lowered.size} connection(s) "
                f"{np.round(gap, 2).tolist()} m from it lowered {np.round(w[0, lowered], 2).tolist()} -> "
                f"{np.round(lowest, 2).tolist()}, at the trial's end {np.round(w[-1, lowered], 2).tolist()}",
                f"back to {RECOVERED_WEIGHT:.0%} of their weight after {rec} of the robot standing at them "
                f"(Eq. 39, tau_2 = 0.003 per 0.5 s step)")
    if kind == "odometry_bias":
        return "steers by the ceiling estimate: odometry is used only for backing off", "none needed"
    return "", ""


def main() -> None:
    """Run the baseline and one trial per fault; print one line each."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--world", type=Path, default=Path("worlds/home.yaml"))
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--budget", type=float, default=90.0, help="trial budget, [s] simulated")
    ap.add_argument("--faults", nargs="+", default=list(FAULTS), choices=list(FAULTS))
    args = ap.parse_args()
    cfg = load_world(args.world)
    world = World(cfg, seed=args.seed)
    try:
        walk = walk_pixels(world, np.random.default_rng(args.seed))
    finally:
        world.close()
    base = trial(cfg, walk, "", args.seed, args.budget)
    k = int(np.searchsorted(_col(base["rows"], "t"), 12.0))
    ox, oy = _col(base["rows"], "robot_x")[k], _col(base["rows"], "robot_y")[k]
    print(f"world {args.world}, seed {args.seed}, start {START[:2]} -> person {PERSON_AT}, budget {args.budget:.0f} s")
    print(f"{'fault':<16} {'spec':<46} {'success':>7} {'time [s]':>8} {'end d [m]':>9}  what the robot did | recovery")
    for kind in args.faults:
        spec = FAULTS[kind].format(x=ox, y=oy)
        if kind.endswith("_at_wall"):
            did, rec = describe_at_wall(at_wall(cfg, spec, args.seed))
            print(f"{kind:<16} {spec:<46} {'-':>7} {'-':>8} {'-':>9}  {did} | {rec}", flush=True)
            continue
        r = base if kind == "none" else trial(cfg, walk, spec, args.seed, args.budget)
        did, rec = describe(kind, r, spec)
        print(f"{kind:<16} {spec or '-':<46} {str(r['success']):>7} {r['time']:>8.1f} {r['distance']:>9.2f}  "
              f"{did} | {rec}", flush=True)


if __name__ == "__main__":
    main()

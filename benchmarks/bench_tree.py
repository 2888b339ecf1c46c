"""Benchmark of the behaviour tree: loading the shipped trees and the cost of one control tick.

    /work/venv/bin/python benchmarks/bench_tree.py [--ticks 300] [--seed 0]

1. Loading (parse, validate, build) each file of trees/.
2. One tick of trees/go_to_person.xml's GoToPerson trial (SetTargetPerson, GoalReached,
   SonarReflex with map adaptation, NavigateDNF with SensorimotorMap.plan) on maps learned from a
   random person walk over the whole ceiling image, for about 100, 300 and 1,000 neurons, with a
   point robot that follows the commands. The tree's share of the 100 ms control period is what
   matters for the 15-minute protocol budget.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np
import py_trees

from nao_bt.bt.blackboard import RunLoopIO
from nao_bt.bt.context import TreeContext
from nao_bt.bt.xml_loader import load_tree
from nao_bt.geometry import CeilingCameraModel
from nao_bt.model.config import GWRConfig, MapConfig
from nao_bt.model.sensorimotor_map import SensorimotorMap
from nao_bt.paths import TREES_DIR
from nao_bt.perception.tracker import Hypotheses, TrackEstimate
from nao_bt.types import HeadFrame, Observation


def walk(rng: np.random.Generator, n: int) -> np.ndarray:
    """A person walk of n samples between random waypoints of the 320 x 240 image, 1 px per sample."""
    out, p = [], np.array([160.0, 120.0])
    while len(out) < n:
        q = rng.uniform((10, 10), (310, 230))
        k = max(int(np.linalg.norm(q - p)), 1)
        out.extend(p + (q - p) * (i / k) for i in range(k))
        p = q
    return np.array(out[:n])


#: The tree's context: the home world's fish-eye ceiling camera (about 114 px/rad, 2.7 m up).
CONTEXT = TreeContext(calibration=CeilingCameraModel("fisheye", 114.0, (159.5, 119.5), 2.7))


def one(xy: np.ndarray) -> Hypotheses:
    return Hypotheses(np.asarray(xy, float).reshape(1, 2), np.ones(1), 1.0)


def bench_ticks(smap: SensorimotorMap, ticks: int, rng: np.random.Generator) -> list[float]:
    """Per-tick times (s) of the GoToPerson tree with a point robot walking to a standing person."""
    py_trees.blackboard.Blackboard.clear()
    io = RunLoopIO()
    io.reset(smap)
    tree = load_tree(TREES_DIR / "go_to_person.xml", CONTEXT, main_tree="GoToPerson")
    pos = smap.graph.positions()
    robot = pos[rng.integers(len(pos))].copy()
    person = pos[rng.integers(len(pos))].copy()
    angle, times = 0.0, []
    for k in range(ticks):
        t = 0.1 * k
        obs = Observation(t, None, t, HeadFrame(), np.full(2, 2.0))
        est = TrackEstimate(t, one(person), one(robot), angle, 1.0)
        t0 = time.perf_counter()
        io.begin_tick(obs, est)
        tree.tick()
        times.append(time.perf_counter() - t0)
        cmd = io.command
        angle += 0.06 * cmd.theta
        robot += 0.5 * cmd.x * np.array([math.sin(angle), math.cos(angle)])
        if tree.root.status != py_trees.common.Status.RUNNING:
            tree = load_tree(TREES_DIR / "go_to_person.xml", CONTEXT, main_tree="GoToPerson")
            person = pos[rng.integers(len(pos))].copy()
    return times


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ticks", type=int, default=300)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)

    print("loading trees/*.xml (parse, validate, build):")
    for path in sorted(TREES_DIR.glob("*.xml")):
        if path.name == "common.xml":
            continue
        t0 = time.perf_counter()
        root = load_tree(path).root
        dt = time.perf_counter() - t0
        print(f"  {path.name:20s} {1000 * dt:7.1f} ms  {len(list(root.iterate())):4d} behaviours")

    print(f"one control tick of GoToPerson ({args.ticks} ticks, median and 95th percentile):")
    for sigma in (20.0, 11.0, 6.0):  # smaller sigma: more neurons over the same walk
        smap = SensorimotorMap(MapConfig(gwr=GWRConfig(sigma=sigma)))
        smap.learn_trajectory(walk(rng, 40_000))
        times = sorted(bench_ticks(smap, args.ticks, rng))
        med = statistics.median(times)
        p95 = times[int(0.95 * (len(times) - 1))]
        print(f"  {smap.n_neurons:5d} neurons  median {1000 * med:6.2f} ms  p95 {1000 * p95:6.2f} ms")


if __name__ == "__main__":
    main()

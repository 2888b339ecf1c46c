"""Soak: many go_to_person episodes in one process; memory growth, NaN anywhere in the map, crashes.

    PYTHONPATH=. python benchmarks/bench_soak.py --episodes 200

One world (worlds/home.yaml, head camera off, ceiling camera at its 10 Hz), one map learned once from
a synthetic walk of the person (the tracker's view of a walk along shortest paths between random free
points), then ``--episodes`` go_to_person trials of the protocol (random standing person, random start)
with ``--budget`` simulated seconds each. The run log's rows and events and the drawn trajectories are
cleared after each episode (a real run keeps them for trajectory.csv and events.json: they grow with
the run by design), so what grows is what leaks. Every 10 episodes a line: resident memory (psutil), successes so far, and
whether every map array (node positions, connection weights, action weights, habituation) is finite.
At the end: RSS at episode 10 and at the last one and the growth in %, pass if < 10 %, no NaN, no crash.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np
import psutil

from nao_bt.experiment.protocol import Protocol, ProtocolConfig
from nao_bt.experiment.session import Session
from nao_bt.experiment.sweep.tables import wilson
from nao_bt.model.config import MapConfig
from nao_bt.model.sensorimotor_map import SensorimotorMap
from nao_bt.sim.loader import load_world
from nao_bt.sim.world import World

#: Allowed growth of resident memory from episode 10 to the last, [%].
MAX_GROWTH_PCT: float = 10.0


def walk_pixels(world: World, rng: np.random.Generator, legs: int = 60, step: float = 0.05) -> np.ndarray:
    """A person's walk between random free points every ``step`` metres, as ceiling pixels, shape (n, 2)."""
    grid = world.occupancy("person")
    here = grid.random_free_point(rng)
    points = []
    for _ in range(legs):
        goal = grid.random_free_point(rng, reachable_from=here)
        path = grid.shortest_path(here, goal)
        if path is None or len(path) < 2:
            continue
        for a, b in zip(path[:-1], path[1:]):
            n = max(1, int(math.ceil(np.linalg.norm(b - a) / step)))
            points.append(a + (b - a) * np.arange(n)[:, None] / n)
        here = goal
    return world.ceiling.floor_to_pixel(np.concatenate(points))


def learned_map(world: World, seed: int) -> SensorimotorMap:
    """A map learned from a synthetic walk through the world (seeded)."""
    smap = SensorimotorMap(MapConfig())
    smap.learn_trajectory(walk_pixels(world, np.random.default_rng(seed)))
    return smap


def map_finite(smap: SensorimotorMap) -> dict[str, bool]:
    """Whether each of the map's arrays in use is finite: positions, habituation, weights, action weights."""
    g = smap.graph
    m, e = g.n_neurons, g.n_edges
    arrays = {"positions": g.pos[:m], "habituation": g.h[:m], "weights": g.edge_c[:e],
              "action_fwd": g.w_fwd[:e], "action_bwd": g.w_bwd[:e]}
    return {k: bool(np.all(np.isfinite(v))) for k, v in arrays.items()}


def rss_mb() -> float:
    """Resident memory of this process, [MB]."""
    return psutil.Process().memory_info().rss / 1e6


def main() -> int:
    """Run the episodes and print the figures; exit 1 if a check fails."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--world", type=Path, default=Path("worlds/home.yaml"))
    ap.add_argument("--episodes", type=int, default=200)
    ap.add_argument("--budget", type=float, default=30.0, help="time budget of one episode, [s] simulated")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    wall0 = time.perf_counter()
    world = World(load_world(args.world), seed=args.seed)
    world.set_camera_enabled("head", False)
    smap = learned_map(world, args.seed)
    session = Session(world, seed=args.seed, sensorimotor_map=smap)
    protocol = Protocol(session, ProtocolConfig(person_trials=1, trial_time=args.budget))
    print(f"soak: {args.episodes} go_to_person episodes of at most {args.budget:.0f} s on {args.world}, seed "
          f"{args.seed}; map {smap.n_neurons} neurons, {smap.graph.n_edges} edges; RSS {rss_mb():.1f} MB", flush=True)
    rss: dict[int, float] = {}
    ok_finite = True
    crashed = None
    try:
        for ep in range(1, args.episodes + 1):
            protocol.go_to_person()
            session.log.rows.clear()
            session.log.events.clear()
            protocol.trajectories.clear()
            protocol.goals.clear()
            if ep % 10 == 0 or ep == args.episodes:
                fin = map_finite(smap)
                ok_finite &= all(fin.values())
                rss[ep] = rss_mb()
                wins = sum(t.success for t in protocol.result.trials)
                print(f"episode {ep:>4}: sim {world.t:>7.0f} s, wall {time.perf_counter() - wall0:>6.0f} s, "
                      f"RSS {rss[ep]:7.1f} MB, success {wins}/{ep}, map finite: "
                      f"{'yes' if all(fin.values()) else [k for k, v in fin.items() if not v]}", flush=True)
    except Exception as exc:  # a crash is a finding: report it with the figures so far
        crashed = f"{type(exc).__name__}: {exc}"
        print(f"CRASH after {len(protocol.result.trials)} episodes: {crashed}", flush=True)
    finally:
        world.close()
    n = len(protocol.result.trials)
    wins = sum(t.success for t in protocol.result.trials)
    p = wins / n if n else math.nan
    lo, hi = wilson(wins, n)
    first = rss.get(10, rss[min(rss)] if rss else math.nan)
    last = rss[max(rss)] if rss else math.nan
    growth = 100.0 * (last - first) / first
    print(f"episodes {n}, success {wins}/{n} = {100 * p:.0f} % (95 % Wilson interval {100 * lo:.0f}-{100 * hi:.0f} %), "
          f"RSS at episode 10 {first:.1f} MB, at {max(rss) if rss else 0} {last:.1f} MB, growth {growth:+.1f} % "
          f"(limit {MAX_GROWTH_PCT:.0f} %), map finite: {'yes' if ok_finite else 'NO'}, crash: {crashed or 'none'}, "
          f"wall {time.perf_counter() - wall0:.0f} s for {world.t:.0f} s simulated")
    ok = crashed is None and ok_finite and (not math.isfinite(growth) or growth < MAX_GROWTH_PCT)
    print("PASS" if ok else "FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())

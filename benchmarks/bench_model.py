"""Benchmark of the sensorimotor map: GWR learning speed and the time of one planning tick.

    /work/venv/bin/python benchmarks/bench_model.py [--repeats 3] [--ticks 200] [--sizes 100,1000,10000]

1. GWR learning on a synthetic 20,000-sample person walk in a 5 x 6 m room seen by the 320 x 240
   ceiling camera (random waypoints over the image, about 1 px per sample): samples/s for the GWR
   alone (GWR.learn) and for GWR + action learning (SensorimotorMap.learn_trajectory), with the
   neurons at the end; also on a map that already has about 300 neurons.
2. One control tick's model calls, exactly those the robot makes: Reflex.step (SonarReflex: Eq. 35
   and, with clear sonars, Eq. 39's recovery around the robot) and SensorimotorMap.plan (NavigateDNF:
   robot activity with the planning sigma, goodness, reward spreading, q^d, Sigma-Pi input, one DNF
   step, heading command) on grid maps of 100, 1,000 and 10,000 neurons, with a breakdown of the plan.
Prints the figures; the targets (>= 40,000 samples/s; < 1 ms at 1,000 and < 10 ms at 10,000
neurons) are the issue's. Times are CPU time of this process (time.process_time), which other
jobs on a shared machine disturb far less than wall time; wall-time figures are printed beside.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from nao_bt.model import reward
from nao_bt.model.graph import Graph
from nao_bt.model.gwr import GWR
from nao_bt.model.reflex import Reflex
from nao_bt.model.sensorimotor_map import PersonTarget, SensorimotorMap

#: Control period of the run loop, [s] (TreeContext.control_period of the shipped worlds).
CONTROL_PERIOD = 0.1
#: Both sonars with nothing in range, [m].
CLEAR_SONAR = np.array([2.55, 2.55])


def person_walk(rng: np.random.Generator, n: int, speed: float = 1.0) -> np.ndarray:
    """A person walking straight between random waypoints in the ceiling image, ``speed`` px per sample.

    The 5 x 6 m room fills the 320 x 240 image (about 45 px per metre); waypoints keep 10 px from
    the image border. A little tracking noise (0.5 px) is added.
    """
    lo, hi = np.array([10.0, 10.0]), np.array([310.0, 230.0])
    pts, total = [], 0
    p = rng.uniform(lo, hi)
    while total < n:
        q = rng.uniform(lo, hi)
        k = max(int(np.hypot(*(q - p)) / speed), 1)
        pts.append(p + (q - p) * (np.arange(1, k + 1) / k)[:, None])
        total += k
        p = q
    xy = np.concatenate(pts)[:n]
    return xy + rng.normal(0.0, 0.5, xy.shape)


def _rate(fn, n: int) -> tuple[float, float]:
    """Samples per second of fn() processing n samples: (CPU time based, wall time based)."""
    c, w = time.process_time(), time.perf_counter()
    fn()
    return n / max(time.process_time() - c, 1e-9), n / max(time.perf_counter() - w, 1e-9)


def bench_gwr(repeats: int) -> None:
    """Print GWR learning speed on a fresh map and on a map of about 300 neurons."""
    rng = np.random.default_rng(0)
    walk = person_walk(rng, 20000)
    cpu, wall, cpu_map, wall_map = [], [], [], []
    for _ in range(repeats):
        gwr = GWR()
        c, w = _rate(lambda: gwr.learn(walk), len(walk))
        cpu.append(c)
        wall.append(w)
        smap = SensorimotorMap()
        c, w = _rate(lambda: smap.learn_trajectory(walk), len(walk))
        cpu_map.append(c)
        wall_map.append(w)
    print(f"GWR alone, fresh map, 20,000-sample walk: {max(cpu):>8,.0f} samples/s CPU (best of {repeats}; "
          f"wall {max(wall):,.0f}); {gwr.graph.n_neurons} neurons, {gwr.graph.n_edges} edges at the end")
    print(f"GWR + action learning, same walk:        {max(cpu_map):>8,.0f} samples/s CPU "
          f"(wall {max(wall_map):,.0f}); {smap.actions.n_learned} transitions learned")
    # A map grown to about 300 neurons by a long walk, then 20,000 more samples.
    big = GWR()
    big.learn(person_walk(rng, 300000))
    more = person_walk(rng, 20000)
    n0 = big.graph.n_neurons
    c, w = _rate(lambda: big.learn(more), len(more))
    print(f"GWR alone on a map of {n0} neurons, 20,000 more samples: {c:>8,.0f} samples/s CPU (wall {w:,.0f}); "
          f"{big.graph.n_neurons} neurons after")


def grid_map(n: int, spacing: float = 15.0) -> SensorimotorMap:
    """A map of about n neurons on a jittered grid, 4-neighbour edges plus one diagonal, actions learned."""
    side = int(round(np.sqrt(n)))
    rng = np.random.default_rng(1)
    g = Graph(36, max(64, n))
    for j in range(side):
        for i in range(side):
            x, y = spacing * np.array([i, j]) + rng.normal(0.0, 2.0, 2)
            g.add_neuron(float(x), float(y), 0.09)
    for j in range(side):
        for i in range(side):
            k = j * side + i
            if i + 1 < side:
                g.add_edge(k, k + 1)
            if j + 1 < side:
                g.add_edge(k, k + side)
            if i + 1 < side and j + 1 < side:
                g.add_edge(k, k + side + 1)
    smap = SensorimotorMap(graph=g)
    for a, b in g.edges().tolist():
        for _ in range(5):
            smap.actions.learn_transition(a, b)
    return smap


def _time(fn, ticks: int) -> float:
    """CPU time of one fn() call, averaged over ``ticks`` calls, [ms]."""
    c = time.process_time()
    for _ in range(ticks):
        fn()
    return 1e3 * (time.process_time() - c) / ticks


def _wall(fn, ticks: int) -> float:
    """Median wall time of one fn() call over ``ticks`` calls, [ms]."""
    out = []
    for _ in range(ticks):
        t = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t)
    return 1e3 * statistics.median(out)


def bench_plan(ticks: int, sizes: tuple[int, ...] = (100, 1000, 10000)) -> None:
    """Print the time of one control tick (Reflex.step + SensorimotorMap.plan) and of the plan's parts."""
    print("control tick, CPU ms per tick (wall: median)   robot and person target: 5 hypotheses each")
    print(f"{'neurons':>8} {'edges':>7} {'tick':>7} {'wall':>7} {'reflex':>7} {'plan':>7} | {'Eq.1 s_r':>8} "
          f"{'Eq.27 m':>8} {'Eq.29-33':>8} {'Eq.34 q_d':>9} {'Eq.14 I':>8} {'DNF':>6}")
    rng = np.random.default_rng(2)
    for n in sizes:
        smap = grid_map(n)
        g = smap.graph
        pos = g.positions()
        lo, hi = pos.min(axis=0), pos.max(axis=0)
        robot = (lo + 0.1 * (hi - lo) + rng.normal(0, 3, (5, 2)), np.full(5, 0.2))
        target = PersonTarget(hi - 0.1 * (hi - lo) + rng.normal(0, 3, (5, 2)), np.full(5, 0.2))
        reflex = Reflex()
        clock = [0.0]

        def control_tick() -> None:
            clock[0] += CONTROL_PERIOD
            res = smap.plan(robot, target, 0.0)
            reflex.step(CLEAR_SONAR, clock[0], CONTROL_PERIOD, smap=smap, robot=robot, heading=0.0,
                        plan_reward=res.r, plan_t=clock[0])

        def reflex_tick() -> None:
            clock[0] += CONTROL_PERIOD
            reflex.step(CLEAR_SONAR, clock[0], CONTROL_PERIOD, smap=smap, robot=robot, heading=0.0)

        for _ in range(10):
            control_tick()
        tick = _time(control_tick, ticks)
        wall = _wall(control_tick, ticks)
        t_reflex = _time(reflex_tick, ticks)
        t_plan = _time(lambda: smap.plan(robot, target, 0.0), ticks)
        pc = smap.config.planning
        sigma = smap.planning_sigma
        e, c = g.edges(), g.weights()
        s_r = smap.robot_activity(robot, sigma=sigma)
        m = smap.goodness(target)
        r0 = reward.initial_reward(m, pc)
        r = reward.spread_reward(g.n_neurons, e, c, r0, pc.discount, pc.combine)
        q = reward.desired_next_state(e, c, s_r, r, pc.active_threshold, pc.exclude_alpha)
        inp = smap.actions.action_input(s_r, q, r)
        parts = [
            _time(lambda: smap.robot_activity(robot, sigma=sigma), ticks),
            _time(lambda: smap.goodness(target), ticks),
            _time(lambda: reward.spread_reward(g.n_neurons, e, c, reward.initial_reward(m, pc), pc.discount,
                                               pc.combine), ticks),
            _time(lambda: reward.desired_next_state(e, c, s_r, r, pc.active_threshold, pc.exclude_alpha), ticks),
            _time(lambda: smap.actions.action_input(s_r, q, r), ticks),
            _time(lambda: smap.dnf.step(inp), ticks),
        ]
        print(f"{g.n_neurons:>8} {g.n_edges:>7} {tick:>7.3f} {wall:>7.3f} {t_reflex:>7.3f} {t_plan:>7.3f} | "
              + " ".join(f"{p:>{w}.3f}" for p, w in zip(parts, (8, 8, 8, 9, 8, 6))))


def main() -> None:
    """Run both benchmarks and print the figures."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=3, help="repetitions of the GWR run (best is reported)")
    ap.add_argument("--ticks", type=int, default=200, help="control ticks timed per map size")
    ap.add_argument("--sizes", default="100,1000,10000", help="comma-separated map sizes, [neurons]")
    args = ap.parse_args()
    bench_gwr(args.repeats)
    bench_plan(args.ticks, tuple(int(v) for v in args.sizes.split(",")))


if __name__ == "__main__":
    main()

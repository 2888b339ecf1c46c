"""Benchmark of the sweep runner: throughput of 1 and 2 workers on a grid of short nao_bt.run cells.

    python benchmarks/bench_sweep.py [--cells 6] [--time 20] [--task learn_map] [--jobs 1 2] [--ray]

Each case runs the same grid (--cells seeds of --task with --time simulated seconds each on
worlds/home.yaml) into a fresh folder through nao_bt.experiment.sweep.run_sweep on the local process
pool (--ray: on a local Ray instance too) and prints cells per minute and simulated seconds per wall
second, the speed-up over the first --jobs value (goal: >= 1.8x with 2 workers on 2 cores), and the
cells' CPU time (rusage of the finished children, pool only), which does not depend on what else runs:
simulated seconds per CPU second is what one free core would give per worker; "cores used" is the
cells' CPU time over the wall time, "in flight" the cells' summed wall time over the sweep's (how
many ran at once). On a shared machine the wall clock also counts other processes' turns, so the
load average is printed with each case; with the kernel's autogroup scheduling
(/proc/sys/kernel/sched_autogroup_enabled = 1) the CPU is shared between sessions, so on a busy
machine the sweep's workers share one session's slice whatever their number.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import tempfile
import time
from pathlib import Path

from nao_bt.experiment.sweep import Cell, run_sweep
from nao_bt.paths import HOME_WORLD


def case(cells: list[Cell], jobs: int, ray: str | None) -> dict[str, float]:
    """Run the grid once into a fresh folder; return wall [s], children's CPU [s] and simulated seconds."""
    with tempfile.TemporaryDirectory(prefix="bench-sweep-") as tmp:
        ru0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        res = run_sweep(cells, Path(tmp), jobs=jobs, ray=ray, progress=False)
        wall = time.perf_counter() - t0
        ru1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        if res.failed:
            raise SystemExit(f"cells failed: {res.failed}: {json.dumps(res.state, indent=1)[:2000]}")
        sim = sum(json.loads((Path(tmp) / c.folder_name() / "metrics.json").read_text())["sim_time_s"] for c in cells)
        cell_wall = sum(rec["wall_s"] for rec in res.state.values())
    cpu = (ru1.ru_utime + ru1.ru_stime) - (ru0.ru_utime + ru0.ru_stime)
    return {"wall": wall, "cpu": cpu, "sim": sim, "in_flight": cell_wall / wall}


def main() -> None:
    """Run the cases and print the figures."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cells", type=int, default=6)
    ap.add_argument("--time", type=float, default=20.0, help="simulated seconds per cell")
    ap.add_argument("--task", default="learn_map")
    ap.add_argument("--jobs", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--ray", action="store_true", help="also run each case on a local Ray instance")
    args = ap.parse_args()
    cells = [Cell(world=HOME_WORLD, seed=s, task=args.task, time=args.time) for s in range(1, args.cells + 1)]
    print(f"grid: {args.cells} cells of {args.task} x {args.time:.0f} s simulated on worlds/home.yaml; "
          f"{os.cpu_count()} cores")
    print(f"{'backend':<8}{'workers':>8}{'wall [s]':>10}{'cells/min':>11}{'sim s/wall s':>14}{'speed-up':>10}"
          f"{'CPU s/cell':>12}{'sim s/CPU s':>13}{'cores used':>12}{'in flight':>11}{'load (1 min)':>14}")
    for backend in ["pool"] + (["ray"] if args.ray else []):
        base = None
        for jobs in args.jobs:
            load0 = os.getloadavg()[0]
            r = case(cells, jobs, "local" if backend == "ray" else None)
            load = (load0 + os.getloadavg()[0]) / 2
            base = r["wall"] if base is None else base
            speed = (base / r["wall"]) if base else float("nan")
            cpu = f"{r['cpu'] / len(cells):.1f}" if backend == "pool" else "n/a"
            per_cpu = f"{r['sim'] / r['cpu']:.1f}" if backend == "pool" else "n/a"
            used = f"{r['cpu'] / r['wall']:.2f}" if backend == "pool" else "n/a"
            print(f"{backend:<8}{jobs:>8}{r['wall']:>10.1f}{60 * len(cells) / r['wall']:>11.1f}"
                  f"{r['sim'] / r['wall']:>14.1f}{speed:>9.2f}x{cpu:>12}{per_cpu:>13}{used:>12}{r['in_flight']:>11.2f}{load:>14.1f}")


if __name__ == "__main__":
    main()

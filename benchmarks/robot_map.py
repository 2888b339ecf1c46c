"""The person's map, the robot's own map and the combined one on one world: runs, table and coverage figure.

    PYTHONPATH=. python benchmarks/robot_map.py --seeds 1 2 --root /tmp/robot_map \
        --figure docs/figures/robot_map_coverage.png

Per seed, one at a time (``python -m nao_bt.run`` in a subprocess; a run whose metrics.json exists is
kept): learn_map for 240 s (the person's map), explore_map from an empty map (the robot's map) and
explore_map from the person's map (the combined one), then go_to_person (4 trials) and the narrow-path
trials on each of the three saved maps. Prints the comparison tables (markdown, for docs/robot_map.md;
the share of the robot's floor within one sigma of a neuron is measured on the saved maps) and draws the
coverage of the person's free floor over the learning time.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

from nao_bt.experiment.map_comparison import (MAPS, comparison_table, coverage_series, load_runs, near_coverage,
                                              per_seed_table, run_commands)
from nao_bt.experiment.plots import plot_coverage_over_time


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--root", type=Path, required=True, help="folder for the runs (one subfolder per seed)")
    ap.add_argument("--world", default="worlds/home.yaml")
    ap.add_argument("--figure", type=Path, default=None, help="PNG of the coverage over time")
    ap.add_argument("--no-run", action="store_true", help="only read the runs that exist")
    args = ap.parse_args()
    for seed in args.seeds:
        folder = args.root / f"s{seed}"
        for sub, argv in run_commands(seed, folder, args.world):
            out = folder / sub
            if args.no_run or (out / "metrics.json").exists():
                continue
            t0 = time.time()
            cmd = [sys.executable, "-m", "nao_bt.run", *argv, "--out", str(out)]
            print(" ".join(cmd), flush=True)
            rc = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL).returncode
            print(f"  exit {rc}, {time.time() - t0:.0f} s wall", flush=True)
    runs = load_runs(args.root, args.seeds)
    print(comparison_table(runs, near_coverage(args.root, sorted(runs), args.world)))
    print(per_seed_table(runs))
    if args.figure is not None:
        series = {label: coverage_series(runs, m) for m, label in MAPS.items()}
        plot_coverage_over_time(args.figure, series, f"{args.world}: map coverage while learning, seeds "
                                + ", ".join(map(str, sorted(runs))))
        print(f"wrote {args.figure}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""A fast screen of the ablation without the simulator: each navigation departure switched, on the point robot.

    PYTHONPATH=. python benchmarks/ablation_screen.py [--walks 8 9] [--pairs 30] [--ticks 600]
        [--out docs/ablation_screen.md]

The departures of ``preset_departures()`` whose section the point robot of bench_point_robot.py exercises
(action learning, the DNF, planning: Eqs. 14-34 without obstacles) are switched one at a time: each back to its
printed value from tuned, and each forward to its tuned value from paper; the DNF's five values also as one set
(they were chosen together). Every variant learns its map from each synthetic person walk of ``--walks`` (rng
seeds) and drives ``--pairs`` start/goal pairs on it (pair seed = walk seed), so each variant has
len(walks) x pairs trials. Prints and writes a markdown table: success with count and 95 % Wilson interval, the
difference to its base, whether the intervals are disjoint, the median ticks of the successes over the straight
line and the median heading error. The obstacle and appearance departures are not exercised here (no sonar, no
images); the simulator ablation (python -m nao_bt.results --ablation) measures those.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
from bench_model import person_walk
from bench_point_robot import run_pairs

from nao_bt.experiment.sweep.tables import markdown_table, rate_text, wilson
from nao_bt.io import atomic_write_text
from nao_bt.model.config import MapConfig
from nao_bt.model.presets import Departure, load_model_config, preset_departures
from nao_bt.model.sensorimotor_map import SensorimotorMap

#: MapConfig sections the point robot exercises.
SCREENED: tuple[str, ...] = ("action", "dnf", "planning")


def switched(config: MapConfig, departures: list[Departure], to: str) -> MapConfig:
    """The configuration with each departure's field set to its ``to`` ('paper' or 'tuned') value."""
    for d in departures:
        sec = getattr(config, d.section)
        config = replace(config, **{d.section: replace(sec, **{d.field: d.paper_value if to == "paper"
                                                                else d.tuned_value})})
    return config


def measure(config: MapConfig, walks: list[int], pairs: int, ticks: int) -> dict[str, float]:
    """Success count, trials, median ticks ratio and heading error over every walk's map."""
    ok, ratios, errors = 0, [], []
    for w in walks:
        smap = SensorimotorMap(config)
        smap.learn_trajectory(person_walk(np.random.default_rng(w), 20000))
        r = run_pairs(smap, pairs, ticks, w)
        ok += int(r["ok"])
        ratios.append(r["ratio"])
        errors.append(r["error_deg"])
    return {"ok": ok, "n": pairs * len(walks), "ratio": float(np.nanmedian(ratios)),
            "error_deg": float(np.nanmedian(errors))}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--walks", type=int, nargs="+", default=[8, 9], help="rng seeds of the synthetic walks")
    ap.add_argument("--pairs", type=int, default=30, help="start/goal pairs per walk's map")
    ap.add_argument("--ticks", type=int, default=600)
    ap.add_argument("--out", type=Path, default=None, help="markdown file for the table")
    args = ap.parse_args()
    deps = [d for d in preset_departures() if d.section in SCREENED]
    bases = {name: load_model_config(name)[0] for name in ("tuned", "paper")}
    variants: list[tuple[str, str, MapConfig]] = [("tuned", "tuned", bases["tuned"]), ("paper", "paper", bases["paper"])]
    for base, to in (("tuned", "paper"), ("paper", "tuned")):
        arrow = "printed" if to == "paper" else "tuned"
        for d in deps:
            variants.append((base, f"{base}, {d.section}.{d.field} {arrow} ({d.paper_value if to == 'paper' else d.tuned_value})",
                             switched(bases[base], [d], to)))
        dnf = [d for d in deps if d.section == "dnf"]
        variants.append((base, f"{base}, the DNF's {len(dnf)} values {arrow} together", switched(bases[base], dnf, to)))
    rows, base_fig = [], {}
    t0 = time.perf_counter()
    for base, label, cfg in variants:
        fig = measure(cfg, args.walks, args.pairs, args.ticks)
        if label == base:
            base_fig[base] = fig
        ref = base_fig[base]
        lo, hi = wilson(fig["ok"], fig["n"])
        rlo, rhi = wilson(ref["ok"], ref["n"])
        delta = 100 * (fig["ok"] / fig["n"] - ref["ok"] / ref["n"])
        disjoint = "yes" if (hi < rlo or lo > rhi) else "no"
        row = [label, rate_text(fig["ok"], fig["n"]), "" if label == base else f"{delta:+.0f} points",
               "" if label == base else disjoint, f"{fig['ratio']:.2f}", f"{fig['error_deg']:.0f}"]
        rows.append(row)
        print(" | ".join(row), f"({time.perf_counter() - t0:.0f} s)", flush=True)
    head = ["variant", "reached [95 % CI]", "difference to its base", "intervals disjoint",
            "median ticks / straight line", "median heading error [deg]"]
    lines = markdown_table(head, rows)
    cmd = (f"PYTHONPATH=. python benchmarks/ablation_screen.py --walks {' '.join(map(str, args.walks))} "
           f"--pairs {args.pairs} --ticks {args.ticks}")
    text = "\n".join(lines) + f"\n\nCommand: `{cmd}` ({time.perf_counter() - t0:.0f} s).\n"
    print(text)
    if args.out is not None:
        atomic_write_text(args.out, text)


if __name__ == "__main__":
    main()

"""learn_map on every world: coverage and growth over watch time (Fig. 5E-G), time to 95 % coverage, what the stop rules give.

    PYTHONPATH=. python benchmarks/map_learning.py --root /tmp/map_learning --seeds 1 2 3 \
        --figure docs/figures/map_learning.png

Per world and seed, one at a time (``python -m nao_bt.run`` in a subprocess, ``nice``; a run whose
metrics.json exists is kept): learn_map for ``--time`` seconds with the stop rule off
(``person_learning.stop_rule = budget``), so the whole curve is recorded; the learn_map leaf still
records when each stop rule would have ended learning (``stop_rule_met`` events). Prints a markdown
table per run (watch time to the first coverage sample >= 95 %, coverage at 150 s and 240 s, and per
rule the watch time, coverage and neurons where it fires) and the mean with its 95 % interval, and draws
coverage, neurons and edges over watch time for every run.
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
from pathlib import Path
from typing import Any

from nao_bt.experiment.plots import plot_map_growth
from nao_bt.experiment.sweep.tables import mean_ci

RULES = ("insertions", "track", "visited")


def run_figures(folder: Path, target: float = 0.95) -> dict[str, Any]:
    """The figures of one learn_map run folder (metrics.json, events.json)."""
    metrics = json.loads((folder / "metrics.json").read_text())
    samples = metrics["map"]["coverage_over_time"]
    events = json.loads((folder / "events.json").read_text())

    def at(t: float) -> dict[str, Any]:
        """The last sample at or before watch time t."""
        before = [s for s in samples if s["t"] <= t + 1e-6]
        return before[-1] if before else samples[0]

    reach = next((s["t"] for s in samples if s["coverage"] >= target), math.nan)
    row: dict[str, Any] = {"t95": reach, "c150": at(150.0)["coverage"], "c240": at(240.0)["coverage"],
                           "final": samples[-1], "samples": samples}
    for rule in RULES:
        met = [e for e in events if e.get("event") == "stop_rule_met" and e.get("rule") == rule]
        t = float(met[0]["watch_s"]) if met else math.nan
        row[rule] = {"t": t, "coverage": at(t)["coverage"] if met else math.nan,
                     "neurons": int(met[0]["neurons"]) if met else 0}
    return row


def explore_table(roots: list[Path]) -> None:
    """Print neurons with views, explore time and look-arounds per world and seed, one column group per root."""
    names = sorted({d.name for r in roots for d in r.iterdir() if (d / "metrics.json").exists()})
    print("| run | " + " | ".join(f"{r.name}: with views, time, look-arounds, done" for r in roots) + " |")
    print("|---|" + "---|" * len(roots))
    totals = {r: [0, 0, [], 0] for r in roots}
    for name in names:
        cells = []
        for r in roots:
            f = r / name / "metrics.json"
            if not f.exists():
                cells.append("-")
                continue
            e = json.loads(f.read_text())["extra"]["explore"]
            done = "done" if e["finished"] else "cap"
            cells.append(f"{e['neurons_with_appearance']}/{e['neurons']}, {e['time_s']:.0f} s, {e['look_arounds']}, {done}")
            t = totals[r]
            t[0] += e["neurons_with_appearance"]
            t[1] += e["neurons"]
            t[2].append(float(e["time_s"]))
            t[3] += 1
        print(f"| {name} | " + " | ".join(cells) + " |")
    parts = []
    for r, (have, n, times, k) in totals.items():
        m, h, _ = mean_ci(times)
        parts.append(f"{r.name}: {have}/{n} neurons with views ({100 * have / max(n, 1):.0f} %), explore time "
                     f"{m:.0f} +- {h:.0f} s (mean, 95 % t interval, {k} runs)")
        print("; ".join(parts[-1:]))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--root", type=Path, required=True, help="folder for the runs (<world>_s<seed> each)")
    ap.add_argument("--worlds", nargs="+", default=["worlds/home.yaml", "worlds/flat.yaml", "worlds/loft.yaml"])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--time", type=float, default=600.0, help="watch time of each run, [s] simulated")
    ap.add_argument("--figure", type=Path, default=None, help="PNG of coverage, neurons and edges over watch time")
    ap.add_argument("--no-run", action="store_true", help="only read the runs that exist")
    ap.add_argument("--explore", type=Path, nargs="+", default=None, metavar="ROOT",
                    help="instead: tabulate explore runs, one folder of <world>_s<seed> runs per label (e.g. the "
                         "seen rule's and the views rule's); nothing is run")
    args = ap.parse_args()
    if args.explore:
        explore_table(args.explore)
        return 0
    rows: dict[str, dict[str, Any]] = {}
    for world in args.worlds:
        for seed in args.seeds:
            out = args.root / f"{Path(world).stem}_s{seed}"
            if not args.no_run and not (out / "metrics.json").exists():
                cmd = ["nice", "-n", "5", sys.executable, "-m", "nao_bt.run", world, "--task", "learn_map",
                       "--time", str(args.time), "--seed", str(seed), "--out", str(out),
                       "--model-override", '{"person_learning": {"stop_rule": "budget"}}']
                print(" ".join(cmd), file=sys.stderr)
                subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
            if (out / "metrics.json").exists():
                rows[out.name] = run_figures(out)
    print("| run | to 95 % [s] | at 150 s | at 240 s | at the end | insertions rule: s, coverage, neurons "
          "| track rule | visited rule |")
    print("|---|---|---|---|---|---|---|---|")
    for name, r in rows.items():
        f = r["final"]
        cells = [f"{r[k]['t']:.0f} s, {100 * r[k]['coverage']:.1f} %, {r[k]['neurons']}"
                 if math.isfinite(r[k]["t"]) else "never" for k in RULES]
        print(f"| {name} | {r['t95']:.0f} | {100 * r['c150']:.1f} % | {100 * r['c240']:.1f} % | "
              f"{100 * f['coverage']:.1f} % ({f['neurons']} neurons, {f['t']:.0f} s) | " + " | ".join(cells) + " |")
    for world in args.worlds:
        mine = [r for n, r in rows.items() if n.startswith(Path(world).stem + "_s")]
        if not mine:
            continue
        parts = [f"to 95 %: {m:.0f} +- {h:.0f} s" for m, h, _ in [mean_ci(r["t95"] for r in mine)]]
        for rule in RULES:
            mt, ht, _ = mean_ci(r[rule]["t"] for r in mine)
            mc, hc, k = mean_ci(r[rule]["coverage"] for r in mine)
            parts.append(f"{rule}: {mt:.0f} +- {ht:.0f} s, {100 * mc:.1f} +- {100 * hc:.1f} % (n = {k})")
        print(f"{Path(world).stem} (mean, 95 % t interval, {len(mine)} seeds): " + "; ".join(parts))
    if args.figure is not None and rows:
        plot_map_growth(args.figure, {n: r["samples"] for n, r in rows.items()},
                        stops={n: r["visited"]["t"] for n, r in rows.items()},
                        title="learn_map with the stop rule off (Fig. 5E-G as curves); v: where the visited rule fires")
        print(f"wrote {args.figure}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

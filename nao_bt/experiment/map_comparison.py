"""The person's map, the robot's own map and the combined one, compared from their runs' metrics.json."""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from nao_bt.experiment.sweep.tables import mean_ci, wilson

#: The three maps: folder name -> what it is.
MAPS: dict[str, str] = {
    "person": "person's map (learn_map, 240 s)",
    "robot": "robot's map (explore_map)",
    "combined": "combined (person's map, then explore_map)",
}


def run_commands(seed: int, folder: Path, world: str = "worlds/home.yaml") -> list[tuple[str, list[str]]]:
    """The runs of one seed, in order: (output subfolder, nao_bt.run arguments).

    Args:
        seed: the run's seed.
        folder: the seed's output folder (maps are read back from it).
        world: the world file.

    Returns:
        The person's map, the robot's map, the combined map, then go_to_person (4 trials) and the
        narrow-path trials on each map.
    """
    out: list[tuple[str, list[str]]] = [
        ("person", [world, "--task", "learn_map", "--time", "240", "--seed", str(seed)]),
        ("robot", [world, "--task", "explore_map", "--time", "900", "--seed", str(seed)]),
        ("combined", [world, "--task", "explore_map", "--time", "900", "--seed", str(seed),
                      "--map", str(folder / "person" / "map.npz")]),
    ]
    for m in MAPS:
        mp = str(folder / m / "map.npz")
        out.append((f"gtp_{m}", [world, "--task", "go_to_person", "--person-trials", "4", "--seed", str(seed),
                                 "--map", mp]))
        out.append((f"np_{m}", [world, "--task", "narrow_path", "--seed", str(seed), "--map", mp]))
    return out


def load_runs(root: Path, seeds: Sequence[int]) -> dict[int, dict[str, dict[str, Any]]]:
    """Every finished run's metrics.json: seed -> subfolder -> metrics (missing runs left out)."""
    runs: dict[int, dict[str, dict[str, Any]]] = {}
    for s in seeds:
        for sub in sorted((root / f"s{s}").glob("*/metrics.json")):
            runs.setdefault(s, {})[sub.parent.name] = json.loads(sub.read_text(encoding="utf-8"))
    return runs


def near_coverage(root: Path, seeds: Sequence[int], world_path: str | Path, sigmas: float = 1.0
                  ) -> dict[tuple[int, str], float]:
    """Share of the robot's free floor within ``sigmas`` GWR sigmas of a neuron, for each saved map.

    Args:
        root: the runs' folder (root/s<seed>/<map>/map.npz).
        seeds: the seeds.
        world_path: the world file the maps were learned in (built once, seed 0, for its floor and camera).
        sigmas: the radius, [GWRConfig.sigma].

    Returns:
        (seed, map) -> fraction, [1], for the maps that exist.
    """
    from nao_bt.experiment.trial_scoring import map_coverage
    from nao_bt.model.persistence import load_map
    from nao_bt.sim.loader import load_world
    from nao_bt.sim.world import World

    out: dict[tuple[int, str], float] = {}
    with World(load_world(Path(world_path)), seed=0) as world:
        for s in seeds:
            for m in MAPS:
                f = root / f"s{s}" / m / "map.npz"
                if f.is_file():
                    out[(s, m)] = map_coverage(world, load_map(f), "robot", sigmas)
    return out


def coverage_series(runs: Mapping[int, Mapping[str, Mapping[str, Any]]], which: str) -> dict[int, np.ndarray]:
    """Coverage of the person's free floor over time for one map: seed -> rows (t [s], coverage [1], neurons).

    The combined map's learning starts with the person's (t from 0) and goes on with the robot's
    walking, its times shifted by the person's learning time.
    """
    out: dict[int, np.ndarray] = {}
    for s, r in runs.items():
        rows: list[tuple[float, float, float]] = []
        if which in ("person", "combined") and "person" in r:
            rows += [(x["t"], x["coverage"], x["neurons"]) for x in r["person"]["map"].get("coverage_over_time", [])]
        if which in ("robot", "combined") and which in r:
            t0 = rows[-1][0] if rows else 0.0
            rows += [(t0 + x["t"], x["coverage"], x["neurons"])
                     for x in r[which]["extra"]["explore_map"]["coverage_over_time"]]
        if rows and (which != "combined" or "combined" in r):
            out[s] = np.array(rows, dtype=float)
    return out


def _learned(r: Mapping[str, Any], which: str) -> dict[str, Any]:
    """What the map-making run of ``which`` reported (learn_map's map figures, or explore_map's)."""
    return r[which]["map"] if which == "person" else r[which]["extra"]["explore_map"]


def _pct(k: int, n: int) -> str:
    if n == 0:
        return "n/a"
    lo, hi = wilson(k, n)
    return f"{k}/{n} ({100 * k / n:.0f} %, {100 * lo:.0f}-{100 * hi:.0f} %)"


def _mean(values: Sequence[float], spec: str = ".2f") -> str:
    m, h, n = mean_ci(values)
    if n == 0:
        return "n/a"
    return f"{m:{spec}}" + ("" if not math.isfinite(h) else f" ± {h:{spec}}")


def comparison_table(runs: Mapping[int, Mapping[str, Mapping[str, Any]]],
                     near: Mapping[tuple[int, str], float] | None = None) -> str:
    """Markdown: per map, what was learned (over seeds) and how it navigates (go_to_person, narrow path).

    Rates carry their trial counts and 95 % Wilson intervals, means their 95 % t intervals over
    seeds (map figures) or trials (SPL, times). ``near`` (near_coverage) adds the share of the
    robot's floor within one sigma of a neuron.
    """
    near = near or {}
    head = ["| map | seeds | neurons | edges | learning time [s] | stopped growing | coverage (person's floor) "
            "| coverage (robot's floor) | robot's floor within sigma | go_to_person success | go_to_person SPL | narrow path reached "
            "| narrow path time [s] | narrow path end distance [m] | narrow path reflex activations per trial "
            "| narrow path trial 1 reached |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    lines = list(head)
    for m, label in MAPS.items():
        have = [r for r in runs.values() if m in r]
        if not have:
            continue
        lm = [_learned(r, m) for r in have]
        robot_cov = [x.get("robot_coverage", x.get("coverage_over_time", [{}])[-1].get("robot_coverage", math.nan))
                     for x in lm]
        stopped = sum(bool(x.get("stopped_growing")) for x in lm)
        learn_t = [x["watch_time_s"] for x in lm]
        if m == "combined":
            learn_t = [r["person"]["map"]["watch_time_s"] + x["watch_time_s"] for r, x in zip(have, lm)]
        gtp = [t for r in runs.values() for t in r.get(f"gtp_{m}", {}).get("trials", [])
               if t["task"] == "go_to_person"]
        nps = [t for r in runs.values() for t in r.get(f"np_{m}", {}).get("trials", []) if t["task"] == "narrow_path"]
        first = [[t for t in r[f"np_{m}"]["trials"] if t["task"] == "narrow_path"][0] for r in runs.values()
                 if f"np_{m}" in r and r[f"np_{m}"]["trials"]]
        lines.append(
            f"| {label} | {len(have)} | {_mean([x['neurons'] for x in lm], '.0f')} | "
            f"{_mean([x['edges'] for x in lm], '.0f')} | {_mean(learn_t, '.0f')} | {stopped}/{len(lm)} | "
            f"{_mean([100 * x['coverage'] for x in lm], '.0f')} % | {_mean([100 * c for c in robot_cov], '.0f')} % | "
            f"{_mean([100 * v for (_, mm), v in near.items() if mm == m], '.0f')} % | "
            f"{_pct(sum(bool(t['success']) for t in gtp), len(gtp))} | {_mean([t['spl'] for t in gtp])} | "
            f"{_pct(sum(bool(t['success']) for t in nps), len(nps))} | "
            f"{_mean([t['time_to_goal'] for t in nps if t['success']], '.0f')} | "
            f"{_mean([t['final_distance'] for t in nps])} | {_mean([t['reflex_activations'] for t in nps], '.0f')} | "
            f"{_pct(sum(bool(t['success']) for t in first), len(first))} |")
    return "\n".join(lines) + "\n"


def per_seed_table(runs: Mapping[int, Mapping[str, Mapping[str, Any]]]) -> str:
    """Markdown: per seed and map, neurons, coverage, go_to_person successes and each narrow-path trial."""
    lines = ["| seed | map | neurons | coverage | go_to_person | narrow path trials: time, or how it ended "
             "(reflex activations) |",
             "|---|---|---|---|---|---|"]
    for s in sorted(runs):
        r = runs[s]
        for m in MAPS:
            if m not in r:
                continue
            x = _learned(r, m)
            gtp = [t for t in r.get(f"gtp_{m}", {}).get("trials", []) if t["task"] == "go_to_person"]
            nps = [t for t in r.get(f"np_{m}", {}).get("trials", []) if t["task"] == "narrow_path"]
            cells = ", ".join((f"{t['time_to_goal']:.0f} s" if t["success"] else
                               f"no: {t['time_to_goal']:.0f} s, {t['final_distance']:.2f} m left")
                              + f" ({t['reflex_activations']})" for t in nps) or "n/a"
            g = f"{sum(bool(t['success']) for t in gtp)}/{len(gtp)}" if gtp else "n/a"
            lines.append(f"| {s} | {m} | {x['neurons']} | {100 * x['coverage']:.0f} % | {g} | {cells} |")
    return "\n".join(lines) + "\n"

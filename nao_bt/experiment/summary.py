"""docs/results.md from each seed's metrics (the seeds are run by nao_bt.results through the sweep runner)."""

from __future__ import annotations

import math
import os
import subprocess
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from nao_bt.experiment.trial_scoring import PERSON_SUCCESS_M
from nao_bt.paths import ROOT


def _mean(values: Sequence[float]) -> float:
    v = [x for x in values if x is not None and math.isfinite(x)]
    return float(np.mean(v)) if v else math.nan


def _fmt(x: float, spec: str = ".2f") -> str:
    return "n/a" if x is None or not math.isfinite(x) else format(x, spec)


def _world_name(path: Any) -> str:
    """A world path as the reader would type it: relative to the repository when it lies in a checkout."""
    p = Path(str(path))
    parts = p.parts
    return str(Path(*parts[parts.index("worlds"):])) if "worlds" in parts else str(path)


def summarize(runs: dict[int, dict[str, Any]], walls: dict[int, float] | None = None,
              provenance: str | None = None) -> str:
    """docs/results.md's text from each seed's metrics.json.

    Args:
        runs: seed -> parsed metrics.json.
        walls: seed -> wall time of that seed's whole protocol run, [s]; None leaves the table out.
        provenance: a line saying when, at which commit and how the runs were made; None leaves it out.

    Returns:
        Markdown.
    """
    seeds = sorted(runs)
    out = ["# Results", "",
           f"The paper's protocol on `{_world_name(runs[seeds[0]].get('world'))}`, seeds "
           f"{', '.join(map(str, seeds))}. Written by `python -m nao_bt.results` (see the end of this page for "
           "the exact command).", ""]
    if provenance:
        out += [provenance, ""]
    out += ["## Map learning (watching the person)", "",
            "| seed | neurons | edges | coverage of the free floor | watch time [s] |", "|---|---|---|---|---|"]
    for s in seeds:
        m = runs[s].get("map", {})
        out.append(f"| {s} | {m.get('neurons')} | {m.get('edges')} | {100 * m.get('coverage', 0):.0f} % "
                   f"| {m.get('watch_time_s')} |")
    trials = [(s, t) for s in seeds for t in runs[s].get("trials", [])]

    def group(prefix: str) -> list[dict[str, Any]]:
        return [t for _, t in trials if t["task"] == prefix or t["task"].startswith(prefix + ":")]

    gp = group("go_to_person")
    out += ["", "## go_to_person", "",
            f"{len(gp)} trials from random starts; success = stopped with the torso centre within "
            f"{PERSON_SUCCESS_M} m of the person's centre (0.5 m from the person's body edge, counted as a "
            "0.25 m radius: the sonar reflex keeps the robot about 0.55 m from the person's centre).", "",
            "| trials | success | mean SPL | mean SoftSPL | mean time [s] | reflex activations | collisions |",
            "|---|---|---|---|---|---|---|",
            f"| {len(gp)} | {100 * _mean([t['success'] for t in gp]):.0f} % | {_fmt(_mean([t['spl'] for t in gp]))} "
            f"| {_fmt(_mean([t['soft_spl'] for t in gp]))} | {_fmt(_mean([t['time_to_goal'] for t in gp]), '.1f')} "
            f"| {sum(t['reflex_activations'] for t in gp)} | {sum(t['collisions'] for t in gp)} |"]
    if len(seeds) > 1 and gp:
        out += ["", "Per seed (each seed learns its own map):", "", "| seed | trials | success | mean SPL |",
                "|---|---|---|---|"]
        for s in seeds:
            ts = [t for t in runs[s].get("trials", []) if t["task"] == "go_to_person"]
            if ts:
                out.append(f"| {s} | {len(ts)} | {sum(bool(t['success']) for t in ts)}/{len(ts)} "
                           f"| {_fmt(_mean([t['spl'] for t in ts]))} |")
    fo = group("find_object")
    names = sorted({t["task"].split(":", 1)[1] for t in fo})
    out += ["", "## find_object (the paper's Figure 6B)", "",
            "Success = the target node (highest initial reward) lies within 30 px of the object.", "",
            "| object | trials | success |", "|---|---|---|"]
    for n in names:
        ts = [t for t in fo if t["task"] == f"find_object:{n}"]
        out.append(f"| {n} | {len(ts)} | {100 * _mean([t['success'] for t in ts]):.0f} % |")
    out += ["", "## Narrow path (the paper's Figures 7 and 8B)", "",
            "Time to the person behind the 25 cm gap between sofa and tea table, trial by trial from the same "
            "start, and a shortest-path oracle with ground truth (the paper's manual control).", "",
            "A trial that did not reach the person shows how it ended: the time it used and how far from the person "
            "it was left. Reflex activations per trial in brackets.", "",
            "| seed | trial 1 [s] | trial 2 [s] | trial 3 [s] | oracle [s] |", "|---|---|---|---|---|"]
    for s in seeds:
        npx = runs[s].get("extra", {}).get("narrow_path", {})
        nts = [t for t in runs[s].get("trials", []) if t["task"] == "narrow_path"]
        if isinstance(npx, dict) and (nts or npx):
            cells = [_narrow_cell(t) for t in nts] or [_fmt(x, ".1f") for x in npx.get("trial_times_s", [])]
            cells += [""] * max(0, 3 - len(cells))
            out.append(f"| {s} | {' | '.join(cells)} | {_fmt(npx.get('oracle_time_s', math.nan), '.1f')} |")
    out += ["", "## follow_person", "",
            "Mean distance from the robot's torso to the person's centre while the person walks for the duration; "
            "*standing* is the same mean for a robot that stays at its start (same walk of the person).", "",
            "| seed | person leads | mean distance [m] | standing [m] | max distance [m] | person speed [m/s] "
            "| robot speed [m/s] | duration [s] |", "|---|---|---|---|---|---|---|---|"]
    for s in seeds:
        f = runs[s].get("follow", {})
        if f:
            lead = {True: "yes", False: "no"}.get(f.get("person_leads"), "n/a")
            out.append(f"| {s} | {lead} | {_fmt(f.get('mean_distance_m', math.nan))} "
                       f"| {_fmt(f.get('standing_baseline_m', math.nan))} | {_fmt(f.get('max_distance_m', math.nan))} "
                       f"| {_fmt(f.get('person_speed_mps', math.nan))} | {_fmt(f.get('robot_speed_mps', math.nan))} "
                       f"| {_fmt(f.get('duration_s', math.nan), '.0f')} |")
    if walls:
        out += ["", "## Run time", "",
                "Wall time of each seed's whole default protocol (learn, explore, go_to_person, find_object, "
                "narrow path, follow_person), with the simulated time it covered.", "",
                "| seed | wall [min] | simulated [min] |", "|---|---|---|"]
        for s in seeds:
            if s in walls:
                out.append(f"| {s} | {walls[s] / 60:.1f} | {_fmt(runs[s].get('sim_time_s', math.nan) / 60, '.1f')} |")
    out += versions_section(runs)
    return "\n".join(out) + "\n"


def versions_section(runs: dict[int, dict[str, Any]]) -> list[str]:
    """Markdown lines declaring the Python and package versions the runs were measured with.

    The versions come from each run's metrics.json (config.versions, read with importlib.metadata by
    the process that measured); runs without them fall back to this environment's
    (run_config.package_versions). A package whose version differs between seeds lists each.

    Args:
        runs: seed -> parsed metrics.json.

    Returns:
        The section's lines (heading, sentence, table).
    """
    from nao_bt.experiment.run_config import package_versions

    recorded = {s: (r.get("config") or {}).get("versions") for s, r in runs.items()}
    missing = [s for s, v in recorded.items() if not v]
    here = package_versions() if missing else {}
    per_seed = {s: v or here for s, v in recorded.items()}
    names = list(dict.fromkeys(k for v in per_seed.values() for k in v))
    source = ("as each run's metrics.json records them (config.versions, read with importlib.metadata)"
              if not missing else f"read with importlib.metadata in the environment that wrote this page (the runs "
              f"of seed(s) {', '.join(map(str, sorted(missing)))} recorded none)")
    out = ["", "## Versions", "", f"The results were measured with these versions, {source}:", "",
           "| package | version |", "|---|---|"]
    for name in names:
        found = sorted({str(v.get(name) or "n/a") for v in per_seed.values()})
        out.append(f"| {name} | {', '.join(found) if len(found) > 1 else found[0]} |")
    return out


def _narrow_cell(t: dict[str, Any]) -> str:
    """One narrow-path trial: its time, or how it ended when it did not reach the person; reflex count."""
    flex = f" ({t.get('reflex_activations', 0)})"
    if t.get("success"):
        return _fmt(t.get("time_to_goal", math.nan), ".1f") + flex
    return (f"not reached: {_fmt(t.get('time_to_goal', math.nan), '.0f')} s, "
            f"{_fmt(t.get('final_distance', math.nan))} m left" + flex)


def provenance(jobs: int) -> str:
    """When and at which commit the runs were made, and how many ran at once."""
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True,
                                text=True, timeout=10).stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        commit = "unknown"
    return (f"Measured on {time.strftime('%Y-%m-%d')} at commit {commit}, {jobs} seed(s) at a time on a machine "
            f"with {os.cpu_count()} CPU cores.")

"""docs/results.md from each preset's and seed's metrics (run by nao_bt.results through the sweep runner)."""

from __future__ import annotations

import math
import os
import subprocess
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from nao_bt.experiment.config import ProtocolConfig
from nao_bt.experiment.narrow_page import narrow_section
from nao_bt.experiment.object_finding import OBJECT_APPROACH_TIME_S, OBJECT_FLOOR_RADIUS_M
from nao_bt.experiment.protocol import PERSON_MIN_CLEARANCE_M, START_MIN_CLEARANCE_M
from nao_bt.experiment.sweep.tables import markdown_table as _table
from nao_bt.experiment.sweep.tables import mean_text, rate_text
from nao_bt.experiment.sweep.tables import number_text as _fmt
from nao_bt.experiment.targets import targets_table
from nao_bt.experiment.trial_scoring import OBJECT_NODE_RADIUS_PX, PERSON_SUCCESS_M
from nao_bt.paths import ROOT
from nao_bt.sim.occupancy import ROBOT_CLEARANCE

#: Runs of the page: preset label -> seed -> parsed metrics.json.
Runs = Mapping[str, Mapping[int, Mapping[str, Any]]]
#: What each preset means, for the page's first lines.
PRESET_MEANING: dict[str, str] = {
    "paper": "every equation and value as printed (Tables A1-A3)",
    "tuned": "our departures from the printed model (docs/model.md)",
}
#: The follow trees: metrics.json key -> (task, what it is).
FOLLOW_TREES: tuple[tuple[str, str, str], ...] = (
    ("follow", "follow_person", "the paper's: NavigateDNF re-planned every tick, the sonar reflex over it"),
    ("follow_steer", "follow_person_steer", "ours: SteerToPerson first, NavigateDNF when it cannot"),
)


def _mean(values: Sequence[float]) -> float:
    v = [x for x in values if x is not None and math.isfinite(x)]
    return float(np.mean(v)) if v else math.nan


def _world_name(path: Any) -> str:
    """A world path as the reader would type it: relative to the repository when it lies in a checkout."""
    p = Path(str(path))
    parts = p.parts
    return str(Path(*parts[parts.index("worlds"):])) if "worlds" in parts else str(path)


def _trials(runs: Mapping[int, Mapping[str, Any]], task: str) -> list[Mapping[str, Any]]:
    """The trials of one experiment over every seed: task ``task`` or ``task:...`` (find_object:book)."""
    return [t for s in sorted(runs) for t in runs[s].get("trials", [])
            if t["task"] == task or t["task"].startswith(task + ":")]


def _rate(ts: Sequence[Mapping[str, Any]]) -> str:
    return rate_text(sum(bool(t.get("success")) for t in ts), len(ts))


def _min_start_distance(runs: Runs) -> float:
    """min_start_distance as the runs recorded it (config.protocol), else the default."""
    for by_seed in runs.values():
        for m in by_seed.values():
            v = ((m.get("config") or {}).get("protocol") or {}).get("min_start_distance")
            if v is not None:
                return float(v)
    return ProtocolConfig().min_start_distance


def summarize(runs: Runs, walls: Mapping[str, Mapping[int, float]] | None = None,
              provenance: str | None = None) -> str:
    """docs/results.md's text for one world: one column per model preset for every experiment.

    Args:
        runs: preset label -> seed -> parsed metrics.json (columns in this order).
        walls: preset label -> seed -> wall time of that run, [s]; None leaves the table out.
        provenance: a line saying when, at which commit and how the runs were made; None leaves it out.

    Returns:
        Markdown.
    """
    world = _world_of(runs)
    return summarize_worlds({world: runs}, {world: walls} if walls else None, provenance)


def summarize_worlds(by_world: Mapping[str, Runs], walls: Mapping[str, Mapping[str, Mapping[int, float]]] | None = None,
                     provenance: str | None = None, command_wall_s: float | None = None,
                     sections: Mapping[str, Sequence[str]] | None = None) -> str:
    """docs/results.md's text for one or several worlds: the targets first, then every experiment per world.

    Args:
        by_world: world label -> preset label -> seed -> parsed metrics.json.
        walls: world label -> preset label -> seed -> wall time of that run, [s]; None leaves the table out.
        provenance: a line saying when, at which commit and how the runs were made; None leaves it out.
        command_wall_s: wall time of the whole command that made the runs, [s]; None leaves it out.
        sections: world label -> further markdown lines of that world (sections with "## " headings), placed
            after its experiments.

    Returns:
        Markdown.
    """
    worlds = [w for w in by_world if any(by_world[w].values())]
    presets = list(dict.fromkeys(p for w in worlds for p in by_world[w] if by_world[w][p]))
    seeds = sorted({s for w in worlds for p in by_world[w] for s in by_world[w][p]})
    out = ["# Results", "",
           f"The paper's protocol on {', '.join(f'`{w}`' for w in worlds)}, seeds {', '.join(map(str, seeds))}, "
           f"with the model presets {', '.join(presets)} (`--model`), one column each. Written by "
           "`python -m nao_bt.results` (see the end of this page for the exact command).", ""]
    out += [f"- **{p}**: {PRESET_MEANING.get(p, 'the model file ' + p)}" for p in presets]
    out += ["", "Every rate carries its trial count and 95 % Wilson interval; means carry the half-width of "
            "their 95 % Student-t interval and their count.", ""]
    if provenance:
        out += [provenance, ""]
    if command_wall_s is not None:
        out += [f"The command took {command_wall_s / 3600:.2f} h of wall time for these runs.", ""]
    out += ["## Targets", "", "Each target per world and preset; a rate is met when its point estimate reaches the "
            "threshold (the interval says how sure that is); \"all\" targets need every trial.", ""]
    out += targets_table({w: by_world[w] for w in worlds})
    several = len(worlds) > 1
    for w in worlds:
        runs = by_world[w]
        ps = [p for p in runs if runs[p]]
        body = _map_section(runs, ps) + _person_section(runs, ps) + _object_section(runs, ps)
        body += narrow_section(runs, ps) + _follow_section(runs, ps)
        body += list((sections or {}).get(w, []))
        if walls and walls.get(w):
            body += _wall_section(runs, ps, walls[w])
        if several:  # one chapter per world, its sections a level down
            body = ["", f"# World `{w}`", ""] + [("#" + line if line.startswith("#") else line) for line in body]
        out += body
    out += versions_section({f"{w}: {p} seed {s}" if several else f"{p} seed {s}": by_world[w][p][s]
                             for w in worlds for p in by_world[w] for s in sorted(by_world[w][p])})
    return "\n".join(out) + "\n"


def _world_of(runs: Runs) -> str:
    for by_seed in runs.values():
        for m in by_seed.values():
            return _world_name(m.get("world"))
    return "n/a"


def _wall_section(runs: Runs, presets: Sequence[str], walls: Mapping[str, Mapping[int, float]]) -> list[str]:
    rows = [[p, str(s), f"{walls[p][s] / 60:.1f}", _fmt(runs[p][s].get("sim_time_s", math.nan) / 60, ".1f")]
            for p in presets for s in sorted(runs[p]) if s in walls.get(p, {})]
    return ["", "## Run time", "", "Wall time of each run (the whole default protocol), with the simulated time it "
            "covered.", ""] + _table(["preset", "seed", "wall [min]", "simulated [min]"], rows)


def _map_section(runs: Runs, presets: Sequence[str]) -> list[str]:
    rows = []
    for p in presets:
        for s in sorted(runs[p]):
            m = runs[p][s].get("map", {})
            rows.append([p, str(s), str(m.get("neurons")), str(m.get("edges")),
                         f"{100 * m.get('coverage', 0):.0f} %", str(m.get("watch_time_s"))])
    return ["## Map learning (watching the person)", ""] + _table(
        ["preset", "seed", "neurons", "edges", "coverage of the free floor", "watch time [s]"], rows)


def _person_section(runs: Runs, presets: Sequence[str]) -> list[str]:
    groups = {p: _trials(runs[p], "go_to_person") for p in presets}
    out = ["", "## go_to_person", "",
           f"**Trial selection.** The person stands at a random spot at least {PERSON_MIN_CLEARANCE_M} m from "
           f"furniture and walls; the robot starts at a random spot at least {START_MIN_CLEARANCE_M} m from them and "
           f"at least {_min_start_distance(runs)} m (straight line) from the person, connected to the person on the "
           f"robot's occupancy grid, facing a random direction (the person spot is drawn again until such a start exists; both are drawn uniformly among the cells that qualify; in a room where no two such spots lie far enough apart, both clearances are lowered in steps, see `SPOT_CLEARANCES` in nao_bt/experiment/protocol.py, and each trial logs the step it used as a `trial_spots` event).", "",
           f"**Success**: the tree ends the trial (GoalReached or TargetInSonarRange) with the torso centre within "
           f"{PERSON_SUCCESS_M} m of the person's centre (0.5 m from the person's body edge, counted as a 0.25 m "
           "radius: the sonar reflex keeps the robot about 0.55 m from the person's centre); a timed-out trial "
           f"fails. **SPL and SoftSPL**: l is the shortest path on the robot's occupancy grid ({ROBOT_CLEARANCE} m "
           f"clearance) from the start to the success region, the free floor within {PERSON_SUCCESS_M} m of the "
           "person, not to the person's centre; SoftSPL's distances are to that region too.", ""]
    rows = [["trials (seeds)", *(f"{len(groups[p])} ({len(runs[p])})" for p in presets)],
            ["success [95 % CI]", *(_rate(groups[p]) for p in presets)],
            ["mean SPL", *(mean_text((t["spl"] for t in groups[p]), count=False) for p in presets)],
            ["mean SoftSPL", *(mean_text((t["soft_spl"] for t in groups[p]), count=False) for p in presets)],
            ["mean time [s]", *(mean_text((t["time_to_goal"] for t in groups[p]), ".1f", False) for p in presets)],
            ["reflex activations per trial",
             *(mean_text((t["reflex_activations"] for t in groups[p]), ".1f", False) for p in presets)],
            ["collisions per trial", *(mean_text((t["collisions"] for t in groups[p]), ".2f", False) for p in presets)]]
    out += _table(["", *presets], rows)
    seeds = sorted({s for p in presets for s in runs[p]})
    if len(seeds) > 1 and any(groups.values()):
        out += ["", "Per seed (each seed and preset learns its own map):", ""]
        rows = []
        for s in seeds:
            row = [str(s)]
            for p in presets:
                ts = _trials({s: runs[p][s]}, "go_to_person") if s in runs[p] else []
                ok = sum(bool(t["success"]) for t in ts)
                row += [f"{ok}/{len(ts)}" if ts else "", _fmt(_mean([t["spl"] for t in ts])) if ts else ""]
            rows.append(row)
        out += _table(["seed", *(f"{p}: {k}" for p in presets for k in ("success", "mean SPL"))], rows)
    return out


def _object_section(runs: Runs, presets: Sequence[str]) -> list[str]:
    groups = {p: _trials(runs[p], "find_object") for p in presets}
    names = sorted({t["task"].split(":", 1)[1] for ts in groups.values() for t in ts if ":" in t["task"]})
    out = ["", "## find_object (the paper's Figure 6B)", "",
           "**Trial selection.** Per object and seed: a photo 0.5-1.0 m from the object, -40..40 deg off its front; "
           f"the robot starts at a random free spot at least {_min_start_distance(runs)} m from the object, facing a "
           f"random direction, and walks towards the target node for at most {OBJECT_APPROACH_TIME_S:.0f} s. "
           f"**Success**: the target node (highest initial reward) lies within {OBJECT_NODE_RADIUS_PX:.0f} px of the "
           f"object in the ceiling image (the paper's criterion), or, metric, its floor point within "
           f"{OBJECT_FLOOR_RADIUS_M} m of the object's (the walk does not count). Each experiment places every object "
           "at another of its candidate placements and explores afresh.", ""]
    metric = {p: [d for s in sorted(runs[p]) for d in _object_details(runs[p][s])] for p in presets}
    rows = []
    for n in [*names, None]:
        px = [_rate([t for t in groups[p] if n is None or t["task"] == f"find_object:{n}"]) for p in presets]
        m = [_flags([d["found_m"] for d in metric[p] if n is None or d.get("object") == n]) for p in presets]
        rows.append(["all objects" if n is None else n, *(x for pair in zip(px, m) for x in pair)])
    heads = [f"{p}: {k}" for p in presets for k in (f"{OBJECT_NODE_RADIUS_PX:.0f} px", f"{OBJECT_FLOOR_RADIUS_M} m")]
    return out + _table(["object", *heads], rows)


def _object_details(run: Mapping[str, Any]) -> list[Mapping[str, Any]]:
    """A run's find_object trials with both criteria (extra.find_object.trials), or none."""
    x = (run.get("extra") or {}).get("find_object")
    return [d for d in x.get("trials", []) if isinstance(d, dict) and "found_m" in d] if isinstance(x, dict) else []


def _flags(flags: Sequence[bool]) -> str:
    return rate_text(sum(bool(f) for f in flags), len(flags))


def _follow_section(runs: Runs, presets: Sequence[str]) -> list[str]:
    out = ["", "## follow_person", "",
           "Mean distance from the robot's torso to the person's centre while the person walks for the duration; "
           "*standing* is the same mean for a robot that stays at its start (same walk of the person). Two trees: "
           + "; ".join(f"`{task}` ({what})" for _, task, what in FOLLOW_TREES) + ". Means over the runs.", ""]
    cols = [(p, key, task) for p in presets for key, task, _ in FOLLOW_TREES]
    figs = {(p, key): [runs[p][s][key] for s in sorted(runs[p]) if runs[p][s].get(key)] for p, key, _ in cols}
    if not any(figs.values()):
        return out + ["No follow run."]
    stats = (("mean distance [m]", "mean_distance_m", ".2f"), ("standing [m]", "standing_baseline_m", ".2f"),
             ("max distance [m]", "max_distance_m", ".2f"), ("share of ticks within 0.5 m", "near_fraction", ".2f"),
             ("robot speed [m/s]", "robot_speed_mps", ".3f"))
    rows = [[label, *(mean_text((f.get(k) for f in figs[(p, key)]), spec) for p, key, _ in cols)]
            for label, k, spec in stats]
    out += _table(["", *(f"{p}: {task}" for p, _, task in cols)], rows)
    body = []
    for p, key, task in cols:
        for s in sorted(runs[p]):
            f = runs[p][s].get(key)
            if f:
                lead = {True: "yes", False: "no"}.get(f.get("person_leads"), "n/a")
                body.append([p, task, str(s), lead, _fmt(f.get("mean_distance_m", math.nan)),
                             _fmt(f.get("standing_baseline_m", math.nan)), _fmt(f.get("max_distance_m", math.nan)),
                             _fmt(f.get("person_speed_mps", math.nan)), _fmt(f.get("robot_speed_mps", math.nan)),
                             _fmt(f.get("duration_s", math.nan), ".0f")])
    out += ["", "Per run:", ""]
    return out + _table(["preset", "tree", "seed", "person leads", "mean distance [m]", "standing [m]",
                         "max distance [m]", "person speed [m/s]", "robot speed [m/s]", "duration [s]"], body)


def versions_section(runs: Mapping[Any, Mapping[str, Any]]) -> list[str]:
    """Markdown lines declaring the Python and package versions the runs were measured with.

    The versions come from each run's metrics.json (config.versions, read with importlib.metadata by
    the process that measured); runs without them fall back to this environment's
    (run_config.package_versions). A package whose version differs between runs lists each.

    Args:
        runs: run name (a seed, or "preset seed N") -> parsed metrics.json.

    Returns:
        The section's lines (heading, sentence, table).
    """
    from nao_bt.experiment.run_config import package_versions

    recorded = {s: (r.get("config") or {}).get("versions") for s, r in runs.items()}
    missing = [s for s, v in recorded.items() if not v]
    here = package_versions() if missing else {}
    per_run = {s: v or here for s, v in recorded.items()}
    names = list(dict.fromkeys(k for v in per_run.values() for k in v))
    source = ("as each run's metrics.json records them (config.versions, read with importlib.metadata)"
              if not missing else f"read with importlib.metadata in the environment that wrote this page (the runs "
              f"{', '.join(map(str, missing))} recorded none)")
    out = ["", "## Versions", "", f"The results were measured with these versions, {source}:", "",
           "| package | version |", "|---|---|"]
    for name in names:
        found = sorted({str(v.get(name) or "n/a") for v in per_run.values()})
        out.append(f"| {name} | {', '.join(found) if len(found) > 1 else found[0]} |")
    return out


def provenance(jobs: int) -> str:
    """When and at which commit the runs were made, and how many ran at once."""
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True,
                                text=True, timeout=10).stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        commit = "unknown"
    return (f"Measured on {time.strftime('%Y-%m-%d')} at commit {commit}, {jobs} run(s) at a time on a machine "
            f"with {os.cpu_count()} CPU cores.")

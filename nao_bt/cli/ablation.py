"""python -m nao_bt.results --ablation: every departure of tuned switched back, and of paper forward, as a sweep."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from nao_bt.errors import ConfigError
from nao_bt.io import atomic_write_text
from nao_bt.paths import HOME_WORLD, ROOT

#: Default seeds of the ablation: 10 seeds x 4 go_to_person trials = 40 trials per variant.
ABLATION_SEEDS: str = "1-10"


def parse_tasks(text: str | None) -> list[str]:
    """The ablation's tasks from "go_to_person,find_object" (None: all of ABLATION_TASKS).

    Raises:
        ConfigError: an unknown or repeated task, or none.
    """
    from nao_bt.experiment.ablation import ABLATION_TASKS

    if text is None:
        return list(ABLATION_TASKS)
    tasks = [t.strip() for t in text.split(",") if t.strip()]
    bad = [t for t in tasks if t not in ABLATION_TASKS]
    if bad or not tasks or len(set(tasks)) != len(tasks):
        raise ConfigError(f"--tasks: expected distinct tasks among {', '.join(ABLATION_TASKS)}, got {text!r}")
    return tasks


def parse_list(text: str | None, option: str, allowed: Sequence[str]) -> list[str] | None:
    """Comma-separated names of ``allowed`` (None: no selection).

    Raises:
        ConfigError: an unknown or repeated name, or none.
    """
    if text is None:
        return None
    names = [t.strip() for t in text.split(",") if t.strip()]
    bad = [t for t in names if t not in allowed]
    if bad or not names or len(set(names)) != len(names):
        raise ConfigError(f"{option}: expected distinct names among {', '.join(allowed)}, got {text!r}")
    return names


def run_ablation(args: argparse.Namespace, departures: Sequence[Any] | None = None,
                 command: Callable[[Any], list[str]] | None = None) -> int:
    """Run the ablation grid not yet complete (sweep runner) and write docs/ablation.md.

    Args:
        args: nao_bt.results' parsed command line (world, seeds, tasks, person_trials, time, map,
            runs, out, jobs, ray, rerun, summarize_only).
        departures: the departures to switch (None: nao_bt.model.presets.preset_departures()).
        command: a cell's command line (None: nao_bt.run; for tests).

    Returns:
        0 when every cell is complete, 1 otherwise (the page is written either way).
    """
    from nao_bt.experiment.ablation import ablation_cells, ablation_page, load_rows, select, variants
    from nao_bt.experiment.sweep.spec import seed_list
    from nao_bt.model.presets import preset_departures

    seeds = seed_list(args.seeds or ABLATION_SEEDS, "--seeds")
    tasks = parse_tasks(args.tasks)
    if args.time is not None and not (args.time > 0 and math.isfinite(args.time)):
        raise ConfigError(f"--time: expected a positive number of seconds, got {args.time}")
    deps = list(preset_departures() if departures is None else departures)
    names = parse_list(getattr(args, "departures", None), "--departures", [f"{d.section}.{d.field}" for d in deps])
    directions = parse_list(getattr(args, "directions", None), "--directions", ["back", "forward"]) or \
        ["back", "forward"]
    grid = select(variants(deps), names, directions)
    world = HOME_WORLD if str(args.world) == "all" else Path(args.world)  # the ablation runs on one world
    pairs = ablation_cells(world, seeds, tasks, grid, person_trials=args.person_trials,
                           time=args.time, map_file=args.map)
    missing = sorted({str(c.map) for _, c in pairs if c.map is not None and not c.map.is_file()})
    if missing:
        raise ConfigError(f"--map {args.map}: no such map file {missing[0]}"
                          + (f" (and {len(missing) - 1} more)" if len(missing) > 1 else ""))
    runs_dir = Path(args.runs or ROOT / "runs" / "ablation").resolve()
    failed: list[str] = []
    if not args.summarize_only:
        from nao_bt.experiment.sweep import Cell, run_sweep

        res = run_sweep([c for _, c in pairs], runs_dir, jobs=args.jobs, ray=args.ray, rerun=args.rerun,
                        command=command or Cell.command)
        failed = res.failed
        print(res.summary)
    cmd = " ".join(["python -m nao_bt.results --ablation", f"--seeds {args.seeds or ABLATION_SEEDS}",
                    f"--tasks {','.join(tasks)}", f"--person-trials {args.person_trials}"]
                   + ([f"--time {args.time:g}"] if args.time is not None else [])
                   + ([f"--map {args.map}"] if args.map is not None else [])
                   + ([f"--departures {args.departures}"] if getattr(args, "departures", None) else [])
                   + ([f"--directions {args.directions}"] if getattr(args, "directions", None) else []))
    note = ("Cells start from saved maps (`--map`, one per seed where it names `{seed}`, per preset where it names "
            "`{preset}`), except the variants that switch a field of map learning "
            "(nao_bt.experiment.ablation.LEARNING_FIELDS), which learn their own."
            if args.map is not None else "Every cell learns its own map first.")
    text = ablation_page(load_rows(pairs, runs_dir), tasks, deps, cmd, note)
    out = Path(args.out or ROOT / "docs" / "ablation.md")
    atomic_write_text(out, text)
    print(f"wrote {out}" + (f"; {len(failed)} cells failed (see {runs_dir / 'sweep.json'})" if failed else ""))
    return 1 if failed else 0

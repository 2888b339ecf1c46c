"""python -m nao_bt.results: run the protocol on several seeds (a sweep), write docs/results.md from their metrics."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from nao_bt.cli.common import run_main
from nao_bt.errors import ConfigError
from nao_bt.experiment import summary
from nao_bt.io import atomic_write_text
from nao_bt.paths import HOME_WORLD, ROOT


def parse_seeds(text: str) -> list[int]:
    """Seeds from "1-5" or "1,3,7".

    Args:
        text: a range "a-b" or a comma-separated list.

    Returns:
        The seeds, in order.
    """
    from nao_bt.experiment.sweep.spec import seed_list

    return seed_list(text, "--seeds")


def main(argv: Sequence[str] | None = None) -> int:
    """Run the seeds not yet complete (two at a time, through the sweep runner) and write the summary."""
    ap = argparse.ArgumentParser(prog="python -m nao_bt.results", description=__doc__)
    ap.add_argument("--world", type=Path, default=HOME_WORLD)
    ap.add_argument("--seeds", default="1-5")
    ap.add_argument("--runs", type=Path, default=ROOT / "runs" / "results", help="where each seed's run goes")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "results.md")
    ap.add_argument("--jobs", type=int, default=2, help="seeds at once (default 2)")
    ap.add_argument("--ray", default=None, metavar="ADDRESS",
                    help="run the seeds on a Ray cluster, or 'local' (see python -m nao_bt.sweep --help)")
    ap.add_argument("--rerun", action="store_true",
                    help="run every seed again (default: a seed whose run is complete is kept)")
    ap.add_argument("--person-trials", type=int, default=4, help="go_to_person trials per seed (5 seeds x 4 = 20)")
    ap.add_argument("--summarize-only", action="store_true", help="only rewrite the page from existing runs")
    ap.add_argument("--notes", type=Path, default=ROOT / "docs" / "results_notes.md",
                    help="hand-written reading of the figures, appended to the page if the file exists")
    args = ap.parse_args(argv)
    seeds = parse_seeds(args.seeds)
    if not args.world.is_file():
        raise ConfigError(f"--world: {args.world} does not exist")
    if not args.summarize_only:
        from nao_bt.sim.loader import load_world

        load_world(args.world)  # a bad world is one line here, not one traceback per seed
    info_file = args.runs / "info.json"  # wall times and provenance, so --summarize-only can still show them
    walls: dict[int, float] = {}
    provenance = None
    if info_file.is_file():
        info = json.loads(info_file.read_text())
        walls = {int(k): float(v) for k, v in info.get("walls", {}).items()}
        provenance = info.get("provenance")
    if not args.summarize_only:
        from nao_bt.experiment.sweep import Cell, run_sweep

        cells = [Cell(world=args.world.resolve(), seed=s, person_trials=args.person_trials, name=f"seed{s}")
                 for s in seeds]

        def report(cell: Cell, rec: dict[str, Any]) -> None:
            print(f"seed {cell.seed}: exit {rec['exit_code']}, {rec['wall_s']:.0f} s wall")
            if rec["status"] == "complete":
                walls[cell.seed] = rec["wall_s"]

        res = run_sweep(cells, args.runs, jobs=args.jobs, ray=args.ray, rerun=args.rerun, on_cell=report)
        if res.ran:
            provenance = summary.provenance(args.jobs)
        args.runs.mkdir(parents=True, exist_ok=True)
        atomic_write_text(info_file, json.dumps({"provenance": provenance,
                                                 "walls": {str(k): v for k, v in sorted(walls.items())}}, indent=1))
    runs = {}
    for s in seeds:
        f = args.runs / f"seed{s}" / "metrics.json"
        if f.is_file():
            runs[s] = json.loads(f.read_text())
    if not runs:
        raise ConfigError(f"no metrics.json under {args.runs}")
    cmd = (f"python -m nao_bt.results --seeds {args.seeds} --person-trials {args.person_trials}")
    text = summary.summarize(runs, walls, provenance) + f"\nCommand: `{cmd}`\n"
    if args.notes.is_file():
        text += "\n" + args.notes.read_text(encoding="utf-8")
    atomic_write_text(args.out, text)
    print(f"wrote {args.out}")
    return 0


def cli() -> None:
    """Console-script entry point (nao-bt-results)."""
    sys.exit(run_main(main))


if __name__ == "__main__":
    cli()

"""python -m nao_bt.sweep SPEC.yaml: run a grid of nao_bt.run cells on a process pool or Ray cluster, then tabulate."""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from pathlib import Path

from nao_bt.cli.common import run_main
from nao_bt.errors import ConfigError


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    """The command line (see --help)."""
    ap = argparse.ArgumentParser(prog="python -m nao_bt.sweep", description=__doc__)
    ap.add_argument("spec", type=Path, help="sweep spec (YAML): worlds, seeds, tasks, model overrides, out")
    ap.add_argument("--jobs", type=int, default=None,
                    help=f"cells at once on this machine (default: the number of cores, {os.cpu_count()})")
    ap.add_argument("--ray", default=None, metavar="ADDRESS",
                    help="run the cells on a Ray cluster (e.g. 10.0.0.1:6379 or auto), or 'local' to start Ray "
                         "on this machine with --jobs CPUs; needs pip install -e '.[ray]'")
    ap.add_argument("--out", type=Path, default=None, help="output folder (default: the spec's out)")
    ap.add_argument("--rerun", action="store_true", help="run complete cells again too")
    ap.add_argument("--dry-run", action="store_true", help="list the cells and which are complete; run nothing")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    return ap.parse_args(argv)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the sweep; exit 0 if every cell is complete, 1 if some failed (their errors are in sweep.json)."""
    args = parse_args(argv)
    if args.jobs is not None and args.jobs < 1:
        raise ConfigError(f"--jobs: expected a positive integer, got {args.jobs}")
    if args.ray is not None and not args.ray.strip():
        raise ConfigError("--ray: expected a cluster address or 'local'")
    from nao_bt.experiment.sweep import STATE_FILE, load_spec, plan, run_sweep
    from nao_bt.sim.loader import load_world

    spec = load_spec(args.spec)
    for w in spec.worlds:
        load_world(w)  # a bad world is bad input for the whole sweep, not a failed cell each
    if args.ray is not None:
        try:
            import ray  # noqa: F401
        except ImportError:
            raise ConfigError("--ray: Ray is not installed; install it with pip install -e '.[ray]'") from None
    out = (args.out or spec.out).resolve()
    cells = spec.cells()
    if args.dry_run:
        todo, _ = plan(cells, out, args.rerun)
        names = {c.folder_name() for c in todo}
        for c in cells:
            print(f"{'to run' if c.folder_name() in names else 'complete':>8}  {out / c.folder_name()}")
        print(f"{len(todo)} of {len(cells)} cells to run")
        return 0
    res = run_sweep(cells, out, jobs=args.jobs, ray=args.ray, rerun=args.rerun, progress=not args.no_progress)
    print(res.summary)
    print(f"\n{len(res.ran)} cells run, {len(res.skipped)} already complete, {len(res.failed)} failed; "
          f"tables in {out} (trials.csv, cells.csv, summary.csv; SPL and time: mean +- 95 % Student-t interval, "
          f"success: 95 % Wilson interval)")
    if res.failed:
        print(f"failed cells (exit code and stderr in {out / STATE_FILE}): {', '.join(res.failed)}", file=sys.stderr)
        return 1
    return 0


def cli() -> None:
    """Console-script entry point (nao-bt-sweep)."""
    sys.exit(run_main(main))


if __name__ == "__main__":
    cli()

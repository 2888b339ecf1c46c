"""python -m nao_bt.results: run the protocol per model preset and seed (a sweep), write docs/results.md; or --ablation."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from nao_bt.cli.common import run_main
from nao_bt.errors import ConfigError
from nao_bt.io import atomic_write_text
from nao_bt.paths import HOME_WORLD, ROOT, WORLDS_DIR

#: The worlds 'all' stands for: the repository's rooms for the protocol (home_distractor is the tracker's test).
RESULT_WORLDS: tuple[str, ...] = ("home.yaml", "flat.yaml", "loft.yaml")


def parse_seeds(text: str) -> list[int]:
    """Seeds from "1-5" or "1,3,7".

    Args:
        text: a range "a-b" or a comma-separated list.

    Returns:
        The seeds, in order.
    """
    from nao_bt.experiment.sweep.spec import seed_list

    return seed_list(text, "--seeds")


def parse_models(text: str) -> list[str]:
    """Model presets from "paper,tuned" (names or YAML files), each checked by loading it.

    Raises:
        ConfigError: an empty list, a repeated entry, or a preset that does not load.
    """
    from nao_bt.model.presets import load_model_config

    models = [m.strip() for m in text.split(",") if m.strip()]
    if not models:
        raise ConfigError(f"--model: expected presets like paper,tuned, got {text!r}")
    if len(set(models)) != len(models):
        raise ConfigError(f"--model: a preset is listed twice in {text!r}")
    for m in models:
        try:
            load_model_config(m)
        except ConfigError as exc:
            raise ConfigError(f"--model {m}: {exc}") from None
    return models


def preset_label(model: str) -> str:
    """A preset's column and folder label: its name, or a YAML file's stem."""
    return Path(model).stem if model.endswith((".yaml", ".yml")) else model


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    """The command line (see --help)."""
    ap = argparse.ArgumentParser(prog="python -m nao_bt.results", description=__doc__)
    ap.add_argument("--world", default="all",
                    help="world files, comma-separated, or 'all' (default: " + ", ".join(RESULT_WORLDS) + "; "
                         "--ablation: worlds/home.yaml)")
    ap.add_argument("--seeds", default=None, help="seeds, e.g. 1-5 or 1,3 (default 1-5; --ablation: 1-10)")
    ap.add_argument("--model", default="paper,tuned",
                    help="model presets to run, comma-separated: paper, tuned or YAML files (default paper,tuned: a "
                         "column each on the page)")
    ap.add_argument("--runs", type=Path, default=None,
                    help="where each run goes (default runs/results; --ablation: runs/ablation)")
    ap.add_argument("--out", type=Path, default=None, help="the page (default docs/results.md; --ablation: "
                                                           "docs/ablation.md)")
    ap.add_argument("--jobs", type=int, default=2, help="runs at once (default 2)")
    ap.add_argument("--ray", default=None, metavar="ADDRESS",
                    help="run on a Ray cluster, or 'local' (see python -m nao_bt.sweep --help)")
    ap.add_argument("--rerun", action="store_true",
                    help="run everything again (default: a complete run is kept)")
    ap.add_argument("--person-trials", type=int, default=4, help="go_to_person trials per run (5 seeds x 4 = 20)")
    ap.add_argument("--object-experiments", type=int, default=20,
                    help="find_object experiments per object, world and preset, spread over the seeds (default 20, "
                         "as the paper; each explores afresh)")
    ap.add_argument("--summarize-only", action="store_true", help="only rewrite the page from existing runs")
    ap.add_argument("--notes", type=Path, default=ROOT / "docs" / "results_notes.md",
                    help="hand-written reading of the figures, appended to the page if the file exists")
    ap.add_argument("--robot-map", type=Path, default=ROOT / "runs" / "robot_map",
                    help="runs of benchmarks/robot_map.py, one folder per world (<DIR>/<world>/s<seed>/); the "
                         "page compares the person's, the robot's and the combined map for each world found there")
    ap.add_argument("--ablation", action="store_true",
                    help="the ablation grid instead: tuned, paper, tuned with each departure switched back to its "
                         "printed value, paper with each switched forward; tasks --tasks; page docs/ablation.md")
    ap.add_argument("--tasks", default=None, help="with --ablation: tasks, comma-separated (default go_to_person,"
                                                  "narrow_path,find_object)")
    ap.add_argument("--time", type=float, default=None,
                    help="with --ablation: nao_bt.run --time, each trial's budget, [s] simulated (default the tasks')")
    ap.add_argument("--map", default=None,
                    help="with --ablation: the saved map the cells start from; {seed} and {preset} in it are filled "
                         "in per cell (e.g. maps/{preset}-{seed}/map.npz); variants that switch a field of map "
                         "learning learn their own")
    ap.add_argument("--departures", default=None,
                    help="with --ablation: only these departures, comma-separated section.field (default all)")
    ap.add_argument("--directions", default=None,
                    help="with --ablation: back (tuned with a printed value), forward (paper with a tuned value) "
                         "or back,forward (default)")
    args = ap.parse_args(argv)
    if args.jobs < 1:
        raise ConfigError(f"--jobs: expected a positive integer, got {args.jobs}")
    if args.person_trials < 1:
        raise ConfigError(f"--person-trials: expected a positive integer, got {args.person_trials}")
    if args.object_experiments < 1:
        raise ConfigError(f"--object-experiments: expected a positive integer, got {args.object_experiments}")
    if not args.ablation and (args.tasks is not None or args.time is not None or args.map is not None):
        raise ConfigError("--tasks, --time and --map go with --ablation")
    return args


def parse_worlds(text: str) -> list[Path]:
    """World files from "all" or "worlds/a.yaml,worlds/b.yaml", each checked to exist.

    Raises:
        ConfigError: an empty list, a repeated entry, two files with one name, or a file that does not exist.
    """
    if text.strip() == "all":
        return [WORLDS_DIR / w for w in RESULT_WORLDS]
    worlds = [Path(w.strip()) for w in text.split(",") if w.strip()]
    if not worlds:
        raise ConfigError(f"--world: expected world files like worlds/home.yaml or 'all', got {text!r}")
    for w in worlds:
        if not w.is_file():
            raise ConfigError(f"--world: {w} does not exist")
    if len({w.stem for w in worlds}) != len(worlds):
        raise ConfigError(f"--world: two worlds share a file name in {text!r} (the page and the run folders are "
                          "named by it)")
    return worlds


def world_label(path: Path) -> str:
    """A world as the page names it: worlds/NAME.yaml for the repository's rooms, else the path as given."""
    return f"worlds/{path.name}" if path.resolve().parent == WORLDS_DIR.resolve() else str(path)


def main(argv: Sequence[str] | None = None) -> int:
    """Run what is not yet complete (through the sweep runner) and write the page."""
    args = parse_args(argv)
    worlds = [HOME_WORLD] if args.ablation and args.world == "all" else parse_worlds(args.world)
    if not args.summarize_only:
        from nao_bt.sim.loader import load_world

        for w in worlds:
            load_world(w)  # a bad world is one line here, not one traceback per run
    if args.ablation:
        from nao_bt.cli.ablation import run_ablation

        if len(worlds) != 1:
            raise ConfigError("--ablation runs on one world: give --world FILE")
        args.world = worlds[0]
        return run_ablation(args)
    return _results(args, worlds)


def _results(args: argparse.Namespace, worlds: list[Path]) -> int:
    """docs/results.md: every seed of every preset of --model in every world of --world."""
    import time

    from nao_bt.experiment import summary

    seeds = parse_seeds(args.seeds or "1-5")
    models = parse_models(args.model)
    labels = {m: preset_label(m) for m in models}
    if len(set(labels.values())) != len(labels):
        raise ConfigError(f"--model: two presets share the label of {args.model!r}; rename a file")
    runs_dir = args.runs or ROOT / "runs" / "results"
    info_file = runs_dir / "info.json"  # wall times and provenance, so --summarize-only can still show them
    walls: dict[str, dict[str, dict[int, float]]] = {}
    provenance, command_wall = None, 0.0
    if info_file.is_file():
        info = json.loads(info_file.read_text())
        walls = {w: {p: {int(k): float(v) for k, v in by_p.items()} for p, by_p in by_w.items() if isinstance(by_p, dict)}
                 for w, by_w in info.get("walls", {}).items() if isinstance(by_w, dict)}
        provenance = info.get("provenance")
        command_wall = float(info.get("command_wall_s", 0.0))
    if not args.summarize_only:
        from nao_bt.experiment.sweep import Cell, run_sweep

        per_seed = -(-args.object_experiments // len(seeds))  # at least --object-experiments over the seeds
        cells = [Cell(world=w.resolve(), seed=s, preset=m, person_trials=args.person_trials,
                      object_experiments=per_seed, name=f"{w.stem}-{labels[m]}-seed{s}")
                 for w in worlds for m in models for s in seeds]
        key_of = {c.folder_name(): (world_label(c.world), labels[str(c.preset)]) for c in cells}

        def report(cell: Cell, rec: dict[str, Any]) -> None:
            w, p = key_of[cell.folder_name()]
            print(f"{w} {p} seed {cell.seed}: exit {rec['exit_code']}, {rec['wall_s']:.0f} s wall")
            if rec["status"] == "complete":
                walls.setdefault(w, {}).setdefault(p, {})[cell.seed] = rec["wall_s"]

        t0 = time.monotonic()
        res = run_sweep(cells, runs_dir, jobs=args.jobs, ray=args.ray, rerun=args.rerun, on_cell=report)
        if res.ran:
            provenance = summary.provenance(args.jobs)
            # --rerun made every run again: the earlier commands' time no longer made any of them
            command_wall = (0.0 if args.rerun else command_wall) + time.monotonic() - t0
        runs_dir.mkdir(parents=True, exist_ok=True)
        atomic_write_text(info_file, json.dumps({"provenance": provenance, "command_wall_s": command_wall, "walls": {
            w: {p: {str(k): v for k, v in sorted(by_p.items())} for p, by_p in by_w.items()}
            for w, by_w in walls.items()}}, indent=1))
    by_world: dict[str, dict[str, dict[int, Any]]] = {}
    for w in worlds:
        for m in models:
            for s in seeds:
                f = runs_dir / f"{w.stem}-{labels[m]}-seed{s}" / "metrics.json"
                if f.is_file():
                    by_world.setdefault(world_label(w), {}).setdefault(labels[m], {})[s] = json.loads(f.read_text())
    if not by_world:
        raise ConfigError(f"no metrics.json under {runs_dir}")
    cmd = (f"python -m nao_bt.results --world {args.world} --model {args.model} --seeds {args.seeds or '1-5'} "
           f"--person-trials {args.person_trials} --object-experiments {args.object_experiments}")
    extra = {world_label(w): robot_map_section(args.robot_map / w.stem, w) for w in worlds}
    text = summary.summarize_worlds({w: by_world[w] for w in by_world}, walls or None, provenance,
                                    command_wall or None, extra) + f"\nCommand: `{cmd}`\n"
    if args.notes.is_file():
        text += "\n" + args.notes.read_text(encoding="utf-8")
    out = args.out or ROOT / "docs" / "results.md"
    atomic_write_text(out, text)
    print(f"wrote {out}")
    return 0


def robot_map_section(root: Path, world: Path) -> list[str]:
    """The page's section comparing the person's, the robot's and the combined map in one world, or none.

    Args:
        root: benchmarks/robot_map.py's --root for this world (seed folders s1, s2, ...).
        world: the world file (for the share of the robot's floor near a neuron).
    """
    from nao_bt.experiment.map_comparison import comparison_table, load_runs, near_coverage, per_seed_table

    seeds = sorted(int(d.name[1:]) for d in root.glob("s*") if d.is_dir() and d.name[1:].isdigit())
    runs = load_runs(root, seeds) if seeds else {}
    if not runs:
        return []
    done = sorted(runs)
    out = ["## The map from the robot's own walking", "",
           f"The person's map (learn_map, 240 s), the robot's own map (explore_map: wandering under the sonar reflex, "
           f"learning from the tracker's estimate of its own position, until the map stops growing) and the "
           f"combined one (the person's map refined by the robot's walking), seeds {', '.join(map(str, done))}, each "
           f"map driven through the same go_to_person (4 trials) and narrow-path trials. Made with `PYTHONPATH=. "
           f"python benchmarks/robot_map.py --world {world_label(world)} --seeds {' '.join(map(str, done))} --root "
           f"{root} --figure docs/figures/robot_map_{world.stem}.png`.", "",
           comparison_table(runs, near_coverage(root, done, world)).rstrip(), "", per_seed_table(runs).rstrip()]
    fig = ROOT / "docs" / "figures" / f"robot_map_{world.stem}.png"
    if fig.is_file():
        out += ["", f"![coverage of the person's free floor over learning time, {world.stem}](figures/{fig.name})"]
    return out


def cli() -> None:
    """Console-script entry point (nao-bt-results)."""
    sys.exit(run_main(main))


if __name__ == "__main__":
    cli()

"""python -m nao_bt.run WORLD.yaml: run the paper's protocol (or one task) end to end and write the results."""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import os
import shutil
import sys
import time
from collections.abc import Sequence
from datetime import datetime
from pathlib import Path
from typing import Any

import numpy as np

from nao_bt.cli.common import run_main
from nao_bt.cli.signals import deferred_stop, exit_code, interrupting
from nao_bt.errors import ConfigError
from nao_bt.io import OutputLock, atomic_write_text, make_stage, remove_stale
from nao_bt.stop import StopFlag

TASKS: tuple[str, ...] = ("protocol", "learn_map", "explore_map", "explore", "go_to_person", "follow_person",
                          "follow_person_steer",
                          "find_object", "fetch_object", "narrow_path")


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    """The command line (see --help)."""
    ap = argparse.ArgumentParser(prog="python -m nao_bt.run", description=__doc__)
    ap.add_argument("world", type=Path, help="world file (YAML), e.g. worlds/home.yaml")
    ap.add_argument("--task", default="protocol",
                    help=f"one of {', '.join(TASKS)}, or a tree file (.xml); default: the whole protocol")
    ap.add_argument("--seed", type=int, default=1, help="seed of every random stream (default 1)")
    ap.add_argument("--map", type=Path, default=None, help="start from a saved map (.npz), skip learning")
    ap.add_argument("--query-image", type=Path, default=None, help="picture of the object for find_object/fetch_object")
    ap.add_argument("--out", type=Path, default=None, help="output folder (default runs/<timestamp>/)")
    ap.add_argument("--viz", action="store_true", help="show the run live in a browser (meshcat)")
    ap.add_argument("--record", type=Path, default=None, help="write a self-contained HTML replay")
    ap.add_argument("--realtime", action="store_true",
                    help="pace the simulation to the wall clock (one control period per tick on a fixed schedule; "
                         "the late ticks are reported)")
    ap.add_argument("--fast", action="store_true", help="with --viz: run as fast as possible")
    ap.add_argument("--quick", action="store_true", help="short protocol (fewer and shorter trials)")
    ap.add_argument("--person-trials", type=int, default=None, help="go_to_person trials (default 5)")
    ap.add_argument("--object-experiments", type=int, default=None,
                    help="find_object experiments: each places every object at a new candidate and explores afresh "
                         "(default 2; the paper runs 20 per object)")
    ap.add_argument("--time", type=float, default=None,
                    help="time budget of a single task, [s] simulated: of learn_map, explore or a tree file, of "
                         "each trial of go_to_person, find_object or narrow_path, of each fetch, of a follow phase")
    ap.add_argument("--model", default=None, metavar="PRESET",
                    help="the model's configuration: paper (every equation and value as printed), tuned (our "
                         "departures, the default for a map learned in the run) or a YAML file of MapConfig "
                         "sections; with --map it replaces the loaded map's configuration (its learned state is "
                         "kept); without --model a loaded map keeps its own")
    ap.add_argument("--model-override", default=None, metavar="JSON",
                    help='MapConfig fields to change on top of --model (or of a loaded map\'s own configuration), '
                         'as sections of fields, e.g. \'{"planning": {"discount": 0.8}}\' (used by python -m '
                         'nao_bt.sweep)')
    ap.add_argument("--fault", action="append", default=[], metavar="SPEC",
                    help="inject a fault, e.g. camera_dropout:at=30,duration=2 (repeatable; kinds and keys as in a "
                         "world file's faults: list, worlds/README.md)")
    return ap.parse_args(argv)


def _check_inputs(args: argparse.Namespace) -> tuple[Any, Any, Any, Any]:
    """Validate every input before anything runs or is written (bad input: NaoBtError).

    Returns:
        (world config, loaded map or None, query image or None, ModelChoice).
    """
    from nao_bt.experiment.protocol import tree_path
    from nao_bt.sim.loader import load_world

    from nao_bt.sim.loader import with_faults

    world_cfg = with_faults(load_world(args.world), args.fault)
    task = str(args.task)
    if task not in TASKS and not task.endswith(".xml"):
        raise ConfigError(f"--task: expected one of {', '.join(TASKS)} or a tree file ending in .xml, got {task!r}")
    if task not in ("protocol", "narrow_path"):
        from nao_bt.bt.xml_loader import load_document

        path = tree_path(task)
        if not path.is_file():
            raise ConfigError(f"--task: tree file {path} does not exist")
        load_document(path)
    smap = None
    if args.map is not None:
        from nao_bt.model.persistence import load_map

        smap = load_map(args.map)
    query = None
    if args.query_image is not None:
        from nao_bt.perception.features import load_query_image

        query = load_query_image(args.query_image)
    if args.out is not None:
        try:
            existing = next((a for a in (args.out, *args.out.parents) if a.exists()), None)
        except (OSError, ValueError) as exc:  # a name too long, a NUL byte
            raise ConfigError(f"--out {str(args.out)[:200]}: unusable path ({exc.__class__.__name__})") from None
        if existing is not None and not existing.is_dir():
            raise ConfigError(f"--out {args.out}: {existing} exists and is not a folder")
    from nao_bt.limits import SEED_MAX

    if not 0 <= args.seed <= SEED_MAX:
        raise ConfigError(f"--seed: expected an integer in [0, {SEED_MAX}], got {args.seed}")
    if args.person_trials is not None and args.person_trials < 1:
        raise ConfigError(f"--person-trials: expected a positive integer, got {args.person_trials}")
    if args.object_experiments is not None and args.object_experiments < 1:
        raise ConfigError(f"--object-experiments: expected a positive integer, got {args.object_experiments}")
    if args.time is not None and not (args.time > 0 and math.isfinite(args.time)):
        raise ConfigError(f"--time: expected a positive number of seconds, got {args.time}")
    from nao_bt.experiment.model_choice import choose_model, with_config

    choice = choose_model(args.model, args.model_override, None if smap is None else smap.config)
    if smap is not None and choice.replaces_map:
        smap = with_config(smap, choice.config)
    return world_cfg, smap, query, choice


class Progress:
    """A live status line per phase (tqdm), updated every simulated second."""

    def __init__(self) -> None:
        from tqdm import tqdm

        self._tqdm = tqdm
        self.bar: Any = None
        self.phase = ""
        self.last = -1.0

    def __call__(self, session: Any) -> None:
        try:
            self._update(session)
        except OSError:  # the terminal went away (SIGHUP): keep running, stop drawing
            self.bar = None
            _quiet(sys.stderr)

    def _update(self, session: Any) -> None:
        if session.phase != self.phase:
            if self.bar is not None:
                self.bar.close()
            self.phase = session.phase
            self.bar = self._tqdm(desc=f"{self.phase:>14}", unit="sim s", leave=True,
                                  bar_format="{desc}: {n:.0f} sim s [{elapsed}, {rate_fmt}] {postfix}",
                                  file=sys.stderr)
        t = session.world.t
        if t - self.last >= 1.0 and self.bar is not None:
            self.bar.update(1.0 if self.last >= 0 else 0.0)
            smap = session.map
            leaf = session.io.active_leaf
            self.bar.set_postfix_str(f"t={t:.0f}s neurons={0 if smap is None else smap.n_neurons} leaf={leaf}",
                                     refresh=False)
            self.last = t

    def close(self) -> None:
        if self.bar is not None:
            try:
                self.bar.close()
            except OSError:
                _quiet(sys.stderr)


def _command_line(args: argparse.Namespace) -> dict[str, Any]:
    """The command-line values that shape a run (for metrics.json's config; --out and the viewer's are left out)."""
    return {"task": args.task, "seed": args.seed, "quick": args.quick, "person_trials": args.person_trials,
            "object_experiments": args.object_experiments, "time": args.time, "map": args.map,
            "query_image": args.query_image, "realtime": args.realtime,
            "viz": args.viz, "fast": args.fast, "model": args.model,
            "model_override": None if args.model_override is None else json.loads(args.model_override),
            "fault": list(args.fault)}


def _summary_table(metrics: dict[str, Any]) -> str:
    lines = ["", f"{'experiment':<24}{'trials':>7}{'success':>9}{'SPL':>7}{'time [s]':>10}"]
    groups: dict[str, list[dict[str, Any]]] = {}
    for t in metrics.get("trials", []):
        groups.setdefault(t["task"], []).append(t)
    for name, ts in groups.items():
        succ = np.mean([t["success"] for t in ts])
        spl = np.mean([t["spl"] for t in ts])
        tt = np.mean([t["time_to_goal"] for t in ts])
        lines.append(f"{name:<24}{len(ts):>7}{100 * succ:>8.0f}%{spl:>7.2f}{tt:>10.1f}")
    m = metrics.get("map", {})
    if m:
        lines.append(f"map: {m.get('neurons')} neurons, {m.get('edges')} edges, "
                     f"coverage {100 * m.get('coverage', 0):.0f}% of the free floor after {m.get('watch_time_s')} s")
    for key, name in (("follow", "follow_person (paper)"), ("follow_steer", "follow_person_steer (ours)")):
        f = metrics.get(key, {})
        if f:
            lines.append(f"{name}: mean distance {f.get('mean_distance_m', math.nan):.2f} m")
    return "\n".join(lines)


def _write_outputs(stage: Path, session: Any, protocol: Any, metrics: dict[str, Any]) -> None:
    from nao_bt.experiment.plots import (narrow_path_figure_data, plot_map, plot_map_growth, plot_narrow_path,
                                         plot_object_finding, plot_trajectories)
    from nao_bt.experiment.session import TRAJECTORY_COLUMNS
    from nao_bt.model.persistence import save_map

    atomic_write_text(stage / "metrics.json", json.dumps(metrics, indent=2, sort_keys=True, default=_json_default))
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(TRAJECTORY_COLUMNS)
    w.writerows(session.log.rows)
    atomic_write_text(stage / "trajectory.csv", buf.getvalue())
    atomic_write_text(stage / "events.json", json.dumps(session.log.events, indent=1, default=_json_default))
    smap = session.map
    if smap is not None and smap.n_neurons > 0:
        save_map(stage / "map.npz", smap)
        plot_map(stage / "map.png", session.log.last_ceiling, smap.graph.positions(), smap.graph.edges(), smap.graph.weights())
    growth = metrics.get("map", {}).get("coverage_over_time")
    if growth:
        stop = metrics["map"].get("watch_time_s") if metrics["map"].get("stopped_growing") else None
        plot_map_growth(stage / "map_growth.png", {f"seed {metrics.get('seed')}": growth},
                        stops=None if stop is None else {f"seed {metrics.get('seed')}": float(stop)},
                        title=f"map learning, {Path(str(metrics.get('world', ''))).stem} (Fig. 5E-G)"
                        + ("" if stop is None else "; v: the stop rule ended it"))
    if protocol is not None and protocol.trajectories:
        plot_trajectories(stage / "trials.png", session.log.last_ceiling, protocol.trajectories, protocol.goals)
        found = protocol.result.extra.get("find_object")
        if isinstance(found, dict) and found.get("summary"):
            plot_object_finding(stage / "objects.png", found["summary"], "find_object (Fig. 6B)")
        narrow = protocol.result.extra.get("narrow_path")
        if isinstance(narrow, dict) and narrow.get("tests"):
            plot_narrow_path(stage / "narrow_path.png", *narrow_path_figure_data(narrow), title="narrow path (Fig. 8B)")


def _json_default(o: Any) -> Any:
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    return repr(o)


def _open_stage(out: Path) -> tuple[Path, OutputLock]:
    """Clean up after killed runs, take the lock on ``out`` and create the hidden stage beside it.

    Stale stages and temporary files of dead processes in ``out``'s parent are removed first;
    ``out`` itself is not created (it appears only when the results move into place).

    Raises:
        ConfigError: ``out`` is not a folder, its folder cannot be written, or another live run is
            writing into it.
    """
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {out}: exists and is not a folder")
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        remove_stale(out.parent)
        lock = OutputLock(out)
        if not lock.acquire():
            who = f" (pid {lock.holder})" if lock.holder else ""
            raise ConfigError(f"--out {out}: another run{who} is writing into this folder; choose another --out")
    except OSError as exc:
        raise ConfigError(f"--out {out}: cannot write in {out.parent} ({exc.strerror or exc})") from None
    try:
        return make_stage(out), lock
    except OSError as exc:
        lock.release()
        raise ConfigError(f"--out {out}: cannot write in {out.parent} ({exc.strerror or exc})") from None


def _move_aside(src: Path, out: Path, label: str, when: float) -> Path:
    """Rename ``src`` to the new folder ``OUT-LABEL-YYYYmmdd-HHMMSS`` (``-2``, ``-3``, ... if taken).

    Args:
        src: the folder to move.
        out: the results folder whose name the new one extends.
        label: "interrupted" or "previous".
        when: the time in the name, [s] since the epoch.
    """
    base = f"{out.name}-{label}-{datetime.fromtimestamp(when).strftime('%Y%m%d-%H%M%S')}"
    for k in range(1, 10_000):
        dest = out.with_name(base if k == 1 else f"{base}-{k}")
        try:
            dest.mkdir()  # claims the name; renaming onto one's own empty folder is atomic
        except FileExistsError:
            continue
        os.replace(src, dest)
        return dest
    raise RuntimeError(f"no free name for {base} in {out.parent}")


def _finish(stage: Path, out: Path, complete: bool) -> tuple[Path, Path | None]:
    """Move the staged results into place; no earlier run in ``out`` is ever overwritten or lost.

    Partial results go into an empty (or missing) ``out``, else beside it as OUT-interrupted-<now>.
    Complete results become ``out``; an earlier run there is first renamed to OUT-previous-<the
    time it was written>.

    Returns:
        (where the results are, where the earlier run was moved or None).
    """
    kept = None
    if out.exists() and any(out.iterdir()):
        if not complete:
            return _move_aside(stage, out, "interrupted", time.time()), None
        marker = out / "metrics.json"
        kept = _move_aside(out, out, "previous", (marker if marker.exists() else out).stat().st_mtime)
    os.replace(stage, out)  # onto a missing or empty folder: atomic
    return out, kept


def _quiet(*streams: Any) -> None:
    """Send ``streams`` (default stdout and stderr) to /dev/null: their reader went away (a closed terminal)."""
    null = os.open(os.devnull, os.O_WRONLY)
    for stream in streams or (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
        try:
            os.dup2(null, stream.fileno())
        except (OSError, ValueError):
            pass
    os.close(null)


def _report(text: str, err: bool = False) -> None:
    """Print ``text`` (a closed terminal after SIGHUP is no error: the results are written already)."""
    stream = sys.stderr if err else sys.stdout
    try:
        print(text, file=stream, flush=True)
    except OSError:
        _quiet(stream)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the protocol or one task; see parse_args.

    SIGINT, SIGTERM and SIGHUP stop the run at the next tick and keep what was measured (exit
    128 + the signal: 130, 143, 129); a second signal does not cut the writing short.
    """
    args = parse_args(argv)
    with interrupting():  # a signal while checking the inputs ends the command at once; nothing was created
        world_cfg, smap, query, choice = _check_inputs(args)
    stop = StopFlag()
    with deferred_stop(stop):
        return _main(args, world_cfg, smap, query, choice, stop)


def _main(args: argparse.Namespace, world_cfg: Any, smap: Any, query: Any, choice: Any, stop: StopFlag) -> int:
    """Build the world, stage, run and finish (signals already deferred to ``stop``); returns the exit code."""
    from nao_bt.sim.world import World

    wall0 = time.perf_counter()
    # the world is built (and so every world-derived check made) before anything is created under --out
    world = World(world_cfg, seed=args.seed)
    out = args.out or Path("runs") / datetime.now().strftime("%Y%m%d-%H%M%S")
    out = out.resolve()
    try:
        stage, lock = _open_stage(out)
    except BaseException:
        world.close()
        raise
    try:
        return _run(args, world, smap, query, choice, out, stage, stop, wall0)
    finally:
        lock.release()


def _run(args: argparse.Namespace, world: Any, smap: Any, query: Any, choice: Any, out: Path, stage: Path,
         stop: StopFlag, wall0: float) -> int:
    """Run into ``stage`` and move the results to ``out`` (see _finish); returns the exit code."""
    from nao_bt.experiment.protocol import Protocol, ProtocolConfig
    from nao_bt.experiment.run_config import run_config
    from nao_bt.experiment.session import Session

    pcfg = ProtocolConfig()
    if args.quick:
        pcfg = ProtocolConfig(learn_time=150.0, explore_time=240.0, person_trials=2, narrow_trials=2,
                              trial_time=120.0, follow_time=30.0)
    if args.person_trials is not None:
        import dataclasses

        pcfg = dataclasses.replace(pcfg, person_trials=args.person_trials)
    if args.object_experiments is not None:
        import dataclasses

        pcfg = dataclasses.replace(pcfg, object_experiments=args.object_experiments)

    viewer = None
    try:
        if args.viz or args.record is not None:
            from nao_bt.viz.hook import RunViewer

            viewer = RunViewer(world, live=args.viz, record=args.record)
        session = Session(world, seed=args.seed, sensorimotor_map=smap, viewer=viewer,
                          realtime=args.realtime or (args.viz and not args.fast))
        session.stop = stop  # a signal ends the run at the next tick boundary, like Ctrl-C
        progress = Progress()
        protocol = Protocol(session, pcfg, on_tick=progress, map_config=choice.config)
        complete = True
        try:
            if args.task == "protocol":
                protocol.run()
            else:
                label = args.query_image.stem if args.query_image is not None else "query"
                protocol.run_task(args.task, query_image=query, max_time=args.time, query_label=label)
            complete = not protocol.result.interrupted
        except KeyboardInterrupt:  # also StopRequested (a signal), raised between two ticks
            complete = False
        finally:
            progress.close()
        metrics = {
            "world": str(args.world), "task": args.task, "seed": args.seed, "complete": complete,
            "sim_time_s": round(world.t, 3),
            "map": protocol.result.map, "follow": protocol.result.follow,
            "follow_steer": protocol.result.follow_steer, "extra": protocol.result.extra,
            "trials": [t.to_dict() for t in protocol.result.trials],
            "config": run_config(session, protocol, _command_line(args), args.world, model_preset=choice.label),
            "pacing": {"realtime": session.realtime, "period_s": session.pacer.period,
                       "ticks": session.pacer.ticks, "late_ticks": session.pacer.late},
        }
        _write_outputs(stage, session, protocol, metrics)
        if viewer is not None:
            viewer.close()
    except BaseException:
        if viewer is not None:
            try:
                viewer.close()
            except Exception as exc:  # the run's own error matters more than the replay's
                print(f"could not finish the viewer: {exc}", file=sys.stderr)
        world.close()
        if any(stage.iterdir()):
            dest, _ = _finish(stage, out, complete=False)
            _report(f"partial results in {dest}", err=True)
        else:
            shutil.rmtree(stage, ignore_errors=True)
        raise
    world.close()
    dest, kept = _finish(stage, out, complete)
    _report(_summary_table(metrics))
    if session.realtime:
        _report(f"\nrealtime: {session.pacer.late} of {session.pacer.ticks} ticks late "
                f"(missed their {1000 * session.pacer.period:.0f} ms slot)")
    if kept is not None:
        _report(f"\nthe earlier run in {out} is kept in {kept}")
    _report(f"\nwall time {time.perf_counter() - wall0:.0f} s for {world.t:.0f} s simulated; results in {dest}"
            + ("" if complete else " (interrupted: partial results)"))
    if stop.signum is not None:
        return exit_code(stop.signum)
    return 0 if complete else 130


def cli() -> None:
    """Console-script entry point (nao-bt-run)."""
    sys.exit(run_main(main))


if __name__ == "__main__":
    cli()

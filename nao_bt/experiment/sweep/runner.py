"""Running a sweep's cells on a local process pool or a Ray cluster: skip complete cells, record failures, tabulate."""

from __future__ import annotations

import json
import logging
import os
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ThreadPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from nao_bt.errors import ConfigError
from nao_bt.experiment.sweep.cell import CELL_FILE, Cell, is_complete, read_json, recorded_params
from nao_bt.experiment.sweep.execute import Outcome, run_command, run_remote, unpack
from nao_bt.experiment.sweep.tables import cell_rows, format_summary, summary_rows, trial_rows, write_csv
from nao_bt.io import atomic_write_text

#: The sweep's state file in its output folder: every cell's status, exit code, wall time, error.
STATE_FILE = "sweep.json"
#: Columns the trial and cell tables start with.
FIRST_COLUMNS: tuple[str, ...] = ("cell", "world", "task", "seed")


@dataclass
class SweepResult:
    """What a sweep did.

    Attributes:
        out: the sweep's output folder.
        cells: every cell of the grid, in order.
        state: cell folder name -> its record (params, status, exit_code, wall_s, host, stderr_tail).
        ran: names of the cells run this time.
        skipped: names of the cells already complete.
        failed: names of the cells that did not finish (this time).
        summary: the printed summary table.
    """

    out: Path
    cells: list[Cell]
    state: dict[str, dict[str, Any]]
    ran: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    failed: list[str] = field(default_factory=list)
    summary: str = ""


def _canonical(params: dict[str, Any]) -> Any:
    """Parameters as they read back from JSON (for comparing with a cell.json)."""
    return json.loads(json.dumps(params, sort_keys=True))


def plan(cells: Sequence[Cell], out: Path, rerun: bool = False) -> tuple[list[Cell], list[Cell]]:
    """Split the grid into cells to run and cells already complete.

    Args:
        cells: the grid.
        out: the sweep's output folder.
        rerun: run every cell, complete or not.

    Returns:
        (to run, complete).

    Raises:
        ConfigError: two cells share a folder name, or a complete folder was made with other parameters.
    """
    seen: dict[str, Cell] = {}
    for c in cells:
        name = c.folder_name()
        if name in seen:
            raise ConfigError(f"cells {seen[name].params()} and {c.params()} share the folder name {name!r}; "
                              "give their worlds or tasks different file names")
        seen[name] = c
    todo, done = [], []
    for c in cells:
        folder = out / c.folder_name()
        rec = recorded_params(folder)
        if rec is not None and _canonical(rec) != _canonical(c.params()):
            raise ConfigError(f"{folder}: made with other parameters ({rec}, now {c.params()}); "
                              "give the sweep another out folder or remove this one")
        (done if is_complete(folder) and not rerun else todo).append(c)
    return todo, done


def _local(jobs: int, items: list[tuple[Cell, list[str]]], out: Path) -> Iterator[tuple[Cell, Outcome]]:
    """Run cells on a pool of ``jobs`` worker threads, each waiting for one nao_bt.run process; yield as they end."""
    pool = ThreadPoolExecutor(max_workers=jobs)
    futures: dict[Future[Outcome], Cell] = {pool.submit(run_command, argv, out / c.folder_name()): c
                                            for c, argv in items}
    try:
        pending = set(futures)
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for f in finished:
                yield futures[f], f.result()
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _ray(address: str, jobs: int, items: list[tuple[Cell, list[str]]], out: Path) -> Iterator[tuple[Cell, Outcome]]:
    """Run cells as Ray tasks (one CPU each) on a cluster, or on this machine for address "local"; yield as they end.

    Each task runs its cell into a temporary folder on its worker and returns the files, which
    are put into the sweep's folder here (no shared file system needed; every machine needs the
    same checkout and Python environment).
    """
    try:
        import ray
    except ImportError:
        raise ConfigError("--ray: Ray is not installed; install it with pip install -e '.[ray]'") from None
    if address == "local":
        ray.init(address="local", num_cpus=jobs, include_dashboard=False, logging_level=logging.WARNING)
    else:
        try:
            ray.init(address=address, logging_level=logging.WARNING)
        except (ConnectionError, ValueError) as exc:
            raise ConfigError(f"--ray: cannot join the Ray cluster at {address!r} "
                              f"({str(exc).splitlines()[0] if str(exc) else type(exc).__name__})") from None
    try:
        task = ray.remote(num_cpus=1)(run_remote)
        refs = {task.remote(argv, c.folder_name()): c for c, argv in items}
        pending = list(refs)
        while pending:
            finished, pending = ray.wait(pending, num_returns=1)
            for ref in finished:
                cell = refs[ref]
                try:
                    outcome, files = ray.get(ref)
                except ray.exceptions.RayError as exc:
                    yield cell, Outcome(-1, 0.0, f"Ray task failed: {exc}"[-2000:], "?")
                    continue
                folder = out / cell.folder_name()
                if files and (not is_complete(folder) or _complete_bytes(files.get("metrics.json"))):
                    unpack(files, folder)  # never a partial remote run over a complete local one
                yield cell, outcome
    finally:
        ray.shutdown()


def _complete_bytes(data: bytes | None) -> bool:
    """Whether a metrics.json's bytes say the run is complete (False for missing or broken JSON)."""
    try:
        m = json.loads(data) if data is not None else None
    except (json.JSONDecodeError, UnicodeDecodeError):
        return False
    return isinstance(m, dict) and m.get("complete") is True


def _load_state(out: Path) -> dict[str, dict[str, Any]]:
    s = read_json(out / STATE_FILE)
    return dict(s.get("cells", {})) if isinstance(s, dict) else {}


def _save_state(out: Path, state: dict[str, dict[str, Any]]) -> None:
    atomic_write_text(out / STATE_FILE, json.dumps({"cells": state}, indent=1, sort_keys=True))


def run_sweep(cells: Sequence[Cell], out: Path, jobs: int | None = None, ray: str | None = None,
              rerun: bool = False, command: Callable[[Cell], list[str]] = Cell.command,
              progress: bool = True, on_cell: Callable[[Cell, dict[str, Any]], None] | None = None) -> SweepResult:
    """Run every cell not yet complete, then write the tables (trials.csv, cells.csv, summary.csv).

    Args:
        cells: the grid.
        out: the sweep's output folder; each cell writes its own folder in it.
        jobs: cells at once on this machine (None: the number of cores); with ``ray`` "local" the
            CPUs of the local Ray instance.
        ray: None for the local pool, "local" to start Ray on this machine, or a cluster's address.
        rerun: run complete cells again too.
        command: the command line of a cell (with OUT_TOKEN and PYTHON_TOKEN; default nao_bt.run).
        progress: show a progress bar over the cells (stderr).
        on_cell: called with each finished cell and its record.

    Returns:
        What ran, what was skipped, what failed, and the summary.
    """
    from tqdm import tqdm

    out = Path(out).resolve()
    jobs = max(1, jobs or os.cpu_count() or 1)
    todo, done = plan(cells, out, rerun)
    out.mkdir(parents=True, exist_ok=True)
    state = _load_state(out)
    result = SweepResult(out=out, cells=list(cells), state=state)
    for c in done:
        name = c.folder_name()
        rec = state.get(name, {})
        state[name] = {**rec, "params": c.params(), "status": "complete"}
        result.skipped.append(name)
    if done and progress:
        print(f"{len(done)} of {len(cells)} cells already complete in {out}", file=sys.stderr)
    items = [(c, command(c)) for c in todo]
    bar = tqdm(total=len(items), unit="cell", desc="sweep", file=sys.stderr, disable=not progress or not items,
               dynamic_ncols=True)
    try:
        runs = _ray(ray, jobs, items, out) if ray is not None else _local(jobs, items, out)
        for cell, outcome in runs:
            name = cell.folder_name()
            folder = out / name
            ok = outcome.exit_code == 0 and is_complete(folder)
            rec: dict[str, Any] = {"params": cell.params(), "status": "complete" if ok else "failed",
                                   "exit_code": outcome.exit_code, "wall_s": round(outcome.wall_s, 3),
                                   "host": outcome.host, "finished": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
            if ok:
                atomic_write_text(folder / CELL_FILE, json.dumps({"name": name, "params": cell.params(),
                                                                   "wall_s": rec["wall_s"], "host": outcome.host},
                                                                  indent=1, sort_keys=True))
            else:
                rec["stderr_tail"] = outcome.stderr_tail or ("exit 0 but no complete metrics.json"
                                                             if outcome.exit_code == 0 else "")
                result.failed.append(name)
                bar.write(f"cell {name} failed (exit {outcome.exit_code}): "
                          f"{(outcome.stderr_tail.splitlines() or [''])[-1]}")
            state[name] = rec
            result.ran.append(name)
            _save_state(out, state)
            if on_cell is not None:
                on_cell(cell, rec)
            bar.set_postfix_str(f"failed={len(result.failed)}", refresh=False)
            bar.update(1)
    finally:
        bar.close()
        for c in todo:  # stopped (Ctrl-C) before these ended: a rerun runs them
            name = c.folder_name()
            if name not in result.ran:
                state[name] = {"params": c.params(), "status": "interrupted" if (out / name).exists() else "not run"}
        _save_state(out, state)
    result.summary = write_tables(result)
    return result


def write_tables(result: SweepResult) -> str:
    """Write trials.csv, cells.csv and summary.csv into the sweep's folder; return the printed summary."""
    loaded = [(c.folder_name(), c.params(), read_json(result.out / c.folder_name() / "metrics.json"))
              for c in result.cells]
    params = list(dict.fromkeys(k for _, p, _ in loaded for k in p))
    trials = trial_rows(loaded)
    write_csv(result.out / "trials.csv", trials, FIRST_COLUMNS)
    write_csv(result.out / "cells.csv", cell_rows(loaded, result.state), FIRST_COLUMNS)
    summ = summary_rows(trials, params)
    write_csv(result.out / "summary.csv", summ, ("world", "task"))
    return format_summary(summ, params)

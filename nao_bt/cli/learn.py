"""Learn a sensorimotor map from a person trajectory CSV: python -m nao_bt.learn TRAJECTORY.csv --out MAP.npz."""

from __future__ import annotations

import argparse
import math
import sys
import time
from array import array
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from tqdm import tqdm

from nao_bt.cli.common import run_main
from nao_bt.cli.signals import interrupting
from nao_bt.csv_rows import csv_rows
from nao_bt.errors import ConfigError, TrajectoryError
from nao_bt.io import remove_stale
from nao_bt.limits import CSV_COORD_ABS, CSV_TIME_ABS_S
from nao_bt.model.config import MapConfig
from nao_bt.model.persistence import save_map
from nao_bt.model.sensorimotor_map import SensorimotorMap

REQUIRED_COLUMNS = ("t", "x", "y")


def read_trajectory(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Read a trajectory CSV with a header naming at least the columns t, x, y.

    Args:
        path: the CSV file; t in seconds, x and y in pixels (or metres, see --metres-per-pixel).

    Returns:
        (t, xy): times, shape (n,), [s], and positions, shape (n, 2), in the file's unit.

    Raises:
        TrajectoryError: missing or empty file, missing columns, a non-numeric, NaN or infinite
            value (with its line number), a row with too few fields, or decreasing time.
    """
    p = Path(path)
    header: list[str] | None = None
    cols: list[int] = []
    data = array("d")
    prev_t = -math.inf
    for line, row in csv_rows(p):
        if header is None:
            header = row
            names = [h.strip().lower() for h in header]
            missing = [c for c in REQUIRED_COLUMNS if c not in names]
            if missing:
                raise TrajectoryError(f"{p}: line {line}: header {_show(header)} lacks column(s) "
                                      f"{', '.join(missing)} (expected t,x,y)")
            cols = [names.index(c) for c in REQUIRED_COLUMNS]
            continue
        vals = []
        for col, name in zip(cols, REQUIRED_COLUMNS):
            if col >= len(row):
                raise TrajectoryError(f"{p}: line {line}: no value for column {name!r} "
                                      f"({len(row)} fields, header has {len(header)})")
            cell = row[col].strip()
            try:
                v = float(cell)
            except ValueError:
                raise TrajectoryError(f"{p}: line {line}: column {name!r}: expected a number, "
                                      f"got {_show([cell])}") from None
            if not math.isfinite(v):
                raise TrajectoryError(f"{p}: line {line}: column {name!r}: expected a finite number, got {cell!r}")
            bound = CSV_TIME_ABS_S if name == "t" else CSV_COORD_ABS
            if abs(v) > bound:
                raise TrajectoryError(f"{p}: line {line}: column {name!r}: {cell} is out of range, "
                                      f"|{name}| <= {bound:g} accepted")
            vals.append(v)
        if vals[0] < prev_t:
            raise TrajectoryError(f"{p}: line {line}: column 't': time goes backwards ({prev_t} then {vals[0]})")
        prev_t = vals[0]
        data.extend(vals)
    if header is None:
        raise TrajectoryError(f"{p}: empty file, expected a header with columns t,x,y and samples")
    if not data:
        raise TrajectoryError(f"{p}: no samples after the header")
    arr = np.frombuffer(data, dtype=np.float64).reshape(-1, 3)
    return arr[:, 0].copy(), arr[:, 1:].copy()


def _show(row: list[str]) -> str:
    """Fields for messages, at most 60 characters."""
    text = repr(",".join(row))
    return text if len(text) <= 60 else text[:57] + "..."


def learn_map(t: np.ndarray, xy_px: np.ndarray, max_gap: float = 1.0, config: MapConfig | None = None,
              progress: bool = True) -> tuple[SensorimotorMap, float]:
    """Learn spatial and action memory from a trajectory; a time gap > max_gap starts a new track.

    Args:
        t: times, shape (n,), [s].
        xy_px: positions, shape (n, 2), [px].
        max_gap: longest time between samples of one track (no transition learned across), [s].
        config: map parameters (paper defaults).
        progress: show a tqdm progress bar on stderr.

    Returns:
        (the map, the learning time [s]).
    """
    smap = SensorimotorMap(config)
    cuts = np.flatnonzero(np.diff(t) > max_gap) + 1
    t0 = time.perf_counter()
    with tqdm(total=len(t), unit="sample", disable=not progress, file=sys.stderr, mininterval=0.2) as bar:
        for seg in np.split(xy_px, cuts):
            smap.forget_person()
            smap.learn_trajectory(seg, callback=bar.update, every=2000)
    return smap, time.perf_counter() - t0


def build_parser() -> argparse.ArgumentParser:
    """The command line of nao_bt.learn."""
    ap = argparse.ArgumentParser(
        prog="python -m nao_bt.learn",
        description="Learn the sensorimotor map (GWR spatial memory + Sigma-Pi action memory) from a person "
                    "trajectory seen by the ceiling camera, and save it as one .npz.")
    ap.add_argument("trajectory", help="CSV with a header and columns t [s], x, y (ceiling-image pixels, x right, "
                                       "y down; or metres along the same axes with --metres-per-pixel)")
    ap.add_argument("--out", required=True, help="the map file to write (.npz); written only on success")
    ap.add_argument("--metres-per-pixel", type=float, default=None, metavar="M",
                    help="x and y are in metres: divide by M to get pixels")
    ap.add_argument("--max-gap", type=float, default=1.0, metavar="S",
                    help="a gap longer than S seconds between samples starts a new track (default 1.0)")
    ap.add_argument("--seed", type=int, default=0,
                    help="seed of the run (learning is deterministic; kept for uniformity with other commands)")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    return ap


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command; NaoBtError subclasses are turned into exit code 2 by run_main."""
    args = build_parser().parse_args(argv)
    out = Path(args.out)
    try:
        if not out.parent.is_dir():
            raise ConfigError(f"--out {out}: folder {out.parent} does not exist")
        if out.exists() and not out.is_file():
            raise ConfigError(f"--out {out}: exists and is not a regular file")
    except (OSError, ValueError) as exc:  # a name too long, a NUL byte
        raise ConfigError(f"--out {str(out)[:200]}: unusable path ({exc.__class__.__name__})") from None
    if args.metres_per_pixel is not None and not (math.isfinite(args.metres_per_pixel) and args.metres_per_pixel > 0):
        raise ConfigError(f"--metres-per-pixel: expected a positive number, got {args.metres_per_pixel}")
    if not (math.isfinite(args.max_gap) and args.max_gap > 0):
        raise ConfigError(f"--max-gap: expected a positive number of seconds, got {args.max_gap}")
    remove_stale(out.parent, name=out.name)  # temporaries of earlier, killed saves of this map
    with interrupting():  # SIGTERM/SIGHUP end it like Ctrl-C: no map written, no temporary left (exit 143/129)
        t, xy = read_trajectory(args.trajectory)
        if args.metres_per_pixel is not None:
            with np.errstate(all="ignore"):  # checked just below
                xy = xy / args.metres_per_pixel
            if not np.all(np.abs(xy) <= CSV_COORD_ABS):
                raise ConfigError(f"--metres-per-pixel {args.metres_per_pixel}: puts positions beyond "
                                  f"{CSV_COORD_ABS:g} px; expected a larger scale")
        smap, dt = learn_map(t, xy, args.max_gap, progress=not args.no_progress)
        save_map(out, smap)
    rate = len(t) / dt if dt > 0 else math.inf
    print(f"nodes {smap.n_neurons}  edges {smap.n_edges}  samples {len(t)}  "
          f"learning {rate:,.0f} samples/s  -> {out}")
    return 0


def cli() -> None:
    """Console-script entry point (nao-bt-learn)."""
    sys.exit(run_main(main))


if __name__ == "__main__":
    cli()

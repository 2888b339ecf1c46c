"""A sweep's tidy tables: one row per trial and per cell, and a summary per cell group with 95 % intervals."""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats

from nao_bt.io import atomic_write_text

#: Two-sided 95 % normal quantile (Wilson interval).
Z95: float = float(stats.norm.ppf(0.975))
#: Per-cell figures copied from metrics.json into cells.csv: column -> (section, key).
CELL_FIGURES: dict[str, tuple[str, str]] = {
    "map.neurons": ("map", "neurons"), "map.edges": ("map", "edges"), "map.coverage": ("map", "coverage"),
    "map.watch_time_s": ("map", "watch_time_s"), "follow.mean_distance_m": ("follow", "mean_distance_m"),
    "follow_steer.mean_distance_m": ("follow_steer", "mean_distance_m"),
}


def wilson(successes: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a success rate.

    Args:
        successes: successful trials, k.
        n: trials.
        z: normal quantile (Z95: a 95 % interval).

    Returns:
        (low, high) in [0, 1]; (nan, nan) for n = 0.
    """
    if n <= 0:
        return math.nan, math.nan
    p = successes / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return max(0.0, centre - half), min(1.0, centre + half)


def mean_ci(values: Iterable[Any], level: float = 0.95) -> tuple[float, float, int]:
    """Mean and the half-width of its Student-t confidence interval over the finite values.

    Args:
        values: numbers (None and non-finite ones are left out).
        level: confidence level.

    Returns:
        (mean, half-width, n); the half-width is nan for n < 2, the mean nan for n = 0.
    """
    v = np.array([float(x) for x in values if x is not None and math.isfinite(float(x))])
    n = len(v)
    if n == 0:
        return math.nan, math.nan, 0
    if n == 1:
        return float(v[0]), math.nan, 1
    half = float(stats.t.ppf(0.5 + level / 2, n - 1) * v.std(ddof=1) / math.sqrt(n))
    return float(v.mean()), half, n


def rate_text(successes: int, n: int) -> str:
    """A rate as the pages show it: percentage, count and 95 % Wilson interval, e.g. "45 % (9/20) [26, 66] %".

    Args:
        successes: successful trials, k.
        n: trials (0: "n/a (0 trials)").
    """
    if n <= 0:
        return "n/a (0 trials)"
    lo, hi = wilson(successes, n)
    return f"{100 * successes / n:.0f} % ({successes}/{n}) [{100 * lo:.0f}, {100 * hi:.0f}] %"


def mean_text(values: Iterable[Any], spec: str = ".2f", count: bool = True) -> str:
    """A mean as the pages show it: mean +- the half-width of its 95 % Student-t interval, and n.

    Args:
        values: numbers (None and non-finite ones are left out).
        spec: format of the mean and half-width.
        count: append "(n = ...)".
    """
    mean, half, n = mean_ci(values)
    if n == 0:
        return "n/a"
    return _pm(mean, half, spec) + (f" (n = {n})" if count else "")


def trial_rows(cells: Sequence[tuple[str, Mapping[str, Any], Mapping[str, Any] | None]]) -> list[dict[str, Any]]:
    """One row per trial of every cell: the cell's name and parameters, the experiment, the trial's figures.

    Args:
        cells: (folder name, parameters, parsed metrics.json or None) per cell.

    Returns:
        Rows; ``experiment`` is the trial's task (e.g. go_to_person, find_object:book), ``trial``
        its number within the cell's experiment (1, 2, ...).
    """
    rows: list[dict[str, Any]] = []
    for name, params, metrics in cells:
        counts: dict[str, int] = {}
        for t in (metrics or {}).get("trials", []):
            exp = str(t.get("task"))
            counts[exp] = counts.get(exp, 0) + 1
            row = {"cell": name, **params, "experiment": exp, "trial": counts[exp]}
            row.update({k: v for k, v in sorted(t.items()) if k != "task"})
            rows.append(row)
    return rows


def cell_rows(cells: Sequence[tuple[str, Mapping[str, Any], Mapping[str, Any] | None]],
              state: Mapping[str, Mapping[str, Any]]) -> list[dict[str, Any]]:
    """One row per cell: name, parameters, status, exit code, wall and simulated time, map and follow figures.

    Args:
        cells: (folder name, parameters, parsed metrics.json or None) per cell.
        state: the sweep's state per cell name (status, exit_code, wall_s).
    """
    rows = []
    for name, params, metrics in cells:
        st = state.get(name, {})
        m = metrics or {}
        row = {"cell": name, **params, "status": st.get("status"), "exit_code": st.get("exit_code"),
               "complete": m.get("complete"), "trials": len(m.get("trials", [])), "sim_time_s": m.get("sim_time_s"),
               "wall_s": st.get("wall_s")}
        for col, (sec, key) in CELL_FIGURES.items():
            sect = m.get(sec)
            row[col] = sect.get(key) if isinstance(sect, Mapping) else None
        rows.append(row)
    return rows


def summary_rows(trials: Sequence[Mapping[str, Any]], params: Sequence[str]) -> list[dict[str, Any]]:
    """Per cell group (every parameter but the seed) and experiment: success with its 95 % Wilson interval,
    SPL and time with the mean's 95 % Student-t interval (time over all trials; a failed one counts its duration).

    Args:
        trials: rows of trial_rows.
        params: the parameter columns (the seed among them is pooled over).
    """
    keys = [p for p in params if p != "seed"] + ["experiment"]
    groups: dict[tuple[Any, ...], list[Mapping[str, Any]]] = {}
    for r in trials:
        groups.setdefault(tuple(r.get(k) for k in keys), []).append(r)
    out = []
    for key, rs in groups.items():
        k = sum(bool(r.get("success")) for r in rs)
        lo, hi = wilson(k, len(rs))
        spl, spl_h, _ = mean_ci(r.get("spl") for r in rs)
        tt, tt_h, _ = mean_ci(r.get("time_to_goal") for r in rs)
        out.append({**dict(zip(keys, key)), "seeds": len({r.get("seed") for r in rs}), "trials": len(rs),
                    "successes": k, "success": k / len(rs), "success_lo95": lo, "success_hi95": hi,
                    "spl_mean": spl, "spl_ci95": spl_h, "time_mean_s": tt, "time_ci95_s": tt_h})
    return out


def to_csv(rows: Sequence[Mapping[str, Any]], first: Sequence[str] = ()) -> str:
    """CSV text of rows: the columns ``first`` (those present), then every other key in order of appearance.

    None is written as an empty field, floats with repr (round-trip exact).
    """
    cols = list(dict.fromkeys([c for c in first if any(c in r for r in rows)] + [k for r in rows for k in r]))
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for r in rows:
        w.writerow(["" if r.get(c) is None else r.get(c) for c in cols])
    return buf.getvalue()


def write_csv(path: Path, rows: Sequence[Mapping[str, Any]], first: Sequence[str] = ()) -> None:
    """Write rows as CSV atomically (see to_csv)."""
    atomic_write_text(path, to_csv(rows, first))


def number_text(x: Any, spec: str = ".2f") -> str:
    """A number as the pages show it, "n/a" for None or a non-finite value."""
    return "n/a" if x is None or not math.isfinite(float(x)) else format(float(x), spec)


def markdown_table(head: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    """The lines of a markdown table: header, rule, one line per row."""
    return ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)] + ["| " + " | ".join(r) + " |" for r in rows]


def _pm(mean: float, half: float, spec: str) -> str:
    if not math.isfinite(mean):
        return "n/a"
    return format(mean, spec) + ("" if not math.isfinite(half) else " +- " + format(half, spec))


def format_summary(rows: Sequence[Mapping[str, Any]], params: Sequence[str]) -> str:
    """The summary as a plain-text table; only the parameters that differ between groups are shown."""
    if not rows:
        return "no trials to summarize"
    shown = [p for p in params if p != "seed" and len({repr(r.get(p)) for r in rows}) > 1] + ["experiment"]
    head = shown + ["seeds", "trials", "success [95% CI]", "SPL (+- 95% CI)", "time [s] (+- 95% CI)"]
    body = []
    for r in rows:
        succ = f"{100 * r['success']:.0f} % [{100 * r['success_lo95']:.0f}, {100 * r['success_hi95']:.0f}]"
        body.append([str(r.get(p, "")) for p in shown] + [str(r["seeds"]), str(r["trials"]), succ,
                                                          _pm(r["spl_mean"], r["spl_ci95"], ".2f"),
                                                          _pm(r["time_mean_s"], r["time_ci95_s"], ".1f")])
    widths = [max(len(h), *(len(b[i]) for b in body)) for i, h in enumerate(head)]
    lines = ["  ".join(h.ljust(w) for h, w in zip(head, widths)), "  ".join("-" * w for w in widths)]
    lines += ["  ".join(c.ljust(w) for c, w in zip(b, widths)) for b in body]
    return "\n".join(lines)

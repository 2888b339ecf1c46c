"""PNG figures of a run: the map over the ceiling image, trial trajectories, object finding (Fig. 6B), narrow path (Fig. 8B)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402

from nao_bt.io import atomic_write_bytes  # noqa: E402


def _save(fig: plt.Figure, path: Path) -> None:
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    atomic_write_bytes(Path(path), buf.getvalue())


def plot_map(
    path: Path,
    ceiling: np.ndarray | None,
    positions: np.ndarray,
    edges: np.ndarray,
    weights: np.ndarray,
    reward: np.ndarray | None = None,
    title: str = "sensorimotor map",
) -> None:
    """Draw the map over the ceiling image, connection weights as colours (red 0 -> green 1).

    Args:
        path: PNG file to write (atomically).
        ceiling: ceiling image, shape (240, 320, 3), uint8, or None for a blank background.
        positions: neuron positions, shape (m, 2), in pixels.
        edges: undirected edges, shape (E, 2), neuron indices.
        weights: connection weights c, shape (E,), in [0, 1].
        reward: reward per neuron, shape (m,), drawn as brightness, or None.
        title: figure title.
    """
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    if ceiling is not None:
        ax.imshow(ceiling, alpha=0.6)
    else:
        ax.set_xlim(0, 320)
        ax.set_ylim(240, 0)
    pos = np.asarray(positions, dtype=float).reshape(-1, 2)
    e = np.asarray(edges, dtype=int).reshape(-1, 2)
    if len(e):
        segs = np.stack([pos[e[:, 0]], pos[e[:, 1]]], axis=1)
        lc = LineCollection(segs, cmap="RdYlGn", linewidths=1.5)
        lc.set_array(np.asarray(weights, dtype=float))
        lc.set_clim(0.0, 1.0)
        ax.add_collection(lc)
        fig.colorbar(lc, ax=ax, fraction=0.035, label="connection weight c")
    if reward is None:
        ax.scatter(pos[:, 0], pos[:, 1], s=9, c="k", zorder=3, edgecolors="none")
    else:
        r = np.asarray(reward, dtype=float)
        ax.scatter(pos[:, 0], pos[:, 1], s=9, c=r, cmap="gray", zorder=3, edgecolors="none")
    ax.set_title(f"{title}: {len(pos)} neurons, {len(e)} edges")
    ax.set_xlabel("x [px]")
    ax.set_ylabel("y [px]")
    _save(fig, path)


def plot_trajectories(
    path: Path,
    ceiling: np.ndarray | None,
    trials: Mapping[str, np.ndarray],
    goals: Mapping[str, np.ndarray] | None = None,
    title: str = "trials",
) -> None:
    """Draw each trial's robot path in ceiling pixels.

    Args:
        path: PNG file to write (atomically).
        ceiling: ceiling image (240, 320, 3) or None.
        trials: trial name -> robot path, shape (n, 2), in pixels.
        goals: trial name -> goal, shape (2,), in pixels.
        title: figure title.
    """
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    if ceiling is not None:
        ax.imshow(ceiling, alpha=0.7)
    ax.set_xlim(0, 320)
    ax.set_ylim(240, 0)
    for name, xy in trials.items():
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        if len(xy) == 0:
            continue
        (line,) = ax.plot(xy[:, 0], xy[:, 1], lw=1.5, label=name)
        ax.plot(xy[0, 0], xy[0, 1], "o", color=line.get_color(), ms=4)
        if goals is not None and name in goals:
            g = np.asarray(goals[name], dtype=float)
            ax.plot(g[0], g[1], "*", color=line.get_color(), ms=10)
    if trials:
        ax.legend(fontsize=6, loc="upper right", ncol=2)
    ax.set_title(title)
    _save(fig, path)


def plot_object_finding(path: Path, summary: Mapping[str, Mapping[str, Any]], title: str = "find_object") -> None:
    """Success per object at 30 px and at 0.5 m with 95 % Wilson intervals (the paper's Figure 6B).

    Args:
        path: PNG file to write (atomically).
        summary: object name (and "all") -> {trials, rate_px, ci_px [low, high], rate_m, ci_m}, rates in
            [0, 1] (nao_bt.experiment.object_finding.object_summary).
        title: figure title.
    """
    names = list(summary)
    x = np.arange(len(names))
    fig, ax = plt.subplots(figsize=(max(6.0, 0.9 * len(names) + 2.0), 3.8))
    for off, unit, label, colour in ((-0.2, "px", "target node within 30 px", "tab:blue"),
                                     (0.2, "m", "within 0.5 m (floor)", "tab:orange")):
        rate = np.array([summary[n][f"rate_{unit}"] for n in names], float)
        ci = np.array([summary[n][f"ci_{unit}"] for n in names], float).reshape(-1, 2)
        err = np.abs(np.stack([rate - ci[:, 0], ci[:, 1] - rate])) * 100.0
        ax.bar(x + off, 100.0 * rate, width=0.4, color=colour, label=label, yerr=np.nan_to_num(err), capsize=3)
    ax.set_xticks(x, [f"{n}\n(n={summary[n]['trials']})" for n in names], fontsize=7)
    ax.set_ylim(0, 105)
    ax.set_ylabel("success [%] (95 % Wilson interval)")
    ax.set_title(title)
    ax.legend(fontsize=7, loc="lower right")
    _save(fig, path)


#: Stages of a narrow-path test as the paper's Figure 8B names them, with the keys plot_narrow_path reads.
NARROW_STAGES: tuple[tuple[str, str], ...] = (("normal", "normal navigation"), ("adapt1", "first adaptation"),
                                              ("adapt2", "second adaptation"), ("oracle", "manual control"))


def plot_narrow_path(path: Path, tests: Sequence[Mapping[str, Any]], recovery: Sequence[Mapping[str, Any]] = (),
                     title: str = "narrow path") -> None:
    """Time per test and stage with 95 % intervals (the paper's Figure 8B), and the recovery of lowered connections.

    Args:
        path: PNG file to write (atomically).
        tests: one mapping per test: "label" and, per NARROW_STAGES key, a list of times [s] (one per
            run; nan for a trial that did not reach the person, left out of the mean and counted
            above the bar).
        recovery: one mapping per late-obstacle test: "label" and "mean_weight", the mean weight of the
            connections the obstacle lowered when it was taken away and after each further trial.
        title: figure title.
    """
    from nao_bt.experiment.sweep.tables import mean_ci  # here: the sweep package imports the protocol

    panels = 2 if recovery else 1
    fig, axes = plt.subplots(1, panels, figsize=(5.0 + 1.4 * len(tests) + 3.5 * (panels - 1), 3.8),
                             gridspec_kw={"width_ratios": [max(2, len(tests)), 1.5][:panels]})
    ax = axes[0] if panels == 2 else axes
    width = 0.8 / len(NARROW_STAGES)
    for s, (key, label) in enumerate(NARROW_STAGES):
        means, halves, failed = [], [], []
        for t in tests:
            vals = [float(v) for v in t.get(key, [])]
            m, h, n = mean_ci(vals)
            means.append(m)
            halves.append(h)
            failed.append((sum(not math.isfinite(v) for v in vals), len(vals)))
        xs = np.arange(len(tests)) + (s - 1.5) * width
        ax.bar(xs, np.nan_to_num(means), width=width, label=label, yerr=np.nan_to_num(halves), capsize=2)
        for xv, m, (k, n) in zip(xs, means, failed):
            if k:
                ax.text(xv, 0.0 if not math.isfinite(m) else m, f"{k}/{n}\nfailed", ha="center", va="bottom",
                        fontsize=6, color="tab:red")
    ax.set_xticks(np.arange(len(tests)), [str(t["label"]) for t in tests], fontsize=8)
    ax.set_ylabel("time to the person [s] (mean, 95 % t-interval)")
    ax.set_title(title)
    ax.legend(fontsize=7)
    if recovery:
        rx = axes[1]
        for r in recovery:
            w = np.asarray(r.get("mean_weight", []), float)
            rx.plot(np.arange(len(w)), w, "o-", label=str(r["label"]))
        rx.set_ylim(0, 1.05)
        rx.set_xlabel("trials after the obstacle was removed")
        rx.set_ylabel("mean weight c of the lowered connections")
        rx.set_title("recovery (Eq. 39)")
        rx.legend(fontsize=7)
    _save(fig, path)


def narrow_path_figure_data(narrow: Mapping[str, Any]) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """plot_narrow_path's tests and recovery from one run's metrics.json extra["narrow_path"].

    Args:
        narrow: the run's narrow-path record (nao_bt.experiment.adaptation.run_narrow_path).

    Returns:
        (tests, recovery) as plot_narrow_path takes them; a stage beyond the trials run is empty.
    """
    tests = []
    for t in narrow.get("tests", []):
        times = list(t.get("trial_times_s", []))
        label = f"test {t['test']}" + (" (late obstacle)" if t.get("late_obstacle") else "")
        row: dict[str, Any] = {"label": label, "oracle": [t.get("oracle_time_s", math.nan)]}
        for k, key in enumerate(("normal", "adapt1", "adapt2")):
            row[key] = times[k:k + 1]
        tests.append(row)
    recovery = [{"label": f"test {r['test']}", "mean_weight": r.get("mean_weight", [])}
                for r in narrow.get("recovery", []) if r.get("edges")]
    return tests, recovery


def plot_coverage_over_time(path: Path, series: Mapping[str, Mapping[int, np.ndarray]], title: str) -> None:
    """Coverage of the free floor over the time the map was learning, one colour (and line style) per map, one line per seed.

    Args:
        path: PNG file to write (atomically).
        series: map label -> seed -> rows (t [s], coverage in [0, 1], ...), shape (n, >= 2).
        title: figure title.
    """
    fig, ax = plt.subplots(figsize=(7.0, 4.0))
    styles = ("-", "-", "--", ":")
    for k, (label, seeds) in enumerate(series.items()):
        colour = f"C{k}"
        for j, (seed, rows) in enumerate(sorted(seeds.items())):
            r = np.asarray(rows, dtype=float)
            ax.plot(r[:, 0], 100.0 * r[:, 1], color=colour, lw=2.6 if k == 0 else 1.3, alpha=0.85,
                    ls=styles[k % len(styles)], label=label if j == 0 else None, zorder=3 - k)
            ax.plot(r[-1, 0], 100.0 * r[-1, 1], "o", color=colour, ms=4)
    ax.set_xlabel("learning time [s] (simulated)")
    ax.set_ylabel("free floor within 2 sigma of a neuron [%]")
    ax.set_ylim(0, 102)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    ax.set_title(title)
    _save(fig, path)


def plot_map_growth(path: Path, runs: Mapping[str, Sequence[Mapping[str, Any]]], target: float = 0.95,
                    stops: Mapping[str, float] | None = None, title: str = "map learning (Fig. 5E-G)") -> None:
    """Coverage, neurons and edges of maps over watch time, one line per run (the paper's Figure 5E-G as curves).

    Args:
        path: PNG file to write (atomically).
        runs: run label -> coverage samples, each with t [s], coverage [1], neurons and edges
            (nao_bt.experiment.trial_scoring.coverage_sample rows, in time order).
        target: coverage drawn as a dashed line, [1].
        stops: run label -> watch time a stop rule ended (or would have ended) learning, [s], drawn as a
            triangle (say so in the title).
        title: figure title.
    """
    fig, (ax_c, ax_n, ax_e) = plt.subplots(1, 3, figsize=(13.0, 3.8))
    for k, (label, samples) in enumerate(runs.items()):
        t = np.array([float(s["t"]) for s in samples])
        colour = f"C{k % 10}"
        for ax, key in ((ax_c, "coverage"), (ax_n, "neurons"), (ax_e, "edges")):
            y = np.array([float(s[key]) for s in samples]) * (100.0 if key == "coverage" else 1.0)
            ax.plot(t, y, lw=1.2, color=colour, label=label)
            if stops is not None and label in stops and np.isfinite(stops[label]) and len(t):
                ax.plot(stops[label], np.interp(stops[label], t, y), "v", color=colour, ms=6)
    ax_c.axhline(100.0 * target, ls="--", lw=0.8, color="k")
    ax_c.set_ylim(0.0, 101.0)
    for ax, name in ((ax_c, "coverage of the person's free floor [%]"), (ax_n, "neurons"), (ax_e, "edges")):
        ax.set_xlabel("watch time [s]")
        ax.set_ylabel(name)
        ax.grid(alpha=0.3)
    if runs:
        ax_c.legend(fontsize=6, loc="lower right", ncol=1 + len(runs) // 6)
    fig.suptitle(title)
    _save(fig, path)

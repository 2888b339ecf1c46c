"""PNG figures of a run: the map over the ceiling image, trial trajectories, object-finding success."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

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


def plot_success_bars(path: Path, names: Sequence[str], rates: Sequence[float], title: str) -> None:
    """Bar chart of success rates per object (the paper's Figure 6B).

    Args:
        path: PNG file to write (atomically).
        names: object names.
        rates: success rate per object, in [0, 1].
        title: figure title.
    """
    fig, ax = plt.subplots(figsize=(6.0, 3.5))
    ax.bar(list(names), [100.0 * r for r in rates], color="tab:blue")
    ax.set_ylim(0, 100)
    ax.set_ylabel("success [%]")
    ax.set_title(title)
    plt.setp(ax.get_xticklabels(), rotation=30, ha="right")
    _save(fig, path)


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

"""The ablation: tuned and paper, and each departure switched back from tuned or forward from paper, as a sweep grid."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from nao_bt.experiment.sweep.cell import Cell, read_json
from nao_bt.experiment.sweep.tables import mean_ci, mean_text, rate_text, wilson

#: The experiments of the ablation (nao_bt.run tasks).
ABLATION_TASKS: tuple[str, ...] = ("go_to_person", "narrow_path", "find_object")


@dataclass(frozen=True)
class Variant:
    """One model configuration of the ablation grid.

    Attributes:
        name: its label in tables and folder names, e.g. "tuned" or "tuned, obstacle.tau_1 printed".
        preset: the preset it starts from ("tuned" or "paper").
        overrides: MapConfig fields changed on top of the preset, dotted "section.field" -> value.
        departure: the departure switched ("section.field"), or None for a preset as it is.
        reason: the departure's one-line reason ("" for a preset).
    """

    name: str
    preset: str
    overrides: tuple[tuple[str, Any], ...] = ()
    departure: str | None = None
    reason: str = ""


def variants(departures: Sequence[Any]) -> list[Variant]:
    """tuned, paper, tuned with each departure switched back to its printed value, paper with each switched forward.

    Args:
        departures: objects with .section, .field, .paper_value, .tuned_value and .reason
            (nao_bt.model.presets.preset_departures()).
    """
    out = [Variant("tuned", "tuned"), Variant("paper", "paper")]
    for d in departures:
        key = f"{d.section}.{d.field}"
        out.append(Variant(f"tuned, {key} printed", "tuned", ((key, d.paper_value),), key, d.reason))
    for d in departures:
        key = f"{d.section}.{d.field}"
        out.append(Variant(f"paper, {key} tuned", "paper", ((key, d.tuned_value),), key, d.reason))
    return out


#: MapConfig fields read while a map is learned (GWR and action learning): a variant switching one of them
#: learns its own map even when the grid is given saved maps.
LEARNING_FIELDS: tuple[str, ...] = ("gwr.", "action.kappa", "action.eta", "action.learn_all_winner_edges")


def learns_its_own_map(v: Variant) -> bool:
    """Whether a variant changes a field of map learning (LEARNING_FIELDS), so a saved map cannot stand for it."""
    return any(key == f or (f.endswith(".") and key.startswith(f)) for key, _ in v.overrides for f in LEARNING_FIELDS)


def cell_map(map_file: Path | str | None, v: Variant, seed: int) -> Path | None:
    """The saved map a variant's cell of ``seed`` starts from: ``map_file`` with ``{seed}`` and ``{preset}``
    filled in, or None (the cell learns its own) when no map is given or the variant switches map learning."""
    if map_file is None or learns_its_own_map(v):
        return None
    return Path(str(map_file).format(seed=seed, preset=v.preset)).resolve()


def select(grid: Sequence[Variant], departures: Sequence[str] | None = None,
           directions: Sequence[str] = ("back", "forward")) -> list[Variant]:
    """The presets and the variants of the named departures ("section.field"; None: all) in the named directions
    ("back": tuned with the printed value; "forward": paper with the tuned value)."""
    keep = {"back": "tuned", "forward": "paper"}
    return [v for v in grid if v.departure is None
            or ((departures is None or v.departure in departures) and v.preset in {keep[d] for d in directions})]


def ablation_cells(world: Path, seeds: Sequence[int], tasks: Sequence[str], grid: Sequence[Variant],
                   person_trials: int | None = None, time: float | None = None,
                   map_file: Path | str | None = None) -> list[tuple[Variant, Cell]]:
    """The sweep cells of the grid: variants x tasks x seeds (seeds innermost), each cell one nao_bt.run.

    Args:
        world: the world file.
        seeds: the seeds of every variant and task.
        tasks: nao_bt.run tasks (ABLATION_TASKS or a subset).
        grid: the variants.
        person_trials: go_to_person trials per cell (None: nao_bt.run's default).
        time: nao_bt.run --time (each trial's budget), [s] simulated, or None.
        map_file: a saved map the cells start from, ``{seed}`` and ``{preset}`` filled in per cell (cell_map),
            or None: every cell learns its own.
    """
    return [(v, Cell(world=Path(world).resolve(), seed=s, task=t, preset=v.preset, overrides=v.overrides,
                     map=cell_map(map_file, v, s), person_trials=person_trials, time=time))
            for v in grid for t in tasks for s in seeds]


def _base(v: Variant) -> str | None:
    """The variant a variant is compared with: its preset; paper with tuned; tuned with nothing (None)."""
    if v.departure is not None:
        return v.preset
    return None if v.preset == "tuned" else "tuned"


def _trials(rows: Sequence[tuple[Variant, Cell, Mapping[str, Any] | None]], name: str | None, task: str,
            experiment: str) -> list[Mapping[str, Any]]:
    """The trials of one experiment ("go_to_person", "find_object" with its ":object" suffix) of a variant's cells
    (none for name None)."""
    return [t for v, c, m in rows if v.name == name and c.task == task
            for t in (m or {}).get("trials", []) if t["task"] == experiment or t["task"].startswith(experiment + ":")]


def _disjoint(a: tuple[float, float], b: tuple[float, float]) -> bool:
    return a[1] < b[0] or b[1] < a[0]


def _rate_row(ts: Sequence[Mapping[str, Any]], base: Sequence[Mapping[str, Any]] | None) -> list[str]:
    """Trials, rate with interval, difference to the base in percentage points, and whether the intervals are disjoint
    (None: the variant is the base)."""
    k, n = sum(bool(t.get("success")) for t in ts), len(ts)
    if base is None:
        return [str(n), rate_text(k, n), "base", ""]
    kb, nb = sum(bool(t.get("success")) for t in base), len(base)
    if n == 0 or nb == 0:
        return [str(n), rate_text(k, n), "n/a", "n/a"]
    diff = 100 * (k / n - kb / nb)
    return [str(n), rate_text(k, n), f"{diff:+.0f}", "yes" if _disjoint(wilson(k, n), wilson(kb, nb)) else "no"]


def _mean_row(values: Sequence[float], base: Sequence[float] | None, spec: str) -> list[str]:
    """Mean with interval, difference to the base's mean, and whether the intervals are disjoint (None: the base)."""
    if base is None:
        return [mean_text(values, spec), "base", ""]
    m, h, n = mean_ci(values)
    mb, hb, nb = mean_ci(base)
    if n == 0 or nb == 0:
        return [mean_text(values, spec), "n/a", "n/a"]
    disjoint = n > 1 and nb > 1 and _disjoint((m - h, m + h), (mb - hb, mb + hb))
    return [mean_text(values, spec), format(m - mb, "+" + spec), "yes" if disjoint else "no"]


def ablation_page(rows: Sequence[tuple[Variant, Cell, Mapping[str, Any] | None]], tasks: Sequence[str],
                  departures: Sequence[Any], command: str, note: str = "") -> str:
    """docs/ablation.md's text from the grid's cells and their metrics.

    Args:
        rows: (variant, cell, parsed metrics.json or None) per cell.
        tasks: the tasks run.
        departures: the departures of the grid (preset_departures()).
        command: the command line that made the page.
        note: a paragraph to add after the introduction (e.g. that every cell used one map), or "".

    Returns:
        Markdown.
    """
    grid = list(dict.fromkeys(v for v, _, _ in rows))
    seeds = sorted({c.seed for _, c, _ in rows})
    done = sum(1 for _, _, m in rows if m is not None and m.get("complete") is True)
    out = ["# Ablation: each departure from the printed model, measured", "",
           f"Each of the {len(departures)} departures of the `tuned` preset from the `paper` preset "
           "(nao_bt.model.presets.preset_departures) switched back to its printed value from `tuned`, one at a "
           f"time, and switched forward from `paper`, one at a time; seeds {', '.join(map(str, seeds))}, each cell "
           f"one `python -m nao_bt.run` ({done} of {len(rows)} cells complete). Rates carry their trial count and "
           "95 % Wilson interval, means the half-width of their 95 % Student-t interval; *differs* says whether "
           "the variant's interval and its base's are disjoint; the difference is to the base: its preset for a "
           "switched departure, tuned for paper (tuned itself has none).", ""]
    switched = sum(1 for v in grid if v.departure is not None)
    if switched < 2 * len(departures):
        out += [f"**A part of the grid**: {switched} of the {2 * len(departures)} switched variants were run "
                "(`--departures`, `--directions`); the others are not measured here.", ""]
    if note:
        out += [note, ""]
    out += ["A fast screen of the navigation departures on the model alone (a point robot on synthetic maps, 60 "
            "trials per variant, `benchmarks/ablation_screen.py`) is in [ablation_screen.md](ablation_screen.md); it "
            "says which of the cells below to run first.", ""]
    out += ["## The departures", "", "| field | paper | tuned | reason |", "|---|---|---|---|"]
    out += [f"| {d.section}.{d.field} | {d.paper_value} | {d.tuned_value} | {d.reason} |" for d in departures]
    findings: list[str] = []

    def section(title: str, head: list[str], line: Callable[[Variant], list[str]], task: str) -> None:
        out.extend(["", f"## {title}", "", "| variant | " + " | ".join(head) + " |", "|---|" + "---|" * len(head)])
        for v in grid:
            cells = line(v)
            out.append(f"| {v.name} | " + " | ".join(cells) + " |")
            found = [f"{head[i]} {c}" for i, c in enumerate(cells[:-1])
                     if " diff" in head[i] and cells[i + 1] == "yes"]
            if found:
                why = f" ({v.reason})" if v.reason else ""
                findings.append(f"- {v.name}{why}, {task}: " + ", ".join(found))

    def trials(name: str | None, task: str, experiment: str) -> list[Mapping[str, Any]] | None:
        return None if name is None else [t for t in _trials(rows, name, task, experiment)
                                          if experiment != "narrow_path" or t["task"] == "narrow_path"]

    def values(ts: list[Mapping[str, Any]] | None, key: str) -> list[float] | None:
        return None if ts is None else [t[key] for t in ts]

    if "go_to_person" in tasks:
        def person(v: Variant) -> list[str]:
            ts, base = trials(v.name, "go_to_person", "go_to_person"), trials(_base(v), "go_to_person", "go_to_person")
            return _rate_row(ts or [], base) + _mean_row(values(ts, "spl") or [], values(base, "spl"), ".2f")
        section("go_to_person: success and SPL", ["trials", "success [95 % CI]", "success diff [pp]", "differs",
                                                  "mean SPL", "SPL diff", "differs"], person, "go_to_person")
    if "narrow_path" in tasks:
        def narrow(v: Variant) -> list[str]:
            ts, base = trials(v.name, "narrow_path", "narrow_path"), trials(_base(v), "narrow_path", "narrow_path")
            return (_rate_row(ts or [], base)
                    + _mean_row(values(ts, "time_to_goal") or [], values(base, "time_to_goal"), ".1f"))
        section("Narrow path: trials reached and trial times", [
            "trials", "reached [95 % CI]", "reached diff [pp]", "differs", "mean trial time [s]", "time diff [s]",
            "differs"], narrow, "narrow_path")
        out.append("")
        out.append("Trial time: every narrow-path trial, a trial that did not reach the person counting the time it "
                   "used (its budget).")
    if "find_object" in tasks:
        def objects(v: Variant) -> list[str]:
            return _rate_row(trials(v.name, "find_object", "find_object") or [],
                             trials(_base(v), "find_object", "find_object"))
        section("find_object: success", ["trials", "success [95 % CI]", "success diff [pp]", "differs"], objects,
                "find_object")
    out += ["", "## Which departures matter", ""]
    out += findings or ["No single departure changed a figure beyond the 95 % intervals at these trial counts."]
    out += ["", f"Command: `{command}`"]
    return "\n".join(out) + "\n"


def load_rows(pairs: Sequence[tuple[Variant, Cell]], out: Path) -> list[tuple[Variant, Cell, Mapping[str, Any] | None]]:
    """Each cell's parsed metrics.json from the sweep's folder (None where it is missing or broken)."""
    return [(v, c, read_json(out / c.folder_name() / "metrics.json")) for v, c in pairs]

"""A sweep's spec file (YAML, safe loader): the grid of worlds x tasks x model overrides x seeds, validated."""

from __future__ import annotations

import dataclasses
import itertools
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from nao_bt.errors import ConfigError
from nao_bt.experiment.protocol import EXTRA_PHASES, PHASES
from nao_bt.experiment.sweep.cell import Cell, nested
from nao_bt.sim.fields import FieldReader, join_path, show_value

#: Task names a cell can run besides a tree file (nao_bt.run --task).
TASK_NAMES: tuple[str, ...] = ("protocol", *PHASES, *EXTRA_PHASES)
#: Top-level keys of a spec file.
SPEC_KEYS: tuple[str, ...] = ("worlds", "seeds", "tasks", "quick", "person_trials", "object_experiments", "time",
                               "presets", "model", "out")


def seed_list(value: Any, where: str) -> list[int]:
    """Seeds from "1-5", "1,3,7", one integer or a list of integers.

    Args:
        value: a range "a-b", a comma-separated list, an integer or a list of integers.
        where: the option or field named in errors (e.g. "--seeds").

    Returns:
        The seeds, in order, without repeats.

    Raises:
        ConfigError: anything else, or no seed at all.
    """
    bad = ConfigError(f"{where}: expected a range like 1-5 or a list like 1,2,3, got {show_value(value)}")
    if isinstance(value, int) and not isinstance(value, bool):
        seeds = [value]
    elif isinstance(value, list) and all(isinstance(v, int) and not isinstance(v, bool) for v in value):
        seeds = list(value)
    elif isinstance(value, str):
        try:
            if "-" in value:
                a, b = (int(v) for v in value.split("-", 1))
                seeds = list(range(a, b + 1))
            else:
                seeds = [int(v) for v in value.split(",") if v.strip()]
        except ValueError:
            raise bad from None
    else:
        raise bad
    if not seeds:
        raise ConfigError(f"{where}: no seed in {show_value(value)}")
    return list(dict.fromkeys(seeds))


@dataclass(frozen=True)
class SweepSpec:
    """A validated spec file.

    Attributes:
        path: the spec file.
        worlds: world files (absolute paths; relative ones in the file are taken from its folder).
        seeds: the seeds of every cell group.
        tasks: task names of nao_bt.run or tree files (absolute paths).
        quick: every cell runs the short protocol (nao_bt.run --quick).
        person_trials: go_to_person trials per cell (None: nao_bt.run's default).
        object_experiments: find_object experiments per cell (None: nao_bt.run's default).
        time: time budget of a single task, [s] simulated (None: the task's default).
        presets: the model presets of the grid (nao_bt.run --model: "paper", "tuned" or a YAML file's
            absolute path); (None,): no --model (nao_bt.run's default, tuned).
        model: MapConfig overrides "section.field" -> the values of that axis (one value: fixed), on top
            of each preset.
        out: the sweep's output folder.
    """

    path: Path
    worlds: tuple[Path, ...]
    seeds: tuple[int, ...]
    tasks: tuple[str, ...] = ("protocol",)
    quick: bool = False
    person_trials: int | None = None
    object_experiments: int | None = None
    time: float | None = None
    presets: tuple[str | None, ...] = (None,)
    model: tuple[tuple[str, tuple[Any, ...]], ...] = ()
    out: Path = Path("runs/sweep")

    def cells(self) -> list[Cell]:
        """The grid, worlds x tasks x presets x model overrides x seeds (seeds innermost)."""
        keys = [k for k, _ in self.model]
        combos = list(itertools.product(*(vals for _, vals in self.model)))
        return [Cell(world=w, seed=s, task=t, preset=p, overrides=tuple(zip(keys, combo)), quick=self.quick,
                     person_trials=self.person_trials, time=self.time, object_experiments=self.object_experiments)
                for w in self.worlds for t in self.tasks for p in self.presets for combo in combos
                for s in self.seeds]


def load_spec(path: str | Path) -> SweepSpec:
    """Read and validate a spec file; every error names the file and the field (ConfigError).

    Args:
        path: the YAML spec (see the README's Sweeps section).

    Returns:
        The spec, with every model override combination checked by building its MapConfig.
    """
    path = Path(path)
    rd = FieldReader(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        rd.fail("", "spec file not found")
    except (OSError, UnicodeDecodeError) as exc:
        rd.fail("", f"cannot read the spec file ({exc.__class__.__name__}: {exc})")
    try:
        raw = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = f"line {mark.line + 1}, column {mark.column + 1}" if mark is not None else "unknown line"
        rd.fail(line, f"YAML syntax error: {getattr(exc, 'problem', None) or str(exc).splitlines()[0]}")
    if raw is None:
        rd.fail("", "the file is empty; a sweep needs at least worlds and seeds")
    d = rd.mapping(raw, "", SPEC_KEYS)
    for key in ("worlds", "seeds"):
        if key not in d:
            rd.fail(key, "missing (a sweep needs worlds and seeds)")
    worlds_raw = d["worlds"] if isinstance(d["worlds"], list) else [d["worlds"]]
    if not worlds_raw:
        rd.fail("worlds", "expected at least one world file")
    worlds = tuple(rd.file(w, f"worlds[{i}]", confine=False) for i, w in enumerate(worlds_raw))
    try:
        seeds = seed_list(d["seeds"], "seeds")
    except ConfigError as exc:
        rd.fail("", str(exc))
    tasks_raw = d.get("tasks", ["protocol"])
    tasks_raw = tasks_raw if isinstance(tasks_raw, list) else [tasks_raw]
    if not tasks_raw:
        rd.fail("tasks", "expected at least one task")
    tasks = []
    for i, t in enumerate(tasks_raw):
        if isinstance(t, str) and t.endswith(".xml"):
            tasks.append(str(rd.file(t, f"tasks[{i}]", confine=False)))
        else:
            tasks.append(rd.string(t, f"tasks[{i}]", TASK_NAMES))
    rd.unique(tasks, "tasks")
    quick = rd.boolean(d.get("quick", False), "quick")
    person_trials = None
    if d.get("person_trials") is not None:
        person_trials = rd.integer(d["person_trials"], "person_trials")
        if person_trials < 1:
            rd.fail("person_trials", f"expected a positive integer, got {person_trials}")
    object_experiments = None
    if d.get("object_experiments") is not None:
        object_experiments = rd.integer(d["object_experiments"], "object_experiments")
        if object_experiments < 1:
            rd.fail("object_experiments", f"expected a positive integer, got {object_experiments}")
    time = rd.number(d["time"], "time", positive=True) if d.get("time") is not None else None
    presets = _presets(rd, d.get("presets"))
    model = _model_axes(rd, d.get("model"), presets)
    out_raw = d.get("out", f"runs/sweep-{path.stem}")
    out = rd.folder / rd.string(out_raw, "out")
    return SweepSpec(path=path, worlds=worlds, seeds=tuple(seeds), tasks=tuple(tasks), quick=quick,
                     person_trials=person_trials, object_experiments=object_experiments, time=time,
                     presets=presets, model=model, out=out.resolve())


def _presets(rd: FieldReader, raw: Any) -> tuple[str | None, ...]:
    """The presets axis: preset names or YAML files (relative to the spec's folder), each loaded once to check it."""
    from nao_bt.model.presets import PRESETS, load_model_config

    if raw is None:
        return (None,)
    items = raw if isinstance(raw, list) else [raw]
    if not items:
        rd.fail("presets", "expected a preset or a non-empty list of presets")
    out: list[str] = []
    for i, p in enumerate(items):
        where = f"presets[{i}]"
        if isinstance(p, str) and p.endswith((".yaml", ".yml")):
            value = str(rd.file(p, where, confine=False))
        else:
            value = rd.string(p, where, PRESETS)
        try:
            load_model_config(value)
        except ConfigError as exc:
            rd.fail(where, str(exc))
        out.append(value)
    rd.unique(out, "presets")
    return tuple(out)


def _model_axes(rd: FieldReader, raw: Any, presets: tuple[str | None, ...] = (None,)
                ) -> tuple[tuple[str, tuple[Any, ...]], ...]:
    """The model section: sections of MapConfig fields, a list being an axis; each combination must build on
    every preset."""
    from nao_bt.experiment.model_choice import apply_overrides
    from nao_bt.model.config import MapConfig
    from nao_bt.model.presets import load_model_config

    sections = [f.name for f in dataclasses.fields(MapConfig)]
    d = rd.mapping(raw, "model", sections)
    axes: list[tuple[str, tuple[Any, ...]]] = []
    for sec, fields_raw in d.items():
        where = join_path("model", sec)
        sec_cls = type(getattr(MapConfig(), sec))
        names = [f.name for f in dataclasses.fields(sec_cls)]
        for name, value in rd.mapping(fields_raw, where, names).items():
            values = tuple(value) if isinstance(value, list) else (value,)
            if not values:
                rd.fail(join_path(where, name), "expected a value or a non-empty list of values")
            if len(set(map(repr, values))) != len(values):
                rd.fail(join_path(where, name), f"a value is listed twice in {show_value(value)}")
            for v in values:
                try:
                    MapConfig.from_dict({sec: {name: v}}, where="model")
                except ConfigError as exc:
                    rd.fail(join_path(where, name), f"{show_value(v)} is not allowed ({exc})")
            axes.append((f"{sec}.{name}", values))
    keys = [k for k, _ in axes]
    bases = [(p, MapConfig() if p is None else load_model_config(p)[0]) for p in presets]
    for combo in itertools.product(*(vals for _, vals in axes)):
        for preset, base in bases:
            try:
                apply_overrides(base, nested(dict(zip(keys, combo))), where="model")
            except ConfigError as exc:
                on = "" if preset is None else f" on preset {preset}"
                rd.fail("model", f"the combination {show_value(dict(zip(keys, combo)))}{on} is not allowed ({exc})")
    return tuple(axes)

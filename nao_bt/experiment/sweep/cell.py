"""One cell of a sweep: a run of nao_bt.run with fixed parameters, its folder name, command line and completeness."""

from __future__ import annotations

import json
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from nao_bt.paths import ROOT

#: File a finished cell's folder gets next to nao_bt.run's outputs: the cell's parameters (JSON).
CELL_FILE = "cell.json"
#: Placeholder for the cell's output folder in a command line (filled in where the cell runs).
OUT_TOKEN = "{out}"
#: Placeholder for the Python interpreter in a command line (the one of the machine the cell runs on).
PYTHON_TOKEN = "{python}"
_UNSAFE = re.compile(r"[^A-Za-z0-9._=+-]+")


def repo_relative(path: Path) -> str:
    """A path relative to the checkout when it lies inside it (the same on every machine), else absolute."""
    p = Path(path).resolve()
    try:
        return p.relative_to(ROOT).as_posix()
    except ValueError:
        return str(p)


def nested(overrides: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """Dotted MapConfig overrides {"planning.discount": 0.8} as sections of fields {"planning": {"discount": 0.8}}."""
    out: dict[str, dict[str, Any]] = {}
    for key, value in overrides.items():
        section, _, name = key.partition(".")
        out.setdefault(section, {})[name] = value
    return out


@dataclass(frozen=True)
class Cell:
    """One run of a sweep's grid.

    Attributes:
        world: the world file (absolute path).
        seed: the run's seed.
        task: a task name of nao_bt.run (protocol, learn_map, go_to_person, ...) or a tree file path.
        preset: nao_bt.run --model: a preset name ("paper", "tuned") or a YAML file (absolute path);
            None: the run's default (tuned).
        overrides: MapConfig fields changed for this cell on top of the preset, dotted "section.field" -> value,
            in spec order.
        map: nao_bt.run --map: a saved map to start from (absolute path), None: the cell learns its own.
        quick: nao_bt.run --quick (the short protocol).
        person_trials: nao_bt.run --person-trials (None: its default).
        object_experiments: nao_bt.run --object-experiments (None: its default).
        time: nao_bt.run --time, the budget of a single task, [s] simulated (None: the task's default).
        name: the cell's folder name (None: made from the parameters by folder_name).
    """

    world: Path
    seed: int
    task: str = "protocol"
    preset: str | None = None
    overrides: tuple[tuple[str, Any], ...] = ()
    map: Path | None = None
    quick: bool = False
    person_trials: int | None = None
    time: float | None = None
    object_experiments: int | None = None
    name: str | None = field(default=None, compare=False)

    def preset_argument(self) -> str | None:
        """The preset as nao_bt.run --model takes it (a YAML file relative to the checkout when inside it)."""
        if self.preset is None or not self.preset.endswith((".yaml", ".yml")):
            return self.preset
        return repo_relative(Path(self.preset))

    def params(self) -> dict[str, Any]:
        """The cell's parameters as cell.json and the tables hold them (model overrides as model.<section>.<field>;
        ``preset`` and ``map`` only when the cell sets them)."""
        task = repo_relative(Path(self.task)) if self.task.endswith(".xml") else self.task
        out: dict[str, Any] = {"world": repo_relative(self.world), "task": task, "seed": self.seed,
                               "quick": self.quick, "person_trials": self.person_trials, "time": self.time}
        if self.object_experiments is not None:
            out["object_experiments"] = self.object_experiments
        if self.preset is not None:
            out["preset"] = self.preset_argument()
        if self.map is not None:
            out["map"] = repo_relative(self.map)
        out.update({f"model.{k}": v for k, v in self.overrides})
        return out

    def folder_name(self) -> str:
        """A folder name from the parameters that vary between cells: world-task[-preset][-section.field=value...]-seedN."""
        if self.name is not None:
            return self.name
        parts = [self.world.stem, Path(self.task).stem]
        if self.preset is not None:
            parts.append(Path(self.preset).stem)
        parts += [f"{k}={v}" for k, v in self.overrides]
        parts.append(f"seed{self.seed}")
        return _UNSAFE.sub("_", "-".join(parts))

    def command(self, out: str = OUT_TOKEN) -> list[str]:
        """The nao_bt.run command line of this cell (run with the checkout as working folder).

        Args:
            out: the output folder (OUT_TOKEN: filled in where the cell runs).
        """
        task = repo_relative(Path(self.task)) if self.task.endswith(".xml") else self.task
        argv = [PYTHON_TOKEN, "-m", "nao_bt.run", repo_relative(self.world), "--task", task,
                "--seed", str(self.seed), "--out", out]
        if self.quick:
            argv.append("--quick")
        if self.person_trials is not None:
            argv += ["--person-trials", str(self.person_trials)]
        if self.time is not None:
            argv += ["--time", repr(float(self.time))]
        if self.object_experiments is not None:
            argv += ["--object-experiments", str(self.object_experiments)]
        if self.map is not None:
            argv += ["--map", repo_relative(self.map)]
        if self.preset is not None:
            argv += ["--model", str(self.preset_argument())]
        if self.overrides:
            argv += ["--model-override", json.dumps(nested(dict(self.overrides)), sort_keys=True)]
        return argv


def read_json(path: Path) -> Any:
    """A JSON file's content, or None if it is missing or not valid JSON (a run that died while writing)."""
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return None


def is_complete(folder: Path) -> bool:
    """Whether a cell's folder holds a finished run (metrics.json with complete = true)."""
    m = read_json(folder / "metrics.json")
    return isinstance(m, dict) and m.get("complete") is True


def recorded_params(folder: Path) -> dict[str, Any] | None:
    """The parameters a cell's folder was made with (its cell.json), or None without one."""
    c = read_json(folder / CELL_FILE)
    return c.get("params") if isinstance(c, dict) else None

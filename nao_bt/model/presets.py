"""Stand-in for the model presets (paper, tuned, a YAML file); branch printed ships the real ones."""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from nao_bt.errors import ConfigError
from nao_bt.model.config import MapConfig

#: The shipped preset names.
PRESETS: tuple[str, ...] = ("paper", "tuned")


@dataclass(frozen=True)
class Departure:
    """One field in which the tuned preset departs from the printed model.

    Attributes:
        section: MapConfig section (gwr, action, dnf, obstacle, planning, appearance).
        field: the field's name in that section.
        paper_value: the printed value.
        tuned_value: the tuned preset's value.
        reason: one line: why tuned departs.
    """

    section: str
    field: str
    paper_value: Any
    tuned_value: Any
    reason: str


_DEPARTURES: tuple[tuple[str, str, Any, str], ...] = (
    ("obstacle", "tau_1", 0.3, "Table A3's rate lowers a blocked connection too slowly per step"),
    ("obstacle", "tau_2", 0.05, "Table A3's recovery undoes a block within seconds"),
    ("action", "uphill_only", False, "Eq. 14 as printed sums downhill connections too"),
    ("dnf", "proportional", False, "Eq. 26's dead band leaves a heading error up to d"),
)


def preset_departures() -> tuple[Departure, ...]:
    """Every field in which tuned departs from paper, with both values and the reason."""
    tuned = MapConfig()
    return tuple(Departure(sec, name, paper, getattr(getattr(tuned, sec), name), why)
                 for sec, name, paper, why in _DEPARTURES)


def _paper() -> MapConfig:
    cfg = MapConfig()
    by_section: dict[str, dict[str, Any]] = {}
    for sec, name, paper, _ in _DEPARTURES:
        by_section.setdefault(sec, {})[name] = paper
    return dataclasses.replace(cfg, **{sec: dataclasses.replace(getattr(cfg, sec), **vals)
                                       for sec, vals in by_section.items()})


def load_model_config(spec: str) -> tuple[MapConfig, str]:
    """The MapConfig of a preset name or a YAML file of sections of fields, and its label.

    Args:
        spec: "paper", "tuned" or a path to a YAML file (sections of MapConfig fields; missing ones
            take the tuned defaults). This stand-in reads only YAML in flow style that is also JSON
            (the model may not import yaml: tests/test_import_rule.py).

    Returns:
        (configuration, label): the preset's name, or the file's path as given.

    Raises:
        ConfigError: an unknown name, an unreadable file, bad YAML or a bad field (named).
    """
    if spec == "tuned":
        return MapConfig(), "tuned"
    if spec == "paper":
        return _paper(), "paper"
    path = Path(spec)
    if path.suffix not in (".yaml", ".yml"):
        raise ConfigError(f"--model: expected one of {', '.join(PRESETS)} or a YAML file, got {spec!r}")
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(f"{path}: model file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{path}: cannot read the model file ({exc.__class__.__name__})") from None
    try:
        data = json.loads(text) if text.strip() else None
    except json.JSONDecodeError as exc:
        raise ConfigError(f"{path}: expected sections of fields in JSON-style YAML ({exc})") from None
    return MapConfig.from_dict({} if data is None else data, where=str(path)), str(path)

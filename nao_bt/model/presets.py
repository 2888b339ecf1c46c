"""Model presets as YAML files: 'paper' (every equation and value as printed) and 'tuned' (MapConfig's defaults)."""

from __future__ import annotations

import stat
from dataclasses import dataclass, fields
from functools import lru_cache
from pathlib import Path
from typing import Any, NoReturn

import yaml

from nao_bt.errors import ConfigError
from nao_bt.limits import MODEL_FILE_BYTES
from nao_bt.model.config import _SECTIONS, MapConfig
from nao_bt.yaml_bounded import bounded_safe_load, yaml_error_where

__all__ = ["PRESETS", "Departure", "departures_markdown", "load_model_config", "preset_departures", "preset_path"]

#: The shipped presets, by name.
PRESETS: tuple[str, ...] = ("paper", "tuned")
#: Directory of the shipped preset files (package data).
PRESET_DIR: Path = Path(__file__).resolve().parent / "presets"
#: Longest reason of a departure, [characters].
REASON_CHARS: int = 300

Value = float | int | bool | str


@dataclass(frozen=True)
class Departure:
    """One field where the tuned preset differs from the paper's.

    Attributes:
        section: MapConfig section, e.g. "dnf".
        field: field of that section, e.g. "c".
        paper_value: the value in paper.yaml (as printed, or stated there with its reason).
        tuned_value: the value in tuned.yaml (MapConfig's default).
        reason: why tuned departs, one line (tuned.yaml's ``reasons``).
    """

    section: str
    field: str
    paper_value: Value
    tuned_value: Value
    reason: str


def preset_path(name: str) -> Path:
    """The shipped file of a preset ('paper' or 'tuned')."""
    if name not in PRESETS:
        raise ConfigError(f"model preset {name!r}: expected one of {', '.join(PRESETS)}")
    return PRESET_DIR / f"{name}.yaml"


def _fail(path: Path | str, where: str, msg: str) -> NoReturn:
    """Raise ConfigError naming the file and, when given, the field or line."""
    raise ConfigError(f"{path}: {where + ': ' if where else ''}{msg}")


def _read_text(path: Path) -> str:
    """The file's text, after checking it is a regular UTF-8 file of at most MODEL_FILE_BYTES."""
    try:
        st = path.stat()
    except FileNotFoundError:
        _fail(path, "", f"model file not found (expected {' or '.join(repr(p) for p in PRESETS)} or a YAML file)")
    except (OSError, ValueError) as exc:
        _fail(path, "", f"cannot read the model file ({exc.__class__.__name__}: {exc})")
    if not stat.S_ISREG(st.st_mode):
        _fail(path, "", "expected a regular YAML file, got a directory or special file")
    if st.st_size > MODEL_FILE_BYTES:
        _fail(path, "", f"model file of {st.st_size} bytes is larger than the {MODEL_FILE_BYTES} bytes accepted")
    try:
        with path.open("rb") as f:
            data = f.read(MODEL_FILE_BYTES + 1)
    except OSError as exc:
        _fail(path, "", f"cannot read the model file ({exc.__class__.__name__}: {exc})")
    if len(data) > MODEL_FILE_BYTES:
        _fail(path, "", f"model file is larger than the {MODEL_FILE_BYTES} bytes accepted")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        _fail(path, "", f"not UTF-8 text (byte {exc.start}: {exc.reason})")


def _parse(path: Path) -> dict[str, Any]:
    """The file's top-level mapping (bounded safe YAML)."""
    text = _read_text(path)
    try:
        raw = bounded_safe_load(text)
    except yaml.YAMLError as exc:
        line, problem, syntax = yaml_error_where(exc)
        _fail(path, line, f"{'YAML syntax error' if syntax else 'YAML'}: {problem}")
    if raw is None:
        _fail(path, "", "the file is empty; expected sections of model fields (see nao_bt/model/presets/tuned.yaml)")
    if not isinstance(raw, dict):
        _fail(path, "", f"expected a mapping of sections, got {type(raw).__name__}")
    return raw


def _sections(raw: dict[str, Any], path: Path) -> dict[str, dict[str, Any]]:
    """The MapConfig sections of a parsed file, each a field -> value dict (ints of float fields as floats)."""
    out: dict[str, dict[str, Any]] = {}
    for name, cls in _SECTIONS.items():
        sec = raw.get(name, {})
        if sec is None:
            sec = {}
        if not isinstance(sec, dict):
            _fail(path, name, f"expected a mapping of fields, got {type(sec).__name__}")
        known = {f.name: f for f in fields(cls)}
        unknown = sorted(str(k) for k in sec if k not in known)
        if unknown:
            _fail(path, name, f"unknown field(s) {', '.join(unknown)} (known: {', '.join(known)})")
        out[name] = {k: float(v) if type(known[k].default) is float and type(v) is int else v for k, v in sec.items()}
    return out


def _build(sections: dict[str, dict[str, Any]], path: Path) -> MapConfig:
    """MapConfig of the sections; a bad value is a ConfigError naming the file, section and field."""
    return MapConfig.from_dict(sections, where=str(path))


@lru_cache(maxsize=None)
def _preset(name: str) -> tuple[MapConfig, dict[str, dict[str, Any]], dict[str, str]]:
    """A shipped preset: its config, its sections and (tuned only) its reasons, checked complete."""
    path = preset_path(name)
    raw = _parse(path)
    allowed = set(_SECTIONS) | ({"reasons"} if name == "tuned" else set())
    extra = sorted(str(k) for k in raw if k not in allowed)
    if extra:
        what = "sections and reasons" if name == "tuned" else "sections"
        _fail(path, "", f"unknown key(s) {', '.join(extra)} (a preset holds {what})")
    sections = _sections(raw, path)
    for sec, cls in _SECTIONS.items():
        missing = [f.name for f in fields(cls) if f.name not in sections[sec]]
        if missing:
            _fail(path, sec, f"a preset must give every field; missing {', '.join(missing)}")
    config = _build(sections, path)
    reasons: dict[str, str] = {}
    if name == "tuned":
        reasons = _reasons(raw.get("reasons"), path, sections)
    return config, sections, reasons


def _reasons(raw: Any, path: Path, tuned: dict[str, dict[str, Any]]) -> dict[str, str]:
    """tuned.yaml's reasons, checked to name exactly the fields where tuned differs from paper."""
    if not isinstance(raw, dict):
        _fail(path, "reasons", "expected a mapping 'section.field: reason' for every departure from paper")
    reasons: dict[str, str] = {}
    for key, text in raw.items():
        if not isinstance(text, str) or not text.strip() or "\n" in text.strip() or len(text) > REASON_CHARS:
            _fail(path, f"reasons.{key}", f"expected a one-line reason of at most {REASON_CHARS} characters")
        reasons[str(key)] = text.strip()
    _, paper, _ = _preset("paper")
    differ = {f"{s}.{f}" for s in _SECTIONS for f in tuned[s] if tuned[s][f] != paper[s][f]}
    missing = sorted(differ - set(reasons))
    if missing:
        _fail(path, "reasons", f"every departure from paper needs a reason; missing {', '.join(missing)}")
    stray = sorted(set(reasons) - differ)
    if stray:
        _fail(path, "reasons", f"reason(s) for field(s) equal in paper and tuned, or unknown: {', '.join(stray)}")
    return reasons


def load_model_config(spec: str) -> tuple[MapConfig, str]:
    """The model configuration a run uses, from a preset name or a YAML file.

    A file holds sections of fields exactly as MapConfig.from_dict takes them, and may say
    ``base: paper`` or ``base: tuned``: fields it does not give take the base's value (without
    ``base``, MapConfig's defaults, which equal the tuned preset).

    Args:
        spec: "paper", "tuned" or a path to a YAML file.

    Returns:
        (the configuration, its label: "paper", "tuned" or the file's path as given).

    Raises:
        ConfigError: a missing, unreadable, oversized or malformed file, an unknown base, section or
            field, or a value out of range; the message names the file and the field.
    """
    if not isinstance(spec, str) or not spec:
        raise ConfigError(f"model: expected {' or '.join(repr(p) for p in PRESETS)} or a YAML file, got {spec!r}")
    if spec in PRESETS:
        return _preset(spec)[0], spec
    path = Path(spec)
    raw = _parse(path)
    extra = sorted(str(k) for k in raw if k not in set(_SECTIONS) | {"base"})
    if extra:
        _fail(path, "", f"unknown key(s) {', '.join(extra)} (expected base and sections {', '.join(_SECTIONS)})")
    base = raw.get("base")
    if base is not None and base not in PRESETS:
        _fail(path, "base", f"expected {' or '.join(repr(p) for p in PRESETS)}, got {base!r}")
    sections = _sections(raw, path)
    if base is not None:
        base_sections = _preset(base)[1]
        sections = {s: {**base_sections[s], **sections[s]} for s in _SECTIONS}
    return _build(sections, path), spec


def preset_departures() -> list[Departure]:
    """Every field where the tuned preset differs from the paper's, in MapConfig's section and field order."""
    _, paper, _ = _preset("paper")
    _, tuned, reasons = _preset("tuned")
    return [Departure(s, f, paper[s][f], tuned[s][f], reasons[f"{s}.{f}"])
            for s, cls in _SECTIONS.items() for f in (g.name for g in fields(cls)) if paper[s][f] != tuned[s][f]]


def _show(value: Value) -> str:
    """A preset value as docs/model.md shows it."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def departures_markdown() -> str:
    """The table of preset_departures() as docs/model.md prints it (one row per departure)."""
    rows = ["| field | paper | tuned | why tuned departs |", "|---|---|---|---|"]
    rows += [f"| `{d.section}.{d.field}` | {_show(d.paper_value)} | {_show(d.tuned_value)} | {d.reason} |"
             for d in preset_departures()]
    return "\n".join(rows) + "\n"

"""Typed checks of parsed YAML values whose errors name the file and the field path (the world loader's base)."""

from __future__ import annotations

import dataclasses
import difflib
import importlib
import math
import reprlib
import types
import typing
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from nao_bt.errors import ConfigError
from nao_bt.limits import (CAMERA_PIXELS, PATH_CHARS, PATH_PART_CHARS, STRING_CHARS, WORLD_INT_ABS, WORLD_ITEMS,
                           WORLD_NUMBER_ABS)

_EXTERNAL = {
    "ceiling": ("nao_bt.sim.cameras", "CeilingCameraConfig"),
    "head": ("nao_bt.sim.cameras", "HeadCameraConfig"),
    "person": ("nao_bt.sim.person", "PersonConfig"),
    "walk": ("nao_bt.sim.nao", "WalkConfig"),
    "sonar": ("nao_bt.sim.sonar", "SonarConfig"),
}


def external_config_class(section: str) -> type | None:
    """The config dataclass another sim module defines for a section, or None if not importable."""
    module, name = _EXTERNAL[section]
    try:
        cls = getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError):
        return None
    return cls if dataclasses.is_dataclass(cls) else None


class FieldReader:
    """Reads typed values out of parsed YAML; every error names the file and the field path.

    Attributes:
        shown: the file as named in messages.
        path: the file.
        folder: the folder relative paths in the file are resolved against.
    """

    def __init__(self, path: Path) -> None:
        self.shown = str(path)
        self.path = path
        self.folder = path.resolve().parent

    def fail(self, where: str, msg: str) -> typing.NoReturn:
        """Raise a ConfigError for field path ``where``."""
        raise ConfigError(f"{self.shown}: {where}: {msg}" if where else f"{self.shown}: {msg}")

    # -- scalar checks -------------------------------------------------------------------------

    def mapping(self, value: Any, where: str, allowed: Sequence[str]) -> dict[str, Any]:
        """Check value is a mapping with only allowed keys (suggesting the closest name)."""
        if value is None:
            return {}
        if not isinstance(value, Mapping):
            self.fail(where, f"expected a mapping of {', '.join(allowed)}, got {show_value(value)}")
        for key in value:
            if isinstance(key, bool):
                self.fail(join_path(where, str(key)), "a key read as a boolean: YAML 1.1 turns on/off/yes/no "
                                                  "into true/false; quote it or use another name")
            if not isinstance(key, str) or key not in allowed:
                close = difflib.get_close_matches(str(key), list(allowed), n=1, cutoff=0.5)
                hint = f" (did you mean '{close[0]}'?)" if close else f" (expected one of: {', '.join(allowed)})"
                self.fail(join_path(where, str(key)), f"unknown key{hint}")
        return dict(value)

    def number(self, value: Any, where: str, positive: bool = False, nonneg: bool = False,
               hi: float = WORLD_NUMBER_ABS, lo: float | None = None) -> float:
        """Check value is a finite real number, at most hi, at least lo (default -WORLD_NUMBER_ABS), optionally > 0 or >= 0."""
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            self.fail(where, f"expected a number, got {show_value(value)}")
        if positive and value <= 0:
            self.fail(where, f"expected a positive number, got {show_value(value)}")
        if nonneg and value < 0:
            self.fail(where, f"expected a number >= 0, got {show_value(value)}")
        low = lo if lo is not None else 0.0 if (positive or nonneg) else -WORLD_NUMBER_ABS
        if not low <= value <= hi:
            shown = f"(0, {hi:g}]" if positive and lo is None else f"[{low:g}, {hi:g}]"
            self.fail(where, f"expected a number in {shown}, got {show_value(value)}")
        return float(value)

    def integer(self, value: Any, where: str, lo: int = -WORLD_INT_ABS, hi: int = WORLD_INT_ABS) -> int:
        """Check value is an integer in [lo, hi]."""
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(where, f"expected an integer, got {show_value(value)}")
        if not lo <= value <= hi:
            self.fail(where, f"expected an integer in [{lo}, {hi}], got {show_value(value)}")
        return int(value)

    def boolean(self, value: Any, where: str) -> bool:
        """Check value is true or false."""
        if not isinstance(value, bool):
            self.fail(where, f"expected true or false, got {show_value(value)}")
        return value

    def string(self, value: Any, where: str, choices: Sequence[str] | None = None,
               max_chars: int = STRING_CHARS) -> str:
        """Check value is a non-empty string of at most max_chars printable characters (optionally one of choices)."""
        if not isinstance(value, str) or not value:
            self.fail(where, f"expected a non-empty string, got {show_value(value)}")
        if len(value) > max_chars:
            self.fail(where, f"string of {len(value)} characters, at most {max_chars} accepted")
        if not value.isprintable():
            bad = next(c for c in value if not c.isprintable())
            self.fail(where, f"control character {bad!r} in {show_value(value)}")
        if choices is not None and value not in choices:
            close = difflib.get_close_matches(value, list(choices), n=1, cutoff=0.5)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            self.fail(where, f"expected one of {', '.join(choices)}, got {show_value(value)}{hint}")
        return value

    def numbers(self, value: Any, where: str, n: int, positive: bool = False,
                hi: float = WORLD_NUMBER_ABS) -> tuple[float, ...]:
        """Check value is a list of n numbers in [-WORLD_NUMBER_ABS, hi] (optionally all > 0)."""
        what = f"{n} positive numbers" if positive else f"{n} numbers"
        ok = isinstance(value, (list, tuple)) and len(value) == n and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value)
        if not ok or (positive and any(v <= 0 for v in value)):
            self.fail(where, f"expected {what}, got {show_value(value)}")
        if any(not -WORLD_NUMBER_ABS <= v <= hi for v in value):
            self.fail(where, f"expected {what} in [{-WORLD_NUMBER_ABS:g}, {hi:g}], got {show_value(value)}")
        return tuple(float(v) for v in value)

    def file(self, value: Any, where: str, confine: bool = True) -> Path:
        """Check value names an existing file, relative to the world file's folder (and inside it)."""
        rel = self.string(value, where, max_chars=PATH_CHARS)
        long_part = next((part for part in Path(rel).parts if len(part) > PATH_PART_CHARS), None)
        if long_part is not None:
            self.fail(where, f"a part of the path has {len(long_part)} characters, at most {PATH_PART_CHARS} accepted")
        try:
            resolved = (self.folder / rel).resolve()
            if confine and not resolved.is_relative_to(self.folder):
                self.fail(where, f"path {show_value(rel)} leaves the world's folder {self.folder}")
            exists = resolved.is_file()
        except (OSError, ValueError, RuntimeError) as exc:
            self.fail(where, f"cannot use path {show_value(rel)} ({exc.__class__.__name__}: {exc})")
        if not exists:
            self.fail(where, f"file {show_value(rel)} does not exist or is not a regular file (looked for {resolved})")
        return resolved


    # -- dataclasses of other modules ----------------------------------------------------------

    def external(self, section: str, raw: dict[str, Any], where: str) -> Any:
        """Build another module's config dataclass from the remaining keys of a section."""
        cls = external_config_class(section)
        if cls is None:
            return types.MappingProxyType(dict(raw))
        return self.dataclass_from(cls, raw, where)

    def dataclass_from(self, cls: type, raw: Mapping[str, Any], where: str) -> Any:
        """Build dataclass ``cls`` from a mapping, checking names and types from its type hints."""
        names = [f.name for f in dataclasses.fields(cls) if f.init]
        self.mapping(raw, where, names)
        hints = typing.get_type_hints(cls)
        kwargs = {k: self.coerce(v, hints.get(k, Any), join_path(where, k)) for k, v in raw.items()}
        size = kwargs.get("image_size")
        if isinstance(size, tuple) and len(size) == 2 and all(isinstance(v, int) for v in size):
            if min(size) < 1 or size[0] * size[1] > CAMERA_PIXELS:
                self.fail(join_path(where, "image_size"), f"expected width, height >= 1 px and at most "
                                                          f"{CAMERA_PIXELS} pixels, got {size[0]} x {size[1]}")
        try:
            return cls(**kwargs)
        except (ValueError, TypeError, ConfigError) as exc:
            self.fail(where, str(exc))

    def coerce(self, value: Any, hint: Any, where: str) -> Any:
        """Check a value against a type hint; converts lists to tuples and strings to paths."""
        origin, args = typing.get_origin(hint), typing.get_args(hint)
        if origin in (typing.Union, types.UnionType):
            if value is None and type(None) in args:
                return None
            rest = [a for a in args if a is not type(None)]
            return self.coerce(value, rest[0], where) if len(rest) == 1 else value
        if origin is typing.Literal:
            return self.string(value, where, [str(a) for a in args])
        if origin is tuple:
            if not isinstance(value, (list, tuple)):
                self.fail(where, f"expected a list, got {show_value(value)}")
            if len(args) == 2 and args[1] is Ellipsis:
                return tuple(self.coerce(v, args[0], f"{where}[{i}]") for i, v in enumerate(value))
            if len(value) != len(args):
                self.fail(where, f"expected a list of {len(args)} values, got {show_value(value)}")
            return tuple(self.coerce(v, a, f"{where}[{i}]") for i, (v, a) in enumerate(zip(value, args)))
        if hint is float:
            return self.number(value, where)
        if hint is bool:
            return self.boolean(value, where)
        if hint is int:
            return self.integer(value, where)
        if hint is str:
            return self.string(value, where)
        if hint is Path:
            return self.file(value, where, confine=False)
        if isinstance(hint, type) and dataclasses.is_dataclass(hint):
            return self.dataclass_from(hint, value if isinstance(value, Mapping) else self.mapping(value, where, []),
                                       where)
        return value

    def mapping_any(self, value: Any, where: str) -> Mapping[str, Any]:
        """Check value is a mapping (or null) without restricting its keys."""
        if value is None:
            return {}
        if not isinstance(value, Mapping):
            self.fail(where, f"expected a mapping, got {show_value(value)}")
        return value

    def listing(self, value: Any, where: str) -> list[Any]:
        """Check value is a list (or null)."""
        if value is None:
            return []
        if not isinstance(value, list):
            self.fail(where, f"expected a list, got {show_value(value)}")
        if len(value) > WORLD_ITEMS:
            self.fail(where, f"list of {len(value)} items, at most {WORLD_ITEMS} accepted")
        return value

    def unique(self, names: Sequence[str], where: str) -> None:
        """Check names are unique."""
        seen: set[str] = set()
        for n in names:
            if n in seen:
                self.fail(where, f"name '{n}' is used twice; names must be unique")
            seen.add(n)


def join_path(where: str, key: str) -> str:
    """Join a field path and a key: 'room' + 'width' -> 'room.width'."""
    return f"{where}.{key}" if where else key


def show_value(value: Any) -> str:
    """A short rendering of a YAML value for messages."""
    text = "null" if value is None else _SHORT.repr(value) if isinstance(value, (str, list, tuple, dict)) else str(value)
    return text if len(text) <= 60 else text[:57] + "..."


_SHORT = reprlib.Repr()
_SHORT.maxstring, _SHORT.maxother, _SHORT.maxlist, _SHORT.maxdict, _SHORT.maxlevel = 60, 60, 8, 6, 3

"""Lazy package exports (PEP 562): a package lists its public names, each imported from its module on first use."""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Mapping
from typing import Any


def lazy_exports(package: str, names: Mapping[str, str]) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """A package's ``__getattr__`` and ``__dir__`` for public names imported on first use.

    Args:
        package: the package's ``__name__``.
        names: public name -> the module that defines it.

    Returns:
        (__getattr__, __dir__) to assign at the package's top level.
    """

    def __getattr__(name: str) -> Any:
        """Import a public name from its module on first use."""
        if name in names:
            return getattr(importlib.import_module(names[name]), name)
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__() -> list[str]:
        """The package's names and the public names (for completion)."""
        return sorted(set(vars(sys.modules[package])) | set(names))

    return __getattr__, __dir__

"""The robot knows only what it senses: model, perception and bt never import the simulator (checked by ast)."""

from __future__ import annotations

import ast
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / "nao_bt"
MIND = ("model", "perception", "bt")
FORBIDDEN = ("pybullet", "pybullet_data", "pybullet_utils", "nao_bt.sim")
MODEL_ALLOWED = ("numpy", "scipy", "nao_bt.errors", "nao_bt.conventions", "nao_bt.io", "nao_bt.lazy", "nao_bt.limits", "nao_bt.model")
#: The one model module that reads files: the preset loader may also use YAML (through the bounded safe loader).
MODEL_FILE_ALLOWED: dict[str, tuple[str, ...]] = {"presets.py": ("yaml", "nao_bt.yaml_bounded")}


def _package_of(path: Path) -> str:
    # Both a module and a package's __init__.py resolve relative imports against their directory.
    return ".".join(path.relative_to(ROOT.parent).parent.parts)


def imported_modules(source: str, package: str) -> list[tuple[int, str]]:
    """Every module a source imports (absolute names), with line numbers.

    Relative imports are resolved against ``package``; ``importlib.import_module("x")`` and
    ``__import__("x")`` with a literal name count too.

    Args:
        source: Python source text.
        package: dotted package the source lives in (for relative imports).

    Returns:
        (line, module name) pairs.
    """
    out: list[tuple[int, str]] = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            out.append((node.lineno, mod))
            # "from nao_bt import sim" imports nao_bt.sim
            out += [(node.lineno, f"{mod}.{a.name}") for a in node.names if a.name != "*"]
        elif isinstance(node, ast.Call) and node.args and isinstance(node.args[0], ast.Constant):
            fn = node.func
            name = fn.attr if isinstance(fn, ast.Attribute) else getattr(fn, "id", "")
            if name in ("import_module", "__import__") and isinstance(node.args[0].value, str):
                out.append((node.lineno, node.args[0].value))
    return out


def _matches(module: str, prefixes: tuple[str, ...]) -> bool:
    return any(module == p or module.startswith(p + ".") for p in prefixes)


def forbidden_imports(source: str, package: str) -> list[str]:
    """Imports of the simulator in a source, as 'line: module' strings."""
    return [f"{ln}: {m}" for ln, m in imported_modules(source, package) if _matches(m, FORBIDDEN)]


def non_model_imports(source: str, package: str, extra: tuple[str, ...] = ()) -> list[str]:
    """Imports a model module may not make (anything but stdlib, numpy, scipy, errors, conventions, model, and ``extra``)."""
    bad = []
    for ln, m in imported_modules(source, package):
        top = m.split(".")[0]
        if top == "__future__" or top in sys.stdlib_module_names:
            continue
        if _matches(m, MODEL_ALLOWED + extra):
            continue
        if m == "nao_bt":  # "from nao_bt import errors" lists nao_bt.errors separately
            continue
        bad.append(f"{ln}: {m}")
    return bad


def _sources(sub: str) -> list[Path]:
    return sorted((ROOT / sub).rglob("*.py"))


@pytest.mark.parametrize("sub", MIND)
def test_mind_packages_do_not_import_the_simulator(sub: str) -> None:
    """No module under nao_bt/model, nao_bt/perception or nao_bt/bt imports pybullet or nao_bt.sim."""
    files = _sources(sub)
    assert files, f"nao_bt/{sub} has no Python files"
    problems = {
        str(p.relative_to(ROOT.parent)): bad
        for p in files
        if (bad := forbidden_imports(p.read_text(encoding="utf-8"), _package_of(p)))
    }
    assert not problems, f"simulator imports found: {problems}"


def test_model_imports_only_numpy_scipy_and_its_own() -> None:
    """nao_bt/model imports only the stdlib, numpy, scipy, nao_bt.errors, nao_bt.conventions, nao_bt.io, nao_bt.limits (constants) and nao_bt.model; presets.py also YAML."""
    problems = {
        str(p.relative_to(ROOT.parent)): bad
        for p in _sources("model")
        if (bad := non_model_imports(p.read_text(encoding="utf-8"), _package_of(p), MODEL_FILE_ALLOWED.get(p.name, ())))
    }
    assert not problems, f"disallowed imports in nao_bt/model: {problems}"


@pytest.mark.parametrize(
    "source",
    [
        "import pybullet as p",
        "from pybullet_utils import bullet_client",
        "import nao_bt.sim.world",
        "from nao_bt.sim import World",
        "from nao_bt import sim",
        "from ..sim import cameras",
        "import importlib\nimportlib.import_module('pybullet')",
        "def f():\n    import pybullet\n",
    ],
)
def test_checker_catches_every_form_of_simulator_import(source: str) -> None:
    """The checker flags direct, aliased, from-, relative, lazy and importlib imports of the simulator."""
    assert forbidden_imports(source, "nao_bt.perception")


def test_checker_accepts_clean_code() -> None:
    """Imports of numpy, OpenCV and sibling modules are not flagged as simulator imports."""
    src = "import numpy as np\nimport cv2\nfrom nao_bt.perception.detect import detect\nfrom . import tracker\n"
    assert forbidden_imports(src, "nao_bt.perception") == []


def test_model_checker_flags_opencv_and_yaml() -> None:
    """A model module importing cv2 or yaml is flagged; numpy, scipy and nao_bt.model siblings are not."""
    assert len(non_model_imports("import cv2\nimport yaml\n", "nao_bt.model")) == 2
    assert non_model_imports("import numpy\nfrom scipy import sparse\nfrom .gwr import Gwr\nimport math\n",
                             "nao_bt.model") == []

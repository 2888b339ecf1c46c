"""Each package's __init__ re-exports its public names (__all__), and importing the light ones stays cheap."""

from __future__ import annotations

import importlib
import subprocess
import sys

import pytest

from nao_bt.paths import ROOT

PACKAGES = ("nao_bt", "nao_bt.cli", "nao_bt.experiment", "nao_bt.model", "nao_bt.perception", "nao_bt.sim", "nao_bt.viz")


@pytest.mark.parametrize("name", PACKAGES)
def test_every_public_name_resolves(name: str) -> None:
    """Every name a package lists in __all__ can be taken from the package."""
    pkg = importlib.import_module(name)
    assert pkg.__all__, f"{name} exports nothing"
    missing = [n for n in pkg.__all__ if getattr(pkg, n, None) is None]
    assert not missing, f"{name}.__all__ names missing attributes: {missing}"


@pytest.mark.parametrize(("name", "heavy"), [("nao_bt.model", "scipy"), ("nao_bt.perception", "cv2"),
                                             ("nao_bt.sim", "pybullet"), ("nao_bt.cli", "numpy")])
def test_importing_the_package_loads_no_heavy_dependency(name: str, heavy: str) -> None:
    """Importing the package alone (a fresh interpreter) does not import its heavy dependency."""
    code = f"import sys, {name}; print({heavy!r} in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "False"


def test_every_console_script_names_a_command_entry_point() -> None:
    """Each [project.scripts] entry names a cli() function of a nao_bt.cli module that also has main(argv)."""
    import tomllib

    scripts = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]["scripts"]
    assert {"nao-bt-run", "nao-bt-learn", "nao-bt-view", "nao-bt-preview", "nao-bt-tree", "nao-bt-results"} <= set(scripts)
    for name, target in scripts.items():
        module, _, func = target.partition(":")
        mod = importlib.import_module(module)
        assert module.startswith("nao_bt.cli.") and callable(getattr(mod, func)) and callable(mod.main), name

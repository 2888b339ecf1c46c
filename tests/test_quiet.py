"""Tests of nao_bt.quiet and the pybullet import: nothing reaches stderr from C libraries at import or decode."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _stderr_of(code: str) -> str:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    return subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=60).stderr


def test_fd2_writes_inside_quiet_stderr_are_dropped_and_fd2_restored() -> None:
    """A write to file descriptor 2 inside quiet_stderr is not seen; one after it is."""
    err = _stderr_of("import os\nfrom nao_bt.quiet import quiet_stderr\n"
                     "with quiet_stderr():\n    os.write(2, b'hidden\\n')\nos.write(2, b'shown\\n')\n")
    assert err == "shown\n"


def test_importing_the_simulator_prints_nothing() -> None:
    """Importing nao_bt.sim.world (and so pybullet) writes nothing on stderr (no build banner)."""
    assert _stderr_of("import nao_bt.sim.world") == ""


def test_pybullet_is_imported_only_through_the_quiet_module() -> None:
    """No nao_bt module but nao_bt/sim/_pybullet.py imports pybullet itself (each other import would print the banner)."""
    import ast

    offenders = []
    for path in sorted((ROOT / "nao_bt").rglob("*.py")):
        if path.name == "_pybullet.py":
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else \
                [node.module or ""] if isinstance(node, ast.ImportFrom) else []
            if any(n == "pybullet" or n.startswith("pybullet.") or n == "pybullet_data" for n in names):
                offenders.append(f"{path.relative_to(ROOT)}:{node.lineno}")
    assert not offenders, f"import pybullet through nao_bt.sim._pybullet instead: {offenders}"

"""Where the project's assets live (the repository is installed editable: pip install -e .)."""

from __future__ import annotations

from pathlib import Path

ROOT: Path = Path(__file__).resolve().parents[1]
URDF_DIR: Path = ROOT / "urdf"
WORLDS_DIR: Path = ROOT / "worlds"
TREES_DIR: Path = ROOT / "trees"
NAO_URDF: Path = URDF_DIR / "nao.urdf"
HOME_WORLD: Path = WORLDS_DIR / "home.yaml"

"""Tests for nao_bt.io: atomic writes."""

from __future__ import annotations

import os
import stat
from pathlib import Path

from nao_bt.io import atomic_write_text


def test_atomic_write_replaces_content_and_leaves_no_temporary(tmp_path: Path) -> None:
    """A second write replaces the first and no temporary file stays behind."""
    f = tmp_path / "a.json"
    atomic_write_text(f, "one")
    atomic_write_text(f, "two")
    assert f.read_text() == "two" and sorted(p.name for p in tmp_path.iterdir()) == ["a.json"]


def test_atomic_write_gives_umask_permissions(tmp_path: Path) -> None:
    """The written file is readable by others under the usual umask 022 (mkstemp alone makes it 0600)."""
    old = os.umask(0o022)
    try:
        f = tmp_path / "b.txt"
        atomic_write_text(f, "x")
    finally:
        os.umask(old)
    assert stat.S_IMODE(f.stat().st_mode) == 0o644

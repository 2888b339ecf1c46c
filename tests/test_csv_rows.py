"""Tests of nao_bt.csv_rows: streamed CSV rows with line numbers, and the csv module left as it was."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from nao_bt.csv_rows import csv_rows
from nao_bt.errors import TrajectoryError


def test_rows_come_with_their_line_numbers_blank_lines_skipped(tmp_path: Path) -> None:
    """Blank lines are skipped and each row carries the line it ends on."""
    p = tmp_path / "a.csv"
    p.write_text("t,x,y\n\n0,1,2\n  \n1,2,3\n")
    assert [line for line, _ in csv_rows(p)] == [1, 3, 5]


def test_the_field_size_limit_is_restored(tmp_path: Path) -> None:
    """Reading (and failing on) a CSV leaves csv.field_size_limit as it was."""
    before = csv.field_size_limit()
    p = tmp_path / "a.csv"
    p.write_text("t,x,y\n0," + "1" * 5000 + ",2\n")
    with pytest.raises(TrajectoryError, match="line 2"):
        list(csv_rows(p))
    assert csv.field_size_limit() == before


def test_a_directory_is_refused(tmp_path: Path) -> None:
    """A path that is a folder is a TrajectoryError, not an OSError."""
    with pytest.raises(TrajectoryError, match="regular"):
        list(csv_rows(tmp_path))

"""Stream the rows of a trajectory CSV with bounded file size, field length, field count and row count (nao_bt.limits)."""

from __future__ import annotations

import csv
import stat
from collections.abc import Iterator
from pathlib import Path

from nao_bt.errors import TrajectoryError
from nao_bt.limits import CSV_FIELD_CHARS, CSV_FIELDS, CSV_FILE_BYTES, CSV_ROWS


def csv_rows(path: str | Path) -> Iterator[tuple[int, list[str]]]:
    """Yield (line number, fields) of each non-blank row, reading the file one line at a time.

    A bad row fails when it is reached: an error on line 3 of a huge file is found at once.

    Args:
        path: the CSV file (UTF-8).

    Yields:
        1-based line number of the row's end and its fields.

    Raises:
        TrajectoryError: missing, not a regular file, larger than CSV_FILE_BYTES, not UTF-8, a field
            longer than CSV_FIELD_CHARS, more than CSV_FIELDS fields, a NUL byte, or more than CSV_ROWS
            rows; the message names the file and the line.
    """
    p = Path(path)
    try:
        st = p.stat()
    except FileNotFoundError:
        raise TrajectoryError(f"{p}: no such trajectory file") from None
    except (OSError, ValueError) as exc:
        raise TrajectoryError(f"{p}: cannot read the trajectory CSV ({exc.__class__.__name__}: {exc})") from None
    if not stat.S_ISREG(st.st_mode):
        raise TrajectoryError(f"{p}: expected a regular CSV file, got a directory or special file")
    if st.st_size > CSV_FILE_BYTES:
        raise TrajectoryError(f"{p}: trajectory CSV of {st.st_size} bytes, at most {CSV_FILE_BYTES} accepted")
    old_limit = csv.field_size_limit()
    n = 0
    line = 0
    try:
        csv.field_size_limit(CSV_FIELD_CHARS)
        with p.open(newline="", encoding="utf-8") as f:
            reader = csv.reader(f)
            while True:
                try:
                    row = next(reader)
                except StopIteration:
                    return
                except csv.Error as exc:
                    raise TrajectoryError(f"{p}: line {reader.line_num}: not valid CSV ({exc}; fields are "
                                          f"at most {CSV_FIELD_CHARS} characters)") from None
                line = reader.line_num
                if not row or not any(cell.strip() for cell in row):
                    continue
                if len(row) > CSV_FIELDS:
                    raise TrajectoryError(f"{p}: line {line}: {len(row)} fields, at most {CSV_FIELDS} accepted")
                n += 1
                if n > CSV_ROWS + 1:
                    raise TrajectoryError(f"{p}: line {line}: more than {CSV_ROWS} rows, the most accepted")
                yield line, row
    except UnicodeDecodeError as exc:
        raise TrajectoryError(f"{p}: after line {line}: not UTF-8 text ({exc.reason})") from None
    except OSError as exc:
        raise TrajectoryError(f"{p}: cannot read the trajectory CSV ({exc.__class__.__name__}: {exc})") from None
    finally:
        csv.field_size_limit(old_limit)

"""The one place pybullet is imported: its C-level build banner on stderr is silenced, so a rejected input prints one line."""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager


@contextmanager
def quiet_stderr() -> Iterator[None]:
    """Point file descriptor 2 at /dev/null for the block (C libraries write there directly), then restore it."""
    try:
        sys.stderr.flush()
    except (AttributeError, ValueError, OSError):
        pass
    try:
        saved = os.dup(2)
    except OSError:  # no fd 2 at all: nothing to silence
        yield
        return
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        try:
            os.dup2(devnull, 2)
        finally:
            os.close(devnull)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)


with quiet_stderr():
    import pybullet  # noqa: E402  (the banner "pybullet build time: ..." goes to /dev/null)
    import pybullet_data  # noqa: E402

__all__ = ["pybullet", "pybullet_data", "quiet_stderr"]

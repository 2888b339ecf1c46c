"""run_main: a reader that goes away from stdout ends a command quietly (no traceback)."""

from __future__ import annotations

import fcntl
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
F_SETPIPE_SZ = 1031  # Linux fcntl: set a pipe's capacity


def test_closed_stdout_pipe_ends_quietly_without_traceback() -> None:
    """`python -m nao_bt.tree --list | head -1`: the command exits 141 (SIGPIPE) and prints no traceback."""
    read_fd, write_fd = os.pipe()
    fcntl.fcntl(write_fd, F_SETPIPE_SZ, 4096)  # the 25 kB listing cannot fit: the command is still writing
    proc = subprocess.Popen([sys.executable, "-m", "nao_bt.tree", "--list"], cwd=ROOT, stdout=write_fd,
                            stderr=subprocess.PIPE)
    os.close(write_fd)
    with os.fdopen(read_fd, "rb") as out:
        out.readline()  # the reader takes one line and goes away, as `head -1` does
    err = proc.communicate(timeout=60)[1].decode()
    assert proc.returncode == 141
    assert "Traceback" not in err

"""Running one cell's command line as a subprocess: exit code, wall time and the last lines of its stderr."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from nao_bt.experiment.sweep.cell import OUT_TOKEN, PYTHON_TOKEN
from nao_bt.io import atomic_write_bytes
from nao_bt.paths import ROOT

#: Lines of a cell's stderr kept in the sweep's state.
STDERR_TAIL_LINES: int = 20
#: Environment of every cell: no progress bars (nobody sees them), one thread per numeric library (a worker, a core).
CELL_ENV: dict[str, str] = {"TQDM_DISABLE": "1", "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
                            "MKL_NUM_THREADS": "1"}


@dataclass(frozen=True)
class Outcome:
    """How one cell's run ended.

    Attributes:
        exit_code: the command's exit code (0: finished).
        wall_s: wall time of the run, [s].
        stderr_tail: the last STDERR_TAIL_LINES lines of its stderr.
        host: the machine it ran on.
    """

    exit_code: int
    wall_s: float
    stderr_tail: str
    host: str


def _tail(text: str, n: int = STDERR_TAIL_LINES) -> str:
    """The last n non-empty lines of a stream (progress bars' carriage returns count as line ends)."""
    lines = [ln for ln in text.replace("\r", "\n").splitlines() if ln.strip()]
    return "\n".join(lines[-n:])


def run_command(argv: Sequence[str], out: Path) -> Outcome:
    """Run a cell's command with its output folder filled in, in the checkout, and wait for it.

    Args:
        argv: the command line; OUT_TOKEN in it is replaced by ``out``, PYTHON_TOKEN by this interpreter.
        out: the cell's output folder.

    Returns:
        The outcome (a command that cannot be started gives exit code 127 and the reason).
    """
    cmd = [str(out) if a == OUT_TOKEN else sys.executable if a == PYTHON_TOKEN else a for a in argv]
    env = {**CELL_ENV, **os.environ}
    t0 = time.perf_counter()
    with tempfile.TemporaryFile(mode="w+", encoding="utf-8", errors="replace") as err:
        try:
            rc = subprocess.run(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=err, env=env).returncode
        except OSError as exc:
            return Outcome(127, time.perf_counter() - t0, f"could not start {cmd[0]}: {exc}", os.uname().nodename)
        err.seek(0)
        text = err.read()
    return Outcome(rc, time.perf_counter() - t0, _tail(text), os.uname().nodename)


def run_remote(argv: Sequence[str], name: str) -> tuple[Outcome, dict[str, bytes]]:
    """Run a cell into a temporary folder on this machine and return its files (for a Ray worker).

    Args:
        argv: the command line (with OUT_TOKEN for the output folder).
        name: the cell's folder name.

    Returns:
        The outcome and the folder's files, relative path -> bytes (empty if the run wrote nothing).
    """
    tmp = Path(tempfile.mkdtemp(prefix="nao_bt-cell-"))
    try:
        out = tmp / name
        outcome = run_command(argv, out)
        files = {p.relative_to(out).as_posix(): p.read_bytes() for p in sorted(out.rglob("*")) if p.is_file()} \
            if out.is_dir() else {}
        return outcome, files
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def unpack(files: dict[str, bytes], folder: Path) -> None:
    """Put a remote cell's files into place as one folder: staged next to it, then renamed over any old one.

    Args:
        files: relative path -> bytes (from run_remote).
        folder: the cell's output folder.
    """
    folder.parent.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=f".{folder.name}.partial-", dir=folder.parent))
    try:
        for rel, data in files.items():
            dest = (stage / rel).resolve()
            if not dest.is_relative_to(stage.resolve()):
                raise ValueError(f"a remote cell's file {rel!r} leaves its folder")
            dest.parent.mkdir(parents=True, exist_ok=True)
            atomic_write_bytes(dest, data)
        stage.chmod(0o755)
        if folder.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{folder.name}.old-", dir=folder.parent))
            os.replace(folder, old / "cell")
            os.replace(stage, folder)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(stage, folder)
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise

"""Tests for nao_bt.cli.signals and the signals of python -m nao_bt.run: every stop keeps what was measured."""

from __future__ import annotations

import csv
import json
import os
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from nao_bt.cli.signals import deferred_stop, interrupting
from nao_bt.stop import StopFlag, StopRequested
from nao_bt.paths import HOME_WORLD, ROOT


def start_run(out: Path, *extra: str) -> subprocess.Popen[bytes]:
    """Start a 600-s learn_map run into ``out`` (each test stops it early); return once it ticks (stderr progress)."""
    proc = subprocess.Popen([sys.executable, "-m", "nao_bt.run", str(HOME_WORLD), "--task", "learn_map",
                             "--time", "600", "--out", str(out), *extra], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    fd, buf, end = proc.stderr.fileno(), b"", time.monotonic() + 120  # type: ignore[union-attr]
    while b"sim s" not in buf:
        ready, _, _ = select.select([fd], [], [], max(0.0, end - time.monotonic()))
        chunk = os.read(fd, 65536) if ready else b""
        if not chunk:
            proc.kill()
            raise AssertionError(f"the run never ticked: {buf.decode(errors='replace')[-2000:]}")
        buf += chunk
    time.sleep(1.0)  # a few dozen ticks
    return proc


def assert_partial_results(folder: Path) -> None:
    """``folder`` holds a parsable metrics.json marked incomplete, trajectory rows, events and the map."""
    metrics = json.loads((folder / "metrics.json").read_text())
    assert metrics["complete"] is False and metrics["sim_time_s"] > 0
    with (folder / "trajectory.csv").open(newline="") as f:
        rows = list(csv.reader(f))
    assert len(rows) > 5 and rows[0][0] == "t"
    assert isinstance(json.loads((folder / "events.json").read_text()), list)
    assert (folder / "map.npz").is_file() and (folder / "map.png").is_file()


def hidden(folder: Path) -> list[str]:
    """The hidden entries of ``folder`` (stages, temporaries, locks)."""
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


def test_two_ctrl_c_50_ms_apart_keep_what_was_measured(tmp_path: Path) -> None:
    """Two SIGINTs 50 ms apart stop the run with exit 130 and its partial results in --out, nothing hidden left."""
    out = tmp_path / "out"
    proc = start_run(out)
    proc.send_signal(signal.SIGINT)
    time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err.decode(errors="replace")[-2000:]
    assert_partial_results(out)
    assert hidden(tmp_path) == []


def test_sigterm_keeps_what_was_measured_beside_an_earlier_run(tmp_path: Path) -> None:
    """SIGTERM exits 143 with partial results in OUT-interrupted-*, the earlier run in --out untouched."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "metrics.json").write_text('{"earlier": true}')
    proc = start_run(out)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 143, err.decode(errors="replace")[-2000:]
    assert json.loads((out / "metrics.json").read_text()) == {"earlier": True}
    (moved,) = tmp_path.glob("out-interrupted-*")
    assert_partial_results(moved)
    assert hidden(tmp_path) == []


def test_sighup_after_the_terminal_closed_keeps_what_was_measured(tmp_path: Path) -> None:
    """SIGHUP with stdout and stderr gone (a closed terminal) still writes the partial results and exits 129."""
    out = tmp_path / "out"
    proc = start_run(out)
    proc.stdout.close()  # type: ignore[union-attr]
    proc.stderr.close()  # type: ignore[union-attr]
    proc.send_signal(signal.SIGHUP)
    assert proc.wait(timeout=120) == 129
    assert_partial_results(out)
    assert hidden(tmp_path) == []


def test_second_run_into_a_busy_out_is_refused_in_one_line(tmp_path: Path) -> None:
    """A run into an --out another live run is writing exits 2 with one line and does not disturb the first."""
    out = tmp_path / "out"
    first = start_run(out)
    try:
        r = subprocess.run([sys.executable, "-m", "nao_bt.run", str(HOME_WORLD), "--task", "learn_map",
                            "--time", "1", "--out", str(out)], cwd=ROOT, capture_output=True, text=True, timeout=120)
    finally:
        first.send_signal(signal.SIGTERM)
        first.communicate(timeout=120)
    assert r.returncode == 2 and "another run" in r.stderr and str(first.pid) in r.stderr
    assert "Traceback" not in r.stderr
    assert first.returncode == 143
    assert_partial_results(out)
    assert not list(tmp_path.glob("out-*"))


def test_kill_9_leftovers_are_removed_at_the_next_start(tmp_path: Path) -> None:
    """After a SIGKILL mid-run, the next run into the same parent folder removes the dead run's stage and lock."""
    proc = start_run(tmp_path / "killed")
    proc.kill()
    proc.communicate(timeout=60)
    assert any(n.startswith(".killed.partial-") for n in hidden(tmp_path))  # what a kill leaves
    r = subprocess.run([sys.executable, "-m", "nao_bt.run", str(HOME_WORLD), "--task", "learn_map", "--time", "1",
                        "--out", str(tmp_path / "next")], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    assert hidden(tmp_path) == [] and not (tmp_path / "killed").exists()


def test_deferred_stop_records_signals_without_raising() -> None:
    """Inside deferred_stop a SIGTERM then a SIGINT only record themselves; the first decides; handlers are restored."""
    before = signal.getsignal(signal.SIGTERM)
    with deferred_stop(StopFlag()) as flag:
        signal.raise_signal(signal.SIGTERM)
        signal.raise_signal(signal.SIGINT)
    assert flag.signals == [signal.SIGTERM, signal.SIGINT] and flag.signum == signal.SIGTERM
    assert signal.getsignal(signal.SIGTERM) is before


def test_stop_flag_check_raises_a_keyboard_interrupt_with_the_signal() -> None:
    """StopFlag.check raises nothing before a request and a KeyboardInterrupt naming the first signal after it."""
    flag = StopFlag()
    flag.check()
    flag.request(signal.SIGHUP)
    with pytest.raises(KeyboardInterrupt) as info:
        flag.check()
    assert isinstance(info.value, StopRequested) and info.value.signum == signal.SIGHUP


def test_interrupting_raises_once_and_ignores_later_signals() -> None:
    """Inside interrupting the first SIGHUP raises StopRequested; a second one during the cleanup does not."""
    cleaned = False
    with pytest.raises(StopRequested) as info:
        with interrupting():
            try:
                signal.raise_signal(signal.SIGHUP)
            finally:
                signal.raise_signal(signal.SIGHUP)
                cleaned = True
    assert info.value.signum == signal.SIGHUP and cleaned

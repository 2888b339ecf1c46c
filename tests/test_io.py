"""Tests for nao_bt.io: atomic writes, pid-named temporaries and stages, stale leftovers, the output lock."""

from __future__ import annotations

import os
import stat
import subprocess
import sys
import time
from pathlib import Path

from nao_bt.io import LEGACY_TMP_AGE_S, OutputLock, atomic_write_text, make_stage, remove_stale


def dead_pid() -> int:
    """The id of a process that has exited (and been reaped)."""
    p = subprocess.Popen([sys.executable, "-c", ""])
    p.wait()
    return p.pid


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


def test_stage_name_carries_the_process_id(tmp_path: Path) -> None:
    """make_stage creates an empty hidden folder named after the output and this process."""
    stage = make_stage(tmp_path / "out")
    assert stage.is_dir() and not any(stage.iterdir())
    assert stage.name.startswith(f".out.partial-{os.getpid()}-") and not (tmp_path / "out").exists()


def test_remove_stale_takes_the_dead_and_keeps_the_living(tmp_path: Path) -> None:
    """Temporaries and stages of an exited process go; those of a live one (this test) and other files stay."""
    dead, live = dead_pid(), os.getpid()
    (tmp_path / f".map.npz.{dead}.abcd1234.tmp").write_bytes(b"half a map")
    (tmp_path / f".out.partial-{dead}-abcd1234").mkdir()
    (tmp_path / f".out.partial-{dead}-abcd1234" / "metrics.json").write_text("{}")
    keep = [f".map.npz.{live}.abcd1234.tmp", f".out.partial-{live}-abcd1234", "map.npz", ".hidden.tmp"]
    for name in keep:
        (tmp_path / name).write_text("x")
    removed = remove_stale(tmp_path)
    assert len(removed) == 2 and sorted(p.name for p in tmp_path.iterdir()) == sorted(keep)


def test_remove_stale_with_a_name_takes_only_that_names_leftovers(tmp_path: Path) -> None:
    """With name=, a dead writer's temporary of another file stays."""
    dead = dead_pid()
    (tmp_path / f".a.npz.{dead}.abcd1234.tmp").write_text("x")
    (tmp_path / f".b.npz.{dead}.abcd1234.tmp").write_text("x")
    remove_stale(tmp_path, name="a.npz")
    assert [p.name for p in tmp_path.iterdir()] == [f".b.npz.{dead}.abcd1234.tmp"]


def test_remove_stale_takes_old_temporaries_without_a_process_id(tmp_path: Path) -> None:
    """An earlier version's ``.NAME.XXXXXXXX.tmp`` goes once older than LEGACY_TMP_AGE_S; a fresh one stays."""
    old, fresh = tmp_path / ".map.npz.k2j4h5g6.tmp", tmp_path / ".map.npz.q9w8e7r6.tmp"
    old.write_text("x")
    fresh.write_text("x")
    t = time.time() - LEGACY_TMP_AGE_S - 60
    os.utime(old, (t, t))
    remove_stale(tmp_path)
    assert not old.exists() and fresh.exists()


def test_atomic_write_removes_a_dead_writers_temporary_of_the_same_file(tmp_path: Path) -> None:
    """Writing map.npz removes the temporary an earlier, killed writer of map.npz left."""
    left = tmp_path / f".map.npz.{dead_pid()}.abcd1234.tmp"
    left.write_bytes(b"half")
    atomic_write_text(tmp_path / "map.npz", "whole")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["map.npz"]


def test_lock_is_exclusive_and_names_its_holder(tmp_path: Path) -> None:
    """A second lock on the same output fails and reports the holder's pid; after release it succeeds."""
    first, second = OutputLock(tmp_path / "out"), OutputLock(tmp_path / "out", attempts=1)
    assert first.acquire()
    assert not second.acquire() and second.holder == os.getpid()
    first.release()
    assert second.acquire()
    second.release()
    assert list(tmp_path.iterdir()) == []


def test_lock_of_a_killed_holder_is_taken_over_and_cleaned(tmp_path: Path) -> None:
    """A lock whose holder was killed -9 is free: remove_stale deletes its file, and a new lock succeeds."""
    code = ("import sys, time; from pathlib import Path; from nao_bt.io import OutputLock; "
            "assert OutputLock(Path(sys.argv[1])).acquire(); print('held', flush=True); time.sleep(60)")
    p = subprocess.Popen([sys.executable, "-c", code, str(tmp_path / "out")], stdout=subprocess.PIPE, text=True)
    assert p.stdout is not None and p.stdout.readline() == "held\n"
    assert not OutputLock(tmp_path / "out", attempts=1).acquire()
    p.kill()
    p.wait()
    assert (tmp_path / ".out.run-lock").exists()
    remove_stale(tmp_path)
    assert list(tmp_path.iterdir()) == []
    lock = OutputLock(tmp_path / "out")
    assert lock.acquire()
    lock.release()

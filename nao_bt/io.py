"""Safe outputs (stdlib only): atomic writes, staging folders and a writer's lock, named after their process.

A crash, a signal or a kill never leaves a half-written file in place. Every temporary file and
staging folder carries the id of the process that made it, so the next start removes what a killed
process left behind (``remove_stale``) and never touches what a live one is still writing.
"""

from __future__ import annotations

import errno
import fcntl
import os
import re
import shutil
import tempfile
import time
from pathlib import Path

#: A temporary file of atomic_write_bytes: ``.NAME.PID.XXXXXXXX.tmp`` (XXXXXXXX from mkstemp).
_TMP = re.compile(r"^\.(?P<name>.+)\.(?P<pid>\d+)\.[a-z0-9_]{8}\.tmp$")
#: A staging folder of make_stage: ``.NAME.partial-PID-XXXXXXXX``.
_STAGE = re.compile(r"^\.(?P<name>.+)\.partial-(?P<pid>\d+)-[a-z0-9_]{8}$")
#: The lock file of OutputLock: ``.NAME.run-lock``.
_LOCK = re.compile(r"^\.(?P<name>.+)\.run-lock$")
#: A temporary file of an earlier version (no process id): ``.NAME.XXXXXXXX.tmp``.
_LEGACY_TMP = re.compile(r"^\.(?P<name>.+)\.[a-z0-9_]{8}\.tmp$")
#: A temporary file without a process id older than this is a leftover (no write takes that long), [s].
LEGACY_TMP_AGE_S = 3600.0


def pid_alive(pid: int) -> bool:
    """True if a process with this id exists (one of another user counts as alive).

    Args:
        pid: a process id.
    """
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _usual_mode(fd_or_path: int | Path, mode: int) -> None:
    """Give a file made by mkstemp/mkdtemp (0600/0700) the usual permissions under the umask."""
    umask = os.umask(0)
    os.umask(umask)
    if isinstance(fd_or_path, int):
        os.fchmod(fd_or_path, mode & ~umask)
    else:
        fd_or_path.chmod(mode & ~umask)


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder, fsync and rename.

    The temporary file is ``.NAME.PID.XXXXXXXX.tmp``; leftovers of killed writers of the same
    name are removed first (see remove_stale).

    Args:
        path: destination file; its folder must exist.
        data: the bytes to write.
    """
    path = Path(path)
    remove_stale(path.parent, name=path.name)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.{os.getpid()}.", suffix=".tmp", dir=path.parent)
    try:
        _usual_mode(fd, 0o666)
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    _fsync_dir(path.parent)


def _fsync_dir(folder: Path) -> None:
    """Make the rename durable: fsync the folder (where the platform allows it)."""
    try:
        dfd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(dfd)
    except OSError:
        pass
    finally:
        os.close(dfd)


def atomic_write_text(path: Path, text: str) -> None:
    """Write UTF-8 text atomically (see atomic_write_bytes)."""
    atomic_write_bytes(path, text.encode("utf-8"))


def make_stage(out: Path) -> Path:
    """Create the hidden staging folder ``.OUT.partial-PID-XXXXXXXX`` beside ``out`` (usual permissions).

    Args:
        out: the results folder the stage will become; its parent must exist.

    Returns:
        The new, empty staging folder.
    """
    stage = Path(tempfile.mkdtemp(prefix=f".{out.name}.partial-{os.getpid()}-", dir=out.parent))
    _usual_mode(stage, 0o777)
    return stage


def remove_stale(folder: Path, name: str | None = None) -> list[Path]:
    """Remove the temporary files and staging folders that killed processes left in ``folder``.

    A temporary file (``.NAME.PID.XXXXXXXX.tmp``) or staging folder (``.NAME.partial-PID-XXXXXXXX``)
    goes if no process PID exists; those of live processes stay. A lock file (``.NAME.run-lock``)
    goes if nobody holds its lock. Temporary files without a process
    id (``.NAME.XXXXXXXX.tmp``, from earlier versions) go once older than LEGACY_TMP_AGE_S. A
    process id reused by an unrelated live process keeps its leftover (never one too many removed).

    Args:
        folder: the folder to clean (a missing folder is left missing).
        name: only the leftovers of this file or folder name, or None: all.

    Returns:
        The paths removed.
    """
    removed: list[Path] = []
    try:
        entries = list(os.scandir(folder))
    except OSError:  # missing, not a folder, unreadable: nothing to clean
        return removed
    now = time.time()
    for e in entries:
        if not e.name.startswith("."):
            continue
        m = _STAGE.match(e.name)
        if m and (name is None or m["name"] == name) and e.is_dir(follow_symlinks=False):
            if not pid_alive(int(m["pid"])):
                shutil.rmtree(e.path, ignore_errors=True)
                removed.append(Path(e.path))
            continue
        m = _TMP.match(e.name)
        if m and (name is None or m["name"] == name) and e.is_file(follow_symlinks=False):
            if not pid_alive(int(m["pid"])):
                removed += _unlink(e.path)
            continue
        m = _LOCK.match(e.name)
        if m and (name is None or m["name"] == name) and e.is_file(follow_symlinks=False):
            lock = OutputLock(Path(folder) / m["name"], attempts=1)
            try:
                free = lock.acquire()  # nobody holds it: its holder died
            except OSError:
                continue
            if free:
                lock.release()
                removed.append(Path(e.path))
            continue
        m = _LEGACY_TMP.match(e.name)
        if m and (name is None or m["name"] == name) and e.is_file(follow_symlinks=False):
            try:
                old = now - e.stat(follow_symlinks=False).st_mtime > LEGACY_TMP_AGE_S
            except OSError:
                continue
            if old:
                removed += _unlink(e.path)
    return removed


def _unlink(path: str) -> list[Path]:
    """Remove one file; [] if it is gone already or may not be removed (cleaning never fails a write)."""
    try:
        os.unlink(path)
    except OSError:
        return []
    return [Path(path)]


class OutputLock:
    """One writer per output: an exclusive lock on the hidden file ``.NAME.run-lock`` beside it.

    The lock is an flock, so the kernel releases it when its process dies, even by kill -9; a
    lock file left by a killed process is simply taken over, and removed on release.

    Attributes:
        path: the lock file.
        holder: the process id written in the lock file by the holder that refused us (after a
            failed acquire), or None.
    """

    def __init__(self, out: Path, attempts: int = 5) -> None:
        """Guard ``out``.

        Args:
            out: the output (file or folder) to guard; its parent must exist.
            attempts: tries of acquire, 50 ms apart (a cleaner may hold a dead holder's lock a moment).
        """
        self.path = Path(out).parent / f".{Path(out).name}.run-lock"
        self.holder: int | None = None
        self.attempts = attempts
        self._fd: int | None = None

    def acquire(self) -> bool:
        """Take the lock without waiting long; False if another live process holds it (see holder)."""
        for k in range(self.attempts):
            if k:
                time.sleep(0.05)
            if self._try():
                return True
        return False

    def _try(self) -> bool:
        """One attempt at the lock."""
        while True:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as exc:
                if exc.errno not in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                    os.close(fd)
                    raise
                try:
                    text = os.read(fd, 32).decode("ascii", "replace").strip()
                    self.holder = int(text) if text.isdigit() else None
                finally:
                    os.close(fd)
                return False
            try:
                same = os.fstat(fd).st_ino == os.stat(self.path).st_ino
            except FileNotFoundError:
                same = False
            if not same:  # the holder removed the file between our open and our lock: start over
                os.close(fd)
                continue
            os.ftruncate(fd, 0)
            os.write(fd, f"{os.getpid()}\n".encode("ascii"))
            self._fd = fd
            return True

    def release(self) -> None:
        """Remove the lock file and release the lock (removing first, so a waiting opener starts over)."""
        if self._fd is None:
            return
        try:
            os.unlink(self.path)
        except FileNotFoundError:
            pass
        os.close(self._fd)
        self._fd = None

"""How the command lines answer SIGINT, SIGTERM and SIGHUP: stop cleanly, never leave half a result."""

from __future__ import annotations

import os
import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType
from typing import Any

from nao_bt.stop import StopFlag, StopRequested

#: The signals that stop a run the way one Ctrl-C does.
STOP_SIGNALS: tuple[signal.Signals, ...] = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


def exit_code(signum: int) -> int:
    """The shell's exit code of a process stopped by ``signum``: 128 + its number (130, 143, 129)."""
    return 128 + int(signum)


def say(text: str) -> None:
    """Write ``text`` to stderr unbuffered (safe in a signal handler; a closed terminal is ignored)."""
    try:
        os.write(2, text.encode("utf-8", "replace"))
    except OSError:
        pass


@contextmanager
def _handlers(handler: Any) -> Iterator[None]:
    """Install ``handler`` for STOP_SIGNALS inside the block (main thread only; elsewhere a no-op)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {s: signal.signal(s, handler) for s in STOP_SIGNALS}
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h if h is not None else signal.SIG_DFL)


@contextmanager
def deferred_stop(flag: StopFlag) -> Iterator[StopFlag]:
    """Inside the block a stop signal only records itself in ``flag``; the run loop checks it between ticks.

    The first signal asks the run to stop at the next tick boundary and keep what was measured;
    later ones (a second Ctrl-C, a SIGTERM after a SIGINT, ...) are recorded and change nothing,
    so they cannot cut the writing of the results short. SIGQUIT (Ctrl-\\) or SIGKILL still abort.

    Args:
        flag: the stop request the session checks (Session.stop).
    """
    def handler(signum: int, frame: FrameType | None) -> None:
        first = not flag.requested
        flag.request(signum)
        name = signal.Signals(signum).name
        if first:
            say(f"\n{name}: stopping after this tick; what was measured so far is written "
                f"(Ctrl-\\ aborts without it)\n")
        else:
            say(f"\n{name}: already stopping; the results are being written\n")

    with _handlers(handler):
        yield flag


@contextmanager
def interrupting(flag: StopFlag | None = None) -> Iterator[StopFlag]:
    """Inside the block the first stop signal raises StopRequested at once, as Ctrl-C raises KeyboardInterrupt.

    For commands with nothing partial worth keeping (learning a map, writing a summary): the
    exception unwinds through the atomic writes, which remove their temporary files. Later signals
    are recorded and ignored, so they cannot interrupt that cleanup.

    Args:
        flag: where the signals are recorded (None: a new StopFlag).
    """
    flag = flag if flag is not None else StopFlag()

    def handler(signum: int, frame: FrameType | None) -> None:
        first = not flag.requested
        flag.request(signum)
        if first:
            raise StopRequested(signum)

    with _handlers(handler):
        yield flag

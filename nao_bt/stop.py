"""A request to stop a run (a signal), honoured at the next control-tick boundary."""

from __future__ import annotations

import signal
from dataclasses import dataclass, field


class StopRequested(KeyboardInterrupt):
    """Raised at a tick boundary after a stop was requested; caught where a Ctrl-C is (a KeyboardInterrupt).

    Attributes:
        signum: the signal that asked the run to stop (signal.SIGINT, SIGTERM, SIGHUP, ...).
    """

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


@dataclass
class StopFlag:
    """Which signals asked the run to stop, in order of arrival (set from a signal handler).

    Attributes:
        signals: the signal numbers received, first first; empty while nobody asked to stop.
    """

    signals: list[int] = field(default_factory=list)

    @property
    def requested(self) -> bool:
        """True once a stop was asked for."""
        return bool(self.signals)

    @property
    def signum(self) -> int | None:
        """The first signal received (it decides the exit code), or None."""
        return self.signals[0] if self.signals else None

    def request(self, signum: int) -> None:
        """Record a stop request (safe to call from a signal handler: it only appends)."""
        self.signals.append(int(signum))

    def check(self) -> None:
        """Raise StopRequested if a stop was asked for (call at a safe point: between two ticks)."""
        if self.signals:
            raise StopRequested(self.signals[0])

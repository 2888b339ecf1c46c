"""Wall-clock pacing of the control ticks on a fixed schedule, counting the ticks that miss their slot."""

from __future__ import annotations

import time
from collections.abc import Callable


class Pacer:
    """Holds each tick to a fixed wall-clock schedule: tick k of a stretch ends no earlier than start + k * period.

    A tick that ends after its deadline is late; the next ticks run without waiting until the
    schedule is caught up (no drift). A tick more than one period late starts the schedule
    afresh from its end, so a long pause (a stall, loading a tree) is not made up by a burst.

    Attributes:
        period: wall time of one tick, [s].
        ticks: ticks paced so far.
        late: ticks that ended after their deadline.
    """

    def __init__(self, period: float, clock: Callable[[], float] = time.perf_counter,
                 sleep: Callable[[float], None] = time.sleep) -> None:
        """Start with no schedule (the first tick to wait anchors it).

        Args:
            period: wall time of one tick, [s]; positive.
            clock: monotonic wall clock, [s].
            sleep: waits the given time, [s].
        """
        if not period > 0:
            raise ValueError(f"Pacer: period must be positive, got {period}")
        self.period = float(period)
        self._clock = clock
        self._sleep = sleep
        self._start: float | None = None
        self._k = 0
        self.ticks = 0
        self.late = 0

    def __repr__(self) -> str:
        return f"Pacer(period={self.period} s, ticks={self.ticks}, late={self.late})"

    def restart(self) -> None:
        """Begin a new stretch: the next tick to wait anchors the schedule (a pause before it is not late)."""
        self._start = None

    def wait(self) -> None:
        """Called when a tick's work is done: sleep until its deadline, or count it late."""
        now = self._clock()
        self.ticks += 1
        if self._start is None:
            self._start, self._k = now, 0
            return
        self._k += 1
        deadline = self._start + self._k * self.period
        if now <= deadline:
            self._sleep(deadline - now)
            return
        self.late += 1
        if now - deadline > self.period:
            self._start, self._k = now, 0

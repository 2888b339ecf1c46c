"""Tests of the wall-clock pacing of the control ticks (nao_bt/experiment/pacing.py), with a fake clock."""

from __future__ import annotations

import pytest

from nao_bt.experiment.pacing import Pacer


class FakeClock:
    """A wall clock that moves only when a tick works or sleeps (sleeping overshoots by ``overshoot``)."""

    def __init__(self, overshoot: float = 0.0) -> None:
        self.now = 100.0
        self.overshoot = overshoot
        self.slept: list[float] = []

    def __call__(self) -> float:
        return self.now

    def sleep(self, seconds: float) -> None:
        self.slept.append(seconds)
        self.now += seconds + self.overshoot


def _tick(pacer: Pacer, clock: FakeClock, work: float) -> float:
    clock.now += work
    pacer.wait()
    return clock.now


def test_ticks_end_on_a_fixed_schedule_despite_sleep_overshoot() -> None:
    """Tick k ends at start + k * period (plus one overshoot), not drifting by the overshoot every tick."""
    clock = FakeClock(overshoot=0.004)
    pacer = Pacer(0.1, clock=clock, sleep=clock.sleep)
    start = _tick(pacer, clock, 0.03)
    ends = [_tick(pacer, clock, 0.03) for _ in range(50)]
    assert ends[-1] - start == pytest.approx(50 * 0.1 + 0.004)
    assert pacer.late == 0 and pacer.ticks == 51


def test_a_slow_tick_is_late_and_the_next_ones_catch_up() -> None:
    """A tick longer than its slot counts as late; the following fast ticks wait less until back on schedule."""
    clock = FakeClock()
    pacer = Pacer(0.1, clock=clock, sleep=clock.sleep)
    start = _tick(pacer, clock, 0.01)
    _tick(pacer, clock, 0.15)  # due at start + 0.1, ends at start + 0.15
    end = _tick(pacer, clock, 0.01)  # due at start + 0.2: waits 0.04 only
    assert pacer.late == 1
    assert end - start == pytest.approx(0.2)


def test_a_long_stall_restarts_the_schedule_instead_of_bursting() -> None:
    """After a stall of many periods the next tick waits a whole period again (no run of unpaced ticks)."""
    clock = FakeClock()
    pacer = Pacer(0.1, clock=clock, sleep=clock.sleep)
    _tick(pacer, clock, 0.01)
    stall_end = _tick(pacer, clock, 2.0)
    clock.slept.clear()
    after = _tick(pacer, clock, 0.01)
    assert pacer.late == 1
    assert after - stall_end == pytest.approx(0.1)


def test_restart_forgives_the_pause_before_the_next_tick() -> None:
    """A pause between restart() and the next tick is not counted late."""
    clock = FakeClock()
    pacer = Pacer(0.1, clock=clock, sleep=clock.sleep)
    _tick(pacer, clock, 0.01)
    pacer.restart()
    _tick(pacer, clock, 5.0)
    _tick(pacer, clock, 0.01)
    assert pacer.late == 0


def test_period_must_be_positive() -> None:
    """A zero period is a programming error (ValueError)."""
    with pytest.raises(ValueError):
        Pacer(0.0)

"""Leaves that hold the robot still: Wait for a time, StandStill for ever."""

from __future__ import annotations

from py_trees.common import Status

from nao_bt.bt.leaves.base import NaoLeaf
from nao_bt.bt.registry import Port, register
from nao_bt.types import STOP


@register(
    "Wait",
    ports=(Port("seconds", "float", 1.0, description="how long to stand still", minimum=0.0, unit="s"),),
)
class Wait(NaoLeaf):
    """Stands still for a time (simulated), then succeeds.

    Attributes:
        start: simulated time the wait began, [s].
    """

    def initialise(self) -> None:
        """Start the wait at the current simulated time."""
        self.start = self.now()

    def update(self) -> Status:
        """RUNNING (and STOP) until ``seconds`` passed, then SUCCESS."""
        elapsed = self.now() - self.start
        if elapsed >= self.port("seconds"):
            self.feedback_message = "done"
            return Status.SUCCESS
        self.act(STOP)
        self.feedback_message = f"{elapsed:.1f} s of {self.port('seconds'):.1f} s"
        return Status.RUNNING


@register("StandStill")
class StandStill(NaoLeaf):
    """Stands still and keeps running (use under a Timeout, or as the goal-holding branch)."""

    def update(self) -> Status:
        """Always RUNNING, commanding STOP."""
        self.act(STOP)
        return Status.RUNNING

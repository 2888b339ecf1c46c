"""BehaviorTree.CPP's built-in controls and decorators, mapped onto py_trees composites and decorators."""

from __future__ import annotations

import sys
from collections.abc import Sequence
from typing import Any

import py_trees
from py_trees.behaviour import Behaviour
from py_trees.common import ParallelPolicy, Status

from nao_bt.bt.context import TreeContext
from nao_bt.bt.registry import NodeSpec, Port
from nao_bt.errors import TreeError


class SimTimeout(py_trees.decorators.Timeout):
    """py_trees' Timeout measured on the simulated clock instead of the wall clock.

    Attributes:
        duration: time budget, [s].
        clock: returns the simulated time, [s].
        finish_time: simulated time at which the child is cancelled, [s].
    """

    def __init__(self, name: str, child: Behaviour, duration: float, context: TreeContext) -> None:
        super().__init__(name=name, child=child, duration=duration)
        self.clock = context.now

    def initialise(self) -> None:
        """Start the budget at the current simulated time."""
        self.finish_time = self.clock() + self.duration
        self.feedback_message = ""

    def update(self) -> Status:
        """Cancel the child and fail once the simulated time passes the budget."""
        now = self.clock()
        if self.decorated.status == Status.RUNNING and now >= self.finish_time:
            self.feedback_message = "timed out"
            self.decorated.stop(Status.INVALID)
            return Status.FAILURE
        if self.decorated.status == Status.RUNNING:
            self.feedback_message = f"remaining {self.finish_time - now:.1f} s"
        else:
            self.feedback_message = "child finished before the timeout"
        return self.decorated.status


def _sequence(name: str, children: Sequence[Behaviour], ports: dict[str, Any], ctx: TreeContext) -> Behaviour:
    return py_trees.composites.Sequence(name=name, memory=True, children=list(children))


def _reactive_sequence(
    name: str, children: Sequence[Behaviour], ports: dict[str, Any], ctx: TreeContext
) -> Behaviour:
    return py_trees.composites.Sequence(name=name, memory=False, children=list(children))


def _fallback(name: str, children: Sequence[Behaviour], ports: dict[str, Any], ctx: TreeContext) -> Behaviour:
    return py_trees.composites.Selector(name=name, memory=True, children=list(children))


def _reactive_fallback(
    name: str, children: Sequence[Behaviour], ports: dict[str, Any], ctx: TreeContext
) -> Behaviour:
    return py_trees.composites.Selector(name=name, memory=False, children=list(children))


def _parallel(name: str, children: Sequence[Behaviour], ports: dict[str, Any], ctx: TreeContext) -> Behaviour:
    n = len(children)
    success, failure = ports["success_count"], ports["failure_count"]
    if failure not in (1, -1) or (failure == -1 and n != 1):
        raise TreeError(
            f"failure_count={failure}: py_trees' Parallel fails as soon as one child fails, so it must be 1"
        )
    policy: ParallelPolicy.Base
    if success == -1 or success == n:
        policy = ParallelPolicy.SuccessOnAll(synchronise=True)
    elif success == 1:
        policy = ParallelPolicy.SuccessOnOne()
    else:
        raise TreeError(f"success_count={success}: expected 1, -1 or the number of children ({n})")
    return py_trees.composites.Parallel(name=name, policy=policy, children=list(children))


def _inverter(name: str, child: Behaviour, ports: dict[str, Any], ctx: TreeContext) -> Behaviour:
    return py_trees.decorators.Inverter(name=name, child=child)


def _retry(name: str, child: Behaviour, ports: dict[str, Any], ctx: TreeContext) -> Behaviour:
    n = ports["num_attempts"]
    if n == 0:
        raise TreeError("num_attempts=0: expected -1 (forever) or at least 1")
    return py_trees.decorators.Retry(name=name, child=child, num_failures=sys.maxsize if n == -1 else n)


def _repeat(name: str, child: Behaviour, ports: dict[str, Any], ctx: TreeContext) -> Behaviour:
    n = ports["num_cycles"]
    if n == 0:
        raise TreeError("num_cycles=0: expected -1 (forever) or at least 1")
    return py_trees.decorators.Repeat(name=name, child=child, num_success=n)


def _timeout(name: str, child: Behaviour, ports: dict[str, Any], ctx: TreeContext) -> Behaviour:
    return SimTimeout(name=name, child=child, duration=ports["msec"] / 1000.0, context=ctx)


def _force_success(name: str, child: Behaviour, ports: dict[str, Any], ctx: TreeContext) -> Behaviour:
    return py_trees.decorators.FailureIsSuccess(name=name, child=child)


def _force_failure(name: str, child: Behaviour, ports: dict[str, Any], ctx: TreeContext) -> Behaviour:
    return py_trees.decorators.SuccessIsFailure(name=name, child=child)


def _keep_running(name: str, child: Behaviour, ports: dict[str, Any], ctx: TreeContext) -> Behaviour:
    return py_trees.decorators.SuccessIsRunning(name=name, child=child)


def _always_success(name: str, ports: dict[str, Any], context: TreeContext) -> Behaviour:
    return py_trees.behaviours.Success(name=name)


def _always_failure(name: str, ports: dict[str, Any], context: TreeContext) -> Behaviour:
    return py_trees.behaviours.Failure(name=name)


_COUNT = "-1 means forever"
#: BehaviorTree.CPP's built-in node types (controls, decorators, AlwaysSuccess / AlwaysFailure).
BUILTIN_NODES: tuple[NodeSpec, ...] = (
    NodeSpec(
        "Sequence",
        "control",
        (),
        _sequence,
        "children in order, remembering the running one (py_trees Sequence, memory=True)",
    ),
    NodeSpec(
        "ReactiveSequence",
        "control",
        (),
        _reactive_sequence,
        "children in order from the first on every tick (py_trees Sequence, memory=False)",
    ),
    NodeSpec(
        "Fallback",
        "control",
        (),
        _fallback,
        "first child that does not fail, remembering the running one (py_trees Selector, memory=True)",
    ),
    NodeSpec(
        "ReactiveFallback",
        "control",
        (),
        _reactive_fallback,
        "first child that does not fail, re-checked from the first every tick; pre-empts a running later "
        "child (py_trees Selector, memory=False)",
    ),
    NodeSpec(
        "Parallel",
        "control",
        (
            Port(
                "success_count",
                "int",
                -1,
                description="children that must succeed: -1 (all), the number of children, or 1",
                minimum=-1,
            ),
            Port(
                "failure_count",
                "int",
                1,
                description="children whose failure fails the node: only 1 (py_trees fails on the first failure)",
                minimum=-1,
            ),
        ),
        _parallel,
        "ticks every child every tick (py_trees Parallel, SuccessOnAll or SuccessOnOne)",
    ),
    NodeSpec("Inverter", "decorator", (), _inverter, "swaps success and failure (py_trees Inverter)"),
    NodeSpec(
        "RetryUntilSuccessful",
        "decorator",
        (Port("num_attempts", "int", required=True, description=f"attempts before failing; {_COUNT}", minimum=-1),),
        _retry,
        "re-runs a failed child on the next tick (py_trees Retry)",
    ),
    NodeSpec(
        "Repeat",
        "decorator",
        (Port("num_cycles", "int", required=True, description=f"successes needed; {_COUNT}", minimum=-1),),
        _repeat,
        "re-runs a succeeded child until it succeeded num_cycles times; fails on its failure (py_trees Repeat)",
    ),
    NodeSpec(
        "Timeout",
        "decorator",
        (Port("msec", "int", required=True, description="time budget in simulated time", minimum=1, unit="ms"),),
        _timeout,
        "cancels a child still running after msec and fails (py_trees Timeout on the simulated clock)",
    ),
    NodeSpec("ForceSuccess", "decorator", (), _force_success, "failure becomes success (py_trees FailureIsSuccess)"),
    NodeSpec("ForceFailure", "decorator", (), _force_failure, "success becomes failure (py_trees SuccessIsFailure)"),
    NodeSpec(
        "KeepRunningUntilFailure",
        "decorator",
        (),
        _keep_running,
        "success becomes running (py_trees SuccessIsRunning)",
    ),
    NodeSpec("AlwaysSuccess", "action", (), _always_success, "succeeds at once (py_trees behaviours.Success)"),
    NodeSpec("AlwaysFailure", "action", (), _always_failure, "fails at once (py_trees behaviours.Failure)"),
)

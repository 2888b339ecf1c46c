"""Experiment bookkeeping: phases, trials (start/end events for the metrics) and asking for the robot to be placed."""

from __future__ import annotations

from typing import Any

import py_trees
from py_trees.behaviour import Behaviour
from py_trees.common import Access, Status

from nao_bt.bt import blackboard as bbk
from nao_bt.bt.context import TreeContext
from nao_bt.bt.leaves.base import NaoLeaf
from nao_bt.bt.ports import PHASE_OUT, REQUEST_INOUT
from nao_bt.bt.registry import NodeSpec, Port, register
from nao_bt.types import STOP


@register(
    "Phase",
    ports=(Port("label", "str", required=True, description="name of the protocol phase now starting"), PHASE_OUT),
)
class Phase(NaoLeaf):
    """Marks the start of a protocol phase: writes /nao/phase and a "phase" event, then succeeds."""

    def update(self) -> Status:
        """Record the phase; SUCCESS."""
        self.bb.set(bbk.PHASE, self.port("label"))
        self.event("phase", name=self.port("label"))
        return Status.SUCCESS


@register(
    "RequestPlacement",
    ports=(
        Port(
            "start",
            "str",
            "random",
            description="where the robot should be put: a start name of the world, or random",
        ),
        Port("label", "str", "", description="trial label passed to the run loop"),
        REQUEST_INOUT,
    ),
)
class RequestPlacement(NaoLeaf):
    """Asks for the robot to be placed at a start pose, standing still until the request is answered.

    The run loop teleports the simulated robot; with a real Nao an operator would carry it.
    Writes /nao/request = {"kind": "place_robot", "start", "label", "id"}; the run loop sets it to
    None when done, and this leaf then succeeds.

    Attributes:
        request_id: id of the pending request.
    """

    _next_id = 0

    def initialise(self) -> None:
        """Post the request."""
        RequestPlacement._next_id += 1
        self.request_id = RequestPlacement._next_id
        req = {"kind": "place_robot", "start": self.port("start"), "label": self.port("label"), "id": self.request_id}
        self.bb.set(bbk.REQUEST, req)
        self.event("place_request", start=req["start"], label=req["label"])

    def update(self) -> Status:
        """RUNNING (standing still) while the request is pending, then SUCCESS."""
        req = self.get(bbk.REQUEST)
        if req is not None and req.get("id") == self.request_id:
            self.act(STOP)
            return Status.RUNNING
        return Status.SUCCESS


class Trial(py_trees.decorators.Decorator):
    """Decorator recording one navigation trial: "trial_start" and "trial_end" events for the metrics.

    The end event carries the child's status ("SUCCESS"/"FAILURE", or "INVALID" when it was
    cancelled from above) and the duration in simulated time; it passes the child's status on.

    Attributes:
        label: trial name (e.g. "go_to_person").
        context: the tree's context (for the clock).
        start: simulated time the trial began, [s].
    """

    def __init__(self, name: str, child: Behaviour, label: str, context: TreeContext) -> None:
        super().__init__(name=name, child=child)
        self.label = label
        self.context = context
        self.start = 0.0
        self.bb = self.attach_blackboard_client(name=name, namespace=bbk.NAMESPACE)
        for k in (bbk.EVENTS, bbk.TARGET):
            self.bb.register_key(key=k, access=Access.WRITE)
        self.count = 0
        self.open = False

    def _event(self, kind: str, **data: Any) -> None:
        if not self.bb.exists(bbk.EVENTS) or self.bb.get(bbk.EVENTS) is None:
            self.bb.set(bbk.EVENTS, [])
        self.bb.get(bbk.EVENTS).append({"t": self.context.now(), "leaf": self.name, "event": kind, **data})

    def initialise(self) -> None:
        """Start a trial."""
        self.count += 1
        self.open = True
        self.start = self.context.now()
        self._event("trial_start", label=self.label, trial=self.count)

    def update(self) -> Status:
        """Pass the child's status on."""
        return self.decorated.status

    def terminate(self, new_status: Status) -> None:
        """Record the end of the trial (also when cancelled), once per trial."""
        if not self.open:
            return
        self.open = False
        target = self.bb.get(bbk.TARGET) if self.bb.exists(bbk.TARGET) else None
        self._event(
            "trial_end",
            label=self.label,
            trial=self.count,
            status=new_status.name,
            duration=self.context.now() - self.start,
            target=None if target is None else {
                "kind": target.kind,
                "label": target.label,
                "node": target.node,
                "x": float(target.position[0]),
                "y": float(target.position[1]),
            },
        )


def _trial(name: str, child: Behaviour, ports: dict[str, Any], ctx: TreeContext) -> Behaviour:
    label = ports["label"] or name
    return Trial(name=name if name != "Trial" else f"Trial {label}", child=child, label=label, context=ctx)


#: The Trial decorator's node type.
TRIAL_NODE = NodeSpec(
    "Trial",
    "decorator",
    (Port("label", "str", "", description="trial name in the events (default: the node name)"),),
    _trial,
    "records trial_start / trial_end events (status, duration) around its child",
)

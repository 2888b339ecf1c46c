"""Simulated grasping: PickUp and PutDown ask the body to attach or release an object and wait for the hand."""

from __future__ import annotations

from py_trees.common import Status

from nao_bt.bt import blackboard as bbk
from nao_bt.bt.leaves.base import NaoLeaf
from nao_bt.bt.ports import OBSERVATION_IN
from nao_bt.bt.registry import Port, register
from nao_bt.types import Command

_TIMEOUT = Port("seconds", "float", 5.0, description="give up (FAILURE) after this long", minimum=0.0, unit="s")


def _name(obj: object) -> str:
    """An object's name: a Query's label, or the text itself."""
    return str(getattr(obj, "label", obj))


def _holding(leaf: NaoLeaf) -> str | None:
    obs = leaf.get(bbk.OBSERVATION)
    return None if obs is None else obs.holding


@register(
    "PickUp",
    ports=(
        Port(
            "object",
            "str",
            required=True,
            description="name of the object to pick up, or {query} (a Query: its label)",
        ),
        _TIMEOUT,
        OBSERVATION_IN,
    ),
)
class PickUp(NaoLeaf):
    """Commands a grasp of the named object; succeeds once the observation says the hand holds it.

    Attributes:
        start: simulated time the grasp began, [s].
    """

    def initialise(self) -> None:
        """Start the attempt."""
        self.start = self.now()
        self.event("grasp_start", object=_name(self.port("object")))

    def update(self) -> Status:
        """SUCCESS when holding the object, FAILURE after ``seconds``, else RUNNING (grasp command)."""
        name = _name(self.port("object"))
        held = _holding(self)
        if held == name:
            self.event("grasped", object=name)
            return Status.SUCCESS
        if self.now() - self.start >= self.port("seconds"):
            self.event("grasp_failed", object=name, holding=held)
            self.feedback_message = f"not holding {name!r} after {self.port('seconds'):.1f} s"
            return Status.FAILURE
        self.act(Command(grasp=name))
        return Status.RUNNING


@register("PutDown", ports=(_TIMEOUT, OBSERVATION_IN))
class PutDown(NaoLeaf):
    """Commands a release; succeeds once the hand holds nothing (at once if it held nothing).

    Attributes:
        start: simulated time the release began, [s].
    """

    def initialise(self) -> None:
        """Start the attempt."""
        self.start = self.now()

    def update(self) -> Status:
        """SUCCESS when the hand is empty, FAILURE after ``seconds``, else RUNNING (release command)."""
        held = _holding(self)
        if held is None:
            self.event("released")
            return Status.SUCCESS
        if self.now() - self.start >= self.port("seconds"):
            self.event("release_failed", holding=held)
            return Status.FAILURE
        self.act(Command(release=True))
        return Status.RUNNING

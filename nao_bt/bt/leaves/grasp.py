"""Grasping as an actuator abstraction: PickUp and PutDown ask the body to attach or release an object."""

from __future__ import annotations

import math

from py_trees.common import Status

from nao_bt.bt import blackboard as bbk
from nao_bt.bt.blackboard import ObjectMemory
from nao_bt.bt.leaves.base import NaoLeaf
from nao_bt.bt.ports import OBJECT_MEMORY_IN, OBSERVATION_IN
from nao_bt.bt.registry import Port, register
from nao_bt.model.fetch import in_reach_cone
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
        Port("seen_within_s", "float", 8.0, description="ask for the grasp only if the head camera confirmed the "
             "object this recently (else FAILURE at once); ApproachSeenObject closes in for 4 s after a sighting "
             "at most 3 s old, and at the hand the object fills the image and no longer matches", minimum=0.0,
             unit="s"),
        Port("reach_cone_deg", "float", 35.0, description="... and its bearing, carried along with the odometry, "
             "lies this far either side of straight ahead", minimum=0.0, maximum=180.0, unit="deg"),
        OBSERVATION_IN,
        OBJECT_MEMORY_IN,
    ),
)
class PickUp(NaoLeaf):
    """Asks the body to grasp the named object once the robot has seen it in front; succeeds once it holds it.

    The grasp itself is an actuator abstraction: the body (in simulation World._try_grasp)
    attaches the object to the hand when its centre is within reach of the torso, whatever the
    arm would have to do. What the robot must perceive before it may ask is checked here, on
    the first tick: /nao/object_memory holds a confirmed head-image sighting of this object
    (ObjectEye: two agreeing matches with the query) at most ``seen_within_s`` old, and its
    bearing now (carried along with the odometry's heading) lies within ``reach_cone_deg`` of
    straight ahead. Otherwise FAILURE at once (``grasp_refused``) and no grasp is asked for.

    Attributes:
        start: simulated time the grasp began, [s].
        refused: why the grasp was not asked for ("" when it was).
    """

    def initialise(self) -> None:
        """Check what the robot saw; start the attempt when allowed."""
        self.start = self.now()
        name = _name(self.port("object"))
        self.refused = self._refusal(name)
        if self.refused:
            self.event("grasp_refused", object=name, reason=self.refused)
        else:
            self.event("grasp_start", object=name)

    def _refusal(self, name: str) -> str:
        """Why the robot may not ask for ``name`` now ("" when it may)."""
        mem, obs = self.get(bbk.OBJECT_MEMORY), self.get(bbk.OBSERVATION)
        last = mem.last() if isinstance(mem, ObjectMemory) and _name(mem.query) == name else None
        if last is None or obs is None:
            return "never seen"
        age = self.now() - last.t
        if age > self.port("seen_within_s"):
            return f"last seen {age:.1f} s ago"
        bearing = last.bearing_now(float(obs.odometry.theta))
        if not in_reach_cone(bearing, math.radians(self.port("reach_cone_deg"))):
            return f"bearing {math.degrees(bearing):.0f} deg outside the reach cone"
        return ""

    def update(self) -> Status:
        """FAILURE when refused or after ``seconds``; SUCCESS when holding the object; else RUNNING (grasp command)."""
        name = _name(self.port("object"))
        if self.refused:
            self.feedback_message = f"not asking for {name!r}: {self.refused}"
            return Status.FAILURE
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

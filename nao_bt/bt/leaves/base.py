"""Base class of the project's leaves: typed ports, /nao blackboard access, acting and events."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import py_trees
from py_trees.common import Access

from nao_bt.bt import blackboard as bbk
from nao_bt.bt.context import TreeContext
from nao_bt.bt.registry import BlackboardRef, NodeSpec, coerce_port
from nao_bt.errors import TreeError
from nao_bt.types import Command


class NaoLeaf(py_trees.behaviour.Behaviour):
    """A py_trees behaviour with ports from the XML and a blackboard client on /nao.

    Subclasses are registered with ``@register(...)`` (which sets SPEC) and read their
    ports with ``self.port(name)``: a "{key}" port is read from the blackboard on each call.

    Attributes:
        ports: port values from the XML (defaults filled in), some BlackboardRef.
        context: the TreeContext the tree was loaded with.
        bb: the blackboard client (namespace /nao; read observation, estimate, features,
            map, target; write command, active_leaf, events, plus the subclass's WRITES).
    """

    SPEC: NodeSpec
    READS: tuple[str, ...] = (bbk.OBSERVATION, bbk.ESTIMATE, bbk.FEATURES, bbk.MAP, bbk.TARGET)
    WRITES: tuple[str, ...] = ()

    def __init__(self, name: str, ports: Mapping[str, Any], context: TreeContext) -> None:
        super().__init__(name=name)
        self.ports = dict(ports)
        self.context = context
        self.bb = self.attach_blackboard_client(name=name, namespace=bbk.NAMESPACE)
        writes = set(self.WRITES) | {bbk.COMMAND, bbk.ACTIVE_LEAF, bbk.EVENTS}
        for k in writes:
            self.bb.register_key(key=k, access=Access.WRITE)
        reads = set(self.READS) | {v.key for v in self.ports.values() if isinstance(v, BlackboardRef)}
        for k in reads - writes:
            self.bb.register_key(key=k, access=Access.READ)

    # ---- ports and blackboard ------------------------------------------------------------------

    def port(self, name: str) -> Any:
        """The value of a port, read from the blackboard now if it is a "{key}" reference.

        Raises:
            TreeError: if a referenced key is missing or holds a value of the wrong type.
        """
        value = self.ports[name]
        if not isinstance(value, BlackboardRef):
            return value
        if not self.bb.exists(value.key):
            raise TreeError(f"leaf {self.name!r}: port {name!r} reads {value} but the blackboard has no {value.key!r}")
        raw = self.bb.get(value.key)
        spec = self.SPEC.port(name)
        if spec is None or spec.type in ("str", "path") and not isinstance(raw, str):
            return raw  # structured values (FeatureSet, arrays) pass through unchanged
        try:
            return coerce_port(spec, raw)
        except ValueError as exc:
            raise TreeError(f"leaf {self.name!r}: port {name!r} read {value} from the blackboard: {exc}") from None

    def get(self, key: str, default: Any = None) -> Any:
        """A blackboard value under /nao, or ``default`` if the key is missing or None."""
        if not self.bb.exists(key):
            return default
        value = self.bb.get(key)
        return default if value is None else value

    def now(self) -> float:
        """Current simulated time, [s]."""
        return self.context.now()

    def act(self, command: Command) -> None:
        """Leave a command for the walk engine and mark this leaf as the one acting."""
        self.bb.set(bbk.COMMAND, command)
        self.bb.set(bbk.ACTIVE_LEAF, self.name)

    def event(self, event: str, /, **data: Any) -> None:
        """Append an event for the metrics: {"t", "leaf", "event", **data}."""
        if not self.bb.exists(bbk.EVENTS) or self.bb.get(bbk.EVENTS) is None:
            self.bb.set(bbk.EVENTS, [])
        self.bb.get(bbk.EVENTS).append({"t": self.now(), "leaf": self.name, "event": event, **data})

    def __repr__(self) -> str:
        ports = ", ".join(f"{k}={v}" for k, v in self.ports.items())
        return f"{type(self).__name__}({self.name!r}, {ports}, status={self.status.value})"

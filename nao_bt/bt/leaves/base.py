"""Base class of the project's leaves: typed ports, /nao blackboard access, acting and events."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import py_trees
from py_trees.common import Access

from nao_bt.bt import blackboard as bbk
from nao_bt.bt.context import TreeContext
from nao_bt.bt.ports import LEAF_PORTS
from nao_bt.bt.registry import BlackboardRef, NodeSpec, Port, PortValueError, coerce_port
from nao_bt.errors import TreeError
from nao_bt.types import Command


def blackboard_keys(spec: NodeSpec, ports: Mapping[str, Any]) -> dict[str, tuple[str, bool]]:
    """The /nao keys a leaf registers, from its ports: client key -> (storage key, write access).

    A port bound to a key (default "{key}") registers that key, the name the leaf's code uses,
    stored where the tree's value points (a remapping when the tree gives another "{key}");
    output and inout ports get write access. Any other port given a "{key}" registers that key
    for reading (``NaoLeaf.port`` reads it).

    Args:
        spec: the leaf's node type.
        ports: the port values (defaults filled in), some BlackboardRef.

    Returns:
        For each client key (under /nao), the key it is stored at and whether it is written.

    Raises:
        TreeError: if the tree makes one key name two places on the blackboard.
    """
    keys: dict[str, tuple[str, bool]] = {}
    for port in spec.ports:
        value = ports.get(port.name, port.default)
        if not isinstance(value, BlackboardRef):
            continue
        key = port.binding or value.key
        write = port.direction != "input"
        if key in keys and keys[key][0] != value.key:
            raise TreeError(
                f"port {port.name!r}: the leaf's key {key!r} would be stored both at {{{keys[key][0]}}} "
                f"and at {{{value.key}}}"
            )
        keys[key] = (value.key, write or keys.get(key, ("", False))[1])
    return keys


class NaoLeaf(py_trees.behaviour.Behaviour):
    """A py_trees behaviour with ports from the XML and a blackboard client on /nao.

    Subclasses are node types through ``@register(...)`` (which sets SPEC) and read their
    ports with ``self.port(name)``: a "{key}" port is read from the blackboard on each call.
    The blackboard keys a leaf uses by name (``self.get(bbk.ESTIMATE)``, ``self.bb.set(bbk.PLAN, ...)``)
    are ports too, bound to "{key}" by default (nao_bt.bt.ports): the client registers exactly
    those, with the port's direction, remapped where the tree gives another "{key}".

    Attributes:
        ports: port values from the XML (defaults filled in), some BlackboardRef.
        context: the TreeContext the tree was loaded with.
        bb: the blackboard client (namespace /nao; the keys of the leaf's ports, see blackboard_keys).
    """

    SPEC: NodeSpec
    #: Ports the base class's methods use (act, event), added to every leaf's registered ports.
    BASE_PORTS: tuple[Port, ...] = LEAF_PORTS

    def __init__(self, name: str, ports: Mapping[str, Any], context: TreeContext) -> None:
        super().__init__(name=name)
        self.ports = dict(ports)
        self.context = context
        self.bb = self.attach_blackboard_client(name=name, namespace=bbk.NAMESPACE)
        for key, (stored, write) in blackboard_keys(self.SPEC, self.ports).items():
            self.bb.register_key(
                key=key, access=Access.WRITE if write else Access.READ,
                remap_to=None if stored == key else bbk.key(stored),
            )

    # ---- ports and blackboard ------------------------------------------------------------------

    def port(self, name: str) -> Any:
        """The value of a port, read from the blackboard now if it is a "{key}" reference.

        Raises:
            TreeError: if a referenced key is missing or holds a value of the wrong type.
        """
        value = self.ports[name]
        if not isinstance(value, BlackboardRef):
            return value
        spec = self.SPEC.port(name)
        key = (spec.binding if spec is not None else None) or value.key  # a bound key is remapped to value.key
        if not self.bb.exists(key):
            raise TreeError(f"leaf {self.name!r}: port {name!r} reads {value} but the blackboard has no {value.key!r}")
        raw = self.bb.get(key)
        if spec is None or spec.type == "object" or spec.type in ("str", "path") and not isinstance(raw, str):
            return raw  # structured values (FeatureSet, arrays) pass through unchanged
        try:
            return coerce_port(spec, raw)
        except PortValueError as exc:
            raise TreeError(f"leaf {self.name!r}: port {name!r} read {value} from the blackboard: {exc}") from None

    def get(self, key: str, default: Any = None) -> Any:
        """A blackboard value under /nao, or ``default`` if the key is missing or None.

        Raises:
            AttributeError: if no port of the leaf is bound to ``key`` (a bug: declare the port).
        """
        if not self.bb.is_registered(key):
            raise AttributeError(
                f"leaf {type(self).__name__} reads {bbk.key(key)} but has no port bound to {{{key}}} "
                "(add one of nao_bt.bt.ports to its @register ports)"
            )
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

"""Node types, their ports, and the NodeRegistry a tree load is handed: the vocabulary the XML loader checks against."""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from typing import Any

#: Port value types understood by :func:`convert_port`; "object" is a structured value (an
#: Observation, a SensorimotorMap, ...) that only a "{key}" reference can give.
PORT_TYPES: tuple[str, ...] = ("float", "int", "bool", "str", "enum", "path", "object")
#: Port directions, as BehaviorTree.CPP's InputPort, OutputPort and BidirectionalPort.
PORT_DIRECTIONS: tuple[str, ...] = ("input", "output", "inout")
#: Node kinds, as BehaviorTree.CPP names them.
NODE_KINDS: tuple[str, ...] = ("action", "condition", "control", "decorator")
#: Kinds a leaf (a class decorated with :func:`register`) may have.
LEAF_KINDS: tuple[str, ...] = ("action", "condition")
#: BehaviorTree.CPP / Groot2 type names of the literal port types.
GROOT_TYPES: dict[str, str] = {
    "float": "double",
    "int": "int",
    "bool": "bool",
    "str": "std::string",
    "enum": "std::string",
    "path": "std::string",
}

_REF = re.compile(r"^\{(@?[A-Za-z_][A-Za-z0-9_/]*)\}$")
_TRUE = ("true", "1", "yes", "on")
_FALSE = ("false", "0", "no", "off")


class PortValueError(ValueError):
    """A port value (XML text or a blackboard value) that is not of the port's type or in its range."""


@dataclass(frozen=True)
class BlackboardRef:
    """A port value read from the blackboard at tick time ("{key}" in XML).

    Attributes:
        key: blackboard key under the /nao namespace (a leading "@" of BTCPP's root
            blackboard is dropped: there is one blackboard).
    """

    key: str

    def __str__(self) -> str:
        return "{" + self.key + "}"


@dataclass(frozen=True)
class Port:
    """One port of a node type: an XML attribute, and for a "{key}" default the leaf's blackboard binding.

    A port whose default is a BlackboardRef binds the blackboard key the leaf's code names
    (``self.get(bbk.ESTIMATE)``): the leaf registers that key with the port's direction, and a
    tree that gives the attribute another "{key}" remaps it there.

    Attributes:
        name: attribute name in the XML.
        type: one of PORT_TYPES.
        default: value used when the attribute is absent (already of the port's type), or a
            BlackboardRef (the binding).
        required: True if the attribute must be given.
        description: one line for the README, ``--list`` and Groot2's palette.
        choices: allowed values of an "enum" port.
        minimum: smallest allowed number (inclusive), or None.
        maximum: largest allowed number (inclusive), or None.
        unit: unit of a number, for the docs ("s", "px", "ms", "1").
        direction: one of PORT_DIRECTIONS; "output" and "inout" ports take only "{key}" values.
        type_name: the value's type for Groot2's palette (e.g. "TrackEstimate"); required for
            "object" ports, derived from ``type`` (GROOT_TYPES) otherwise.
    """

    name: str
    type: str
    default: Any = None
    required: bool = False
    description: str = ""
    choices: tuple[str, ...] = ()
    minimum: float | None = None
    maximum: float | None = None
    unit: str = ""
    direction: str = "input"
    type_name: str = ""

    def __post_init__(self) -> None:
        if self.type not in PORT_TYPES:
            raise ValueError(f"port {self.name!r}: type {self.type!r} is not one of {PORT_TYPES}")
        if self.type == "enum" and not self.choices:
            raise ValueError(f"port {self.name!r}: an enum port needs choices")
        if self.direction not in PORT_DIRECTIONS:
            raise ValueError(f"port {self.name!r}: direction {self.direction!r} is not one of {PORT_DIRECTIONS}")
        if self.type == "object" and not self.type_name:
            raise ValueError(f"port {self.name!r}: an object port needs a type_name")
        if self.direction != "input" and not (self.required or isinstance(self.default, BlackboardRef)):
            raise ValueError(f"port {self.name!r}: an {self.direction} port needs a blackboard default or required")

    @property
    def binding(self) -> str | None:
        """The blackboard key the leaf's code uses through this port (its default's key), or None."""
        return self.default.key if isinstance(self.default, BlackboardRef) else None

    @property
    def groot_type(self) -> str:
        """The type name Groot2's palette shows for this port."""
        return self.type_name or GROOT_TYPES[self.type]


@dataclass(frozen=True)
class NodeSpec:
    """A node type: its XML tag, kind, ports and how to build it.

    Attributes:
        name: the XML tag (or the ID of ``<Action ID=...>``).
        kind: one of NODE_KINDS.
        ports: the node's ports.
        factory: builds the py_trees behaviour; leaves are called as
            ``factory(name=..., ports=dict, context=TreeContext)``, composites and decorators
            by the loader with their children.
        description: one line for the README and ``--list``.
    """

    name: str
    kind: str
    ports: tuple[Port, ...]
    factory: Callable[..., Any]
    description: str = ""

    def __post_init__(self) -> None:
        if self.kind not in NODE_KINDS:
            raise ValueError(f"node {self.name!r}: kind {self.kind!r} is not one of {NODE_KINDS}")
        names = [p.name for p in self.ports]
        if "name" in names or "ID" in names:
            raise ValueError(f"node {self.name!r}: 'name' and 'ID' are BehaviorTree.CPP's own attributes, not ports")
        if len(set(names)) != len(names):
            raise ValueError(f"node {self.name!r}: duplicate port names {names}")

    def port(self, name: str) -> Port | None:
        """The port called ``name``, or None."""
        for p in self.ports:
            if p.name == name:
                return p
        return None


def register(
    name: str, ports: tuple[Port, ...] = (), kind: str = "action", description: str | None = None
) -> Callable[[type], type]:
    """Class decorator making a leaf behaviour a node type: it sets the class's ``SPEC``, nothing else.

    The leaf is built by a tree only when its class is in the node list handed to the loader
    (nao_bt.bt.nodes.NODES by default). The spec's ports are ``ports`` followed by the class's
    ``BASE_PORTS`` (the ports its base class's methods use, e.g. command and events).

    Args:
        name: the XML tag.
        ports: the leaf's own ports.
        kind: "action" or "condition".
        description: one line; defaults to the first line of the class docstring.

    Returns:
        The decorator (it returns the class unchanged, with ``SPEC`` set).
    """
    if kind not in LEAF_KINDS:
        raise ValueError(f"leaf {name!r}: kind must be 'action' or 'condition', not {kind!r}")

    def deco(cls: type) -> type:
        text = description
        if text is None:
            lines = (cls.__doc__ or "").strip().splitlines()
            text = lines[0] if lines else ""
        own = tuple(ports) + tuple(getattr(cls, "BASE_PORTS", ()))
        spec = NodeSpec(name=name, kind=kind, ports=own, factory=cls, description=text)
        cls.SPEC = spec  # type: ignore[attr-defined]
        return cls

    return deco


def node_spec(node: NodeSpec | type) -> NodeSpec:
    """The NodeSpec of an entry of a node list: a NodeSpec, or a class decorated with :func:`register`.

    Raises:
        TypeError: for anything else (also a subclass that inherits its parent's SPEC).
    """
    if isinstance(node, NodeSpec):
        return node
    spec = vars(node).get("SPEC") if isinstance(node, type) else None
    if not isinstance(spec, NodeSpec):
        raise TypeError(f"{node!r} is neither a NodeSpec nor a class decorated with @register")
    return spec


class NodeRegistry:
    """The node types one tree load may build, by XML name, made from an explicit node list.

    Attributes:
        by_name: the node types by name, in the order given.
    """

    def __init__(self, nodes: Iterable[NodeSpec | type]) -> None:
        """Register every entry of ``nodes``.

        Args:
            nodes: NodeSpecs and classes decorated with :func:`register`.

        Raises:
            ValueError: if two entries have the same name.
            TypeError: if an entry is neither.
        """
        self.by_name: dict[str, NodeSpec] = {}
        for node in nodes:
            spec = node_spec(node)
            first = self.by_name.get(spec.name)
            if first is not None:
                raise ValueError(
                    f"node type {spec.name!r} registered twice ({first.factory!r} and {spec.factory!r})"
                )
            self.by_name[spec.name] = spec

    def get(self, name: str) -> NodeSpec | None:
        """The node type registered under ``name``, or None."""
        return self.by_name.get(name)

    def specs(self) -> list[NodeSpec]:
        """Every node type, controls and decorators first, then leaves, each by name."""
        order = {k: i for i, k in enumerate(("control", "decorator", "action", "condition"))}
        return sorted(self.by_name.values(), key=lambda s: (order[s.kind], s.name))

    def names(self) -> list[str]:
        """The names of every node type, in the order of :meth:`specs`."""
        return [s.name for s in self.specs()]

    def __contains__(self, name: object) -> bool:
        return name in self.by_name

    def __iter__(self) -> Iterator[NodeSpec]:
        return iter(self.specs())

    def __len__(self) -> int:
        return len(self.by_name)

    def __repr__(self) -> str:
        return f"NodeRegistry({len(self.by_name)} node types)"


def convert_port(port: Port, text: str) -> Any:
    """Convert an XML attribute to the port's type, or a BlackboardRef for "{key}".

    Args:
        port: the port.
        text: the attribute's text.

    Returns:
        The converted value (float, int, bool, str, or BlackboardRef).

    Raises:
        PortValueError: with a message saying what was expected.
    """
    m = _REF.match(text.strip())
    if m:
        return BlackboardRef(m.group(1).lstrip("@"))
    if text.strip().startswith("{"):
        raise PortValueError(f"{text!r} is not a blackboard reference of the form {{key}}")
    if port.type == "object" or port.direction != "input":
        example = port.default if isinstance(port.default, BlackboardRef) else "{key}"
        raise PortValueError(f"expected a blackboard reference like {example}, got {text!r}")
    return coerce_port(port, text)


def coerce_port(port: Port, value: Any) -> Any:
    """Convert a value (XML text or a blackboard value) to the port's type and check its range.

    Args:
        port: the port.
        value: text from the XML, or a value read from the blackboard.

    Returns:
        The value as the port's type.

    Raises:
        PortValueError: with a message saying what was expected.
    """
    t = port.type
    if t == "object":
        return value
    if t in ("str", "path"):
        if not isinstance(value, str):
            raise PortValueError(f"expected text, got {value!r}")
        if t == "path" and not value.strip():
            raise PortValueError("expected a file path, got an empty string")
        return value
    if t == "enum":
        v = str(value).strip()
        if v not in port.choices:
            raise PortValueError(f"expected one of {', '.join(port.choices)}, got {value!r}")
        return v
    if t == "bool":
        if isinstance(value, bool):
            return value
        v = str(value).strip().lower()
        if v in _TRUE:
            return True
        if v in _FALSE:
            return False
        raise PortValueError(f"expected true or false, got {value!r}")
    if t == "int":
        if isinstance(value, bool):
            raise PortValueError(f"expected an integer, got {value!r}")
        try:
            number: float = int(str(value).strip()) if isinstance(value, str) else int(value)
        except (TypeError, ValueError):
            raise PortValueError(f"expected an integer, got {value!r}") from None
        if not isinstance(value, str) and number != value:
            raise PortValueError(f"expected an integer, got {value!r}")
    else:  # float
        if isinstance(value, bool):
            raise PortValueError(f"expected a number, got {value!r}")
        try:
            number = float(str(value).strip()) if isinstance(value, str) else float(value)
        except (TypeError, ValueError):
            raise PortValueError(f"expected a number, got {value!r}") from None
        if not math.isfinite(number):
            raise PortValueError(f"expected a finite number, got {value!r}")
    if port.minimum is not None and number < port.minimum:
        raise PortValueError(f"expected a value >= {port.minimum:g}, got {value!r}")
    if port.maximum is not None and number > port.maximum:
        raise PortValueError(f"expected a value <= {port.maximum:g}, got {value!r}")
    return number


def describe(spec: NodeSpec) -> str:
    """Several lines describing a node type and its ports (for ``--list``)."""
    lines = [f"{spec.name} ({spec.kind}): {spec.description}"]
    for p in spec.ports:
        if p.required:
            need = "required"
        elif isinstance(p.default, BlackboardRef):
            need = f"default {p.default}"
        else:
            need = f"default {p.default!r}"
        typ = p.type_name if p.type == "object" else p.type
        typ += (f" [{'|'.join(p.choices)}]" if p.choices else "") + (f" [{p.unit}]" if p.unit else "")
        way = "" if p.direction == "input" else f" ({p.direction})"
        lines.append(f"    {p.name}{way}: {typ}, {need}. {p.description}")
    return "\n".join(lines)

"""Node types a tree file may use, with their ports: the vocabulary the XML loader checks against."""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

#: Port value types understood by :func:`convert_port`.
PORT_TYPES: tuple[str, ...] = ("float", "int", "bool", "str", "enum", "path")
#: Node kinds, as BehaviorTree.CPP names them.
NODE_KINDS: tuple[str, ...] = ("action", "condition", "control", "decorator")

_REF = re.compile(r"^\{(@?[A-Za-z_][A-Za-z0-9_/]*)\}$")
_TRUE = ("true", "1", "yes", "on")
_FALSE = ("false", "0", "no", "off")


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
    """One input port of a node type.

    Attributes:
        name: attribute name in the XML.
        type: one of PORT_TYPES.
        default: value used when the attribute is absent (already of the port's type).
        required: True if the attribute must be given.
        description: one line for the README and ``--list``.
        choices: allowed values of an "enum" port.
        minimum: smallest allowed number (inclusive), or None.
        maximum: largest allowed number (inclusive), or None.
        unit: unit of a number, for the docs ("s", "px", "ms", "1").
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

    def __post_init__(self) -> None:
        if self.type not in PORT_TYPES:
            raise ValueError(f"port {self.name!r}: type {self.type!r} is not one of {PORT_TYPES}")
        if self.type == "enum" and not self.choices:
            raise ValueError(f"port {self.name!r}: an enum port needs choices")


@dataclass(frozen=True)
class NodeSpec:
    """A node type: its XML tag, kind, ports and how to build it.

    Attributes:
        name: the XML tag (or the ID of ``<Action ID=...>``).
        kind: one of NODE_KINDS.
        ports: the node's input ports.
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

    def port(self, name: str) -> Port | None:
        """The port called ``name``, or None."""
        for p in self.ports:
            if p.name == name:
                return p
        return None


_REGISTRY: dict[str, NodeSpec] = {}


def add_spec(spec: NodeSpec) -> NodeSpec:
    """Register a node type (a second registration of the same name replaces the first).

    Args:
        spec: the node type.

    Returns:
        The same spec.
    """
    if spec.kind not in NODE_KINDS:
        raise ValueError(f"node {spec.name!r}: kind {spec.kind!r} is not one of {NODE_KINDS}")
    names = [p.name for p in spec.ports]
    if "name" in names or "ID" in names:
        raise ValueError(f"node {spec.name!r}: 'name' and 'ID' are BehaviorTree.CPP's own attributes, not ports")
    if len(set(names)) != len(names):
        raise ValueError(f"node {spec.name!r}: duplicate port names {names}")
    _REGISTRY[spec.name] = spec
    return spec


def register(
    name: str, ports: tuple[Port, ...] = (), kind: str = "action", description: str | None = None
) -> Callable[[type], type]:
    """Class decorator registering a leaf behaviour under an XML tag.

    Args:
        name: the XML tag.
        ports: the leaf's input ports.
        kind: "action" or "condition".
        description: one line; defaults to the first line of the class docstring.

    Returns:
        The decorator (it returns the class unchanged, with ``SPEC`` set).
    """
    if kind not in ("action", "condition"):
        raise ValueError(f"leaf {name!r}: kind must be 'action' or 'condition', not {kind!r}")

    def deco(cls: type) -> type:
        text = description
        if text is None:
            lines = (cls.__doc__ or "").strip().splitlines()
            text = lines[0] if lines else ""
        spec = add_spec(NodeSpec(name=name, kind=kind, ports=tuple(ports), factory=cls, description=text))
        cls.SPEC = spec  # type: ignore[attr-defined]
        return cls

    return deco


def get(name: str) -> NodeSpec | None:
    """The node type registered under ``name``, or None."""
    ensure_loaded()
    return _REGISTRY.get(name)


def all_specs() -> list[NodeSpec]:
    """Every registered node type, controls and decorators first, then leaves, each by name."""
    ensure_loaded()
    order = {k: i for i, k in enumerate(("control", "decorator", "action", "condition"))}
    return sorted(_REGISTRY.values(), key=lambda s: (order[s.kind], s.name))


def ensure_loaded() -> None:
    """Import the modules that register the built-in composites and the project's leaves."""
    import nao_bt.bt.builtins  # noqa: F401  (registers controls and decorators)
    import nao_bt.bt.leaves  # noqa: F401  (registers the leaves)


def convert_port(port: Port, text: str) -> Any:
    """Convert an XML attribute to the port's type, or a BlackboardRef for "{key}".

    Args:
        port: the port.
        text: the attribute's text.

    Returns:
        The converted value (float, int, bool, str, or BlackboardRef).

    Raises:
        ValueError: with a message saying what was expected.
    """
    m = _REF.match(text.strip())
    if m:
        return BlackboardRef(m.group(1).lstrip("@"))
    if text.strip().startswith("{"):
        raise ValueError(f"{text!r} is not a blackboard reference of the form {{key}}")
    return coerce_port(port, text)


def coerce_port(port: Port, value: Any) -> Any:
    """Convert a value (XML text or a blackboard value) to the port's type and check its range.

    Args:
        port: the port.
        value: text from the XML, or a value read from the blackboard.

    Returns:
        The value as the port's type.

    Raises:
        ValueError: with a message saying what was expected.
    """
    t = port.type
    if t in ("str", "path"):
        if not isinstance(value, str):
            raise ValueError(f"expected text, got {value!r}")
        if t == "path" and not value.strip():
            raise ValueError("expected a file path, got an empty string")
        return value
    if t == "enum":
        v = str(value).strip()
        if v not in port.choices:
            raise ValueError(f"expected one of {', '.join(port.choices)}, got {value!r}")
        return v
    if t == "bool":
        if isinstance(value, bool):
            return value
        v = str(value).strip().lower()
        if v in _TRUE:
            return True
        if v in _FALSE:
            return False
        raise ValueError(f"expected true or false, got {value!r}")
    if t == "int":
        if isinstance(value, bool):
            raise ValueError(f"expected an integer, got {value!r}")
        try:
            number: float = int(str(value).strip()) if isinstance(value, str) else int(value)
        except (TypeError, ValueError):
            raise ValueError(f"expected an integer, got {value!r}") from None
        if not isinstance(value, str) and number != value:
            raise ValueError(f"expected an integer, got {value!r}")
    else:  # float
        if isinstance(value, bool):
            raise ValueError(f"expected a number, got {value!r}")
        try:
            number = float(str(value).strip()) if isinstance(value, str) else float(value)
        except (TypeError, ValueError):
            raise ValueError(f"expected a number, got {value!r}") from None
        if not math.isfinite(number):
            raise ValueError(f"expected a finite number, got {value!r}")
    if port.minimum is not None and number < port.minimum:
        raise ValueError(f"expected a value >= {port.minimum:g}, got {value!r}")
    if port.maximum is not None and number > port.maximum:
        raise ValueError(f"expected a value <= {port.maximum:g}, got {value!r}")
    return number


def describe(spec: NodeSpec) -> str:
    """Several lines describing a node type and its ports (for ``--list``)."""
    lines = [f"{spec.name} ({spec.kind}): {spec.description}"]
    for p in spec.ports:
        if p.required:
            need = "required"
        else:
            need = f"default {p.default!r}"
        typ = p.type + (f" [{'|'.join(p.choices)}]" if p.choices else "") + (f" [{p.unit}]" if p.unit else "")
        lines.append(f"    {p.name}: {typ}, {need}. {p.description}")
    return "\n".join(lines)

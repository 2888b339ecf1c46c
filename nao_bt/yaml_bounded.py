"""YAML's safe loader with bounds: nesting depth, node count, alias expansion and integer length (nao_bt.limits)."""

from __future__ import annotations

from typing import Any

import numpy as np
import yaml
from yaml.composer import ComposerError
from yaml.constructor import ConstructorError

from nao_bt.limits import YAML_ALIASES, YAML_DEPTH, YAML_INT_DIGITS, YAML_NODES

#: Longest float literal accepted, [characters].
_FLOAT_CHARS = 100


class BoundedSafeLoader(yaml.SafeLoader):
    """yaml.SafeLoader that refuses deep nesting, alias bombs, recursive aliases, duplicate keys and huge integers.

    An alias counts as many nodes as the node it names (a "billion laughs" document is refused long
    before it expands); an error in constructing a scalar (``!!float abc``, ``!!bool maybe``) is a
    yaml.constructor.ConstructorError with the node's position, like any other YAML error.

    Attributes:
        depth: current nesting depth while composing, [levels].
        nodes: nodes composed so far, aliases counted by their expanded size, [1].
        aliases: aliases met so far, [1].
    """

    def __init__(self, stream: Any) -> None:
        super().__init__(stream)
        self.depth = 0
        self.nodes = 0
        self.aliases = 0
        self._open: set[str] = set()

    def compose_node(self, parent: Any, index: Any) -> Any:
        event = self.peek_event()
        if isinstance(event, yaml.AliasEvent):
            self.aliases += 1
            if self.aliases > YAML_ALIASES:
                raise ComposerError(None, None, f"more than {YAML_ALIASES} aliases (*name) in one file",
                                    event.start_mark)
            if event.anchor in self._open:
                raise ComposerError(None, None, f"alias *{event.anchor} refers to a node that contains it "
                                                "(recursive alias)", event.start_mark)
            node = super().compose_node(parent, index)
            self.nodes += _size(node, YAML_NODES - self.nodes + 1)
            self._check_nodes(event.start_mark)
            return node
        self.nodes += 1
        self._check_nodes(event.start_mark)
        self.depth += 1
        anchor = getattr(event, "anchor", None)
        collection = isinstance(event, (yaml.SequenceStartEvent, yaml.MappingStartEvent))
        try:
            if self.depth > YAML_DEPTH:
                raise ComposerError(None, None, f"nested deeper than {YAML_DEPTH} levels", event.start_mark)
            if collection and anchor is not None:
                self._open.add(anchor)
            return super().compose_node(parent, index)
        finally:
            self.depth -= 1
            if collection and anchor is not None:
                self._open.discard(anchor)

    def _check_nodes(self, mark: Any) -> None:
        if self.nodes > YAML_NODES:
            raise ComposerError(None, None, f"more than {YAML_NODES} values (aliases counted expanded)", mark)

    def construct_object(self, node: Any, deep: bool = False) -> Any:
        try:
            return super().construct_object(node, deep)
        except yaml.YAMLError:
            raise
        except (ValueError, TypeError, KeyError, OverflowError, AttributeError, IndexError) as exc:
            tag = str(node.tag).rsplit(":", 1)[-1]
            value = node.value if isinstance(node.value, str) else type(node.value).__name__
            shown = repr(value) if len(value) <= 40 else repr(value[:37]) + "..."
            raise ConstructorError(None, None, f"cannot read {shown} as a YAML {tag} ({exc.__class__.__name__})",
                                   node.start_mark) from None

    def construct_mapping(self, node: Any, deep: bool = False) -> Any:
        if isinstance(node, yaml.MappingNode):
            seen: set[tuple[str, str]] = set()
            for key, _ in node.value:
                if isinstance(key, yaml.ScalarNode) and key.tag != "tag:yaml.org,2002:merge":
                    ident = (key.tag, key.value)
                    if ident in seen:
                        raise ConstructorError(None, None, f"key {key.value!r} appears twice in one mapping "
                                                           "(the second would silently win)", key.start_mark)
                    seen.add(ident)
        return super().construct_mapping(node, deep)

    def construct_yaml_int(self, node: Any) -> int:
        text = str(node.value)
        if len(text.replace("_", "").lstrip("+-")) > YAML_INT_DIGITS + 2:  # '0x' / '0b' prefixes
            raise ConstructorError(None, None, f"integer of {len(text)} characters, at most {YAML_INT_DIGITS} "
                                               "digits accepted", node.start_mark)
        return super().construct_yaml_int(node)

    def construct_yaml_float(self, node: Any) -> float:
        text = str(node.value)
        if len(text) > _FLOAT_CHARS:
            raise ConstructorError(None, None, f"number of {len(text)} characters, at most {_FLOAT_CHARS} "
                                               "accepted", node.start_mark)
        return super().construct_yaml_float(node)


BoundedSafeLoader.add_constructor("tag:yaml.org,2002:int", BoundedSafeLoader.construct_yaml_int)
BoundedSafeLoader.add_constructor("tag:yaml.org,2002:float", BoundedSafeLoader.construct_yaml_float)


def _size(node: Any, budget: int) -> int:
    """Number of nodes under ``node`` (itself included), counting shared nodes each time; stops past budget."""
    count, todo = 0, [node]
    while todo and count <= budget:
        n = todo.pop()
        count += 1
        if isinstance(n, yaml.SequenceNode):
            todo.extend(n.value)
        elif isinstance(n, yaml.MappingNode):
            for k, v in n.value:
                todo.append(k)
                todo.append(v)
    return count


def _check_flow_depth(text: str) -> None:
    """Refuse text whose brackets ([ and {) nest deeper than YAML_DEPTH, before scanning it.

    PyYAML's scanner costs time quadratic in the flow nesting depth, so a 20 kB file of brackets would
    take a minute before the composer's own depth check is reached. Brackets inside quoted strings and
    comments are counted too (a world file has no reason to hold 32 unclosed ones).
    """
    raw = np.frombuffer(text.encode("utf-8", "surrogatepass"), np.uint8)
    step = np.isin(raw, _OPEN).astype(np.int32) - np.isin(raw, _CLOSE).astype(np.int32)
    if not step.any():
        return
    depth = np.cumsum(step)
    over = np.flatnonzero(depth > YAML_DEPTH)
    if over.size:
        breaks = np.flatnonzero(raw[:over[0]] == ord("\n"))
        column = int(over[0]) - (int(breaks[-1]) + 1 if breaks.size else 0)
        mark = yaml.Mark("<yaml>", int(over[0]), int(breaks.size), column, None, None)
        raise ComposerError(None, None, f"brackets nested deeper than {YAML_DEPTH} levels", mark)


_OPEN = np.frombuffer(b"[{", np.uint8)
_CLOSE = np.frombuffer(b"]}", np.uint8)


def bounded_safe_load(text: str) -> Any:
    """Parse one YAML document with BoundedSafeLoader.

    Raises:
        yaml.YAMLError: a syntax error or a bound exceeded, with the position where available.
    """
    _check_flow_depth(text)
    loader = BoundedSafeLoader(text)
    try:
        return loader.get_single_data()
    finally:
        loader.dispose()


def yaml_error_where(exc: yaml.YAMLError) -> tuple[str, str, bool]:
    """Where and what a YAML error is, for a ConfigError.

    Returns:
        ("line L, column C" or "unknown line", the problem's text, whether it is a syntax error).
    """
    mark = getattr(exc, "problem_mark", None)
    line = f"line {mark.line + 1}, column {mark.column + 1}" if mark is not None else "unknown line"
    problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
    syntax = isinstance(exc, (yaml.scanner.ScannerError, yaml.parser.ParserError, yaml.reader.ReaderError))
    return line, problem, syntax

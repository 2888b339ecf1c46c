"""Load BehaviorTree.CPP v4 XML into a py_trees tree, checking every node, port and SubTree first."""

from __future__ import annotations

import dataclasses
import difflib
import os
import re
import stat
import xml.parsers.expat
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import py_trees
from py_trees.behaviour import Behaviour

from nao_bt.bt.context import TreeContext
from nao_bt.bt.nodes import NODES
from nao_bt.bt.registry import BlackboardRef, NodeRegistry, NodeSpec, PortValueError, convert_port
from nao_bt.errors import NaoBtError, TreeError
from nao_bt.limits import (INCLUDE_DEPTH, SUBTREE_DEPTH, TREE_ATTR_CHARS, TREE_DEPTH, TREE_ELEMENTS,
                           TREE_EXPANDED_DEPTH, TREE_FILE_BYTES, TREE_INCLUDES, TREE_NODES)

#: Tags of BTCPP's explicit form, ``<Action ID="X"/>``, and the kind each requires.
EXPLICIT_TAGS: dict[str, str] = {
    "Action": "action",
    "Condition": "condition",
    "Control": "control",
    "Decorator": "decorator",
}
#: Root-level elements that Groot2 writes and the loader skips.
IGNORED_ROOT_TAGS: tuple[str, ...] = ("TreeNodesModel",)
#: Largest tree file accepted, [bytes] (nao_bt.limits).
MAX_FILE_BYTES: int = TREE_FILE_BYTES
#: Deepest nesting of SubTrees accepted (a guard beside the cycle check).
MAX_SUBTREE_DEPTH: int = SUBTREE_DEPTH
#: Deepest nesting of <include> files accepted.
MAX_INCLUDE_DEPTH: int = INCLUDE_DEPTH
#: Encodings an XML declaration may name (expat decodes these itself; others are refused).
ENCODINGS: tuple[str, ...] = ("utf-8", "utf8", "us-ascii", "ascii", "iso-8859-1", "latin-1", "latin1")

_DECLARATION = re.compile(rb"<!\s*(DOCTYPE|ENTITY|ELEMENT|ATTLIST|NOTATION)", re.IGNORECASE)
_XML_DECL_ENCODING = re.compile(rb"^\s*<\?xml[^>]*?\sencoding\s*=\s*(['\"])(.*?)\1", re.DOTALL)
_REF = re.compile(r"^\{@?([A-Za-z_][A-Za-z0-9_/]*)\}$")
_IDENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


@dataclass
class XmlElement:
    """One parsed XML element with the line its start tag is on.

    Attributes:
        tag: element name.
        attrs: attributes in document order.
        line: 1-based line of the start tag.
        children: child elements in order.
        source: the file it was read from (for messages).
    """

    tag: str
    attrs: dict[str, str]
    line: int
    children: list[XmlElement] = field(default_factory=list)
    source: str = ""

    def __repr__(self) -> str:
        return f"<{self.tag} line {self.line}: {len(self.children)} children>"


class _Rejected(Exception):
    """Raised from inside expat's handlers to stop on a forbidden declaration."""

    def __init__(self, what: str, line: int, declaration: bool = True) -> None:
        super().__init__(what)
        self.what = what
        self.line = line
        self.declaration = declaration


def parse_xml(data: bytes, source: str) -> XmlElement:
    """Parse XML safely: no DOCTYPE, no entity or other declarations, line numbers kept.

    Args:
        data: the file's bytes.
        source: file name for messages.

    Returns:
        The root element.

    Raises:
        TreeError: on a forbidden declaration or an XML syntax error, naming file and line.
    """
    m = _DECLARATION.search(data)
    if m:
        line = data.count(b"\n", 0, m.start()) + 1
        raise TreeError(
            f"{source}:{line}: <!{m.group(1).decode().upper()} ...> declarations are not allowed in tree files "
            "(they enable entity-expansion and external-entity attacks)"
        )
    enc = _XML_DECL_ENCODING.match(data[:1024])
    if enc and enc.group(2).decode("ascii", "replace").strip().lower() not in ENCODINGS:
        shown = enc.group(2).decode("ascii", "replace")[:40]
        raise TreeError(f"{source}:1: encoding {shown!r} in the XML declaration is not supported "
                        f"(use UTF-8)")
    parser = xml.parsers.expat.ParserCreate()
    parser.SetParamEntityParsing(xml.parsers.expat.XML_PARAM_ENTITY_PARSING_NEVER)
    stack: list[XmlElement] = []
    roots: list[XmlElement] = []

    count = [0]

    def start(tag: str, attrs: dict[str, str]) -> None:
        line = parser.CurrentLineNumber
        if len(stack) >= TREE_DEPTH:
            raise _Rejected(f"elements nested deeper than {TREE_DEPTH} levels", line, declaration=False)
        count[0] += 1
        if count[0] > TREE_ELEMENTS:
            raise _Rejected(f"more than {TREE_ELEMENTS} elements in one file", line, declaration=False)
        for a, v in attrs.items():
            if len(v) > TREE_ATTR_CHARS:
                raise _Rejected(f"attribute {a[:40]!r} of {len(v)} characters, at most {TREE_ATTR_CHARS} accepted",
                                line, declaration=False)
        el = XmlElement(tag, dict(attrs), line, source=source)
        (stack[-1].children if stack else roots).append(el)
        stack.append(el)

    def end(tag: str) -> None:
        stack.pop()

    def reject(what: str) -> Any:
        def handler(*args: Any) -> None:
            raise _Rejected(what, parser.CurrentLineNumber)

        return handler

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    parser.StartDoctypeDeclHandler = reject("DOCTYPE")
    parser.EntityDeclHandler = reject("ENTITY")
    parser.UnparsedEntityDeclHandler = reject("ENTITY")
    parser.NotationDeclHandler = reject("NOTATION")
    parser.ExternalEntityRefHandler = reject("external entity")
    try:
        parser.Parse(data, True)
    except _Rejected as exc:
        if not exc.declaration:
            raise TreeError(f"{source}:{exc.line}: {exc.what}") from None
        raise TreeError(f"{source}:{exc.line}: {exc.what} declarations are not allowed in tree files") from None
    except (LookupError, ValueError) as exc:  # an encoding expat cannot use
        raise TreeError(f"{source}:1: cannot decode the file ({exc})") from None
    except xml.parsers.expat.ExpatError as exc:
        raise TreeError(
            f"{source}:{exc.lineno}: XML syntax error: {xml.parsers.expat.ErrorString(exc.code)} "
            f"(column {exc.offset + 1})"
        ) from None
    if not roots:
        raise TreeError(f"{source}:1: no root element")
    return roots[0]


def read_tree_file(path: Path) -> XmlElement:
    """Read and parse a tree file.

    Args:
        path: the XML file.

    Returns:
        The root element.

    Raises:
        TreeError: if the file is missing, unreadable, too large, or not safe, well-formed XML.
    """
    try:
        mode = path.stat().st_mode
        if stat.S_ISDIR(mode):
            raise IsADirectoryError(str(path))
        if not stat.S_ISREG(mode):
            raise TreeError(f"{path}: expected a regular tree XML file, got a device, FIFO or socket")
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
        with os.fdopen(fd, "rb") as f:
            st = os.fstat(f.fileno())
            if not stat.S_ISREG(st.st_mode):
                raise TreeError(f"{path}: expected a regular tree XML file, got a device, FIFO or socket")
            if st.st_size > MAX_FILE_BYTES:
                raise TreeError(
                    f"{path}: tree file of {st.st_size} bytes is larger than the {MAX_FILE_BYTES} bytes accepted")
            data = f.read(MAX_FILE_BYTES + 1)
        if len(data) > MAX_FILE_BYTES:
            raise TreeError(f"{path}: tree file is larger than the {MAX_FILE_BYTES} bytes accepted")
    except ValueError as exc:  # e.g. an embedded NUL byte in the path
        raise TreeError(f"{path!s:.200}: cannot open the tree file ({exc})") from None
    except FileNotFoundError:
        raise TreeError(f"{path}: tree file not found") from None
    except IsADirectoryError:
        raise TreeError(f"{path}: is a directory, expected a tree XML file") from None
    except OSError as exc:
        raise TreeError(f"{path}: cannot read tree file ({exc.strerror})") from None
    return parse_xml(data, str(path))


@dataclass
class TreeDocument:
    """A parsed, checked tree file: its BehaviorTrees by ID and the main one.

    Attributes:
        path: the file.
        trees: the BehaviorTree elements by ID, in document order.
        main: ID of the tree to execute.
    """

    path: Path
    trees: dict[str, XmlElement]
    main: str

    def __repr__(self) -> str:
        return f"TreeDocument({self.path.name}: main {self.main!r}, trees {list(self.trees)})"


def node_registry(nodes: Iterable[NodeSpec | type] | NodeRegistry) -> NodeRegistry:
    """A NodeRegistry from a node list (NodeSpecs and @register classes), or the registry itself.

    Raises:
        ValueError: if a name is registered twice.
    """
    return nodes if isinstance(nodes, NodeRegistry) else NodeRegistry(nodes)


class _Checker:
    """Validates a document and builds py_trees behaviours from it."""

    def __init__(self, path: Path, context: TreeContext, nodes: NodeRegistry) -> None:
        self.path = path
        self.context = context
        self.nodes = nodes
        self.included: set[Path] = set()

    def error(self, el: XmlElement, node: str, message: str) -> TreeError:
        return TreeError(f"{el.source or self.path}:{el.line}: node <{node}>: {message}")

    # ---- structure -----------------------------------------------------------------------------

    def check_root(self, root: XmlElement) -> None:
        if root.tag != "root":
            raise self.error(root, root.tag, "the root element must be <root BTCPP_format=\"4\">")
        fmt = root.attrs.get("BTCPP_format")
        if fmt != "4":
            got = "missing" if fmt is None else f"{fmt!r}"
            raise self.error(root, "root", f"BTCPP_format must be \"4\" (BehaviorTree.CPP v4), got {got}")
        for a in root.attrs:
            if a not in ("BTCPP_format", "main_tree_to_execute"):
                raise self.error(root, "root", f"unknown attribute {a!r} (expected BTCPP_format, main_tree_to_execute)")

    def collect(
        self, root: XmlElement, path: Path, trees: dict[str, XmlElement], chain: tuple[Path, ...]
    ) -> list[str]:
        """Add the BehaviorTrees of a file and of the files it includes; return the IDs the file defines itself."""
        own: list[str] = []
        for child in root.children:
            if child.tag in IGNORED_ROOT_TAGS:
                continue
            if child.tag == "include":
                self.include(child, path, trees, chain)
                continue
            if child.tag != "BehaviorTree":
                raise self.error(
                    child, child.tag, "expected <BehaviorTree ID=\"...\"> or <include path=\"...\"> under <root>"
                )
            tid = child.attrs.get("ID")
            if not tid:
                raise self.error(child, "BehaviorTree", "missing required attribute ID")
            for a in child.attrs:
                if a not in ("ID", "_description"):
                    raise self.error(child, f"BehaviorTree ID={tid!r}", f"unknown attribute {a!r}")
            if tid in self.nodes or tid == "SubTree":
                # BehaviorTree.CPP's rule: "The attribute [ID] of tag <BehaviorTree> must not use the name of a
                # registered Node" (a <Tag/> would be ambiguous between the node and the SubTree)
                raise self.error(child, f"BehaviorTree ID={tid!r}",
                                 f"a tree ID may not be the name of a node type ({tid!r} is one); "
                                 "BehaviorTree.CPP refuses it too: rename the tree")
            if tid in trees:
                first = trees[tid]
                raise self.error(
                    child, f"BehaviorTree ID={tid!r}", f"ID defined twice (first at {first.source}:{first.line})"
                )
            if len(child.children) != 1:
                raise self.error(
                    child, f"BehaviorTree ID={tid!r}", f"must have exactly one child node, has {len(child.children)}"
                )
            trees[tid] = child
            own.append(tid)
        return own

    def include(self, el: XmlElement, path: Path, trees: dict[str, XmlElement], chain: tuple[Path, ...]) -> None:
        for a in el.attrs:
            if a != "path":
                raise self.error(el, "include", f"unknown attribute {a!r} (only path is supported)")
        rel = el.attrs.get("path", "").strip()
        if not rel:
            raise self.error(el, "include", "missing required attribute path")
        try:
            target = (path.parent / rel).resolve()
        except (OSError, ValueError, RuntimeError) as exc:
            raise self.error(el, "include", f"cannot use path {rel[:80]!r} ({exc})") from None
        folder = self.path.resolve().parent
        if not target.is_relative_to(folder):
            raise self.error(el, "include", f"path {rel[:80]!r} leaves the tree's folder {folder}; "
                                            "only files inside it may be included")
        if target in chain:
            loop = " -> ".join(p.name for p in chain[chain.index(target) :] + (target,))
            raise self.error(el, "include", f"include cycle: {loop}")
        if target in self.included:
            return  # already merged through another include (a diamond, not a cycle)
        if len(self.included) >= TREE_INCLUDES:
            raise self.error(el, "include", f"more than {TREE_INCLUDES} included files")
        if len(chain) > MAX_INCLUDE_DEPTH:
            raise self.error(el, "include", f"includes nested deeper than {MAX_INCLUDE_DEPTH}")
        try:
            sub = read_tree_file(target)
        except TreeError as exc:
            raise self.error(el, "include", f"cannot include {rel!r}: {exc}") from None
        self.check_root(sub)
        self.included.add(target)
        self.collect(sub, target, trees, chain + (target,))

    def document(self, root: XmlElement, main: str | None, require_main: bool = True) -> TreeDocument:
        self.check_root(root)
        trees: dict[str, XmlElement] = {}
        own = self.collect(root, self.path, trees, (self.path.resolve(),))
        if not trees:
            raise self.error(root, "root", "no <BehaviorTree> in the file")
        chosen = main or root.attrs.get("main_tree_to_execute")
        if chosen is None and not require_main and len(own) != 1:
            chosen = ""  # a library of subtrees: checked, nothing to execute
        elif chosen is None:
            if len(own) != 1:
                raise self.error(
                    root,
                    "root",
                    f"main_tree_to_execute is missing and the file has {len(trees)} trees: {', '.join(trees)} "
                    "(name one in main_tree_to_execute, or with --main)",
                )
            chosen = own[0]
        if chosen not in trees and (chosen or require_main):
            raise self.error(
                root, "root", f"main tree {chosen!r} is not defined (trees in the file: {', '.join(trees)})"
            )
        doc = TreeDocument(self.path, trees, chosen)
        for tid, tree in trees.items():
            self.check_node(tree.children[0], doc)
        self.check_sizes(doc, self.check_cycles(doc))
        if doc.main:
            self.check_passed_values(doc)
        return doc

    def resolve(self, el: XmlElement) -> tuple[NodeSpec, str, dict[str, str]]:
        """Node type, display tag and port attributes of a non-SubTree element."""
        attrs = dict(el.attrs)
        if el.tag in EXPLICIT_TAGS:
            nid = attrs.pop("ID", None)
            if not nid:
                raise self.error(el, el.tag, "missing required attribute ID")
            spec = self.nodes.get(nid)
            shown = f"{el.tag} ID={nid!r}"
            if spec is None:
                raise self.error(el, shown, f"unknown node type {nid!r}{self.suggest(nid)}")
            if spec.kind != EXPLICIT_TAGS[el.tag]:
                raise self.error(el, shown, f"{nid} is a {spec.kind}, not a {EXPLICIT_TAGS[el.tag]}")
            return spec, shown, attrs
        spec = self.nodes.get(el.tag)
        if spec is None:
            raise self.error(el, el.tag, f"unknown node type{self.suggest(el.tag)}")
        return spec, el.tag, attrs

    def suggest(self, name: str) -> str:
        names = self.nodes.names() + ["SubTree"]
        close = difflib.get_close_matches(name, names, n=3)
        return f" (did you mean {', '.join(close)}?)" if close else " (see python -m nao_bt.tree --list)"

    def check_node(self, el: XmlElement, doc: TreeDocument) -> None:
        if el.tag == "SubTree":
            self.check_subtree(el, doc)
            return
        spec, shown, attrs = self.resolve(el)
        n = len(el.children)
        if spec.kind in ("action", "condition") and n:
            raise self.error(el, shown, f"a {spec.kind} has no children, found {n}")
        if spec.kind == "decorator" and n != 1:
            raise self.error(el, shown, f"a decorator needs exactly one child, found {n}")
        if spec.kind == "control" and n == 0:
            raise self.error(el, shown, "a control node needs at least one child")
        self.port_values(el, spec, shown, attrs, {})
        for child in el.children:
            self.check_node(child, doc)

    def check_subtree(self, el: XmlElement, doc: TreeDocument) -> None:
        sid = el.attrs.get("ID")
        if not sid:
            raise self.error(el, "SubTree", "missing required attribute ID")
        shown = f"SubTree ID={sid!r}"
        if sid not in doc.trees:
            close = difflib.get_close_matches(sid, list(doc.trees), n=3)
            hint = f" (did you mean {', '.join(close)}?)" if close else f" (trees in the file: {', '.join(doc.trees)})"
            raise self.error(el, shown, f"unknown SubTree {sid!r}{hint}")
        if el.children:
            raise self.error(el, shown, f"a SubTree has no children, found {len(el.children)}")
        used = self.references(doc.trees[sid])
        for a, value in el.attrs.items():
            if a in ("ID", "name"):
                continue
            if a == "_autoremap":
                if value.strip().lower() not in ("true", "false", "1", "0"):
                    raise self.error(el, shown, f"_autoremap: expected true or false, got {value!r}")
                continue
            if not _IDENT.match(a):
                raise self.error(el, shown, f"port name {a!r} is not an identifier")
            if a not in used:
                raise self.error(
                    el,
                    shown,
                    f"unknown port {a!r}: tree {sid!r} uses no {{{a}}}"
                    + (f" (it uses {', '.join('{' + u + '}' for u in sorted(used))})" if used else ""),
                )

    def references(self, tree: XmlElement) -> set[str]:
        """Names "{x}" used as attribute values anywhere inside a BehaviorTree element."""
        out: set[str] = set()
        todo = [tree]
        while todo:
            el = todo.pop()
            for a, v in el.attrs.items():
                m = _REF.match(v.strip())
                if m and a != "ID":
                    out.add(m.group(1))
            todo.extend(el.children)
        return out

    def subtree_calls(self, doc: TreeDocument) -> dict[str, list[XmlElement]]:
        """The SubTree elements of each BehaviorTree, in line order."""
        calls: dict[str, list[XmlElement]] = {}
        for tid, tree in doc.trees.items():
            found: list[XmlElement] = []
            todo = [tree.children[0]]
            while todo:
                el = todo.pop()
                if el.tag == "SubTree":
                    found.append(el)
                todo.extend(reversed(el.children))
            calls[tid] = sorted(found, key=lambda e: e.line)
        return calls

    def check_cycles(self, doc: TreeDocument) -> list[str]:
        """Refuse SubTree recursion; returns the tree IDs in an order where each comes after those it calls."""
        calls = self.subtree_calls(doc)
        state: dict[str, int] = {}  # 1: on the stack, 2: done
        order: list[str] = []
        for first in doc.trees:
            if first in state:
                continue
            state[first] = 1
            stack = [(first, iter(calls[first]))]
            chain = [first]
            while stack:  # iterative: a chain of thousands of SubTrees must not hit the recursion limit
                tid, it = stack[-1]
                el = next(it, None)
                if el is None:
                    state[tid] = 2
                    order.append(tid)
                    stack.pop()
                    chain.pop()
                    continue
                sid = el.attrs["ID"]
                if state.get(sid) == 1:
                    loop = " -> ".join(chain[chain.index(sid) :] + [sid])
                    raise self.error(el, f"SubTree ID={sid!r}", f"SubTree cycle (recursion): {loop}")
                if sid not in state:
                    state[sid] = 1
                    stack.append((sid, iter(calls[sid])))
                    chain.append(sid)
        return order

    def check_sizes(self, doc: TreeDocument, order: list[str]) -> None:
        """Refuse a tree that expands (every SubTree inlined) beyond TREE_NODES, TREE_EXPANDED_DEPTH or SUBTREE_DEPTH."""
        nodes: dict[str, int] = {}
        depth: dict[str, int] = {}
        nesting: dict[str, int] = {}
        for tid in order:  # callees first
            total, deepest, sub = 0, 0, 0
            todo = [(doc.trees[tid].children[0], 1)]
            while todo:
                el, d = todo.pop()
                total += 1
                if el.tag == "SubTree":
                    sid = el.attrs["ID"]
                    total += nodes[sid]
                    deepest = max(deepest, d + depth[sid])
                    sub = max(sub, 1 + nesting[sid])
                else:
                    deepest = max(deepest, d)
                    todo.extend((c, d + 1) for c in el.children)
            nodes[tid], depth[tid], nesting[tid] = min(total, 10 * TREE_NODES), deepest, sub
            root = doc.trees[tid]
            if total > TREE_NODES:
                raise self.error(root, f"BehaviorTree ID={tid!r}", f"expands to more than {TREE_NODES} nodes "
                                                                   f"with its SubTrees inlined; at most {TREE_NODES} accepted")
            if deepest > TREE_EXPANDED_DEPTH:
                raise self.error(root, f"BehaviorTree ID={tid!r}", f"nests {deepest} levels deep with its SubTrees "
                                                                   f"inlined; at most {TREE_EXPANDED_DEPTH} accepted")
            if sub > SUBTREE_DEPTH:
                raise self.error(root, f"BehaviorTree ID={tid!r}", f"SubTrees nested {sub} deep; at most "
                                                                   f"{SUBTREE_DEPTH} accepted")

    def check_passed_values(self, doc: TreeDocument) -> None:
        """Convert every port of the main tree with the values its SubTrees pass in, as building will."""
        todo: list[tuple[XmlElement, dict[str, str]]] = [(doc.trees[doc.main].children[0], {})]
        while todo:  # bounded by check_sizes
            el, subst = todo.pop()
            if el.tag == "SubTree":
                inner: dict[str, str] = {}
                for a, v in el.attrs.items():
                    if a in ("ID", "name", "_autoremap"):
                        continue
                    m = _REF.match(v.strip())
                    inner[a] = subst.get(m.group(1), v) if m else v
                todo.append((doc.trees[el.attrs["ID"]].children[0], inner))
                continue
            if subst:
                spec, shown, attrs = self.resolve(el)
                self.port_values(el, spec, shown, attrs, subst, building=True)
            todo.extend((c, subst) for c in el.children)

    def port_values(
        self, el: XmlElement, spec: NodeSpec, shown: str, attrs: dict[str, str], subst: dict[str, str],
        building: bool = False,
    ) -> dict[str, Any]:
        values: dict[str, Any] = {}
        for a, text in attrs.items():
            if a == "name":
                continue
            if a.startswith("_"):
                raise self.error(el, shown, f"attribute {a!r}: BTCPP scripting attributes are not supported")
            port = spec.port(a)
            if port is None:
                known = ", ".join(p.name for p in spec.ports) or "none"
                raise self.error(el, shown, f"unknown port {a!r} (ports of {spec.name}: {known})")
            via = ""
            m = _REF.match(text.strip())
            if m and m.group(1) in subst:
                via = f" (value {subst[m.group(1)]!r} passed as {{{m.group(1)}}})"
                text = subst[m.group(1)]
            try:
                value = convert_port(port, text)
            except PortValueError as exc:
                raise self.error(el, shown, f"port {a!r}: {exc}{via}") from None
            if isinstance(value, BlackboardRef) and spec.kind in ("control", "decorator") and building:
                raise self.error(el, shown, f"port {a!r}: {spec.kind} ports take a literal value, not {text!r}")
            values[a] = value
        for port in spec.ports:
            if port.name not in values:
                if port.required:
                    raise self.error(el, shown, f"missing required port {port.name!r} ({port.description})")
                values[port.name] = port.default
        return values

    # ---- building ------------------------------------------------------------------------------

    def build(self, el: XmlElement, doc: TreeDocument, subst: dict[str, str], depth: int) -> Behaviour:
        if el.tag == "SubTree":
            sid = el.attrs["ID"]
            if depth >= MAX_SUBTREE_DEPTH:
                raise self.error(el, f"SubTree ID={sid!r}", f"SubTrees nested deeper than {MAX_SUBTREE_DEPTH}")
            inner: dict[str, str] = {}
            for a, v in el.attrs.items():
                if a in ("ID", "name", "_autoremap"):
                    continue
                m = _REF.match(v.strip())
                inner[a] = subst.get(m.group(1), v) if m else v
            child = self.build(doc.trees[sid].children[0], doc, inner, depth + 1)
            name = el.attrs.get("name") or sid
            return py_trees.decorators.PassThrough(name=f"SubTree {name}", child=child)
        spec, shown, attrs = self.resolve(el)
        values = self.port_values(el, spec, shown, attrs, subst, building=True)
        name = attrs.get("name") or spec.name
        kids = [self.build(c, doc, subst, depth) for c in el.children]
        try:
            if spec.kind in ("action", "condition"):
                return spec.factory(name=name, ports=values, context=self.context)
            if spec.kind == "decorator":
                return spec.factory(name, kids[0], values, self.context)
            return spec.factory(name, kids, values, self.context)
        except NaoBtError as exc:
            # bad input found by the node itself (a combination of attributes, an unreadable query image):
            # the same kind of error, naming the file, line and node; anything else is a bug and propagates.
            raise type(exc)(f"{el.source or self.path}:{el.line}: node <{shown}>: {exc}") from None


def load_document(
    path: str | Path,
    main_tree: str | None = None,
    require_main: bool = False,
    nodes: Iterable[NodeSpec | type] | NodeRegistry = NODES,
) -> TreeDocument:
    """Parse and validate a tree file (every BehaviorTree in it and its includes) without building it.

    Args:
        path: the XML file.
        main_tree: ID of the tree to execute (None: main_tree_to_execute, or the only tree).
        require_main: if False, a file of several trees without main_tree_to_execute (a library
            like trees/common.xml) is accepted, with main "".
        nodes: the node types the file may use (NodeSpecs and @register classes, or a
            NodeRegistry); default nao_bt.bt.nodes.NODES.

    Returns:
        The checked document.

    Raises:
        TreeError: naming the file, line and node of the first problem found.
        ValueError: if ``nodes`` names a node type twice.
    """
    p = Path(path)
    registry = node_registry(nodes)
    root = read_tree_file(p)
    return _Checker(p, TreeContext(base_dir=p.parent), registry).document(root, main_tree, require_main)


def load_tree(
    path: str | Path,
    context: TreeContext | None = None,
    main_tree: str | None = None,
    nodes: Iterable[NodeSpec | type] | NodeRegistry = NODES,
) -> py_trees.trees.BehaviourTree:
    """Load a BehaviorTree.CPP v4 XML file as a py_trees tree.

    Args:
        path: the XML file.
        context: what leaves may use (extractor, clock, ...); its base_dir defaults to the
            file's directory. None: an empty context.
        main_tree: ID of the tree to execute (None: main_tree_to_execute, or the only tree).
        nodes: the node types the file may use (NodeSpecs and @register classes, or a
            NodeRegistry); default nao_bt.bt.nodes.NODES.

    Returns:
        The py_trees BehaviourTree (not yet set up or ticked).

    Raises:
        TreeError: naming the file, line and node of the first problem found, also for a bad
            attribute value a node's constructor finds (e.g. a combination of ports).
        NaoBtError: a node's own bad input (e.g. ImageError for an unreadable query image),
            naming file, line and node.
        ValueError: if ``nodes`` names a node type twice. Any other exception a node's
            constructor raises propagates unchanged: it is a bug, not bad input.
    """
    p = Path(path)
    registry = node_registry(nodes)
    ctx = context or TreeContext()
    if ctx.base_dir is None:
        ctx = dataclasses.replace(ctx, base_dir=p.parent)
    checker = _Checker(p, ctx, registry)
    doc = checker.document(read_tree_file(p), main_tree)
    root = checker.build(doc.trees[doc.main].children[0], doc, {}, 0)
    return py_trees.trees.BehaviourTree(root=root)

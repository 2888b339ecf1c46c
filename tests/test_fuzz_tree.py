"""Fuzzing the tree loader: every generated tree file loads or raises TreeError (or the node's NaoBtError), fast."""

from __future__ import annotations

import os
import random
import shutil
from pathlib import Path
from xml.sax.saxutils import quoteattr

import py_trees
import pytest
from hypothesis import given
from hypothesis import strategies as st

from fuzz_support import BOMB_PEAK_BYTES, RSS_GROWTH_BYTES, fuzz_settings, outcome, peak_rss_bytes, traced_peak
from nao_bt.bt.nodes import NODES
from nao_bt.bt.xml_loader import load_tree, node_registry
from nao_bt.errors import NaoBtError, TreeError

REGISTRY = node_registry(NODES)
TAGS = REGISTRY.names() + ["SubTree", "SubTree", "Bogus", "Action", "Control"]
PORTS = sorted({p.name for n in REGISTRY.names() for p in REGISTRY.get(n).ports}) + ["ID", "name", "_skipIf", "x"]
SPECIAL = ["{x}", "{@bb}", "{", "-1", "0", "1e400", "nan", "inf", "99999999999999999999", "", "true", "T0", "T1",
           "T4", "../../../etc/passwd", "/dev/zero", "a" * 5000, "\u202e", "1;2", "sift", "{n}", "-0.5", "2"]
TREES = Path(__file__).resolve().parents[1] / "trees"


def value(rng: random.Random) -> str:
    """A random attribute value: a hostile special, a number, or random text."""
    k = rng.random()
    if k < 0.35:
        return rng.choice(SPECIAL)
    if k < 0.7:
        return str(rng.randint(-10**6, 10**6))
    if k < 0.85:
        return repr(rng.uniform(-1e3, 1e3))
    return "".join(chr(rng.randint(32, 0x2FF)) for _ in range(rng.randint(0, 8)))


def element(rng: random.Random, depth: int) -> str:
    """A random XML element, mostly well-formed for its node kind (children count, its own ports), sometimes not."""
    tag = rng.choice(TAGS)
    spec = REGISTRY.get(tag)
    own = [p.name for p in spec.ports] if spec is not None else []
    names = own if own and rng.random() < 0.8 else PORTS
    count = rng.randint(0, 3) if own or rng.random() < 0.2 else 0
    attrs = {}
    for _ in range(count):
        name = rng.choice(names)
        port = spec.port(name) if spec is not None else None
        typed = port is not None and getattr(port, "type", None) == "object" and rng.random() < 0.8
        attrs[name] = "{" + name + "}" if typed else value(rng)
    if tag == "SubTree":
        attrs.setdefault("ID", f"T{rng.randint(0, 4)}")
    kind = spec.kind if spec is not None else "action"
    if rng.random() < 0.1 or depth <= 0:
        n = rng.randint(0, 3) if depth > 0 else 0
    else:
        n = {"action": 0, "condition": 0, "decorator": 1}.get(kind, rng.randint(1, 3))
    kids = [element(rng, depth - 1) for _ in range(n)]
    a = "".join(f" {k}={quoteattr(v)}" for k, v in attrs.items())
    return f"<{tag}{a}>{''.join(kids)}</{tag}>" if kids else f"<{tag}{a}/>"


def document(bodies: list[str]) -> str:
    trees = "".join(f'<BehaviorTree ID="T{i}">{b}</BehaviorTree>' for i, b in enumerate(bodies))
    return f'<root BTCPP_format="4" main_tree_to_execute="T0">{trees}</root>'


def _load(path: Path) -> object:
    return load_tree(path)


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    d = tmp_path_factory.mktemp("fuzz_tree")
    for f in TREES.glob("*.xml"):
        shutil.copy(f, d / f.name)
    return d


def test_generated_trees_load_or_raise_tree_error(folder: Path) -> None:
    """400 grammar-generated tree files: each builds or raises a NaoBtError naming the file, within limits."""
    rss0 = peak_rss_bytes()

    @fuzz_settings(400)
    @given(st.integers(0, 2**32 - 1))
    def run(seed: int) -> None:
        rng = random.Random(seed)
        path = folder / "gen.xml"
        path.write_text(document([element(rng, rng.randint(0, 4)) for _ in range(rng.randint(1, 4))]))
        res = outcome(_load, path, name=str(path))
        assert isinstance(res, (py_trees.trees.BehaviourTree, NaoBtError))

    run()
    assert peak_rss_bytes() - rss0 < RSS_GROWTH_BYTES


def test_mutated_shipped_trees_load_or_raise_tree_error(folder: Path) -> None:
    """200 byte-level mutations of the shipped trees (with their includes): each builds or raises a NaoBtError."""
    sources = {f.name: f.read_bytes() for f in sorted(TREES.glob("*.xml")) if f.name != "common.xml"}

    @fuzz_settings(200)
    @given(st.sampled_from(sorted(sources)),
           st.lists(st.tuples(st.integers(0, 10_000), st.integers(0, 6),
                              st.sampled_from([b"<", b">", b"/", b'"', b"{", b"}", b"&", b"&lt;", b"\x00", b"\xff",
                                               b"<SubTree ID=\"Approach\"/>", b"<include path=\"/dev/zero\"/>",
                                               b"<!ENTITY a 'b'>", b" x=\"1\"", b"\n"])),
                    min_size=1, max_size=5))
    def run(name: str, edits: list[tuple[int, int, bytes]]) -> None:
        data = sources[name]
        for at, cut, ins in edits:
            at = at % (len(data) + 1)
            data = data[:at] + ins + data[at + cut:]
        path = folder / f"mut_{name}"
        path.write_bytes(data)
        res = outcome(_load, path, name=str(path))
        assert isinstance(res, (py_trees.trees.BehaviourTree, NaoBtError))

    run()


def _chain(n: int) -> str:
    trees = "".join(f'<BehaviorTree ID="T{i}"><SubTree ID="T{i + 1}"/></BehaviorTree>' for i in range(n))
    return f'<root BTCPP_format="4" main_tree_to_execute="T0">{trees}<BehaviorTree ID="T{n}"><AlwaysSuccess/>' \
           "</BehaviorTree></root>"


def _fan(levels: int, width: int) -> str:
    trees = "".join(f'<BehaviorTree ID="F{i}"><Sequence>' + f'<SubTree ID="F{i + 1}"/>' * width
                    + "</Sequence></BehaviorTree>" for i in range(levels))
    return f'<root BTCPP_format="4" main_tree_to_execute="F0">{trees}<BehaviorTree ID="F{levels}"><AlwaysSuccess/>' \
           "</BehaviorTree></root>"


HEAD = '<root BTCPP_format="4" main_tree_to_execute="M">'
FAMILIES = {
    "1,000-deep nesting": HEAD + '<BehaviorTree ID="M">' + "<Sequence>" * 1000 + "<AlwaysSuccess/>"
                          + "</Sequence>" * 1000 + "</BehaviorTree></root>",
    "chain of 3,000 SubTrees": _chain(3000),
    "1.5 kB fanning out to a million leaves": _fan(6, 10),
    "include /dev/zero": HEAD + '<include path="/dev/zero"/><BehaviorTree ID="M"><AlwaysSuccess/></BehaviorTree></root>',
    "include a FIFO": HEAD + '<include path="fifo"/><BehaviorTree ID="M"><AlwaysSuccess/></BehaviorTree></root>',
    "include outside the folder": HEAD + '<include path="../outside.xml"/><BehaviorTree ID="M"><AlwaysSuccess/>'
                                  "</BehaviorTree></root>",
    "include a folder": HEAD + '<include path="sub"/><BehaviorTree ID="M"><AlwaysSuccess/></BehaviorTree></root>',
    "bogus encoding": '<?xml version="1.0" encoding="bogus"?>' + HEAD
                      + '<BehaviorTree ID="M"><AlwaysSuccess/></BehaviorTree></root>',
    "multi-byte encoding": '<?xml version="1.0" encoding="Shift_JIS"?>' + HEAD
                           + '<BehaviorTree ID="M"><AlwaysSuccess/></BehaviorTree></root>',
    "entity declaration": '<?xml version="1.0"?><!DOCTYPE r [<!ENTITY a "aaaaaaaaaa">]>' + HEAD
                          + '<BehaviorTree ID="M"><AlwaysSuccess/></BehaviorTree></root>',
    "bad value through a SubTree port": HEAD + '<BehaviorTree ID="M"><SubTree ID="S" n="abc"/></BehaviorTree>'
                                        '<BehaviorTree ID="S"><Repeat num_cycles="{n}"><AlwaysSuccess/></Repeat>'
                                        "</BehaviorTree></root>",
    "attribute of 100,000 characters": HEAD + '<BehaviorTree ID="M"><Trial label="' + "x" * 100_000
                                       + '"><AlwaysSuccess/></Trial></BehaviorTree></root>',
    "file over 2 MB": HEAD + "<!--" + "x" * 2_100_000 + '--><BehaviorTree ID="M"><AlwaysSuccess/></BehaviorTree></root>',
}


@pytest.mark.parametrize("family", sorted(FAMILIES))
def test_hostile_tree_family_is_one_tree_error(folder: Path, family: str) -> None:
    """Each hand-made hostile tree file is rejected with TreeError naming the file, in bounded time and memory."""
    fifo = folder / "fifo"
    if not fifo.exists():
        os.mkfifo(fifo)
    (folder / "sub").mkdir(exist_ok=True)
    (folder.parent / "outside.xml").write_text(HEAD + '<BehaviorTree ID="O"><AlwaysSuccess/></BehaviorTree></root>')
    path = folder / "family.xml"
    path.write_text(FAMILIES[family])
    res, peak = traced_peak(_load, path)
    assert isinstance(res, TreeError), f"{family}: accepted"
    assert str(path) in str(res)
    assert peak < BOMB_PEAK_BYTES, f"{family}: {peak / 2**20:.0f} MiB allocated"

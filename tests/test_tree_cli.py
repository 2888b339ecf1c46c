"""Tests of the tree command line (python -m nao_bt.tree) and of the trees shipped in trees/."""

from __future__ import annotations

import subprocess
import sys

import py_trees
import pytest

from nao_bt.bt.xml_loader import load_document, load_tree
from nao_bt.cli.common import run_main
from nao_bt.cli.tree import dot_text, main
from nao_bt.paths import TREES_DIR

#: The tree files (trees/nodes_model.xml is the Groot2 palette, no tree: tests/test_groot.py).
TREE_FILES = sorted(p for p in TREES_DIR.glob("*.xml") if p.name != "nodes_model.xml")
GOOD = (
    '<root BTCPP_format="4"><BehaviorTree ID="Main">'
    '<Sequence name="top"><Wait seconds="1"/></Sequence></BehaviorTree></root>'
)


@pytest.fixture(autouse=True)
def _clean_blackboard():
    py_trees.blackboard.Blackboard.clear()
    yield
    py_trees.blackboard.Blackboard.clear()


def test_good_tree_prints_and_writes_dot(tmp_path, capsys):
    """A valid tree is printed as a unicode tree and written as DOT; exit 0."""
    tree = tmp_path / "good.xml"
    tree.write_text(GOOD)
    out = tmp_path / "good.dot"
    assert run_main(main, [str(tree), "--dot", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "top" in printed and "Wait" in printed
    assert out.read_text().startswith("digraph") and "Wait" in out.read_text()


def test_bad_tree_exits_2_with_file_and_line(tmp_path, capsys):
    """An invalid tree exits 2 with one error line naming the file and line, no traceback."""
    tree = tmp_path / "bad.xml"
    tree.write_text('<root BTCPP_format="4">\n<BehaviorTree ID="Main">\n<Nope/>\n</BehaviorTree>\n</root>\n')
    assert run_main(main, [str(tree), "--dot", str(tmp_path / "bad.dot")]) == 2
    err = capsys.readouterr().err
    assert "bad.xml:3:" in err and "Traceback" not in err
    assert not (tmp_path / "bad.dot").exists()


def test_bad_tree_keeps_existing_dot(tmp_path):
    """A failed load does not overwrite an earlier DOT file."""
    tree = tmp_path / "t.xml"
    tree.write_text("<root")
    out = tmp_path / "t.dot"
    out.write_text("earlier")
    assert run_main(main, [str(tree), "--dot", str(out)]) == 2
    assert out.read_text() == "earlier"


def test_missing_file_exits_2(tmp_path):
    """A missing tree file exits 2."""
    assert run_main(main, [str(tmp_path / "none.xml")]) == 2


def test_no_tree_argument_exits_2():
    """Calling without a tree (and without --list) exits 2."""
    assert run_main(main, []) == 2


def test_list_prints_every_node_with_ports(capsys):
    """--list prints the node types and their ports."""
    assert run_main(main, ["--list"]) == 0
    out = capsys.readouterr().out
    assert "SonarReflex (action)" in out and "RetryUntilSuccessful (decorator)" in out and "num_attempts" in out


def test_list_shows_blackboard_ports_with_their_direction(capsys):
    """--list shows a leaf's blackboard ports with direction and "{key}" default (NavigateDNF writes the plan)."""
    assert run_main(main, ["--list"]) == 0
    out = capsys.readouterr().out
    lines = out[out.index("NavigateDNF (action)"):].splitlines()[1:]
    block = []
    for ln in lines:
        if not ln.startswith("    "):
            break
        block.append(ln)
    nav = "\n".join(block)
    assert "plan (output): Plan, default {plan}." in nav and "estimate: TrackEstimate, default {estimate}." in nav


def test_svg_without_graphviz_is_not_an_error(tmp_path, capsys, monkeypatch):
    """--svg without graphviz still writes the DOT, says why there is no SVG, and exits 0."""
    monkeypatch.setattr("nao_bt.cli.tree.shutil.which", lambda name: None)
    tree = tmp_path / "good.xml"
    tree.write_text(GOOD)
    assert run_main(main, [str(tree), "--dot", str(tmp_path / "g.dot"), "--svg"]) == 0
    assert "graphviz" in capsys.readouterr().err and not (tmp_path / "g.svg").exists()


def test_module_entry_point_exit_code(tmp_path):
    """python -m nao_bt.tree returns exit code 2 for a bad file."""
    tree = tmp_path / "bad.xml"
    tree.write_text('<!DOCTYPE x [<!ENTITY a "b">]><root/>')
    cmd = [sys.executable, "-m", "nao_bt.tree", str(tree)]
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 2 and "not allowed" in proc.stderr


def test_dot_names_every_behaviour(tmp_path):
    """The DOT text has one node per behaviour of the tree."""
    tree = tmp_path / "good.xml"
    tree.write_text(GOOD)
    root = load_tree(tree).root
    assert dot_text(root).count("label=") >= len(list(root.iterate()))


def test_shipped_trees_exist():
    """trees/ holds the task trees the issue lists."""
    names = {p.stem for p in TREE_FILES}
    assert {"learn_map", "explore", "go_to_person", "follow_person", "find_object", "fetch_object", "protocol"} <= names


@pytest.mark.parametrize("path", TREE_FILES, ids=lambda p: p.name)
def test_every_behaviour_tree_in_trees_loads(path):
    """Every BehaviorTree of every file in trees/ validates and builds."""
    doc = load_document(path)
    for tree_id in doc.trees:
        if tree_id.endswith("Trials"):
            continue  # needs its trial count from a SubTree remapping (built from protocol.xml)
        py_trees.blackboard.Blackboard.clear()
        assert load_tree(path, main_tree=tree_id).root is not None


def test_protocol_runs_the_phases_in_order():
    """The protocol tree visits learning, exploring, person, object and narrow-path phases in that order."""
    root = load_tree(TREES_DIR / "protocol.xml").root
    phases = [b.ports["label"] for b in root.iterate() if type(b).__name__ == "Phase"]
    firsts = list(dict.fromkeys(phases))
    assert firsts == ["learn_map", "explore", "go_to_person", "find_object", "narrow_path"]


def test_task_trees_put_the_reflex_above_navigation():
    """In every shipped tree each NavigateDNF is the second child of a ReactiveFallback whose first is SonarReflex."""
    for path in TREE_FILES:
        if path.name == "common.xml":
            continue
        root = load_tree(path).root
        navs = [b for b in root.iterate() if type(b).__name__ == "NavigateDNF"]
        for nav in navs:
            parent = nav.parent
            assert isinstance(parent, py_trees.composites.Selector) and not parent.memory, path.name
            assert type(parent.children[0]).__name__ == "SonarReflex" and parent.children[1] is nav, path.name


def test_readme_documents_every_node_type():
    """trees/README.md names every node type a tree file may use."""
    from nao_bt.bt.nodes import NODES
    from nao_bt.bt.registry import NodeRegistry

    text = (TREES_DIR / "README.md").read_text()
    names = NodeRegistry(NODES).names()
    missing = [n for n in names if f"`{n}`" not in text and f"#### {n} " not in text]
    assert missing == []

"""Tests of the Groot2 node palette (python -m nao_bt.tree --nodes-model, trees/nodes_model.xml)."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from nao_bt.bt.nodes import NODES
from nao_bt.bt.registry import BlackboardRef, NodeRegistry
from nao_bt.bt.xml_loader import load_document
from nao_bt.cli.common import run_main
from nao_bt.cli.tree import BTCPP_BUILTINS, main, nodes_model_xml
from nao_bt.paths import TREES_DIR

SHIPPED_MODEL = TREES_DIR / "nodes_model.xml"
TREE_FILES = sorted(p for p in TREES_DIR.glob("*.xml") if p != SHIPPED_MODEL)
KIND_TAGS = {"action": "Action", "condition": "Condition", "control": "Control", "decorator": "Decorator"}
DIRECTION_TAGS = {"input": "input_port", "output": "output_port", "inout": "inout_port"}


def _palette() -> dict[str, ET.Element]:
    root = ET.fromstring(nodes_model_xml())
    assert root.tag == "root" and root.attrib == {"BTCPP_format": "4"}
    (model,) = list(root)
    assert model.tag == "TreeNodesModel"
    return {el.attrib["ID"]: el for el in model}


def test_palette_has_every_registered_node_with_all_its_ports():
    """Every node type BehaviorTree.CPP does not know appears with its kind and each port's direction, type and default."""
    palette = _palette()
    for spec in NodeRegistry(NODES).specs():
        if spec.name in BTCPP_BUILTINS:
            continue
        el = palette[spec.name]
        assert el.tag == KIND_TAGS[spec.kind], spec.name
        ports = {p.attrib["name"]: p for p in el}
        assert set(ports) == {p.name for p in spec.ports}, spec.name
        for port in spec.ports:
            got = ports[port.name]
            assert got.tag == DIRECTION_TAGS[port.direction], (spec.name, port.name)
            assert got.attrib["type"] == port.groot_type, (spec.name, port.name)
            assert (got.text or "").startswith(port.description), (spec.name, port.name)
            if isinstance(port.default, BlackboardRef):
                assert got.attrib["default"] == "{" + port.default.key + "}", (spec.name, port.name)
            elif port.default is None:
                assert "default" not in got.attrib, (spec.name, port.name)


def test_palette_leaves_out_only_behaviortree_cpp_builtins():
    """The palette holds nao_bt's own node types (the leaves and Trial), not BT.CPP's Sequence or Timeout."""
    palette = _palette()
    assert {"Trial", "NavigateDNF", "SonarReflex", "Explore"} <= set(palette)
    assert not {"Sequence", "Timeout", "Parallel"} & set(palette)


def test_shipped_palette_is_up_to_date():
    """trees/nodes_model.xml is what --nodes-model writes for the current node list (regenerate it if not)."""
    assert SHIPPED_MODEL.read_text(encoding="utf-8") == nodes_model_xml()


def test_nodes_model_out_writes_the_file(tmp_path, capsys):
    """--nodes-model --out FILE writes the palette to FILE and exits 0."""
    out = tmp_path / "model.xml"
    assert run_main(main, ["--nodes-model", "--out", str(out)]) == 0
    assert out.read_text(encoding="utf-8") == nodes_model_xml()
    assert str(out) in capsys.readouterr().out


def test_nodes_model_out_in_a_missing_folder_is_a_config_error(tmp_path, capsys):
    """--out into a folder that does not exist exits 2 with a one-line message."""
    assert run_main(main, ["--nodes-model", "--out", str(tmp_path / "no" / "model.xml")]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_tree_command_accepts_the_palette_file(capsys):
    """python -m nao_bt.tree on trees/nodes_model.xml reports a palette and exits 0 (no tree to load)."""
    assert run_main(main, [str(SHIPPED_MODEL)]) == 0
    assert "palette" in capsys.readouterr().out


@pytest.mark.parametrize("path", TREE_FILES, ids=lambda p: p.name)
def test_every_shipped_tree_includes_the_palette(path):
    """Every shipped tree file includes trees/nodes_model.xml, so Groot2 shows it with nao_bt's node types."""
    root = ET.parse(path).getroot()
    assert any(el.tag == "include" and el.get("path") == "nodes_model.xml" for el in root), path.name


def _strip_our_attributes(src: Path, dst: Path, ours: set[str]) -> None:
    """Copy a tree file, leaving out the attributes (ports) of nao_bt's own node types: the bindings cannot declare them."""
    tree = ET.parse(src)
    for el in tree.iter():
        name = el.get("ID") if el.tag in ("Action", "Condition", "Control", "Decorator") else el.tag
        if name in ours:
            for a in [a for a in el.attrib if a not in ("name", "ID")]:
                del el.attrib[a]
    tree.write(dst, encoding="utf-8", xml_declaration=True)


def test_behaviortree_cpp_builds_every_shipped_tree(tmp_path):
    """BehaviorTree.CPP v4 itself (behaviortreepy) builds every BehaviorTree of every shipped file, includes resolved."""
    bt = pytest.importorskip("behaviortreepy", reason="BehaviorTree.CPP's Python bindings (pip install behaviortreepy) "
                                                      "are not installed")
    kinds = {s.name: s.kind for s in NodeRegistry(NODES).specs() if s.name not in BTCPP_BUILTINS}
    for src in sorted(TREES_DIR.glob("*.xml")):
        _strip_our_attributes(src, tmp_path / src.name, set(kinds))

    def tick(node: object) -> object:
        return bt.NodeStatus.SUCCESS

    built = []
    for path in TREE_FILES:
        for tree_id in load_document(path).trees:
            factory = bt.BehaviorTreeFactory()
            for name, kind in kinds.items():
                register = {"action": factory.register_simple_action, "condition": factory.register_simple_condition,
                            "decorator": factory.register_simple_decorator}[kind]
                register(name, tick)
            wrapper = tmp_path / f"_main_{tree_id}.xml"
            wrapper.write_text(f'<root BTCPP_format="4" main_tree_to_execute="{tree_id}">'
                               f'<include path="{path.name}"/></root>', encoding="utf-8")
            factory.create_tree_from_file(str(wrapper))  # raises RuntimeError naming BT.CPP's rule if refused
            built.append((path.name, tree_id))
    assert {name for name, _ in built} == {p.name for p in TREE_FILES}

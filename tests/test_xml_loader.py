"""Tests for nao_bt.bt.xml_loader: BTCPP v4 XML to py_trees, and every validation error."""

from __future__ import annotations

from pathlib import Path

import py_trees
import pytest
from py_trees.common import ParallelPolicy

from nao_bt.bt.builtins import SimTimeout
from nao_bt.bt.context import TreeContext
from nao_bt.bt.leaves.base import NaoLeaf
from nao_bt.bt.leaves.wait import StandStill, Wait
from nao_bt.bt.nodes import NODES
from nao_bt.bt.registry import BlackboardRef, NodeRegistry, Port, register
from nao_bt.bt.xml_loader import load_document, load_tree, parse_xml
from nao_bt.errors import TreeError


@pytest.fixture(autouse=True)
def _clean_blackboard():
    py_trees.blackboard.Blackboard.clear()
    yield
    py_trees.blackboard.Blackboard.clear()


def write(tmp_path: Path, body: str, head: str = '<root BTCPP_format="4" main_tree_to_execute="Main">') -> Path:
    """Write a tree file whose <root> holds ``body``."""
    p = tmp_path / "t.xml"
    p.write_text(f"{head}\n{body}\n</root>\n")
    return p


def main_tree(tmp_path: Path, node: str) -> py_trees.behaviour.Behaviour:
    """Load a file whose main tree is the single node ``node``; return its root behaviour."""
    return load_tree(write(tmp_path, f'<BehaviorTree ID="Main">\n{node}\n</BehaviorTree>')).root


def error_of(tmp_path: Path, body: str, **kw) -> str:
    """The TreeError message of loading a file with this body."""
    with pytest.raises(TreeError) as info:
        load_tree(write(tmp_path, body, **kw))
    return str(info.value)


# ---- mapping onto py_trees ---------------------------------------------------------------------


@pytest.mark.parametrize(
    "tag, memory",
    [("Sequence", True), ("ReactiveSequence", False)],
)
def test_sequences_map_to_py_trees_sequence_with_memory(tmp_path, tag, memory):
    """Sequence is a memory Sequence and ReactiveSequence a memoryless one."""
    root = main_tree(tmp_path, f"<{tag}><AlwaysSuccess/></{tag}>")
    assert type(root) is py_trees.composites.Sequence and root.memory is memory


@pytest.mark.parametrize("tag, memory", [("Fallback", True), ("ReactiveFallback", False)])
def test_fallbacks_map_to_py_trees_selector_with_memory(tmp_path, tag, memory):
    """Fallback is a memory Selector and ReactiveFallback a memoryless one."""
    root = main_tree(tmp_path, f"<{tag}><AlwaysFailure/><AlwaysSuccess/></{tag}>")
    assert type(root) is py_trees.composites.Selector and root.memory is memory


@pytest.mark.parametrize(
    "attrs, policy",
    [("", ParallelPolicy.SuccessOnAll), ('success_count="2"', ParallelPolicy.SuccessOnAll),
     ('success_count="1"', ParallelPolicy.SuccessOnOne)],
)
def test_parallel_success_count_picks_policy(tmp_path, attrs, policy):
    """Parallel's success_count -1 or n gives SuccessOnAll and 1 gives SuccessOnOne."""
    root = main_tree(tmp_path, f"<Parallel {attrs}><AlwaysSuccess/><StandStill/></Parallel>")
    assert isinstance(root, py_trees.composites.Parallel) and type(root.policy) is policy


@pytest.mark.parametrize(
    "xml, cls",
    [
        ("<Inverter><AlwaysSuccess/></Inverter>", py_trees.decorators.Inverter),
        ('<RetryUntilSuccessful num_attempts="3"><AlwaysFailure/></RetryUntilSuccessful>', py_trees.decorators.Retry),
        ('<Repeat num_cycles="2"><AlwaysSuccess/></Repeat>', py_trees.decorators.Repeat),
        ("<ForceSuccess><AlwaysFailure/></ForceSuccess>", py_trees.decorators.FailureIsSuccess),
        ("<ForceFailure><AlwaysSuccess/></ForceFailure>", py_trees.decorators.SuccessIsFailure),
        ("<KeepRunningUntilFailure><AlwaysSuccess/></KeepRunningUntilFailure>", py_trees.decorators.SuccessIsRunning),
    ],
)
def test_decorators_map_to_py_trees_decorators(tmp_path, xml, cls):
    """Each BTCPP decorator becomes the matching py_trees decorator."""
    assert type(main_tree(tmp_path, xml)) is cls


def test_retry_and_repeat_counts_are_passed(tmp_path):
    """num_attempts and num_cycles reach py_trees' Retry and Repeat."""
    root = main_tree(
        tmp_path,
        '<Sequence><RetryUntilSuccessful num_attempts="4"><AlwaysFailure/></RetryUntilSuccessful>'
        '<Repeat num_cycles="7"><AlwaysSuccess/></Repeat></Sequence>',
    )
    assert root.children[0].num_failures == 4 and root.children[1].num_success == 7


def test_timeout_converts_msec_to_seconds(tmp_path):
    """Timeout msec="2500" becomes a py_trees Timeout of 2.5 s."""
    root = main_tree(tmp_path, '<Timeout msec="2500"><StandStill/></Timeout>')
    assert isinstance(root, py_trees.decorators.Timeout) and root.duration == pytest.approx(2.5)


def test_timeout_follows_the_simulated_clock(tmp_path):
    """The Timeout fails once the simulated clock passes its budget, not the wall clock."""
    clock = {"t": 0.0}
    p = write(tmp_path, '<BehaviorTree ID="Main"><Timeout msec="1000"><StandStill/></Timeout></BehaviorTree>')
    tree = load_tree(p, TreeContext(clock=lambda: clock["t"]))
    tree.tick()
    clock["t"] = 0.9
    tree.tick()
    assert tree.root.status == py_trees.common.Status.RUNNING
    clock["t"] = 1.0
    tree.tick()
    assert tree.root.status == py_trees.common.Status.FAILURE
    assert isinstance(tree.root, SimTimeout)


def test_leaf_ports_become_typed_values(tmp_path):
    """A leaf's attribute is converted to the port's type."""
    root = main_tree(tmp_path, '<Wait seconds="2.5" name="pause"/>')
    assert isinstance(root, Wait) and root.ports["seconds"] == 2.5 and root.name == "pause"


def test_missing_optional_port_takes_default(tmp_path):
    """A port left out gets its declared default."""
    root = main_tree(tmp_path, "<Wait/>")
    assert root.ports["seconds"] == Wait.SPEC.port("seconds").default


def test_blackboard_reference_port(tmp_path):
    """A "{key}" port value becomes a BlackboardRef read at tick time."""
    root = main_tree(tmp_path, '<Wait seconds="{pause}"/>')
    assert root.ports["seconds"] == BlackboardRef("pause")


def test_explicit_action_form(tmp_path):
    """<Action ID="Wait" .../> builds the same leaf as <Wait .../>."""
    root = main_tree(tmp_path, '<Action ID="Wait" seconds="3"/>')
    assert isinstance(root, Wait) and root.ports["seconds"] == 3.0


def test_subtree_is_inlined_under_a_passthrough(tmp_path):
    """A SubTree reference inlines the referenced BehaviorTree under a PassThrough named after it."""
    p = write(
        tmp_path,
        '<BehaviorTree ID="Main"><Sequence><SubTree ID="Hold"/></Sequence></BehaviorTree>\n'
        '<BehaviorTree ID="Hold"><StandStill/></BehaviorTree>',
    )
    sub = load_tree(p).root.children[0]
    assert isinstance(sub, py_trees.decorators.PassThrough) and "Hold" in sub.name
    assert isinstance(sub.children[0], StandStill)


def test_subtree_port_remapping_passes_values(tmp_path):
    """A SubTree attribute replaces "{name}" ports inside the subtree with its value."""
    p = write(
        tmp_path,
        '<BehaviorTree ID="Main"><Sequence><SubTree ID="Pause" secs="4"/><SubTree ID="Pause" secs="{bb}"/>'
        "</Sequence></BehaviorTree>\n"
        '<BehaviorTree ID="Pause"><Wait seconds="{secs}"/></BehaviorTree>',
    )
    a, b = load_tree(p).root.children
    assert a.children[0].ports["seconds"] == 4.0 and b.children[0].ports["seconds"] == BlackboardRef("bb")


def test_single_tree_needs_no_main_attribute(tmp_path):
    """With one BehaviorTree, main_tree_to_execute may be left out."""
    p = write(tmp_path, '<BehaviorTree ID="Only"><StandStill/></BehaviorTree>', head='<root BTCPP_format="4">')
    assert isinstance(load_tree(p).root, StandStill)


def test_groot_tree_nodes_model_is_ignored(tmp_path):
    """A Groot2 <TreeNodesModel> block beside the trees is skipped."""
    body = (
        '<BehaviorTree ID="Main"><StandStill/></BehaviorTree>\n'
        '<TreeNodesModel><Action ID="StandStill"/></TreeNodesModel>'
    )
    assert isinstance(load_tree(write(tmp_path, body)).root, StandStill)


# ---- validation errors -----------------------------------------------------------------------


def test_unknown_node_names_file_line_and_node(tmp_path):
    """An unknown tag gives a TreeError naming the file, its line and the tag."""
    msg = error_of(tmp_path, '<BehaviorTree ID="Main">\n<Sequence>\n<Flyy/>\n</Sequence>\n</BehaviorTree>')
    assert "t.xml:4:" in msg and "<Flyy>" in msg and "unknown node" in msg


def test_unknown_explicit_id(tmp_path):
    """<Action ID="Nope"/> gives an unknown-node error with its line."""
    msg = error_of(tmp_path, '<BehaviorTree ID="Main">\n<Action ID="Nope"/>\n</BehaviorTree>')
    assert "t.xml:3:" in msg and "Nope" in msg


def test_explicit_kind_mismatch(tmp_path):
    """<Condition ID="Wait"/> is rejected because Wait is an action."""
    msg = error_of(tmp_path, '<BehaviorTree ID="Main">\n<Condition ID="Wait"/>\n</BehaviorTree>')
    assert "t.xml:3:" in msg and "not a condition" in msg


def test_missing_required_port(tmp_path):
    """A decorator without its required port names the port and the line."""
    msg = error_of(tmp_path, '<BehaviorTree ID="Main">\n<Timeout>\n<StandStill/>\n</Timeout>\n</BehaviorTree>')
    assert "t.xml:3:" in msg and "msec" in msg and "missing required port" in msg


def test_unknown_port(tmp_path):
    """An attribute that is not a port of the node is rejected with the line."""
    msg = error_of(tmp_path, '<BehaviorTree ID="Main">\n<Wait secs="2"/>\n</BehaviorTree>')
    assert "t.xml:3:" in msg and "unknown port 'secs'" in msg and "<Wait>" in msg


@pytest.mark.parametrize(
    "node, word",
    [
        ('<Wait seconds="soon"/>', "number"),
        ('<Wait seconds="-1"/>', ">= 0"),
        ('<Timeout msec="1.5"><StandStill/></Timeout>', "integer"),
        ('<RetryUntilSuccessful num_attempts="0"><StandStill/></RetryUntilSuccessful>', "num_attempts"),
        ('<Wait seconds="{not a key}"/>', "blackboard reference"),
        ('<Timeout msec="{t}"><StandStill/></Timeout>', "literal"),
        ('<Parallel success_count="3"><StandStill/><StandStill/></Parallel>', "success_count"),
        ('<NavigateDNF plan="p"/>', "blackboard reference like {plan}"),
        ('<NavigateDNF estimate="e"/>', "blackboard reference like {estimate}"),
    ],
)
def test_bad_port_value(tmp_path, node, word):
    """A value that does not convert to the port's type, or is out of range, is rejected with the line."""
    msg = error_of(tmp_path, f'<BehaviorTree ID="Main">\n{node}\n</BehaviorTree>')
    assert "t.xml:3:" in msg and word in msg


def test_bad_value_passed_into_subtree(tmp_path):
    """A SubTree remapping that gives a bad literal is reported at the leaf inside the subtree."""
    msg = error_of(
        tmp_path,
        '<BehaviorTree ID="Main">\n<SubTree ID="P" secs="lots"/>\n</BehaviorTree>\n'
        '<BehaviorTree ID="P">\n<Wait seconds="{secs}"/>\n</BehaviorTree>',
    )
    assert "t.xml:6:" in msg and "lots" in msg


def test_bad_bool_value(tmp_path):
    """A bool port rejects text other than true/false."""
    from nao_bt.bt.registry import Port, convert_port

    with pytest.raises(ValueError, match="true or false"):
        convert_port(Port("flag", "bool", False), "maybe")


def test_unknown_subtree(tmp_path):
    """A SubTree naming no BehaviorTree is rejected with its line."""
    body = '<BehaviorTree ID="Main">\n<Sequence>\n<SubTree ID="Missing"/>\n</Sequence>\n</BehaviorTree>'
    msg = error_of(tmp_path, body)
    assert "t.xml:4:" in msg and "unknown SubTree 'Missing'" in msg


def test_subtree_unknown_remapped_port(tmp_path):
    """A SubTree attribute that the subtree never uses as {name} is an unknown port."""
    msg = error_of(
        tmp_path,
        '<BehaviorTree ID="Main">\n<SubTree ID="H" speed="3"/>\n</BehaviorTree>\n'
        '<BehaviorTree ID="H"><StandStill/></BehaviorTree>',
    )
    assert "t.xml:3:" in msg and "unknown port 'speed'" in msg


def test_subtree_cycle(tmp_path):
    """SubTrees that call each other are reported as a cycle with the chain."""
    msg = error_of(
        tmp_path,
        '<BehaviorTree ID="Main">\n<SubTree ID="A"/>\n</BehaviorTree>\n'
        '<BehaviorTree ID="A">\n<Sequence><SubTree ID="B"/></Sequence>\n</BehaviorTree>\n'
        '<BehaviorTree ID="B">\n<SubTree ID="A"/>\n</BehaviorTree>',
    )
    assert "cycle" in msg and "A -> B -> A" in msg and "t.xml:9:" in msg


def test_self_recursion(tmp_path):
    """A tree that includes itself is a cycle."""
    msg = error_of(tmp_path, '<BehaviorTree ID="Main">\n<Sequence><SubTree ID="Main"/></Sequence>\n</BehaviorTree>')
    assert "cycle" in msg and "t.xml:3:" in msg


def test_missing_main_tree(tmp_path):
    """main_tree_to_execute naming no tree is rejected."""
    msg = error_of(tmp_path, '<BehaviorTree ID="Other"><StandStill/></BehaviorTree>')
    assert "t.xml:1:" in msg and "'Main' is not defined" in msg


def test_ambiguous_main_tree(tmp_path):
    """Two trees and no main_tree_to_execute is rejected."""
    msg = error_of(
        tmp_path,
        '<BehaviorTree ID="A"><StandStill/></BehaviorTree><BehaviorTree ID="B"><StandStill/></BehaviorTree>',
        head='<root BTCPP_format="4">',
    )
    assert "main_tree_to_execute is missing" in msg


def test_wrong_format_version(tmp_path):
    """BTCPP_format other than 4 is rejected."""
    head = '<root BTCPP_format="3" main_tree_to_execute="Main">'
    msg = error_of(tmp_path, '<BehaviorTree ID="Main"><StandStill/></BehaviorTree>', head=head)
    assert "BTCPP_format" in msg and "t.xml:1:" in msg


def test_decorator_child_count(tmp_path):
    """A decorator with two children is rejected."""
    body = '<BehaviorTree ID="Main">\n<Inverter><StandStill/><StandStill/></Inverter>\n</BehaviorTree>'
    msg = error_of(tmp_path, body)
    assert "t.xml:3:" in msg and "exactly one child" in msg


def test_xml_syntax_error_has_line(tmp_path):
    """Malformed XML gives a TreeError with the line of the error."""
    p = tmp_path / "t.xml"
    p.write_text('<root BTCPP_format="4">\n<BehaviorTree ID="Main">\n<Sequence>\n</BehaviorTree>\n</root>\n')
    with pytest.raises(TreeError, match=r"t\.xml:4: XML syntax error"):
        load_tree(p)


def test_missing_file():
    """A missing tree file gives a TreeError naming it."""
    with pytest.raises(TreeError, match="not found"):
        load_tree(Path("/nonexistent/tree.xml"))


@pytest.mark.parametrize(
    "prolog",
    [
        '<!DOCTYPE root [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;">]>',
        '<!DOCTYPE root SYSTEM "file:///etc/passwd">',
        '<!ENTITY x "y">',
    ],
)
def test_entity_tricks_rejected_before_parsing(tmp_path, prolog):
    """DOCTYPE and ENTITY declarations (billion laughs, external entities) are refused with a line."""
    p = tmp_path / "t.xml"
    tree = '<root BTCPP_format="4"><BehaviorTree ID="M"><StandStill/></BehaviorTree></root>'
    p.write_text(f'<?xml version="1.0"?>\n{prolog}\n{tree}\n')
    with pytest.raises(TreeError, match=r"t\.xml:2: .*not allowed"):
        load_tree(p)


def test_expat_handlers_reject_doctype_without_raw_check():
    """The parser's own DOCTYPE handler refuses a declaration the text scan missed (UTF-16 input)."""
    data = '<?xml version="1.0" encoding="UTF-16"?><!DOCTYPE r [<!ENTITY a "b">]><r/>'.encode("utf-16")
    with pytest.raises(TreeError, match="not allowed"):
        parse_xml(data, "x.xml")


def test_parse_keeps_line_numbers():
    """Parsed elements carry the line of their start tag."""
    root = parse_xml(b"<a>\n\n<b/>\n<c\n x='1'/></a>", "x.xml")
    assert [root.line] + [c.line for c in root.children] == [1, 3, 4]


# ---- include ---------------------------------------------------------------------------------


def test_include_merges_trees_of_another_file(tmp_path):
    """<include path=.../> makes the other file's BehaviorTrees available as SubTrees."""
    (tmp_path / "lib.xml").write_text(
        '<root BTCPP_format="4">\n<BehaviorTree ID="Hold"><StandStill/></BehaviorTree>\n</root>\n'
    )
    p = write(tmp_path, '<include path="lib.xml"/>\n<BehaviorTree ID="Main"><SubTree ID="Hold"/></BehaviorTree>')
    assert isinstance(load_tree(p).root.children[0], StandStill)


def test_error_in_included_file_names_that_file(tmp_path):
    """A bad node inside an included file is reported with the included file's name and line."""
    (tmp_path / "lib.xml").write_text(
        '<root BTCPP_format="4">\n<BehaviorTree ID="Hold">\n<Wait seconds="x"/>\n</BehaviorTree>\n</root>\n'
    )
    msg = error_of(tmp_path, '<include path="lib.xml"/>\n<BehaviorTree ID="Main"><SubTree ID="Hold"/></BehaviorTree>')
    assert "lib.xml:3:" in msg and "seconds" in msg


def test_include_cycle(tmp_path):
    """Files that include each other are rejected as an include cycle."""
    (tmp_path / "a.xml").write_text('<root BTCPP_format="4">\n<include path="t.xml"/>\n</root>\n')
    msg = error_of(tmp_path, '<include path="a.xml"/>\n<BehaviorTree ID="Main"><StandStill/></BehaviorTree>')
    assert "include cycle" in msg and "a.xml:2:" in msg


def test_missing_include(tmp_path):
    """An include of a missing file names the include line and the file."""
    msg = error_of(tmp_path, '<include path="nope.xml"/>\n<BehaviorTree ID="Main"><StandStill/></BehaviorTree>')
    assert "t.xml:2:" in msg and "nope.xml" in msg


def test_tree_defined_twice_across_files(tmp_path):
    """The same BehaviorTree ID in a file and in its include is rejected."""
    (tmp_path / "lib.xml").write_text(
        '<root BTCPP_format="4"><BehaviorTree ID="Main"><StandStill/></BehaviorTree></root>'
    )
    msg = error_of(tmp_path, '<include path="lib.xml"/>\n<BehaviorTree ID="Main"><StandStill/></BehaviorTree>')
    assert "defined twice" in msg


def test_single_own_tree_is_main_even_after_includes(tmp_path):
    """Without main_tree_to_execute, a file's only own tree is the main one, not an included tree."""
    (tmp_path / "lib.xml").write_text(
        '<root BTCPP_format="4"><BehaviorTree ID="Lib"><AlwaysFailure/></BehaviorTree></root>'
    )
    body = '<include path="lib.xml"/>\n<BehaviorTree ID="Own"><StandStill/></BehaviorTree>'
    p = write(tmp_path, body, head='<root BTCPP_format="4">')
    assert isinstance(load_tree(p).root, StandStill)


# ---- the node list handed to the loader, and errors raised by node constructors ---------------------------


@register(
    "Broken",
    ports=(Port("error", "enum", "value", choices=("value", "type", "key", "tree"),
                description="what the constructor raises"),),
)
class Broken(NaoLeaf):
    """A test-only leaf whose constructor raises the error its port names."""

    def __init__(self, name, ports, context):
        super().__init__(name, ports, context)
        kind = self.ports["error"]
        if kind == "tree":
            raise TreeError("give exactly one of the ports a and b")
        raise {"value": ValueError, "type": TypeError, "key": KeyError}[kind]("a bug in the leaf")

    def update(self) -> py_trees.common.Status:
        return py_trees.common.Status.SUCCESS


TEST_NODES = (*NODES, Broken)


@pytest.mark.parametrize("kind, exc", [("value", ValueError), ("type", TypeError), ("key", KeyError)])
def test_a_bug_in_a_leaf_constructor_propagates_unchanged(tmp_path, kind, exc):
    """An error other than TreeError from a leaf's constructor is a bug: it propagates as itself, not as bad input."""
    path = write(tmp_path, f'<BehaviorTree ID="Main">\n<Broken error="{kind}"/>\n</BehaviorTree>')
    with pytest.raises(exc) as info:
        load_tree(path, nodes=TEST_NODES)
    assert not isinstance(info.value, TreeError) and "t.xml" not in str(info.value)


def test_a_leafs_own_attribute_check_names_file_line_and_node(tmp_path):
    """A TreeError a leaf's constructor raises about its attributes gets the file, line and node."""
    path = write(tmp_path, '<BehaviorTree ID="Main">\n<Sequence>\n<Broken error="tree"/>\n</Sequence>\n</BehaviorTree>')
    with pytest.raises(TreeError, match=r"t\.xml:4: node <Broken>: give exactly one"):
        load_tree(path, nodes=TEST_NODES)


def test_a_node_type_not_in_the_list_is_unknown(tmp_path):
    """The loader builds only the node types it is handed: Broken is unknown to the default list."""
    path = write(tmp_path, '<BehaviorTree ID="Main">\n<Broken/>\n</BehaviorTree>')
    with pytest.raises(TreeError, match=r"t\.xml:3: .*unknown node type"):
        load_document(path)
    without_wait = [n for n in NODES if n is not Wait]
    with pytest.raises(TreeError, match="unknown node type"):
        load_tree(write(tmp_path, '<BehaviorTree ID="Main">\n<Wait/>\n</BehaviorTree>'), nodes=without_wait)


def test_a_name_registered_twice_is_a_value_error(tmp_path):
    """A node list naming a node type twice is a programming error (ValueError), before any file is read."""
    with pytest.raises(ValueError, match="'Wait' registered twice"):
        NodeRegistry([*NODES, Wait])
    with pytest.raises(ValueError, match="registered twice"):
        load_tree(tmp_path / "never_read.xml", nodes=[*NODES, *NODES])


def test_a_registry_takes_only_specs_and_registered_classes():
    """An entry that is neither a NodeSpec nor a class with its own @register SPEC is a TypeError."""

    class Unregistered(Wait):
        """Inherits Wait's SPEC without being registered itself."""

    with pytest.raises(TypeError):
        NodeRegistry([Unregistered])
    with pytest.raises(TypeError):
        NodeRegistry(["Wait"])


def test_a_registry_passed_in_is_used_as_it_is(tmp_path):
    """load_tree accepts a NodeRegistry as well as a node list."""
    path = write(tmp_path, '<BehaviorTree ID="Main">\n<Broken error="tree"/>\n</BehaviorTree>')
    with pytest.raises(TreeError, match="exactly one"):
        load_tree(path, nodes=NodeRegistry(TEST_NODES))


# ---- limits --------------------------------------------------------------------------------------


def test_a_bad_value_passed_through_a_subtree_port_fails_the_pre_check(tmp_path):
    """load_document (the run's pre-check) converts ports with the values SubTrees pass in, naming the passing."""
    p = write(tmp_path, '<BehaviorTree ID="Main"><SubTree ID="S" n="abc"/></BehaviorTree>'
                        '<BehaviorTree ID="S"><Repeat num_cycles="{n}"><AlwaysSuccess/></Repeat></BehaviorTree>')
    with pytest.raises(TreeError, match=r"num_cycles.*passed as \{n\}"):
        load_document(p)


def test_includes_must_stay_in_the_trees_folder(tmp_path):
    """An <include> of a file outside the tree's folder is refused before it is opened."""
    (tmp_path / "sub").mkdir()
    p = tmp_path / "sub" / "t.xml"
    p.write_text('<root BTCPP_format="4" main_tree_to_execute="Main"><include path="/dev/zero"/>'
                 '<BehaviorTree ID="Main"><AlwaysSuccess/></BehaviorTree></root>')
    with pytest.raises(TreeError, match="leaves the tree's folder"):
        load_document(p)


def test_subtree_fan_out_is_counted_before_building(tmp_path):
    """Six levels of ten SubTrees each (a million leaves from 1.5 kB) are refused by the expanded-size check."""
    body = "".join(f'<BehaviorTree ID="F{i}"><Sequence>' + f'<SubTree ID="F{i + 1}"/>' * 10 + "</Sequence></BehaviorTree>"
                   for i in range(6)) + '<BehaviorTree ID="F6"><AlwaysSuccess/></BehaviorTree>'
    msg = error_of(tmp_path, body, head='<root BTCPP_format="4" main_tree_to_execute="F0">')
    assert "expands to more than" in msg


@pytest.mark.parametrize("tid", ["Explore", "Sequence", "Trial", "SubTree"])
def test_tree_id_that_is_a_node_name_is_refused(tmp_path, tid):
    """A BehaviorTree whose ID is a node type's name is refused, as BehaviorTree.CPP does, naming file and line."""
    body = f'\n<BehaviorTree ID="{tid}"><StandStill/></BehaviorTree>'
    msg = error_of(tmp_path, body, head=f'<root BTCPP_format="4" main_tree_to_execute="{tid}">')
    assert msg.startswith(f"{tmp_path / 't.xml'}:3:") and "name of a node type" in msg

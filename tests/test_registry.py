"""Tests for nao_bt.bt.registry: ports with direction and blackboard bindings, node types, the NodeRegistry."""

from __future__ import annotations

import pytest

from nao_bt.bt.nodes import NODES
from nao_bt.bt.registry import BlackboardRef, NodeRegistry, NodeSpec, Port, convert_port, describe


def test_port_direction_must_be_known():
    """A port's direction is input, output or inout."""
    with pytest.raises(ValueError, match="direction"):
        Port("x", "float", 1.0, direction="sideways")


def test_output_port_needs_a_blackboard_default():
    """An output port with a literal default has nowhere to write."""
    with pytest.raises(ValueError, match="blackboard default"):
        Port("plan", "float", 1.0, direction="output")


def test_object_port_needs_a_type_name():
    """A structured-value port names its type (for Groot2's palette)."""
    with pytest.raises(ValueError, match="type_name"):
        Port("map", "object", BlackboardRef("map"))


def test_a_port_bound_to_a_key_reports_it():
    """A port whose default is "{key}" is bound to that key; a literal default binds nothing."""
    assert Port("map", "object", BlackboardRef("map"), type_name="SensorimotorMap").binding == "map"
    assert Port("seconds", "float", 1.0).binding is None


def test_object_and_output_ports_reject_literal_text():
    """Only a "{key}" reference gives a structured value or a place to write."""
    obj = Port("map", "object", BlackboardRef("map"), type_name="SensorimotorMap")
    out = Port("n", "int", BlackboardRef("n"), direction="output")
    for port in (obj, out):
        with pytest.raises(ValueError, match="blackboard reference"):
            convert_port(port, "here")
        assert convert_port(port, "{elsewhere}") == BlackboardRef("elsewhere")


def test_node_spec_rejects_duplicate_ports():
    """Two ports of one node type may not share a name."""
    p = Port("seconds", "float", 1.0)
    with pytest.raises(ValueError, match="duplicate"):
        NodeSpec("Twice", "action", (p, p), object)


def test_describe_shows_direction_and_binding():
    """--list's text shows an output port's direction and its "{key}" default."""
    spec = NodeSpec("Writer", "action", (Port("plan", "object", BlackboardRef("plan"), direction="output",
                                              type_name="Plan", description="the plan"),), object)
    assert "plan (output): Plan, default {plan}. the plan" in describe(spec)


def test_registry_orders_controls_decorators_then_leaves():
    """specs() lists controls, then decorators, then actions and conditions."""
    kinds = [s.kind for s in NodeRegistry(NODES).specs()]
    order = {"control": 0, "decorator": 1, "action": 2, "condition": 3}
    assert kinds == sorted(kinds, key=order.__getitem__) and len(set(kinds)) == 4


def test_every_shipped_port_has_groot_data():
    """Every port of every shipped node type has a direction, a Groot2 type name and a description."""
    for spec in NodeRegistry(NODES).specs():
        for p in spec.ports:
            assert p.direction and p.groot_type and p.description, (spec.name, p.name)

"""Tests for nao_bt.bt.ports: shared ports are declared once and every leaf uses the blackboard through ports."""

from __future__ import annotations

from nao_bt.bt import ports
from nao_bt.bt.blackboard import ALL_KEYS
from nao_bt.bt.nodes import NODES
from nao_bt.bt.registry import Port, node_spec


def _shared() -> list[Port]:
    return [v for v in vars(ports).values() if isinstance(v, Port)]


def test_every_min_confidence_port_is_a_shared_constant():
    """Each min_confidence port of a shipped leaf is one of the named ports of nao_bt.bt.ports (no copy)."""
    shared = [id(p) for p in _shared()]
    found = [(node_spec(n).name, p) for n in NODES for p in node_spec(n).ports if p.name == "min_confidence"]
    assert len(found) >= 7 and all(id(p) in shared for _, p in found)


def test_every_blackboard_key_has_a_binding_port():
    """Each /nao key the run loop posts or reads is the default of at least one shared binding port."""
    bound = {p.binding for p in _shared() if p.binding}
    assert bound == set(ALL_KEYS)


def test_every_leaf_acts_and_reports_through_ports():
    """Every leaf class declares the command, active_leaf and events ports (NaoLeaf.act and event use them)."""
    for node in NODES:
        spec = node_spec(node)
        if spec.kind in ("action", "condition") and isinstance(node, type):
            assert {"command", "active_leaf", "events"} <= {p.name for p in spec.ports}, spec.name

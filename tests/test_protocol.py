"""Tests of the protocol's phase list (the experiments themselves run in the sim tests)."""

from __future__ import annotations

from nao_bt.experiment.protocol import EXTRA_PHASES, Protocol


def test_fetch_object_is_a_task_outside_the_default_protocol():
    """fetch_object runs through a Protocol method but is not one of the default phases."""
    assert "fetch_object" in EXTRA_PHASES and hasattr(Protocol, "fetch_object")

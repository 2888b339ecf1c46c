"""Tests of the run loop's typed blackboard writes (nao_bt/bt/blackboard.py RunLoopIO)."""

from __future__ import annotations

import numpy as np

from nao_bt.bt.blackboard import QUERY, TARGET, Query, RunLoopIO, Target


def test_clear_target_forgets_the_last_target() -> None:
    """After clear_target the run loop reads no target."""
    io = RunLoopIO()
    io.reset()
    z = np.zeros(3)
    io.client.set(TARGET, Target("object", "book", z, z, np.zeros(2), 0))
    io.clear_target()
    assert io.target is None


def test_set_query_posts_the_query_under_its_key() -> None:
    """set_query writes /nao/query, where the leaves read it; None clears it."""
    io = RunLoopIO()
    io.reset()
    q = Query("book", None)
    io.set_query(q)
    assert io.client.get(QUERY) is q
    io.set_query(None)
    assert io.client.get(QUERY) is None

"""Shared pieces of the fuzz suite: deterministic hypothesis settings and the 'works or one clean error' check."""

from __future__ import annotations

import resource
import time
import tracemalloc
from collections.abc import Callable
from typing import Any

from hypothesis import HealthCheck, settings

from nao_bt.errors import NaoBtError

#: Longest time one input may take to be accepted or rejected, [s].
PER_INPUT_S = 2.0
#: Largest growth of the process' peak RSS over one fuzz test, [bytes].
RSS_GROWTH_BYTES = 800 * 2**20
#: Largest Python/numpy allocation peak while loading one hand-made hostile input, [bytes].
BOMB_PEAK_BYTES = 200 * 2**20


def fuzz_settings(n: int) -> settings:
    """Hypothesis settings of one fuzz test: n examples, derandomized, no database, our own time limit."""
    return settings(max_examples=n, derandomize=True, database=None, deadline=None, print_blob=False,
                    suppress_health_check=list(HealthCheck))


def outcome(fn: Callable[..., Any], *args: Any, name: str | None = None, **kwargs: Any) -> Any:
    """Call fn; return its result, or the NaoBtError it raised. Any other exception propagates (a bug).

    Also checks the call took less than PER_INPUT_S and, for an error, that its message is one
    line naming ``name`` (the file) when given.
    """
    t0 = time.perf_counter()
    try:
        result = fn(*args, **kwargs)
    except NaoBtError as exc:
        result = exc
        msg = str(exc)
        assert msg and "\n" not in msg, f"error message not one line: {msg!r}"
        if name is not None:
            assert name in msg, f"error message does not name the file {name!r}: {msg!r}"
    elapsed = time.perf_counter() - t0
    assert elapsed < PER_INPUT_S, f"took {elapsed:.2f} s (limit {PER_INPUT_S} s)"
    return result


def peak_rss_bytes() -> int:
    """The process' peak resident set size so far, [bytes] (Linux reports KiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def traced_peak(fn: Callable[..., Any], *args: Any) -> tuple[Any, int]:
    """(outcome(fn, *args), peak bytes allocated through Python and numpy during the call)."""
    tracemalloc.start()
    try:
        result = outcome(fn, *args)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    return result, peak

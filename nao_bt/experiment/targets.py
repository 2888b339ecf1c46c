"""The project's targets per world and preset (issue "rooms nobody tuned for"), read from protocol runs."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from nao_bt.experiment.sweep.tables import markdown_table, rate_text

#: go_to_person: the lowest success rate that meets the target, [1].
PERSON_TARGET: float = 0.90
#: find_object at the paper's 30 px: the lowest success rate that meets the target, [1].
OBJECT_TARGET: float = 0.75
#: narrow path: trials 2 and 3 within this factor of the speed-limited manual control, [1].
ORACLE_FACTOR: float = 1.5
#: map learning: the lowest coverage of the free floor that meets the target, [1].
COVERAGE_TARGET: float = 0.95
#: narrow path: the adapted trials (1-based) the targets are about.
ADAPTED_TRIALS: tuple[int, ...] = (2, 3)


@dataclass(frozen=True)
class Target:
    """One target's figure for one preset's runs in one world.

    Attributes:
        name: what is measured and the threshold, e.g. "go_to_person >= 90 %".
        text: the figure as the page shows it (a rate with its count and 95 % interval, or a mean).
        met: True when the figure meets the threshold; None when nothing was measured.
    """

    name: str
    text: str
    met: bool | None


def _count(flags: Sequence[bool]) -> tuple[int, int]:
    return sum(bool(f) for f in flags), len(flags)


def _rate(flags: Sequence[bool], threshold: float | None = None) -> tuple[str, bool | None]:
    """A rate's text, and whether its point estimate reaches ``threshold`` (None: every trial must pass)."""
    k, n = _count(flags)
    if n == 0:
        return "n/a (0 trials)", None
    return rate_text(k, n), (k == n if threshold is None else k / n >= threshold)


def _narrow_tests(run: Mapping[str, Any]) -> list[Mapping[str, Any]]:
    """The narrow-path tests of a run, the late obstacle's included (the paper's Test 4 adapts as well)."""
    extra = (run.get("extra") or {}).get("narrow_path")
    if not isinstance(extra, dict):
        return []
    return [t for t in extra.get("tests", []) if isinstance(t, dict)]


def adapted_trials(runs: Mapping[int, Mapping[str, Any]]) -> list[tuple[bool, float, float]]:
    """Every adapted trial (ADAPTED_TRIALS of every test) of every seed.

    Returns:
        (reached, time [s] or nan, the test's speed-limited oracle time [s] or nan) per trial.
    """
    out = []
    for s in sorted(runs):
        for test in _narrow_tests(runs[s]):
            times, ok = test.get("trial_times_s", []), test.get("success", [])
            oracle = test.get("oracle_limited_time_s")
            oracle = math.nan if oracle is None else float(oracle)
            for k in ADAPTED_TRIALS:
                if k <= len(ok):
                    t = times[k - 1] if k <= len(times) and times[k - 1] is not None else math.nan
                    out.append((bool(ok[k - 1]), float(t), oracle))
    return out


def targets(runs: Mapping[int, Mapping[str, Any]]) -> list[Target]:
    """The five targets for one preset's runs (seed -> parsed metrics.json) in one world.

    go_to_person success; find_object success at 30 px; the adapted narrow-path trials reaching the
    person (every one must); those trials within ORACLE_FACTOR of the speed-limited oracle of their
    test (every one must; a trial that did not arrive is not within); the map's coverage of the free
    floor after learning (every run must reach it).
    """
    trials = [t for s in sorted(runs) for t in runs[s].get("trials", [])]
    person = [bool(t.get("success")) for t in trials if t.get("task") == "go_to_person"]
    objects = [bool(t.get("success")) for t in trials if str(t.get("task", "")).startswith("find_object:")]
    adapted = adapted_trials(runs)
    reached = [ok for ok, _, _ in adapted]
    fast = [ok and math.isfinite(t) and math.isfinite(o) and t <= ORACLE_FACTOR * o for ok, t, o in adapted]
    cover = [float(runs[s].get("map", {}).get("coverage", math.nan)) for s in sorted(runs)]
    cover = [c for c in cover if math.isfinite(c)]
    rows = [Target(f"go_to_person >= {PERSON_TARGET:.0%}", *_rate(person, PERSON_TARGET)),
            Target(f"find_object at 30 px >= {OBJECT_TARGET:.0%}", *_rate(objects, OBJECT_TARGET)),
            Target("narrow path: trials 2 and 3 of every test reach the person (all)", *_rate(reached)),
            Target(f"narrow path: trials 2 and 3 within {ORACLE_FACTOR}x of the speed-limited oracle (all)",
                   *_rate(fast))]
    if cover:
        ok = [c >= COVERAGE_TARGET for c in cover]
        text = f"{100 * min(cover):.1f}-{100 * max(cover):.1f} % ({sum(ok)}/{len(ok)} runs >= {COVERAGE_TARGET:.0%})"
        rows.append(Target(f"map coverage >= {COVERAGE_TARGET:.0%} (every run)", text, all(ok)))
    else:
        rows.append(Target(f"map coverage >= {COVERAGE_TARGET:.0%} (every run)", "n/a", None))
    return rows


def targets_table(by_world: Mapping[str, Mapping[str, Mapping[int, Mapping[str, Any]]]]) -> list[str]:
    """Markdown lines: one row per target, one column per world and preset, each cell marked met or not.

    Args:
        by_world: world label -> preset label -> seed -> parsed metrics.json.
    """
    cols = [(w, p) for w in by_world for p in by_world[w] if by_world[w][p]]
    if not cols:
        return []
    figures = {c: targets(by_world[c[0]][c[1]]) for c in cols}
    names = [t.name for t in figures[cols[0]]]
    mark = {True: "met", False: "NOT met", None: "not measured"}
    rows = [[name, *(f"{figures[c][i].text}: **{mark[figures[c][i].met]}**" for c in cols)]
            for i, name in enumerate(names)]
    return markdown_table(["target", *(f"{w}: {p}" for w, p in cols)], rows)

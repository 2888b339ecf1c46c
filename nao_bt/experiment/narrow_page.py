"""The results page's narrow-path section: every test, the late obstacle and the recovery (Figs. 7 and 8B)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from nao_bt.experiment.sweep.tables import markdown_table as _table
from nao_bt.experiment.sweep.tables import mean_text, rate_text
from nao_bt.experiment.sweep.tables import number_text as _fmt
from nao_bt.experiment.targets import ORACLE_FACTOR
from nao_bt.experiment.trial_scoring import PERSON_SUCCESS_M

#: Runs of the page: preset label -> seed -> parsed metrics.json.
Runs = Mapping[str, Mapping[int, Mapping[str, Any]]]


def _extra(run: Mapping[str, Any]) -> dict[str, Any] | None:
    x = (run.get("extra") or {}).get("narrow_path")
    return x if isinstance(x, dict) else None


def _tests(run: Mapping[str, Any]) -> list[Mapping[str, Any]]:
    """A run's tests; a run from before several tests existed has its one test under the top-level keys."""
    x = _extra(run)
    if x is None:
        return []
    if x.get("tests"):
        return [t for t in x["tests"] if isinstance(t, dict)]
    recs = _trial_records(run, 1)
    ok = [bool(r.get("success")) for r in recs]
    times = [float(r.get("time_to_goal", math.nan)) if r.get("success") else math.nan for r in recs]
    return [{"test": 1, "late_obstacle": False, "trial_times_s": times, "success": ok,
             "oracle_time_s": x.get("oracle_time_s"), "oracle_limited_time_s": x.get("oracle_limited_time_s")}]


def _trial_records(run: Mapping[str, Any], number: int) -> list[Mapping[str, Any]]:
    """The scored trials of test ``number`` ("narrow_path" for test 1, "narrow_path:N" for the others)."""
    task = "narrow_path" if number == 1 else f"narrow_path:{number}"
    return [t for t in run.get("trials", []) if t.get("task") == task]


def narrow_cell(t: Mapping[str, Any]) -> str:
    """One narrow-path trial: its time, or how it ended when it did not reach the person; reflex count."""
    flex = f" ({t.get('reflex_activations', 0)})"
    if t.get("success"):
        return _fmt(t.get("time_to_goal", math.nan), ".1f") + flex
    return (f"not reached: {_fmt(t.get('time_to_goal', math.nan), '.0f')} s, "
            f"{_fmt(t.get('final_distance', math.nan))} m left" + flex)


def narrow_section(runs: Runs, presets: Sequence[str]) -> list[str]:
    """Markdown lines: per test and trial the rate of reaching the person and the times, both oracles,
    the late-obstacle test, the recovery of the connections it lowered, and every run's trials."""
    extras = [x for p in presets for s in sorted(runs[p]) if (x := _extra(runs[p][s]))]
    limits = next((x.get("oracle_limits") for x in extras if x.get("oracle_limits")), None)
    lim = "" if not limits else f" ({limits['forward_mps']:.2f} m/s, {limits['turn_rad_s']:.2f} rad/s)"
    late = next((x.get("late_obstacle") for x in extras if x.get("late_obstacle")), None)
    out = ["", "## Narrow path (the paper's Figures 7 and 8B)", "",
           "**Trial selection.** Each test of the world file's `narrow_path` list starts from its start pose with the "
           "person standing at its spot beyond a gap the person walked through while the map was learned but the "
           "robot cannot pass; the map adapts from trial to trial (each test starts from the weights mapping left). "
           + (f"Tests marked `late_obstacle` run last, with `{late}` placed after mapping in a corridor the map "
              "learned; it is then taken away and further trials show the lowered connections recover (Eq. 39). "
              if late else "")
           + f"**Success** as in go_to_person ({PERSON_SUCCESS_M} m). Two shortest-path oracles with ground truth "
           "(the paper's manual control) drive from the same start: with the walk engine's full range (0.10 m/s, "
           "0.60 rad/s) and with the robot's own limits" + lim + ".", ""]
    numbers = sorted({int(t["test"]) for p in presets for s in runs[p] for t in _tests(runs[p][s])})
    if not numbers:
        return out + ["No narrow-path run."]
    rows = []
    for n in numbers:
        per = {p: [t for s in sorted(runs[p]) for t in _tests(runs[p][s]) if int(t["test"]) == n] for p in presets}
        marked = any(t.get("late_obstacle") for ts in per.values() for t in ts)
        name = f"test {n}" + (" (late obstacle)" if marked else "")
        k_max = max((len(t.get("success", [])) for ts in per.values() for t in ts), default=0)
        for k in range(k_max):
            oks = {p: [bool(t["success"][k]) for t in per[p] if len(t.get("success", [])) > k] for p in presets}
            times = {p: [t["trial_times_s"][k] for t in per[p] if len(t.get("trial_times_s", [])) > k
                         and t["trial_times_s"][k] is not None] for p in presets}
            rows.append([f"{name}, trial {k + 1}: reached", *(rate_text(sum(oks[p]), len(oks[p])) for p in presets)])
            rows.append([f"{name}, trial {k + 1}: time of the reached [s]",
                         *(mean_text(times[p], ".1f") for p in presets)])
        for key, what in (("oracle_time_s", "oracle, full range"), ("oracle_limited_time_s", "oracle, robot's limits")):
            rows.append([f"{name}: {what} [s]", *(mean_text((t.get(key) for t in per[p]), ".1f") for p in presets)])
    out += _table(["", *presets], rows)
    out += _recovery(runs, presets)
    out += ["", f"Per run and test: each trial's time, or how it ended when it did not reach the person (the time it "
            f"used and how far from the person it was left); reflex activations in brackets; the ratio column is "
            f"trial 3 over the speed-limited oracle (the target is at most {ORACLE_FACTOR}).", ""]
    width = max((max(len(t.get("success", [])), len(_trial_records(runs[p][s], int(t["test"]))))
                 for p in presets for s in runs[p] for t in _tests(runs[p][s])), default=0)
    body = []
    for p in presets:
        for s in sorted(runs[p]):
            for t in _tests(runs[p][s]):
                n = int(t["test"])
                recs = _trial_records(runs[p][s], n)
                cells = [narrow_cell(r) for r in recs] or [_fmt(x, ".1f") for x in t.get("trial_times_s", [])]
                cells += [""] * max(0, width - len(cells))
                if recs:
                    last = float(recs[-1].get("time_to_goal", math.nan)) if recs[-1].get("success") else math.nan
                else:
                    times = t.get("trial_times_s", [])
                    last = float(times[-1]) if times and times[-1] is not None else math.nan
                oracle = t.get("oracle_limited_time_s")
                ratio = last / float(oracle) if oracle and math.isfinite(last) else math.nan
                body.append([p, str(s), str(n) + (" (late)" if t.get("late_obstacle") else ""), *cells,
                             _fmt(t.get("oracle_time_s"), ".1f"), _fmt(oracle, ".1f"), _fmt(ratio)])
    heads = ["preset", "seed", "test", *(f"trial {k + 1} [s]" for k in range(width)), "oracle [s]",
             "oracle, robot's limits [s]", "last / limited oracle"]
    return out + _table(heads, body)


def _recovery(runs: Runs, presets: Sequence[str]) -> list[str]:
    """The late obstacle's recovery: mean weight of the connections it lowered, after removal and per trial."""
    rows = []
    for p in presets:
        for s in sorted(runs[p]):
            x = _extra(runs[p][s])
            for r in (x or {}).get("recovery", []) or []:
                if not isinstance(r, dict):
                    continue
                w = ", ".join(_fmt(v, ".2f") for v in r.get("mean_weight", []))
                reached = sum(bool(v) for v in r.get("success", []))
                rows.append([p, str(s), str(r.get("test")), str(len(r.get("edges", []))), w or "n/a",
                             f"{reached}/{len(r.get('success', []))}"])
    if not rows:
        return []
    return ["", "Recovery after the late obstacle is taken away (Eq. 39): the mean weight of the connections it "
            "lowered, when it was removed and after each further trial, and how many of those trials reached the "
            "person.", ""] + _table(["preset", "seed", "test", "connections lowered", "mean weight (removed, "
                                     "after each trial)", "recovery trials reached"], rows)

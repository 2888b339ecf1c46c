"""Closed-loop check of a model configuration without the simulator: a point robot steered by SensorimotorMap.plan on a synthetic room map.

    python benchmarks/bench_point_robot.py [--model paper|tuned|FILE.yaml] [--set SECTION.FIELD=VALUE ...]
        [--pairs 30] [--ticks 600] [--seed 1]

The map is learned with the configuration from a 20,000-sample synthetic person walk (bench_model's
person_walk, rng seed 8: straight lines between random waypoints over the 320 x 240 image). Then
``--pairs`` start/goal pairs are drawn among the map's neuron positions, at least 100 px apart, each
with a random start heading. The robot walks 2 px per tick and turns by 0.5 rad per unit of Eq. 26's
command per tick (the set-up of tests/test_sensorimotor_map.py); it reaches the goal when it comes
within sigma = 20 px of it within ``--ticks`` ticks. There are no obstacles (Eqs. 35-39 play no part).
Prints the success rate with its 95 % Wilson interval, the median ticks of the successes against the
straight-line ticks, and the median |O^d - bearing to the goal| over the ticks with a bump.
"""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import replace

import numpy as np
import yaml
from bench_model import person_walk

from nao_bt.experiment.sweep.tables import wilson
from nao_bt.model.config import MapConfig
from nao_bt.model.presets import load_model_config
from nao_bt.model.sensorimotor_map import PersonTarget, SensorimotorMap

ONE = np.array([1.0])
#: Walking step per tick, [px].
STEP_PX = 2.0
#: Heading change per tick per unit of Eq. 26's command, [rad].
TURN_GAIN = 0.5
#: Goal radius, [px].
GOAL_PX = 20.0
#: Smallest start-goal distance, [px].
MIN_PAIR_PX = 100.0


def with_overrides(config: MapConfig, overrides: list[str]) -> MapConfig:
    """The configuration with SECTION.FIELD=VALUE overrides (VALUE parsed as YAML)."""
    for item in overrides:
        key, _, text = item.partition("=")
        section, _, name = key.partition(".")
        sec = getattr(config, section)
        value = yaml.safe_load(text)
        if isinstance(getattr(sec, name), float) and type(value) is int:
            value = float(value)
        config = replace(config, **{section: replace(sec, **{name: value})})
    return config


def run_pairs(smap: SensorimotorMap, pairs: int, ticks: int, seed: int) -> dict[str, float]:
    """Drive the point robot for every pair; success count, median ticks ratio and heading error."""
    rng = np.random.default_rng(seed)
    pos_all = smap.graph.positions()
    ok, ratios, errors = 0, [], []
    for _ in range(pairs):
        while True:
            a, b = rng.choice(len(pos_all), 2, replace=False)
            if np.hypot(*(pos_all[a] - pos_all[b])) >= MIN_PAIR_PX:
                break
        pos, goal = pos_all[a].copy(), pos_all[b].copy()
        ori = float(rng.uniform(-math.pi, math.pi))
        target = PersonTarget(goal[None, :], ONE)
        smap.dnf.reset()
        straight = (np.hypot(*(goal - pos)) - GOAL_PX) / STEP_PX
        for t in range(ticks):
            if np.hypot(*(pos - goal)) < GOAL_PX:
                ok += 1
                ratios.append(t / max(straight, 1.0))
                break
            res = smap.plan((pos[None, :], ONE), target, ori)
            if math.isfinite(res.o_d):
                bearing = math.atan2(goal[0] - pos[0], goal[1] - pos[1])
                errors.append(abs(math.remainder(res.o_d - bearing, 2 * math.pi)))
            ori += TURN_GAIN * res.turn
            pos = pos + STEP_PX * np.array([math.sin(ori), math.cos(ori)])
    return {"ok": ok, "ratio": float(np.median(ratios)) if ratios else math.nan,
            "error_deg": math.degrees(float(np.median(errors))) if errors else math.nan}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", default="tuned", help="paper, tuned or a YAML file")
    ap.add_argument("--set", action="append", default=[], metavar="SECTION.FIELD=VALUE",
                    help="override one field (repeatable), e.g. --set planning.threshold=0.1")
    ap.add_argument("--pairs", type=int, default=30)
    ap.add_argument("--ticks", type=int, default=600)
    ap.add_argument("--seed", type=int, default=1, help="seed of the start/goal pairs and start headings")
    args = ap.parse_args()
    config, label = load_model_config(args.model)
    config = with_overrides(config, args.set)
    t0 = time.perf_counter()
    smap = SensorimotorMap(config)
    smap.learn_trajectory(person_walk(np.random.default_rng(8), 20000))
    out = run_pairs(smap, args.pairs, args.ticks, args.seed)
    lo, hi = wilson(int(out["ok"]), args.pairs)
    print(f"{label} {' '.join(args.set)}: {int(out['ok'])}/{args.pairs} reached "
          f"(95 % {lo:.2f}-{hi:.2f}), median ticks / straight {out['ratio']:.2f}, "
          f"median |O^d - bearing| {out['error_deg']:.0f} deg; map {smap.n_neurons} neurons, "
          f"{time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()

"""Benchmark of one control tick, broken down into world, tracker, tree (model inside), logging; and the whole protocol.

    python benchmarks/bench_tick.py [--world worlds/home.yaml] [--seed 1] [--learn 120] [--map FILE]
                                    [--trials 2] [--explore 60]
    python benchmarks/bench_tick.py --protocol [--quick] [--seed 1] [--no-breakdown]

Ticks mode: learns a map by watching the person (--learn simulated seconds, or loads --map), then
runs go_to_person trials (navigation: ceiling camera at 10 Hz, head frames only when a leaf reads
one, i.e. never) and explore (exploration: head frames as appearance learning reads them), the
viewer off. Every tick of each phase is profiled: the CPU time (time.process_time, one core) of
each part is measured exclusively (a part's time excludes the parts it calls), so the shares add
up to the phase's tick time:

  world: physics     World.tick without its renders and sonars (12 x Nao.step + stepSimulation at 120 Hz, person)
  world: ceiling     the layered ceiling frame (World.render_ceiling)
  world: head        head renders (HeadFrameCache.render), wherever a leaf or the run loop asks
  world: sonar       World.read_sonars
  tracker            CeilingTracker.update
  tree: leaves       BehaviourTree.tick without what it calls below (leaves, py_trees)
  model: plan        SensorimotorMap.plan (reward spreading, Sigma-Pi, DNF)
  model: reflex      Reflex.step
  model: appearance  SensorimotorMap.observe_appearance
  features           FeatureExtractor.extract (SIFT on head frames)
  logging            Session._record (ground truth, the trajectory row)
  session: rest      the rest of Session.tick (blackboard posting, requests)

and prints ms per tick, share, and the real-time factor in CPU time (simulated seconds of the
phase's ticks over their CPU seconds; "incl. experimenter" adds the protocol's own work between
ticks: placing, scoring). Targets: navigation >= 10x, exploration >= 5x.

Protocol mode: the whole default protocol (or --quick) for one seed; prints simulated seconds / CPU
seconds (user + system time of the process and any children, getrusage; target >= 10x), the load
average seen during the run (CPU time grows with the load: other processes share the caches), and
each phase's ms per tick by part (--no-breakdown: without the per-part timers, the total only).
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one core, as the targets are stated (and as sweep cells run)

import argparse
import dataclasses
import functools
import resource
import time
from collections import defaultdict
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import cv2
import py_trees

from nao_bt.experiment.protocol import Protocol, ProtocolConfig
from nao_bt.experiment.session import Session
from nao_bt.model.reflex import Reflex
from nao_bt.model.sensorimotor_map import SensorimotorMap
from nao_bt.paths import HOME_WORLD
from nao_bt.perception.features import FeatureExtractor
from nao_bt.perception.tracker import CeilingTracker
from nao_bt.sim.layers import HeadFrameCache
from nao_bt.sim.loader import load_world
from nao_bt.sim.world import World

#: (class, method, label) of every timed part, in table order.
PARTS: tuple[tuple[type, str, str], ...] = (
    (World, "tick", "world: physics"),
    (World, "render_ceiling", "world: ceiling"),
    (HeadFrameCache, "render", "world: head"),
    (World, "read_sonars", "world: sonar"),
    (CeilingTracker, "update", "tracker"),
    (py_trees.trees.BehaviourTree, "tick", "tree: leaves"),
    (SensorimotorMap, "plan", "model: plan"),
    (Reflex, "step", "model: reflex"),
    (SensorimotorMap, "observe_appearance", "model: appearance"),
    (FeatureExtractor, "extract", "features"),
    (Session, "_record", "logging"),
    (Session, "tick", "session: rest"),
)


class Profiler:
    """Exclusive CPU time per part, per phase, from wrappers around the PARTS methods.

    Attributes:
        times: phase -> label -> exclusive CPU seconds.
        calls: phase -> label -> calls.
        phase: the phase being measured ("" : not measured).
    """

    def __init__(self) -> None:
        self.times: dict[str, dict[str, float]] = defaultdict(lambda: defaultdict(float))
        self.calls: dict[str, dict[str, int]] = defaultdict(lambda: defaultdict(int))
        self.phase = ""
        self.phase_of: Callable[[], str] | None = None  # when set: the phase of each call (overrides phase)
        self._stack: list[float] = []  # CPU time spent in nested timed calls, per open call
        self._saved: list[tuple[type, str, Any]] = []

    def install(self) -> None:
        """Wrap every PARTS method."""
        for cls, name, label in PARTS:
            orig = cls.__dict__[name]
            self._saved.append((cls, name, orig))
            setattr(cls, name, self._timed(orig, label))

    def uninstall(self) -> None:
        """Put the original methods back."""
        for cls, name, orig in reversed(self._saved):
            setattr(cls, name, orig)
        self._saved.clear()

    def _timed(self, fn: Callable[..., Any], label: str) -> Callable[..., Any]:
        @functools.wraps(fn)
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            self._stack.append(0.0)
            t0 = time.process_time()
            try:
                return fn(*args, **kwargs)
            finally:
                spent = time.process_time() - t0
                nested = self._stack.pop()
                if self._stack:
                    self._stack[-1] += spent
                phase = self.phase_of() if self.phase_of is not None else self.phase
                if phase:
                    self.times[phase][label] += spent - nested
                    self.calls[phase][label] += 1
        return wrapper

    @contextmanager
    def measuring(self, phase: str) -> Iterator[None]:
        """Attribute the timed calls inside to ``phase``."""
        self.phase = phase
        try:
            yield
        finally:
            self.phase = ""


def table(name: str, prof: Profiler, sim_s: float, cpu_s: float, target: float) -> None:
    """Print one phase's breakdown: ms per tick and share of the tick; real-time factors."""
    times, calls = prof.times[name], prof.calls[name]
    ticks = max(1, calls["session: rest"])
    tick_s = sum(times.values())
    print(f"\n{name}: {ticks} ticks, {sim_s:.1f} s simulated")
    print(f"  {'part':<20}{'ms/tick':>9}{'share':>8}{'calls/tick':>12}")
    for _, _, label in PARTS:
        if label in times:
            print(f"  {label:<20}{times[label] / ticks * 1e3:>9.2f}{times[label] / tick_s:>8.1%}"
                  f"{calls[label] / ticks:>12.2f}")
    print(f"  {'tick total':<20}{tick_s / ticks * 1e3:>9.2f}")
    rtf, rtf_all = sim_s / max(tick_s, 1e-9), sim_s / max(cpu_s, 1e-9)
    print(f"  real-time factor (CPU): ticks {rtf:.1f}x, incl. experimenter {rtf_all:.1f}x; "
          f"target >= {target:g}x: {'met' if rtf_all >= target else 'NOT met'}")


def ticks_mode(args: argparse.Namespace) -> None:
    """Profile a navigation phase and an exploration phase on a learned map."""
    cfg = load_world(args.world)
    pcfg = ProtocolConfig(learn_time=args.learn, explore_time=args.explore, person_trials=args.trials)
    prof = Profiler()
    prof.install()
    try:
        with World(cfg, seed=args.seed) as world:
            smap = None
            if args.map is not None:
                from nao_bt.model.persistence import load_map

                smap = load_map(args.map)
            session = Session(world, seed=args.seed, sensorimotor_map=smap)
            protocol = Protocol(session, pcfg)
            for phase, run, target in (("watching (learn_map)", protocol.learn_map, 0.0),
                                       ("navigation (go_to_person)", protocol.go_to_person, 10.0),
                                       ("exploration (explore)", protocol.explore, 5.0)):
                if phase.startswith("watching") and smap is not None:
                    continue
                c0 = time.process_time()
                with prof.measuring(phase):
                    run()
                sim = prof.calls[phase]["session: rest"] * cfg.rates.control_period
                table(phase, prof, sim, time.process_time() - c0, target)
                if phase.startswith("watching"):
                    print(f"  (map: {session.map.n_neurons} neurons)")
    finally:
        prof.uninstall()


def cpu_seconds() -> float:
    """User + system CPU time of this process and its finished children, [s] (all threads, any core)."""
    own, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def protocol_mode(args: argparse.Namespace) -> None:
    """Run the whole protocol for one seed; print simulated / CPU seconds and each phase's tick breakdown."""
    cfg = load_world(args.world)
    pcfg = ProtocolConfig()
    if args.quick:  # the same as `python -m nao_bt.run --quick`
        pcfg = ProtocolConfig(learn_time=150.0, explore_time=240.0, person_trials=2, narrow_trials=2,
                              trial_time=120.0, follow_time=30.0)
    prof = Profiler()
    if not args.no_breakdown:
        prof.install()
    loads = [os.getloadavg()[0]]
    try:
        c0, w0 = cpu_seconds(), time.perf_counter()
        with World(cfg, seed=args.seed) as world:
            session = Session(world, seed=args.seed)
            prof.phase_of = lambda: session.phase or "setup"
            Protocol(session, pcfg, on_tick=lambda s: loads.append(os.getloadavg()[0]) if s.world._tick % 600 == 0
                     else None).run()
            sim = world.t
            head = world._head_cache
        cpu, wall = cpu_seconds() - c0, time.perf_counter() - w0
    finally:
        prof.uninstall()
    loads.append(os.getloadavg()[0])
    print(f"protocol{' --quick' if args.quick else ''}, seed {args.seed}, physics {cfg.rates.physics_hz:g} Hz: "
          f"{sim:.0f} s simulated, {cpu:.0f} s CPU, {wall:.0f} s wall (load {min(loads):.1f}-{max(loads):.1f}); "
          f"real-time factor (CPU) {sim / cpu:.1f}x; target >= 10x: {'met' if sim / cpu >= 10 else 'NOT met'}")
    if args.no_breakdown:
        return
    print(f"head frames: {head.rendered} rendered, {head.reused} reused, over {int(round(sim * 10))} ticks")
    labels = [label for _, _, label in PARTS]
    short = {lab: lab.replace("world: ", "").replace("model: ", "").replace("session: rest", "rest")[:8] for lab in labels}
    print("\nms per tick (CPU) by phase (ticks of every phase, the experimenter's settling included):")
    print(f"  {'phase':<15}{'ticks':>6}{'CPU s':>7}{'x real':>7}" + "".join(f"{short[lab]:>9}" for lab in labels))
    for phase, times in prof.times.items():
        ticks = max(1, prof.calls[phase]["session: rest"])
        total = sum(times.values())
        print(f"  {phase:<15}{ticks:>6}{total:>7.0f}{ticks * cfg.rates.control_period / max(total, 1e-9):>7.1f}"
              + "".join(f"{times.get(lab, 0.0) / ticks * 1e3:>9.2f}" for lab in labels))


def main() -> None:
    cv2.setNumThreads(1)  # OpenCV's worker threads add CPU time on the second core and no wall time (measured)
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--world", default=str(HOME_WORLD))
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--learn", type=float, default=120.0, help="simulated seconds watching the person [s]")
    ap.add_argument("--map", default=None, help="a saved map.npz instead of learning one")
    ap.add_argument("--trials", type=int, default=2, help="go_to_person trials")
    ap.add_argument("--explore", type=float, default=60.0, help="simulated seconds of exploration [s]")
    ap.add_argument("--protocol", action="store_true", help="run the whole protocol instead")
    ap.add_argument("--quick", action="store_true", help="with --protocol: the short protocol")
    ap.add_argument("--no-breakdown", action="store_true", help="with --protocol: no per-part timers, total only")
    args = ap.parse_args()
    print(f"bench_tick: {args.world}, seed {args.seed}, load {os.getloadavg()[0]:.1f} "
          f"(CPU time is per process: other processes' turns do not count)")
    protocol_mode(args) if args.protocol else ticks_mode(args)


if __name__ == "__main__":
    main()

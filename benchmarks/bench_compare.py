"""CPU time of the whole protocol for two checkouts, run in alternating slices so that both see the same load.

    python benchmarks/bench_compare.py OTHER_CHECKOUT [--seed 1] [--quick | --tiny] [--slice 100]

On a shared machine the CPU time of a run grows with what else runs (other processes share the caches),
so two runs made one after the other are not comparable. Here the protocol of this checkout and of
OTHER_CHECKOUT (e.g. an exported older commit: `git archive COMMIT | tar -x -C DIR`) run in two child
processes that take turns: each runs --slice control ticks, then waits while the other runs its slice;
only one simulation runs at any time. Each child reports its simulated time and its CPU time
(user + system, getrusage); the parent prints both real-time factors and their ratio.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent.parent

#: The child: the protocol with a turn taken every `slice` ticks (token in on stdin, out on stdout's fd 3).
CHILD = r"""
import json, os, resource, sys
from nao_bt.experiment.protocol import Protocol, ProtocolConfig
from nao_bt.experiment.session import Session
from nao_bt.sim.loader import load_world
from nao_bt.sim.world import World
seed, slice_ticks, world_file = int(sys.argv[1]), int(sys.argv[3]), sys.argv[4]
go, done = os.fdopen(int(sys.argv[5]), "rb", buffering=0), os.fdopen(int(sys.argv[6]), "wb", buffering=0)
def cpu():
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime
pcfg = {"0": ProtocolConfig(),
        "1": ProtocolConfig(learn_time=150.0, explore_time=240.0, person_trials=2, narrow_trials=2, trial_time=120.0,
                            follow_time=30.0),
        "2": ProtocolConfig(learn_time=20.0, explore_time=10.0, person_trials=1, narrow_trials=1, trial_time=10.0,
                            follow_time=5.0)}[sys.argv[2]]
go.read(1)
ticks = [0]
orig = Session.tick
def tick(self, *a, **k):
    ticks[0] += 1
    if ticks[0] % slice_ticks == 0:
        done.write(b"."); go.read(1)
    return orig(self, *a, **k)
Session.tick = tick
c0 = cpu()
with World(load_world(world_file), seed=seed) as world:
    Protocol(Session(world, seed=seed), pcfg).run()
    sim = world.t
done.write(b"!")
print(json.dumps({"sim_s": sim, "cpu_s": cpu() - c0, "physics_hz": world.config.rates.physics_hz}))
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("other", type=Path, help="the other checkout (its worlds/home.yaml and nao_bt are used)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--quick", action="store_true", help="the short protocol (as nao_bt.run --quick)")
    ap.add_argument("--tiny", action="store_true", help="a very short protocol (checks the benchmark itself)")
    ap.add_argument("--slice", type=int, default=100, help="control ticks per turn")
    args = ap.parse_args()
    kids = []
    for root in (HERE, args.other.resolve()):
        go_r, go_w = os.pipe()
        done_r, done_w = os.pipe()
        env = dict(os.environ, PYTHONPATH=str(root))
        proc = subprocess.Popen([sys.executable, "-c", CHILD, str(args.seed), "2" if args.tiny else "1" if args.quick else "0",
                                 str(args.slice), str(root / "worlds" / "home.yaml"), str(go_r), str(done_w)],
                                env=env, cwd=root, pass_fds=(go_r, done_w), stdout=subprocess.PIPE, text=True)
        os.close(go_r)
        os.close(done_w)
        kids.append({"root": root, "proc": proc, "go": go_w, "done": done_r, "running": True})
    while any(k["running"] for k in kids):
        for k in kids:
            if not k["running"]:
                continue
            os.write(k["go"], b".")
            if os.read(k["done"], 1) in (b"!", b""):
                k["running"] = False
    loads = os.getloadavg()
    results = []
    for k in kids:
        out, _ = k["proc"].communicate()
        res = json.loads(out.strip().splitlines()[-1])
        results.append(res)
        print(f"{str(k['root']):<40} physics {res['physics_hz']:g} Hz: {res['sim_s']:.0f} s simulated, "
              f"{res['cpu_s']:.0f} s CPU, real-time factor (CPU) {res['sim_s'] / res['cpu_s']:.2f}x")
    a, b = (r["sim_s"] / r["cpu_s"] for r in results)
    print(f"ratio {a / b:.2f} (this checkout over the other); load average at the end {loads[0]:.1f}")


if __name__ == "__main__":
    main()

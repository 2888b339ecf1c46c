"""Measure the walk engine's cost: microseconds per Nao.step and per physics step with the robot walking."""

from __future__ import annotations

import argparse
import time

import numpy as np
import pybullet as p

from nao_bt.paths import NAO_URDF
from nao_bt.sim.nao import Nao, WalkConfig
from nao_bt.types import Command


def main() -> None:
    """Walk the Nao for a few simulated seconds in a DIRECT client and print the per-step cost."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seconds", type=float, default=10.0, help="simulated time, [s]")
    ap.add_argument("--rate", type=float, default=240.0, help="physics rate, [Hz]")
    args = ap.parse_args()
    dt = 1.0 / args.rate
    c = p.connect(p.DIRECT)
    p.setGravity(0, 0, -9.81, physicsClientId=c)
    p.setTimeStep(dt, physicsClientId=c)
    floor = p.createMultiBody(0, p.createCollisionShape(p.GEOM_PLANE, physicsClientId=c), physicsClientId=c)
    for k in range(4):  # a few static walls around the robot
        a = k * np.pi / 2
        shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=[0.05, 1.0, 0.4], physicsClientId=c)
        p.createMultiBody(0, shape, -1, [0.8 * np.cos(a), 0.8 * np.sin(a), 0.4], p.getQuaternionFromEuler([0, 0, a]),
                          physicsClientId=c)
    t0 = time.perf_counter()
    nao = Nao(c, NAO_URDF, 0.0, 0.0, 0.0, WalkConfig(), np.random.default_rng(0), floor_id=floor)
    t_load = time.perf_counter() - t0
    n = int(args.seconds / dt)
    rng = np.random.default_rng(1)
    t_nao = t_phys = 0.0
    cpu0 = time.process_time()
    for i in range(n):
        if i % int(args.rate) == 0:  # a new command every simulated second
            nao.move_toward(Command(*rng.uniform(-1.0, 1.0, 3)))
        a = time.perf_counter()
        nao.step(dt)
        b = time.perf_counter()
        p.stepSimulation(physicsClientId=c)
        t_phys += time.perf_counter() - b
        t_nao += b - a
    cpu = time.process_time() - cpu0
    print(f"load {t_load * 1e3:.1f} ms; {n} steps at {args.rate:.0f} Hz")
    print(f"CPU time (robust to other load) {cpu / n * 1e6:7.1f} us/step for Nao.step + stepSimulation")
    print(f"wall time: Nao.step        {t_nao / n * 1e6:7.1f} us/step")
    print(f"wall time: stepSimulation  {t_phys / n * 1e6:7.1f} us/step (plane, 4 walls, Nao)")
    print(f"real-time factor of robot + physics alone: {args.seconds / (t_nao + t_phys):.1f}x")
    p.disconnect(c)


if __name__ == "__main__":
    main()

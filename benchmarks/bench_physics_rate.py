"""What the physics rate does to the walk engine: speeds, stopping at a wall, the 25 cm gap, pushing, cost.

    python benchmarks/bench_physics_rate.py [--rates 240 120] [--seeds 0 1 2]

For each physics rate (Hz) the same experiments run in a fresh DIRECT client with a floor plane, as in
tests/test_nao.py, with the default walk engine (actuator and odometry noise on; several seeds):
  speed       forward speed at x = 1 over 4 s after 1 s of acceleration, [m/s] (nominal 0.1)
  turn        turn rate at theta = 1 over 3 s after 1 s, [rad/s] (nominal 0.6)
  wall        torso distance from a static wall's face when driven at it for 8 s, [m] (front 0.11 m ahead)
  gap 25 cm   furthest torso x in front of a 25 cm gap between two static boxes (their near faces at
              x = 0.7 m) over 10 s, [m]: the gap blocks it when this stays below 0.65
  gap 40 cm   torso x after 16 s through a 40 cm gap, [m] (through it beyond 1.3)
  push        displacement of a 30 kg box on the floor after walking into it for 6 s, [m]
  odometry    relative error of the odometry distance after a 4 s walk, [1]
  CPU         CPU time of Nao.step + stepSimulation per simulated second while walking, [ms]
Prints the mean (and range over the seeds) per rate.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
import pybullet as p

from nao_bt.paths import NAO_URDF
from nao_bt.sim.nao import Nao, WalkConfig
from nao_bt.types import Command


class Scene:
    """A DIRECT client at one physics rate with a floor plane; static or heavy boxes; one Nao."""

    def __init__(self, rate: float, seed: int) -> None:
        self.dt = 1.0 / rate
        self.c = p.connect(p.DIRECT)
        p.setGravity(0, 0, -9.81, physicsClientId=self.c)
        p.setTimeStep(self.dt, physicsClientId=self.c)
        self.floor = p.createMultiBody(0, p.createCollisionShape(p.GEOM_PLANE, physicsClientId=self.c),
                                       physicsClientId=self.c)
        self.seed = seed
        self.cpu = 0.0

    def box(self, half: tuple[float, float, float], centre: tuple[float, float, float], mass: float = 0.0) -> int:
        shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=self.c)
        return p.createMultiBody(mass, shape, -1, centre, physicsClientId=self.c)

    def nao(self) -> Nao:
        return Nao(self.c, NAO_URDF, 0.0, 0.0, 0.0, WalkConfig(), np.random.default_rng(self.seed), floor_id=self.floor)

    def run(self, nao: Nao, cmd: Command, seconds: float) -> np.ndarray:
        """Walk; the pose after each step, shape (n, 3)."""
        nao.move_toward(cmd)
        out = np.empty((int(round(seconds / self.dt)), 3))
        for i in range(len(out)):
            t0 = time.process_time()
            nao.step(self.dt)
            p.stepSimulation(physicsClientId=self.c)
            self.cpu += time.process_time() - t0
            out[i] = nao.pose()
        return out

    def close(self) -> None:
        p.disconnect(self.c)


def experiments(rate: float, seed: int) -> dict[str, float]:
    """One seed's figures at one rate."""
    out: dict[str, float] = {}
    s = Scene(rate, seed)
    nao = s.nao()
    s.run(nao, Command(1.0, 0.0, 0.0), 1.0)
    odo0 = nao.odometry()
    poses = s.run(nao, Command(1.0, 0.0, 0.0), 4.0)
    walked = float(np.hypot(*(poses[-1, :2] - poses[0, :2])))
    out["speed"] = walked / 4.0
    odo1 = nao.odometry()
    out["odometry"] = abs(math.hypot(odo1.x - odo0.x, odo1.y - odo0.y) - walked) / walked
    out["CPU"] = s.cpu / 5.0 * 1e3
    s.run(nao, Command(0.0, 0.0, 1.0), 1.0)
    yaw0 = nao.pose()[2]
    poses = s.run(nao, Command(0.0, 0.0, 1.0), 3.0)
    out["turn"] = float(np.sum(np.diff(np.unwrap(np.r_[yaw0, poses[:, 2]])))) / 3.0
    s.close()

    s = Scene(rate, seed)
    s.box((0.1, 1.0, 0.5), (0.6, 0.0, 0.5))
    out["wall"] = 0.5 - float(s.run(s.nao(), Command(1.0, 0.0, 0.0), 8.0)[-1, 0])
    s.close()
    for gap, seconds, key, fn in ((0.25, 10.0, "gap 25 cm", np.max), (0.40, 16.0, "gap 40 cm", lambda a: a[-1])):
        s = Scene(rate, seed)
        for side in (1.0, -1.0):
            s.box((0.3, 0.3, 0.25), (1.0, side * (gap / 2 + 0.3), 0.25))
        out[key] = float(fn(s.run(s.nao(), Command(1.0, 0.0, 0.0), seconds)[:, 0]))
        s.close()
    s = Scene(rate, seed)
    box = s.box((0.2, 0.4, 0.3), (0.5, 0.0, 0.3), mass=30.0)
    s.run(s.nao(), Command(1.0, 0.0, 0.0), 6.0)
    pos, _ = p.getBasePositionAndOrientation(box, physicsClientId=s.c)
    out["push"] = float(np.hypot(pos[0] - 0.5, pos[1]))
    s.close()
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rates", type=float, nargs="+", default=[240.0, 120.0], help="physics rates, [Hz]")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2], help="walk-engine seeds")
    args = ap.parse_args()
    keys = ("speed", "turn", "wall", "gap 25 cm", "gap 40 cm", "push", "odometry", "CPU")
    print(f"{'rate':>6}" + "".join(f"{k:>25}" for k in keys))
    for rate in args.rates:
        rows = [experiments(rate, seed) for seed in args.seeds]
        cells = []
        for k in keys:
            v = np.array([r[k] for r in rows])
            cells.append(f"{v.mean():.4f} ({v.min():.4f}-{v.max():.4f})" if k != "CPU" else f"{v.mean():.0f} ({v.min():.0f}-{v.max():.0f})")
        print(f"{rate:>6.0f}" + "".join(f"{c:>25}" for c in cells))


if __name__ == "__main__":
    main()

"""Benchmark of the whole simulated home: real-time factor of World.tick with and without cameras.

    /work/venv/bin/python benchmarks/bench_world.py [--world worlds/home.yaml] [--seconds 10] [--repeats 2]

Cases (the person walks in all of them; 240 Hz physics, 10 Hz control):
  cameras on     robot walking, ceiling and head camera both at 10 Hz, every head frame read (target >= 3x)
  head unread    robot walking, ceiling at 10 Hz, head frames due but never read (never rendered)
  cameras off    robot walking, no rendering (target >= 20x)
  robot standing cameras on, the robot still (a head frame is reused only if nothing moved at all)
and the cost of the parts: one physics step (Nao.step + stepSimulation), one head render, one
layered ceiling frame and one full ceiling render for comparison.

The real-time factor is simulated time over elapsed time. Both the wall clock and the process's CPU
time are given: on a shared 2-core machine the wall clock also counts other processes' turns, so the
load average is printed too; each case runs --repeats times and the best run is shown.
Aims: >= 3x with cameras, >= 20x without, on one core.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import time
from collections.abc import Callable

import pybullet as p

from nao_bt.paths import HOME_WORLD
from nao_bt.sim.config import WorldConfig
from nao_bt.sim.loader import load_world
from nao_bt.sim.world import World
from nao_bt.types import Command


def cameras(cfg: WorldConfig, on: bool) -> WorldConfig:
    """The world with both cameras switched on or off."""
    return dataclasses.replace(cfg, ceiling=dataclasses.replace(cfg.ceiling, enabled=on),
                               head=dataclasses.replace(cfg.head, enabled=on))


def run(cfg: WorldConfig, seconds: float, walk: bool, seed: int = 1, read_head: bool = True) -> tuple[float, float]:
    """Real-time factors (wall, CPU) of `seconds` simulated seconds after a 1 s warm-up (reading every head frame or none)."""
    with World(cfg, seed) as world:
        hz = cfg.rates.control_hz
        for k in range(int(hz)):
            world.tick(Command(x=0.8 if walk else 0.0))
        wall0, cpu0 = time.perf_counter(), time.process_time()
        ticks = int(round(seconds * hz))
        for k in range(ticks):
            turn = 0.3 if (k // 30) % 2 == 0 else -0.3
            obs = world.tick(Command(x=0.8, theta=turn) if walk else Command())
            if read_head:
                obs.head.get()  # head frames are rendered only when read
        wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    sim = ticks / hz
    return sim / wall, sim / cpu


def per_call(fn: Callable[[], object], n: int) -> float:
    """Mean CPU time of one call, [ms]."""
    fn()
    t = time.process_time()
    for _ in range(n):
        fn()
    return (time.process_time() - t) / n * 1000.0


def while_walking(world: World, fn: Callable[[], object], n: int) -> float:
    """Mean CPU time of one call of fn after each of n ticks of a walking robot (the tick not counted), [ms]."""
    spent = 0.0
    world.set_camera_enabled("ceiling", False)  # fn alone renders each frame
    for k in range(n):
        world.tick(Command(x=0.8, theta=0.3))
        t = time.process_time()
        fn()
        spent += time.process_time() - t
    world.set_camera_enabled("ceiling", True)
    return spent / n * 1000.0


def parts(cfg: WorldConfig) -> dict[str, float]:
    """CPU cost of the parts of a tick, [ms]."""
    with World(cfg, 1) as world:
        for _ in range(10):
            world.tick(Command(x=0.8, theta=0.3))
        dt = 1.0 / cfg.rates.physics_hz

        def physics() -> None:
            world.nao.step(dt)
            p.stepSimulation(physicsClientId=world.client)

        return {
            "physics step (Nao.step + stepSimulation)": per_call(physics, 480),
            "head render": per_call(world.head.render, 20),
            "ceiling frame (layered, robot and person walking)": while_walking(world, world.render_ceiling, 20),
            "ceiling frame (layered, nothing moved)": per_call(world.render_ceiling, 20),
            "ceiling frame (full render)": per_call(world.ceiling.render, 10),
            "sonar read": per_call(world.read_sonars, 100),
        }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--world", default=str(HOME_WORLD))
    parser.add_argument("--seconds", type=float, default=10.0, help="simulated seconds per case, [s]")
    parser.add_argument("--repeats", type=int, default=2, help="runs per case; the best is shown")
    args = parser.parse_args()
    cfg = load_world(args.world)
    print(f"world {cfg.name!r}: physics {cfg.rates.physics_hz:g} Hz, control {cfg.rates.control_hz:g} Hz, "
          f"ceiling {cfg.ceiling.rate_hz:g} Hz, head {cfg.head.rate_hz:g} Hz; "
          f"load average before: {os.getloadavg()[0]:.2f}")
    for name, c, walk, read, aim in (("cameras on, robot walking", cameras(cfg, True), True, True, 3.0),
                                     ("head unread, robot walking", cameras(cfg, True), True, False, None),
                                     ("cameras off, robot walking", cameras(cfg, False), True, False, 20.0),
                                     ("cameras on, robot standing", cameras(cfg, True), False, True, None)):
        runs = [run(c, args.seconds, walk, read_head=read) for _ in range(max(1, args.repeats))]
        wall, cpu = max(r[0] for r in runs), max(r[1] for r in runs)
        target = f"  (aim >= {aim:g}x)" if aim else ""
        print(f"{name:30s} real-time factor {wall:6.2f}x wall, {cpu:6.2f}x CPU{target}")
    for name, ms in parts(cameras(cfg, True)).items():
        print(f"  {name:50s} {ms:7.2f} ms CPU")
    print(f"load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()

"""Time the sensors of nao_bt.sim: ceiling camera, head camera, sonars, person, occupancy paths.

Usage: python benchmarks/bench_render.py [--repeats N]

Prints the median and 90th percentile of wall time and of process CPU time per call in milliseconds
(CPU time is the better figure on a shared machine). The scene is a 6 x 5 m furnished room with a
person and a Nao-sized box. (World.render_ceiling's layered renderer is timed by the world's benchmark.)
"""

from __future__ import annotations

import argparse
import time
from typing import Callable

import numpy as np
import pybullet as p

from nao_bt.sim.cameras import CeilingCamera, CeilingCameraConfig, HeadCamera, HeadCameraConfig
from nao_bt.sim.occupancy import PERSON_CLEARANCE, ROBOT_CLEARANCE, OccupancyConfig, OccupancyGrid, RectFootprint
from nao_bt.sim.mannequin import Person
from nao_bt.sim.person import PersonConfig, PersonWalker
from nao_bt.sim.sonar import Sonars, SonarConfig

ROOM = (6.0, 5.0)
FURNITURE = [  # footprint, height [m], colour
    (RectFootprint(-1.6, 1.9, 2.0, 0.9, 0.0), 0.8, (0.25, 0.45, 0.3)),
    (RectFootprint(-1.6, 0.9, 1.2, 0.6, 0.0), 0.45, (0.55, 0.35, 0.2)),
    (RectFootprint(2.3, 1.8, 0.8, 0.8, 0.3), 0.9, (0.5, 0.2, 0.25)),
    (RectFootprint(2.75, -1.0, 0.45, 1.6, 0.0), 1.8, (0.7, 0.68, 0.6)),
    (RectFootprint(-1.0, -1.3, 1.6, 0.9, 0.0), 0.75, (0.5, 0.33, 0.2)),
    (RectFootprint(-1.0, -0.55, 0.45, 0.45, 0.0), 0.9, (0.4, 0.25, 0.15)),
    (RectFootprint(-1.0, -2.05, 0.45, 0.45, 0.0), 0.9, (0.4, 0.25, 0.15)),
    (RectFootprint(-2.1, -1.3, 0.45, 0.45, 0.0), 0.9, (0.4, 0.25, 0.15)),
]


def _box(cid: int, centre, half, rgb, yaw: float = 0.0) -> int:
    col = p.createCollisionShape(p.GEOM_BOX, halfExtents=list(half), physicsClientId=cid)
    vis = p.createVisualShape(p.GEOM_BOX, halfExtents=list(half), rgbaColor=[*rgb, 1.0], physicsClientId=cid)
    quat = p.getQuaternionFromEuler([0.0, 0.0, yaw])
    return p.createMultiBody(0, col, vis, list(centre), quat, physicsClientId=cid)


def build_scene(cid: int) -> tuple[int, int]:
    """Floor, walls and furniture; returns (floor id, robot stand-in id)."""
    w, d = ROOM
    floor = _box(cid, (0, 0, -0.01), (w / 2, d / 2, 0.01), (0.78, 0.72, 0.62))
    for x, y, hx, hy in [(0, d / 2 + 0.05, w / 2 + 0.1, 0.05), (0, -d / 2 - 0.05, w / 2 + 0.1, 0.05),
                         (w / 2 + 0.05, 0, 0.05, d / 2), (-w / 2 - 0.05, 0, 0.05, d / 2)]:
        _box(cid, (x, y, 1.2), (hx, hy, 1.2), (0.9, 0.9, 0.85))
    for fp, h, rgb in FURNITURE:
        _box(cid, (fp.cx, fp.cy, h / 2), (fp.sx / 2, fp.sy / 2, h / 2), rgb, fp.yaw)
    robot = _box(cid, (0.5, -0.5, 0.29), (0.06, 0.14, 0.29), (0.9, 0.9, 0.9))
    return floor, robot


def timed(name: str, fn: Callable[[], object], repeats: int) -> None:
    fn()  # warm up
    wall, cpu = [], []
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    w, c = np.array(wall) * 1e3, np.array(cpu) * 1e3
    print(f"{name:52s} wall {np.median(w):7.2f} ms (p90 {np.percentile(w, 90):7.2f})   "
          f"cpu {np.median(c):7.2f} ms (p90 {np.percentile(c, 90):7.2f})")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=20, help="calls per figure (default 20)")
    args = ap.parse_args()
    n = args.repeats
    cid = p.connect(p.DIRECT)
    floor, robot = build_scene(cid)
    rects = [f[0] for f in FURNITURE]
    t0 = time.perf_counter()
    pgrid = OccupancyGrid(ROOM, rects, config=OccupancyConfig(0.05, PERSON_CLEARANCE))
    t_grid = time.perf_counter() - t0
    rgrid = OccupancyGrid(ROOM, rects, config=OccupancyConfig(0.05, ROBOT_CLEARANCE))
    rng = np.random.default_rng(0)
    person = Person(cid, pgrid, PersonConfig(), rng, start_xy=np.array([1.0, 0.5]))
    print(f"scene: room {ROOM[0]} x {ROOM[1]} m, {len(FURNITURE)} pieces of furniture, person, robot stand-in")
    print(f"{'occupancy grid build (100 x 120 cells)':52s} wall {t_grid * 1e3:7.2f} ms")

    for model in ("fisheye", "pinhole"):
        cam = CeilingCamera(cid, CeilingCameraConfig(model=model), ROOM)
        print(f"-- {cam!r}")
        timed(f"ceiling {model}: full render (pinhole part)", cam.render_wide, n)
        wide = cam.render_wide()
        if model == "fisheye":
            timed("ceiling fisheye: cv2.remap", lambda: cam.remap(wide), n)
        timed(f"ceiling {model}: full frame", cam.render, n)
    # The fit depends on the room's orientation: a room deeper (y) than wide (x) wastes image width.
    cam = CeilingCamera(cid, CeilingCameraConfig(), (ROOM[1], ROOM[0]))
    print(f"-- {cam!r}  (room {ROOM[1]} x {ROOM[0]} m)")
    timed("ceiling fisheye, room turned 90 deg: full frame", cam.render, n)

    for size in ((320, 240), (160, 120)):
        head = HeadCamera(cid, lambda: (np.array([-2.0, 0.0, 0.52]), np.array([0.0, 0.0, 0.0, 1.0])),
                          HeadCameraConfig(image_size=size))
        timed(f"head camera {size[0]}x{size[1]}", head.render, n)

    def sonar_pose(y: float, yaw: float) -> Callable[[], tuple[np.ndarray, np.ndarray]]:
        q = np.array(p.getQuaternionFromEuler([0.0, 0.0, yaw]))
        return lambda: (np.array([0.55, -0.5 + y, 0.4]), q)

    for rays in (19, 37):
        sonars = Sonars(cid, sonar_pose(0.04, 0.35), sonar_pose(-0.04, -0.35), SonarConfig(rays=rays), rng,
                        ignore_bodies=[robot, floor])
        timed(f"sonars read, 2 x {rays} rays", sonars.read, max(n, 200))
    timed("person step (logic + body), dt 0.1 s", lambda: person.step(0.1), max(n, 200))
    walker = PersonWalker(pgrid, PersonConfig(), np.random.default_rng(1))
    t0 = time.perf_counter()
    for _ in range(3000):
        walker.step(0.1)
    print(f"{'person walker alone, 5 simulated minutes at 10 Hz':52s} wall {(time.perf_counter() - t0) * 1e3:7.2f} ms")
    a, b = np.array([-2.5, -2.0]), np.array([2.0, 2.0])
    timed("robot grid shortest path corner to corner", lambda: rgrid.shortest_path(a, b), n)
    p.disconnect(cid)


if __name__ == "__main__":
    main()

"""Preview a world file: validate it, build it headless, write camera and occupancy pictures, time it.

Usage: ``python -m nao_bt.preview WORLD.yaml --out DIR`` writes DIR/ceiling.png, DIR/head.png and
DIR/occupancy.png and prints the world's dimensions and its real-time factor.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import cv2
import numpy as np

from nao_bt.cli.common import run_main
from nao_bt.errors import ConfigError
from nao_bt.limits import SEED_MAX
from nao_bt.io import atomic_write_bytes
from nao_bt.sim.config import WorldConfig
from nao_bt.sim.loader import load_world
from nao_bt.types import Command

#: Colours of the occupancy picture (RGB).
FREE_BOTH = (255, 255, 255)
FREE_PERSON_ONLY = (255, 200, 60)
BLOCKED = (150, 150, 150)
FOOTPRINT = (40, 40, 40)
ROBOT_START = (220, 0, 0)


def occupancy_picture(robot_free: np.ndarray, person_free: np.ndarray, inside: np.ndarray,
                      start_cell: tuple[int, int], scale: int = 4) -> np.ndarray:
    """Robot and person free space side by side, north up.

    Left panel: the robot's grid. Right panel: the person's grid, with the cells only the person can
    use (e.g. the gap between sofa and tea table) in amber.

    Args:
        robot_free: free cells for the robot, shape (ny, nx), bool, row 0 = south.
        person_free: free cells for the person, same shape.
        inside: cells inside furniture footprints, same shape.
        start_cell: the robot's start cell (ix, iy).
        scale: pixels per cell edge.

    Returns:
        RGB image, shape (ny * scale + 20, 2 * nx * scale + 10, 3), uint8.
    """
    def panel(free: np.ndarray, extra: np.ndarray | None) -> np.ndarray:
        img = np.empty(free.shape + (3,), np.uint8)
        img[:] = BLOCKED
        img[free] = FREE_BOTH
        if extra is not None:
            img[extra] = FREE_PERSON_ONLY
        img[inside] = FOOTPRINT
        return np.repeat(np.repeat(img[::-1], scale, axis=0), scale, axis=1)

    left = panel(robot_free, None)
    ix, iy = start_cell
    cy = (robot_free.shape[0] - 1 - iy) * scale + scale // 2
    cv2.circle(left, (ix * scale + scale // 2, cy), max(3, 2 * scale), ROBOT_START, -1)
    right = panel(person_free, person_free & ~robot_free)
    h = left.shape[0]
    out = np.full((h + 20, 2 * left.shape[1] + 10, 3), 255, np.uint8)
    out[20:, :left.shape[1]] = left
    out[20:, left.shape[1] + 10:] = right
    cv2.putText(out, "robot", (4, 15), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 0), 1, cv2.LINE_AA)
    cv2.putText(out, "person (amber: person only)", (left.shape[1] + 14, 15), cv2.FONT_HERSHEY_SIMPLEX, 0.5,
                (0, 0, 0), 1, cv2.LINE_AA)
    return out


def write_png(path: Path, rgb: np.ndarray) -> None:
    """Write an RGB image as PNG atomically."""
    ok, buf = cv2.imencode(".png", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
    if not ok:
        raise ConfigError(f"{path}: PNG encoding failed")
    atomic_write_bytes(path, buf.tobytes())


def describe(cfg: WorldConfig) -> str:
    """A few lines on the world's size and contents."""
    r = cfg.room
    return "\n".join([
        f"world {cfg.name!r} ({cfg.path})",
        f"room: {r.width:.2f} m x {r.depth:.2f} m, walls {r.wall_height:.2f} m high",
        f"furniture: {len(cfg.furniture)} ({', '.join(f.name for f in cfg.furniture)})",
        f"objects: {len(cfg.objects)} ({', '.join(o.name for o in cfg.objects)})",
        f"robot start: ({cfg.robot.x:.2f}, {cfg.robot.y:.2f}) m, yaw {np.degrees(cfg.robot.yaw):.0f} deg",
        f"rates: physics {cfg.rates.physics_hz:g} Hz, control {cfg.rates.control_hz:g} Hz, "
        f"ceiling {cfg.ceiling.rate_hz:g} Hz, head {cfg.head.rate_hz:g} Hz",
    ])


def measure_speed(world: "object", seconds: float) -> tuple[float, float]:
    """Walk the robot (forward, turning gently) with the person walking and the cameras on.

    Args:
        world: a nao_bt.sim.world.World.
        seconds: simulated time to run, [s].

    Returns:
        (simulated seconds, wall-clock seconds).
    """
    ticks = max(1, int(round(seconds * world.config.rates.control_hz)))  # type: ignore[attr-defined]
    t0 = time.perf_counter()
    for k in range(ticks):
        obs = world.tick(Command(x=0.8, theta=0.3 if (k // 20) % 2 == 0 else -0.3))  # type: ignore[attr-defined]
        obs.head.get()  # head frames are rendered only when read: time them as a leaf reading every one
    wall = time.perf_counter() - t0
    return ticks / world.config.rates.control_hz, wall  # type: ignore[attr-defined]


def main(argv: Sequence[str] | None = None) -> int:
    """Validate, build, draw and time a world; returns the exit code."""
    parser = argparse.ArgumentParser(prog="python -m nao_bt.preview", description=__doc__.splitlines()[0])
    parser.add_argument("world", type=Path, help="world file (YAML)")
    parser.add_argument("--out", type=Path, required=True, help="folder for ceiling.png, head.png, occupancy.png")
    parser.add_argument("--seed", type=int, default=None, help="seed (default: the world file's)")
    parser.add_argument("--seconds", type=float, default=3.0, help="simulated seconds timed, [s]")
    parser.add_argument("--photos", action="store_true",
                        help="also write photos/<object>.png: each object seen from 1 m and 30 deg off its front, "
                             "query images for find_object and fetch_object")
    args = parser.parse_args(argv)
    if not args.seconds > 0:
        raise ConfigError(f"--seconds: expected a positive number, got {args.seconds}")
    if args.seed is not None and not 0 <= args.seed <= SEED_MAX:
        raise ConfigError(f"--seed: expected an integer in [0, {SEED_MAX}], got {args.seed}")
    cfg = load_world(args.world)  # ConfigError -> exit 2 before anything is written
    if args.out.exists() and not args.out.is_dir():
        raise ConfigError(f"--out: {args.out} exists and is not a folder")

    from nao_bt.sim.world import World  # imported late: pybullet only once the file is valid

    print(describe(cfg))
    with World(cfg, cfg.seed if args.seed is None else args.seed) as world:
        ceiling = world.render_ceiling()
        head = world.head.render()
        robot, person = world.occupancy("robot"), world.occupancy("person")
        inside = robot.distance_field <= 0.0
        start = robot.world_to_cell(np.array([[cfg.robot.x, cfg.robot.y]]))[0]
        occ = occupancy_picture(robot.free, person.free, inside, (int(start[0]), int(start[1])))
        print(f"ceiling camera: {world.ceiling!r}")
        print(f"free floor: robot {robot.free_fraction:.0%}, person {person.free_fraction:.0%} "
              f"(clearances {robot.clearance:.2f} m, {person.clearance:.2f} m)")
        photos = {o.name: world.render_object_photo(o.name, distance=1.0, angle_deg=30.0)
                   for o in cfg.objects} if args.photos else {}
        sim, wall = measure_speed(world, args.seconds)
        print(f"speed: {sim:.1f} simulated s in {wall:.2f} s wall = {sim / wall:.2f}x real time "
              f"(person and robot walking, cameras on)")
    args.out.mkdir(parents=True, exist_ok=True)
    for name, img in (("ceiling.png", ceiling), ("head.png", head), ("occupancy.png", occ)):
        write_png(args.out / name, img)
        print(f"wrote {args.out / name}")
    if photos:
        (args.out / "photos").mkdir(exist_ok=True)
        for name, img in photos.items():
            write_png(args.out / "photos" / f"{name}.png", img)
        print(f"wrote {len(photos)} object photos to {args.out / 'photos'}")
    return 0


def cli() -> None:
    """Console-script entry point (nao-bt-preview)."""
    sys.exit(run_main(main))


if __name__ == "__main__":
    cli()

"""Show a saved map (and the room) in the browser without running the simulation: ``python -m nao_bt.view MAP.npz``."""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from nao_bt.cli.common import run_main
from nao_bt.conventions import IMAGE_HEIGHT, IMAGE_WIDTH
from nao_bt.errors import ConfigError

PixelToFloor = Callable[[np.ndarray], np.ndarray]

#: Without a world, pixels are laid on the floor at this scale (320 px = 6.4 m), [m/px].
FALLBACK_M_PER_PX: float = 0.02


def linear_pixel_to_floor(m_per_px: float) -> PixelToFloor:
    """A linear stand-in for the ceiling camera: image centre at the origin, +x east, +y (down) south.

    Args:
        m_per_px: floor metres per pixel, [m/px].

    Returns:
        A function mapping pixels (n, 2) to floor positions (n, 2), [m].
    """
    centre = np.array([(IMAGE_WIDTH - 1) / 2.0, (IMAGE_HEIGHT - 1) / 2.0])

    def to_floor(uv: np.ndarray) -> np.ndarray:
        d = (np.asarray(uv, float).reshape(-1, 2) - centre) * m_per_px
        return np.column_stack([d[:, 0], -d[:, 1]])

    return to_floor


def floor_mapping(world: Any) -> tuple[PixelToFloor, str]:
    """How map pixels are placed on the floor: the world's ceiling-camera model, or a linear fallback.

    Args:
        world: a nao_bt.sim.config.WorldConfig, or None.

    Returns:
        (pixel -> floor function, a one-line note saying which mapping is used).
    """
    if world is not None:
        try:
            from nao_bt.sim.cameras import CeilingCamera, CeilingCameraConfig  # its pure model; no physics client

            cfg = world.ceiling.config
            if not isinstance(cfg, CeilingCameraConfig):
                cfg = CeilingCameraConfig()
            cam = CeilingCamera(-1, cfg, (world.room.width, world.room.depth))
            return cam.pixel_to_floor, f"pixels placed with the world's ceiling camera ({cfg.model}, {cfg.height} m)"
        except ImportError:
            pass
        scale = 1.02 * max(world.room.width / IMAGE_WIDTH, world.room.depth / IMAGE_HEIGHT)
        return (linear_pixel_to_floor(scale),
                f"nao_bt.sim.cameras not importable: pixels placed linearly at {100 * scale:.2f} cm/px (approximate)")
    return (linear_pixel_to_floor(FALLBACK_M_PER_PX),
            f"no --world: pixels placed linearly at {100 * FALLBACK_M_PER_PX:.0f} cm/px (approximate; pass --world "
            "for the ceiling camera's model)")


def map_frame(smap: Any, to_floor: PixelToFloor) -> tuple[Any, int]:
    """A VizFrame of a SensorimotorMap's neurons and edges placed on the floor.

    Args:
        smap: the map (its graph gives positions in pixels, edges and weights c).
        to_floor: pixel -> floor mapping.

    Returns:
        (the frame, neurons dropped because the camera model cannot place them on the floor).
    """
    from nao_bt.viz.frame import VizFrame, place_on_floor

    g = smap.graph
    px = np.asarray(g.positions(), float).reshape(-1, 2)
    c = np.asarray(g.weights(), float).reshape(-1)
    xy, edges, _, (c,) = place_on_floor(px, to_floor, g.edges(), edge_values=[c])
    frame = VizFrame(t=0.0, map_nodes_xy=xy, map_edges=edges, map_weights=c, map_version=1)
    return frame, len(px) - len(xy)


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    """The command line."""
    ap = argparse.ArgumentParser(prog="python -m nao_bt.view", description=__doc__)
    ap.add_argument("map", type=Path, help="a map saved by the run (.npz)")
    ap.add_argument("--world", type=Path, default=None, help="world file: draws the room and uses its ceiling camera")
    ap.add_argument("--host", default="127.0.0.1", help="address the viewer binds to (default 127.0.0.1)")
    ap.add_argument("--html", type=Path, default=None,
                    help="write a self-contained page to this file instead of serving (add --serve to do both)")
    ap.add_argument("--serve", action="store_true", help="serve the live page even with --html")
    ap.add_argument("--seconds", type=float, default=None, help="serve this long, then exit (default: until Ctrl-C)")
    return ap.parse_args(argv)


def main(argv: Sequence[str] | None = None) -> int:
    """Load the map (and world), then write a page and/or serve the live view.

    Returns:
        0 on success (bad input raises NaoBtError, turned into exit code 2 by run_main).
    """
    args = parse_args(argv)
    from nao_bt.model.persistence import load_map

    smap = load_map(args.map)
    world = None
    if args.world is not None:
        from nao_bt.sim.loader import load_world

        world = load_world(args.world)
    to_floor, note = floor_mapping(world)
    frame, dropped = map_frame(smap, to_floor)
    m, e = len(frame.map_nodes_xy), len(frame.map_edges)
    mean_c = float(frame.map_weights.mean()) if e else float("nan")
    print(f"map {args.map}: {m} neurons, {e} edges (mean weight c {mean_c:.2f}); {note}")
    if dropped:
        print(f"note: {dropped} neurons lie outside the camera model's floor and are not drawn")
    if args.html is not None:
        from nao_bt.viz.record import Recorder

        rec = Recorder(world, urdf_path=None)
        rec.update(frame)
        size = rec.save(args.html, title=f"nao_bt map {args.map.name}")
        print(f"wrote {args.html} ({size / 1e6:.1f} MB)")
        if not args.serve:
            return 0
    if args.seconds is not None and args.seconds < 0:
        raise ConfigError(f"--seconds: expected a duration >= 0, got {args.seconds}")
    from nao_bt.viz.viewer import Viewer

    viewer = Viewer(world, urdf_path=None, host=args.host, realtime=False)
    try:
        viewer.update(frame)
        viewer.flush()
        if args.seconds is not None:
            time.sleep(args.seconds)
        else:
            print("serving; press Ctrl-C to stop", flush=True)
            while True:
                time.sleep(3600)
    finally:
        viewer.close()
    return 0


def cli() -> None:
    """Console-script entry point (nao-bt-view)."""
    sys.exit(run_main(main))


if __name__ == "__main__":
    cli()

"""Benchmark of head-camera appearance features: extraction cost, matching cost on a 300-neuron map, object finding.

1. Extraction: SIFT and ORB on head-camera renders from random free poses of worlds/home.yaml.
2. Matching one query against every neuron (Eq. 28) with the model's numpy matcher, the exact OpenCV
   matcher (cv2.BFMatcher per set) and the FLANN matcher (index cold = built in the call, warm = reused),
   on two memories of 300 neurons:
     realistic  the rendered views spread over the neurons (each view stored at up to 3 neurons, with noise),
                deduplicated by the memory as a walk would;
     full       every neuron at its descriptor budget (640 = 10 sets of 64) with random descriptors.
3. Object finding: every object is seen from 2-3 poses next to it (stored at its own neuron) among the
   random views; a photo from a new viewpoint (World.render_object_photo) is matched; success when the
   object's neuron scores highest (as in the paper's Fig. 6B), for SIFT and ORB, with and without RANSAC.

Run: /work/venv/bin/python benchmarks/bench_features.py [--views 120] [--repeats 5] [--seed 0]
"""

from __future__ import annotations

import argparse
import math
import os
import time
from dataclasses import replace

import numpy as np

from nao_bt.model.appearance import AppearanceMemory
from nao_bt.model.descriptors import FeatureSet, numpy_matcher
from nao_bt.paths import WORLDS_DIR
from nao_bt.perception.features import (
    FeatureConfig,
    FeatureExtractor,
    FlannSetMatcher,
    OpenCVSetMatcher,
    score_memory,
)
from nao_bt.sim.loader import load_world
from nao_bt.sim.world import World
from nao_bt.types import STOP

N_NEURONS = 300

# Poses in front of each object (x, y [m], yaw [deg]) from which the robot sees it. The query is a photo
# from another viewpoint: 25 deg around the object from its front, at 0.8 times the first pose's
# distance, 0.6 m high (World.render_object_photo moves it to the nearest free direction if needed).
VIEWS = {
    "book": [(-0.85, 0.85, 90), (-1.05, 0.9, 75), (-0.6, 0.9, 105)],
    "bottle": [(-0.3, 0.85, 90), (-0.1, 0.9, 105), (-0.5, 0.9, 75)],
    "cup": [(1.0, 2.55, 0), (1.05, 2.3, 25)],
    "plant": [(1.5, 2.3, 20), (1.6, 2.0, 45)],
    "picture": [(1.8, 0.3, 0), (1.8, 0.0, 20), (1.8, 0.6, -20)],
    "docking_station": [(1.6, -1.2, 0), (1.7, -0.9, -25)],
}
PHOTO_TURN_DEG = 25.0  # [deg]
PHOTO_DISTANCE = 0.8  # [1] of the first view's distance
PHOTO_HEIGHT = 0.6  # [m]
HFOV_DEG = 60.9  # head camera, [deg]


def photo_pose(world: World, name: str) -> tuple[float, float]:
    """Distance [m] and direction from the object's front [deg] of the query photo (World picks a free one)."""
    ox, oy, _ = world.object_position(name)
    x, y, _ = VIEWS[name][0]
    return PHOTO_DISTANCE * math.hypot(x - ox, y - oy), PHOTO_TURN_DEG


def sees(world: World, pose: tuple[float, float, float], name: str, max_range: float = 2.5) -> bool:
    """Whether an object lies in the head camera's horizontal field of view within range (no occlusion test)."""
    ox, oy, _ = world.object_position(name)
    x, y, yaw = pose
    bearing = math.degrees(math.atan2(oy - y, ox - x)) - yaw
    bearing = (bearing + 180.0) % 360.0 - 180.0
    return abs(bearing) <= HFOV_DEG / 2 and math.hypot(ox - x, oy - y) <= max_range


def _world(seed: int) -> World:
    cfg = load_world(WORLDS_DIR / "home.yaml")
    cfg = replace(cfg, person=replace(cfg.person, enabled=False), ceiling=replace(cfg.ceiling, enabled=False))
    return World(cfg, seed=seed)


def head_view(world: World, x: float, y: float, yaw_deg: float) -> np.ndarray:
    world.teleport_robot(x, y, math.radians(yaw_deg))
    world.tick(STOP)
    return world.head.render()


def render_views(world: World, n: int, rng: np.random.Generator) -> tuple[list[np.ndarray], list[tuple]]:
    grid = world.occupancy("robot")
    out, poses = [], []
    for _ in range(n):
        x, y = grid.random_free_point(rng)
        pose = (float(x), float(y), float(rng.uniform(-180, 180)))
        out.append(head_view(world, *pose))
        poses.append(pose)
    return out, poses


def _timed(fn, repeats: int) -> tuple[float, object]:
    best, out = np.inf, None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return 1e3 * best, out


def noisy(fs: FeatureSet, rng: np.random.Generator) -> FeatureSet:
    if fs.kind == "orb":
        flips = (rng.random(fs.descriptors.shape) < 0.02).astype(np.uint8) << rng.integers(
            0, 8, fs.descriptors.shape, dtype=np.uint8)
        return FeatureSet(fs.keypoints, fs.descriptors ^ flips, "orb")
    return FeatureSet(fs.keypoints, fs.descriptors + rng.normal(0, 3, fs.descriptors.shape).astype(np.float32), "sift")


def realistic_memory(sets: list[FeatureSet], rng: np.random.Generator) -> AppearanceMemory:
    mem = AppearanceMemory()
    for fs in sets:
        for neuron in rng.choice(N_NEURONS, size=3, replace=False):
            mem.add(int(neuron), noisy(fs, rng))
    return mem


def full_memory(kind: str, rng: np.random.Generator) -> AppearanceMemory:
    mem = AppearanceMemory()
    for neuron in range(N_NEURONS):
        for _ in range(10):
            kp = (rng.random((64, 2)) * [320, 240]).astype(np.float32)
            if kind == "orb":
                d = rng.integers(0, 256, (64, 32), dtype=np.uint8)
            else:
                d = (rng.random((64, 128)) * 100).astype(np.float32)
            mem.add(neuron, FeatureSet(kp, d, kind))
    return mem


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--views", type=int, default=120)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    world = _world(args.seed)
    try:
        t0 = time.perf_counter()
        views, poses = render_views(world, args.views, rng)
        seen_by = {name: [sees(world, pose, name) for pose in poses] for name in VIEWS}
        object_views = {name: [head_view(world, *p) for p in ps] for name, ps in VIEWS.items()}
        photos = {}
        for name in VIEWS:
            dist, ang = photo_pose(world, name)
            photos[name] = world.render_object_photo(name, distance=dist, angle_deg=ang, height=PHOTO_HEIGHT)
        print(f"rendered {len(views)} random head views, {sum(map(len, object_views.values()))} object views and "
              f"{len(photos)} photos in {time.perf_counter() - t0:.0f} s")
    finally:
        world.close()

    print(f"\n1. extraction per 320 x 240 head image (best of {args.repeats}), keypoints kept (of n_features = 64)")
    extractors = {k: FeatureExtractor(FeatureConfig(kind=k)) for k in ("sift", "orb")}
    feats: dict[str, list[FeatureSet]] = {}
    for kind, ext in extractors.items():
        ms = [_timed(lambda v=v: ext.extract(v), args.repeats)[0] for v in views[:20]]
        feats[kind] = [ext.extract(v) for v in views]
        n = np.array([len(f) for f in feats[kind]])
        print(f"   {kind}: {np.median(ms):.1f} ms median; keypoints median {np.median(n):.0f}, "
              f"min {n.min()}, views with < 5 keypoints {np.mean(n < 5):.0%}")

    print(f"\n2. matching one query against all {N_NEURONS} neurons (best of {args.repeats})")
    for kind in ("sift", "orb"):
        for label, mem in (("realistic", realistic_memory(feats[kind], rng)), ("full", full_memory(kind, rng))):
            query = next(f for f in feats[kind][::-1] if len(f) >= 32)
            flann = FlannSetMatcher()
            row = {}
            row["numpy"] = _timed(lambda: score_memory(mem, query, N_NEURONS, matcher=numpy_matcher), args.repeats)
            if label == "realistic":
                row["opencv exact"] = _timed(lambda: score_memory(mem, query, N_NEURONS, matcher=OpenCVSetMatcher()),
                                             1)
            row["flann cold"] = _timed(lambda: score_memory(mem, query, N_NEURONS, matcher=FlannSetMatcher()), 1)
            score_memory(mem, query, N_NEURONS, matcher=flann)
            row["flann warm"] = _timed(lambda: score_memory(mem, query, N_NEURONS, matcher=flann), args.repeats)
            cfg = FeatureConfig(kind=kind, geometric_verification=True)
            row["flann warm + RANSAC top 10"] = _timed(
                lambda: score_memory(mem, query, N_NEURONS, cfg, matcher=flann), args.repeats)
            ref = row["numpy"][1].scores
            agree = {k: (np.argmax(v[1].scores) == np.argmax(ref)) for k, v in row.items() if "RANSAC" not in k}
            print(f"   {kind} {label}: {mem.n_sets} sets, {mem.n_descriptors()} descriptors")
            for k, (ms, _) in row.items():
                same = "" if k not in agree else ("  (same best neuron as numpy)" if agree[k] else "  (best differs)")
                print(f"      {k:28s} {ms:8.1f} ms{same}")

    print("\n3. finding an object from a photo taken from a new viewpoint: found when the best-scoring neuron"
          " holds a view of it\n   (its own neuron, or a random view with the object in the field of view)")
    for kind in ("sift", "orb"):
        for verify in (False, True):
            cfg = FeatureConfig(kind=kind, geometric_verification=verify)
            ext = FeatureExtractor(cfg)
            mem = AppearanceMemory()
            names = list(VIEWS)
            sees_it = {name: {i} for i, name in enumerate(names)}
            for k, v in enumerate(views):  # random views at neurons len(names)..N-1, one each
                neuron = len(names) + k
                mem.add(neuron, ext.extract(v))
                for name in names:
                    if seen_by[name][k]:
                        sees_it[name].add(neuron)
            for i, name in enumerate(names):
                for v in object_views[name]:
                    mem.add(i, ext.extract(v))
            hits = []
            for i, name in enumerate(names):
                res = score_memory(mem, ext.extract(photos[name]), N_NEURONS, cfg)
                best = res.best()
                rank = int((res.scores > res.scores[i]).sum()) + 1
                hits.append(f"{name}: " + ("no match" if res.no_match else
                                           "ok" if best in sees_it[name] else f"no (own neuron ranks {rank})"))
            ok = sum(h.endswith("ok") for h in hits)
            print(f"   {kind}{' + RANSAC' if verify else ''}: {ok}/{len(names)} found  ({'; '.join(hits)})")
    print(f"\n(load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores)")


if __name__ == "__main__":
    main()

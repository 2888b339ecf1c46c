"""Benchmark of exploring for appearance and finding objects from a photo (Eqs. 13, 28-30; the paper's Figure 6B).

For each seed: the real explore phase (trees/explore.xml through Protocol.explore, PyBullet DIRECT) on a
saved map, recording every head-camera view the robot's LearnAppearance extracted together with the
robot's position estimate and heading O^p at that moment. Then, for every object of the world, photos
from new viewpoints (World.render_object_photo, distance 0.5-1.0 m, -40..40 deg off the object's front,
as Protocol.find_object shows them) are matched against appearance memories built from the *same* views:

  tree     the memory the explore tree itself stored (assign as in trees/explore.xml);
  robot    every view at the robot's own neuron (the paper's Eq. 13);
  gaze20 / gaze40 / gaze60   every view at the neuron 20/40/60 px ahead along O^p (our extension);

each scored with Lowe's test across places (matching.place_match_scores, what SetTargetObject uses)
and, for the tree's memory, with the per-set test (matching.match_scores, the earlier Eq. 28).
The target node is the neuron with the highest initial reward (Eqs. 29-30); success is the paper's:
the target node lies within 30 px of the object's floor point in the ceiling image. Also printed: the
best score and the best score of any neuron within 30 px of the object (is the failure in matching
or in anchoring?), and the walking explore's figures (time, views, neurons with appearance).

Run: /work/venv/bin/python benchmarks/bench_find_object.py --map MAP.npz [--seeds 1 2 3] [--photos 5]
     [--explore-time 400] [--out DIR]   (MAP.npz: a learned map, e.g. from
     python -m nao_bt.run worlds/home.yaml --task learn_map --time 240 --out DIR)
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np
import py_trees

from nao_bt.experiment.protocol import Protocol, ProtocolConfig
from nao_bt.experiment.session import Session
from nao_bt.experiment.trial_scoring import OBJECT_NODE_RADIUS_PX
from nao_bt.model.appearance import AppearanceMemory
from nao_bt.model.descriptors import FeatureSet
from nao_bt.model.matching import match_scores, place_match_scores
from nao_bt.model.persistence import load_map, save_map
from nao_bt.model.reward import initial_reward
from nao_bt.sim.loader import load_world
from nao_bt.sim.world import World

GAZES: tuple[float, ...] = (20.0, 40.0, 60.0)  # [px]


class RecordingExtractor:
    """Wraps the session's feature extractor and keeps (robot position, O^p, features) of every extraction."""

    def __init__(self, inner: Any) -> None:
        self.inner = inner
        self.views: list[tuple[np.ndarray, float, FeatureSet]] = []

    def extract(self, image: np.ndarray) -> FeatureSet:
        """Extract features and remember where the robot was."""
        f = self.inner.extract(image)
        est = py_trees.blackboard.Blackboard.get("/nao/estimate")
        if est is not None and len(est.robot) > 0:
            self.views.append((est.robot.best().copy(), float(est.robot_orientation), f))
        return f

    def __getattr__(self, name: str) -> Any:
        return getattr(self.inner, name)


def build_memory(views: list, positions: np.ndarray, gaze_px: float, config: Any) -> AppearanceMemory:
    """A memory with every view at the neuron nearest the robot (gaze 0) or the point gaze_px ahead."""
    mem = AppearanceMemory(config=config)
    for xy, heading, f in views:
        if gaze_px > 0.0:
            if not math.isfinite(heading):
                continue
            xy = xy + gaze_px * np.array([math.sin(heading), math.cos(heading)])
        mem.add(int(np.argmin(np.hypot(*(positions - xy).T))), f)
    return mem


def target_error(m: np.ndarray, positions: np.ndarray, obj_px: np.ndarray, planning: Any) -> tuple[float, float, float]:
    """(target node error [px], best score, best score within 30 px of the object); error inf if no match."""
    near = np.hypot(*(positions - obj_px).T) <= OBJECT_NODE_RADIUS_PX
    best_near = float(m[near].max()) if near.any() else 0.0
    if not np.any(m > 0):
        return math.inf, 0.0, best_near
    node = int(np.argmax(initial_reward(m, planning)))
    return float(np.hypot(*(positions[node] - obj_px))), float(m.max()), best_near


def events_of(session: Session) -> list[dict[str, Any]]:
    """The run's events so far (a copy)."""
    return list(session.log.events)


def run_seed(seed: int, args: argparse.Namespace) -> dict[str, Any]:
    """Explore on one seed, then score every memory variant on photos of every object."""
    world = World(load_world(args.world), seed=seed)
    try:
        session = Session(world, seed=seed, sensorimotor_map=load_map(args.map))
        rec = RecordingExtractor(session.extractor)
        session.extractor = rec
        protocol = Protocol(session, ProtocolConfig(explore_time=args.explore_time))
        wall = time.perf_counter()
        t0 = world.t
        protocol.explore()
        wall = time.perf_counter() - wall
        smap = session.map
        if args.out is not None:
            save_map(args.out / f"explored_seed{seed}.npz", smap)
        pos = smap.graph.positions()
        cfg, planning = smap.config.appearance, smap.config.planning
        mems = {"tree": smap.appearance, "robot": build_memory(rec.views, pos, 0.0, cfg)}
        for g in GAZES:
            mems[f"gaze{g:.0f}"] = build_memory(rec.views, pos, g, cfg)
        looked = sum(1 for e in session.log.events if e.get("event") == "looked_around")
        rows = session.log.rows
        path = [[round(r[0], 1), round(r[2], 3), round(r[3], 3)] for r in rows[::10]]
        kinds = ("target", "looked_around", "explore_done", "reflex_on", "appearance_learned")
        explore_events = [e for e in events_of(session) if e.get("event") in kinds]
        explore = {"sim_s": round(world.t - t0, 1), "wall_s": round(wall, 1), "views_extracted": len(rec.views),
                   "look_arounds": looked,
                   "sets": {k: v.n_sets for k, v in mems.items()},
                   "neurons_with_appearance": {k: int(v.neurons_with_appearance(len(pos)).sum())
                                               for k, v in mems.items()},
                   "neurons": len(pos)}
        rng = np.random.default_rng(1000 + seed)
        res: dict[str, dict[str, list]] = {}
        for name in world.object_names:
            obj_px = world.ceiling.floor_to_pixel(np.array(world.object_position(name)[:2]).reshape(1, 2))[0]
            for _ in range(args.photos):
                photo = world.render_object_photo(name, distance=float(rng.uniform(0.5, 1.0)),
                                                  angle_deg=float(rng.uniform(-40.0, 40.0)))
                q = session.extractor.inner.extract(photo)
                for k, mem in mems.items():
                    m = place_match_scores(mem, q, pos, cfg.place_radius, cfg.ratio)
                    res.setdefault(k, {}).setdefault(name, []).append(target_error(m, pos, obj_px, planning))
                m = match_scores(smap.appearance, q, len(pos), cfg.ratio)
                res.setdefault("tree/per-set", {}).setdefault(name, []).append(target_error(m, pos, obj_px, planning))
        return {"seed": seed, "explore": explore, "results": res, "path": path, "events": explore_events}
    finally:
        world.close()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--world", default="worlds/home.yaml")
    ap.add_argument("--map", required=True, type=Path, help="learned map (.npz)")
    ap.add_argument("--seeds", type=int, nargs="+", default=[1])
    ap.add_argument("--photos", type=int, default=5, help="photos per object and seed")
    ap.add_argument("--explore-time", type=float, default=400.0, help="explore budget, [s] simulated")
    ap.add_argument("--out", type=Path, default=None, help="folder for explored maps and results.json")
    args = ap.parse_args()
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
    runs = []
    for seed in args.seeds:
        r = run_seed(seed, args)
        runs.append(r)
        print(f"seed {seed}: explore {json.dumps(r['explore'])}", flush=True)
        if args.out is not None:
            (args.out / f"seed{seed}.json").write_text(json.dumps(r, default=float))
    names = list(runs[0]["results"]["tree"])
    print(f"\nsuccess (target node within {OBJECT_NODE_RADIUS_PX:.0f} px), {len(runs)} seed(s) x {args.photos} photos")
    print(f"{'memory':13s} " + " ".join(f"{n[:10]:>10s}" for n in names) + "      all")
    for k in runs[0]["results"]:
        cells, tot, cnt = [], 0, 0
        for n in names:
            errs = [e for r in runs for e, _, _ in r["results"][k][n]]
            ok = sum(e <= OBJECT_NODE_RADIUS_PX for e in errs)
            tot, cnt = tot + ok, cnt + len(errs)
            cells.append(f"{100 * ok / len(errs):9.0f}%")
        print(f"{k:13s} " + " ".join(cells) + f"  {100 * tot / cnt:6.0f}%")
    print("\nper object, tree memory: median target node error [px], median best score, median best score within 30 px")
    for n in names:
        rows = [x for r in runs for x in r["results"]["tree"][n]]
        e, b, bn = (np.median([x[i] for x in rows]) for i in range(3))
        print(f"  {n:16s} error {e:6.1f}  best {b:.3f}  near {bn:.3f}")
    if args.out is not None:
        (args.out / "results.json").write_text(json.dumps(runs, indent=1, default=float))


if __name__ == "__main__":
    main()

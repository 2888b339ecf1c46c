"""Benchmark of the appearance memory: storing views (Eq. 13) and matching a query to all neurons (Eq. 28).

Random descriptors of realistic sizes (SIFT: about 70 float32 x 128 per 320 x 240 image; ORB: 32-byte
binary). Three cases at 300 neurons:
  realistic  each neuron sees a few distinct views again and again (noisy repeats, deduplicated);
  worst      every view is new: the per-neuron descriptor budget is full everywhere;
  uncapped   the paper's buffer as is, 64 sets of 70 descriptors per neuron, measured on a tenth of
             the neurons and scaled by 10 (the whole would need about 0.7 GB).

Run: /work/venv/bin/python benchmarks/bench_appearance.py [--neurons 300] [--repeats 7]
(matrix products use OpenBLAS threads; on a busy 2-core machine OPENBLAS_NUM_THREADS=1 is steadier)
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from nao_bt.model.appearance import AppearanceConfig, AppearanceMemory
from nao_bt.model.descriptors import FeatureSet
from nao_bt.model.matching import match_scores


def random_view(rng: np.random.Generator, kind: str, n: int) -> FeatureSet:
    """A new random view with n keypoints."""
    kp = (rng.random((n, 2)) * [320, 240]).astype(np.float32)
    if kind == "orb":
        return FeatureSet(kp, rng.integers(0, 256, (n, 32), dtype=np.uint8), "orb")
    return FeatureSet(kp, (rng.random((n, 128)) * 100).astype(np.float32), "sift")


def seen_again(rng: np.random.Generator, fs: FeatureSet) -> FeatureSet:
    """The same view from nearly the same pose: noise, and a few keypoints lost."""
    keep = rng.random(len(fs)) > 0.1
    if fs.kind == "orb":
        bit = rng.integers(0, 8, fs.descriptors.shape, dtype=np.uint8)
        flips = (rng.random(fs.descriptors.shape) < 0.03).astype(np.uint8) << bit
        d = fs.descriptors ^ flips
    else:
        d = fs.descriptors + rng.normal(0, 4, fs.descriptors.shape).astype(np.float32)
    return FeatureSet(fs.keypoints[keep], d[keep], fs.kind)


def time_match(mem: AppearanceMemory, query: FeatureSet, n: int, repeats: int) -> str:
    """Median and fastest time of match_scores over all neurons, as text in ms."""
    match_scores(mem, query, n)
    ts = []
    for _ in range(repeats):
        t = time.perf_counter()
        match_scores(mem, query, n)
        ts.append(time.perf_counter() - t)
    return f"{np.median(ts) * 1e3:.1f} ms (fastest {min(ts) * 1e3:.1f})"


def filled(
    rng: np.random.Generator, kind: str, neurons: int, sets: int, per_set: int, cfg: AppearanceConfig
) -> AppearanceMemory:
    """A memory with ``sets`` new views of ``per_set`` descriptors at every neuron (built directly)."""
    dim, dt = (32, np.uint8) if kind == "orb" else (128, np.float32)
    total = neurons * sets * per_set
    if kind == "orb":
        desc = rng.integers(0, 256, (total, dim), dtype=np.uint8)
    else:
        desc = (rng.random((total, dim), dtype=np.float32) * 100).astype(dt)
    arrays = {
        "appearance_version": np.array(1, np.int64),
        "appearance_kind": np.array(kind),
        "appearance_dtype": np.array(np.dtype(dt).name),
        "appearance_dim": np.array(dim, np.int64),
        "appearance_n_neurons": np.array(neurons, np.int64),
        "appearance_descriptors": desc,
        "appearance_keypoints": np.zeros((total, 2), np.float32),
        "appearance_offsets": np.arange(neurons * sets + 1, dtype=np.int64) * per_set,
        "appearance_owner": np.repeat(np.arange(neurons, dtype=np.int64), sets),
    }
    return AppearanceMemory.from_arrays(arrays, cfg)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--neurons", type=int, default=300)
    ap.add_argument("--views", type=int, default=8, help="distinct views per neuron (realistic case)")
    ap.add_argument("--adds", type=int, default=24, help="views added per neuron (realistic case)")
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    n = args.neurons
    cfg = AppearanceConfig()
    print(f"config: {cfg}")
    for kind, per_view in (("sift", 70), ("orb", 70)):
        # realistic: distinct views seen again and again
        views = [[random_view(rng, kind, per_view) for _ in range(args.views)] for _ in range(n)]
        mem = AppearanceMemory(config=cfg)
        t = time.perf_counter()
        adds = 0
        for _ in range(args.adds):
            for k in range(n):
                mem.add(k, seen_again(rng, views[k][int(rng.integers(args.views))]))
                adds += 1
        add_ms = (time.perf_counter() - t) / adds * 1e3
        query = seen_again(rng, mem.sets_of(n // 2)[-1])  # a view stored there, seen once more
        ms = time_match(mem, query, n, args.repeats)
        hit = int(np.argmax(match_scores(mem, query, n))) == n // 2
        print(
            f"{kind:4s} realistic: {adds} adds, {add_ms:.2f} ms/add, stored {mem.n_sets} sets "
            f"({mem.n_sets / n:.1f}/neuron), {mem.n_descriptors()} descriptors, skipped {mem.n_skipped}; "
            f"match {len(query)}-feature query: {ms} (right neuron: {hit})"
        )
        # worst: every view new, descriptor budget full everywhere
        sets = cfg.max_descriptors_per_neuron // cfg.max_features_per_set
        mem = filled(rng, kind, n, sets, cfg.max_features_per_set, cfg)
        ms = time_match(mem, random_view(rng, kind, per_view), n, args.repeats)
        print(f"{kind:4s} worst:     {mem.n_sets} sets, {mem.n_descriptors()} descriptors; match: {ms}")
        # uncapped: the paper's 64 sets x 70 per neuron, on a tenth of the neurons, times 10
        big = AppearanceConfig(max_features_per_set=70, max_descriptors_per_neuron=64 * 70)
        part = max(1, n // 10)
        mem = filled(rng, kind, part, 64, 70, big)
        q = random_view(rng, kind, per_view)
        match_scores(mem, q, part)
        t = time.perf_counter()
        match_scores(mem, q, part)
        ms = (time.perf_counter() - t) * 1e3
        print(
            f"{kind:4s} uncapped:  {mem.n_descriptors()} descriptors on {part} neurons: {ms:.1f} ms "
            f"-> about {ms * n / part:.0f} ms for {n} neurons"
        )


if __name__ == "__main__":
    main()

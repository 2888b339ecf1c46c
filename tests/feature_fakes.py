"""Random SIFT- and ORB-like feature sets shared by the appearance, descriptor and matching tests."""

from __future__ import annotations

import numpy as np

from nao_bt.model.descriptors import FeatureSet


def sift_set(rng: np.random.Generator, n: int = 40, dim: int = 128) -> FeatureSet:
    """A random SIFT-like set: non-negative float32 descriptors, keypoints in a 320 x 240 image."""
    desc = (rng.random((n, dim)) * 100).astype(np.float32)
    kp = (rng.random((n, 2)) * [320, 240]).astype(np.float32)
    return FeatureSet(kp, desc, "sift")


def orb_set(rng: np.random.Generator, n: int = 40) -> FeatureSet:
    """A random ORB-like set: 32-byte binary descriptors."""
    desc = rng.integers(0, 256, (n, 32), dtype=np.uint8)
    kp = (rng.random((n, 2)) * [320, 240]).astype(np.float32)
    return FeatureSet(kp, desc, "orb")


def noisy(fs: FeatureSet, rng: np.random.Generator, scale: float = 3.0) -> FeatureSet:
    """The same view seen again: small noise on every SIFT descriptor."""
    d = fs.descriptors + rng.normal(0, scale, fs.descriptors.shape).astype(np.float32)
    return FeatureSet(fs.keypoints, d, fs.kind)

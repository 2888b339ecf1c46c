"""Tests of nao_bt.perception.particle_filter."""

from __future__ import annotations

import numpy as np

from nao_bt.perception.particle_filter import ParticleFilter, ParticleFilterConfig


def _pf(seed: int = 0, **kw: float) -> ParticleFilter:
    return ParticleFilter(ParticleFilterConfig(**kw), np.random.default_rng(seed))


def test_same_seed_same_particles() -> None:
    """Two filters with equally seeded generators evolve identically."""
    a, b = _pf(5), _pf(5)
    for f in (a, b):
        f.initialize(np.array([100.0, 100.0]))
        for k in range(5):
            f.predict(0.1)
            f.update(np.array([100.0 + 3 * k, 100.0]))
    np.testing.assert_array_equal(a.particles, b.particles)


def test_tracks_a_constant_velocity_target() -> None:
    """Fed noisy detections of a target moving at 30 px/s, the mean stays within 2 px and learns the velocity."""
    rng = np.random.default_rng(1)
    f = _pf(2, measurement_sigma=1.5)
    f.initialize(np.array([50.0, 100.0]))
    for k in range(1, 60):
        truth = np.array([50.0 + 3.0 * k, 100.0])
        f.predict(0.1)
        f.update(truth + rng.normal(0, 1.0, 2))
    assert np.linalg.norm(f.mean() - truth) < 2.0
    assert abs(f.mean_velocity()[0] - 30.0) < 8.0


def test_prediction_continues_through_missed_detections() -> None:
    """Without detections for 0.5 s the mean keeps moving along the learned velocity."""
    f = _pf(3, measurement_sigma=1.5)
    f.initialize(np.array([50.0, 100.0]))
    for k in range(1, 40):
        f.predict(0.1)
        f.update(np.array([50.0 + 3.0 * k, 100.0]))
    before = f.mean()[0]
    for _ in range(5):
        f.predict(0.1)
    assert f.mean()[0] - before > 8.0


def test_cloud_spreads_while_lost() -> None:
    """Predicting while lost grows the spread instead of freezing the cloud."""
    f = _pf(4)
    f.initialize(np.array([160.0, 120.0]))
    s0 = f.spread()
    for k in range(20):
        f.predict(0.1, lost_for=0.1 * (k + 1))
    assert f.spread() > 3.0 * s0


def test_systematic_resampling_keeps_heavy_particles() -> None:
    """After resampling, a particle holding 90% of the weight makes up about 90% of the population."""
    f = _pf(5, n_particles=200)
    f.initialize(np.array([10.0, 10.0]))
    f.particles[0, 0:2] = (300.0, 200.0)
    f.weights = np.full(200, 0.1 / 199)
    f.weights[0] = 0.9
    f.resample()
    share = np.mean(np.all(f.particles[:, 0:2] == (300.0, 200.0), axis=1))
    assert abs(share - 0.9) <= 0.01
    np.testing.assert_allclose(f.weights, 1.0 / 200)


def test_two_clusters_give_two_weighted_modes() -> None:
    """A cloud split 70/30 between two places reports two modes at those places with those weights."""
    f = _pf(6, n_particles=300)
    f.initialize(np.array([50.0, 50.0]))
    f.particles[:90, 0:2] = np.random.default_rng(0).normal((200.0, 150.0), 1.0, (90, 2))
    pos, w = f.modes()
    assert pos.shape == (2, 2)
    np.testing.assert_allclose(w, [0.7, 0.3], atol=0.02)
    assert np.linalg.norm(pos[0] - (50.0, 50.0)) < 1.0 and np.linalg.norm(pos[1] - (200.0, 150.0)) < 1.0


def test_modes_never_exceed_the_maximum() -> None:
    """A uniform cloud over the whole image is summarized by at most max_modes hypotheses summing to 1."""
    f = _pf(7, n_particles=500, max_modes=5)
    f.initialize(np.array([0.0, 0.0]))
    f.particles[:, 0:2] = np.random.default_rng(1).uniform((0, 0), (320, 240), (500, 2))
    pos, w = f.modes()
    assert 1 <= pos.shape[0] <= 5
    assert abs(w.sum() - 1.0) < 1e-9


def test_particles_stay_inside_the_image() -> None:
    """A fast particle cloud pushed against the border is clipped to the image bounds."""
    f = _pf(8, bounds=(320.0, 240.0))
    f.initialize(np.array([318.0, 2.0]), velocity=np.array([100.0, -100.0]))
    for _ in range(10):
        f.predict(0.1)
    p = f.particles[:, 0:2]
    assert p[:, 0].max() < 320.0 and p[:, 1].min() >= 0.0


def test_partial_reinitialization_keeps_the_old_belief() -> None:
    """Injecting 40% of the particles at a new place leaves the old place with about 60% of the weight."""
    f = _pf(9)
    f.initialize(np.array([50.0, 50.0]))
    f.initialize(np.array([250.0, 200.0]), fraction=0.4)
    near_new = np.linalg.norm(f.particles[:, 0:2] - (250.0, 200.0), axis=1) < 10
    assert abs(f.weights[near_new].sum() - 0.4) < 0.02


def test_particle_distances_are_euclidean() -> None:
    """particle_distances gives each particle's Euclidean distance to each candidate."""
    f = _pf(3)
    f.initialize(np.array([50.0, 60.0]))
    z = np.array([[10.0, 20.0], [55.0, 61.0]])
    d = f.particle_distances(z)
    ref = np.hypot(f.particles[None, :, 0] - z[:, None, 0], f.particles[None, :, 1] - z[:, None, 1])
    np.testing.assert_allclose(d, ref, rtol=1e-12)


def test_shared_distances_give_the_same_likelihoods() -> None:
    """Predictive likelihoods from precomputed particle distances equal those computed from the positions."""
    f = _pf(4)
    f.initialize(np.array([50.0, 60.0]))
    z = np.array([[48.0, 58.0], [70.0, 60.0], [50.0, 90.0]])
    d = f.particle_distances(z)
    radius = np.array([0.0, 5.0, 0.0])
    for sigma, r in ((6.0, 0.0), (6.0, radius), (18.0, 0.0)):
        np.testing.assert_array_equal(f.predictive_likelihood(z, sigma, r, distances=d),
                                      f.predictive_likelihood(z, sigma, r))

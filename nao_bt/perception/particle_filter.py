"""A generic SIR particle filter in image pixels: constant-velocity motion, Gaussian detection likelihood, modes."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ParticleFilterConfig:
    """Noise and bookkeeping of one particle filter (state: x, y, vx, vy in pixels).

    Attributes:
        n_particles: number of particles, [1].
        accel_sigma: white-noise acceleration of the constant-velocity model, [px/s^2].
        max_speed: speeds are clipped to this, [px/s].
        lost_diffusion: extra random-walk spread while no detection supports the filter, [px/sqrt(s)].
        lost_velocity_tau: time constant with which velocities decay while lost, [s].
        measurement_sigma: standard deviation of a detection around the true position, [px].
        init_sigma: spread of particles put at a detection, [px].
        init_speed_sigma: spread of initial velocities, [px/s].
        bounds: image extent (width, height); particles are kept inside, [px].
        mode_radius: particles within this distance of a mode belong to it, [px].
        max_modes: at most this many hypotheses are reported, [1].
        min_mode_weight: modes lighter than this are dropped (their weight goes to the rest), [1].
    """

    n_particles: int = 300  # [1]
    accel_sigma: float = 120.0  # [px/s^2]
    max_speed: float = 120.0  # [px/s]
    lost_diffusion: float = 12.0  # [px/sqrt(s)]
    lost_velocity_tau: float = 1.0  # [s]
    measurement_sigma: float = 2.5  # [px]
    init_sigma: float = 2.0  # [px]
    init_speed_sigma: float = 20.0  # [px/s]
    bounds: tuple[float, float] = (320.0, 240.0)  # [px]
    mode_radius: float = 12.0  # [px]
    max_modes: int = 5  # [1]
    min_mode_weight: float = 0.03  # [1]


def _squared_distances(points: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Squared distances dx^2 + dy^2 of points (their first two columns) to positions.

    The same values as ``((points[..., 0:2] - q) ** 2).sum(axis=-1)``, without numpy's reduction over a length-2 axis.

    Args:
        points: shape (n, k >= 2), [px].
        q: positions broadcasting against (n, 2), e.g. shape (2,) or (m, 1, 2), [px].

    Returns:
        Squared distances, shape of the broadcast without its last axis, [px^2].
    """
    dx = points[:, 0] - q[..., 0]
    dy = points[:, 1] - q[..., 1]
    return dx * dx + dy * dy


class ParticleFilter:
    """Sequential importance resampling over (x, y, vx, vy) with systematic resampling.

    Attributes:
        config: the filter's noise and bookkeeping parameters.
        particles: particle states, shape (n, 4): x, y [px], vx, vy [px/s].
        weights: normalized particle weights, shape (n,), summing to 1.
        initialized: False until the first call to ``initialize``.
    """

    def __init__(self, config: ParticleFilterConfig, rng: np.random.Generator) -> None:
        """Create an empty filter.

        Args:
            config: noise and bookkeeping parameters.
            rng: the generator every random draw of this filter comes from.
        """
        if config.n_particles < 1:
            raise ValueError(f"n_particles: expected at least 1, got {config.n_particles}")
        self.config = config
        self._rng = rng
        n = config.n_particles
        self.particles = np.zeros((n, 4))
        self.weights = np.full(n, 1.0 / n)
        self.initialized = False
        self._hi = np.asarray(config.bounds, float) - 1e-6

    def __repr__(self) -> str:
        if not self.initialized:
            return f"ParticleFilter(n={self.config.n_particles}, uninitialized)"
        m = self.mean()
        return f"ParticleFilter(n={self.config.n_particles}, mean=({m[0]:.1f}, {m[1]:.1f}), spread={self.spread():.1f} px)"

    # ------------------------------------------------------------------ state
    def initialize(self, position: np.ndarray, fraction: float = 1.0, velocity: np.ndarray | None = None) -> None:
        """Put (a fraction of) the particles around a position, e.g. a new detection.

        With fraction < 1 the lightest particles are replaced, so the old belief survives as an alternative.

        Args:
            position: where to put them, shape (2,), [px].
            fraction: share of particles replaced, in (0, 1].
            velocity: mean initial velocity, shape (2,), [px/s] (default zero).
        """
        c = self.config
        n = c.n_particles
        k = n if (not self.initialized or fraction >= 1.0) else max(1, int(round(fraction * n)))
        idx = np.arange(n) if k == n else np.argsort(self.weights)[:k]
        v0 = np.zeros(2) if velocity is None else np.asarray(velocity, float)
        self.particles[idx, 0:2] = np.asarray(position, float) + self._rng.normal(0.0, c.init_sigma, (k, 2))
        self.particles[idx, 2:4] = v0 + self._rng.normal(0.0, c.init_speed_sigma, (k, 2))
        self._clip()
        if k == n:
            self.weights[:] = 1.0 / n
        else:
            # The new particles share a weight equal to their share of the population.
            keep = np.ones(n, bool)
            keep[idx] = False
            self.weights[keep] *= (1.0 - k / n) / max(self.weights[keep].sum(), 1e-300)
            self.weights[idx] = 1.0 / n
            self.weights /= self.weights.sum()
        self.initialized = True

    def predict(self, dt: float, lost_for: float = 0.0) -> None:
        """Advance every particle by the constant-velocity model.

        Args:
            dt: time step, [s] (non-positive: nothing happens).
            lost_for: time since a detection last supported the filter, [s]; while positive, velocities decay
                and an extra random walk spreads the cloud.
        """
        if dt <= 0.0 or not self.initialized:
            return
        c = self.config
        n = c.n_particles
        acc = np.ascontiguousarray(self._rng.normal(0.0, c.accel_sigma, (n, 2)).T)
        # The arithmetic on rows (x, y, vx, vy) of a transposed copy: contiguous rows of n, where the columns
        # of ``particles`` are strided (numpy loops over their pairs); the same element-wise operations.
        state = self.particles.T.copy()
        p, v = state[0:2], state[2:4]
        p += v * dt + 0.5 * acc * dt * dt
        v += acc * dt
        if lost_for > 0.0:
            v *= np.exp(-dt / c.lost_velocity_tau)
            p += np.ascontiguousarray(self._rng.normal(0.0, c.lost_diffusion * np.sqrt(dt), (n, 2)).T)
        speed = np.hypot(v[0], v[1])
        fast = speed > c.max_speed
        if fast.any():
            v[:, fast] *= c.max_speed / speed[fast]
        np.maximum(p, 0.0, out=p)
        np.minimum(p, self._hi[:, None], out=p)
        self.particles[:] = state.T

    def _clip(self) -> None:
        xy = self.particles[:, 0:2]
        np.maximum(xy, 0.0, out=xy)
        np.minimum(xy, self._hi, out=xy)

    # ------------------------------------------------------------ measurement
    def particle_distances(self, z: np.ndarray) -> np.ndarray:
        """Distance of every particle to each candidate position (to share between predictive_likelihood calls).

        Args:
            z: candidate positions, shape (m, 2), [px].

        Returns:
            Distances, shape (m, n_particles), [px].
        """
        z = np.asarray(z, float).reshape(-1, 2)
        return np.sqrt(_squared_distances(self.particles, z[:, None, :]))

    def predictive_likelihood(self, z: np.ndarray, sigma: float, radius: np.ndarray | float = 0.0,
                              distances: np.ndarray | None = None) -> np.ndarray:
        """How well the current belief explains candidate detections (used for gating and association).

        Args:
            z: candidate positions, shape (m, 2), [px].
            sigma: width of the kernel around each particle, [px].
            radius: each candidate's extent, scalar or shape (m,), [px]; distances within it count as 0.
            distances: ``particle_distances(z)`` of the current particles when already computed, shape
                (m, n_particles), [px]; None: computed here.

        Returns:
            For each candidate the weighted mean of exp(-d^2 / (2 sigma^2)) over particles, shape (m,), in [0, 1].
        """
        z = np.asarray(z, float).reshape(-1, 2)
        if z.shape[0] == 0 or not self.initialized:
            return np.zeros(z.shape[0])
        d = self.particle_distances(z) if distances is None else distances
        # A zero radius leaves the (non-negative) distances as they are.
        if bool(radius.any()) if isinstance(radius, np.ndarray) else radius != 0.0:
            r = np.asarray(radius, float)
            d = np.maximum(d - (r[:, None] if r.ndim else r), 0.0)
        return np.exp(-0.5 * (d * d) / (sigma * sigma)) @ self.weights

    def update(self, z: np.ndarray, sigma: float | None = None, radius: float = 0.0) -> float:
        """Weight particles by a Gaussian likelihood around one detection and resample when degenerate.

        Args:
            z: the associated detection, shape (2,), [px].
            sigma: measurement standard deviation, [px] (default: the config's).
            radius: extent of the detection, [px]: particles within it are equally likely (a blob that
                holds the target somewhere, e.g. two merged people), the Gaussian falls off outside.

        Returns:
            The effective sample size after weighting (before resampling), [particles].
        """
        s = self.config.measurement_sigma if sigma is None else float(sigma)
        d2 = _squared_distances(self.particles, np.asarray(z, float))
        if radius > 0.0:
            d2 = np.maximum(np.sqrt(d2) - radius, 0.0) ** 2
        logw = np.log(np.maximum(self.weights, 1e-300)) - 0.5 * d2 / (s * s)
        logw -= logw.max()
        w = np.exp(logw)
        w /= w.sum()
        self.weights = w
        n_eff = 1.0 / float((w * w).sum())
        if n_eff < 0.5 * self.config.n_particles:
            self.resample()
        return n_eff

    def resample(self) -> None:
        """Systematic resampling: n evenly spaced pointers with one random offset."""
        n = self.config.n_particles
        positions = (self._rng.random() + np.arange(n)) / n
        cum = np.cumsum(self.weights)
        cum[-1] = 1.0
        idx = np.searchsorted(cum, positions)
        self.particles = self.particles[idx]
        self.weights = np.full(n, 1.0 / n)

    # --------------------------------------------------------------- summary
    def mean(self) -> np.ndarray:
        """Weighted mean position, shape (2,), [px]."""
        return self.weights @ self.particles[:, 0:2]

    def mean_velocity(self) -> np.ndarray:
        """Weighted mean velocity, shape (2,), [px/s]."""
        return self.weights @ self.particles[:, 2:4]

    def spread(self) -> float:
        """Weighted RMS distance of particles from their mean, [px]."""
        d = self.particles[:, 0:2] - self.mean()
        return float(np.sqrt(self.weights @ (d * d).sum(axis=1)))

    def modes(self) -> tuple[np.ndarray, np.ndarray]:
        """A few weighted hypotheses summarizing the particle cloud.

        A tight cloud (RMS spread under 0.4 mode radii) is one mode at its mean. Otherwise greedy mean-shift:
        the heaviest 4-px grid cell seeds a mode, two mean-shift steps with radius
        ``mode_radius`` centre it, its particles are removed; repeat up to ``max_modes`` times. Particles
        left over join the nearest mode.

        Returns:
            positions of the modes, shape (k, 2), [px], heaviest first, and their weights, shape (k,), summing
            to 1 (k = 0 before initialization).
        """
        if not self.initialized:
            return np.zeros((0, 2)), np.zeros(0)
        c = self.config
        p = self.particles[:, 0:2]
        w = self.weights.copy()
        mean = w @ p
        if np.sqrt(w @ _squared_distances(p, mean)) <= 0.4 * c.mode_radius:
            return mean[None, :], np.ones(1)  # one tight cloud: a single mode at its mean
        r2 = c.mode_radius**2
        cell = 4.0
        nx = int(np.ceil(c.bounds[0] / cell)) + 1
        cells = (p[:, 1] // cell).astype(np.int64) * nx + (p[:, 0] // cell).astype(np.int64)
        free = np.ones(p.shape[0], bool)
        centres: list[np.ndarray] = []
        for _ in range(c.max_modes):
            wf = w[free]
            if wf.shape[0] == 0 or wf.sum() < c.min_mode_weight:
                break
            hist = np.bincount(cells[free], weights=wf)
            best = int(np.argmax(hist))
            centre = np.array([(best % nx + 0.5) * cell, (best // nx + 0.5) * cell])
            for _step in range(2):
                near = free & (_squared_distances(p, centre) <= r2)
                if not near.any():
                    break
                wn = w[near]
                centre = wn @ p[near] / wn.sum()
            near = free & (_squared_distances(p, centre) <= r2)
            if not near.any():
                break
            centres.append(centre)
            free &= ~near
        if not centres:
            return self.mean()[None, :], np.ones(1)
        cen = np.asarray(centres)
        owner = np.argmin(_squared_distances(p, cen[:, None, :]), axis=0)  # (k, n): nearest mode of each particle
        mass = np.bincount(owner, weights=w, minlength=len(cen))
        ok = mass >= c.min_mode_weight
        if not ok.any():
            ok = mass == mass.max()
        # Each mode sits at its mean-shift centre (robust to far members); its weight is the mass it owns.
        pos, mass = cen[ok], mass[ok] / mass[ok].sum()
        order = np.argsort(-mass)
        return pos[order], mass[order]

"""The Nao's chest sonars: two cones of rays cast with one rayTestBatch, with range limits, noise and dropouts."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Iterable

import numpy as np
from nao_bt.sim._pybullet import pybullet as p

from nao_bt.conventions import SONAR_RANGE_MAX, SONAR_RANGE_MIN
from nao_bt.errors import ConfigError
from nao_bt.sim.cameras import rotation_matrix

PoseProvider = Callable[[], tuple[np.ndarray, np.ndarray]]

_GOLDEN = math.pi * (3.0 - math.sqrt(5.0))
#: How many times a ray is continued past a body it must not see (the robot's own arm, the floor).
_MAX_PASSES: int = 3
#: How far past an ignored hit a continued ray starts, [m].
_STEP_THROUGH: float = 1e-3


@dataclass(frozen=True)
class SonarConfig:
    """One sonar's beam model (both sides use the same).

    Attributes:
        cone_deg: full opening angle of the beam, [deg].
        rays: rays per cone, >= 1.
        pattern: "cone" (rings of rays filling the 3-D cone around the frame's x axis) or "fan"
            (rays spread in the frame's x-y plane only).
        range_min: shortest distance the sensor reports (closer echoes read this), [m].
        range_max: longest distance; no echo within it reads this, [m].
        noise_std: standard deviation of the Gaussian noise added to an echo, [m].
        dropout_prob: chance that an echo is lost and the reading is range_max, [1].
    """

    cone_deg: float = 60.0  # [deg]
    rays: int = 19  # [1]
    pattern: str = "cone"
    range_min: float = SONAR_RANGE_MIN  # [m]
    range_max: float = SONAR_RANGE_MAX  # [m]
    noise_std: float = 0.01  # [m]
    dropout_prob: float = 0.0  # [1]

    def __post_init__(self) -> None:
        if self.pattern not in ("cone", "fan"):
            raise ConfigError(f"sonar.pattern: expected 'cone' or 'fan', got {self.pattern!r}")
        if not 0 <= self.cone_deg < 180:
            raise ConfigError(f"sonar.cone_deg: expected an angle in [0, 180) deg, got {self.cone_deg}")
        if not (isinstance(self.rays, int) and self.rays >= 1):
            raise ConfigError(f"sonar.rays: expected an integer >= 1, got {self.rays!r}")
        if not 0 <= self.range_min < self.range_max:
            raise ConfigError(
                f"sonar.range_min/range_max: expected 0 <= range_min < range_max, "
                f"got {self.range_min}, {self.range_max}"
            )
        if not self.noise_std >= 0:
            raise ConfigError(f"sonar.noise_std: expected a number >= 0, got {self.noise_std}")
        if not 0 <= self.dropout_prob <= 1:
            raise ConfigError(f"sonar.dropout_prob: expected a number in [0, 1], got {self.dropout_prob}")


def ray_directions(config: SonarConfig) -> np.ndarray:
    """Unit ray directions of one cone in the sonar frame (x = beam axis).

    "cone": one ray on the axis and rings at equal angular steps out to half the opening angle,
    each ring holding rays in proportion to its circumference (19 rays = 1 + 6 + 12).
    "fan": rays at equal angles from -half to +half about the frame's z axis.

    Args:
        config: beam model.

    Returns:
        Directions, shape (rays, 3).
    """
    n = config.rays
    half = math.radians(config.cone_deg) / 2.0
    if n == 1:
        return np.array([[1.0, 0.0, 0.0]])
    if config.pattern == "fan":
        a = np.linspace(-half, half, n)
        return np.stack([np.cos(a), np.sin(a), np.zeros(n)], 1)
    rings = 1
    while 1 + 3 * rings * (rings + 1) < n:
        rings += 1
    weights = np.arange(1, rings + 1, dtype=float)
    counts = np.floor((n - 1) * weights / weights.sum()).astype(int)
    counts[-1] += (n - 1) - counts.sum()
    alpha, phi = [0.0], [0.0]
    for k, cnt in enumerate(counts, start=1):
        if cnt <= 0:
            continue
        alpha.extend([half * k / rings] * cnt)
        phi.extend((np.arange(cnt) + 0.5 * (k % 2)) * 2.0 * math.pi / cnt)
    al, ph = np.asarray(alpha), np.asarray(phi)
    return np.stack([np.cos(al), np.sin(al) * np.cos(ph), np.sin(al) * np.sin(ph)], 1)


class Sonars:
    """Left and right sonar cones read together with one pybullet rayTestBatch.

    Each cone reads the nearest hit of its rays. Hits on `ignore_bodies` are seen through: those
    rays are continued from just past the hit (up to 3 times). Pass the robot's own body (rays may
    cross its arms) and the floor: the cones are wide enough that their lower rays reach the floor
    within range, and the real Nao's sonars do not report a smooth floor (its echo is reflected away),
    so a floor hit counts as no echo. An echo gets Gaussian noise and may drop out; the reading is
    clipped to [range_min, range_max]; no echo within range reads range_max exactly.
    Index 0 is the left sonar (US3/US4, +y of the torso), index 1 the right one (US1/US2).

    Attributes:
        config: beam model.
        directions: ray directions in the sonar frame, shape (rays, 3).
        ignore_bodies: body ids seen through.
        last_from: ray starts of the last read, shape (2 * rays, 3), [m] (for drawing).
        last_to: ray hit points or ends of the last read, shape (2 * rays, 3), [m].
        last_true: noiseless distances of the last read, shape (2,), [m] (ground truth, for tests/logs).
    """

    def __init__(
        self,
        client: int,
        pose_provider_left: PoseProvider,
        pose_provider_right: PoseProvider,
        config: SonarConfig,
        rng: np.random.Generator,
        ignore_bodies: int | Iterable[int] | None = None,
    ) -> None:
        """Args:
        client: pybullet physics client id.
        pose_provider_left: returns the left emitter frame's (position (3,) [m], quaternion xyzw (4,)).
        pose_provider_right: the same for the right emitter.
        config: beam model.
        rng: random generator for noise and dropouts.
        ignore_bodies: a body id or ids whose surfaces the rays pass through (robot, floor).
        """
        self.client = client
        self.config = config
        self._providers = (pose_provider_left, pose_provider_right)
        self._rng = rng
        if ignore_bodies is None:
            self.ignore_bodies = frozenset()
        elif isinstance(ignore_bodies, (int, np.integer)):
            self.ignore_bodies = frozenset([int(ignore_bodies)])
        else:
            self.ignore_bodies = frozenset(int(b) for b in ignore_bodies)
        self.directions = ray_directions(config)
        n2 = 2 * len(self.directions)
        self.last_from = np.zeros((n2, 3))
        self.last_to = np.zeros((n2, 3))
        self.last_true = np.full(2, config.range_max)

    @classmethod
    def from_nao(
        cls,
        client: int,
        nao: Any,
        config: SonarConfig,
        rng: np.random.Generator,
        left_link: str = "US3",
        right_link: str = "US1",
        ignore_bodies: Iterable[int] = (),
    ) -> "Sonars":
        """Sonars on a robot with `link_pose(name) -> (pos, quat)` and `body_id` (the Nao of sim/nao.py).

        Args:
            client: pybullet physics client id.
            nao: the robot.
            config: beam model.
            rng: random generator.
            left_link: frame of the left emitter.
            right_link: frame of the right emitter.
            ignore_bodies: further bodies to see through (the floor); the robot's own body is added.

        Returns:
            The sonars.
        """
        return cls(
            client,
            lambda: nao.link_pose(left_link),
            lambda: nao.link_pose(right_link),
            config,
            rng,
            [int(nao.body_id), *ignore_bodies],
        )

    @property
    def ignore_bodies(self) -> frozenset[int]:
        """Body ids the rays see through."""
        return self._ignore

    @ignore_bodies.setter
    def ignore_bodies(self, bodies: Iterable[int]) -> None:
        self._ignore = frozenset(int(b) for b in bodies)
        self._ignore_ids = np.array(sorted(self._ignore), dtype=np.int64)

    def __repr__(self) -> str:
        c = self.config
        return (
            f"Sonars({c.rays} rays/cone, {c.pattern} {c.cone_deg} deg, range {c.range_min}-{c.range_max} m, "
            f"noise {c.noise_std} m, dropout {c.dropout_prob})"
        )

    def _cast(self, starts: np.ndarray, ends: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Hit fraction along start->end (1 = no hit) and the body hit (-1 = none) for each ray."""
        res = p.rayTestBatch(starts.tolist(), ends.tolist(), physicsClientId=self.client)
        body = np.array([r[0] for r in res], dtype=np.int64)
        frac = np.array([r[2] for r in res], dtype=float)
        frac[body < 0] = 1.0
        return frac, body

    def distances(self) -> np.ndarray:
        """Noiseless nearest-hit distance of each cone, range_max when nothing is in range.

        Returns:
            Left and right distances, shape (2,), [m] (not clipped to range_min).
        """
        rmax = self.config.range_max
        n = len(self.directions)
        poses = [provider() for provider in self._providers]
        direction = np.concatenate([self.directions @ rotation_matrix(quat).T for _, quat in poses])
        start = np.repeat(np.array([pos for pos, _ in poses], dtype=float), n, axis=0)
        end = start + rmax * direction
        frac, body = self._cast(start, end)
        dist = frac * rmax
        if len(self._ignore_ids):
            ignored = (body[:, None] == self._ignore_ids).any(axis=1)
            for _ in range(_MAX_PASSES):
                idx = np.flatnonzero(ignored & (dist < rmax - _STEP_THROUGH))
                if len(idx) == 0:
                    break
                s0 = dist[idx] + _STEP_THROUGH
                f2, b2 = self._cast(start[idx] + s0[:, None] * direction[idx], end[idx])
                dist[idx] = s0 + f2 * (rmax - s0)
                body[idx] = b2
                ignored[:] = False
                ignored[idx] = (b2[:, None] == self._ignore_ids).any(axis=1)
            dist[ignored] = rmax
        self.last_from = start
        self.last_to = start + dist[:, None] * direction
        out = np.array([dist[:n].min(), dist[n:].min()])
        self.last_true = out.copy()
        return out

    def read(self) -> np.ndarray:
        """One noisy reading of both sonars.

        Returns:
            Distances, shape (2,), [m], in [range_min, range_max] (left, right).
        """
        cfg = self.config
        true = self.distances()
        echo = true < cfg.range_max
        noisy = true + self._rng.normal(0.0, cfg.noise_std, 2) if cfg.noise_std > 0 else true.copy()
        if cfg.dropout_prob > 0:
            echo &= self._rng.random(2) >= cfg.dropout_prob
        metres = np.where(echo, np.clip(noisy, cfg.range_min, cfg.range_max), cfg.range_max)
        return metres

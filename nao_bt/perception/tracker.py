"""Ceiling-camera tracking of the person and the robot: detections, gated particle filters, head-marker orientation."""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

from nao_bt.conventions import image_angle, wrap_angle
from nao_bt.perception.calibration import CeilingCalibration
from nao_bt.perception.detect import BackgroundModel, DetectorConfig, Detections, check_image, detect
from nao_bt.perception.particle_filter import ParticleFilter, ParticleFilterConfig


@dataclass(frozen=True)
class Hypotheses:
    """A few weighted guesses of where an agent is, in ceiling-image pixels (the xi_s, w_s of Eqs. 1, 27, 34).

    Attributes:
        positions: hypothesis positions, shape (n, 2), [px] (x right, y down), heaviest first.
        weights: their probabilities, shape (n,), summing to 1 (n = 0 before the agent was ever seen).
        confidence: how much to trust the estimate, in [0, 1]; falls while detections are missing.
    """

    positions: np.ndarray
    weights: np.ndarray
    confidence: float

    def best(self) -> np.ndarray | None:
        """Position of the heaviest hypothesis, shape (2,), [px], or None when there is none."""
        if self.positions.shape[0] == 0:
            return None
        return self.positions[int(np.argmax(self.weights))].copy()

    def __len__(self) -> int:
        return int(self.positions.shape[0])

    def __repr__(self) -> str:
        b = self.best()
        where = "none" if b is None else f"({b[0]:.1f}, {b[1]:.1f})"
        return f"Hypotheses(n={len(self)}, best={where}, confidence={self.confidence:.2f})"


@dataclass(frozen=True)
class TrackEstimate:
    """What the ceiling camera says at one time.

    Attributes:
        t: time of the estimate, [s].
        person: hypotheses of the person's position (shirt centre as seen from the ceiling).
        robot: hypotheses of the robot's position (head-marker centre as seen from the ceiling).
        robot_orientation: robot heading as an image angle (atan2(dx, dy), Eqs. 15/24), [rad]; nan if unknown.
        orientation_confidence: trust in the orientation, in [0, 1].
    """

    t: float
    person: Hypotheses
    robot: Hypotheses
    robot_orientation: float
    orientation_confidence: float

    def __repr__(self) -> str:
        o = "nan" if np.isnan(self.robot_orientation) else f"{np.degrees(self.robot_orientation):.0f} deg"
        return f"TrackEstimate(t={self.t:.2f}, person={self.person!r}, robot={self.robot!r}, orientation={o})"


def _person_filter() -> ParticleFilterConfig:
    return ParticleFilterConfig(measurement_sigma=3.0, accel_sigma=150.0, max_speed=150.0, lost_diffusion=15.0)


def _robot_filter() -> ParticleFilterConfig:
    return ParticleFilterConfig(measurement_sigma=1.5, accel_sigma=60.0, max_speed=60.0, lost_diffusion=8.0)


@dataclass(frozen=True)
class TrackerConfig:
    """Parameters of the ceiling tracker.

    Without a calibration the tracker reports where the agents appear: the shirt blob and the head marker.
    The person's shirt (about 1.2 m up) and the robot's marker (0.575 m) are seen at different heights, so
    the same floor spot appears at different pixels for the two (up to ~35 px apart at the edge of the
    fish-eye view). With a calibration both are moved to the pixel of the floor point below them, so the
    person's and the robot's positions share one map.

    Attributes:
        detector: colours and blob sizes.
        calibration: the ceiling camera's calibration; None reports positions as seen (no height correction).
        person_height: height at which the shirt blob's centroid is seen (best fit of the rendered
            mannequin: shirt top 1.47 m, sides visible off-axis), [m].
        marker_height: height of the robot's head marker, [m].
        truncated_sigma: measurement sigma of a blob cut by the image border, [px].
        person_filter: particle filter of the person.
        robot_filter: particle filter of the robot.
        background_rate: blending of the background per frame where no agent is, [1] (0 = fixed background).
        background_every: the background learns on every n-th frame only (with n times the rate), [frames].
        keep_out_radius: radius around each tracked agent the background never learns, [px].
        gate_sigma: kernel width of the gating likelihood around particles, [px].
        gate_min: a detection is associated only if its gating likelihood reaches this, [1].
        reacquire_after: an unexplained detection re-initializes a track not supported for this long, [s].
        distractor_gate: distance within which a detection continues a distractor track, [px].
        distractor_timeout: a distractor track unseen for this long is forgotten, [s].
        merge_coast: while merged with a distractor the target only predicts for this long, then the merged
            blob keeps it inside (flat likelihood over the blob), [s].
        merge_area_ratio: a blob a distractor claims counts as merged with the target only if its area exceeds
            the distractor's usual area by this factor, [1].
        confidence_tau: time constant with which confidence decays while detections are missing, [s].
        lone_half_sigma: measurement sigma of a marker candidate made of one colour half only, [px].
        centroid_sigma: centroid noise of one marker half, used for the orientation's measurement noise, [px].
        turn_accel_sigma: angular-acceleration noise of the orientation filter, [rad/s^2].
        motion_min_speed: the motion direction refines the orientation only above this speed, [px/s].
        motion_sigma: measurement noise of the motion direction as a heading cue, [rad].
        orientation_conf_sigma: orientation std at which the orientation confidence is exp(-1/2), [rad].
    """

    detector: DetectorConfig = field(default_factory=DetectorConfig)
    calibration: CeilingCalibration | None = None
    person_height: float = 1.2  # [m]
    marker_height: float = 0.575  # [m]
    truncated_sigma: float = 8.0  # [px]
    person_filter: ParticleFilterConfig = field(default_factory=_person_filter)
    robot_filter: ParticleFilterConfig = field(default_factory=_robot_filter)
    background_rate: float = 0.01  # [1]
    background_every: int = 10  # [frames]
    keep_out_radius: tuple[float, float] = (40.0, 20.0)  # person, robot [px]
    gate_sigma: float = 8.0  # [px]
    gate_min: float = 0.05  # [1]
    reacquire_after: float = 0.15  # [s]
    distractor_gate: float = 25.0  # [px]
    distractor_timeout: float = 2.0  # [s]
    merge_area_ratio: float = 1.3  # [1]
    merge_coast: float = 1.0  # [s]
    confidence_tau: float = 1.0  # [s]
    lone_half_sigma: float = 3.5  # [px]
    centroid_sigma: float = 0.35  # [px]
    turn_accel_sigma: float = 4.0  # [rad/s^2]
    motion_min_speed: float = 5.0  # [px/s]
    motion_sigma: float = 0.5  # [rad]
    orientation_conf_sigma: float = 0.35  # [rad]


class _Distractors:
    """Nearest-neighbour tracks of detections the main track did not take (e.g. a second person).

    A distractor that was seen while the main track was supported is "established": it can never
    re-initialize the main track. A detection that appears while the main track is lost (a kidnapped
    robot, a person stepping out from behind furniture) is not, so it can.
    """

    def __init__(self, gate: float, timeout: float, growth: float) -> None:
        self.gate = gate
        self.timeout = timeout
        self.growth = growth
        self.now = 0.0
        self.matched = np.zeros(0)
        self.pos = np.zeros((0, 2))
        self.vel = np.zeros((0, 2))
        self.last = np.zeros(0)
        self.established = np.zeros(0, bool)
        self.area = np.zeros(0)

    def match(self, z: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Greedy nearest-neighbour matching of detections to predicted distractor positions.

        Returns:
            the distractor track each detection continues (-1: none), shape (m,), and the distance to its
            prediction, shape (m,), [px] (inf when unmatched).
        """
        out = np.full(z.shape[0], -1)
        dist = np.full(z.shape[0], np.inf)
        if z.shape[0] == 0 or self.pos.shape[0] == 0:
            return out, dist
        pred = self.pos + self.vel * dt
        d = np.linalg.norm(z[:, None, :] - pred[None, :, :], axis=2)
        # A track that only coasted lately (hidden, or merged with the target) may have drifted.
        gate = self.gate + np.minimum(self.growth * np.maximum(self.now - self.matched, 0.0), self.gate)
        d = np.where(d <= gate[None, :], d, np.inf)
        taken = np.zeros(self.pos.shape[0], bool)
        for flat in np.argsort(d, axis=None):
            i, j = np.unravel_index(flat, d.shape)
            if not np.isfinite(d[i, j]):
                break
            if out[i] >= 0 or taken[j]:
                continue
            out[i], taken[j], dist[i] = j, True, d[i, j]
        return out, dist

    def update(self, z: np.ndarray, areas: np.ndarray, owner: np.ndarray, t: float, dt: float,
               main_supported: bool, shared: int = -1, expected: np.ndarray | None = None) -> None:
        """Continue matched tracks, coast unmatched ones, start new ones, forget stale ones.

        Args:
            z: detections the main track did not take, shape (m, 2), [px].
            areas: their blob areas, shape (m,), [px^2].
            owner: distractor track each continues (-1: a new one), shape (m,).
            t: time, [s].
            dt: time since the previous frame, [s].
            main_supported: whether the main track had a detection this frame.
            shared: a distractor track that shares the main track's blob (merged): seen, but coasted.
            expected: for each detection, whether the main track's gate covers it, shape (m,); a new track
                born next to an established one (a piece of a split or partly hidden distractor) outside
                the main track's gate is established from birth.
        """
        n_old = self.pos.shape[0]
        matched = np.zeros(n_old, bool)
        for i in range(z.shape[0]):
            j = owner[i]
            if j >= 0:
                if dt > 0:
                    v = (z[i] - self.pos[j]) / dt
                    self.vel[j] = 0.5 * self.vel[j] + 0.5 * v
                self.pos[j] = z[i]
                self.area[j] = 0.7 * self.area[j] + 0.3 * areas[i]
                self.last[j] = t
                self.matched[j] = t
                self.established[j] |= main_supported
                matched[j] = True
        coast = ~matched
        self.pos[coast] += self.vel[coast] * dt
        if 0 <= shared < n_old:
            self.last[shared] = t
        new = owner < 0
        if new.any():
            k = int(new.sum())
            inherit = self.near_established(z[new], 2.0 * self.gate)
            if expected is not None:
                inherit &= ~expected[new]
            self.pos = np.vstack([self.pos, z[new]])
            self.vel = np.vstack([self.vel, np.zeros((k, 2))])
            self.last = np.append(self.last, np.full(k, t))
            self.established = np.append(self.established, main_supported | inherit)
            self.area = np.append(self.area, areas[new])
            self.matched = np.append(self.matched, np.full(k, t))
        self._keep((t - self.last) <= self.timeout)

    def near_established(self, z: np.ndarray, radius: float) -> np.ndarray:
        """Whether each position lies within radius [px] of an established track, shape (m,)."""
        known = self.pos[self.established]
        if known.shape[0] == 0 or z.shape[0] == 0:
            return np.zeros(z.shape[0], bool)
        return np.linalg.norm(z[:, None, :] - known[None, :, :], axis=2).min(axis=1) <= radius

    def _keep(self, keep: np.ndarray) -> None:
        self.pos, self.vel, self.last, self.established, self.area, self.matched = (
            self.pos[keep], self.vel[keep], self.last[keep], self.established[keep], self.area[keep],
            self.matched[keep])

    def remove(self, j: int) -> None:
        """Forget one track (it became the main target)."""
        self._keep(np.arange(self.pos.shape[0]) != j)


class _Track:
    """One agent: a particle filter fed by gated detections, distractor bookkeeping, confidence."""

    def __init__(self, pf_config: ParticleFilterConfig, config: TrackerConfig, rng: np.random.Generator) -> None:
        self.pf = ParticleFilter(pf_config, rng)
        self.cfg = config
        self.distractors = _Distractors(config.distractor_gate, config.distractor_timeout,
                                        pf_config.max_speed)
        self.last_support = -np.inf
        self.quality = 0.0
        self.supported = False
        self.reinitialized = False
        self.area = 0.0
        self.merged_since = np.inf

    def predict(self, dt: float, t: float) -> None:
        lost = t - self.last_support if np.isfinite(self.last_support) else 0.0
        self.pf.predict(dt, lost_for=lost if lost > 1.5 * max(dt, 1e-3) else 0.0)
        self.supported = False

    def observe(self, z: np.ndarray, scores: np.ndarray, sigmas: np.ndarray, areas: np.ndarray, t: float,
                dt: float) -> int:
        """Associate at most one detection, update the filter; return its index or -1."""
        cfg = self.cfg
        chosen = -1
        self.reinitialized = False
        self.distractors.now = t
        if z.shape[0]:
            owner, dist = self.distractors.match(z, dt)
            est = np.append(self.distractors.established, False)[owner]  # owner -1 -> False
            claimed = np.zeros(z.shape[0], bool)
            expected = np.zeros(z.shape[0], bool)
            if self.pf.initialized:
                lik = self.pf.predictive_likelihood(z, cfg.gate_sigma)
                ok = lik >= cfg.gate_min
                # A blob a known distractor is in may be the two merged: it holds the target anywhere in it.
                radius = np.where(est, np.sqrt(areas / np.pi), 0.0)
                lik_blob = self.pf.predictive_likelihood(z, cfg.gate_sigma, radius)
                ok |= est & (lik_blob >= cfg.gate_min)
                expected = ok | (self.pf.predictive_likelihood(z, 3.0 * cfg.gate_sigma) >= cfg.gate_min)
                if ok.any():
                    # A gated detection that an established distractor explains better stays the distractor's.
                    # If every gated detection is such a one, the target either merged with the distractor
                    # (the blob is clearly bigger than the distractor alone: shared below) or it vanished
                    # next to it (then nothing is associated and the filter predicts).
                    main_cost = -2.0 * np.log(np.maximum(lik, 1e-300))
                    claimed = est & ((dist / cfg.gate_sigma) ** 2 < main_cost)
                    pick = ok & ~claimed & (lik >= cfg.gate_min)
                    if not pick.any():
                        own_area = np.append(self.distractors.area, np.inf)[owner]
                        pick = ok & (areas > cfg.merge_area_ratio * own_area)
                    if pick.any():
                        chosen = int(np.argmax(np.where(pick, np.maximum(lik, lik_blob) * scores, -1.0)))
            if chosen < 0:
                lost = t - self.last_support if np.isfinite(self.last_support) else np.inf
                # Not a known distractor, nor a piece next to one (a split or partly hidden blob).
                near = self.distractors.near_established(z, cfg.distractor_gate)
                free = np.flatnonzero(~est & ~near)
                if free.size and (not self.pf.initialized or lost >= cfg.reacquire_after):
                    chosen = int(free[np.argmax(scores[free])])
                    self.pf.initialize(z[chosen])
                    self.reinitialized = True
            # Merged: a known distractor is at the chosen blob, and the blob is clearly bigger than the target
            # usually is (or the distractor explained it better, see above).
            d_area = np.append(self.distractors.area, 0.0)[owner]
            merged = chosen >= 0 and bool(claimed[chosen] or (
                est[chosen] and self.area > 0 and areas[chosen] > cfg.merge_area_ratio * self.area
                and d_area[chosen] > (cfg.merge_area_ratio - 1.0) * self.area))
            if chosen >= 0:
                # A blob a known distractor also explains (they merged): the filter coasts on its own
                # motion until they separate; a merge that lasts gets weak updates so the belief stays near.
                if not merged:
                    self.pf.update(z[chosen], float(sigmas[chosen]))
                    self.area = float(areas[chosen]) if self.area <= 0 else 0.7 * self.area + 0.3 * float(areas[chosen])
                    self.merged_since = np.inf
                else:
                    # Merged with a distractor: coast on the target's own motion (the best cue to tell the two
                    # apart when they separate); a merge that lasts keeps the particles inside the blob
                    # (flat likelihood over it) without pulling them to its centroid.
                    self.merged_since = min(self.merged_since, t)
                    if t - self.merged_since >= cfg.merge_coast:
                        self.pf.update(z[chosen], float(sigmas[chosen]),
                                       radius=float(np.sqrt(areas[chosen] / np.pi)))
                self.last_support = t
                self.supported = True
                self.quality = 0.7 * self.quality + 0.3 * float(scores[chosen])
            # Distractor tracks continue with the detections the target did not take.
            rest = np.flatnonzero(np.arange(z.shape[0]) != chosen)
            owner_rest, _ = self.distractors.match(z[rest], dt)
            shared = int(owner[chosen]) if merged and int(owner[chosen]) not in set(owner_rest.tolist()) else -1
            self.distractors.update(z[rest], areas[rest], owner_rest, t, dt, self.supported, shared, expected[rest])
        else:
            self.distractors.update(z, np.zeros(0), np.zeros(0, int), t, dt, False)
        return chosen

    def hypotheses(self, t: float) -> Hypotheses:
        pos, w = self.pf.modes()
        if pos.shape[0] == 0:
            return Hypotheses(np.zeros((0, 2)), np.zeros(0), 0.0)
        lost = max(0.0, t - self.last_support)
        conf = float(np.clip(self.quality * np.exp(-lost / self.cfg.confidence_tau), 0.0, 1.0))
        return Hypotheses(pos, w, conf)


class _OrientationFilter:
    """Kalman filter on (heading, turn rate) with wrapped innovations; headings are image angles [rad]."""

    def __init__(self, accel_sigma: float) -> None:
        self.x = np.zeros(2)
        self.P = np.diag([np.pi**2, 1.0])
        self.q = accel_sigma
        self.initialized = False

    def predict(self, dt: float) -> None:
        if not self.initialized or dt <= 0:
            return
        F = np.array([[1.0, dt], [0.0, 1.0]])
        G = np.array([0.5 * dt * dt, dt])
        self.x = F @ self.x
        self.x[0] = float(wrap_angle(self.x[0]))
        self.P = F @ self.P @ F.T + np.outer(G, G) * self.q**2

    def reset(self) -> None:
        self.initialized = False

    def update(self, angle: float, sigma: float) -> None:
        if not self.initialized:
            self.x = np.array([angle, 0.0])
            self.P = np.diag([sigma**2, 1.0])
            self.initialized = True
            return
        innov = float(wrap_angle(angle - self.x[0]))
        S = self.P[0, 0] + sigma**2
        K = self.P[:, 0] / S
        self.x = self.x + K * innov
        self.x[0] = float(wrap_angle(self.x[0]))
        self.P = self.P - np.outer(K, self.P[0, :])

    @property
    def std(self) -> float:
        return float(np.sqrt(max(self.P[0, 0], 0.0)))


class CeilingTracker:
    """Tracks the person and the robot in ceiling-camera images (numpy + OpenCV only, no simulator state).

    Each frame: colour blobs against the background (detect.py), one gated particle filter per agent,
    the robot's heading from the two-colour head marker (magenta front, cyan back) filtered over time and
    refined by the direction of motion when the marker is unclear.

    Attributes:
        config: the tracker's parameters.
        background: the background model (empty room, slowly adapted).
        last_detections: detections of the most recent frame (None before the first frame).
    """

    def __init__(self, config: TrackerConfig, background: np.ndarray, rng: np.random.Generator) -> None:
        """Create a tracker.

        Args:
            config: parameters.
            background: the empty room as the ceiling camera sees it, shape (h, w, 3), uint8 RGB.
            rng: generator for the particle filters (seed it from the run's seed).
        """
        check_image(background, "background")
        h, w = background.shape[:2]
        self.config = config
        rate = min(config.background_rate * max(config.background_every, 1), 0.5)
        self.background = BackgroundModel(background, rate)
        self._frames = 0
        bounds = (float(w), float(h))
        pcfg = _with_bounds(config.person_filter, bounds)
        rcfg = _with_bounds(config.robot_filter, bounds)
        self._person = _Track(pcfg, config, rng)
        self._robot = _Track(rcfg, config, rng)
        self._heading = _OrientationFilter(config.turn_accel_sigma)
        self._t: float | None = None
        self.last_detections: Detections | None = None

    def __repr__(self) -> str:
        return f"CeilingTracker(person={self._person.pf!r}, robot={self._robot.pf!r})"

    def update(self, image: np.ndarray | None, t: float) -> TrackEstimate:
        """Advance to time t and, when an image is given, correct with its detections.

        Args:
            image: ceiling-camera frame, shape (h, w, 3), uint8 RGB, or None to predict only.
            t: time of the frame, [s] (non-decreasing).

        Returns:
            The estimate at time t.
        """
        dt = 0.0 if self._t is None else max(0.0, t - self._t)
        self._t = t if self._t is None else max(self._t, t)
        cfg = self.config
        for track in (self._person, self._robot):
            track.predict(dt, t)
        self._heading.predict(dt)
        marker_angle = np.nan
        marker_sigma = np.inf
        if image is not None:
            learn = self.background.rate > 0.0 and (self._frames + 1) % max(cfg.background_every, 1) == 0
            det = detect(image, self.background, cfg.detector, colour_mask=learn)
            self.last_detections = det
            z, sig = self._person_measurements(det)
            self._person.observe(z, det.person.scores, sig, det.person.areas, t, dt)
            m = det.markers
            z, angles, seps = self._marker_measurements(det)
            sig = np.where(seps > 0, cfg.robot_filter.measurement_sigma, cfg.lone_half_sigma)
            k = self._robot.observe(z, m.scores, sig, m.areas, t, dt)
            if self._robot.reinitialized:
                self._heading.reset()
            if k >= 0 and seps[k] > 0:
                marker_angle = float(angles[k])
                # Angular noise of the cyan->magenta vector from the two centroids' noise.
                marker_sigma = float(np.sqrt(2.0) * cfg.centroid_sigma / max(seps[k], 0.5))
            self._learn_background(image, det)
        self._update_heading(marker_angle, marker_sigma)
        return TrackEstimate(
            t=float(t),
            person=self._person.hypotheses(t),
            robot=self._robot.hypotheses(t),
            robot_orientation=float(self._heading.x[0]) if self._heading.initialized else float("nan"),
            orientation_confidence=self._orientation_confidence(t),
        )

    def _person_measurements(self, det: Detections) -> tuple[np.ndarray, np.ndarray]:
        """Shirt centroids (moved to the floor when calibrated) and their measurement sigmas."""
        cfg = self.config
        p = det.person
        z = p.centroids if cfg.calibration is None else cfg.calibration.to_floor(p.centroids, cfg.person_height)
        sig = np.where(p.truncated, cfg.truncated_sigma, cfg.person_filter.measurement_sigma)
        return z, sig

    def _marker_measurements(self, det: Detections) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Marker centres, cyan->magenta image angles and half separations (moved to the floor when calibrated)."""
        cfg = self.config
        m = det.markers
        if cfg.calibration is None:
            return m.centres, m.orientations, m.separations
        cal, h = cfg.calibration, cfg.marker_height
        centres = cal.to_floor(m.centres, h)
        paired = m.separations > 0
        d = cal.to_floor(np.where(paired[:, None], m.fronts, 0.0), h) - cal.to_floor(
            np.where(paired[:, None], m.backs, 0.0), h)
        angles = np.where(paired, image_angle(d[:, 0], d[:, 1]), np.nan)
        seps = np.where(paired, np.hypot(d[:, 0], d[:, 1]), 0.0)
        return centres, angles, seps

    def _update_heading(self, marker_angle: float, marker_sigma: float) -> None:
        cfg = self.config
        if np.isfinite(marker_angle) and marker_sigma < 1.0:
            h = self._heading
            if h.initialized and marker_sigma < 0.2:
                s = np.sqrt(h.P[0, 0] + marker_sigma**2)
                if abs(float(wrap_angle(marker_angle - h.x[0]))) > 5.0 * s:
                    h.reset()  # a clear marker disagrees with the belief: trust the marker
            h.update(marker_angle, max(marker_sigma, 0.02))
            return
        if not self._robot.supported or not self._robot.pf.initialized:
            return
        v = self._robot.pf.mean_velocity()
        if np.hypot(v[0], v[1]) < cfg.motion_min_speed:
            return
        a = float(image_angle(v[0], v[1]))
        if self._heading.initialized and abs(float(wrap_angle(a - self._heading.x[0]))) > np.pi / 2:
            a = float(wrap_angle(a + np.pi))  # walking backwards
        self._heading.update(a, cfg.motion_sigma)

    def _orientation_confidence(self, t: float) -> float:
        if not self._heading.initialized:
            return 0.0
        s = self._heading.std / self.config.orientation_conf_sigma
        return float(np.exp(-0.5 * s * s))

    def _learn_background(self, image: np.ndarray, det: Detections) -> None:
        self._frames += 1
        if det.agent_colour is None:
            return
        keep = cv2.dilate(det.agent_colour.astype(np.uint8), np.ones((9, 9), np.uint8))
        cfg = self.config
        heights = (cfg.person_height, cfg.marker_height)
        for track, r, h in zip((self._person, self._robot), cfg.keep_out_radius, heights):
            if track.pf.initialized:
                pos = track.pf.modes()[0]
                if cfg.calibration is not None:
                    pos = cfg.calibration.from_floor(pos, h)
                for x, y in pos:
                    cv2.circle(keep, (int(round(x)), int(round(y))), int(r), 1, -1)
        self.background.update(image, keep.astype(bool))


def _with_bounds(c: ParticleFilterConfig, bounds: tuple[float, float]) -> ParticleFilterConfig:
    from dataclasses import replace

    return replace(c, bounds=bounds)

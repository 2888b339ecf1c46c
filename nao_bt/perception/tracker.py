"""Ceiling-camera tracking of the person and the robot: detections, gated particle filters, head-marker orientation."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import cv2
import numpy as np

from nao_bt.conventions import image_angle, wrap_angle
from nao_bt.geometry import CeilingCameraModel
from nao_bt.perception.association import AssociationConfig, TargetTrack
from nao_bt.perception.background import BackgroundConfig, BackgroundModel
from nao_bt.perception.detect import DetectorConfig, Detections, check_image, detect
from nao_bt.perception.particle_filter import ParticleFilterConfig
from nao_bt.perception.signature import (ReferenceLight, SignatureConfig, SignatureModel, bhattacharyya,
                                         blob_signatures, isolated)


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
    return ParticleFilterConfig(measurement_sigma=3.0, accel_sigma=80.0, max_speed=150.0, lost_diffusion=15.0)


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
        background_rate: blending of the background per frame where no agent is, [1] (0 = no slow blending).
        background_every: the background blends on every n-th frame only (with n times the rate), [frames].
        background: lighting and absorption of the learnt background.
        keep_out_radius: radius around each tracked agent the background never learns, [px].
        association: gating, distractors, merges, re-acquisition and confidence (both agents).
        lone_half_sigma: measurement sigma of a marker candidate made of one colour half only, [px].
        centroid_sigma: centroid noise of one marker half, used for the orientation's measurement noise, [px].
        turn_accel_sigma: angular-acceleration noise of the orientation filter, [rad/s^2].
        motion_min_speed: the motion direction refines the orientation only above this speed, [px/s].
        motion_sigma: measurement noise of the motion direction as a heading cue, [rad].
        orientation_conf_sigma: orientation std at which the orientation confidence is exp(-1/2), [rad].
        signature: colour signatures of person blobs (telling the person from a second person); None: motion only.
        solo_lone_cue: whether a lone person blob's look counts while no one else has been seen. True: a blob
            scoring above appearance_reject is never the person, which keeps the track off orange things that
            are not the person while the person is out of view (with False, loft.yaml's map learned from 41
            to 18 neurons: the track sat on such a blob). False judges that blob by motion only, which
            re-acquires a person whose look changed at the fish-eye's edge (seen from the side a person scored
            0.17 against its model, learned mostly from above, and was never re-acquired with True).
        solo_reference: while no one else has been seen apart from the person, a signature's distance to the
            person's model is compared with this instead of its distance to the others' model, [1].
    """

    detector: DetectorConfig = field(default_factory=DetectorConfig)
    calibration: CeilingCameraModel | None = None
    person_height: float = 1.2  # [m]
    marker_height: float = 0.575  # [m]
    truncated_sigma: float = 8.0  # [px]
    person_filter: ParticleFilterConfig = field(default_factory=_person_filter)
    robot_filter: ParticleFilterConfig = field(default_factory=_robot_filter)
    background_rate: float = 0.01  # [1]
    background_every: int = 10  # [frames]
    background: BackgroundConfig = field(default_factory=BackgroundConfig)
    keep_out_radius: tuple[float, float] = (40.0, 20.0)  # person, robot [px]
    association: AssociationConfig = field(default_factory=AssociationConfig)
    lone_half_sigma: float = 3.5  # [px]
    centroid_sigma: float = 0.35  # [px]
    turn_accel_sigma: float = 4.0  # [rad/s^2]
    motion_min_speed: float = 5.0  # [px/s]
    motion_sigma: float = 0.5  # [rad]
    orientation_conf_sigma: float = 0.35  # [rad]
    signature: SignatureConfig | None = field(default_factory=SignatureConfig)
    solo_lone_cue: bool = True  # [bool]
    solo_reference: float = 0.5  # [1]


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
        self.P = F @ self.P @ F.T + G[:, None] * G[None, :] * self.q**2  # G G^T q^2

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
        self.P = self.P - K[:, None] * self.P[0, :][None, :]  # K P[0, :] as an outer product

    @property
    def std(self) -> float:
        return float(np.sqrt(max(self.P[0, 0], 0.0)))


class CeilingTracker:
    """Tracks the person and the robot in ceiling-camera images (numpy + OpenCV only, no simulator state).

    Each frame: the background follows the lighting (background.py), colour blobs against it (detect.py),
    one gated particle filter per agent, the robot's heading from the two-colour head marker (magenta
    front, cyan back) filtered over time and refined by the direction of motion when the marker is unclear;
    then the background learns from the frame away from the agents. Without a given background it starts
    from nothing: until the room behind an agent has been seen, its pixels count as foreground, so the
    agents are found by their colours alone in the first frame.

    Attributes:
        config: the tracker's parameters.
        background: the background model (learnt from the frames, or started from a given image of the empty
            room); None before the first frame when none was given.
        last_detections: detections of the most recent frame (None before the first frame).
        person_signature: colour signature of the tracked person (None without signatures).
        others_signature: colour signature of the other person-like candidates seen apart from the person.
        last_appearance: appearance score of each person blob of the last frame (see _appearance), shape (n,).
    """

    def __init__(self, config: TrackerConfig, rng: np.random.Generator, background: np.ndarray | None = None) -> None:
        """Create a tracker.

        Args:
            config: parameters.
            rng: generator for the particle filters (seed it from the run's seed).
            background: an image of the empty room to start from, shape (h, w, 3), uint8 RGB; None (what the
                robot has): the background is learnt from the frames.
        """
        self.config = config
        self._rate = min(config.background_rate * max(config.background_every, 1), 0.5)
        self.background: BackgroundModel | None = None
        self._rng = rng
        if background is not None:
            check_image(background, "background")
            self.background = BackgroundModel(background, self._rate, config=config.background)
            bounds = (float(background.shape[1]), float(background.shape[0]))
        else:
            bounds = config.person_filter.bounds
        self._frames = 0
        self._make_tracks(bounds)
        self._heading = _OrientationFilter(config.turn_accel_sigma)
        sig = config.signature
        self.person_signature = None if sig is None else SignatureModel(sig)
        self.others_signature = None if sig is None else SignatureModel(sig)
        self._t: float | None = None
        self.last_detections: Detections | None = None

    def __repr__(self) -> str:
        return f"CeilingTracker(person={self._person.pf!r}, robot={self._robot.pf!r})"

    def _make_tracks(self, bounds: tuple[float, float]) -> None:
        """One track per agent whose particles stay inside an image of (width, height) [px]."""
        cfg = self.config
        self._person = TargetTrack(_with_bounds(cfg.person_filter, bounds), cfg.association, self._rng)
        self._robot = TargetTrack(_with_bounds(cfg.robot_filter, bounds), cfg.association, self._rng)

    def _start(self, image: np.ndarray) -> BackgroundModel:
        """The background model, created at the first frame (nothing known) when none was given."""
        if self.background is None:
            check_image(image)
            h, w = image.shape[:2]
            self.background = BackgroundModel(image, self._rate, known=np.zeros((h, w), bool),
                                               config=self.config.background)
            if (float(w), float(h)) != tuple(self.config.person_filter.bounds):
                self._make_tracks((float(w), float(h)))  # no frame seen yet: nothing to lose
        return self.background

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
            bg = self._start(image)
            if image.shape == bg.shape:
                bg.follow_light(image)
            learn = bg.rate > 0.0 and (self._frames + 1) % max(cfg.background_every, 1) == 0
            det = detect(image, bg, cfg.detector, colour_mask=learn)
            self.last_detections = det
            z, sig = self._person_measurements(det)
            hists, known, app = self._appearance(image, det)
            cue = app if self._signatures_discriminate() else None
            if cue is not None and len(cue) == 1 and not cfg.solo_lone_cue and not self._others_seen():
                cue = None  # a lone blob and nobody else ever seen: nothing to tell the person from
            k = self._person.observe(z, det.person.scores, sig, det.person.areas, t, dt, cue)
            self._learn_signatures(det, hists, known, app, k)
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
        person = Hypotheses(*self._person.summary(t))
        robot = Hypotheses(*self._robot.summary(t))
        if image is not None:
            self._learn_background(image, det, learn, (person.positions, robot.positions))
        self._update_heading(marker_angle, marker_sigma)
        return TrackEstimate(
            t=float(t),
            person=person,
            robot=robot,
            robot_orientation=float(self._heading.x[0]) if self._heading.initialized else float("nan"),
            orientation_confidence=self._orientation_confidence(t),
        )

    def _appearance(self, image: np.ndarray, det: Detections) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """Signatures of the person blobs and how unlike the person each looks.

        The score is the Bhattacharyya distance to the person's model minus the distance to the others' model
        (or minus solo_reference while no one else was seen): negative looks like the person.

        Returns:
            histograms, shape (n, k); known, shape (n,), bool; scores, shape (n,), nan where unknown, or None
            without signatures.
        """
        m, o = self.person_signature, self.others_signature
        if m is None or o is None or self.config.signature is None:
            self.last_appearance = np.full(len(det.person), np.nan)
            return np.zeros((len(det.person), 0)), np.zeros(len(det.person), bool), None
        bg = self.background
        light = None
        if bg is not None and not bg.calm:
            light = ReferenceLight(bg.image, bg.illumination if bg.relit else None, bg.known,
                                   self.config.detector.diff_threshold)
        room = None
        if bg is not None and light is None and not bg.complete:
            room = bg.known  # unknown pixels: not known to be the person
        hists, known = blob_signatures(image, det, self.config.signature, light, room)
        d_self = m.distances(hists, known)
        d_other = o.distances(hists, known) if o.ready else np.full(len(known), self.config.solo_reference)
        app = d_self - d_other
        self.last_appearance = app
        return hists, known, app

    def _others_seen(self) -> bool:
        """Whether the others' signature model has learned anything (someone besides the person was seen)."""
        o = self.others_signature
        return o is not None and o.samples > 0

    def _signatures_discriminate(self) -> bool:
        """Whether the person's and the others' signatures differ enough to tell them apart."""
        m, o, cfg = self.person_signature, self.others_signature, self.config.signature
        if m is None or o is None or cfg is None or not m.ready:
            return False
        return not o.ready or float(bhattacharyya(m.histogram, o.histogram)) >= cfg.min_model_distance

    def _learn_signatures(self, det: Detections, hists: np.ndarray, known: np.ndarray, app: np.ndarray | None,
                          k: int) -> None:
        """Learn the person's signature from its blob, and the others' from other blobs, when unambiguous.

        Only while the person's blob stands apart from every other (no merge) and does not look like someone
        else; another blob is learnt as "others" only then and only if it does not look like the person.
        """
        m, o, cfg = self.person_signature, self.others_signature, self.config.signature
        if m is None or o is None or cfg is None or app is None or k < 0 or self._person.merged:
            return
        if not self._person.supported:
            return
        iso = isolated(det, cfg)
        big = det.person.areas[k] > self.config.association.merge_area_ratio * self._person.area
        if not (iso[k] and known[k]) or big or (m.ready and not app[k] <= 0.0):
            return
        m.learn(hists[k])
        margin = self.config.association.appearance_margin
        for j in np.flatnonzero(iso & known):
            if j != k and not app[j] < -margin:
                o.learn(hists[j])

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
        paired = m.separations > 0
        n = len(m)
        # One call for centres, fronts and backs (the model works pixel by pixel).
        moved = cal.to_floor(np.concatenate([m.centres, np.where(paired[:, None], m.fronts, 0.0),
                                             np.where(paired[:, None], m.backs, 0.0)]).reshape(-1, 2), h)
        centres = moved[:n]
        d = moved[n:2 * n] - moved[2 * n:]
        angles = np.where(paired, image_angle(d[:, 0], d[:, 1]), np.nan)
        seps = np.where(paired, np.hypot(d[:, 0], d[:, 1]), 0.0)
        return centres, angles, seps

    def _update_heading(self, marker_angle: float, marker_sigma: float) -> None:
        cfg = self.config
        if math.isfinite(marker_angle) and marker_sigma < 1.0:
            h = self._heading
            if h.initialized and marker_sigma < 0.2:
                s = math.sqrt(h.P[0, 0] + marker_sigma**2)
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

    def _learn_background(self, image: np.ndarray, det: Detections, blend: bool,
                          modes: tuple[np.ndarray, np.ndarray]) -> None:
        """Let the background learn from the frame, nothing within ``keep_out_radius`` of the agents.

        Kept out: discs around each track's hypotheses and around every person and marker candidate of the
        frame (so a second person is not learnt either); agent colours that no track holds (a candidate that
        never moves) are learnt after ``absorb_colour_frames``.

        Args:
            image: the frame, shape (h, w, 3), uint8 RGB.
            det: its detections.
            blend: also blend slowly (every ``background_every`` frames).
            modes: the person's and the robot's hypothesis positions, shapes (n, 2), [px] (floor pixels when
                calibrated).
        """
        self._frames += 1
        bg = self.background
        if bg is None:
            raise RuntimeError("tracker: learning before the background exists")
        colour = _near(det.agent_colour, 4, None if blend else det.window)
        keep = np.zeros(det.foreground.shape, np.uint8)
        hold = np.zeros(det.foreground.shape, np.uint8)
        cfg = self.config
        heights = (cfg.person_height, cfg.marker_height)
        for pos, seen, r, h in zip(modes, (det.person.centroids, det.markers.centres), cfg.keep_out_radius, heights):
            if pos.shape[0] and cfg.calibration is not None:
                pos = cfg.calibration.from_floor(pos, h)
            for x, y in pos.tolist():
                cv2.circle(hold, (round(x), round(y)), int(r), 1, -1)
            for x, y in seen.tolist():
                cv2.circle(keep, (round(x), round(y)), int(r), 1, -1)
        keep |= hold
        bg.learn(image, det.foreground, keep.view(bool), colour, blend, hold.view(bool), det.window)


def _near(mask: np.ndarray, reach: int, box: tuple[int, int, int, int] | None = None) -> np.ndarray:
    """Pixels within ``reach`` pixels (a square) of a True pixel of a mask (a dilation).

    Args:
        mask: the mask, shape (h, w), bool.
        reach: half the side of the square, [px].
        box: a box (x, y, w, h) [px] that holds every True pixel of ``mask`` (e.g. the bounding box of the
            foreground the colour mask was taken in); the dilation is then done only around it. None: everywhere.

    Returns:
        The dilated mask, shape (h, w), bool.
    """
    kernel = np.ones((2 * reach + 1, 2 * reach + 1), np.uint8)
    m = np.ascontiguousarray(mask).view(np.uint8)
    if box is None:
        return cv2.dilate(m, kernel).view(bool)
    x, y, w, h = box
    out = np.zeros(mask.shape, np.uint8)
    if w and h:
        hh, ww = mask.shape
        x0, y0, x1, y1 = max(x - reach, 0), max(y - reach, 0), min(x + w + reach, ww), min(y + h + reach, hh)
        out[y0:y1, x0:x1] = cv2.dilate(m[y0:y1, x0:x1], kernel)
    return out.view(bool)


def _with_bounds(c: ParticleFilterConfig, bounds: tuple[float, float]) -> ParticleFilterConfig:
    return replace(c, bounds=bounds)

"""Track management for one target: gating, distractor tracks, merges and re-acquisition around a particle filter."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nao_bt.perception.particle_filter import ParticleFilter, ParticleFilterConfig


@dataclass(frozen=True)
class AssociationConfig:
    """How detections are given to a target's particle filter and to the distractor tracks around it.

    Attributes:
        gate_sigma: kernel width of the gating likelihood around particles, [px].
        gate_min: a detection is associated only if its gating likelihood reaches this, [1].
        reacquire_after: an unexplained detection re-initializes a track not supported for this long, [s].
        distractor_gate: distance within which a detection continues a distractor track, [px].
        distractor_timeout: a distractor track unseen for this long is forgotten, [s].
        merge_area_ratio: a blob at a distractor counts as the target merged with it only if its area exceeds
            the target's (or the claiming distractor's) usual area by this factor, [1].
        merge_coast: while merged with a distractor the target only predicts for this long, then the merged
            blob keeps it inside (flat likelihood over the blob), [s].
        confidence_tau: time constant with which confidence decays while detections are missing, [s].
        appearance_margin: a detection whose appearance score (distance to the target's signature minus the
            distance to the others', see signature.py) is below minus this, and below every other detection's
            score minus this, looks like the target: no distractor track may claim it, and the target goes to
            it when what motion picked looks like someone else or is unknown, [1].
        appearance_reject: a detection whose appearance score exceeds this looks like someone else and is never
            given to the target, [1].
    """

    gate_sigma: float = 8.0  # [px]
    gate_min: float = 0.05  # [1]
    reacquire_after: float = 0.15  # [s]
    distractor_gate: float = 25.0  # [px]
    distractor_timeout: float = 2.0  # [s]
    merge_area_ratio: float = 1.3  # [1]
    merge_coast: float = 1.0  # [s]
    confidence_tau: float = 1.0  # [s]
    appearance_margin: float = 0.15  # [1]
    appearance_reject: float = 0.05  # [1]


def _min_of_others(x: np.ndarray) -> np.ndarray:
    """For each element the smallest of the other elements (inf when there is none), shape (m,)."""
    out = np.full(x.shape[0], np.inf)
    if x.shape[0] >= 2:
        first, second = np.argpartition(x, 1)[:2]
        out[:] = x[first]
        out[first] = x[second]
    return out


class DistractorTracks:
    """Nearest-neighbour tracks of the detections a target did not take (e.g. a second person).

    A distractor that was seen while the main track was supported is "established": it can never
    re-initialize the main track. A detection that appears while the main track is lost (a kidnapped
    robot, a person stepping out from behind furniture) is not, so it can.

    Attributes:
        pos: positions, shape (k, 2), [px]; vel: velocities, shape (k, 2), [px/s].
        last: time each was last seen (or shared a blob with the target), shape (k,), [s].
        matched: time each last had a detection of its own, shape (k,), [s].
        established: seen while the target was supported, shape (k,), bool.
        area: smoothed blob areas, shape (k,), [px^2].
        now: time of the frame being associated, [s].
    """

    def __init__(self, gate: float, timeout: float, growth: float) -> None:
        """Args: gate [px]; timeout [s]; growth of the gate while a track only coasts [px/s]."""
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

    def __repr__(self) -> str:
        return f"DistractorTracks(n={self.pos.shape[0]}, established={int(self.established.sum())})"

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
            shared: a distractor track that shares the main track's blob (merged); it coasts like an unseen one.
            expected: for each detection, whether the main track's gate covers it, shape (m,); a new track
                born next to an established one (a piece of a split or partly hidden distractor) outside
                the main track's gate is established from birth.
        """
        n_old = self.pos.shape[0]
        if n_old == 0 and z.shape[0] == 0:
            return  # nothing to continue, coast, start or forget
        matched = np.zeros(n_old, bool)
        for i in range(z.shape[0]):
            j = owner[i]
            if j >= 0:
                # Alpha-beta filter on the predicted position: smooth velocities despite blob jitter.
                pred = self.pos[j] + self.vel[j] * dt
                r = z[i] - pred
                self.pos[j] = pred + 0.7 * r
                if dt > 0:
                    self.vel[j] += 0.2 * r / dt
                self.area[j] = 0.7 * self.area[j] + 0.3 * areas[i]
                self.last[j] = t
                self.matched[j] = t
                self.established[j] |= main_supported
                matched[j] = True
        coast = ~matched
        self.pos[coast] += self.vel[coast] * dt
        self.vel[coast] *= np.exp(-dt / 0.3)  # an unseen (hidden or merged) distractor is assumed to slow down
        # A track inside a merged blob ("shared") only coasts: with no detection of its own it is forgotten
        # after the timeout like any other, so a stale one cannot keep a merge alive.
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

    def nearest_established(self, zc: np.ndarray, dt: float) -> tuple[int, float]:
        """The established track whose prediction is nearest to a position: (index, distance [px]); (-1, inf)."""
        if not self.established.any():
            return -1, float("inf")
        idx = np.flatnonzero(self.established)
        d = np.linalg.norm(self.pos[idx] + self.vel[idx] * dt - zc, axis=1)
        k = int(np.argmin(d))
        return int(idx[k]), float(d[k])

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


class TargetTrack:
    """One agent: a particle filter fed by gated detections, distractor bookkeeping, confidence.

    Attributes:
        pf: the particle filter.
        cfg: association parameters.
        distractors: tracks of the other detections of the same kind.
        last_support: time of the last detection given to the filter, [s].
        quality: smoothed score of those detections, [0, 1].
        supported: whether the last observed frame gave the filter a detection.
        reinitialized: whether the last observed frame re-initialized the filter.
        area: smoothed blob area of the target, [px^2].
        merged: whether the last observed frame's detection was the target merged with a distractor.
    """

    def __init__(self, pf_config: ParticleFilterConfig, config: AssociationConfig, rng: np.random.Generator) -> None:
        """Args: pf_config: the particle filter's parameters; config: association; rng: the filter's generator."""
        self.pf = ParticleFilter(pf_config, rng)
        self.cfg = config
        self.distractors = DistractorTracks(config.distractor_gate, config.distractor_timeout,
                                        pf_config.max_speed)
        self.last_support = -np.inf
        self.quality = 0.0
        self.supported = False
        self.reinitialized = False
        self.area = 0.0
        self.merged_since = np.inf
        self.merged = False

    def __repr__(self) -> str:
        return f"TargetTrack({self.pf!r}, distractors={self.distractors.pos.shape[0]})"

    def predict(self, dt: float, t: float) -> None:
        """Advance the filter; while unsupported for more than 1.5 frames it spreads (lost)."""
        lost = t - self.last_support if np.isfinite(self.last_support) else 0.0
        self.pf.predict(dt, lost_for=lost if lost > 1.5 * max(dt, 1e-3) else 0.0)
        self.supported = False

    def observe(self, z: np.ndarray, scores: np.ndarray, sigmas: np.ndarray, areas: np.ndarray, t: float,
                dt: float, appearance: np.ndarray | None = None) -> int:
        """Associate at most one detection with the target, update the filter and the distractor tracks.

        Args:
            z: detections, shape (m, 2), [px].
            scores: their plausibility, shape (m,), [0, 1].
            sigmas: their measurement noise, shape (m,), [px].
            areas: their blob areas, shape (m,), [px^2].
            t: time, [s].
            dt: time since the previous frame, [s].
            appearance: how unlike the target each detection looks (negative: like the target, positive: like
                someone else; see AssociationConfig.appearance_margin), shape (m,), [1]; nan where unknown;
                None: no appearance cue (motion only).

        Returns:
            The index of the detection given to the target, or -1.
        """
        cfg = self.cfg
        chosen = -1
        self.reinitialized = False
        self.merged = False
        self.distractors.now = t
        if z.shape[0]:
            if appearance is None:  # no cue: nothing looks right or wrong
                app = np.full(z.shape[0], np.nan)
                looks_wrong = np.zeros(z.shape[0], bool)
                looks_right = np.zeros(z.shape[0], bool)
            else:
                app = np.asarray(appearance, float)
                with np.errstate(invalid="ignore"):
                    looks_wrong = app > cfg.appearance_reject
                    # Like the target, and clearly more so than every other detection (two alike: motion decides).
                    known = np.where(np.isfinite(app), app, np.inf)
                    others_best = _min_of_others(known)
                    looks_right = (app < -cfg.appearance_margin) & (app < others_best - cfg.appearance_margin)
            owner, dist = self.distractors.match(z, dt)
            # A blob much bigger than the target may be the target merged with someone: its colours are mixed,
            # so it is never rejected for its look; nor taken for its look if a known distractor may be in it.
            if self.area > 0:
                big = areas > cfg.merge_area_ratio * self.area
                looks_wrong &= ~big
                if big.any():
                    looks_right &= ~(big & self._distractor_inside(z, areas, owner, dt))
            est = (np.append(self.distractors.established, False)[owner] if self.distractors.pos.shape[0]
                   else np.zeros(z.shape[0], bool))  # owner -1 -> False
            claimed = np.zeros(z.shape[0], bool)
            expected = np.zeros(z.shape[0], bool)
            ok = np.zeros(z.shape[0], bool)
            if self.pf.initialized:
                dz = self.pf.particle_distances(z)  # shared by the three likelihoods below
                lik = self.pf.predictive_likelihood(z, cfg.gate_sigma, distances=dz)
                ok = lik >= cfg.gate_min
                # A blob a known distractor is in may be the two merged: it holds the target anywhere in it.
                any_est = bool(est.any())
                if any_est:
                    radius = np.where(est, np.sqrt(areas / np.pi), 0.0)
                    lik_blob = self.pf.predictive_likelihood(z, cfg.gate_sigma, radius, distances=dz)
                    ok |= est & (lik_blob >= cfg.gate_min)
                else:
                    lik_blob = lik  # no blob radius: the same likelihood
                wide = self.pf.predictive_likelihood(z, 3.0 * cfg.gate_sigma, distances=dz)
                expected = ok | (wide >= cfg.gate_min)
                ok &= ~looks_wrong  # someone else, however well placed
                if ok.any():
                    # A gated detection that an established distractor explains better stays the distractor's,
                    # unless it looks like the target.
                    # If every gated detection is such a one, the target either merged with the distractor
                    # (the blob is clearly bigger than the distractor alone: shared below) or it vanished
                    # next to it (then nothing is associated and the filter predicts).
                    if any_est:
                        main_cost = -2.0 * np.log(np.maximum(lik, 1e-300))
                        claimed = est & ((dist / cfg.gate_sigma) ** 2 < main_cost) & ~looks_right
                    pick = ok & ~claimed & (lik >= cfg.gate_min)
                    if not pick.any():
                        own_area = np.append(self.distractors.area, np.inf)[owner]
                        pick = ok & (areas > cfg.merge_area_ratio * own_area)
                    if pick.any():
                        chosen = int(np.argmax(np.where(pick, np.maximum(lik, lik_blob) * scores, -1.0)))
            if looks_right.any() and (chosen < 0 or (not looks_right[chosen] and not app[chosen] <= 0.0)):
                # The target's own look is elsewhere and what the motion picked looks like someone else (or
                # nothing was picked): a swap or a miss; go to the one that looks like the target now.
                chosen = int(np.flatnonzero(looks_right)[0])
                self.pf.initialize(z[chosen])
                self.reinitialized = True
            if chosen < 0:
                lost = t - self.last_support if np.isfinite(self.last_support) else np.inf
                # Not a known distractor, nor a piece next to one (a split or partly hidden blob).
                near = self.distractors.near_established(z, cfg.distractor_gate)
                # One that looks like the target is taken first, wherever it is; one that looks like someone
                # else never.
                free = np.flatnonzero(~est & ~near & ~looks_wrong)
                if free.size and (not self.pf.initialized or lost >= cfg.reacquire_after):
                    chosen = int(free[np.argmax(scores[free])])
                    self.pf.initialize(z[chosen])
                    self.reinitialized = True
            # Merged: a known distractor is at the chosen blob, and the blob is clearly bigger than the target
            # usually is (or the distractor explained it better, see above).
            merged, j = False, -1
            if chosen >= 0:
                j, gap = self.distractors.nearest_established(z[chosen], dt)
                # A distractor big enough to matter is next to the chosen blob.
                near = bool(j >= 0 and gap <= 2.0 * cfg.distractor_gate and self.area > 0
                            and self.distractors.area[j] > (cfg.merge_area_ratio - 1.0) * self.area)
                merged = bool(claimed[chosen] or (near and areas[chosen] > cfg.merge_area_ratio * self.area))
                # Once merged, the blob stays merged while it is bigger than the target alone and has not
                # split (one gated blob).
                merged |= bool(np.isfinite(self.merged_since) and near and areas[chosen] > self.area
                               and int(ok.sum()) == 1)
                # Split and told apart by their look: the chosen blob looks like the target, or not unlike it
                # while another blob looks like someone else.
                others_wrong = int(np.count_nonzero(looks_wrong)) > int(looks_wrong[chosen])
                if looks_right[chosen] or (others_wrong and bool(app[chosen] <= 0.0)):
                    merged = False
            self.merged = merged
            if chosen >= 0 and looks_right[chosen] and owner[chosen] >= 0:
                # A distractor track was following the target (after a swap): let it go.
                self.distractors.established[owner[chosen]] = False
                self.distractors.last[owner[chosen]] = -np.inf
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
            # The distractor inside a merged blob is seen (kept alive) but coasts.
            if merged and owner[chosen] >= 0 and bool(est[chosen]):
                j = int(owner[chosen])
            shared = j if merged and j >= 0 and j not in set(owner_rest.tolist()) else -1
            self.distractors.update(z[rest], areas[rest], owner_rest, t, dt, self.supported, shared, expected[rest])
        else:
            self.distractors.update(z, np.zeros(0), np.zeros(0, int), t, dt, False)
        return chosen

    def _distractor_inside(self, z: np.ndarray, areas: np.ndarray, owner: np.ndarray, dt: float) -> np.ndarray:
        """Whether an established distractor track that no other detection continues lies in each blob, shape (m,)."""
        d = self.distractors
        free = d.established.copy()
        for i, j in enumerate(owner):
            if j >= 0:
                free[j] = False
        out = np.zeros(z.shape[0], bool)
        if not free.any():
            return out
        pred = d.pos[free] + d.vel[free] * dt
        reach = np.sqrt(areas / np.pi) + self.cfg.distractor_gate
        dist = np.linalg.norm(z[:, None, :] - pred[None, :, :], axis=2).min(axis=1)
        # A blob that continues a distractor's own track may hold the target too.
        own = np.append(d.established, False)[owner]
        return (dist <= reach) | own

    def summary(self, t: float) -> tuple[np.ndarray, np.ndarray, float]:
        """Weighted modes and confidence at time t.

        Returns:
            positions, shape (k, 2), [px]; weights, shape (k,), summing to 1 (k = 0 before the first
            detection); confidence in [0, 1], decaying with the time since the last supporting detection.
        """
        pos, w = self.pf.modes()
        if pos.shape[0] == 0:
            return np.zeros((0, 2)), np.zeros(0), 0.0
        lost = max(0.0, t - self.last_support)
        conf = min(max(self.quality * math.exp(-lost / self.cfg.confidence_tau), 0.0), 1.0)
        return pos, w, conf

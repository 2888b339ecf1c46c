"""ApproachSeenObject: walk up to an object the head camera sees, steering at its matched keypoints."""

from __future__ import annotations

import math

import numpy as np
from py_trees.common import Status

from nao_bt.bt import blackboard as bbk
from nao_bt.bt.blackboard import Query
from nao_bt.bt.leaves.base import NaoLeaf
from nao_bt.bt.ports import HEAD_FEATURES_IN, OBSERVATION_IN
from nao_bt.bt.registry import Port, register
from nao_bt.conventions import MOVE_TOWARD_FULL_TURN_RATE, wrap_angle
from nao_bt.model.descriptors import FeatureSet, keypoint_matches
from nao_bt.types import Command, Observation

def keypoint_bearing(u: np.ndarray, width: float, hfov: float) -> float:
    """Bearing of image columns seen by a pinhole camera, counter-clockwise from the optical axis.

    Args:
        u: columns of the matched keypoints, shape (k,), [px]; their median is used.
        width: image width, [px].
        hfov: horizontal field of view, [rad].

    Returns:
        The bearing, [rad]: positive to the left of the optical axis (image columns left of centre).
    """
    focal = 0.5 * width / math.tan(0.5 * hfov)
    return float(math.atan2(0.5 * width - float(np.median(np.asarray(u, float))), focal))


def central_keypoints(features: FeatureSet, width: float, height: float, share_w: float,
                      share_h: float) -> FeatureSet:
    """The keypoints of a picture that lie in its central part (where a photographed object is).

    Args:
        features: the picture's features.
        width: picture width, [px].
        height: picture height, [px].
        share_w: kept share of the width around the centre, [1] (1: all).
        share_h: kept share of the height around the centre, [1].

    Returns:
        A FeatureSet with the kept keypoints and their descriptors.
    """
    k = features.keypoints
    keep = (np.abs(k[:, 0] - 0.5 * width) <= 0.5 * share_w * width) & (
        np.abs(k[:, 1] - 0.5 * height) <= 0.5 * share_h * height)
    return FeatureSet(k[keep], features.descriptors[keep], features.kind)


def steer(bearing: float, gain: float, walk_band: float) -> tuple[float, float]:
    """Walk-engine command towards a bearing: turn in proportion, walk forward only when roughly aligned.

    Args:
        bearing: direction of the goal, counter-clockwise from straight ahead, [rad].
        gain: turn command per radian of bearing, [1/rad].
        walk_band: forward speed falls linearly from 1 at bearing 0 to 0 at this bearing, [rad].

    Returns:
        (x, theta): normalized forward speed in [0, 1] and turn rate in [-1, 1].
    """
    x = max(0.0, 1.0 - abs(bearing) / walk_band) if walk_band > 0 else 0.0
    return x, float(np.clip(gain * bearing, -1.0, 1.0))


@register(
    "ApproachSeenObject",
    ports=(
        Port("features", "str", required=True,
             description="blackboard reference to a Query or FeatureSet, e.g. {query}"),
        Port("crop_width", "float", 0.5, description="use the query's keypoints in this central share of its "
             "width (the picture shows the object in its middle; the rest is background)", minimum=0.0,
             maximum=1.0, unit="1"),
        Port("crop_height", "float", 0.7, description="... and in this central share of its height", minimum=0.0,
             maximum=1.0, unit="1"),
        Port("query_height", "float", 240.0, description="query image height", minimum=1.0, unit="px"),
        Port("min_matches", "int", 4, description="ratio-test matches that count as seeing the object", minimum=1),
        Port("agree_deg", "float", 10.0, description="two sightings agree within this bearing (a first sighting "
             "needs a second one; a sighting this far off the tracked one needs two)", minimum=0.0, unit="deg"),
        Port("ratio", "float", 0.75, description="Lowe's ratio for matching the head image", minimum=0.0, maximum=1.0),
        Port("hfov_deg", "float", 60.9, description="head camera's horizontal field of view", minimum=1.0,
             maximum=179.0, unit="deg"),
        Port("image_width", "float", 320.0, description="width of the head image and of the query picture",
             minimum=1.0, unit="px"),
        Port("stop_sonar_m", "float", 0.3, description="close in when the nearer sonar reads under this",
             minimum=0.0, unit="m"),
        Port("near_width", "float", 0.0, description="or when the middle 80 % of the matched keypoints span this "
             "share of the image width (0: off; for objects the sonar does not see)", minimum=0.0, maximum=1.0,
             unit="1"),
        Port("creep_seconds", "float", 4.0, description="then walk on slowly this long (the hand reaches over)",
             minimum=0.0, unit="s"),
        Port("creep_speed", "float", 0.5, description="forward command while closing in", minimum=0.0, maximum=1.0),
        Port("memory_seconds", "float", 3.0,
             description="steer by the last sighting this long when it is out of view", minimum=0.0, unit="s"),
        Port("search_deg", "float", 400.0, description="turn on the spot at most this far looking for it (FAILURE)",
             minimum=0.0, unit="deg"),
        Port("search_turn", "float", 0.5, description="turn command while looking", minimum=0.05, maximum=1.0),
        OBSERVATION_IN,
        HEAD_FEATURES_IN,
    ),
)
class ApproachSeenObject(NaoLeaf):
    """Finds the queried object in the head image and walks to it until it is within the hand's reach.

    Each new head image is matched with the query's central keypoints (``central_keypoints``:
    the picture shows the object in its middle) by ``descriptors.keypoint_matches``; with at
    least ``min_matches`` matches the median column of the matched keypoints gives the object's
    bearing (pinhole model). Not seen yet: turn on the spot (FAILURE after ``search_deg``).
    Seen: turn towards it and walk forward when roughly aligned; between sightings (and for
    ``memory_seconds`` after the last one) the bearing is carried along with the odometry's
    heading. When the nearer sonar reads under ``stop_sonar_m`` (the table or the object just
    ahead) or (when near_width > 0) the matched keypoints span ``near_width`` of the image, close in: walk on at
    ``creep_speed`` for ``creep_seconds`` (the sonar's 0.25 m floor is farther than the hand
    reaches over a table), then SUCCESS. The sonar reflex is deliberately not above this leaf:
    reaching an object means going nearer to its support than the reflex allows.

    Attributes:
        bearing: last bearing to the object, counter-clockwise from straight ahead, [rad] (nan: never seen).
        seen_at: simulated time of the last sighting, [s].
        heading_at_sighting: odometry heading when the bearing was measured, [rad].
        turned: angle turned while searching, [rad].
        creep_start: time the close-in began, [s] (nan: not yet).
        span: width of the last sighting's matched keypoints over the image width, [1].
        last_t: time of the previous tick, [s].
        candidate: latest unconfirmed sighting (bearing in the odometry frame [rad], time [s]), or None.
    """

    def initialise(self) -> None:
        """Forget earlier sightings."""
        self.bearing = math.nan
        self.seen_at = -math.inf
        self.heading_at_sighting = 0.0
        self.turned = 0.0
        self.creep_start = math.nan
        self.span = 0.0
        self.candidate: tuple[float, float] | None = None
        self.last_t = self.now()

    def _query(self) -> FeatureSet | None:
        value = self.port("features")
        fs = value.features if isinstance(value, Query) else value
        if not isinstance(fs, FeatureSet):
            return None
        if fs is not getattr(self, "_query_in", None):
            self._query_in = fs
            self._query_crop = central_keypoints(fs, self.port("image_width"), self.port("query_height"),
                                                 self.port("crop_width"), self.port("crop_height"))
        return self._query_crop

    def _look(self, obs: Observation, heading: float) -> int:
        """Match a new head image; update the bearing. Returns the number of matches (-1: no new image)."""
        view = self.get(bbk.FEATURES)
        if view is None and self.context.extractor is not None:
            view = obs.head.features(self.context.extractor)  # renders and extracts only now, once per frame
        query = self._query()
        if view is None or query is None:
            return -1
        qi, vi = keypoint_matches(query, view, self.port("ratio"))
        if len(vi) < self.port("min_matches"):
            return len(vi)
        u = view.keypoints[vi, 0]
        bearing = keypoint_bearing(u, self.port("image_width"), math.radians(self.port("hfov_deg")))
        world = bearing + heading  # in the odometry frame, comparable across ticks while turning
        agree = math.radians(self.port("agree_deg"))
        t = self.now()
        tracking = math.isfinite(self.bearing) and t - self.seen_at <= self.port("memory_seconds")
        near_tracked = tracking and abs(float(wrap_angle(world - self.bearing - self.heading_at_sighting))) <= agree
        if not near_tracked and not self._confirmed(world, t, agree):
            return 0  # one sighting is not enough: chance matches rarely repeat at the same bearing
        lo, hi = np.percentile(u, [10.0, 90.0])
        self.span = float(hi - lo) / self.port("image_width")
        self.bearing, self.heading_at_sighting = bearing, heading
        if not math.isfinite(self.seen_at):
            self.event("object_seen", matches=len(vi), bearing_deg=round(math.degrees(self.bearing), 1))
        self.seen_at = t
        return len(vi)

    def _confirmed(self, world: float, t: float, agree: float) -> bool:
        """Remember a sighting at odometry-frame bearing ``world`` [rad] at time ``t`` [s]; True when the previous
        unconfirmed one, at most a second old, agrees within ``agree`` [rad]."""
        prev, self.candidate = self.candidate, (world, t)
        ok = prev is not None and t - prev[1] <= 1.0 and abs(float(wrap_angle(world - prev[0]))) <= agree
        if ok:
            self.candidate = None
        return ok

    def update(self) -> Status:
        """RUNNING while searching, walking or closing in; SUCCESS after closing in; FAILURE after a vain search."""
        obs = self.get(bbk.OBSERVATION)
        if obs is None or self._query() is None:
            self.feedback_message = "no observation or no query"
            return Status.FAILURE
        t = self.now()
        dt, self.last_t = max(0.0, t - self.last_t), t
        heading = float(obs.odometry.theta)
        n = self._look(obs, heading)
        sonar = float(np.min(obs.sonar_m))
        ahead = (float(wrap_angle(self.bearing - (heading - self.heading_at_sighting)))
                 if math.isfinite(self.bearing) else math.nan)
        if math.isnan(self.creep_start):
            recent = t - self.seen_at <= self.port("memory_seconds")
            wide = 0.0 < self.port("near_width") <= self.span and n >= self.port("min_matches")
            if recent and (sonar < self.port("stop_sonar_m") or wide):
                self.creep_start = t
                self.event("object_close", sonar_m=round(sonar, 3), span=round(self.span, 2),
                           bearing_deg=round(math.degrees(ahead), 1))
        if not math.isnan(self.creep_start):
            if t - self.creep_start >= self.port("creep_seconds"):
                self.act(Command())
                self.event("object_reached")
                return Status.SUCCESS
            turn = 0.0 if math.isnan(ahead) else float(np.clip(2.0 * ahead, -0.3, 0.3))
            self.act(Command(x=self.port("creep_speed"), theta=turn))
            self.feedback_message = f"closing in, sonar {sonar:.2f} m"
            return Status.RUNNING
        if t - self.seen_at <= self.port("memory_seconds"):
            x, theta = steer(ahead, 2.0, math.radians(20.0))
            self.act(Command(x=x, theta=theta))
            self.feedback_message = f"walking to it: bearing {math.degrees(ahead):.0f} deg, sonar {sonar:.2f} m"
            return Status.RUNNING
        if self.turned >= math.radians(self.port("search_deg")):
            self.event("object_not_seen", turned_deg=round(math.degrees(self.turned)))
            self.feedback_message = "not seen after a whole turn"
            return Status.FAILURE
        direction = 1.0 if math.isnan(ahead) or ahead >= 0 else -1.0  # turn towards where it was last
        self.turned += abs(self.port("search_turn")) * MOVE_TOWARD_FULL_TURN_RATE * dt
        self.act(Command(theta=direction * self.port("search_turn")))
        self.feedback_message = f"looking for it: turned {math.degrees(self.turned):.0f} deg"
        return Status.RUNNING

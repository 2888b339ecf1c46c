"""Seeing the queried object in the head image (ObjectEye) and walking up to it (ApproachSeenObject)."""

from __future__ import annotations

import math

import numpy as np
from py_trees.common import Status

from nao_bt.bt import blackboard as bbk
from nao_bt.bt.blackboard import ObjectMemory, Query, Sighting
from nao_bt.bt.leaves.base import NaoLeaf
from nao_bt.bt.ports import ESTIMATE_IN, HEAD_FEATURES_IN, OBJECT_MEMORY_INOUT, OBSERVATION_IN, TARGET_IN
from nao_bt.bt.registry import Port, register
from nao_bt.conventions import MOVE_TOWARD_FULL_TURN_RATE, image_angle, wrap_angle
from nao_bt.model.descriptors import FeatureSet, keypoint_matches
from nao_bt.model.fetch import locate_from_bearings, merge_rays, ray_offsets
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


#: Ports of every leaf that looks for the queried object in the head image (ObjectEye's settings; it also reads
#: /nao/target, which each such leaf declares itself).
EYE_PORTS: tuple[Port, ...] = (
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
         "needs a second one within 1 s; a sighting this far off the last one needs two)", minimum=0.0,
         unit="deg"),
    Port("ratio", "float", 0.75, description="Lowe's ratio for matching the head image", minimum=0.0, maximum=1.0),
    Port("hfov_deg", "float", 60.9, description="head camera's horizontal field of view", minimum=1.0,
         maximum=179.0, unit="deg"),
    Port("image_width", "float", 320.0, description="width of the head image and of the query picture",
         minimum=1.0, unit="px"),
    Port("memory_seconds", "float", 3.0,
         description="a sighting agreeing with one this recent needs no second one", minimum=0.0, unit="s"),
    Port("gate_m", "float", 1.0, description="a sighting whose ray passes farther than this from the object "
         "target node (or points away from it) is not the object (0: no gate)", minimum=0.0, unit="m"),
    Port("look_period_s", "float", 0.2, description="match a head image at most this often (each look renders "
         "and extracts one)", minimum=0.0, unit="s"),
    OBSERVATION_IN,
    HEAD_FEATURES_IN,
    ESTIMATE_IN,
    OBJECT_MEMORY_INOUT,
)

#: Sighting rays: spread of a head-image bearing and least sideways spread of a ray, [rad] and [m]
#: (offline: bearings within 8 deg when seen, docs/model.md); spread of the target node as a prior, [m]
#: (the appearance match's target node is within 30 px, about 0.7 m, of the object when found).
RAY_BEARING_SIGMA: float = math.radians(8.0)
RAY_MIN_SIGMA_M: float = 0.1
PRIOR_SIGMA_M: float = 0.5
#: Sightings from within this of one another are one viewpoint, one ray (model.fetch.merge_rays), [m].
VIEWPOINT_M: float = 0.2


def object_memory(leaf: NaoLeaf, query: object) -> ObjectMemory:
    """The blackboard's ObjectMemory for ``query``: a new one (written) when it holds another query's or none."""
    mem = leaf.get(bbk.OBJECT_MEMORY)
    if not isinstance(mem, ObjectMemory) or mem.query is not query:
        mem = ObjectMemory(query)
        leaf.bb.set(bbk.OBJECT_MEMORY, mem)
    return mem


def robot_floor(leaf: NaoLeaf, min_confidence: float = 0.3) -> np.ndarray | None:
    """The robot's floor position (ceiling calibration's floor offset), shape (2,), [m]; None if not localized."""
    est = leaf.get(bbk.ESTIMATE)
    cal = leaf.context.calibration
    if est is None or cal is None or len(est.robot) == 0 or est.robot.confidence < min_confidence:
        return None
    return np.asarray(cal.floor_offset(est.robot.best()), float)


class ObjectEye:
    """Finds the queried object in head images and keeps the ObjectMemory (sightings, position estimate).

    Each new head image is matched with the query's central keypoints (``central_keypoints``:
    the picture shows the object in its middle) by ``descriptors.keypoint_matches``; with at
    least ``min_matches`` matches the median column of the matched keypoints gives the object's
    bearing (pinhole model). A sighting counts (is confirmed) when a second one within 1 s agrees
    within ``agree_deg`` in the odometry frame, or when it agrees with the last confirmed one
    (at most ``memory_seconds`` old): single chance matches rarely repeat at the same bearing.
    A confirmed sighting whose ray passes farther than ``gate_m`` from the object target node
    (or points away from it) is dropped: background that looks like the query's (the same wood
    on another table) is seen elsewhere, the object near its target node.
    Each confirmed sighting is a ray (robot floor position, O^p + bearing); the object's
    position is re-estimated from all rays, one per viewpoint (``model.fetch.merge_rays``), with
    the latest object target node as prior (``model.fetch.locate_from_bearings``).

    Attributes:
        leaf: the leaf whose ports and blackboard it uses.
        candidate: latest unconfirmed sighting (bearing in the odometry frame [rad], time [s]), or None.
        columns: image columns of the last confirmed sighting's matched keypoints, [px].
    """

    def __init__(self, leaf: NaoLeaf) -> None:
        self.leaf = leaf
        self.candidate: tuple[float, float] | None = None
        self.columns = np.zeros(0)
        self._query_in: object = None
        self._query_crop: FeatureSet | None = None
        self._next_look = -math.inf

    def query(self) -> tuple[object, FeatureSet | None]:
        """(the port's value, the query's central keypoints or None)."""
        value = self.leaf.port("features")
        fs = value.features if isinstance(value, Query) else value
        if not isinstance(fs, FeatureSet):
            return value, None
        if fs is not self._query_in:
            p = self.leaf.port
            self._query_in = fs
            self._query_crop = central_keypoints(fs, p("image_width"), p("query_height"), p("crop_width"),
                                                 p("crop_height"))
        return value, self._query_crop

    def memory(self) -> ObjectMemory:
        """The ObjectMemory of the current query."""
        return object_memory(self.leaf, self.query()[0])

    def look(self, obs: Observation) -> tuple[int, Sighting | None]:
        """Match a new head image: (matches, -1 without a new image or before look_period_s; the confirmed
        Sighting or None)."""
        leaf, p = self.leaf, self.leaf.port
        if leaf.now() < self._next_look:
            return -1, None
        view = leaf.get(bbk.FEATURES)
        if view is None and leaf.context.extractor is not None:
            view = obs.head.features(leaf.context.extractor)  # renders and extracts only now, once per frame
        value, query = self.query()
        if view is None or query is None:
            return -1, None
        self._next_look = leaf.now() + p("look_period_s") - 1e-6
        qi, vi = keypoint_matches(query, view, p("ratio"))
        if len(vi) < p("min_matches"):
            return len(vi), None
        u = view.keypoints[vi, 0]
        heading = float(obs.odometry.theta)
        bearing = keypoint_bearing(u, p("image_width"), math.radians(p("hfov_deg")))
        world = bearing + heading  # in the odometry frame, comparable across ticks while turning
        agree, t = math.radians(p("agree_deg")), self.leaf.now()
        mem = object_memory(leaf, value)
        last = mem.last()
        near_last = (last is not None and t - last.t <= p("memory_seconds")
                     and abs(float(wrap_angle(world - last.bearing - last.heading))) <= agree)
        if not near_last and not self._confirmed(world, t, agree):
            return 0, None
        est = leaf.get(bbk.ESTIMATE)
        o_p = float(est.robot_orientation) if est is not None else math.nan
        origin = robot_floor(leaf)
        sighting = Sighting(t, bearing, heading, origin, o_p + bearing, len(vi))
        if not self._plausible(mem, sighting):
            self.candidate = None
            return 0, None
        if not mem.sightings:
            leaf.event("object_seen", matches=len(vi), bearing_deg=round(math.degrees(bearing), 1))
        mem.sightings.append(sighting)
        self.columns = u
        self.update_estimate(mem)
        return len(vi), sighting

    def _confirmed(self, world: float, t: float, agree: float) -> bool:
        """Remember a sighting at odometry-frame bearing ``world`` [rad] at time ``t`` [s]; True when the previous
        unconfirmed one, at most a second old, agrees within ``agree`` [rad]."""
        prev, self.candidate = self.candidate, (world, t)
        ok = prev is not None and t - prev[1] <= 1.0 and abs(float(wrap_angle(world - prev[0]))) <= agree
        if ok:
            self.candidate = None
        return ok

    def _plausible(self, mem: ObjectMemory, s: Sighting) -> bool:
        """Whether a sighting's ray passes within gate_m of the object target node, ahead of the robot (True when
        there is no gate, target node, robot position or orientation)."""
        gate = self.leaf.port("gate_m")
        prior = self.prior()
        prior = mem.prior if prior is None else prior
        if gate <= 0.0 or prior is None or s.origin is None or not math.isfinite(s.angle):
            return True
        along, across = ray_offsets(s.origin, s.angle, prior)
        return along > -gate and abs(across) <= gate

    def prior(self) -> np.ndarray | None:
        """The object target node's floor position (the prior of the estimate), [m], or None."""
        target, cal = self.leaf.get(bbk.TARGET), self.leaf.context.calibration
        if target is None or target.kind != "object" or cal is None:
            return None
        return np.asarray(cal.floor_offset(np.asarray(target.position, float)), float)

    def update_estimate(self, mem: ObjectMemory) -> None:
        """Re-estimate the object's floor position from the memory's rays and the target node."""
        prior = self.prior()
        if prior is not None:
            mem.prior = prior
        rays = [s for s in mem.sightings if s.origin is not None and math.isfinite(s.angle)]
        if mem.prior is None or not rays:
            return
        origins, angles, _ = merge_rays(np.array([s.origin for s in rays]), np.array([s.angle for s in rays]),
                                        VIEWPOINT_M)
        mem.estimate = locate_from_bearings(origins, angles, mem.prior, PRIOR_SIGMA_M, RAY_BEARING_SIGMA,
                                            RAY_MIN_SIGMA_M)


def estimated_range(leaf: NaoLeaf, mem: ObjectMemory) -> float:
    """Floor distance from the robot to the estimated object, [m] (nan without an estimate or a robot position)."""
    here = robot_floor(leaf)
    if mem.estimate is None or here is None:
        return math.nan
    return float(np.hypot(*(mem.estimate - here)))


@register(
    "ApproachSeenObject",
    ports=EYE_PORTS + (
        Port("stop_sonar_m", "float", 0.3, description="close in when the nearer sonar reads under this",
             minimum=0.0, unit="m"),
        Port("max_close_m", "float", 1.0, description="... and the object's estimated position is at most this "
             "far (farther: the sonar sees something else, FAILURE); 0: no check", minimum=0.0, unit="m"),
        Port("near_width", "float", 0.0, description="or when the middle 80 % of the matched keypoints span this "
             "share of the image width (0: off; for objects the sonar does not see)", minimum=0.0, maximum=1.0,
             unit="1"),
        Port("creep_seconds", "float", 4.0, description="then walk on slowly this long (the hand reaches over)",
             minimum=0.0, unit="s"),
        Port("creep_speed", "float", 0.5, description="forward command while closing in", minimum=0.0, maximum=1.0),
        Port("search_deg", "float", 400.0, description="turn on the spot at most this far looking for it (FAILURE)",
             minimum=0.0, unit="deg"),
        Port("search_turn", "float", 0.5, description="turn command while looking", minimum=0.05, maximum=1.0),
        TARGET_IN,
    ),
)
class ApproachSeenObject(NaoLeaf):
    """Walks up to the queried object as the head camera sees it until it is within the hand's reach.

    ObjectEye finds the object in each new head image. Not seen yet: turn on the spot, towards
    the object's estimated position if the memory has one (FAILURE after ``search_deg``).
    Seen: turn towards it and walk forward when roughly aligned; between sightings (and for
    ``memory_seconds`` after the last one) the bearing is carried along with the odometry's
    heading. When the nearer sonar reads under ``stop_sonar_m`` (the support or the object just
    ahead) or (when near_width > 0) the matched keypoints span ``near_width`` of the image, close
    in: walk on at ``creep_speed`` for ``creep_seconds`` (the sonar's 0.25 m floor is farther
    than the hand reaches over a table), then SUCCESS. When the sonar reads under
    ``stop_sonar_m`` while the object's estimated position is farther than ``max_close_m``, the
    sonar sees other furniture in the way: FAILURE (``object_blocked``), so the tree tries another
    approach point. The sonar reflex is deliberately not above this leaf: reaching an object
    means going nearer to its support than the reflex allows.

    Attributes:
        eye: the ObjectEye (sightings, estimate).
        turned: angle turned while searching, [rad].
        creep_start: time the close-in began, [s] (nan: not yet).
        last_t: time of the previous tick, [s].
    """

    def initialise(self) -> None:
        """Start looking afresh (the memory's sightings stay)."""
        self.eye = ObjectEye(self)
        self.turned = 0.0
        self.creep_start = math.nan
        self.last_t = self.now()

    def _search_direction(self, obs: Observation, mem: ObjectMemory, last: Sighting | None) -> float:
        """+1 (counter-clockwise) or -1: towards the last sighting, else towards the estimated position."""
        if last is not None:
            return 1.0 if last.bearing_now(float(obs.odometry.theta)) >= 0 else -1.0
        here, est = robot_floor(self), self.get(bbk.ESTIMATE)
        if mem.estimate is None or here is None or est is None or not math.isfinite(est.robot_orientation):
            return 1.0
        dx, dy = mem.estimate - here
        return 1.0 if float(wrap_angle(image_angle(dx, dy) - est.robot_orientation)) >= 0 else -1.0

    def update(self) -> Status:
        """RUNNING while searching, walking or closing in; SUCCESS after closing in; FAILURE after a vain search
        or when other furniture blocks the way."""
        obs = self.get(bbk.OBSERVATION)
        if obs is None or self.eye.query()[1] is None:
            self.feedback_message = "no observation or no query"
            return Status.FAILURE
        t = self.now()
        dt, self.last_t = max(0.0, t - self.last_t), t
        heading = float(obs.odometry.theta)
        n, _ = self.eye.look(obs)
        mem = self.eye.memory()
        last = mem.last()
        recent = last is not None and t - last.t <= self.port("memory_seconds")
        ahead = last.bearing_now(heading) if last is not None else math.nan
        sonar = float(np.min(obs.sonar_m))
        if math.isnan(self.creep_start) and recent:
            span = 0.0
            if len(self.eye.columns):
                lo, hi = np.percentile(self.eye.columns, [10.0, 90.0])
                span = float(hi - lo) / self.port("image_width")
            wide = 0.0 < self.port("near_width") <= span and n >= self.port("min_matches")
            if sonar < self.port("stop_sonar_m") or wide:
                far = estimated_range(self, mem)
                if not wide and 0.0 < self.port("max_close_m") < far:
                    self.act(Command())
                    self.event("object_blocked", sonar_m=round(sonar, 3), estimated_m=round(far, 2))
                    self.feedback_message = f"sonar {sonar:.2f} m but the object is {far:.2f} m away"
                    return Status.FAILURE
                self.creep_start = t
                self.event("object_close", sonar_m=round(sonar, 3), span=round(span, 2),
                           bearing_deg=round(math.degrees(ahead), 1), estimated_m=round(far, 2))
        if not math.isnan(self.creep_start):
            if t - self.creep_start >= self.port("creep_seconds"):
                self.act(Command())
                self.event("object_reached")
                return Status.SUCCESS
            turn = 0.0 if math.isnan(ahead) else float(np.clip(2.0 * ahead, -0.3, 0.3))
            self.act(Command(x=self.port("creep_speed"), theta=turn))
            self.feedback_message = f"closing in, sonar {sonar:.2f} m"
            return Status.RUNNING
        if recent:
            x, theta = steer(ahead, 2.0, math.radians(20.0))
            self.act(Command(x=x, theta=theta))
            self.feedback_message = f"walking to it: bearing {math.degrees(ahead):.0f} deg, sonar {sonar:.2f} m"
            return Status.RUNNING
        if self.turned >= math.radians(self.port("search_deg")):
            self.event("object_not_seen", turned_deg=round(math.degrees(self.turned)))
            self.feedback_message = "not seen after a whole turn"
            return Status.FAILURE
        direction = self._search_direction(obs, mem, last)
        self.turned += abs(self.port("search_turn")) * MOVE_TOWARD_FULL_TURN_RATE * dt
        self.act(Command(theta=direction * self.port("search_turn")))
        self.feedback_message = f"looking for it: turned {math.degrees(self.turned):.0f} deg"
        return Status.RUNNING

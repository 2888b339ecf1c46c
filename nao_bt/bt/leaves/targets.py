"""Target leaves: mark the goal in the map (the person, Eq. 27; an object, Eq. 28; a pixel), check it is reached."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from py_trees.common import Status

from nao_bt.bt import blackboard as bbk
from nao_bt.bt.blackboard import Query, Target
from nao_bt.bt.context import TreeContext
from nao_bt.bt.leaves.base import NaoLeaf
from nao_bt.bt.ports import (
    ESTIMATE_IN,
    MAP_IN,
    OBJECT_MEMORY_IN,
    OBSERVATION_IN,
    PERSON_MIN_CONFIDENCE_FOR_TARGET,
    QUERIES_INOUT,
    QUERY_OUT,
    ROBOT_MIN_CONFIDENCE_AT_GOAL,
    TARGET_IN,
    TARGET_INOUT,
)
from nao_bt.bt.registry import BlackboardRef, Port, register
from nao_bt.conventions import image_angle, wrap_angle
from nao_bt.errors import ImageError, TreeError
from nao_bt.model import reward as reward_model
from nao_bt.model.sensorimotor_map import PersonTarget


def robot_position(estimate: Any) -> np.ndarray | None:
    """The robot's best position hypothesis, shape (2,), [px], or None."""
    if estimate is None:
        return None
    return estimate.robot.best()


class TargetLeaf(NaoLeaf):
    """Shared part of the target setters: build a Target from a goodness of match and post it."""

    BASE_PORTS = NaoLeaf.BASE_PORTS + (MAP_IN, TARGET_INOUT)

    def post(self, kind: str, label: str, match: np.ndarray, position: np.ndarray | None) -> Status:
        """Eqs. 29-30 on the match, then write the target; FAILURE if no neuron gets reward.

        Args:
            kind: "person", "object", "pixel" or "explore".
            label: what the target is.
            match: goodness of match m of every neuron (Eq. 27 or 28), shape (m,).
            position: goal position (px), or None to use the target node's position.

        Returns:
            SUCCESS when the target was written, FAILURE when no neuron passed Eq. 30.
        """
        smap = self.get(bbk.MAP)
        r0 = reward_model.initial_reward(match, smap.config.planning)
        if not np.any(r0 > 0.0):
            self.feedback_message = f"no neuron matches the {kind} target"
            return Status.FAILURE
        node = int(np.argmax(r0))
        pos = smap.graph.positions()[node] if position is None else np.asarray(position, dtype=float).copy()
        old = self.get(bbk.TARGET)
        target = Target(
            kind=kind, label=label, match=np.array(match, dtype=float), reward=r0, position=pos, node=node, t=self.now()
        )
        self.bb.set(bbk.TARGET, target)
        if old is None or old.kind != kind or old.label != label or old.node != node:
            self.event("target", kind=kind, label=label, node=node, x=float(pos[0]), y=float(pos[1]))
        self.feedback_message = repr(target)
        return Status.SUCCESS

    def map_or_fail(self) -> Any:
        smap = self.get(bbk.MAP)
        if smap is None or smap.n_neurons == 0:
            self.feedback_message = "no map"
            return None
        return smap


@register(
    "SetTargetPerson",
    ports=(
        PERSON_MIN_CONFIDENCE_FOR_TARGET,
        Port(
            "hold_seconds",
            "float",
            2.0,
            description="keep the last person target this long while the person is not tracked",
            minimum=0.0,
            unit="s",
        ),
        Port("label", "str", "person", description="name of the target in events"),
        ESTIMATE_IN,
    ),
)
class SetTargetPerson(TargetLeaf):
    """Marks the tracked person as the goal: Eq. 27 over the person hypotheses, then Eqs. 29-30.

    Succeeds when the target is set; while the person is not tracked it keeps succeeding with
    the last person target for ``hold_seconds``, then fails (also without a map). Tick it every
    tick (under a ReactiveSequence) to follow a moving person.
    """

    def update(self) -> Status:
        """Set the target from the person hypotheses."""
        smap = self.map_or_fail()
        est = self.get(bbk.ESTIMATE)
        if smap is None or est is None:
            self.feedback_message = "no map" if smap is None else "no estimate"
            return Status.FAILURE
        person = est.person
        if len(person) == 0 or person.confidence < self.port("min_confidence"):
            old = self.get(bbk.TARGET)
            if (
                old is not None
                and old.kind == "person"
                and old.match.shape[0] == smap.n_neurons
                and self.now() - old.t <= self.port("hold_seconds")
            ):
                self.feedback_message = "person not tracked: keeping the last target"
                return Status.SUCCESS
            self.feedback_message = f"person not tracked (confidence {person.confidence:.2f})"
            return Status.FAILURE
        match = smap.goodness(PersonTarget(person.positions, person.weights))
        return self.post("person", self.port("label"), match, person.best())


@register(
    "SetTargetPixel",
    ports=(
        Port("x", "float", required=True, description="goal x in the ceiling image", unit="px"),
        Port("y", "float", required=True, description="goal y in the ceiling image", unit="px"),
        Port("label", "str", "pixel", description="name of the target in events"),
    ),
)
class SetTargetPixel(TargetLeaf):
    """Marks a ceiling-image pixel as the goal (Eq. 27 with one hypothesis of weight 1)."""

    def update(self) -> Status:
        """Set the target at (x, y)."""
        smap = self.map_or_fail()
        if smap is None:
            return Status.FAILURE
        xy = np.array([self.port("x"), self.port("y")], dtype=float)
        match = smap.goodness(PersonTarget(xy.reshape(1, 2), np.ones(1)))
        return self.post("pixel", self.port("label"), match, xy)


@register(
    "SetTargetObject",
    ports=(
        Port("image", "path", None, description="query image file (relative to the tree file); or use features"),
        Port("features", "str", None, description="blackboard reference to a Query or FeatureSet, e.g. {query}"),
        Port("label", "str", "", description="object name (default: the Query's label or the image's file name)"),
        Port("skip_missed", "bool", False, description="leave out the neurons within AppearanceConfig.place_radius "
             "of target nodes at which LocateObject did not see the object (/nao/object_memory)"),
        OBJECT_MEMORY_IN,
    ),
)
class SetTargetObject(TargetLeaf):
    """Marks where the appearance memory best matches a query image as the goal (Eqs. 28-30).

    Eq. 28 is ``SensorimotorMap.object_match`` (matching.place_match_scores): Lowe's ratio test of each query keypoint
    against the nearest one stored at another place (farther than AppearanceConfig.place_radius),
    so what the robot saw everywhere does not count. The goal position is the target node, the
    neuron with the highest initial reward (the paper's object-finding criterion). Fails, with
    an ``object_not_found`` event, for a query with fewer than AppearanceConfig.min_features
    keypoints (featureless) and when no stored feature matches the query. With ``skip_missed``
    the neurons near target nodes where the head camera did not find this query's object
    (ObjectMemory.missed) get no match, so the next try goes to the next best place.

    Attributes:
        image_features: FeatureSet extracted from the ``image`` port at load time, or None.
    """

    def __init__(self, name: str, ports: dict[str, Any], context: TreeContext) -> None:
        super().__init__(name, ports, context)
        has_image = self.ports["image"] is not None
        has_features = self.ports["features"] is not None
        if has_image == has_features:
            raise TreeError("give exactly one of the ports image and features")
        if has_features and not isinstance(self.ports["features"], BlackboardRef):
            got = self.ports["features"]
            raise TreeError(f"port 'features': expected a blackboard reference like {{query}}, got {got!r}")
        self.image_features = None
        if has_image and not isinstance(self.ports["image"], BlackboardRef):
            self.image_features = self._load(context.resolve(self.ports["image"]), context)

    @staticmethod
    def _load(path: Path, context: TreeContext) -> Any:
        if not path.is_file():
            raise ImageError(f"port 'image': query image {path} not found")
        if context.extractor is None:
            return None  # checked to exist; features are extracted when an extractor is given
        if context.load_image is not None:
            image = context.load_image(path)
        else:
            from nao_bt.perception.features import load_query_image

            image = load_query_image(path)
        return context.extractor.extract(image)

    def query(self) -> tuple[str, Any]:
        """(label, FeatureSet) of the query."""
        label = self.port("label")
        if self.ports["features"] is not None:
            value = self.port("features")
            if isinstance(value, Query):
                return label or value.label, value.features
            return label or "object", value
        if self.image_features is None:
            raise TreeError(f"leaf {self.name!r}: no feature extractor in the tree's context for port 'image'")
        return label or Path(str(self.ports["image"])).stem, self.image_features

    def update(self) -> Status:
        """Set the target at the best appearance match."""
        smap = self.map_or_fail()
        if smap is None:
            return Status.FAILURE
        label, features = self.query()
        if features is None:
            self.feedback_message = "no query"
            return Status.FAILURE
        cfg = smap.config.appearance
        if len(features) < cfg.min_features:
            self.feedback_message = f"featureless query {label!r}: {len(features)} keypoints"
            self.event("object_not_found", label=label, reason="featureless query", keypoints=len(features))
            return Status.FAILURE
        match = smap.object_match(features)
        mem = self.get(bbk.OBJECT_MEMORY)
        if self.port("skip_missed") and mem is not None and mem.missed and mem.query is self.port("features"):
            d = np.hypot(*(smap.graph.positions()[:, None, :] - np.array(mem.missed)[None, :, :]).transpose(2, 0, 1))
            match = np.where(d.min(axis=1) <= cfg.place_radius, 0.0, match)
        if not np.any(match > 0.0):
            self.feedback_message = f"no stored feature matches {label!r}"
            self.event("object_not_found", label=label, reason="no stored feature matches")
            return Status.FAILURE
        status = self.post("object", label, reward_model.goodness_from_appearance(match), None)
        if status == Status.SUCCESS:
            self.event("object_match", label=label, node=int(self.get(bbk.TARGET).node),
                       score=round(float(match.max()), 3), keypoints=len(features))
        return status


@register(
    "GoalReached",
    kind="condition",
    ports=(
        Port(
            "distance_px",
            "float",
            30.0,
            description="success radius around the target position (when distance_m is 0)",
            minimum=0.0,
            unit="px",
        ),
        Port(
            "distance_m",
            "float",
            0.0,
            description="success radius on the floor, through the ceiling calibration; 0: use distance_px",
            minimum=0.0,
            unit="m",
        ),
        ROBOT_MIN_CONFIDENCE_AT_GOAL,
        TARGET_IN,
        ESTIMATE_IN,
    ),
)
class GoalReached(NaoLeaf):
    """SUCCESS when the robot's best position hypothesis is within the success radius of the target, else FAILURE.

    With ``distance_m`` > 0 the radius is a floor distance: both pixels are turned into floor
    positions with the ceiling camera's calibration (TreeContext.calibration; RuntimeError without
    one), so the radius means the same near the fish-eye's edge (about 25-35 px/m) as at its
    centre (about 42 px/m). FAILURE while the robot estimate is unconfident: a robot hidden from
    the ceiling camera (under a table) gets estimates that jump around and may land on the goal.
    """

    def update(self) -> Status:
        """Compare the robot estimate with the target."""
        target = self.get(bbk.TARGET)
        est = self.get(bbk.ESTIMATE)
        xy = robot_position(est)
        if target is None or xy is None or est.robot.confidence < self.port("min_confidence"):
            self.feedback_message = "no target" if target is None else "robot not localized"
            return Status.FAILURE
        radius_m = self.port("distance_m")
        if radius_m > 0.0:
            d = self.context.require_calibration(self.name).floor_distance(xy, target.position)
            self.feedback_message = f"{d:.2f} m from {target.kind}"
            return Status.SUCCESS if d <= radius_m else Status.FAILURE
        d = float(np.hypot(*(xy - target.position)))
        self.feedback_message = f"{d:.0f} px from {target.kind}"
        if d <= self.port("distance_px"):
            return Status.SUCCESS
        return Status.FAILURE


@register(
    "TargetInSonarRange",
    kind="condition",
    ports=(
        Port(
            "sonar_m",
            "float",
            0.47,
            description="SUCCESS when the mean of both sonars reads under this (the reflex fires at about 0.42 m)",
            minimum=0.0,
            unit="m",
        ),
        Port(
            "max_distance_m",
            "float",
            0.8,
            description="... and the target is at most this far by the ceiling estimate",
            minimum=0.0,
            unit="m",
        ),
        Port(
            "max_bearing",
            "float",
            0.6,
            description="... and lies at most this far either side of the robot's heading O^p",
            minimum=0.0,
            maximum=3.1416,
            unit="rad",
        ),
        ROBOT_MIN_CONFIDENCE_AT_GOAL,
        TARGET_IN,
        ESTIMATE_IN,
        OBSERVATION_IN,
    ),
)
class TargetInSonarRange(NaoLeaf):
    """SUCCESS when the sonars see the target just ahead: the arrival test for a target that is a body (a person).

    The ceiling estimate of a person near the fish-eye's edge can be 0.1-0.2 m off; the sonars
    measure the distance to the person's legs directly. So once the target is near by the
    ceiling estimate (``max_distance_m``) and ahead (``max_bearing``), a mean reading of both
    sonars under ``sonar_m`` (both see the body in front, not a chair to one side) is taken as
    having arrived, a few centimetres before the reflex would fire
    and push the robot away from its goal. FAILURE otherwise (also without a target or an
    estimate). Floor distances go through TreeContext.calibration (RuntimeError without one).
    """

    def update(self) -> Status:
        """Check distance, bearing and sonar."""
        target = self.get(bbk.TARGET)
        est = self.get(bbk.ESTIMATE)
        obs = self.get(bbk.OBSERVATION)
        xy = robot_position(est)
        if target is None or xy is None or obs is None or est.robot.confidence < self.port("min_confidence"):
            self.feedback_message = "no target, sonar or confident robot estimate"
            return Status.FAILURE
        o_p = float(est.robot_orientation)
        if not math.isfinite(o_p):
            self.feedback_message = "no orientation"
            return Status.FAILURE
        d = self.context.require_calibration(self.name).floor_distance(xy, target.position)
        dx, dy = (float(v) for v in (np.asarray(target.position, float) - xy))
        bearing = abs(float(wrap_angle(image_angle(dx, dy) - o_p)))
        sonar = float(np.mean(np.asarray(obs.sonar_m, dtype=float)))
        self.feedback_message = f"{d:.2f} m, {math.degrees(bearing):.0f} deg, sonar {sonar:.2f} m"
        if d <= self.port("max_distance_m") and bearing <= self.port("max_bearing") and sonar < self.port("sonar_m"):
            return Status.SUCCESS
        return Status.FAILURE


@register("NextQuery", ports=(QUERIES_INOUT, QUERY_OUT))
class NextQuery(NaoLeaf):
    """Takes the next object to look for from /nao/queries into /nao/query; fails when none is left."""

    def update(self) -> Status:
        """Pop the first query."""
        queries = self.get(bbk.QUERIES, [])
        if not queries:
            self.feedback_message = "no queries left"
            return Status.FAILURE
        q = queries[0]
        self.bb.set(bbk.QUERIES, list(queries[1:]))
        self.bb.set(bbk.QUERY, q)
        self.event("query", label=getattr(q, "label", str(q)))
        return Status.SUCCESS

"""Ports several leaves share, each declared once: the /nao blackboard bindings and the confidence thresholds."""

from __future__ import annotations

from nao_bt.bt import blackboard as bbk
from nao_bt.bt.registry import BlackboardRef, Port


def binding(key: str, direction: str, type_name: str, description: str, name: str | None = None) -> Port:
    """A port bound to a /nao blackboard key: the leaf reads (input) or writes (output, inout) ``{key}``.

    Args:
        key: the blackboard key under /nao, the port's default reference.
        direction: "input", "output" or "inout".
        type_name: the value's type (for Groot2's palette and ``--list``).
        description: one line.
        name: the XML attribute (default: the key).

    Returns:
        The port (type "object": a tree may give it only another "{key}").
    """
    return Port(name or key, "object", BlackboardRef(key), description=description, direction=direction,
                type_name=type_name)


# ---- blackboard bindings (the keys of nao_bt.bt.blackboard; trees/README.md lists who writes each) ----------

OBSERVATION_IN = binding(bbk.OBSERVATION, "input", "Observation",
                         "this tick's observation (time, sonar, odometry, head image, holding)")
ESTIMATE_IN = binding(bbk.ESTIMATE, "input", "TrackEstimate",
                      "this tick's person and robot hypotheses and robot orientation O^p")
FEATURES_IN = binding(bbk.FEATURES, "input", "FeatureSet", "features of the head image taken this tick, or None")
#: /nao/features for a leaf whose port "features" is its query (ApproachSeenObject).
HEAD_FEATURES_IN = binding(bbk.FEATURES, "input", "FeatureSet", "features of the head image taken this tick, or None",
                           name="head_features")
MAP_IN = binding(bbk.MAP, "input", "SensorimotorMap", "the sensorimotor map (its weights may be adapted in place)")
MAP_INOUT = binding(bbk.MAP, "inout", "SensorimotorMap",
                    "the sensorimotor map; a new one from the context's map_factory is written when there is none")
TARGET_IN = binding(bbk.TARGET, "input", "Target", "the target being approached, or None")
TARGET_INOUT = binding(bbk.TARGET, "inout", "Target", "the target being approached (written when it is set)")
PLAN_IN = binding(bbk.PLAN, "input", "Plan", "the navigation's last step (s^r, reward, q^d; for Eq. 37), or None")
PLAN_OUT = binding(bbk.PLAN, "output", "Plan", "this step's plan (s^r, reward, q^d, DNF u, O^d, command)")
COMMAND_OUT = binding(bbk.COMMAND, "output", "Command", "the command for the walk engine (when this leaf acts)")
ACTIVE_LEAF_OUT = binding(bbk.ACTIVE_LEAF, "output", "str", "the name of the leaf that acted this tick")
EVENTS_INOUT = binding(bbk.EVENTS, "inout", "list[dict]",
                       'events for the metrics, appended {"t", "leaf", "event", ...}')
PHASE_OUT = binding(bbk.PHASE, "output", "str", "the name of the protocol phase running")
REQUEST_INOUT = binding(bbk.REQUEST, "inout", "dict",
                        'the request to place the robot {"kind", "start", "label", "id"}; None once answered')
QUERY_OUT = binding(bbk.QUERY, "output", "Query", "the object to look for next")
OBJECT_MEMORY_INOUT = binding(bbk.OBJECT_MEMORY, "inout", "ObjectMemory",
                              "what the head camera saw of the query: sightings, object estimate, approach points tried")
OBJECT_MEMORY_IN = binding(bbk.OBJECT_MEMORY, "input", "ObjectMemory",
                           "what the head camera saw of the query (sightings), or None")
QUERIES_INOUT = binding(bbk.QUERIES, "inout", "list[Query]", "the objects still to look for (the first is taken)")

#: The ports of every leaf: NaoLeaf.act writes command and active_leaf, NaoLeaf.event appends to events.
LEAF_PORTS: tuple[Port, ...] = (COMMAND_OUT, ACTIVE_LEAF_OUT, EVENTS_INOUT)

# ---- confidence thresholds (TrackEstimate confidences in [0, 1]); the XML attribute is min_confidence ---------

#: NavigateDNF: below this robot confidence it stands still (or backs off), it does not plan.
ROBOT_MIN_CONFIDENCE_TO_WALK = Port("min_confidence", "float", 0.1,
                                    description="stand still while the robot estimate is less confident",
                                    minimum=0.0, maximum=1.0, unit="1")
#: GoalReached, TargetInSonarRange, PersonNear: below this robot confidence the goal check fails.
ROBOT_MIN_CONFIDENCE_AT_GOAL = Port("min_confidence", "float", 0.3,
                                    description="FAILURE while the robot estimate is less confident "
                                    "(e.g. hidden under a table)", minimum=0.0, maximum=1.0, unit="1")
#: LearnAppearance: below this robot confidence no view is stored (the neuron would be wrong).
ROBOT_MIN_CONFIDENCE_FOR_VIEWS = Port("min_confidence", "float", 0.3,
                                      description="store views only while the robot estimate is this confident",
                                      minimum=0.0, maximum=1.0, unit="1")
#: SteerToPerson: below this robot or person confidence it fails and leaves the way to the map.
TRACK_MIN_CONFIDENCE_TO_STEER = Port("min_confidence", "float", 0.3,
                                     description="FAILURE while the robot or person estimate is less confident",
                                     minimum=0.0, maximum=1.0, unit="1")
#: SetTargetPerson: below this person confidence the person is not tracked (no new target).
PERSON_MIN_CONFIDENCE_FOR_TARGET = Port("min_confidence", "float", 0.2,
                                        description="ignore the tracker below this person confidence",
                                        minimum=0.0, maximum=1.0, unit="1")
#: ObservePerson: below this person confidence the map learns nothing (and forgets the last winner).
PERSON_MIN_CONFIDENCE_TO_LEARN = Port("min_confidence", "float", 0.5,
                                      description="learn only from person estimates at least this confident",
                                      minimum=0.0, maximum=1.0, unit="1")

#: ObserveRobot: below this robot confidence the map learns nothing from the robot (and forgets its last winner).
ROBOT_MIN_CONFIDENCE_TO_LEARN = Port("min_confidence", "float", 0.5,
                                     description="learn only from robot estimates at least this confident",
                                     minimum=0.0, maximum=1.0, unit="1")
#: Wander: below this robot confidence it walks straight on instead of steering by the map.
ROBOT_MIN_CONFIDENCE_TO_STEER = Port("min_confidence", "float", 0.3,
                                     description="walk straight on while the robot estimate is less confident",
                                     minimum=0.0, maximum=1.0, unit="1")

# ---- other shared tunables ---------------------------------------------------------------------------------

#: NavigateDNF, SteerToPerson: after the reflex turned the robot, keep turning that way this long.
FOLLOW_REFLEX_SECONDS = Port("follow_reflex_seconds", "float", 10.0,
                             description="after a pre-emption during which the robot turned, turn on the spot the "
                             "same way (not back across the obstacle) for this long; 0: off", minimum=0.0, unit="s")

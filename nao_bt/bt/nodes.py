"""NODES: the one list of node types a tree file may use (BehaviorTree.CPP's built-ins, Trial, the leaves)."""

from __future__ import annotations

from nao_bt.bt.builtins import BUILTIN_NODES
from nao_bt.bt.leaves import (
    TRIAL_NODE,
    ApproachSeenObject,
    BackOff,
    Explore,
    GoalReached,
    HaveMap,
    LearnAppearance,
    LocateObject,
    LookAround,
    NavigateDNF,
    NextQuery,
    ObservePerson,
    ObserveRobot,
    PersonNear,
    Phase,
    PickUp,
    Progressing,
    PutDown,
    RequestPlacement,
    SetTargetObject,
    SetTargetPerson,
    SetTargetPixel,
    SonarReflex,
    StandStill,
    SteerToPerson,
    TargetInSonarRange,
    Wait,
    Wander,
    WatchObject,
)
from nao_bt.bt.registry import NodeSpec

#: Every node type the shipped trees may use, handed to the loader (load_tree(..., nodes=NODES)):
#: NodeSpecs for the controls and decorators, leaf classes decorated with @register.
NODES: tuple[NodeSpec | type, ...] = (
    *BUILTIN_NODES,
    TRIAL_NODE,
    # learning (Eqs. 1-20, Eq. 13)
    ObservePerson,
    LearnAppearance,
    HaveMap,
    # exploring
    Explore,
    LookAround,
    # learning the map from the robot's own walking (beyond the paper)
    ObserveRobot,
    Wander,
    # targets (Eqs. 27-30) and goal checks
    SetTargetPerson,
    SetTargetPixel,
    SetTargetObject,
    NextQuery,
    GoalReached,
    TargetInSonarRange,
    PersonNear,
    # moving (Eqs. 14, 21-39)
    NavigateDNF,
    SonarReflex,
    SteerToPerson,
    ApproachSeenObject,
    # fetching (beyond the paper)
    WatchObject,
    LocateObject,
    Progressing,
    BackOff,
    # body and bookkeeping
    PickUp,
    PutDown,
    Wait,
    StandStill,
    Phase,
    RequestPlacement,
)

__all__ = ["NODES"]

"""The project's leaves (py_trees behaviours with ports) and the Trial decorator; nao_bt.bt.nodes lists them."""

from nao_bt.bt.leaves.approach_object import ApproachSeenObject
from nao_bt.bt.leaves.base import NaoLeaf
from nao_bt.bt.leaves.explore import Explore, LookAround
from nao_bt.bt.leaves.explore_map import ObserveRobot, Wander
from nao_bt.bt.leaves.fetch import BackOff, LocateObject, Progressing, WatchObject
from nao_bt.bt.leaves.follow import PersonNear, SteerToPerson
from nao_bt.bt.leaves.grasp import PickUp, PutDown
from nao_bt.bt.leaves.learning import HaveMap, LearnAppearance, ObservePerson
from nao_bt.bt.leaves.navigate import NavigateDNF
from nao_bt.bt.leaves.reflex import SonarReflex
from nao_bt.bt.leaves.targets import (
    GoalReached,
    NextQuery,
    SetTargetObject,
    SetTargetPerson,
    SetTargetPixel,
    TargetInSonarRange,
    TargetLeaf,
)
from nao_bt.bt.leaves.trial import TRIAL_NODE, Phase, RequestPlacement, Trial
from nao_bt.bt.leaves.wait import StandStill, Wait

__all__ = [
    "ApproachSeenObject",
    "BackOff",
    "Explore",
    "GoalReached",
    "HaveMap",
    "LearnAppearance",
    "LocateObject",
    "LookAround",
    "NaoLeaf",
    "NavigateDNF",
    "NextQuery",
    "ObservePerson",
    "ObserveRobot",
    "PersonNear",
    "Phase",
    "PickUp",
    "Progressing",
    "PutDown",
    "RequestPlacement",
    "SetTargetObject",
    "SetTargetPerson",
    "SetTargetPixel",
    "SonarReflex",
    "StandStill",
    "SteerToPerson",
    "TRIAL_NODE",
    "TargetInSonarRange",
    "TargetLeaf",
    "Trial",
    "Wait",
    "Wander",
    "WatchObject",
]

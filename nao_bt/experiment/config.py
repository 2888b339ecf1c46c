"""The protocol's configuration: how long and how often each experiment runs."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class ProtocolConfig:
    """How long and how often each experiment runs.

    Attributes:
        learn_time: longest time to watch the person, [s] simulated.
        explore_time: time to explore for appearance, [s].
        person_trials: go_to_person trials from random starts.
        object_trials: find_object photos per object in each experiment.
        object_experiments: find_object experiments, each with the objects at other candidate
            placements and a fresh exploration (the paper's Section 6.3: 20).
        narrow_trials: trials of each narrow-path test (the paper's Figure 8: 3: normal, first and
            second adaptation).
        narrow_reset_weights: each narrow-path test starts from the connection weights the phase
            began with (the paper learns a map for each test); False: adaptations carry over.
        recovery_trials: trials after the late obstacle is taken away, measuring how its lowered
            connections recover (Eq. 39).
        trial_time: time budget of one navigation trial, [s].
        follow_time: duration of each follow phase (follow_person, follow_person_steer), [s].
        fetch_time: time budget of one fetch_object trial (find, grasp, carry), [s].
        follow_lead: True: during follow_person the person leads at a pace the robot can follow
            (follow_speed_min..follow_speed_max, pausing follow_pause_min..follow_pause_max after a leg
            with probability follow_pause_probability); False: the person walks freely as while the
            map is learned (0.6-1.2 m/s, the world's PersonConfig).
        follow_speed_min: slowest leading speed of a leg, [m/s].
        follow_speed_max: fastest leading speed of a leg, [m/s].
        follow_pause_probability: chance that the leading person stops after a leg, [1].
        follow_pause_min: shortest stop of the leading person, [s].
        follow_pause_max: longest stop of the leading person, [s].
        follow_wait_m: the leading person stops and waits while the robot is farther than this
            behind (ground truth: the person looks back), [m]; 0: never waits.
        follow_resume_m: ... and walks on once the robot is within this, [m].
        min_start_distance: random starts lie at least this far from the goal, [m].
        explore_map_time: longest time the robot walks to learn (or refine) the map itself, [s].
        coverage_every: map-learning phases (learn_map, explore_map) record the map's coverage this
            often, [s] simulated.
    """

    learn_time: float = 240.0  # [s]
    explore_time: float = 300.0  # [s] (about 7 look-arounds in the home; the tree ends it when all is seen)
    person_trials: int = 5
    object_trials: int = 1
    object_experiments: int = 2  # (the paper: 20; each costs an exploration)
    narrow_trials: int = 3
    narrow_reset_weights: bool = True
    recovery_trials: int = 2
    trial_time: float = 120.0  # [s] (the robot walks 0.1 m/s; the longest shortest paths are about 5 m)
    follow_time: float = 120.0  # [s]
    fetch_time: float = 300.0  # [s] (find 180 s at most, approach 2 x 60 s, carry 120 s: rarely all)
    follow_lead: bool = True  # person leads slowly (False: walks freely at the world's speed)
    follow_speed_min: float = 0.1  # [m/s] (the Nao walks 0.1 m/s at x = 1)
    follow_speed_max: float = 0.2  # [m/s] (with the stops the mean pace stays near the robot's)
    follow_pause_probability: float = 0.7  # [1]
    follow_pause_min: float = 2.0  # [s]
    follow_pause_max: float = 8.0  # [s]
    follow_wait_m: float = 0.0  # [m] (off: the walk then does not depend on the robot, so the standing
    #                                    baseline is the same walk; 1.5 m was measured, docs/model.md)
    follow_resume_m: float = 1.0  # [m]
    min_start_distance: float = 1.5  # [m]
    explore_map_time: float = 900.0  # [s] (the tree's own budget, ObserveRobot max_seconds, is 900 s too)
    coverage_every: float = 10.0  # [s]

"""Map adaptation as in the paper's Section 6.4 / Fig. 8: narrow-path tests, a late obstacle, and the recovery of its connections."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from nao_bt.conventions import MOVE_TOWARD_FULL_SPEED, MOVE_TOWARD_FULL_TURN_RATE
from nao_bt.experiment.experimenter import WALK_ENGINE_LIMITS, robot_limits
from nao_bt.experiment.trial_scoring import PERSON_SUCCESS_M
from nao_bt.sim.config import NarrowPathTrial
from nao_bt.sim.rearrange import add_furniture, remove_furniture
from nao_bt.types import STOP

#: A connection counts as lowered when its weight c is below this after a trial (Eq. 38), [1].
LOWERED_BELOW: float = 0.95
#: ... and, for the late obstacle, when c fell by more than this during the test, [1].
LOWERED_BY: float = 0.05


def run_narrow_path(protocol: Any) -> None:
    """The narrow-path phase: every test of the world, then the late obstacle and the recovery.

    Each test (World.config.narrow_path) is run ProtocolConfig.narrow_trials times from its start to
    the person standing at its spot (trial 1: normal navigation, 2: first adaptation, 3: second),
    with trees/go_to_person.xml's GoToPerson, then once by the manual-control oracle
    (Protocol.oracle). With ProtocolConfig.narrow_reset_weights every test starts from the
    connection weights the phase began with (the paper learns a map for each test). Tests marked
    ``late_obstacle`` run after the others with the world's late obstacle placed (it was not there
    while the map was learned); the obstacle is then taken away and ProtocolConfig.recovery_trials
    further trials from the same start record the weights of the connections the obstacle lowered
    (Eq. 39 raises them again where the sonars read free space).

    Writes extra["narrow_path"]: per test its times, success, reflex activations and oracle time
    ("tests"), the first test's figures also under the keys the single-test experiment had
    (trial_times_s, oracle_time_s, lowered_weights), and "recovery" per late-obstacle test.

    Args:
        protocol: the running nao_bt.experiment.protocol.Protocol.
    """
    world, smap = protocol.session.world, protocol.session.map
    tests = world.config.narrow_path
    if not tests:
        protocol.result.extra["narrow_path"] = "the world defines no narrow_path trial"
        return
    start_weights = None if smap is None else smap.graph.weights()
    results: list[dict[str, Any]] = []
    recovery: list[dict[str, Any]] = []
    order = [i for i, t in enumerate(tests) if not t.late_obstacle] + [i for i, t in enumerate(tests) if t.late_obstacle]
    for i in order:
        test = tests[i]
        if protocol.config.narrow_reset_weights:
            restore_weights(smap, start_weights)
        if not test.late_obstacle:
            results.append(narrow_test(protocol, i + 1, test))
            continue
        before = None if smap is None else smap.graph.weights()
        stand_at_test(protocol, test)
        add_furniture(world, world.config.late_obstacle)
        try:
            results.append(narrow_test(protocol, i + 1, test))
        finally:
            remove_furniture(world, world.config.late_obstacle.name)
        recovery.append(recover(protocol, i + 1, test, before))
    results.sort(key=lambda r: r["test"])
    first = results[0]
    protocol.result.extra["narrow_path"] = {
        "trial_times_s": first["trial_times_s"], "oracle_time_s": first["oracle_time_s"],
        "oracle_limited_time_s": first["oracle_limited_time_s"], "oracle_limits": first["oracle_limits"],
        "lowered_weights": first["lowered_weights"], "tests": results, "recovery": recovery,
        "late_obstacle": None if world.config.late_obstacle is None else world.config.late_obstacle.name,
        "weights_reset_per_test": protocol.config.narrow_reset_weights,
    }
    world.set_person_walking(True)


def restore_weights(smap: Any, weights: np.ndarray | None) -> None:
    """Set every connection weight back to ``weights`` (the map's edges are fixed after learning)."""
    if smap is None or weights is None or smap.graph.n_edges != len(weights):
        return
    smap.graph.set_weights(np.arange(len(weights)), weights)


def stand_at_test(protocol: Any, test: NarrowPathTrial) -> None:
    """The person stands at the test's spot; the robot is put at its start, stopped."""
    world = protocol.session.world
    world.set_person_walking(False, at=(float(test.person[0]), float(test.person[1])))
    world.teleport_robot(*test.start)
    protocol.session.command = STOP


def trial_name(kind: str, number: int) -> str:
    """Task name of a narrow-path trial: test 1 keeps the single-test names ("narrow_path", "narrow_path_oracle")."""
    return kind if number == 1 else f"{kind}:{number}"


def narrow_test(protocol: Any, number: int, test: NarrowPathTrial) -> dict[str, Any]:
    """One test: narrow_trials navigation trials and two oracle drives from the test's start (full range, robot's limits).

    Args:
        protocol: the running Protocol.
        number: the test's number (1-based, file order).
        test: the test.

    Returns:
        test, start [x, y, yaw deg], person, late_obstacle, trial_times_s (nan: not reached),
        success, time_used_s, reflex_activations, lowered_weights (after each trial: "i-j" -> c
        for c < LOWERED_BELOW), oracle_time_s (the walk engine's full range), oracle_limited_time_s
        (the robot's own limits, robot_limits) and oracle_limits.
    """
    session = protocol.session
    goal = np.array(test.person, float)
    out: dict[str, Any] = {"test": number, "start": [test.start[0], test.start[1], round(math.degrees(test.start[2]), 1)],
                           "person": list(test.person), "late_obstacle": test.late_obstacle,
                           "trial_times_s": [], "success": [], "time_used_s": [], "reflex_activations": [],
                           "lowered_weights": []}
    for _ in range(protocol.config.narrow_trials):
        res = navigation_trial(protocol, test, trial_name("narrow_path", number))
        out["trial_times_s"].append(res.time_to_goal if res.success else math.nan)
        out["success"].append(res.success)
        out["time_used_s"].append(round(res.time_to_goal, 2))
        out["reflex_activations"].append(res.reflex_activations)
        out["lowered_weights"].append(lowered(session.map))
    stand_at_test(protocol, test)
    limits = robot_limits(session.map.config if session.map is not None else protocol.map_config)
    out["oracle_time_s"] = protocol._oracle_trial(test.start, goal, trial_name("narrow_path_oracle", number),
                                                  WALK_ENGINE_LIMITS, "oracle")
    out["oracle_limited_time_s"] = protocol._oracle_trial(test.start, goal,
                                                          trial_name("narrow_path_oracle_limited", number),
                                                          limits, "oracle_limited")
    out["oracle_limits"] = {"forward_mps": limits.forward * MOVE_TOWARD_FULL_SPEED,
                            "turn_rad_s": limits.turn * MOVE_TOWARD_FULL_TURN_RATE}
    return out


def navigation_trial(protocol: Any, test: NarrowPathTrial, task: str) -> Any:
    """One GoToPerson trial from the test's start to the person at its spot, scored as ``task`` (a TrialResult)."""
    session, world = protocol.session, protocol.session.world
    stand_at_test(protocol, test)
    protocol._settle()
    row, t0 = len(session.log.rows), world.t
    protocol._run("go_to_person", protocol.config.trial_time, "narrow_path", main="GoToPerson")
    return protocol._score(task, row, np.array(test.person, float), PERSON_SUCCESS_M, world.t - t0)


def lowered(smap: Any) -> dict[str, float]:
    """Connections "i-j" with weight below LOWERED_BELOW, and their weights."""
    if smap is None:
        return {}
    c, e = smap.graph.weights(), smap.graph.edges()
    return {f"{e[k, 0]}-{e[k, 1]}": round(float(c[k]), 3) for k in np.flatnonzero(c < LOWERED_BELOW)}


def recover(protocol: Any, number: int, test: NarrowPathTrial, before: np.ndarray | None) -> dict[str, Any]:
    """After a late-obstacle test, with the obstacle gone: recovery_trials trials from the same start.

    Args:
        protocol: the running Protocol.
        number: the test's number.
        test: the test (its start and person).
        before: connection weights when the test began, shape (E,), or None without a map.

    Returns:
        test, edges (the connections "i-j" the obstacle lowered by more than LOWERED_BY), weights
        (row 0 when the obstacle was taken away, then after each recovery trial; one column per
        edge), mean_weight per row, trial_times_s, success, reflex_activations.
    """
    smap = protocol.session.map
    rows: list[int] = []
    names: list[str] = []
    if smap is not None and before is not None and smap.graph.n_edges == len(before):
        rows = [int(k) for k in np.flatnonzero(before - smap.graph.weights() > LOWERED_BY)]
        e = smap.graph.edges()
        names = [f"{e[k, 0]}-{e[k, 1]}" for k in rows]

    def now() -> list[float]:
        return [round(float(c), 3) for c in smap.graph.weights()[rows]] if rows else []

    weights = [now()]
    out: dict[str, Any] = {"test": number, "edges": names, "weights": weights, "trial_times_s": [], "success": [],
                           "reflex_activations": []}
    for _ in range(protocol.config.recovery_trials):
        res = navigation_trial(protocol, test, trial_name("narrow_path_recovery", number))
        out["trial_times_s"].append(res.time_to_goal if res.success else math.nan)
        out["success"].append(res.success)
        out["reflex_activations"].append(res.reflex_activations)
        weights.append(now())
    out["mean_weight"] = [round(float(np.mean(w)), 3) if w else math.nan for w in weights]
    return out

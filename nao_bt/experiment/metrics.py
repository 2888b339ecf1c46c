"""Navigation metrics with Habitat's definitions: success, SPL, SoftSPL, path length."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np


def path_length(xy: np.ndarray) -> float:
    """Length of a polyline.

    Args:
        xy: points walked, shape (n, 2), [m].

    Returns:
        The summed length of its segments, [m] (0 for fewer than two points).
    """
    pts = np.asarray(xy, dtype=float).reshape(-1, 2)
    if len(pts) < 2:
        return 0.0
    return float(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1)))


def spl(success: bool, shortest: float, walked: float) -> float:
    """Success weighted by path length: S * l / max(l, p).

    Args:
        success: whether the episode succeeded.
        shortest: shortest feasible path length from start to goal, l, [m].
        walked: length of the path the agent walked, p, [m].

    Returns:
        SPL in [0, 1].
    """
    if not success:
        return 0.0
    denom = max(shortest, walked)
    return 1.0 if denom <= 0.0 else float(shortest / denom)


def soft_spl(final_distance: float, start_distance: float, shortest: float, walked: float) -> float:
    """SoftSPL: SPL with success replaced by max(0, 1 - d_T / d_0).

    Args:
        final_distance: distance to the success region at the end, d_T, [m].
        start_distance: distance to the success region at the start, d_0, [m].
        shortest: shortest feasible path length, l, [m].
        walked: path walked, p, [m].

    Returns:
        SoftSPL in [0, 1].
    """
    soft = 1.0 if start_distance <= 0.0 else max(0.0, 1.0 - final_distance / start_distance)
    denom = max(shortest, walked)
    return soft if denom <= 0.0 else float(soft * shortest / denom)


@dataclass(frozen=True)
class TrialResult:
    """One navigation trial, scored from ground truth.

    Attributes:
        task: what was asked ("go_to_person", "find_object:book", "narrow_path", ...).
        success: stopped within the success distance of the goal.
        spl: success weighted by path length, [1].
        soft_spl: SoftSPL, [1].
        time_to_goal: simulated time until the episode ended, [s].
        path_walked: path length walked, [m].
        shortest_path: shortest robot-feasible path length from the start to the success region, [m].
        final_distance: distance to the goal at the end, [m].
        collisions: ticks with the robot in contact with furniture, [1].
        reflex_activations: times the sonar reflex took control, [1].
    """

    task: str
    success: bool
    spl: float
    soft_spl: float
    time_to_goal: float  # [s]
    path_walked: float  # [m]
    shortest_path: float  # [m]
    final_distance: float  # [m]
    collisions: int
    reflex_activations: int

    def to_dict(self) -> dict[str, object]:
        """The trial as a JSON-ready dict."""
        return asdict(self)


def score_trial(
    task: str,
    walked_xy: np.ndarray,
    goal_xy: np.ndarray,
    shortest: float,
    success_distance: float,
    duration: float,
    collisions: int = 0,
    reflex_activations: int = 0,
    success: bool | None = None,
) -> TrialResult:
    """Score one trial from the ground-truth path.

    Success is the end within ``success_distance`` of the goal (unless given); SPL is S l / max(l, p);
    SoftSPL replaces S by max(0, 1 - d_T / d_0) with d the straight-line distance to the success
    region, max(0, |position - goal| - success_distance), so a trial that ends in the region has
    soft success 1 (Habitat's distance to the goal region).

    Args:
        task: trial name.
        walked_xy: robot ground-truth positions, shape (n, 2), [m].
        goal_xy: goal position at the end of the trial, shape (2,), [m].
        shortest: shortest robot-feasible path length from the start to the success region (the free
            points within ``success_distance`` of the goal), l, [m].
        success_distance: success radius, [m].
        duration: trial duration, [s].
        collisions: contact ticks with furniture.
        reflex_activations: reflex activations.
        success: override the distance criterion (e.g. the paper's target-node criterion), or None.

    Returns:
        The scored trial.
    """
    pts = np.asarray(walked_xy, dtype=float).reshape(-1, 2)
    goal = np.asarray(goal_xy, dtype=float).reshape(2)
    walked = path_length(pts)
    d0 = float(np.linalg.norm(pts[0] - goal)) if len(pts) else 0.0
    dT = float(np.linalg.norm(pts[-1] - goal)) if len(pts) else 0.0
    ok = bool(dT <= success_distance) if success is None else bool(success)
    return TrialResult(
        task=task,
        success=ok,
        spl=spl(ok, shortest, walked),
        soft_spl=soft_spl(max(0.0, dT - success_distance), max(0.0, d0 - success_distance), shortest, walked),
        time_to_goal=float(duration),
        path_walked=walked,
        shortest_path=float(shortest),
        final_distance=dT,
        collisions=int(collisions),
        reflex_activations=int(reflex_activations),
    )

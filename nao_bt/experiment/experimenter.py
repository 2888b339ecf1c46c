"""The experimenter's ground-truth actions: placing robot and person, letting the tracker settle, the oracle drive, the leading person."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from nao_bt.experiment.config import ProtocolConfig
from nao_bt.experiment.session import Session
from nao_bt.types import STOP, Command


def random_start(session: Session, goal_xy: np.ndarray, min_start_distance: float) -> None:
    """Place the robot at a random free spot, facing a random direction, and stop it.

    The spot lies at least ``min_start_distance`` from the goal and, if one is found within 200
    draws, has a path to it.

    Args:
        session: the run loop (its world, rng and command).
        goal_xy: goal position, shape (2,), [m].
        min_start_distance: shortest straight-line distance to the goal, [m].
    """
    grid = session.world.occupancy("robot")
    reach = None
    for _ in range(200):
        x, y = grid.random_free_point(session.rng)
        if math.hypot(x - goal_xy[0], y - goal_xy[1]) < min_start_distance:
            continue
        reach = (x, y)
        if math.isfinite(grid.path_length((x, y), tuple(goal_xy))):
            break
    x, y = reach if reach is not None else grid.random_free_point(session.rng)
    yaw = float(session.rng.uniform(-math.pi, math.pi))
    session.world.teleport_robot(float(x), float(y), yaw)
    session.command = STOP


def open_spot(session: Session, min_clearance: float, min_start_distance: float,
              away_from: np.ndarray | None = None) -> np.ndarray | None:
    """A spot drawn uniformly among the free cells with clearance from furniture and walls.

    With ``away_from`` only cells connected to that point on the robot's occupancy grid and at least
    ``min_start_distance`` from it (straight line) are drawn from.

    Args:
        session: the run loop (its world and rng).
        min_clearance: shortest distance to furniture and walls, [m].
        min_start_distance: with ``away_from``, shortest distance to that point, [m].
        away_from: a point, shape (2,), [m], the spot must be far from and connected to, or None.

    Returns:
        The spot, shape (2,), [m]; None when no cell qualifies.
    """
    grid = session.world.occupancy("robot")
    ok = grid.free & (grid.distance_field >= min_clearance)
    if away_from is not None:
        a = np.asarray(away_from, float).reshape(2)
        ok &= grid.reachable_mask(a)
        iy, ix = np.nonzero(ok)
        centres = grid.cell_to_world(np.stack([ix, iy], 1))
        far = np.hypot(centres[:, 0] - a[0], centres[:, 1] - a[1]) >= min_start_distance
        iy, ix = iy[far], ix[far]
    else:
        iy, ix = np.nonzero(ok)
    if len(ix) == 0:
        return None
    k = int(session.rng.integers(len(ix)))
    return np.asarray(grid.cell_to_world(np.array([[ix[k], iy[k]]]))[0], float)


def settle(session: Session, seconds: float = 1.0) -> None:
    """Let the tracker see the robot after it was placed (the robot stands still, nothing is logged).

    Ticks the session with STOP, no tree and no log row (Session.tick).

    Args:
        session: the run loop (its world and tracker).
        seconds: how long to stand, [s] simulated.
    """
    for _ in range(int(round(seconds / session.world.config.rates.control_period))):
        session.tick(command=STOP, record=False)


@dataclass(frozen=True)
class DriveLimits:
    """The largest commands the oracle drive sends (fractions of the full moveToward command).

    Attributes:
        forward: largest forward command, moveToward x, [1] (conventions.MOVE_TOWARD_FULL_SPEED at 1).
        turn: largest turn command either way, moveToward theta, [1]
            (conventions.MOVE_TOWARD_FULL_TURN_RATE at 1).
    """

    forward: float = 1.0  # [1]
    turn: float = 1.0  # [1]


#: The walk engine's full range: the unconstrained oracle (0.1 m/s, 0.6 rad/s).
WALK_ENGINE_LIMITS: DriveLimits = DriveLimits()


def robot_limits(config: Any) -> DriveLimits:
    """The robot's own limits under a MapConfig: NavigateDNF's forward speed and its controllers' fastest turn.

    The forward command is NavigateDNF's ``speed`` port default (the shipped trees keep it); the
    turn is the larger of Eq. 26's c_o (NavigateDNF, also its on-the-spot turn) and Eq. 36's c_o
    (the reflex), so the oracle turns no faster than the robot ever does (0.3 x 0.6 = 0.18 rad/s
    with the tuned values).

    Args:
        config: the MapConfig the robot's map uses (its dnf and obstacle sections).
    """
    from nao_bt.bt.leaves.navigate import NavigateDNF
    from nao_bt.bt.registry import node_spec

    speed = node_spec(NavigateDNF).port("speed")
    assert speed is not None
    return DriveLimits(forward=float(speed.default), turn=max(float(config.dnf.c_o), float(config.obstacle.c_o)))


def drive_oracle(session: Session, goal: np.ndarray, max_time: float, success_m: float,
                 limits: DriveLimits = WALK_ENGINE_LIMITS, phase: str = "oracle") -> float:
    """Drive along the robot-feasible shortest path with ground truth (the paper's 'manual control').

    The drive turns on the spot while the next waypoint lies more than 0.8 rad off the heading,
    else walks at ``limits.forward`` x cos(bearing error) and turns at 2 x the error, each
    clipped to ``limits``.

    Args:
        session: the run loop (ticked without a tree; every tick is recorded with ``phase``).
        goal: goal position, shape (2,), [m].
        max_time: time budget, [s] simulated.
        success_m: stop within this distance of the goal, [m].
        limits: the largest forward and turn commands (WALK_ENGINE_LIMITS: the walk engine's full range;
            robot_limits: the robot's own).
        phase: the phase label of the logged ticks.

    Returns:
        Time to reach the goal, [s] (nan if not reached within max_time).
    """
    world = session.world
    session.phase = phase
    x, y, _ = world.nao.pose()
    path = np.asarray(world.occupancy("robot").shortest_path((x, y), tuple(goal)), float)
    t0 = world.t
    k = 0
    while world.t - t0 < max_time and len(path):
        x, y, yaw = world.nao.pose()
        if math.hypot(goal[0] - x, goal[1] - y) <= success_m:
            session.command = STOP
            return world.t - t0
        while k < len(path) - 1 and math.hypot(path[k][0] - x, path[k][1] - y) < 0.25:
            k += 1
        err = math.remainder(math.atan2(path[k][1] - y, path[k][0] - x) - yaw, 2 * math.pi)
        fwd = limits.forward * max(0.0, math.cos(err)) if abs(err) < 0.8 else 0.0
        session.tick(command=Command(x=fwd, theta=float(np.clip(2.0 * err, -limits.turn, limits.turn))))
    session.command = STOP
    return math.nan


def leading_config(walking: Any, config: ProtocolConfig) -> Any:
    """The person's walking parameters while leading the robot (ProtocolConfig.follow_*).

    Args:
        walking: the person's PersonConfig.
        config: the protocol's configuration (follow_speed_*, follow_pause_*).

    Returns:
        A copy of ``walking`` with the leading speeds and pauses; every other field unchanged.
    """
    c = config
    return dataclasses.replace(walking, speed_min=c.follow_speed_min, speed_max=c.follow_speed_max,
                               pause_probability=c.follow_pause_probability, pause_min=c.follow_pause_min,
                               pause_max=c.follow_pause_max)


def waiting_person(world: Any, config: ProtocolConfig, waits: list[int],
                   on_tick: Callable[[Session], None] | None = None) -> Callable[[Session], None]:
    """A tick callback with which the leading person waits for a robot more than follow_wait_m behind.

    Args:
        world: the simulated home (ground truth, set_person_walking).
        config: the protocol's configuration (follow_wait_m, follow_resume_m).
        waits: a one-element counter of the waits, incremented in place.
        on_tick: a further progress callback to call every tick, or None.

    Returns:
        The callback.
    """
    cfg = config
    state = {"waiting": False}

    def tick(session: Session) -> None:
        gt = world.ground_truth()
        d = math.hypot(gt.robot_x - gt.person_x, gt.robot_y - gt.person_y)
        if not state["waiting"] and d > cfg.follow_wait_m:
            world.set_person_walking(False)
            state["waiting"] = True
            waits[0] += 1
        elif state["waiting"] and d <= cfg.follow_resume_m:
            world.set_person_walking(True)  # on along a new leg from where it waited
            state["waiting"] = False
        if on_tick is not None:
            on_tick(session)

    return tick

"""Hand-made inputs for the behaviour-tree tests: observations, track estimates, small maps, a kinematic robot."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import py_trees

from nao_bt.bt.blackboard import RunLoopIO
from nao_bt.bt.context import TreeContext
from nao_bt.bt.xml_loader import load_tree
from nao_bt.model.sensorimotor_map import SensorimotorMap
from nao_bt.model.view_coverage import ViewExplorationConfig
from nao_bt.perception.tracker import Hypotheses, TrackEstimate
from nao_bt.types import Command, HeadFrame, Observation

CLEAR = (1.0, 1.0)  # normalized sonar readings with nothing in front


def hyps(xy: Sequence[float] | None, confidence: float = 1.0) -> Hypotheses:
    """One hypothesis at xy (px) of weight 1, or none."""
    if xy is None:
        return Hypotheses(np.zeros((0, 2)), np.zeros(0), 0.0)
    return Hypotheses(np.array([xy], dtype=float), np.ones(1), confidence)


def estimate(robot_xy, robot_angle: float, person_xy=None, t: float = 0.0, confidence: float = 1.0) -> TrackEstimate:
    """A TrackEstimate with one robot and (optionally) one person hypothesis."""
    return TrackEstimate(t, hyps(person_xy, confidence), hyps(robot_xy, confidence), float(robot_angle), 1.0)


def observation(t: float, sonar: Sequence[float] = CLEAR, holding: str | None = None, head_stamp: float = math.nan,
                ceiling_stamp: float = math.nan) -> Observation:
    """An Observation whose sonar distances have the given normalized readings (0.3 + 0.5 s metres; no images)."""
    s = np.asarray(sonar, dtype=float)
    return Observation(t, None, ceiling_stamp, HeadFrame(head_stamp), 0.3 + 0.5 * s, holding=holding)


def walk(points: Sequence[Sequence[float]], step: float = 2.0) -> np.ndarray:
    """Positions every ``step`` px along a polyline, shape (n, 2)."""
    out = []
    for a, b in zip(points[:-1], points[1:]):
        a, b = np.asarray(a, float), np.asarray(b, float)
        n = max(int(np.linalg.norm(b - a) / step), 1)
        out.extend(a + (b - a) * k / n for k in range(n))
    return np.array(out)


def corridor_map(
    x0: float = 20.0, x1: float = 300.0, ys: Sequence[float] = (105.0, 120.0, 135.0), reps: int = 6
) -> SensorimotorMap:
    """A map learned from a person walking back and forth along a horizontal corridor."""
    pts = []
    for _ in range(reps):
        for y in ys:
            pts += [(x0, y), (x1, y)]
    m = SensorimotorMap()
    m.learn_trajectory(walk(pts))
    return m


class KinematicRobot:
    """A point robot that follows moveToward commands in image pixels (no physics).

    Attributes:
        x, y: position, [px].
        angle: heading as an image angle (atan2(dx, dy)), [rad].
        speed: forward speed at x = 1, [px/s].
        turn_rate: turn rate at theta = 1, [rad/s] (counter-clockwise = larger image angle).
    """

    def __init__(self, x: float, y: float, angle: float, speed: float = 10.0, turn_rate: float = 0.6) -> None:
        self.x, self.y, self.angle = float(x), float(y), float(angle)
        self.speed, self.turn_rate = speed, turn_rate

    def step(self, cmd: Command, dt: float) -> None:
        """Move for dt seconds."""
        c = cmd.clipped()
        self.angle += c.theta * self.turn_rate * dt
        v = c.x * self.speed * dt
        self.x += v * math.sin(self.angle)
        self.y += v * math.cos(self.angle)

    @property
    def xy(self) -> np.ndarray:
        return np.array([self.x, self.y])


class Harness:
    """Runs a tree the way the run loop does: post inputs, tick, read the command.

    Attributes:
        io: the run loop's blackboard handle.
        tree: the py_trees tree.
        t: simulated time, [s].
        dt: tick period, [s].
    """

    def __init__(self, tree_file: Path, smap: SensorimotorMap | None, dt: float = 0.1, main_tree: str | None = None,
                 context: TreeContext | None = None) -> None:
        py_trees.blackboard.Blackboard.clear()
        self.io = RunLoopIO()
        self.io.reset(smap)
        self.tree = load_tree(tree_file, context, main_tree=main_tree)
        self.t = 0.0
        self.dt = dt

    def tick(self, obs: Observation, est: TrackEstimate) -> Command:
        """One control tick; returns the command."""
        self.io.begin_tick(obs, est)
        self.tree.tick()
        self.t += self.dt
        return self.io.command


def write_tree(tmp_path: Path, body: str, name: str = "t.xml") -> Path:
    """A tree file whose main tree ``Main`` is ``body``."""
    p = tmp_path / name
    head = '<root BTCPP_format="4" main_tree_to_execute="Main">\n<BehaviorTree ID="Main">'
    p.write_text(f"{head}\n{body}\n</BehaviorTree>\n</root>\n")
    return p


def with_view_rule(m: SensorimotorMap, rule: str) -> SensorimotorMap:
    """The map with MapConfig.view_exploration.done_rule set to ``rule`` (Explore's mode)."""
    m.config = dataclasses.replace(m.config, view_exploration=ViewExplorationConfig(done_rule=rule))
    return m

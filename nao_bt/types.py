"""What crosses the boundary between the world and the robot's mind: Observation and Command."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Odometry:
    """Dead-reckoned robot pose in the robot's own odometry frame (drifts).

    Attributes:
        x: forward position since start, [m].
        y: leftward position since start, [m].
        theta: heading since start, counter-clockwise, [rad].
    """

    x: float = 0.0  # [m]
    y: float = 0.0  # [m]
    theta: float = 0.0  # [rad]


@dataclass(frozen=True)
class Observation:
    """Everything the robot senses at one control tick; no simulator ground truth.

    Attributes:
        t: simulation time, [s].
        ceiling_image: newest ceiling-camera image, shape (240, 320, 3), uint8 RGB, or None
            when no new frame was rendered this tick.
        ceiling_stamp: time the ceiling image was taken, [s] (nan if none yet).
        head_image: newest head-camera image, shape (240, 320, 3), uint8 RGB, or None.
        head_stamp: time the head image was taken, [s] (nan if none yet).
        sonar_m: left and right sonar distances, shape (2,), [m] (normalized for Eq. 35 by
            nao_bt.model.obstacle.normalize_sonar).
        odometry: dead-reckoned pose.
        holding: name of the object in the robot's hand, or None.
    """

    t: float
    ceiling_image: np.ndarray | None
    ceiling_stamp: float
    head_image: np.ndarray | None
    head_stamp: float
    sonar_m: np.ndarray
    odometry: Odometry = field(default_factory=Odometry)
    holding: str | None = None


@dataclass(frozen=True)
class Command:
    """What the tree asks of the body for the next tick (NAOqi moveToward semantics).

    Attributes:
        x: forward speed fraction, [-1, 1] (negative walks backwards).
        y: leftward speed fraction, [-1, 1].
        theta: turn-rate fraction, [-1, 1], counter-clockwise positive (seen from above, z up).
        grasp: name of an object to pick up this tick, or None.
        release: True to put down what the hand holds.
    """

    x: float = 0.0  # [1]
    y: float = 0.0  # [1]
    theta: float = 0.0  # [1]
    grasp: str | None = None
    release: bool = False

    def clipped(self) -> "Command":
        """The same command with x, y and theta clipped to [-1, 1]."""
        c = np.clip([self.x, self.y, self.theta], -1.0, 1.0)
        return Command(float(c[0]), float(c[1]), float(c[2]), self.grasp, self.release)


STOP = Command()

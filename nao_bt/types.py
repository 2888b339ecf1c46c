"""What crosses the boundary between the world and the robot's mind: Observation and Command."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np


class HeadFrame:
    """The head camera's frame of one control tick, rendered only when a consumer first reads it.

    The world hands one HeadFrame per tick with every Observation. When the camera's rate allows
    a frame this tick (``due``), the first ``get()`` renders it at the pose of this tick and every
    later call (any leaf, the viewer) gets the same image; ``features(extractor)`` extracts its
    features once. Once the world has stepped on, an unread frame can no longer be taken and
    ``get()`` gives None. Which ticks have a frame depends only on the camera's rate, never on who
    reads, so reading (or not) never changes what the robot sees.

    Attributes:
        stamp: when the image of this tick is (or, read now, would be) taken, [s]; on a tick with no
            frame due, the time of the newest head image taken before (nan if none yet).
        due: whether this tick has a frame.
    """

    def __init__(self, stamp: float = math.nan, render: Callable[[], np.ndarray | None] | None = None,
                 image: np.ndarray | None = None) -> None:
        """Args:
            stamp: see Attributes, [s].
            render: called once, at the first get(), for this tick's image (shape (240, 320, 3) uint8 RGB,
                or None when it can no longer be taken); None: no frame due (unless ``image`` is given).
            image: an image already taken (tests, replays), shape (H, W, 3) uint8.
        """
        self.stamp = float(stamp)
        self._render = render
        self._image = image
        self._features: dict[int, Any] = {}
        self.due = render is not None or image is not None

    def __repr__(self) -> str:
        state = "taken" if self._image is not None else ("due" if self.due else "none")
        return f"HeadFrame(stamp={self.stamp:.2f}, {state})"

    @property
    def taken(self) -> bool:
        """Whether this tick's image has been rendered (or was given)."""
        return self._image is not None

    def get(self) -> np.ndarray | None:
        """This tick's head image (rendered at the first call), read-only, shape (240, 320, 3), uint8 RGB; None if none is due."""
        if self._image is None and self._render is not None:
            render, self._render = self._render, None
            img = render()
            if img is not None:
                img.flags.writeable = False  # shared by every consumer of this tick
            self._image = img
        return self._image

    def features(self, extractor: Any) -> Any:
        """Features of this tick's image by ``extractor`` (``extract(image)``), extracted once; None without an image."""
        key = id(extractor)
        if key not in self._features:
            img = self.get()
            self._features[key] = None if img is None else extractor.extract(img)
        return self._features[key]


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
        head: the head camera's frame of this tick, rendered only when read (HeadFrame.get());
            ``head_stamp`` and ``head_image`` are shorthands.
        sonar_m: left and right sonar distances, shape (2,), [m] (normalized for Eq. 35 by
            nao_bt.model.obstacle.normalize_sonar).
        odometry: dead-reckoned pose.
        holding: name of the object in the robot's hand, or None.
    """

    t: float
    ceiling_image: np.ndarray | None
    ceiling_stamp: float
    head: HeadFrame
    sonar_m: np.ndarray
    odometry: Odometry = field(default_factory=Odometry)
    holding: str | None = None

    @property
    def head_stamp(self) -> float:
        """When the head image of this tick is taken (or the newest one before), [s] (nan if none yet)."""
        return self.head.stamp

    @property
    def head_image(self) -> np.ndarray | None:
        """This tick's head image, rendered on first read (the same as ``head.get()``), or None."""
        return self.head.get()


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

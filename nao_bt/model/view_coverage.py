"""Exploring for views: which neurons a look-around gives a view, which still lack one, and when exploring is done."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nao_bt.errors import ConfigError

#: Explore's stop rules (ViewExplorationConfig.done_rule).
DONE_RULES: tuple[str, ...] = ("seen", "views")


@dataclass(frozen=True)
class ViewExplorationConfig:
    """When exploring for appearance (Eq. 13) is done, and where the robot goes next (beyond the paper: it used a joystick).

    Attributes:
        done_rule: "seen": viewpoints about Explore's spacing_px apart until every neuron lay within
            spacing_px of a place the robot looked around (a neuron may still hold no view);
            "views": standpoints chosen for the neurons with fewer than ``min_views`` stored views,
            done when no such neuron is left that an untried standpoint would give a view.
        min_views: stored views (feature sets) a neuron needs, [sets].
        headings: gaze directions per look-around the standpoint model counts (one every 360 / headings
            deg), [1].
    """

    done_rule: str = "views"
    min_views: int = 1  # [sets]
    headings: int = 18  # [1] (LearnAppearance takes a view every 20 deg of turn)

    def __post_init__(self) -> None:
        n = type(self).__name__
        if self.done_rule not in DONE_RULES:
            raise ConfigError(f"{n}.done_rule: expected one of {', '.join(DONE_RULES)}, got {self.done_rule!r}")
        for name in ("min_views", "headings"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ConfigError(f"{n}.{name}: expected an integer >= 1, got {v!r}")


def gaze_cover(positions: np.ndarray, gaze_px: float, headings: int) -> np.ndarray:
    """Which neurons a look-around at each neuron gives a view: those nearest a gaze point on its circle.

    A look-around at neuron i turns once on the spot; a view taken facing angle a goes to the neuron
    nearest the point gaze_px ahead (LearnAppearance assign="gaze"), so the neurons it reaches are
    the nearest neurons of ``headings`` points on the circle of radius gaze_px round v_i
    (gaze_px = 0: the neuron itself, Eq. 13's anchoring).

    Args:
        positions: neuron positions, shape (m, 2), [px].
        gaze_px: distance of the gaze point ahead of the robot, [px].
        headings: gaze directions per turn, [1].

    Returns:
        cover[i, j]: a look-around at neuron i gives neuron j a view, shape (m, m), bool.
    """
    pos = np.asarray(positions, dtype=float).reshape(-1, 2)
    m = pos.shape[0]
    cover = np.zeros((m, m), dtype=bool)
    if m == 0:
        return cover
    a = 2.0 * math.pi * np.arange(headings) / headings
    ring = gaze_px * np.stack([np.sin(a), np.cos(a)], axis=1)  # image angles (from +y towards +x)
    pts = pos[:, None, :] + ring[None, :, :]  # (m, h, 2)
    d2 = ((pts[:, :, None, :] - pos[None, None, :, :]) ** 2).sum(-1)  # (m, h, m)
    nearest = np.argmin(d2, axis=-1)  # (m, h)
    rows = np.repeat(np.arange(m), headings)
    cover[rows, nearest.reshape(-1)] = True
    return cover


def lacking_views(view_counts: np.ndarray, min_views: int) -> np.ndarray:
    """Which neurons hold fewer than min_views stored views.

    Args:
        view_counts: stored views per neuron, shape (m,), int.
        min_views: views a neuron needs, [sets].

    Returns:
        Shape (m,), bool.
    """
    return np.asarray(view_counts) < min_views


def views_left(lacking: np.ndarray, cover: np.ndarray, standpoints: np.ndarray) -> np.ndarray:
    """The neurons lacking views that a look-around at one of the allowed standpoints would give one.

    Args:
        lacking: neurons lacking views, shape (m,), bool.
        cover: gaze_cover's matrix, shape (m, m), bool.
        standpoints: where the robot may still look around (reachable, not tried yet), shape (m,), bool.

    Returns:
        Shape (m,), bool; exploring is done (done_rule "views") when none is True.
    """
    lack = np.asarray(lacking, dtype=bool)
    stand = np.asarray(standpoints, dtype=bool)
    if not lack.any() or not stand.any():
        return np.zeros_like(lack)
    return lack & np.asarray(cover, dtype=bool)[stand].any(axis=0)

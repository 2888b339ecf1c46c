"""The spatial memory on the floor: neurons (brightness by reward), edges (colour by weight c), targets, hypotheses."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import meshcat.geometry as mg
import numpy as np

from nao_bt.viz.canvas import Canvas
from nao_bt.viz.frame import VizFrame

#: Base colour of a neuron without reward (a muted blue), RGB in [0, 1].
NODE_RGB = np.array([0.25, 0.35, 0.75], np.float32)
#: Colour of a neuron at the highest reward (bright white-blue), RGB in [0, 1].
NODE_REWARD_RGB = np.array([0.85, 0.95, 1.0], np.float32)
#: Target neurons, RGB in [0, 1] (gold).
TARGET_RGB = (1.0, 0.8, 0.0)
#: Robot and person position hypotheses, RGB in [0, 1].
ROBOT_HYP_RGB = np.array([0.55, 0.2, 0.95], np.float32)
PERSON_HYP_RGB = np.array([1.0, 0.7, 0.15], np.float32)


def weight_colours(c: np.ndarray) -> np.ndarray:
    """Edge colours: red at weight 0, yellow at 0.5, green at 1.

    Args:
        c: connection weights, shape (E,), in [0, 1] (clipped).

    Returns:
        RGB per edge, shape (E, 3), float32 (meshcat rejects int64 colour arrays).
    """
    c = np.clip(np.asarray(c, dtype=np.float32), 0.0, 1.0)
    out = np.zeros((len(c), 3), np.float32)
    out[:, 0] = np.minimum(1.0, 2.0 * (1.0 - c))
    out[:, 1] = np.minimum(1.0, 2.0 * c)
    return out


def reward_colours(reward: np.ndarray | None, m: int) -> np.ndarray:
    """Neuron colours: muted blue without reward, brighter with higher reward (scaled to the largest).

    Args:
        reward: reward per neuron, shape (m,), or None.
        m: number of neurons.

    Returns:
        RGB per neuron, shape (m, 3), float32.
    """
    if reward is None or m == 0:
        return np.tile(NODE_RGB, (m, 1))
    r = np.clip(np.asarray(reward, dtype=np.float32), 0.0, None)
    top = float(r.max())
    k = (r / top if top > 0 else np.zeros_like(r))[:, None]
    return (NODE_RGB[None, :] * (1.0 - k) + NODE_REWARD_RGB[None, :] * k).astype(np.float32)


def points_object(xyz: np.ndarray, rgb: np.ndarray, size: float) -> mg.Points:
    """A meshcat point cloud.

    Args:
        xyz: positions, shape (n, 3), [m].
        rgb: colours, shape (n, 3), in [0, 1].
        size: point size, [m].
    """
    geom = mg.PointsGeometry(np.ascontiguousarray(np.asarray(xyz, np.float32).T),
                             np.ascontiguousarray(np.asarray(rgb, np.float32).T))
    return mg.Points(geom, mg.PointsMaterial(size=float(size)))


def segments_object(xyz: np.ndarray, rgb: np.ndarray) -> mg.LineSegments:
    """meshcat line segments between consecutive vertex pairs.

    Args:
        xyz: vertices, shape (2 E, 3), [m]; segment i joins rows 2 i and 2 i + 1.
        rgb: colour per vertex, shape (2 E, 3), in [0, 1].
    """
    geom = mg.PointsGeometry(np.ascontiguousarray(np.asarray(xyz, np.float32).T),
                             np.ascontiguousarray(np.asarray(rgb, np.float32).T))
    return mg.LineSegments(geom, mg.LineBasicMaterial(vertexColors=True))


def edge_geometry(nodes_xy: np.ndarray, edges: np.ndarray, weights: np.ndarray | None,
                  z: float) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and vertex colours of the map's edges.

    Args:
        nodes_xy: neuron positions, shape (m, 2), [m].
        edges: index pairs, shape (E, 2).
        weights: connection weights c, shape (E,), or None for all 1.
        z: height of the lines above the floor, [m].

    Returns:
        (vertices (2 E, 3) float32 [m], colours (2 E, 3) float32).
    """
    e = len(edges)
    xyz = np.empty((2 * e, 3), np.float32)
    xyz[:, :2] = nodes_xy[edges.reshape(-1)]
    xyz[:, 2] = z
    c = np.ones(e, np.float32) if weights is None else weights
    rgb = np.repeat(weight_colours(c), 2, axis=0)
    return xyz, rgb


class Budget(Protocol):
    """Limits how many bytes of map may be sent by a given time (see nao_bt.viz.record.TokenBucket)."""

    def take(self, nbytes: int, clock: float) -> bool:
        """Spend ``nbytes`` at time ``clock`` [s] if the budget allows; return whether it did."""
        ...


@dataclass(frozen=True)
class MapStyle:
    """How the map is drawn and how often it may be re-sent.

    Attributes:
        z: height of neurons and edges above the floor, [m].
        node_size: point size of a neuron, [m].
        target_size: point size of a target neuron, [m].
        min_period_s: shortest time between two sends of a changed map (neurons or edges), [s].
        hyp_size: point size of a position hypothesis, [m].
        max_hyps: at most this many hypotheses (the heaviest) are drawn per agent.
        hyp_period_s: shortest time between two sends of the hypotheses, [s] (0 = every frame).
    """

    z: float = 0.012  # [m]
    node_size: float = 0.07  # [m]
    target_size: float = 0.16  # [m]
    min_period_s: float = 0.5  # [s] (2 Hz)
    hyp_size: float = 0.04  # [m]
    max_hyps: int = 200
    hyp_period_s: float = 0.0  # [s]


class MapLayer:
    """Draws the map under ``map/``: ``map/nodes``, ``map/edges``, ``map/targets``.

    Edges are re-sent only when ``map_version`` changes, neurons when the map, the reward or the
    targets change, and neither more often than ``style.min_period_s``; a change held back by the
    throttle is sent by a later frame (or by ``force``).

    Attributes:
        style: drawing settings.
        sends: how many times edges were sent (for tests and benchmarks).
    """

    def __init__(self, style: MapStyle | None = None, budget: Budget | None = None) -> None:
        self.style = style or MapStyle()
        self.budget = budget
        self.sends = 0
        self._edges_key: object = None
        self._nodes_key: object = None
        self._last_send = -np.inf

    def draw(self, canvas: Canvas, frame: VizFrame, clock: float, force: bool = False) -> None:
        """Send what changed of the map in ``frame``.

        Args:
            canvas: where to draw.
            frame: the tick's data (None map fields leave the map as it is).
            clock: the throttle's clock, [s].
            force: ignore the throttle (final frame).
        """
        nodes = frame.map_nodes_xy
        if nodes is None:
            return
        edges = frame.map_edges if frame.map_edges is not None else np.zeros((0, 2), np.int64)
        edges_key = (frame.map_version, len(nodes), len(edges))
        rew = frame.reward
        tgt = frame.targets
        nodes_key = (edges_key, None if rew is None else hash(rew.tobytes()), None if tgt is None else tuple(tgt))
        if edges_key == self._edges_key and nodes_key == self._nodes_key:
            return
        if not force and clock - self._last_send < self.style.min_period_s:
            return
        if self.budget is not None and not force:
            size = 24 * len(nodes) * (nodes_key != self._nodes_key) + 48 * len(edges) * (edges_key != self._edges_key)
            if not self.budget.take(size, clock):
                return
        self._last_send = clock
        z = self.style.z
        if nodes_key != self._nodes_key:
            xyz = np.column_stack([nodes, np.full(len(nodes), z)])
            canvas.put("map/nodes", points_object(xyz, reward_colours(rew, len(nodes)), self.style.node_size))
            if tgt is not None and len(tgt):
                canvas.put("map/targets", points_object(xyz[tgt] + [0, 0, 0.005], np.tile(TARGET_RGB, (len(tgt), 1)),
                                                        self.style.target_size))
                canvas.show("map/targets", True)
            else:
                canvas.show("map/targets", False)
            self._nodes_key = nodes_key
        if edges_key != self._edges_key:
            vxyz, vrgb = edge_geometry(nodes, edges, frame.map_weights, z + 0.002)
            canvas.put("map/edges", segments_object(vxyz, vrgb))
            self._edges_key = edges_key
            self.sends += 1
        canvas.show("map", len(nodes) > 0)


def heaviest(hyps: np.ndarray, weights: np.ndarray | None, k: int) -> tuple[np.ndarray, np.ndarray]:
    """The k hypotheses of largest weight and their weights scaled to a maximum of 1.

    Args:
        hyps: positions, shape (n, 2), [m].
        weights: weights, shape (n,), or None (equal).
        k: how many to keep.

    Returns:
        (positions (min(n, k), 2), relative weights (min(n, k),) in [0, 1]).
    """
    w = np.ones(len(hyps)) if weights is None else np.clip(weights, 0.0, None)
    if len(hyps) > k:
        idx = np.argpartition(-w, k - 1)[:k]
        hyps, w = hyps[idx], w[idx]
    top = float(w.max()) if len(w) else 0.0
    return hyps, (w / top if top > 0 else np.ones_like(w))


class HypothesesLayer:
    """Draws the tracker's robot and person hypotheses as point clouds (``estimate/robot``, ``estimate/person``).

    Brighter points carry more weight; at most ``style.max_hyps`` per agent, sent at most every
    ``style.hyp_period_s``.
    """

    def __init__(self, style: MapStyle | None = None) -> None:
        self.style = style or MapStyle()
        self._last = {"robot": -np.inf, "person": -np.inf}

    def draw(self, canvas: Canvas, frame: VizFrame, clock: float) -> None:
        """Send the hypotheses of ``frame`` (hidden where the frame has none)."""
        for who, hyps, weights, rgb, z in (("robot", frame.robot_hyps, frame.robot_hyp_weights, ROBOT_HYP_RGB, 0.03),
                                           ("person", frame.person_hyps, frame.person_hyp_weights, PERSON_HYP_RGB,
                                            0.035)):
            path = f"estimate/{who}"
            if hyps is None or len(hyps) == 0:
                canvas.show(path, False)
                continue
            if clock - self._last[who] < self.style.hyp_period_s:
                continue
            self._last[who] = clock
            xy, rel = heaviest(hyps, weights, self.style.max_hyps)
            xyz = np.column_stack([xy, np.full(len(xy), z)])
            colours = (0.25 + 0.75 * rel[:, None]) * rgb[None, :]
            canvas.put(path, points_object(xyz, colours, self.style.hyp_size))
            canvas.show(path, True)

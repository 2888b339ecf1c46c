"""VizFrame: everything the viewer draws at one control tick, as plain arrays in floor metres."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np


#: Number of DNF neurons; neuron k codes the image angle 10 k degrees (docs/interfaces.md).
DNF_SIZE: int = 36


def place_on_floor(positions_px: np.ndarray, to_floor: Callable[[np.ndarray], np.ndarray],
                   edges: np.ndarray | None = None, point_values: Sequence[np.ndarray | None] = (),
                   edge_values: Sequence[np.ndarray | None] = ()) -> tuple[np.ndarray, np.ndarray | None,
                                                                         list[np.ndarray | None],
                                                                         list[np.ndarray | None]]:
    """Place pixel positions (neurons or hypotheses) on the floor, dropping those the mapping cannot place.

    The ceiling camera's ``pixel_to_floor`` returns NaN for fish-eye pixels 90 deg or more off axis;
    such points are dropped together with the edges that touch them, and edge indices renumbered.

    Args:
        positions_px: positions in ceiling-image pixels, shape (n, 2), [px].
        to_floor: pixel -> floor mapping, (n, 2) px -> (n, 2) m (e.g. CeilingCamera.pixel_to_floor).
        edges: index pairs into the positions, shape (E, 2), or None.
        point_values: arrays of length n (reward, hypothesis weights...), filtered with the points.
        edge_values: arrays of length E (connection weights c), filtered with the edges.

    Returns:
        (floor positions (k, 2) [m], renumbered edges or None, filtered point values, filtered edge values);
        a None value stays None.
    """
    px = np.asarray(positions_px, float).reshape(-1, 2)
    xy = np.asarray(to_floor(px), float).reshape(-1, 2) if len(px) else np.zeros((0, 2))
    ok = np.all(np.isfinite(xy), axis=1)
    e = None if edges is None else np.asarray(edges, np.int64).reshape(-1, 2)
    keep_e = np.zeros(0, bool) if e is None or not len(e) else ok[e].all(axis=1)

    def filtered(values: Sequence[np.ndarray | None], mask: np.ndarray, what: str) -> list[np.ndarray | None]:
        out: list[np.ndarray | None] = []
        for v in values:
            if v is None:
                out.append(None)
                continue
            arr = np.asarray(v)
            if len(arr) != len(mask):
                raise ValueError(f"place_on_floor: a {what} array has {len(arr)} entries, expected {len(mask)}")
            out.append(arr[mask])
        return out

    pv = filtered(point_values, ok, "point value")
    ev = filtered(edge_values, keep_e, "edge value")
    if e is not None:
        e = (np.cumsum(ok) - 1)[e[keep_e]] if len(e) else e
    return xy[ok], e, pv, ev


def _array(name: str, value: object, ndim: int, cols: int | None = None, dtype: type = float) -> np.ndarray | None:
    """A checked copy of an optional array field; raises ValueError naming the field."""
    if value is None:
        return None
    arr = np.array(value, dtype=dtype, copy=True)
    if ndim == 2 and arr.size == 0:
        arr = arr.reshape(0, cols or 0)
    if arr.ndim != ndim or (cols is not None and arr.shape[1] != cols):
        want = f"({'n, ' + str(cols) if ndim == 2 else 'n'})"
        raise ValueError(f"VizFrame.{name}: expected shape {want}, got {arr.shape}")
    if dtype is float and not np.all(np.isfinite(arr)):
        raise ValueError(f"VizFrame.{name}: contains NaN or infinite values")
    return arr


def _pose(name: str, value: object, min_len: int) -> tuple[float, ...] | None:
    """A checked tuple of floats (x, y[, yaw]); raises ValueError naming the field."""
    if value is None:
        return None
    arr = np.asarray(value, dtype=float).ravel()
    if arr.size < min_len or arr.size > 3 or not np.all(np.isfinite(arr)):
        raise ValueError(f"VizFrame.{name}: expected {min_len}..3 finite numbers (x, y[, yaw]), got {value!r}")
    return tuple(float(v) for v in arr)


@dataclass(frozen=True, eq=False)
class VizFrame:
    """One tick's drawing data; every position is on the floor in world metres (convert pixels first).

    Every field but ``t`` is optional: a None field leaves that part of the scene hidden or unchanged.

    Attributes:
        t: simulation time, [s].
        robot_pose: ground-truth (x [m], y [m], yaw [rad]) of the robot's torso in the world frame.
        robot_z: height of the torso origin above the floor, [m]; None = stand the model on the floor.
        robot_joints: joint name -> position, [rad] (Aldebaran names as in urdf/nao.urdf).
        robot_hyps: the tracker's robot position hypotheses, shape (n, 2), [m].
        robot_hyp_weights: their weights, shape (n,), [1] (None = equal).
        robot_heading_estimate: the tracker's orientation O^p as a world yaw, [rad], or None.
        person_pose: ground-truth (x, y[, yaw]) of the person, [m], [rad].
        distractor_pose: ground-truth (x, y[, yaw]) of the second person (world option), [m], [rad].
        person_hyps: the tracker's person hypotheses, shape (n, 2), [m].
        person_hyp_weights: their weights, shape (n,), [1].
        map_nodes_xy: neuron positions placed on the floor, shape (m, 2), [m].
        map_edges: connections as neuron index pairs, shape (E, 2), int.
        map_weights: connection weights c, shape (E,), in [0, 1] (None = all 1).
        reward: reward r per neuron, shape (m,), [1], or None outside navigation.
        targets: indices of the current target neurons, shape (k,), int.
        dnf_u: activations u_k of the 36 DNF neurons, shape (36,), [1]; neuron k codes image angle 10 k deg.
        desired_heading: O^d as a world yaw, [rad] (convert with conventions.image_angle_to_yaw), or None.
        sonar_m: left and right sonar distances, shape (2,), [m].
        active_leaf: name of the behaviour-tree leaf that ran this tick.
        map_version: changes whenever the map's neurons, edges or weights changed (the map is re-sent only then).
        object_positions: object name -> (x, y, z) of its centre, [m], for objects that move (carried).
    """

    t: float
    robot_pose: tuple[float, ...] | None = None
    robot_z: float | None = None
    robot_joints: Mapping[str, float] = field(default_factory=dict)
    robot_hyps: np.ndarray | None = None
    robot_hyp_weights: np.ndarray | None = None
    robot_heading_estimate: float | None = None
    person_pose: tuple[float, ...] | None = None
    distractor_pose: tuple[float, ...] | None = None
    person_hyps: np.ndarray | None = None
    person_hyp_weights: np.ndarray | None = None
    map_nodes_xy: np.ndarray | None = None
    map_edges: np.ndarray | None = None
    map_weights: np.ndarray | None = None
    reward: np.ndarray | None = None
    targets: np.ndarray | None = None
    dnf_u: np.ndarray | None = None
    desired_heading: float | None = None
    sonar_m: np.ndarray | None = None
    active_leaf: str | None = None
    map_version: int = 0
    object_positions: Mapping[str, tuple[float, float, float]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        put = object.__setattr__
        if not np.isfinite(self.t):
            raise ValueError(f"VizFrame.t: expected a finite time, got {self.t!r}")
        put(self, "t", float(self.t))
        put(self, "robot_pose", _pose("robot_pose", self.robot_pose, 3))
        put(self, "person_pose", _pose("person_pose", self.person_pose, 2))
        put(self, "distractor_pose", _pose("distractor_pose", self.distractor_pose, 2))
        put(self, "robot_joints", {str(k): float(v) for k, v in dict(self.robot_joints).items()})
        put(self, "object_positions",
            {str(k): tuple(float(c) for c in v) for k, v in dict(self.object_positions).items()})
        for name in ("robot_hyps", "person_hyps", "map_nodes_xy"):
            put(self, name, _array(name, getattr(self, name), 2, 2))
        for name in ("robot_hyp_weights", "person_hyp_weights", "map_weights", "reward", "sonar_m"):
            put(self, name, _array(name, getattr(self, name), 1))
        put(self, "map_edges", _array("map_edges", self.map_edges, 2, 2, np.int64))
        put(self, "targets", _array("targets", self.targets, 1, None, np.int64))
        put(self, "dnf_u", _array("dnf_u", self.dnf_u, 1))
        self._check_consistency()

    def _check_consistency(self) -> None:
        """Raise ValueError when array lengths disagree with each other."""
        m = 0 if self.map_nodes_xy is None else len(self.map_nodes_xy)
        if self.map_edges is not None and len(self.map_edges):
            if self.map_nodes_xy is None or self.map_edges.min() < 0 or self.map_edges.max() >= m:
                raise ValueError(f"VizFrame.map_edges: indices must lie in [0, {m}) (map_nodes_xy has {m} rows)")
        if self.map_weights is not None and (self.map_edges is None or len(self.map_weights) != len(self.map_edges)):
            raise ValueError("VizFrame.map_weights: expected one weight per row of map_edges")
        if self.reward is not None and len(self.reward) != m:
            raise ValueError(f"VizFrame.reward: expected {m} values (one per neuron), got {len(self.reward)}")
        if self.targets is not None and len(self.targets) and (self.targets.min() < 0 or self.targets.max() >= m):
            raise ValueError(f"VizFrame.targets: indices must lie in [0, {m})")
        for hyps, weights in (("robot_hyps", "robot_hyp_weights"), ("person_hyps", "person_hyp_weights")):
            h, w = getattr(self, hyps), getattr(self, weights)
            if w is not None and (h is None or len(w) != len(h)):
                raise ValueError(f"VizFrame.{weights}: expected one weight per row of {hyps}")
        if self.dnf_u is not None and len(self.dnf_u) != DNF_SIZE:
            raise ValueError(f"VizFrame.dnf_u: expected {DNF_SIZE} activations, got {len(self.dnf_u)}")
        if self.sonar_m is not None and len(self.sonar_m) != 2:
            raise ValueError(f"VizFrame.sonar_m: expected 2 distances (left, right), got {len(self.sonar_m)}")
        for name in ("desired_heading", "robot_heading_estimate"):
            value = getattr(self, name)
            if value is not None and not np.isfinite(value):
                raise ValueError(f"VizFrame.{name}: expected a finite yaw or None")

    def __repr__(self) -> str:
        m = 0 if self.map_nodes_xy is None else len(self.map_nodes_xy)
        e = 0 if self.map_edges is None else len(self.map_edges)
        return (f"VizFrame(t={self.t:.2f}, robot_pose={self.robot_pose}, map={m} nodes/{e} edges "
                f"v{self.map_version}, leaf={self.active_leaf!r})")

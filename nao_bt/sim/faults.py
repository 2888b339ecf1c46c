"""Faults injected into a run: the World applies a schedule of sensor dropouts, occlusion, kidnapping, obstacles and odometry bias."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from nao_bt.sim._pybullet import pybullet as p

from nao_bt.sim.config import FaultConfig
from nao_bt.types import Observation, Odometry

#: A kidnap without a target puts the robot at a random free spot at least this far from where it was, [m].
KIDNAP_MIN_DISTANCE_M: float = 1.0
#: Colour of an obstacle box and of the occluder painted over the person, RGB in [0, 1] (a neutral grey:
#: nothing a tracker looks for).
FAULT_GREY: tuple[float, float, float] = (0.5, 0.5, 0.52)
#: The occluder covers the person from the floor up to this height, [m] (above the mannequin's head).
OCCLUDER_TOP_M: float = 1.9
#: Draws tried for a random kidnap target before taking the farthest one found.
KIDNAP_DRAWS: int = 100


class FaultSchedule:
    """The faults of a run and their effects, applied by World.tick to its Observation and ground truth.

    Each fault begins at ``at`` and ends at ``at + duration`` (simulation time). While it lasts:
    camera_dropout: the ceiling camera delivers no frame (None, the stamp of the last real frame);
    person_occluded: a grey square of ``size`` metres is painted over the person in the ceiling
    image (a box held over them); sonar_dropout: both sonars read their maximum range (no echo);
    sonar_stuck: both readings stay frozen at their values when it began; obstacle: a grey box of
    ``size`` x ``size`` x ``height`` stands at (x, y) (sonars, cameras and physics see it), removed
    at the end; odometry_bias: the odometry drifts by ``x_rate`` m/s forward and ``theta_rate`` rad/s.
    kidnap is instantaneous: at ``at`` the robot is put at (x, y, yaw) or a random free spot by hand.
    The robot never learns of a fault except through its sensors; every start and end is an
    event {"t", "leaf": "world", "event": "fault_start" | "fault_end", "kind", "fault"} for events.json.

    Attributes:
        faults: the faults, in the order given.
        events: events not yet drained.
    """

    def __init__(self, faults: Sequence[FaultConfig], rng: np.random.Generator) -> None:
        """Args:
            faults: the world's faults (WorldConfig.faults).
            rng: the faults' own random stream (random kidnap targets).
        """
        self.faults = tuple(faults)
        self.events: list[dict[str, Any]] = []
        self._rng = rng
        self._state = ["pending"] * len(self.faults)
        self._stuck: dict[int, np.ndarray] = {}
        self._bodies: dict[int, int] = {}
        self._stamp = math.nan  # time of the last ceiling frame delivered

    def __repr__(self) -> str:
        return f"FaultSchedule({', '.join(f'{f.kind}@{f.at:g}s' for f in self.faults) or 'none'})"

    def __bool__(self) -> bool:
        return bool(self.faults)

    def drain_events(self) -> list[dict[str, Any]]:
        """Events since the last call (and forget them)."""
        out, self.events = self.events, []
        return out

    def active(self, kind: str) -> list[FaultConfig]:
        """The faults of this kind in effect now."""
        return [f for f, s in zip(self.faults, self._state) if s == "active" and f.kind == kind]

    def apply(self, world: Any, obs: Observation) -> Observation:
        """Start and end faults due at world.t, act on the world, and return the observation as the faults leave it.

        Args:
            world: the World after its tick (world.t is the observation's time).
            obs: what the sensors gave this tick.

        Returns:
            The observation with the active faults' effects (the same object without any).
        """
        if not self.faults:
            return obs
        t = world.t
        for i, f in enumerate(self.faults):
            if self._state[i] == "pending" and t + 1e-9 >= f.at:
                self._begin(world, i, f, obs)
            if self._state[i] == "active" and t + 1e-9 >= f.end and f.kind != "kidnap":
                self._finish(world, i, f)
        return self._effects(world, obs)

    # ------------------------------------------------------------------ starting and ending
    def _event(self, t: float, name: str, i: int, f: FaultConfig, **data: Any) -> None:
        ev = {"t": round(float(t), 4), "leaf": "world", "event": name, "kind": f.kind, "fault": i, **data}
        self.events.append(ev)

    def _begin(self, world: Any, i: int, f: FaultConfig, obs: Observation) -> None:
        self._state[i] = "active"
        data: dict[str, Any] = {"duration": f.duration}
        if f.kind == "sonar_stuck":
            self._stuck[i] = np.array(obs.sonar_m, float)
            data["frozen_m"] = [round(float(v), 3) for v in self._stuck[i]]
        elif f.kind == "kidnap":
            x0, y0, _ = world.nao.pose()
            x, y, yaw = self._kidnap_target(world, f, (x0, y0))
            world.teleport_robot(x, y, yaw)
            data.update({"from": [round(float(x0), 3), round(float(y0), 3)],
                         "to": [round(x, 3), round(y, 3), round(yaw, 3)]})
            self._state[i] = "over"
        elif f.kind == "obstacle":
            self._bodies[i] = _add_box(world, f)
            data.update({"x": f.x, "y": f.y, "size": f.size})
        self._event(world.t, "fault_start", i, f, **data)

    def _finish(self, world: Any, i: int, f: FaultConfig) -> None:
        self._state[i] = "over"
        if f.kind == "obstacle" and i in self._bodies:
            _remove_box(world, self._bodies.pop(i))
        self._stuck.pop(i, None)
        self._event(world.t, "fault_end", i, f)

    def _kidnap_target(self, world: Any, f: FaultConfig, here: tuple[float, float]) -> tuple[float, float, float]:
        """Where the hand puts the robot: the fault's target, or a random free spot away from ``here``."""
        yaw = float(self._rng.uniform(-math.pi, math.pi)) if f.yaw is None else float(f.yaw)
        if f.x is not None and f.y is not None:
            return float(f.x), float(f.y), yaw
        grid = world.occupancy("robot")
        best, best_d = None, -1.0
        for _ in range(KIDNAP_DRAWS):
            xy = grid.random_free_point(self._rng)
            d = math.dist(xy, here)
            if d > best_d:
                best, best_d = xy, d
            if d >= KIDNAP_MIN_DISTANCE_M:
                break
        assert best is not None
        return float(best[0]), float(best[1]), yaw

    # ------------------------------------------------------------------ effects on the observation
    def _effects(self, world: Any, obs: Observation) -> Observation:
        changes: dict[str, Any] = {}
        if obs.ceiling_image is not None and self.active("camera_dropout"):
            changes.update(ceiling_image=None, ceiling_stamp=self._stamp)
        elif obs.ceiling_image is not None:
            self._stamp = obs.ceiling_stamp
            occluded = self.active("person_occluded")
            if occluded and world.person is not None:
                changes["ceiling_image"] = _paint_occluder(world, obs.ceiling_image, max(f.size for f in occluded))
        sonar = np.array(obs.sonar_m, float)
        if self.active("sonar_dropout"):
            sonar[:] = world.sonars.config.range_max
        for i, f in enumerate(self.faults):
            if self._state[i] == "active" and f.kind == "sonar_stuck":
                sonar = self._stuck[i].copy()
        if not np.array_equal(sonar, obs.sonar_m):
            changes["sonar_m"] = sonar
        bias = [f for f, s in zip(self.faults, self._state)
                if f.kind == "odometry_bias" and (s == "active" or (s == "over" and f.end <= world.t))]
        if bias:
            changes["odometry"] = _biased(obs.odometry, bias, world.t)
        return dataclasses.replace(obs, **changes) if changes else obs


def _biased(odo: Odometry, faults: Sequence[FaultConfig], t: float) -> Odometry:
    """Odometry plus each bias's drift accumulated since it began (kept after it ends)."""
    x, y, th = odo.x, odo.y, odo.theta
    for f in faults:
        elapsed = max(0.0, min(t, f.end) - f.at)
        x += f.x_rate * elapsed
        th += f.theta_rate * elapsed
    return Odometry(x=float(x), y=float(y), theta=float(math.remainder(th, 2 * math.pi)))


def _paint_occluder(world: Any, image: np.ndarray, size: float) -> np.ndarray:
    """The ceiling image with a grey square over the person, from the floor to OCCLUDER_TOP_M, shape like image."""
    px, py, _ = world.person.pose()
    h = size / 2
    corners = np.array([[px - h, py - h], [px + h, py - h], [px + h, py + h], [px - h, py + h]])
    uv = np.concatenate([world.ceiling.floor_to_pixel(corners, z) for z in (0.0, OCCLUDER_TOP_M)])
    out = image.copy()
    hgt, wid = out.shape[:2]
    u0, v0 = np.clip(np.floor(uv.min(axis=0)).astype(int), 0, [wid, hgt])
    u1, v1 = np.clip(np.ceil(uv.max(axis=0)).astype(int) + 1, 0, [wid, hgt])
    out[v0:v1, u0:u1] = np.round(np.array(FAULT_GREY) * 255).astype(np.uint8)
    return out


def _add_box(world: Any, f: FaultConfig) -> int:
    """A fixed grey box for an obstacle fault, drawn by the ceiling camera's moving-body layer; its body id."""
    c = world.client
    half = [f.size / 2, f.size / 2, f.height / 2]
    col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=c)
    vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=[*FAULT_GREY, 1.0], physicsClientId=c)
    body = p.createMultiBody(0.0, col, vis, [float(f.x), float(f.y), f.height / 2], physicsClientId=c)
    layers = getattr(world, "_ceiling_layers", None)
    if layers is not None:  # the cached background lacks it: draw it with the moving bodies
        layers._moving.add(body)
    return body


def _remove_box(world: Any, body: int) -> None:
    """Take an obstacle box away again."""
    layers = getattr(world, "_ceiling_layers", None)
    if layers is not None:
        layers._moving.discard(body)
    p.removeBody(body, physicsClientId=world.client)

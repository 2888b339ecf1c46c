"""The Painter: puts the static scene on a canvas once, then draws each VizFrame's changes through the layers."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from nao_bt.viz.canvas import Canvas
from nao_bt.viz.dnf_layer import DnfLayer, DnfStyle
from nao_bt.viz.frame import VizFrame
from nao_bt.viz.map_layer import HypothesesLayer, MapLayer, MapStyle
from nao_bt.viz.overlays import LabelLayer, SonarLayer, SonarStyle, TrajectoryLayer
from nao_bt.viz.scene import (Part, RobotModel, box_part, furniture_parts, object_parts, person_parts, room_parts,
                              transform)


@dataclass(frozen=True)
class PainterStyle:
    """Everything about how the scene is drawn and throttled.

    Attributes:
        map: neurons, edges, targets and hypotheses (and the map's send throttle).
        dnf: the DNF ring and the O^d arrow.
        sonar: the sonar cones.
        traj_chunk_s: time between two trajectory chunks, [s].
        default_room: (width, depth) of the floor drawn when there is no world, [m].
        camera_from: where the browser's camera starts, world (x, y, z), [m]; None = above the south wall.
    """

    map: MapStyle = field(default_factory=MapStyle)
    dnf: DnfStyle = field(default_factory=DnfStyle)
    sonar: SonarStyle = field(default_factory=SonarStyle)
    traj_chunk_s: float = 1.0  # [s]
    default_room: tuple[float, float] = (5.0, 6.0)  # [m]
    camera_from: tuple[float, float, float] | None = None  # [m]


def camera_position(world_xyz: tuple[float, float, float]) -> list[float]:
    """meshcat's camera sits in a frame turned +90 deg about X (three.js y up): world (x, y, z) -> (x, z, -y)."""
    x, y, z = world_xyz
    return [float(x), float(z), float(-y)]


class Painter:
    """Draws a world, the Nao, the person and the robot's mind onto a Canvas.

    ``setup()`` sends the static scene (camera, room, furniture, objects, robot and person parts,
    DNF bars, sonar fans); ``draw(frame, clock)`` moves and re-colours what changed.

    Attributes:
        canvas: where everything goes.
        world: the nao_bt.sim.config.WorldConfig drawn, or None (a plain floor).
        robot: the robot model, or None (a placeholder box).
        style: drawing settings.
        map_layer, hyps_layer, dnf_layer, sonar_layer, label_layer, trajectories: the layers.
        frames: frames drawn.
    """

    def __init__(self, canvas: Canvas, world: Any = None, robot: RobotModel | None = None,
                 style: PainterStyle | None = None, map_budget: Any = None) -> None:
        self.canvas = canvas
        self.world = world
        self.robot = robot
        self.style = style or PainterStyle()
        self.map_layer = MapLayer(self.style.map, budget=map_budget)
        self.hyps_layer = HypothesesLayer(self.style.map)
        self.dnf_layer = DnfLayer(self.style.dnf)
        base = robot.base_link if robot is not None else "torso"
        links = robot.link_names if robot is not None else (base,)
        self.sonar_layer = SonarLayer(links, base, self.style.sonar)
        self.label_layer = LabelLayer()
        self.trajectories = TrajectoryLayer(chunk_s=self.style.traj_chunk_s)
        self.frames = 0
        self._last_joints: dict[str, float] | None = None
        self._link_paths = tuple(f"robot/links/{link}" for link in (robot.link_names if robot is not None else ()))
        self._moved_objects: set[str] = set()

    # -- static scene ----------------------------------------------------------------------------

    def _place(self, prefix: str, parts: list[Part]) -> None:
        for p in parts:
            path = f"{prefix}/{p.name}" if prefix else p.name
            self.canvas.put(path, p.obj)
            if not np.allclose(p.matrix, np.eye(4)):
                self.canvas.move(path, p.matrix)

    def setup(self) -> None:
        """Send the static scene: camera, lights' helpers off, room, furniture, objects, robot, person, DNF, sonars."""
        c = self.canvas
        if self.world is not None:
            width, depth = self.world.room.width, self.world.room.depth
        else:
            width, depth = self.style.default_room
        cam = self.style.camera_from or (0.0, -0.6 * depth, 0.75 * max(width, depth))
        c.move("/Cameras/default", np.eye(4))
        c.prop("/Cameras/default/rotated/<object>", "position", camera_position(cam))
        c.prop("/Grid", "visible", False)
        c.prop("/Axes", "visible", False)
        if self.world is not None:
            self._place("world/room", room_parts(self.world.room))
            for f in self.world.furniture:
                self._place(f"world/furniture/{f.name}", furniture_parts(f))
                c.move(f"world/furniture/{f.name}", transform(f.x, f.y, 0.0, f.yaw))
            for o in self.world.objects:
                self._place(f"world/objects/{o.name}", object_parts(o))
                c.move(f"world/objects/{o.name}", transform(o.x, o.y, o.z, o.yaw))
        else:
            self._place("world/room", [box_part("floor", (width, depth, 0.01), (0, 0, -0.005), (0.8, 0.78, 0.74))])
        if self.robot is not None:
            for link, part in self.robot.parts():
                self._place(f"robot/links/{link}", [part])
        else:
            self._place("robot/links/torso", [box_part("body", (0.1, 0.15, 0.35), (0, 0, 0), (0.93, 0.93, 0.93))])
        self._place("person", person_parts())
        c.show("person", False)
        self._place("distractor", person_parts(legs=(0.62, 0.55, 0.38), head=(0.12, 0.09, 0.07)))  # khaki, dark hair
        c.show("distractor", False)
        self._place("", [Part(f"dnf/{p.name}", p.obj, p.matrix) for p in self.dnf_layer.parts()])
        self._place("", self.sonar_layer.parts())
        for path in ("robot", "dnf", "label", "estimate/robot", "estimate/person"):
            c.show(path, False)
        c.end()

    # -- per frame -------------------------------------------------------------------------------

    def _draw_robot(self, frame: VizFrame) -> None:
        c = self.canvas
        if frame.robot_pose is None:
            c.show("robot", False)
            return
        x, y, yaw = frame.robot_pose
        z = frame.robot_z if frame.robot_z is not None else (self.robot.base_height if self.robot else 0.333)
        c.show("robot", True)
        c.move("robot", transform(x, y, z, yaw))
        if self.robot is not None and frame.robot_joints != self._last_joints:
            poses = self.robot.link_transforms(frame.robot_joints)
            c.move_many(self._link_paths, np.stack([poses[link] for link in self.robot.link_names]))
            self._last_joints = dict(frame.robot_joints)

    def _draw_person(self, frame: VizFrame) -> None:
        for path, pose in (("person", frame.person_pose), ("distractor", frame.distractor_pose)):
            if pose is None:
                self.canvas.show(path, False)
                continue
            yaw = pose[2] if len(pose) > 2 else 0.0
            self.canvas.show(path, True)
            self.canvas.move(path, transform(pose[0], pose[1], 0.0, yaw))

    def _draw_objects(self, frame: VizFrame) -> None:
        for name, (x, y, z) in frame.object_positions.items():
            self.canvas.move(f"world/objects/{name}", transform(x, y, z, self._object_yaw(name)))

    def _object_yaw(self, name: str) -> float:
        if self.world is not None:
            for o in self.world.objects:
                if o.name == name:
                    return float(o.yaw)
        return 0.0

    def draw(self, frame: VizFrame, clock: float, force: bool = False) -> None:
        """Draw one frame: send what changed since the last one.

        Args:
            frame: the tick's data.
            clock: the throttles' clock, [s] (wall time live, frame time when recording or testing).
            force: send throttled parts (map, trajectories) now, e.g. for the last frame.
        """
        self.canvas.begin(frame.t)
        self._draw_robot(frame)
        self._draw_person(frame)
        self._draw_objects(frame)
        self.map_layer.draw(self.canvas, frame, clock, force)
        self.hyps_layer.draw(self.canvas, frame, clock)
        self.dnf_layer.draw(self.canvas, frame)
        self.sonar_layer.draw(self.canvas, frame)
        self.label_layer.draw(self.canvas, frame)
        self.trajectories.draw(self.canvas, frame, clock, force)
        self.canvas.end()
        self.frames += 1

    def __repr__(self) -> str:
        return f"Painter({self.canvas!r}, world={getattr(self.world, 'name', None)!r}, frames={self.frames})"


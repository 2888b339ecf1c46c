"""The 36-neuron dynamic neural field as a ring of bars around the robot, and the desired heading O^d as an arrow."""

from __future__ import annotations

from dataclasses import dataclass

import meshcat.geometry as mg
import numpy as np

from nao_bt.viz.canvas import Canvas
from nao_bt.conventions import image_angle_to_yaw
from nao_bt.viz.frame import DNF_SIZE, VizFrame
from nao_bt.viz.scene import Part, material, transform

#: Bar colour (violet), O^d arrow colour (black) and O^p arrow colour (the estimate's sky blue), RGB in [0, 1].
BAR_RGB = (0.45, 0.1, 0.7)
ARROW_RGB = (0.05, 0.05, 0.05)
ESTIMATE_RGB = (0.45, 0.75, 1.0)


@dataclass(frozen=True)
class DnfStyle:
    """Geometry of the DNF ring and the heading arrow.

    Attributes:
        radius: distance of the bars from the robot's centre, [m].
        bar_width: side of a bar's square cross-section, [m].
        bar_scale: bar height per unit of activation u_k, [m]; negative activations draw no bar.
        min_height: height of a bar at zero activation (keeps the ring visible), [m].
        arrow_length: length of the O^d arrow, [m].
        arrow_z: height of the arrow above the floor, [m].
    """

    radius: float = 0.32  # [m]
    bar_width: float = 0.035  # [m]
    bar_scale: float = 0.12  # [m per unit u]
    min_height: float = 0.005  # [m]
    arrow_length: float = 0.5  # [m]
    arrow_z: float = 0.05  # [m]


def bar_yaws() -> np.ndarray:
    """World yaw of each DNF neuron's direction: neuron k codes image angle 10 k deg, shape (36,), [rad]."""
    return np.asarray(image_angle_to_yaw(np.radians(10.0 * np.arange(DNF_SIZE))), float)


def bar_heights(u: np.ndarray, style: DnfStyle) -> np.ndarray:
    """Bar heights for activations u, shape (36,), [m]: ``min_height + bar_scale * max(u, 0)``."""
    return style.min_height + style.bar_scale * np.clip(np.asarray(u, float), 0.0, None)


class DnfLayer:
    """Draws ``dnf/bars/bar00`` .. ``bar35`` around the robot, ``dnf/heading`` (O^d) and ``dnf/orientation`` (O^p).

    The ring's group ``dnf`` follows the robot's position but not its yaw: bar k points along the
    world direction of image angle 10 k deg, so the ring reads like a compass of the field.

    Attributes:
        style: geometry settings.
    """

    def __init__(self, style: DnfStyle | None = None) -> None:
        self.style = style or DnfStyle()
        self._yaws = bar_yaws()
        c, s = np.cos(self._yaws), np.sin(self._yaws)
        self._bars = np.zeros((DNF_SIZE, 4, 4))
        self._bars[:, 0, 0], self._bars[:, 0, 1], self._bars[:, 1, 0], self._bars[:, 1, 1] = c, -s, s, c
        self._bars[:, 0, 3], self._bars[:, 1, 3] = self.style.radius * c, self.style.radius * s
        self._bars[:, 3, 3] = 1.0
        self._bar_paths = tuple(f"dnf/bars/bar{k:02d}" for k in range(DNF_SIZE))

    def parts(self) -> list[Part]:
        """The static pieces: one unit-height bar per neuron (scaled in z each tick) and the arrow."""
        s = self.style
        out = []
        for k in range(DNF_SIZE):
            box = mg.Mesh(mg.Box([s.bar_width, s.bar_width, 1.0]), material(BAR_RGB))
            out.append(Part(f"bars/bar{k:02d}/box", box, transform(z=0.5)))
        shaft_len = 0.8 * s.arrow_length
        to_x = np.array([[0.0, 1, 0, 0], [-1, 0, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])  # meshcat's +Y onto +X
        shaft = mg.Mesh(mg.Cylinder(shaft_len, 0.012), material(ARROW_RGB))
        head = mg.Mesh(mg.Cylinder(s.arrow_length - shaft_len, radiusTop=0.0, radiusBottom=0.035), material(ARROW_RGB))
        out.append(Part("heading/shaft", shaft, transform(x=shaft_len / 2) @ to_x))
        out.append(Part("heading/head", head, transform(x=shaft_len + (s.arrow_length - shaft_len) / 2) @ to_x))
        thin = mg.Mesh(mg.Cylinder(shaft_len, 0.007), material(ESTIMATE_RGB))
        tip = mg.Mesh(mg.Cylinder(s.arrow_length - shaft_len, radiusTop=0.0, radiusBottom=0.022),
                      material(ESTIMATE_RGB))
        out.append(Part("orientation/shaft", thin, transform(x=shaft_len / 2) @ to_x))
        out.append(Part("orientation/head", tip, transform(x=shaft_len + (s.arrow_length - shaft_len) / 2) @ to_x))
        return out

    def draw(self, canvas: Canvas, frame: VizFrame) -> None:
        """Move the ring to the robot, scale the bars by u_k and turn the arrows to O^d and O^p."""
        s = self.style
        if frame.robot_pose is None or (frame.dnf_u is None and frame.desired_heading is None
                                        and frame.robot_heading_estimate is None):
            canvas.show("dnf", False)
            return
        x, y = frame.robot_pose[0], frame.robot_pose[1]
        canvas.show("dnf", True)
        canvas.move("dnf", transform(x, y, 0.0))
        if frame.dnf_u is None:
            canvas.show("dnf/bars", False)
        else:
            canvas.show("dnf/bars", True)
            self._bars[:, 2, 2] = bar_heights(frame.dnf_u, s)
            canvas.move_many(self._bar_paths, self._bars)
        if frame.robot_heading_estimate is None:
            canvas.show("dnf/orientation", False)
        else:
            canvas.show("dnf/orientation", True)
            canvas.move("dnf/orientation", transform(0.0, 0.0, s.arrow_z + 0.02, frame.robot_heading_estimate))
        if frame.desired_heading is None:
            canvas.show("dnf/heading", False)
        else:
            canvas.show("dnf/heading", True)
            canvas.move("dnf/heading", transform(0.0, 0.0, s.arrow_z, frame.desired_heading))

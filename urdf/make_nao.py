"""Write urdf/nao.urdf: a Nao H25 V5 from primitive shapes, all figures in the tables below.

Run ``python urdf/make_nao.py`` after editing a table; the URDF is generated, never edited by hand.
Sources and simplifications are explained in urdf/README.md.
"""

from __future__ import annotations

import math
import os
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

# --------------------------------------------------------------------------------------------
# Aldebaran's documented Nao H25 V5 link lengths, [m].
# --------------------------------------------------------------------------------------------
NECK_OFFSET_Z = 0.1265
SHOULDER_OFFSET_Y = 0.098
SHOULDER_OFFSET_Z = 0.100
UPPER_ARM_LENGTH = 0.105
ELBOW_OFFSET_Y = 0.015
LOWER_ARM_LENGTH = 0.05595
HAND_OFFSET_X = 0.05775
HAND_OFFSET_Z = 0.01231
HIP_OFFSET_Y = 0.050
HIP_OFFSET_Z = 0.085
THIGH_LENGTH = 0.100
TIBIA_LENGTH = 0.1029
FOOT_HEIGHT = 0.04519

#: Mass given to each massless frame link (camera, sonars, grippers, soles, marker), [kg].
#: PyBullet gives a link without <inertial> 1 kg, so frames carry this and their parent carries less.
FRAME_MASS = 0.001

WHITE = (0.93, 0.93, 0.93, 1.0)
GREY = (0.62, 0.63, 0.66, 1.0)
DARK = (0.22, 0.22, 0.24, 1.0)
MAGENTA = (1.0, 0.0, 1.0, 1.0)  # head marker, front half (ceiling tracker, docs/interfaces.md)
CYAN = (0.0, 1.0, 1.0, 1.0)  # head marker, back half
MATERIALS = {"white": WHITE, "grey": GREY, "dark": DARK, "marker_front": MAGENTA, "marker_back": CYAN}

X90 = (math.pi / 2, 0.0, 0.0)  # turns a cylinder's axis from z to y
Y90 = (0.0, math.pi / 2, 0.0)  # turns a cylinder's axis from z to x


@dataclass(frozen=True)
class Shape:
    """One primitive: kind "box" (size x, y, z), "cylinder" (radius, length) or "sphere" (radius)."""

    kind: str
    dims: tuple[float, ...]  # [m]
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)  # [m] in the link frame
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)  # [rad]
    material: str = "white"
    collide: bool = False  # only the torso carries collision shapes (see urdf/README.md)
    visual: bool = True


@dataclass(frozen=True)
class Link:
    """A link: its mass (Aldebaran's V5 mass table), the shapes; the first shape carries the inertia."""

    name: str
    mass: float  # [kg]
    shapes: tuple[Shape, ...] = field(default_factory=tuple)
    massive_shapes: bool = True  # False: the shapes are paint only; the mass is a point at the origin


@dataclass(frozen=True)
class Joint:
    """A joint; limits in radians (LHand/RHand: opening fraction 0..1 mapped to a 0..1 rad hinge)."""

    name: str
    kind: str  # "revolute" | "fixed"
    parent: str
    child: str
    xyz: tuple[float, float, float]  # [m] in the parent frame
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)  # [rad]
    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    lower: float = 0.0  # [rad]
    upper: float = 0.0  # [rad]
    effort: float = 0.0  # [N m] nominal, not used by the simulation
    velocity: float = 0.0  # [rad/s] nominal, not used by the simulation
    mimic: str | None = None


def deg(a: float) -> float:
    """Degrees to radians."""
    return math.radians(a)


S2 = math.sqrt(0.5)

# --------------------------------------------------------------------------------------------
# Joint limits [rad] (Aldebaran, Nao H25 V4/V5 joint tables). Left side; the right side is listed
# separately because the leg limits are not exact mirrors.
# --------------------------------------------------------------------------------------------
LIMITS: dict[str, tuple[float, float]] = {
    "HeadYaw": (-2.0857, 2.0857),
    "HeadPitch": (-0.6720, 0.5149),
    "LShoulderPitch": (-2.0857, 2.0857),
    "LShoulderRoll": (-0.3142, 1.3265),
    "LElbowYaw": (-2.0857, 2.0857),
    "LElbowRoll": (-1.5446, -0.0349),
    "LWristYaw": (-1.8238, 1.8238),
    "LHand": (0.0, 1.0),
    "RShoulderPitch": (-2.0857, 2.0857),
    "RShoulderRoll": (-1.3265, 0.3142),
    "RElbowYaw": (-2.0857, 2.0857),
    "RElbowRoll": (0.0349, 1.5446),
    "RWristYaw": (-1.8238, 1.8238),
    "RHand": (0.0, 1.0),
    "LHipYawPitch": (-1.145303, 0.740810),
    "LHipRoll": (-0.379472, 0.790477),
    "LHipPitch": (-1.535889, 0.484090),
    "LKneePitch": (-0.092346, 2.112528),
    "LAnklePitch": (-1.189516, 0.922747),
    "LAnkleRoll": (-0.397880, 0.769001),
    "RHipYawPitch": (-1.145303, 0.740810),
    "RHipRoll": (-0.790477, 0.379472),
    "RHipPitch": (-1.535889, 0.484090),
    "RKneePitch": (-0.103083, 2.120198),
    "RAnklePitch": (-1.186300, 0.932056),
    "RAnkleRoll": (-0.768992, 0.397935),
}

#: Nominal joint speed [rad/s] and torque [N m] by motor group (documentation only).
ARM_MOTOR = (1.5, 7.0)
LEG_MOTOR = (3.3, 6.0)
HAND_MOTOR = (0.3, 1.0)


def arm(side: str) -> tuple[list[Link], list[Joint]]:
    """The links and joints of one arm, side "L" (+y) or "R" (-y)."""
    s = 1.0 if side == "L" else -1.0
    lo = side.lower()
    links = [
        Link(f"{side}Shoulder", 0.09304, (Shape("cylinder", (0.026, 0.044), (0.0, s * 0.012, 0.0), X90),)),
        Link(f"{side}Bicep", 0.15777, (Shape("cylinder", (0.027, 0.085), (0.058, s * 0.010, 0.0), Y90),)),
        Link(f"{side}Elbow", 0.06483, (Shape("cylinder", (0.022, 0.030), (0.0, 0.0, 0.0), Y90, "dark", False),)),
        Link(f"{side}ForeArm", 0.07761, (Shape("cylinder", (0.024, 0.050), (0.030, 0.0, 0.0), Y90),)),
        Link(f"{lo}_wrist", 0.18533 - 0.010 - FRAME_MASS,
             (Shape("box", (0.060, 0.042, 0.040), (0.030, 0.0, -0.004), material="grey"),)),
        Link(f"{side}Finger", 0.010, (Shape("box", (0.028, 0.036, 0.012), (0.012, 0.0, -0.008), material="dark",
                                            collide=False),)),
        Link(f"{lo}_gripper", FRAME_MASS),
    ]
    motor = ARM_MOTOR
    joints = [
        Joint(f"{side}ShoulderPitch", "revolute", "torso", f"{side}Shoulder",
              (0.0, s * SHOULDER_OFFSET_Y, SHOULDER_OFFSET_Z), axis=(0, 1, 0)),
        Joint(f"{side}ShoulderRoll", "revolute", f"{side}Shoulder", f"{side}Bicep", (0.0, 0.0, 0.0), axis=(0, 0, 1)),
        Joint(f"{side}ElbowYaw", "revolute", f"{side}Bicep", f"{side}Elbow",
              (UPPER_ARM_LENGTH, s * ELBOW_OFFSET_Y, 0.0), axis=(1, 0, 0)),
        Joint(f"{side}ElbowRoll", "revolute", f"{side}Elbow", f"{side}ForeArm", (0.0, 0.0, 0.0), axis=(0, 0, 1)),
        Joint(f"{side}WristYaw", "revolute", f"{side}ForeArm", f"{lo}_wrist", (LOWER_ARM_LENGTH, 0.0, 0.0),
              axis=(1, 0, 0)),
        Joint(f"{side}Hand", "revolute", f"{lo}_wrist", f"{side}Finger", (0.045, 0.0, -0.006), axis=(0, 1, 0)),
        Joint(f"{lo}_gripper_fixed", "fixed", f"{lo}_wrist", f"{lo}_gripper", (HAND_OFFSET_X, 0.0, -HAND_OFFSET_Z)),
    ]
    out = []
    for j in joints:
        if j.kind == "revolute":
            lower, upper = LIMITS[j.name]
            vel, eff = HAND_MOTOR if j.name.endswith("Hand") else motor
            j = Joint(j.name, j.kind, j.parent, j.child, j.xyz, j.rpy, j.axis, lower, upper, eff, vel)
        out.append(j)
    return links, out


def leg(side: str) -> tuple[list[Link], list[Joint]]:
    """The links and joints of one leg, side "L" (+y) or "R" (-y)."""
    s = 1.0 if side == "L" else -1.0
    lo = side.lower()
    links = [
        Link(f"{side}Pelvis", 0.06981, (Shape("box", (0.040, 0.040, 0.030), (0.0, 0.0, 0.012), material="dark",
                                              collide=False),)),
        Link(f"{side}Hip", 0.14053, (Shape("cylinder", (0.026, 0.050), (0.0, 0.0, 0.0), Y90, "grey", False),)),
        Link(f"{side}Thigh", 0.38968, (Shape("box", (0.075, 0.068, 0.085), (0.0, 0.0, -0.052)),)),
        Link(f"{side}Tibia", 0.30142, (Shape("box", (0.068, 0.064, 0.088), (0.0, 0.0, -0.050)),)),
        Link(f"{side}Ankle", 0.13416, (Shape("cylinder", (0.020, 0.050), (0.0, 0.0, 0.0), X90, "dark", False),)),
        Link(f"{side}Foot", 0.17184 - FRAME_MASS,
             (Shape("box", (0.160, 0.088, 0.028), (0.020, 0.0, -(FOOT_HEIGHT - 0.014))),
              Shape("box", (0.150, 0.080, 0.004), (0.020, 0.0, -(FOOT_HEIGHT - 0.002)), material="dark",
                    collide=False))),
        Link(f"{lo}_sole", FRAME_MASS),
    ]
    axis_hyp = (0.0, S2, -S2) if side == "L" else (0.0, S2, S2)
    joints = [
        Joint(f"{side}HipYawPitch", "revolute", "torso", f"{side}Pelvis", (0.0, s * HIP_OFFSET_Y, -HIP_OFFSET_Z),
              axis=axis_hyp, mimic="LHipYawPitch" if side == "R" else None),
        Joint(f"{side}HipRoll", "revolute", f"{side}Pelvis", f"{side}Hip", (0.0, 0.0, 0.0), axis=(1, 0, 0)),
        Joint(f"{side}HipPitch", "revolute", f"{side}Hip", f"{side}Thigh", (0.0, 0.0, 0.0), axis=(0, 1, 0)),
        Joint(f"{side}KneePitch", "revolute", f"{side}Thigh", f"{side}Tibia", (0.0, 0.0, -THIGH_LENGTH),
              axis=(0, 1, 0)),
        Joint(f"{side}AnklePitch", "revolute", f"{side}Tibia", f"{side}Ankle", (0.0, 0.0, -TIBIA_LENGTH),
              axis=(0, 1, 0)),
        Joint(f"{side}AnkleRoll", "revolute", f"{side}Ankle", f"{side}Foot", (0.0, 0.0, 0.0), axis=(1, 0, 0)),
        Joint(f"{lo}_sole_fixed", "fixed", f"{side}Foot", f"{lo}_sole", (0.0, 0.0, -FOOT_HEIGHT)),
    ]
    out = []
    for j in joints:
        if j.kind == "revolute":
            lower, upper = LIMITS[j.name]
            vel, eff = LEG_MOTOR
            j = Joint(j.name, j.kind, j.parent, j.child, j.xyz, j.rpy, j.axis, lower, upper, eff, vel, j.mimic)
        out.append(j)
    return links, out


# Sonar frames in the torso frame: (name, xyz [m], yaw [deg], pitch [deg]). US1/US3 emit, US2/US4 receive.
SONARS = [
    ("US1", (0.0537, -0.0341, 0.0698), -20.0, -10.0),
    ("US2", (0.0477, -0.0416, 0.0509), -25.0, 15.0),
    ("US3", (0.0537, 0.0341, 0.0698), 20.0, -10.0),
    ("US4", (0.0477, 0.0416, 0.0509), 25.0, 15.0),
]
CAMERA_TOP_XYZ = (0.05871, 0.0, 0.06364)  # [m] in the Head frame
CAMERA_TOP_PITCH = deg(1.2)  # [rad], positive pitch looks down
MARKER_SIZE = (0.14, 0.10, 0.004)  # [m] x (front-back), y, thickness
MARKER_Z = 0.114  # [m] above the HeadPitch axis; the head sphere's top is at 0.112
HEAD_CENTRE_Z = 0.052  # [m]
HEAD_RADIUS = 0.060  # [m]


#: Collision-only shapes on the torso standing in for the head, the hanging arms and the legs in the
#: walking posture, so that the whole robot collides as one rigid body (the limbs are animated
#: kinematically and could not push back). Bottom of the leg block: 1.7 cm above the floor at the
#: walking height 0.327 m.
ENVELOPE = (
    Shape("sphere", (HEAD_RADIUS,), (0.0, 0.0, NECK_OFFSET_Z + HEAD_CENTRE_Z), collide=True, visual=False),
    Shape("box", (0.145, 0.067, 0.245), (0.0375, 0.1085, 0.0125), collide=True, visual=False),
    Shape("box", (0.145, 0.067, 0.245), (0.0375, -0.1085, 0.0125), collide=True, visual=False),
    Shape("box", (0.160, 0.188, 0.250), (0.020, 0.0, -0.185), collide=True, visual=False),
)


def body() -> tuple[list[Link], list[Joint]]:
    """Torso, head and the fixed frames on them."""
    n_torso_frames = len(SONARS)
    n_head_frames = 2  # CameraTop, head_marker
    mx, my, mt = MARKER_SIZE
    links = [
        Link("torso", 1.04956 - n_torso_frames * FRAME_MASS,
             (Shape("box", (0.090, 0.140, 0.170), (-0.004, 0.0, 0.035), collide=True),
              Shape("box", (0.075, 0.120, 0.040), (-0.004, 0.0, -0.068), material="grey"),
              Shape("cylinder", (0.018, 0.004), (0.0445, 0.0, 0.060), Y90, "dark"),
              *ENVELOPE)),
        Link("Neck", 0.07842, (Shape("cylinder", (0.020, 0.040), (0.0, 0.0, -0.010), material="dark",
                                     collide=False),)),
        Link("Head", 0.60533 - n_head_frames * FRAME_MASS,
             (Shape("sphere", (HEAD_RADIUS,), (0.0, 0.0, HEAD_CENTRE_Z)),
              Shape("cylinder", (0.034, 0.128), (-0.006, 0.0, 0.045), X90, "grey", False),
              Shape("box", (0.010, 0.070, 0.022), (0.054, 0.0, 0.040), material="dark", collide=False))),
        Link("CameraTop", FRAME_MASS),
        Link("head_marker", FRAME_MASS,
             (Shape("box", (mx / 2, my, mt), (mx / 4, 0.0, 0.0), material="marker_front", collide=False),
              Shape("box", (mx / 2, my, mt), (-mx / 4, 0.0, 0.0), material="marker_back", collide=False)),
             massive_shapes=False),
    ]
    joints = [
        Joint("HeadYaw", "revolute", "torso", "Neck", (0.0, 0.0, NECK_OFFSET_Z), axis=(0, 0, 1)),
        Joint("HeadPitch", "revolute", "Neck", "Head", (0.0, 0.0, 0.0), axis=(0, 1, 0)),
        Joint("CameraTop_fixed", "fixed", "Head", "CameraTop", CAMERA_TOP_XYZ, (0.0, CAMERA_TOP_PITCH, 0.0)),
        Joint("head_marker_fixed", "fixed", "Head", "head_marker", (0.0, 0.0, MARKER_Z)),
    ]
    joints = [
        Joint(j.name, j.kind, j.parent, j.child, j.xyz, j.rpy, j.axis, *LIMITS[j.name], *ARM_MOTOR[::-1])
        if j.kind == "revolute" else j
        for j in joints
    ]
    for name, xyz, yaw, pitch in SONARS:
        links.append(Link(name, FRAME_MASS))
        joints.append(Joint(f"{name}_fixed", "fixed", "torso", name, xyz, (0.0, deg(pitch), deg(yaw))))
    return links, joints


def inertia(shape: Shape | None, mass: float) -> tuple[float, float, float]:
    """Principal moments of inertia of a solid primitive about its centre in its own frame, [kg m^2]."""
    if shape is None:
        i = 1e-7
        return (i, i, i)
    if shape.kind == "box":
        x, y, z = shape.dims
        return (mass * (y * y + z * z) / 12, mass * (x * x + z * z) / 12, mass * (x * x + y * y) / 12)
    if shape.kind == "cylinder":
        r, h = shape.dims
        side = mass * (3 * r * r + h * h) / 12
        return (side, side, mass * r * r / 2)
    r = shape.dims[0]
    return (2 * mass * r * r / 5,) * 3


def rotated_inertia(shape: Shape, moments: tuple[float, float, float]) -> tuple[float, float, float]:
    """Diagonal inertia in the link frame for shapes turned by the 90-degree rotations used here."""
    ix, iy, iz = moments
    if shape.rpy == X90:
        return (ix, iz, iy)
    if shape.rpy == Y90:
        return (iz, iy, ix)
    return moments


def f(v: float) -> str:
    """A number for the URDF: short and exact enough."""
    s = f"{v:.9g}"
    return "0" if s == "-0" else s


def vec(v: tuple[float, ...]) -> str:
    """Space-separated numbers."""
    return " ".join(f(x) for x in v)


def geometry(shape: Shape) -> str:
    """The <geometry> element of a shape."""
    if shape.kind == "box":
        return f'<geometry><box size="{vec(shape.dims)}"/></geometry>'
    if shape.kind == "cylinder":
        return f'<geometry><cylinder radius="{f(shape.dims[0])}" length="{f(shape.dims[1])}"/></geometry>'
    return f'<geometry><sphere radius="{f(shape.dims[0])}"/></geometry>'


def link_xml(link: Link) -> str:
    """One <link> element."""
    main = link.shapes[0] if link.shapes and link.massive_shapes else None
    com = main.xyz if main is not None else (0.0, 0.0, 0.0)
    moments = inertia(main, link.mass)
    if main is not None:
        moments = rotated_inertia(main, moments)
    lines = [f'  <link name="{link.name}">',
             "    <inertial>",
             f'      <origin xyz="{vec(com)}" rpy="0 0 0"/>',
             f'      <mass value="{f(link.mass)}"/>',
             f'      <inertia ixx="{f(moments[0])}" ixy="0" ixz="0" iyy="{f(moments[1])}" iyz="0" '
             f'izz="{f(moments[2])}"/>',
             "    </inertial>"]
    for sh in link.shapes:
        if not sh.visual:
            continue
        lines += ["    <visual>",
                  f'      <origin xyz="{vec(sh.xyz)}" rpy="{vec(sh.rpy)}"/>',
                  f"      {geometry(sh)}",
                  f'      <material name="{sh.material}"/>',
                  "    </visual>"]
    for sh in link.shapes:
        if sh.collide:
            lines += ["    <collision>",
                      f'      <origin xyz="{vec(sh.xyz)}" rpy="{vec(sh.rpy)}"/>',
                      f"      {geometry(sh)}",
                      "    </collision>"]
    lines.append("  </link>")
    return "\n".join(lines)


def joint_xml(j: Joint) -> str:
    """One <joint> element."""
    lines = [f'  <joint name="{j.name}" type="{j.kind}">',
             f'    <parent link="{j.parent}"/>',
             f'    <child link="{j.child}"/>',
             f'    <origin xyz="{vec(j.xyz)}" rpy="{vec(j.rpy)}"/>']
    if j.kind == "revolute":
        lines += [f'    <axis xyz="{vec(j.axis)}"/>',
                  f'    <limit lower="{f(j.lower)}" upper="{f(j.upper)}" effort="{f(j.effort)}" '
                  f'velocity="{f(j.velocity)}"/>']
        if j.mimic:
            lines.append(f'    <mimic joint="{j.mimic}" multiplier="1" offset="0"/>')
    lines.append("  </joint>")
    return "\n".join(lines)


def build() -> tuple[list[Link], list[Joint]]:
    """All links and joints, torso first."""
    links, joints = body()
    for part in (arm("L"), arm("R"), leg("L"), leg("R")):
        links += part[0]
        joints += part[1]
    return links, joints


def urdf_text() -> str:
    """The whole URDF document."""
    links, joints = build()
    out = ['<?xml version="1.0"?>',
           "<!-- Generated by urdf/make_nao.py from its tables; edit the script, not this file. -->",
           "<!-- Nao H25 V5 from primitive shapes; sources and simplifications: urdf/README.md -->",
           '<robot name="nao">']
    for name, rgba in MATERIALS.items():
        out.append(f'  <material name="{name}"><color rgba="{vec(rgba)}"/></material>')
    out += [link_xml(lk) for lk in links]
    out += [joint_xml(j) for j in joints]
    out.append("</robot>")
    return "\n".join(out) + "\n"


def total_mass() -> float:
    """Sum of all link masses, [kg]."""
    return sum(lk.mass for lk in build()[0])


def main(argv: list[str]) -> int:
    """Write the URDF atomically next to this script (or to argv[1])."""
    target = Path(argv[1]) if len(argv) > 1 else Path(__file__).with_name("nao.urdf")
    text = urdf_text()
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=".nao", suffix=".urdf")
    with os.fdopen(fd, "w") as fh:
        fh.write(text)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, target)
    print(f"wrote {target}: {len(build()[0])} links, total mass {total_mass():.4f} kg")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))

"""The person's pybullet mannequin, moved by a walker or a trajectory replay."""

from __future__ import annotations

import math
from typing import Iterable

import numpy as np
from nao_bt.sim._pybullet import pybullet as p

from nao_bt.sim.occupancy import OccupancyGrid
from nao_bt.sim.person import PersonConfig, PersonWalker
from nao_bt.sim.replay import TrajectoryReplay, load_trajectory


# Link table: name, parent (0 = base, k = link k-1), joint position in the parent frame [m], joint type,
# geometry ("box", half extents) or ("cyl", radius, length) or ("sph", radius), shape offset in the link
# frame [m], colour key. Heights are for a 1.70 m person and are scaled by height / 1.70.
_HIP_Z, _SHOULDER_Z = 0.90, 1.43


def _links(cfg: PersonConfig) -> list[tuple]:
    arm_y = 0.5 * cfg.shoulder_width - 0.055
    return [
        ("leg_l", 0, (0.0, 0.10, _HIP_Z), p.JOINT_REVOLUTE, ("cyl", 0.065, 0.87), (0, 0, -0.435), "trousers"),
        ("leg_r", 0, (0.0, -0.10, _HIP_Z), p.JOINT_REVOLUTE, ("cyl", 0.065, 0.87), (0, 0, -0.435), "trousers"),
        ("arm_l", 0, (0.0, arm_y, _SHOULDER_Z), p.JOINT_REVOLUTE, ("cyl", 0.055, 0.30), (0, 0, -0.15), "shirt"),
        ("arm_r", 0, (0.0, -arm_y, _SHOULDER_Z), p.JOINT_REVOLUTE, ("cyl", 0.055, 0.30), (0, 0, -0.15), "shirt"),
        ("forearm_l", 3, (0.0, 0.0, -0.30), p.JOINT_FIXED, ("cyl", 0.045, 0.30), (0, 0, -0.15), "skin"),
        ("forearm_r", 4, (0.0, 0.0, -0.30), p.JOINT_FIXED, ("cyl", 0.045, 0.30), (0, 0, -0.15), "skin"),
        ("head", 0, (0.0, 0.0, 1.59), p.JOINT_FIXED, ("sph", 0.11), (0, 0, 0), "hair"),
    ]


def _shapes(client: int, geom: tuple, offset: tuple, scale: float, rgb: tuple) -> tuple[int, int]:
    off = [v * scale for v in offset]
    kind = geom[0]
    if kind == "box":
        he = [v * scale for v in geom[1]]
        col = p.createCollisionShape(p.GEOM_BOX, halfExtents=he, collisionFramePosition=off, physicsClientId=client)
        vis = p.createVisualShape(p.GEOM_BOX, halfExtents=he, visualFramePosition=off,
                                  rgbaColor=[*rgb, 1.0], specularColor=[0, 0, 0], physicsClientId=client)
    elif kind == "cyl":
        r, length = geom[1] * scale, geom[2] * scale
        col = p.createCollisionShape(p.GEOM_CYLINDER, radius=r, height=length, collisionFramePosition=off,
                                     physicsClientId=client)
        vis = p.createVisualShape(p.GEOM_CYLINDER, radius=r, length=length, visualFramePosition=off,
                                  rgbaColor=[*rgb, 1.0], specularColor=[0, 0, 0], physicsClientId=client)
    else:
        r = geom[1] * scale
        col = p.createCollisionShape(p.GEOM_SPHERE, radius=r, collisionFramePosition=off, physicsClientId=client)
        vis = p.createVisualShape(p.GEOM_SPHERE, radius=r, visualFramePosition=off,
                                  rgbaColor=[*rgb, 1.0], specularColor=[0, 0, 0], physicsClientId=client)
    return col, vis


def build_mannequin(client: int, config: PersonConfig) -> int:
    """Create the mannequin as a fixed-base (mass 0) multibody standing at the origin.

    The base frame is on the floor between the feet, x forward. The torso (shirt colour) is the base's
    shape; legs and upper arms hang from revolute joints about y so the gait can swing them.

    Args:
        client: pybullet physics client id.
        config: look of the person.

    Returns:
        The body unique id.
    """
    s = config.height / 1.70
    colours = {"shirt": tuple(config.shirt_color), "trousers": tuple(config.trousers_color),
               "skin": tuple(config.skin_color),
               "hair": tuple(config.skin_color if config.hair_color is None else config.hair_color)}
    torso_half = (0.12, 0.5 * config.shoulder_width - 0.11, 0.29)
    base_col, base_vis = _shapes(client, ("box", torso_half), (0.0, 0.0, 1.18), s, colours["shirt"])
    links = _links(config)
    cols, viss = [], []
    for _, _, _, _, geom, off, key in links:
        c, v = _shapes(client, geom, off, s, colours[key])
        cols.append(c)
        viss.append(v)
    n = len(links)
    return p.createMultiBody(
        baseMass=0.0,
        baseCollisionShapeIndex=base_col,
        baseVisualShapeIndex=base_vis,
        basePosition=[0.0, 0.0, 0.0],
        linkMasses=[0.0] * n,
        linkCollisionShapeIndices=cols,
        linkVisualShapeIndices=viss,
        linkPositions=[[v * s for v in lk[2]] for lk in links],
        linkOrientations=[[0, 0, 0, 1]] * n,
        linkInertialFramePositions=[[0, 0, 0]] * n,
        linkInertialFrameOrientations=[[0, 0, 0, 1]] * n,
        linkParentIndices=[lk[1] for lk in links],
        linkJointTypes=[lk[3] for lk in links],
        linkJointAxis=[[0, 1, 0]] * n,
        physicsClientId=client,
    )


class Person:
    """The person in the simulated room: walking (or replay) logic plus its pybullet mannequin.

    The mannequin has mass 0 and is placed with resetBasePositionAndOrientation, so it never pushes
    anything; its collision shapes stay (sonar rays see legs and torso) but contacts with every other
    body present at construction are switched off (call disable_collisions for bodies added later).
    It is put to sleep with wake-up disabled and its joint motors get zero force, so stepSimulation
    neither integrates it nor solves motors for it (that would only cost time: nothing pushes it and
    its pose is set every tick).

    Attributes:
        client: pybullet client id.
        config: look and walk parameters.
        logic: the PersonWalker or TrajectoryReplay that moves it.
        body_id: the mannequin's body id.
    """

    def __init__(
        self,
        client: int,
        grid: OccupancyGrid,
        config: PersonConfig,
        rng: np.random.Generator,
        start_xy: np.ndarray | None = None,
    ) -> None:
        """Create the mannequin and its walking logic.

        Args:
            client: pybullet physics client id.
            grid: occupancy grid with the person's clearance (config.clearance).
            config: look and walk parameters; trajectory_csv switches to replay.
            rng: random generator.
            start_xy: start position, shape (2,), [m]; None draws a free cell (ignored in replay).
        """
        self.client = client
        self.config = config
        if config.trajectory_csv is not None:
            t, xy = load_trajectory(config.trajectory_csv, grid.room_size)
            self.logic: PersonWalker | TrajectoryReplay = TrajectoryReplay(t, xy, config.replay_loop)
        else:
            self.logic = PersonWalker(grid, config, rng, start_xy)
        self.body_id = build_mannequin(client, config)
        # kinematic: asleep for good, stepSimulation skips it (moves, renders and ray tests still see it)
        for state in (p.ACTIVATION_STATE_SLEEP, p.ACTIVATION_STATE_DISABLE_WAKEUP):
            p.changeDynamics(self.body_id, -1, activationState=state, physicsClientId=client)
        # the joints' default velocity motors would hold what resetJointState sets every tick anyway: at zero
        # force the solver skips them (half of what the mannequin cost a physics step)
        joints = list(range(p.getNumJoints(self.body_id, physicsClientId=client)))
        p.setJointMotorControlArray(self.body_id, joints, p.VELOCITY_CONTROL, forces=[0.0] * len(joints),
                                    physicsClientId=client)
        self._hidden = False
        self._key: tuple[float, ...] = ()
        others = [p.getBodyUniqueId(i, physicsClientId=client) for i in range(p.getNumBodies(physicsClientId=client))]
        self.disable_collisions(b for b in others if b != self.body_id)
        self._sync()

    def __repr__(self) -> str:
        x, y, yaw = self.pose()
        return f"Person(body={self.body_id}, x={x:.2f}, y={y:.2f}, yaw={yaw:.2f}, logic={self.logic!r})"

    def disable_collisions(self, bodies: Iterable[int]) -> None:
        """Switch off contacts between every link of the person and every link of the given bodies.

        Args:
            bodies: pybullet body ids.
        """
        mine = range(-1, p.getNumJoints(self.body_id, physicsClientId=self.client))
        for b in bodies:
            theirs = range(-1, p.getNumJoints(b, physicsClientId=self.client))
            for la in mine:
                for lb in theirs:
                    p.setCollisionFilterPair(self.body_id, b, la, lb, 0, physicsClientId=self.client)

    def pose(self) -> tuple[float, float, float]:
        """Ground-truth pose (x [m], y [m], yaw [rad])."""
        return self.logic.pose()

    def step(self, dt: float) -> None:
        """Advance the walk by dt seconds and move the mannequin there.

        Args:
            dt: time step, [s].
        """
        self.logic.step(dt)
        self._sync()

    @property
    def hidden(self) -> bool:
        """Whether the mannequin is hidden under the floor."""
        return self._hidden

    def set_hidden(self, hidden: bool) -> None:
        """Move the mannequin far under the floor (for background renders) or back to its pose.

        Args:
            hidden: True hides, False shows.
        """
        self._hidden = bool(hidden)
        self._sync()

    @property
    def pose_key(self) -> tuple[float, ...]:
        """What the mannequin's pose was last set from (base x, y, z [m], yaw [rad], limb swing [rad]).

        Equal keys mean the body is where it was, link for link.
        """
        return self._key

    def _sync(self) -> None:
        """Pose the mannequin from the logic (nothing to do while that gives the same pose)."""
        x, y, yaw = self.logic.pose()
        z = -50.0 if self._hidden else 0.0
        cfg = self.config
        phase = 2.0 * math.pi * self.logic.distance_walked / cfg.stride_length
        amp = cfg.swing_amplitude * min(1.0, self.logic.speed / cfg.speed_max)
        swing = amp * math.sin(phase)
        key = (x, y, z, yaw, swing)
        if key == self._key:
            return
        self._key = key
        quat = (0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw))
        p.resetBasePositionAndOrientation(self.body_id, (x, y, z), quat, physicsClientId=self.client)
        for j, angle in ((0, swing), (1, -swing), (2, -0.7 * swing), (3, 0.7 * swing)):
            p.resetJointState(self.body_id, j, angle, physicsClientId=self.client)

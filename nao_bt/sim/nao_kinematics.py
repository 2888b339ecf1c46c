"""The Nao's articulated URDF model (kinematics and rendering, a client of its own, never stepped) and its rigid proxy."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from nao_bt.sim._pybullet import pybullet as p


class NaoKinematics:
    """The articulated robot (urdf/nao.urdf) alone in a DIRECT client that is never stepped.

    The simulated Nao's physics is a rigid proxy in the world's client (nao_bt.sim.nao); this model
    gives its link frames, link boxes and render: it is posed (torso frame and joint angles) only when
    something reads it, by Nao.sync_kinematics.

    Attributes:
        client: the model's own PyBullet client (DIRECT).
        body: the model's body id there.
        link_index: link name -> PyBullet link index ("torso", the base, is -1).
        revolute: link indices of the 26 revolute joints, in joint order.
        revolute_names: their joint names (Aldebaran's), in the same order.
        limits: joint name -> (lower, upper) limit, [rad] (LHand/RHand: opening 0..1).
        base_com: the torso link's centre of mass in the torso frame, shape (3,), [m].
    """

    def __init__(self, urdf_path: Path) -> None:
        """Args: urdf_path: path of urdf/nao.urdf."""
        self.client: int = p.connect(p.DIRECT)
        c = self.client
        self.body: int = p.loadURDF(str(urdf_path), [0.0, 0.0, 0.0], flags=p.URDF_USE_INERTIA_FROM_FILE,
                                    physicsClientId=c)
        self.link_index: dict[str, int] = {"torso": -1}
        self.revolute: list[int] = []
        self.revolute_names: list[str] = []
        self.limits: dict[str, tuple[float, float]] = {}
        self._parent: dict[int, int] = {}
        for i in range(p.getNumJoints(self.body, physicsClientId=c)):
            info = p.getJointInfo(self.body, i, physicsClientId=c)
            self.link_index[info[12].decode()] = i
            self._parent[i] = int(info[16])
            if info[2] == p.JOINT_REVOLUTE:
                self.revolute.append(i)
                self.revolute_names.append(info[1].decode())
                self.limits[info[1].decode()] = (float(info[8]), float(info[9]))
        dyn = p.getDynamicsInfo(self.body, -1, physicsClientId=c)
        self.base_com = np.array(dyn[3], float)
        self._base_com_q = tuple(dyn[4])

    def __repr__(self) -> str:
        return f"NaoKinematics(client={self.client}, links={len(self.link_index)}, joints={len(self.revolute)})"

    # ------------------------------------------------------------------------------ posing
    def set_pose(self, torso_pos: np.ndarray, torso_q: tuple[float, ...], angles: list[list[float]]) -> None:
        """Pose the model: torso frame at torso_pos with orientation torso_q (xyzw), joints at angles ([[rad]] x 26)."""
        r = np.asarray(p.getMatrixFromQuaternion(torso_q), float).reshape(3, 3)
        com = np.asarray(torso_pos, float) + r @ self.base_com
        p.resetBasePositionAndOrientation(self.body, com.tolist(), torso_q, physicsClientId=self.client)
        p.resetJointStatesMultiDof(self.body, self.revolute, angles, physicsClientId=self.client)

    def link_pose(self, index: int) -> tuple[np.ndarray, np.ndarray]:
        """World pose of a link frame as posed: position (3,) [m], quaternion xyzw (4,)."""
        if index == -1:
            pos, q = p.getBasePositionAndOrientation(self.body, physicsClientId=self.client)
            r = np.asarray(p.getMatrixFromQuaternion(q), float).reshape(3, 3)
            return np.asarray(pos, float) - r @ self.base_com, np.asarray(q, float)
        st = p.getLinkState(self.body, index, computeForwardKinematics=True, physicsClientId=self.client)
        return np.asarray(st[4], dtype=float), np.asarray(st[5], dtype=float)

    def aabbs(self) -> np.ndarray:
        """World-axis box of every link (base first) as posed, shape (links, 2, 3), [m]."""
        return np.array([p.getAABB(self.body, k, physicsClientId=self.client)
                         for k in range(-1, len(self.link_index) - 1)], float)

    def ancestors(self, index: int) -> list[int]:
        """Link indices from a link up to (not including) the torso, the link itself first."""
        out = []
        while index != -1:
            out.append(index)
            index = self._parent[index]
        return out

    # ------------------------------------------------------------------------------ mass properties
    def torso_collision_shapes(self) -> list[tuple[int, tuple[float, ...], tuple[float, ...], tuple[float, ...]]]:
        """The torso's collision shapes: (geometry type, dimensions, position (3,) [m] and quaternion in the torso frame).

        Dimensions as PyBullet reports them: a box's full sizes, a sphere's radius first, [m].
        """
        r = np.asarray(p.getMatrixFromQuaternion(self._base_com_q), float).reshape(3, 3)
        out = []
        for s in p.getCollisionShapeData(self.body, -1, physicsClientId=self.client):
            pos = self.base_com + r @ np.asarray(s[5], float)  # PyBullet gives them in the inertial frame
            q = p.multiplyTransforms([0, 0, 0], self._base_com_q, [0, 0, 0], s[6])[1]
            out.append((int(s[2]), tuple(float(v) for v in s[3]), tuple(pos.tolist()), tuple(q)))
        return out

    def mass_properties(self, angles: list[list[float]]) -> tuple[float, np.ndarray, np.ndarray]:
        """Total mass, centre of mass and inertia tensor of the whole robot rigid in one posture.

        Args:
            angles: the 26 joint angles, [[rad]].

        Returns:
            mass [kg]; centre of mass in the torso frame, shape (3,) [m]; inertia tensor about it in
            the torso frame, shape (3, 3) [kg m^2] (every link's own inertia moved there by the
            parallel-axis theorem).
        """
        c = self.client
        self.set_pose(np.zeros(3), (0.0, 0.0, 0.0, 1.0), angles)
        masses, coms, tensors = [], [], []
        for k in range(-1, len(self.link_index) - 1):
            dyn = p.getDynamicsInfo(self.body, k, physicsClientId=c)
            if k == -1:
                pos, q = p.getBasePositionAndOrientation(self.body, physicsClientId=c)
            else:
                st = p.getLinkState(self.body, k, computeForwardKinematics=True, physicsClientId=c)
                pos, q = st[0], st[1]  # the link's centre of mass frame (its inertial frame)
            r = np.asarray(p.getMatrixFromQuaternion(q), float).reshape(3, 3)
            masses.append(float(dyn[0]))
            coms.append(np.asarray(pos, float))
            tensors.append(r @ np.diag(dyn[2]) @ r.T)
        m = np.array(masses)
        com = (m[:, None] * np.array(coms)).sum(axis=0) / m.sum()
        inertia = np.zeros((3, 3))
        for mk, ck, ik in zip(m, coms, tensors):
            d = ck - com
            inertia += ik + mk * (float(d @ d) * np.eye(3) - np.outer(d, d))
        return float(m.sum()), com, inertia

    def close(self) -> None:
        """Disconnect the model's client (idempotent)."""
        if self.client >= 0:
            try:
                p.disconnect(physicsClientId=self.client)
            except p.error:
                pass
            self.client = -1



def make_proxy(client: int, kin: NaoKinematics, mass: float, com: np.ndarray, inertia: np.ndarray,
               height: float) -> int:
    """The rigid body standing in for the robot in the world's client; returns its body id.

    It has the torso's collision shapes (same poses) and the whole robot's mass, centre of mass and
    inertia (NaoKinematics.mass_properties of the standing posture): the tensor's diagonal in the
    torso's axes (PyBullet poses a body by its inertial frame, which therefore keeps the torso's axes;
    the one product of inertia of the left-right symmetric robot, Ixz, is left out, which is exact for
    a body held upright). Its collision shapes would render as PyBullet's default visuals, so they are
    made fully transparent (TinyRenderer skips them): the robot is drawn from the kinematic model.

    Args:
        client: the world's PyBullet client.
        kin: the articulated model (its torso's shapes and contact properties are copied).
        mass: total mass, [kg].
        com: centre of mass in the torso frame, shape (3,), [m].
        inertia: inertia tensor about com in the torso's axes, shape (3, 3), [kg m^2].
        height: torso frame height it is made at, [m] (Nao places it).
    """
    types, dims, frames, quats = [], [], [], []
    for geom, d, pos, q in kin.torso_collision_shapes():
        types.append(geom)
        dims.append(d)
        frames.append(list(pos))
        quats.append(list(q))
    half = [[0.5 * v for v in d] if g == p.GEOM_BOX else [0.0, 0.0, 0.0] for g, d in zip(types, dims)]
    shape = p.createCollisionShapeArray(types, radii=[d[0] for d in dims], halfExtents=half,
                                        collisionFramePositions=frames, collisionFrameOrientations=quats,
                                        physicsClientId=client)
    body = p.createMultiBody(mass, shape, -1, [0.0, 0.0, height], [0.0, 0.0, 0.0, 1.0],
                             baseInertialFramePosition=np.asarray(com, float).tolist(), physicsClientId=client)
    src = p.getDynamicsInfo(kin.body, -1, physicsClientId=kin.client)
    p.changeDynamics(body, -1, localInertiaDiagonal=[float(inertia[k, k]) for k in range(3)],
                     lateralFriction=src[1], restitution=src[5], rollingFriction=src[6], spinningFriction=src[7],
                     physicsClientId=client)
    p.changeVisualShape(body, -1, rgbaColor=[1.0, 1.0, 1.0, 0.0], physicsClientId=client)
    return body

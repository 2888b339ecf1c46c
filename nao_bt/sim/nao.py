"""The simulated Nao: loads urdf/nao.urdf and walks it with NAOqi moveToward semantics."""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from nao_bt.sim._pybullet import pybullet as p

from nao_bt.conventions import MOVE_TOWARD_FULL_SPEED, MOVE_TOWARD_FULL_TURN_RATE
from nao_bt.errors import ConfigError
from nao_bt.sim.nao_kinematics import NaoKinematics, make_proxy
from nao_bt.types import Command, Odometry

#: Joints the gait animates (legs and shoulders), in the order Nao._gait computes them.
GAIT_JOINTS: tuple[str, ...] = (
    "LHipPitch", "LKneePitch", "LAnklePitch", "LHipRoll", "LAnkleRoll",
    "RHipPitch", "RKneePitch", "RAnklePitch", "RHipRoll", "RAnkleRoll",
    "LShoulderPitch", "RShoulderPitch",
)

#: Standing posture while walking, [rad] (bent knees as in NAOqi's walk; unlisted joints are 0).
STANCE: dict[str, float] = {
    "LHipPitch": -0.25, "LKneePitch": 0.50, "LAnklePitch": -0.25,
    "RHipPitch": -0.25, "RKneePitch": 0.50, "RAnklePitch": -0.25,
    "LShoulderPitch": 1.45, "LShoulderRoll": 0.04, "LElbowYaw": -1.40, "LElbowRoll": -0.60,
    "RShoulderPitch": 1.45, "RShoulderRoll": -0.04, "RElbowYaw": 1.40, "RElbowRoll": 0.60,
    "LHand": 0.3, "RHand": 0.3,
}

#: Arm posture while the hand holds an object, [rad] (forearm forward, object in front of the hip).
CARRY: dict[str, dict[str, float]] = {
    "r_gripper": {"RShoulderPitch": 0.95, "RShoulderRoll": -0.10, "RElbowYaw": 1.40, "RElbowRoll": 0.35,
                  "RHand": 0.0},
    "l_gripper": {"LShoulderPitch": 0.95, "LShoulderRoll": 0.10, "LElbowYaw": -1.40, "LElbowRoll": -0.35,
                  "LHand": 0.0},
}

@dataclass(frozen=True)
class WalkConfig:
    """Walk engine settings: speeds, limits, noise, gait and the base constraint.

    Attributes:
        max_forward_speed: speed at x = +-1, [m/s].
        max_lateral_speed: speed at y = +-1, [m/s].
        max_turn_rate: turn rate at theta = +-1, [rad/s].
        max_linear_accel: bound on the change of the walking velocity, [m/s^2].
        max_angular_accel: bound on the change of the turn rate, [rad/s^2].
        heading_drift: standard deviation of the yaw-rate disturbance while walking, [rad/s].
        speed_noise: standard deviation of the fractional speed error while walking, [1].
        noise_time_constant: correlation time of actuator and odometry noise, [s].
        odom_scale_noise: standard deviation of the per-run scale error of odometry
            distances and turns, [1].
        odom_noise: standard deviation of the time-correlated fractional odometry error, [1].
        odom_heading_drift: standard deviation of the per-run heading bias of odometry
            while walking, [rad/s].
        gait_frequency: full gait cycles (two steps) per second at any speed, [Hz].
        step_height_knee: extra knee bend of the swing leg at full activity, [rad].
        hip_swing: hip pitch amplitude at full forward speed, [rad].
        hip_roll_swing: hip roll amplitude at full lateral speed, [rad].
        arm_swing: shoulder pitch amplitude at full forward speed, [rad].
        leash_distance: most the commanded base position may lead the actual one, [m]
            (the lead is v dt / erp, 2 mm at full speed; the leash only bites if erp is tiny).
        leash_angle: most the commanded yaw may lead the actual one, [rad].
        solver_erp: PyBullet's global error reduction parameter (setPhysicsEngineParameter(erp=...),
            default 0.2); the base constraint closes this fraction of its error per step, so the
            commanded pose leads the actual one by v dt / erp, [1].
        max_force: bound on the base constraint's force along each axis, [N]; the robot's weight
            is carried separately (an upward force of m g on the torso every step), so this is
            all the robot can push with (15 N: a 10 kg box on friction 0.5 stays put).
        grasp_link: hand frame that holds grasped objects ("r_gripper" or "l_gripper").
    """

    max_forward_speed: float = MOVE_TOWARD_FULL_SPEED  # [m/s]
    max_lateral_speed: float = 0.05  # [m/s]
    max_turn_rate: float = MOVE_TOWARD_FULL_TURN_RATE  # [rad/s]
    max_linear_accel: float = 0.3  # [m/s^2]
    max_angular_accel: float = 2.0  # [rad/s^2]
    heading_drift: float = 0.02  # [rad/s]
    speed_noise: float = 0.03  # [1]
    noise_time_constant: float = 2.0  # [s]
    odom_scale_noise: float = 0.03  # [1]
    odom_noise: float = 0.02  # [1]
    odom_heading_drift: float = 0.01  # [rad/s]
    gait_frequency: float = 1.0  # [Hz]
    step_height_knee: float = 0.35  # [rad]
    hip_swing: float = 0.22  # [rad]
    hip_roll_swing: float = 0.08  # [rad]
    arm_swing: float = 0.25  # [rad]
    leash_distance: float = 0.015  # [m]
    leash_angle: float = 0.09  # [rad]
    solver_erp: float = 0.2  # [1]
    max_force: float = 15.0  # [N]
    grasp_link: str = "r_gripper"

    def __post_init__(self) -> None:
        positive = ("max_forward_speed", "max_lateral_speed", "max_turn_rate", "max_linear_accel",
                    "max_angular_accel", "noise_time_constant", "gait_frequency", "leash_distance",
                    "leash_angle", "solver_erp", "max_force")
        for name in positive:
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ConfigError(f"WalkConfig.{name}: expected a positive finite number, got {v!r}")
        non_negative = ("heading_drift", "speed_noise", "odom_scale_noise", "odom_noise",
                        "odom_heading_drift", "step_height_knee", "hip_swing", "hip_roll_swing", "arm_swing")
        for name in non_negative:
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ConfigError(f"WalkConfig.{name}: expected a non-negative finite number, got {v!r}")
        if self.grasp_link not in CARRY:
            raise ConfigError(f"WalkConfig.grasp_link: expected one of {sorted(CARRY)}, got {self.grasp_link!r}")


def _wrap(a: float) -> float:
    """Wrap an angle to [-pi, pi), [rad]."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def _yaw_quat(yaw: float) -> tuple[float, float, float, float]:
    """Quaternion xyzw of a rotation by yaw about +z."""
    return (0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw))


class Nao:
    """A Nao H25 on the floor, walked by a bounded-force base constraint with a procedural gait.

    Its physics is one rigid body in the world's client (the proxy, body_id): the torso's five
    collision shapes (urdf/README.md: all of the robot's collision shapes sit on the torso) with
    the whole robot's mass, centre of mass and inertia in the standing posture. The proxy is held by
    a fixed constraint to the world with a bounded force (15 N by default; an extra upward force
    carries the weight). Every step its target, the commanded pose, is set to the actual pose plus
    the lead that makes the constraint move the body at the moveToward velocity (v dt / erp: 2 mm
    and 0.7 deg at full speed), so walls and furniture stop the robot without being pushed, nothing
    winds up while it is blocked and nothing lurches when the way clears. The torso stays upright
    (yaw only) at a constant height. The gait (a sine on legs and shoulders, the rest holding the
    posture) is arithmetic every step; the articulated URDF model (NaoKinematics, in a client of its
    own that is never stepped) is posed with the torso pose and these joint angles only when a link
    is read (link_pose, link_aabbs, rendering), at most once per physics state.

    Attributes:
        body_id: PyBullet body id of the robot's rigid proxy in the world's client (what collides and
            what rays hit).
        kinematics: the articulated model (its own client; link frames, boxes and renders).
        config: the walk settings.
        holding: body id of the grasped object, or None.
        height: height of the torso frame above the floor, [m].
        mass: the robot's total mass, [kg].
        com: the proxy's centre of mass in the torso frame (the robot's in the standing posture), shape (3,), [m].
    """

    def __init__(self, client: int, urdf_path: Path, x: float, y: float, yaw: float,
                 config: WalkConfig, rng: np.random.Generator, floor_id: int | None = None) -> None:
        """Load the robot standing at (x, y) facing yaw.

        Args:
            client: PyBullet physics client id.
            urdf_path: path of urdf/nao.urdf.
            x: start position of the torso on the floor, [m].
            y: start position of the torso on the floor, [m].
            yaw: start heading, counter-clockwise from +X, [rad].
            config: walk settings.
            rng: the source of every random draw (actuator and odometry noise).
            floor_id: body id of the floor; the proxy's contacts with it are switched off (its lowest
                shape, the leg block, is 17 mm above the floor at the walking height, which the
                constraint holds; within PyBullet's contact margin the pair would still cost solver work).
        """
        urdf_path = Path(urdf_path)
        if not urdf_path.is_file():
            raise FileNotFoundError(f"{urdf_path}: robot URDF not found")
        if not all(math.isfinite(v) for v in (x, y, yaw)):
            raise ValueError(f"Nao start pose: expected finite x, y, yaw, got {(x, y, yaw)!r}")
        self.config = config
        self._c = client
        self._rng = rng
        self.kinematics = kin = NaoKinematics(urdf_path)
        self._finalizer = weakref.finalize(self, kin.close)
        self._link_index = kin.link_index
        self._revolute_names = kin.revolute_names
        self._gait_slots = [self._revolute_names.index(n) for n in GAIT_JOINTS]
        self._grasp_idx = self._link_index[config.grasp_link]
        self._posture: dict[str, float] = {n: STANCE.get(n, 0.0) for n in self._revolute_names}
        self._state = 0  # the joint angles' version (bumped by the gait and by posture changes)
        self._gait_key: object = None  # what the gait's angles were last computed from (None: recompute)
        self._link_poses: dict[int, tuple[np.ndarray, np.ndarray]] = {}  # link poses of the posed model
        self._apply_posture()
        self.height: float = self._stance_height()
        self.mass, com, inertia = kin.mass_properties(self._angles)
        self.com = com
        self._com = (float(com[0]), float(com[1]), float(com[2]))
        self.body_id: int = make_proxy(client, kin, self.mass, com, inertia, self.height)
        self._kin_state: object = None  # (proxy pose, joint version) the kinematic model was last posed in
        self._weight = 0.0  # upward force that carries the robot, [N]; refreshed from the gravity setting
        self._steps = 0

        if floor_id is not None:
            p.setCollisionFilterPair(floor_id, self.body_id, -1, -1, 0, physicsClientId=client)

        self._place(x, y, yaw)
        self._cid = p.createConstraint(self.body_id, -1, -1, -1, p.JOINT_FIXED, [0, 0, 0],
                                       parentFramePosition=[-self._com[0], -self._com[1], -self._com[2]],
                                       childFramePosition=[x, y, self.height],
                                       childFrameOrientation=_yaw_quat(yaw), physicsClientId=client)
        p.changeConstraint(self._cid, maxForce=config.max_force, physicsClientId=client)

        self._cmd = Command()
        self._v = [0.0, 0.0, 0.0]  # current walking velocity in the body frame: vx, vy [m/s], w [rad/s]
        self._target = [x, y, yaw]  # commanded pose
        self._phase = 0.0  # gait phase, [rad]
        self._noise = [0.0, 0.0, 0.0, 0.0, 0.0]  # OU states: speed, yaw rate, odom x, odom y, odom theta
        self._normals: list[list[float]] = []
        self._normal_i = 0
        self._ou_dt = -1.0
        self._ou_a = 0.0
        self._ou_b = 0.0
        s = rng.standard_normal(4)
        self._odom_scale = (1.0 + config.odom_scale_noise * float(s[0]), 1.0 + config.odom_scale_noise * float(s[1]),
                            1.0 + config.odom_scale_noise * float(s[2]))
        self._odom_bias = config.odom_heading_drift * float(s[3])  # [rad/s] while walking
        self._odom = [0.0, 0.0, 0.0]
        self._prev = (x, y, yaw)
        self.holding: int | None = None
        self._grip_q: tuple[float, ...] = (0.0, 0.0, 0.0, 1.0)  # held object's orientation, heading removed
        self._grip_offset = (0.0, 0.0, 0.0)  # the grasp frame in the torso frame while holding, [m]
        self._refresh_weight()

    # ---------------------------------------------------------------- setup helpers
    def _stance_height(self) -> float:
        """Torso height that puts the lower sole on the floor in the current posture, [m]."""
        kin = self.kinematics
        kin.set_pose(np.array([0.0, 0.0, 1.0]), (0.0, 0.0, 0.0, 1.0), self._angles)
        zl = kin.link_pose(self._link_index["l_sole"])[0][2]
        zr = kin.link_pose(self._link_index["r_sole"])[0][2]
        return float(1.0 - min(zl, zr))

    def _refresh_weight(self) -> None:
        """Read the world's gravity and set the upward force that carries the robot's weight."""
        g = p.getPhysicsEngineParameters(physicsClientId=self._c)["gravityAccelerationZ"]
        self._weight = -self.mass * float(g)

    def _apply_posture(self) -> None:
        """Take the posture as the base of every joint's angle and set the joints to it at once."""
        self._base_angles = [self._posture[n] for n in self._revolute_names]
        self._angles = [[a] for a in self._base_angles]  # the joint angles now (_gait rewrites its slots)
        self._stance = tuple(self._posture[n] for n in GAIT_JOINTS)  # the gait's base angles
        self._gait_key = None
        self._state += 1

    def _place(self, x: float, y: float, yaw: float) -> None:
        """Put the torso frame at (x, y, height) with heading yaw, at rest."""
        c, s = math.cos(yaw), math.sin(yaw)
        cx, cy, cz = self._com
        p.resetBasePositionAndOrientation(self.body_id, [x + c * cx - s * cy, y + s * cx + c * cy, self.height + cz],
                                          _yaw_quat(yaw), physicsClientId=self._c)
        p.resetBaseVelocity(self.body_id, [0, 0, 0], [0, 0, 0], physicsClientId=self._c)

    # ---------------------------------------------------------------- commands
    def move_toward(self, cmd: Command) -> None:
        """Set the walking command (NAOqi moveToward): fractions of the maximum speeds.

        Args:
            cmd: x forward, y leftward, theta counter-clockwise, each clipped to [-1, 1];
                non-finite components count as 0.
        """
        x, y, t = (float(v) if math.isfinite(float(v)) else 0.0 for v in (cmd.x, cmd.y, cmd.theta))
        self._cmd = Command(x, y, t).clipped()

    def step(self, dt: float) -> None:
        """Advance the walk engine by one physics step; call once before each p.stepSimulation.

        Updates the velocity (acceleration limits, actuator noise), the commanded pose and its
        leash, the base constraint, the weight-carrying force, the gait's joint angles (arithmetic:
        the kinematic model is posed only when read), a held object and the odometry.

        Args:
            dt: the physics time step, [s].
        """
        cfg = self.config
        if dt != self._ou_dt:
            self._ou_dt = dt
            self._ou_a = math.exp(-dt / cfg.noise_time_constant)
            self._ou_b = math.sqrt(1.0 - self._ou_a * self._ou_a)
        if self._normal_i >= len(self._normals):
            self._normals = self._rng.standard_normal((2048, 5)).tolist()  # drawn in blocks: cheaper
            self._normal_i = 0
        n = self._normals[self._normal_i]
        self._normal_i += 1
        a, b = self._ou_a, self._ou_b
        self._noise = z = [a * zk + b * nk for zk, nk in zip(self._noise, n)]

        self._steps += 1
        if self._steps % 240 == 0:
            self._refresh_weight()
        pos, q = p.getBasePositionAndOrientation(self.body_id, physicsClientId=self._c)
        qx, qy, qz, qw = q
        yaw = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
        c, s = math.cos(yaw), math.sin(yaw)
        cx, cy, _ = self._com
        x, y = pos[0] - (c * cx - s * cy), pos[1] - (s * cx + c * cy)  # as _floor_pose
        # the constraint only steers; this force carries the weight (cleared by every stepSimulation)
        p.applyExternalForce(self.body_id, -1, (0.0, 0.0, self._weight), pos, p.WORLD_FRAME,
                             physicsClientId=self._c)
        self._update_odometry(x, y, yaw, dt)

        # velocity command with actuator noise, then acceleration limits
        cmd = self._cmd
        walking = max(abs(cmd.x), abs(cmd.y), abs(cmd.theta)) > 0.0
        speed_gain = 1.0 + cfg.speed_noise * z[0] if walking else 1.0
        want = (cmd.x * cfg.max_forward_speed * speed_gain,
                cmd.y * cfg.max_lateral_speed * speed_gain,
                cmd.theta * cfg.max_turn_rate * speed_gain + (cfg.heading_drift * z[1] if walking else 0.0))
        v = self._v
        dv = cfg.max_linear_accel * dt
        dw = cfg.max_angular_accel * dt
        v[0] += min(max(want[0] - v[0], -dv), dv)
        v[1] += min(max(want[1] - v[1], -dv), dv)
        v[2] += min(max(want[2] - v[2], -dw), dw)

        # Commanded pose: the actual pose plus the lead that makes the constraint (which removes
        # the fraction erp of its error per step) move the body at v. It is re-anchored to the
        # actual pose every step, so nothing winds up while blocked; the leash caps the lead.
        k = dt / min(1.0, cfg.solver_erp)
        ex, ey = (c * v[0] - s * v[1]) * k, (s * v[0] + c * v[1]) * k
        d = math.hypot(ex, ey)
        if d > cfg.leash_distance:
            ex, ey = ex * cfg.leash_distance / d, ey * cfg.leash_distance / d
        eyaw = min(max(v[2] * k, -cfg.leash_angle), cfg.leash_angle)
        tx, ty, tyaw = x + ex, y + ey, _wrap(yaw + eyaw)
        self._target = [tx, ty, tyaw]
        p.changeConstraint(self._cid, [tx, ty, self.height], _yaw_quat(tyaw), maxForce=cfg.max_force,
                           physicsClientId=self._c)

        self._gait(v, dt)
        if self.holding is not None:
            self._carry()

    def _gait(self, v: list[float], dt: float) -> None:
        """Set every joint: the posture, with the sine gait on legs and shoulders for walking velocity v.

        The angles are a function of the speed fractions, the activity and the phase (and the posture):
        while those are unchanged (the robot standing) the joints keep their angles and version.
        """
        cfg = self.config
        fx = v[0] / cfg.max_forward_speed
        fy = v[1] / cfg.max_lateral_speed
        fw = v[2] / cfg.max_turn_rate
        act = min(1.0, max(abs(fx), abs(fy), abs(fw)))
        if act > 1e-3:
            self._phase = (self._phase + 2.0 * math.pi * cfg.gait_frequency * dt) % (2.0 * math.pi)
        key = (fx, fy, act, self._phase)
        if key == self._gait_key:
            return
        self._gait_key = key
        sp, cp = math.sin(self._phase), math.cos(self._phase)
        lhp, lkp, _, _, _, rhp, rkp, _, _, _, lsp, rsp = self._stance
        fxc = max(-1.0, min(1.0, fx))
        hip = cfg.hip_swing * fxc * sp
        lift = cfg.step_height_knee * act
        roll = cfg.hip_roll_swing * max(-1.0, min(1.0, fy)) * sp
        lk = lift * max(0.0, cp)
        rk = lift * max(0.0, -cp)
        lh = lhp - hip - 0.5 * lk
        rh = rhp + hip - 0.5 * rk
        lkn = lkp + lk
        rkn = rkp + rk
        arm = cfg.arm_swing * fxc * sp
        gait = (
            lh, lkn, -(lh + lkn), roll, -roll,
            rh, rkn, -(rh + rkn), roll, -roll,
            lsp + (arm if self.holding is None or cfg.grasp_link != "l_gripper" else 0.0),
            rsp - (arm if self.holding is None or cfg.grasp_link != "r_gripper" else 0.0),
        )
        angles = self._angles  # the posture's angles everywhere else (only these slots are ever rewritten)
        for slot, a in zip(self._gait_slots, gait):
            angles[slot][0] = a
        self._state += 1

    def _update_odometry(self, x: float, y: float, yaw: float, dt: float) -> None:
        """Dead-reckon the measured motion since the last step, with scale error, noise and drift."""
        cfg = self.config
        px, py, pyaw = self._prev
        self._prev = (x, y, yaw)
        dx, dy = x - px, y - py
        c, s = math.cos(pyaw), math.sin(pyaw)
        fwd = c * dx + s * dy  # displacement in the previous body frame
        lat = -s * dx + c * dy
        dth = _wrap(yaw - pyaw)
        z = self._noise
        sc = self._odom_scale
        fwd *= sc[0] * (1.0 + cfg.odom_noise * z[2])
        lat *= sc[1] * (1.0 + cfg.odom_noise * z[3])
        dth *= sc[2] * (1.0 + cfg.odom_noise * z[4])
        if self._cmd.x or self._cmd.y or self._cmd.theta:
            dth += self._odom_bias * dt
        o = self._odom
        c, s = math.cos(o[2]), math.sin(o[2])
        o[0] += c * fwd - s * lat
        o[1] += s * fwd + c * lat
        o[2] = _wrap(o[2] + dth)

    # ---------------------------------------------------------------- state
    def pose(self) -> tuple[float, float, float]:
        """Ground truth: the torso frame on the floor plane.

        Returns:
            x, y [m] and yaw [rad] (counter-clockwise from +X).
        """
        pos, q = p.getBasePositionAndOrientation(self.body_id, physicsClientId=self._c)
        return self._floor_pose(pos, q)

    def _floor_pose(self, pos: tuple[float, ...], q: tuple[float, ...]) -> tuple[float, float, float]:
        """Torso frame x, y [m] and yaw [rad] from the base centre of mass pose."""
        qx, qy, qz, qw = q
        yaw = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
        c, s = math.cos(yaw), math.sin(yaw)
        cx, cy, _ = self._com
        return (pos[0] - (c * cx - s * cy), pos[1] - (s * cx + c * cy), yaw)

    def velocity(self) -> tuple[float, float, float]:
        """Ground truth: the velocity of the torso's centre of mass over the floor.

        Returns:
            vx, vy in the world frame [m/s] and the yaw rate [rad/s].
        """
        lin, ang = p.getBaseVelocity(self.body_id, physicsClientId=self._c)
        return (float(lin[0]), float(lin[1]), float(ang[2]))

    def odometry(self) -> Odometry:
        """Dead-reckoned pose in the odometry frame (the start pose, or the last reset_odometry).

        Returns:
            Odometry with x forward and y leftward [m] and theta counter-clockwise [rad].
        """
        return Odometry(self._odom[0], self._odom[1], self._odom[2])

    def reset_odometry(self) -> None:
        """Start a new odometry frame at the current pose (for trial resets)."""
        self._odom = [0.0, 0.0, 0.0]
        self._prev = self.pose()

    def joint_positions(self) -> dict[str, float]:
        """Angles of the 26 revolute joints by Aldebaran name, [rad] (LHand/RHand: opening 0..1)."""
        return {n: float(a[0]) for n, a in zip(self._revolute_names, self._angles)}

    def link_index(self, name: str) -> int:
        """PyBullet link index of a link name ("torso" is the base, -1)."""
        try:
            return self._link_index[name]
        except KeyError:
            raise ValueError(f"Nao.link_index: unknown link {name!r}; known: {sorted(self._link_index)}") from None

    def link_pose(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """World pose of a link frame (the URDF link origin, not its centre of mass).

        Args:
            name: link name, e.g. "torso", "Head", "CameraTop", "US1", "r_gripper".

        Returns:
            position, shape (3,), [m]; orientation quaternion xyzw, shape (4,).
        """
        i = self.link_index(name)
        if i == -1:
            return self._torso_pose()
        self.sync_kinematics()
        hit = self._link_poses.get(i)
        if hit is None:
            hit = self._link_poses[i] = self.kinematics.link_pose(i)
        return hit[0].copy(), hit[1].copy()

    def link_aabbs(self) -> np.ndarray:
        """World-axis box of every link of the articulated model (torso first), shape (links, 2, 3), [m]."""
        self.sync_kinematics()
        return self.kinematics.aabbs()

    def sync_kinematics(self) -> None:
        """Pose the kinematic model like the robot now (torso pose and joint angles), unless it already is."""
        base = p.getBasePositionAndOrientation(self.body_id, physicsClientId=self._c)
        key = (base, self._state)
        if key != self._kin_state:
            pos, q = self._torso_pose()
            self.kinematics.set_pose(pos, tuple(q), self._angles)
            self._kin_state = key
            self._link_poses = {}

    def _torso_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """World pose of the torso frame from the proxy: position (3,) [m], quaternion xyzw (4,)."""
        pos, q = p.getBasePositionAndOrientation(self.body_id, physicsClientId=self._c)
        r = np.array(p.getMatrixFromQuaternion(q)).reshape(3, 3)
        return np.asarray(pos, dtype=float) - r @ self.com, np.asarray(q, dtype=float)

    def close(self) -> None:
        """Disconnect the kinematic model's client (idempotent; also done when the Nao is collected)."""
        self._finalizer()

    # ---------------------------------------------------------------- teleport and grasp
    def teleport(self, x: float, y: float, yaw: float) -> None:
        """Put the robot at a new pose at rest (kidnapping, trial resets).

        The commanded pose, velocity and leash restart at the new pose. Odometry is not told:
        it stays continuous, as a real robot carried elsewhere does not feel the move; call
        reset_odometry() to start a new frame. A held object moves with the hand.

        Args:
            x: torso position on the floor, [m].
            y: torso position on the floor, [m].
            yaw: heading, [rad].
        """
        if not all(math.isfinite(v) for v in (x, y, yaw)):
            raise ValueError(f"Nao.teleport: expected finite x, y, yaw, got {(x, y, yaw)!r}")
        self._place(x, y, yaw)
        self._v = [0.0, 0.0, 0.0]
        self._target = [x, y, _wrap(yaw)]
        self._prev = (x, y, _wrap(yaw))
        p.changeConstraint(self._cid, [x, y, self.height], _yaw_quat(yaw), maxForce=self.config.max_force,
                           physicsClientId=self._c)
        if self.holding is not None:
            self._carry()

    def attach(self, body_id: int) -> None:
        """Grasp an object: it follows the hand frame kinematically until detach().

        Every step puts the object's centre of mass at the hand frame (WalkConfig.grasp_link),
        turning it with the robot's heading but otherwise keeping the orientation it had when
        grasped (an upright bottle stays upright). Its contacts with the
        robot are off while held, and the holding arm takes a carry posture.

        Args:
            body_id: PyBullet body id of a movable (mass > 0) object.
        """
        if self.holding is not None:
            raise RuntimeError(f"Nao.attach: already holding body {self.holding}; detach() first")
        if body_id == self.body_id:
            raise ValueError("Nao.attach: the robot cannot grasp itself")
        try:
            mass = p.getDynamicsInfo(body_id, -1, physicsClientId=self._c)[0]
            _, q_obj = p.getBasePositionAndOrientation(body_id, physicsClientId=self._c)
        except p.error:
            raise ValueError(f"Nao.attach: no body with id {body_id}") from None
        if mass <= 0.0:
            raise ValueError(f"Nao.attach: body {body_id} is static (mass 0); only movable objects can be held")
        self._set_object_collisions(body_id, 0)
        self.holding = body_id
        self._posture.update(CARRY[self.config.grasp_link])
        self._apply_posture()
        self._grip_offset = self._grasp_offset()
        yaw = self.pose()[2]
        self._grip_q = p.multiplyTransforms([0, 0, 0], _yaw_quat(-yaw), [0, 0, 0], q_obj)[1]
        self._carry()

    def _grasp_offset(self) -> tuple[float, float, float]:
        """The grasp frame's position in the torso frame in the current posture, [m].

        While the hand holds, no joint between the torso and the grasp frame moves (the gait does not
        swing the holding arm), so this offset holds until detach().
        """
        self.sync_kinematics()
        pos, q = self._torso_pose()
        hand, _ = self.kinematics.link_pose(self._grasp_idx)
        r = np.array(p.getMatrixFromQuaternion(q)).reshape(3, 3)
        off = r.T @ (hand - pos)
        return (float(off[0]), float(off[1]), float(off[2]))

    def _carry(self) -> None:
        """Put the held object at the hand frame, at rest, turned with the robot's heading."""
        pos, q = p.getBasePositionAndOrientation(self.body_id, physicsClientId=self._c)
        qx, qy, qz, qw = q
        yaw = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
        c, s = math.cos(yaw), math.sin(yaw)
        ox, oy, oz = (a - b for a, b in zip(self._grip_offset, self._com))  # the hand relative to the proxy's COM
        hand = (pos[0] + c * ox - s * oy, pos[1] + s * ox + c * oy, pos[2] + oz)  # the torso stays upright
        q = p.multiplyTransforms([0, 0, 0], _yaw_quat(yaw), [0, 0, 0], self._grip_q)[1]
        p.resetBasePositionAndOrientation(self.holding, hand, q, physicsClientId=self._c)
        p.resetBaseVelocity(self.holding, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), physicsClientId=self._c)

    def detach(self) -> None:
        """Let go of the held object where it is (it falls under gravity); no-op if the hand is empty."""
        if self.holding is None:
            return
        self._set_object_collisions(self.holding, 1)
        self.holding = None
        for name in CARRY[self.config.grasp_link]:
            self._posture[name] = STANCE.get(name, 0.0)
        self._apply_posture()

    def _set_object_collisions(self, body_id: int, enable: int) -> None:
        """Switch contacts between an object and the robot's proxy on (1) or off (0)."""
        p.setCollisionFilterPair(self.body_id, body_id, -1, -1, enable, physicsClientId=self._c)

    def __repr__(self) -> str:
        x, y, yaw = self.pose()
        return (f"Nao(body_id={self.body_id}, pose=({x:.3f} m, {y:.3f} m, {math.degrees(yaw):.1f} deg), "
                f"cmd=({self._cmd.x:.2f}, {self._cmd.y:.2f}, {self._cmd.theta:.2f}), holding={self.holding})")

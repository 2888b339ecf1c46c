"""RunViewer: turns the run loop's Session into one VizFrame per tick for the live Viewer and the Recorder."""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from nao_bt.conventions import image_angle_to_yaw
from nao_bt.paths import NAO_URDF
from nao_bt.viz.frame import VizFrame, place_on_floor

#: The blackboard key of the navigation's last Plan (nao_bt.bt.blackboard.PLAN).
_PLAN_KEY = "plan"


def _finite_yaw(image_angle: float | None) -> float | None:
    """World yaw of an image angle, or None when it is missing or NaN."""
    if image_angle is None or not math.isfinite(image_angle):
        return None
    return float(image_angle_to_yaw(image_angle))


class RunViewer:
    """The run loop's viewer: ``update(session)`` every tick, ``close()`` at the end.

    It reads the simulator (ground truth, joints, objects; for drawing only) and the robot's state
    (tracker estimate, map, last plan, target, active leaf, sonars) from the Session, places every
    ceiling-image pixel on the floor with the world's ceiling camera (z = 0, as the run's trajectory
    log does) and hands the frame to a live Viewer and/or a Recorder. The map is re-placed, and its
    ``map_version`` bumped, only when its neurons, edges or weights changed.

    Attributes:
        viewer: the live Viewer, or None.
        recorder: the Recorder, or None.
        record_path: where close() writes the replay.
        plan_fresh_s: a Plan older than this is not drawn (navigation is not running), [s].
    """

    def __init__(self, world: Any, live: bool = True, record: str | Path | None = None, host: str = "127.0.0.1",
                 urdf_path: str | Path | None = NAO_URDF, out: TextIO | None = sys.stdout) -> None:
        from nao_bt.viz.record import Recorder
        from nao_bt.viz.viewer import Viewer

        self.world = world
        self.out = out
        self._to_floor = world.ceiling.pixel_to_floor
        self.record_path = None if record is None else Path(record)
        if self.record_path is not None and not self.record_path.parent.is_dir():
            from nao_bt.errors import ConfigError

            raise ConfigError(f"--record {self.record_path}: folder {self.record_path.parent} does not exist")
        self.viewer = Viewer(world.config, urdf_path, host=host, realtime=True, out=out) if live else None
        self.recorder = Recorder(world.config, urdf_path) if self.record_path is not None else None
        period = 1.0 / float(world.config.rates.control_hz)
        self.plan_fresh_s = 2.5 * period
        self._map_key: tuple[Any, ...] | None = None
        self._map_version = 0
        self._placed: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None
        self._closed = False

    # -- building the frame ----------------------------------------------------------------------

    def _place_map(self, smap: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
        """(floor xy, edges, weights c, kept neuron indices, old -> new index) of the map, re-placed on change."""
        if smap is None or getattr(smap, "n_neurons", 0) == 0:
            self._map_key, self._placed = None, None
            return None
        g = smap.graph
        pos = np.asarray(g.positions(), float)
        edges = np.asarray(g.edges(), np.int64).reshape(-1, 2)
        c = np.asarray(g.weights(), float).reshape(-1)
        key = (pos.shape, edges.shape, hash(pos.tobytes()), hash(edges.tobytes()), hash(c.tobytes()))
        if key != self._map_key:
            m = len(pos)
            xy, e, (kept,), (w,) = place_on_floor(pos, self._to_floor, edges, point_values=[np.arange(m)],
                                                  edge_values=[c])
            renumber = np.full(m, -1, np.int64)
            renumber[kept] = np.arange(len(kept))
            self._placed = (xy, e, w, kept, renumber)
            self._map_key = key
            self._map_version += 1
        return self._placed

    def _hyps(self, hyps: Any) -> tuple[np.ndarray | None, np.ndarray | None]:
        """Floor positions and weights of tracker hypotheses (None when there are none)."""
        if hyps is None or len(hyps) == 0:
            return None, None
        xy, _, (w,), _ = place_on_floor(hyps.positions, self._to_floor, point_values=[hyps.weights])
        return (xy, w) if len(xy) else (None, None)

    def frame(self, session: Any) -> VizFrame:
        """The VizFrame of the session's current tick."""
        world = session.world
        gt = world.ground_truth()
        obs, est = session.observation, session.estimate
        try:
            torso_z = float(world.nao.link_pose("torso")[0][2])
        except Exception:  # a stand-in world without link poses: stand the model on the floor
            torso_z = None
        fields: dict[str, Any] = dict(
            t=float(world.t), robot_pose=(gt.robot_x, gt.robot_y, gt.robot_yaw), robot_z=torso_z,
            robot_joints=world.nao.joint_positions(), object_positions=dict(gt.objects),
            active_leaf=session.io.active_leaf or None,
        )
        if math.isfinite(gt.person_x) and math.isfinite(gt.person_y):
            yaw = gt.person_yaw if math.isfinite(gt.person_yaw) else 0.0
            fields["person_pose"] = (gt.person_x, gt.person_y, yaw)
        if math.isfinite(gt.distractor_x) and math.isfinite(gt.distractor_y):
            fields["distractor_pose"] = (gt.distractor_x, gt.distractor_y)
        if obs is not None:
            fields["sonar_m"] = np.asarray(obs.sonar_m, float)
        if est is not None:
            fields["robot_hyps"], fields["robot_hyp_weights"] = self._hyps(est.robot)
            fields["person_hyps"], fields["person_hyp_weights"] = self._hyps(est.person)
            fields["robot_heading_estimate"] = _finite_yaw(est.robot_orientation)
        placed = self._place_map(session.map)
        if placed is not None:
            xy, e, w, kept, renumber = placed
            fields.update(map_nodes_xy=xy, map_edges=e, map_weights=w, map_version=self._map_version)
            m = len(renumber)
            plan = self._plan(session)
            if plan is not None and abs(float(plan.t) - float(world.t)) <= self.plan_fresh_s:
                if len(plan.reward) == m:
                    fields["reward"] = np.asarray(plan.reward, float)[kept]
                fields["dnf_u"] = np.asarray(plan.u, float)
                fields["desired_heading"] = _finite_yaw(float(plan.desired_orientation))
            target = session.io.target
            if target is not None and 0 <= int(target.node) < m and renumber[int(target.node)] >= 0:
                fields["targets"] = np.array([renumber[int(target.node)]])
        return VizFrame(**fields)

    @staticmethod
    def _plan(session: Any) -> Any:
        client = getattr(session.io, "client", None)
        if client is None or not client.exists(_PLAN_KEY):
            return None
        return client.get(_PLAN_KEY)

    # -- the run loop's calls --------------------------------------------------------------------

    def update(self, session: Any) -> None:
        """Draw the session's tick (called by nao_bt.experiment.session.Session.tick)."""
        frame = self.frame(session)
        if self.viewer is not None:
            self.viewer.update(frame)
        if self.recorder is not None:
            self.recorder.update(frame)

    def close(self) -> None:
        """Write the replay (if recording) and stop the live viewer (idempotent)."""
        if self._closed:
            return
        self._closed = True
        try:
            if self.recorder is not None and self.record_path is not None:
                size = self.recorder.save(self.record_path)
                if self.out is not None:
                    print(f"replay written to {self.record_path} ({size / 1e6:.1f} MB)", file=self.out, flush=True)
        finally:
            if self.viewer is not None:
                self.viewer.close()

    def __repr__(self) -> str:
        return (f"RunViewer(live={self.viewer is not None}, record={self.record_path}, "
                f"map_version={self._map_version})")

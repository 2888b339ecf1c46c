"""Replay: record sampled frames as a meshcat animation and save one self-contained HTML file (no server needed)."""

from __future__ import annotations

import base64
import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import umsgpack
from meshcat.geometry import Object

from nao_bt.errors import ConfigError
from nao_bt.io import atomic_write_text
from nao_bt.paths import NAO_URDF
from nao_bt.viz.canvas import Canvas, lower_object, move_command, prop_command
from nao_bt.viz.frame import VizFrame
from nao_bt.viz.map_layer import MapStyle
from nao_bt.viz.painter import Painter, PainterStyle
from nao_bt.viz.scene import RobotModel

#: meshcat's bundled browser viewer (inlined into the replay so it opens offline).
_VIEWER_JS = Path(__import__("meshcat").__file__).parent / "viewer" / "dist" / "main.min.js"


def _f32(values: list[float] | np.ndarray) -> umsgpack.Ext:
    """A float32 typed array as the browser viewer's msgpack decoder expects (ext type 0x17)."""
    return umsgpack.Ext(0x17, np.asarray(values, np.float32).tobytes())


class TokenBucket:
    """A byte budget that refills at a steady rate: limits how much map a replay stores per minute.

    Attributes:
        rate: bytes added per second, [B/s].
        burst: the most bytes that can be saved up, [B].
        used: bytes spent so far, [B].
    """

    def __init__(self, rate: float, burst: float) -> None:
        self.rate = float(rate)
        self.burst = float(burst)
        self.used = 0
        self._tokens = float(burst)
        self._clock: float | None = None

    def take(self, nbytes: int, clock: float) -> bool:
        """Spend ``nbytes`` at time ``clock`` [s] if that many have accumulated; return whether it did."""
        if self._clock is not None:
            self._tokens = min(self.burst, self._tokens + self.rate * max(0.0, clock - self._clock))
        self._clock = clock
        if nbytes > self._tokens:
            return False
        self._tokens -= nbytes
        self.used += nbytes
        return True

    def __repr__(self) -> str:
        return f"TokenBucket(rate={self.rate:.0f} B/s, burst={self.burst:.0f} B, used={self.used} B)"


class _Track:
    """Keyframes of one animated property; repeated values are dropped, with a hold key before the next change."""

    def __init__(self, name: str, jstype: str, start: Any = None) -> None:
        self.name = name
        self.jstype = jstype
        self.times: list[float] = []
        self.values: list[Any] = []
        self._last: Any = start
        self._held_since: float | None = None
        if start is not None:
            self.times.append(0.0)
            self.values.append(start)

    def add(self, t: float, value: Any, previous_t: float) -> None:
        """Key ``value`` at time ``t`` [s] (``previous_t``: time of the previous sampled frame, [s])."""
        if self._last is not None and _same(self._last, value):
            return
        if self.times and self.jstype != "boolean" and self.times[-1] < previous_t < t:
            self.times.append(previous_t)  # hold the old value until just before the change
            self.values.append(self._last)
        self.times.append(t)
        self.values.append(value)
        self._last = value

    def lower(self) -> dict[str, Any]:
        """The three.js KeyframeTrack JSON (float32 arrays for vectors, a plain list for booleans)."""
        if self.jstype == "boolean":
            return {"name": "." + self.name, "type": "boolean", "times": list(self.times),
                    "values": [bool(v) for v in self.values]}
        flat = np.asarray(self.values, np.float32).ravel()
        return {"name": "." + self.name, "type": self.jstype, "times": _f32(self.times), "values": _f32(flat)}


def _same(a: Any, b: Any) -> bool:
    """Equal booleans, or float tuples within 1e-5 of each other."""
    if isinstance(a, bool) or isinstance(b, bool):
        return a == b
    return all(abs(x - y) < 1e-5 for x, y in zip(a, b))


def decompose(matrices: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Positions, quaternions (x, y, z, w) and scales of 4x4 transforms (rotation times positive scale).

    Args:
        matrices: shape (n, 4, 4).

    Returns:
        (positions (n, 3) [m], quaternions (n, 4), scales (n, 3)).
    """
    m = np.asarray(matrices, float).reshape(-1, 4, 4)
    scale = np.linalg.norm(m[:, :3, :3], axis=1)
    r = m[:, :3, :3] / np.where(scale > 1e-12, scale, 1.0)[:, None, :]
    tr = r[:, 0, 0] + r[:, 1, 1] + r[:, 2, 2]
    cand = np.stack([tr, r[:, 0, 0], r[:, 1, 1], r[:, 2, 2]], axis=1)
    case = np.argmax(cand, axis=1)  # Shepperd: divide by the largest component
    q = np.empty((len(m), 4))
    for k in range(4):
        sel = case == k
        if not sel.any():
            continue
        rr = r[sel]
        if k == 0:
            w = np.sqrt(1.0 + tr[sel]) / 2.0
            q[sel] = np.stack([(rr[:, 2, 1] - rr[:, 1, 2]) / (4 * w), (rr[:, 0, 2] - rr[:, 2, 0]) / (4 * w),
                               (rr[:, 1, 0] - rr[:, 0, 1]) / (4 * w), w], axis=1)
        else:
            i = k - 1
            j, l = (i + 1) % 3, (i + 2) % 3
            v = np.sqrt(np.maximum(0.0, 1.0 + rr[:, i, i] - rr[:, j, j] - rr[:, l, l])) / 2.0
            out = np.empty((int(sel.sum()), 4))
            out[:, i] = v
            out[:, j] = (rr[:, j, i] + rr[:, i, j]) / (4 * v)
            out[:, l] = (rr[:, l, i] + rr[:, i, l]) / (4 * v)
            out[:, 3] = (rr[:, l, j] - rr[:, j, l]) / (4 * v)
            q[sel] = out
    q *= np.where(q[:, 3:4] < 0, -1.0, 1.0)  # one sign convention keeps interpolation short
    return m[:, :3, 3].copy(), q, scale


def _decompose(m: np.ndarray) -> tuple[list[float], list[float], list[float]]:
    """decompose() of one 4x4 transform, as lists."""
    pos, quat, scale = decompose(m[None])
    return pos[0].tolist(), quat[0].tolist(), scale[0].tolist()


class RecordCanvas(Canvas):
    """Collects a static scene plus an animation: what happens after the first frame becomes keyframes.

    Before the first ``begin`` everything is static. After it, ``move`` and ``show`` become keyframes
    (times relative to the first frame), and every ``put`` adds a new version ``<path>/v<k>`` that is
    shown from that time and hides the previous version, so replaced objects (a grown map, new
    trajectory chunks) appear in the replay when they appeared in the run.

    Attributes:
        t0: time of the first frame, [s] (None before it).
    """

    def __init__(self) -> None:
        super().__init__()
        self._objects: dict[str, dict[str, Any]] = {}
        self._transforms: dict[str, np.ndarray] = {}
        self._props: dict[tuple[str, str], Any] = {}
        self._versions: dict[str, int] = {}
        self._tracks: dict[str, dict[str, _Track]] = {}
        self.t0: float | None = None
        self._prev = 0.0
        self._now = 0.0
        self._pending_paths: list[str] = []
        self._pending_mats: list[np.ndarray] = []

    def begin(self, t: float) -> None:
        self._flush_moves()
        super().begin(t)
        if self.t0 is None:
            self.t0 = float(t)
        self._prev = self._now
        self._now = float(t) - self.t0

    @property
    def duration(self) -> float:
        """Time from the first to the last frame, [s]."""
        return self._now

    def _track(self, path: str, name: str, jstype: str, start: Any) -> _Track:
        tracks = self._tracks.setdefault(path, {})
        if name not in tracks:
            tracks[name] = _Track(name, jstype, start if self._now > 0 else None)
        return tracks[name]

    def _put(self, path: str, obj: Object) -> None:
        if self.t0 is None:
            self._objects[path] = lower_object(obj)
            return
        k = self._versions.get(path, 0)
        self._objects[f"{path}/v{k}"] = lower_object(obj)
        self._track(f"{path}/v{k}", "visible", "boolean", False).add(self._now, True, self._prev)
        if k > 0:
            self._track(f"{path}/v{k - 1}", "visible", "boolean", True).add(self._now, False, self._prev)
        self._versions[path] = k + 1

    def _move(self, path: str, matrix: np.ndarray) -> None:
        self._move_many([path], np.asarray(matrix, float)[None])

    def _move_many(self, paths: list[str], matrices: np.ndarray) -> None:
        if self.t0 is None:
            for path, m in zip(paths, matrices):
                self._transforms[path] = m.copy()
            return
        self._pending_paths.extend(paths)
        self._pending_mats.append(np.asarray(matrices, float).reshape(-1, 4, 4))

    def _flush_moves(self) -> None:
        """Turn the moves of the current frame into keyframes (decomposed all at once)."""
        if not self._pending_paths:
            return
        paths, matrices = self._pending_paths, np.concatenate(self._pending_mats)
        self._pending_paths, self._pending_mats = [], []
        pos, quat, scale = (a.tolist() for a in decompose(matrices))
        for i, path in enumerate(paths):
            tracks = self._tracks.get(path)
            if tracks is None or "position" not in tracks:
                start = self._transforms.get(path)
                if start is not None:
                    p0, q0, s0 = _decompose(start)
                else:
                    p0, q0, s0 = pos[i], quat[i], scale[i]
                self._track(path, "position", "vector3", p0)
                self._track(path, "quaternion", "quaternion", q0)
                self._track(path, "scale", "vector3", s0)
                tracks = self._tracks[path]
            tracks["position"].add(self._now, pos[i], self._prev)
            tracks["quaternion"].add(self._now, quat[i], self._prev)
            tracks["scale"].add(self._now, scale[i], self._prev)
            if self._now == 0.0 or path not in self._transforms:
                self._transforms[path] = matrices[i].copy()

    def _show(self, path: str, visible: bool) -> None:
        if self.t0 is None:
            self._props[(path, "visible")] = visible
            return
        start = self._props.get((path, "visible"), True)
        self._track(path, "visible", "boolean", start).add(self._now, visible, self._prev)
        if self._now == 0.0:
            self._props[(path, "visible")] = visible

    def _prop(self, path: str, key: str, value: Any) -> None:
        self._props[(path, key)] = value

    def commands(self) -> list[dict[str, Any]]:
        """The meshcat commands that rebuild the scene and start the animation, in order."""
        self._flush_moves()
        cmds: list[dict[str, Any]] = []
        for path, obj in self._objects.items():
            cmds.append({"type": "set_object", "object": obj, "path": path})
        for (path, key), value in self._props.items():
            cmds.append(prop_command(path, key, value))
        for path, m in self._transforms.items():
            cmds.append(move_command(path, m))
        anims = []
        for path, tracks in self._tracks.items():
            lowered = [tr.lower() for tr in tracks.values() if len(tr.times) > 1 or tr.jstype == "boolean"]
            if lowered:
                anims.append({"path": path, "clip": {"fps": 1.0, "name": "default", "tracks": lowered}})
        if anims:
            cmds.append({"type": "set_animation", "animations": anims,
                         "options": {"play": True, "repetitions": 1}, "path": ""})
        return cmds

    def html(self, title: str = "nao_bt replay") -> str:
        """A self-contained page: meshcat's viewer script inlined and every command as base64 data."""
        js = _VIEWER_JS.read_text(encoding="utf-8")
        blobs = [base64.b64encode(umsgpack.packb(c, force_float_precision="single")).decode("ascii")
                 for c in self.commands()]
        self.n_bytes = sum(len(b) for b in blobs)
        data = ",\n".join(f'"{b}"' for b in blobs)
        safe_title = title.replace("<", "&lt;").replace(">", "&gt;")
        return f"""<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>{safe_title}</title>
<style>body {{ margin: 0; }} #meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}</style>
</head>
<body>
<div id="meshcat-pane"></div>
<script>
{js}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
var commands = [
{data}
];
for (var i = 0; i < commands.length; i++) {{
  var bin = atob(commands[i]);
  var bytes = new Uint8Array(bin.length);
  for (var j = 0; j < bin.length; j++) bytes[j] = bin.charCodeAt(j);
  viewer.handle_command_bytearray(bytes);
  commands[i] = null;
}}
</script>
</body>
</html>
"""

    def __repr__(self) -> str:
        return (f"RecordCanvas({len(self._objects)} objects, {len(self._tracks)} animated paths, "
                f"{self.duration:.1f} s)")


def record_style(base: PainterStyle | None = None) -> PainterStyle:
    """The live style with replay-sized throttles: map at most every 2 s, hypotheses every 0.5 s, trails every 2 s."""
    base = base or PainterStyle()
    m: MapStyle = replace(base.map, min_period_s=max(base.map.min_period_s, 2.0),
                          hyp_period_s=max(base.map.hyp_period_s, 0.5), max_hyps=min(base.map.max_hyps, 100))
    return replace(base, map=m, traj_chunk_s=max(base.traj_chunk_s, 2.0))


@dataclass(frozen=True)
class RecorderConfig:
    """How a replay is sampled and how big it may grow.

    Attributes:
        sample_hz: frames kept per simulated second, [Hz] (10 Hz shows the gait without aliasing).
        map_bytes_per_s: steady budget for map snapshots, [B/s] (35 MB per 5 minutes).
        map_burst_bytes: map bytes that may be spent at once, [B].
        style: drawing settings (record_style() of the live ones by default).
    """

    sample_hz: float = 10.0  # [Hz]
    map_bytes_per_s: float = 35e6 / 300.0  # [B/s]
    map_burst_bytes: float = 3e6  # [B]
    style: PainterStyle = field(default_factory=record_style)


class Recorder:
    """Records a run for offline replay: call ``update(frame)`` every tick, then ``save(path)``.

    Frames are sampled at ``config.sample_hz`` (simulated time); the map is stored only when it
    changed, at most every 2 s and within a byte budget, so a 5-minute run stays well under 50 MB.

    Attributes:
        canvas: the recording canvas.
        painter: the painter drawing onto it.
        config: sampling and budget settings.
        samples: frames recorded.
    """

    def __init__(self, world: Any = None, urdf_path: str | Path | None = NAO_URDF,
                 config: RecorderConfig | None = None) -> None:
        self.config = config or RecorderConfig()
        if self.config.sample_hz <= 0:
            raise ConfigError(f"Recorder sample_hz: expected a positive rate, got {self.config.sample_hz}")
        self.canvas = RecordCanvas()
        robot = RobotModel(urdf_path) if urdf_path is not None else None
        self.budget = TokenBucket(self.config.map_bytes_per_s, self.config.map_burst_bytes)
        self.painter = Painter(self.canvas, world, robot, self.config.style, map_budget=self.budget)
        self.painter.setup()
        self.samples = 0
        self._last_t = -math.inf
        self._last_frame: VizFrame | None = None
        self._pending: VizFrame | None = None

    def update(self, frame: VizFrame) -> None:
        """Offer one tick's frame; it is recorded if a sample is due."""
        self._pending = frame
        if frame.t - self._last_t < 1.0 / self.config.sample_hz - 1e-9:
            return
        self._draw(frame, force=False)

    def _draw(self, frame: VizFrame, force: bool) -> None:
        self.painter.draw(frame, frame.t, force=force)
        self._last_t = frame.t
        self._last_frame = frame
        self._pending = None
        self.samples += 1

    def html(self, title: str = "nao_bt replay") -> str:
        """The replay page of everything recorded so far (the newest frame is drawn in full first)."""
        last = self._pending or self._last_frame
        if last is not None:
            self._draw(last, force=True)
        return self.canvas.html(title)

    def save(self, path: str | Path, title: str | None = None) -> int:
        """Write the replay atomically (a temporary file renamed into place).

        Args:
            path: the .html file to write.
            title: page title (the file name by default).

        Returns:
            The file's size, [bytes].

        Raises:
            ConfigError: the folder does not exist.
        """
        path = Path(path)
        if not path.parent.is_dir():
            raise ConfigError(f"{path}: folder {path.parent} does not exist")
        text = self.html(title or path.stem)
        atomic_write_text(path, text)
        return len(text.encode("utf-8"))

    def __repr__(self) -> str:
        return f"Recorder({self.samples} samples, {self.canvas!r}, {self.budget!r})"

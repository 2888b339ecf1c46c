"""Canvases: where the layers draw (a live meshcat server, an in-memory scene, or a replay recorder).

A canvas takes four kinds of drawing command on scene paths: ``put`` an object (replacing what was
there), ``move`` a path (4x4 transform), ``show`` or hide a path, and set a static ``prop``erty
(camera, background). Moves and shows that repeat the last value sent are dropped here, so the
layers can simply say what they want every tick and only changes travel.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import umsgpack
from meshcat.geometry import Object

#: Scene root of meshcat's Visualizer; relative paths are placed under it.
ROOT: str = "/meshcat"
#: Transforms closer than this to the last one sent (max abs difference of entries) are not sent again.
MOVE_TOLERANCE: float = 1e-5


def full_path(path: str) -> str:
    """The absolute scene path: a path starting with '/' is kept, others go under /meshcat.

    Args:
        path: e.g. ``"robot/links/torso"`` or ``"/Cameras/default"``.

    Returns:
        e.g. ``"/meshcat/robot/links/torso"``.
    """
    if path.startswith("/"):
        return "/" + "/".join(p for p in path.split("/") if p)
    return ROOT + "/" + "/".join(p for p in path.split("/") if p)


def lower_object(obj: Object) -> dict[str, Any]:
    """meshcat's JSON-like form of a scene object (geometry, material, textures)."""
    return obj.lower()


class Canvas:
    """Base class: deduplicates moves and shows, and counts what was sent.

    Attributes:
        t: time of the frame being drawn, [s] (set by :meth:`begin`).
        n_commands: commands that passed deduplication.
        n_bytes: encoded size of those commands, [bytes] (where the subclass encodes).
    """

    def __init__(self) -> None:
        self.t: float = 0.0
        self.n_commands: int = 0
        self.n_bytes: int = 0
        self._last_matrix: dict[str, np.ndarray] = {}
        self._last_visible: dict[str, bool] = {}

    def begin(self, t: float) -> None:
        """Start drawing the frame of time ``t``, [s]."""
        self.t = float(t)

    def put(self, path: str, obj: Object) -> None:
        """Place ``obj`` at ``path``, replacing the object there (children and transform stay)."""
        self.n_commands += 1
        self._put(full_path(path), obj)

    def move(self, path: str, matrix: np.ndarray) -> None:
        """Set the transform of ``path`` relative to its parent, a 4x4 homogeneous matrix (metres)."""
        p = full_path(path)
        m = np.asarray(matrix, dtype=float)
        last = self._last_matrix.get(p)
        if last is not None and float(np.abs(last - m).max()) < MOVE_TOLERANCE:
            return
        self._last_matrix[p] = m.copy()
        self.n_commands += 1
        self._move(p, m)

    def show(self, path: str, visible: bool) -> None:
        """Show or hide ``path`` and everything under it."""
        p = full_path(path)
        if self._last_visible.get(p) == bool(visible):
            return
        self._last_visible[p] = bool(visible)
        self.n_commands += 1
        self._show(p, bool(visible))

    def prop(self, path: str, key: str, value: Any) -> None:
        """Set a property of the scene node at ``path`` (camera position, background colour...)."""
        self.n_commands += 1
        self._prop(full_path(path), key, value)

    @property
    def busy(self) -> bool:
        """True when the receiver is behind and the next frame should be skipped."""
        return False

    # Subclasses implement these four.
    def _put(self, path: str, obj: Object) -> None:
        raise NotImplementedError

    def _move(self, path: str, matrix: np.ndarray) -> None:
        raise NotImplementedError

    def _show(self, path: str, visible: bool) -> None:
        raise NotImplementedError

    def _prop(self, path: str, key: str, value: Any) -> None:
        raise NotImplementedError


def encode_command(cmd: dict[str, Any]) -> bytes:
    """msgpack bytes of a meshcat command, as the browser viewer decodes them."""
    return umsgpack.packb(cmd)


def put_command(path: str, obj: Object) -> dict[str, Any]:
    """A meshcat ``set_object`` command."""
    return {"type": "set_object", "object": lower_object(obj), "path": path}


def move_command(path: str, matrix: np.ndarray) -> dict[str, Any]:
    """A meshcat ``set_transform`` command (column-major 4x4 matrix)."""
    return {"type": "set_transform", "path": path, "matrix": np.asarray(matrix, dtype=float).T.ravel().tolist()}


def prop_command(path: str, key: str, value: Any) -> dict[str, Any]:
    """A meshcat ``set_property`` command."""
    return {"type": "set_property", "path": path, "property": key, "value": value}


class MemoryCanvas(Canvas):
    """Keeps the scene in memory: what a browser would show now, plus the log of commands.

    Used by tests and benchmarks to see exactly what the layers send, without a server.

    Attributes:
        objects: path -> lowered object (meshcat's dict form) of every object put.
        transforms: path -> last 4x4 matrix.
        visible: path -> last visibility.
        props: (path, key) -> value.
        log: every command as (kind, path) in order.
    """

    def __init__(self, encode: bool = False) -> None:
        super().__init__()
        self.objects: dict[str, dict[str, Any]] = {}
        self.transforms: dict[str, np.ndarray] = {}
        self.visible: dict[str, bool] = {}
        self.props: dict[tuple[str, str], Any] = {}
        self.log: list[tuple[str, str]] = []
        self._encode = encode

    def _count(self, cmd: dict[str, Any]) -> None:
        if self._encode:
            self.n_bytes += len(encode_command(cmd))

    def _put(self, path: str, obj: Object) -> None:
        lowered = lower_object(obj)
        self.objects[path] = lowered
        self.log.append(("put", path))
        self._count({"type": "set_object", "object": lowered, "path": path})

    def _move(self, path: str, matrix: np.ndarray) -> None:
        self.transforms[path] = matrix.copy()
        self.log.append(("move", path))
        self._count(move_command(path, matrix))

    def _show(self, path: str, visible: bool) -> None:
        self.visible[path] = visible
        self.log.append(("show", path))
        self._count(prop_command(path, "visible", visible))

    def _prop(self, path: str, key: str, value: Any) -> None:
        self.props[(path, key)] = value
        self.log.append(("prop", path))
        self._count(prop_command(path, key, value))

    def paths(self) -> set[str]:
        """Every path that holds an object or a transform."""
        return set(self.objects) | set(self.transforms)

    def __repr__(self) -> str:
        return f"MemoryCanvas({len(self.objects)} objects, {len(self.transforms)} transforms, {self.n_commands} commands)"


class ZmqCanvas(Canvas):
    """Sends commands to a meshcat server without waiting for each reply (a pipelined DEALER socket).

    meshcat's own Visualizer waits for every reply (about 0.2 ms a command here); this canvas
    sends back to back and collects the replies later, and reports :attr:`busy` when more than
    ``max_pending`` are outstanding, so a slow browser or server never stalls the simulation.

    Attributes:
        zmq_url: the server's ZeroMQ address.
        max_pending: outstanding replies above which :attr:`busy` is True.
        pending: replies not yet received.
    """

    def __init__(self, zmq_url: str, max_pending: int = 2000) -> None:
        super().__init__()
        import zmq

        self._zmq = zmq
        self.zmq_url = zmq_url
        self.max_pending = max_pending
        self.pending = 0
        self._ctx = zmq.Context.instance()
        self._sock = self._ctx.socket(zmq.DEALER)
        self._sock.setsockopt(zmq.LINGER, 0)
        self._sock.setsockopt(zmq.SNDHWM, 0)
        self._sock.connect(zmq_url)

    def _send(self, cmd: dict[str, Any]) -> None:
        data = encode_command(cmd)
        self.n_bytes += len(data)
        self._sock.send_multipart([b"", cmd["type"].encode(), cmd["path"].encode(), data])
        self.pending += 1
        if self.pending > 64:
            self.drain()

    def drain(self) -> int:
        """Collect the replies that have arrived, without waiting.

        Returns:
            Replies still outstanding.
        """
        zmq = self._zmq
        while self.pending:
            try:
                self._sock.recv_multipart(flags=zmq.NOBLOCK)
            except zmq.Again:
                break
            self.pending -= 1
        return self.pending

    def flush(self, timeout_s: float = 10.0) -> bool:
        """Wait until the server has answered every command sent.

        Args:
            timeout_s: longest wait, [s].

        Returns:
            True if every reply arrived in time.
        """
        poller = self._zmq.Poller()
        poller.register(self._sock, self._zmq.POLLIN)
        import time

        deadline = time.monotonic() + timeout_s
        while self.drain():
            left = deadline - time.monotonic()
            if left <= 0:
                return False
            poller.poll(timeout=int(left * 1000) + 1)
        return True

    def request(self, what: bytes, timeout_s: float = 10.0) -> bytes:
        """Send a one-frame request (``b"get_scene"``, ``b"url"``) after the pending commands; return the reply.

        Raises:
            TimeoutError: the server did not answer in time.
        """
        if not self.flush(timeout_s):
            raise TimeoutError(f"meshcat server at {self.zmq_url} did not answer within {timeout_s} s")
        self._sock.send_multipart([b"", what])
        if not self._sock.poll(int(timeout_s * 1000), self._zmq.POLLIN):
            raise TimeoutError(f"meshcat server at {self.zmq_url} did not answer {what!r} within {timeout_s} s")
        return self._sock.recv_multipart()[-1]

    @property
    def busy(self) -> bool:
        return self.drain() > self.max_pending

    def close(self) -> None:
        """Close the socket (pending commands are dropped)."""
        self._sock.close(linger=0)

    def _put(self, path: str, obj: Object) -> None:
        self._send(put_command(path, obj))

    def _move(self, path: str, matrix: np.ndarray) -> None:
        self._send(move_command(path, matrix))

    def _show(self, path: str, visible: bool) -> None:
        self._send(prop_command(path, "visible", visible))

    def _prop(self, path: str, key: str, value: Any) -> None:
        self._send(prop_command(path, key, value))

    def __repr__(self) -> str:
        return f"ZmqCanvas({self.zmq_url!r}, {self.n_commands} commands, {self.pending} pending)"

"""Canvases: where the layers draw (a live meshcat server, an in-memory scene, or a replay recorder).

A canvas takes four kinds of drawing command on scene paths: ``put`` an object (replacing what was
there), ``move`` a path (4x4 transform), ``show`` or hide a path, and set a static ``prop``erty
(camera, background). Moves and shows that repeat the last value sent are dropped here, so the
layers can simply say what they want every tick and only changes travel.
"""

from __future__ import annotations

import struct
from typing import Any

import numpy as np
import umsgpack
from meshcat.geometry import Object

#: Scene root of meshcat's Visualizer; relative paths are placed under it.
ROOT: str = "/meshcat"
#: Transforms closer than this to the last one sent (max abs difference of entries) are not sent again.
MOVE_TOLERANCE: float = 1e-5


_FULL: dict[str, str] = {}


def full_path(path: str) -> str:
    """The absolute scene path: a path starting with '/' is kept, others go under /meshcat.

    Args:
        path: e.g. ``"robot/links/torso"`` or ``"/Cameras/default"``.

    Returns:
        e.g. ``"/meshcat/robot/links/torso"``.
    """
    full = _FULL.get(path)
    if full is None:
        full = _FULL[path] = _full_path(path)
    return full


def _full_path(path: str) -> str:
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
        self._last_batch: dict[tuple[str, ...], np.ndarray] = {}
        self._batch_paths: dict[tuple[str, ...], list[str]] = {}
        self._last_visible: dict[str, bool] = {}

    def begin(self, t: float) -> None:
        """Start drawing the frame of time ``t``, [s]."""
        self.t = float(t)

    def end(self) -> None:
        """The frame is complete (a canvas may send what it collected)."""

    def put(self, path: str, obj: Object) -> None:
        """Place ``obj`` at ``path``, replacing the object there (children and transform stay)."""
        self.n_commands += 1
        self._put(full_path(path), obj)

    def move(self, path: str, matrix: np.ndarray) -> None:
        """Set the transform of ``path`` relative to its parent, a 4x4 homogeneous matrix (metres)."""
        self.move_many((path,), np.asarray(matrix, dtype=float)[None])

    def move_many(self, paths: tuple[str, ...], matrices: np.ndarray) -> None:
        """Set the transforms of several paths at once; only those that changed since the last call are sent.

        Args:
            paths: the scene paths (always pass the same paths in the same order for one group).
            matrices: their 4x4 transforms, shape (n, 4, 4), [m].
        """
        mats = np.asarray(matrices, dtype=float)
        last = self._last_batch.get(paths)
        if last is None:
            self._batch_paths[paths] = [full_path(p) for p in paths]
            self._last_batch[paths] = mats.copy()
            changed = np.arange(len(paths))
        else:
            diff = np.abs(mats - last).reshape(len(paths), -1).max(axis=1)
            changed = np.flatnonzero(diff >= MOVE_TOLERANCE)
            if not len(changed):
                return
            last[changed] = mats[changed]
        fulls = self._batch_paths[paths]
        self.n_commands += len(changed)
        self._move_many([fulls[i] for i in changed], mats[changed])

    def _move_many(self, paths: list[str], matrices: np.ndarray) -> None:
        for p, m in zip(paths, matrices):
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
    """msgpack bytes of a meshcat command, as the browser viewer decodes them (see pack)."""
    out: list[bytes] = []
    _pack(cmd, out)
    return b"".join(out)


def pack(obj: Any) -> bytes:
    """msgpack bytes of ``obj``, byte for byte what ``umsgpack.packb`` gives, about three times faster.

    Handles what meshcat commands contain: dicts, lists, tuples, str, bytes, bool, None, int,
    float (as float64) and umsgpack.Ext (typed arrays); numpy scalars are converted.
    """
    out: list[bytes] = []
    _pack(obj, out)
    return b"".join(out)


_pack_double = struct.Struct(">Bd").pack


def _pack(obj: Any, out: list[bytes]) -> None:
    t = type(obj)
    if t is str:
        b = obj.encode("utf-8")
        n = len(b)
        out.append(bytes((0xA0 | n,)) if n < 32 else b"\xd9" + bytes((n,)) if n < 256 else
                   struct.pack(">BH", 0xDA, n) if n < 65536 else struct.pack(">BI", 0xDB, n))
        out.append(b)
    elif t is dict:
        n = len(obj)
        out.append(bytes((0x80 | n,)) if n < 16 else struct.pack(">BH", 0xDE, n) if n < 65536
                   else struct.pack(">BI", 0xDF, n))
        for k, v in obj.items():
            _pack(k, out)
            _pack(v, out)
    elif t is list or t is tuple:
        n = len(obj)
        out.append(bytes((0x90 | n,)) if n < 16 else struct.pack(">BH", 0xDC, n) if n < 65536
                   else struct.pack(">BI", 0xDD, n))
        for v in obj:
            _pack(v, out)
    elif t is bool:
        out.append(b"\xc3" if obj else b"\xc2")
    elif obj is None:
        out.append(b"\xc0")
    elif t is float or isinstance(obj, (float, np.floating)):
        out.append(_pack_double(0xCB, float(obj)))
    elif t is int or isinstance(obj, (int, np.integer)):
        out.append(_pack_int(int(obj)))
    elif t is umsgpack.Ext:
        data, n = obj.data, len(obj.data)
        fixed = {1: 0xD4, 2: 0xD5, 4: 0xD6, 8: 0xD7, 16: 0xD8}.get(n)
        if fixed is not None:
            out.append(struct.pack(">Bb", fixed, obj.type))
        elif n < 256:
            out.append(struct.pack(">BBb", 0xC7, n, obj.type))
        elif n < 65536:
            out.append(struct.pack(">BHb", 0xC8, n, obj.type))
        else:
            out.append(struct.pack(">BIb", 0xC9, n, obj.type))
        out.append(data)
    elif t is bytes or t is bytearray:
        n = len(obj)
        out.append(struct.pack(">BB", 0xC4, n) if n < 256 else struct.pack(">BH", 0xC5, n) if n < 65536
                   else struct.pack(">BI", 0xC6, n))
        out.append(bytes(obj))
    else:
        out.append(umsgpack.packb(obj))


def _pack_int(v: int) -> bytes:
    if 0 <= v < 128:
        return bytes((v,))
    if -32 <= v < 0:
        return struct.pack(">b", v)
    if v >= 0:
        for code, fmt, top in ((0xCC, ">BB", 1 << 8), (0xCD, ">BH", 1 << 16), (0xCE, ">BI", 1 << 32)):
            if v < top:
                return struct.pack(fmt, code, v)
        return struct.pack(">BQ", 0xCF, v)
    for code, fmt, low in ((0xD0, ">Bb", -(1 << 7)), (0xD1, ">Bh", -(1 << 15)), (0xD2, ">Bi", -(1 << 31))):
        if v >= low:
            return struct.pack(fmt, code, v)
    return struct.pack(">Bq", 0xD3, v)


_PACKED: dict[str, bytes] = {}


def _packed(text: str) -> bytes:
    """msgpack bytes of a string (cached: paths repeat every tick)."""
    b = _PACKED.get(text)
    if b is None:
        b = _PACKED[text] = umsgpack.packb(text)
    return b


_MOVE_HEAD = b"\x83" + umsgpack.packb("type") + umsgpack.packb("set_transform") + umsgpack.packb("path")
_MATRIX_KEY = umsgpack.packb("matrix") + b"\xc7\x40\x17"  # ext 8, 64 bytes, type 0x17 = Float32Array
_PROP_HEAD = b"\x84" + umsgpack.packb("type") + umsgpack.packb("set_property") + umsgpack.packb("path")


def encode_move(path: str, matrix: np.ndarray) -> bytes:
    """The ``set_transform`` command's msgpack bytes, built directly (umsgpack is pure Python and slow).

    The matrix travels as a column-major Float32Array, which the viewer's Matrix4.fromArray reads.

    Args:
        path: absolute scene path.
        matrix: 4x4 transform, [m].
    """
    col_major = np.ascontiguousarray(np.asarray(matrix, dtype="<f4").T)
    return _MOVE_HEAD + _packed(path) + _MATRIX_KEY + col_major.tobytes()


def encode_prop(path: str, key: str, value: Any) -> bytes:
    """The ``set_property`` command's msgpack bytes."""
    return _PROP_HEAD + _packed(path) + _packed("property") + _packed(key) + _packed("value") + pack(value)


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
        if self._encode:
            self.n_bytes += len(encode_move(path, matrix))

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
        return (f"MemoryCanvas({len(self.objects)} objects, {len(self.transforms)} transforms, "
                f"{self.n_commands} commands)")


class ZmqCanvas(Canvas):
    """Sends commands to a meshcat server, a whole frame per message, without waiting for replies.

    meshcat's own Visualizer sends every command as its own request and waits for its reply (about
    0.2 ms each here). This canvas collects a frame's commands and sends them as one ``batch``
    request, which nao_bt.viz.server's bridge understands (a plain meshcat server gets the commands
    one by one, pipelined). Replies are collected later; while more than ``max_pending`` are
    outstanding :attr:`busy` is True, so a slow browser or server never stalls the simulation.

    Attributes:
        zmq_url: the server's ZeroMQ address.
        max_pending: outstanding replies above which :attr:`busy` is True.
        pending: replies not yet received.
        batches: whether the server takes batch requests.
    """

    def __init__(self, zmq_url: str, max_pending: int = 50) -> None:
        super().__init__()
        import zmq

        self._zmq = zmq
        self.zmq_url = zmq_url
        self.max_pending = max_pending
        self.pending = 0
        self._queue: list[tuple[bytes, bytes, bytes]] = []
        self._ctx = zmq.Context.instance()
        self._sock = self._ctx.socket(zmq.DEALER)
        self._sock.setsockopt(zmq.LINGER, 0)
        self._sock.setsockopt(zmq.SNDHWM, 0)
        self._sock.connect(zmq_url)
        self.batches = self._probe_batches()

    def _probe_batches(self, timeout_s: float = 5.0) -> bool:
        """Ask the server whether it takes batches (an empty batch answers ``ok``)."""
        self._sock.send_multipart([b"", b"batch", b""])
        if not self._sock.poll(int(timeout_s * 1000), self._zmq.POLLIN):
            raise TimeoutError(f"meshcat server at {self.zmq_url} did not answer within {timeout_s} s")
        return self._sock.recv_multipart()[-1] == b"ok"

    def _send_raw(self, kind: str, path: str, data: bytes) -> None:
        self.n_bytes += len(data)
        self._queue.append((kind.encode(), path.encode(), data))

    def _send(self, cmd: dict[str, Any]) -> None:
        self._send_raw(cmd["type"], cmd["path"], encode_command(cmd))

    def end(self) -> None:
        """Send the commands collected since the last end()."""
        if not self._queue:
            return
        from nao_bt.viz.server import pack_batch

        queue, self._queue = self._queue, []
        if self.batches:
            self._sock.send(b"", self._zmq.SNDMORE)
            self._sock.send(b"batch", self._zmq.SNDMORE)
            self._sock.send(pack_batch(queue), copy=False)
            self.pending += 1
        else:
            for kind, path, data in queue:
                self._sock.send_multipart([b"", kind, path, data])
                self.pending += 1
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
        """Send what is collected and wait until the server has answered everything.

        Args:
            timeout_s: longest wait, [s].

        Returns:
            True if every reply arrived in time.
        """
        import time

        self.end()
        poller = self._zmq.Poller()
        poller.register(self._sock, self._zmq.POLLIN)
        deadline = time.monotonic() + timeout_s
        while self.drain():
            left = deadline - time.monotonic()
            if left <= 0:
                return False
            poller.poll(timeout=int(left * 1000) + 1)
        return True

    def request(self, what: bytes, timeout_s: float = 10.0) -> bytes:
        """Send a one-frame request (``b"get_scene"``, ``b"url"``) after everything pending; return the reply.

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
        self._send_raw("set_transform", path, encode_move(path, matrix))

    def _show(self, path: str, visible: bool) -> None:
        self._send_raw("set_property", path, encode_prop(path, "visible", visible))

    def _prop(self, path: str, key: str, value: Any) -> None:
        self._send_raw("set_property", path, encode_prop(path, key, value))

    def __repr__(self) -> str:
        return (f"ZmqCanvas({self.zmq_url!r}, {self.n_commands} commands, {self.pending} pending, "
                f"batches={self.batches})")

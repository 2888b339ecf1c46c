"""The live viewer: a meshcat server on 127.0.0.1 and a browser page updated every control tick."""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any, TextIO

from nao_bt.errors import ConfigError
from nao_bt.paths import NAO_URDF
from nao_bt.viz.canvas import ZmqCanvas
from nao_bt.viz.frame import VizFrame
from nao_bt.viz.painter import Painter, PainterStyle
from nao_bt.viz.scene import RobotModel
from nao_bt.viz.server import ServerProcess, start_server


class Viewer:
    """Live meshcat view of a run: call ``update(frame)`` once per control tick, ``close()`` at the end.

    With ``zmq_url=None`` it starts its own server bound to ``host`` (127.0.0.1 unless the user asks
    for another address) and prints the page's URL. Each update sends only what changed: robot and
    link transforms, DNF bars, sonar cones, the label; the map at most ``style.map.min_period_s``
    apart and only when ``map_version``, the reward or the targets changed; trajectories in chunks.
    Commands are pipelined; if the server falls behind, whole frames are skipped (never the run).

    Attributes:
        url: the page to open in a browser.
        zmq_url: the server's command socket.
        realtime: throttle on the wall clock (True) or on frame time (False: deterministic, for tests).
        painter: the painter (its canvas is a ZmqCanvas).
        frames: frames drawn.
        skipped: frames skipped because the server was behind.
    """

    def __init__(self, world: Any = None, urdf_path: str | Path | None = NAO_URDF, zmq_url: str | None = None,
                 host: str = "127.0.0.1", realtime: bool = True, style: PainterStyle | None = None,
                 out: TextIO | None = sys.stdout) -> None:
        self._server: ServerProcess | None = None
        self._closed = False
        self.painter: Painter | None = None
        robot = RobotModel(urdf_path) if urdf_path is not None else None
        if zmq_url is None:
            self._server = start_server(host)
            zmq_url = self._server.zmq_url
        self.zmq_url = zmq_url
        self.canvas: ZmqCanvas | None = None
        try:
            self.canvas = ZmqCanvas(zmq_url)
            if self._server is not None:
                self.url = self._server.web_url
            else:
                self.url = self.canvas.request(b"url", timeout_s=5.0).decode("utf-8")
        except TimeoutError as exc:
            self.close()
            raise ConfigError(f"viewer: no meshcat server answers at {zmq_url}") from exc
        self.realtime = realtime
        self.painter = Painter(self.canvas, world, robot, style)
        self.painter.setup()
        self.frames = 0
        self.skipped = 0
        self._last: VizFrame | None = None
        if out is not None:
            print(f"meshcat viewer: open {self.url} in a browser", file=out, flush=True)

    @property
    def server(self) -> ServerProcess | None:
        """The server process this viewer started, or None when it joined an existing one."""
        return self._server

    def update(self, frame: VizFrame) -> None:
        """Draw one tick (skipped, except for the trajectories, while the server is behind)."""
        if self._closed:
            raise RuntimeError("viewer: update() after close()")
        self._last = frame
        if self.canvas.busy:
            self.skipped += 1
            self.painter.trajectories.add(frame)
            return
        clock = time.monotonic() if self.realtime else frame.t
        self.painter.draw(frame, clock)
        self.frames += 1

    def flush(self, timeout_s: float = 10.0) -> bool:
        """Send the throttled parts of the newest frame and wait until the server has taken everything.

        Returns:
            True if the server answered every command within ``timeout_s`` [s].
        """
        if self._last is not None and self.painter is not None:
            clock = time.monotonic() if self.realtime else self._last.t
            self.painter.draw(self._last, clock, force=True)
        return self.canvas.flush(timeout_s)

    def static_html(self, timeout_s: float = 10.0) -> str:
        """The server's snapshot of the current scene as a self-contained page (meshcat's static export)."""
        self.flush(timeout_s)
        return self.canvas.request(b"get_scene", timeout_s).decode("utf-8")

    def close(self) -> None:
        """Flush the last frame, close the socket and stop the server this viewer started (idempotent)."""
        if self._closed:
            return
        self._closed = True
        try:
            if self.painter is not None:
                self.flush(timeout_s=3.0)
        finally:
            if self.canvas is not None:
                self.canvas.close()
            if self._server is not None:
                self._server.stop()

    def __enter__(self) -> Viewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"Viewer({self.url!r}, frames={self.frames}, skipped={self.skipped}, {self.canvas!r})"

"""A meshcat server whose web and ZeroMQ sockets listen on one address only (127.0.0.1 by default).

meshcat 0.3.2's own server binds its web port to every interface (tornado's ``listen(port)`` with no
address); this module subclasses its bridge so both sockets bind to the requested host. Run it as
``python -m nao_bt.viz.server --host 127.0.0.1``; it prints ``zmq_url=...`` and ``web_url=...``
like meshcat's server, so :func:`start_server` can read them back.
"""

from __future__ import annotations

import argparse
import atexit
import functools
import os
import queue
import struct
import subprocess
import sys
import threading
from collections.abc import Sequence
from dataclasses import dataclass

from nao_bt.errors import ConfigError

#: First ports tried for the web page and the ZeroMQ socket (meshcat's defaults); the next free one is taken.
DEFAULT_WEB_PORT: int = 7000
DEFAULT_ZMQ_PORT: int = 6000
#: Seconds to wait for the server process to report its URLs.
START_TIMEOUT_S: float = 20.0
_EOF = "\x00eof"


@dataclass
class ServerProcess:
    """A running meshcat server subprocess.

    Attributes:
        proc: the subprocess.
        zmq_url: where the Visualizer sends commands, e.g. ``tcp://127.0.0.1:6000``.
        web_url: the page to open in a browser, e.g. ``http://127.0.0.1:7000/static/``.
        host: the address both sockets are bound to.
    """

    proc: subprocess.Popen
    zmq_url: str
    web_url: str
    host: str

    def stop(self) -> None:
        """Terminate the server process (idempotent)."""
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=5.0)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        for stream in (self.proc.stdout, self.proc.stderr):
            if stream is not None:
                stream.close()

    def __repr__(self) -> str:
        state = "running" if self.proc.poll() is None else f"exited {self.proc.returncode}"
        return f"ServerProcess(pid={self.proc.pid}, web_url={self.web_url!r}, zmq_url={self.zmq_url!r}, {state})"


def _make_bridge_class():  # noqa: ANN202 - the class depends on an optional heavy import
    """Build the loopback-bound bridge class (imports tornado and zmq only when a server is run)."""
    import tornado.web
    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    class _Mute:
        """Stands in for the REP socket while the commands of a batch run: they must not reply one by one."""

        def send(self, *_: object, **__: object) -> None:
            return None

    class BoundBridge(ZMQWebSocketBridge):
        """meshcat's bridge with the web server bound to ``self.host`` instead of every interface.

        It also takes a ``batch`` request: one frame holding many commands (see unpack_batch), run in
        order as if sent one by one, answered with a single ``ok`` - one ZeroMQ round trip per tick
        instead of one per command.
        """

        def make_app(self) -> tornado.web.Application:
            app = super().make_app()
            app.listen = functools.partial(tornado.web.Application.listen, app, address=self.host)
            return app

        def handle_zmq(self, frames: list[bytes]) -> None:
            if frames and frames[0] == b"batch":
                real = self.zmq_socket
                self.zmq_socket = _Mute()
                try:
                    for command in unpack_batch(frames[1] if len(frames) > 1 else b""):
                        super().handle_zmq(command)
                except ValueError as exc:
                    self.zmq_socket = real
                    real.send(f"error: {exc}".encode())
                    return
                finally:
                    self.zmq_socket = real
                real.send(b"ok")
                return
            super().handle_zmq(frames)

    return BoundBridge


def pack_batch(commands: Sequence[tuple[bytes, bytes, bytes]]) -> bytes:
    """Pack (type, path, msgpack data) commands into one frame: per command three little-endian
    uint32 lengths, then the three byte strings."""
    out = []
    for kind, path, data in commands:
        out.append(struct.pack("<III", len(kind), len(path), len(data)))
        out.extend((kind, path, data))
    return b"".join(out)


def unpack_batch(blob: bytes) -> list[list[bytes]]:
    """The commands of a pack_batch frame, each as meshcat's three frames [type, path, data].

    Raises:
        ValueError: the frame is truncated.
    """
    out, i, n = [], 0, len(blob)
    while i < n:
        if i + 12 > n:
            raise ValueError("truncated batch header")
        a, b, c = struct.unpack_from("<III", blob, i)
        i += 12
        if i + a + b + c > n:
            raise ValueError("truncated batch command")
        out.append([blob[i:i + a], blob[i + a:i + a + b], blob[i + a + b:i + a + b + c]])
        i += a + b + c
    return out


def _check_host(host: str) -> str:
    """Return ``host`` if it is a usable bind address, else raise ConfigError."""
    if not host or any(c in host for c in "/: \t"):
        raise ConfigError(f"viewer host {host!r}: expected an IPv4 address or host name such as 127.0.0.1")
    return host


def _exit_with_parent(bridge: object) -> None:
    """Stop the server once the process that started it is gone (even if it was killed)."""
    import tornado.ioloop

    parent = os.getppid()

    def check() -> None:
        if os.getppid() != parent:
            bridge.ioloop.stop()  # type: ignore[attr-defined]

    tornado.ioloop.PeriodicCallback(check, 1000).start()


def main(argv: Sequence[str] | None = None) -> int:
    """Run the server until terminated.

    Args:
        argv: ``--host ADDRESS [--zmq-port N] [--web-port N]``.

    Returns:
        The exit code.
    """
    parser = argparse.ArgumentParser(description="meshcat server bound to one address")
    parser.add_argument("--host", default="127.0.0.1")
    parser.add_argument("--zmq-port", type=int, default=None)
    parser.add_argument("--web-port", type=int, default=None)
    args = parser.parse_args(argv)
    host = _check_host(args.host)
    bridge_cls = _make_bridge_class()
    zmq_url = None if args.zmq_port is None else f"tcp://{host}:{args.zmq_port}"
    bridge = bridge_cls(zmq_url=zmq_url, host=host, port=args.web_port)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    _exit_with_parent(bridge)
    try:
        bridge.run()
    except KeyboardInterrupt:
        pass
    return 0


def start_server(host: str = "127.0.0.1", timeout_s: float = START_TIMEOUT_S) -> ServerProcess:
    """Start :func:`main` in a subprocess and wait for its URLs.

    Args:
        host: the single address to bind the web and ZeroMQ sockets to.
        timeout_s: how long to wait for the server to come up, [s].

    Returns:
        The running server; it is also stopped at interpreter exit.

    Raises:
        ConfigError: the host is malformed, or the server did not start (its stderr is quoted).
    """
    host = _check_host(host)
    env = dict(os.environ)
    env["PYTHONUNBUFFERED"] = "1"
    proc = subprocess.Popen(
        [sys.executable, "-u", "-m", "nao_bt.viz.server", "--host", host],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        stdin=subprocess.DEVNULL,
        env=env,
        start_new_session=True,
    )
    lines: queue.Queue[str] = queue.Queue()

    def pump() -> None:
        assert proc.stdout is not None
        for raw in proc.stdout:
            lines.put(raw.decode("utf-8", "replace").strip())
        lines.put(_EOF)

    def drain_stderr() -> None:
        assert proc.stderr is not None
        for _ in proc.stderr:  # meshcat logs websocket opens/closes here; keep the pipe from filling
            pass

    threading.Thread(target=pump, daemon=True).start()
    urls: dict[str, str] = {}
    try:
        while len(urls) < 2:
            try:
                line = lines.get(timeout=timeout_s)
            except queue.Empty:
                raise TimeoutError from None
            if line == _EOF:
                break
            for key in ("zmq_url", "web_url"):
                if line.startswith(key + "="):
                    urls[key] = line[len(key) + 1 :]
    except TimeoutError:
        proc.kill()
        proc.wait()
        err = proc.stderr.read().decode("utf-8", "replace") if proc.stderr else ""
        raise ConfigError(f"meshcat server on {host} did not start within {timeout_s} s: {err.strip()[-500:]}")
    if len(urls) < 2 or proc.poll() is not None:
        proc.wait(timeout=timeout_s)
        err = proc.stderr.read().decode("utf-8", "replace") if proc.stderr else ""
        raise ConfigError(f"meshcat server on {host} exited with code {proc.returncode}: {err.strip()[-500:]}")
    threading.Thread(target=drain_stderr, daemon=True).start()
    server = ServerProcess(proc=proc, zmq_url=urls["zmq_url"], web_url=urls["web_url"], host=host)
    atexit.register(server.stop)
    return server


if __name__ == "__main__":
    sys.exit(main())

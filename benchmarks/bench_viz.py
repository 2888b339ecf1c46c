"""How much the viewer slows a 10 Hz control loop, and how big a 5-minute replay gets.

Run: ``python benchmarks/bench_viz.py [--ticks 100] [--work-ms 50 20] [--no-browser]``.

A synthetic loop does a fixed amount of numpy work per tick (calibrated to ``--work-ms`` when run
alone; 50 ms is what both cameras cost per tick here, see docs) and, with the viewer, also builds a
VizFrame (300 neurons, 900 edges and a new map version every tick, 100 hypotheses, the DNF, sonars,
a walking gait) and sends it. Slowdown = wall time with / without - 1, for the live viewer without
a browser, with headless Chromium showing the page on the same 2 cores, and for the Recorder.
The realtime line paces the loop at 10 Hz and counts ticks that ran late.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # the stand-in work is single-threaded, like the simulation

import argparse
import math
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from nao_bt.paths import NAO_URDF
from nao_bt.viz.frame import VizFrame
from nao_bt.viz.record import Recorder
from nao_bt.viz.viewer import Viewer

JOINTS = ("LHipPitch", "RHipPitch", "LKneePitch", "RKneePitch", "LAnklePitch", "RAnklePitch", "LShoulderPitch",
          "RShoulderPitch", "LHipRoll", "RHipRoll", "LAnkleRoll", "RAnkleRoll")


def calibrate(work_ms: float) -> int:
    """Iterations of the synthetic work that take ``work_ms`` of CPU time on this machine."""
    a = np.random.default_rng(0).normal(size=(120, 120))
    n, t0 = 0, time.process_time()
    while time.process_time() - t0 < 0.3:
        a = np.tanh(a @ a.T * 1e-3)
        n += 1
    per = (time.process_time() - t0) / n
    return max(1, int(round(work_ms / 1000.0 / per)))


def work(iterations: int) -> None:
    """The stand-in for physics, rendering and the model: fixed CPU work."""
    a = np.random.default_rng(1).normal(size=(120, 120))
    for _ in range(iterations):
        a = np.tanh(a @ a.T * 1e-3)


class FrameMaker:
    """Builds realistic frames: a growing learned map early on, then navigation with reward and DNF."""

    def __init__(self, seed: int = 0, m: int = 300, e: int = 900) -> None:
        self.rng = np.random.default_rng(seed)
        self.nodes = self.rng.uniform([-2.4, -2.9], [2.4, 2.9], (m, 2))
        self.edges = np.column_stack([self.rng.integers(0, m, e), self.rng.integers(0, m, e)])
        self.c = self.rng.uniform(0.0, 1.0, e)

    def frame(self, k: int, dt: float = 0.1, learning_until: float = 120.0) -> VizFrame:
        t = k * dt
        rng = self.rng
        learning = t < learning_until
        if learning:  # the map changes every tick while learning
            self.nodes += rng.normal(0.0, 0.002, self.nodes.shape)
        else:
            self.c[rng.integers(0, len(self.c))] *= 0.9
        x, y, yaw = 1.5 * math.cos(0.05 * t), 1.5 * math.sin(0.05 * t), 0.05 * t + math.pi / 2
        phase = 2 * math.pi * 1.8 * t
        joints = {name: 0.3 * math.sin(phase + i) for i, name in enumerate(JOINTS)}
        u = 2.5 * np.exp(-0.5 * ((np.arange(36) - (k % 36)) / 2.0) ** 2) - 0.8
        hyps = np.array([x, y]) + rng.normal(0.0, 0.05, (100, 2))
        return VizFrame(
            t=t, robot_pose=(x, y, yaw), robot_joints=joints, robot_hyps=hyps, robot_hyp_weights=rng.uniform(size=100),
            person_pose=(-x, y, yaw), person_hyps=np.array([-x, y]) + rng.normal(0.0, 0.05, (100, 2)),
            map_nodes_xy=self.nodes, map_edges=self.edges, map_weights=self.c,
            reward=None if learning else rng.uniform(size=len(self.nodes)),
            targets=None if learning else np.array([5]), dnf_u=None if learning else u,
            desired_heading=None if learning else 0.1 * t, sonar_m=np.array([0.3 + (k % 20) * 0.05, 1.2]),
            active_leaf="LearnMap" if learning else "Navigate", map_version=k if learning else 10**6 + k // 50)


@dataclass
class LoopTimes:
    """What one run of the synthetic loop cost.

    Attributes:
        wall: wall time, [s].
        work: main-thread CPU time in the synthetic work, [s].
        viz: main-thread CPU time building frames and in the viewer's update(), [s].
        process: CPU time of the whole process (all threads, e.g. ZeroMQ's I/O thread), [s].
        late: ticks that ended after their 0.1 s slot (realtime runs).
    """

    wall: float
    work: float
    viz: float
    process: float
    late: int


def run_loop(ticks: int, iterations: int, sink: object | None, realtime: bool = False,
             learning_until: float = 120.0) -> LoopTimes:
    """Run the synthetic loop and account its time."""
    maker = FrameMaker()
    late = 0
    work_cpu = viz_cpu = 0.0
    start, cpu0 = time.perf_counter(), time.process_time()
    for k in range(ticks):
        t0 = time.thread_time()
        work(iterations)
        t1 = time.thread_time()
        work_cpu += t1 - t0
        if sink is not None:
            sink.update(maker.frame(k, learning_until=learning_until))
            viz_cpu += time.thread_time() - t1
        if realtime:
            slot_end = start + (k + 1) * 0.1
            now = time.perf_counter()
            if now > slot_end:
                late += 1
            else:
                time.sleep(slot_end - now)
    return LoopTimes(time.perf_counter() - start, work_cpu, viz_cpu, time.process_time() - cpu0, late)


def cpu_of(pid: int) -> float:
    """CPU time (user + system) used so far by a process and its children, [s] (0 without psutil)."""
    try:
        import psutil
    except ImportError:
        return 0.0
    try:
        proc = psutil.Process(pid)
        procs = [proc, *proc.children(recursive=True)]
    except psutil.NoSuchProcess:
        return 0.0
    total = 0.0
    for p in procs:
        try:
            t = p.cpu_times()
            total += t.user + t.system
        except psutil.NoSuchProcess:
            pass
    return total


def start_browser(url: str, profile: str) -> subprocess.Popen | None:
    """Headless Chromium showing ``url`` until terminated, or None without Chromium."""
    exe = next((shutil.which(n) for n in ("chromium", "chromium-browser", "google-chrome") if shutil.which(n)), None)
    if exe is None:
        return None
    cmd = [exe, "--headless", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
           "--disable-background-networking", "--disable-component-update", "--disable-sync", "--no-first-run",
           "--disable-quic", f"--user-data-dir={profile}", "--window-size=800,600", "--remote-debugging-port=0", url]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    time.sleep(4.0)  # page load and first scene
    return proc


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ticks", type=int, default=100, help="ticks per measurement (10 per simulated second)")
    ap.add_argument("--work-ms", type=float, nargs="+", default=[50.0], help="synthetic work per tick [ms]")
    ap.add_argument("--no-browser", action="store_true", help="skip the measurement with headless Chromium")
    ap.add_argument("--replay-minutes", type=float, default=5.0, help="length of the synthetic replay [min]")
    args = ap.parse_args()
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"bench_viz: {os.cpu_count()} CPUs (load average {load:.1f}), {args.ticks} ticks per run, "
          f"python {sys.version.split()[0]}")
    print("slowdown = main-thread CPU spent building frames and in update() / CPU of the loop's own work, in the\n"
          "same run (robust to other load on the machine); 'all threads' adds ZeroMQ's I/O thread; the server's\n"
          "CPU (its own process, which can use the other core) is listed apart")
    urdf = NAO_URDF if NAO_URDF.is_file() else None
    n = args.ticks

    def line(name: str, r: LoopTimes, extra: str = "") -> None:
        print(f"  {name}: {1000 * r.viz / n:.2f} ms/tick, slowdown {100 * r.viz / r.work:.1f} % "
              f"(all threads {100 * (r.process - r.work) / r.work:.1f} %); wall {1000 * r.wall / n:.1f} ms/tick{extra}")

    for work_ms in args.work_ms:
        it = calibrate(work_ms)
        base = run_loop(n, it, None)
        print(f"\nwork {1000 * base.work / n:.1f} ms CPU per tick (asked {work_ms:.0f}); "
              f"wall {1000 * base.wall / n:.1f} "
              f"ms/tick without a viewer")
        with Viewer(None, urdf, realtime=True, out=None) as viewer:
            pid = viewer.server.proc.pid
            s0 = cpu_of(pid)
            r = run_loop(n, it, viewer)
            viewer.flush()
            server = cpu_of(pid) - s0
            line("live viewer, no browser", r, f"; server {1000 * server / n:.2f} ms/tick; "
                 f"{viewer.canvas.n_commands / n:.0f} commands, {viewer.canvas.n_bytes / n / 1e3:.1f} kB per tick, "
                 f"{viewer.skipped} frames skipped")
            if not args.no_browser:
                with tempfile.TemporaryDirectory() as profile:
                    browser = start_browser(viewer.url, profile)
                    if browser is None:
                        print("  live viewer + browser: skipped (no Chromium)")
                    else:
                        try:
                            s0, b0 = cpu_of(pid), cpu_of(browser.pid)
                            r = run_loop(n, it, viewer)
                            server, brow = cpu_of(pid) - s0, cpu_of(browser.pid) - b0
                        finally:
                            browser.terminate()
                            browser.wait(timeout=10)
                        line("live viewer + headless Chromium", r, f"; server {1000 * server / n:.2f} ms/tick; "
                             f"Chromium {1000 * brow / n:.1f} ms/tick (software WebGL, same 2 cores); "
                             f"{viewer.skipped} frames skipped")
        rec = Recorder(None, urdf)
        line("recorder", run_loop(n, it, rec))
    it = calibrate(50.0)
    alone = run_loop(n, it, None, realtime=True)
    with Viewer(None, urdf, realtime=True, out=None) as viewer:
        r = run_loop(n, it, viewer, realtime=True)
    print(f"\nrealtime 10 Hz, 50 ms work: without viewer {alone.wall:.2f} s wall for {n / 10:.1f} s simulated, "
          f"{alone.late} of {n} ticks late; with the live viewer {r.wall:.2f} s, {r.late} late")

    ticks = int(args.replay_minutes * 600)
    rec = Recorder(None, urdf)
    maker = FrameMaker()
    c0 = time.process_time()
    for k in range(ticks):
        rec.update(maker.frame(k, learning_until=0.4 * ticks * 0.1))
    draw = time.process_time() - c0
    with tempfile.TemporaryDirectory() as d:
        out = Path(d) / "replay.html"
        c1 = time.process_time()
        size = rec.save(out)
        save = time.process_time() - c1
    print(f"\nreplay of {args.replay_minutes:.0f} min ({ticks} ticks at 10 Hz; map changing every tick for the first "
          f"40 %, 300 neurons / 900 edges): {size / 1e6:.1f} MB; recording CPU {1000 * draw / ticks:.2f} ms/tick, "
          f"save {save:.1f} s CPU; map bytes {rec.budget.used / 1e6:.1f} MB, edges sent {rec.painter.map_layer.sends} "
          f"times")
    return 0


if __name__ == "__main__":
    sys.exit(main())

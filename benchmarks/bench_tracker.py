"""Benchmark of the ceiling tracker on rendered worlds: accuracy against ground truth, re-acquisition, cost.

A long run in worlds/home.yaml for each ceiling-camera model (fish-eye, pinhole): the person walks at
random, the robot wanders (forward with turns that change every few seconds) and is kidnapped
(teleported to a random free spot and heading) at regular times; on some frames a 2 s occlusion is
staged by painting the background over the person. The frames are recorded once and tracked:
  seen     no calibration: positions where the shirt / marker appear (scored against floor_to_pixel at
           the shirt's / marker's height);
  floor    with the camera calibration: the pixel of the floor point below each agent (scored against
           floor_to_pixel at z = 0);
  + distractor  the "floor" tracker on a second recording in worlds/home_distractor.yaml: a second
           person-like walker (same orange shirt, other trousers, dark hair; person.distractor) walks in at
           t = 5 s on its own random stream. Scored as above, plus how often and how long the person's
           track sat on the distractor instead of the person (captures()).
  lighting the "floor" tracker on the plain recording relit: from a quarter of the run the frames are
           30 % brighter, from half 30 % darker (than the original), from three quarters at the original
           brightness with a lamp switched on (a radial gain of +60 % at the image centre, 1/6 of the image
           width wide, as a light adds to the irradiance); clipped to 0..255. Per change: the person's error
           before and after, the time until it is within 10 px again and until the foreground (outside the
           agents) is back to what it was before the change ("fg clean": at most twice the share before
           plus 0.5 % of the image; "away from agents": at most 0.5 % of the image differs outside the
           agents' keep-out discs, i.e. the change was absorbed).
The tracker learns its background from the frames, as the robot does; --given-background starts it from
the simulator's render of the empty room instead (for comparison).
Errors count only frames where the agent is visible: its reference point lies inside the image (15 px
margin for the person, 4 px for the marker) and a ray from the camera reaches it unobstructed.
Orientation is scored against the image direction of a small step along the robot's true heading.

Ground truth is used here for scoring only; the tracker sees images and times.

Run: /work/venv/bin/python benchmarks/bench_tracker.py [--seconds 150] [--models fisheye pinhole] [--seed 0]
     [--distractor-only] [--given-background] [--no-lighting]   (--seconds 60 for a brief run)
     /work/venv/bin/python benchmarks/bench_tracker.py --cost [--seconds 30] [--reps 5] [--cprofile]
  --cost: only the tracker's CPU cost: one recording per model (with the distractor, the busier scene) replayed
  --reps times through the calibrated tracker; per frame the smallest CPU time (time.process_time) over the
  replays (the least disturbed by other processes), then its median, 95th percentile and mean over the frames
  (the first 10 frames left out); --cprofile adds the functions with the most own time in one replay.
"""

from __future__ import annotations

import argparse
import math
import os
import time
from dataclasses import dataclass, replace

import numpy as np
import pybullet as p

from nao_bt.conventions import image_angle, wrap_angle
from nao_bt.paths import WORLDS_DIR
from nao_bt.perception.calibration import CeilingCalibration
from nao_bt.perception.tracker import CeilingTracker, TrackerConfig
from nao_bt.sim.loader import load_world
from nao_bt.sim.world import World
from nao_bt.types import Command

SHIRT_TOP = 1.45  # [m] ray target on the person
PERSON_Z = 1.2  # [m] height the shirt blob is seen at (TrackerConfig.person_height)
MARKER_Z = 0.575  # [m]


@dataclass
class Recording:
    """Frames and ground truth of one run."""

    model: str
    background: np.ndarray
    frames: list[np.ndarray]
    t: np.ndarray  # (n,)
    person_seen: np.ndarray  # (n, 2) px at PERSON_Z
    person_floor: np.ndarray  # (n, 2) px at z = 0
    robot_seen: np.ndarray  # (n, 2) px at MARKER_Z
    robot_floor: np.ndarray  # (n, 2)
    heading_seen: np.ndarray  # (n,) image angle of the true heading at MARKER_Z
    heading_floor: np.ndarray  # (n,) at z = 0
    person_visible: np.ndarray  # (n,) bool
    robot_visible: np.ndarray  # (n,) bool
    kidnaps: list[float]
    occlusions: list[tuple[float, float]]
    calibration: CeilingCalibration
    distractor_floor: np.ndarray | None = None  # (n, 2) px at z = 0; nan before it entered
    distractor_visible: np.ndarray | None = None  # (n,) bool


def _world(model: str, seed: int, distractor: bool = False) -> World:
    cfg = load_world(WORLDS_DIR / ("home_distractor.yaml" if distractor else "home.yaml"))
    ceiling = replace(cfg.ceiling, config=replace(cfg.ceiling.config, model=model))
    cfg = replace(cfg, ceiling=ceiling, head=replace(cfg.head, enabled=False))
    return World(cfg, seed=seed)


def _visible(world: World, target: np.ndarray, body: int) -> bool:
    hit = p.rayTest(world.ceiling.position.tolist(), target.tolist(), physicsClientId=world.client)[0]
    return hit[0] in (-1, body)


def _heading_px(cam, xy: np.ndarray, yaw: float, z: float) -> float:
    a = cam.floor_to_pixel(xy[None], z)[0]
    b = cam.floor_to_pixel((xy + 0.05 * np.array([math.cos(yaw), math.sin(yaw)]))[None], z)[0]
    return float(image_angle(b[0] - a[0], b[1] - a[1]))


def record(model: str, seconds: float, seed: int, kidnap_every: float = 25.0,
           occlude_every: float = 20.0, distractor: bool = False) -> Recording:
    """Run the world (with the distractor: worlds/home_distractor.yaml) and keep every ceiling frame with the ground truth."""
    world = _world(model, seed, distractor)
    rng = np.random.default_rng(seed + 100)
    cam = world.ceiling
    try:
        bg = world.render_empty_ceiling()
        grid = world.occupancy("robot")
        rows: dict[str, list] = {k: [] for k in ("t", "ps", "pf", "rs", "rf", "hs", "hf", "pv", "rv", "df", "dv")}
        frames: list[np.ndarray] = []
        kidnaps: list[float] = []
        cmd = Command(x=0.8)
        n = int(round(seconds * 10))
        for k in range(n):
            if k % 30 == 0:
                cmd = Command(x=float(rng.uniform(0.4, 1.0)), theta=float(rng.uniform(-0.6, 0.6)))
            if k > 0 and k % int(kidnap_every * 10) == 0:
                x, y = grid.random_free_point(rng)
                world.teleport_robot(float(x), float(y), float(rng.uniform(-math.pi, math.pi)))
                kidnaps.append(world.t + 0.1)
            obs = world.tick(cmd)
            if obs.ceiling_image is None:
                continue
            g = world.ground_truth()
            rxy, pxy = np.array([g.robot_x, g.robot_y]), np.array([g.person_x, g.person_y])
            marker = world.nao.link_pose("head_marker")[0]
            rows["t"].append(obs.ceiling_stamp)
            rows["ps"].append(cam.floor_to_pixel(pxy[None], PERSON_Z)[0])
            rows["pf"].append(cam.floor_to_pixel(pxy[None], 0.0)[0])
            rows["rs"].append(cam.floor_to_pixel(rxy[None], MARKER_Z)[0])
            rows["rf"].append(cam.floor_to_pixel(rxy[None], 0.0)[0])
            rows["hs"].append(_heading_px(cam, rxy, g.robot_yaw, MARKER_Z))
            rows["hf"].append(_heading_px(cam, rxy, g.robot_yaw, 0.0))
            w, h = bg.shape[1], bg.shape[0]
            inside_p = np.all((rows["ps"][-1] >= 15) & (rows["ps"][-1] <= [w - 16, h - 16]))
            inside_r = np.all((rows["rs"][-1] >= 4) & (rows["rs"][-1] <= [w - 5, h - 5]))
            rows["pv"].append(bool(inside_p) and _visible(world, np.r_[pxy, SHIRT_TOP], world.person.body_id))
            rows["rv"].append(bool(inside_r) and _visible(world, np.r_[marker[:2], marker[2] - 0.01],
                                                          world.nao.body_id))
            d = world.distractor_pose()
            if d is None:
                rows["df"].append(np.full(2, np.nan))
                rows["dv"].append(False)
            else:
                ds = cam.floor_to_pixel(np.array([d[:2]]), PERSON_Z)[0]
                rows["df"].append(cam.floor_to_pixel(np.array([d[:2]]), 0.0)[0])
                inside_d = np.all((ds >= 15) & (ds <= [w - 16, h - 16]))
                rows["dv"].append(bool(inside_d) and _visible(world, np.r_[d[:2], SHIRT_TOP], world.distractor.body_id))
            frames.append(obs.ceiling_image)
        centre = cam.floor_to_pixel(np.zeros((1, 2)))[0]  # the optical axis, as an installer would measure it
        cal = CeilingCalibration(model, float(cam.focal), (float(centre[0]), float(centre[1])),
                                 float(cam.config.height))
    finally:
        world.close()
    t = np.asarray(rows["t"])
    rec = Recording(model, bg, frames, t, *(np.asarray(rows[k]) for k in ("ps", "pf", "rs", "rf", "hs", "hf")),
                    np.asarray(rows["pv"]), np.asarray(rows["rv"]), kidnaps, [], cal,
                    np.asarray(rows["df"]).reshape(-1, 2) if distractor else None,
                    np.asarray(rows["dv"], bool) if distractor else None)
    # Stage 2 s occlusions: paint the background over the person (an occluder that looks like the room).
    for start in np.arange(occlude_every / 2, seconds - 3.0, occlude_every):
        idx = np.flatnonzero((t >= start) & (t < start + 2.0))
        if idx.size == 0 or not rec.person_visible[idx].all():
            continue
        rec.occlusions.append((float(start), float(start) + 2.0))
        for i in idx:
            f = frames[i].copy()
            cx, cy = rec.person_seen[i]
            yy, xx = np.ogrid[: f.shape[0], : f.shape[1]]
            disc = (xx - cx) ** 2 + (yy - cy) ** 2 <= 45**2
            f[disc] = bg[disc]
            frames[i] = f
        rec.person_visible[idx] = False
    return rec


def track(rec: Recording, calibrated: bool, frames: list[np.ndarray] | None = None, seed: int = 0,
          given_background: bool = False) -> dict:
    """Run a tracker over the frames (background learnt, or given: the empty-room render); return estimates,
    timings, each frame's foreground share and the share of pixels away from the agents waiting to be absorbed."""
    cfg = TrackerConfig(calibration=rec.calibration if calibrated else None)
    tracker = CeilingTracker(cfg, np.random.default_rng(seed), rec.background if given_background else None)
    est, ms, cpu, fg, waiting = [], [], [], [], []
    for f, t in zip(frames if frames is not None else rec.frames, rec.t):
        t0, c0 = time.perf_counter(), time.thread_time()
        e = tracker.update(f, float(t))
        cpu.append(1e3 * (time.thread_time() - c0))
        ms.append(1e3 * (time.perf_counter() - t0))
        est.append(e)
        fg.append(float(tracker.last_detections.foreground.mean()) if tracker.last_detections is not None else 1.0)
        bg = tracker.background
        waiting.append(1.0 if bg is None else bg.waiting / float(f.shape[0] * f.shape[1]))
    return {"est": est, "ms": np.asarray(ms), "cpu": np.asarray(cpu), "fg": np.asarray(fg),
            "waiting": np.asarray(waiting)}


def lamp_gain(shape: tuple[int, ...], centre: tuple[float, float], sigma: float, peak: float) -> np.ndarray:
    """A lamp's radial gain 1 + peak exp(-r^2 / 2 sigma^2) per pixel, shape (h, w, 1) ([px] for centre, sigma)."""
    yy, xx = np.mgrid[: shape[0], : shape[1]]
    r2 = (xx - centre[0]) ** 2 + (yy - centre[1]) ** 2
    return (1.0 + peak * np.exp(-r2 / (2.0 * sigma**2)))[..., None]


def relight(rec: Recording) -> tuple[list[np.ndarray], list[tuple[str, float]]]:
    """The recording's frames under changing light (see the module docstring); returns frames and (change, time)."""
    t_end = float(rec.t[-1])
    changes = [("+30 %", 0.25 * t_end), ("-30 %", 0.5 * t_end), ("lamp on", 0.75 * t_end)]
    h, w = rec.frames[0].shape[:2]
    lamp = lamp_gain((h, w), (0.5 * w, 0.5 * h), w / 6.0, 0.6)
    out = []
    for f, t in zip(rec.frames, rec.t):
        if t < changes[0][1]:
            out.append(f)
            continue
        g = 1.3 if t < changes[1][1] else 0.7 if t < changes[2][1] else lamp
        out.append(np.clip(f * g, 0, 255).astype(np.uint8))
    return out, changes


def _stat(f, x: np.ndarray) -> float:
    """A statistic of the finite values of x, nan when there are none (the person out of view)."""
    x = x[np.isfinite(x)]
    return float(f(x)) if x.size else float("nan")


def lighting_report(rec: Recording, run: dict, changes: list[tuple[str, float]]) -> list[dict]:
    """Per lighting change: person error before / after, time to be within 10 px again and to a clean foreground."""
    pp = np.array([_best(e.person) for e in run["est"]])
    pe = np.linalg.norm(pp - rec.person_floor, axis=1)
    vis = rec.person_visible
    out = []
    for name, tc in changes:
        before = vis & (rec.t >= tc - 5.0) & (rec.t < tc)
        after = vis & (rec.t >= tc) & (rec.t < tc + 5.0)
        idx = np.flatnonzero((rec.t >= tc) & (rec.t < tc + 5.0))
        bad = idx[vis[idx] & ~(pe[idx] < 10.0)]
        recover = 0.0 if bad.size == 0 else float(rec.t[bad[-1]] - tc + 0.1)
        fg_before = float(np.median(run["fg"][(rec.t >= tc - 5.0) & (rec.t < tc)]))
        clean = idx[run["fg"][idx] <= 2.0 * fg_before + 0.005]
        absorbed = idx[run["waiting"][idx] <= 0.005]
        out.append({"change": name, "t": tc, "before_median": _stat(np.nanmedian, pe[before]),
                    "before_max": _stat(np.nanmax, pe[before]), "after_median": _stat(np.nanmedian, pe[after]),
                    "after_max": _stat(np.nanmax, pe[after]), "over_10px_until": recover,
                    "fg_before": fg_before, "fg_peak": float(run["fg"][idx].max()),
                    "fg_clean_after": float(rec.t[clean[0]] - tc) if clean.size else np.inf,
                    "absorbed_after": float(rec.t[absorbed[0]] - tc) if absorbed.size else np.inf})
    return out


def _best(h) -> np.ndarray:
    b = h.best()
    return np.full(2, np.nan) if b is None else b


def captures(rec: Recording, run: dict) -> dict:
    """How often and how long the person's track sat on the distractor instead of the person.

    A frame counts as captured when the best hypothesis is within 10 px of the distractor and more than
    20 px from the person (floor pixels). The fraction is over the frames where both are visible; a
    stretch is a run of consecutive captured frames (whether or not the person is visible then).

    Returns:
        captured_fraction [1], longest_capture [s], both_visible (frames), captured (frames).
    """
    assert rec.distractor_floor is not None and rec.distractor_visible is not None
    pp = np.array([_best(e.person) for e in run["est"]])
    both = rec.person_visible & rec.distractor_visible
    with np.errstate(invalid="ignore"):
        on_d = (np.linalg.norm(pp - rec.distractor_floor, axis=1) < 10.0) & (
            np.linalg.norm(pp - rec.person_floor, axis=1) > 20.0)
    cap = on_d & both
    longest, cur = 0, 0
    for c in on_d:
        cur = cur + 1 if c else 0
        longest = max(longest, cur)
    return {"captured_fraction": float(cap.sum() / max(both.sum(), 1)), "longest_capture": 0.1 * longest,
            "both_visible": int(both.sum()), "captured": int(cap.sum())}


def score(rec: Recording, run: dict, calibrated: bool) -> dict:
    """Errors while visible, orientation error, re-acquisition times."""
    est = run["est"]
    pp = np.array([_best(e.person) for e in est])
    rp = np.array([_best(e.robot) for e in est])
    ori = np.array([e.robot_orientation for e in est])
    p_true = rec.person_floor if calibrated else rec.person_seen
    r_true = rec.robot_floor if calibrated else rec.robot_seen
    h_true = rec.heading_floor if calibrated else rec.heading_seen
    pe = np.linalg.norm(pp - p_true, axis=1)
    re = np.linalg.norm(rp - r_true, axis=1)
    oe = np.degrees(np.abs(wrap_angle(ori - h_true)))
    settle = np.zeros(len(rec.t), bool)  # exclude 1 s after kidnaps and occlusions from "while visible"
    for tk in rec.kidnaps:
        settle |= (rec.t >= tk) & (rec.t < tk + 1.0)
    occl_settle = np.zeros(len(rec.t), bool)
    for _, end in rec.occlusions:
        occl_settle |= (rec.t >= end) & (rec.t < end + 1.0)
    pv = rec.person_visible & ~occl_settle
    rv = rec.robot_visible & ~settle
    out = {
        "person_median": np.nanmedian(pe[pv]), "person_p95": np.nanpercentile(pe[pv], 95),
        "person_visible": pv.mean(),
        "robot_median": np.nanmedian(re[rv]), "robot_p95": np.nanpercentile(re[rv], 95),
        "robot_visible": rv.mean(),
        "orient_median": np.nanmedian(oe[rv]), "orient_p95": np.nanpercentile(oe[rv], 95),
        "ms_median": np.median(run["ms"]), "ms_p95": np.percentile(run["ms"], 95),
        "cpu_ms_median": np.median(run["cpu"]), "cpu_ms_p95": np.percentile(run["cpu"], 95),
    }
    reacq = []
    for tk in rec.kidnaps:
        idx = np.flatnonzero(rec.t >= tk)
        ok = idx[(re[idx] < 10.0) & (oe[idx] < 20.0)]
        reacq.append(rec.t[ok[0]] - tk + 0.1 if ok.size else np.inf)  # +0.1: the frame interval
    out["kidnap_reacquire_max"] = max(reacq) if reacq else np.nan
    back = []
    for _, end in rec.occlusions:
        idx = np.flatnonzero(rec.t >= end)
        ok = idx[pe[idx] < 10.0]
        back.append(rec.t[ok[0]] - end + 0.1 if ok.size else np.inf)
    out["occlusion_reacquire_max"] = max(back) if back else np.nan
    # After each stretch the person was out of view (>= 1 s), time to be within 10 px again.
    vis = rec.person_visible
    starts = np.flatnonzero(vis[1:] & ~vis[:-1]) + 1
    gaps = []
    for s in starts:
        prev = np.flatnonzero(vis[:s])
        if prev.size and rec.t[s] - rec.t[prev[-1]] >= 1.0:
            ok = np.flatnonzero((np.arange(len(vis)) >= s) & (pe < 10.0))
            gaps.append(rec.t[ok[0]] - rec.t[s] + 0.1 if ok.size else np.inf)
    out["reappear_reacquire_max"] = max(gaps) if gaps else np.nan
    out["n_kidnaps"], out["n_occlusions"], out["n_reappearances"] = len(rec.kidnaps), len(rec.occlusions), len(gaps)
    return out


def cost(model: str, seconds: float, seed: int, reps: int, profile: bool) -> None:
    """Print the calibrated tracker's CPU time per frame over a recording with the distractor (see --cost)."""
    rec = record(model, seconds, seed, distractor=True)
    cfg = TrackerConfig(calibration=rec.calibration)
    cpu = np.zeros((reps, len(rec.frames)))
    for r in range(reps):
        tracker = CeilingTracker(cfg, np.random.default_rng(seed))
        for i, (f, t) in enumerate(zip(rec.frames, rec.t)):
            c0 = time.process_time()
            tracker.update(f, float(t))
            cpu[r, i] = 1e3 * (time.process_time() - c0)
    best = cpu.min(axis=0)[10:]
    print(f"{model} + distractor, {len(rec.frames)} frames x {reps} replays: tracker CPU per frame (least of the "
          f"replays) median {np.median(best):.2f} ms, p95 {np.percentile(best, 95):.2f} ms, mean {best.mean():.2f} ms; "
          f"mean of all replays {cpu[:, 10:].mean():.2f} ms (load average {os.getloadavg()[0]:.1f} on "
          f"{os.cpu_count()} cores)")
    if profile:
        import cProfile
        import pstats

        tracker = CeilingTracker(cfg, np.random.default_rng(seed))
        prof = cProfile.Profile()
        prof.enable()
        for f, t in zip(rec.frames, rec.t):
            tracker.update(f, float(t))
        prof.disable()
        pstats.Stats(prof).sort_stats("tottime").print_stats(30)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=None, help="simulated seconds (default 150; with --cost 30)")
    ap.add_argument("--models", nargs="+", default=["fisheye", "pinhole"])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--distractor-only", action="store_true", help="skip the recording without the distractor")
    ap.add_argument("--given-background", action="store_true",
                    help="start the trackers from the simulator's empty-room render instead of learning it")
    ap.add_argument("--no-lighting", action="store_true", help="skip the relit replay of the plain recording")
    ap.add_argument("--cost", action="store_true", help="only the tracker's CPU time per frame (see the docstring)")
    ap.add_argument("--reps", type=int, default=5, help="with --cost: replays of the recording")
    ap.add_argument("--cprofile", action="store_true", help="with --cost: also profile one replay")
    args = ap.parse_args()
    if args.cost:
        for model in args.models:
            cost(model, args.seconds or 30.0, args.seed, max(args.reps, 1), args.cprofile)
        return
    args.seconds = args.seconds or 150.0
    given = args.given_background
    keys = ["person_median", "person_p95", "robot_median", "robot_p95", "orient_median", "orient_p95",
            "kidnap_reacquire_max", "occlusion_reacquire_max", "reappear_reacquire_max", "ms_median", "ms_p95",
            "cpu_ms_median", "cpu_ms_p95"]
    units = ["px", "px", "px", "px", "deg", "deg", "s", "s", "s", "ms", "ms", "ms", "ms"]
    for model in args.models:
        results = {}
        for distractor in ([True] if args.distractor_only else [False, True]):
            t0 = time.perf_counter()
            rec = record(model, args.seconds, args.seed, distractor=distractor)
            extra = ""
            if distractor:
                extra = (f"; distractor visible {rec.distractor_visible.mean():.0%}, both "
                         f"{(rec.distractor_visible & rec.person_visible).mean():.0%}")
            print(f"\n== {model}{' + distractor' if distractor else ''}: {len(rec.frames)} frames "
                  f"({args.seconds:.0f} s simulated, recorded in {time.perf_counter() - t0:.0f} s); person visible "
                  f"{rec.person_visible.mean():.0%}, robot visible {rec.robot_visible.mean():.0%}{extra}; "
                  f"{len(rec.kidnaps)} kidnaps, {len(rec.occlusions)} staged occlusions")
            if not distractor:
                results["seen"] = score(rec, track(rec, False, seed=args.seed, given_background=given), False)
                results["floor"] = score(rec, track(rec, True, seed=args.seed, given_background=given), True)
                if not args.no_lighting:
                    frames, changes = relight(rec)
                    run = track(rec, True, frames, seed=args.seed, given_background=given)
                    light = lighting_report(rec, run, changes)
                    print(f"\n{model} relit (floor): cpu ms median {np.median(run['cpu']):.2f}, p95 "
                          f"{np.percentile(run['cpu'], 95):.2f}")
                    print(f"  {'change':8s} {'t [s]':>6s} {'err before med/max [px]':>24s} "
                          f"{'err after med/max [px]':>23s} {'>10px until [s]':>16s} {'fg before/peak':>15s} "
                          f"{'fg clean after [s]':>19s} {'away from agents [s]':>21s}")
                    for r in light:
                        print(f"  {r['change']:8s} {r['t']:6.1f} {r['before_median']:11.2f} / {r['before_max']:6.2f}"
                              f"       {r['after_median']:10.2f} / {r['after_max']:6.2f}     "
                              f"{r['over_10px_until']:12.1f}     {r['fg_before']:6.3f} / {r['fg_peak']:.3f}"
                              f"   {r['fg_clean_after']:14.1f}   {r['absorbed_after']:18.1f}")
                continue
            d_runs = [track(rec, True, seed=s, given_background=given) for s in range(args.seed, args.seed + 3)]
            results["seen+distractor"] = score(rec, track(rec, False, seed=args.seed, given_background=given), False)
            results["floor+distractor"] = score(rec, d_runs[0], True)
            caps = [captures(rec, r) for r in d_runs]
        print(f"\n{model}: {'metric':28s}" + "".join(f"{name:>18s}" for name in results))
        for key, unit in zip(keys, units):
            print(f"{'':{len(model) + 2}s}{key + ' [' + unit + ']':28s}" + "".join(f"{r[key]:18.2f}" for r in results.values()))
        frac = ", ".join(f"{c['captured_fraction']:.1%} ({c['captured']}/{c['both_visible']})" for c in caps)
        longest = ", ".join(f"{c['longest_capture']:.1f}" for c in caps)
        print(f"distractor, tracker seeds {args.seed}..{args.seed + 2}: the person's track on it instead of the "
              f"person in {frac} of the frames both are visible; longest such stretch {longest} s")
        print(f"(background {'given: the empty-room render' if given else 'learnt from the frames'}; "
              f"ms = wall time per frame, cpu_ms = the tracking thread's CPU time; load average "
              f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores)")


if __name__ == "__main__":
    main()

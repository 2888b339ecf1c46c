"""Person trajectories from CSV files: the reader and a replay that walks the person along one."""

from __future__ import annotations

import math
from array import array
from pathlib import Path

import numpy as np

from nao_bt.csv_rows import csv_rows
from nao_bt.errors import TrajectoryError
from nao_bt.limits import CSV_COORD_ABS, CSV_TIME_ABS_S


def load_trajectory(
    path: str | Path, room_size: tuple[float, float] | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Read a recorded trajectory CSV with the header ``t,x,y`` (s, m, m).

    Blank lines and lines starting with '#' are skipped. Times must be finite and strictly increasing.

    Args:
        path: CSV file.
        room_size: if given (W, D) [m], every point must lie on the room floor.

    Returns:
        Times, shape (n,), [s], and positions, shape (n, 2), [m].

    Raises:
        TrajectoryError: missing file, no header, bad or non-increasing row; the message names file and line.
    """
    fp = Path(path)
    rows = csv_rows(fp)
    header: list[str] | None = None
    data = array("d")
    prev_t = -math.inf
    for lineno, row in rows:
        if row[0].lstrip().startswith("#"):
            continue
        if header is None:
            header = row
            names = [h.strip().lower() for h in header]
            if names != ["t", "x", "y"]:
                raise TrajectoryError(f"{fp}:{lineno}: expected the header 't,x,y', got {_show(header)}")
            continue
        if len(row) != 3:
            raise TrajectoryError(f"{fp}:{lineno}: expected 3 values t,x,y, got {len(row)}: {_show(row)}")
        try:
            vals = [float(v) for v in row]
        except ValueError:
            raise TrajectoryError(f"{fp}:{lineno}: expected numbers t,x,y, got {_show(row)}") from None
        if not all(math.isfinite(v) for v in vals):
            raise TrajectoryError(f"{fp}:{lineno}: expected finite numbers, got {_show(row)}")
        if abs(vals[0]) > CSV_TIME_ABS_S or abs(vals[1]) > CSV_COORD_ABS or abs(vals[2]) > CSV_COORD_ABS:
            raise TrajectoryError(f"{fp}:{lineno}: out of range: |t| <= {CSV_TIME_ABS_S:g} s and |x|, |y| <= "
                                  f"{CSV_COORD_ABS:g} m accepted, got {_show(row)}")
        if not vals[0] > prev_t:
            raise TrajectoryError(f"{fp}:{lineno}: time {vals[0]} s is not after the previous row's {prev_t} s")
        if room_size is not None:
            hw, hd = 0.5 * room_size[0], 0.5 * room_size[1]
            if not (-hw <= vals[1] <= hw and -hd <= vals[2] <= hd):
                raise TrajectoryError(
                    f"{fp}:{lineno}: point ({vals[1]}, {vals[2]}) m is outside the room floor "
                    f"[{-hw}, {hw}] x [{-hd}, {hd}] m"
                )
        prev_t = vals[0]
        data.extend(vals)
    if header is None:
        raise TrajectoryError(f"{fp}: empty trajectory CSV, expected a header 't,x,y' and at least one row")
    if not data:
        raise TrajectoryError(f"{fp}: no data rows after the header, expected at least one 't,x,y' row")
    arr = np.frombuffer(data, dtype=np.float64).reshape(-1, 3)
    return arr[:, 0].copy(), arr[:, 1:].copy()


def _show(row: list[str]) -> str:
    """A row for messages, at most 60 characters."""
    text = repr(",".join(row))
    return text if len(text) <= 60 else text[:57] + "..."


class TrajectoryReplay:
    """Replays a recorded trajectory by linear interpolation in time; yaw is the current segment's direction.

    Before the first time stamp the person stands at the first point; after the last it stays at the
    last point, or starts again when looping.

    Attributes:
        times: time stamps, shape (n,), [s].
        points: positions, shape (n, 2), [m].
        t: replay clock, [s].
        loop: restart at the end.
        speed: current speed, [m/s].
        distance_walked: total distance, [m].
    """

    def __init__(self, times: np.ndarray, points: np.ndarray, loop: bool = False) -> None:
        """Args:
        times: strictly increasing time stamps, shape (n,), [s].
        points: positions, shape (n, 2), [m].
        loop: restart at the end.
        """
        self.times = np.asarray(times, dtype=float).copy()
        self.points = np.asarray(points, dtype=float).reshape(-1, 2).copy()
        self.loop = bool(loop)
        self.t = 0.0
        self.speed = 0.0
        self.distance_walked = 0.0
        self._xy = self._at(0.0)
        d = np.diff(self.points, axis=0)
        moving = np.flatnonzero(np.hypot(*d.T) > 1e-9) if len(d) else np.array([], dtype=int)
        self.yaw = float(math.atan2(d[moving[0], 1], d[moving[0], 0])) if len(moving) else 0.0

    def __repr__(self) -> str:
        return f"TrajectoryReplay({len(self.times)} points, t={self.t:.2f} s, loop={self.loop})"

    def _clock(self, t: float) -> float:
        """Trajectory time shown at replay time t (wrapped when looping)."""
        if self.loop and len(self.times) > 1 and t > self.times[0]:
            return float(self.times[0] + (t - self.times[0]) % (self.times[-1] - self.times[0]))
        return t

    def _at(self, t: float) -> np.ndarray:
        tt = self._clock(t)
        return np.array([np.interp(tt, self.times, self.points[:, 0]), np.interp(tt, self.times, self.points[:, 1])])

    def _segment_direction(self, t: float) -> float | None:
        """Heading of the recorded segment being walked at time t, None when it does not move."""
        if len(self.times) < 2:
            return None
        tt = self._clock(t)
        if tt <= self.times[0] or tt >= self.times[-1]:
            return None
        k = int(np.clip(np.searchsorted(self.times, tt, side="right") - 1, 0, len(self.times) - 2))
        d = self.points[k + 1] - self.points[k]
        return math.atan2(d[1], d[0]) if float(np.hypot(*d)) > 1e-9 else None

    def pose(self) -> tuple[float, float, float]:
        """Pose at the replay clock (x [m], y [m], yaw [rad])."""
        return float(self._xy[0]), float(self._xy[1]), self.yaw

    def step(self, dt: float) -> None:
        """Advance the replay clock by dt seconds.

        Args:
            dt: time step, [s].
        """
        self.t += dt
        new = self._at(self.t)
        d = new - self._xy
        dist = float(np.hypot(*d))
        seg = self._segment_direction(self.t)
        if seg is not None:
            self.yaw = seg
        self.speed = dist / dt if dt > 0 else 0.0
        self.distance_walked += dist
        self._xy = new

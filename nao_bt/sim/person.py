"""The walking person: a pybullet mannequin driven by a random-destination walker or a CSV replay."""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Iterable

import numpy as np
import pybullet as p

from nao_bt.conventions import wrap_angle
from nao_bt.errors import ConfigError, TrajectoryError
from nao_bt.sim.occupancy import PERSON_CLEARANCE, OccupancyGrid

#: Shirt colour the ceiling tracker looks for (docs/interfaces.md), RGB in [0, 1].
SHIRT_RGB: tuple[float, float, float] = (1.0, 0.45, 0.0)


def _check_colour(value: object, where: str) -> None:
    """Raise ConfigError unless value is three numbers in [0, 1]."""
    ok = isinstance(value, (tuple, list)) and len(value) == 3 and all(
        isinstance(v, (int, float)) and not isinstance(v, bool) and 0.0 <= float(v) <= 1.0 for v in value)
    if not ok:
        raise ConfigError(f"{where}: expected three numbers in [0, 1], got {value!r}")


@dataclass(frozen=True)
class Favourite:
    """A place the person likes to walk to: a leg's destination is drawn near it with an extra probability.

    Attributes:
        position: the place, (x, y), [m].
        weight: probability that a leg's destination is drawn near this place, [1] (all weights sum to <= 1).
        radius: the destination is a free cell within this distance of the place, [m].
    """

    position: tuple[float, float]  # [m]
    weight: float  # [1]
    radius: float = 0.2  # [m]

    def __post_init__(self) -> None:
        ok = isinstance(self.position, (tuple, list)) and len(self.position) == 2 and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in self.position)
        if not ok:
            raise ConfigError(f"person.favourites: position: expected [x, y] in m, got {self.position!r}")
        if not (isinstance(self.weight, (int, float)) and 0.0 <= self.weight <= 1.0):
            raise ConfigError(f"person.favourites: weight: expected a number in [0, 1], got {self.weight!r}")
        if not (isinstance(self.radius, (int, float)) and self.radius > 0):
            raise ConfigError(f"person.favourites: radius: expected a number > 0 (m), got {self.radius!r}")


@dataclass(frozen=True)
class DistractorConfig:
    """A second person-like walker (a visitor) that the ceiling tracker must not mistake for the person.

    It is the same mannequin with the same orange shirt by default (so the person detector sees it as a
    candidate), but other trousers and dark hair: a different person, as a real visitor would be. It walks
    at random (never replays the person's CSV) on its own random stream.

    Attributes:
        enabled: put the distractor in the room.
        shirt_color: torso and sleeve colour, RGB in [0, 1] (default: the tracker's orange).
        trousers_color: leg colour, RGB in [0, 1].
        skin_color: forearm (and face) colour, RGB in [0, 1].
        hair_color: colour of the head seen from above, RGB in [0, 1]; None: the skin colour.
        speed_min: slowest walking speed of a leg, [m/s]; None: the person's.
        speed_max: fastest walking speed of a leg, [m/s]; None: the person's.
        enter_time: the distractor walks in (appears at a free spot) at this time, [s] (0: from the start).
        min_start_distance: it appears at least this far from the person and the robot (if the floor allows), [m].
    """

    enabled: bool = False
    shirt_color: tuple[float, float, float] = SHIRT_RGB  # RGB [1]
    trousers_color: tuple[float, float, float] = (0.55, 0.52, 0.45)  # RGB [1] (khaki)
    skin_color: tuple[float, float, float] = (0.62, 0.45, 0.33)  # RGB [1]
    hair_color: tuple[float, float, float] | None = (0.12, 0.09, 0.07)  # RGB [1] (dark brown)
    speed_min: float | None = None  # [m/s]
    speed_max: float | None = None  # [m/s]
    enter_time: float = 5.0  # [s]
    min_start_distance: float = 1.5  # [m]

    def __post_init__(self) -> None:
        for name in ("shirt_color", "trousers_color", "skin_color", "hair_color"):
            value = getattr(self, name)
            if value is not None or name != "hair_color":
                _check_colour(value, f"person.distractor.{name}")
        for name in ("speed_min", "speed_max"):
            v = getattr(self, name)
            if v is not None and not (isinstance(v, (int, float)) and not isinstance(v, bool) and v > 0):
                raise ConfigError(f"person.distractor.{name}: expected a number > 0 (m/s) or null, got {v!r}")
        if self.speed_min is not None and self.speed_max is not None and not self.speed_max >= self.speed_min:
            raise ConfigError(f"person.distractor.speed_max: expected >= speed_min {self.speed_min}, "
                              f"got {self.speed_max}")
        for name in ("enter_time", "min_start_distance"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and v >= 0):
                raise ConfigError(f"person.distractor.{name}: expected a number >= 0, got {v!r}")

    def person_config(self, person: "PersonConfig") -> "PersonConfig":
        """The distractor's own PersonConfig: the person's walk with this look and speed, at random (no favourites).

        Args:
            person: the person's configuration.

        Returns:
            A PersonConfig for the distractor (no trajectory replay, no distractor of its own).

        Raises:
            ConfigError: when the resulting speed range is empty (e.g. only speed_max given, below the person's
                speed_min).
        """
        lo = person.speed_min if self.speed_min is None else float(self.speed_min)
        hi = person.speed_max if self.speed_max is None else float(self.speed_max)
        if self.speed_min is not None and self.speed_max is None:
            hi = max(hi, lo)
        if self.speed_max is not None and self.speed_min is None:
            lo = min(lo, hi)
        try:
            return replace(person, shirt_color=tuple(self.shirt_color), trousers_color=tuple(self.trousers_color),
                           skin_color=tuple(self.skin_color),
                           hair_color=None if self.hair_color is None else tuple(self.hair_color),
                           speed_min=lo, speed_max=hi, trajectory_csv=None, replay_loop=False,
                           distractor=DistractorConfig(), favourites=())
        except ConfigError as exc:
            raise ConfigError(f"person.distractor: {exc}") from None


@dataclass(frozen=True)
class PersonConfig:
    """How the person looks and walks.

    Attributes:
        speed_min: slowest walking speed of a leg (drawn uniformly per leg), [m/s].
        speed_max: fastest walking speed of a leg, [m/s].
        accel: speed change limit when starting and stopping, [m/s^2].
        turn_rate_max: heading change limit, [rad/s].
        lookahead: distance along the path of the point the person steers at (pure pursuit), [m].
        arrive_tolerance: a destination is reached within this distance, [m].
        min_leg_length: destinations closer than this (straight line) are redrawn, [m].
        pause_probability: chance of stopping after each leg, [1].
        pause_min: shortest pause, [s].
        pause_max: longest pause, [s].
        clearance: clearance of the person's occupancy grid, [m].
        height: standing height of the mannequin, [m].
        shoulder_width: width across the upper arms, [m].
        stride_length: distance of one full gait cycle (two steps), [m].
        swing_amplitude: leg swing at full speed, [rad].
        shirt_color: torso and sleeve colour, RGB in [0, 1].
        trousers_color: leg colour, RGB in [0, 1].
        skin_color: head and forearm colour, RGB in [0, 1].
        hair_color: colour of the head (seen from above), RGB in [0, 1]; None: the skin colour.
        trajectory_csv: replay this CSV (columns t, x, y in s and m) instead of walking at random; None walks.
        replay_loop: restart the replay at its end (otherwise the person stays at the last point).
        distractor: a second person-like walker in the room (off by default).
        favourites: places a leg's destination is drawn near with an extra probability each (empty: every
            destination uniform over the reachable floor).
    """

    speed_min: float = 0.6  # [m/s]
    speed_max: float = 1.2  # [m/s]
    accel: float = 1.5  # [m/s^2]
    turn_rate_max: float = 3.0  # [rad/s]
    lookahead: float = 0.35  # [m]
    arrive_tolerance: float = 0.15  # [m]
    min_leg_length: float = 1.0  # [m]
    pause_probability: float = 0.5  # [1]
    pause_min: float = 0.5  # [s]
    pause_max: float = 3.0  # [s]
    clearance: float = PERSON_CLEARANCE  # [m]
    height: float = 1.70  # [m]
    shoulder_width: float = 0.62  # [m]
    stride_length: float = 1.3  # [m]
    swing_amplitude: float = 0.35  # [rad]
    shirt_color: tuple[float, float, float] = SHIRT_RGB  # RGB [1]
    trousers_color: tuple[float, float, float] = (0.13, 0.16, 0.30)  # RGB [1]
    skin_color: tuple[float, float, float] = (0.86, 0.67, 0.54)  # RGB [1]
    hair_color: tuple[float, float, float] | None = None  # RGB [1]
    trajectory_csv: str | None = None  # path
    replay_loop: bool = False
    distractor: DistractorConfig = field(default_factory=DistractorConfig)
    favourites: tuple[Favourite, ...] = ()

    def __post_init__(self) -> None:
        positive = ("speed_min", "accel", "turn_rate_max", "lookahead", "arrive_tolerance", "height",
                    "shoulder_width", "stride_length")
        for name in positive:
            if not getattr(self, name) > 0:
                raise ConfigError(f"person.{name}: expected a number > 0, got {getattr(self, name)!r}")
        for name in ("min_leg_length", "pause_min", "clearance", "swing_amplitude"):
            if not getattr(self, name) >= 0:
                raise ConfigError(f"person.{name}: expected a number >= 0, got {getattr(self, name)!r}")
        if not self.speed_max >= self.speed_min:
            raise ConfigError(f"person.speed_max: expected >= speed_min {self.speed_min}, got {self.speed_max}")
        if not self.pause_max >= self.pause_min:
            raise ConfigError(f"person.pause_max: expected >= pause_min {self.pause_min}, got {self.pause_max}")
        if not 0.0 <= self.pause_probability <= 1.0:
            raise ConfigError(f"person.pause_probability: expected a number in [0, 1], got {self.pause_probability}")
        for f in fields(self):
            if f.name.endswith("_color") and not (f.name == "hair_color" and self.hair_color is None):
                _check_colour(getattr(self, f.name), f"person.{f.name}")
        if not all(isinstance(f, Favourite) for f in self.favourites):
            raise ConfigError(f"person.favourites: expected a list of {{position: [x, y], weight: w}}, "
                              f"got {self.favourites!r}")
        total = sum(f.weight for f in self.favourites)
        if total > 1.0 + 1e-9:
            raise ConfigError(f"person.favourites: the weights sum to {total:g}; expected at most 1")
        if not isinstance(self.distractor, DistractorConfig):
            raise ConfigError(f"person.distractor: expected a mapping of DistractorConfig fields, "
                              f"got {self.distractor!r}")


# ---------------------------------------------------------------------------------------- walking logic
class PersonWalker:
    """Random-destination walker on an occupancy grid, free of pybullet (steppable fast in tests).

    Each leg: draw a destination uniformly among the free cells reachable from the start, plan the
    straightened shortest path on the grid, draw a speed in [speed_min, speed_max], then follow the
    path with pure pursuit (steer at the path point `lookahead` ahead) under a turn-rate limit,
    slowing with cos(heading error) and braking before the destination. After a leg it pauses with
    probability pause_probability for a uniform time in [pause_min, pause_max].

    Coverage (tests/test_person.py): a free cell of the person's grid counts as visited when its centre
    lies within 0.5 m of a position sampled every 0.1 s (OccupancyGrid.coverage_fraction); in 5 simulated
    minutes the walker visits 95-99 % of the cells reachable from its start in the test layout and in
    worlds/home.yaml (seeds 0-5).

    Attributes:
        grid: the person's occupancy grid.
        config: walking parameters.
        x, y: position, [m].
        yaw: heading, counter-clockwise from +X, [rad].
        speed: current speed, [m/s].
        distance_walked: total distance walked, [m] (drives the gait animation).
        goal: current destination, shape (2,), [m].
        path: current path, shape (n, 2), [m].
        pausing: True while standing still between legs.
    """

    def __init__(
        self,
        grid: OccupancyGrid,
        config: PersonConfig,
        rng: np.random.Generator,
        start_xy: np.ndarray | None = None,
    ) -> None:
        """Place the person and plan the first leg.

        Args:
            grid: occupancy grid built with the person's clearance.
            config: walking parameters.
            rng: random generator (all choices are drawn from it).
            start_xy: start position, shape (2,), [m]; None draws a free cell.
        """
        self.grid = grid
        self.config = config
        self._rng = rng
        if start_xy is None:
            start = grid.random_free_point(rng)
        else:
            start = np.asarray(start_xy, dtype=float).reshape(2)
            if not grid.is_free(start):
                raise ConfigError(
                    f"person start ({start[0]:.2f}, {start[1]:.2f}) m is not free floor for a person "
                    f"(clearance {grid.clearance} m)"
                )
        reach = grid.reachable_mask(start)
        iy, ix = np.nonzero(reach)
        self._targets = grid.cell_to_world(np.stack([ix, iy], 1))
        # Reachable cells near each favourite place (possibly none).
        self._favourite_cells = [
            np.flatnonzero(np.hypot(*(self._targets - np.asarray(f.position, float)).T) <= f.radius)
            for f in config.favourites]
        self.x, self.y = float(start[0]), float(start[1])
        self.yaw = float(rng.uniform(-math.pi, math.pi))
        self.speed = 0.0
        self.distance_walked = 0.0
        self.pausing = False
        self._pause_left = 0.0
        self.goal = start.copy()
        self.path = np.vstack([start, start])
        self._cum = np.zeros(2)
        self._s = 0.0
        self._leg_speed = config.speed_min
        self._leg_time = 0.0
        self._leg_timeout = math.inf
        self._new_leg()

    def __repr__(self) -> str:
        state = "pausing" if self.pausing else f"walking to ({self.goal[0]:.2f}, {self.goal[1]:.2f})"
        return f"PersonWalker(x={self.x:.2f}, y={self.y:.2f}, yaw={self.yaw:.2f}, {state})"

    def pose(self) -> tuple[float, float, float]:
        """Ground-truth pose (x [m], y [m], yaw [rad])."""
        return self.x, self.y, self.yaw

    def _favourite_goal(self, pos: np.ndarray) -> np.ndarray | None:
        """A destination near a favourite place, drawn with the favourites' weights; None: draw uniformly.

        Draws from the generator only when the config has favourites (so a walk without them is unchanged).
        """
        favs = self.config.favourites
        if not favs:
            return None
        u = float(self._rng.random())
        edges = np.cumsum([f.weight for f in favs])
        k = int(np.searchsorted(edges, u, side="right"))
        if k >= len(favs) or self._favourite_cells[k].size == 0:
            return None
        goal = self._targets[int(self._rng.choice(self._favourite_cells[k]))]
        return goal if np.hypot(*(goal - pos)) >= self.config.min_leg_length else None

    def _new_leg(self) -> None:
        pos = np.array([self.x, self.y])
        fav = self._favourite_goal(pos)
        goal = fav if fav is not None else self._targets[int(self._rng.integers(len(self._targets)))]
        for _ in range(0 if fav is not None else 20):
            if np.hypot(*(goal - pos)) >= self.config.min_leg_length:
                break
            goal = self._targets[int(self._rng.integers(len(self._targets)))]
        path = self.grid.shortest_path(pos, goal)
        if path is None:  # cannot happen for targets in the start's component; stand still instead
            path = np.vstack([pos, pos])
            goal = pos
        self.goal = np.asarray(goal, dtype=float).copy()
        self.path = path
        seg = np.hypot(*np.diff(path, axis=0).T)
        self._cum = np.concatenate([[0.0], np.cumsum(seg)])
        self._s = 0.0
        self._leg_speed = float(self._rng.uniform(self.config.speed_min, self.config.speed_max))
        self._leg_time = 0.0
        self._leg_timeout = 2.0 * self._cum[-1] / self.config.speed_min + 5.0
        self.pausing = False

    def _point_at(self, s: float) -> np.ndarray:
        s = min(max(s, 0.0), float(self._cum[-1]))
        return np.array([np.interp(s, self._cum, self.path[:, 0]), np.interp(s, self._cum, self.path[:, 1])])

    def _project(self, pos: np.ndarray) -> float:
        """Arc length of the path point nearest to pos, never going backwards."""
        a, b = self.path[:-1], self.path[1:]
        ab = b - a
        den = np.maximum((ab**2).sum(axis=1), 1e-12)
        t = np.clip(((pos - a) * ab).sum(axis=1) / den, 0.0, 1.0)
        d = np.hypot(*(a + ab * t[:, None] - pos).T)
        s_all = self._cum[:-1] + t * np.sqrt(den)
        # Only segments not behind the current progress; nearest wins.
        d = np.where(self._cum[1:] >= self._s - 1e-9, d, np.inf)
        k = int(np.argmin(d))
        return max(self._s, float(s_all[k]))

    def step(self, dt: float) -> None:
        """Advance the walk by dt seconds.

        Args:
            dt: time step, [s] (use <= 0.1 s for smooth turns).
        """
        cfg = self.config
        if self.pausing:
            self._pause_left -= dt
            if self._pause_left <= 0.0:
                self._new_leg()
            return
        self._leg_time += dt
        pos = np.array([self.x, self.y])
        self._s = self._project(pos)
        to_goal = float(np.hypot(*(self.goal - pos)))
        if (to_goal <= cfg.arrive_tolerance and self._cum[-1] - self._s <= cfg.lookahead) or (
            self._leg_time > self._leg_timeout
        ):
            self.speed = 0.0
            if self._rng.random() < cfg.pause_probability:
                self.pausing = True
                self._pause_left = float(self._rng.uniform(cfg.pause_min, cfg.pause_max))
            else:
                self._new_leg()
            return
        carrot = self._point_at(self._s + cfg.lookahead)
        if np.hypot(*(carrot - pos)) < 1e-6:
            carrot = self.goal
        desired = math.atan2(carrot[1] - pos[1], carrot[0] - pos[0])
        err = float(wrap_angle(desired - self.yaw))
        max_turn = cfg.turn_rate_max * dt
        self.yaw = float(wrap_angle(self.yaw + min(max(err, -max_turn), max_turn)))
        remaining = max(float(self._cum[-1] - self._s), to_goal)
        target_v = min(self._leg_speed, math.sqrt(2.0 * cfg.accel * remaining)) * max(0.0, math.cos(err))
        dv = cfg.accel * dt
        self.speed = min(max(target_v, self.speed - dv), self.speed + dv)
        step = self.speed * dt
        self.x += step * math.cos(self.yaw)
        self.y += step * math.sin(self.yaw)
        self.distance_walked += step


# ---------------------------------------------------------------------------------------- replay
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
    try:
        text = fp.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise TrajectoryError(f"{fp}: cannot read trajectory CSV ({exc.__class__.__name__}: {exc})") from None
    rows: list[tuple[int, list[str]]] = []
    for lineno, row in enumerate(csv.reader(text.splitlines()), start=1):
        if not row or not "".join(row).strip() or row[0].lstrip().startswith("#"):
            continue
        rows.append((lineno, row))
    if not rows:
        raise TrajectoryError(f"{fp}: empty trajectory CSV, expected a header 't,x,y' and at least one row")
    lineno, header = rows[0]
    names = [h.strip().lower() for h in header]
    if names != ["t", "x", "y"]:
        raise TrajectoryError(f"{fp}:{lineno}: expected the header 't,x,y', got {','.join(header)!r}")
    if len(rows) < 2:
        raise TrajectoryError(f"{fp}: no data rows after the header, expected at least one 't,x,y' row")
    data = np.empty((len(rows) - 1, 3))
    for k, (lineno, row) in enumerate(rows[1:]):
        if len(row) != 3:
            raise TrajectoryError(f"{fp}:{lineno}: expected 3 values t,x,y, got {len(row)}: {','.join(row)!r}")
        try:
            vals = [float(v) for v in row]
        except ValueError:
            raise TrajectoryError(f"{fp}:{lineno}: expected numbers t,x,y, got {','.join(row)!r}") from None
        if not all(math.isfinite(v) for v in vals):
            raise TrajectoryError(f"{fp}:{lineno}: expected finite numbers, got {','.join(row)!r}")
        if k > 0 and not vals[0] > data[k - 1, 0]:
            raise TrajectoryError(
                f"{fp}:{lineno}: time {vals[0]} s is not after the previous row's {data[k - 1, 0]} s"
            )
        if room_size is not None:
            hw, hd = 0.5 * room_size[0], 0.5 * room_size[1]
            if not (-hw <= vals[1] <= hw and -hd <= vals[2] <= hd):
                raise TrajectoryError(
                    f"{fp}:{lineno}: point ({vals[1]}, {vals[2]}) m is outside the room floor "
                    f"[{-hw}, {hw}] x [{-hd}, {hd}] m"
                )
        data[k] = vals
    return data[:, 0].copy(), data[:, 1:].copy()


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


# ---------------------------------------------------------------------------------------- pybullet body
# Link table: name, parent (0 = base, k = link k-1), joint position in the parent frame [m], joint type,
# geometry ("box", half extents) or ("cyl", radius, length) or ("sph", radius), shape offset in the link
# frame [m], colour key. Heights are for a 1.70 m person and are scaled by height / 1.70.
_HIP_Z, _SHOULDER_Z = 0.90, 1.43


def _links(cfg: PersonConfig) -> list[tuple]:
    arm_y = 0.5 * cfg.shoulder_width - 0.055
    return [
        ("leg_l", 0, (0.0, 0.10, _HIP_Z), p.JOINT_REVOLUTE, ("cyl", 0.065, 0.87), (0, 0, -0.435), "trousers"),
        ("leg_r", 0, (0.0, -0.10, _HIP_Z), p.JOINT_REVOLUTE, ("cyl", 0.065, 0.87), (0, 0, -0.435), "trousers"),
        ("arm_l", 0, (0.0, arm_y, _SHOULDER_Z), p.JOINT_REVOLUTE, ("cyl", 0.055, 0.30), (0, 0, -0.15), "shirt"),
        ("arm_r", 0, (0.0, -arm_y, _SHOULDER_Z), p.JOINT_REVOLUTE, ("cyl", 0.055, 0.30), (0, 0, -0.15), "shirt"),
        ("forearm_l", 3, (0.0, 0.0, -0.30), p.JOINT_FIXED, ("cyl", 0.045, 0.30), (0, 0, -0.15), "skin"),
        ("forearm_r", 4, (0.0, 0.0, -0.30), p.JOINT_FIXED, ("cyl", 0.045, 0.30), (0, 0, -0.15), "skin"),
        ("head", 0, (0.0, 0.0, 1.59), p.JOINT_FIXED, ("sph", 0.11), (0, 0, 0), "hair"),
    ]


def _shapes(client: int, geom: tuple, offset: tuple, scale: float, rgb: tuple) -> tuple[int, int]:
    off = [v * scale for v in offset]
    kind = geom[0]
    if kind == "box":
        he = [v * scale for v in geom[1]]
        col = p.createCollisionShape(p.GEOM_BOX, halfExtents=he, collisionFramePosition=off, physicsClientId=client)
        vis = p.createVisualShape(p.GEOM_BOX, halfExtents=he, visualFramePosition=off,
                                  rgbaColor=[*rgb, 1.0], specularColor=[0, 0, 0], physicsClientId=client)
    elif kind == "cyl":
        r, length = geom[1] * scale, geom[2] * scale
        col = p.createCollisionShape(p.GEOM_CYLINDER, radius=r, height=length, collisionFramePosition=off,
                                     physicsClientId=client)
        vis = p.createVisualShape(p.GEOM_CYLINDER, radius=r, length=length, visualFramePosition=off,
                                  rgbaColor=[*rgb, 1.0], specularColor=[0, 0, 0], physicsClientId=client)
    else:
        r = geom[1] * scale
        col = p.createCollisionShape(p.GEOM_SPHERE, radius=r, collisionFramePosition=off, physicsClientId=client)
        vis = p.createVisualShape(p.GEOM_SPHERE, radius=r, visualFramePosition=off,
                                  rgbaColor=[*rgb, 1.0], specularColor=[0, 0, 0], physicsClientId=client)
    return col, vis


def build_mannequin(client: int, config: PersonConfig) -> int:
    """Create the mannequin as a fixed-base (mass 0) multibody standing at the origin.

    The base frame is on the floor between the feet, x forward. The torso (shirt colour) is the base's
    shape; legs and upper arms hang from revolute joints about y so the gait can swing them.

    Args:
        client: pybullet physics client id.
        config: look of the person.

    Returns:
        The body unique id.
    """
    s = config.height / 1.70
    colours = {"shirt": tuple(config.shirt_color), "trousers": tuple(config.trousers_color),
               "skin": tuple(config.skin_color),
               "hair": tuple(config.skin_color if config.hair_color is None else config.hair_color)}
    torso_half = (0.12, 0.5 * config.shoulder_width - 0.11, 0.29)
    base_col, base_vis = _shapes(client, ("box", torso_half), (0.0, 0.0, 1.18), s, colours["shirt"])
    links = _links(config)
    cols, viss = [], []
    for _, _, _, _, geom, off, key in links:
        c, v = _shapes(client, geom, off, s, colours[key])
        cols.append(c)
        viss.append(v)
    n = len(links)
    return p.createMultiBody(
        baseMass=0.0,
        baseCollisionShapeIndex=base_col,
        baseVisualShapeIndex=base_vis,
        basePosition=[0.0, 0.0, 0.0],
        linkMasses=[0.0] * n,
        linkCollisionShapeIndices=cols,
        linkVisualShapeIndices=viss,
        linkPositions=[[v * s for v in lk[2]] for lk in links],
        linkOrientations=[[0, 0, 0, 1]] * n,
        linkInertialFramePositions=[[0, 0, 0]] * n,
        linkInertialFrameOrientations=[[0, 0, 0, 1]] * n,
        linkParentIndices=[lk[1] for lk in links],
        linkJointTypes=[lk[3] for lk in links],
        linkJointAxis=[[0, 1, 0]] * n,
        physicsClientId=client,
    )


class Person:
    """The person in the simulated room: walking (or replay) logic plus its pybullet mannequin.

    The mannequin has mass 0 and is placed with resetBasePositionAndOrientation, so it never pushes
    anything; its collision shapes stay (sonar rays see legs and torso) but contacts with every other
    body present at construction are switched off (call disable_collisions for bodies added later).

    Attributes:
        client: pybullet client id.
        config: look and walk parameters.
        logic: the PersonWalker or TrajectoryReplay that moves it.
        body_id: the mannequin's body id.
    """

    def __init__(
        self,
        client: int,
        grid: OccupancyGrid,
        config: PersonConfig,
        rng: np.random.Generator,
        start_xy: np.ndarray | None = None,
    ) -> None:
        """Create the mannequin and its walking logic.

        Args:
            client: pybullet physics client id.
            grid: occupancy grid with the person's clearance (config.clearance).
            config: look and walk parameters; trajectory_csv switches to replay.
            rng: random generator.
            start_xy: start position, shape (2,), [m]; None draws a free cell (ignored in replay).
        """
        self.client = client
        self.config = config
        if config.trajectory_csv is not None:
            t, xy = load_trajectory(config.trajectory_csv, grid.room_size)
            self.logic: PersonWalker | TrajectoryReplay = TrajectoryReplay(t, xy, config.replay_loop)
        else:
            self.logic = PersonWalker(grid, config, rng, start_xy)
        self.body_id = build_mannequin(client, config)
        self._hidden = False
        others = [p.getBodyUniqueId(i, physicsClientId=client) for i in range(p.getNumBodies(physicsClientId=client))]
        self.disable_collisions(b for b in others if b != self.body_id)
        self._sync()

    def __repr__(self) -> str:
        x, y, yaw = self.pose()
        return f"Person(body={self.body_id}, x={x:.2f}, y={y:.2f}, yaw={yaw:.2f}, logic={self.logic!r})"

    def disable_collisions(self, bodies: Iterable[int]) -> None:
        """Switch off contacts between every link of the person and every link of the given bodies.

        Args:
            bodies: pybullet body ids.
        """
        mine = range(-1, p.getNumJoints(self.body_id, physicsClientId=self.client))
        for b in bodies:
            theirs = range(-1, p.getNumJoints(b, physicsClientId=self.client))
            for la in mine:
                for lb in theirs:
                    p.setCollisionFilterPair(self.body_id, b, la, lb, 0, physicsClientId=self.client)

    def pose(self) -> tuple[float, float, float]:
        """Ground-truth pose (x [m], y [m], yaw [rad])."""
        return self.logic.pose()

    def step(self, dt: float) -> None:
        """Advance the walk by dt seconds and move the mannequin there.

        Args:
            dt: time step, [s].
        """
        self.logic.step(dt)
        self._sync()

    @property
    def hidden(self) -> bool:
        """Whether the mannequin is hidden under the floor."""
        return self._hidden

    def set_hidden(self, hidden: bool) -> None:
        """Move the mannequin far under the floor (for background renders) or back to its pose.

        Args:
            hidden: True hides, False shows.
        """
        self._hidden = bool(hidden)
        self._sync()

    def _sync(self) -> None:
        x, y, yaw = self.logic.pose()
        z = -50.0 if self._hidden else 0.0
        quat = (0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw))
        p.resetBasePositionAndOrientation(self.body_id, (x, y, z), quat, physicsClientId=self.client)
        cfg = self.config
        phase = 2.0 * math.pi * self.logic.distance_walked / cfg.stride_length
        amp = cfg.swing_amplitude * min(1.0, self.logic.speed / cfg.speed_max)
        swing = amp * math.sin(phase)
        for j, angle in ((0, swing), (1, -swing), (2, -0.7 * swing), (3, 0.7 * swing)):
            p.resetJointState(self.body_id, j, angle, physicsClientId=self.client)

"""The walking person's look and walk: its configuration (and a distractor's) and the random-destination walker."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace

import numpy as np

from nao_bt.conventions import wrap_angle
from nao_bt.errors import ConfigError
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

"""When a map learned from a walker has stopped growing: tracked time, the walker's track, and the stop rules."""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

import numpy as np

from nao_bt.errors import ConfigError

#: learn_map's stop rules (PersonLearningConfig.stop_rule).
STOP_RULES: tuple[str, ...] = ("insertions", "track", "visited", "budget")


@dataclass(frozen=True)
class PersonLearningConfig:
    """When watching the person has taught the map enough (the paper: "until most of the free space has been visited").

    Attributes:
        stop_rule: "insertions": done once no neuron was inserted for ``quiet_seconds`` of watch time
            (the GWR "grows only when novelty is detected"); "track": done once no neuron was inserted
            for ``quiet_seconds`` of tracked time (the ceiling camera saw the person) and the person's
            own track, counted in cells of ``track_cell_px``, grew by at most ``track_growth`` of its
            cells over those seconds (the person has been everywhere it goes); "visited": done once
            the track alone grew by at most ``track_growth`` over the last ``quiet_seconds`` of tracked
            time, insertions or not (the paper's "until most of the free space has been visited");
            "budget": never done (watch the whole time budget).
        quiet_seconds: the quiet time of the rules, [s].
        track_cell_px: side of a square track cell, [px] (the GWR's sigma).
        track_growth: the track and visited rules' largest relative growth of the track's cells over the last
            quiet_seconds of tracked time, [1].
        min_neurons: never done with fewer neurons than this, [neurons].
    """

    stop_rule: str = "visited"
    quiet_seconds: float = 60.0  # [s]
    track_cell_px: float = 20.0  # [px]
    track_growth: float = 0.02  # [1]
    min_neurons: int = 10  # [neurons]

    def __post_init__(self) -> None:
        n = type(self).__name__
        if self.stop_rule not in STOP_RULES:
            raise ConfigError(f"{n}.stop_rule: expected one of {', '.join(STOP_RULES)}, got {self.stop_rule!r}")
        check_growth_fields(n, self.quiet_seconds, self.track_cell_px, self.track_growth, self.min_neurons)


def check_growth_fields(owner: str, quiet_seconds: float, track_cell_px: float, track_growth: float,
                        min_neurons: int) -> None:
    """ConfigError unless quiet_seconds, track_growth >= 0, track_cell_px > 0 (finite) and min_neurons >= 2.

    Args:
        owner: the configuration class's name, for the message.
        quiet_seconds: [s].
        track_cell_px: [px].
        track_growth: [1].
        min_neurons: [neurons].
    """
    for name, v, lo_open in (("quiet_seconds", quiet_seconds, False), ("track_growth", track_growth, False),
                             ("track_cell_px", track_cell_px, True)):
        if (isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0.0
                or (lo_open and v == 0.0)):
            raise ConfigError(f"{owner}.{name}: expected a finite number {'>' if lo_open else '>='} 0, got {v!r}")
    if isinstance(min_neurons, bool) or not isinstance(min_neurons, int) or min_neurons < 2:
        raise ConfigError(f"{owner}.min_neurons: expected an integer >= 2, got {min_neurons!r}")


class GrowthWatch:
    """Tracked time, the time the map last grew, and the cells the walker's track has been in.

    Each ``see`` stands for one new ceiling image: with a position, the time since the previous
    tracked image counts as tracked time and the position's cell is marked; without one (walker
    not tracked) the track is broken and the next image adds no time. ``grew`` marks the map as
    grown now (the caller decides what counts as growth).

    Attributes:
        cell_px: side of a track cell, [px].
        walked_s: tracked time so far, [s].
        last_growth_s: tracked time the map last grew (0 at the start), [s].
        cells: track cells the walker has been in, (column, row) pairs.
        last_t: time of the previous tracked image, [s], or None at the start and after a gap.
    """

    def __init__(self, cell_px: float) -> None:
        self.cell_px = float(cell_px)
        self.walked_s = 0.0
        self.last_growth_s = 0.0
        self.cells: set[tuple[int, int]] = set()
        self.last_t: float | None = None
        self._history_s: list[float] = [0.0]  # tracked times at which the cell count changed
        self._history_n: list[int] = [0]  # ... and the count from then on

    def __repr__(self) -> str:
        return f"GrowthWatch(tracked={self.walked_s:.1f} s, quiet={self.quiet_s:.1f} s, cells={len(self.cells)})"

    def see(self, xi: np.ndarray | None, t: float) -> None:
        """One ceiling image: the walker at ``xi`` (shape (2,), [px]) at time ``t`` [s], or not tracked (None)."""
        if xi is None:
            self.last_t = None
            return
        if self.last_t is not None and t > self.last_t:
            self.walked_s += t - self.last_t
        self.last_t = t
        cell = (int(math.floor(float(xi[0]) / self.cell_px)), int(math.floor(float(xi[1]) / self.cell_px)))
        if cell not in self.cells:
            self.cells.add(cell)
            if self._history_s[-1] == self.walked_s:
                self._history_n[-1] = len(self.cells)
            else:
                self._history_s.append(self.walked_s)
                self._history_n.append(len(self.cells))

    def grew(self) -> None:
        """The map grew now."""
        self.last_growth_s = self.walked_s

    @property
    def quiet_s(self) -> float:
        """Tracked time since the map last grew, [s]."""
        return self.walked_s - self.last_growth_s

    def cells_at(self, walked_s: float) -> int:
        """Track cells marked up to a tracked time, [cells] (0 before the first)."""
        k = bisect.bisect_right(self._history_s, walked_s) - 1
        return self._history_n[k] if k >= 0 else 0

    def track_growth(self, over_s: float) -> float:
        """Relative growth of the track's cells over the last ``over_s`` seconds of tracked time, [1] (inf from none)."""
        before = self.cells_at(self.walked_s - over_s)
        now = len(self.cells)
        if before == 0:
            return math.inf if now else 0.0
        return (now - before) / before

    def settled(self, n_neurons: int, min_neurons: int, quiet_seconds: float, max_track_growth: float) -> bool:
        """Enough neurons, no growth for quiet_seconds of tracked time, and the track grew by at most max_track_growth."""
        return (n_neurons >= min_neurons and self.walked_s >= quiet_seconds and self.quiet_s >= quiet_seconds
                and self.track_growth(quiet_seconds) <= max_track_growth)


def person_map_done(config: PersonLearningConfig, watch: GrowthWatch, n_neurons: int, since_insert_s: float) -> bool:
    """learn_map's stop rule (PersonLearningConfig.stop_rule): has the map stopped growing?

    Args:
        config: the rule and its parameters.
        watch: the person's tracked time, track and last insertion (GrowthWatch.grew at each insertion).
        n_neurons: the map's neurons now.
        since_insert_s: watch time since the last insertion (or the start), tracked or not, [s].

    Returns:
        True when the rule says the map is done.
    """
    if config.stop_rule == "budget" or n_neurons < config.min_neurons:
        return False
    if config.stop_rule == "insertions":
        return since_insert_s >= config.quiet_seconds
    if config.stop_rule == "visited":
        return (watch.walked_s >= config.quiet_seconds
                and watch.track_growth(config.quiet_seconds) <= config.track_growth)
    return watch.settled(n_neurons, config.min_neurons, config.quiet_seconds, config.track_growth)

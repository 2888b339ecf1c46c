"""Tests for the experimenter's rearrangements: objects moved to candidates, the late obstacle placed and removed, the schedules."""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

from nao_bt.experiment import adaptation, object_finding
from nao_bt.experiment.config import ProtocolConfig
from nao_bt.experiment.object_finding import object_summary, placement_schedule
from nao_bt.model.config import MapConfig
from nao_bt.paths import WORLDS_DIR
from nao_bt.sim.loader import load_world
from nao_bt.sim.rearrange import add_furniture, place_objects, remove_furniture
from nao_bt.sim.world import World


@pytest.fixture(scope="module")
def world() -> Iterator[World]:
    with World(load_world(WORLDS_DIR / "home.yaml"), seed=3) as w:
        yield w


def robot_free(world: World, xy: tuple[float, float]) -> bool:
    return bool(world.occupancy("robot").is_free(np.array([xy], float))[0])


def test_placed_floor_object_moves_its_body_and_its_footprint(world: World) -> None:
    """Moving the plant to a candidate moves its body and frees its old footprint on the grid while blocking the new one."""
    plant = next(o for o in world.config.objects if o.name == "plant")
    old, new = plant.placements[0], plant.placements[2]
    assert robot_free(world, (new.x, new.y))  # free before it moves there
    place_objects(world, {"plant": new})
    try:
        assert world.object_position("plant") == pytest.approx((new.x, new.y, new.z))
        assert not robot_free(world, (new.x, new.y))
        assert world.occupancy("person").is_free(np.array([[old.x, old.y]]))[0]
    finally:
        place_objects(world, {"plant": old})
    assert robot_free(world, (new.x, new.y))


def test_late_obstacle_is_absent_until_added_and_gone_after_removal(world: World) -> None:
    """A built world lacks the late obstacle; adding blocks its spot and shows in the ceiling image, removing restores both."""
    piece = world.config.late_obstacle
    spot = (piece.x, piece.y)
    assert piece.name not in world.scene.furniture and robot_free(world, spot)
    before = world.render_empty_ceiling()
    add_furniture(world, piece)
    assert not robot_free(world, spot) and piece.name in world.scene.furniture
    assert np.count_nonzero(np.any(world.render_empty_ceiling() != before, axis=-1)) > 100
    remove_furniture(world, piece.name)
    assert robot_free(world, spot) and piece.name not in world.scene.furniture
    assert np.array_equal(world.render_empty_ceiling(), before)


@dataclass
class FakeProtocol:
    """Stands in for Protocol in run_narrow_path: records whether the obstacle stood during each run and drive.

    Attributes:
        session: world, map (None) and command.
        config: the protocol configuration.
        seen: (phase, obstacle present) per tree run and oracle drive.
    """

    session: Any
    config: ProtocolConfig
    seen: list[tuple[str, bool]] = field(default_factory=list)
    result: Any = field(default_factory=lambda: SimpleNamespace(extra={}))

    def _present(self) -> bool:
        return self.session.world.config.late_obstacle.name in self.session.world.scene.furniture

    def _settle(self) -> None:
        pass

    def _run(self, task: str, max_time: float, phase: str, main: str | None = None) -> None:
        self.seen.append((phase, self._present()))

    def _score(self, task: str, row: int, goal: np.ndarray, success_m: float, duration: float) -> Any:
        return SimpleNamespace(success=False, time_to_goal=duration, reflex_activations=0, task=task)

    map_config: MapConfig = field(default_factory=MapConfig)

    def _oracle_trial(self, start: Any, goal: np.ndarray, task: str, limits: Any, phase: str) -> float:
        self.seen.append((phase, self._present()))
        return 1.0


def test_late_obstacle_stands_only_during_its_tests(world: World) -> None:
    """run_narrow_path places the obstacle for the marked test's trials and oracle only, not for the others or the recovery."""
    cfg = ProtocolConfig(narrow_trials=3, recovery_trials=2)
    fake = FakeProtocol(SimpleNamespace(world=world, map=None, command=None, log=SimpleNamespace(rows=[])), cfg)
    adaptation.run_narrow_path(fake)
    marked = sum(t.late_obstacle for t in world.config.narrow_path)
    plain = len(world.config.narrow_path) - marked
    per_test = [("narrow_path", False)] * 3 + [("oracle", False), ("oracle_limited", False)]
    assert fake.seen == per_test * plain + ([("narrow_path", True)] * 3 + [("oracle", True), ("oracle_limited", True)]
                                            + [("narrow_path", False)] * 2) * marked
    assert world.config.late_obstacle.name not in world.scene.furniture
    tests = fake.result.extra["narrow_path"]["tests"]
    assert [t["test"] for t in tests] == list(range(1, len(world.config.narrow_path) + 1))


def test_schedule_is_deterministic_and_moves_every_object() -> None:
    """The same seed gives the same schedule; experiment 0 keeps the file's placements, later ones move each object."""
    counts = [4, 1, 3, 2]
    a = placement_schedule(counts, 20, np.random.default_rng(7))
    assert np.array_equal(a, placement_schedule(counts, 20, np.random.default_rng(7)))
    assert not np.array_equal(a, placement_schedule(counts, 20, np.random.default_rng(8)))
    assert a.shape == (20, 4) and np.all(a[0] == 0) and np.all(a[:, 1] == 0)
    assert np.all((a >= 0) & (a < np.array(counts)))
    movable = np.array(counts) > 1
    assert np.all(a[1:, movable] != a[:-1, movable])
    assert all(len(set(a[:, j])) == n for j, n in enumerate(counts))


def test_object_summary_gives_wilson_intervals() -> None:
    """Two successes in four trials give 50 % with the Wilson interval (0.150, 0.850), at each radius."""
    trials = [{"object": "book", "found_px": k < 2, "found_m": k < 1} for k in range(4)]
    s = object_summary(trials)
    assert s["book"]["trials"] == 4 and s["book"]["rate_px"] == 0.5 and s["book"]["rate_m"] == 0.25
    assert s["book"]["ci_px"] == pytest.approx([0.150, 0.850], abs=1e-3)
    assert s["all"]["found_px"] == 2


def test_later_experiments_move_the_objects_and_forget_the_views(world: World, monkeypatch) -> None:
    """From the second experiment on, every object stands at its scheduled placement and the map explores with no views."""
    explored: list[int] = []
    placements: list[dict[str, tuple[float, float]]] = []

    def trial(protocol: Any, name: str) -> dict[str, Any]:
        if name == world.object_names[0]:
            placements.append({n: world.object_position(n)[:2] for n in world.object_names})
        return {"object": name, "error_px": 0.0, "found_px": True, "found_m": True}

    smap = SimpleNamespace(config=SimpleNamespace(appearance=None), appearance=SimpleNamespace(n_sets=5))
    session = SimpleNamespace(world=world, map=smap, command=None, rng=np.random.default_rng(1))
    fake = SimpleNamespace(session=session, config=ProtocolConfig(object_experiments=3),
                           result=SimpleNamespace(extra={}))
    fake.explore = lambda: explored.append(smap.appearance.n_sets)
    monkeypatch.setattr(object_finding, "object_trial", trial)
    start = {o.name: o.placement for o in world.config.objects}
    try:
        object_finding.run_object_finding(fake)
        assert all(o.placement == start[o.name] for o in world.config.objects)  # put back afterwards
    finally:
        place_objects(world, start)
    assert explored == [0, 0]
    schedule = placement_schedule([len(o.placements) for o in world.config.objects], 3, np.random.default_rng(1))
    for k, row in enumerate(schedule):
        want = {o.name: (o.placements[i].x, o.placements[i].y) for o, i in zip(world.config.objects, row)}
        assert placements[k] == {n: pytest.approx(v) for n, v in want.items()}
    assert math.isclose(fake.result.extra["find_object"]["summary"]["all"]["rate_px"], 1.0)

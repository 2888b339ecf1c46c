"""Tests of learn_map's stop rules (nao_bt.model.map_growth) and of the coverage figure they are judged by."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from nao_bt.errors import ConfigError
from nao_bt.experiment.trial_scoring import map_coverage
from nao_bt.model.map_growth import GrowthWatch, PersonLearningConfig, person_map_done
from nao_bt.sim.occupancy import OccupancyConfig, OccupancyGrid


def _walk(watch: GrowthWatch, points: np.ndarray, t0: float, dt: float = 0.1) -> float:
    """Feed one image per point, dt apart; returns the time after the last."""
    for k, p in enumerate(points):
        watch.see(p, t0 + dt * k)
    return t0 + dt * len(points)


LOOP = np.stack([100 + 30 * np.cos(np.linspace(0, 2 * np.pi, 100)), 100 + 30 * np.sin(np.linspace(0, 2 * np.pi, 100))], 1)
LINE = np.stack([np.linspace(0.0, 300.0, 600), np.full(600, 50.0)], axis=1)  # 60 s, a new 20 px cell every 4 s


def test_track_rule_waits_while_the_person_still_reaches_new_floor():
    """With no insertion for quiet_seconds but the person's track still growing, the track rule says not done."""
    cfg = PersonLearningConfig(stop_rule="track", quiet_seconds=10.0, min_neurons=2)
    w = GrowthWatch(cfg.track_cell_px)
    t = _walk(w, LINE, 0.0)
    assert w.quiet_s >= cfg.quiet_seconds
    assert not person_map_done(cfg, w, 20, since_insert_s=t)


def test_track_rule_fires_once_the_person_only_walks_known_floor():
    """Walking a known loop with no insertion for quiet_seconds of tracked time ends learning under the track rule."""
    cfg = PersonLearningConfig(stop_rule="track", quiet_seconds=30.0, min_neurons=2)
    w = GrowthWatch(cfg.track_cell_px)
    t = _walk(w, LOOP, 0.0)
    w.grew()  # the last insertion, after 10 s
    t = _walk(w, LOOP, t)
    assert not person_map_done(cfg, w, 20, since_insert_s=10.0)
    for _ in range(3):
        t = _walk(w, LOOP, t)
    assert person_map_done(cfg, w, 20, since_insert_s=40.0)


def test_untracked_time_does_not_count_towards_the_track_rule():
    """Images without the person (lost, or hidden) add no tracked time, so they cannot end learning by themselves."""
    cfg = PersonLearningConfig(stop_rule="track", quiet_seconds=30.0, min_neurons=2)
    w = GrowthWatch(cfg.track_cell_px)
    _walk(w, LOOP[:10], 0.0)
    for k in range(600):
        w.see(None, 1.0 + 0.1 * k)
    assert w.walked_s < 1.0
    assert not person_map_done(cfg, w, 20, since_insert_s=61.0)


def test_insertions_rule_fires_on_watch_time_alone():
    """The insertions rule ends learning after quiet_seconds of watch time without an insertion, track or not."""
    cfg = PersonLearningConfig(stop_rule="insertions", quiet_seconds=10.0, min_neurons=2)
    w = GrowthWatch(cfg.track_cell_px)
    _walk(w, LINE, 0.0)
    assert not person_map_done(cfg, w, 20, since_insert_s=9.9)
    assert person_map_done(cfg, w, 20, since_insert_s=10.0)


def test_budget_rule_never_fires():
    """With stop_rule budget the map is never done by the rule (the time budget ends learning)."""
    cfg = PersonLearningConfig(stop_rule="budget", quiet_seconds=1.0, min_neurons=2)
    w = GrowthWatch(cfg.track_cell_px)
    _walk(w, np.tile(LOOP, (5, 1)), 0.0)
    assert not person_map_done(cfg, w, 100, since_insert_s=1e6)


def test_no_rule_fires_below_min_neurons():
    """A quiet map with fewer than min_neurons neurons is not done under either rule."""
    for rule in ("insertions", "track"):
        cfg = PersonLearningConfig(stop_rule=rule, quiet_seconds=1.0, min_neurons=10)
        w = GrowthWatch(cfg.track_cell_px)
        _walk(w, np.tile([[50.0, 50.0]], (100, 1)), 0.0)
        assert not person_map_done(cfg, w, 9, since_insert_s=100.0)
        assert person_map_done(cfg, w, 10, since_insert_s=100.0)


def test_unknown_stop_rule_is_a_config_error():
    """PersonLearningConfig with an unknown stop_rule raises ConfigError naming the field."""
    with pytest.raises(ConfigError, match="stop_rule"):
        PersonLearningConfig(stop_rule="never")


def test_coverage_counts_the_free_floor_of_a_room_wider_than_deep():
    """Neurons laid over exactly the free floor of a 4 x 1 m room cover all of it (cells taken as x, y, not y, x)."""
    grid = OccupancyGrid((4.0, 1.0), config=OccupancyConfig(0.05, 0.0))
    ceiling = SimpleNamespace(floor_to_pixel=lambda p: 100.0 * np.asarray(p, float) + 200.0)  # 100 px per m
    world = SimpleNamespace(occupancy=lambda kind: grid, ceiling=ceiling)
    xs, ys = np.meshgrid(np.arange(-1.9, 2.0, 0.2), (-0.25, 0.25))
    pos = ceiling.floor_to_pixel(np.stack([xs.ravel(), ys.ravel()], 1))
    smap = SimpleNamespace(n_neurons=len(pos), graph=SimpleNamespace(positions=lambda: pos),
                           config=SimpleNamespace(gwr=SimpleNamespace(sigma=20.0)))  # 2 sigma = 0.4 m
    assert map_coverage(world, smap) == pytest.approx(1.0)
    west = pos[pos[:, 0] < 200.0]  # neurons over x < 0 only: they reach 0.4 m past the last one, x = -0.1 m
    smap.graph = SimpleNamespace(positions=lambda: west)
    assert map_coverage(world, smap) == pytest.approx((2.0 + 0.3) / 4.0, abs=0.02)


def test_visited_rule_fires_when_the_track_stops_growing_despite_insertions():
    """The visited rule ends learning once the person's track stopped reaching new cells, though neurons are still inserted."""
    cfg = PersonLearningConfig(stop_rule="visited", quiet_seconds=20.0, min_neurons=2)
    w = GrowthWatch(cfg.track_cell_px)
    t = _walk(w, LINE[:200], 0.0)  # 20 s into new floor
    assert not person_map_done(cfg, w, 20, since_insert_s=0.0)
    t = _walk(w, LOOP, t)  # a first lap (10 s) into new cells, a neuron inserted on it
    w.grew()
    assert not person_map_done(cfg, w, 20, since_insert_s=0.0)
    for _ in range(2):  # 20 s more round the same loop: no new cell, neurons still inserted
        t = _walk(w, LOOP, t)
        w.grew()
    assert person_map_done(cfg, w, 20, since_insert_s=0.0)


def test_growth_plot_is_a_png(tmp_path):
    """plot_map_growth writes a PNG of coverage, neurons and edges over watch time, stop marks included."""
    from nao_bt.experiment.plots import plot_map_growth

    samples = [{"t": float(t), "coverage": min(1.0, t / 100.0), "neurons": t // 5, "edges": t // 3} for t in range(0, 200, 10)]
    path = tmp_path / "growth.png"
    plot_map_growth(path, {"a": samples, "b": samples[:10]}, stops={"a": 150.0})
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def _observe_loop(tmp_path, rule: str, seconds: float) -> tuple[object, list]:
    """ObservePerson on a learned corridor map while the person walks a small loop in it for ``seconds``."""
    import dataclasses

    from bt_fakes import Harness, corridor_map, estimate, observation, write_tree

    m = corridor_map()
    m.config = dataclasses.replace(m.config, person_learning=PersonLearningConfig(stop_rule=rule, quiet_seconds=5.0))
    h = Harness(write_tree(tmp_path, '<ObservePerson max_seconds="900"/>'), m)
    for k in range(int(seconds * 10)):
        t = 0.1 * k
        xy = (100 + 20 * np.cos(t), 120 + 10 * np.sin(t))
        h.tick(observation(t), estimate((0, 0), 0.0, person_xy=xy, t=t))
        if h.tree.root.status.name != "RUNNING":
            break
    return h.tree.root.status.name, h.io.drain_events()


def test_observe_person_ends_when_the_model_says_the_floor_was_visited(tmp_path):
    """With the visited rule, ObservePerson succeeds once the person only walks floor its track already holds."""
    status, events = _observe_loop(tmp_path, "visited", 20.0)
    done = [e for e in events if e["event"] == "map_learned"]
    assert status == "SUCCESS" and done and done[0]["rule"] == "visited"


def test_observe_person_keeps_watching_under_the_budget_rule(tmp_path):
    """With the budget rule, the same walk leaves ObservePerson running (the time budget ends it)."""
    status, events = _observe_loop(tmp_path, "budget", 20.0)
    assert status == "RUNNING" and not any(e["event"] == "map_learned" for e in events)

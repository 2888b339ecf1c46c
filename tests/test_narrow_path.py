"""The paper's Figure 7 in the simulated home: the sonar reflex lowers the connection into the 25 cm gap
between sofa and tea table (Eqs. 35-38), and the next trial from the same start goes round the table.

One module fixture runs the whole experiment once in PyBullet DIRECT (about 15-30 s of wall time): a
map learned from a person walking both routes (through the gap and south round the tea table), then
trial 1 (30 s) and trial 2 (until the robot reaches the standing person) from the same start, with the
real tracker, the SonarReflex and NavigateDNF leaves and the walk engine. Ground truth is used only to
build the person's trajectory (floor points seen by the ceiling camera) and to score.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from nao_bt.bt.context import TreeContext
from nao_bt.bt.xml_loader import load_tree
from nao_bt.experiment.session import Session
from nao_bt.model.config import MapConfig
from nao_bt.model.sensorimotor_map import SensorimotorMap
from nao_bt.paths import WORLDS_DIR
from nao_bt.sim.loader import load_world
from nao_bt.sim.world import World
from nao_bt.types import STOP

START = (0.5, 1.75, math.pi)  # east of the gap, facing west along it [m, m, rad]
PERSON = (-1.4, 1.95)  # west of the gap, in front of the sofa [m]
EAST_MOUTH = (-0.1, 1.95)  # where the gap begins, at the tea table's east edge [m]
TABLE_X = (-1.1, -0.1)  # the tea table's extent along x [m]
TABLE_SOUTH_Y = 1.325  # the tea table's south edge [m]
REACHED_M = 0.75  # the protocol's person success distance, centre to centre [m]
TRIAL_1_S = 30.0  # trial 1 is cut here: enough to meet the gap and adapt [s]
TRIAL_2_S = 120.0  # [s]

TREE = """<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <ReactiveSequence>
      <SetTargetPerson min_confidence="0.2" hold_seconds="2"/>
      <ReactiveFallback>
        <SonarReflex/>
        <NavigateDNF goal_distance="0" speed="0.6"/>
      </ReactiveFallback>
    </ReactiveSequence>
  </BehaviorTree>
</root>
"""


def _polyline(points: list[tuple[float, float]], step: float = 0.03) -> np.ndarray:
    """Points every ``step`` metres along a polyline, shape (n, 2), [m]."""
    out = []
    for a, b in zip(points[:-1], points[1:]):
        a_, b_ = np.asarray(a, float), np.asarray(b, float)
        n = max(int(np.linalg.norm(b_ - a_) / step), 1)
        out.extend(a_ + (b_ - a_) * k / n for k in range(n))
    return np.array(out)


@dataclass
class Trial:
    """One trial's ground truth and what the map looked like after it.

    Attributes:
        xy: robot positions, shape (n, 2), [m].
        reached: the robot came within REACHED_M of the person.
        duration: simulated time, [s].
        reflex_on: number of reflex activations.
        weights: connection weights after the trial, shape (E,).
    """

    xy: np.ndarray
    reached: bool
    duration: float
    reflex_on: int
    weights: np.ndarray


@dataclass
class Experiment:
    """The map and both trials.

    Attributes:
        floor: neuron positions on the floor, shape (m, 2), [m] (ground truth, for scoring).
        edges: connections, shape (E, 2).
        gap_route: indices of the connections north of the tea table (both ends at y > 1.6 m).
        south_route: indices of the connections south of it (both ends at y < 1.4 m).
        trials: trial 1 and trial 2.
    """

    floor: np.ndarray
    edges: np.ndarray
    gap_route: np.ndarray
    south_route: np.ndarray
    trials: list[Trial]


def _run_trial(world: World, session: Session, tree_file: Path, context: TreeContext, limit: float) -> Trial:
    world.teleport_robot(*START)
    session.command = STOP
    for _ in range(10):  # let the tracker find the robot where the experimenter put it
        obs = world.tick(STOP)
        session.tracker.update(obs.ceiling_image, obs.t)
    tree = load_tree(tree_file, context)
    tree.setup()
    t0, row0, ev0 = world.t, len(session.log.rows), len(session.log.events)
    reached = False
    while world.t - t0 < limit - 1e-9:
        session.tick(tree)
        gt = world.ground_truth()
        if math.hypot(gt.robot_x - PERSON[0], gt.robot_y - PERSON[1]) <= REACHED_M:
            reached = True
            break
    tree.interrupt()
    session.command = STOP
    xy = np.array([(r[2], r[3]) for r in session.log.rows[row0:]], dtype=float)
    reflex = sum(1 for e in session.log.events[ev0:] if e.get("event") == "reflex_on")
    return Trial(xy, reached, world.t - t0, reflex, session.map.graph.weights().copy())


@pytest.fixture(scope="module")
def experiment(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Experiment]:
    """Learn the two-route map, then run trial 1 and trial 2 from the same start (the map adapts in between)."""
    cfg = load_world(WORLDS_DIR / "home.yaml")
    cfg = dataclasses.replace(cfg, head=dataclasses.replace(cfg.head, enabled=False))
    world = World(cfg, seed=0)
    try:
        world.set_person_walking(False, at=PERSON)
        start = (START[0], START[1])
        gap = [start, (0.05, 1.95), (-0.6, 1.95), (-1.25, 1.95), PERSON]
        south = [start, (0.6, 1.1), (0.25, 0.6), (-0.6, 0.5), (-1.4, 0.6), (-1.75, 1.2), PERSON]
        walk: list[tuple[float, float]] = []
        for _ in range(6):
            walk += gap + gap[::-1][1:] + south[1:] + south[::-1][1:]
        smap = SensorimotorMap(MapConfig())
        smap.learn_trajectory(world.ceiling.floor_to_pixel(_polyline(walk)))
        session = Session(world, seed=0, sensorimotor_map=smap)
        context = TreeContext(extractor=session.extractor, map_factory=lambda: SensorimotorMap(MapConfig()),
                              control_period=cfg.rates.control_period, clock=lambda: world.t)
        tree_file = tmp_path_factory.mktemp("fig7") / "fig7.xml"
        tree_file.write_text(TREE)
        floor = world.ceiling.pixel_to_floor(smap.graph.positions())
        edges = smap.graph.edges()
        ys = floor[edges][:, :, 1]
        gap_route = np.flatnonzero(ys.min(axis=1) > 1.6)
        south_route = np.flatnonzero(ys.max(axis=1) < 1.4)
        trials = [_run_trial(world, session, tree_file, context, limit) for limit in (TRIAL_1_S, TRIAL_2_S)]
        yield Experiment(floor, edges, gap_route, south_route, trials)
    finally:
        world.close()


def _in_gap_band(xy: np.ndarray) -> np.ndarray:
    """Positions north of the tea table within its x extent (in or at the gap), shape (n,) bool."""
    return (xy[:, 0] > TABLE_X[0]) & (xy[:, 0] < TABLE_X[1]) & (xy[:, 1] > 1.7)


def test_map_offers_both_routes(experiment: Experiment) -> None:
    """Premise: the learned map has connections through the gap and connections south of the tea table."""
    through = experiment.floor[experiment.edges[experiment.gap_route]]
    assert np.any((through[:, :, 0] > TABLE_X[0]) & (through[:, :, 0] < TABLE_X[1]))
    assert experiment.south_route.size >= 3


def test_first_trial_heads_for_the_gap_and_meets_the_reflex(experiment: Experiment) -> None:
    """Trial 1 takes the gap route: the robot comes within 0.6 m of the gap's mouth and the reflex fires."""
    first = experiment.trials[0]
    d = np.hypot(first.xy[:, 0] - EAST_MOUTH[0], first.xy[:, 1] - EAST_MOUTH[1])
    assert d.min() < 0.6
    assert first.reflex_on >= 1


def test_first_trial_lowers_the_gap_connection(experiment: Experiment) -> None:
    """Eqs. 37-38: after trial 1 a connection of the gap route has fallen under 0.5; the south route stays above 0.9."""
    w = experiment.trials[0].weights
    assert w[experiment.gap_route].min() < 0.5
    assert w[experiment.south_route].min() > 0.9


def test_second_trial_goes_round_the_table(experiment: Experiment) -> None:
    """Figure 7: trial 2 from the same start avoids the gap and passes south of the tea table."""
    second = experiment.trials[1]
    assert not np.any(_in_gap_band(second.xy))
    south_of_table = (second.xy[:, 0] > TABLE_X[0]) & (second.xy[:, 0] < TABLE_X[1]) & (second.xy[:, 1] < TABLE_SOUTH_Y)
    assert np.any(south_of_table)
    d = np.hypot(second.xy[:, 0] - EAST_MOUTH[0], second.xy[:, 1] - EAST_MOUTH[1])
    assert d.min() > 0.5


def test_second_trial_reaches_the_person_without_fighting_the_gap(experiment: Experiment) -> None:
    """Trial 2 reaches the standing person and needs the reflex less often than trial 1."""
    first, second = experiment.trials
    assert second.reached
    assert second.reflex_on < first.reflex_on

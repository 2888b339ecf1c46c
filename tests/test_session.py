"""Tests of the run loop's one tick (nao_bt/experiment/session.py Session.tick) as the run and the experimenter use it."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import py_trees
import pytest

from nao_bt.bt.blackboard import OBSERVATION
from nao_bt.experiment.experimenter import DriveLimits, drive_oracle, robot_limits, settle
from nao_bt.model.config import DNFConfig, MapConfig, ObstacleConfig
from nao_bt.experiment.session import TRAJECTORY_COLUMNS, Session
from nao_bt.paths import WORLDS_DIR
from nao_bt.sim.loader import load_world
from nao_bt.sim.world import World
from nao_bt.types import STOP, Command


@pytest.fixture(scope="module")
def world() -> Iterator[World]:
    w = World(load_world(WORLDS_DIR / "home.yaml"), seed=0)
    yield w
    w.close()


@pytest.fixture
def session(world: World) -> Session:
    s = Session(world, seed=0)
    calls: list[float] = []
    update = s.tracker.update

    def counting(image, t):  # noqa: ANN001, ANN202
        calls.append(t)
        return update(image, t)

    s.tracker.update = counting  # type: ignore[method-assign]
    s.tracker_calls = calls  # type: ignore[attr-defined]
    return s


class Drive(py_trees.behaviour.Behaviour):
    """A leaf that writes one command to the blackboard every tick and keeps running."""

    def __init__(self, command: Command) -> None:
        super().__init__("Drive")
        self.command = command
        self.bb = self.attach_blackboard_client(namespace="/nao")
        self.bb.register_key("command", access=py_trees.common.Access.WRITE)

    def update(self) -> py_trees.common.Status:
        self.bb.command = self.command
        return py_trees.common.Status.RUNNING


def test_settle_updates_the_tracker_but_logs_and_posts_nothing(session: Session) -> None:
    """Settling steps world and tracker every tick, appends no row and leaves the blackboard's observation unset."""
    t0 = session.world.t
    settle(session, 0.5)
    assert len(session.tracker_calls) == 5 and session.world.t == pytest.approx(t0 + 0.5)
    assert session.log.rows == []
    assert session.io.client.get(OBSERVATION) is None
    assert session.command == STOP


def test_oracle_logs_every_tick_with_its_phase_and_command(session: Session) -> None:
    """The oracle's ticks are recorded with phase 'oracle' and the command it drove, the tracker seeing each."""
    x, y, yaw = session.world.nao.pose()
    drive_oracle(session, np.array([x - np.cos(yaw), y - np.sin(yaw)]), max_time=0.5, success_m=0.01)
    rows = session.log.rows
    phase = TRAJECTORY_COLUMNS.index("phase")
    cmd_theta = TRAJECTORY_COLUMNS.index("cmd_theta")
    assert len(rows) == len(session.tracker_calls) == 5
    assert {r[phase] for r in rows} == {"oracle"}
    assert all(abs(r[cmd_theta]) > 0.5 for r in rows)  # the goal is behind: it turns


def test_oracle_with_the_robots_limits_turns_no_faster_than_eq26s_c_o(session: Session) -> None:
    """With robot_limits the oracle turning towards a goal behind it commands the DNF's c_o = 0.3, not the full turn."""
    x, y, yaw = session.world.nao.pose()
    limits = robot_limits(MapConfig())
    assert limits == DriveLimits(forward=1.0, turn=0.3)
    drive_oracle(session, np.array([x - np.cos(yaw), y - np.sin(yaw)]), max_time=0.5, success_m=0.01,
                 limits=limits, phase="oracle_limited")
    cmd_theta = TRAJECTORY_COLUMNS.index("cmd_theta")
    assert max(abs(r[cmd_theta]) for r in session.log.rows) == pytest.approx(0.3)
    assert {r[TRAJECTORY_COLUMNS.index("phase")] for r in session.log.rows} == {"oracle_limited"}


def test_robot_limits_take_the_faster_of_navigation_and_reflex_turns() -> None:
    """A reflex turning faster (Eq. 36's c_o = 0.5) than the DNF (Eq. 26's c_o = 0.2) sets the oracle's turn limit."""
    cfg = MapConfig(dnf=DNFConfig(c_o=0.2), obstacle=ObstacleConfig(c_o=0.5))
    assert robot_limits(cfg).turn == 0.5


def test_tree_tick_posts_the_observation_and_sends_the_tree_command(session: Session) -> None:
    """With a tree the tick posts the observation, logs a row and sends the tree's command on the next tick."""
    tree = py_trees.trees.BehaviourTree(Drive(Command(x=0.5)))
    tree.setup()
    session.tick(tree)
    assert session.io.client.get(OBSERVATION) is session.observation
    assert session.command == Command(x=0.5)
    assert len(session.log.rows) == 1 == len(session.tracker_calls)


def test_realtime_ticks_take_a_control_period_each(world: World) -> None:
    """A real-time session's ticks end one control period apart on the wall clock, none late for a light tick."""
    import time

    s = Session(world, seed=0, realtime=True)
    period = world.config.rates.control_period
    s.tick(command=STOP, record=False)
    t0 = time.perf_counter()
    for _ in range(3):
        s.tick(command=STOP, record=False)
    assert time.perf_counter() - t0 >= 3 * period - 1e-3
    assert s.pacer.ticks == 4


class LookAndSteer(py_trees.behaviour.Behaviour):
    """A leaf that reads the head image every third tick and turns by its brightness (what it sees steers it)."""

    def __init__(self) -> None:
        super().__init__("LookAndSteer")
        self.bb = self.attach_blackboard_client(namespace="/nao")
        self.bb.register_key("command", access=py_trees.common.Access.WRITE)
        self.bb.register_key("observation", access=py_trees.common.Access.READ)
        self.seen: list[tuple[float, float]] = []
        self.turn = 0.5

    def update(self) -> py_trees.common.Status:
        obs = self.bb.observation
        if round(obs.t * 10) % 3 == 0:
            img = obs.head.get()
            if img is not None:
                self.seen.append((obs.head_stamp, float(img.mean())))
                self.turn = 0.8 if img.mean() > self.seen[0][1] else -0.8
        self.bb.command = Command(x=0.6, theta=self.turn)
        return py_trees.common.Status.RUNNING


class HeadViewer:
    """A viewer-like consumer that shows the head image of every tick."""

    def __init__(self) -> None:
        self.frames = 0

    def update(self, session: Session) -> None:
        if session.observation.head.get() is not None:
            self.frames += 1


def _steered_run(viewer: HeadViewer | None) -> tuple[list[tuple[float, float]], list[tuple]]:
    with World(load_world(WORLDS_DIR / "home.yaml"), seed=3) as w:
        s = Session(w, seed=3, viewer=viewer)
        leaf = LookAndSteer()
        tree = py_trees.trees.BehaviourTree(leaf)
        tree.setup()
        for _ in range(24):
            s.tick(tree)
        return leaf.seen, s.log.rows


def test_a_viewer_reading_head_images_changes_nothing_the_robot_sees() -> None:
    """Same seed, same head images at the same stamps and the same trajectory with and without a head viewer."""
    viewer = HeadViewer()
    seen_alone, rows_alone = _steered_run(None)
    seen_watched, rows_watched = _steered_run(viewer)
    assert viewer.frames == 24 and len(seen_alone) == 8
    assert seen_watched == seen_alone
    assert rows_watched == rows_alone

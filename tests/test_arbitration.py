"""Tests of the reactive arbitration: the sonar reflex pre-empts DNF navigation and hands control back."""

from __future__ import annotations

import math

import numpy as np
import pytest
from py_trees.common import Status

from bt_fakes import CLEAR, Harness, KinematicRobot, corridor_map, estimate, observation, walk, write_tree
from nao_bt.bt.leaves.navigate import NavigateDNF
from nao_bt.bt.leaves.reflex import SonarReflex
from nao_bt.model.obstacle import in_view, obstacle_signal
from nao_bt.model.sensorimotor_map import SensorimotorMap

ARBITRATION = (
    '<Sequence><SetTargetPixel x="280" y="120"/>'
    '<ReactiveFallback name="ReflexOverNavigation"><SonarReflex/><NavigateDNF/></ReactiveFallback></Sequence>'
)
BLOCKED = (0.05, 0.3)  # normalized sonar readings well inside the reflex range (G << gamma)
NEAR = (0.18, 0.28)  # inside the reflex range but above 0.8 gamma: turn on the spot


@pytest.fixture
def run(tmp_path):
    """A harness on a freshly learned corridor map, with the robot at its west end facing east."""
    smap = corridor_map()
    h = Harness(write_tree(tmp_path, ARBITRATION), smap)
    robot = KinematicRobot(40.0, 120.0, math.pi / 2)
    leaves = {type(b).__name__: b for b in h.tree.root.iterate() if isinstance(b, (SonarReflex, NavigateDNF))}

    def tick(sonar=CLEAR):
        cmd = h.tick(observation(h.t, sonar), estimate(robot.xy, robot.angle, t=h.t))
        robot.step(cmd, h.dt)
        return cmd

    return h, robot, leaves, tick


def test_navigation_drives_while_clear(run):
    """With clear sonars the navigation leaf is the one acting and it walks forward."""
    h, robot, leaves, tick = run
    for _ in range(20):
        cmd = tick()
    assert h.io.active_leaf == "NavigateDNF" and cmd.x > 0 and leaves["NavigateDNF"].status == Status.RUNNING


def test_reflex_takes_control_within_one_tick(run):
    """On the first tick with an obstacle in range, the reflex commands the body and navigation is terminated."""
    h, robot, leaves, tick = run
    for _ in range(20):
        tick()
    nav = leaves["NavigateDNF"]
    calls = []
    original = nav.terminate
    nav.terminate = lambda status: (calls.append(status), original(status))
    cmd = tick(BLOCKED)
    assert h.io.active_leaf == "SonarReflex"
    assert calls == [Status.INVALID] and nav.status == Status.INVALID
    assert cmd.theta != 0.0 and any(e["event"] == "nav_cancelled" for e in h.io.drain_events())


def test_reflex_turns_towards_the_freer_side(run):
    """With the right sonar freer than the left the reflex turns right (clockwise, theta < 0)."""
    h, robot, leaves, tick = run
    gamma = h.io.map.config.obstacle.gamma
    assert 0.8 * gamma < obstacle_signal(*NEAR) < gamma  # the premise of the test
    cmd = tick(NEAR)
    assert cmd.theta < 0.0 and cmd.x == 0.0


def test_reflex_backs_off_under_08_gamma(run):
    """When G falls under 0.8 gamma the reflex also walks backwards."""
    h, robot, leaves, tick = run
    G = obstacle_signal(*BLOCKED)
    gamma = h.io.map.config.obstacle.gamma
    assert G < 0.8 * gamma  # the premise of the test
    cmd = tick(BLOCKED)
    assert cmd.x < 0.0


def test_navigation_resumes_once_clear(run):
    """After the reflex, the first clear tick gives control back to a freshly started navigation."""
    h, robot, leaves, tick = run
    for _ in range(10):
        tick()
    for _ in range(5):
        tick(BLOCKED)
    h.io.drain_events()
    cmd = tick()
    events = [e["event"] for e in h.io.drain_events()]
    assert h.io.active_leaf == "NavigateDNF" and leaves["NavigateDNF"].status == Status.RUNNING
    assert "reflex_off" in events and "nav_start" in events
    assert np.isfinite(cmd.theta)


def test_navigation_restarts_from_a_resting_field(run):
    """A pre-empted navigation resets the DNF, so it resumes from rest rather than from its old bump."""
    h, robot, leaves, tick = run
    for _ in range(30):
        tick()
    assert h.io.map.dnf.u.max() > 0.0
    tick(BLOCKED)
    assert np.all(h.io.map.dnf.u == 0.0)


def test_reflex_lowers_connection_along_travel_direction(run):
    """While the reflex fires, the connection the robot was travelling along falls towards G (Eqs. 37-38)."""
    h, robot, leaves, tick = run
    for _ in range(40):
        tick()
    plan = h.io.client.get("plan")
    smap = h.io.map
    s_r = smap.robot_activity(estimate(robot.xy, robot.angle).robot)
    from nao_bt.model.obstacle import blocked_connection
    from nao_bt.model.reward import desired_next_state

    g = smap.graph
    q_d = desired_next_state(g.edges(), g.weights(), s_r, plan.reward, smap.config.planning.active_threshold)
    row = blocked_connection(g.edges(), s_r, q_d)
    before = float(g.weights()[row])
    for _ in range(3):
        tick(BLOCKED)
    assert float(g.weights()[row]) < before - 0.3


def test_block_of_a_lowered_connection_compounds(run):
    """A connection already at 0.5 when the reflex fires falls to about G times 0.5, not to G (Eq. 38, compound)."""
    h, robot, leaves, tick = run
    for _ in range(40):
        tick()
    g = h.io.map.graph
    g.set_weights(np.arange(g.n_edges), np.full(g.n_edges, 0.5))
    for _ in range(10):
        tick(BLOCKED)
    row = leaves["SonarReflex"].reflex.blocked_edge
    assert row >= 0
    assert float(g.weights()[row]) == pytest.approx(0.5 * obstacle_signal(*BLOCKED), abs=0.03)


def test_one_tick_of_reflex_counts_as_a_walking_step(run):
    """A reflex that fires for a single 0.1 s tick lowers the blocked connection by one step's tau_1 (0.8) towards G."""
    h, robot, leaves, tick = run
    for _ in range(40):
        tick()
    g = h.io.map.graph
    tick(BLOCKED)
    row = leaves["SonarReflex"].reflex.blocked_edge
    assert row >= 0
    G = obstacle_signal(*BLOCKED)
    assert float(g.weights()[row]) == pytest.approx(1.0 + 0.8 * (G - 1.0), abs=0.02)


def test_clear_readings_recover_nearby_connections(run):
    """With clear sonars, the weights of the connections ahead of the robot move back towards G (Eq. 39 in view)."""
    h, robot, leaves, tick = run
    smap = h.io.map
    g = smap.graph
    s_r = smap.robot_activity(estimate(robot.xy, robot.angle).robot)
    e = g.edges()
    ahead, behind = in_view(e, g.positions(), robot.angle, smap.config.obstacle.view_half_angle)
    near = np.flatnonzero(((s_r[e[:, 0]] > 0.5) & ahead) | ((s_r[e[:, 1]] > 0.5) & behind))
    assert near.size
    g.set_weights(near, np.full(near.size, 0.2))
    tick()
    assert np.all(g.weights()[near] > 0.2)


def test_reflex_without_adaptation_leaves_weights_alone(tmp_path):
    """SonarReflex adapt="false" fires but changes no connection weight."""
    smap = corridor_map()
    tree = (
        '<Sequence><SetTargetPixel x="280" y="120"/>'
        '<ReactiveFallback><SonarReflex adapt="false"/><NavigateDNF/></ReactiveFallback></Sequence>'
    )
    h = Harness(write_tree(tmp_path, tree), smap)
    before = smap.graph.weights()
    for k in range(20):
        h.tick(observation(h.t, CLEAR if k < 10 else BLOCKED), estimate((40.0 + k, 120.0), math.pi / 2, t=h.t))
    assert h.io.active_leaf == "SonarReflex" and np.array_equal(smap.graph.weights(), before)


def test_reaches_goal_along_the_corridor(run):
    """With clear sonars the robot reaches the pixel goal and the tree succeeds."""
    h, robot, leaves, tick = run
    h.dt = 0.2
    for _ in range(300):
        tick()
        if h.tree.root.status != Status.RUNNING:
            break
    assert h.tree.root.status == Status.SUCCESS and abs(robot.x - 280.0) <= 30.0


def test_turns_around_to_a_goal_behind(tmp_path):
    """Facing away from the goal, the robot first turns on the spot, then walks towards it."""
    h = Harness(write_tree(tmp_path, ARBITRATION), corridor_map(), dt=0.2)
    robot = KinematicRobot(60.0, 120.0, -math.pi / 2)
    start_x = robot.x
    cmds = []
    for _ in range(150):
        cmd = h.tick(observation(h.t), estimate(robot.xy, robot.angle, t=h.t))
        robot.step(cmd, h.dt)
        cmds.append(cmd)
    assert cmds[5].x == 0.0 and cmds[5].theta != 0.0
    assert robot.x > start_x + 20.0


def two_route_map() -> SensorimotorMap:
    """A map of two routes from (40, 120) to (220, 120): direct along y = 120, or a detour by y = 190."""
    start, goal = (40, 120), (220, 120)
    direct, detour = [start, goal], [start, (40, 190), (220, 190), goal]
    pts: list = []
    for _ in range(8):
        pts += direct + direct[::-1][1:] + detour[1:] + detour[::-1][1:]
    m = SensorimotorMap()
    m.learn_trajectory(walk(pts))
    return m


def test_lowered_connection_sends_next_trial_the_other_way(tmp_path):
    """Once the direct route's connections are low (as Eq. 38 leaves them), the next trial takes the detour."""
    # The paper's Figure 7: trial 1 with every weight 1 walks the direct route; trial 2, after the
    # connections in the middle of that route were lowered to 0.05, turns down to the detour.
    smap = two_route_map()
    pos, edges = smap.graph.positions(), smap.graph.edges()
    ys = np.maximum(pos[edges[:, 0], 1], pos[edges[:, 1], 1])
    xs = np.minimum(pos[edges[:, 0], 0], pos[edges[:, 1], 0])
    middle = np.flatnonzero((ys < 135) & (xs > 110) & (xs < 150))
    assert middle.size  # the premise: the direct route has connections in its middle
    tree = write_tree(
        tmp_path,
        '<Sequence><SetTargetPixel x="220" y="120"/>'
        '<ReactiveFallback><SonarReflex/><NavigateDNF goal_distance="15"/></ReactiveFallback></Sequence>',
    )
    ends = []
    for trial in range(2):
        if trial == 1:
            smap.graph.set_weights(middle, np.full(middle.size, 0.05))
        h = Harness(tree, smap, dt=0.2)
        robot = KinematicRobot(40.0, 120.0, math.pi / 2, speed=5.0)
        for _ in range(125):
            robot.step(h.tick(observation(h.t), estimate(robot.xy, robot.angle, t=h.t)), h.dt)
        ends.append(robot.xy)
    assert ends[0][0] > 90.0 and ends[0][1] < 135.0  # along the direct route
    assert ends[1][0] < 70.0 and ends[1][1] > 150.0  # down towards the detour

"""Tests of obstacle interaction (Eqs. 35-39), nao_bt/model/obstacle.py."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from nao_bt.errors import ConfigError
from nao_bt.model.obstacle import (
    ObstacleConfig,
    activation_target,
    adapt_activation,
    adapt_blocked,
    blocked_connection,
    normalize_sonar,
    obstacle_signal,
    rate_for,
    recover,
    reflex_active,
    reflex_command,
)

CFG = ObstacleConfig()

# A star: neuron 0 (robot) joined to 1, 2, 3; and 3 - 4 far from the robot.
EDGES = np.array([[0, 1], [0, 2], [0, 3], [3, 4]])
S_R = np.array([1.0, 0.2, 0.2, 0.2, 0.0])


def adapt(c, q_d, G, dt=None, s_r=S_R, onset=1.0):
    """One reading of adapt_activation with Eq. 37's connection (when G < gamma) held at onset weight ``onset``."""
    edge = blocked_connection(EDGES, s_r, q_d) if reflex_active(G) else -1
    return adapt_activation(c, EDGES, s_r, G, edge, onset, CFG, dt)


def test_signal_is_half_amplitude_at_offset():
    """Eq. 35: G = a / 2 when s1 + s2 = c."""
    assert obstacle_signal(0.25, 0.25) == pytest.approx(0.5)


def test_signal_of_clear_readings_is_near_one():
    """Eq. 35: both sonars at their far limit give G close to a = 1."""
    assert obstacle_signal(1.0, 1.0) > 0.999


def test_signal_grows_with_distance():
    """Eq. 35: G increases as either reading increases."""
    g = [obstacle_signal(s, 0.1) for s in np.linspace(0.0, 1.0, 11)]
    assert all(a < b for a, b in zip(g, g[1:]))


def test_reflex_fires_under_about_042_m():
    """Eq. 35 with normalize_sonar: the reflex fires at 0.40 m on both sides, not at 0.45 m."""
    near = float(normalize_sonar(0.40))
    far = float(normalize_sonar(0.45))
    assert reflex_active(obstacle_signal(near, near))
    assert not reflex_active(obstacle_signal(far, far))


def test_normalize_sonar_maps_the_reliable_band_onto_the_unit_interval():
    """normalize_sonar: 0 at and under 0.3 m, 1 at and beyond 0.8 m, linear in between."""
    s = normalize_sonar(np.array([0.25, 0.3, 0.55, 0.8, 2.55]))
    assert s == pytest.approx([0.0, 0.0, 0.5, 1.0, 1.0])


def test_normalize_sonar_follows_the_configured_band():
    """normalize_sonar: a band of 0.5-1.0 m puts 0.75 m at 0.5."""
    assert float(normalize_sonar(0.75, ObstacleConfig(sonar_min=0.5, sonar_max=1.0))) == pytest.approx(0.5)


def test_config_rejects_an_empty_sonar_band():
    """ObstacleConfig: sonar_min at or above sonar_max is refused with ConfigError naming the field."""
    with pytest.raises(ConfigError, match="sonar_min"):
        ObstacleConfig(sonar_min=0.8, sonar_max=0.8)


def test_signal_rejects_raw_metres():
    """Eq. 35 input: a reading outside [0, 1] (e.g. metres) raises ValueError naming s1."""
    with pytest.raises(ValueError, match="s1"):
        obstacle_signal(2.0, 0.5)


def test_reflex_turns_left_when_left_is_freer():
    """Eq. 36: s1 (left) > s2 gives theta = +c_o, a counter-clockwise turn to the left."""
    _, turn = reflex_command(0.3, 0.0, 0.3)
    assert turn == pytest.approx(CFG.c_o)


def test_reflex_turns_right_when_right_is_freer():
    """Eq. 36: s2 (right) > s1 gives theta = -c_o, a clockwise turn."""
    _, turn = reflex_command(0.0, 0.3, 0.3)
    assert turn == pytest.approx(-CFG.c_o)


def test_reflex_backs_off_only_when_very_close():
    """Section 5.1: walk backwards under 0.8 gamma, turn on the spot between 0.8 gamma and gamma."""
    fwd_close, _ = reflex_command(0.0, 0.1, 0.7 * CFG.gamma)
    fwd_mid, _ = reflex_command(0.0, 0.1, 0.9 * CFG.gamma)
    assert fwd_close < 0.0
    assert fwd_mid == 0.0


def test_reflex_silent_when_clear():
    """Eq. 36: with G >= gamma the reflex commands nothing."""
    assert reflex_command(0.5, 0.5, CFG.gamma) == (0.0, 0.0)


def test_blocked_connection_is_the_travelling_direction():
    """Eq. 37: the connection from the robot's neuron to the most desired neighbour is chosen."""
    q_d = np.array([0.0, 0.3, 1.0, 0.5, 0.9])
    assert blocked_connection(EDGES, S_R, q_d) == 1


def test_blocked_connection_considers_reverse_direction():
    """Eq. 37: a connection stored as (i2, i1) is found when the robot sits at its second end."""
    edges = np.array([[1, 2], [2, 0]])
    s_r = np.array([1.0, 0.0, 0.0])
    q_d = np.array([0.0, 0.0, 1.0])
    assert blocked_connection(edges, s_r, q_d) == 1


# Neuron positions for the direction test: 0 at the origin, 1 along +y (image angle 0), 2 along +x (pi/2).
POS = np.array([[0.0, 0.0], [0.0, 20.0], [20.0, 0.0], [-20.0, 0.0], [-40.0, 0.0]])


def test_blocked_connection_must_lie_in_the_sonars_view():
    """Eq. 37 with a heading: the most desired connection behind the robot is skipped for the one in front."""
    q_d = np.array([0.0, 0.5, 1.0, 0.0, 0.0])  # 0 -> 2 (pi/2) is more desired than 0 -> 1 (0)
    assert blocked_connection(EDGES, S_R, q_d) == 1
    assert blocked_connection(EDGES, S_R, q_d, positions=POS, heading=0.0, half_angle=1.0) == 0


def test_nothing_in_view_lowers_nothing():
    """Eq. 37 with a heading: when no desired connection points within the view, none is chosen (-1)."""
    q_d = np.array([0.0, 0.5, 1.0, 0.0, 0.0])
    assert blocked_connection(EDGES, S_R, q_d, positions=POS, heading=math.pi, half_angle=1.0) == -1


def test_winner_only_ignores_connections_of_other_neurons():
    """Eq. 37 with winner_only: a strongly desired connection of a less active neuron is not chosen."""
    q_d = np.array([0.0, 0.1, 0.0, 0.0, 1.0])  # 3 -> 4 scores 0.2 x 1.0 > 0 -> 1 at 1.0 x 0.1
    assert blocked_connection(EDGES, S_R, q_d) == 3
    assert blocked_connection(EDGES, S_R, q_d, winner_only=True) == 0


def test_no_desire_means_no_blocked_connection():
    """Eq. 37: with q^d all zero there is no travelling direction (-1), and Eq. 38 changes nothing."""
    c = np.ones(4)
    k = blocked_connection(EDGES, S_R, np.zeros(5))
    assert k == -1
    assert np.array_equal(adapt_blocked(c, k, 0.1), c)


def test_adapt_blocked_moves_one_weight_towards_g():
    """Eq. 38: only the chosen weight changes, by tau_1 (G - c)."""
    c = np.array([1.0, 0.8, 1.0, 1.0])
    new = adapt_blocked(c, 1, 0.2, tau_1=0.3)
    assert new[1] == pytest.approx(0.8 + 0.3 * (0.2 - 0.8))
    assert np.array_equal(np.delete(new, 1), np.delete(c, 1))


def test_adapt_blocked_does_not_change_its_input():
    """Eq. 38 is pure: the caller's weight array is left as it was."""
    c = np.ones(4)
    adapt_blocked(c, 0, 0.0)
    assert np.array_equal(c, np.ones(4))


def test_repeated_obstacle_drives_blocked_weight_to_zero():
    """Eqs. 37-38: a wall in the way for 30 ticks lowers that connection's weight under 0.01."""
    c = np.ones(4)
    q_d = np.array([0.0, 0.3, 1.0, 0.5, 0.0])
    G = obstacle_signal(0.0, 0.0)
    for _ in range(30):
        c = adapt(c, q_d, G)
    assert c[1] < 0.01
    assert c[0] == 1.0 and c[2] == 1.0


def test_recover_moves_only_connections_near_the_robot():
    """Eq. 39: connections with an end above e move towards G, the others keep their weight."""
    c = np.array([0.0, 0.0, 0.0, 0.0])
    new = recover(c, EDGES, S_R, 1.0, e=0.3, tau_2=0.05)
    assert np.allclose(new[:3], 0.05)
    assert new[3] == 0.0


def test_recovery_never_lowers_a_weight_by_default():
    """Eq. 39 as a recovery: G between gamma and 1 (a wall nearby) leaves weights above G unchanged."""
    c = np.array([1.0, 0.9, 0.3, 1.0])
    new = recover(c, EDGES, S_R, 0.6, e=0.3, tau_2=0.5, up_only=True)
    assert np.array_equal(new[:2], c[:2])
    assert new[2] == pytest.approx(0.3 + 0.5 * (0.6 - 0.3))


def test_recovery_as_printed_lowers_weights_near_a_wall():
    """Eq. 39 as printed (up_only off): G = 0.6 pulls a weight of 1 down towards 0.6."""
    new = recover(np.ones(4), EDGES, S_R, 0.6, e=0.3, tau_2=0.5, up_only=False)
    assert new[0] == pytest.approx(0.8)


def test_activation_target_compounds_repeated_blocks():
    """Eq. 38 with compound: a connection already lowered to 0.4 is pulled towards G times 0.4."""
    assert activation_target(0.4, 0.4, CFG) == pytest.approx(0.16)
    assert activation_target(0.4, 0.4, ObstacleConfig(compound=False)) == pytest.approx(0.4)


def test_activation_target_rejects_a_weight_outside_unit_interval():
    """A blocked connection's onset weight above 1 is reported as a ValueError."""
    with pytest.raises(ValueError, match="onset_weight"):
        activation_target(0.4, 1.5)


def test_three_activations_lower_a_connection_under_a_tenth():
    """Eq. 38 compounding: three 1 s reflex activations at G = 0.4 on one connection leave it under 0.1."""
    c = np.ones(4)
    for _ in range(3):
        c0 = float(c[1])
        for _ in range(10):
            c = adapt_activation(c, EDGES, S_R, 0.4, 1, c0, CFG, dt=0.1)
    assert c[1] < 0.1
    assert c[0] == 1.0 and c[2] == 1.0


def test_blocking_never_raises_a_weight_under_its_target():
    """Eq. 38 in adapt_activation only lowers: a weight of 0.1 stays 0.1 while the reflex fires at G = 0.4."""
    c = np.array([1.0, 0.1, 1.0, 1.0])
    new = adapt_activation(c, EDGES, S_R, 0.4, 1, 1.0, CFG, dt=0.5)
    assert new[1] == pytest.approx(0.1)


def test_recovery_is_slower_than_the_fall():
    """Eqs. 38-39: with tau_2 < tau_1, recovering to 0.9 takes more clear ticks than falling to 0.1."""
    q_d = np.array([0.0, 0.0, 1.0, 0.0, 0.0])
    blocked, clear = obstacle_signal(0.0, 0.0), obstacle_signal(1.0, 1.0)
    c = np.ones(4)
    fall = 0
    while c[1] > 0.1:
        c = adapt(c, q_d, blocked)
        fall += 1
    rise = 0
    while c[1] < 0.9:
        c = adapt(c, q_d, clear)
        rise += 1
    assert rise > 3 * fall


def test_clear_readings_bring_a_blocked_weight_back():
    """Eq. 39: fifteen minutes of clear readings around the robot (in 10 s readings) bring a zero weight above 0.95."""
    c = np.array([1.0, 0.0, 1.0, 1.0])
    for _ in range(90):
        c = adapt(c, np.zeros(5), obstacle_signal(1.0, 1.0), dt=10.0)
    assert c[1] > 0.95


def test_adaptation_does_not_depend_on_the_control_rate():
    """Eqs. 38-39 in time: five 0.1 s readings move a weight as far as one 0.5 s walking step."""
    q_d = np.array([0.0, 0.0, 1.0, 0.0, 0.0])
    for G in (obstacle_signal(0.1, 0.1), obstacle_signal(1.0, 1.0)):
        c0 = np.array([1.0, 0.5, 1.0, 0.2])
        ticks = c0
        for _ in range(5):
            ticks = adapt(ticks, q_d, G, dt=0.1)
        step = adapt(c0, q_d, G, dt=None)
        assert np.allclose(ticks, step)
        assert not np.allclose(step, c0)


def test_alternating_reflex_and_navigation_keeps_the_gap_blocked():
    """Eqs. 38-39 at 10 Hz: five rounds of 1.5 s reflex and 4 s clear beside the gap leave its weight under 0.5."""
    q_d = np.array([0.0, 0.0, 1.0, 0.0, 0.0])  # travelling along connection 1 (0 -> 2)
    blocked, clear = obstacle_signal(0.15, 0.15), obstacle_signal(1.0, 1.0)
    c = np.ones(4)
    for _ in range(5):
        onset = float(c[1])  # each activation holds the weight it began with (compound)
        for _ in range(15):
            c = adapt(c, q_d, blocked, dt=0.1, onset=onset)
        for _ in range(40):
            c = adapt(c, q_d, clear, dt=0.1)
    assert c[1] < 0.5


def test_recovery_outlasts_a_trial():
    """Eq. 39 is slow: ten seconds of clear readings beside a blocked connection undo under a quarter of the block."""
    c = np.array([1.0, 0.0, 1.0, 1.0])
    for _ in range(100):
        c = adapt(c, np.zeros(5), obstacle_signal(1.0, 1.0), dt=0.1)
    assert 0.0 < c[1] < 0.25


def test_rate_for_rejects_negative_time():
    """rate_for: a negative dt raises ValueError naming dt."""
    with pytest.raises(ValueError, match="dt"):
        rate_for(0.3, -0.1, 0.5)


def test_config_rejects_release_below_gamma():
    """ObstacleConfig: a reflex release level under gamma is refused with ConfigError naming the field."""
    with pytest.raises(ConfigError, match="release"):
        ObstacleConfig(release=0.3)


def test_config_rejects_zero_step_period():
    """ObstacleConfig: a step period of 0 s is refused with ConfigError naming the field."""
    with pytest.raises(ConfigError, match="step_period"):
        ObstacleConfig(step_period=0.0)


def test_config_rejects_tau_out_of_range():
    """ObstacleConfig: a learning rate above 1 is refused with ConfigError naming the field."""
    with pytest.raises(ConfigError, match="tau_1"):
        ObstacleConfig(tau_1=1.5)


@settings(max_examples=60, deadline=None)
@given(
    readings=st.lists(
        st.tuples(st.floats(0.0, 1.0), st.floats(0.0, 1.0), st.integers(0, 4)), min_size=1, max_size=40
    ),
    c0=st.lists(st.floats(0.0, 1.0), min_size=4, max_size=4),
)
def test_weights_stay_in_unit_interval(readings, c0):
    """Eqs. 37-39: any sequence of sonar readings and robot positions keeps every weight in [0, 1]."""
    c = np.array(c0)
    for s1, s2, node in readings:
        s_r = np.exp(-((np.arange(5) - node) ** 2) / 2.0)
        q_d = np.roll(s_r, 1)
        c = adapt(c, q_d, obstacle_signal(s1, s2), s_r=s_r)
        assert np.all(np.isfinite(c))
        assert np.all((c >= 0.0) & (c <= 1.0))


def test_table_a3_recovery_undoes_a_block_within_seconds():
    """At Table A3's tau_1 = 0.3, tau_2 = 0.05 per step, ten seconds of clear readings restore over half a block."""
    cfg = ObstacleConfig(tau_1=0.3, tau_2=0.05)
    c = np.array([1.0, 0.0, 1.0, 1.0])
    for _ in range(100):
        c = adapt_activation(c, EDGES, S_R, obstacle_signal(1.0, 1.0), -1, 1.0, cfg, 0.1)
    assert c[1] > 0.5


# Neuron 0 (robot) with a neighbour east (1) and one west (2), image angle convention atan2(dx, dy).
VIEW_POS = np.array([[100.0, 100.0], [130.0, 100.0], [70.0, 100.0]])
VIEW_EDGES = np.array([[0, 1], [2, 0]])
EAST = math.atan2(1.0, 0.0)


def test_recovery_in_view_raises_only_the_connection_ahead():
    """recover with positions and a heading: facing east raises the east connection, not the west one."""
    new = recover(np.zeros(2), VIEW_EDGES, np.array([1.0, 0.0, 0.0]), 1.0, 0.3, 0.5, True, VIEW_POS, EAST, 1.0)
    assert new[0] > 0.0 and new[1] == 0.0


def test_recovery_in_view_follows_either_end_of_a_connection():
    """recover with positions: a connection listed towards the robot recovers when the robot faces its other end."""
    west = EAST + math.pi
    new = recover(np.zeros(2), VIEW_EDGES, np.array([1.0, 0.0, 0.0]), 1.0, 0.3, 0.5, True, VIEW_POS, west, 1.0)
    assert new[1] > 0.0 and new[0] == 0.0


def test_recovery_in_view_switch_off_is_eq_39_as_printed():
    """recover_in_view false: clear readings raise the connections on every side of the robot."""
    cfg = ObstacleConfig(recover_in_view=False, tau_2=0.5)
    new = adapt_activation(np.zeros(2), VIEW_EDGES, np.array([1.0, 0.0, 0.0]), 1.0, -1, 1.0, cfg, None,
                           VIEW_POS, EAST)
    assert np.all(new > 0.0)


def test_weighted_argmax_skips_a_connection_already_lowered():
    """Eq. 37 with weights: a connection at 0 into the desired neuron gives way to another one into it."""
    edges = np.array([[0, 2], [1, 2]])  # two robot neurons (0 and 1) both lead to the desired neuron 2
    s_r = np.array([1.0, 0.6, 0.0])
    q_d = np.array([0.0, 0.0, 1.0])
    c = np.array([0.0, 1.0])
    assert blocked_connection(edges, s_r, q_d) == 0
    assert blocked_connection(edges, s_r, q_d, c=c) == 1


def test_weighted_argmax_is_a_map_switch():
    """SensorimotorMap.blocked_connection passes the weights only with ObstacleConfig.weighted_argmax."""
    from nao_bt.model.config import MapConfig
    from nao_bt.model.graph import Graph
    from nao_bt.model.sensorimotor_map import SensorimotorMap

    def chosen(flag: bool) -> int:
        g = Graph(36)
        for x, y in ((0.0, 0.0), (5.0, 0.0), (0.0, 20.0)):
            g.add_neuron(x, y, 1.0)
        g.add_edge(0, 2, c=0.0)
        g.add_edge(1, 2)
        smap = SensorimotorMap(MapConfig(obstacle=ObstacleConfig(weighted_argmax=flag)), graph=g)
        e = g.edges()[smap.blocked_connection(np.array([1.0, 0.6, 0.0]), np.array([0.0, 0.0, 1.0]))]
        return int(e.min())

    assert chosen(False) == 0 and chosen(True) == 1

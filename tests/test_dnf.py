"""Tests of the ring dynamic neural field and the heading command, from Eqs. 21-26."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dnf_criteria import (
    bump,
    decays_without_input,
    equal_opposite_inputs_pick_one,
    follows_a_moved_input,
    n_bumps,
    nearby_inputs_merge,
    no_bump_at_rest,
    single_input_gives_one_bump,
    stronger_opposite_input_wins,
)

from nao_bt.model.config import DNFConfig
from nao_bt.model.dnf import DNF, heading_command, lateral_kernel, sigmoid, vector_average
from nao_bt.model.presets import load_model_config


#: The two shipped parameter sets of the action layer: the tuned defaults and the paper preset's (Table A2's c = 0.3).
CONFIGS = {"tuned": DNFConfig(), "paper": load_model_config("paper")[0].dnf}


def test_lateral_kernel_uses_circular_index_distance():
    """Eq. 22 on a ring: n_kk = beta - c, and neurons 0 and 35 are neighbours like 0 and 1."""
    n = lateral_kernel(36, 6.0, 2.0, 4.0)
    assert n[0, 0] == pytest.approx(2.0)
    assert n[0, 35] == pytest.approx(n[0, 1]) == pytest.approx(6.0 * math.exp(-1 / 8) - 4.0)
    assert np.allclose(n, n.T)
    assert n[0, 18] == pytest.approx(6.0 * math.exp(-18**2 / 8) - 4.0)


def test_sigmoid_is_one_half_at_its_offset():
    """Eq. 23: f(g) = 1/2, and f tends to 0 and 1 far below and above g."""
    f = sigmoid(np.array([3.0, -20.0, 30.0]), 3.0)
    assert f[0] == pytest.approx(0.5) and f[1] < 1e-8 and f[2] > 1 - 1e-8


def test_vector_average_reads_a_direction_in_the_image_angle_convention():
    """Eqs. 24-25 as atan2(v_x, v_y): activity at theta = 90 deg gives O^d = 90 deg."""
    theta = np.radians(10.0 * np.arange(36))
    u = np.zeros(36)
    u[9] = 1.0
    o, length = vector_average(u, theta)
    assert o == pytest.approx(math.pi / 2) and length == pytest.approx(1.0)


@pytest.mark.parametrize("name", CONFIGS)
def test_single_input_settles_to_one_bump_at_its_direction(name):
    """One input settles to a single localized bump whose vector average is within 10 deg of it."""
    assert single_input_gives_one_bump(CONFIGS[name])


@pytest.mark.parametrize("name", CONFIGS)
def test_two_inputs_20_deg_apart_merge_between_them(name):
    """Inputs at 100 and 120 deg merge into one bump near 110 deg."""
    assert nearby_inputs_merge(CONFIGS[name])


@pytest.mark.parametrize("name", CONFIGS)
def test_the_stronger_of_two_opposite_inputs_wins(name):
    """Of inputs at 35 and 215 deg, the stronger (35 deg) wins."""
    assert stronger_opposite_input_wins(CONFIGS[name])


@pytest.mark.parametrize("name", CONFIGS)
def test_without_input_there_is_no_bump_and_no_command(name):
    """With zero input the field stays below threshold: O^d is undefined and Eq. 26 gives 0."""
    assert no_bump_at_rest(CONFIGS[name])
    dnf = DNF(CONFIGS[name])
    dnf.settle(np.zeros(36), 200)
    assert math.isnan(dnf.desired_orientation()) and dnf.heading_command(0.0) == 0.0


def test_two_equal_inputs_180_deg_apart_give_one_winner_not_the_average():
    """Tuned: equal inputs at 30 and 210 deg leave one bump at one of them, not at their average."""
    assert equal_opposite_inputs_pick_one(DNFConfig())


@pytest.mark.parametrize("name", CONFIGS)
def test_bump_follows_an_input_that_moved(name):
    """A settled bump moves to a new input 90 deg away within 20 steps (it does not latch)."""
    assert follows_a_moved_input(CONFIGS[name])


@pytest.mark.parametrize("name", CONFIGS)
def test_bump_decays_when_the_input_goes_away(name):
    """A bump is not self-sustained: removing the input removes it."""
    assert decays_without_input(CONFIGS[name])


def test_the_whole_ring_above_g_is_not_a_bump():
    """The criteria's bump count gives 0 when every neuron is above g (no localized arc)."""
    dnf = DNF()
    dnf.u[:] = dnf.config.g + 1.0
    assert n_bumps(dnf) == 0


def test_table_a2_inhibition_with_the_tuned_excitation_does_not_localize_the_activity():
    """With c = 0.3 (Table A2) and the tuned beta = 6, h = -2, one input lights up most of the ring: no usable bump."""
    dnf = DNF(DNFConfig(c=0.3))
    dnf.settle(bump(30.0), 100)
    assert (dnf.u > dnf.config.g).mean() > 0.5


def test_heading_command_turns_towards_the_desired_orientation():
    """Eq. 26 (project sign): +c_o when O^d is more than d counter-clockwise of O^p, -c_o the other way, 0 within d."""
    assert heading_command(1.0, 0.0, 0.3, 0.3) == 0.3
    assert heading_command(-1.0, 0.0, 0.3, 0.3) == -0.3
    assert heading_command(0.2, 0.0, 0.3, 0.3) == 0.0


def test_heading_command_wraps_the_difference():
    """O^d = -170 deg, O^p = 170 deg differ by +20 deg, not -340 deg."""
    assert heading_command(math.radians(-170), math.radians(170), math.radians(10), 0.3) == 0.3


def test_reset_returns_the_field_to_rest():
    """reset() clears the potentials."""
    dnf = DNF()
    dnf.settle(bump(90.0), 50)
    dnf.reset()
    assert not dnf.u.any() and not dnf.has_bump()


def test_input_is_rescaled_to_the_configured_peak():
    """The input enters Eq. 21 scaled to a maximum of input_peak, whatever its size."""
    dnf = DNF()
    assert dnf.scaled_input(1e-3 * bump(10.0)).max() == pytest.approx(dnf.config.input_peak)

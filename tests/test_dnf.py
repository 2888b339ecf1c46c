"""Tests of the ring dynamic neural field and the heading command, from Eqs. 21-26."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dnf_criteria import FURTHER, REQUIRED, bump, n_bumps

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


@pytest.mark.parametrize("criterion", [*REQUIRED, "follows a moved input", "decays without input"])
@pytest.mark.parametrize("name", CONFIGS)
def test_both_parameter_sets_meet_the_dnf_criteria(name, criterion):
    """Tuned and paper (c = 0.3) fields: one bump per input, merging, stronger wins, no bump at rest, following, decay."""
    assert {**REQUIRED, **FURTHER}[criterion](CONFIGS[name]), f"{name}: {criterion}"


@pytest.mark.parametrize("name", CONFIGS)
def test_without_input_there_is_no_orientation_and_no_command(name):
    """With zero input O^d is undefined and Eq. 26 gives 0."""
    dnf = DNF(CONFIGS[name])
    dnf.settle(np.zeros(36), 200)
    assert math.isnan(dnf.desired_orientation()) and dnf.heading_command(0.0) == 0.0


def test_two_equal_inputs_180_deg_apart_give_one_winner_not_the_average():
    """Tuned: equal inputs at 30 and 210 deg leave one bump at one of them, not at their average."""
    assert FURTHER["equal opposite inputs pick one"](DNFConfig())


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


def test_a_subnormal_input_is_scaled_to_the_peak_without_overflow():
    """scaled_input of an input whose maximum is subnormal (peak / max overflows) still peaks at input_peak, finite."""
    dnf = DNF(DNFConfig())
    inp = np.zeros(dnf.config.n)
    inp[3], inp[4] = 1e-310, 5e-311
    out = dnf.scaled_input(inp)
    assert np.isfinite(out).all()
    assert out[3] == pytest.approx(dnf.config.input_peak) and out[0] == 0.0

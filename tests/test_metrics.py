"""Tests for nao_bt.experiment.metrics: Habitat's success, SPL and SoftSPL."""

import numpy as np

from nao_bt.experiment.metrics import path_length, score_trial, soft_spl, spl


def test_path_length_sums_segments() -> None:
    """A 3-4-5 dog-leg has length 3 + 4."""
    assert path_length(np.array([[0, 0], [3, 0], [3, 4]])) == 7.0


def test_spl_is_zero_on_failure() -> None:
    """A failed episode scores SPL 0 whatever its path."""
    assert spl(False, 2.0, 2.0) == 0.0


def test_spl_penalises_detours() -> None:
    """Walking twice the shortest path halves SPL."""
    assert spl(True, 2.0, 4.0) == 0.5


def test_soft_spl_credits_progress() -> None:
    """Ending halfway on the shortest path gives SoftSPL 0.5 times the path ratio."""
    assert abs(soft_spl(1.0, 2.0, 2.0, 1.0) - 0.5) < 1e-12


def test_score_trial_success_by_distance() -> None:
    """A trial ending within the success distance is a success with SPL l/p."""
    walked = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    r = score_trial("t", walked, np.array([1.2, 1.0]), shortest=1.5, success_distance=0.5, duration=3.0)
    assert r.success and abs(r.spl - 1.5 / 2.0) < 1e-12 and abs(r.final_distance - 0.2) < 1e-12

"""Tests of nao_bt.perception.association (target track management around a particle filter)."""

from __future__ import annotations

import numpy as np

from nao_bt.perception.association import AssociationConfig, DistractorTracks, TargetTrack, _min_of_others
from nao_bt.perception.particle_filter import ParticleFilterConfig


def _track(seed: int = 0) -> TargetTrack:
    return TargetTrack(ParticleFilterConfig(), AssociationConfig(), np.random.default_rng(seed))


def _frame(track: TargetTrack, z: list, t: float, area: float = 500.0, appearance: list | None = None) -> int:
    zz = np.asarray(z, float).reshape(-1, 2)
    n = zz.shape[0]
    track.predict(0.1, t)
    app = None if appearance is None else np.asarray(appearance, float)
    return track.observe(zz, np.full(n, 0.9), np.full(n, 3.0), np.full(n, area), t, 0.1, app)


def test_first_detection_initializes_the_target() -> None:
    """The first detection starts the track; the summary then holds one mode there with rising confidence."""
    tr = _track()
    assert _frame(tr, [[100.0, 100.0]], 0.0) == 0
    pos, w, conf = tr.summary(0.0)
    assert np.linalg.norm(pos[0] - (100.0, 100.0)) < 2.0 and abs(w.sum() - 1.0) < 1e-9 and conf > 0.0


def test_detection_seen_with_the_target_becomes_an_established_distractor() -> None:
    """A second blob seen while the target is tracked becomes an established distractor track."""
    tr = _track()
    for k in range(5):
        _frame(tr, [[100.0 + 2 * k, 100.0], [200.0, 150.0]], 0.1 * k)
    assert tr.distractors.pos.shape[0] == 1 and bool(tr.distractors.established[0])
    np.testing.assert_allclose(tr.distractors.pos[0], [200.0, 150.0])


def test_lost_target_is_not_reinitialized_on_an_established_distractor() -> None:
    """When the target vanishes, a known distractor does not re-initialize it, even after a second."""
    tr = _track()
    for k in range(5):
        _frame(tr, [[100.0, 100.0], [200.0, 150.0]], 0.1 * k)
    chosen = [_frame(tr, [[200.0, 150.0]], 0.5 + 0.1 * k) for k in range(10)]
    assert all(c == -1 for c in chosen)
    assert np.linalg.norm(tr.summary(1.4)[0][0] - (100.0, 100.0)) < 30.0


def test_new_blob_reinitializes_a_lost_target() -> None:
    """A blob appearing far from everything after the target vanished re-initializes it within 0.3 s."""
    tr = _track()
    for k in range(5):
        _frame(tr, [[100.0, 100.0]], 0.1 * k)
    chosen = [_frame(tr, [[250.0, 60.0]], 0.5 + 0.1 * k) for k in range(3)]
    assert chosen[-1] == 0
    assert np.linalg.norm(tr.summary(0.7)[0][0] - (250.0, 60.0)) < 3.0


def test_distractor_tracks_are_forgotten_after_the_timeout() -> None:
    """A distractor track not seen for longer than its timeout is dropped."""
    d = DistractorTracks(gate=25.0, timeout=2.0, growth=100.0)
    d.update(np.array([[10.0, 10.0]]), np.array([100.0]), np.array([-1]), 0.0, 0.1, True)
    d.update(np.zeros((0, 2)), np.zeros(0), np.zeros(0, int), 2.5, 0.1, True)
    assert d.pos.shape[0] == 0


# ---------------------------------------------------------------------------------------- appearance cue
def test_blob_that_looks_like_someone_else_is_not_taken_even_on_the_track() -> None:
    """A detection right on the predicted track whose appearance score exceeds appearance_reject is refused."""
    tr = _track()
    for k in range(5):
        _frame(tr, [[100.0 + 3 * k, 100.0]], 0.1 * k, appearance=[-0.3])
    assert _frame(tr, [[115.0, 100.0]], 0.5, appearance=[0.3]) == -1
    assert not tr.supported


def test_target_jumps_to_the_blob_that_looks_like_it_after_a_swap() -> None:
    """When the gated blob looks like someone else and another clearly looks like the target, the track goes there."""
    tr = _track()
    for k in range(5):
        _frame(tr, [[100.0 + 3 * k, 100.0], [220.0, 160.0]], 0.1 * k, appearance=[-0.3, 0.3])
    # Now the blob on the track looks like the other person and the far one like the target.
    k = _frame(tr, [[115.0, 100.0], [220.0, 160.0]], 0.5, appearance=[0.3, -0.35])
    assert k == 1 and tr.reinitialized
    pos, w, _ = tr.summary(0.5)
    assert np.linalg.norm(pos[int(np.argmax(w))] - (220.0, 160.0)) < 3.0


def test_two_blobs_that_look_alike_leave_the_choice_to_motion() -> None:
    """If both blobs look like the target (scores within the margin) the one on the track is kept."""
    tr = _track()
    for k in range(5):
        _frame(tr, [[100.0 + 3 * k, 100.0], [220.0, 160.0]], 0.1 * k, appearance=[-0.3, -0.25])
    assert _frame(tr, [[115.0, 100.0], [220.0, 160.0]], 0.5, appearance=[-0.3, -0.35]) == 0


def test_min_of_others_leaves_out_each_element_itself() -> None:
    """Each element's value is the smallest of the other elements (inf for a lone one), ties included."""
    x = np.array([3.0, 1.0, np.inf, 1.0, 7.0])
    expected = [min(np.delete(x, i), default=np.inf) for i in range(len(x))]
    np.testing.assert_array_equal(_min_of_others(x), expected)
    np.testing.assert_array_equal(_min_of_others(np.array([2.0])), [np.inf])
    np.testing.assert_array_equal(_min_of_others(np.array([5.0, 4.0, 6.0])), [4.0, 5.0, 4.0])

"""Tests for nao_bt.sim.replay: reading person trajectory CSVs and replaying them."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from nao_bt.errors import TrajectoryError
from nao_bt.sim.replay import TrajectoryReplay, load_trajectory

ROOM = (6.0, 5.0)  # room of the test layout [m]


def _csv(tmp_path: Path, text: str) -> Path:
    f = tmp_path / "traj.csv"
    f.write_text(text, encoding="utf-8")
    return f


def test_replay_interpolates_and_holds_the_end(tmp_path: Path) -> None:
    """Replay is linear between rows, faces the direction of motion and stays at the last point."""
    t, xy = load_trajectory(_csv(tmp_path, "t,x,y\n0,0,0\n2,1,0\n4,1,2\n"))
    r = TrajectoryReplay(t, xy)
    r.step(1.0)
    assert r.pose()[:2] == pytest.approx((0.5, 0.0))
    assert r.pose()[2] == pytest.approx(0.0)
    r.step(2.0)
    assert r.pose()[:2] == pytest.approx((1.0, 1.0))
    assert r.pose()[2] == pytest.approx(math.pi / 2)
    r.step(10.0)
    assert r.pose()[:2] == pytest.approx((1.0, 2.0))


def test_replay_loops_when_asked(tmp_path: Path) -> None:
    """With loop on, time past the end starts again from the first row."""
    t, xy = load_trajectory(_csv(tmp_path, "# recorded\nt,x,y\n0,0,0\n\n2,1,0\n"))
    r = TrajectoryReplay(t, xy, loop=True)
    r.step(2.5)
    assert r.pose()[:2] == pytest.approx((0.25, 0.0))


@pytest.mark.parametrize(
    ("text", "pattern"),
    [
        ("", "empty"),
        ("time,x,y\n0,0,0\n", r":1: expected the header"),
        ("t,x,y\n", "no data rows"),
        ("t,x,y\n0,0,0\n1,abc,0\n", r":3: expected numbers"),
        ("t,x,y\n0,0,0\n1,0\n", r":3: expected 3 values"),
        ("t,x,y\n0,0,0\n0,1,0\n", r":3: time 0.0 s is not after"),
        ("t,x,y\n0,0,nan\n", r":2: expected finite"),
        ("t,x,y\n0,9,0\n", r":2: point .* outside the room"),
    ],
)
def test_bad_trajectory_csv_names_file_and_line(tmp_path: Path, text: str, pattern: str) -> None:
    """Bad trajectory files raise TrajectoryError naming the file and the offending line."""
    f = _csv(tmp_path, text)
    with pytest.raises(TrajectoryError, match=pattern) as info:
        load_trajectory(f, room_size=ROOM)
    assert str(f) in str(info.value)


def test_missing_trajectory_file_is_reported(tmp_path: Path) -> None:
    """A trajectory path that does not exist raises TrajectoryError with the path."""
    with pytest.raises(TrajectoryError, match="nope.csv"):
        load_trajectory(tmp_path / "nope.csv")

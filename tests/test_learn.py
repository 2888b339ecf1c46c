"""Tests of the learning command line: python -m nao_bt.learn TRAJECTORY.csv --out MAP.npz."""

from __future__ import annotations

import re
import subprocess
import sys

import numpy as np
import pytest
from test_gwr import person_walk

from nao_bt.cli.common import run_main
from nao_bt.cli.learn import main
from nao_bt.model.persistence import load_map


def write_csv(path, xy: np.ndarray, dt: float = 0.04, header: str = "t,x,y") -> None:
    """A trajectory CSV with a header and one row per sample."""
    t = np.arange(len(xy)) * dt
    rows = "\n".join(f"{a:.3f},{b:.10f},{c:.10f}" for a, b, c in zip(t, xy[:, 0], xy[:, 1]))
    path.write_text(f"{header}\n{rows}\n")


@pytest.fixture(scope="module")
def walk() -> np.ndarray:
    """A 3,000-sample person walk in pixels."""
    return person_walk(np.random.default_rng(31), 3000)


def run(argv) -> int:
    """The command's exit code, run in-process as python -m would."""
    return run_main(main, [str(a) for a in argv])


def test_good_csv_writes_a_loadable_map_and_prints_counts(walk, tmp_path, capsys):
    """A valid trajectory gives exit 0, a map file, and a line with nodes, edges and samples/s."""
    csv = tmp_path / "walk.csv"
    write_csv(csv, walk)
    out = tmp_path / "map.npz"
    assert run([csv, "--out", out, "--no-progress"]) == 0
    smap = load_map(out)
    text = capsys.readouterr().out
    assert f"nodes {smap.n_neurons}" in text and f"edges {smap.n_edges}" in text and "samples/s" in text
    assert smap.gwr.n_samples == len(walk) and smap.n_neurons > 10


def test_metres_are_converted_with_metres_per_pixel(walk, tmp_path):
    """The same walk in metres with --metres-per-pixel gives the same map as in pixels."""
    m = 0.02
    write_csv(tmp_path / "px.csv", walk)
    write_csv(tmp_path / "m.csv", walk * m)
    assert run([tmp_path / "px.csv", "--out", tmp_path / "a.npz", "--no-progress"]) == 0
    assert run([tmp_path / "m.csv", "--out", tmp_path / "b.npz", "--no-progress", "--metres-per-pixel", m]) == 0
    a, b = load_map(tmp_path / "a.npz"), load_map(tmp_path / "b.npz")
    assert a.n_neurons == b.n_neurons
    assert np.allclose(a.graph.positions(), b.graph.positions(), atol=1e-2)


def test_a_time_gap_starts_a_new_track(tmp_path):
    """A jump back across a time gap > --max-gap is not learned as a transition; without the gap it is."""
    xs = np.r_[np.arange(50.0, 200.0), np.arange(170.0, 200.0)]  # walk to x = 199, then jump back to 170
    xy = np.column_stack((xs, np.full_like(xs, 100.0)))
    write_csv(tmp_path / "walk.csv", xy)
    t = np.arange(len(xs)) * 0.04
    t[150:] += 5.0
    rows = "\n".join(f"{a:.3f},{b},{c}" for a, (b, c) in zip(t, xy))
    (tmp_path / "gap.csv").write_text(f"t,x,y\n{rows}\n")
    assert run([tmp_path / "walk.csv", "--out", tmp_path / "a.npz", "--no-progress"]) == 0
    assert run([tmp_path / "gap.csv", "--out", tmp_path / "b.npz", "--no-progress", "--max-gap", "1.0"]) == 0
    assert load_map(tmp_path / "b.npz").actions.n_learned == load_map(tmp_path / "a.npz").actions.n_learned - 1


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("", "empty"),
        ("t,x,y\n", "no samples"),
        ("t,x\n0,1\n", "lacks column"),
        ("t,x,y\n0,1,2\n0.1,abc,3\n", "line 3.*'x'.*number"),
        ("t,x,y\n0,1,2\n0.1,nan,3\n", "line 3.*finite"),
        ("t,x,y\n0,1,2\n0.1,3\n", "line 3.*'y'"),
        ("t,x,y\n1,1,2\n0.5,2,3\n", "backwards"),
    ],
)
def test_bad_csv_exits_2_with_a_clear_message_and_writes_nothing(tmp_path, capsys, content, message):
    """Empty, header-only, missing column, non-numeric, NaN, short row or decreasing t: exit 2, no map."""
    csv = tmp_path / "bad.csv"
    csv.write_text(content)
    out = tmp_path / "map.npz"
    assert run([csv, "--out", out, "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "bad.csv" in err
    assert re.search(message, err), err
    assert not out.exists()


def test_missing_trajectory_file_exits_2(tmp_path, capsys):
    """A trajectory file that does not exist gives exit 2 naming it."""
    assert run([tmp_path / "none.csv", "--out", tmp_path / "m.npz"]) == 2
    assert "none.csv" in capsys.readouterr().err


def test_bad_input_keeps_an_existing_map_unchanged(tmp_path, walk):
    """A failing run never overwrites a good map written before."""
    good = tmp_path / "good.csv"
    write_csv(good, walk[:500])
    out = tmp_path / "map.npz"
    assert run([good, "--out", out, "--no-progress"]) == 0
    before = out.read_bytes()
    bad = tmp_path / "bad.csv"
    bad.write_text("t,x,y\n0,1,oops\n")
    assert run([bad, "--out", out, "--no-progress"]) == 2
    assert out.read_bytes() == before


def test_command_line_module_exits_2_without_traceback(tmp_path):
    """python -m nao_bt.learn on a bad CSV exits 2 with one error line and no traceback."""
    bad = tmp_path / "bad.csv"
    bad.write_text("t,x,y\n0,1,NaN\n")
    proc = subprocess.run([sys.executable, "-m", "nao_bt.learn", str(bad), "--out", str(tmp_path / "m.npz")],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and "error:" in proc.stderr
    assert not (tmp_path / "m.npz").exists()


#: python -c: nao_bt.learn with a save that stalls in fsync (prints "saving" first), argv from the command line.
SLOW_SAVE = ("import os, sys, time\n"
             "def slow(fd):\n"
             "    print('saving', flush=True)\n"
             "    time.sleep(60)\n"
             "os.fsync = slow\n"
             "from nao_bt.cli.learn import cli\n"
             "sys.argv = ['nao_bt.learn', *sys.argv[1:]]\n"
             "cli()\n")


def start_slow_save(csv, out) -> subprocess.Popen:
    """Start nao_bt.learn whose map save stalls after writing its temporary; return once it stalls."""
    p = subprocess.Popen([sys.executable, "-c", SLOW_SAVE, str(csv), "--out", str(out), "--no-progress"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert p.stdout is not None and p.stdout.readline() == "saving\n"
    return p


def temporaries(folder) -> list[str]:
    """The hidden temporary files in ``folder``."""
    return [p.name for p in folder.iterdir() if p.name.startswith(".") and p.name.endswith(".tmp")]


def test_kill_9_during_a_save_keeps_the_old_map_and_the_next_save_removes_the_temporary(tmp_path, walk):
    """SIGKILL mid-save leaves the old map whole and a temporary, which the next nao_bt.learn removes."""
    write_csv(tmp_path / "walk.csv", walk[:300])
    out = tmp_path / "map.npz"
    assert run([tmp_path / "walk.csv", "--out", out, "--no-progress"]) == 0
    before = out.read_bytes()
    p = start_slow_save(tmp_path / "walk.csv", out)
    p.kill()
    p.communicate(timeout=30)
    assert out.read_bytes() == before and len(temporaries(tmp_path)) == 1
    assert run([tmp_path / "walk.csv", "--out", out, "--no-progress"]) == 0
    assert temporaries(tmp_path) == [] and load_map(out).n_neurons > 0


def test_sigterm_during_a_save_exits_143_and_leaves_no_temporary(tmp_path, walk):
    """SIGTERM mid-save ends nao_bt.learn like Ctrl-C: exit 143, no map and no temporary file."""
    write_csv(tmp_path / "walk.csv", walk[:300])
    p = start_slow_save(tmp_path / "walk.csv", tmp_path / "map.npz")
    p.terminate()
    _, err = p.communicate(timeout=30)
    assert p.returncode == 143 and "Traceback" not in err
    assert sorted(q.name for q in tmp_path.iterdir()) == ["walk.csv"]

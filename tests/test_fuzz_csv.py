"""Fuzzing both trajectory CSV readers (nao_bt.learn's and the replay's): rows load or raise TrajectoryError, fast."""

from __future__ import annotations

import os
import random
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from fuzz_support import BOMB_PEAK_BYTES, fuzz_settings, outcome, traced_peak
from nao_bt.cli.learn import read_trajectory
from nao_bt.errors import TrajectoryError
from nao_bt.sim.replay import load_trajectory

CELLS = ["0", "1", "-1", "0.5", "1e300", "-1e300", "nan", "inf", "", " ", '"1"', '"', "1,2", "x", "1e-320", "9" * 400,
         "\x00", "\u00a0", "#", "t", "0x10", "1_000", "+2", "--1"]


def _cell(rng: random.Random) -> str:
    k = rng.random()
    if k < 0.4:
        return rng.choice(CELLS)
    if k < 0.8:
        return repr(rng.uniform(-3, 3))
    return "".join(chr(rng.randint(1, 0x2FF)) for _ in range(rng.randint(0, 6)))


def _csv(rng: random.Random) -> str:
    header = rng.choice(["t,x,y", "t,x,y", "T, X ,y", "x,y,t", "t,x", "t,x,y,extra", "", "#comment\nt,x,y"])
    lines = [header]
    t = 0.0
    for _ in range(rng.randint(0, 12)):
        if rng.random() < 0.7:
            t += rng.choice([0.1, 0.1, 0.0, -0.1])
            fields = [repr(t), repr(rng.uniform(-2.4, 2.4)), repr(rng.uniform(-2.9, 2.9))]
            if rng.random() < 0.3:
                fields[rng.randrange(3)] = _cell(rng)
        else:
            fields = [_cell(rng) for _ in range(rng.randint(0, 5))]
        lines.append(rng.choice([",", ";", ", "]).join(fields) if rng.random() < 0.95 else ",".join(fields))
    return rng.choice(["\n", "\r\n", "\r"]).join(lines) + rng.choice(["", "\n"])


def test_generated_csvs_load_or_raise_trajectory_error(tmp_path: Path) -> None:
    """400 generated CSVs through both readers: each loads finite, bounded values or raises TrajectoryError naming the file."""

    @fuzz_settings(400)
    @given(st.integers(0, 2**32 - 1))
    def run(seed: int) -> None:
        path = tmp_path / "t.csv"
        path.write_bytes(_csv(random.Random(seed)).encode("utf-8", "surrogatepass"))
        for res in (outcome(read_trajectory, path, name=str(path)),
                    outcome(load_trajectory, path, (5.0, 6.0), name=str(path))):
            assert isinstance(res, (tuple, TrajectoryError))
            if isinstance(res, tuple):
                t, xy = res
                assert np.all(np.isfinite(t)) and np.all(np.isfinite(xy)) and np.all(np.abs(xy) <= 1e6)

    run()


def _big_csv_with_bad_third_line(path: Path, mbytes: int) -> None:
    row = b"1.0,2.0,3.0\n"
    with path.open("wb") as f:
        f.write(b"t,x,y\n0,1,1\n0.1,oops,1\n")
        block = row * (1 << 16)
        for _ in range(mbytes * 2**20 // len(block)):
            f.write(block)


FAMILIES = {
    "field of 140,000 characters": lambda p: p.write_text("t,x,y\n0," + "1" * 140_000 + ",0\n"),
    "coordinates of 1e300": lambda p: p.write_text("t,x,y\n0,1e300,-1e300\n1,0,0\n"),
    "NUL byte": lambda p: p.write_bytes(b"t,x,y\n0,1\x00,1\n"),
    "UTF-16": lambda p: p.write_bytes("t,x,y\n0,1,1\n".encode("utf-16")),
    "open quote to the end": lambda p: p.write_text('t,x,y\n0,"1,1\n' + "2,2,2\n" * 10_000),
    "a thousand columns": lambda p: p.write_text("t,x,y\n" + ",".join(["1"] * 1000) + "\n"),
    "84 MB with a bad third line": lambda p: _big_csv_with_bad_third_line(p, 84),
    "a FIFO": lambda p: os.mkfifo(p),
}


@pytest.mark.parametrize("family", sorted(FAMILIES))
@pytest.mark.parametrize("reader", ["learn", "replay"])
def test_hostile_csv_family_is_one_trajectory_error(tmp_path: Path, family: str, reader: str) -> None:
    """Each hand-made hostile CSV is rejected by both readers with TrajectoryError, fast and in bounded memory."""
    path = tmp_path / "bad.csv"
    FAMILIES[family](path)
    fn = read_trajectory if reader == "learn" else (lambda p: load_trajectory(p, (5.0, 6.0)))
    t0 = time.perf_counter()
    res, peak = traced_peak(fn, path)
    assert isinstance(res, TrajectoryError), f"{family}: accepted"
    assert str(path) in str(res)
    assert peak < BOMB_PEAK_BYTES and time.perf_counter() - t0 < 1.0
    if family.startswith("84 MB"):
        assert ":3" in str(res) or "line 3" in str(res)

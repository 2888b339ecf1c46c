"""Render the replay page and the live page in headless Chromium and look at the screenshots."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from nao_bt.viz.frame import VizFrame
from nao_bt.viz.record import Recorder

CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome")
#: A pixel counts as an edge colour when its own channel is above HIGH and the other two are below LOW, [0..255].
HIGH, LOW = 150, 90


@pytest.fixture(scope="module")
def chromium() -> str:
    for name in CHROMIUM_NAMES:
        path = shutil.which(name)
        if path:
            return path
    pytest.skip("no Chromium on this machine (Debian: apt-get install chromium; .ci/run installs it)")


def screenshot(chromium: str, url: str, out: Path, profile: Path, budget_ms: int = 4000) -> np.ndarray:
    """Load ``url`` in headless Chromium (software WebGL) and return the screenshot as RGB, shape (600, 800, 3)."""
    from PIL import Image

    cmd = [chromium, "--headless", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
           "--disable-background-networking", "--disable-component-update", "--disable-sync", "--no-first-run",
           "--disable-quic", f"--user-data-dir={profile}", "--window-size=800,600",
           f"--virtual-time-budget={budget_ms}", f"--screenshot={out}", url]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert out.is_file(), f"chromium wrote no screenshot (exit {res.returncode}): {res.stderr[-800:]}"
    return np.asarray(Image.open(out).convert("RGB"))


def edge_pixels(img: np.ndarray) -> tuple[int, int]:
    """How many pixels look like a green (c = 1) and like a red (c = 0) edge."""
    r, g, b = (img[..., i].astype(int) for i in range(3))
    green = int(np.sum((g > HIGH) & (r < LOW) & (b < LOW)))
    red = int(np.sum((r > HIGH) & (g < LOW) & (b < LOW)))
    return green, red


def grid_map_frame(with_map: bool = True) -> VizFrame:
    """The robot at the origin on a 9 x 9 grid map over 4 x 4 m whose horizontal edges have c = 1, vertical c = 0."""
    if not with_map:
        return VizFrame(t=0.0, robot_pose=(0.0, 0.0, 0.0))
    n = 9
    xs = np.linspace(-2.0, 2.0, n)
    nodes = np.array([(x, y) for y in xs for x in xs])
    idx = np.arange(n * n).reshape(n, n)
    horizontal = np.column_stack([idx[:, :-1].ravel(), idx[:, 1:].ravel()])
    vertical = np.column_stack([idx[:-1, :].ravel(), idx[1:, :].ravel()])
    edges = np.vstack([horizontal, vertical])
    weights = np.concatenate([np.ones(len(horizontal)), np.zeros(len(vertical))])
    return VizFrame(t=0.0, robot_pose=(0.0, 0.0, 0.0), map_nodes_xy=nodes, map_edges=edges, map_weights=weights,
                    map_version=1)


def write_replay(path: Path, with_map: bool) -> None:
    rec = Recorder(None, urdf_path=None)
    for i in range(3):
        f = grid_map_frame(with_map)
        rec.update(VizFrame(**{**f.__dict__, "t": 0.1 * i}))
    rec.save(path)


def test_replay_page_renders_the_map_edge_colours(chromium: str, tmp_path: Path) -> None:
    """The recorded replay, opened from a file with no server, shows a non-blank scene with green and red edges."""
    page = tmp_path / "replay.html"
    write_replay(page, with_map=True)
    img = screenshot(chromium, page.as_uri(), tmp_path / "replay.png", tmp_path / "profile")
    assert img.std() > 10 and len(np.unique(img.reshape(-1, 3), axis=0)) > 50  # not blank
    green, red = edge_pixels(img)
    assert green > 200 and red > 200, (green, red)


def test_replay_without_a_map_has_no_edge_colours(chromium: str, tmp_path: Path) -> None:
    """Control: the same scene without the map has (almost) no pixels of the edge colours."""
    page = tmp_path / "empty.html"
    write_replay(page, with_map=False)
    img = screenshot(chromium, page.as_uri(), tmp_path / "empty.png", tmp_path / "profile")
    assert img.std() > 10
    green, red = edge_pixels(img)
    assert green < 20 and red < 20, (green, red)


def test_live_page_renders_the_map_edge_colours(chromium: str, tmp_path: Path) -> None:
    """The live page served on 127.0.0.1 shows the map's green and red edges after one update."""
    from nao_bt.viz.viewer import Viewer

    with Viewer(None, urdf_path=None, realtime=False, out=None) as viewer:
        viewer.update(grid_map_frame())
        assert viewer.flush()
        img = screenshot(chromium, viewer.url, tmp_path / "live.png", tmp_path / "profile", budget_ms=6000)
    assert img.std() > 10
    green, red = edge_pixels(img)
    assert green > 200 and red > 200, (green, red)

"""The real viewer: a fresh log in the Foxglove Studio web app (1.48.0), headless Chromium.

Opens a log just written by :func:`sim.mcaplog.record` with ``docs/foxglove_layout.json``,
seeks to two times, screenshots the page and checks from the 3D panel's pixels that the
bicycle's bodies are drawn at both times and have moved, that the contact path is drawn
from far behind up to the bicycle, and that the grid is under it. Slow (a minute or two:
the app's bundle is 56 MB of JavaScript); needs what ``make viewer`` installs
(:mod:`tests.foxglove_viewer`). ``WHIPPLE_VIEWER_OUT=docs/foxglove`` keeps the
screenshots there.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import numpy as np
import pytest

from tests import foxglove_viewer as fv

ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.slow

#: seek times (s after the start) of the two screenshots
TIMES = (1.0, 2.5)
#: length of the log (s): playing from TIMES[0] pauses long before its end
LOG_S = 5.0


def _bicycle_drawn(panel: np.ndarray) -> bool:
    """The bodies and the ghost are on the panel (the thresholds the test asserts)."""
    c = counts(panel)
    return c["frame"] > 300 and c["fork"] > 200 and c["wheel"] > 300 and c["ghost"] > 300


def classify(panel: np.ndarray) -> dict[str, np.ndarray]:
    """Masks of the colours the layout and the log draw (RGB uint8 pixels of the panel).

    ``frame``: the rear frame's red (0.8, 0.3, 0.2); ``fork``: the front frame's blue
    (0.2, 0.4, 0.8); ``wheel``: the light grey of the spokes and the cylinders' edges;
    ``rear_path``: the rear contact path's orange (0.9, 0.6, 0.1); ``ghost``: the linear
    prediction's green; ``grid``: the layout's grid (#5a5a78). Ratios, not levels, so
    the shading of lit bodies does not matter.
    """
    p = panel.astype(int)
    r, g, b = p[..., 0], p[..., 1], p[..., 2]
    return {
        "frame": (r > 120) & (r - g > 70) & (r - b > 70) & (g < 130),
        "fork": (b > 120) & (g < 0.6 * b) & (r < 0.45 * b),
        "wheel": (r > 150) & (g > 150) & (b > 150) & (np.ptp(p, axis=2) < 30),
        "rear_path": (r > 170) & (g > 100) & (g < 190) & (b < 90),
        "ghost": (g > 120) & (g > 1.6 * r) & (g > 1.6 * b),
        "grid": (np.abs(r - 90) < 25) & (np.abs(g - 90) < 25) & (b - r > 15) & (b < 150),
    }


def counts(panel: np.ndarray) -> dict[str, int]:
    """Pixels of each class of :func:`classify`."""
    return {k: int(v.sum()) for k, v in classify(panel).items()}


def _iou(a: np.ndarray, b: np.ndarray) -> float:
    return float((a & b).sum() / max(1, (a | b).sum()))


def _gap(a: np.ndarray, b: np.ndarray) -> float:
    """Smallest distance (px) between the pixels of masks ``a`` and ``b``."""
    pa, pb = np.argwhere(a), np.argwhere(b)
    if not len(pa) or not len(pb):
        return np.inf
    pb = pb[:: max(1, len(pb) // 4000)]
    best = np.inf
    for chunk in np.array_split(pa, max(1, len(pa) // 2000)):
        d = np.sqrt(((chunk[:, None, :] - pb[None, :, :]) ** 2).sum(-1)).min()
        best = min(best, float(d))
    return best


@pytest.fixture(scope="module")
def fresh_log(tmp_path_factory) -> Path:
    from whipple.linear.parameters import load
    from whipple.sim.mcaplog import record
    from whipple.sim.state import Perturbation

    path = tmp_path_factory.mktemp("viewer") / "run.mcap"
    record(path, load("benchmark"), 4.0, LOG_S, Perturbation.kick(0.5), profile="fast",
           record_rate=100.0)  # fmt: skip
    return path


def test_real_viewer_draws_the_moving_bicycle(fresh_log: Path, tmp_path: Path) -> None:
    """Seek forward to 2.5 s, back to 1 s, then play: the whole bicycle every time."""
    why = fv.missing()
    if why is not None:
        pytest.skip(why)
    from whipple.sim.mcaplog import read_log

    start = read_log(fresh_log).metadata["run"]["start_time_ns"]
    layout = json.loads((ROOT / "docs" / "foxglove_layout.json").read_text())
    shots, panels = [], []
    with fv.viewer(layout) as v:
        v.open(fresh_log)
        for t in (TIMES[1], TIMES[0]):  # forwards, then backwards
            t_ns = start + round(t * 1e9)
            v.seek(t_ns)
            assert v.time_text() == f"{t_ns // 10**9}.{t_ns % 10**9:09d}"  # it went there
            shot = tmp_path / f"viewer_t{t:g}.png"
            panels.append(v.screenshot_until(shot, _bicycle_drawn))
            shots.append(shot)
        # play from 1 s until the time field passes 1.2 s (polled, not timed), then pause
        v.play_until(lambda t_ns: t_ns > start + round((TIMES[0] + 0.2) * 1e9))
        shot = tmp_path / "viewer_played.png"
        panels.append(v.screenshot_until(shot, _bicycle_drawn))
        shots.append(shot)
        played = (v.time_ns() - start) / 1e9
        assert not v.errors, v.errors
    out = os.environ.get("WHIPPLE_VIEWER_OUT")
    if out:
        Path(out).mkdir(parents=True, exist_ok=True)
        for shot in shots:
            shutil.copy(shot, Path(out) / shot.name)
    masks = [classify(p) for p in panels]
    found = [counts(p) for p in panels]
    print("pixel counts", dict(zip((*TIMES[::-1], f"played to {played:.3f}"), found, strict=True)))
    assert TIMES[0] + 0.2 < played < LOG_S  # playing went on from the seek, and paused
    for c in found:
        # the bodies: the red frame, the blue fork and handlebar, the wheels
        assert c["frame"] > 300 and c["fork"] > 200 and c["wheel"] > 300, c
        assert c["ghost"] > 300 and c["grid"] > 1000, c
    at25, at1 = masks[0], masks[1]
    # the bicycle moved: the camera follows it, so the world (the whole ghost, fixed in
    # world) moved across the panel while the bodies stayed in view, turned and leant
    assert _iou(at1["ghost"], at25["ghost"]) < 0.2
    assert _iou(at1["frame"], at25["frame"]) < 0.7
    assert _iou(at1["fork"], at25["fork"]) < 0.7
    # the rear contact path is drawn from far behind up to the bicycle: longer at 2.5 s,
    # shorter again after seeking back to 1 s (nothing of the future is left drawn)
    assert found[0]["rear_path"] > 1.5 * found[1]["rear_path"] > 300
    for m in masks:
        bike = m["frame"] | m["fork"] | m["wheel"]
        assert _gap(m["rear_path"], bike) <= 4.0


def test_real_viewer_draws_the_live_run(tmp_path: Path) -> None:
    """``--live``: the app connects (Foxglove WebSocket, ``foxglove.websocket.v1``) and,
    while the run goes on, draws the bicycle, the path up to it and the ghost."""
    why = fv.missing()
    if why is not None:
        pytest.skip(why)
    import threading
    import time

    from whipple.linear.parameters import load
    from whipple.sim.live import LiveServer, serving
    from whipple.sim.mcaplog import record
    from whipple.sim.state import Perturbation

    layout = json.loads((ROOT / "docs" / "foxglove_layout.json").read_text())
    with LiveServer(0, pace=True) as server:
        query = f"?ds=foxglove-websocket&ds.url={server.url}"
        with fv.viewer(layout, query=query) as v:
            failed: list[BaseException] = []

            def run() -> None:
                try:
                    with serving(server):
                        record(tmp_path / "live.mcap", load("benchmark"), 4.0, 12.0,
                               Perturbation.kick(0.5), profile="fast",
                               record_rate=50.0)  # fmt: skip
                except BaseException as exc:
                    failed.append(exc)

            thread = threading.Thread(target=run, daemon=True)
            thread.start()
            deadline = time.monotonic() + 90
            while server.subscriptions < 5 and time.monotonic() < deadline:
                time.sleep(0.2)
            subscribed = server.subscriptions
            v.page.wait_for_timeout(4000)
            shot = tmp_path / "viewer_live.png"
            panel = v.screenshot(shot)
            if os.environ.get("WHIPPLE_VIEWER_OUT"):
                shutil.copy(shot, Path(os.environ["WHIPPLE_VIEWER_OUT"]) / shot.name)
            assert subscribed >= 5, subscribed
            live_errors = list(v.errors)
            thread.join(60)
    assert not failed, failed
    assert not live_errors, live_errors
    out = os.environ.get("WHIPPLE_VIEWER_OUT")
    if out:
        Path(out).mkdir(parents=True, exist_ok=True)
        shutil.copy(shot, Path(out) / shot.name)
    c = counts(panel)
    print("live pixel counts", c)
    # (the fork may be seen edge-on at the moment of the screenshot: fewer pixels)
    assert c["frame"] > 300 and c["fork"] > 100 and c["wheel"] > 300, c
    assert c["ghost"] > 300 and c["grid"] > 1000 and c["rear_path"] > 100, c
    m = classify(panel)
    assert _gap(m["rear_path"], m["frame"] | m["fork"] | m["wheel"]) <= 4.0

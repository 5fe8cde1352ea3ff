"""Drive the real Foxglove Studio web app (1.48.0) in headless Chromium, for the viewer tests.

The app is the prebuilt bundle of the npm package ``@foxglove/studio-base`` (installed by
``make viewer`` into ``tools/foxglove-viewer/node_modules``), mounted by
``tools/foxglove-viewer/index.html`` and ``glue.js`` with the local MCAP data source and
in-memory stand-ins for the app configuration and layout storage. This module serves that
folder and a layout on 127.0.0.1, starts Debian's ``chromium`` through Playwright (its
``executable_path``; no browser download) with SwiftShader WebGL, loads a log through the
app's hidden file input and seeks by typing a time into the playback time field.

Nothing is fetched from outside 127.0.0.1 (requests to other hosts are aborted).
"""

from __future__ import annotations

import functools
import http.server
import json
import shutil
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from tests.waiting import HANG_GUARD_S

ROOT = Path(__file__).resolve().parents[1]
VIEWER_DIR = ROOT / "tools" / "foxglove-viewer"
BUNDLE = VIEWER_DIR / "node_modules" / "@foxglove" / "studio-base" / "assets" / "index.js"
CHROMIUM_FLAGS = [
    "--headless=new",
    "--no-sandbox",
    "--use-gl=angle",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--ignore-gpu-blocklist",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--disable-dev-shm-usage",
]


def chromium_path() -> str | None:
    """Debian's chromium, or None."""
    return shutil.which("chromium") or shutil.which("chromium-browser")


def missing() -> str | None:
    """Why the viewer cannot run here (None when it can)."""
    if not BUNDLE.is_file():
        return f"{BUNDLE} missing (make viewer)"
    if chromium_path() is None:
        return "no chromium (tools/system-deps.sh installs Debian's)"
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "no playwright (pip install -e '.[viewer]')"
    return None


class _Handler(http.server.SimpleHTTPRequestHandler):
    extensions_map = {  # noqa: RUF012
        **http.server.SimpleHTTPRequestHandler.extensions_map,
        ".wasm": "application/wasm",
        ".js": "text/javascript",
    }
    layout: bytes = b"{}"

    def do_GET(self) -> None:
        if self.path.split("?")[0] == "/layout.json":
            self.send_response(200)
            self.send_header("Content-Type", "application/json")
            self.send_header("Content-Length", str(len(self.layout)))
            self.end_headers()
            self.wfile.write(self.layout)
            return
        super().do_GET()

    def log_message(self, *args) -> None:
        pass


@contextmanager
def serve(layout: dict) -> Iterator[str]:
    """Serve the viewer folder and ``layout`` (as /layout.json) on 127.0.0.1; yield the URL."""
    handler = type("H", (_Handler,), {"layout": json.dumps(layout).encode()})
    server = http.server.ThreadingHTTPServer(
        ("127.0.0.1", 0), functools.partial(handler, directory=str(VIEWER_DIR))
    )
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{server.server_address[1]}/index.html"
    finally:
        server.shutdown()
        server.server_close()


class Viewer:
    """One page of the app: open a log, seek, screenshot the 3D panel."""

    def __init__(self, page, errors: list[str]):
        self.page = page
        self.errors = errors

    def open(self, log: Path, timeout_ms: float = 120_000) -> None:
        """Load ``log`` through the hidden file input; wait until the time field shows."""
        self.page.set_input_files("input[data-puppeteer-file-upload]", str(log))
        self.page.wait_for_selector('[data-testid="PlaybackTime-text"]', timeout=timeout_ms)

    def seek(self, t_ns: int, settle_ms: float = 3000) -> None:
        """Seek to the log time ``t_ns`` (ns since the epoch) through the time field."""
        box = self.page.locator('[data-testid="PlaybackTime-text"] input')
        box.click()
        box.fill(f"{t_ns // 10**9}.{t_ns % 10**9:09d}")
        box.press("Enter")
        self.page.mouse.move(1, 1)
        self.page.wait_for_timeout(settle_ms)

    def play(self, seconds: float) -> None:
        """Press play, wait ``seconds`` of wall time, press pause."""
        self.page.locator('button[aria-label="Play"], button[title="Play"]').first.click()
        self.page.wait_for_timeout(seconds * 1000)
        self.page.locator('button[aria-label="Pause"], button[title="Pause"]').first.click()
        self.page.mouse.move(1, 1)
        self.page.wait_for_timeout(2000)

    def play_until(self, reached, guard_s: float = HANG_GUARD_S) -> None:
        """Press play, poll the time field until ``reached(time_ns)`` holds, press pause.

        No wall time decides where playback stops (a busy machine plays slower and
        clicks later): the poll does, bounded only by the hang guard ``guard_s`` (s).
        """
        import time

        self.page.locator('button[aria-label="Play"], button[title="Play"]').first.click()
        deadline = time.monotonic() + guard_s
        while not reached(self.time_ns()) and time.monotonic() < deadline:
            self.page.wait_for_timeout(50)
        self.page.locator('button[aria-label="Pause"], button[title="Pause"]').first.click()
        self.page.mouse.move(1, 1)

    def screenshot_until(self, path: Path, drawn, guard_s: float = HANG_GUARD_S) -> np.ndarray:
        """Screenshots until ``drawn(panel)`` holds; returns the last panel, drawn or not
        after the hang guard ``guard_s`` (s).

        The app draws the 3D panel on demand, and on a busy machine a frame may come late
        or be dropped: every 5 s without the drawing, the time shown is entered again
        (a seek to where the app already is), which draws the panel anew.
        """
        import time

        deadline = time.monotonic() + guard_s
        nudge = time.monotonic() + 5.0
        panel = self.screenshot(path)
        while not drawn(panel) and time.monotonic() < deadline:
            self.page.wait_for_timeout(250)
            if time.monotonic() > nudge:
                self.seek(self.time_ns(), settle_ms=500)
                nudge = time.monotonic() + 5.0
            panel = self.screenshot(path)
        return panel

    def time_ns(self) -> int:
        """The current time shown in the time field (ns since the epoch)."""
        sec, _, frac = self.time_text().partition(".")
        return int(sec) * 10**9 + int((frac + "000000000")[:9])

    def time_text(self) -> str:
        return self.page.locator('[data-testid="PlaybackTime-text"] input').input_value()

    def panel_box(self) -> dict:
        """The 3D panel's canvas (x, y, width, height in CSS px)."""
        canvas = self.page.locator("canvas").first
        return canvas.bounding_box()

    def wait_for_time(self, timeout_ms: float = 120_000) -> None:
        """Wait until the time field shows (a source is open: a file, or a live run)."""
        self.page.wait_for_selector('[data-testid="PlaybackTime-text"]', timeout=timeout_ms)

    def screenshot(self, path: Path) -> np.ndarray:
        """Save the page as PNG at ``path``; return the 3D panel's pixels (H, W, 3 uint8)."""
        self.page.screenshot(path=str(path))
        from matplotlib.image import imread

        img = imread(str(path))[..., :3]
        img = (img * 255).round().astype(np.uint8) if img.dtype != np.uint8 else img
        b = self.panel_box()
        x0, y0 = int(b["x"]), int(b["y"])
        return img[y0 : y0 + int(b["height"]), x0 : x0 + int(b["width"])]


@contextmanager
def viewer(layout: dict, width: int = 1400, height: int = 900, query: str = "") -> Iterator[Viewer]:
    """The app in headless Chromium with ``layout``, mounted and ready for a file.

    ``query`` is appended to the page's URL (the app's deep links: for a live run
    ``?ds=foxglove-websocket&ds.url=ws://127.0.0.1:PORT``).
    """
    import tempfile

    from playwright.sync_api import sync_playwright

    with serve(layout) as url, tempfile.TemporaryDirectory() as profile:
        with sync_playwright() as pw:
            ctx = pw.chromium.launch_persistent_context(
                profile,
                executable_path=chromium_path(),
                args=CHROMIUM_FLAGS,
                ignore_default_args=["--headless"],
                headless=True,
                viewport={"width": width, "height": height},
            )
            try:
                errors: list[str] = []
                page = ctx.new_page()
                page.on("pageerror", lambda exc: errors.append(str(exc)))
                page.route(
                    "**/*",
                    lambda route: (
                        route.continue_()
                        if route.request.url.startswith("http://127.0.0.1")
                        or route.request.url.startswith("data:")
                        or route.request.url.startswith("blob:")
                        else route.abort()
                    ),
                )
                page.goto(url + query, timeout=240_000, wait_until="commit")
                page.wait_for_function(
                    "self.__whippleMounted === true || self.__whippleError !== undefined",
                    timeout=240_000,
                )
                err = page.evaluate("self.__whippleError")
                if err:
                    raise RuntimeError(f"the viewer did not mount: {err}")
                page.wait_for_selector("input[data-puppeteer-file-upload]", state="attached")
                yield Viewer(page, errors)
            finally:
                ctx.close()

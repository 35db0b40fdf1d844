"""Fixtures of the browser tests: the GUI as a subprocess, headless Debian chromium.

The tests skip (with the reason) when /usr/bin/chromium, playwright or dash is missing. In CI
``.ci/run`` installs chromium with apt. Never ``playwright install``: Playwright drives the
system chromium through ``executable_path``. Screenshots go to ``tests/browser/artifacts``
(or ``$PCMKIT_ARTIFACTS``).
"""

from __future__ import annotations

import contextlib
import os
import pathlib
import socket
import subprocess
import sys
import time
import urllib.request

import pytest

CHROMIUM = "/usr/bin/chromium"
ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync",
        "--enable-unsafe-swiftshader"]
ROOT = pathlib.Path(__file__).resolve().parents[2]
ARTIFACTS = pathlib.Path(os.environ.get("PCMKIT_ARTIFACTS",
                                        pathlib.Path(__file__).parent / "artifacts"))


def _requirements() -> str | None:
    if not os.path.exists(CHROMIUM):
        return f"{CHROMIUM} is missing (apt-get install -y chromium)"
    for mod in ("dash", "plotly", "playwright.sync_api"):
        try:
            __import__(mod)
        except ImportError as exc:
            return f"{mod} is not installed ({exc}); pip install -e '.[dev]'"
    return None


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="session")
def artifacts() -> pathlib.Path:
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    return ARTIFACTS


@contextlib.contextmanager
def gui_server(artifacts: pathlib.Path, log_name: str = "server.log"):
    """Run ``pcmkit gui keops-delta`` on 127.0.0.1:<free port>; yield its URL."""
    why = _requirements()
    if why:
        pytest.skip(why)
    port = _free_port()
    log = open(artifacts / log_name, "w")  # noqa: SIM115 - closed in the finally
    proc = subprocess.Popen(
        [sys.executable, "-m", "pcmkit.gui.cli", "keops-delta", "--port", str(port)],
        stdout=log, stderr=subprocess.STDOUT, cwd=ROOT)
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 90
    try:
        while True:
            if proc.poll() is not None:
                pytest.fail(f"the GUI server exited with {proc.returncode}")
            try:
                with urllib.request.urlopen(url + "/_dash-layout", timeout=2) as r:
                    if r.status == 200:
                        break
            except OSError:
                pass
            if time.monotonic() > deadline:
                pytest.fail("the GUI server did not answer /_dash-layout within 90 s")
            time.sleep(0.3)
        yield url
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
        log.close()


@pytest.fixture(scope="session")
def gui_url(artifacts):
    """The GUI server shared by the test session (a module may override it with its own)."""
    with gui_server(artifacts) as url:
        yield url


@pytest.fixture(scope="session")
def browser():
    why = _requirements()
    if why:
        pytest.skip(why)
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=CHROMIUM, headless=True, args=ARGS)
        yield b
        b.close()


def _open_page(context, url):
    """A page on the app, its 3D view drawn; ``errors`` collects page errors and
    ``server_errors`` every response with an HTTP status >= 500 (a callback that crashed)."""
    pg = context.new_page()
    errors: list[str] = []
    server_errors: list[str] = []
    pg.on("pageerror", lambda e: errors.append(str(e)))
    pg.on("response", lambda r: server_errors.append(f"{r.status} {r.url}")
          if r.status >= 500 else None)
    pg.goto(url)
    wait_drawn(pg)
    pg.errors = errors
    pg.server_errors = server_errors
    return pg


def wait_drawn(pg) -> None:
    """Wait until the page's 3D view is drawn (after a load or a reload)."""
    pg.wait_for_function("() => { const g = document.querySelector('#view .js-plotly-plot');"
                         " return g && g._fullData && g._fullData.length > 5; }",
                         timeout=60_000)


@pytest.fixture
def page(browser, gui_url):
    """A fresh page (a new GUI session) on the app, its 3D view drawn."""
    context = browser.new_context(viewport={"width": 1400, "height": 1000})
    yield _open_page(context, gui_url)
    context.close()


@pytest.fixture
def new_page(browser, gui_url):
    """Open more pages (each a new GUI session, in its own browser context)."""
    contexts = []

    def make():
        context = browser.new_context(viewport={"width": 1400, "height": 1000})
        contexts.append(context)
        return _open_page(context, gui_url)

    yield make
    for c in contexts:
        c.close()


@pytest.fixture(scope="session")
def gui_server_factory():
    """:func:`gui_server`, for modules that start a server of their own."""
    return gui_server

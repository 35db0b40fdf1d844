"""The move panel's vibration modes in a real browser: the list and the animated mode.

A server of this module's own: a driver another test file left connected on the shared
server would move every new page of its design to the driver's pose (tests/browser/
test_gui_defects.py, "a reload finds the running driver"), and the modes of that pose are
not the symmetric home pose's.
"""

from __future__ import annotations

import re

import pytest

WAIT = 60_000


@pytest.fixture(scope="module")
def gui_url(artifacts, gui_server_factory):
    with gui_server_factory(artifacts, "server_modes.log") as url:
        yield url


def _wait_text(page, selector: str, pattern: str) -> str:
    page.wait_for_function(
        "([sel, pat]) => { const e = document.querySelector(sel);"
        " return e && new RegExp(pat).test(e.innerText); }", arg=[selector, pattern],
        timeout=WAIT)
    return page.inner_text(selector)


def test_vibration_modes_of_the_pose_shown(page, artifacts):
    """The move panel's button lists the natural frequencies about the pose on the page
    (pcmkit.analysis.modes; keops-delta at home, massless platform: a pair near 4.5 Hz)."""
    page.click("#modes-btn")
    text = _wait_text(page, "#modes-list", r"Hz \(")
    rows = page.locator("#modes-list li.mode-row")
    assert rows.count() == 6
    freqs = [float(re.match(r"([0-9.e+-]+) Hz", rows.nth(k).inner_text()).group(1))
             for k in range(6)]
    assert freqs == sorted(freqs) and 4.0 < freqs[0] < 5.0, text
    assert freqs[1] == pytest.approx(freqs[0], rel=1e-3)

    # the animated mode: pick mode 3, its period drawn in frames; "play" moves the rods
    page.check("#modes-pick input[value='2']")
    graph = "#mode-view .js-plotly-plot"
    page.wait_for_function(
        "(sel) => { const g = document.querySelector(sel);"
        " return g && g._transitionData && g._transitionData._frames.length > 0; }",
        arg=graph, timeout=60_000)
    info = page.evaluate(
        "(sel) => { const g = document.querySelector(sel);"
        " return {title: g.layout.title.text, frames: g._transitionData._frames.length,"
        " names: g.data.map(t => t.name), x: g.data[1].x.slice(0, 40)}; }", graph)
    assert info["names"] == ["equilibrium", "rods", "platform"], info
    assert info["title"].startswith(f"mode 3: {freqs[2]:.4g} Hz"), info["title"]
    assert info["frames"] == 48
    page.locator("#mode-view").get_by_text("play", exact=True).click()
    page.wait_for_function(
        "([sel, x0]) => { const x = document.querySelector(sel).data[1].x;"
        " return x.slice(0, 40).some((v, i) => v !== null && Math.abs(v - x0[i]) > 1e-6); }",
        arg=[graph, info["x"]], timeout=60_000)
    page.locator("#mode-view").screenshot(path=str(artifacts / "mode_animation.png"))
    assert not page.errors

"""Defects found in the browser (a crash, stuck sessions, an orphaned driver, a run that
starts with a jump, and smaller ones), each reproduced in headless chromium: see conftest.py.

No timed assertions: every wait is for a state of the page (the timeout only guards against
a hang). The module runs its own GUI server: drivers live in a server-wide registry
(``pcmkit.gui.state``), and a page on a design with a connected driver shows that driver's
pose, so these tests must not meet the drivers other files leave connected (nor leave
theirs to them).
"""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

VIEW = "document.querySelector('#view .js-plotly-plot')"
WAIT = 60_000
LOADS = ("fx", "fy", "fz", "mx", "my", "mz")


@pytest.fixture(scope="module")
def gui_url(artifacts, gui_server_factory):
    """A server of this module's own: its drivers (a server-wide registry) and its pages
    start from nothing, whatever other test files left connected."""
    with gui_server_factory(artifacts, "server_defects.log") as url:
        yield url


def _wait_drawn(page) -> None:
    page.wait_for_function(f"() => {{ const g = {VIEW}; return g && g._fullData"
                           " && g._fullData.length > 5; }", timeout=WAIT)


def _wait_text(page, selector: str, pattern: str) -> str:
    page.wait_for_function(
        "([sel, pat]) => { const e = document.querySelector(sel);"
        " return e && new RegExp(pat).test(e.innerText); }", arg=[selector, pattern],
        timeout=WAIT)
    return page.inner_text(selector)


def _value_id(index: int) -> str:
    cid = json.dumps({"index": index, "type": "fk-value"}, separators=(",", ":"))
    return f"[id='{cid}']"


def _load_text(loads: dict) -> str:
    f = ", ".join(f"{loads[n]:g}" for n in LOADS[:3])
    m = ", ".join(f"{loads[n]:g}" for n in LOADS[3:])
    return f"F {f} N; M {m} N m"


def _set_load(page, name: str, value: float) -> None:
    page.fill(f"#load-{name}", str(value))
    page.press(f"#load-{name}", "Enter")


def _apply_loads(page, steps, loads=None) -> dict:
    """Enter the loads one by one, each time waiting until the readout shows that load."""
    loads = dict.fromkeys(LOADS, 0) if loads is None else loads
    for name, v in steps:
        loads[name] = v
        _set_load(page, name, v)
        _wait_text(page, "#readout-7", "^" + re.escape(_load_text(loads)) + "$")
    return loads


def _pick_design(page, name: str) -> None:
    page.click("#design-select")
    page.get_by_role("option", name=name, exact=True).click()
    page.wait_for_function(f"(n) => {VIEW}._fullLayout.title.text === n", arg=name,
                           timeout=WAIT)
    _wait_text(page, "#readout-0", "^converged$")


def _trace(page, name: str, prop: str = "x") -> list:
    from pcmkit.gui.figures import IDX

    return page.evaluate(f"() => Array.from({VIEW}._fullData[{IDX[name]}].{prop} || [])")


def _wait_path(page, n: int | None = None) -> int:
    """Wait until the 3D view draws a trajectory path (of n points); its length."""
    from pcmkit.gui.figures import IDX

    page.wait_for_function(f"(n) => {{ const x = {VIEW}._fullData[{IDX['path']}].x;"
                           " return x && x.length > 0 && (n === null || x.length === n); }",
                           arg=n, timeout=WAIT)
    return len(_trace(page, "path"))


def _numbers(text: str) -> list[float]:
    return [float(v) for v in re.findall(r"-?\d+\.\d+", text)]


# ------------------------------------------------------------------ 1. trajectory failures
def test_trajectory_with_unreachable_points_keeps_the_previous_one(page, new_page, tmp_path):
    page.click("#traj-solve")
    good = _wait_text(page, "#traj-msg", "set-points")
    n_good = int(re.search(r"(\d+) set-points", good).group(1))
    assert f"{n_good} converged" in good
    _wait_path(page, n_good)

    far = tmp_path / "far.csv"
    far.write_text("t_s,x_mm,y_mm,z_mm\n0,0,0,460\n1,300,0,460\n2,600,0,900\n")
    page.set_input_files("#traj-upload input[type=file]", str(far))
    msg = _wait_text(page, "#traj-msg", "far.csv")
    assert "did not" in msg and "line along x" in msg and "is kept" in msg, msg
    failed = [ln for ln in msg.splitlines() if ln.startswith("failed at t = ")]
    assert failed and all(re.match(r"failed at t = \d+\.\d+ s \(set-point \d+\): \w+: .+", ln)
                          for ln in failed), msg
    # the previous trajectory is still the one in use: its path, slider and set-points
    assert len(_trace(page, "path")) == n_good
    with page.expect_download() as dl:
        page.click("#dl-traj-btn")
    path = tmp_path / "setpoints.csv"
    dl.value.save_as(path)
    assert len(path.read_text().strip().splitlines()) == n_good + 1
    assert "line along x" in page.inner_text("#dl-traj-msg")

    none = tmp_path / "nowhere.csv"
    none.write_text("t_s,x_mm,y_mm,z_mm\n0,600,0,900\n1,700,0,900\n")
    page.set_input_files("#traj-upload input[type=file]", str(none))
    msg = _wait_text(page, "#traj-msg", "nowhere.csv")
    assert "0 converged" in msg and "failed at t = 0.0000 s" in msg and "is kept" in msg, msg
    assert len(_trace(page, "path")) == n_good
    assert not page.server_errors and not page.errors
    # a download that cannot happen says why
    fresh = new_page()
    fresh.click("#dl-traj-btn")
    msg = _wait_text(fresh, "#dl-traj-msg", ".")
    assert "solve a trajectory" in msg, msg
    assert not fresh.server_errors


# ------------------------------------------------- 2. far branch, reset, fields match pose
def test_loads_leave_a_far_branch_and_fields_match_the_pose(page, artifacts):
    from pcmkit.gui.figures import IDX

    home_pos = _numbers(page.inner_text("#readout-2"))
    home_inputs = page.inner_text("#readout-1")
    # the sequence: the platform tilts ~94 deg, then every load goes back to 0
    steps = [("fz", 50), ("fy", 10), ("fx", 10), ("fz", 30), ("mx", 0.5), ("my", -0.5),
             ("mz", 0.3)]
    loads = _apply_loads(page, steps)
    assert float(page.inner_text("#readout-5").split()[0]) > 60
    for name in ("fx", "fy", "mz", "my", "mx", "fz"):
        loads = _apply_loads(page, [(name, 0)], loads)
        assert page.inner_text("#readout-0") == "converged"
    # unloaded again: level at home, as a cold solve puts it
    assert float(page.inner_text("#readout-5").split()[0]) == pytest.approx(0, abs=0.01)
    assert _numbers(page.inner_text("#readout-2")) == pytest.approx(home_pos, abs=0.01)
    assert page.evaluate(f"() => {VIEW}._fullData[{IDX['load']}].visible") is False

    # a load the solver finds no equilibrium for (10 kN of compression: the rods buckle far
    # beyond their Euler load): the pose stays, and the field goes back to it
    loads = _apply_loads(page, [("fz", 20)], loads)
    name_before = page.evaluate(f"() => {VIEW}._fullData[{IDX['load']}].name")
    _set_load(page, "fz", -10000)
    _wait_text(page, "#message", "no equilibrium")
    page.wait_for_function("() => document.querySelector('#load-fz').value === '20'",
                           timeout=WAIT)
    assert page.inner_text("#readout-7") == _load_text(loads)
    assert page.evaluate(f"() => {VIEW}._fullData[{IDX['load']}].name") == name_before
    assert "20 N" in name_before

    # reset to home: inputs, loads and every field back to the unloaded home pose
    page.fill(_value_id(0), "350")
    page.press(_value_id(0), "Enter")
    _wait_text(page, "#readout-1", r"^350\.00 mm")
    page.click("#home-reset")
    _wait_text(page, "#readout-1", "^" + re.escape(home_inputs) + "$")
    assert page.inner_text("#readout-7") == _load_text(dict.fromkeys(LOADS, 0))
    assert all(page.input_value(f"#load-{n}") == "0" for n in LOADS)
    assert float(page.input_value(_value_id(0))) == pytest.approx(
        _numbers(home_inputs)[0])
    page.screenshot(path=str(artifacts / "reset_home.png"))
    assert not page.server_errors


# --------------------------------------------------------------------- 3. limit warnings
def test_an_unstable_equilibrium_is_flagged_in_the_readout_and_on_its_rods(page, artifacts):
    # Fx = 10 N, Fz = 50 N with the platform held at the home position by IK: rods 1 and 2
    # carry 3.6 N of compression, beyond their Euler load: converged, but not stable
    page.click("#home-reset")
    _wait_text(page, "#readout-8", "^none reached$")
    _apply_loads(page, [("fz", 50), ("fx", 10)])
    assert "not a stable" not in page.inner_text("#readout-8")
    page.fill("#ik-x", "0")
    page.fill("#ik-y", "0")
    page.fill("#ik-z", "460.124")
    page.press("#ik-z", "Enter")
    flags = _wait_text(page, "#readout-8", "not a stable equilibrium")
    assert page.inner_text("#readout-0") == "converged"
    assert "unstable direction" in flags
    assert re.search(r"rod 1: 2 unstable direction\(s\) with the platform held", flags), flags
    assert re.search(r"rod 2: 2 unstable direction\(s\) with the platform held", flags), flags
    assert len(_trace(page, "over_limit")) > 0  # the two rods are marked on the view
    page.screenshot(path=str(artifacts / "unstable_flag.png"))
    page.click("#home-reset")
    _wait_text(page, "#readout-8", "^none reached$")


def test_limits_are_flagged_in_the_readout_and_on_the_rods(page, artifacts):
    from pcmkit.gui.figures import IDX

    assert page.inner_text("#readout-8") == "none reached"
    assert _trace(page, "over_limit") == []
    _apply_loads(page, [("fz", 50), ("fy", 10), ("fx", 10), ("fz", 30)])
    assert page.inner_text("#readout-0") == "converged"
    flags = page.inner_text("#readout-8")
    assert re.search(r"rod \d: joint tilt \d+\.\d deg over its limit 30\.0 deg", flags), flags
    assert re.search(r"parasitic angle \d+\.\d deg over 10 deg", flags), flags
    assert len(_trace(page, "over_limit")) > 0
    assert "over a limit: rod" in page.evaluate(f"() => {VIEW}._fullData[{IDX['over_limit']}]"
                                                ".name")
    page.screenshot(path=str(artifacts / "limit_flags.png"))
    # a guide at the end of its stroke
    page.click("#home-reset")
    _wait_text(page, "#readout-8", "^none reached$")
    top = page.get_attribute(_value_id(0), "max")
    page.fill(_value_id(0), top)
    page.press(_value_id(0), "Enter")
    flags = _wait_text(page, "#readout-8", "stroke")
    assert "guide 1 at the upper end of its stroke" in flags, flags
    assert len(_trace(page, "stroke_end")) > 0
    assert not page.server_errors


# ------------------------------------------------- 4. long jobs do not block other solves
def test_workspace_job_blocks_no_other_page_and_can_be_cancelled(page, new_page, artifacts):
    pytest.importorskip("xarray")
    page.click("text=workspace")
    zs = [float(v) for v in page.input_value("#ws-z").split(",")]
    # minutes of work (61 planes at the finest step): far more than one move of another page
    page.fill("#ws-z", ", ".join(f"{v:.1f}" for v in np.linspace(min(zs) + 5, max(zs) - 5, 61)))
    page.fill("#ws-step", page.get_attribute("#ws-step", "min"))
    page.fill("#ws-radius", "200")
    page.click("#ws-compute")
    _wait_text(page, "#ws-msg", "computing")
    other = new_page()
    _wait_text(other, "#busy", "workspace of keops-delta")  # every page sees the busy server
    before = other.inner_text("#readout-1")
    other.fill(_value_id(0), "320")
    other.press(_value_id(0), "Enter")
    _wait_text(other, "#readout-1", r"^320\.00 mm")
    assert other.inner_text("#readout-1") != before
    # the job was still running when that solve came back: it can be cancelled now
    page.click("#ws-cancel")
    msg = _wait_text(page, "#ws-msg", "cancelled|no workspace computation is running")
    assert "cancelled" in msg, msg
    _wait_text(other, "#busy", "^$")
    page.screenshot(path=str(artifacts / "workspace_cancelled.png"), full_page=True)
    assert not page.server_errors and not other.server_errors


# ------------------------------------------------------- 5. one owner per driver, stop all
def _start_run(page, design: str, tmp_path) -> None:
    """Connect the simulator of a design, home it and start a slow 30 s run."""
    _pick_design(page, design)
    x, y, z = _numbers(page.inner_text("#readout-2"))
    t = np.linspace(0, 30, 31)
    path = tmp_path / "slow.csv"
    path.write_text("t_s,x_mm,y_mm,z_mm\n" + "".join(
        f"{a:g},{x + 5 * np.sin(np.pi * a / 15):.4f},{y:.4f},{z:.4f}\n" for a in t))
    page.fill("#traj-rate", "10")
    page.set_input_files("#traj-upload input[type=file]", str(path))
    msg = _wait_text(page, "#traj-msg", "slow.csv")
    assert "301 converged" in msg, msg
    page.click("#drv-connect")
    _wait_text(page, "#drv-status", r"connected \(simulator\)")
    page.click("#drv-home")
    _wait_text(page, "#drv-status", "^homed")
    page.click("#drv-run")
    _wait_text(page, "#drv-status", "^(approaching|running)")


def test_a_reload_finds_the_running_driver_and_stops_it(page, artifacts, tmp_path):
    _start_run(page, "vertical-delta", tmp_path)
    page.reload()
    _wait_drawn(page)
    page.wait_for_function(f"() => {VIEW}._fullLayout.title.text === 'vertical-delta'",
                           timeout=WAIT)
    status = _wait_text(page, "#drv-status", "^(approaching|running|disconnected|run )")
    assert re.match("^(approaching|running)", status), status
    page.click("#drv-stop")
    status = _wait_text(page, "#drv-status", "^aborted")
    assert "stop" in status.lower()
    # at rest, the view shows the pose at the axes' reported positions
    page.wait_for_function(
        "() => { const s = document.querySelector('#drv-status').innerText;"
        " const m = s.match(/positions (.*)$/m);"
        " return m && document.querySelector('#readout-1').innerText === m[1].trim(); }",
        timeout=WAIT)
    page.screenshot(path=str(artifacts / "driver_after_reload.png"))
    assert not page.server_errors


def test_stop_all_reaches_a_driver_of_another_page(page, new_page, tmp_path):
    _start_run(page, "horizontal-delta", tmp_path)
    other = new_page()  # keops-delta, another session: not the page that runs
    _wait_text(other, "#busy", "driver sim of horizontal-delta")
    other.click("#stop-all")
    msg = _wait_text(other, "#stop-all-msg", "stop")
    assert "horizontal-delta (simulator): stop sent" in msg, msg
    status = _wait_text(page, "#drv-status", "^(aborted|run completed)")
    assert status.startswith("aborted") and "stop" in status.lower(), status
    assert not page.server_errors and not other.server_errors


# --------------------------------------------------------------- 6. home and pose agree
def test_stewart_gough_simulator_stands_at_the_home_pose(page):
    _pick_design(page, "stewart-gough")
    home = page.inner_text("#readout-1")
    page.click("#drv-connect")
    status = _wait_text(page, "#drv-status", r"connected \(simulator\)")
    assert status.split("positions ", 1)[1] == home, (status, home)
    page.click("#drv-home")
    status = _wait_text(page, "#drv-status", "^homed")
    assert status.split("positions ", 1)[1] == home, (status, home)


# --------------------------------------------------------------------- 7. smaller items
def test_imu_reupload_and_offset_fields_compare_again(page, tmp_path):
    import pcmkit
    from pcmkit.analysis import line, simulate_imu, solve_trajectory, workspace_centre
    from pcmkit.io import write_mtmanager

    robot = pcmkit.load_design("keops-delta")
    traj = solve_trajectory(robot, line(workspace_centre(robot), "x", amplitude=0.02),
                            rate=10, singularity=None)
    log = simulate_imu(traj, rate=50, offset=1.0, noise_deg=0.05, seed=1)
    path = tmp_path / "MT_again.txt"
    write_mtmanager(path, log.t + log.start_time, log.quaternion, update_rate=50)
    page.fill("#traj-rate", "10")
    page.click("#traj-solve")
    _wait_text(page, "#traj-msg", "set-points")
    page.click("text=experiment (IMU)")
    page.set_input_files("#imu-upload input[type=file]", str(path))
    _wait_text(page, "#imu-msg", r"samples compared, offset .* \(searched")
    # the offset fields take effect without another upload
    page.uncheck("#imu-find input[value=find]")
    page.fill("#imu-offset", "0.5")
    page.press("#imu-offset", "Enter")
    _wait_text(page, "#imu-msg", r"offset 0\.500 s \(given\)")
    # the same file again is compared again (here with the given offset)
    page.check("#imu-find input[value=find]")
    _wait_text(page, "#imu-msg", r"\(searched")
    page.uncheck("#imu-find input[value=find]")
    _wait_text(page, "#imu-msg", r"\(given\)")
    with page.expect_request(lambda r: "_dash-update-component" in r.url
                             and "imu-upload.contents" in (r.post_data or "")):
        page.set_input_files("#imu-upload input[type=file]", str(path))
    _wait_text(page, "#imu-msg", r"MT_again\.txt: \d+ samples compared, offset 0\.500 s")
    assert not page.server_errors


def test_design_switch_clears_the_previous_designs_results(page):
    page.fill("#traj-rate", "10")
    page.click("#traj-solve")
    _wait_text(page, "#traj-msg", "set-points")
    _wait_path(page)
    _pick_design(page, "rotational-delta")
    page.wait_for_function("() => document.querySelector('#traj-plots .js-plotly-plot')"
                           "._fullData.length === 0", timeout=WAIT)
    assert page.inner_text("#traj-msg") == ""
    assert _trace(page, "path") == []
    assert page.get_attribute("#traj-slider [role=slider]", "aria-valuemax") == "0"


def test_violations_are_all_listed():
    from types import SimpleNamespace

    pytest.importorskip("dash")
    from pcmkit.gui.panels.trajectory import _traj_report

    violations = tuple(f"speed: input {i} over its maximum speed" for i in range(1, 7))
    traj = SimpleNamespace(converged=np.ones(3, bool), n_points=3, t=np.array([0, 0.5, 1.0]),
                           failures=(), violations=violations)
    lines, kind = _traj_report("path.csv", traj, 2.0)
    assert kind == "warn"
    assert [ln for ln in lines if ln.startswith("speed:")] == list(violations)


def test_rate_message_gives_the_range(page):
    low = page.get_attribute("#traj-rate", "min")
    page.fill("#traj-rate", "0.5")
    page.click("#traj-solve")
    msg = _wait_text(page, "#traj-msg", "rate")
    assert f"from {low} to {page.get_attribute('#traj-rate', 'max')}" in msg, msg


def test_exact_stroke_end_in_degrees_is_accepted(page):
    _pick_design(page, "rotational-delta")
    low = page.get_attribute(_value_id(0), "min")
    assert re.fullmatch(r"-?\d+(\.\d{1,6})?", low), low  # shown as the design's number
    page.fill(_value_id(0), low)
    page.press(_value_id(0), "Enter")
    shown = _wait_text(page, "#readout-1", "^" + re.escape(f"{float(low):.2f} deg"))
    assert "enter a number" not in page.inner_text("#message"), shown


def test_upload_messages_name_the_file(page, tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("t_s,x,y_m,z_m\n0,0,0,0.46\n1,0.01,0,0.46\n")
    page.set_input_files("#traj-upload input[type=file]", str(bad))
    msg = _wait_text(page, "#traj-msg", "path not loaded")
    assert "bad.csv" in msg and "pcmkit-gui-" not in msg and "/tmp" not in msg, msg
    binary = tmp_path / "picture.toml"
    binary.write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR" + bytes(range(128, 256)))
    page.set_input_files("#design-upload input[type=file]", str(binary))
    msg = _wait_text(page, "#design-msg", "design not loaded")
    assert "picture.toml: not a text file" in msg and "codec" not in msg, msg


def test_ik_solves_only_on_enter_or_go(page):
    posts: list[str] = []
    page.on("request", lambda r: posts.append(r.post_data or "")
            if "_dash-update-component" in r.url else None)
    page.check("input[value=ik]")
    page.fill("#ik-x", "20")
    page.press("#ik-x", "Tab")
    page.fill("#ik-y", "-10")
    page.press("#ik-y", "Tab")
    page.fill("#ik-z", "440")
    page.press("#ik-z", "Enter")
    _wait_text(page, "#readout-2", r"^20\.00, -10\.00, 440\.00$")
    changed = [json.loads(p).get("changedPropIds", []) for p in posts if p]
    assert not [c for c in changed if {"ik-x.value", "ik-y.value", "ik-z.value"} & set(c)]
    page.fill("#ik-x", "15")
    page.click("#ik-go")
    _wait_text(page, "#readout-2", r"^15\.00, -10\.00, 440\.00$")


def test_layout_play_label_empty_plots_and_no_cloud_button(page):
    play = page.locator("#traj-play").bounding_box()
    thumb = page.locator("#traj-slider [role=slider]").bounding_box()
    assert play["x"] + play["width"] <= thumb["x"], (play, thumb)
    for tab, graph in (("trajectory plots", "traj-plots"), ("experiment (IMU)", "imu-plot"),
                       ("workspace", "ws-plot")):
        page.click(f"text={tab}")
        page.wait_for_selector(f"#{graph} .js-plotly-plot")
        lay = page.evaluate(f"() => {{ const l = document.querySelector('#{graph} "
                            ".js-plotly-plot')._fullLayout; return [l.xaxis.visible, "
                            "l.yaxis.visible, (l.annotations || []).map(a => a.text)]; }")
        assert lay[0] is False and lay[1] is False and lay[2] and lay[2][0], (graph, lay)
    page.hover("#view .js-plotly-plot")
    titles = [e.get_attribute("data-title") for e in page.query_selector_all(".modebar-btn")]
    assert titles and not [t for t in titles if "Share" in (t or "")], titles

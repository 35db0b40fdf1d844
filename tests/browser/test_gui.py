"""The GUI in a real browser (headless Debian chromium, Playwright): see conftest.py.

No timed assertions: every wait is for a state of the page (with a generous timeout that only
guards against a hang). Screenshots are saved to the artifacts folder.
"""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

VIEW = "document.querySelector('#view .js-plotly-plot')"
WAIT = 60_000


def _trace(page, index: int, prop: str = "x") -> list:
    return page.evaluate(f"() => Array.from({VIEW}._fullData[{index}].{prop} || [])")


def _position_mm(page) -> list[float]:
    text = page.inner_text("#readout-2")
    return [float(v) for v in text.split(",")]


def _wait_text(page, selector: str, pattern: str) -> str:
    page.wait_for_function(
        "([sel, pat]) => { const e = document.querySelector(sel);"
        " return e && new RegExp(pat).test(e.innerText); }", arg=[selector, pattern],
        timeout=WAIT)
    return page.inner_text(selector)


def _drag_slider(page, index: int, fraction: float) -> None:
    """Drag the thumb of FK slider `index` to `fraction` of the track, in small steps."""
    cid = json.dumps({"index": index, "type": "fk-slider"}, separators=(",", ":"))
    root = page.locator(f"[id='{cid}']")
    thumb = root.locator("[role=slider]")
    tb = thumb.bounding_box()
    track = root.bounding_box()
    x0, y = tb["x"] + tb["width"] / 2, tb["y"] + tb["height"] / 2
    x1 = track["x"] + fraction * track["width"]
    page.mouse.move(x0, y)
    page.mouse.down()
    for k in range(1, 9):
        page.mouse.move(x0 + (x1 - x0) * k / 8, y)
    page.mouse.up()


def test_fk_slider_moves_platform_and_keeps_the_camera(page, artifacts):
    from pcmkit.gui.figures import IDX

    assert _position_mm(page)[0] == pytest.approx(0, abs=0.01)
    # the 3D view has z pointing down (reversed axis) and says so
    assert page.evaluate(f"() => {VIEW}._fullLayout.scene.zaxis.autorange") == "reversed"
    assert "down" in page.evaluate(f"() => {VIEW}._fullLayout.scene.zaxis.title.text")
    # the user turns the camera, then moves a slider: the camera stays
    page.evaluate(f"() => Plotly.relayout({VIEW}, {{'scene.camera.eye': "
                  "{x: 0.3, y: -2.0, z: -0.5}})")
    before = _trace(page, IDX["platform"])
    _drag_slider(page, 0, 0.8)
    _wait_text(page, "#readout-1", r"^4[0-9]{2}\.\d+ mm, 300\.00 mm, 300\.00 mm")
    _wait_text(page, "#readout-0", "^converged$")
    page.wait_for_function(
        f"(b) => {VIEW}._fullData[{IDX['platform']}].x[0] !== b", arg=before[0], timeout=WAIT)
    x, _, z = _position_mm(page)
    assert x > 20 and z < 460  # guide 1 moves in: the platform goes +x and up (z down)
    eye = page.evaluate(f"() => {VIEW}._fullLayout.scene.camera.eye")
    assert eye["x"] == pytest.approx(0.3) and eye["y"] == pytest.approx(-2.0)
    # the number field follows the slider
    value = page.input_value("[id='{\"index\":0,\"type\":\"fk-value\"}']")
    assert float(value) > 400
    page.screenshot(path=str(artifacts / "fk_slider.png"))
    assert not page.errors


def test_ik_entry_moves_to_the_target_and_unreachable_keeps_state(page, artifacts):
    page.check("input[value=ik]")
    page.fill("#ik-x", "20")
    page.fill("#ik-y", "-10")
    page.fill("#ik-z", "440")
    page.press("#ik-z", "Enter")
    _wait_text(page, "#readout-2", r"^20\.00, -10\.00, 440\.00$")
    assert _trace(page, 12)[0] == pytest.approx(0.02)  # the target marker
    # the FK fields show the solved inputs
    v0 = float(page.input_value("[id='{\"index\":0,\"type\":\"fk-value\"}']"))
    assert v0 != pytest.approx(300, abs=0.5)
    inputs = page.inner_text("#readout-1")
    page.fill("#ik-z", "900")
    page.press("#ik-z", "Enter")
    msg = _wait_text(page, "#message", "unreachable|not reached")
    assert "previous pose is kept" in msg
    assert page.inner_text("#readout-1") == inputs
    assert _position_mm(page) == pytest.approx([20, -10, 440], abs=0.01)
    page.screenshot(path=str(artifacts / "ik_unreachable.png"))


def test_ellipsoids_toggle(page, artifacts):
    from pcmkit.gui.figures import IDX

    assert page.evaluate(f"() => {VIEW}._fullData[{IDX['ellipsoid_t']}].visible") is False
    page.check("#ellipsoids input[value=translational]")
    page.wait_for_function(f"() => {VIEW}._fullData[{IDX['ellipsoid_t']}].visible === true",
                           timeout=WAIT)
    _wait_text(page, "#message", "translational semi-axes")
    page.screenshot(path=str(artifacts / "ellipsoid.png"))


def test_bad_design_upload_shows_the_error(page, tmp_path):
    bad = tmp_path / "broken.toml"
    bad.write_text('name = "broken"\n[delta]\nrod_length = -1\n')
    page.set_input_files("#design-upload input[type=file]", str(bad))
    msg = _wait_text(page, "#design-msg", "design not loaded")
    assert "broken.toml" in msg
    # the page still works: the robot is still there
    _wait_text(page, "#readout-0", "^converged$")


def _path_csv(tmp_path, name="path.csv"):
    t = np.linspace(0, 1.0, 11)
    x = 0.015 * np.sin(np.pi * t)
    lines = ["t_s,x_m,y_m,z_m"] + [f"{a:.3f},{b:.5f},0,0.46" for a, b in zip(t, x,
                                                                            strict=True)]
    p = tmp_path / name
    p.write_text("\n".join(lines) + "\n")
    return p


def test_trajectory_upload_plays_and_plots(page, tmp_path, artifacts):
    page.fill("#traj-rate", "10")
    page.set_input_files("#traj-upload input[type=file]", str(_path_csv(tmp_path)))
    msg = _wait_text(page, "#traj-msg", "set-points")
    assert "11 set-points" in msg and "11 converged" in msg
    page.wait_for_function("() => { const g = document.querySelector('#traj-plots "
                           ".js-plotly-plot'); return g && g._fullData.length >= 9; }",
                           timeout=WAIT)
    page.wait_for_function(f"() => {VIEW}._fullData[11].x.length === 11", timeout=WAIT)
    page.click("#traj-play")
    _wait_text(page, "#traj-time", r"t = 1\.00 s")
    _wait_text(page, "#traj-play", "^play$")
    # the readout follows the last frame in its own callback: wait for it to land
    page.wait_for_function(
        "() => { const e = document.querySelector('#readout-2');"
        " return e && Math.abs(parseFloat(e.innerText.split(',')[0])) <= 0.05; }",
        timeout=WAIT)
    assert _position_mm(page)[0] == pytest.approx(0, abs=0.05)  # back at the end point
    shape_x = page.evaluate("() => document.querySelector('#traj-plots .js-plotly-plot')"
                            "._fullLayout.shapes[0].x0")
    assert shape_x == pytest.approx(1.0)
    page.screenshot(path=str(artifacts / "trajectory.png"), full_page=True)


def test_bad_csv_shows_an_error(page, tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("t_s,x,y_m,z_m\n0,0,0,0.46\n1,0.01,0,0.46\n")
    page.set_input_files("#traj-upload input[type=file]", str(bad))
    msg = _wait_text(page, "#traj-msg", "path not loaded")
    assert "bad.csv" in msg and "no unit" in msg
    _wait_text(page, "#readout-0", "^converged$")


def test_simulator_connect_home_run_stop(page, artifacts):
    page.fill("#traj-rate", "10")
    page.click("#traj-solve")
    _wait_text(page, "#traj-msg", "set-points")
    page.click("#drv-run")
    _wait_text(page, "#drv-status", "connect first")
    page.click("#drv-connect")
    _wait_text(page, "#drv-status", r"connected \(simulator\)")
    page.click("#drv-home")
    _wait_text(page, "#drv-status", "homed")
    page.click("#drv-run")
    _wait_text(page, "#drv-status", r"run completed")
    page.click("#drv-run")
    _wait_text(page, "#drv-status", "running")
    page.click("#drv-stop")
    status = _wait_text(page, "#drv-status", "aborted")
    assert "stop" in status.lower()
    page.screenshot(path=str(artifacts / "driver.png"))


def test_experiment_overlays_and_error_table(page, tmp_path, artifacts):
    import pcmkit
    from pcmkit.analysis import line, simulate_imu, solve_trajectory, workspace_centre
    from pcmkit.io import write_mtmanager

    robot = pcmkit.load_design("keops-delta")
    traj = solve_trajectory(robot, line(workspace_centre(robot), "x", amplitude=0.02),
                            rate=10, singularity=None)
    log = simulate_imu(traj, rate=50, offset=1.0, noise_deg=0.05, seed=1)
    path = tmp_path / "MT_test.txt"
    write_mtmanager(path, log.t + log.start_time, log.quaternion, update_rate=50)
    page.fill("#traj-rate", "10")
    page.click("#traj-solve")
    _wait_text(page, "#traj-msg", "set-points")
    page.click("text=experiment (IMU)")
    page.set_input_files("#imu-upload input[type=file]", str(path))
    msg = _wait_text(page, "#imu-msg", "samples compared|not compared")
    assert "samples compared" in msg, msg
    assert "tilt_deg" in page.inner_text("#imu-errors")
    page.screenshot(path=str(artifacts / "experiment.png"), full_page=True)
    bad = tmp_path / "bad_imu.txt"
    bad.write_text("hello\n")
    page.set_input_files("#imu-upload input[type=file]", str(bad))
    _wait_text(page, "#imu-msg", "not compared")


def test_workspace_file_renders(page, tmp_path, artifacts):
    pytest.importorskip("xarray")
    import pcmkit
    from pcmkit.analysis.workspace import workspace_map
    from pcmkit.io.results import write_netcdf

    ds = workspace_map(pcmkit.load_design("keops-delta"), z=[0.44, 0.46], step=0.02,
                       max_radius=0.04)
    path = tmp_path / "ws.nc"
    write_netcdf(ds, path)
    page.click("text=workspace")
    page.set_input_files("#ws-upload input[type=file]", str(path))
    msg = _wait_text(page, "#ws-msg", "reachable points|not shown")
    assert "reachable points" in msg, msg
    n = int(re.search(r"(\d+) reachable", msg).group(1))
    assert n > 5
    page.screenshot(path=str(artifacts / "workspace.png"), full_page=True)
    bad = tmp_path / "not_a_workspace.nc"
    bad.write_bytes(b"this is not NetCDF")
    page.set_input_files("#ws-upload input[type=file]", str(bad))
    msg = _wait_text(page, "#ws-msg", "not shown")
    assert "not_a_workspace.nc" in msg or "NetCDF" in msg or "HDF" in msg, msg
    # the cloud from the good file stays
    assert page.evaluate("() => document.querySelector('#ws-plot .js-plotly-plot')"
                         "._fullData.length") == 2


def _pick_design(page, name: str) -> None:
    page.click("#design-select")
    page.get_by_role("option", name=name, exact=True).click()


def test_switch_design_rotary_arms_and_pose_robot(page, artifacts):
    _pick_design(page, "rotational-delta")
    _wait_text(page, "#readout-1", r"^45\.00 deg, 45\.00 deg, 45\.00 deg$")
    page.wait_for_function(f"() => {VIEW}._fullLayout.title.text === 'rotational-delta'",
                           timeout=WAIT)
    assert "motor 1 (deg)" in page.inner_text("#fk-controls")
    page.screenshot(path=str(artifacts / "rotational_delta.png"))
    _pick_design(page, "stewart-gough")
    page.wait_for_function(f"() => {VIEW}._fullLayout.title.text === 'stewart-gough'",
                           timeout=WAIT)
    _wait_text(page, "#readout-0", "^converged$")
    assert page.locator("[id*='fk-slider']").count() == 6
    # z up on the Stewart-Gough design
    assert page.evaluate(f"() => {VIEW}._fullLayout.scene.zaxis.autorange") != "reversed"
    # IK of the full pose: a position and a rotation from the home orientation
    assert page.is_visible("#ik-rx")
    page.fill("#ik-rx", "3")
    page.fill("#ik-x", "10")
    page.press("#ik-x", "Enter")
    _wait_text(page, "#readout-2", r"^10\.00, ")
    _wait_text(page, "#readout-4", r"^3\.000 deg$")  # parasitic angle = the rotation given
    page.screenshot(path=str(artifacts / "stewart_gough.png"))


def test_exports_solution_json_and_setpoints_csv(page, tmp_path):
    with page.expect_download() as dl:
        page.click("#dl-solution-btn")
    path = tmp_path / "solution.json"
    dl.value.save_as(path)
    data = json.loads(path.read_text())
    assert data["converged"] is True
    page.fill("#traj-rate", "10")
    page.click("#traj-solve")
    _wait_text(page, "#traj-msg", "set-points")
    with page.expect_download() as dl:
        page.click("#dl-traj-btn")
    path = tmp_path / "setpoints.csv"
    dl.value.save_as(path)
    assert path.read_text().startswith("t_s,rho_1_m,rho_2_m,rho_3_m,")


def test_workspace_computed_in_the_background(page, artifacts):
    pytest.importorskip("xarray")
    page.click("text=workspace")
    assert page.input_value("#ws-z") == "440, 460, 480"  # home z of keops-delta +- 20 mm
    page.fill("#ws-z", "440, 460")
    page.fill("#ws-radius", "40")
    page.click("#ws-compute")
    msg = _wait_text(page, "#ws-msg", "reachable points|not computed")
    assert "computed keops-delta" in msg, msg
    page.wait_for_function("() => document.querySelector('#ws-plot .js-plotly-plot')"
                           "._fullData.length === 2", timeout=WAIT)
    page.screenshot(path=str(artifacts / "workspace_computed.png"), full_page=True)

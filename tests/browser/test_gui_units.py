"""GUI parts that need no browser: limit flags, the driver registry, home inputs of the
drivers, the approach of a run, field conversions and upload messages."""

from __future__ import annotations

import base64
import importlib.resources
import math

import numpy as np
import pytest

import pcmkit

pytest.importorskip("dash")


# --------------------------------------------------------------------------- limit flags
def _keops_text() -> str:
    return (importlib.resources.files("pcmkit.design") / "builtin" / "keops-delta.toml"
            ).read_text()


def test_strain_over_the_materials_limit_is_flagged():
    from pcmkit.design import loads_design
    from pcmkit.gui.limits import solution_flags

    text = _keops_text()
    assert "strain_limit = 0.04" in text
    robot = pcmkit.load_design("keops-delta")
    sol = robot.forward(robot.home_inputs, force=[0, 0, 50])
    assert not [f for f in solution_flags(robot, sol) if f.check == "strain"]
    limit = float(np.max(sol.max_strain)) / 2  # below this pose's strain
    strict = pcmkit.Robot(loads_design(text.replace("strain_limit = 0.04",
                                                    f"strain_limit = {limit!r}"),
                                       source="strict.toml"))
    sol = strict.forward(strict.home_inputs, force=[0, 0, 50])
    flags = [f for f in solution_flags(strict, sol) if f.check == "strain"]
    over = [r for r in range(strict.n_rods) if sol.max_strain[r] > limit]
    assert sorted(f.rod for f in flags) == over and over
    assert all("over its limit" in f.text for f in flags)


def test_stability_is_flagged_from_the_solutions_stability_check():
    from pcmkit.gui.limits import solution_flags

    robot = pcmkit.load_design("keops-delta")
    sol = robot.forward(robot.home_inputs)
    assert sol.stable  # a stable home: no flag
    assert [f.check for f in solution_flags(robot, sol)] == []
    # Fy = 2 N reached through Fz = 50 N: converged, but not a minimum of the energy
    prev = robot.forward(robot.home_inputs, force=[0, 2, 50])
    for fz in np.linspace(50, 0, 26)[1:]:
        prev = robot.forward(robot.home_inputs, force=[0, 2, fz], guess=prev)
    assert prev.converged and not prev.stable
    flags = [f for f in solution_flags(robot, prev) if f.check == "stability"]
    assert len(flags) == 1
    assert flags[0].text.startswith("not a stable equilibrium (unstable: 1 unstable direction")


def test_parasitic_angle_is_flagged_on_position_designs_only():
    from pcmkit.gui.limits import PARASITIC_LIMIT_DEG, solution_flags
    from pcmkit.rotations import matrix_from_rotation_vector, quaternion_from_matrix

    sg = pcmkit.load_design("stewart-gough")
    home = sg.forward(sg.home_inputs)
    q = quaternion_from_matrix(matrix_from_rotation_vector(
        np.radians([2 * PARASITIC_LIMIT_DEG, 0, 0])))
    sol = sg.inverse(home.position, orientation=q, guess=home)
    assert sol.converged and math.degrees(sol.parasitic_angle) > PARASITIC_LIMIT_DEG
    assert "parasitic" not in [f.check for f in solution_flags(sg, sol)]


# ------------------------------------------------------------------------ driver registry
def test_drivers_outlive_their_sessions_and_stop_all_reaches_them():
    from pcmkit.gui import state
    from pcmkit.gui.panels.driver import _driver_action

    key = "vertical-delta"
    first = state.session("owner-page")
    slot = state.driver_slot(key, "sim")
    _driver_action(slot, first, key, "drv-connect")
    try:
        assert slot.driver is not None
        for i in range(state.MAX_SESSIONS + 3):  # the owner's session is forgotten
            state.session(f"other-page-{i}")
        back = state.session("owner-page")
        assert back is not first and back.restored
        assert state.driver_slot(key, "sim") is slot and slot.driver is not None
        _driver_action(slot, back, key, "drv-home")  # not "connect first"
        slot.thread.join(30)
        assert slot.status["state"] == "homed"
        assert f"{key} (simulator): stop sent" in state.stop_all()
    finally:
        slot.driver.disconnect()
        slot.driver, slot.status = None, {"state": "disconnected"}


# ----------------------------------------------------------------- home inputs and approach
@pytest.mark.parametrize("name", ["stewart-gough", "keops-delta"])
def test_drivers_home_where_the_solver_puts_the_robot(name):
    from pcmkit.drivers import SimDriver, axis_limits

    robot = pcmkit.load_design(name)
    home = robot.home_inputs
    for target in (robot, robot.design):  # a Robot or a bare Design
        assert [a.home for a in axis_limits(target)] == pytest.approx(home, abs=1e-12)
        drv = SimDriver(target)
        with drv:
            assert drv.positions() == pytest.approx(home, abs=1e-12)
            drv.enable()
            drv.home()
            assert drv.positions() == pytest.approx(home, abs=1e-9)


def test_a_run_approaches_its_first_setpoint_at_a_bounded_speed():
    from pcmkit.analysis import line, solve_trajectory, workspace_centre
    from pcmkit.drivers import SimDriver, setpoints_from_arrays
    from pcmkit.drivers.base import APPROACH_FRACTION

    robot = pcmkit.load_design("stewart-gough")
    traj = solve_trajectory(robot, line(workspace_centre(robot), "x", amplitude=0.01),
                            rate=20, singularity=None)
    sp = setpoints_from_arrays(traj.t, traj.inputs, robot)
    lo, hi = robot.input_limits.T
    far = lo + 0.3 * (hi - lo)  # nowhere near the first set-point
    drv = SimDriver(robot, initial=far)
    with drv:
        drv.enable()
        drv.home(move_to_home=False)
        res = drv.run(sp)
    assert res.completed
    rows = [r for r in res.log.rows if r[4] == "approach"]
    n = robot.n_inputs
    t = np.array([r[0] for r in rows])
    pos = np.array([r[5 + n:5 + 2 * n] for r in rows], float)
    assert pos[0] == pytest.approx(far) and len(rows) > 10
    dt = np.diff(t)
    step = dt > 0  # the move's own row and its first poll share a time stamp
    speed = np.abs(np.diff(pos, axis=0))[step] / dt[step][:, None]
    vmax = np.array([a.max_speed for a in drv.axes])
    assert np.all(speed <= APPROACH_FRACTION * vmax * (1 + 1e-6))
    assert pos[-1] == pytest.approx(sp.rho[0], abs=1e-5)


# ---------------------------------------------------------------------- fields and uploads
def test_a_value_at_a_displayed_stroke_end_is_the_stroke_end():
    from pcmkit.gui.panels.move import _display_limits, _limit_problem, _model_inputs

    robot = pcmkit.load_design("rotational-delta")
    lo, hi = _display_limits(robot, 0)
    assert lo == round(math.degrees(robot.design.actuators[0].limits[0]), 6)
    x = _model_inputs(robot, [lo, hi, 45.0])
    assert x[0] == robot.design.actuators[0].limits[0]
    assert x[1] == robot.design.actuators[1].limits[1]
    assert _limit_problem(robot, x) is None
    assert _limit_problem(robot, _model_inputs(robot, [lo - 0.01, 45, 45])) is not None


def test_upload_errors_name_the_file():
    from pcmkit.gui.app import UploadError
    from pcmkit.gui.panels.common import decode_upload, with_temp_file
    from pcmkit.io import read_path_csv

    binary = "data:application/octet-stream;base64," + base64.b64encode(
        b"\x89PNG\r\n\x1a\n").decode()
    with pytest.raises(ValueError, match=r"^logo\.toml: not a text file"):
        decode_upload(binary, "logo.toml")

    with pytest.raises(UploadError) as err:
        with_temp_file("bad.csv", b"t_s,x,y_m,z_m\n0,0,0,0.46\n", read_path_csv)
    assert "bad.csv" in str(err.value) and "pcmkit-gui-" not in str(err.value)

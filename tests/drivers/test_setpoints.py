"""Reading and checking set-point CSVs: one-line errors naming the line and column."""

from __future__ import annotations

import numpy as np
import pytest

from pcmkit.drivers import (
    AxisLimits,
    SafetyError,
    SetPointError,
    SetPoints,
    axis_limits,
    check_setpoints,
    parse_setpoints,
    read_setpoints,
)

FULL_HEADER = ("t_s,rho_1_m,rho_2_m,rho_3_m,rhodot_1_m_s,rhodot_2_m_s,rhodot_3_m_s,x_m,y_m,z_m,"
               "q0,q1,q2,q3,parasitic_angle_deg,tilt_deg")


def _csv(header, *rows):
    return "\n".join([header, *rows]) + "\n"


def test_reads_the_trajectory_format(robot, tmp_path):
    rows = [f"{t},{0.3 + t / 100},0.3,0.3,0.01,0,0,0,0,0.46,1,0,0,0,0.1,2.0" for t in range(4)]
    path = tmp_path / "traj.csv"
    path.write_text("\ufeff" + _csv(FULL_HEADER, *rows))  # a BOM is fine
    sp = read_setpoints(path, robot)
    assert sp.n_setpoints == 4 and sp.n_axes == 3
    assert sp.t.tolist() == [0, 1, 2, 3]
    assert np.allclose(sp.rho[:, 0], [0.3, 0.31, 0.32, 0.33])
    assert sp.lines == (2, 3, 4, 5)
    assert sp.where(2) == "line 4"


def test_optional_columns_are_ignored_even_when_odd(robot):
    text = _csv("# made by hand", "rho_3_m,t_s,note,rho_1_m,rho_2_m,x_m", "",
                "0.3,0,hello,0.3,0.3,nan", "# a comment", "0.31,1,,0.3,0.3,")
    sp = parse_setpoints(text, robot, source="x.csv")
    assert sp.rho.tolist() == [[0.3, 0.3, 0.3], [0.3, 0.3, 0.31]]
    assert sp.lines == (4, 6)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", "x.csv: empty file"),
        (_csv("t_s,rho_1_m,rho_2_m,rho_3_m"), "x.csv: no set-points after the header"),
        (_csv("rho_1_m,rho_2_m,rho_3_m", "0.3,0.3,0.3"), "x.csv: line 1: missing column t_s"),
        (_csv("t_s,rho_1_m,rho_3_m", "0,0.3,0.3"),
         "x.csv: line 1: missing column rho_2_m (input 2, guide 2, in m)"),
        (_csv("t_s,rho_1_m,rho_2_m,rho_3_m,rho_4_m", "0,0.3,0.3,0.3,0.3"),
         "x.csv: line 1, column rho_4_m: keops-delta has 3 inputs (rho_1 ... rho_3)"),
        (_csv("t_s,rho_1_m,rho_2_rad,rho_3_m", "0,0.3,0.3,0.3"),
         "x.csv: line 1, column rho_2_rad: input 2 (guide 2) of keops-delta is in m: expected "
         "rho_2_m"),
        (_csv("t_s,rho_1_m,rho_2_m,rho_3_m,t_s", "0,0.3,0.3,0.3,0"),
         "x.csv: line 1, column t_s: duplicate column"),
        (_csv("t_s,rho_1_m,rho_2_m,rho_3_m", "0,0.3,0.3,0.3", "1,0.3,abc,0.3"),
         "x.csv: line 3, column rho_2_m: not a number: 'abc'"),
        (_csv("t_s,rho_1_m,rho_2_m,rho_3_m", "0,0.3,0.3,0.3", "1,0.3,nan,0.3"),
         "x.csv: line 3, column rho_2_m: must be a finite number, got 'nan'"),
        (_csv("t_s,rho_1_m,rho_2_m,rho_3_m", "0,0.3,0.3,0.3", "1,0.3,,0.3"),
         "x.csv: line 3, column rho_2_m: missing value"),
        (_csv("t_s,rho_1_m,rho_2_m,rho_3_m", "0,0.3,0.3,0.3", "1,0.3,0.3"),
         "x.csv: line 3: expected 4 fields (as in the header), got 3"),
        (_csv("t_s,rho_1_m,rho_2_m,rho_3_m", "0,0.3,0.3,0.3", "1,0.3,0.3,0.3",
              "1,0.3,0.3,0.3"),
         "x.csv: line 4, column t_s: time must increase strictly: 1 s after 1 s on line 3"),
        (_csv("t_s,rho_1_m,rho_2_m,rho_3_m", "0,0.3,0.3,0.3", "inf,0.3,0.3,0.3"),
         "x.csv: line 3, column t_s: must be a finite number, got 'inf'"),
    ],
    ids=["empty", "header-only", "no-time", "missing-rho", "too-many", "wrong-unit",
         "duplicate", "not-a-number", "nan", "missing-value", "short-row", "time-order", "inf"],
)
def test_malformed_files_name_line_and_column(robot, text, message):
    with pytest.raises(SetPointError) as info:
        parse_setpoints(text, robot, source="x.csv")
    assert str(info.value).startswith(message)
    assert "\n" not in str(info.value)


def test_missing_file(robot, tmp_path):
    with pytest.raises(SetPointError, match="nope.csv: cannot read the file"):
        read_setpoints(tmp_path / "nope.csv", robot)


def test_rotary_designs_use_rad():
    import pcmkit

    rot = pcmkit.load_design("rotational-delta")
    sp = parse_setpoints(_csv("t_s,rho_1_rad,rho_2_rad,rho_3_rad", "0,0,0,0"), rot)
    assert sp.units == ("rad", "rad", "rad")
    with pytest.raises(SetPointError, match="is in rad: expected rho_1_rad"):
        parse_setpoints(_csv("t_s,rho_1_m,rho_2_rad,rho_3_rad", "0,0,0,0"), rot)


AX = [AxisLimits("guide 1", "linear_guide", "m", 0.0, 0.6, 0.1, 1.0, 0.3)]


def _sp(t, x):
    return SetPoints(np.asarray(t, float), np.asarray(x, float).reshape(-1, 1), ("m",))


def test_check_stroke_speed_and_acceleration():
    t = np.linspace(0, 2, 41)
    s = 0.5 - 0.5 * np.cos(np.pi * t / 2)
    check_setpoints(_sp(t, 0.3 + 0.1 * s), AX)  # peak 0.079 m/s, 0.25 m/s^2: fine
    with pytest.raises(SafetyError, match=r"set-point 1, column rho_1_m \(guide 1\): 0.61 m is "
                       r"outside the allowed range \[0, 0.6\] m"):
        check_setpoints(_sp([0, 1], [0.3, 0.61]), AX)
    with pytest.raises(SafetyError, match=r"set-point 2, .*speed \|drho\|/dt = 0.2 m/s exceeds "
                       "max_speed 0.1 m/s"):
        check_setpoints(_sp([0, 1, 1.1], [0.3, 0.3, 0.32]), AX)
    # a jump in speed between segments: ramp up at 0.5 m/s^2, jump by 0.02 m/s in 0.01 s
    v = np.r_[np.arange(1, 11) * 0.005, 0.07, np.arange(13, 0, -1) * 0.005]
    x = 0.3 + np.r_[0.0, np.cumsum(v * 0.01)]
    t = np.arange(x.size) * 0.01
    with pytest.raises(SafetyError, match="set-point 10, .*acceleration 2 m/s.2 exceeds "
                       "max_acceleration 1 m/s"):
        check_setpoints(_sp(t, x), AX)
    # starting at speed from rest, or stopping dead at the end, is an acceleration too
    with pytest.raises(SafetyError, match="from rest at the first set-point"):
        check_setpoints(_sp([0, 0.01, 2], [0.3, 0.3009, 0.3009]), AX)
    with pytest.raises(SafetyError, match="to rest at the last set-point"):
        check_setpoints(_sp([0, 2, 2.01], [0.3, 0.3, 0.3009]), AX)


def test_check_names_the_file_line(robot):
    text = _csv("t_s,rho_1_m,rho_2_m,rho_3_m", "0,0.3,0.3,0.3", "10,0.3,0.3,0.3",
                "20,0.3,0.65,0.3")
    sp = parse_setpoints(text, robot, source="traj.csv")
    with pytest.raises(SafetyError) as info:
        check_setpoints(sp, axis_limits(robot))
    assert str(info.value) == ("traj.csv: line 4, column rho_2_m (guide 2): 0.65 m is outside "
                               "the allowed range [0, 0.6] m")
    assert info.value.axis == 1


def test_setpoints_validate_arrays():
    with pytest.raises(SetPointError, match="must be a finite number"):
        _sp([0, 1], [0.3, np.nan])
    with pytest.raises(SetPointError, match="units"):
        SetPoints([0.0], [[0.3, 0.3]], ("m",))
    sp = _sp([0, 1], [0.3, 0.31])
    with pytest.raises(ValueError):
        sp.rho[0, 0] = 1.0  # read-only


def test_the_setpoint_module_imports_no_other_driver_module():
    """base.py uses setpoints.py, never the other way round (no import cycle)."""
    import ast
    import pathlib

    import pcmkit.drivers.setpoints as module

    tree = ast.parse(pathlib.Path(module.__file__).read_text())
    siblings = [node.module for node in ast.walk(tree)
                if isinstance(node, ast.ImportFrom) and node.level == 1]
    assert siblings == []


def test_setpoint_errors_are_file_format_errors(robot):
    from pcmkit.io import FileFormatError

    with pytest.raises(FileFormatError) as info:
        parse_setpoints("t_s,rho_1_m\n", robot, source="x.csv")
    assert isinstance(info.value, SetPointError)
    assert (info.value.path, info.value.line, info.value.column) == ("x.csv", 1, None)

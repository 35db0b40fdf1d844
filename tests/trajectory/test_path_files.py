"""Path and set-point CSV files: units, row/column errors, atomic writes."""

from __future__ import annotations

import math
import os

import numpy as np
import pytest

from pcmkit.io import (
    FileFormatError,
    TimedPath,
    atomic_write,
    read_path_csv,
    read_setpoints_csv,
    setpoint_header,
    write_path_csv,
    write_setpoints_csv,
)


def _write(tmp_path, text, name="path.csv"):
    f = tmp_path / name
    f.write_text(text)
    return f


def test_ik_path_with_units_and_comments(tmp_path):
    f = _write(tmp_path, "# a comment\nt_ms,x_mm,y_m,z_m\n0,0,0,0.46\n\n500,10,0.001,0.47\n")
    p = read_path_csv(f)
    assert p.kind == "position" and p.orientation is None
    np.testing.assert_allclose(p.t, [0.0, 0.5])
    np.testing.assert_allclose(p.values, [[0, 0, 0.46], [0.01, 0.001, 0.47]])


def test_fk_path_units_follow_the_design(tmp_path, rotational, keops):
    f = _write(tmp_path, "t_s,rho_1_deg,rho_2_rad,rho_3_deg\n0,45,0.785398,45\n1,50,0.8,45\n")
    p = read_path_csv(f, rotational.input_units)
    assert p.kind == "inputs"
    np.testing.assert_allclose(p.values[1], [math.radians(50), 0.8, math.radians(45)])
    with pytest.raises(FileFormatError, match=r"line 1, column 'rho_1_deg': input 1 of the "
                       r"design is a length"):
        read_path_csv(f, keops.input_units)
    g = _write(tmp_path, "t_s,rho_1_mm,rho_2_m,rho_3_m\n0,300,0.3,0.3\n1,310,0.3,0.3\n", "g.csv")
    np.testing.assert_allclose(read_path_csv(g, keops.input_units).values[1], [0.31, 0.3, 0.3])


def test_pose_path_orientation(tmp_path):
    f = _write(tmp_path, "t_s,x_m,y_m,z_m,q0,q1,q2,q3\n0,0,0,0.48,1,0,0,0\n"
                         "1,0,0.01,0.48,0.9999,0.0141,0,0\n")
    p = read_path_csv(f, principal="pose")
    assert p.orientation is not None
    np.testing.assert_allclose(np.linalg.norm(p.orientation, axis=1), 1.0)


BAD_PATHS = [
    # (content, expected fragment of the one-line message)
    ("t_s,x_m,z_m\n0,0,0.46\n1,0,0.46\n", "line 1: missing column(s) y_m"),
    ("t_s,x,y_m,z_m\n0,0,0,0.46\n1,0,0,0.46\n", "line 1, column 'x': no unit; name it 'x_m'"),
    ("t_s,x_in,y_m,z_m\n0,0,0,0.46\n1,0,0,0.46\n",
     "line 1, column 'x_in': unit 'in' is not a length unit"),
    ("t,x_m,y_m,z_m\n0,0,0,0.46\n1,0,0,0.46\n", "line 1, column 't': no unit; name it 't_s'"),
    ("t_s,x_m,y_m,z_m,speed_m\n0,0,0,0.46,1\n1,0,0,0.46,1\n",
     "line 1, column 'speed_m': unknown column; expected t_s, x_m, y_m, z_m"),
    ("x_m,y_m,z_m\n0,0,0.46\n1,0,0.46\n", "missing the time column 't_s'"),
    ("t_s,x_m,y_m,z_m\n0,0,0,0.46\n0,0.01,0,0.46\n",
     "line 3, column 't_s': time 0 is not after the previous row's 0"),
    ("t_s,x_m,y_m,z_m\n0,0,0,0.46\n1,0.01,0,0.46\n0.5,0.02,0,0.46\n",
     "line 4, column 't_s': time 0.5 is not after"),
    ("t_s,x_m,y_m,z_m\n0,0,0,0.46\n1,nan,0,0.46\n", "line 3, column 'x_m': not a finite number"),
    ("t_s,x_m,y_m,z_m\n0,0,0,0.46\n1,0.01,,0.46\n", "line 3, column 'y_m': empty value"),
    ("t_s,x_m,y_m,z_m\n0,0,0,0.46\n1,0.01,abc,0.46\n",
     "line 3, column 'y_m': 'abc' is not a number"),
    ("t_s,x_m,y_m,z_m\n0,0,0,0.46\n1,0.01,0\n", "line 3: 3 fields, the header has 4 columns"),
    ("t_s,x_m,y_m,z_m\n0,0,0,0.46\n", "1 data row(s): a path needs at least 2"),
    ("", "empty file"),
    ("t_s,x_m,x_m,z_m\n0,0,0,0.46\n1,0,0,0.46\n", "line 1, column 'x_m': column appears twice"),
    ("t_s,x_m,y_m,z_m,q0,q1,q2,q3\n0,0,0,0.46,1,0,0,0\n1,0,0,0.46,1,0,0,0\n",
     "column 'q0': the design controls the position only"),
    ("t_s,x_m,y_m,z_m,rho_1_m\n0,0,0,0.46,0.3\n1,0,0,0.46,0.3\n", "not both"),
    ("t_s,rho_1_m,rho_2_m\n0,0.3,0.3\n1,0.3,0.3\n", "missing column(s) rho_3_m"),
    ("t_s,rho_1_m,rho_2_m,rho_3_m,rho_4_m\n0,0.3,0.3,0.3,0.3\n1,0.3,0.3,0.3,0.3\n",
     "column 'rho_4_m': the design has 3 inputs, no input 4"),
]


@pytest.mark.parametrize(("content", "fragment"), BAD_PATHS)
def test_bad_path_files_name_line_and_column(tmp_path, keops, content, fragment):
    f = _write(tmp_path, content)
    with pytest.raises(FileFormatError) as info:
        read_path_csv(f, keops.input_units, keops.design.principal)
    msg = str(info.value)
    assert "\n" not in msg
    assert msg.startswith(str(f)), msg
    assert fragment in msg, msg


def test_non_unit_quaternion_in_a_pose_path(tmp_path):
    f = _write(tmp_path, "t_s,x_m,y_m,z_m,q0,q1,q2,q3\n0,0,0,0.48,1,0,0,0\n1,0,0,0.48,2,0,0,0\n")
    with pytest.raises(FileFormatError, match=r"line 3, column 'q0': quaternion norm 2"):
        read_path_csv(f, principal="pose")


def test_missing_file_is_a_format_error(tmp_path):
    with pytest.raises(FileFormatError, match="no such file"):
        read_path_csv(tmp_path / "nope.csv")


def test_path_roundtrip(tmp_path, listing):
    t = np.linspace(0, 1, 11)
    p = TimedPath(t, "position", np.column_stack([0.01 * t, 0 * t, 0.46 + 0 * t]))
    write_path_csv(tmp_path / "p.csv", p)
    q = read_path_csv(tmp_path / "p.csv")
    np.testing.assert_allclose(q.values, p.values, atol=1e-12)
    np.testing.assert_allclose(q.t, p.t)
    assert listing(tmp_path) == ["p.csv"]


def test_setpoint_header_is_exactly_the_documented_one():
    assert ",".join(setpoint_header(["m", "m", "m"])) == (
        "t_s,rho_1_m,rho_2_m,rho_3_m,rhodot_1_m_s,rhodot_2_m_s,rhodot_3_m_s,"
        "x_m,y_m,z_m,q0,q1,q2,q3,parasitic_angle_deg,tilt_deg")
    assert setpoint_header(["rad"])[1:3] == ["rho_1_rad", "rhodot_1_rad_s"]


def test_setpoints_written_by_a_trajectory_read_back(tmp_path, keops_x):
    f = tmp_path / "sp.csv"
    keops_x.write_csv(f)
    text = f.read_text().splitlines()
    assert text[0] == ",".join(setpoint_header(["m", "m", "m"]))
    assert len(text) == keops_x.n_points + 1
    table = read_setpoints_csv(f, ["m", "m", "m"])
    np.testing.assert_allclose(table.inputs, keops_x.inputs, atol=1e-11)
    np.testing.assert_allclose(table.input_rates, keops_x.input_rates, atol=1e-10)
    np.testing.assert_allclose(table.quaternion, keops_x.quaternion, atol=1e-11)
    np.testing.assert_allclose(table.tilt, keops_x.tilt, atol=1e-11)
    assert table.rate == pytest.approx(50.0)
    with pytest.raises(FileFormatError,
                       match="column rho_1_m: input 1 is in rad: expected rho_1_rad"):
        read_setpoints_csv(f, ["rad", "rad", "rad"])


def test_setpoint_units_from_the_header_are_checked(tmp_path):
    """Without the design's units the header gives them; a unit that is neither m nor rad,
    or no input column at all, is named (not read as a file without inputs)."""
    from pcmkit.io import SetPointError

    f = tmp_path / "sp.csv"
    for header, message in [("t_s,rho_1_deg", "line 2, column rho_1_deg: input 1: the unit "
                             "must be m or rad"),
                            ("t_s,x_m", "line 2: missing column rho_1_m or rho_1_rad")]:
        f.write_text(f"# made by hand\n{header}\n0,1\n1,2\n")
        with pytest.raises(SetPointError, match=message):
            read_setpoints_csv(f)


def test_setpoint_columns_are_read_by_name_by_one_reader(tmp_path, keops_x, keops):
    """Columns in another order plus one of the user's: the same table; and a broken file
    gets the same message from ``pcmkit run``'s reader and ``pcmkit compare``'s."""
    from pcmkit.drivers import read_setpoints
    from pcmkit.io import SetPointError

    f = tmp_path / "sp.csv"
    keops_x.write_csv(f)
    lines = [ln.split(",") for ln in f.read_text().splitlines()]
    order = list(reversed(range(len(lines[0]))))
    g = tmp_path / "shuffled.csv"
    g.write_text("\n".join(",".join([row[j] for j in order] + [extra]) for row, extra
                           in zip(lines, ["note"] + ["ok"] * (len(lines) - 1), strict=True)))
    a, b = read_setpoints_csv(f), read_setpoints_csv(g)
    for name in ("t", "inputs", "input_rates", "position", "quaternion", "tilt"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert read_setpoints(g, keops).rho.tolist() == a.inputs.tolist()

    lines[3][2] = "abc"
    h = tmp_path / "broken.csv"
    h.write_text("\n".join(",".join(row) for row in lines))
    messages = []
    for read in (lambda: read_setpoints_csv(h, ["m", "m", "m"]),
                 lambda: read_setpoints(h, keops)):
        with pytest.raises(SetPointError) as info:
            read()
        messages.append(str(info.value))
    assert messages[0] == messages[1] == f"{h}: line 4, column rho_2_m: not a number: 'abc'"


def test_setpoint_writer_refuses_nan_and_leaves_nothing(tmp_path, listing):
    K = 3
    with pytest.raises(ValueError, match="non-finite"):
        write_setpoints_csv(tmp_path / "sp.csv", np.arange(K) * 0.1, np.full((K, 1), np.nan),
                            np.zeros((K, 1)), np.zeros((K, 3)), np.tile([1.0, 0, 0, 0], (K, 1)),
                            np.zeros(K), np.zeros(K), ["m"])
    assert listing(tmp_path) == []


def test_atomic_write_keeps_the_old_file_when_writing_fails(tmp_path, listing):
    target = tmp_path / "keep.csv"
    target.write_text("old")

    def broken(tmp):
        with open(tmp, "w") as fh:
            fh.write("partial")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError):
        atomic_write(target, broken)
    assert target.read_text() == "old"
    assert listing(tmp_path) == ["keep.csv"]
    assert not any(name.startswith(".keep") for name in os.listdir(tmp_path))

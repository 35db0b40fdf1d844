"""Bad files and arguments: exit 2 with one line naming the option, file, line (issue 19, 7-10).

Every case runs ``pcmkit.cli.main`` in-process and checks: exit status 2, exactly one line on
stderr starting ``pcmkit: error:`` and naming what is wrong, no traceback, and (where work
would follow) that the work was not started.
"""

from __future__ import annotations

import pathlib

import numpy as np
import pytest

from pcmkit.cli import main

SP_HEADER = "t_s,rho_1_m,rho_2_m,rho_3_m"
PATH_TEXT = "t_s,x_m,y_m,z_m\n0,0,0,0.46\n0.5,0.002,0,0.46\n1,0.004,0,0.46\n"


def _one_line(capsys, code):
    captured = capsys.readouterr()
    assert code == 2, captured
    assert "Traceback" not in captured.err
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, lines
    assert lines[0].startswith("pcmkit: error: ")
    return lines[0]


@pytest.fixture
def files(tmp_path):
    """A path CSV, a set-point CSV (with the pose columns) and an IMU log."""
    import pcmkit
    from pcmkit.analysis import line, solve_trajectory

    robot = pcmkit.load_design("keops-delta")
    path = tmp_path / "path.csv"
    path.write_text(PATH_TEXT)
    traj = solve_trajectory(robot, line(robot.home_solution().position, "x", 0.005,
                                        dwell=0.2), rate=50.0)
    sp = tmp_path / "sp.csv"
    traj.write_csv(sp)
    imu = tmp_path / "imu.csv"
    imu.write_text("t_s,q0,q1,q2,q3\n" + "".join(f"{0.01 * k:.2f},1,0,0,0\n"
                                                 for k in range(300)))
    return {"path": path, "sp": sp, "imu": imu, "tmp": tmp_path}


@pytest.fixture
def no_solve(monkeypatch):
    """Fail if a trajectory or workspace computation starts (the check must come first)."""
    import pcmkit.analysis.trajectory as tr
    import pcmkit.analysis.workspace as ws

    def refuse(*args, **kwargs):
        raise AssertionError("the computation started")

    monkeypatch.setattr(tr, "solve_trajectory", refuse)
    monkeypatch.setattr(ws, "workspace_map", refuse)
    monkeypatch.setattr(ws, "axis_range", refuse)
    monkeypatch.setattr(ws, "plane_heights", refuse)


def _unwritable(folder: str) -> str:
    if not pathlib.Path(folder).is_dir():
        pytest.skip(f"no {folder} here")
    return folder


# ----- 7. outputs under /proc and /sys, checked before the work -----


@pytest.mark.parametrize("folder", ["/proc", "/sys"])
@pytest.mark.parametrize(
    ("argv", "option"),
    [
        (["trajectory", "keops-delta", "{path}", "--out", "{bad}/o.csv"], "--out"),
        (["trajectory", "keops-delta", "{path}", "--out", "{tmp}/o.csv", "--plot",
          "{bad}/f.png"], "--plot"),
        (["path", "keops-delta", "line-x", "--out", "{bad}/p.csv"], "--out"),
        (["compare", "keops-delta", "{sp}", "{imu}", "--plot", "{bad}/f.png"], "--plot"),
        (["ellipsoids", "keops-delta", "--position", "0,0,0.46", "--plot", "{bad}/f.png"],
         "--plot"),
        (["workspace", "--z", "0.46", "--step", "0.04", "--out", "{bad}/ws.nc"], "--out"),
        (["workspace", "--z", "0.46", "--step", "0.04", "--out", "{tmp}/ws.nc", "--points",
          "{bad}/p.csv"], "--points"),
    ],
)
def test_unwritable_output_is_refused_before_the_work(argv, option, folder, files, capsys,
                                                      no_solve):
    bad = _unwritable(folder)
    line = _one_line(capsys, main([a.format(bad=bad, **files) for a in argv]))
    assert line.startswith(f"pcmkit: error: {option}: ")
    assert not (files["tmp"] / "o.csv").exists()


# ----- 7. CSV lines over the csv module's field limit, CR-only line endings -----


def _huge_field(path: pathlib.Path, header: str, first: str) -> pathlib.Path:
    path.write_text(f"{header}\n{first}\n1,{'1' * 5_000_000},0,0.46\n")
    return path


@pytest.mark.parametrize("command", ["trajectory", "run", "compare-trajectory", "compare-imu"])
def test_a_5_mb_field_is_a_one_line_error_naming_file_and_line(command, files, capsys,
                                                               no_solve):
    tmp = files["tmp"]
    if command == "trajectory":
        bad = _huge_field(tmp / "big.csv", "t_s,x_m,y_m,z_m", "0,0,0,0.46")
        argv = ["trajectory", "keops-delta", str(bad), "--out", str(tmp / "o.csv")]
    elif command == "run":
        bad = _huge_field(tmp / "big.csv", SP_HEADER, "0,0.3,0.3,0.3")
        argv = ["run", "keops-delta", str(bad)]
    elif command == "compare-trajectory":
        header = files["sp"].read_text().splitlines()[0]
        bad = tmp / "big.csv"
        bad.write_text(files["sp"].read_text() + "1," + "1" * 5_000_000 + "\n")
        argv = ["compare", "keops-delta", str(bad), str(files["imu"])]
        assert header.startswith("t_s")
    else:
        bad = _huge_field(tmp / "big.csv", "t_s,q0,q1,q2", "0,1,0,0")
        argv = ["compare", "keops-delta", str(files["sp"]), str(bad)]
    before = bad.read_bytes()
    line = _one_line(capsys, main(argv))
    assert str(bad) in line and "line " in line
    assert bad.read_bytes() == before


def test_cr_only_setpoint_file_runs_like_its_lf_twin(tmp_path, capsys):
    t = np.linspace(0.0, 1.0, 21)
    rows = [SP_HEADER] + [f"{float(ti)!r},{0.3 + 0.01 * np.sin(np.pi * ti) ** 2:.12g},0.3,0.3"
                          for ti in t]
    lf, cr = tmp_path / "lf.csv", tmp_path / "cr.csv"
    lf.write_text("\n".join(rows) + "\n")
    cr.write_bytes(("\r".join(rows) + "\r").encode())
    assert main(["run", "keops-delta", str(lf)]) == 0
    out_lf = capsys.readouterr().out
    assert main(["run", "keops-delta", str(cr)]) == 0
    out_cr = capsys.readouterr().out
    assert out_lf.split(";")[0] == out_cr.split(";")[0]  # the same number of set-points


def test_cr_only_setpoint_file_errors_name_the_editors_line(tmp_path, capsys):
    cr = tmp_path / "cr.csv"
    cr.write_bytes(f"{SP_HEADER}\r0,0.3,0.3,0.3\r0.5,0.3,x,0.3\r".encode())
    line = _one_line(capsys, main(["run", "keops-delta", str(cr)]))
    assert "line 3, column rho_2_m" in line


# ----- 7 and 9. the workspace store: damaged plane files and manifest -----


def _store_with_planes(tmp_path):
    import pcmkit
    from pcmkit.analysis import workspace as ws

    robot = pcmkit.load_design("keops-delta")
    out = tmp_path / "ws.nc"
    store = out.with_name(out.name + ".parts")
    argv = ["workspace", "--z", "0.44:0.46:2", "--step", "0.04", "--max-radius", "0.05",
            "--limits", "actuator_range", "--jobs", "1", "--no-progress", "--out", str(out)]
    ws.workspace_map(robot, [0.44, 0.46], 0.04, limits=("actuator_range",), max_radius=0.05,
                     jobs=1, store=store)
    return out, store, argv


def test_truncated_plane_file_is_solved_again(tmp_path, capsys):
    pytest.importorskip("xarray")
    out, store, argv = _store_with_planes(tmp_path)
    first = sorted(p for p in store.glob("*.npz") if not p.name.startswith("."))[0]
    first.write_bytes(first.read_bytes()[:40])
    assert main(argv) == 0, capsys.readouterr().err
    assert out.exists() and not store.exists()


def test_truncated_manifest_names_the_damage_and_fresh(tmp_path, capsys):
    pytest.importorskip("xarray")
    out, store, argv = _store_with_planes(tmp_path)
    manifest = store / "manifest.json"
    manifest.write_text(manifest.read_text()[:10])
    line = _one_line(capsys, main(argv))
    assert "manifest.json cannot be read" in line and "--fresh" in line
    assert "other parameters" not in line
    assert main([*argv, "--fresh"]) == 0


# ----- 8 and 9. numbers out of their documented range -----

ROD = ["rod", "--length", "0.7", "--radius", "0.001", "--youngs", "58e9", "--poisson", "0.3",
       "--tip-force", "1,0,0"]


def _rod(**changes):
    argv = list(ROD)
    for option, value in changes.items():
        flag = "--" + option.replace("_", "-")
        if flag in argv:
            argv[argv.index(flag) + 1] = value
        else:
            argv += [flag, value]
    return argv


@pytest.mark.parametrize(
    ("argv", "option"),
    [
        (_rod(length="1e308"), "--length"),
        (_rod(radius="1e308"), "--radius"),
        (_rod(radius="1e-300"), "--radius"),
        (_rod(radius="0.09", length="0.05"), "--radius"),
        (_rod(steps="1e20"), "--steps"),
        (_rod(steps="1000000000"), "--steps"),
        (_rod(tip_force="1e308,0,0"), "--tip-force"),
        (_rod(tip_moment="0,1e308,0"), "--tip-moment"),
        (_rod(youngs="1e300"), "--youngs"),
        (["path", "keops-delta", "line-x", "--out", "{tmp}/p.csv", "--amplitude", "1e308"],
         "--amplitude"),
        (["path", "keops-delta", "circle", "--out", "{tmp}/p.csv", "--radius", "1e308"],
         "--radius"),
        (["path", "keops-delta", "line-x", "--out", "{tmp}/p.csv", "--dwell", "1e308"],
         "--dwell"),
        (["path", "keops-delta", "line-x", "--out", "{tmp}/p.csv", "--dwell", "1e9"], "--dwell"),
        (["path", "keops-delta", "line-x", "--out", "{tmp}/p.csv", "--sample-rate", "1e9"],
         "--sample-rate"),
        (["path", "keops-delta", "line-x", "--out", "{tmp}/p.csv", "--sample-rate", "1e-9"],
         "--sample-rate"),
        (["path", "keops-delta", "line-x", "--out", "{tmp}/p.csv", "--speed", "1e-9"],
         "--speed"),
        (["path", "keops-delta", "line-x", "--out", "{tmp}/p.csv", "--speed", "1e-4",
          "--amplitude", "0.5"], "--speed"),
        (["path", "keops-delta", "line-x", "--out", "{tmp}/p.csv", "--acceleration", "1e-12"],
         "--acceleration"),
        (["path", "keops-delta", "point-to-point", "--out", "{tmp}/p.csv", "--to", "1e308,0,0"],
         "--to"),
        (["trajectory", "keops-delta", "{path}", "--out", "{tmp}/o.csv", "--rate", "1e308"],
         "--rate"),
        (["compare", "keops-delta", "{sp}", "{imu}", "--home-window", "1e308"],
         "--home-window"),
        (["compare", "keops-delta", "{sp}", "{imu}", "--central-radius", "1e308"],
         "--central-radius"),
        (["workspace", "--z", "0:1:100000000", "--step", "0.01", "--out", "{tmp}/ws.nc"],
         "--z"),
        (["workspace", "--z", "auto:1e-9", "--step", "0.01", "--out", "{tmp}/ws.nc"], "--z"),
        (["workspace", "--z", "1e308", "--step", "0.01", "--out", "{tmp}/ws.nc"], "--z"),
        (["workspace", "--z", "0.46", "--step", "1e-9", "--out", "{tmp}/ws.nc"], "--step"),
        (["workspace", "--z", "0.46", "--step", "0.001", "--out", "{tmp}/ws.nc"], "--step"),
        (["workspace", "--z", "0.46", "--step", "0.01", "--seed-search", "nan", "--out",
          "{tmp}/ws.nc"], "--seed-search"),
        (["workspace", "--z", "0.46", "--step", "0.01", "--jobs", "100000", "--out",
          "{tmp}/ws.nc"], "--jobs"),
        (["fk", "keops-delta", "--inputs", "0.3,0.3,0.3", "--force", "1e308,0,0"], "--force"),
        (["ik", "keops-delta", "--position", "1e308,0,0"], "--position"),
        (["run", "keops-delta", "{sp}", "--max-lag", "1e308"], "--max-lag"),
        (["reproduce", "--quick", "--jobs", "0", "--out", "{tmp}/r"], "--jobs"),
        (["gui", "--port", "70000"], "--port"),
        (["gui", "--port", "0"], "--port"),
    ],
)
def test_out_of_range_numbers_name_the_option_and_range(argv, option, files, capsys,
                                                        no_solve):
    line = _one_line(capsys, main([a.format(**files) for a in argv]))
    assert option in line
    assert any(word in line for word in ("must be", "at most", "more than", "within"))
    assert not (files["tmp"] / "p.csv").exists()


def test_path_with_picosecond_spacing_is_refused(tmp_path, capsys, no_solve):
    path = tmp_path / "p.csv"
    path.write_text("t_s,x_m,y_m,z_m\n1000,0,0,0.46\n1000.000000000001,0.001,0,0.46\n")
    line = _one_line(capsys, main(["trajectory", "keops-delta", str(path), "--out",
                                   str(tmp_path / "o.csv")]))
    assert f"{path}: line 3, column 't_s'" in line


def test_path_shorter_than_one_setpoint_is_refused(tmp_path, capsys, no_solve):
    path = tmp_path / "p.csv"
    path.write_text("t_s,x_m,y_m,z_m\n0,0,0,0.46\n0.001,0,0,0.46\n")
    line = _one_line(capsys, main(["trajectory", "keops-delta", str(path), "--out",
                                   str(tmp_path / "o.csv"), "--rate", "100"]))
    assert "less than one set-point interval" in line


# ----- 10. minor -----


def test_hardware_toml_with_a_bom_is_read(tmp_path):
    from pcmkit.hardware import load_hardware

    text = "[axis_defaults]\nunits_per_metre = 1e5\nhoming_method = 35\n" + "[[axes]]\n" * 3
    plain, bom = tmp_path / "a.toml", tmp_path / "b.toml"
    plain.write_text(text)
    bom.write_bytes(b"\xef\xbb\xbf" + text.encode())
    assert load_hardware(bom).axes == load_hardware(plain).axes


def test_design_toml_with_a_bom_is_read(tmp_path):
    from pcmkit.design import load_builtin, load_design_file, save_design

    plain = save_design(load_builtin("keops-delta"), tmp_path / "k.toml")
    bom = tmp_path / "k-bom.toml"
    bom.write_bytes(b"\xef\xbb\xbf" + plain.read_bytes())
    assert load_design_file(bom) == load_design_file(plain)


@pytest.mark.parametrize("name", ["fig", "fig.jpeg"])
def test_ellipsoids_plot_without_a_figure_suffix_is_refused(name, tmp_path, capsys):
    line = _one_line(capsys, main(["ellipsoids", "keops-delta", "--position", "0,0,0.46",
                                   "--plot", str(tmp_path / name)]))
    assert line.startswith("pcmkit: error: --plot: unknown figure format")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("command", [["fk", "", "--inputs", "0.3,0.3,0.3"], ["show", ""],
                                     ["run", "", "x.csv"],
                                     ["path", "", "line-x", "--out", "p.csv"]])
def test_empty_design_name_says_so(command, capsys):
    line = _one_line(capsys, main(command))
    assert "DESIGN: empty" in line


@pytest.mark.parametrize("argv", [["rod", "--length=--"], ["workspace", "--z=--"],
                                  ["path", "keops-delta", "line-x", "--out=--"],
                                  ["run", "keops-delta", "x.csv", "--log=--"]])
def test_a_bare_double_dash_value_is_refused(argv, capsys):
    line = _one_line(capsys, main(argv))
    assert line.startswith(f"pcmkit: error: {argv[-1][:-3]}: ")


def test_run_standalone_refuses_a_bare_double_dash_value(capsys):
    from pcmkit.cli.run import main as run_main

    line = _one_line(capsys, run_main(["keops-delta", "x.csv", "--log=--"]))
    assert "--log: '--' is not a value" in line

"""``pcmkit path | trajectory | compare``: the whole workflow, exit statuses, bad files."""

from __future__ import annotations

import json
import re
import subprocess
import sys

import numpy as np
import pytest

from pcmkit.analysis.compare import default_mount, simulate_imu
from pcmkit.cli.analysis import main
from pcmkit.io import read_setpoints_csv, setpoint_header, write_mtmanager


def run(argv, capsys):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def _one_line_error(err):
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("pcmkit: error: "), err
    assert "Traceback" not in err
    return lines[0]


@pytest.mark.parametrize(("design", "units"), [("keops-delta", "m"), ("rotational-delta", "rad")])
def test_path_trajectory_compare_workflow(tmp_path, capsys, design, units, listing):
    path, sp = tmp_path / "path.csv", tmp_path / "sp.csv"
    code, out, err = run(["path", design, "line-x", "--out", path, "--amplitude", 0.02,
                          "--sample-rate", 50], capsys)
    assert code == 0, err
    assert path.read_text().startswith("t_s,x_m,y_m,z_m\n")
    code, out, err = run(["trajectory", design, path, "--out", sp, "--rate", 50,
                          "--plot", tmp_path / "traj.png"], capsys)
    assert code == 0, err
    assert "all converged" in out and "limits: none exceeded" in out
    n = 3
    assert sp.read_text().splitlines()[0] == ",".join(setpoint_header([units] * n))
    assert (tmp_path / "traj.png").stat().st_size > 10_000
    # a measured log of that trajectory, recorded from 1.2 s before it started
    import pcmkit

    robot = pcmkit.load_design(design)
    model = read_setpoints_csv(sp, robot.input_units)
    log = simulate_imu(model, rate=100.0, offset=1.2, mount=default_mount(robot),
                       deviation=lambda t, p, q: np.column_stack([np.radians(10) * p[:, 0], 0 * t,
                                                                 0 * t]),
                       noise_deg=0.02, seed=3)
    imu = tmp_path / "imu.txt"
    write_mtmanager(imu, 100.0 + log.t, log.quaternion, extra=log.extra)
    code, out, err = run(["compare", design, sp, imu, "--find-offset", "--central-radius",
                          0.005, "--plot", tmp_path / "cmp.png"], capsys)
    assert code == 0, err
    found = re.search(r"time offset: ([0-9.]+) s \(searched", out)
    assert found and abs(float(found.group(1)) - 1.2) < 0.01, out
    assert "tilt, deg" in out and "r<0.005m tilt" in out
    assert (tmp_path / "cmp.png").stat().st_size > 10_000
    code, out, err = run(["compare", design, sp, imu, "--offset", 1.2, "--json"], capsys)
    assert code == 0, err
    d = json.loads(out)
    assert d["offset_s"] == 1.2 and d["offset_method"] == "given"
    assert d["summary"]["tilt_deg"]["n"] > 100 and 0.05 < d["summary"]["tilt_deg"]["max_abs"] < 1
    assert listing(tmp_path) == ["cmp.png", "imu.txt", "path.csv", "sp.csv", "traj.png"]


def test_violations_block_the_set_points_unless_asked(tmp_path, capsys, listing):
    path, sp = tmp_path / "z.csv", tmp_path / "sp.csv"
    assert run(["path", "keops-delta", "line-z", "--out", path, "--amplitude", 0.02,
                "--sample-rate", 50], capsys)[0] == 0
    code, out, err = run(["trajectory", "keops-delta", path, "--out", sp, "--rate", 50,
                          "--plot", tmp_path / "f.png"], capsys)
    assert code == 1
    assert "design limit(s) exceeded; nothing written" in err
    assert "speed: input 1 over its maximum speed" in err
    assert listing(tmp_path) == ["z.csv"]
    code, out, err = run(["trajectory", "keops-delta", path, "--out", sp, "--rate", 50,
                          "--fit-limits"], capsys)
    assert code == 0, err
    assert "slowed down" in out
    rates = read_setpoints_csv(sp).input_rates
    assert np.abs(rates).max() <= 0.1
    code, out, err = run(["trajectory", "keops-delta", path, "--out", sp, "--rate", 50,
                          "--allow-violations", "--json"], capsys)
    assert code == 0
    assert "pcmkit: warning: speed" in err
    d = json.loads(out)
    assert d["violations"] and d["written"] == [str(sp)]


def test_a_failed_point_exits_1_and_writes_nothing(tmp_path, capsys, listing):
    path = tmp_path / "p.csv"
    path.write_text("t_s,x_m,y_m,z_m\n0,0,0,0.46\n1,0,0,0.75\n")
    code, out, err = run(["trajectory", "keops-delta", path, "--out", tmp_path / "sp.csv",
                          "--rate", 10, "--interpolation", "linear"], capsys)
    assert code == 1
    assert "set-points failed; nothing written" in err
    assert "t = " in err and " s (set-point " in err
    assert listing(tmp_path) == ["p.csv"]


BAD = [
    ("t_s,x_m,y_m\n0,0,0\n1,0,0\n", "line 1: missing column(s) z_m"),
    ("t_s,x_m,y_m,z_m\n0,0,0,0.46\n0,0,0,0.46\n", "line 3, column 't_s': time 0 is not after"),
    ("t_s,x_m,y_m,z_m\n0,0,0,0.46\n1,NaN,0,0.46\n", "line 3, column 'x_m': not a finite number"),
    ("t_s,x_cm,y_m,z_m\n0,0,0,0.46\n1,0,0,0.46\n", "column 'x_cm': unit 'cm' is not a length"),
    ("t_s,rho_1_rad,rho_2_rad,rho_3_rad\n0,0,0,0\n1,0,0,0\n",
     "column 'rho_1_rad': input 1 of the design is a length"),
]


@pytest.mark.parametrize(("content", "fragment"), BAD)
def test_bad_path_files(tmp_path, capsys, listing, content, fragment):
    path = tmp_path / "bad.csv"
    path.write_text(content)
    code, out, err = run(["trajectory", "keops-delta", path, "--out", tmp_path / "sp.csv",
                          "--plot", tmp_path / "sp.png"], capsys)
    assert code == 2
    line = _one_line_error(err)
    assert str(path) in line and fragment in line, line
    assert listing(tmp_path) == ["bad.csv"]


@pytest.mark.parametrize(("argv", "fragment"), [
    (["--rate", "-5"], "argument --rate: must be in "),
    (["--force", "0,0"], "--force: expected 3 numbers"),
    (["--plot", "f.gif"], "--plot: unknown figure format '.gif'"),
])
def test_bad_arguments(tmp_path, capsys, argv, fragment):
    path = tmp_path / "p.csv"
    path.write_text("t_s,x_m,y_m,z_m\n0,0,0,0.46\n1,0.001,0,0.46\n")
    argv = [a if a != "f.gif" else str(tmp_path / "f.gif") for a in argv]
    code, out, err = run(["trajectory", "keops-delta", path, "--out", tmp_path / "o.csv",
                          *argv], capsys)
    assert code == 2
    assert fragment in _one_line_error(err)
    assert not (tmp_path / "o.csv").exists()


def test_missing_output_directory_fails_before_solving(tmp_path, capsys):
    path = tmp_path / "p.csv"
    path.write_text("t_s,x_m,y_m,z_m\n0,0,0,0.46\n1,0.001,0,0.46\n")
    code, out, err = run(["trajectory", "keops-delta", path, "--out",
                          tmp_path / "no" / "o.csv"], capsys)
    assert code == 2 and "--out: folder" in _one_line_error(err)


def test_compare_errors(tmp_path, capsys, keops_x, keops):
    sp = tmp_path / "sp.csv"
    keops_x.write_csv(sp)
    imu = tmp_path / "imu.txt"
    imu.write_text("// Update Rate: 100.0Hz\nPacketCounter\tSampleTimeFine\tAcc_X\n00001\t1\t0\n")
    code, out, err = run(["compare", "keops-delta", sp, imu], capsys)
    assert code == 2
    assert "no orientation columns: expected Quat_q0" in _one_line_error(err)
    # a log that ends before the trajectory starts: impossible, exit 1 with the reason
    log = simulate_imu(keops_x, rate=100.0, offset=0.0, mount=default_mount(keops))
    write_mtmanager(imu, log.t, log.quaternion)
    code, out, err = run(["compare", "keops-delta", sp, imu, "--offset", 99,
                          "--plot", tmp_path / "c.png"], capsys)
    assert code == 1
    assert err.startswith("pcmkit: comparison impossible: ") and "do not overlap" in err
    assert not (tmp_path / "c.png").exists()
    code, out, err = run(["compare", "rotational-delta", sp, imu], capsys)
    assert code == 2
    assert "column rho_1_m: input 1 is in rad: expected rho_1_rad" in _one_line_error(err)
    code, out, err = run(["compare", "keops-delta", sp, imu, "--mount", "-1,1,0,0"], capsys)
    assert code == 2 and "--mount: must be a unit quaternion" in _one_line_error(err)


def test_wired_into_pcmkit_cli(tmp_path):
    """Once pcmkit.cli adds these commands, they run there too (skipped until then)."""
    from pcmkit import cli

    parser = cli.build_parser()
    commands = next(a for a in parser._actions if a.dest == "command").choices
    if "trajectory" not in commands:
        pytest.skip("pcmkit.cli does not add the trajectory commands yet")
    path = tmp_path / "p.csv"
    path.write_text("t_s,x_m,y_m,z_m\n0,0,0,0.46\n0.2,0.001,0,0.46\n")
    assert cli.main(["trajectory", "keops-delta", str(path), "--out",
                     str(tmp_path / "o.csv"), "--rate", "10"]) == 0
    assert cli.main(["trajectory", "keops-delta", str(tmp_path / "missing.csv"), "--out",
                     str(tmp_path / "o2.csv")]) == 2


def test_importing_pcmkit_imports_neither_matplotlib_nor_pandas():
    code = ("import sys, pcmkit, pcmkit.io, pcmkit.analysis, pcmkit.cli.analysis, "
            "pcmkit.plot.trajectory\n"
            "bad = [m for m in ('matplotlib', 'pandas') if m in sys.modules]\n"
            "print(bad); sys.exit(1 if bad else 0)")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert res.returncode == 0, res.stdout + res.stderr

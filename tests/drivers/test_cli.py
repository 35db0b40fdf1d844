"""``pcmkit run`` (cli/run.py): exit status 0 / 1 / 2 and one-line errors."""

from __future__ import annotations

import argparse

import numpy as np
import pytest

from pcmkit.cli.run import add_run_parser, cmd_run, main
from pcmkit.drivers import RealClock, axis_limits
from pcmkit.hardware import loads_hardware

HEADER = "t_s,rho_1_m,rho_2_m,rho_3_m"


def _write_setpoints(path, t, rho, extra_columns=False):
    rows = [HEADER + (",x_m,y_m,z_m" if extra_columns else "")]
    for ti, r in zip(t, rho, strict=True):
        rows.append(",".join(repr(float(v)) for v in [ti, *r])
                    + (",0,0,0.46" if extra_columns else ""))
    path.write_text("\n".join(rows) + "\n")
    return path


def _smooth(duration, rate=50.0, amplitude=(0.01, -0.01, 0.005), start=0.3):
    t = np.linspace(0.0, duration, int(round(duration * rate)) + 1)
    s = 0.5 - 0.5 * np.cos(np.pi * t / duration)
    return t, np.column_stack([start + a * s for a in amplitude])


@pytest.fixture
def setpoints_csv(tmp_path):
    t, rho = _smooth(2.0, amplitude=(0.1, -0.05, 0.02))
    return _write_setpoints(tmp_path / "sp.csv", t, rho, extra_columns=True)


def _one_line_error(capsys, code, expected_code=2):
    assert code == expected_code
    err = capsys.readouterr().err.strip().splitlines()
    assert "Traceback" not in "\n".join(err)
    return err[-1]


def test_sim_run_with_log(setpoints_csv, tmp_path, capsys):
    log = tmp_path / "run.csv"
    assert main(["keops-delta", str(setpoints_csv), "--log", str(log)]) == 0
    out = capsys.readouterr().out
    assert out.startswith("run complete: 101 set-points")
    assert f"log: {log}" in out
    header = log.read_text().splitlines()[0].split(",")
    assert header[:5] == ["t_s", "unix_time_s", "t_plan_s", "setpoint", "event"]
    assert "rho_cmd_3_m" in header and "rho_3_m" in header


def test_sim_point_to_point(setpoints_csv, capsys):
    assert main(["keops-delta", str(setpoints_csv), "--wait-each", "--driver", "sim"]) == 0


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["no-such-design", "{sp}"], "pcmkit: error: "),
        (["keops-delta", "{tmp}/missing.csv"], "missing.csv: cannot read the file"),
        (["keops-delta", "{sp}", "--driver", "dryve"], "--driver dryve needs --hardware FILE"),
        (["keops-delta", "{sp}", "--hosts", "1.2.3.4,1.2.3.5,1.2.3.6"],
         "--hosts: only with --driver dryve"),
        (["keops-delta", "{sp}", "--driver", "dryve", "--hosts", "1.2.3.4,1.2.3.5",
          "--hardware", "{hw}"], "--hosts: expected 3 addresses (one per axis of keops-delta)"),
        (["keops-delta", "{sp}", "--driver", "dryve", "--hardware", "{hw}"],
         "no controller address for axis 1: give --hosts"),
        (["keops-delta", "{sp}", "--driver", "dryve", "--hardware", "{hw}",
          "--hosts", "1.2.3.4:99999,1.2.3.5,1.2.3.6"], "--hosts: address 1: bad port"),
        (["keops-delta", "{sp}", "--hardware", "{bad_hw}"],
         "bad.toml: axes[0].direction: must be one of 1 or -1, got 3"),
        (["keops-delta", "{fast}"], "refused: "),
        (["keops-delta", "{sp}", "--log", "{tmp}/nofolder/run.csv"], "--log: folder"),
        (["keops-delta", "{sp}", "--max-tracking-error", "-1"],
         "--max-tracking-error: must be in "),
        (["keops-delta", "{sp}", "--driver", "ethercat"], "invalid choice: 'ethercat'"),
        (["keops-delta", "{sp}", "--imu", "{tmp}/nofolder/imu.txt"], "--imu: folder"),
        (["keops-delta", "{sp}", "--imu", "{tmp}/imu.txt"],
         "--imu needs the platform pose of a 'pcmkit trajectory' set-point file"),
        (["keops-delta", "{sp}", "--driver", "dryve", "--hardware", "{hw}", "--hosts",
          "1.2.3.4,1.2.3.5,1.2.3.6", "--imu", "{tmp}/imu.txt"],
         "--imu: only with --driver sim"),
    ],
)
def test_bad_arguments_exit_2_with_one_line(args, message, setpoints_csv, tmp_path, capsys):
    hw = tmp_path / "hw.toml"
    hw.write_text("[axis_defaults]\nunits_per_metre = 1e5\nhoming_method = 35\n"
                  + "[[axes]]\n" * 3)
    bad_hw = tmp_path / "bad.toml"
    bad_hw.write_text("[[axes]]\nunits_per_metre = 1e5\nhoming_method = 35\ndirection = 3\n")
    fast = _write_setpoints(tmp_path / "fast.csv", [0, 0.1], [[0.3] * 3, [0.3, 0.35, 0.3]])
    names = {"sp": setpoints_csv, "tmp": tmp_path, "hw": hw, "bad_hw": bad_hw, "fast": fast}
    argv = [a.format(**names) for a in args]
    line = _one_line_error(capsys, main(argv))
    assert line.startswith("pcmkit: error: ")
    assert message in line


def test_refusal_names_line_and_column(tmp_path, capsys):
    path = _write_setpoints(tmp_path / "out.csv", [0, 10, 20],
                            [[0.3] * 3, [0.3, 0.3, 0.3], [0.3, 0.3, 0.65]])
    line = _one_line_error(capsys, main(["keops-delta", str(path)]))
    assert line == (f"pcmkit: error: refused: {path}: line 4, column rho_3_m (guide 3): 0.65 m "
                    "is outside the allowed range [0, 0.6] m")


def test_parser_plugs_into_a_raising_parent():
    """The main CLI's subparsers raise on errors instead of exiting: that must work."""

    class Raising(argparse.ArgumentParser):
        def error(self, message):
            raise ValueError(message)

    parent = Raising(prog="pcmkit")
    sub = parent.add_subparsers(dest="command", parser_class=Raising)
    add_run_parser(sub)
    args = parent.parse_args(["run", "keops-delta", "x.csv", "--log", "r.csv"])
    assert args.handler is cmd_run and args.driver == "sim" and args.log == "r.csv"
    with pytest.raises(ValueError, match="invalid choice"):
        parent.parse_args(["run", "keops-delta", "x.csv", "--driver", "nope"])


HW_REAL = """
design = "keops-delta"
timeout_s = 2.0
ack_timeout_s = 2.0
[axis_defaults]
units_per_metre = 100000.0
homing_method = 35      # the current position: no search (the fakes start at the 0.3 m mark)
zero_offset = 0.3
feed_constant = [6000, 1]
[[axes]]
[[axes]]
[[axes]]
"""


def test_dryve_run_on_fake_controllers(make_rig, robot, tmp_path, capsys, check_writes):
    rig = make_rig(clock=RealClock(), start_counts=0)
    hw = tmp_path / "rig.toml"
    hw.write_text(HW_REAL)
    t, rho = _smooth(0.6, rate=25.0)
    sp = _write_setpoints(tmp_path / "sp.csv", t, rho)
    log = tmp_path / "run.csv"
    code = main(["keops-delta", str(sp), "--driver", "dryve", "--hardware", str(hw),
                 "--hosts", ",".join(rig.hosts), "--log", str(log)])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    assert captured.out.startswith("run complete: 16 set-points")
    assert log.exists()
    rig.hardware = loads_hardware(HW_REAL).with_hosts(rig.hosts)
    check_writes(rig, axis_limits(robot, rig.hardware))


def test_dryve_run_aborted_exits_1(make_rig, fake_module, tmp_path, capsys):
    rig = make_rig([None, fake_module.Faults(fault_after_setpoints=4), None],
                   clock=RealClock(), start_counts=0)
    hw = tmp_path / "rig.toml"
    hw.write_text(HW_REAL)
    t, rho = _smooth(0.6, rate=25.0)
    sp = _write_setpoints(tmp_path / "sp.csv", t, rho)
    log = tmp_path / "run.csv"
    code = main(["keops-delta", str(sp), "--driver", "dryve", "--hardware", str(hw),
                 "--hosts", ",".join(rig.hosts), "--log", str(log)])
    err = capsys.readouterr().err
    assert code == 1
    assert "Traceback" not in err
    assert "pcmkit: run aborted: axis 2 (guide 2): fault (statusword 0x" in err
    assert "all axes stopped" in err
    assert log.exists()  # the log of the aborted run is kept


def test_sim_imu_log_is_the_setpoints_orientation_for_compare(tmp_path, capsys):
    # a set-point file of pcmkit trajectory (with the platform pose), run on the simulator
    import pcmkit
    from pcmkit.analysis import compare_orientation, line, solve_trajectory
    from pcmkit.analysis.compare import default_mount
    from pcmkit.io import read_imu, read_setpoints_csv

    robot = pcmkit.load_design("keops-delta")
    traj = solve_trajectory(robot, line(robot.home_solution().position, "x", 0.02),
                            rate=50.0)
    sp = tmp_path / "sp.csv"
    traj.write_csv(sp)
    imu = tmp_path / "imu.txt"
    assert main(["keops-delta", str(sp), "--imu", str(imu)]) == 0
    assert f"IMU log: {imu}" in capsys.readouterr().out
    log = read_imu(imu)
    table = read_setpoints_csv(sp, robot.input_units)
    assert log.frame == "ENU" and log.update_rate == 100.0
    assert log.t[0] == 0.0 and log.duration >= table.t[-1] - table.t[0]
    cmp = compare_orientation(robot, table, log, mount=default_mount(robot))
    worst = cmp.summary["orientation_error_deg"].max_abs
    assert worst < 1e-3, worst        # no sensor error: only the log's resampling
    assert max(table.parasitic_angle) > 0.01 * 3.14159 / 180   # and the platform did rotate

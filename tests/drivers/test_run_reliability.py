"""A stopped run keeps its log and halts the axes; limits on tracking error and lag; --realtime.

Issue 19, items 1-6: SIGTERM / SIGHUP like Ctrl-C, the streamed log, --log refused when it
is an input or cannot be written, the default tracking-error limit, the lag limit and its
report, set-point times within range, ``--driver sim --realtime``.
"""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from pcmkit.cli import run as run_cli
from pcmkit.cli.run import main
from pcmkit.drivers import (
    DEFAULT_MAX_LAG_S,
    AxisError,
    DriverError,
    RealClock,
    SetPointError,
    SimDriver,
    VirtualClock,
    default_tracking_limit,
    parse_setpoints,
    partial_log_path,
    setpoints_from_arrays,
)
from pcmkit.drivers.setpoints import MAX_DURATION_S, MIN_INTERVAL_S

HEADER = "t_s,rho_1_m,rho_2_m,rho_3_m"
WAIT_S = 120.0  # bound on every wait for a subprocess (a loaded CI machine is slow)


def _write(path: Path, t, rho) -> Path:
    rows = [HEADER] + [",".join(repr(float(v)) for v in [ti, *r])
                       for ti, r in zip(t, rho, strict=True)]
    path.write_text("\n".join(rows) + "\n")
    return path


def _smooth(duration: float, rate: float = 20.0, amplitude=(0.02, -0.01, 0.01)):
    t = np.linspace(0.0, duration, int(round(duration * rate)) + 1)
    s = 0.5 - 0.5 * np.cos(np.pi * t / duration)
    return t, np.column_stack([0.3 + a * s for a in amplitude])


def _ready(robot, **kwargs):
    drv = SimDriver(robot, **kwargs)
    drv.connect()
    drv.enable()
    drv.home()
    return drv


def _events(log: Path) -> list[str]:
    return [line.split(",")[4] for line in log.read_text().splitlines()[1:]]


def _wait_for(predicate, proc=None, what=""):
    deadline = time.monotonic() + WAIT_S
    while not predicate():
        if proc is not None and proc.poll() is not None:
            pytest.fail(f"the run ended before {what}: {proc.communicate()}")
        if time.monotonic() > deadline:
            pytest.fail(f"no {what} within {WAIT_S} s")
        time.sleep(0.05)


# ----- 1. SIGTERM / SIGHUP ---------------------------------------------------------------------


@pytest.mark.parametrize("signum", run_cli.STOP_SIGNALS, ids=lambda s: signal.Signals(s).name)
def test_signal_during_realtime_run_keeps_the_log_and_exits_1(signum, tmp_path):
    t, rho = _smooth(60.0)  # far longer than the test waits for
    sp = _write(tmp_path / "sp.csv", t, rho)
    log = tmp_path / "run.csv"
    partial = partial_log_path(log)
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen([sys.executable, "-m", "pcmkit", "run", "keops-delta", str(sp),
                             "--realtime", "--log", str(log)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env)
    try:
        # streamed: set-point rows reach the disk while the run goes on
        _wait_for(lambda: partial.exists() and _events(partial).count("setpoint") >= 3,
                  proc, "streamed set-point rows")
        before = partial.read_text()
        proc.send_signal(signum)
        out, err = proc.communicate(timeout=WAIT_S)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    name = signal.Signals(signum).name
    assert proc.returncode == 1, err
    assert "Traceback" not in err
    assert f"pcmkit: run aborted: {name} received (stop sent to all axes)" in err
    assert "run complete" not in out
    assert log.exists() and not partial.exists()
    text = log.read_text()
    complete_lines = before[: before.rfind("\n") + 1]
    assert text.startswith(complete_lines)  # nothing written before the signal was lost
    events = _events(log)
    assert events[-1] == "abort" and events.count("setpoint") >= 3
    assert events.count("setpoint") < len(t) - 1  # it was stopped, not finished


def test_stop_signal_halts_every_axis_in_process(robot, tmp_path, monkeypatch, capsys):
    """The handler stops the run from the main thread: every axis is halted, the log ends."""
    halted = []
    original = SimDriver._halt

    def spy(self):
        errors = original(self)
        halted.append([s.target for s in self._sim])
        return errors

    monkeypatch.setattr(SimDriver, "_halt", spy)
    t, rho = _smooth(30.0)
    sp = _write(tmp_path / "sp.csv", t, rho)
    log = tmp_path / "run.csv"
    partial = partial_log_path(log)

    def send():
        deadline = time.monotonic() + WAIT_S
        while time.monotonic() < deadline:
            if partial.exists() and "setpoint" in _events(partial):
                os.kill(os.getpid(), signal.SIGTERM)
                return
            time.sleep(0.02)

    previous = signal.getsignal(signal.SIGTERM)
    sender = threading.Thread(target=send, daemon=True)
    sender.start()
    code = main(["keops-delta", str(sp), "--realtime", "--log", str(log)])
    sender.join(WAIT_S)
    assert code == 1
    assert "SIGTERM received" in capsys.readouterr().err
    assert halted, "no halt was sent"
    assert _events(log)[-1] == "abort"
    assert signal.getsignal(signal.SIGTERM) is previous  # the handler is removed afterwards


# ----- 2 and 4. --log refused before anything moves ---------------------------------------------


@pytest.fixture
def no_motion(monkeypatch):
    """Fail the test if a driver is even built (nothing may move)."""

    def refuse(*args, **kwargs):
        raise AssertionError("a driver was opened")

    monkeypatch.setattr("pcmkit.drivers.open_driver", refuse)


@pytest.mark.parametrize("which", ["setpoints", "hardware", "design"])
def test_log_naming_an_input_is_refused_and_the_input_kept(which, robot, tmp_path, capsys,
                                                           no_motion):
    from pcmkit.design import save_design

    t, rho = _smooth(1.0)
    sp = _write(tmp_path / "sp.csv", t, rho)
    hw = tmp_path / "rig.toml"
    hw.write_text("[axis_defaults]\nunits_per_metre = 1e5\nhoming_method = 35\n"
                  + "[[axes]]\n" * 3)
    design = save_design(robot.design, tmp_path / "k.toml")
    target = {"setpoints": sp, "hardware": hw, "design": design}[which]
    before = target.read_bytes()
    argv = [str(design), str(sp), "--hardware", str(hw), "--log", str(target)]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("pcmkit: error: --log: ")
    assert "is also the input" in err[0]
    assert target.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["k.toml", "rig.toml", "sp.csv"]


def test_log_through_another_name_of_the_input_is_refused(tmp_path, capsys, no_motion):
    t, rho = _smooth(1.0)
    sp = _write(tmp_path / "sp.csv", t, rho)
    (tmp_path / "sub").mkdir()
    assert main(["keops-delta", str(sp), "--log", str(tmp_path / "sub" / ".." / "sp.csv")]) == 2
    assert "is also the input SETPOINTS.csv" in capsys.readouterr().err


@pytest.mark.parametrize("log", ["/proc/x.csv", "/proc/self/x.csv", "/sys/x.csv"])
def test_unwritable_log_is_refused_before_the_run(log, tmp_path, capsys, no_motion):
    if not Path(log).parent.is_dir():
        pytest.skip(f"no {Path(log).parent} here")
    t, rho = _smooth(1.0)
    sp = _write(tmp_path / "sp.csv", t, rho)
    assert main(["keops-delta", str(sp), "--log", log]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("pcmkit: error: --log: ")


def test_left_partial_log_is_not_overwritten(tmp_path, capsys, no_motion):
    t, rho = _smooth(1.0)
    sp = _write(tmp_path / "sp.csv", t, rho)
    log = tmp_path / "run.csv"
    partial_log_path(log).write_text("rows of a killed run\n")
    assert main(["keops-delta", str(sp), "--log", str(log)]) == 2
    assert "exists (the log of an interrupted run?)" in capsys.readouterr().err
    assert partial_log_path(log).read_text() == "rows of a killed run\n"


def test_driver_refuses_a_log_it_cannot_create_before_moving(robot, tmp_path):
    drv = _ready(robot)
    before = drv.positions()
    sp = setpoints_from_arrays(*_smooth(1.0), robot)
    with pytest.raises(DriverError, match="cannot write the log .*nothing moved") as info:
        drv.run(sp, log=tmp_path / "missing" / "run.csv")
    assert info.value.kind == "log"
    assert np.array_equal(drv.positions(), before)


def test_log_is_streamed_during_the_run(robot, tmp_path):
    """Rows are on disk while the run goes on, flushed at least every 0.1 s of run time."""
    from pcmkit.drivers.base import LOG_FLUSH_INTERVAL_S

    sp = setpoints_from_arrays(*_smooth(2.0), robot)
    drv = _ready(robot)
    log = tmp_path / "run.csv"
    seen = []

    def on_progress(k, n, reported):
        text = partial_log_path(log).read_text()
        complete = text[: text.rfind("\n") + 1].splitlines()[1:]
        # nothing flushed yet counts as flushed at the log's start (the header is)
        seen.append((drv.clock.now(), float(complete[-1].split(",")[0]) if complete else 0.0))

    result = drv.run(sp, log=log, on_progress=on_progress)
    t0 = result.log._t0
    assert len(seen) == sp.n_setpoints - 1
    for now, last_t in seen:
        assert (now - t0) - last_t < LOG_FLUSH_INTERVAL_S + 1e-9
    assert result.log_path == log and not partial_log_path(log).exists()
    assert len(log.read_text().splitlines()) == 1 + len(result.log.rows)


# ----- 3. default tracking-error limit ----------------------------------------------------------


class _Offset(SimDriver):
    """A simulator whose axis ``axis`` reports ``offset`` more than it is, once switched on."""

    def __init__(self, *args, axis=1, offset=0.05, **kwargs):
        super().__init__(*args, **kwargs)
        self.offset_axis, self.offset, self.on = axis, offset, False

    def _read_positions(self):
        pos = super()._read_positions()
        if self.on:
            pos[self.offset_axis] += self.offset
        return pos


def test_default_tracking_limit_aborts_at_the_next_setpoint(robot):
    sp = setpoints_from_arrays(*_smooth(10.0, rate=30.0), robot)
    drv = _Offset(robot, axis=1, offset=0.05)
    drv.connect(), drv.enable(), drv.home()
    limit = default_tracking_limit(drv.axes)
    assert np.all(limit < 0.05)  # the offset is over the default limit
    switched = 20

    def on_progress(k, n, reported):
        if k == switched:
            drv.on = True

    with pytest.raises(AxisError, match=r"axis 2 \(guide 2\): tracking error \+0\.0[45]") as info:
        drv.run(sp, on_progress=on_progress)
    assert f"max_tracking_error {limit[1]:g} m" in str(info.value)
    assert "all axes stopped" in str(info.value)
    # checked at the very next set-point, not at the final settle
    assert info.value.result.commanded == switched + 1
    assert np.allclose(info.value.result.tracking_limit, limit)


def test_tracking_limit_override_and_off(robot):
    sp = setpoints_from_arrays(*_smooth(2.0), robot)
    drv = _Offset(robot, axis=0, offset=0.05)
    drv.connect(), drv.enable(), drv.home()

    def on_progress(k, n, reported):
        drv.on = 5 <= k < 15  # off again before the end, so that the run can settle

    result = drv.run(sp, on_progress=on_progress, max_tracking_error=math.inf)
    assert result.completed and np.isinf(result.tracking_limit).all()
    assert result.max_tracking_error > default_tracking_limit(drv.axes)[0]
    with pytest.raises(DriverError, match="max_tracking_error must be > 0"):
        drv.run(sp, max_tracking_error=0.0)


def test_tracking_limit_at_the_last_setpoint(robot):
    sp = setpoints_from_arrays(*_smooth(1.0), robot)
    drv = _Offset(robot, axis=2, offset=0.05)
    drv.connect(), drv.enable(), drv.home()

    def on_progress(k, n, reported):
        if k == n - 1:
            drv.on = True

    with pytest.raises(AxisError, match=f"at set-point {sp.n_setpoints - 1} exceeds"):
        drv.run(sp, on_progress=on_progress)


# ----- 5. lag: measured, reported, limited -----------------------------------------------------


class _Slow(SimDriver):
    """A simulator whose position replies take ``delay`` seconds of its clock."""

    def __init__(self, *args, delay=0.2, **kwargs):
        super().__init__(*args, **kwargs)
        self.delay = delay

    def _read_positions(self):
        self.clock.sleep(self.delay)
        return super()._read_positions()


def test_a_run_falling_behind_its_plan_is_aborted(robot):
    sp = setpoints_from_arrays(*_smooth(3.3, rate=20.0), robot)
    drv = _Slow(robot, clock=VirtualClock(), delay=0.2)
    drv.connect(), drv.enable(), drv.home()
    with pytest.raises(DriverError, match="fell .* behind its plan") as info:
        drv.run(sp)
    assert info.value.kind == "lag"
    result = info.value.result
    assert result.max_lag_s > DEFAULT_MAX_LAG_S
    assert result.commanded < sp.n_setpoints


def test_lag_is_reported_without_a_limit(robot):
    sp = setpoints_from_arrays(*_smooth(1.0, rate=20.0), robot)
    fast = _ready(robot).run(sp)
    drv = _Slow(robot, clock=VirtualClock(), delay=0.05)
    drv.connect(), drv.enable(), drv.home()
    slow = drv.run(sp, max_lag_s=math.inf)
    assert slow.completed and slow.max_lag_s > fast.max_lag_s
    assert slow.duration_s > slow.planned_duration_s


def test_cli_reports_the_lag(tmp_path, capsys):
    sp = _write(tmp_path / "sp.csv", *_smooth(1.0))
    assert main(["keops-delta", str(sp)]) == 0
    out = capsys.readouterr().out
    assert "(plan 1 s, max lag " in out


@pytest.mark.parametrize(("option", "value"), [("--max-lag", "0"), ("--max-lag", "1e308"),
                                                ("--max-tracking-error", "1e308"),
                                                ("--max-tracking-error", "nan")])
def test_limit_options_are_range_checked(option, value, tmp_path, capsys, no_motion):
    sp = _write(tmp_path / "sp.csv", *_smooth(1.0))
    assert main(["keops-delta", str(sp), option, value]) == 2
    err = capsys.readouterr().err.strip()
    assert f"{option}: must be in " in err and "\n" not in err


def test_setpoint_times_out_of_range_are_refused(robot):
    for text, fragment in [
        (f"{HEADER}\n0,0.3,0.3,0.3\n1e300,0.3,0.3,0.3\n", "a table lasts at most"),
        (f"{HEADER}\n0,0.3,0.3,0.3\n{MAX_DURATION_S * 1.01!r},0.3,0.3,0.3\n",
         "a table lasts at most"),
        (f"{HEADER}\n0,0.3,0.3,0.3\n{MIN_INTERVAL_S / 2!r},0.3,0.3,0.3\n", "at least"),
    ]:
        with pytest.raises(SetPointError, match=fragment) as info:
            parse_setpoints(text, robot, source="sp.csv")
        assert str(info.value).startswith("sp.csv: line 3, column t_s: ")


# ----- 6. --realtime ---------------------------------------------------------------------------


def test_realtime_runs_the_simulator_on_the_wall_clock(tmp_path, monkeypatch, capsys):
    import pcmkit.drivers as drivers

    opened = []
    original = drivers.open_driver

    def spy(*args, **kwargs):
        drv = original(*args, **kwargs)
        opened.append(drv)
        return drv

    monkeypatch.setattr(drivers, "open_driver", spy)
    sp = _write(tmp_path / "sp.csv", *_smooth(0.6))
    assert main(["keops-delta", str(sp), "--realtime"]) == 0
    assert isinstance(opened[-1].clock, RealClock)
    assert "in real time" in capsys.readouterr().err
    assert main(["keops-delta", str(sp)]) == 0
    assert isinstance(opened[-1].clock, VirtualClock)


def test_realtime_is_sim_only(tmp_path, capsys, no_motion):
    sp = _write(tmp_path / "sp.csv", *_smooth(0.6))
    hw = tmp_path / "rig.toml"
    hw.write_text("[axis_defaults]\nunits_per_metre = 1e5\nhoming_method = 35\n"
                  + "[[axes]]\n" * 3)
    assert main(["keops-delta", str(sp), "--realtime", "--driver", "dryve", "--hardware",
                 str(hw), "--hosts", "10.0.0.1,10.0.0.2,10.0.0.3"]) == 2
    assert "--realtime: only with --driver sim" in capsys.readouterr().err


def test_realtime_sim_polls_at_the_hardware_files_interval(robot):
    from pcmkit.hardware import loads_hardware

    hw = loads_hardware("poll_interval_s = 0.05\n[axis_defaults]\nunits_per_metre = 1e5\n"
                        "homing_method = 35\n" + "[[axes]]\n" * 3)
    assert SimDriver(robot, hw, realtime=True).poll_interval_s == hw.poll_interval_s


# ----- 10. --hosts ------------------------------------------------------------------------------


@pytest.mark.parametrize("hosts", ["[::1,10.0.0.2,10.0.0.3", "[::1]x,10.0.0.2,10.0.0.3",
                                   "[::1]:,10.0.0.2,10.0.0.3"])
def test_malformed_hosts_are_refused(hosts, tmp_path, capsys, no_motion):
    sp = _write(tmp_path / "sp.csv", *_smooth(0.6))
    hw = tmp_path / "rig.toml"
    hw.write_text("[axis_defaults]\nunits_per_metre = 1e5\nhoming_method = 35\n"
                  + "[[axes]]\n" * 3)
    assert main(["keops-delta", str(sp), "--driver", "dryve", "--hardware", str(hw),
                 "--hosts", hosts]) == 2
    assert "pcmkit: error: --hosts: address 1: " in capsys.readouterr().err

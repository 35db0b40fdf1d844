"""The simulator: same interface and safety rules as the hardware driver."""

from __future__ import annotations

import dataclasses
import os
import threading

import numpy as np
import pytest

from pcmkit.drivers import (
    AxisError,
    DriverError,
    RealClock,
    RunAborted,
    SafetyError,
    SimDriver,
    VirtualClock,
    open_driver,
    setpoints_from_arrays,
)


def _ready(robot, **kwargs):
    drv = SimDriver(robot, **kwargs)
    drv.connect()
    drv.enable()
    drv.home()
    return drv


def test_life_cycle_is_enforced(robot):
    drv = SimDriver(robot)
    with pytest.raises(DriverError, match="call connect"):
        drv.enable()
    drv.connect()
    with pytest.raises(DriverError, match="call enable"):
        drv.move_to([0.3, 0.3, 0.3])
    drv.enable()
    with pytest.raises(DriverError, match=r"call home\(\) first"):
        drv.move_to([0.3, 0.3, 0.3])
    drv.home()
    drv.move_to([0.2, 0.3, 0.4])
    assert np.allclose(drv.positions(), [0.2, 0.3, 0.4])
    drv.disconnect()
    assert drv.state == "disconnected"


def test_moves_are_synchronised_and_within_limits(robot):
    drv = _ready(robot)
    drv.move_to([0.5, 0.3, 0.35], speed=0.1)
    assert np.allclose(drv.positions(), [0.5, 0.3, 0.35])
    assert np.all(drv.peak_speed <= 0.1 + 1e-12)
    assert np.all(drv.peak_acceleration <= 1.0 + 1e-12)
    for bad, match in [([0.3, 0.3, 0.61], "axis 3 .*outside the allowed range"),
                       ([0.3, np.nan, 0.3], "axis 2 .*not a finite number"),
                       ([0.3, 0.3], "expected 3 numbers")]:
        with pytest.raises(SafetyError, match=match):
            drv.move_to(bad)
    with pytest.raises(SafetyError, match="exceeds max_speed"):
        drv.move_to([0.3, 0.3, 0.3], speed=0.11)
    with pytest.raises(SafetyError, match=r"axis 2 .*exceeds max_speed"):
        drv.move_to([0.3, 0.31, 0.3], speed=[0.05, 0.2, 0.05])
    assert np.allclose(drv.positions(), [0.5, 0.3, 0.35])  # nothing moved


def test_run_respects_speed_and_acceleration(robot, smooth, tmp_path):
    sp = smooth(robot, duration=2.5, rate=100.0, amplitude=(0.15, -0.1, 0.05))
    drv = _ready(robot)
    result = drv.run(sp, log=tmp_path / "sim.csv")
    assert result.completed
    assert result.max_tracking_error < 5e-4
    assert np.allclose(result.final_position, sp.rho[-1], atol=1e-6)
    assert np.all(drv.peak_speed <= 0.1 + 1e-12)
    assert np.all(drv.peak_acceleration <= 1.0 + 1e-12)
    assert (tmp_path / "sim.csv").exists()
    assert [p.name for p in tmp_path.iterdir()] == ["sim.csv"]  # no temporary file left


def test_refused_table_moves_nothing(robot):
    drv = _ready(robot)
    before = drv.positions()
    sp = setpoints_from_arrays([0, 0.01], [[0.3] * 3, [0.3, 0.3, 0.31]], robot)
    with pytest.raises(SafetyError, match="speed"):
        drv.run(sp)
    assert np.array_equal(drv.positions(), before)
    assert drv.last_commanded is not None and np.allclose(drv.last_commanded, 0.3)


def test_fault_stops_all_axes_and_keeps_the_log(robot, smooth, tmp_path):
    sp = smooth(robot, duration=2.0, rate=50.0)
    drv = _ready(robot)

    def on_progress(k, n, reported):
        if k == 30:
            drv.inject_fault(2, "following error")

    log = tmp_path / "abort.csv"
    with pytest.raises(AxisError) as info:
        drv.run(sp, log=log, on_progress=on_progress)
    assert str(info.value) == "axis 3 (guide 3): fault: following error; all axes stopped"
    assert info.value.result.commanded == 31
    assert drv.state == "fault"
    lines = log.read_text().splitlines()
    assert lines[-1].split(",")[4] == "abort"
    with pytest.raises(AxisError, match="clear the cause"):
        drv.enable()
    drv.enable(reset_faults=True)
    drv.move_to([0.3, 0.3, 0.3])


def test_connection_loss_is_reported(robot):
    drv = _ready(robot)
    drv.inject_connection_loss(0)
    with pytest.raises(AxisError, match=r"axis 1 \(guide 1\): simulated connection loss; stop "
                       "sent to the other axes; could not stop axis 1"):
        drv.move_to([0.35, 0.3, 0.3])


def test_tracking_error_limit_aborts(robot, smooth):
    sp = smooth(robot, duration=2.0, rate=100.0)
    drv = _ready(robot)
    with pytest.raises(AxisError, match="tracking error .* exceeds max_tracking_error 1e-06"):
        drv.run(sp, max_tracking_error=1e-6)


def test_stop_from_another_thread_on_the_wall_clock(robot):
    drv = _ready(robot, realtime=True)
    assert isinstance(drv.clock, RealClock)
    sp = setpoints_from_arrays(np.arange(41) * 0.05, np.full((41, 3), 0.3), robot)  # 2 s
    started = threading.Event()

    def on_progress(k, n, reported):
        started.set()

    stopper = threading.Thread(target=lambda: (started.wait(5), drv.stop()))
    stopper.start()
    with pytest.raises(RunAborted):
        drv.run(sp, on_progress=on_progress)
    stopper.join()
    assert drv.state == "enabled"


def test_emergency_stop(robot):
    drv = _ready(robot)
    drv.emergency_stop()
    assert drv.state == "stopped"
    with pytest.raises(DriverError, match="after an emergency stop"):
        drv.move_to([0.3, 0.3, 0.3])
    drv.enable()
    drv.move_to([0.31, 0.3, 0.3])


def test_context_manager_halts_on_error(robot):
    with pytest.raises(KeyError):
        with SimDriver(robot, clock=VirtualClock()) as drv:
            drv.enable()
            drv.home()
            drv.move_to([0.4, 0.3, 0.3], wait=False)
            raise KeyError("boom")
    assert drv.state == "disconnected"
    assert drv._sim[0].target < 0.4  # halted short of the target


def test_design_without_limits_gets_sim_defaults(robot):
    design = robot.design
    bare = dataclasses.replace(design, actuators=tuple(
        dataclasses.replace(a, max_speed=None, max_acceleration=None) for a in design.actuators))
    drv = SimDriver(bare)
    assert [(a.max_speed, a.max_acceleration) for a in drv.axes] == [(0.1, 1.0)] * 3


def test_open_driver(robot):
    assert isinstance(open_driver("sim", robot), SimDriver)
    with pytest.raises(ValueError, match="unknown driver 'x'"):
        open_driver("x", robot)
    with pytest.raises(ValueError, match="needs a hardware file"):
        open_driver("dryve", robot)


def test_log_is_written_atomically(tmp_path, monkeypatch):
    from pcmkit.drivers import RunLog

    target = tmp_path / "log.csv"
    target.write_text("old\n")
    log = RunLog(["m"], VirtualClock())
    log.add("move", [0.1], [0.1])

    class Boom(Exception):
        pass

    def failing_replace(src, dst):
        raise Boom

    with monkeypatch.context() as m:
        m.setattr(os, "replace", failing_replace)
        with pytest.raises(Boom):
            log.write(target)
    assert target.read_text() == "old\n"  # untouched, and no temporary file left behind
    assert [p.name for p in tmp_path.iterdir()] == ["log.csv"]
    log.write(target)
    assert target.read_text().splitlines()[1].startswith("0.0,")


def test_unwritable_log_is_an_error_after_the_run(robot, smooth, tmp_path):
    sp = smooth(robot, duration=1.0, rate=20.0, amplitude=(0.01, 0.0, 0.0))
    drv = _ready(robot)
    (tmp_path / "run.csv").mkdir()  # os.replace onto a folder fails
    with pytest.raises(DriverError, match="the run completed but the log could not be written"
                       ) as info:
        drv.run(sp, log=tmp_path / "run.csv")
    assert info.value.kind == "log" and info.value.result.completed
    assert "run.csv.partial" in str(info.value)
    # the rows are kept where they were streamed, one per row of the result's log
    rows = (tmp_path / "run.csv.partial").read_text().splitlines()
    assert len(rows) == 1 + len(info.value.result.log.rows)

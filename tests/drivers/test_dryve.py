"""The dryve D1 driver against three fake D1 Modbus TCP servers on 127.0.0.1.

The fakes run on a virtual clock shared with the driver, so the ramps and waits cost no
wall time; reply timeouts are real socket timeouts (short ones).
"""

from __future__ import annotations

import dataclasses
import threading

import numpy as np
import pytest

from pcmkit.drivers import (
    AxisError,
    DriverError,
    RunAborted,
    SafetyError,
    VirtualClock,
    setpoints_from_arrays,
)
from pcmkit.drivers.dryve import CW_HALT, CW_QUICK_STOP, DryveDriver, encode_request


def _ready(rig, robot, **kwargs):
    drv = rig.driver(robot, **kwargs)
    drv.connect()
    drv.enable()
    drv.home(move_to_home=False)
    return drv


def _cw_writes(fake):
    return [(t, v) for t, index, _sub, v in fake.writes if index == 0x6040]


def test_gateway_telegrams_match_the_manual():
    # read statusword: 0x2B 0x0D, read, index 0x6041, 2 bytes (igus manual example)
    assert encode_request(0x6041, 0, size=2) == bytes(
        [0x0D, 0, 0, 0, 0x60, 0x41, 0, 0, 0, 0, 2])
    # write controlword 0x000F
    assert encode_request(0x6040, 0, size=2, value=0x0F) == bytes(
        [0x0D, 1, 0, 0, 0x60, 0x40, 0, 0, 0, 0, 2, 0x0F, 0x00])


def test_full_run_reaches_every_setpoint(make_rig, robot, smooth, check_writes, tmp_path):
    rig = make_rig()
    sp = smooth(robot, duration=3.0, rate=50.0)
    with _ready(rig, robot) as drv:
        assert drv.homed
        result = drv.run(sp, log=tmp_path / "run.csv")
        final = drv.positions()
    assert result.completed
    assert result.commanded == sp.n_setpoints
    # one controller set-point per row for every axis (the approach, then rows 1..n-1); each
    # target is a row of the table (look-ahead along the path), in order, the last one last
    for fake, cal, column in zip(rig.fakes, rig.hardware.axes, sp.rho.T, strict=True):
        sent = np.array([cal.from_counts(target) for _t, target, _v in fake.setpoints])
        run = sent[-sp.n_setpoints:]
        assert np.allclose(run[0], column[0], atol=1.5e-5)
        assert np.min(np.abs(run[:, None] - column[None, :]), axis=1).max() < 1.5e-5
        assert np.all(np.diff(run) * np.sign(column[-1] - column[0]) >= -1.5e-5)
        assert abs(run[-1] - column[-1]) < 1.5e-5
    # ... and reached: each axis was at each set-point at its time, and on the last one
    assert np.all(np.isfinite(result.tracking_error))
    assert result.max_tracking_error < 5e-4
    assert np.all(np.abs(final - sp.rho[-1]) <= 2e-4)
    for fake, cal, x in zip(rig.fakes, rig.hardware.axes, sp.rho[-1], strict=True):
        assert abs(cal.from_counts(fake.pos) - x) <= 2e-4
    counted = check_writes(rig, drv.axes)
    assert counted[(0x607A, 0)] >= 3 * sp.n_setpoints
    # more than 255 requests per connection: the low-byte transaction id echo is handled
    assert min(f.requests for f in rig.fakes) > 300
    text = (tmp_path / "run.csv").read_text().splitlines()
    assert text[0].startswith("t_s,unix_time_s,t_plan_s,setpoint,event,rho_cmd_1_m")
    assert len(text) > sp.n_setpoints


def test_point_to_point_run_stops_at_each_setpoint(make_rig, robot, check_writes):
    rig = make_rig()
    sp = setpoints_from_arrays([0, 2, 4, 6], [[0.3, 0.3, 0.3], [0.35, 0.3, 0.25],
                                              [0.35, 0.4, 0.25], [0.3, 0.3, 0.3]], robot)
    with _ready(rig, robot) as drv:
        result = drv.run(sp, wait_each=True)
    assert result.completed
    assert np.nanmax(np.abs(result.tracking_error)) <= 2e-4
    check_writes(rig, drv.axes)


def test_setpoints_out_of_stroke_are_refused_before_anything_moves(make_rig, robot):
    rig = make_rig()
    rho = np.full((5, 3), 0.3)
    rho[3, 1] = 0.61  # beyond the 0.6 m stroke
    sp = setpoints_from_arrays(np.arange(5.0) * 10, rho, robot)
    with _ready(rig, robot) as drv:
        before = [len(f.writes) for f in rig.fakes]
        with pytest.raises(SafetyError, match=r"set-point 3, column rho_2_m \(guide 2\)"):
            drv.run(sp)
        assert [len(f.writes) for f in rig.fakes] == before  # not one telegram written
        with pytest.raises(SafetyError, match="guide 1"):
            drv.move_to([-0.01, 0.3, 0.3])
        with pytest.raises(SafetyError, match="max_speed"):
            drv.move_to([0.31, 0.3, 0.3], speed=0.2)
        assert [len(f.writes) for f in rig.fakes] == before


def test_too_fast_setpoints_are_refused(make_rig, robot):
    rig = make_rig()
    sp = setpoints_from_arrays([0.0, 0.1, 0.2], [[0.3] * 3, [0.3, 0.315, 0.3], [0.3, 0.33, 0.3]],
                               robot)  # 0.15 m/s > 0.1 m/s
    with _ready(rig, robot) as drv:
        with pytest.raises(SafetyError, match="speed .* exceeds max_speed 0.1"):
            drv.run(sp)


def test_out_of_range_value_never_reaches_the_wire(make_rig, robot):
    """Even a buggy caller that bypasses the base checks cannot write an out-of-range target."""
    rig = make_rig()
    with _ready(rig, robot) as drv:
        before = [len(f.writes) for f in rig.fakes]
        with pytest.raises(SafetyError):
            drv._command(np.array([0.3, 0.7, 0.3]), np.array([0.05, 0.05, 0.05]))
        with pytest.raises(SafetyError):
            drv._command(np.array([0.3, 0.3, 0.3]), np.array([0.05, 0.5, 0.05]))
        assert [len(f.writes) for f in rig.fakes] == before


@pytest.mark.parametrize(
    ("axis", "faults", "kind", "words"),
    [
        (1, {"fault_after_setpoints": 30}, "fault", "fault (statusword 0x"),
        (2, {"drop_after_setpoints": 30}, "connection", "connection"),
        (0, {"slow_after_setpoints": 30}, "timeout", "no reply"),
    ],
    ids=["fault-bit", "dropped-connection", "slow-replies"],
)
def test_a_failing_axis_stops_all_axes(make_rig, robot, smooth, check_writes, fake_module,
                                       axis, faults, kind, words):
    per_axis = [None, None, None]
    per_axis[axis] = fake_module.Faults(**faults)
    rig = make_rig(per_axis)
    sp = smooth(robot, duration=3.0, rate=50.0)
    drv = _ready(rig, robot)
    with pytest.raises(AxisError) as info:
        drv.run(sp)
    exc = info.value
    assert exc.axis == axis
    assert exc.kind == kind
    assert f"axis {axis + 1} (guide {axis + 1})" in str(exc)
    assert words in str(exc)
    assert drv.state == "fault"
    result = exc.result
    assert result is not None and not result.completed
    assert result.commanded < sp.n_setpoints
    # every other axis got a halt and no set-point after it
    for i, fake in enumerate(rig.fakes):
        if i == axis:
            continue
        cws = _cw_writes(fake)
        halts = [t for t, v in cws if v & CW_HALT]
        assert halts, f"axis {i + 1} was not halted"
        assert not [t for t, _target, _v in fake.setpoints if t > halts[-1]]
        assert fake.vel == 0.0 or fake.halted
    if kind == "fault":
        assert "error code 0x8611" in str(exc)
        assert "all axes stopped" in str(exc)
    if kind == "connection":
        assert "could not stop axis 3" in str(exc)
    check_writes(rig, drv.axes)
    drv.disconnect()


def test_stop_from_another_thread_halts_a_run(make_rig, robot, smooth, check_writes):
    rig = make_rig()
    sp = smooth(robot, duration=3.0, rate=50.0)
    drv = _ready(rig, robot)
    progress = []

    def on_progress(k, n, reported):
        progress.append(k)
        if k == 20:
            threading.Thread(target=drv.stop).start()

    with pytest.raises(RunAborted) as info:
        drv.run(sp, on_progress=on_progress)
    assert info.value.result.commanded < sp.n_setpoints
    assert drv.state == "enabled"  # a stop is not a fault: the next command moves again
    for fake in rig.fakes:
        assert any(v & CW_HALT for _t, v in _cw_writes(fake))
    drv.move_to([0.3, 0.3, 0.3])
    assert np.allclose(drv.positions(), 0.3, atol=2e-4)
    check_writes(rig, drv.axes)
    drv.disconnect()


def test_emergency_stop_then_enable_again(make_rig, robot):
    rig = make_rig()
    drv = _ready(rig, robot)
    drv.move_to([0.35, 0.3, 0.3], wait=False)
    drv.emergency_stop()
    assert drv.state == "stopped"
    for fake in rig.fakes:
        assert _cw_writes(fake)[-1][1] == CW_QUICK_STOP
    with pytest.raises(DriverError, match="call enable"):
        drv.move_to([0.3, 0.3, 0.3])
    drv.enable()
    drv.move_to([0.3, 0.3, 0.3])
    assert np.allclose(drv.positions(), 0.3, atol=2e-4)
    drv.disconnect()


def test_enable_refuses_a_faulted_controller_unless_asked(make_rig, robot, fake_module):
    rig = make_rig([None, fake_module.Faults(start_in_fault=True), None])
    drv = rig.driver(robot)
    drv.connect()
    with pytest.raises(AxisError, match=r"axis 2 \(guide 2\): fault .*error code 0x7500"):
        drv.enable()
    drv.enable(reset_faults=True)
    assert drv.state == "enabled"
    drv.disconnect()


def test_homing_error_and_calibration_checks(make_rig, robot):
    rig = make_rig(method=1)  # the fakes only know methods 17, 18, 35, 37
    drv = rig.driver(robot)
    drv.connect()
    drv.enable()
    with pytest.raises(AxisError, match="homing error"):
        drv.home()
    assert not drv.homed
    assert drv.state == "fault"
    drv.enable()
    with pytest.raises(DriverError, match=r"not referenced: call home\(\) first"):
        drv.move_to([0.3, 0.3, 0.3])
    drv.disconnect()


def test_feed_constant_mismatch_is_refused_at_connect(make_rig, robot):
    rig = make_rig(feed=(7000, 1))
    drv = rig.driver(robot)
    with pytest.raises(AxisError, match="feed constant 0x6092 is \\[7000, 1\\]"):
        drv.connect()
    assert drv.state == "disconnected"


def test_connection_refused(make_rig, robot):
    rig = make_rig()
    rig.fakes[2].stop()
    drv = rig.driver(robot)
    with pytest.raises(AxisError, match=r"axis 3 \(guide 3\): cannot connect") as info:
        drv.connect()
    assert info.value.kind == "connection"


def test_homing_moves_to_the_switch_and_references(make_rig, robot):
    rig = make_rig()
    drv = _ready(rig, robot)
    # after homing the controllers read 0 at the switch: the calibration maps it to the inputs
    expected = [cal.from_counts(0) for cal in rig.hardware.axes]
    assert np.allclose(drv.positions(), expected, atol=1e-9)
    drv.move_to(robot.home_inputs)
    assert np.allclose(drv.positions(), robot.home_inputs, atol=2e-4)
    drv.disconnect()


def test_design_without_max_speed_is_refused_for_hardware(make_rig, robot):
    design = robot.design
    slow = dataclasses.replace(
        design, actuators=tuple(dataclasses.replace(a, max_speed=None) for a in design.actuators))
    rig = make_rig()
    with pytest.raises(SafetyError, match="gives no max_speed"):
        DryveDriver(slow, rig.hardware)
    axes = tuple(dataclasses.replace(a, max_speed=0.05) for a in rig.hardware.axes)
    drv = DryveDriver(slow, dataclasses.replace(rig.hardware, axes=axes))
    assert [a.max_speed for a in drv.axes] == [0.05] * 3


def test_hosts_must_match_the_axes(make_rig, robot):
    rig = make_rig()
    with pytest.raises(ValueError, match="2 hosts given for 3 axes"):
        DryveDriver(robot, rig.hardware, hosts=rig.hosts[:2])


def test_stop_during_homing(make_rig, robot):
    class TriggerClock(VirtualClock):
        """Calls ``action`` (once, in its own thread) when virtual time passes ``at``."""

        at = float("inf")
        action = None

        def sleep(self, dt):
            super().sleep(dt)
            if self.now() >= self.at and self.action is not None:
                action, self.action = self.action, None
                threading.Thread(target=action).start()

    clock = TriggerClock()
    rig = make_rig(clock=clock)
    drv = rig.driver(robot)
    drv.connect()
    drv.enable()
    clock.at, clock.action = clock.now() + 0.2, drv.stop  # the search takes 0.6 s
    with pytest.raises(RunAborted, match="homing stopped on request"):
        drv.home(timeout_s=1e6)
    assert not drv.homed
    for fake in rig.fakes:
        assert any(v & CW_HALT for _t, v in _cw_writes(fake))
    drv.disconnect()

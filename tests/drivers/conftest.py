"""Fixtures for the driver tests: fake dryve D1 rigs on 127.0.0.1 and set-point helpers."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

import pcmkit
from pcmkit.drivers import VirtualClock, setpoints_from_arrays
from pcmkit.hardware import loads_hardware

_spec = importlib.util.spec_from_file_location("pcmkit_tests_fake_d1",
                                               Path(__file__).with_name("fake_d1.py"))
fake_d1 = importlib.util.module_from_spec(_spec)
sys.modules[_spec.name] = fake_d1
_spec.loader.exec_module(fake_d1)

UNITS_PER_METRE = 100000.0  # the fakes' position unit: 0.01 mm
RIG_TOML = """
design = "keops-delta"
timeout_s = {timeout}
poll_interval_s = 0.02
ack_timeout_s = 2.0
write_software_limits = true

[axis_defaults]
units_per_metre = 100000.0
homing_method = {method}
homing_speed = 0.05
feed_constant = [6000, 1]
position_window = 0.0002

[[axes]]
name = "guide 1"
[[axes]]
name = "guide 2"
direction = -1
zero_offset = 0.6
[[axes]]
name = "guide 3"
zero_offset = 0.01
"""


@pytest.fixture(scope="session")
def robot():
    return pcmkit.load_design("keops-delta")


@pytest.fixture
def fake_module():
    return fake_d1


def smooth_setpoints(robot, duration=2.0, rate=50.0, amplitude=(0.12, -0.08, 0.05),
                     start=0.3):
    """A rest-to-rest cosine blend on every axis (within keops-delta's limits)."""
    t = np.linspace(0.0, duration, int(round(duration * rate)) + 1)
    s = 0.5 - 0.5 * np.cos(np.pi * t / duration)
    rho = np.column_stack([start + a * s for a in amplitude])
    return setpoints_from_arrays(t, rho, robot)


class Rig:
    """Three fake D1 controllers and the hardware config that points at them."""

    def __init__(self, clock, faults=None, *, timeout=2.0, method=17, **fake_kwargs):
        faults = faults or [None, None, None]
        self.clock = clock
        self.fakes = [
            fake_d1.FakeD1(name=f"axis{i + 1}", clock=clock,
                           faults=faults[i] or fake_d1.Faults(), **fake_kwargs).start()
            for i in range(3)
        ]
        self.hardware = loads_hardware(RIG_TOML.format(timeout=timeout, method=method),
                                       "rig.toml").with_hosts(self.hosts)
        self.drivers = []

    @property
    def hosts(self):
        return [f.address for f in self.fakes]

    def driver(self, robot, **kwargs):
        from pcmkit.drivers.dryve import DryveDriver

        drv = DryveDriver(robot, self.hardware, clock=self.clock, **kwargs)
        self.drivers.append(drv)
        return drv

    def close(self):
        for d in self.drivers:
            try:
                d.disconnect()
            except Exception:  # noqa: BLE001 - teardown
                pass
        for f in self.fakes:
            f.stop()


@pytest.fixture
def make_rig():
    rigs = []

    def make(faults=None, clock=None, **kwargs):
        rig = Rig(clock or VirtualClock(), faults, **kwargs)
        rigs.append(rig)
        return rig

    yield make
    for rig in rigs:
        rig.close()


@pytest.fixture
def smooth():
    return smooth_setpoints


def check_writes(rig, axes):
    """Assert that no recorded write of any fake is outside the axes' limits; return counts."""
    upm = UNITS_PER_METRE
    counted = {}
    for i, (fake, ax, cal) in enumerate(zip(rig.fakes, axes, rig.hardware.axes, strict=True)):
        assert not fake.rejected, f"axis {i + 1}: telegrams rejected: {fake.rejected}"
        vmax = round(ax.max_speed * upm)
        amax = round(ax.max_acceleration * upm)
        for _t, index, sub, value in fake.writes:
            counted[(index, sub)] = counted.get((index, sub), 0) + 1
            if index == 0x607A or (index == 0x607B and sub in (1, 2)):
                x = cal.from_counts(value)
                assert ax.lower - 1e-9 <= x <= ax.upper + 1e-9, (i, hex(index), value, x)
            elif index in (0x6081, 0x6099):
                assert 0 < value <= vmax, (i, hex(index), value)
            elif index in (0x6083, 0x6084, 0x609A):
                assert 0 < value <= amax, (i, hex(index), value)
        # every set-point the fake accepted was in range too (what the axis was told to do)
        for _t, target, velocity in fake.setpoints:
            assert ax.lower - 1e-9 <= cal.from_counts(target) <= ax.upper + 1e-9
            assert 0 < velocity <= vmax
    return counted


@pytest.fixture(name="check_writes")
def _check_writes_fixture():
    return check_writes

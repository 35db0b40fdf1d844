"""The GUI's dryve D1 driver in a real browser, against three fake D1 controllers.

The fakes (``tests/drivers/fake_d1.py``, imported by path) are Modbus TCP servers on
127.0.0.1 in this process, on the wall clock; the GUI server (a subprocess, see conftest.py)
connects to them like to a rig. No timed assertions: every wait is for a state of the page,
and the checks read the fakes' recorded writes afterwards.
"""

from __future__ import annotations

import importlib.util
import pathlib
import socket
import sys

import numpy as np
import pytest

WAIT = 60_000

_FAKE = pathlib.Path(__file__).resolve().parents[1] / "drivers" / "fake_d1.py"
_NAME = "pcmkit_tests_fake_d1"  # the name tests/drivers/conftest.py registers it under
if _NAME in sys.modules:
    fake_d1 = sys.modules[_NAME]
else:
    _spec = importlib.util.spec_from_file_location(_NAME, _FAKE)
    fake_d1 = importlib.util.module_from_spec(_spec)
    sys.modules[_NAME] = fake_d1
    _spec.loader.exec_module(fake_d1)

# homing method 35 takes the current position as the reference: the fakes start at counts 0,
# i.e. rho = zero_offset = 0.3 m, keops-delta's home inputs
HW = """
design = "keops-delta"
timeout_s = 2.0
ack_timeout_s = 2.0
poll_interval_s = 0.02
write_software_limits = true
[axis_defaults]
units_per_metre = 100000.0
homing_method = 35
zero_offset = 0.3
feed_constant = [6000, 1]
{axes}
"""


def _wait_text(page, selector: str, pattern: str) -> str:
    page.wait_for_function(
        "([sel, pat]) => { const e = document.querySelector(sel);"
        " return e && new RegExp(pat).test(e.innerText); }", arg=[selector, pattern],
        timeout=WAIT)
    return page.inner_text(selector)


def _hardware(tmp_path, name, hosts=None, extra=("", "", "")):
    axes = []
    for i, more in enumerate(extra):
        host = f'host = "{hosts[i]}"\n' if hosts else ""
        axes.append(f'[[axes]]\nname = "guide {i + 1}"\n{host}{more}')
    path = tmp_path / name
    path.write_text(HW.format(axes="\n".join(axes)))
    return path


@pytest.fixture
def fakes():
    from pcmkit.drivers import RealClock

    started = []

    def start(**kwargs):
        rig = [fake_d1.FakeD1(name=f"axis{i + 1}", clock=RealClock(), start_counts=0,
                              **kwargs).start() for i in range(3)]
        started.extend(rig)
        return rig

    yield start
    for f in started:
        f.stop()


def _closed_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]  # closed when the block ends: nothing listens there


def _targets(fake, since=0):
    return [v for _t, index, _sub, v in fake.writes[since:] if index == 0x607A]


def _check_writes(rig, path, since=None):
    """No recorded write of any fake outside the limits of the hardware file at `path`."""
    import pcmkit
    from pcmkit.drivers import axis_limits
    from pcmkit.hardware import load_hardware

    hw = load_hardware(path)
    axes = axis_limits(pcmkit.load_design("keops-delta"), hw)
    for i, (fake, ax, cal) in enumerate(zip(rig, axes, hw.axes, strict=True)):
        assert not fake.rejected, (i, fake.rejected)
        vmax = round(cal.rate_to_counts(ax.max_speed))
        amax = round(cal.rate_to_counts(ax.max_acceleration))
        for _t, index, sub, value in fake.writes[(since or [0] * 3)[i]:]:
            if index == 0x607A or (index == 0x607B and sub in (1, 2)):
                assert ax.lower - 1e-9 <= cal.from_counts(value) <= ax.upper + 1e-9, (
                    i, hex(index), value)
            elif index in (0x6081, 0x6099):
                assert 0 < value <= vmax, (i, hex(index), value)
            elif index in (0x6083, 0x6084, 0x6085, 0x609A):
                assert 0 < value <= amax, (i, hex(index), value)
    return hw


def _download_setpoints(page, tmp_path):
    with page.expect_download() as dl:
        page.click("#dl-traj-btn")
    path = tmp_path / "setpoints.csv"
    dl.value.save_as(path)
    data = np.genfromtxt(path, delimiter=",", names=True)
    return np.column_stack([data[f"rho_{i}_m"] for i in (1, 2, 3)])


def test_dryve_connect_home_refuse_and_run(page, fakes, tmp_path, artifacts):
    rig = fakes()
    hosts = [f.address for f in rig]
    page.check("#drv-kind input[value=dryve]")
    page.wait_for_selector("#drv-hosts", state="visible")
    page.fill("#traj-rate", "10")
    page.click("#traj-solve")
    _wait_text(page, "#traj-msg", "set-points")
    rho = _download_setpoints(page, tmp_path)
    assert np.ptp(rho[:, 0]) > 0.004  # guide 1 moves more than the narrow range below

    # 1. a file whose guide 1 range is too narrow for the trajectory: the run is refused
    # before anything moves (hosts from the field)
    narrow = _hardware(tmp_path, "narrow.toml", extra=("limits = [0.298, 0.302]\n", "", ""))
    page.set_input_files("#drv-hw-upload input[type=file]", str(narrow))
    msg = _wait_text(page, "#drv-hw-msg", "narrow.toml: 3 axes|not loaded")
    assert "limits [298.0, 302.0] mm" in msg, msg
    page.fill("#drv-hosts", ", ".join(hosts))
    page.click("#drv-connect")
    status = _wait_text(page, "#drv-status", r"connected \(|failed")
    assert f"connected (dryve D1, narrow.toml: {hosts[0]}" in status, status
    page.click("#drv-home")
    _wait_text(page, "#drv-status", "^homed|aborted")
    assert page.inner_text("#drv-status").startswith("homed")
    before = [len(f.writes) for f in rig]
    page.click("#drv-run")
    status = _wait_text(page, "#drv-status", "refused|running|failed")
    assert "run refused: trajectory: set-point" in status, status
    assert "rho_1_m (guide 1)" in status and "[0.298, 0.302] m" in status, status
    assert "nothing was sent" in status
    assert [len(f.writes) for f in rig] == before  # not one telegram written
    _check_writes(rig, narrow)
    page.screenshot(path=str(artifacts / "dryve_refused.png"))

    # 2. the rig's file (hosts in the file, the field empty): reconnect, home, run
    good = _hardware(tmp_path, "rig.toml", hosts=hosts)
    page.set_input_files("#drv-hw-upload input[type=file]", str(good))
    _wait_text(page, "#drv-hw-msg", "rig.toml: 3 axes")
    page.fill("#drv-hosts", "")
    page.click("#drv-connect")
    _wait_text(page, "#drv-status", "connected .dryve D1, rig.toml")
    page.click("#drv-home")
    _wait_text(page, "#drv-status", "^homed|aborted")
    start = [len(f.writes) for f in rig]
    n_sp = [len(f.setpoints) for f in rig]
    page.click("#drv-run")
    status = _wait_text(page, "#drv-status", "run completed|run not completed|aborted|"
                        "refused|failed")
    assert f"run completed: {len(rho)} of {len(rho)} set-points" in status, status
    assert "max tracking error per axis" in status
    page.screenshot(path=str(artifacts / "dryve_run.png"))

    hw = _check_writes(rig, good)
    _check_writes(rig, good, since=start)
    for i, (fake, cal) in enumerate(zip(rig, hw.axes, strict=True)):
        column = rho[:, i]
        sent = np.array([cal.from_counts(v) for v in _targets(fake, start[i])])
        # every target the axis was given is a row of the table; the approach went to row 0,
        # the last target is the last row; one accepted set-point per row
        assert len(fake.setpoints) - n_sp[i] == len(rho)
        assert np.min(np.abs(sent[:, None] - column[None, :]), axis=1).max() < 1.5e-5
        assert abs(sent[0] - column[0]) < 1.5e-5 and abs(sent[-1] - column[-1]) < 1.5e-5
        # ... and reached: the axis stands at the last set-point (within its window)
        assert abs(cal.from_counts(fake.pos) - column[-1]) <= cal.position_window

    # stop from the page: a second run is aborted and says so
    page.click("#drv-run")
    _wait_text(page, "#drv-status", "running")
    page.click("#drv-stop")
    status = _wait_text(page, "#drv-status", "aborted|run completed")
    assert "aborted" in status and "stop" in status.lower(), status
    _check_writes(rig, good)
    assert not page.errors


def test_dryve_connect_failures_are_shown(page, fakes, tmp_path, artifacts):
    page.check("#drv-kind input[value=dryve]")
    page.wait_for_selector("#drv-hosts", state="visible")
    page.click("#drv-connect")
    _wait_text(page, "#drv-status", "upload a hardware TOML file first")

    # a bad hardware file: its errors, by field
    bad = tmp_path / "bad.toml"
    bad.write_text("[[axes]]\nunits_per_metre = 1e5\nhoming_method = 35\ndirection = 3\n")
    page.set_input_files("#drv-hw-upload input[type=file]", str(bad))
    msg = _wait_text(page, "#drv-hw-msg", "not loaded")
    assert "bad.toml: axes[0].direction: must be one of 1 or -1, got 3" in msg, msg
    page.click("#drv-connect")
    _wait_text(page, "#drv-status", "upload a hardware TOML file first")

    # a closed port: the connection error names the axis and the address
    port = _closed_port()
    closed = _hardware(tmp_path, "closed.toml", hosts=[f"127.0.0.1:{port}"] * 3)
    page.set_input_files("#drv-hw-upload input[type=file]", str(closed))
    _wait_text(page, "#drv-hw-msg", "closed.toml: 3 axes")
    page.click("#drv-connect")
    status = _wait_text(page, "#drv-status", "cannot connect|connected \\(")
    assert status.startswith("connect failed: "), status
    assert f"cannot connect to 127.0.0.1:{port}" in status, status
    assert "axis 1 (guide 1)" in status
    page.screenshot(path=str(artifacts / "dryve_connect_failed.png"))

    # a wrong number of hosts, a bad port
    page.fill("#drv-hosts", "127.0.0.1, 127.0.0.2")
    page.click("#drv-connect")
    _wait_text(page, "#drv-status", "expected 3 addresses")
    page.fill("#drv-hosts", "127.0.0.1:99999 127.0.0.1 127.0.0.1")
    page.click("#drv-connect")
    _wait_text(page, "#drv-status", "address of axis 1: bad port")

    # controllers whose feed constant is not the file's: refused at connect
    rig = fakes(feed=(5000, 1))
    page.fill("#drv-hosts", ",".join(f.address for f in rig))
    page.click("#drv-connect")
    status = _wait_text(page, "#drv-status", "feed constant|cannot connect|connected \\(")
    assert "feed constant 0x6092 is [5000, 1]" in status, status
    assert all(not _targets(f) for f in rig)  # nothing was commanded

    # the server still serves: home says connect first, the simulator connects
    page.click("#drv-home")
    _wait_text(page, "#drv-status", "connect first")
    page.check("#drv-kind input[value=sim]")
    page.wait_for_selector("#drv-hosts", state="hidden")
    page.click("#drv-connect")
    _wait_text(page, "#drv-status", r"connected \(simulator\)")
    assert not page.errors

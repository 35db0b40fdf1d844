"""Drive a robot's actuators: a simulator and the igus dryve D1 controllers.

One interface (:class:`Driver`) with two implementations, :class:`SimDriver` (in-process,
the default) and :class:`DryveDriver` (three dryve D1 controllers over Modbus TCP, on the
standard library's sockets). The safety rules live in the base
class and hold for both: no target outside the stroke, no speed above max_speed, a
set-point table is checked whole before anything moves, and a fault, timeout or lost
connection on any axis stops all axes and says which axis and why. See ``docs/hardware.md``.

For a GUI: build a driver with :func:`open_driver`, call ``connect()``, ``enable()``,
``home()`` and ``run(setpoints, on_progress=...)`` from a worker thread, and ``stop()`` or
``emergency_stop()`` from the GUI thread (both are thread-safe); ``positions()`` reads the
axes at any time.

Examples
--------
>>> import pcmkit
>>> from pcmkit.drivers import open_driver
>>> robot = pcmkit.load_design("keops-delta")
>>> with open_driver("sim", robot) as drv:
...     drv.enable(); drv.home()
...     drv.positions().tolist()
[0.3, 0.3, 0.3]
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from .base import (
    DEFAULT_MAX_LAG_S,
    AxisError,
    AxisLimits,
    Clock,
    Driver,
    DriverError,
    RealClock,
    RunAborted,
    RunLog,
    RunResult,
    SafetyError,
    VirtualClock,
    axis_limits,
    check_setpoints,
    default_tracking_limit,
    partial_log_path,
)
from .setpoints import (
    SetPointError,
    SetPoints,
    parse_setpoints,
    read_setpoints,
    setpoints_from_arrays,
)
from .sim import SimDriver

if TYPE_CHECKING:
    from ..hardware import HardwareConfig

__all__ = [
    "DEFAULT_MAX_LAG_S",
    "DRIVERS",
    "AxisError",
    "AxisLimits",
    "Clock",
    "Driver",
    "DriverError",
    "DryveDriver",
    "RealClock",
    "RunAborted",
    "RunLog",
    "RunResult",
    "SafetyError",
    "SetPointError",
    "SetPoints",
    "SimDriver",
    "VirtualClock",
    "axis_limits",
    "check_setpoints",
    "default_tracking_limit",
    "open_driver",
    "parse_setpoints",
    "partial_log_path",
    "read_setpoints",
    "setpoints_from_arrays",
]

#: Driver names accepted by :func:`open_driver` and ``pcmkit run --driver``.
DRIVERS = ("sim", "dryve")


def __getattr__(name: str) -> Any:
    # the dryve module loads only when asked for: most sessions drive the simulator
    if name == "DryveDriver":
        from .dryve import DryveDriver

        return DryveDriver
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def open_driver(
    kind: str,
    robot: Any,
    hardware: HardwareConfig | None = None,
    *,
    hosts: Sequence[str] | None = None,
    **options: Any,
) -> Driver:
    """Build a driver by name (not yet connected).

    Parameters
    ----------
    kind : {"sim", "dryve"}
    robot : Robot or Design
    hardware : HardwareConfig, optional
        Calibration and limits; required for ``"dryve"``.
    hosts : sequence of str, optional
        Controller addresses, one per axis (``"dryve"``; overrides the hardware file's).
    **options
        Passed to the driver's constructor.

    Returns
    -------
    Driver

    Raises
    ------
    ValueError
        An unknown kind, or ``"dryve"`` without a hardware file.
    """
    if kind == "sim":
        return SimDriver(robot, hardware, **options)
    if kind == "dryve":
        from .dryve import DryveDriver

        if hardware is None:
            raise ValueError("the dryve driver needs a hardware file (calibration of the axes)")
        return DryveDriver(robot, hardware, hosts=hosts, **options)
    raise ValueError(f"unknown driver {kind!r}: choose from {', '.join(DRIVERS)}")

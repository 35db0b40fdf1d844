"""An in-process simulated robot: the default driver, and the stand-in when there is no rig.

Each axis is a point that moves to its commanded target along a trapezoidal profile: it
accelerates and decelerates at the axis's ``max_acceleration`` and never goes faster than
the commanded speed (at most ``max_speed``), like a controller in profile-position mode. It
obeys the same interface and the same safety checks as the hardware drivers (they live in
:class:`~pcmkit.drivers.base.Driver`).

By default the simulation runs on a :class:`~pcmkit.drivers.VirtualClock`: waiting costs no
time, so a 10 s trajectory runs in a fraction of a second. ``realtime=True`` runs it on the
wall clock, paced like a hardware run (``pcmkit run --realtime``, a GUI, dry runs); with a
hardware file it also polls at the file's ``poll_interval_s``.

Examples
--------
>>> import pcmkit
>>> from pcmkit.drivers import SimDriver, setpoints_from_arrays
>>> robot = pcmkit.load_design("keops-delta")
>>> sp = setpoints_from_arrays([0, 1, 2], [[0.3, 0.3, 0.3], [0.33, 0.3, 0.27], [0.35, 0.3, 0.25]],
...                            robot)
>>> with SimDriver(robot) as drv:
...     drv.enable(); drv.home()
...     result = drv.run(sp)
>>> result.completed, bool(result.max_tracking_error < 0.01)
(True, True)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .base import (
    AxisError,
    AxisLimits,
    Clock,
    Driver,
    DriverError,
    RealClock,
    VirtualClock,
    axis_limits,
)

if TYPE_CHECKING:
    from ..hardware import HardwareConfig

__all__ = ["SIM_DEFAULT_ACCELERATION", "SIM_DEFAULT_SPEED", "SimDriver"]

#: Speed limit of an axis whose design and hardware file give none (sim only), per unit.
SIM_DEFAULT_SPEED = {"m": 0.1, "rad": 1.0}
#: Acceleration limit likewise.
SIM_DEFAULT_ACCELERATION = {"m": 1.0, "rad": 10.0}
_STEP = 1e-3  # s, integration step of the axis model


class _SimAxis:
    """One simulated axis: position, velocity, and a target reached along a trapezoid."""

    def __init__(self, limits: AxisLimits, position: float) -> None:
        self.limits = limits
        self.pos = float(position)
        self.vel = 0.0
        self.target = float(position)
        self.speed = limits.max_speed
        self.acc = limits.max_acceleration
        self.fault: str | None = None
        self.lost: str | None = None
        self.peak_speed = 0.0
        self.peak_acceleration = 0.0

    def command(self, target: float, speed: float) -> None:
        self.target = float(target)
        self.speed = float(speed)

    def halt(self) -> None:
        """Decelerate to rest at once (the target becomes the stopping point)."""
        stop = self.vel * abs(self.vel) / (2.0 * self.acc)
        self.target = self.pos + stop

    @property
    def at_rest_on_target(self) -> bool:
        return self.vel == 0.0 and self.pos == self.target

    def advance(self, dt: float) -> None:
        if self.fault is not None:
            self.vel = 0.0
            return
        a = self.acc
        while dt > 0.0 and not self.at_rest_on_target:
            h = min(dt, _STEP)
            dt -= h
            err = self.target - self.pos
            if abs(err) <= 0.5 * a * h * h and abs(self.vel) <= a * h:
                self.pos, self.vel = self.target, 0.0
                break
            v_stop = math.sqrt(max(2.0 * a * (abs(err) - 0.5 * a * h * h), 0.0))
            v_des = math.copysign(min(self.speed, v_stop), err)
            dv = max(-a * h, min(a * h, v_des - self.vel))
            self.peak_acceleration = max(self.peak_acceleration, abs(dv) / h)
            v_new = self.vel + dv
            self.pos += 0.5 * (self.vel + v_new) * h
            self.vel = v_new
            self.peak_speed = max(self.peak_speed, abs(v_new))


class SimDriver(Driver):
    """A simulated robot with the design's speed and acceleration limits.

    Parameters
    ----------
    robot : Robot or Design
    hardware : HardwareConfig, optional
        Only its limits are used (``limits``, ``max_speed``, ``max_acceleration``,
        ``position_window``), so a run can be rehearsed with the rig's limits.
    realtime : bool
        Run on the wall clock instead of a virtual one.
    clock : Clock, optional
        Overrides ``realtime``.
    initial : array_like, optional
        Starting positions (default: the robot's home inputs, ``AxisLimits.home``: those of
        the design, or of its home pose).
    poll_interval_s : float, optional
        Polling interval while waiting (default: the hardware file's, else 0.02 s).
    position_window : float or sequence of float
        ``|position - target|`` accepted as reached (default 1e-6).

    Attributes
    ----------
    peak_speed, peak_acceleration : ndarray
        Largest speed and acceleration each simulated axis reached so far (checks).

    Examples
    --------
    >>> import pcmkit
    >>> from pcmkit.drivers import SafetyError
    >>> drv = SimDriver(pcmkit.load_design("keops-delta"))
    >>> drv.connect(); drv.enable(); drv.home()
    >>> try:
    ...     drv.move_to([0.7, 0.3, 0.3])
    ... except SafetyError as exc:
    ...     print(exc)
    axis 1 (guide 1): target 0.7 m is outside the allowed range [0, 0.6] m
    >>> drv.disconnect()
    """

    kind = "sim"

    def __init__(
        self,
        robot: Any,
        hardware: HardwareConfig | None = None,
        *,
        realtime: bool = False,
        clock: Clock | None = None,
        initial: ArrayLike | None = None,
        poll_interval_s: float | None = None,
        position_window: float | Sequence[float] | None = None,
    ) -> None:
        axes = axis_limits(robot, hardware, default_speed=SIM_DEFAULT_SPEED,
                           default_acceleration=SIM_DEFAULT_ACCELERATION)
        if clock is None:
            clock = RealClock() if realtime else VirtualClock()
        if position_window is None:
            if hardware is not None:
                position_window = [a.position_window for a in hardware.axes]
            else:
                position_window = 1e-6
        window = np.broadcast_to(np.asarray(position_window, dtype=float), (len(axes),))
        if poll_interval_s is None:
            poll_interval_s = hardware.poll_interval_s if hardware is not None else 0.02
        super().__init__(robot, axes, clock=clock, poll_interval_s=poll_interval_s,
                         position_window=window)
        start = (np.array([a.home for a in axes]) if initial is None
                 else np.asarray(initial, dtype=float).reshape(-1))
        if start.size != len(axes):
            raise ValueError(f"initial: expected {len(axes)} positions, got {start.size}")
        self._initial = start
        self._sim = [_SimAxis(ax, x) for ax, x in zip(axes, start, strict=True)]
        self._t_last = self.clock.now()

    # ----- simulation helpers ---------------------------------------------------------------

    @property
    def peak_speed(self) -> NDArray[np.float64]:
        return np.array([s.peak_speed for s in self._sim])

    @property
    def peak_acceleration(self) -> NDArray[np.float64]:
        return np.array([s.peak_acceleration for s in self._sim])

    def inject_fault(self, axis: int, reason: str = "simulated fault") -> None:
        """Put an axis into a fault state (it stops); the next poll reports it."""
        self._advance()
        self._sim[axis].fault = reason

    def inject_connection_loss(self, axis: int, reason: str = "simulated connection loss"
                               ) -> None:
        """Make an axis unreachable: every later access to it fails."""
        self._advance()
        self._sim[axis].lost = reason

    def _advance(self) -> None:
        now = self.clock.now()
        dt = now - self._t_last
        self._t_last = now
        if dt > 0.0:
            for s in self._sim:
                s.advance(dt)

    def _reach(self, i: int) -> _SimAxis:
        s = self._sim[i]
        if s.lost is not None:
            raise AxisError(s.lost, axis=i, axis_name=self.axes[i].name, kind="connection")
        return s

    # ----- primitives -----------------------------------------------------------------------

    def _connect(self) -> None:
        self._t_last = self.clock.now()

    def _disconnect(self) -> None:
        pass

    def _enable(self, reset_faults: bool) -> None:
        self._advance()
        for i, s in enumerate(self._sim):
            self._reach(i)
            if s.fault is not None:
                if not reset_faults:
                    raise AxisError(f"in fault ({s.fault}): clear the cause, then "
                                    "enable(reset_faults=True)", axis=i,
                                    axis_name=self.axes[i].name, kind="fault")
                s.fault = None
            s.target, s.vel = s.pos, 0.0

    def _home_axes(self, timeout_s: float | None) -> None:
        self._advance()
        for i in range(len(self._sim)):
            self._reach(i)  # the simulation knows its positions: referencing is immediate

    def _command(self, targets: NDArray[np.float64], speeds: NDArray[np.float64]) -> None:
        self._advance()
        for i in range(len(self._sim)):
            self._reach(i)
        for s, x, v in zip(self._sim, targets, speeds, strict=True):
            s.command(float(x), float(v))

    def _read_positions(self) -> NDArray[np.float64]:
        self._advance()
        return np.array([self._reach(i).pos for i in range(len(self._sim))])

    def _check_health(self) -> None:
        self._advance()
        for i, s in enumerate(self._sim):
            self._reach(i)
            if s.fault is not None:
                raise AxisError(f"fault: {s.fault}", axis=i, axis_name=self.axes[i].name,
                                kind="fault")

    def _axis_reached(self) -> bool:
        self._advance()
        return all(s.at_rest_on_target for s in self._sim)

    def _halt(self) -> list[DriverError]:
        self._advance()
        errors: list[DriverError] = []
        for i in range(len(self._sim)):
            try:
                self._reach(i).halt()
            except DriverError as exc:
                errors.append(exc)
        return errors

    def _quick_stop(self) -> list[DriverError]:
        return self._halt()

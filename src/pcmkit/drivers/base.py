"""The motor-driver interface shared by the simulator and the dryve D1 driver.

A :class:`Driver` moves the actuators of one robot. Every implementation has the same life
cycle and the same safety rules, because the rules live here and not in the implementations:

``connect() -> enable() -> home() -> move_to(...) / run(setpoints) -> stop() -> disconnect()``

(or ``with driver: ...``, which connects on entry, stops the axes if the block raised, and
disconnects on exit).

Safety rules (enforced by :meth:`Driver._send`, the only path to the actuators):

* a target outside an axis's limits (the design's stroke, narrowed by the hardware file) is
  never sent;
* a speed above the axis's ``max_speed`` is never sent; the acceleration given to the
  controller is the axis's ``max_acceleration``;
* :meth:`Driver.run` checks the whole set-point table (stroke, ``|drho|/dt`` and the
  acceleration between consecutive set-points) before anything moves, and refuses it with a
  :class:`SafetyError` naming the set-point, the column and the limit;
* a fault, a timeout or a lost connection on any axis stops all axes and raises an
  :class:`AxisError` that says which axis and why.

Axes are numbered from 1 in messages and log columns (``rho_1`` ... ``rho_n``, as in the
set-point files) and from 0 in Python (``AxisError.axis``).

Examples
--------
>>> import pcmkit
>>> from pcmkit.drivers import SimDriver
>>> with SimDriver(pcmkit.load_design("keops-delta")) as drv:
...     drv.enable()
...     drv.home()
...     drv.move_to([0.25, 0.3, 0.35])
...     [round(float(x), 6) for x in drv.positions()]
[0.25, 0.3, 0.35]
"""

from __future__ import annotations

import abc
import csv
import io
import math
import os
import tempfile
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._files import publish
from ..errors import PcmkitError
from .setpoints import SetPoints

if TYPE_CHECKING:
    from ..hardware import HardwareConfig

__all__ = [
    "ACCEL_RTOL",
    "APPROACH_FRACTION",
    "DEFAULT_MAX_LAG_S",
    "LOG_FLUSH_INTERVAL_S",
    "TRACKING_ERROR_STROKE_FRACTION",
    "TRACKING_ERROR_TIME_S",
    "AxisError",
    "AxisLimits",
    "Clock",
    "Driver",
    "DriverError",
    "RealClock",
    "RunAborted",
    "RunLog",
    "RunResult",
    "SPEED_RTOL",
    "SafetyError",
    "VirtualClock",
    "axis_limits",
    "check_setpoints",
    "default_tracking_limit",
    "home_inputs",
    "partial_log_path",
]

#: Relative slack of the speed check |drho|/dt <= max_speed (rounding of the file's numbers;
#: the speed actually sent is clipped to max_speed).
SPEED_RTOL = 1e-6
#: Relative slack of the acceleration check. Second differences amplify the rounding of the
#: file's numbers; the controllers never exceed max_acceleration, which is the ramp they are
#: given. Write the set-points with full precision (``repr``).
ACCEL_RTOL = 1e-3

#: Fraction of each axis's max_speed used by moves that are not part of a trajectory
#: (homing approach, moving to the first set-point) unless a speed is given.
APPROACH_FRACTION = 0.5
#: Smallest commanded speed as a fraction of max_speed (a zero profile speed would freeze an
#: axis that has not quite reached its previous target).
MIN_SPEED_FRACTION = 0.01
#: Relative slack on the speed and acceleration checks (rounding of the set-point times).
LIMIT_RTOL = 1e-9
#: A streamed run log is flushed to the operating system at least this often (run time, s).
LOG_FLUSH_INTERVAL_S = 0.1
#: Default tracking-error limit of an axis: the distance it covers at max_speed in this time
#: (s) ...
TRACKING_ERROR_TIME_S = 0.25
#: ... or this fraction of its stroke, whichever is smaller.
TRACKING_ERROR_STROKE_FRACTION = 0.05
#: Default limit on how far a run may fall behind its plan (s): sending a set-point, or
#: reaching the last one's time, later than this aborts the run.
DEFAULT_MAX_LAG_S = 1.0


# ---------------------------------------------------------------------------------------------
# errors
# ---------------------------------------------------------------------------------------------


class DriverError(PcmkitError, RuntimeError):
    """A driver could not do what it was asked; nothing is retried behind your back.

    Parameters
    ----------
    reason : str
        What went wrong (one line).
    axis : int, optional
        0-based index of the axis concerned, if one is.
    axis_name : str, optional
        Its name (the design's actuator name).
    kind : str
        A short category: ``"refused"``, ``"fault"``, ``"timeout"``, ``"connection"``,
        ``"not_reached"``, ``"state"``, ``"stopped"``, ``"protocol"``, ``"config"``.
    label : bool
        Start the message with ``"axis <i> (<name>): "`` (when an axis is given).

    Attributes
    ----------
    result : RunResult or None
        For an error raised by :meth:`Driver.run`: what was done before it (log rows, errors).

    Examples
    --------
    >>> str(DriverError("fault bit set", axis=1, axis_name="guide 2", kind="fault"))
    'axis 2 (guide 2): fault bit set'
    """

    def __init__(
        self,
        reason: str,
        *,
        axis: int | None = None,
        axis_name: str | None = None,
        kind: str = "state",
        label: bool = True,
    ) -> None:
        self.reason = str(reason)
        self.label = label
        self.axis = axis
        self.axis_name = axis_name
        self.kind = kind
        self.result: RunResult | None = None
        super().__init__(self._text())

    def _text(self) -> str:
        if self.axis is None or not self.label:
            return self.reason
        name = f" ({self.axis_name})" if self.axis_name else ""
        return f"axis {self.axis + 1}{name}: {self.reason}"

    def add_note_text(self, note: str) -> None:
        """Append ``"; note"`` to the message (e.g. what was done to stop the other axes)."""
        self.reason = f"{self.reason}; {note}"
        self.args = (self._text(),)

    def __str__(self) -> str:
        return self._text()


class SafetyError(DriverError):
    """A command or a set-point table was refused before anything moved."""

    def __init__(self, reason: str, **kwargs: Any) -> None:
        kwargs.setdefault("kind", "refused")
        super().__init__(reason, **kwargs)


class AxisError(DriverError):
    """An axis failed (fault, timeout, lost connection, target not reached)."""


class RunAborted(DriverError):
    """A run or move was stopped on request (:meth:`Driver.stop`, Ctrl-C)."""

    def __init__(self, reason: str = "stopped on request", **kwargs: Any) -> None:
        kwargs.setdefault("kind", "stopped")
        super().__init__(reason, **kwargs)


# ---------------------------------------------------------------------------------------------
# clocks
# ---------------------------------------------------------------------------------------------


class Clock(abc.ABC):
    """Time source of a driver: ``now()`` in seconds and ``sleep(dt)``."""

    @abc.abstractmethod
    def now(self) -> float:
        """Current time, s (monotonic)."""

    @abc.abstractmethod
    def sleep(self, dt: float) -> None:
        """Wait ``dt`` seconds (nothing for ``dt <= 0``)."""


class RealClock(Clock):
    """Wall time: :func:`time.monotonic` and :func:`time.sleep`."""

    def now(self) -> float:
        return time.monotonic()

    def sleep(self, dt: float) -> None:
        if dt > 0.0:
            time.sleep(dt)


class VirtualClock(Clock):
    """Simulated time that jumps forward on ``sleep``: runs as fast as the code does.

    Thread-safe, so a simulated controller in another thread can share it.

    Examples
    --------
    >>> c = VirtualClock()
    >>> c.sleep(2.5); c.now()
    2.5
    """

    def __init__(self, start: float = 0.0) -> None:
        self._t = float(start)
        self._lock = threading.Lock()

    def now(self) -> float:
        with self._lock:
            return self._t

    def sleep(self, dt: float) -> None:
        if dt > 0.0:
            with self._lock:
                self._t += float(dt)


# ---------------------------------------------------------------------------------------------
# axis limits
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class AxisLimits:
    """What one axis may do: stroke, speed and acceleration, in the design's input units.

    Parameters
    ----------
    name : str
        The design's actuator name.
    kind : str
        The actuator kind (``"linear_guide"``, ``"rotary_arm"``, ``"rod_feed"``).
    unit : str
        ``"m"`` or ``"rad"``.
    lower, upper : float
        Allowed targets (inclusive).
    max_speed : float
        Largest speed sent to the controller (unit/s), > 0.
    max_acceleration : float
        Acceleration and deceleration given to the controller (unit/s^2), > 0.
    home : float
        The robot's home input: the design's ``home_inputs``, or the inverse kinematics of
        its ``home_position`` (see :func:`home_inputs`), where the solver and the GUI put
        the robot at home.

    Examples
    --------
    >>> ax = AxisLimits("guide 1", "linear_guide", "m", 0.0, 0.6, 0.1, 1.0, 0.3)
    >>> ax.problem(0.7) is None, ax.problem(0.3) is None
    (False, True)
    """

    name: str
    kind: str
    unit: str
    lower: float
    upper: float
    max_speed: float
    max_acceleration: float
    home: float

    def problem(self, target: float) -> str | None:
        """Why ``target`` may not be sent to this axis, or None if it may."""
        x = float(target)
        if not math.isfinite(x):
            return f"target {x!r} is not a finite number"
        if not self.lower <= x <= self.upper:
            return (
                f"target {x:.6g} {self.unit} is outside the allowed range "
                f"[{self.lower:g}, {self.upper:g}] {self.unit}"
            )
        return None

    def speed_problem(self, speed: float) -> str | None:
        """Why ``speed`` may not be sent to this axis, or None if it may."""
        v = float(speed)
        if not math.isfinite(v) or v <= 0.0:
            return f"speed {v!r} {self.unit}/s must be a finite number > 0"
        if v > self.max_speed * (1.0 + LIMIT_RTOL):
            return f"speed {v:.6g} {self.unit}/s exceeds max_speed {self.max_speed:g} {self.unit}/s"
        return None


def home_inputs(robot: Any) -> NDArray[np.float64]:
    """The robot's home inputs: where :meth:`Driver.home` moves after referencing.

    The design's ``home_inputs`` if it gives them; else the inputs of its home pose
    (``home_position``, ``home_orientation``) by inverse kinematics, as
    :attr:`pcmkit.Robot.home_inputs` solves them (a Design is made into a Robot for that).
    The actuators' own ``home`` values are the fallback of the design loader only: a design
    with a home pose is at home at that pose, not at those lengths.

    Parameters
    ----------
    robot : Robot or Design

    Returns
    -------
    ndarray, shape (n_inputs,)

    Examples
    --------
    >>> import pcmkit
    >>> home_inputs(pcmkit.load_design("keops-delta").design).tolist()
    [0.3, 0.3, 0.3]
    >>> sg = pcmkit.load_design("stewart-gough")
    >>> bool(abs(home_inputs(sg) - sg.home_inputs).max() == 0)
    True
    """
    if hasattr(robot, "home_inputs") and hasattr(robot, "design"):
        return np.array(robot.home_inputs, dtype=float)  # a Robot: its memoised solve
    design = robot
    if design.home_inputs is not None:
        return np.array(design.home_inputs, dtype=float)
    from ..robot import Robot

    return np.array(Robot(design).home_inputs, dtype=float)


def axis_limits(
    robot: Any,
    hardware: HardwareConfig | None = None,
    *,
    default_speed: float | dict[str, float] | None = None,
    default_acceleration: float | dict[str, float] | None = None,
) -> tuple[AxisLimits, ...]:
    """The limits of each axis: the design's, narrowed (or completed) by a hardware file.

    Parameters
    ----------
    robot : Robot or Design
    hardware : HardwareConfig, optional
        Per-axis ``limits`` (within the design's), ``max_speed`` and ``max_acceleration``
        (at most the design's; they supply a value the design lacks).
    default_speed, default_acceleration : float or dict, optional
        Used where neither the design nor the hardware file gives a value (the simulator's
        defaults; a dict maps a unit, ``"m"`` or ``"rad"``, to a value). Without one, such an
        axis is refused.

    Returns
    -------
    tuple of AxisLimits

    Raises
    ------
    SafetyError
        An axis has no speed or acceleration limit.
    pcmkit.hardware.HardwareError
        The hardware file does not fit the design.

    Examples
    --------
    >>> import pcmkit
    >>> ax = axis_limits(pcmkit.load_design("keops-delta"))
    >>> ax[0].name, ax[0].lower, ax[0].upper, ax[0].max_speed, ax[0].max_acceleration
    ('guide 1', 0.0, 0.6, 0.1, 1.0)
    """
    design = getattr(robot, "design", robot)
    if hardware is not None:
        hardware.check_design(design)
    units = _input_units(design)
    homes = home_inputs(robot)
    out = []
    for i, act in enumerate(design.actuators):
        unit = units[i]
        lower, upper = float(act.limits[0]), float(act.limits[1])
        vmax = act.max_speed
        amax = act.max_acceleration
        cal = hardware.axes[i] if hardware is not None else None
        if cal is not None:
            if cal.limits is not None:
                lower, upper = float(cal.limits[0]), float(cal.limits[1])
            if cal.max_speed is not None:
                vmax = cal.max_speed if vmax is None else min(vmax, cal.max_speed)
            if cal.max_acceleration is not None:
                amax = (
                    cal.max_acceleration if amax is None else min(amax, cal.max_acceleration)
                )
        if vmax is None:
            vmax = _default_for(default_speed, unit)
        if amax is None:
            amax = _default_for(default_acceleration, unit)
        for what, value in (("max_speed", vmax), ("max_acceleration", amax)):
            if value is None:
                raise SafetyError(
                    f"the design {design.name!r} gives no {what} and the hardware file none:"
                    f" refusing to drive it (add {what} to the actuator or to axes[{i}] of the"
                    " hardware file)",
                    axis=i,
                    axis_name=act.name,
                )
        out.append(
            AxisLimits(
                name=act.name,
                kind=act.kind,
                unit=unit,
                lower=lower,
                upper=upper,
                max_speed=float(vmax),
                max_acceleration=float(amax),
                home=float(homes[i]),
            )
        )
    return tuple(out)


def _default_for(default: float | dict[str, float] | None, unit: str) -> float | None:
    if isinstance(default, dict):
        return default.get(unit)
    return default


def _input_units(design: Any) -> tuple[str, ...]:
    return tuple("rad" if a.kind == "rotary_arm" else "m" for a in design.actuators)


def check_setpoints(setpoints: SetPoints, axes: Sequence[AxisLimits]) -> None:
    """Refuse a set-point table that would exceed a limit of an axis (before anything moves).

    Checks, for every row and axis: the target lies within the axis's limits; the speed
    ``|rho_k - rho_{k-1}| / (t_k - t_{k-1})`` is at most max_speed; the acceleration between
    consecutive segments (their mean speeds, placed at the segment midpoints, with rest at
    the first and last row: a run starts and ends at rest) is at most max_acceleration.

    Parameters
    ----------
    setpoints : SetPoints
    axes : sequence of AxisLimits
        From :func:`pcmkit.drivers.axis_limits` or a driver's ``axes``.

    Raises
    ------
    SafetyError
        One line naming the row (file line), the column and the limit.

    Examples
    --------
    >>> from pcmkit.drivers import AxisLimits
    >>> ax = [AxisLimits("guide 1", "linear_guide", "m", 0.0, 0.6, 0.1, 1.0, 0.3)]
    >>> check_setpoints(SetPoints([0, 1, 2], [[0.3], [0.35], [0.35]], ("m",)), ax)
    >>> try:
    ...     check_setpoints(SetPoints([0, 0.1], [[0.3], [0.35]], ("m",)), ax)
    ... except SafetyError as exc:
    ...     print(exc)
    <array>: set-point 1, column rho_1_m (guide 1): speed |drho|/dt = 0.5 m/s exceeds ...
    """
    sp = setpoints
    if sp.n_axes != len(axes):
        raise SafetyError(
            f"{sp.source}: the set-points have {sp.n_axes} inputs, the robot {len(axes)}"
        )
    for i, ax in enumerate(axes):
        if sp.units[i] != ax.unit:
            raise SafetyError(
                f"{sp.source}: column {sp.columns[i]} is in {sp.units[i]}, axis {i + 1} "
                f"({ax.name}) in {ax.unit}"
            )

    def refuse(k: int, i: int, problem: str) -> SafetyError:
        return SafetyError(
            f"{sp.source}: {sp.where(k)}, column {sp.columns[i]} ({axes[i].name}): {problem}",
            axis=i,
            axis_name=axes[i].name,
            label=False,  # the message names the axis by its column
        )

    rho, t = sp.rho, sp.t
    for k in range(sp.n_setpoints):
        for i, ax in enumerate(axes):
            x = float(rho[k, i])
            if not ax.lower <= x <= ax.upper:
                raise refuse(k, i, f"{x:.6g} {ax.unit} is outside the allowed range "
                             f"[{ax.lower:g}, {ax.upper:g}] {ax.unit}")
    if sp.n_setpoints < 2:
        return
    dt = np.diff(t)
    v = np.diff(rho, axis=0) / dt[:, None]  # mean speed of each segment
    for k in range(1, sp.n_setpoints):
        for i, ax in enumerate(axes):
            s = abs(float(v[k - 1, i]))
            if s > ax.max_speed * (1.0 + SPEED_RTOL):
                raise refuse(k, i, f"speed |drho|/dt = {s:.6g} {ax.unit}/s exceeds max_speed "
                             f"{ax.max_speed:g} {ax.unit}/s")
    # velocity samples: rest at t_0, segment means at the midpoints, rest at t_end
    tau = np.concatenate([[t[0]], 0.5 * (t[1:] + t[:-1]), [t[-1]]])
    vel = np.vstack([np.zeros(sp.n_axes), v, np.zeros(sp.n_axes)])
    acc = np.diff(vel, axis=0) / np.diff(tau)[:, None]  # acc[j]: between samples j and j+1
    for j in range(acc.shape[0]):
        k = j  # samples j and j + 1 meet at row j (rest-to-first and last-to-rest included)
        for i, ax in enumerate(axes):
            a = abs(float(acc[j, i]))
            if a > ax.max_acceleration * (1.0 + ACCEL_RTOL):
                note = ""
                if j == 0:
                    note = " (from rest at the first set-point)"
                elif j == acc.shape[0] - 1:
                    note = " (to rest at the last set-point)"
                raise refuse(k, i, f"acceleration {a:.6g} {ax.unit}/s^2 exceeds "
                             f"max_acceleration {ax.max_acceleration:g} {ax.unit}/s^2{note}")


def default_tracking_limit(axes: Sequence[AxisLimits]) -> NDArray[np.float64]:
    """The default tracking-error limit of each axis, in its unit.

    The smaller of the distance the axis covers at its max_speed in
    :data:`TRACKING_ERROR_TIME_S` and :data:`TRACKING_ERROR_STROKE_FRACTION` of its stroke:
    an axis that far from its set-point is not following the plan (a wrong calibration, a
    stalled or slipping drive, a controller answering from another axis).

    Examples
    --------
    >>> import pcmkit
    >>> [round(float(x), 6) for x in default_tracking_limit(
    ...     axis_limits(pcmkit.load_design("keops-delta")))]
    [0.025, 0.025, 0.025]
    """
    return np.array([min(TRACKING_ERROR_TIME_S * a.max_speed,
                         TRACKING_ERROR_STROKE_FRACTION * (a.upper - a.lower)) for a in axes])


# ---------------------------------------------------------------------------------------------
# run log and result
# ---------------------------------------------------------------------------------------------


class RunLog:
    """Commanded and reported positions with timestamps, written to CSV atomically.

    Columns: ``t_s`` (time since the start of the log, s), ``unix_time_s`` (wall time, to
    line the log up with other recordings such as an IMU log), ``t_plan_s`` (the set-point
    time of the active command; empty outside a trajectory), ``setpoint`` (its 0-based row,
    empty outside a trajectory), ``event`` (``approach``, ``setpoint``, ``poll``, ``settle``,
    ``move``, ``abort``), then ``rho_cmd_<i>_<unit>`` (the last commanded target of axis i)
    and ``rho_<i>_<unit>`` (its reported position; empty where it could not be read).

    :meth:`stream` writes the rows to ``<target>.partial`` as they are added (flushed to the
    operating system at least every :data:`LOG_FLUSH_INTERVAL_S` of run time, and at once
    for an ``abort`` row), so a run that dies loses nothing flushed; :meth:`close` then
    moves it over the target with :func:`os.replace`, so the target itself is never half a
    log. :meth:`write` writes the rows held in memory at once, atomically.

    Parameters
    ----------
    units : sequence of str
        The unit of each axis.
    clock : Clock
        The driver's clock.

    Examples
    --------
    >>> log = RunLog(["m", "m"], VirtualClock())
    >>> log.add("move", [0.1, 0.2], [0.1, 0.2])
    >>> log.header()[:5]
    ['t_s', 'unix_time_s', 't_plan_s', 'setpoint', 'event']
    >>> log.header()[5:]
    ['rho_cmd_1_m', 'rho_cmd_2_m', 'rho_1_m', 'rho_2_m']
    >>> len(log.rows)
    1
    >>> import pathlib, tempfile
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> log.stream(folder / "run.csv")
    >>> log.add("abort", None, None)
    >>> (folder / "run.csv.partial").read_text().splitlines()[-1].split(",")[4]
    'abort'
    >>> log.close().name, sorted(p.name for p in folder.iterdir())
    ('run.csv', ['run.csv'])
    """

    def __init__(self, units: Sequence[str], clock: Clock) -> None:
        self.units = tuple(units)
        self.clock = clock
        self.rows: list[list[Any]] = []
        self._t0 = clock.now()
        self._unix0 = time.time()
        self._fh: Any = None
        self._target: Path | None = None
        self._t_flushed = self._t0

    @property
    def streaming(self) -> bool:
        """True between :meth:`stream` and :meth:`close`."""
        return self._fh is not None

    def stream(self, path: str | os.PathLike[str]) -> None:
        """Start writing the rows to ``<path>.partial`` as they are added.

        The rows added so far are written at once. Raises :class:`OSError` if the file
        cannot be created (or ``<path>.partial`` exists: the log of an interrupted run is
        never overwritten).

        Examples
        --------
        >>> import pathlib, tempfile
        >>> folder = pathlib.Path(tempfile.mkdtemp())
        >>> log = RunLog(["m"], VirtualClock())
        >>> log.stream(folder / "a.csv")
        >>> log.streaming, partial_log_path(folder / "a.csv").exists()
        (True, True)
        >>> _ = log.close()
        """
        target = Path(path)
        partial = partial_log_path(target)
        # exclusive: a partial log left by a killed run is data, not a temporary file
        fh = open(partial, "x", encoding="utf-8", newline="")
        try:
            fh.write(self._line(self.header()))
            for row in self.rows:
                fh.write(self._line(self._cells(row)))
            fh.flush()
        except BaseException:
            fh.close()
            partial.unlink(missing_ok=True)
            raise
        self._fh, self._target = fh, target
        self._t_flushed = self.clock.now()

    def close(self) -> Path | None:
        """Flush, sync and move the streamed log over its target; returns the target.

        Returns None if the log was not being streamed. On an :class:`OSError` the rows stay
        in ``<target>.partial``.
        """
        fh, target = self._fh, self._target
        if fh is None or target is None:
            return None
        self._fh = None
        try:
            fh.flush()
            os.fsync(fh.fileno())
        finally:
            fh.close()
        publish(partial_log_path(target), target)
        return target

    def header(self) -> list[str]:
        """The CSV header row."""
        n = range(1, len(self.units) + 1)
        return (
            ["t_s", "unix_time_s", "t_plan_s", "setpoint", "event"]
            + [f"rho_cmd_{i}_{u}" for i, u in zip(n, self.units, strict=True)]
            + [f"rho_{i}_{u}" for i, u in zip(n, self.units, strict=True)]
        )

    def add(
        self,
        event: str,
        commanded: ArrayLike | None,
        reported: ArrayLike | None,
        *,
        setpoint: int | None = None,
        t_plan: float | None = None,
    ) -> None:
        """Append one row, timestamped now."""
        t = self.clock.now() - self._t0
        n = len(self.units)
        cmd = [None] * n if commanded is None else [float(x) for x in np.ravel(commanded)]
        rep = [None] * n if reported is None else [float(x) for x in np.ravel(reported)]
        row = [t, self._unix0 + t, t_plan, setpoint, event, *cmd, *rep]
        self.rows.append(row)
        if self._fh is not None:
            self._fh.write(self._line(self._cells(row)))
            now = t + self._t0
            if event == "abort" or now - self._t_flushed >= LOG_FLUSH_INTERVAL_S:
                self._fh.flush()
                self._t_flushed = now

    @staticmethod
    def _cells(row: Sequence[Any]) -> list[Any]:
        return ["" if v is None else (_fmt_float(v) if isinstance(v, float) else v) for v in row]

    @staticmethod
    def _line(cells: Sequence[Any]) -> str:
        buf = io.StringIO()
        csv.writer(buf, lineterminator="\n").writerow(cells)
        return buf.getvalue()

    def to_csv_text(self) -> str:
        """The log as CSV text."""
        return self._line(self.header()) + "".join(self._line(self._cells(r))
                                                   for r in self.rows)

    def write(self, path: str | os.PathLike[str]) -> Path:
        """Write the CSV atomically (temporary file + :func:`os.replace`); returns the path."""
        target = Path(path)
        folder = target.parent if str(target.parent) else Path(".")
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=folder)
        try:
            with os.fdopen(fd, "w", newline="") as fh:
                fh.write(self.to_csv_text())
                fh.flush()
                os.fsync(fh.fileno())
            publish(tmp, target)
        except BaseException:
            try:
                os.unlink(tmp)
            except OSError:
                pass
            raise
        return target


def _fmt_float(x: float) -> str:
    return repr(float(x))


def partial_log_path(path: str | os.PathLike[str]) -> Path:
    """Where a run log is streamed until the run ends: ``<path>.partial``.

    Examples
    --------
    >>> partial_log_path("logs/run.csv").as_posix()
    'logs/run.csv.partial'
    """
    target = Path(path)
    return target.with_name(target.name + ".partial")


@dataclass
class RunResult:
    """What a run did.

    Attributes
    ----------
    completed : bool
        Every set-point was commanded and the last one reached.
    n_setpoints : int
    commanded : int
        Number of set-points sent (the first is reached by the approach move).
    tracking_error : ndarray, shape (n_setpoints, n_axes)
        ``reported - set-point`` of each axis at the set-point's time (just before the next
        one was sent; for the last, after settling); NaN for set-points not reached.
    final_position : ndarray or None
        Reported positions at the end.
    duration_s : float
        Time from the first streamed set-point to the end.
    max_lag_s : float
        Largest delay of sending a set-point (or reaching the last one's time) behind its
        schedule, s.
    log : RunLog
    log_path : Path or None
    planned_duration_s : float
        ``t[-1] - t[0]`` of the table.
    tracking_limit : ndarray or None
        The tracking-error limit applied to each axis (inf: none).
    lag_limit_s : float
        The lag limit applied (inf: none).
    """

    completed: bool
    n_setpoints: int
    commanded: int
    tracking_error: NDArray[np.float64]
    final_position: NDArray[np.float64] | None
    duration_s: float
    max_lag_s: float
    log: RunLog
    log_path: Path | None = None
    planned_duration_s: float = float("nan")
    tracking_limit: NDArray[np.float64] | None = None
    lag_limit_s: float = float("inf")

    @property
    def max_tracking_error(self) -> float:
        """Largest |tracking error| over the reached set-points and axes (NaN if none)."""
        err = np.abs(self.tracking_error)
        return float(np.nanmax(err)) if np.isfinite(err).any() else float("nan")


# ---------------------------------------------------------------------------------------------
# the driver
# ---------------------------------------------------------------------------------------------


class Driver(abc.ABC):
    """Base class of the drivers: the life cycle, the safety checks and the run loop.

    Subclasses implement the primitives ``_connect``, ``_disconnect``, ``_enable``,
    ``_home_axes``, ``_command``, ``_read_positions``, ``_check_health``, ``_halt``,
    ``_quick_stop`` and ``_axis_reached``; everything that decides *what* is sent is here.

    Parameters
    ----------
    robot : Robot or Design
        The robot whose actuators are driven.
    axes : sequence of AxisLimits
        The limits of each axis (see :func:`axis_limits`).
    clock : Clock
        Time source (a :class:`VirtualClock` makes a simulation run as fast as it computes).
    poll_interval_s : float
        Interval between position/health polls while waiting.
    position_window : sequence of float
        Per axis, ``|reported - target|`` accepted as "reached" (input units).

    Attributes
    ----------
    state : str
        ``"disconnected"``, ``"connected"``, ``"enabled"``, ``"fault"``, ``"stopped"``.
    homed : bool
    axes : tuple of AxisLimits
    last_commanded : ndarray or None
        The targets of the last command.
    """

    #: Short name of the implementation (``"sim"``, ``"dryve"``).
    kind = "abstract"

    def __init__(
        self,
        robot: Any,
        axes: Sequence[AxisLimits],
        *,
        clock: Clock,
        poll_interval_s: float,
        position_window: Sequence[float],
    ) -> None:
        self.robot = robot
        self.design = getattr(robot, "design", robot)
        self.axes = tuple(axes)
        if len(self.axes) != len(self.design.actuators):
            raise ValueError(
                f"axes: {len(self.axes)} given for {len(self.design.actuators)} actuators"
            )
        self.clock = clock
        self.poll_interval_s = float(poll_interval_s)
        self.position_window = np.asarray(position_window, dtype=float)
        self.state = "disconnected"
        self.homed = False
        self.last_commanded: NDArray[np.float64] | None = None
        self._stop_request = threading.Event()
        self._lock = threading.RLock()

    # ----- properties -----------------------------------------------------------------------

    @property
    def n_axes(self) -> int:
        """Number of axes (= the design's inputs)."""
        return len(self.axes)

    @property
    def units(self) -> tuple[str, ...]:
        """Unit of each axis."""
        return tuple(a.unit for a in self.axes)

    # ----- life cycle -----------------------------------------------------------------------

    def connect(self) -> None:
        """Open the connection to every axis (nothing moves)."""
        if self.state != "disconnected":
            return
        self._connect()
        self.state = "connected"

    def disconnect(self) -> None:
        """Close the connections. The controllers keep holding their positions."""
        if self.state == "disconnected":
            return
        try:
            self._disconnect()
        finally:
            self.state = "disconnected"

    def enable(self, *, reset_faults: bool = False) -> None:
        """Power the axes (CiA 402 "operation enabled") in profile-position mode.

        Parameters
        ----------
        reset_faults : bool
            Reset a controller that reports a fault; by default such an axis is an error
            (clear the cause first).
        """
        self._require("connected", "enabled", "fault", "stopped")
        self._stop_request.clear()
        self._enable(reset_faults)
        self.state = "enabled"

    def home(self, *, move_to_home: bool = True, timeout_s: float | None = None) -> None:
        """Reference the axes (the controllers' homing), then optionally go to the design's home.

        Parameters
        ----------
        move_to_home : bool
            After referencing, move to the robot's home inputs (:func:`home_inputs`: the
            design's, or those of its home pose) at the approach speed.
        timeout_s : float, optional
            Limit on the referencing itself (default: the implementation's).
        """
        self._require("enabled")
        self._stop_request.clear()
        self.homed = False
        try:
            self._home_axes(timeout_s)
        except DriverError as exc:
            self._abort_all(exc)
            raise
        self.homed = True
        if move_to_home:
            self.move_to([a.home for a in self.axes])

    def positions(self) -> NDArray[np.float64]:
        """Reported positions of the axes in the design's units (m, rad)."""
        self._require("connected", "enabled", "fault", "stopped")
        with self._lock:
            return np.asarray(self._read_positions(), dtype=float)

    def stop(self) -> None:
        """Stop all axes with the profile deceleration; safe to call from another thread.

        A :meth:`run` or :meth:`move_to` in progress raises :class:`RunAborted`. The axes stay
        powered and hold their position; the next command moves them again.
        """
        self._stop_request.set()
        if self.state in ("enabled", "stopped", "fault"):
            self._halt_best_effort()

    def emergency_stop(self) -> None:
        """Quick-stop all axes (CiA 402 quick stop); safe to call from another thread.

        Not a substitute for the hardware emergency stop. Afterwards, :meth:`enable` is needed
        before the axes move again.

        Raises
        ------
        AxisError
            An axis could not be reached (the others were sent the quick stop).
        """
        self._stop_request.set()
        if self.state != "disconnected":
            with self._lock:
                errors = self._quick_stop()
            self.state = "stopped"
            if errors:
                raise errors[0]

    def __enter__(self) -> Driver:
        self.connect()
        return self

    def __exit__(self, exc_type: Any, exc: Any, tb: Any) -> None:
        try:
            if exc_type is not None and self.state in ("enabled", "stopped", "fault"):
                self._halt_best_effort()
        finally:
            self.disconnect()

    # ----- motion ---------------------------------------------------------------------------

    def move_to(
        self,
        inputs: ArrayLike,
        speed: float | Sequence[float] | None = None,
        *,
        wait: bool = True,
        timeout_s: float | None = None,
        log: RunLog | None = None,
    ) -> None:
        """Move all axes to ``inputs`` so that they arrive together.

        Parameters
        ----------
        inputs : array_like, shape (n_axes,)
            Targets in the design's units; each must lie within its axis's limits.
        speed : float or sequence of float, optional
            A float is the speed of the axis that moves farthest (the others are scaled to
            arrive at the same time); a sequence gives each axis's speed. Default: half of
            each axis's max_speed (synchronised). Each speed must be at most the axis's
            max_speed.
        wait : bool
            Wait until every axis is within its position window of the target.
        timeout_s : float, optional
            Limit on the wait (default: the expected duration x 2 + 5 s).
        log : RunLog, optional
            Append the commanded/reported positions to this log.

        Raises
        ------
        SafetyError
            A target or speed outside the limits; nothing was sent.
        AxisError
            An axis failed; all axes were stopped.
        RunAborted
            :meth:`stop` was called meanwhile.
        """
        self._require("enabled")
        if not self.homed:
            raise DriverError("the axes are not referenced: call home() first", kind="state")
        targets = self._targets(inputs)
        self._stop_request.clear()
        try:
            self._move(targets, speed, wait=wait, timeout_s=timeout_s, log=log)
        except DriverError as exc:
            if not isinstance(exc, SafetyError):
                self._abort_all(exc)
            raise
        except BaseException:
            self._halt_best_effort()
            raise

    def _move(
        self,
        targets: NDArray[np.float64],
        speed: float | Sequence[float] | None,
        *,
        wait: bool,
        timeout_s: float | None,
        log: RunLog | None,
        event: str = "move",
    ) -> None:
        for i, ax in enumerate(self.axes):  # refuse before reading anything
            bad = ax.problem(targets[i])
            if bad:
                raise SafetyError(bad, axis=i, axis_name=ax.name)
        current = self._positions_checked()
        speeds, duration = self._move_speeds(targets, current, speed)
        self._send(targets, speeds)
        if log is not None:
            log.add(event, targets, current)
        if wait:
            limit = timeout_s if timeout_s is not None else 2.0 * duration + 5.0
            self._wait_reached(targets, limit, log=log, event=event)

    def run(
        self,
        setpoints: SetPoints,
        *,
        log: str | os.PathLike[str] | None = None,
        on_progress: Callable[[int, int, NDArray[np.float64]], None] | None = None,
        wait_each: bool = False,
        max_tracking_error: float | Sequence[float] | None = None,
        max_lag_s: float | None = None,
        approach_speed: float | None = None,
    ) -> RunResult:
        """Run a set-point table: check it all, go to its first row, then stream the rest.

        The whole table is checked first (:func:`~pcmkit.drivers.check_setpoints`); then the
        axes move to row 0 at the approach speed, and row k (k >= 1) is sent at time
        ``t_{k-1} - t_0`` after the start with, per axis, the speed
        ``|rho_k - rho_{k-1}| / (t_k - t_{k-1})`` (raised to catch up if the axis lags, never
        above max_speed), so that the axes arrive at ``rho_k`` together at ``t_k``. The
        controllers ramp with the axes' max_acceleration. Between set-points the positions
        and the controllers' health are polled (and logged) every ``poll_interval_s``.

        Parameters
        ----------
        setpoints : SetPoints
            From :func:`pcmkit.drivers.read_setpoints`.
        log : path, optional
            Write the commanded and reported positions to this CSV: streamed to
            ``<log>.partial`` as the run goes (see :class:`RunLog`), moved over ``log`` when
            the run ends, also after an abort. A log that cannot be created is refused
            before anything moves.
        on_progress : callable, optional
            ``on_progress(k, n, reported)`` after set-point k of n was sent (for a GUI).
        wait_each : bool
            Wait until every set-point is reached before sending the next (point-to-point;
            the times then only set the speeds).
        max_tracking_error : float or sequence of float, optional
            Abort if an axis is farther than this (one value, or one per axis) from its
            set-point at the set-point's time, checked at every set-point. Default:
            :func:`default_tracking_limit`; ``math.inf`` checks nothing.
        max_lag_s : float, optional
            Abort if a set-point is sent (or the last one's time is reached) more than this
            behind its schedule. Default :data:`DEFAULT_MAX_LAG_S`; ``math.inf`` checks
            nothing. Not checked with ``wait_each`` (the times then only set the speeds).
        approach_speed : float, optional
            Speed of the move to the first row (default: half of max_speed).

        Returns
        -------
        RunResult

        Raises
        ------
        SafetyError
            The table violates a limit (nothing moved).
        AxisError
            An axis failed during the run; all axes were stopped. ``exc.result`` holds what
            was done.
        RunAborted
            :meth:`stop` was called; ``exc.result`` as above.
        DriverError
            ``kind="log"``: the log could not be created (nothing moved), or not be moved
            over its target at the end; ``kind="lag"``: the run fell behind its plan (all
            axes were stopped).
        """
        self._require("enabled")
        if not self.homed:
            raise DriverError("the axes are not referenced: call home() first", kind="state")
        check_setpoints(setpoints, self.axes)
        track_limit = self._tracking_limit(max_tracking_error)
        lag_limit = DEFAULT_MAX_LAG_S if max_lag_s is None else float(max_lag_s)
        if not lag_limit > 0.0:
            raise SafetyError(f"max_lag_s must be > 0, got {max_lag_s!r}")
        if wait_each:
            lag_limit = math.inf
        self._stop_request.clear()
        n = setpoints.n_setpoints
        rho = setpoints.rho
        t = setpoints.t
        run_log = RunLog(self.units, self.clock)
        if log is not None:
            try:
                run_log.stream(log)
            except OSError as exc:
                reason = ("exists: the log of an interrupted run? Rename or delete it"
                          if isinstance(exc, FileExistsError) else exc.strerror or str(exc))
                raise DriverError(f"cannot write the log {os.fspath(log)!r} "
                                  f"({partial_log_path(log)}: {reason}); nothing moved",
                                  kind="log") from None
        errors = np.full((n, self.n_axes), np.nan)
        commanded = 0
        max_lag = 0.0
        t_start = self.clock.now()
        completed = False
        final: NDArray[np.float64] | None = None
        error: BaseException | None = None
        try:
            # approach: the first row, at the approach speed, from rest
            self._move(np.array(rho[0]), approach_speed, wait=True, timeout_s=None,
                       log=run_log, event="approach")
            final = self._positions_checked()
            errors[0] = final - rho[0]
            commanded = 1
            t_start = self.clock.now()
            for k in range(1, n):
                t_send = t_start + (t[k - 1] - t[0])
                self._wait_until(t_send, run_log, setpoint=k - 1, t_plan=float(t[k - 1]))
                actual = self._positions_checked()
                lag = self.clock.now() - t_send
                max_lag = max(max_lag, lag)
                self._check_lag(lag, k, lag_limit)
                if k > 1:
                    errors[k - 1] = actual - rho[k - 1]
                    self._check_tracking(errors[k - 1], k - 1, track_limit)
                dt = float(t[k] - t[k - 1])
                need = np.maximum(np.abs(rho[k] - rho[k - 1]), np.abs(rho[k] - actual)) / dt
                speeds = self._clip_speeds(need)
                targets = rho[k] if wait_each else self._lookahead(rho, k, speeds)
                self._send(targets, speeds)
                commanded = k + 1
                run_log.add("setpoint", targets, actual, setpoint=k, t_plan=float(t[k]))
                if on_progress is not None:
                    on_progress(k, n, actual)
                if wait_each:
                    moved = float(np.max(np.abs(rho[k] - actual) / speeds))
                    self._wait_reached(rho[k], 2.0 * moved + 5.0, log=run_log, event="settle",
                                       setpoint=k, t_plan=float(t[k]))
            if n > 1:
                last_dt = float(t[-1] - t[-2])
                t_end = t_start + (t[-1] - t[0])
                self._wait_until(t_end, run_log, setpoint=n - 1, t_plan=float(t[-1]))
                actual = self._positions_checked()
                lag = self.clock.now() - t_end
                max_lag = max(max_lag, lag)
                self._check_lag(lag, n - 1, lag_limit)
                if not wait_each:
                    self._check_tracking(actual - rho[-1], n - 1, track_limit)
                self._wait_reached(rho[-1], 2.0 * last_dt + 5.0, log=run_log, event="settle",
                                   setpoint=n - 1, t_plan=float(t[-1]))
                final = self._positions_checked()
                errors[-1] = final - rho[-1]
            completed = True
        except DriverError as exc:
            error = exc
            if not isinstance(exc, SafetyError):
                self._abort_all(exc)
            raise
        except BaseException as exc:  # Ctrl-C, a signal, a bug: stop the axes first
            error = exc
            self._halt_best_effort()
            raise
        finally:
            if error is not None:
                run_log.add("abort", self.last_commanded, None)
            result = RunResult(
                completed=completed,
                n_setpoints=n,
                commanded=commanded,
                tracking_error=errors,
                final_position=final,
                duration_s=self.clock.now() - t_start,
                max_lag_s=max_lag,
                log=run_log,
                planned_duration_s=setpoints.duration,
                tracking_limit=track_limit,
                lag_limit_s=lag_limit,
            )
            log_error: OSError | None = None
            if log is not None:
                try:
                    result.log_path = run_log.close()
                except OSError as exc:  # never hide the run's own error behind this one
                    log_error = exc
                    if isinstance(error, DriverError):
                        error.add_note_text(f"the log could not be written ({exc}); its rows "
                                            f"are in {partial_log_path(log)}")
            if isinstance(error, DriverError):
                error.result = result
            elif error is not None:
                error.run_result = result  # type: ignore[attr-defined]
        if log_error is not None:
            failure = DriverError(f"the run completed but the log could not be written to "
                                  f"{os.fspath(log)!r}: {log_error.strerror or log_error} "
                                  f"(its rows are in {partial_log_path(log)})", kind="log")
            failure.result = result
            raise failure
        return result

    # ----- shared helpers -------------------------------------------------------------------

    def _lookahead(self, rho: NDArray[np.float64], k: int,
                   speeds: NDArray[np.float64]) -> NDArray[np.float64]:
        """Per axis, the set-point to send as the controller's target while following row k.

        A profile-position controller brakes to stop at its target. Sending ``rho_k`` itself
        would make an axis slow down before every set-point; instead the target is the
        first row ``j >= k`` of the same monotonic stretch (no reversal, no standstill) at
        least the braking distance ``v^2 / (2 a)`` beyond ``rho_k``, or the end of the
        stretch, where the trajectory itself comes to rest or turns. The speed still
        makes the axis pass ``rho_k`` at ``t_k``. Every target is a row of the (checked)
        table, so it lies within the limits.
        """
        n = rho.shape[0]
        out = np.array(rho[k], dtype=float)
        for i, ax in enumerate(self.axes):
            step = rho[k, i] - rho[k - 1, i]
            if step == 0.0:
                continue
            direction = math.copysign(1.0, step)
            reach = speeds[i] * speeds[i] / (2.0 * ax.max_acceleration)
            j = k
            while j + 1 < n:
                nxt = rho[j + 1, i] - rho[j, i]
                if nxt * direction <= 0.0 or abs(rho[j, i] - rho[k, i]) >= reach:
                    break
                j += 1
            out[i] = rho[j, i]
        return out

    def _require(self, *states: str) -> None:
        if self.state not in states:
            wanted = " or ".join(repr(s) for s in states)
            hint = {
                "disconnected": "call connect() first",
                "connected": "call enable() first",
                "stopped": "call enable() after an emergency stop",
                "fault": "call enable(reset_faults=True) after clearing the fault",
            }.get(self.state, "")
            raise DriverError(
                f"the driver is {self.state!r}, needs {wanted}" + (f": {hint}" if hint else ""),
                kind="state",
            )

    def _targets(self, inputs: ArrayLike) -> NDArray[np.float64]:
        try:
            targets = np.asarray(inputs, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise SafetyError(f"inputs: expected {self.n_axes} numbers, got {inputs!r}") from None
        if targets.size != self.n_axes:
            raise SafetyError(f"inputs: expected {self.n_axes} numbers, got {targets.size}")
        return targets

    def _move_speeds(
        self,
        targets: NDArray[np.float64],
        current: NDArray[np.float64],
        speed: float | Sequence[float] | None,
    ) -> tuple[NDArray[np.float64], float]:
        dist = np.abs(targets - current)
        vmax = np.array([a.max_speed for a in self.axes])
        if speed is None or np.ndim(speed) == 0:
            if speed is None:
                limit = APPROACH_FRACTION * vmax
            else:
                s = float(speed)  # type: ignore[arg-type]
                bad = self.axes[int(np.argmax(dist))].speed_problem(s) if dist.max() > 0 else None
                if bad is None and not (math.isfinite(s) and s > 0):
                    bad = f"speed {s!r} must be a finite number > 0"
                if bad:
                    raise SafetyError(f"move_to: {bad}")
                limit = np.minimum(vmax, s)
            duration = float(np.max(dist / limit)) if dist.max() > 0 else 0.0
            speeds = dist / duration if duration > 0 else np.zeros_like(dist)
        else:
            speeds = np.asarray(speed, dtype=float).reshape(-1)
            if speeds.size != self.n_axes:
                raise SafetyError(f"move_to: expected {self.n_axes} speeds, got {speeds.size}")
            for i, (ax, v) in enumerate(zip(self.axes, speeds, strict=True)):
                bad = ax.speed_problem(v)
                if bad:
                    raise SafetyError(f"move_to: {bad}", axis=i, axis_name=ax.name)
            duration = float(np.max(dist / speeds))
        return self._clip_speeds(speeds), duration

    def _clip_speeds(self, speeds: NDArray[np.float64]) -> NDArray[np.float64]:
        vmax = np.array([a.max_speed for a in self.axes])
        return np.clip(speeds, MIN_SPEED_FRACTION * vmax, vmax)

    def _send(self, targets: NDArray[np.float64], speeds: NDArray[np.float64]) -> None:
        """The only path to the actuators: check every target and speed, then command."""
        problems = []
        for i, ax in enumerate(self.axes):
            bad = ax.problem(targets[i]) or ax.speed_problem(speeds[i])
            if bad:
                problems.append(SafetyError(bad, axis=i, axis_name=ax.name))
        if problems:
            raise problems[0]
        with self._lock:  # the stop flag is read under the lock: no command after a stop
            if self._stop_request.is_set():
                raise RunAborted()
            self._command(np.array(targets, dtype=float), np.array(speeds, dtype=float))
            self.last_commanded = np.array(targets, dtype=float)

    def _positions_checked(self) -> NDArray[np.float64]:
        with self._lock:
            self._check_health()
            return np.asarray(self._read_positions(), dtype=float)

    def _poll(self, log: RunLog, event: str, setpoint: int | None,
              t_plan: float | None) -> NDArray[np.float64]:
        if self._stop_request.is_set():
            raise RunAborted()
        pos = self._positions_checked()
        log.add(event, self.last_commanded, pos, setpoint=setpoint, t_plan=t_plan)
        return pos

    def _wait_until(self, t_target: float, log: RunLog, *, setpoint: int | None = None,
                    t_plan: float | None = None) -> None:
        while True:
            if self._stop_request.is_set():
                raise RunAborted()
            remaining = t_target - self.clock.now()
            if remaining <= 0.0:
                return
            self.clock.sleep(min(self.poll_interval_s, remaining))
            if self.clock.now() < t_target - 1e-12:
                self._poll(log, "poll", setpoint, t_plan)

    def _wait_reached(
        self,
        targets: NDArray[np.float64],
        timeout_s: float,
        *,
        log: RunLog | None = None,
        event: str = "move",
        setpoint: int | None = None,
        t_plan: float | None = None,
    ) -> NDArray[np.float64]:
        deadline = self.clock.now() + timeout_s
        scratch = log if log is not None else RunLog(self.units, self.clock)
        while True:
            pos = self._poll(scratch, event, setpoint, t_plan)
            close = np.abs(pos - targets) <= self.position_window
            if close.all() and self._axis_reached():
                return pos
            if self.clock.now() >= deadline:
                if close.all():
                    raise AxisError(
                        f"the axes are within their position windows but a controller does "
                        f"not report its target reached within {timeout_s:.3g} s",
                        kind="not_reached",
                    )
                i = int(np.argmax(~close))
                ax = self.axes[i]
                raise AxisError(
                    f"did not reach {targets[i]:.6g} {ax.unit} within {timeout_s:.3g} s "
                    f"(at {pos[i]:.6g} {ax.unit})",
                    axis=i,
                    axis_name=ax.name,
                    kind="not_reached",
                )
            self.clock.sleep(self.poll_interval_s)

    def _tracking_limit(self, value: float | Sequence[float] | None) -> NDArray[np.float64]:
        if value is None:
            return default_tracking_limit(self.axes)
        try:
            limit = np.broadcast_to(np.asarray(value, dtype=float), (self.n_axes,)).copy()
        except (TypeError, ValueError):
            raise SafetyError(f"max_tracking_error: expected one number or {self.n_axes}, got "
                              f"{value!r}") from None
        if not np.all(limit > 0.0):  # NaN fails too
            raise SafetyError(f"max_tracking_error must be > 0, got {value!r}")
        return limit

    def _check_tracking(self, error: NDArray[np.float64], k: int,
                        limit: NDArray[np.float64]) -> None:
        over = np.abs(error) > limit
        if over.any():
            i = int(np.argmax(np.abs(error) - limit))
            ax = self.axes[i]
            raise AxisError(
                f"tracking error {error[i]:+.4g} {ax.unit} at set-point {k} exceeds "
                f"max_tracking_error {limit[i]:g} {ax.unit}",
                axis=i,
                axis_name=ax.name,
                kind="not_reached",
            )

    def _check_lag(self, lag: float, k: int, limit: float) -> None:
        if lag > limit:
            raise DriverError(
                f"the run fell {lag:.3g} s behind its plan at set-point {k} (max_lag_s "
                f"{limit:g} s): the controllers answer too slowly for the set-point rate; "
                "lower the rate (pcmkit trajectory --rate) or raise the limit (--max-lag)",
                kind="lag",
            )

    def _abort_all(self, exc: DriverError) -> None:
        """After a failure: stop every axis (best effort) and say so in the error."""
        self.state = "fault" if isinstance(exc, AxisError) else self.state
        failed = self._halt_best_effort()
        if isinstance(exc, RunAborted):
            return
        if failed:
            names = ", ".join(f"axis {e.axis + 1}" if e.axis is not None else str(e)
                              for e in failed)
            exc.add_note_text(f"stop sent to the other axes; could not stop {names}")
        else:
            exc.add_note_text("all axes stopped")

    def _halt_best_effort(self) -> list[DriverError]:
        try:
            with self._lock:
                return self._halt()
        except DriverError as e:  # pragma: no cover - implementations return their errors
            return [e]

    # ----- primitives -----------------------------------------------------------------------

    @abc.abstractmethod
    def _connect(self) -> None: ...

    @abc.abstractmethod
    def _disconnect(self) -> None: ...

    @abc.abstractmethod
    def _enable(self, reset_faults: bool) -> None: ...

    @abc.abstractmethod
    def _home_axes(self, timeout_s: float | None) -> None: ...

    @abc.abstractmethod
    def _command(self, targets: NDArray[np.float64], speeds: NDArray[np.float64]) -> None:
        """Send checked targets with checked speeds to every axis."""

    @abc.abstractmethod
    def _read_positions(self) -> NDArray[np.float64]: ...

    @abc.abstractmethod
    def _check_health(self) -> None:
        """Raise :class:`AxisError` if an axis reports a fault or left operation."""

    @abc.abstractmethod
    def _axis_reached(self) -> bool:
        """True if every controller reports its target reached (and not moving)."""

    @abc.abstractmethod
    def _halt(self) -> list[DriverError]:
        """Halt every axis, best effort; return the errors of the axes that could not be."""

    @abc.abstractmethod
    def _quick_stop(self) -> list[DriverError]:
        """Quick-stop every axis, best effort; return the errors."""

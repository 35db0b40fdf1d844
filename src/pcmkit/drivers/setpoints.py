"""Set-point tables: reading the CSV written by ``pcmkit trajectory`` and checking it.

Format: a header row naming the columns with their units, then one row per set-point with
the time strictly increasing::

    t_s,rho_1_m,rho_2_m,rho_3_m,rhodot_1_m_s,...,x_m,y_m,z_m,q0,q1,q2,q3,parasitic_angle_deg,tilt_deg
    0.0,0.3,0.3,0.3,...

Only ``t_s`` and ``rho_1_<u>`` ... ``rho_n_<u>`` are read, where ``n`` is the design's number
of inputs and ``<u>`` the unit of input i (``m`` for linear guides and rod feeds, ``rad``
for rotary arms); every other column is ignored. Lines starting with ``#`` and blank lines
are skipped. Every problem is one line naming the file, the line (the header is line 1)
and the column, and nothing moves: :class:`SetPointError` for a malformed file,
:class:`~pcmkit.drivers.SafetyError` (from :func:`~pcmkit.drivers.check_setpoints`, beside
the other safety rules in :mod:`pcmkit.drivers.base`) for a table that would exceed a limit.

Examples
--------
>>> import pcmkit
>>> robot = pcmkit.load_design("keops-delta")
>>> text = "t_s,rho_1_m,rho_2_m,rho_3_m\\n0,0.3,0.3,0.3\\n1,0.32,0.3,0.28\\n"
>>> sp = parse_setpoints(text, robot, source="demo.csv")
>>> sp.n_setpoints, sp.rho[1].tolist()
(2, [0.32, 0.3, 0.28])
>>> parse_setpoints("t_s,rho_1_m,rho_2_m\\n0,0.3,0.3\\n", robot, source="demo.csv")
... # doctest: +ELLIPSIS
Traceback (most recent call last):
...
pcmkit.io.paths.SetPointError: demo.csv: line 1: missing column rho_3_m (input 3, ...)
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..io.paths import MAX_SETPOINT_FILE_BYTES as MAX_FILE_BYTES
from ..io.paths import (
    SetPointError,
    parse_setpoint_csv,
    read_setpoint_text,
)

__all__ = [
    "MAX_DURATION_S",
    "MAX_FILE_BYTES",
    "MIN_INTERVAL_S",
    "SetPointError",
    "SetPoints",
    "parse_setpoints",
    "read_setpoints",
    "setpoints_from_arrays",
]

#: Longest set-point table, s (t[-1] - t[0]): one run of the rig, not an endless loop.
MAX_DURATION_S = 3600.0
#: Shortest time between consecutive set-points, s (1 kHz: faster than any controller here
#: takes set-points, and the simulator's integration step).
MIN_INTERVAL_S = 1e-3
_UNITS = ("m", "rad")


@dataclass(frozen=True)
class SetPoints:
    """A validated set-point table: times and actuator inputs.

    Parameters
    ----------
    t : array_like, shape (n,)
        Times, s, strictly increasing, finite.
    rho : array_like, shape (n, n_axes)
        Inputs in the design's units, finite.
    units : sequence of str
        Unit of each input (``"m"`` or ``"rad"``).
    source : str
        The file (for messages).
    lines : tuple of int, optional
        File line of each row (for messages).
    columns : tuple of str, optional
        The rho column names (default ``rho_<i>_<unit>``).

    Examples
    --------
    >>> sp = SetPoints([0.0, 0.5], [[0.3, 0.3, 0.3], [0.31, 0.3, 0.3]], ("m", "m", "m"))
    >>> sp.n_setpoints, sp.n_axes, sp.where(1)
    (2, 3, 'set-point 1')
    >>> SetPoints([0.0, 0.0], [[0.3], [0.3]], ("m",))  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    pcmkit.io.paths.SetPointError: <array>: set-point 1, column t_s: time must ...
    """

    t: NDArray[np.float64]
    rho: NDArray[np.float64]
    units: tuple[str, ...]
    source: str = "<array>"
    lines: tuple[int, ...] | None = None
    columns: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        t = np.array(self.t, dtype=float).reshape(-1)
        rho = np.array(self.rho, dtype=float)
        if rho.ndim == 1:
            rho = rho.reshape(-1, 1) if t.size != 1 else rho.reshape(1, -1)
        units = tuple(str(u) for u in self.units)
        if rho.ndim != 2 or rho.shape[0] != t.size:
            raise SetPointError(self.source, f"rho: expected shape ({t.size}, n), got "
                                f"{rho.shape}")
        if rho.shape[1] != len(units):
            raise SetPointError(self.source, f"units: {len(units)} given for {rho.shape[1]} "
                                "inputs")
        if t.size == 0:
            raise SetPointError(self.source, "no set-points")
        for u in units:
            if u not in _UNITS:
                raise SetPointError(self.source, f"units: must be 'm' or 'rad', got {u!r}")
        columns = self.columns or tuple(f"rho_{i + 1}_{u}" for i, u in enumerate(units))
        object.__setattr__(self, "units", units)
        object.__setattr__(self, "columns", tuple(columns))
        bad = np.flatnonzero(~np.isfinite(t))
        if bad.size:
            raise self._error(int(bad[0]), "t_s", f"must be a finite number, got {t[bad[0]]!r}")
        bad_rows, bad_cols = np.nonzero(~np.isfinite(rho))
        if bad_rows.size:
            r, c = int(bad_rows[0]), int(bad_cols[0])
            raise self._error(r, columns[c], f"must be a finite number, got {rho[r, c]!r}")
        steps = np.diff(t)
        bad = np.flatnonzero(steps <= 0.0)
        if bad.size:
            k = int(bad[0]) + 1
            raise self._error(k, "t_s", f"time must increase strictly: {t[k]:g} s after "
                              f"{t[k - 1]:g} s")
        bad = np.flatnonzero(steps < MIN_INTERVAL_S * (1.0 - 1e-9))
        if bad.size:
            k = int(bad[0]) + 1
            raise self._error(k, "t_s", f"{steps[k - 1]:.3g} s after the previous set-point: "
                              f"set-points must be at least {MIN_INTERVAL_S:g} s apart "
                              f"(at most {1 / MIN_INTERVAL_S:g} per second)")
        if t[-1] - t[0] > MAX_DURATION_S:
            k = int(np.argmax(t - t[0] > MAX_DURATION_S))
            raise self._error(k, "t_s", f"{t[k]:g} s is {t[k] - t[0]:.6g} s after the first "
                              f"set-point: a table lasts at most {MAX_DURATION_S:g} s")
        t.setflags(write=False)
        rho.setflags(write=False)
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "rho", rho)

    @property
    def n_setpoints(self) -> int:
        """Number of rows."""
        return int(self.t.size)

    @property
    def n_axes(self) -> int:
        """Number of inputs per row."""
        return int(self.rho.shape[1])

    @property
    def duration(self) -> float:
        """``t[-1] - t[0]``, s."""
        return float(self.t[-1] - self.t[0])

    def where(self, k: int) -> str:
        """Where row k is, for messages: ``"line 7"`` (from a file) or ``"set-point 6"``."""
        if self.lines is not None:
            return f"line {self.lines[k]}"
        return f"set-point {k}"

    def _error(self, k: int, column: str, problem: str) -> SetPointError:
        if self.lines is not None:
            return SetPointError(self.source, problem, line=self.lines[k], column=column)
        return SetPointError(self.source, f"set-point {k}, column {column}: {problem}")


def read_setpoints(path: str | os.PathLike[str], robot: Any) -> SetPoints:
    """Read and validate a set-point CSV for a robot (see the module docstring).

    Parameters
    ----------
    path : str or os.PathLike
    robot : Robot or Design
        Gives the number of inputs, their names and units.

    Returns
    -------
    SetPoints

    Raises
    ------
    SetPointError
        A missing file, column or value, a wrong count or unit suffix, a non-number, NaN, or
        time that does not increase strictly.

    Examples
    --------
    >>> import pcmkit
    >>> read_setpoints("no-such.csv", pcmkit.load_design("keops-delta"))  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    pcmkit.io.paths.SetPointError: no-such.csv: cannot read the file: No such file or directory
    """
    source, text = read_setpoint_text(path)
    return parse_setpoints(text, robot, source=source)


def parse_setpoints(text: str, robot: Any, *, source: str = "<string>") -> SetPoints:
    """Parse set-point CSV text for a robot; see :func:`read_setpoints`.

    The parsing is :func:`pcmkit.io.parse_setpoint_csv`'s (the one reader of the format);
    the table is then checked as a :class:`SetPoints` (its duration and spacing).

    Parameters
    ----------
    text : str
    robot : Robot or Design
    source : str
        The name used in messages.

    Returns
    -------
    SetPoints

    Examples
    --------
    >>> import pcmkit
    >>> robot = pcmkit.load_design("keops-delta")
    >>> parse_setpoints("t_s,rho_1_m,rho_2_m,rho_3_m\\n0,0.3,0.3,0.3\\n", robot).n_setpoints
    1
    """
    design = getattr(robot, "design", robot)
    cols = parse_setpoint_csv(
        text, source, ["rad" if a.kind == "rotary_arm" else "m" for a in design.actuators],
        input_names=[a.name for a in design.actuators], design_name=design.name)
    return SetPoints(t=cols.t, rho=cols.rho, units=cols.units, source=source,
                     lines=cols.lines, columns=cols.rho_columns)


def setpoints_from_arrays(t: ArrayLike, rho: ArrayLike, robot: Any) -> SetPoints:
    """A :class:`SetPoints` from arrays, with the robot's units (for Python callers, a GUI).

    Examples
    --------
    >>> import pcmkit
    >>> robot = pcmkit.load_design("keops-delta")
    >>> sp = setpoints_from_arrays([0, 1], [[0.3] * 3, [0.31] * 3], robot)
    >>> sp.columns
    ('rho_1_m', 'rho_2_m', 'rho_3_m')
    """
    design = getattr(robot, "design", robot)
    units = tuple("rad" if a.kind == "rotary_arm" else "m" for a in design.actuators)
    return SetPoints(t=np.asarray(t, dtype=float), rho=np.asarray(rho, dtype=float), units=units)

"""Path and set-point CSV files: read a timed path, write and read controller set-points.

Two file kinds (``docs/trajectories.md`` has the full description):

**Path CSV** (input of ``pcmkit trajectory``): a header row naming every column *with its
unit*, then one row per path point, comma-separated, time strictly increasing.

======================== =============================================================
columns                  meaning
======================== =============================================================
``t_s``                  time, s (``t_ms``: milliseconds)
``x_m, y_m, z_m``        platform position (IK path), m (``_mm``: millimetres)
``q0, q1, q2, q3``       optional, pose designs only: platform orientation, unit
                         quaternion, scalar first (dimensionless)
``rho_1_m ... rho_n_m``  actuator inputs (FK path) in the design's units: ``_m`` / ``_mm``
                         for linear guides and rod feeds, ``_rad`` / ``_deg`` for rotary arms
======================== =============================================================

**Set-point CSV** (output of ``pcmkit trajectory``, read by the drivers), exactly this header
(``<u>`` = ``m`` or ``rad``, each input's unit in the design)::

    t_s,rho_1_<u>,...,rho_n_<u>,rhodot_1_<u>_s,...,rhodot_n_<u>_s,x_m,y_m,z_m,q0,q1,q2,q3,
    parasitic_angle_deg,tilt_deg

Every reader raises :class:`FileFormatError` with a one-line message naming the file, the
line and the column; every writer writes a temporary file next to the target and renames it
(:func:`atomic_write_text`), so a failed run never leaves a partial file.
"""

from __future__ import annotations

import csv
import io
import math
import os
import re
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._files import publish
from ..errors import PcmkitError

__all__ = [
    "FileFormatError",
    "TimedPath",
    "SetpointTable",
    "atomic_write_text",
    "atomic_write",
    "csv_rows",
    "read_path_csv",
    "write_path_csv",
    "setpoint_header",
    "write_setpoints_csv",
    "read_setpoints_csv",
    "SetPointError",
    "SetpointColumns",
    "parse_setpoint_csv",
    "read_setpoint_text",
    "MAX_SETPOINT_FILE_BYTES",
]

#: Tolerance on the norm of a quaternion read from a file (rows are normalised after the check).
QUATERNION_FILE_TOL = 1e-3

_LENGTH_UNITS = {"m": 1.0, "mm": 1e-3}
_ANGLE_UNITS = {"rad": 1.0, "deg": math.pi / 180.0}
_TIME_UNITS = {"s": 1.0, "ms": 1e-3}
_QUAT = ("q0", "q1", "q2", "q3")
#: Smallest time step between path rows, s (the files hold 12 significant digits).
MIN_PATH_STEP_S = 1e-6
_LINE_BREAK = re.compile(r"\r\n|\r|\n")
_COLUMN = re.compile(r"^(?P<name>t|x|y|z|rho_(?P<index>\d+))(?:_(?P<unit>[A-Za-z]+))?$")


class FileFormatError(PcmkitError, ValueError):
    """A bad input file: the message is one line naming the file, line and column.

    Attributes
    ----------
    path : str
        The file.
    line : int or None
        1-based line number in the file (the header is the first non-comment line).
    column : str or None
        The column's name as written in the header.

    Examples
    --------
    >>> str(FileFormatError("path.csv", "empty value", line=4, column="x_m"))
    "path.csv: line 4, column 'x_m': empty value"
    """

    def __init__(self, path: str | os.PathLike, reason: str, line: int | None = None,
                 column: str | None = None) -> None:
        self.path = str(path)
        self.line = line
        self.column = column
        self.reason = " ".join(str(reason).split())
        where = []
        if line is not None:
            where.append(f"line {line}")
        if column is not None:
            where.append(f"column {column!r}")
        prefix = f"{self.path}: " + (", ".join(where) + ": " if where else "")
        super().__init__(prefix + self.reason)


# ---------------------------------------------------------------------------------------------
# atomic writes
# ---------------------------------------------------------------------------------------------


def atomic_write(path: str | os.PathLike, write: Callable[[str], None]) -> None:
    """Write a file by calling ``write(temporary_path)``, then renaming it onto ``path``.

    The temporary file is created in the target's directory (so the rename is atomic) and
    keeps the target's extension; it is removed if ``write`` raises.

    Parameters
    ----------
    path : path-like
        The file to create or replace.
    write : callable
        Called with the temporary file's path; must write the complete file there.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     target = pathlib.Path(d) / "a.txt"
    ...     atomic_write(target, lambda tmp: pathlib.Path(tmp).write_text("hello"))
    ...     target.read_text(), sorted(p.name for p in pathlib.Path(d).iterdir())
    ('hello', ['a.txt'])
    """
    target = Path(path)
    fd, tmp = tempfile.mkstemp(dir=target.parent if str(target.parent) else ".",
                               prefix=f".{target.name}.", suffix=f".tmp{target.suffix}")
    os.close(fd)
    try:
        write(tmp)
        publish(tmp, target)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` to ``path`` atomically (temporary file + :func:`os.replace`).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     atomic_write_text(pathlib.Path(d) / "b.csv", "t_s\\n0\\n")
    ...     (pathlib.Path(d) / "b.csv").read_text()
    't_s\\n0\\n'
    """

    def write(tmp: str) -> None:
        with open(tmp, "w", encoding="utf-8", newline="") as fh:
            fh.write(text)

    atomic_write(path, write)


# ---------------------------------------------------------------------------------------------
# generic CSV reading with row/column errors
# ---------------------------------------------------------------------------------------------


def read_text(path: str | os.PathLike) -> str:
    """The whole text of a UTF-8 file (a BOM is dropped); unreadable files raise
    :class:`FileFormatError` naming the file and why.

    Examples
    --------
    >>> try:
    ...     read_text("/no/such/file.csv")
    ... except FileFormatError as exc:
    ...     print(exc)
    /no/such/file.csv: no such file
    """
    if not os.fspath(path).strip():
        raise FileFormatError(path, "empty file name")
    try:
        with open(path, encoding="utf-8-sig", newline="") as fh:
            return fh.read()
    except FileNotFoundError:
        raise FileFormatError(path, "no such file") from None
    except IsADirectoryError:
        raise FileFormatError(path, "is a directory, not a file") from None
    except UnicodeDecodeError:
        raise FileFormatError(path, "not a UTF-8 text file") from None
    except OSError as exc:
        raise FileFormatError(path, f"cannot read: {exc.strerror or exc}") from None


def csv_rows(text: str, path: str | os.PathLike,
             error: type[FileFormatError] = FileFormatError) -> list[tuple[int, list[str]]]:
    """(line number, fields) of the non-blank, non-comment lines of a CSV text.

    The line splitter of every CSV reader here and of :func:`pcmkit.drivers.read_setpoints`:
    ``\\r\\n``, ``\\n`` and a lone ``\\r`` all end a line (as an editor counts them), and
    lines that are empty or start with ``#`` are skipped.

    Parameters
    ----------
    text : str
    path : path-like
        The file, for messages.
    error : type
        The error raised for a line the csv module cannot split (a subclass of
        :class:`FileFormatError`, called as ``error(path, reason, line=...)``).

    Returns
    -------
    list of (int, list of str)

    Examples
    --------
    >>> csv_rows("# made by hand\\rt_s,x_m\\n\\n0,1\\n", "p.csv")
    [(2, ['t_s', 'x_m']), (4, ['0', '1'])]
    """
    rows: list[tuple[int, list[str]]] = []
    for lineno, raw in enumerate(_LINE_BREAK.split(text), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        try:
            rows.append((lineno, next(csv.reader([raw]))))
        except csv.Error as exc:  # e.g. a field over the csv module's size limit
            raise error(path, f"not a CSV row ({exc})", line=lineno) from None
    return rows


def _read_rows(path: str | os.PathLike) -> tuple[list[str], int, list[tuple[int, list[str]]]]:
    """Header (stripped names), its line number, and the data rows with their line numbers.

    Lines that are empty or start with ``#`` are skipped (before and after the header).
    """
    rows = csv_rows(read_text(path), path)
    if not rows:
        raise FileFormatError(path, "empty file: expected a header row naming the columns")
    header_line, fields = rows[0]
    return [f.strip() for f in fields], header_line, rows[1:]


def _number(path, lineno: int, column: str, text: str) -> float:
    s = text.strip()
    if not s:
        raise FileFormatError(path, "empty value", line=lineno, column=column)
    try:
        value = float(s)
    except ValueError:
        raise FileFormatError(path, f"{s!r} is not a number", line=lineno,
                              column=column) from None
    if not math.isfinite(value):
        raise FileFormatError(path, f"not a finite number ({s!r})", line=lineno, column=column)
    return value


def _table(path, header: list[str], rows: list[tuple[int, list[str]]]) -> NDArray[np.float64]:
    """All rows as floats (len(rows), len(header)); errors name the line and column."""
    out = np.empty((len(rows), len(header)))
    for r, (lineno, fields) in enumerate(rows):
        if len(fields) != len(header):
            raise FileFormatError(
                path, f"{len(fields)} fields, the header has {len(header)} columns",
                line=lineno)
        for c, (name, text) in enumerate(zip(header, fields, strict=True)):
            out[r, c] = _number(path, lineno, name, text)
    return out


def _check_time(path, t: NDArray, lines: Sequence[int], column: str,
                min_step: float = 0.0) -> None:
    for k in range(1, len(t)):
        if not t[k] > t[k - 1]:
            raise FileFormatError(
                path, f"time {t[k]:.9g} is not after the previous row's {t[k - 1]:.9g} "
                "(time must increase strictly)", line=lines[k], column=column)
        if t[k] - t[k - 1] < min_step:
            raise FileFormatError(
                path, f"time {t[k]:.12g} s is {t[k] - t[k - 1]:.3g} s after the previous "
                f"row's: rows must be at least {min_step:g} s apart", line=lines[k],
                column=column)


def _duplicates(path, header: list[str], header_line: int) -> None:
    seen: set[str] = set()
    for name in header:
        if not name:
            raise FileFormatError(path, "a column has no name", line=header_line)
        if name in seen:
            raise FileFormatError(path, "column appears twice", line=header_line, column=name)
        seen.add(name)


# ---------------------------------------------------------------------------------------------
# path CSV
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class TimedPath:
    """A time-stamped path: platform positions (IK) or actuator inputs (FK).

    Attributes
    ----------
    t : (K,) time, s, strictly increasing.
    kind : {"position", "inputs"}
        ``"position"``: ``values`` are platform positions (m) to solve by IK;
        ``"inputs"``: ``values`` are actuator inputs (m or rad) to solve by FK.
    values : (K, 3) positions, m, or (K, n_inputs) inputs in the design's units.
    orientation : (K, 4) or None
        Unit quaternions (scalar first) of the platform, only for pose designs (IK).
    source : str
        Where the path came from (a file name or a generator), for messages.

    Examples
    --------
    >>> import numpy as np
    >>> p = TimedPath(np.array([0.0, 1.0]), "position", np.array([[0, 0, 0.46], [0.01, 0, 0.46]]))
    >>> p.duration, p.n_points
    (1.0, 2)
    """

    t: NDArray[np.float64]
    kind: str
    values: NDArray[np.float64]
    orientation: NDArray[np.float64] | None = None
    source: str = ""

    def __post_init__(self) -> None:
        t = np.asarray(self.t, dtype=float).reshape(-1)
        v = np.asarray(self.values, dtype=float)
        if self.kind not in ("position", "inputs"):
            raise ValueError(f"kind must be 'position' or 'inputs', got {self.kind!r}")
        if v.ndim != 2 or v.shape[0] != t.size:
            raise ValueError(f"values must be ({t.size}, m), got shape {v.shape}")
        if self.kind == "position" and v.shape[1] != 3:
            raise ValueError(f"positions must be (K, 3), got shape {v.shape}")
        if t.size < 2:
            raise ValueError("a path needs at least 2 points")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(v))):
            raise ValueError("path times and values must be finite")
        if np.any(np.diff(t) <= 0):
            raise ValueError("path times must increase strictly")
        q = None
        if self.orientation is not None:
            q = np.asarray(self.orientation, dtype=float)
            if q.shape != (t.size, 4) or not np.all(np.isfinite(q)):
                raise ValueError(f"orientation must be ({t.size}, 4) finite quaternions")
            q = q / np.linalg.norm(q, axis=1, keepdims=True)
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "values", v)
        object.__setattr__(self, "orientation", q)

    @property
    def duration(self) -> float:
        """t[-1] - t[0], s."""
        return float(self.t[-1] - self.t[0])

    @property
    def n_points(self) -> int:
        """Number of path points."""
        return int(self.t.size)


def _unit_factor(path, lineno: int, column: str, unit: str | None, table: dict[str, float],
                 what: str, example: str) -> float:
    if unit is None:
        raise FileFormatError(path, f"no unit; name it {example} (units: "
                              f"{', '.join(table)})", line=lineno, column=column)
    if unit not in table:
        raise FileFormatError(path, f"unit {unit!r} is not a {what} unit; expected one of "
                              f"{', '.join(table)}", line=lineno, column=column)
    return table[unit]


def _input_unit(path, lineno: int, column: str, index: int, unit: str | None,
                want: str | None) -> float:
    """Scale factor of an input column ``rho_<index>_<unit>`` to the design's unit ``want``."""
    if want == "m":
        table, what, example = _LENGTH_UNITS, "a length (m or mm)", f"'rho_{index}_m'"
    elif want == "rad":
        table, what, example = _ANGLE_UNITS, "an angle (rad or deg)", f"'rho_{index}_rad'"
    else:
        table, what, example = dict(_LENGTH_UNITS, **_ANGLE_UNITS), "", f"'rho_{index}_m'"
    if unit is None:
        raise FileFormatError(path, f"no unit; name it {example} (units: {', '.join(table)})",
                              line=lineno, column=column)
    if unit not in table:
        other = _ANGLE_UNITS if want == "m" else _LENGTH_UNITS if want == "rad" else {}
        if unit in other:
            reason = f"input {index} of the design is {what}, not in {unit!r}"
        else:
            reason = f"unit {unit!r} is not an input unit; expected one of {', '.join(table)}"
        raise FileFormatError(path, reason, line=lineno, column=column)
    return table[unit]


def read_path_csv(path: str | os.PathLike, input_units: Sequence[str] | None = None,
                  principal: str = "position") -> TimedPath:
    """Read a path CSV (``t_s,x_m,y_m,z_m[,q0..q3]`` or ``t_s,rho_1_<u>,...``).

    Parameters
    ----------
    path : path-like
    input_units : sequence of {"m", "rad"}, optional
        The design's unit of each input (``Robot.input_units``); needed to check an FK path
        (its ``rho_i`` columns must be lengths where the input is a length, angles where it
        is an angle, and there must be one per input). Without it, ``rho`` columns must be
        in ``m`` or ``rad`` and are taken as they are.
    principal : {"position", "pose"}
        The design's principal (``Robot.design.principal``): ``q0..q3`` columns are allowed
        for pose designs only.

    Returns
    -------
    TimedPath
        Times in s, positions in m, inputs in the design's units (mm -> m, deg -> rad).

    Raises
    ------
    FileFormatError
        Missing/unknown/duplicate columns, missing or wrong units, empty fields, non-numbers,
        NaN/inf, rows of the wrong length, time not strictly increasing, non-unit
        quaternions, fewer than 2 rows; the message names the line and the column.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     f = pathlib.Path(d) / "p.csv"
    ...     _ = f.write_text("t_s,x_mm,y_mm,z_m\\n0,0,0,0.46\\n1,10,0,0.46\\n")
    ...     p = read_path_csv(f)
    >>> p.kind, p.values[1].tolist()
    ('position', [0.01, 0.0, 0.46])
    >>> with tempfile.TemporaryDirectory() as d:
    ...     f = pathlib.Path(d) / "p.csv"
    ...     _ = f.write_text("t_s,x,y_m,z_m\\n0,0,0,0.46\\n")
    ...     read_path_csv(f)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    pcmkit.io.paths.FileFormatError: ...p.csv: line 1, column 'x': no unit; name it 'x_m' ...
    """
    header, hline, rows = _read_rows(path)
    _duplicates(path, header, hline)
    time_col: int | None = None
    scale = np.ones(len(header))
    pos_cols: dict[str, int] = {}
    rho_cols: dict[int, int] = {}
    q_cols: dict[str, int] = {}
    expected = ("expected t_s, x_m, y_m, z_m (IK; plus q0..q3 for pose designs) or t_s, "
                "rho_1_<unit>, ..., rho_n_<unit> (FK)")
    for c, name in enumerate(header):
        if name in _QUAT:
            q_cols[name] = c
            continue
        m = _COLUMN.match(name)
        if m is None:
            raise FileFormatError(path, f"unknown column; {expected}", line=hline, column=name)
        base, unit = m.group("name"), m.group("unit")
        if base == "t":
            scale[c] = _unit_factor(path, hline, name, unit, _TIME_UNITS, "time", "'t_s'")
            time_col = c
        elif base in ("x", "y", "z"):
            scale[c] = _unit_factor(path, hline, name, unit, _LENGTH_UNITS, "length",
                                    f"'{base}_m'")
            pos_cols[base] = c
        else:
            index = int(m.group("index"))
            if index < 1:
                raise FileFormatError(path, "inputs are numbered from 1", line=hline,
                                      column=name)
            if input_units is not None and index > len(input_units):
                raise FileFormatError(
                    path, f"the design has {len(input_units)} inputs, no input {index}",
                    line=hline, column=name)
            want = input_units[index - 1] if input_units is not None else None
            scale[c] = _input_unit(path, hline, name, index, unit, want)
            rho_cols[index] = c
    if time_col is None:
        raise FileFormatError(path, f"missing the time column 't_s'; {expected}", line=hline)
    if pos_cols and rho_cols:
        raise FileFormatError(path, "give either positions (x, y, z: IK) or inputs (rho_i: "
                              "FK), not both", line=hline)
    if not pos_cols and not rho_cols:
        raise FileFormatError(path, f"no position or input columns; {expected}", line=hline)
    if q_cols and not pos_cols:
        raise FileFormatError(path, "q0..q3 go with positions (an IK path of a pose design)",
                              line=hline, column=next(iter(q_cols)))
    if q_cols and principal != "pose":
        raise FileFormatError(path, "the design controls the position only (its orientation "
                              "is parasitic, solved for): remove q0..q3", line=hline,
                              column=next(iter(q_cols)))
    if q_cols and len(q_cols) != 4:
        missing = [q for q in _QUAT if q not in q_cols]
        raise FileFormatError(path, f"missing column(s) {', '.join(missing)} (an orientation "
                              "needs q0, q1, q2, q3)", line=hline)
    if pos_cols and len(pos_cols) != 3:
        missing = [f"{a}_m" for a in "xyz" if a not in pos_cols]
        raise FileFormatError(path, f"missing column(s) {', '.join(missing)}", line=hline)
    if rho_cols:
        n = len(input_units) if input_units is not None else max(rho_cols)
        missing = [k for k in range(1, n + 1) if k not in rho_cols]
        if missing:
            unit = (lambda k: input_units[k - 1]) if input_units is not None else (lambda k: "m")
            names = ", ".join(f"rho_{k}_{unit(k)}" for k in missing)
            raise FileFormatError(path, f"missing column(s) {names}", line=hline)
    if len(rows) < 2:
        raise FileFormatError(path, f"{len(rows)} data row(s): a path needs at least 2")
    data = _table(path, header, rows) * scale
    lines = [ln for ln, _ in rows]
    t = data[:, time_col]
    _check_time(path, t, lines, header[time_col], MIN_PATH_STEP_S)
    orientation = None
    if q_cols:
        q = data[:, [q_cols[k] for k in _QUAT]]
        norm = np.linalg.norm(q, axis=1)
        bad = np.flatnonzero(np.abs(norm - 1.0) > QUATERNION_FILE_TOL)
        if bad.size:
            k = int(bad[0])
            raise FileFormatError(path, f"quaternion norm {norm[k]:.6g}, must be 1 (to "
                                  f"{QUATERNION_FILE_TOL:g})", line=lines[k], column="q0")
        orientation = q / norm[:, None]
    if pos_cols:
        values = data[:, [pos_cols[a] for a in "xyz"]]
        kind = "position"
    else:
        values = data[:, [rho_cols[k] for k in sorted(rho_cols)]]
        kind = "inputs"
    return TimedPath(t, kind, values, orientation, source=str(path))


def write_path_csv(path: str | os.PathLike, timed_path: TimedPath,
                   input_units: Sequence[str] | None = None) -> None:
    """Write a :class:`TimedPath` as a path CSV (SI units), atomically.

    Parameters
    ----------
    path : path-like
    timed_path : TimedPath
    input_units : sequence of {"m", "rad"}, optional
        Units of the inputs of an FK path (default ``m`` for all).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import numpy as np
    >>> p = TimedPath(np.array([0.0, 0.5]), "position", np.array([[0, 0, 0.46], [0, 0, 0.47]]))
    >>> with tempfile.TemporaryDirectory() as d:
    ...     write_path_csv(pathlib.Path(d) / "p.csv", p)
    ...     print((pathlib.Path(d) / "p.csv").read_text().splitlines()[0])
    t_s,x_m,y_m,z_m
    """
    p = timed_path
    if p.kind == "position":
        names = ["x_m", "y_m", "z_m"]
        cols = [p.values]
        if p.orientation is not None:
            names += list(_QUAT)
            cols.append(p.orientation)
    else:
        n = p.values.shape[1]
        units = list(input_units) if input_units is not None else ["m"] * n
        names = [f"rho_{k + 1}_{units[k]}" for k in range(n)]
        cols = [p.values]
    table = np.column_stack([p.t, *cols])
    atomic_write_text(path, _csv_text(["t_s", *names], table))


def _csv_text(header: Sequence[str], table: NDArray[np.float64]) -> str:
    buf = io.StringIO()
    buf.write(",".join(header) + "\n")
    for row in table:
        buf.write(",".join(_fmt(v) for v in row) + "\n")
    return buf.getvalue()


def _fmt(v: float) -> str:
    if v == 0.0:
        return "0"
    return f"{v:.12g}"


# ---------------------------------------------------------------------------------------------
# set-point CSV
# ---------------------------------------------------------------------------------------------


def setpoint_header(input_units: Sequence[str]) -> list[str]:
    """Column names of the set-point CSV for inputs with the given units.

    Examples
    --------
    >>> ",".join(setpoint_header(["m", "m"]))
    't_s,rho_1_m,rho_2_m,rhodot_1_m_s,rhodot_2_m_s,x_m,y_m,z_m,q0,q1,q2,q3,parasitic_angle_deg,tilt_deg'
    """
    for u in input_units:
        if u not in ("m", "rad"):
            raise ValueError(f"input units must be 'm' or 'rad', got {u!r}")
    n = len(input_units)
    return (["t_s"] + [f"rho_{k + 1}_{input_units[k]}" for k in range(n)]
            + [f"rhodot_{k + 1}_{input_units[k]}_s" for k in range(n)]
            + ["x_m", "y_m", "z_m", *_QUAT, "parasitic_angle_deg", "tilt_deg"])


@dataclass(frozen=True)
class SetpointTable:
    """The contents of a set-point CSV (SI units; angles of the pose in rad).

    Attributes
    ----------
    t : (K,) time, s, uniformly spaced at the controller rate.
    inputs, input_rates : (K, n) actuator inputs (m or rad) and their rates (per s).
    position : (K, 3) platform position, m.
    quaternion : (K, 4) platform orientation, unit, scalar first.
    parasitic_angle, tilt : (K,) rad.
    input_units : tuple of str
    """

    t: NDArray[np.float64]
    inputs: NDArray[np.float64]
    input_rates: NDArray[np.float64]
    position: NDArray[np.float64]
    quaternion: NDArray[np.float64]
    parasitic_angle: NDArray[np.float64]
    tilt: NDArray[np.float64]
    input_units: tuple[str, ...]
    source: str = ""

    @property
    def rate(self) -> float:
        """Set-point rate, Hz (from the time column)."""
        return float(1.0 / np.median(np.diff(self.t))) if self.t.size > 1 else float("nan")


def write_setpoints_csv(path: str | os.PathLike, t: ArrayLike, inputs: ArrayLike,
                        input_rates: ArrayLike, position: ArrayLike, quaternion: ArrayLike,
                        parasitic_angle: ArrayLike, tilt: ArrayLike,
                        input_units: Sequence[str]) -> None:
    """Write a set-point CSV atomically (angles given in rad, written in degrees).

    Parameters
    ----------
    path : path-like
    t : (K,) s
    inputs, input_rates : (K, n) in the design's units (m or rad, per s)
    position : (K, 3) m
    quaternion : (K, 4) scalar first
    parasitic_angle, tilt : (K,) rad
    input_units : (n,) of {"m", "rad"}

    Raises
    ------
    ValueError
        Non-finite values (a set-point file never holds NaN) or inconsistent shapes.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import numpy as np
    >>> K = 3
    >>> with tempfile.TemporaryDirectory() as d:
    ...     f = pathlib.Path(d) / "sp.csv"
    ...     write_setpoints_csv(f, np.arange(K) * 0.01, np.full((K, 1), 0.3), np.zeros((K, 1)),
    ...                         np.zeros((K, 3)), np.tile([1.0, 0, 0, 0], (K, 1)), np.zeros(K),
    ...                         np.zeros(K), ["m"])
    ...     read_setpoints_csv(f).inputs[:, 0].tolist()
    [0.3, 0.3, 0.3]
    """
    t = np.asarray(t, dtype=float).reshape(-1)
    K = t.size
    n = len(input_units)
    arrays = {
        "inputs": (np.asarray(inputs, dtype=float), (K, n)),
        "input_rates": (np.asarray(input_rates, dtype=float), (K, n)),
        "position": (np.asarray(position, dtype=float), (K, 3)),
        "quaternion": (np.asarray(quaternion, dtype=float), (K, 4)),
        "parasitic_angle": (np.asarray(parasitic_angle, dtype=float).reshape(-1), (K,)),
        "tilt": (np.asarray(tilt, dtype=float).reshape(-1), (K,)),
    }
    for name, (a, shape) in arrays.items():
        if a.shape != shape:
            raise ValueError(f"{name} must have shape {shape}, got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"{name} has non-finite values: a set-point file must be complete")
    if not np.all(np.isfinite(t)):
        raise ValueError("t has non-finite values")
    table = np.column_stack([
        t, arrays["inputs"][0], arrays["input_rates"][0], arrays["position"][0],
        arrays["quaternion"][0], np.degrees(arrays["parasitic_angle"][0]),
        np.degrees(arrays["tilt"][0]),
    ])
    atomic_write_text(path, _csv_text(setpoint_header(input_units), table))


class SetPointError(FileFormatError):
    """A set-point file is malformed; the message is one line naming the line and column.

    A :class:`FileFormatError` (``path``, ``line``, ``column``, ``reason``), so that one
    ``except`` catches every malformed input file; its message names the column without
    quotes. Raised by the one set-point reader, :func:`parse_setpoint_csv` (behind
    :func:`read_setpoints_csv` and :func:`pcmkit.drivers.read_setpoints`).

    Attributes
    ----------
    source : str
        The file (also ``path``).
    line : int or None
        1-based line of the file (the header is line 1).
    column : str or None
    problem : str
        The problem alone (also ``reason``).

    Examples
    --------
    >>> str(SetPointError("a.csv", "not a number: 'x'", line=3, column="t_s"))
    "a.csv: line 3, column t_s: not a number: 'x'"
    """

    def __init__(self, source: str, problem: str, *, line: int | None = None,
                 column: str | None = None) -> None:
        super().__init__(source, problem, line=line, column=column)
        self.source = self.path
        self.problem = problem
        self.reason = problem
        where = []
        if line is not None:
            where.append(f"line {line}")
        if column is not None:
            where.append(f"column {column}")
        loc = (", ".join(where) + ": ") if where else ""
        self.args = (f"{self.source}: {loc}{problem}",)


#: Largest set-point file read, bytes (a day of 1 kHz rows is below it).
MAX_SETPOINT_FILE_BYTES = 512 * 1024 * 1024
_RHO = re.compile(r"^rho_(\d+)_(.*)$")


@dataclass(frozen=True)
class SetpointColumns:
    """What :func:`parse_setpoint_csv` read: the time, the inputs and the columns asked for.

    Attributes
    ----------
    t : (K,) s, strictly increasing.
    rho : (K, n) inputs in their units.
    lines : tuple of int
        The file line of each row (the header's line counts).
    rho_columns : tuple of str
        The input columns' names, input 1 first.
    units : tuple of str
        Each input's unit (``"m"`` or ``"rad"``).
    other : dict of str to (K,) array
        The further columns asked for, by name.
    """

    t: NDArray[np.float64]
    rho: NDArray[np.float64]
    lines: tuple[int, ...]
    rho_columns: tuple[str, ...]
    units: tuple[str, ...]
    other: dict[str, NDArray[np.float64]]


def read_setpoint_text(path: str | os.PathLike) -> tuple[str, str]:
    """The file name and text of a set-point CSV (at most :data:`MAX_SETPOINT_FILE_BYTES`).

    Raises
    ------
    SetPointError
        An empty name, a file that cannot be read, is not UTF-8 or is too large.

    Examples
    --------
    >>> try:
    ...     read_setpoint_text("/no/such/sp.csv")
    ... except SetPointError as exc:
    ...     print(exc)
    /no/such/sp.csv: cannot read the file: No such file or directory
    """
    source = os.fspath(path)
    if not source.strip():
        raise SetPointError(source, "empty file name")
    try:
        with open(source, encoding="utf-8-sig", newline="") as fh:
            text = fh.read(MAX_SETPOINT_FILE_BYTES + 1)
    except OSError as exc:
        raise SetPointError(source, f"cannot read the file: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        raise SetPointError(source, f"not a UTF-8 text file ({exc.reason})") from None
    if len(text) > MAX_SETPOINT_FILE_BYTES:
        raise SetPointError(source, f"larger than {MAX_SETPOINT_FILE_BYTES // 2**20} MiB: not "
                            "a set-point file for one run")
    return source, text


def parse_setpoint_csv(text: str, source: str = "<string>",
                       input_units: Sequence[str] | None = None, *,
                       input_names: Sequence[str] | None = None, design_name: str | None = None,
                       read: Sequence[str] = ()) -> SetpointColumns:
    """Parse a set-point CSV: the one reader of the format (``pcmkit trajectory`` writes it).

    The header names the columns; ``t_s`` and ``rho_1_<u>`` ... ``rho_n_<u>`` are read in
    any order, with ``<u>`` the unit of input i (``m`` or ``rad``), and so are the columns
    named in ``read``; every other column is ignored. Lines starting with ``#`` and blank
    lines are skipped. Each problem is one line naming the file, the line and the column.

    Parameters
    ----------
    text : str
    source : str
        The file, for messages.
    input_units : sequence of {"m", "rad"}, optional
        The design's input units; without them, the inputs and their units are those of the
        header's ``rho_<i>_<u>`` columns.
    input_names, design_name : optional
        The inputs' and the design's names, for messages.
    read : sequence of str
        Further columns that must be present and hold finite numbers.

    Returns
    -------
    SetpointColumns

    Raises
    ------
    SetPointError

    Examples
    --------
    >>> text = "t_s,note,rho_2_m,rho_1_m\\n0,a,0.3,0.31\\n0.5,b,0.3,0.32\\n"
    >>> cols = parse_setpoint_csv(text, "demo.csv", ["m", "m"])
    >>> cols.rho.tolist(), cols.lines
    ([[0.31, 0.3], [0.32, 0.3]], (2, 3))
    >>> parse_setpoint_csv("t_s,rho_1_m\\n0,0.3\\n", "demo.csv", ["m", "m"])
    ... # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    pcmkit.io.paths.SetPointError: demo.csv: line 1: missing column rho_2_m (input 2, in m)
    """
    rows = csv_rows(text, source, SetPointError)
    first = input_units[0] if input_units else "m"
    if not rows:
        raise SetPointError(source, "empty file: expected a header row "
                            f"(t_s,rho_1_{first},...) and set-points")
    header_line, header = rows[0]
    columns = [c.strip() for c in header]
    seen: dict[str, int] = {}
    for j, c in enumerate(columns):
        if not c:
            raise SetPointError(source, f"header field {j + 1} is empty", line=header_line)
        if c in seen:
            raise SetPointError(source, "duplicate column", line=header_line, column=c)
        seen[c] = j
    if "t_s" not in seen:
        raise SetPointError(source, "missing column t_s (time, s)", line=header_line)
    found = [(int(m.group(1)), m.group(2), j) for j, c in enumerate(columns)
             if (m := _RHO.match(c))]
    if input_units is None:  # the header says: rho_1 ... rho_n, each in m or rad
        input_units = _units_of(columns, source, header_line)
    units = tuple(str(u) for u in input_units)
    n = len(units)
    design = design_name or "the design"

    def named(i: int) -> str:
        return f" ({input_names[i - 1]})" if input_names else ""

    rho_col: dict[int, int] = {}
    for i, unit, j in found:
        c = columns[j]
        if not 1 <= i <= n:
            raise SetPointError(source, f"{design} has {n} inputs (rho_1 ... rho_{n}), this "
                                f"column is for input {i}", line=header_line, column=c)
        if unit != units[i - 1]:
            of = f" of {design_name}" if design_name else ""
            raise SetPointError(source, f"input {i}{named(i)}{of} is in {units[i - 1]}: "
                                f"expected rho_{i}_{units[i - 1]}", line=header_line, column=c)
        if i in rho_col:
            raise SetPointError(source, f"a second column for input {i}", line=header_line,
                                column=c)
        rho_col[i] = j
    for i in range(1, n + 1):
        if i not in rho_col:
            name = f", {input_names[i - 1]}" if input_names else ""
            raise SetPointError(source, f"missing column rho_{i}_{units[i - 1]} (input {i}"
                                f"{name}, in {units[i - 1]})", line=header_line)
    for c in read:
        if c not in seen:
            raise SetPointError(source, f"missing column {c}", line=header_line)
    if len(rows) < 2:
        raise SetPointError(source, "no set-points after the header")
    wanted = ([("t_s", seen["t_s"])] + [(columns[rho_col[i]], rho_col[i])
                                        for i in range(1, n + 1)]
              + [(c, seen[c]) for c in read])
    values = np.empty((len(rows) - 1, len(wanted)))
    lines = []
    for r, (line, fields) in enumerate(rows[1:]):
        if len(fields) != len(columns):
            raise SetPointError(source, f"expected {len(columns)} fields (as in the header), "
                                f"got {len(fields)}", line=line)
        for q, (name, j) in enumerate(wanted):
            values[r, q] = _setpoint_number(fields[j], source, line, name)
        lines.append(line)
    t = values[:, 0]
    for r in range(1, t.size):
        if not t[r] > t[r - 1]:
            raise SetPointError(source, f"time must increase strictly: {t[r]:g} s after "
                                f"{t[r - 1]:g} s on line {lines[r - 1]}", line=lines[r],
                                column="t_s")
    return SetpointColumns(
        t=t, rho=values[:, 1:1 + n], lines=tuple(lines),
        rho_columns=tuple(name for name, _ in wanted[1:1 + n]), units=units,
        other={c: values[:, 1 + n + k] for k, c in enumerate(read)})


def _setpoint_number(text: str, source: str, line: int, column: str) -> float:
    s = text.strip()
    if not s:
        raise SetPointError(source, "missing value", line=line, column=column)
    try:
        x = float(s)
    except ValueError:
        raise SetPointError(source, f"not a number: {s!r}", line=line, column=column) from None
    if not math.isfinite(x):
        raise SetPointError(source, f"must be a finite number, got {s!r}", line=line,
                            column=column)
    return x


def _units_of(columns: Sequence[str], source: str, header_line: int) -> list[str]:
    """The units of a header's ``rho_<i>_<u>`` columns, input 1 first (each m or rad)."""
    found: dict[int, str] = {}
    for c in columns:
        m = _RHO.match(c.strip())
        if m is None:
            continue
        if m.group(2) not in ("m", "rad"):
            raise SetPointError(source, f"input {m.group(1)}: the unit must be m or rad",
                                line=header_line, column=c.strip())
        found[int(m.group(1))] = m.group(2)
    if not found:
        raise SetPointError(source, "missing column rho_1_m or rho_1_rad (input 1)",
                            line=header_line)
    return [found.get(i, "m") for i in range(1, max(found) + 1)]


def _header_units(text: str, source: str) -> list[str]:
    """:func:`_units_of` the header line of a set-point text (the rows are not split)."""
    pos, lineno = 0, 1
    while pos <= len(text):
        brk = _LINE_BREAK.search(text, pos)
        end = brk.start() if brk else len(text)
        line = text[pos:end].strip()
        if line and not line.startswith("#"):
            return _units_of(csv_rows(line, source, SetPointError)[0][1], source, lineno)
        if brk is None:
            break
        pos, lineno = brk.end(), lineno + 1
    raise SetPointError(source, "empty file: expected a header row (t_s,rho_1_m,...) and "
                        "set-points")


def read_setpoints_csv(path: str | os.PathLike,
                       input_units: Sequence[str] | None = None) -> SetpointTable:
    """Read a set-point CSV with its rates and poses (``pcmkit trajectory``'s columns).

    Every column of :func:`setpoint_header` must be present (in any order; others are
    ignored); the parsing is :func:`parse_setpoint_csv`'s, as for ``pcmkit run``.

    Parameters
    ----------
    path : path-like
    input_units : sequence of {"m", "rad"}, optional
        The design's input units. Without them, the number of inputs and their units are
        taken from the header.

    Returns
    -------
    SetpointTable

    Raises
    ------
    SetPointError
        A missing column or one in the wrong unit (naming it), bad values (line and column),
        time not strictly increasing, non-unit quaternions, fewer than 2 rows.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     f = pathlib.Path(d) / "sp.csv"
    ...     _ = f.write_text("t_s,rho_1_m\\n0,0.3\\n1,0.31\\n")
    ...     read_setpoints_csv(f, ["m"])  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    pcmkit.io.paths.SetPointError: ...sp.csv: line 1: missing column rhodot_1_m_s
    """
    source, text = read_setpoint_text(path)
    units = list(input_units) if input_units is not None else None
    if units is None:  # the inputs come from the header's rho columns
        units = _header_units(text, source)
    n = len(units)
    extra = setpoint_header(units)[1 + n:]
    cols = parse_setpoint_csv(text, source, units, read=extra)
    if cols.t.size < 2:
        raise SetPointError(source, f"{cols.t.size} set-point(s): expected at least 2")
    o = cols.other
    q = np.column_stack([o[c] for c in _QUAT])
    norm = np.linalg.norm(q, axis=1)
    bad = np.flatnonzero(np.abs(norm - 1.0) > QUATERNION_FILE_TOL)
    if bad.size:
        k = int(bad[0])
        raise SetPointError(source, f"quaternion norm {norm[k]:.6g}, must be 1",
                            line=cols.lines[k], column="q0")
    return SetpointTable(
        t=cols.t,
        inputs=cols.rho,
        input_rates=np.column_stack([o[f"rhodot_{i + 1}_{u}_s"] for i, u in enumerate(units)]),
        position=np.column_stack([o["x_m"], o["y_m"], o["z_m"]]),
        quaternion=q / norm[:, None],
        parasitic_angle=np.radians(o["parasitic_angle_deg"]),
        tilt=np.radians(o["tilt_deg"]),
        input_units=tuple(units),
        source=source,
    )

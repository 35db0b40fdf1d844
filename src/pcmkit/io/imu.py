"""IMU logs: the text export of Xsens MT Manager, and a generic CSV.

**MT Manager text export** (``File > Export`` of an ``.mtb`` recording, tab-separated):

* a block of comment lines starting with ``//``, in one of two layouts. The older one (MT
  Manager 4, also the form OpenSim's Xsens reader takes) is flat::

      // Start Time: Unknown
      // Update Rate: 100.0Hz
      // Filter Profile: human (46.1)
      // Option Flags: AHS Disabled ICC Disabled
      // Firmware Version: 4.0.2

  the newer one groups indented entries under headings (``// General information:``,
  ``//  MT Manager version: ...``, ``// Device information:``, ``//  DeviceId: ...``,
  ``// Device settings:``, ``//  Update Rate: 100.0Hz``, ``// Coordinate system: ENU``). In
  both, any ``key: value`` line is kept in :attr:`ImuLog.metadata` (keys lower case, the
  first of a repeated key), and the update rate, the coordinate system (ENU, NED or NWU) and
  the device id are recognised;
* one header row naming the columns, then one row per sample. Only the outputs selected in
  MT Manager appear; a value that was not available in a packet is an empty field (the older
  layout exported from MTw recordings leaves ``SampleTimeFine`` and the UTC columns empty in
  every row). A trailing tab at the end of a row is allowed.

Columns used (others, e.g. ``Acc_X``, ``Gyr_Y``, ``Mag_Z``, ``Status``, are kept as numbers
in :attr:`ImuLog.extra`, blank -> NaN):

===================================== ==========================================================
``PacketCounter``                     16-bit packet counter (wraps 65535 -> 0; unwrapped here)
``SampleTimeFine``                    sample time, 10 kHz ticks, 32-bit (wraps; unwrapped here)
``Quat_q0 .. Quat_q3``                orientation of the sensor frame S in the earth frame G,
                                      unit quaternion, scalar first (v_G = R(q) v_S)
``Roll, Pitch, Yaw`` (or ``Euler_X``  the same orientation as Z-Y-X Euler angles, deg:
``.. Euler_Z``)                       R = Rz(yaw) Ry(pitch) Rx(roll)
``Mat[r][c]``                         the same orientation as a rotation matrix
===================================== ==========================================================

The time of a sample is ``SampleTimeFine / 10000`` s; without that column, or when it is
empty in every row, the unwrapped ``PacketCounter`` divided by the ``// Update Rate`` of the
header (:attr:`ImuLog.time_source` says which). The orientation comes from the quaternion,
else the Euler angles, else the matrix. Rows whose time or orientation is blank are dropped
and counted (:attr:`ImuLog.n_dropped`).

**Generic CSV** (comma-separated, header with units): ``t_s`` (or ``t_ms``), then either
``q0,q1,q2,q3`` (scalar first) or ``roll_deg,pitch_deg,yaw_deg`` (or ``_rad``; Z-Y-X as
above). No blank fields.

Both readers raise :class:`~pcmkit.io.paths.FileFormatError` with the line and the column.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .paths import FileFormatError, _read_rows, _table, atomic_write_text, read_text

__all__ = [
    "ImuLog",
    "read_imu",
    "read_mtmanager",
    "read_imu_csv",
    "write_mtmanager",
    "quaternion_from_euler_zyx",
    "euler_zyx_from_quaternion",
    "SAMPLE_TIME_FINE_HZ",
]

#: Tick rate of ``SampleTimeFine``, Hz.
SAMPLE_TIME_FINE_HZ = 10_000.0
_PACKET_WRAP = 65536
_STF_WRAP = 2**32
_QUAT_COLS = ("Quat_q0", "Quat_q1", "Quat_q2", "Quat_q3")
_EULER_SETS = (("Roll", "Pitch", "Yaw"), ("Euler_X", "Euler_Y", "Euler_Z"))
_MAT_COLS = tuple(f"Mat[{r}][{c}]" for c in (1, 2, 3) for r in (1, 2, 3))
_FRAMES = ("ENU", "NED", "NWU")
#: Tolerance on the norm of a logged quaternion (the export has 6 decimals).
IMU_QUATERNION_TOL = 1e-2


@dataclass(frozen=True)
class ImuLog:
    """An orientation log of one IMU.

    Attributes
    ----------
    t : (K,) time of each sample from the first kept sample, s (``t[0] == 0``).
    quaternion : (K, 4) sensor orientation in the earth frame, unit, scalar first, signs
        made continuous (consecutive samples have a positive dot product).
    start_time : float
        Absolute time of the first kept sample in the log's own clock, s
        (``SampleTimeFine / 10000`` or ``PacketCounter / rate``, or the CSV's ``t``).
    frame : str or None
        Earth-frame convention stated in the header (``"ENU"``, ``"NED"``, ``"NWU"``).
    update_rate : float or None
        Hz, from the header.
    device_id : str or None
    metadata : dict
        All ``key: value`` comment lines (keys lower case).
    time_source, orientation_source : str
        The columns the time and the orientation were taken from.
    packet_counter : (K,) int or None
        Unwrapped packet counter of the kept samples.
    n_dropped : int
        Rows dropped for a blank time or orientation.
    n_missing_packets : int
        Gaps in the packet counter (packets the recording lost).
    extra : dict of str -> (K,) array
        The other numeric columns (NaN where blank).
    source : str
        The file.
    """

    t: NDArray[np.float64]
    quaternion: NDArray[np.float64]
    start_time: float = 0.0
    frame: str | None = None
    update_rate: float | None = None
    device_id: str | None = None
    metadata: dict[str, str] = field(default_factory=dict)
    time_source: str = ""
    orientation_source: str = ""
    packet_counter: NDArray[np.int64] | None = None
    n_dropped: int = 0
    n_missing_packets: int = 0
    extra: dict[str, NDArray[np.float64]] = field(default_factory=dict)
    source: str = ""

    @property
    def n_samples(self) -> int:
        """Number of samples."""
        return int(self.t.size)

    @property
    def duration(self) -> float:
        """t[-1] - t[0], s."""
        return float(self.t[-1] - self.t[0]) if self.t.size else 0.0


# ---------------------------------------------------------------------------------------------
# rotations (vectorised, degrees at the interface of the Euler functions)
# ---------------------------------------------------------------------------------------------


def quaternion_from_euler_zyx(roll: ArrayLike, pitch: ArrayLike, yaw: ArrayLike,
                              degrees: bool = True) -> NDArray[np.float64]:
    """Quaternions (scalar first) of Z-Y-X Euler angles: R = Rz(yaw) Ry(pitch) Rx(roll).

    This is the convention of Xsens' Roll/Pitch/Yaw outputs.

    Parameters
    ----------
    roll, pitch, yaw : array_like, same shape
    degrees : bool
        Angles in degrees (default) or radians.

    Returns
    -------
    (..., 4) array

    Examples
    --------
    >>> import numpy as np
    >>> q = quaternion_from_euler_zyx(0.0, 0.0, 90.0)
    >>> bool(np.allclose(q, [np.cos(np.pi / 4), 0, 0, np.sin(np.pi / 4)]))
    True
    """
    r, p, y = (np.asarray(a, dtype=float) for a in (roll, pitch, yaw))
    if degrees:
        r, p, y = np.radians(r), np.radians(p), np.radians(y)
    cr, sr = np.cos(r / 2), np.sin(r / 2)
    cp, sp = np.cos(p / 2), np.sin(p / 2)
    cy, sy = np.cos(y / 2), np.sin(y / 2)
    return np.stack([
        cy * cp * cr + sy * sp * sr,
        cy * cp * sr - sy * sp * cr,
        cy * sp * cr + sy * cp * sr,
        sy * cp * cr - cy * sp * sr,
    ], axis=-1)


def euler_zyx_from_quaternion(q: ArrayLike, degrees: bool = True
                              ) -> tuple[NDArray[np.float64], NDArray[np.float64],
                                         NDArray[np.float64]]:
    """Roll, pitch, yaw (Z-Y-X) of quaternions (scalar first); inverse of
    :func:`quaternion_from_euler_zyx` (pitch in [-90, 90] deg).

    Examples
    --------
    >>> import numpy as np
    >>> r, p, y = euler_zyx_from_quaternion(quaternion_from_euler_zyx(10.0, -20.0, 30.0))
    >>> [round(float(a), 9) for a in (r, p, y)]
    [10.0, -20.0, 30.0]
    """
    q = np.asarray(q, dtype=float)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    if degrees:
        return np.degrees(roll), np.degrees(pitch), np.degrees(yaw)
    return roll, pitch, yaw


def _quaternions_from_matrices(R: NDArray[np.float64]) -> NDArray[np.float64]:
    from ..rotations import quaternion_from_matrix

    return np.array([quaternion_from_matrix(m) for m in R]).reshape(-1, 4)


def _continuous(q: NDArray[np.float64]) -> NDArray[np.float64]:
    """Flip signs so that consecutive quaternions have a positive dot product."""
    q = q.copy()
    if q.shape[0] == 0:
        return q
    if q[0, 0] < 0:
        q[0] = -q[0]
    dots = np.einsum("ij,ij->i", q[1:], q[:-1])
    flips = np.concatenate([[False], dots < 0])
    sign = np.where(np.cumsum(flips) % 2 == 1, -1.0, 1.0)
    return q * sign[:, None]


# ---------------------------------------------------------------------------------------------
# readers
# ---------------------------------------------------------------------------------------------


def read_imu(path: str | os.PathLike) -> ImuLog:
    """Read an IMU log: an MT Manager text export, or a generic CSV (chosen by content).

    A file whose first non-empty line starts with ``//`` or whose header names an Xsens
    column (``PacketCounter``, ``SampleTimeFine``, ``Quat_q0``, ``Roll``, ...) is read as MT
    Manager export, otherwise as generic CSV.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     f = pathlib.Path(d) / "imu.csv"
    ...     _ = f.write_text("t_s,q0,q1,q2,q3\\n10,1,0,0,0\\n10.01,1,0,0,0\\n")
    ...     log = read_imu(f)
    >>> log.t.round(9).tolist(), log.start_time
    ([0.0, 0.01], 10.0)
    """
    try:
        with open(path, encoding="utf-8-sig", errors="replace") as fh:
            head = fh.read(65536)
    except FileNotFoundError:
        raise FileFormatError(path, "no such file") from None
    except IsADirectoryError:
        raise FileFormatError(path, "is a directory, not a file") from None
    except OSError as exc:
        raise FileFormatError(path, f"cannot read: {exc.strerror or exc}") from None
    first = next((ln.strip() for ln in head.splitlines() if ln.strip()), "")
    xsens_names = {"PacketCounter", "SampleTimeFine", "Quat_q0", "Roll", "Euler_X",
                   "Mat[1][1]"}
    names = {f.strip() for f in re.split(r"[\t;,]", first)}
    if first.startswith("//") or names & xsens_names:
        return read_mtmanager(path)
    return read_imu_csv(path)


def read_mtmanager(path: str | os.PathLike) -> ImuLog:
    """Read the text export of Xsens MT Manager (see the module docstring for the layout).

    Parameters
    ----------
    path : path-like

    Returns
    -------
    ImuLog

    Raises
    ------
    FileFormatError
        No header row, no orientation columns (naming the accepted sets), no time column,
        a non-number in a time/orientation column, time going backwards, a non-unit
        quaternion; the message names the line and the column.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> text = ("// Update Rate: 100.0Hz\\n"
    ...         "PacketCounter\\tSampleTimeFine\\tQuat_q0\\tQuat_q1\\tQuat_q2\\tQuat_q3\\n"
    ...         "65535\\t100\\t\\t\\t\\t\\n"
    ...         "00000\\t200\\t1.0\\t0.0\\t0.0\\t0.0\\n"
    ...         "00001\\t300\\t1.0\\t0.0\\t0.0\\t0.0\\n")
    >>> with tempfile.TemporaryDirectory() as d:
    ...     f = pathlib.Path(d) / "mt.txt"
    ...     _ = f.write_text(text)
    ...     log = read_mtmanager(f)
    >>> log.t.tolist(), log.packet_counter.tolist(), log.n_dropped, log.update_rate
    ([0.0, 0.01], [65536, 65537], 1, 100.0)

    The older layout with ``SampleTimeFine`` empty throughout is timed by the packet counter:

    >>> text = ("// Start Time: Unknown\\n// Update Rate: 100.0Hz\\n"
    ...         "PacketCounter\\tSampleTimeFine\\tQuat_q0\\tQuat_q1\\tQuat_q2\\tQuat_q3\\n"
    ...         "65535\\t\\t1.0\\t0.0\\t0.0\\t0.0\\n"
    ...         "00001\\t\\t1.0\\t0.0\\t0.0\\t0.0\\n")
    >>> with tempfile.TemporaryDirectory() as d:
    ...     f = pathlib.Path(d) / "old.txt"
    ...     _ = f.write_text(text)
    ...     log = read_mtmanager(f)
    >>> log.t.tolist(), log.time_source, log.n_missing_packets
    ([0.0, 0.02], 'PacketCounter / Update Rate', 1)
    """
    text = read_text(path)
    metadata: dict[str, str] = {}
    header: list[str] | None = None
    header_line = 0
    delim = "\t"
    rows: list[tuple[int, list[str]]] = []
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line:
            continue
        if line.startswith("//"):
            if header is None:
                body = line[2:].strip()
                if ":" in body:
                    key, value = body.split(":", 1)
                    key = " ".join(key.split()).lower()
                    metadata.setdefault(key, value.strip())
            continue
        if header is None:
            delim = "\t" if "\t" in raw else ";" if ";" in raw else ","
            names = [f.strip() for f in raw.rstrip("\r\n").split(delim)]
            while names and not names[-1]:
                names.pop()
            header, header_line = names, lineno
        else:
            rows.append((lineno, raw.rstrip("\r\n").split(delim)))
    if header is None:
        raise FileFormatError(path, "no header row: expected a tab-separated row of column "
                              "names (PacketCounter, SampleTimeFine, Quat_q0, ...) after the "
                              "// comment lines")
    seen: set[str] = set()
    for name in header:
        if not name:
            raise FileFormatError(path, "a column has no name", line=header_line)
        if name in seen:
            raise FileFormatError(path, "column appears twice", line=header_line, column=name)
        seen.add(name)
    col = {name: k for k, name in enumerate(header)}

    # the orientation columns
    if any(c in col for c in _QUAT_COLS):
        orient_cols = _QUAT_COLS
        source = "Quat_q0..Quat_q3"
    elif any(c in col for s in _EULER_SETS for c in s):
        orient_cols = next(s for s in _EULER_SETS if any(c in col for c in s))
        source = ", ".join(orient_cols)
    elif any(c in col for c in _MAT_COLS):
        orient_cols = _MAT_COLS
        source = "Mat[1][1]..Mat[3][3]"
    else:
        raise FileFormatError(
            path, "no orientation columns: expected Quat_q0, Quat_q1, Quat_q2, Quat_q3 "
            "(quaternion), or Roll, Pitch, Yaw (Euler angles, deg), or Mat[1][1]..Mat[3][3] "
            f"(rotation matrix); the header has {', '.join(header[:12])}"
            + (", ..." if len(header) > 12 else ""), line=header_line)
    missing = [c for c in orient_cols if c not in col]
    if missing:
        raise FileFormatError(path, f"missing orientation column(s) {', '.join(missing)}",
                              line=header_line)
    rate = _parse_rate(metadata)

    # read the columns: time and orientation strictly, the others leniently
    K = len(rows)
    ncol = len(header)
    strict = set(orient_cols) | {"PacketCounter", "SampleTimeFine"}
    data = np.full((K, ncol), np.nan)
    lines = np.array([ln for ln, _ in rows], dtype=np.int64)
    for r, (lineno, fields) in enumerate(rows):
        if len(fields) > ncol and any(f.strip() for f in fields[ncol:]):
            raise FileFormatError(path, f"{len(fields)} fields, the header has {ncol} columns",
                                  line=lineno)
        for c, text_value in enumerate(fields[:ncol]):
            s = text_value.strip()
            if not s:
                continue
            try:
                v = float(s)
            except ValueError:
                if header[c] in strict:
                    raise FileFormatError(path, f"{s!r} is not a number", line=lineno,
                                          column=header[c]) from None
                continue
            if not math.isfinite(v):
                if header[c] in strict:
                    raise FileFormatError(path, f"not a finite number ({s!r})", line=lineno,
                                          column=header[c])
                continue
            data[r, c] = v

    counter = None
    n_missing = 0
    if "PacketCounter" in col:
        pc = data[:, col["PacketCounter"]]
        have = np.isfinite(pc)
        for r in np.flatnonzero(have):
            v = pc[r]
            if v != int(v) or not 0 <= v < _PACKET_WRAP:
                raise FileFormatError(path, f"{v:g} is not a 16-bit packet count (0..65535)",
                                      line=int(lines[r]), column="PacketCounter")
        counter_all = np.full(K, -1, dtype=np.int64)
        idx = np.flatnonzero(have)
        if idx.size:
            raw_pc = pc[idx].astype(np.int64)
            step = np.diff(raw_pc) % _PACKET_WRAP
            dup = np.flatnonzero(step == 0)
            if dup.size:
                r = int(idx[dup[0] + 1])
                raise FileFormatError(path, f"packet {int(pc[r])} repeats the previous row's",
                                      line=int(lines[r]), column="PacketCounter")
            # more than half the counter's range between two rows: it went back, not around
            back = np.flatnonzero(step > _PACKET_WRAP // 2)
            if back.size:
                r, p = int(idx[back[0] + 1]), int(idx[back[0]])
                raise FileFormatError(path, f"packet {int(pc[r])} is not after the previous "
                                      f"row's {int(pc[p])} (the counter goes back; it wraps "
                                      "from 65535 to 0)", line=int(lines[r]),
                                      column="PacketCounter")
            n_missing = int(np.sum(step - 1))
            counter_all[idx] = raw_pc[0] + np.concatenate([[0], np.cumsum(step)])
        counter = counter_all

    # an exported but empty SampleTimeFine (older layout, MTw recordings) times nothing
    has_stf = "SampleTimeFine" in col and bool(np.isfinite(data[:, col.get(
        "SampleTimeFine", 0)]).any())
    if has_stf:
        stf = data[:, col["SampleTimeFine"]]
        idx = np.flatnonzero(np.isfinite(stf))
        t_all = np.full(K, np.nan)
        if idx.size:
            raw_t = stf[idx]
            for r in idx:
                v = stf[r]
                if v != int(v) or not 0 <= v < _STF_WRAP:
                    raise FileFormatError(path, f"{v:g} is not a 32-bit tick count",
                                          line=int(lines[r]), column="SampleTimeFine")
            step = np.diff(raw_t) % _STF_WRAP
            back = np.flatnonzero((step == 0) | (step > _STF_WRAP // 2))
            if back.size:
                r = int(idx[back[0] + 1])
                raise FileFormatError(path, f"time {stf[r]:.0f} ticks is not after the "
                                      f"previous row's {stf[idx[back[0]]]:.0f} (time must "
                                      "increase)", line=int(lines[r]), column="SampleTimeFine")
            t_all[idx] = raw_t[0] + np.concatenate([[0.0], np.cumsum(step)])
        t_unit = 1.0 / SAMPLE_TIME_FINE_HZ  # t_all in ticks: exact integers
        time_source = "SampleTimeFine"
    elif counter is not None:
        if rate is None:
            why = ("is empty in every row" if "SampleTimeFine" in col else "is not exported")
            raise FileFormatError(path, f"no time: SampleTimeFine {why} and the "
                                  "'// Update Rate: ...Hz' line that would time PacketCounter "
                                  "is missing", line=header_line,
                                  column="SampleTimeFine" if "SampleTimeFine" in col
                                  else "PacketCounter")
        t_all = np.where(counter >= 0, counter, np.nan).astype(float)
        t_unit = 1.0 / rate
        time_source = "PacketCounter / Update Rate"
    elif "SampleTimeFine" in col:
        raise FileFormatError(path, "no time: empty in every row, and there is no PacketCounter "
                              "column to time the samples with the '// Update Rate'",
                              line=header_line, column="SampleTimeFine")
    else:
        raise FileFormatError(path, "no time column: expected SampleTimeFine (10 kHz ticks) "
                              "or PacketCounter (with a '// Update Rate: ...Hz' line)",
                              line=header_line)

    o = data[:, [col[c] for c in orient_cols]]
    keep = np.isfinite(t_all) & np.all(np.isfinite(o), axis=1)
    n_dropped = int(K - keep.sum())
    if not keep.any():
        blank = ("PacketCounter" if time_source.startswith("PacketCounter") else time_source) \
            if not np.isfinite(t_all).any() else next(
                (c for c in orient_cols if not np.isfinite(data[:, col[c]]).any()), None)
        why = f": {blank} is empty in every row" if blank is not None else ""
        raise FileFormatError(path, f"no sample has both a time and an orientation "
                              f"({K} data rows){why}", line=header_line, column=blank)
    o, t_kept, kept_lines = o[keep], t_all[keep], lines[keep]
    if orient_cols == _QUAT_COLS:
        q = o
    elif orient_cols in _EULER_SETS:
        q = quaternion_from_euler_zyx(o[:, 0], o[:, 1], o[:, 2])
    else:
        R = o.reshape(-1, 3, 3).transpose(0, 2, 1)  # columns were Mat[r][c], c-major
        err = np.abs(np.einsum("kji,kjl->kil", R, R) - np.eye(3)).max(axis=(1, 2))
        bad = np.flatnonzero((err > IMU_QUATERNION_TOL) | (np.linalg.det(R) < 0))
        if bad.size:
            raise FileFormatError(path, "not a rotation matrix", line=int(kept_lines[bad[0]]),
                                  column="Mat[1][1]")
        q = _quaternions_from_matrices(R)
    norm = np.linalg.norm(q, axis=1)
    bad = np.flatnonzero(np.abs(norm - 1.0) > IMU_QUATERNION_TOL)
    if bad.size:
        k = int(bad[0])
        raise FileFormatError(path, f"quaternion norm {norm[k]:.6g}, must be 1",
                              line=int(kept_lines[k]), column=orient_cols[0])
    q = _continuous(q / norm[:, None])
    extra = {name: data[keep, k] for name, k in col.items()
             if name not in strict}
    frame = _parse_frame(metadata)
    device = next((v for k, v in metadata.items()
                   if k.replace(" ", "").replace("_", "") in ("deviceid", "device")), None)
    return ImuLog(
        t=(t_kept - t_kept[0]) * t_unit,
        quaternion=q,
        start_time=float(t_kept[0] * t_unit),
        frame=frame,
        update_rate=rate,
        device_id=device,
        metadata=metadata,
        time_source=time_source,
        orientation_source=source,
        packet_counter=counter[keep] if counter is not None else None,
        n_dropped=n_dropped,
        n_missing_packets=n_missing,
        extra=extra,
        source=str(path),
    )


def _parse_rate(metadata: dict[str, str]) -> float | None:
    for key, value in metadata.items():
        if "update rate" in key or "output rate" in key or key == "sample rate":
            m = re.search(r"([0-9]*\.?[0-9]+(?:[eE][-+]?\d+)?)", value)
            if m and float(m.group(1)) > 0:
                return float(m.group(1))
    return None


def _parse_frame(metadata: dict[str, str]) -> str | None:
    for key, value in metadata.items():
        if "coordinate" in key or "orientation" in key or "frame" in key:
            m = re.search(r"\b(ENU|NED|NWU)\b", value.upper())
            if m:
                return m.group(1)
    return None


def read_imu_csv(path: str | os.PathLike) -> ImuLog:
    """Read a generic IMU CSV: ``t_s`` (or ``t_ms``) and ``q0..q3`` or ``roll/pitch/yaw``.

    Parameters
    ----------
    path : path-like
        Comma-separated, a header with units: ``t_s,q0,q1,q2,q3`` (unit quaternion, scalar
        first, sensor in earth frame), or ``t_s,roll_deg,pitch_deg,yaw_deg`` (Z-Y-X Euler
        angles; ``_rad`` also accepted). Lines starting with ``#`` are comments.

    Returns
    -------
    ImuLog

    Raises
    ------
    FileFormatError
        Unknown or missing columns (naming the accepted ones), missing units, blank fields,
        non-numbers, NaN, time not strictly increasing, non-unit quaternions.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     f = pathlib.Path(d) / "imu.csv"
    ...     _ = f.write_text("t_ms,roll_deg,pitch_deg,yaw_deg\\n0,0,0,0\\n10,1,0,0\\n")
    ...     log = read_imu_csv(f)
    >>> log.t.tolist(), round(float(log.quaternion[1, 1]), 6)
    ([0.0, 0.01], 0.008727)
    """
    header, hline, rows = _read_rows(path)
    accepted = ("expected t_s (or t_ms) and either q0, q1, q2, q3 or roll_deg, pitch_deg, "
                "yaw_deg (or _rad)")
    seen: set[str] = set()
    time_col = None
    t_scale = 1.0
    q_cols: dict[str, int] = {}
    e_cols: dict[str, tuple[int, float]] = {}
    for c, name in enumerate(header):
        if name in seen:
            raise FileFormatError(path, "column appears twice", line=hline, column=name)
        seen.add(name)
        if name in ("t_s", "t_ms"):
            time_col, t_scale = c, (1.0 if name == "t_s" else 1e-3)
        elif name in ("q0", "q1", "q2", "q3"):
            q_cols[name] = c
        elif (m := re.fullmatch(r"(roll|pitch|yaw)_(deg|rad)", name)) is not None:
            e_cols[m.group(1)] = (c, 1.0 if m.group(2) == "deg" else 180.0 / math.pi)
        elif name in ("t", "roll", "pitch", "yaw", "time"):
            raise FileFormatError(path, f"no unit; {accepted}", line=hline, column=name)
        else:
            raise FileFormatError(path, f"unknown column; {accepted}", line=hline, column=name)
    if time_col is None:
        raise FileFormatError(path, f"missing the time column; {accepted}", line=hline)
    if q_cols and e_cols:
        raise FileFormatError(path, "give a quaternion or Euler angles, not both", line=hline)
    if q_cols and len(q_cols) != 4:
        missing = [q for q in ("q0", "q1", "q2", "q3") if q not in q_cols]
        raise FileFormatError(path, f"missing column(s) {', '.join(missing)}", line=hline)
    if e_cols and len(e_cols) != 3:
        missing = [f"{a}_deg" for a in ("roll", "pitch", "yaw") if a not in e_cols]
        raise FileFormatError(path, f"missing column(s) {', '.join(missing)}", line=hline)
    if not q_cols and not e_cols:
        raise FileFormatError(path, f"no orientation columns; {accepted}", line=hline)
    if len(rows) < 2:
        raise FileFormatError(path, f"{len(rows)} data row(s): expected at least 2")
    data = _table(path, header, rows)
    lines = [ln for ln, _ in rows]
    t = data[:, time_col] * t_scale
    for k in range(1, t.size):
        if not t[k] > t[k - 1]:
            raise FileFormatError(path, f"time {t[k]:.9g} s is not after the previous row's "
                                  f"{t[k - 1]:.9g} s", line=lines[k], column=header[time_col])
    if q_cols:
        q = data[:, [q_cols[k] for k in ("q0", "q1", "q2", "q3")]]
        src = "q0..q3"
    else:
        ang = [data[:, e_cols[a][0]] * e_cols[a][1] for a in ("roll", "pitch", "yaw")]
        q = quaternion_from_euler_zyx(*ang)
        src = "roll, pitch, yaw"
    norm = np.linalg.norm(q, axis=1)
    bad = np.flatnonzero(np.abs(norm - 1.0) > IMU_QUATERNION_TOL)
    if bad.size:
        k = int(bad[0])
        raise FileFormatError(path, f"quaternion norm {norm[k]:.6g}, must be 1", line=lines[k],
                              column="q0")
    return ImuLog(t=t - t[0], quaternion=_continuous(q / norm[:, None]), start_time=float(t[0]),
                  time_source=header[time_col], orientation_source=src, source=str(path))


# ---------------------------------------------------------------------------------------------
# writer (synthetic logs, tests, the simulator)
# ---------------------------------------------------------------------------------------------


def write_mtmanager(path: str | os.PathLike, t: ArrayLike, quaternion: ArrayLike, *,
                    update_rate: float | None = None, packet_start: int = 0,
                    sample_time_start: int = 0, euler: bool = True,
                    extra: dict[str, ArrayLike] | None = None,
                    blank_orientation: Sequence[int] = (), frame: str = "ENU",
                    device_id: str = "0080005E", product_code: str = "MTi-680G",
                    line_ending: str = "\n") -> None:
    """Write an orientation log in the layout of an MT Manager text export, atomically.

    Parameters
    ----------
    path : path-like
    t : (K,) sample times, s (from any origin; ``SampleTimeFine`` counts from
        ``sample_time_start`` at ``t[0]``).
    quaternion : (K, 4) sensor orientations, scalar first.
    update_rate : float, optional
        Hz, for the ``// Update Rate`` line (default: from the median sample spacing).
    packet_start : int
        ``PacketCounter`` of the first row; it wraps at 65536 like the device's.
    sample_time_start : int
        ``SampleTimeFine`` of the first row, ticks of 0.1 ms; wraps at 2**32.
    euler : bool
        Also write Roll, Pitch, Yaw (deg).
    extra : dict of str -> (K,) array, optional
        More columns (e.g. ``Acc_X``), written after PacketCounter/SampleTimeFine; NaN is
        written as a blank field.
    blank_orientation : sequence of int
        Rows whose orientation fields are left blank (as at the start of a recording).
    frame : {"ENU", "NED", "NWU"}
        For the ``// Coordinate System`` line (the numbers are written as given).
    device_id, product_code : str
        For the comment block.
    line_ending : str
        ``"\\n"`` or ``"\\r\\n"``.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import numpy as np
    >>> with tempfile.TemporaryDirectory() as d:
    ...     f = pathlib.Path(d) / "log.txt"
    ...     write_mtmanager(f, [0.0, 0.01], [[1, 0, 0, 0], [1, 0, 0, 0]], packet_start=65535)
    ...     lines = f.read_text().splitlines()
    ...     log = read_mtmanager(f)
    >>> lines[-1].split("\\t")[:2], log.t.tolist()
    (['00000', '100'], [0.0, 0.01])
    """
    t = np.asarray(t, dtype=float).reshape(-1)
    q = np.asarray(quaternion, dtype=float)
    K = t.size
    if q.shape != (K, 4):
        raise ValueError(f"quaternion must be ({K}, 4), got {q.shape}")
    if frame not in _FRAMES:
        raise ValueError(f"frame must be one of {', '.join(_FRAMES)}, got {frame!r}")
    if update_rate is None:
        update_rate = float(1.0 / np.median(np.diff(t))) if K > 1 else 100.0
    ticks = (sample_time_start + np.round((t - t[0]) * SAMPLE_TIME_FINE_HZ).astype(np.int64)) \
        % _STF_WRAP
    counter = (packet_start + np.arange(K)) % _PACKET_WRAP
    columns = ["PacketCounter", "SampleTimeFine"]
    extra = {k: np.asarray(v, dtype=float).reshape(-1) for k, v in (extra or {}).items()}
    for k, v in extra.items():
        if v.shape != (K,):
            raise ValueError(f"extra column {k!r} must have {K} values")
    columns += list(extra)
    columns += list(_QUAT_COLS)
    if euler:
        columns += ["Roll", "Pitch", "Yaw"]
        roll, pitch, yaw = euler_zyx_from_quaternion(q)
    blank = set(int(i) for i in blank_orientation)
    out = [
        "// Start Time: Unknown",
        f"// Update Rate: {update_rate:.1f}Hz",
        "// Filter Profile: General",
        "// Option Flags: AHS Disabled, ICW Disabled",
        "// Firmware Version: 1.12.0",
        f"// Device ID: {device_id}",
        f"// Product Code: {product_code}",
        f"// Coordinate System: {frame}",
        "\t".join(columns),
    ]
    for k in range(K):
        fields = [f"{counter[k]:05d}", f"{ticks[k]:d}"]
        fields += ["" if not np.isfinite(v[k]) else f"{v[k]:.6f}" for v in extra.values()]
        if k in blank:
            fields += [""] * (4 + (3 if euler else 0))
        else:
            fields += [f"{x:.6f}" for x in q[k]]
            if euler:
                fields += [f"{roll[k]:.6f}", f"{pitch[k]:.6f}", f"{yaw[k]:.6f}"]
        out.append("\t".join(fields))
    atomic_write_text(path, line_ending.join(out) + line_ending)

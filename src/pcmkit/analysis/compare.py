"""Model vs IMU: put a measured orientation log and a model trajectory in one frame and time.

Frames (see ``docs/trajectories.md``):

* the model gives the platform orientation R_P(t) in the robot's global frame W (the
  paper's frame, z down on the Delta designs);
* the IMU gives its sensor frame S in an earth frame G: R_GS(t) = R_GW R_P(t) R_PS, with
  R_PS the fixed **mounting rotation** (the sensor's axes in the platform frame) and R_GW
  the robot's placement in the earth frame, unknown;
* **tare at home**: q_rel(t) = conj(q_GS(home)) (x) q_GS(t) = conj(q_PS) (x)
  [conj(q_P(home)) (x) q_P(t)] (x) q_PS, so R_GW cancels; the measured platform
  orientation in W is then q_meas = q_P,model(home) (x) q_PS (x) q_rel (x) conj(q_PS),
  comparable component by component with the model;
* the **frame convention**: in ENU and NWU the sensor's z axis points up out of the housing;
  in NED Xsens rotates the sensor frame by 180 deg about x (z down), which is undone here.

The default mount is the sensor lying level on the platform, its x axis along the platform's
x axis and its top up (against gravity): on the z-down Delta designs that is a 180 deg
rotation about x, q_PS = (0, 1, 0, 0).

Time: a log sample at log time tau (from its first sample) is compared with the model at
t = t0 + tau - offset, t0 the trajectory's first time; ``offset`` is how long the log ran
before the trajectory started. It is given (default 0), or searched for as the maximum of
the correlation of the rotation angle from home of both signals (independent of the mount).

Errors per sample: tilt (angle of the platform normal from vertical), the paper's "Euler
angle" 2 acos|e0|, the orientation error angle |log(R_model^T R_meas)| and the quaternion
components; summaries (mean, mean |.|, RMS, max |.|) over all samples and over the central
zone (horizontal distance of the model position from the home position below a radius).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import PcmkitError
from ..io.imu import ImuLog

if TYPE_CHECKING:
    from ..robot import Robot

__all__ = [
    "Comparison",
    "ComparisonError",
    "ErrorStats",
    "ModelSeries",
    "compare_orientation",
    "default_mount",
    "find_time_offset",
    "simulate_imu",
]

#: Least rotation-angle variation of the model (deg, peak to peak) for an offset search.
MIN_SIGNAL_DEG = 0.05
#: Least fraction of the trajectory the log must overlap for an offset candidate.
MIN_OVERLAP = 0.5
_X_PI = np.array([0.0, 1.0, 0.0, 0.0])  # 180 deg about x
_NED_FROM_ENU = np.array([0.0, math.sqrt(0.5), math.sqrt(0.5), 0.0])  # x<->y, z -> -z


class ComparisonError(PcmkitError, ValueError):
    """The comparison is impossible (no overlap, no home samples, ...); the message says why."""


class ModelSeries(Protocol):
    """What a comparison needs of the model: a Trajectory or a SetpointTable."""

    t: NDArray[np.float64]
    position: NDArray[np.float64]
    quaternion: NDArray[np.float64]


# ---------------------------------------------------------------------------------------------
# vectorised quaternion helpers (scalar first)
# ---------------------------------------------------------------------------------------------


def _qmul(a: NDArray, b: NDArray) -> NDArray:
    a0, a1, a2, a3 = np.moveaxis(np.asarray(a, dtype=float), -1, 0)
    b0, b1, b2, b3 = np.moveaxis(np.asarray(b, dtype=float), -1, 0)
    return np.stack([
        a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3,
        a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2,
        a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1,
        a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0,
    ], axis=-1)


def _qconj(q: NDArray) -> NDArray:
    return np.asarray(q, dtype=float) * np.array([1.0, -1.0, -1.0, -1.0])


def _qangle(q: NDArray) -> NDArray:
    """Rotation angle 2 atan2(|v|, |w|) in [0, pi], rad."""
    q = np.asarray(q, dtype=float)
    return 2.0 * np.arctan2(np.linalg.norm(q[..., 1:], axis=-1), np.abs(q[..., 0]))


def _qtilt(q: NDArray) -> NDArray:
    """Angle between R(q) e3 and e3, rad."""
    w, x, y, z = np.moveaxis(np.asarray(q, dtype=float), -1, 0)
    c0 = 2 * (x * z + w * y)
    c1 = 2 * (y * z - w * x)
    c2 = 1 - 2 * (x * x + y * y)
    return np.arctan2(np.hypot(c0, c1), c2)


def _qexp(v: NDArray) -> NDArray:
    """Unit quaternions of rotation vectors (..., 3)."""
    v = np.asarray(v, dtype=float)
    th = np.linalg.norm(v, axis=-1, keepdims=True)
    half = 0.5 * th
    with np.errstate(invalid="ignore", divide="ignore"):
        k = np.where(th > 1e-12, np.sin(half) / np.where(th > 0, th, 1.0), 0.5)
    return np.concatenate([np.cos(half), k * v], axis=-1)


def _positive(q: NDArray) -> NDArray:
    """Sign so that e0 >= 0 (pcmkit's convention for results)."""
    q = np.asarray(q, dtype=float)
    return np.where(q[..., :1] < 0, -q, q)


def _continuous(q: NDArray) -> NDArray:
    q = np.array(q, dtype=float)
    if q.shape[0] == 0:
        return q
    if q[0, 0] < 0:
        q[0] = -q[0]
    flips = np.concatenate([[False], np.einsum("ij,ij->i", q[1:], q[:-1]) < 0])
    return q * np.where(np.cumsum(flips) % 2 == 1, -1.0, 1.0)[:, None]


def _qmean(q: NDArray) -> NDArray:
    """Average orientation (Markley: the principal eigenvector of sum q q^T)."""
    q = np.asarray(q, dtype=float)
    w, v = np.linalg.eigh(q.T @ q)
    m = v[:, int(np.argmax(w))]
    return m if m[0] >= 0 else -m


def _qinterp(t: NDArray, tq: NDArray, q: NDArray) -> NDArray:
    """Component-wise linear interpolation of continuous quaternions, renormalised."""
    qc = _continuous(q)
    out = np.column_stack([np.interp(t, tq, qc[:, j]) for j in range(4)])
    return out / np.linalg.norm(out, axis=1, keepdims=True)


def _unit_quaternion(name: str, q: ArrayLike) -> NDArray:
    a = np.asarray(q, dtype=float).reshape(-1)
    if a.shape != (4,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be a quaternion of 4 finite numbers (w, x, y, z)")
    n = float(np.linalg.norm(a))
    if abs(n - 1.0) > 1e-3:
        raise ValueError(f"{name} must be a unit quaternion (norm {n:.6g})")
    return a / n


# ---------------------------------------------------------------------------------------------
# results
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ErrorStats:
    """Summary of an error signal (measured - model).

    Attributes
    ----------
    n : int
        Samples.
    mean, mean_abs, rms, max_abs : float
        Signed mean, mean of |e|, root mean square, max |e| (units of the signal).
    """

    n: int
    mean: float
    mean_abs: float
    rms: float
    max_abs: float

    @classmethod
    def of(cls, e: ArrayLike) -> ErrorStats:
        """Statistics of the finite values of ``e``.

        Examples
        --------
        >>> s = ErrorStats.of([1.0, -1.0, 2.0])
        >>> s.n, round(s.mean, 4), round(s.mean_abs, 4), round(s.rms, 4), s.max_abs
        (3, 0.6667, 1.3333, 1.4142, 2.0)
        """
        e = np.asarray(e, dtype=float)
        e = e[np.isfinite(e)]
        if e.size == 0:
            nan = float("nan")
            return cls(0, nan, nan, nan, nan)
        return cls(int(e.size), float(e.mean()), float(np.abs(e).mean()),
                   float(np.sqrt(np.mean(e * e))), float(np.abs(e).max()))

    def to_dict(self) -> dict[str, float | int | None]:
        """JSON-friendly (NaN -> None)."""
        def clean(x: float) -> float | None:
            return x if math.isfinite(x) else None

        return {"n": self.n, "mean": clean(self.mean), "mean_abs": clean(self.mean_abs),
                "rms": clean(self.rms), "max_abs": clean(self.max_abs)}


#: Names of the summarised signals and their units.
SIGNALS = {
    "tilt_deg": "deg",
    "euler_angle_deg": "deg",
    "orientation_error_deg": "deg",
    "e0": "",
    "e1": "",
    "e2": "",
    "e3": "",
}


@dataclass(frozen=True)
class Comparison:
    """A model trajectory and an IMU log in one frame and time, with their errors.

    Attributes
    ----------
    t : (M,) trajectory time of each compared log sample, s.
    log_time : (M,) the same samples' log time (from the log's first sample), s.
    model_quaternion, measured_quaternion : (M, 4) platform orientation in the robot frame,
        scalar first, e0 >= 0 (the measurement tared at home, mount and convention undone).
    model_tilt, measured_tilt : (M,) rad.
    model_euler_angle, measured_euler_angle : (M,) 2 acos|e0|, rad.
    orientation_error : (M,) angle of conj(q_model) (x) q_measured, rad.
    model_position : (M, 3) m.
    central : (M,) bool or None
        Samples in the central zone (when a radius was given).
    offset : float
        Log time at which the trajectory starts, s.
    offset_method : {"given", "searched"}
    correlation : float or None
        Peak correlation of the offset search.
    summary, central_summary : dict of str -> ErrorStats
        Keys of :data:`SIGNALS`; ``central_summary`` None without a radius.
    home_window, central_radius : float (radius None if not given)
    mount : (4,) the mounting rotation used (sensor frame in the platform frame).
    frame : str
        The log's convention used ("ENU", "NED" or "NWU").
    n_log_samples : int
        Samples in the log; ``n_log_samples - len(t)`` fell outside the trajectory.
    notes : tuple of str
    """

    t: NDArray[np.float64]
    log_time: NDArray[np.float64]
    model_quaternion: NDArray[np.float64]
    measured_quaternion: NDArray[np.float64]
    model_tilt: NDArray[np.float64]
    measured_tilt: NDArray[np.float64]
    model_euler_angle: NDArray[np.float64]
    measured_euler_angle: NDArray[np.float64]
    orientation_error: NDArray[np.float64]
    model_position: NDArray[np.float64]
    central: NDArray[np.bool_] | None
    offset: float
    offset_method: str
    correlation: float | None
    summary: dict[str, ErrorStats]
    central_summary: dict[str, ErrorStats] | None
    home_window: float
    central_radius: float | None
    mount: NDArray[np.float64]
    frame: str
    n_log_samples: int
    notes: tuple[str, ...] = field(default=())

    def to_dict(self) -> dict[str, Any]:
        """A JSON-friendly summary (no per-sample arrays).

        Examples
        --------
        >>> c = _demo_comparison()
        >>> sorted(c.to_dict())[:4]
        ['central_radius_m', 'central_summary', 'correlation', 'frame']
        """
        return {
            "offset_s": self.offset,
            "offset_method": self.offset_method,
            "correlation": self.correlation,
            "samples": int(self.t.size),
            "log_samples": self.n_log_samples,
            "t_start_s": float(self.t[0]),
            "t_end_s": float(self.t[-1]),
            "home_window_s": self.home_window,
            "frame": self.frame,
            "mount": self.mount.tolist(),
            "central_radius_m": self.central_radius,
            "summary": {k: v.to_dict() for k, v in self.summary.items()},
            "central_summary": (None if self.central_summary is None else
                                {k: v.to_dict() for k, v in self.central_summary.items()}),
            "max_model_tilt_deg": float(np.degrees(np.max(self.model_tilt))),
            "max_measured_tilt_deg": float(np.degrees(np.max(self.measured_tilt))),
            "notes": list(self.notes),
        }

    def table(self) -> str:
        """The error table as text (degrees; quaternion components dimensionless).

        Examples
        --------
        >>> print(_demo_comparison().table().splitlines()[0])
        error (measured - model)        n       mean   mean|e|       rms    max|e|
        """
        head = f"{'error (measured - model)':<26}{'n':>7}{'mean':>11}{'mean|e|':>10}" \
               f"{'rms':>10}{'max|e|':>10}"
        lines = [head]

        def rows(summary: dict[str, ErrorStats], tag: str) -> None:
            for key, s in summary.items():
                name = {"tilt_deg": "tilt, deg", "euler_angle_deg": "Euler angle, deg",
                        "orientation_error_deg": "orientation error, deg"}.get(key, key)
                lines.append(f"{tag + name:<26}{s.n:>7}{_f(s.mean):>11}{_f(s.mean_abs):>10}"
                             f"{_f(s.rms):>10}{_f(s.max_abs):>10}")

        rows(self.summary, "")
        if self.central_summary is not None:
            rows(self.central_summary, f"r<{self.central_radius:g}m ")
        return "\n".join(lines)


def _f(x: float) -> str:
    return "n/a" if not math.isfinite(x) else f"{x:.4g}"


# ---------------------------------------------------------------------------------------------
# frames
# ---------------------------------------------------------------------------------------------


def default_mount(robot: Robot | None) -> NDArray[np.float64]:
    """The mounting rotation q_PS of a sensor lying level on the platform, top up, x along x.

    "Up" is against the design's gravity (+z if it has none) seen in the platform frame at
    home; the sensor's x axis is the platform's x axis projected on the level plane.

    Examples
    --------
    >>> import pcmkit
    >>> default_mount(pcmkit.load_design("keops-delta")).tolist()
    [0.0, 1.0, 0.0, 0.0]
    """
    from ..rotations import matrix_from_quaternion, quaternion_from_matrix

    if robot is None:
        return np.array([1.0, 0.0, 0.0, 0.0])
    g = np.asarray(robot.design.gravity, dtype=float)
    up = -g / np.linalg.norm(g) if np.linalg.norm(g) > 0 else np.array([0.0, 0.0, 1.0])
    q_home = robot.design.home_orientation
    if q_home is None:
        home = robot.home_solution()
        q_home = home.quaternion if home.converged else (1.0, 0.0, 0.0, 0.0)
    Rh = matrix_from_quaternion(q_home)
    z = Rh.T @ up
    x = np.array([1.0, 0.0, 0.0]) - z[0] * z
    if np.linalg.norm(x) < 1e-6:
        x = np.array([0.0, 1.0, 0.0]) - z[1] * z
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    q = quaternion_from_matrix(np.column_stack([x, y, z]))
    q[np.abs(q) < 1e-12] = 0.0
    q = q / np.linalg.norm(q) + 0.0
    # q and -q are the same rotation: make the first non-zero component positive, so that a
    # half turn (w = 0) does not flip sign with the last bits of the home solution
    if q[np.flatnonzero(q)[0]] < 0:
        q = -q + 0.0
    return q


def _to_enu_sensor(q: NDArray, frame: str) -> NDArray:
    """Orientations of the ENU-convention sensor frame (up to a constant earth rotation)."""
    if frame == "NED":
        return _qmul(q, _qconj(_X_PI))
    return q


# ---------------------------------------------------------------------------------------------
# time alignment
# ---------------------------------------------------------------------------------------------


def _angle_from_home(t: NDArray, q: NDArray, t_home_end: float) -> NDArray:
    home = t <= t_home_end
    if not home.any():
        home = np.zeros(t.size, dtype=bool)
        home[0] = True
    ref = _qmean(q[home])
    return _qangle(_qmul(_qconj(ref), q))


def find_time_offset(model_t: ArrayLike, model_signal: ArrayLike, log_t: ArrayLike,
                     log_signal: ArrayLike, lo: float, hi: float,
                     step: float | None = None) -> tuple[float, float]:
    """The offset (s) maximising the correlation of two signals, and the correlation.

    The log sample at log time tau is compared with the model at
    ``model_t[0] + tau - offset``; candidates in [lo, hi] keep at least half of the model's
    duration overlapped. A coarse scan (at most ~2000 candidates), a fine scan at ``step``
    around the best, and a parabola through the best three give a sub-sample estimate.

    Parameters
    ----------
    model_t, model_signal : (K,) model times (s) and signal.
    log_t, log_signal : (M,) log times (s, from the log's start) and signal.
    lo, hi : float
        Search interval of the offset, s.
    step : float, optional
        Fine step, s (default the smaller sample spacing).

    Returns
    -------
    offset : float
    correlation : float
        Pearson correlation at the offset (NaN if no candidate had enough overlap).

    Examples
    --------
    >>> import numpy as np
    >>> tm = np.linspace(0, 4, 401)
    >>> sig = lambda t: np.exp(-((t - 2.0) / 0.3) ** 2)
    >>> tl = np.arange(0, 8, 0.01)
    >>> off, r = find_time_offset(tm, sig(tm), tl, sig(tl - 1.234), 0.0, 3.0)
    >>> round(off, 3), bool(r > 0.99)
    (1.234, True)
    """
    tm = np.asarray(model_t, dtype=float)
    sm = np.asarray(model_signal, dtype=float)
    tl = np.asarray(log_t, dtype=float)
    sl = np.asarray(log_signal, dtype=float)
    T = tm[-1] - tm[0]
    if step is None:
        step = float(min(np.median(np.diff(tm)), np.median(np.diff(tl))))
    need = 3

    def corr(offset: float) -> float:
        tt = tm[0] + tl - offset
        inside = (tt >= tm[0]) & (tt <= tm[-1])
        if inside.sum() < need:
            return -np.inf
        span = tt[inside][-1] - tt[inside][0]
        if span < MIN_OVERLAP * T:
            return -np.inf
        a = sl[inside]
        b = np.interp(tt[inside], tm, sm)
        a = a - a.mean()
        b = b - b.mean()
        den = math.sqrt(float(a @ a) * float(b @ b))
        return float(a @ b) / den if den > 0 else -np.inf

    coarse = max(step, (hi - lo) / 2000.0)
    cand = np.arange(lo, hi + 0.5 * coarse, coarse)
    vals = np.array([corr(c) for c in cand])
    if not np.any(np.isfinite(vals)):
        return float("nan"), float("nan")
    best = float(cand[int(np.argmax(vals))])
    if coarse > step:
        cand = np.arange(best - 2 * coarse, best + 2 * coarse + 0.5 * step, step)
        vals = np.array([corr(c) for c in cand])
        best = float(cand[int(np.argmax(vals))])
    k = int(np.argmax(vals))
    r = float(vals[k])
    if 0 < k < len(cand) - 1 and np.all(np.isfinite(vals[k - 1:k + 2])):
        y0, y1, y2 = vals[k - 1:k + 2]
        den = y0 - 2 * y1 + y2
        if den < 0:
            best = float(cand[k] + 0.5 * (y0 - y2) / den * step)
    return best, r


# ---------------------------------------------------------------------------------------------
# the comparison
# ---------------------------------------------------------------------------------------------


def compare_orientation(robot: Robot | None, model: ModelSeries, log: ImuLog, *,
                        home_window: float = 0.5, offset: float = 0.0,
                        find_offset: bool = False, max_offset: float | None = None,
                        mount: ArrayLike | None = None, frame: str | None = None,
                        central_radius: float | None = None,
                        centre: ArrayLike | None = None) -> Comparison:
    """Compare a model trajectory with an IMU orientation log (Figures 12-14 of the paper).

    Parameters
    ----------
    robot : Robot or None
        For the default mount (:func:`default_mount`), the vertical and the centre of the
        central zone (its home position); None: identity mount, vertical +z, centre at the
        model's first position.
    model : Trajectory or SetpointTable
        Times (s), positions (m) and quaternions (robot frame) of the platform.
    log : ImuLog
        The measured orientations (:func:`pcmkit.io.imu.read_imu`).
    home_window : float
        Seconds at the start of the trajectory during which the robot is at home: the log's
        samples there define the tare (their average orientation).
    offset : float
        Log time at which the trajectory starts, s (the start of the search with
        ``find_offset``).
    find_offset : bool
        Search the offset that maximises the correlation of the rotation angles from home.
    max_offset : float, optional
        Search only within ``offset +- max_offset``; default: every offset leaving half of
        the trajectory inside the log.
    mount : (4,), optional
        Mounting rotation q_PS: the sensor's (ENU-convention) frame in the platform frame.
    frame : {"ENU", "NED", "NWU"}, optional
        The log's convention; default the log's header, else ENU.
    central_radius : float, optional
        Also summarise the samples whose model position is within this horizontal distance
        (m) of the centre.
    centre : (3,), optional
        The centre (default: the robot's home position).

    Returns
    -------
    Comparison

    Raises
    ------
    ComparisonError
        No overlap between the log and the trajectory, no log sample in the home window, an
        offset search without signal.
    ValueError
        Bad arguments.
    """
    if not (home_window > 0 and math.isfinite(home_window)):
        raise ValueError(f"home_window must be a positive number of seconds, got {home_window!r}")
    if not math.isfinite(offset):
        raise ValueError("offset must be finite")
    if central_radius is not None and not central_radius > 0:
        raise ValueError(f"central_radius must be positive (m), got {central_radius!r}")
    frame = (frame or log.frame or "ENU").upper()
    if frame not in ("ENU", "NED", "NWU"):
        raise ValueError(f"frame must be ENU, NED or NWU, got {frame!r}")
    q_ps = default_mount(robot) if mount is None else _unit_quaternion("mount", mount)
    tm = np.asarray(model.t, dtype=float)
    qm = _continuous(np.asarray(model.quaternion, dtype=float))
    pm = np.asarray(model.position, dtype=float)
    if tm.size < 2:
        raise ComparisonError("the trajectory has fewer than 2 points")
    if log.n_samples < 2:
        raise ComparisonError(f"the IMU log has {log.n_samples} sample(s)")
    T = float(tm[-1] - tm[0])
    if home_window >= T:
        raise ComparisonError(f"the home window ({home_window:g} s) is not shorter than the "
                              f"trajectory ({T:g} s)")
    tau = log.t
    qi = _to_enu_sensor(log.quaternion, frame)
    notes: list[str] = []

    # time alignment
    method, corr = "given", None
    if find_offset:
        a_m = _angle_from_home(tm, qm, tm[0] + home_window)
        if np.degrees(np.ptp(a_m)) < MIN_SIGNAL_DEG:
            raise ComparisonError(
                f"cannot search the time offset: the model's rotation varies by "
                f"{np.degrees(np.ptp(a_m)):.3g} deg (< {MIN_SIGNAL_DEG} deg) along this "
                "trajectory (a pure translation); give --offset instead")
        a_l = _angle_from_home(tau, qi, home_window)
        lo, hi = -MIN_OVERLAP * T, log.duration - MIN_OVERLAP * T
        if max_offset is not None:
            if not max_offset > 0:
                raise ValueError("max_offset must be positive")
            lo, hi = max(lo, offset - max_offset), min(hi, offset + max_offset)
        if not hi >= lo:
            raise ComparisonError("no offset leaves half of the trajectory inside the log")
        found, corr = find_time_offset(tm, a_m, tau, a_l, lo, hi)
        if not math.isfinite(found):
            raise ComparisonError("the offset search found no overlap of log and trajectory")
        offset, method = found, "searched"
        if corr < 0.5:
            notes.append(f"weak correlation ({corr:.2f}) at the offset found: check it")
    t = tm[0] + tau - offset
    inside = (t >= tm[0] - 1e-9) & (t <= tm[-1] + 1e-9)
    if inside.sum() < 2:
        raise ComparisonError(
            f"the IMU log (log time 0..{log.duration:.3f} s) and the trajectory "
            f"({T:.3f} s, starting at log time {offset:.3f} s) do not overlap")
    spacing = float(np.median(np.diff(tau)))
    missing = max(0.0, t[inside][0] - tm[0] - spacing) + max(0.0, tm[-1] - t[inside][-1]
                                                           - spacing)
    if missing > 0:
        notes.append(f"the log covers {100 * (1 - missing / T):.1f} % of the trajectory")

    # tare
    home = inside & (t <= tm[0] + home_window)
    if not home.any():
        raise ComparisonError(
            f"no IMU sample in the home window (trajectory time {tm[0]:.3f}.."
            f"{tm[0] + home_window:.3f} s = log time {offset:.3f}..{offset + home_window:.3f} "
            "s): the log starts too late or the offset is wrong")
    home_model = tm <= tm[0] + home_window
    p_home = pm[home_model]
    a_home = _qangle(_qmul(_qconj(qm[0]), qm[home_model]))
    if np.ptp(p_home, axis=0).max() > 1e-4 or np.degrees(a_home.max()) > 0.01:
        notes.append("the platform moves during the home window: the tare may be biased "
                     "(shorten --home-window)")
    q_home_log = _qmean(qi[home])
    q_home_model = _qmean(_qinterp(t[home], tm, qm))
    q_rel = _qmul(_qconj(q_home_log), qi[inside])
    q_rel_p = _qmul(_qmul(q_ps, q_rel), _qconj(q_ps))
    q_meas = _positive(_qmul(q_home_model, q_rel_p))
    ts = t[inside]
    q_mod = _positive(_qinterp(ts, tm, qm))
    p_mod = np.column_stack([np.interp(ts, tm, pm[:, j]) for j in range(3)])

    tilt_m, tilt_s = _qtilt(q_mod), _qtilt(q_meas)
    ang_m, ang_s = _qangle(q_mod), _qangle(q_meas)
    err = _qangle(_qmul(_qconj(q_mod), q_meas))

    def stats(mask: NDArray[np.bool_]) -> dict[str, ErrorStats]:
        d = {
            "tilt_deg": ErrorStats.of(np.degrees(tilt_s - tilt_m)[mask]),
            "euler_angle_deg": ErrorStats.of(np.degrees(ang_s - ang_m)[mask]),
            "orientation_error_deg": ErrorStats.of(np.degrees(err)[mask]),
        }
        for j in range(4):
            d[f"e{j}"] = ErrorStats.of((q_meas[:, j] - q_mod[:, j])[mask])
        return d

    everything = np.ones(ts.size, dtype=bool)
    central = None
    central_summary = None
    if central_radius is not None:
        if centre is not None:
            c = np.asarray(centre, dtype=float).reshape(3)
        elif robot is not None:
            home_sol = robot.home_solution()
            c = np.asarray(home_sol.position, dtype=float) if home_sol.converged else pm[0]
        else:
            c = pm[0]
        vertical = np.array([0.0, 0.0, 1.0])
        if robot is not None and np.linalg.norm(robot.design.gravity) > 0:
            vertical = np.asarray(robot.design.gravity, dtype=float)
            vertical = vertical / np.linalg.norm(vertical)
        d = p_mod - c
        d_h = d - np.outer(d @ vertical, vertical)
        central = np.linalg.norm(d_h, axis=1) <= central_radius
        central_summary = stats(central)
        if not central.any():
            notes.append(f"no sample in the central zone (radius {central_radius:g} m)")
    return Comparison(
        t=ts, log_time=tau[inside], model_quaternion=q_mod, measured_quaternion=q_meas,
        model_tilt=tilt_m, measured_tilt=tilt_s, model_euler_angle=ang_m,
        measured_euler_angle=ang_s, orientation_error=err, model_position=p_mod,
        central=central, offset=float(offset), offset_method=method,
        correlation=None if corr is None else float(corr), summary=stats(everything),
        central_summary=central_summary, home_window=float(home_window),
        central_radius=None if central_radius is None else float(central_radius),
        mount=q_ps, frame=frame, n_log_samples=log.n_samples, notes=tuple(notes),
    )


# ---------------------------------------------------------------------------------------------
# synthetic logs
# ---------------------------------------------------------------------------------------------


def simulate_imu(model: ModelSeries, *, rate: float = 100.0, offset: float = 1.0,
                 tail: float = 1.0, mount: ArrayLike = (1.0, 0.0, 0.0, 0.0),
                 earth_from_robot: ArrayLike = (1.0, 0.0, 0.0, 0.0), frame: str = "ENU",
                 deviation: Callable[[NDArray, NDArray, NDArray], NDArray] | None = None,
                 noise_deg: float = 0.0, seed: int | None = None,
                 gravity: float = 9.81) -> ImuLog:
    """A synthetic IMU log of a model trajectory (for tests, demos and the simulator).

    The platform's "true" orientation is the model's times a deviation,
    q_true = q_model (x) exp(deviation(t, position, q_model)) (a rotation vector in the
    platform frame, rad); the sensor reads q_GS = q_GW (x) q_true (x) q_PS (x) exp(noise),
    noise white with ``noise_deg`` (deg, per axis, sensor frame), and converted to NED when
    asked. Before the trajectory and after it the robot rests at its first/last pose.

    Parameters
    ----------
    model : Trajectory or SetpointTable
    rate : float
        Log sample rate, Hz.
    offset : float
        Log time at which the trajectory starts, s (may be negative: the log starts late).
    tail : float
        Log time after the trajectory's end, s.
    mount : (4,) q_PS
    earth_from_robot : (4,) q_GW, the robot frame in the earth (ENU) frame.
    frame : {"ENU", "NED", "NWU"}
    deviation : callable, optional
        ``deviation(t, position, quaternion) -> (M, 3)`` rotation vectors, vectorised over M
        samples (trajectory time, s; m; scalar-first quaternions).
    noise_deg : float
    seed : int, optional
    gravity : float
        For the ``Acc_X/Y/Z`` columns in :attr:`ImuLog.extra` (specific force, m/s^2).

    Returns
    -------
    ImuLog
        With ``t`` from 0, the quaternions, ``frame``, ``update_rate`` and Acc columns.

    Examples
    --------
    >>> import numpy as np
    >>> from types import SimpleNamespace
    >>> m = SimpleNamespace(t=np.array([0.0, 1.0]), position=np.zeros((2, 3)),
    ...                     quaternion=np.tile([1.0, 0, 0, 0], (2, 1)))
    >>> log = simulate_imu(m, rate=10.0, offset=0.5, tail=0.5)
    >>> log.n_samples, log.quaternion[0].tolist()
    (21, [1.0, 0.0, 0.0, 0.0])
    """
    if frame not in ("ENU", "NED", "NWU"):
        raise ValueError(f"frame must be ENU, NED or NWU, got {frame!r}")
    tm = np.asarray(model.t, dtype=float)
    qm = _continuous(np.asarray(model.quaternion, dtype=float))
    pm = np.asarray(model.position, dtype=float)
    start = min(0.0, offset)
    end = offset + (tm[-1] - tm[0]) + tail
    n = int(math.floor((end - start) * rate + 1e-9)) + 1
    tau = np.arange(n) / rate
    t = np.clip(tm[0] + (start + tau) - offset, tm[0], tm[-1])
    q = _qinterp(t, tm, qm)
    p = np.column_stack([np.interp(t, tm, pm[:, j]) for j in range(3)])
    if deviation is not None:
        dev = np.asarray(deviation(t, p, q), dtype=float).reshape(n, 3)
        q = _qmul(q, _qexp(dev))
    q_gw = _unit_quaternion("earth_from_robot", earth_from_robot)
    q_ps = _unit_quaternion("mount", mount)
    q = _qmul(_qmul(q_gw, q), q_ps)
    if noise_deg > 0:
        rng = np.random.default_rng(seed)
        q = _qmul(q, _qexp(np.radians(noise_deg) * rng.standard_normal((n, 3))))
    up = np.array([0.0, 0.0, gravity])
    if frame == "NED":
        q = _qmul(_qmul(_NED_FROM_ENU, q), _X_PI)
        up = -up
    q = _continuous(q / np.linalg.norm(q, axis=1, keepdims=True))
    # specific force in the sensor frame: R^T f
    w, x, y, z = q.T
    R = np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
    ], axis=1)
    acc = np.einsum("kji,j->ki", R, up)
    extra = {"Acc_X": acc[:, 0], "Acc_Y": acc[:, 1], "Acc_Z": acc[:, 2]}
    return ImuLog(t=tau, quaternion=q, start_time=0.0, frame=frame, update_rate=float(rate),
                  time_source="simulated", orientation_source="simulated", extra=extra,
                  source="simulate_imu")


def _demo_comparison() -> Comparison:
    """A tiny comparison for the doctests (a rotation about x, no robot)."""
    from types import SimpleNamespace

    t = np.linspace(0.0, 2.0, 41)
    ang = np.radians(2.0) * np.sin(np.pi * np.clip(t - 0.5, 0, 1.0)) ** 2
    q = np.column_stack([np.cos(ang / 2), np.sin(ang / 2), 0 * t, 0 * t])
    m = SimpleNamespace(t=t, position=np.zeros((t.size, 3)), quaternion=q)
    log = simulate_imu(m, rate=50.0, offset=0.3)
    return compare_orientation(None, m, log, offset=0.3, central_radius=0.01)

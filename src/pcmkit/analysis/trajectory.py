"""Trajectories: path generators, continuation solves along a path, limit checks, set-points.

The workflow of the paper's experiments (Section 3.2): a timed path of the platform (IK) or
of the actuators (FK) -> a solve at every controller tick, each warm-started from the one
before (continuation) -> the design's limits checked along the way -> set-points for the
controller (:meth:`Trajectory.write_csv`, the format of :mod:`pcmkit.io.paths`).

Generators (rest-to-rest minimum-jerk segments; default peak speed 0.1 m/s, the prototype's
test speed): :func:`line` (along x, y or z through the centre), :func:`circle`,
:func:`point_to_point`, :func:`waypoints`. The centre is the platform's home position
(:func:`workspace_centre`). Delta designs use the paper's frame, z pointing **down**.

Examples
--------
>>> import pcmkit
>>> from pcmkit.analysis.trajectory import line, solve_trajectory, workspace_centre
>>> robot = pcmkit.load_design("keops-delta")
>>> path = line(workspace_centre(robot), "x", amplitude=0.005, dwell=0.1)
>>> traj = solve_trajectory(robot, path, rate=20.0)
>>> traj.all_converged, traj.n_points, traj.failures
(True, 13, ())
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..io.paths import TimedPath, write_setpoints_csv

if TYPE_CHECKING:
    from ..robot import Robot
    from ..solution import Solution

try:  # without analysis/jacobian.py the singularity crossing is not checked
    from .jacobian import singularity_measures as _singularity_measures
except ImportError as _exc:  # pragma: no cover - depends on the tree
    if isinstance(_exc, ModuleNotFoundError) and _exc.name != f"{__package__}.jacobian":
        raise
    _singularity_measures = None

__all__ = [
    "DEFAULT_SPEED",
    "DEFAULT_RATE",
    "LimitViolation",
    "PointFailure",
    "Trajectory",
    "check_limits",
    "circle",
    "line",
    "min_jerk",
    "point_to_point",
    "scale_time",
    "singularity_measures_of",
    "solve_trajectory",
    "time_scale_for_limits",
    "waypoints",
    "workspace_centre",
]

#: Default peak platform speed of the generators, m/s (the prototype's test speed).
DEFAULT_SPEED = 0.1
#: Default controller (set-point) rate, Hz.
DEFAULT_RATE = 100.0
#: Peak speed and acceleration of a unit minimum-jerk move of unit duration.
MIN_JERK_PEAK_SPEED = 1.875
MIN_JERK_PEAK_ACCELERATION = 10.0 / math.sqrt(3.0)
#: Relative tolerance of the speed/acceleration/strain/tilt checks (numerical noise).
CHECK_RTOL = 1e-6
#: Most set-points one solve may produce.
MAX_POINTS = 2_000_000

_AXES = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}


# ---------------------------------------------------------------------------------------------
# generators
# ---------------------------------------------------------------------------------------------


def min_jerk(tau: ArrayLike) -> NDArray[np.float64]:
    """Minimum-jerk (quintic) rest-to-rest profile s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5.

    ``tau`` is clipped to [0, 1]; s, s' and s'' vanish at both ends except s(1) = 1. The
    peak of s' is 1.875 (at tau = 1/2) and of |s''| is 10/sqrt(3) = 5.774.

    Examples
    --------
    >>> min_jerk([0.0, 0.5, 1.0, 2.0]).tolist()
    [0.0, 0.5, 1.0, 1.0]
    """
    x = np.clip(np.asarray(tau, dtype=float), 0.0, 1.0)
    return x**3 * (10.0 + x * (-15.0 + 6.0 * x))


def _duration(distance: float, speed: float, acceleration: float | None) -> float:
    """Shortest min-jerk duration for ``distance`` within a peak speed and acceleration."""
    if not (speed > 0 and math.isfinite(speed)):
        raise ValueError(f"speed must be a positive number (m/s), got {speed!r}")
    T = MIN_JERK_PEAK_SPEED * distance / speed
    if acceleration is not None:
        if not (acceleration > 0 and math.isfinite(acceleration)):
            raise ValueError(f"acceleration must be positive (m/s^2), got {acceleration!r}")
        T = max(T, math.sqrt(MIN_JERK_PEAK_ACCELERATION * distance / acceleration))
    return T


def _grid(total: float, sample_rate: float) -> NDArray[np.float64]:
    if not (sample_rate > 0 and math.isfinite(sample_rate)):
        raise ValueError(f"sample_rate must be a positive number (Hz), got {sample_rate!r}")
    n = int(math.floor(total * sample_rate + 1e-9))
    t = np.arange(n + 1) / sample_rate
    if total - t[-1] > 1e-9:
        t = np.append(t, total)
    return t


def workspace_centre(robot: Robot) -> NDArray[np.float64]:
    """The platform position at the home inputs, unloaded (m): the centre of the tests.

    Examples
    --------
    >>> import pcmkit
    >>> [round(float(v), 3) + 0.0 for v in workspace_centre(pcmkit.load_design("keops-delta"))]
    [0.0, 0.0, 0.46]
    """
    home = robot.home_solution()
    if not home.converged:
        raise ValueError(f"the home pose of {robot.name} did not converge: {home.message}")
    return np.asarray(home.position, dtype=float).copy()


def waypoints(points: ArrayLike, speed: float = DEFAULT_SPEED,
              acceleration: float | None = None, dwell: float = 0.5,
              sample_rate: float = 100.0, durations: Sequence[float] | None = None,
              source: str = "waypoints") -> TimedPath:
    """A path through ``points`` along straight segments, each a rest-to-rest min-jerk move.

    Parameters
    ----------
    points : (P, 3) platform positions, m (P >= 2).
    speed : float
        Peak speed of every segment, m/s (default 0.1).
    acceleration : float, optional
        Peak acceleration of every segment, m/s^2 (lengthens segments that would exceed it).
    dwell : float
        Time at rest at the first and at the last point, s (for the IMU tare at home).
    sample_rate : float
        Samples of the path per second, Hz.
    durations : sequence of float, optional
        Segment durations, s (instead of ``speed``/``acceleration``).
    source : str
        A name for messages.

    Returns
    -------
    TimedPath
        kind ``"position"``, starting at t = 0.

    Examples
    --------
    >>> p = waypoints([[0, 0, 0.46], [0.1, 0, 0.46]], speed=0.1, dwell=0.0, sample_rate=10)
    >>> round(p.duration, 3), p.values[-1].tolist()
    (1.875, [0.1, 0.0, 0.46])
    """
    P = np.asarray(points, dtype=float)
    if P.ndim != 2 or P.shape[1] != 3 or P.shape[0] < 2 or not np.all(np.isfinite(P)):
        raise ValueError(f"points must be (P >= 2, 3) finite positions, got shape {P.shape}")
    if not (dwell >= 0 and math.isfinite(dwell)):
        raise ValueError(f"dwell must be >= 0 s, got {dwell!r}")
    lengths = np.linalg.norm(np.diff(P, axis=0), axis=1)
    if durations is None:
        seg = np.array([_duration(d, speed, acceleration) for d in lengths])
    else:
        seg = np.asarray(durations, dtype=float)
        if seg.shape != lengths.shape or np.any(~(seg > 0)):
            raise ValueError(f"durations must be {lengths.size} positive times")
    zero = lengths <= 0
    seg[zero] = 0.0
    starts = dwell + np.concatenate([[0.0], np.cumsum(seg)])
    total = starts[-1] + dwell
    if total <= 0:
        raise ValueError("the path has no duration: give distinct points or a dwell")
    t = _grid(total, sample_rate)
    out = np.repeat(P[:1], t.size, axis=0)
    for k in range(len(seg)):
        if seg[k] == 0.0:
            continue
        after = t >= starts[k]
        s = min_jerk((t[after] - starts[k]) / seg[k])
        out[after] = P[k] + s[:, None] * (P[k + 1] - P[k])
    return TimedPath(t, "position", out, source=source)


def line(center: ArrayLike, axis: str | ArrayLike = "x", amplitude: float = 0.03,
         speed: float = DEFAULT_SPEED, acceleration: float | None = None, dwell: float = 0.5,
         sample_rate: float = 100.0) -> TimedPath:
    """The paper's line test: centre -> centre + a e -> centre - a e -> centre.

    Parameters
    ----------
    center : (3,) the centre, m (e.g. :func:`workspace_centre`).
    axis : {"x", "y", "z"} or (3,) direction
        Direction of the line (z points down on the Delta designs).
    amplitude : float
        Half-length a of the line, m.
    speed, acceleration, dwell, sample_rate
        As in :func:`waypoints`.

    Examples
    --------
    >>> p = line([0, 0, 0.46], "y", amplitude=0.02, dwell=0.25, sample_rate=20)
    >>> round(float(p.values[:, 1].max()), 3), round(float(p.values[:, 1].min()), 3)
    (0.02, -0.02)
    """
    c = np.asarray(center, dtype=float).reshape(3)
    if isinstance(axis, str):
        if axis.lower() not in _AXES:
            raise ValueError(f"axis must be 'x', 'y', 'z' or a direction, got {axis!r}")
        e = np.array(_AXES[axis.lower()])
        name = axis.lower()
    else:
        e = np.asarray(axis, dtype=float).reshape(3)
        if not np.linalg.norm(e) > 0:
            raise ValueError("axis direction must be non-zero")
        e = e / np.linalg.norm(e)
        name = "[" + ",".join(f"{v:.3g}" for v in e) + "]"
    if not amplitude > 0:
        raise ValueError(f"amplitude must be positive (m), got {amplitude!r}")
    pts = [c, c + amplitude * e, c - amplitude * e, c]
    return waypoints(pts, speed, acceleration, dwell, sample_rate, source=f"line {name}")


def point_to_point(start: ArrayLike, end: ArrayLike, duration: float | None = None,
                   speed: float = DEFAULT_SPEED, acceleration: float | None = None,
                   dwell: float = 0.5, sample_rate: float = 100.0) -> TimedPath:
    """A rest-to-rest minimum-jerk move from ``start`` to ``end``.

    Parameters
    ----------
    start, end : (3,) positions, m.
    duration : float, optional
        Move time, s; default the shortest within ``speed`` (and ``acceleration``).

    Examples
    --------
    >>> p = point_to_point([0, 0, 0.46], [0, 0, 0.40], duration=1.0, dwell=0.0, sample_rate=4)
    >>> [round(float(z), 4) for z in p.values[:, 2]]
    [0.46, 0.4538, 0.43, 0.4062, 0.4]
    """
    durations = None if duration is None else [float(duration)]
    return waypoints([start, end], speed, acceleration, dwell, sample_rate, durations,
                     source="point-to-point")


def circle(center: ArrayLike, radius: float = 0.03, plane: str = "xy",
           speed: float = DEFAULT_SPEED, acceleration: float | None = None,
           turns: float = 1.0, dwell: float = 0.5, sample_rate: float = 100.0) -> TimedPath:
    """Centre -> out to the circle -> ``turns`` times around (min-jerk in arc length) -> back.

    Parameters
    ----------
    center : (3,) m.
    radius : float
        m.
    plane : {"xy", "yz", "zx"}
        The circle starts on the first axis of the plane and turns towards the second.

    Examples
    --------
    >>> p = circle([0, 0, 0.46], radius=0.02, dwell=0.0, sample_rate=50)
    >>> bool(abs(np.hypot(p.values[:, 0], p.values[:, 1]).max() - 0.02) < 1e-9)
    True
    """
    c = np.asarray(center, dtype=float).reshape(3)
    if plane not in ("xy", "yz", "zx"):
        raise ValueError(f"plane must be 'xy', 'yz' or 'zx', got {plane!r}")
    if not radius > 0 or not turns > 0:
        raise ValueError("radius and turns must be positive")
    e1, e2 = (np.array(_AXES[a]) for a in plane)
    T_out = _duration(radius, speed, acceleration)
    arc = 2 * math.pi * radius * turns
    T_arc = _duration(arc, speed, acceleration)
    starts = np.array([dwell, dwell + T_out, dwell + T_out + T_arc])
    total = starts[-1] + T_out + dwell
    t = _grid(total, sample_rate)
    out = np.repeat(c[None, :], t.size, axis=0)
    s1 = min_jerk((t - starts[0]) / T_out)
    phi = 2 * math.pi * turns * min_jerk((t - starts[1]) / T_arc)
    s3 = min_jerk((t - starts[2]) / T_out)
    r = radius * (s1 - s3)
    out = c + r[:, None] * (np.cos(phi)[:, None] * e1 + np.sin(phi)[:, None] * e2)
    return TimedPath(t, "position", out, source=f"circle {plane} r={radius:g} m")


def scale_time(path: TimedPath, factor: float) -> TimedPath:
    """The same path ``factor`` times slower (times stretched about the first sample).

    Examples
    --------
    >>> p = point_to_point([0, 0, 0.46], [0.01, 0, 0.46], duration=1.0, dwell=0.0)
    >>> scale_time(p, 2.0).duration
    2.0
    """
    if not (factor > 0 and math.isfinite(factor)):
        raise ValueError(f"factor must be positive, got {factor!r}")
    t = path.t[0] + (path.t - path.t[0]) * factor
    return replace(path, t=t)


# ---------------------------------------------------------------------------------------------
# results
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class PointFailure:
    """A set-point whose solve failed (or was not attempted after too many failures).

    Attributes
    ----------
    index : int
        Set-point index.
    t : float
        Time, s.
    status, message : str
        The solver's status and reason (``"not_attempted"`` after the run stopped).
    """

    index: int
    t: float
    status: str
    message: str

    def __str__(self) -> str:
        return f"t = {self.t:.4f} s (set-point {self.index}): {self.status}: {self.message}"


@dataclass(frozen=True)
class LimitViolation:
    """One interval in which a design limit is exceeded.

    Attributes
    ----------
    check : str
        ``"stroke"``, ``"speed"``, ``"acceleration"``, ``"strain"``, ``"joint_tilt"`` or
        ``"singularity"``.
    item : str
        What exceeds it, e.g. ``"input 2"`` or ``"rod 5"``.
    t_start, t_end : float
        First and last set-point time of the interval, s.
    peak, t_peak : float
        Largest value and its time (for ``"singularity"``: the determinant sign after the
        crossing, and the time of the first point after it).
    limit : float
        The design's limit (for ``"stroke"``: the bound that is crossed).
    unit : str
    """

    check: str
    item: str
    t_start: float
    t_end: float
    peak: float
    t_peak: float
    limit: float
    unit: str

    def __str__(self) -> str:
        if self.check == "singularity":
            return (f"singularity: the sign of the Jacobian determinant changes between "
                    f"t = {self.t_start:.4f} s and t = {self.t_end:.4f} s")
        span = (f"at t = {self.t_start:.4f} s" if self.t_start == self.t_end
                else f"from t = {self.t_start:.4f} to {self.t_end:.4f} s")
        what = {"stroke": "outside its stroke", "speed": "over its maximum speed",
                "acceleration": "over its maximum acceleration",
                "strain": "over its strain limit",
                "joint_tilt": "over its joint tilt limit"}[self.check]
        return (f"{self.check}: {self.item} {what} {span}: peak {_q(self.peak, self.unit)} "
                f"at t = {self.t_peak:.4f} s (limit {_q(self.limit, self.unit)})")


def _g(x: float) -> str:
    return f"{x:.6g}"


def _q(x: float, unit: str) -> str:
    """A value with its unit; angles (rad...) also in degrees."""
    text = f"{_g(x)} {unit}".rstrip()
    if unit.startswith("rad"):
        text += f" = {_g(math.degrees(x))} deg{unit[3:]}"
    return text


@dataclass(frozen=True)
class Trajectory:
    """Solutions along a path at a controller rate (one row per set-point).

    Arrays hold NaN where a point failed or was not attempted; check :attr:`all_converged`
    and :attr:`failures` first, then :attr:`violations` (design limits).

    Attributes
    ----------
    t : (K,) set-point times, s, uniform at ``rate``.
    inputs, input_rates, input_accelerations : (K, n) actuator inputs in the design's units
        (m or rad) and their first and second time derivatives (per s, per s^2; central
        differences of second order).
    position : (K, 3) platform position, m.
    quaternion : (K, 4) platform orientation, scalar first, e0 >= 0.
    parasitic_angle, tilt : (K,) rad.
    max_strain, joint_tilt : (K, N) per rod: bending strain (-) and joint tilt (rad).
    iterations : (K,) Newton iterations per point.
    converged : (K,) bool.
    det_sign, condition_number, min_singular_value : (K,) from the singularity measures
        (NaN when not checked).
    failures : tuple of PointFailure
    violations : tuple of LimitViolation
    kind : {"inverse", "forward"}
    design_name : str
    input_units : tuple of str
    force, moment : (3,) the constant external load, N and N m.
    rate : float
        Hz.
    path : TimedPath
        The path solved.
    notes : tuple of str
        E.g. that the singularity crossing was not checked.
    solutions : tuple of Solution or None
        Only with ``keep_solutions=True``.
    """

    t: NDArray[np.float64]
    inputs: NDArray[np.float64]
    input_rates: NDArray[np.float64]
    input_accelerations: NDArray[np.float64]
    position: NDArray[np.float64]
    quaternion: NDArray[np.float64]
    parasitic_angle: NDArray[np.float64]
    tilt: NDArray[np.float64]
    max_strain: NDArray[np.float64]
    joint_tilt: NDArray[np.float64]
    iterations: NDArray[np.int64]
    converged: NDArray[np.bool_]
    det_sign: NDArray[np.float64]
    condition_number: NDArray[np.float64]
    min_singular_value: NDArray[np.float64]
    failures: tuple[PointFailure, ...]
    violations: tuple[LimitViolation, ...]
    kind: str
    design_name: str
    input_units: tuple[str, ...]
    force: NDArray[np.float64]
    moment: NDArray[np.float64]
    rate: float
    path: TimedPath
    notes: tuple[str, ...] = ()
    solutions: tuple[Solution, ...] | None = field(default=None, repr=False)
    inertial_force: NDArray[np.float64] | None = None
    inertial_moment: NDArray[np.float64] | None = None

    @property
    def n_points(self) -> int:
        """Number of set-points."""
        return int(self.t.size)

    @property
    def all_converged(self) -> bool:
        """Every set-point solved."""
        return bool(np.all(self.converged))

    @property
    def ok(self) -> bool:
        """Every set-point solved and no design limit exceeded."""
        return self.all_converged and not self.violations

    def write_csv(self, path) -> None:
        """Write the set-point CSV (:func:`pcmkit.io.paths.write_setpoints_csv`), atomically.

        Raises
        ------
        ValueError
            If a point failed: a set-point file is never incomplete.
        """
        if not self.all_converged:
            raise ValueError(f"{len(self.failures)} set-point(s) failed; first: "
                             f"{self.failures[0]}")
        write_setpoints_csv(path, self.t, self.inputs, self.input_rates, self.position,
                            self.quaternion, self.parasitic_angle, self.tilt, self.input_units)

    def summary(self) -> dict[str, Any]:
        """Peaks of the main quantities (JSON-friendly; angles in degrees).

        Examples
        --------
        >>> import pcmkit
        >>> from pcmkit.analysis.trajectory import point_to_point, solve_trajectory
        >>> robot = pcmkit.load_design("keops-delta")
        >>> p = point_to_point([0, 0, 0.46], [0.002, 0, 0.46], duration=0.2, dwell=0.0)
        >>> s = solve_trajectory(robot, p, rate=10.0).summary()
        >>> s["points"], s["failed"], s["converged"]
        (3, 0, True)
        """
        def peak(a):
            a = np.asarray(a, dtype=float)
            return float(np.nanmax(np.abs(a))) if np.any(np.isfinite(a)) else None

        return {
            "design": self.design_name,
            "kind": self.kind,
            "points": self.n_points,
            "rate_hz": self.rate,
            "t_start_s": float(self.t[0]),
            "t_end_s": float(self.t[-1]),
            "converged": self.all_converged,
            "failed": len(self.failures),
            "violations": [str(v) for v in self.violations],
            "input_units": list(self.input_units),
            "max_abs_input_rate": [peak(self.input_rates[:, i])
                                   for i in range(self.inputs.shape[1])],
            "max_abs_input_acceleration": [peak(self.input_accelerations[:, i])
                                           for i in range(self.inputs.shape[1])],
            "input_range": [[float(np.nanmin(self.inputs[:, i])),
                             float(np.nanmax(self.inputs[:, i]))]
                            if np.any(np.isfinite(self.inputs[:, i])) else None
                            for i in range(self.inputs.shape[1])],
            "max_parasitic_angle_deg": _deg(peak(self.parasitic_angle)),
            "max_inertial_force_n": (None if self.inertial_force is None
                                     else peak(np.linalg.norm(self.inertial_force, axis=1))),
            "max_tilt_deg": _deg(peak(self.tilt)),
            "max_strain": peak(self.max_strain),
            "mean_iterations": (float(np.mean(self.iterations[self.converged]))
                                if self.converged.any() else None),
            "notes": list(self.notes),
        }


def _deg(x: float | None) -> float | None:
    return None if x is None else math.degrees(x)


# ---------------------------------------------------------------------------------------------
# singularity hook
# ---------------------------------------------------------------------------------------------


def singularity_measures_of(robot: Robot, sol: Solution,
                            measure: Callable[[Robot, Solution], Any] | None = None
                            ) -> tuple[float, float, float] | None:
    """(det_sign, condition_number, min_singular_value) of a converged solution, or None.

    Parameters
    ----------
    robot, sol
    measure : callable, optional
        ``measure(robot, sol)`` returning an object with ``det_sign``, ``condition_number``
        and ``min_singular_value`` (or None); default
        :func:`pcmkit.analysis.jacobian.singularity_measures` when that module is there.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> stub = lambda robot, sol: SimpleNamespace(det_sign=-1, condition_number=10.0,
    ...                                           min_singular_value=0.1)
    >>> singularity_measures_of(None, None, stub)
    (-1.0, 10.0, 0.1)
    """
    fn = measure if measure is not None else _singularity_measures
    if fn is None:
        return None
    m = fn(robot, sol)
    if m is None:
        return None
    return (float(np.sign(m.det_sign)), float(m.condition_number),
            float(m.min_singular_value))


# ---------------------------------------------------------------------------------------------
# the solve
# ---------------------------------------------------------------------------------------------


def _targets(path: TimedPath, t: NDArray[np.float64], interpolation: str):
    """Path values (and orientations) at the set-point times (held after the last point)."""
    tc = np.clip(t, path.t[0], path.t[-1])
    if interpolation not in ("cubic", "linear"):
        raise ValueError(f"interpolation must be 'cubic' or 'linear', got {interpolation!r}")
    use_cubic = interpolation == "cubic" and path.n_points >= 4

    def interp(values: NDArray[np.float64]) -> NDArray[np.float64]:
        if use_cubic:
            from scipy.interpolate import CubicSpline

            return CubicSpline(path.t, values, axis=0)(tc)
        return np.column_stack([np.interp(tc, path.t, values[:, j])
                                for j in range(values.shape[1])])

    values = interp(path.values)
    q = None
    if path.orientation is not None:
        q0 = path.orientation.copy()
        flip = np.concatenate([[False], np.einsum("ij,ij->i", q0[1:], q0[:-1]) < 0])
        q0 *= np.where(np.cumsum(flip) % 2 == 1, -1.0, 1.0)[:, None]
        q = interp(q0)
        q /= np.linalg.norm(q, axis=1, keepdims=True)
    return values, q


@dataclass(frozen=True)
class _Inertia:
    """The d'Alembert load along a platform path (see solve_trajectory's ``inertial``)."""

    mass: float
    com: NDArray[np.float64]          # (3,) platform frame
    acceleration: NDArray[np.float64]  # (K, 3) of the reference point
    omega: NDArray[np.float64] | None  # (K, 3) prescribed angular velocity (pose paths)
    alpha: NDArray[np.float64] | None  # (K, 3) and acceleration
    inertia: NDArray[np.float64]      # (3, 3) about the centre of mass, platform frame

    def loads(self, k: int, R: NDArray[np.float64]) -> tuple[NDArray, NDArray]:
        """(force, moment about the reference point) at point k with platform rotation R."""
        rc = R @ self.com
        a = self.acceleration[k]
        moment = np.zeros(3)
        if self.omega is not None and self.alpha is not None:
            w, al = self.omega[k], self.alpha[k]
            a = a + np.cross(al, rc) + np.cross(w, np.cross(w, rc))
            Iw = R @ self.inertia @ R.T
            moment = -(Iw @ al + np.cross(w, Iw @ w))
        force = -self.mass * a
        return force, moment + np.cross(rc, force)

    def solve(self, robot, k, target, orientation, f, m, guess, passes: int = 4):
        """The IK at point k with the inertial load of the solved rotation (re-solved while
        the load's moment about the reference point still changes)."""
        from ..rotations import matrix_from_quaternion

        if orientation is not None:  # prescribed
            R = matrix_from_quaternion(np.asarray(orientation, dtype=float))
        elif guess is not None and guess.converged:
            R = guess.rotation_matrix
        else:
            R = robot.home_solution().rotation_matrix
        fi, mi = self.loads(k, R)
        sol = None
        for _ in range(passes):
            sol = robot.inverse(target, orientation=orientation, force=f + fi, moment=m + mi,
                                guess=guess if sol is None else sol, enforce_limits=False)
            if not sol.converged:
                break
            fi2, mi2 = self.loads(k, sol.rotation_matrix)
            if np.abs(mi2 - mi).max() <= 1e-12 * max(1.0, float(np.abs(mi).max())):
                break
            fi, mi = fi2, mi2
        assert sol is not None
        return sol, fi, mi


def _inertial_loads(robot, targets: NDArray, q_targets: NDArray | None, dt: float) -> _Inertia:
    from ..rotations import matrix_from_quaternion

    mp = robot.design.mass_properties()
    acc = _derivative(_derivative(targets, dt), dt)
    omega = alpha = None
    if q_targets is not None:
        R = np.array([matrix_from_quaternion(q) for q in q_targets])
        dR = _derivative(R.reshape(len(R), 9), dt).reshape(R.shape)
        W = dR @ np.transpose(R, (0, 2, 1))  # hat(omega), global frame
        omega = 0.5 * np.stack([W[:, 2, 1] - W[:, 1, 2], W[:, 0, 2] - W[:, 2, 0],
                                W[:, 1, 0] - W[:, 0, 1]], axis=1)
        alpha = _derivative(omega, dt)
    return _Inertia(mp.mass, mp.com, acc, omega, alpha, mp.inertia)


def _derivative(y: NDArray[np.float64], dt: float) -> NDArray[np.float64]:
    if y.shape[0] < 2:
        return np.zeros_like(y)
    return np.gradient(y, dt, axis=0, edge_order=2 if y.shape[0] >= 3 else 1)


def solve_trajectory(robot: Robot, path: TimedPath, force: ArrayLike | None = None,
                     moment: ArrayLike | None = None, rate: float = DEFAULT_RATE, *,
                     interpolation: str = "cubic",
                     singularity: str | Callable[..., Any] | None = "auto",
                     singularity_every: int = 10,
                     max_consecutive_failures: int = 5,
                     progress: Callable[[int, int], None] | None = None,
                     keep_solutions: bool = False, inertial: bool = False) -> Trajectory:
    """Solve FK or IK at every controller tick along a path, each warm-started (continuation).

    The path is interpolated at ``t0 + k / rate`` (k = 0, 1, ...; the last tick is the
    first at or after the path's end, where the end point is held). The first point starts
    from the home pose (a cold solve, with the solver's bounded continuation); each next
    point starts from the last converged one. A point that fails is recorded in
    :attr:`Trajectory.failures` with its time and reason and the next point again starts
    from the last converged solution; after ``max_consecutive_failures`` failures in a row
    the remaining points are recorded as not attempted. Limits are checked afterwards
    (:func:`check_limits`); the stroke is checked there too (the solves themselves do not
    stop at the stroke, so that the report says how far beyond it the path goes).

    Parameters
    ----------
    robot : Robot
    path : TimedPath
        ``"position"``: platform positions (IK; pose designs use the path's orientations,
        else the design's home orientation); ``"inputs"``: actuator inputs (FK).
    force, moment : (3,), optional
        Constant external load at the platform, N and N m.
    rate : float
        Set-points per second, Hz.
    interpolation : {"cubic", "linear"}
        Between path points: a not-a-knot cubic spline (paths of 4+ points) or straight.
    singularity : "auto", callable or None
        ``"auto"``: ``pcmkit.analysis.jacobian.singularity_measures`` if available; a
        callable ``f(robot, solution)`` (same result attributes); None: not checked.
    singularity_every : int
        Evaluate the measures at every this many converged points (and the last); where
        the determinant's sign differs between two evaluations, at every point between
        them, so a crossing is located to one set-point (two crossings within this many
        points cancel and are missed; 1 checks every point, at about twice the cost).
    max_consecutive_failures : int
        Stop after this many failed points in a row.
    progress : callable, optional
        ``progress(done, total)`` after every point.
    keep_solutions : bool
        Keep every :class:`~pcmkit.Solution` (memory: rod states of every point).
    inertial : bool
        Add the platform's quasi-static inertial load (d'Alembert) to the load at every
        point: the force -m a_c at the centre of mass of the platform and its bodies
        (``Design.mass_properties``), a_c from the path's second derivative (central
        differences at the rate), and for pose paths the moment -(I alpha + omega x I
        omega) of the prescribed rotation. Its moment about the reference point uses the
        solved rotation (re-solved until consistent). Position paths of 3-input robots
        leave out the parasitic rotation's own inertia (second order). Platform paths only
        (a path of inputs has no prescribed acceleration). The loads are in
        :attr:`Trajectory.inertial_force` and :attr:`Trajectory.inertial_moment`.

    Returns
    -------
    Trajectory

    Raises
    ------
    ValueError
        A path that does not fit the robot (number of inputs, orientations for a position
        design), a bad rate or load.

    Examples
    --------
    >>> import pcmkit
    >>> from pcmkit.analysis.trajectory import point_to_point, solve_trajectory
    >>> robot = pcmkit.load_design("keops-delta")
    >>> p = point_to_point([0, 0, 0.46], [0.0, 0.0, 0.45], duration=0.5, dwell=0.0)
    >>> traj = solve_trajectory(robot, p, rate=10.0, force=[0, 0, 5])
    >>> traj.n_points, traj.all_converged, round(float(traj.inputs[-1, 0]), 4)
    (6, True, 0.3231)
    """
    if not (isinstance(rate, int | float) and rate > 0 and math.isfinite(rate)):
        raise ValueError(f"rate must be a positive number (Hz), got {rate!r}")
    n = robot.n_inputs
    principal = robot.design.principal
    if path.kind == "inputs":
        if path.values.shape[1] != n:
            raise ValueError(f"the path has {path.values.shape[1]} inputs, {robot.name} has {n}")
        kind = "forward"
    else:
        kind = "inverse"
        if path.orientation is not None and principal != "pose":
            raise ValueError(f"design {robot.name!r} controls the position only; a path for "
                             "it has no orientations")
    if max_consecutive_failures < 1:
        raise ValueError("max_consecutive_failures must be >= 1")
    if singularity_every < 1:
        raise ValueError("singularity_every must be >= 1")
    f = np.zeros(3) if force is None else np.asarray(force, dtype=float).reshape(3)
    m = np.zeros(3) if moment is None else np.asarray(moment, dtype=float).reshape(3)
    if not (np.all(np.isfinite(f)) and np.all(np.isfinite(m))):
        raise ValueError("force and moment must be finite")
    K = int(math.ceil(path.duration * rate - 1e-9)) + 1
    if K > MAX_POINTS:
        raise ValueError(f"{path.duration:g} s at {rate:g} Hz gives {K} set-points (at most "
                         f"{MAX_POINTS}): lower the rate")
    dt = 1.0 / rate
    t = path.t[0] + np.arange(K) * dt
    targets, q_targets = _targets(path, t, interpolation)

    notes: list[str] = []
    if kind == "inverse" and principal == "pose" and path.orientation is None:
        notes.append("the path gives no orientation: the design's home orientation was used")
    inertia = None
    if inertial:
        if kind != "inverse":
            raise ValueError("inertial: a path of actuator inputs prescribes no platform "
                             "acceleration; give a platform path (positions)")
        inertia = _inertial_loads(robot, targets, q_targets, dt)
        if inertia.mass == 0.0:
            notes.append("inertial: the design's platform is massless (platform_mass and "
                         "[[bodies]]): no inertial load")
        else:
            notes.append(f"inertial: the d'Alembert load of {inertia.mass:.4g} kg at its "
                         "centre of mass added at every point"
                         + ("" if q_targets is not None else
                            " (the parasitic rotation's own inertia left out)"))
    f_in = np.zeros((K, 3))
    m_in = np.zeros((K, 3))
    if singularity == "auto":
        measure = _singularity_measures
        if measure is None:
            notes.append("singularity crossing not checked: pcmkit.analysis.jacobian is not "
                         "available")
    elif singularity is None or singularity is False:
        measure = None
        notes.append("singularity crossing not checked (disabled)")
    elif callable(singularity):
        measure = singularity
    else:
        raise ValueError(f"singularity must be 'auto', a callable or None, got {singularity!r}")

    N = robot.n_rods
    inputs = np.full((K, n), np.nan)
    position = np.full((K, 3), np.nan)
    quat = np.full((K, 4), np.nan)
    parasitic = np.full(K, np.nan)
    tilt = np.full(K, np.nan)
    strain = np.full((K, N), np.nan)
    jtilt = np.full((K, N), np.nan)
    iters = np.zeros(K, dtype=np.int64)
    ok = np.zeros(K, dtype=bool)
    det = np.full(K, np.nan)
    cond = np.full(K, np.nan)
    smin = np.full(K, np.nan)
    failures: list[PointFailure] = []
    sols: list[Solution] = []
    pending: list[tuple[int, Solution]] = []  # converged since the last singularity check
    last_sign = np.nan
    guess = None
    in_a_row = 0

    def measure_at(j: int, s: Solution) -> float:
        sm = singularity_measures_of(robot, s, measure)
        if sm is None:
            return np.nan
        det[j], cond[j], smin[j] = sm
        return sm[0]

    def check_pending(final: bool) -> None:
        nonlocal last_sign
        if not pending:
            return
        j, s = pending[-1]
        if not final and len(pending) < singularity_every and not np.isnan(last_sign):
            return
        sign = measure_at(j, s)
        if np.isfinite(last_sign) and np.isfinite(sign) and sign != last_sign:
            for jj, ss in pending[:-1]:  # locate the crossing
                measure_at(jj, ss)
        last_sign = sign
        pending.clear()

    for k in range(K):
        if kind == "forward":
            sol = robot.forward(targets[k], force=f, moment=m, guess=guess,
                                enforce_limits=False)
        elif inertia is None or inertia.mass == 0.0:
            orientation = q_targets[k] if q_targets is not None else None
            sol = robot.inverse(targets[k], orientation=orientation, force=f, moment=m,
                                guess=guess, enforce_limits=False)
        else:
            orientation = q_targets[k] if q_targets is not None else None
            sol, f_in[k], m_in[k] = inertia.solve(robot, k, targets[k], orientation, f, m,
                                                  guess)
        iters[k] = sol.iterations
        if keep_solutions:
            sols.append(sol)
        if sol.converged:
            ok[k] = True
            in_a_row = 0
            guess = sol
            inputs[k] = sol.inputs
            position[k] = sol.position
            quat[k] = sol.quaternion
            parasitic[k] = sol.parasitic_angle
            tilt[k] = sol.tilt
            strain[k] = sol.max_strain
            jtilt[k] = sol.joint_tilt
            if measure is not None:
                pending.append((k, sol))
                check_pending(final=False)
        else:
            failures.append(PointFailure(k, float(t[k]), sol.status, sol.message))
            in_a_row += 1
            if in_a_row >= max_consecutive_failures and k + 1 < K:
                msg = (f"not attempted: stopped after {in_a_row} consecutive failures "
                       f"(set-points {k + 1}..{K - 1}, t = {t[k + 1]:.4f}..{t[-1]:.4f} s)")
                failures.append(PointFailure(k + 1, float(t[k + 1]), "not_attempted", msg))
                break
        if progress is not None:
            progress(k + 1, K)
    if measure is not None:
        check_pending(final=True)

    rates = _derivative(inputs, dt)
    accels = _derivative(rates, dt)
    traj = Trajectory(
        t=t, inputs=inputs, input_rates=rates, input_accelerations=accels, position=position,
        quaternion=quat, parasitic_angle=parasitic, tilt=tilt, max_strain=strain,
        joint_tilt=jtilt, iterations=iters, converged=ok, det_sign=det,
        condition_number=cond, min_singular_value=smin, failures=tuple(failures),
        violations=(), kind=kind, design_name=robot.name, input_units=robot.input_units,
        force=f, moment=m, rate=float(rate), path=path, notes=tuple(notes),
        inertial_force=f_in if inertial else None, inertial_moment=m_in if inertial else None,
        solutions=tuple(sols) if keep_solutions else None,
    )
    return replace(traj, violations=check_limits(robot, traj))


# ---------------------------------------------------------------------------------------------
# limit checks and retiming
# ---------------------------------------------------------------------------------------------


def _runs(mask: NDArray[np.bool_]) -> list[tuple[int, int]]:
    """(first, last) index of every run of True."""
    idx = np.flatnonzero(mask)
    if idx.size == 0:
        return []
    breaks = np.flatnonzero(np.diff(idx) > 1)
    starts = np.concatenate([[idx[0]], idx[breaks + 1]])
    ends = np.concatenate([idx[breaks], [idx[-1]]])
    return list(zip(starts.tolist(), ends.tolist(), strict=True))


def _over(t, values, limit, check, item, unit, out: list[LimitViolation]) -> None:
    v = np.abs(values)
    mask = np.isfinite(v) & (v > limit * (1.0 + CHECK_RTOL))
    for a, b in _runs(mask):
        j = a + int(np.argmax(v[a:b + 1]))
        out.append(LimitViolation(check, item, float(t[a]), float(t[b]), float(v[j]),
                                  float(t[j]), float(limit), unit))


def check_limits(robot: Robot, traj: Trajectory) -> tuple[LimitViolation, ...]:
    """Check a trajectory against the design's limits.

    Checks (each limit only where the design gives one): the stroke of every input
    (``input_limits``), actuator speed (``max_speed``) and acceleration
    (``max_acceleration``), the bending strain of every rod (``material.strain_limit``),
    the tilt of every spherical joint (``tilt_limit``), and singularity crossing (a sign
    change of the Jacobian determinant between consecutive converged points, when the
    trajectory has singularity measures). Speeds and accelerations are checked only where
    the neighbouring points converged.

    Returns
    -------
    tuple of LimitViolation
        One per interval of consecutive set-points over a limit, in the order of the checks.
    """
    t = traj.t
    out: list[LimitViolation] = []
    design = robot.design
    units = robot.input_units
    lim = robot.input_limits
    for i in range(robot.n_inputs):
        x = traj.inputs[:, i]
        lo, hi = lim[i]
        for mask, bound in ((x < lo - 1e-12, lo), (x > hi + 1e-12, hi)):
            mask = mask & np.isfinite(x)
            for a, b in _runs(mask):
                seg = np.abs(x[a:b + 1] - bound)
                j = a + int(np.argmax(seg))
                out.append(LimitViolation("stroke", f"input {i + 1}", float(t[a]), float(t[b]),
                                          float(x[j]), float(t[j]), float(bound), units[i]))
    for i, act in enumerate(design.actuators):
        if act.max_speed is not None:
            _over(t, traj.input_rates[:, i], act.max_speed, "speed", f"input {i + 1}",
                  f"{units[i]}/s", out)
    for i, act in enumerate(design.actuators):
        if act.max_acceleration is not None:
            _over(t, traj.input_accelerations[:, i], act.max_acceleration, "acceleration",
                  f"input {i + 1}", f"{units[i]}/s^2", out)
    for r, rod in enumerate(design.rods):
        if rod.material.strain_limit is not None:
            _over(t, traj.max_strain[:, r], rod.material.strain_limit, "strain",
                  f"rod {r + 1}", "", out)
    for r, rod in enumerate(design.rods):
        if rod.tilt_limit is not None:
            _over(t, traj.joint_tilt[:, r], rod.tilt_limit, "joint_tilt", f"rod {r + 1}",
                  "rad", out)
    sign = traj.det_sign
    idx = np.flatnonzero(np.isfinite(sign) & (sign != 0))
    for a, b in zip(idx[:-1], idx[1:], strict=True):
        if sign[a] != sign[b]:
            out.append(LimitViolation("singularity", "Jacobian", float(t[a]), float(t[b]),
                                      float(sign[b]), float(t[b]), 0.0, ""))
    return tuple(out)


def time_scale_for_limits(robot: Robot, traj: Trajectory, margin: float = 0.01) -> float:
    """How many times slower the path must run for the speed and acceleration limits to hold.

    The model is quasi-static, so running a path ``s`` times slower divides the input
    speeds by ``s`` and the accelerations by ``s**2`` and changes nothing else.

    Parameters
    ----------
    robot, traj
    margin : float
        Relative margin added to the factor (numerical differentiation).

    Returns
    -------
    float
        1.0 when the limits already hold (or the design gives none), else the factor.

    Examples
    --------
    >>> import pcmkit
    >>> from pcmkit.analysis.trajectory import line, solve_trajectory, workspace_centre
    >>> robot = pcmkit.load_design("keops-delta")
    >>> path = line(workspace_centre(robot), "z", amplitude=0.004, speed=0.2, dwell=0.0)
    >>> traj = solve_trajectory(robot, path, rate=25.0)
    >>> bool(time_scale_for_limits(robot, traj) > 1.5)
    True
    """
    s = 1.0
    for i, act in enumerate(robot.design.actuators):
        v = traj.input_rates[:, i]
        a = traj.input_accelerations[:, i]
        if act.max_speed is not None and np.any(np.isfinite(v)):
            s = max(s, float(np.nanmax(np.abs(v))) / act.max_speed)
        if act.max_acceleration is not None and np.any(np.isfinite(a)):
            s = max(s, math.sqrt(float(np.nanmax(np.abs(a))) / act.max_acceleration))
    return 1.0 if s <= 1.0 else s * (1.0 + margin)

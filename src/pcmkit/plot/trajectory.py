"""Figures of trajectories and of model-vs-IMU comparisons, in the style of the paper.

matplotlib is imported when a function is called, never when pcmkit is imported; the
figures are built with :class:`matplotlib.figure.Figure` (no pyplot state, no GUI backend)
and saved atomically (temporary file + rename).

* :func:`plot_trajectory`: rho_i(t), the 3D path of the platform, the quaternion e0..e3(t)
  and the parasitic angle and tilt (t).
* :func:`plot_comparison`: Figures 12-14 of the paper: (a) the quaternion components and
  (b) the Euler angle 2 acos|e0| and the tilt, theory in red, measured in blue; the central
  zone shaded.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ..analysis.compare import Comparison
    from ..analysis.trajectory import Trajectory

__all__ = ["plot_trajectory", "plot_comparison", "save_figure", "FIGURE_FORMATS"]

THEORY = "tab:red"
MEASURED = "tab:blue"
#: File extensions :func:`save_figure` accepts.
FIGURE_FORMATS = ("png", "pdf", "svg", "jpg", "jpeg", "eps", "ps", "tif", "tiff", "webp")


def _figure(width: float, height: float) -> Figure:
    try:
        from matplotlib.figure import Figure
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError('plots need matplotlib: pip install "pcmkit[plot]"') from exc
    return Figure(figsize=(width, height), layout="constrained")


def save_figure(fig: Figure, path: str | os.PathLike, dpi: int = 150) -> None:
    """Save a figure atomically; the format comes from the extension.

    Raises
    ------
    ValueError
        An extension that is not in :data:`FIGURE_FORMATS`.
    """
    from ..io.paths import atomic_write

    fmt = Path(path).suffix.lower().lstrip(".")
    if fmt not in FIGURE_FORMATS:
        raise ValueError(f"figure format {fmt!r} unknown: use one of {', '.join(FIGURE_FORMATS)}")
    atomic_write(path, lambda tmp: fig.savefig(tmp, format=fmt, dpi=dpi))


def _input_scale(unit: str) -> tuple[float, str]:
    return (180.0 / math.pi, "deg") if unit == "rad" else (1e3, "mm")


def plot_trajectory(traj: Trajectory, path: str | os.PathLike | None = None,
                    title: str | None = None) -> Figure:
    """Inputs, 3D path, quaternion and angles of a trajectory (2 x 2 panels).

    Parameters
    ----------
    traj : Trajectory
    path : path-like, optional
        Save the figure there (png, pdf, svg, ...).
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import pcmkit
    >>> from pcmkit.analysis.trajectory import point_to_point, solve_trajectory
    >>> robot = pcmkit.load_design("keops-delta")
    >>> p = point_to_point([0, 0, 0.46], [0.002, 0, 0.46], duration=0.2, dwell=0.0)
    >>> traj = solve_trajectory(robot, p, rate=10.0)
    >>> with tempfile.TemporaryDirectory() as d:
    ...     fig = plot_trajectory(traj, pathlib.Path(d) / "t.png")
    ...     (pathlib.Path(d) / "t.png").stat().st_size > 0
    True
    """
    fig = _figure(12.0, 9.0)
    grid = fig.add_gridspec(3, 2)
    t = traj.t
    ax = fig.add_subplot(grid[0, 0])
    for i, unit in enumerate(traj.input_units):
        k, label = _input_scale(unit)
        ax.plot(t, traj.inputs[:, i] * k, label=f"rho_{i + 1} ({label})")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("inputs (" + ", ".join(sorted({_input_scale(u)[1] for u in
                                                 traj.input_units})) + ")")
    ax.set_title("actuator inputs")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")

    ax3 = fig.add_subplot(grid[0:2, 1], projection="3d")
    p = traj.position * 1e3
    ax3.plot(p[:, 0], p[:, 1], p[:, 2], color=THEORY)
    ok = np.flatnonzero(np.isfinite(p[:, 0]))
    if ok.size:
        ax3.scatter(*p[ok[0]], color="k", s=12, label="start")
        ax3.legend(fontsize="small")
        lo, hi = np.nanmin(p, axis=0), np.nanmax(p, axis=0)
        half = max(float(np.max(hi - lo)) / 2, 1.0)  # mm; equal scales, >= 2 mm wide
        mid = (lo + hi) / 2
        ax3.set_xlim(mid[0] - half, mid[0] + half)
        ax3.set_ylim(mid[1] - half, mid[1] + half)
        ax3.set_zlim(mid[2] - half, mid[2] + half)
    ax3.set_xlabel("x (mm)")
    ax3.set_ylabel("y (mm)")
    ax3.set_zlabel("z (mm)")
    ax3.set_title("platform path")
    if traj.design_name and _z_down(traj):
        ax3.invert_zaxis()  # the paper's frame: z points down
        ax3.set_zlabel("z (mm, down)")

    ax = fig.add_subplot(grid[1, 0])
    for j in (1, 2, 3):
        ax.plot(t, traj.quaternion[:, j], label=f"e{j}")
    _noise_floor(ax, traj.quaternion[:, 1:4], QUATERNION_SCALE, QUATERNION_RESOLUTION,
                 symmetric=True)
    ax.set_ylabel("e1, e2, e3 (-)")
    ax.set_title("platform orientation (quaternion)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small", ncol=4)
    ax = fig.add_subplot(grid[2, 0], sharex=ax)
    ax.plot(t, traj.quaternion[:, 0], color="tab:blue", label="e0")
    e0 = traj.quaternion[:, 0]
    if np.isfinite(e0).any() and 1.0 - np.nanmin(e0) < QUATERNION_SCALE:
        ax.set_ylim(1.0 - QUATERNION_SCALE, 1.0 + 0.1 * QUATERNION_SCALE)
    ax.set_ylabel("e0 (-)")
    ax.ticklabel_format(axis="y", useOffset=False)
    ax.set_xlabel("t (s)")
    ax.grid(True, alpha=0.3)

    ax = fig.add_subplot(grid[2, 1])
    ax.plot(t, np.degrees(traj.parasitic_angle), color=THEORY, label="parasitic angle")
    ax.plot(t, np.degrees(traj.tilt), color="tab:orange", ls="--", label="tilt")
    _noise_floor(ax, np.degrees(np.column_stack([traj.parasitic_angle, traj.tilt])),
                 ANGLE_SCALE_DEG, ANGLE_RESOLUTION_DEG, symmetric=False)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("angle (deg)")
    ax.set_title("parasitic angle 2 acos|e0| and tilt")
    ax.grid(True, alpha=0.3)
    labelled = False
    for v in traj.violations:
        if v.check != "singularity":
            ax.axvspan(v.t_start, v.t_end, color="#f6d0c8", zorder=0,
                       label=None if labelled else "a limit is violated (see the report)")
            labelled = True
    ax.legend(fontsize="small")
    fig.suptitle(title or f"{traj.design_name}: {traj.kind} trajectory, {traj.n_points} "
                 f"set-points at {traj.rate:g} Hz")
    if path is not None:
        save_figure(fig, path)
    return fig


#: smallest span of the quaternion and angle axes: a curve below it is drawn on this fixed
#: scale, not blown up to fill the panel (solver and discretisation noise is ~1e-9 to 1e-6)
QUATERNION_SCALE = 1e-3
ANGLE_SCALE_DEG = 0.1
#: the model's resolution, marked as a band: the pose error of the default discretisation
#: against one 8 times finer (python benchmarks/bench_solvers.py: quaternion ~7e-7)
QUATERNION_RESOLUTION = 1e-6
ANGLE_RESOLUTION_DEG = float(np.degrees(2e-6))


def _noise_floor(ax: Any, values: np.ndarray, scale: float, resolution: float,
                 symmetric: bool) -> None:
    """Keep a fixed axis span when the curves are smaller than ``scale``, with a band of
    +-``resolution`` (the model's resolution) marked, so that noise is shown as noise."""
    finite = values[np.isfinite(values)]
    peak = float(np.max(np.abs(finite))) if finite.size else 0.0
    if peak >= scale:
        return
    if symmetric:
        ax.set_ylim(-scale, scale)
        ax.axhspan(-resolution, resolution, color="0.8", alpha=0.6, zorder=0,
                   label=f"model resolution (+-{resolution:.0e})")
    else:
        ax.set_ylim(0.0, scale)
        ax.axhspan(0.0, resolution, color="0.8", alpha=0.6, zorder=0,
                   label=f"model resolution ({resolution:.0e})")


def _z_down(traj: Trajectory) -> bool:
    try:
        from ..design import load_builtin

        g = load_builtin(traj.design_name).gravity
        return g[2] > 0
    except Exception:  # a design from a file: keep the axis as it is
        return False


def _shade(ax: Any, t: np.ndarray, mask: np.ndarray | None) -> None:
    if mask is None or not mask.any():
        return
    idx = np.flatnonzero(mask)
    breaks = np.flatnonzero(np.diff(idx) > 1)
    starts = np.concatenate([[idx[0]], idx[breaks + 1]])
    ends = np.concatenate([idx[breaks], [idx[-1]]])
    for a, b in zip(starts, ends, strict=True):
        ax.axvspan(t[a], t[b], color="0.92", zorder=0)


def plot_comparison(cmp: Comparison, path: str | os.PathLike | None = None,
                    title: str | None = None) -> Figure:
    """Theory (red) vs measured (blue): quaternion components and angles (Figures 12-14).

    Parameters
    ----------
    cmp : Comparison
    path : path-like, optional
        Save the figure there.
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> from pcmkit.analysis.compare import _demo_comparison
    >>> fig = plot_comparison(_demo_comparison())
    >>> len(fig.axes)
    6
    """
    fig = _figure(12.0, 7.5)
    grid = fig.add_gridspec(4, 2)
    t = cmp.t
    for j in range(4):
        ax = fig.add_subplot(grid[j, 0])
        _shade(ax, t, cmp.central)
        ax.plot(t, cmp.model_quaternion[:, j], color=THEORY, label="theory")
        ax.plot(t, cmp.measured_quaternion[:, j], color=MEASURED, lw=0.8, label="measured")
        ax.set_ylabel(f"e{j}")
        if j == 0:
            ax.ticklabel_format(axis="y", useOffset=False)
        ax.grid(True, alpha=0.3)
        if j == 0:
            ax.set_title("(a) quaternion")
            ax.legend(fontsize="small", loc="best")
        if j == 3:
            ax.set_xlabel("t (s)")
    s = cmp.summary
    ax = fig.add_subplot(grid[0:2, 1])
    _shade(ax, t, cmp.central)
    ax.plot(t, np.degrees(cmp.model_euler_angle), color=THEORY, label="theory")
    ax.plot(t, np.degrees(cmp.measured_euler_angle), color=MEASURED, lw=0.8,
            label="measured")
    ax.set_ylabel("Euler angle 2 acos|e0| (deg)")
    ax.set_title(f"(b) Euler angle: mean |error| {s['euler_angle_deg'].mean_abs:.3g} deg")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    ax = fig.add_subplot(grid[2:4, 1])
    _shade(ax, t, cmp.central)
    ax.plot(t, np.degrees(cmp.model_tilt), color=THEORY, label="theory")
    ax.plot(t, np.degrees(cmp.measured_tilt), color=MEASURED, lw=0.8, label="measured")
    ax.set_ylabel("tilt (deg)")
    ax.set_xlabel("t (s)")
    head = f"(c) tilt: mean |error| {s['tilt_deg'].mean_abs:.3g} deg"
    if cmp.central_summary is not None and cmp.central_summary["tilt_deg"].n:
        head += (f"; {cmp.central_summary['tilt_deg'].mean_abs:.3g} deg in the central "
                 "zone (shaded)")
    ax.set_title(head)
    ax.grid(True, alpha=0.3)
    fig.suptitle(title or f"theory (red) vs measured (blue); time offset {cmp.offset:.3f} s "
                 f"({cmp.offset_method})")
    if path is not None:
        save_figure(fig, path)
    return fig

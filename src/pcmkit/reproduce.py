"""``pcmkit reproduce``: regenerate the analogues of the paper's figures and a report.

For the built-in designs, on pcmkit's public API, this writes into one directory:

============  =====================================  ==========================================
paper         what                                   data (same directory)
============  =====================================  ==========================================
Figure 4      translational / rotational ellipsoids  ``fig04_ellipsoids_<design>.json``
Figure 6a/b   rotational-delta workspace,            ``workspace_rotational-delta.nc``
              actuator- and parasitic-limited
Figure 7a/b   keops-delta workspace, same views      ``workspace_keops-delta.nc`` (no load)
Figure 8a-d   keops-delta, four load cases           ``workspace_keops-delta.nc``
Figures 12-14 motions along Z, X, Y: quaternions     ``fig12_line-z_keops-delta.csv`` ...
              and Euler angle (= parasitic angle)
============  =====================================  ==========================================

plus ``report.md`` (every figure with its data source, the numbers behind each of the paper's
statements, the assumed parameters and the run's duration) and ``numbers.json`` (the same
numbers for scripts). Every file is written atomically (temporary file, then rename).

``--quick`` uses coarse grids (20 mm on keops-delta, 40 mm on rotational-delta), three planes
around the home height, 20 Hz trajectories and one design per figure; it runs in well under
two minutes. The full run maps every plane the axis reaches on a 10 mm grid (the settings of
``docs/workspace.md``), solves the trajectories at 100 Hz and draws Figure 4 for every Delta
design.

Needs the ``workspace`` and ``plot`` extras (xarray, h5netcdf, matplotlib).

Examples
--------
>>> import argparse
>>> parser = argparse.ArgumentParser(prog="pcmkit")
>>> _ = add_reproduce_parser(parser.add_subparsers())
>>> args = parser.parse_args(["reproduce", "--quick", "--out", "figs"])
>>> args.quick, args.out, args.handler is cmd_reproduce
(True, 'figs', True)
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "FigureRecord",
    "ReproduceSettings",
    "Reproduction",
    "add_reproduce_parser",
    "cmd_reproduce",
    "main",
    "reproduce",
]

#: The Delta designs whose ellipsoids the full run draws (the quick run: the first only).
ELLIPSOID_DESIGNS: tuple[str, ...] = ("keops-delta", "vertical-delta", "horizontal-delta",
                                      "rotational-delta")
#: Paper's parasitic-angle limit of the practical workspace, deg.
MAX_PARASITIC_DEG = 10.0
#: Paper's "quasi-translational" threshold, deg.
LOW_PARASITIC_DEG = 5.0


@dataclass(frozen=True)
class ReproduceSettings:
    """Grid and sampling settings of one reproduction run.

    Attributes
    ----------
    quick : bool
        Coarse settings (for CI).
    keops_step, rotational_step : float
        Workspace grid spacing, m.
    plane_spacing : float
        Distance between Z planes, m.
    planes : int or None
        Number of planes centred on the home height; None: every plane the axis reaches
        (:func:`pcmkit.analysis.workspace.axis_range`).
    rate : float
        Trajectory set-points per second, Hz.
    amplitude : float
        Half-length of the line motions, m (an assumption: the paper gives none).
    ellipsoid_designs : tuple of str
    jobs : int or None
        Worker processes of the workspace maps (None: all cores).

    Examples
    --------
    >>> ReproduceSettings.for_run(quick=True).keops_step
    0.02
    >>> ReproduceSettings.for_run(quick=False).planes is None
    True
    """

    quick: bool
    keops_step: float
    rotational_step: float
    plane_spacing: float
    planes: int | None
    rate: float
    amplitude: float
    ellipsoid_designs: tuple[str, ...]
    jobs: int | None

    @classmethod
    def for_run(cls, quick: bool, jobs: int | None = None) -> ReproduceSettings:
        """The quick (CI) or the full settings."""
        if quick:
            return cls(True, 0.02, 0.04, 0.05, 3, 20.0, 0.03, ELLIPSOID_DESIGNS[:1],
                       1 if jobs is None else jobs)
        return cls(False, 0.01, 0.01, 0.05, None, 100.0, 0.03, ELLIPSOID_DESIGNS, jobs)


#: Masses assumed for the paper's IMU (an MTi-680 "at the center of the moving platform", its
#: mass not published), kg: the reproduction shows their effect instead of picking one.
IMU_MASSES: tuple[float, ...] = (0.01, 0.05, 0.1)


@dataclass
class FigureRecord:
    """One regenerated figure: what it shows, its files and where its numbers come from.

    Attributes
    ----------
    paper : str
        The paper's figure, e.g. ``"Figure 7a"``.
    title : str
    image : str
        File name of the figure (in the output directory).
    data : list of str
        File names of the data behind it.
    source : str
        The pcmkit calls and settings that produced it.
    """

    paper: str
    title: str
    image: str
    data: list[str]
    source: str


@dataclass
class Reproduction:
    """Result of :func:`reproduce`.

    Attributes
    ----------
    out : pathlib.Path
        The output directory.
    settings : ReproduceSettings
    figures : list of FigureRecord
    numbers : dict
        The numbers of the report (JSON-friendly), by section.
    duration : float
        Wall time, s.
    report : pathlib.Path
        The Markdown report.
    """

    out: Path
    settings: ReproduceSettings
    figures: list[FigureRecord] = field(default_factory=list)
    numbers: dict[str, Any] = field(default_factory=dict)
    duration: float = 0.0
    report: Path | None = None


# ---------------------------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------------------------


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def _clean(obj: Any) -> Any:
    """NaN/inf -> None (valid JSON), recursively."""
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_clean(v) for v in obj]
    if isinstance(obj, float | np.floating) and not math.isfinite(float(obj)):
        return None
    return obj


def _write_json(path: Path, obj: Any) -> None:
    from .io.paths import atomic_write_text

    atomic_write_text(path, json.dumps(_clean(obj), indent=2, default=_json_default) + "\n")


def _close(fig: Any) -> None:
    import matplotlib.pyplot as plt

    plt.close(fig)


def _f(x: Any, spec: str = ".3g") -> str:
    """Format a number for the report (``-`` for None/NaN)."""
    if x is None:
        return "-"
    x = float(x)
    if not math.isfinite(x):
        return "-"
    return format(x, spec)


def _cell(text: str) -> str:
    """Text for a Markdown table cell (pipes escaped).

    >>> _cell("2 acos|e0|")
    '2 acos\\\\|e0\\\\|'
    """
    return text.replace("|", "\\|")


def _notes(robot: Any) -> str:
    return " ".join(robot.design.notes.split())


def _planes(robot: Any, settings: ReproduceSettings, step: float, loads: Sequence[Any],
            limits: tuple[str, ...]) -> dict[str, np.ndarray]:
    """Each load case's planes: along the line where its wavefront starts (the axis, or the
    vertical through the loaded home pose), ``settings.planes`` of them centred on its
    start, or all that line reaches."""
    from .analysis.workspace import WavefrontOptions, plane_heights

    opts = WavefrontOptions(step, limits=limits)
    zs = plane_heights(robot, settings.plane_spacing, loads, opts=opts, count=settings.planes)
    z0 = float(robot.home_solution().position[2])
    # a case whose line starts nowhere still gets the home plane (its map is empty)
    return {k: (v if len(v) else np.array([z0])) for k, v in zs.items()}


# ---------------------------------------------------------------------------------------------
# the figures
# ---------------------------------------------------------------------------------------------


def _figure4(out: Path, settings: ReproduceSettings, rec: Reproduction) -> None:
    from . import load_design
    from .analysis import motion_ellipsoids, sensitivities
    from .plot.ellipsoids import plot_ellipsoids

    rows = {}
    for name in settings.ellipsoid_designs:
        robot = load_design(name)
        home = robot.home_solution()
        sens = sensitivities(robot, home)
        unit = robot.input_units[0]
        tr, rot = motion_ellipsoids(sens, unit)
        iz = rot.axis_closest_to([0, 0, 1])
        row = {
            "design": name,
            "inputs": np.asarray(home.inputs).tolist(),
            "position": np.asarray(home.position).tolist(),
            "input_unit": unit,
            "translational_semi_axes": tr.semi_axes.tolist(),
            "translational_axes": tr.axes.tolist(),
            "translational_unit": tr.unit,
            "rotational_semi_axes_deg": np.degrees(rot.semi_axes).tolist(),
            "rotational_axes": rot.axes.tolist(),
            "rotational_unit": rot.unit.replace("rad", "deg"),
            "rotational_about_z_deg": float(np.degrees(rot.semi_axes[iz])),
            "rotational_max_deg": float(np.degrees(rot.semi_axes.max())),
        }
        rows[name] = row
        image, data = f"fig04_ellipsoids_{name}.png", f"fig04_ellipsoids_{name}.json"
        fig = plot_ellipsoids(tr, rot, title=f"{name} at the home inputs, no load",
                              path=out / image)
        _close(fig)
        _write_json(out / data, row)
        rec.figures.append(FigureRecord(
            "Figure 4", f"Translational and rotational ellipsoids, {name}", image, [data],
            "`pcmkit.analysis.sensitivities(robot, robot.home_solution())`, "
            f"`motion_ellipsoids(sens, {unit!r})`, `pcmkit.plot.ellipsoids.plot_ellipsoids`; "
            "home inputs, no load"))
    rec.numbers["figure4"] = rows


def _workspace_run(out: Path, settings: ReproduceSettings, name: str, step: float,
                   loads: Sequence[Any]) -> tuple[Any, str, str]:
    from . import load_design
    from .analysis.workspace import workspace_map
    from .io.results import write_netcdf

    robot = load_design(name)
    limits = ("actuator_range",)
    z = _planes(robot, settings, step, loads, limits)
    data = f"workspace_{name}.nc"
    store = out / f".{data}.parts"
    ds = workspace_map(robot, z, step, load_cases=list(loads), limits=limits,
                       max_parasitic=math.radians(MAX_PARASITIC_DEG), jobs=settings.jobs,
                       store=store, fresh=True)
    write_netcdf(ds, out / data)
    _remove_tree(store)
    zs = "; ".join(f"{case}: {', '.join(f'{v:.3f}' for v in heights)}"
                   for case, heights in z.items())
    source = (f"`pcmkit.analysis.workspace.workspace_map(robot, z, step={step:g}, "
              f"load_cases=..., limits=('actuator_range',))` with each load case's planes "
              f"from `plane_heights` (z = {zs} m)")
    return ds, data, source


def _remove_tree(path: Path) -> None:
    import shutil

    if path.exists():
        shutil.rmtree(path, ignore_errors=True)


_REASON_TEXT = {"not_converged": "no equilibrium found", "singular_det": "a singularity",
                "singular_condition": "ill-conditioning", "singular_jt": "a J_T singularity",
                "actuator_range": "the actuators' stroke", "joint_tilt": "the joints' tilt",
                "strain_limit": "the strain limit", "grid_limit": "the grid's edge",
                "unstable": "elastic instability"}


def stopped_by(counts: dict[str, int]) -> str:
    """What stopped a wavefront, from a summary row's ``stop_reasons`` counts: the title a
    workspace figure gets from its data.

    Examples
    --------
    >>> for part in stopped_by({"reachable": 900, "not_converged": 214, "singular_jt": 57,
    ...                         "actuator_range": 0}).split("; "):
    ...     print(part)
    stopped by no equilibrium found (214 points), a J_T singularity (57)
    the actuators' stroke stopped none
    >>> print(stopped_by({"reachable": 900, "actuator_range": 80, "not_converged": 3}))
    limited by the actuators' stroke (80 points), then no equilibrium found (3)
    """
    stops = sorted(((n, k) for k, n in counts.items() if k != "reachable" and n > 0),
                   reverse=True)
    if not stops:
        return "the wavefront stopped nowhere inside the grid"
    parts = [f"{_REASON_TEXT.get(k, k)} ({n}{' points' if i == 0 else ''})"
             for i, (n, k) in enumerate(stops)]
    if stops[0][1] == "actuator_range":
        return "limited by " + parts[0] + (", then " + ", ".join(parts[1:]) if parts[1:] else "")
    tail = "" if counts.get("actuator_range", 0) else "; the actuators' stroke stopped none"
    return "stopped by " + ", ".join(parts) + tail


def _summary_row(row: dict[str, Any]) -> dict[str, Any]:
    keep = ("load_case", "label", "planes", "points", "volume_reachable",
            "volume_max_parasitic", "volume_low_parasitic", "cylinder_radius",
            "cylinder_height", "low_zone_axis_radius", "low_zone_connected",
            "axis_parasitic_deg_max", "central_parasitic_deg_mean", "parasitic_deg_max",
            "parasitic_deg_mean", "stop_reasons")
    return {k: row[k] for k in keep}


def _figures_6_7(out: Path, settings: ReproduceSettings, rec: Reproduction, fig: str,
                 name: str, ds: Any, data: str, source: str) -> None:
    from .analysis.workspace import workspace_summary
    from .plot.workspace import plot_workspace

    rows = workspace_summary(ds, MAX_PARASITIC_DEG, LOW_PARASITIC_DEG)
    row = next(r for r in rows if r["load_case"] == "no_load")
    rec.numbers[f"figure{fig}"] = {"design": name, **_summary_row(row)}
    stopped = stopped_by(row["stop_reasons"])
    for view, letter, what in (("actuators", "a", stopped),
                               ("parasitic", "b", "parasitic angle <= 10 deg")):
        image = f"fig{int(fig):02d}{letter}_workspace_{name}_{view}.png"
        f = plot_workspace(ds, load_case="no_load", view=view, path=out / image,
                           title=f"{name} workspace, no load\n" + what.replace("; ", ";\n"))
        _close(f)
        rec.figures.append(FigureRecord(
            f"Figure {fig}{letter}", f"Workspace of {name}, no load, {what}", image, [data],
            source + f"; `pcmkit.plot.workspace.plot_workspace(ds, 'no_load', view={view!r})`"))


def _figure8(out: Path, rec: Reproduction, name: str, ds: Any, data: str, source: str) -> None:
    from .analysis.workspace import workspace_summary
    from .plot.workspace import plot_load_cases

    rows = workspace_summary(ds, MAX_PARASITIC_DEG, LOW_PARASITIC_DEG)
    rec.numbers["figure8"] = {"design": name, "cases": [_summary_row(r) for r in rows]}
    image = f"fig08_load_cases_{name}.png"
    cases = ["Fz10", "Fz50", "Fy10", "Fx10_Fz50"]
    f = plot_load_cases(ds, cases=cases, path=out / image)
    _close(f)
    rec.figures.append(FigureRecord(
        "Figure 8a-d", f"Load influence on the workspace of {name}: (a) Fz = 10 N, "
        "(b) Fz = 50 N, (c) Fy = 10 N, (d) Fx = 10 N + Fz = 50 N", image, [data],
        source + "; `pcmkit.plot.workspace.plot_load_cases(ds, cases=" + repr(cases) + ")`"))


def _figures_12_14(out: Path, settings: ReproduceSettings, rec: Reproduction) -> None:
    from . import load_design
    from .analysis.trajectory import line, solve_trajectory, workspace_centre
    from .plot.trajectory import plot_trajectory

    name = "keops-delta"
    robot = load_design(name)
    centre = workspace_centre(robot)
    numbers = {}
    paths, trajs = {}, {}
    for fig, axis in ((12, "z"), (13, "x"), (14, "y")):
        path = paths[axis] = line(centre, axis, amplitude=settings.amplitude)
        traj = trajs[axis] = solve_trajectory(robot, path, rate=settings.rate)
        image = f"fig{fig}_line-{axis}_{name}.png"
        data = f"fig{fig}_line-{axis}_{name}.csv"
        if traj.all_converged:
            traj.write_csv(out / data)
        else:
            data = f"fig{fig}_line-{axis}_{name}.json"
            _write_json(out / data, traj.summary())
        f = plot_trajectory(traj, path=out / image,
                            title=f"Figure {fig} analogue: {name}, motion along {axis.upper()} "
                            f"(+-{settings.amplitude * 1e3:g} mm), no load")
        _close(f)
        horizontal = np.hypot(traj.position[:, 0] - centre[0], traj.position[:, 1] - centre[1])
        central = horizontal <= 0.01 + 1e-12
        par = np.degrees(traj.parasitic_angle)
        tilt = np.degrees(traj.tilt)
        q = traj.quaternion
        numbers[axis] = {
            "figure": f"Figure {fig}",
            "points": traj.n_points,
            "converged": traj.all_converged,
            "failed": len(traj.failures),
            "violations": [str(v) for v in traj.violations],
            "max_euler_angle_deg": float(np.nanmax(par)),
            "max_tilt_deg": float(np.nanmax(tilt)),
            "mean_euler_angle_deg": float(np.nanmean(par)),
            "central_max_euler_angle_deg": (float(np.nanmax(par[central])) if central.any()
                                            else None),
            "max_abs_e123": [float(np.nanmax(np.abs(q[:, j]))) for j in (1, 2, 3)],
            "min_e0": float(np.nanmin(q[:, 0])),
        }
        rec.figures.append(FigureRecord(
            f"Figure {fig}a/b", f"Motion along {axis.upper()} of {name}: quaternions (a) and "
            "Euler angle 2 acos|e0| (b)", image, [data],
            f"`pcmkit.analysis.trajectory.line(workspace_centre(robot), {axis!r}, "
            f"amplitude={settings.amplitude:g})`, `solve_trajectory(robot, path, "
            f"rate={settings.rate:g})`, `pcmkit.plot.trajectory.plot_trajectory`; no load; "
            f"equivalent commands: `pcmkit path {name} line-{axis} --out p.csv && "
            f"pcmkit trajectory {name} p.csv --rate {settings.rate:g} --out {data}`"))
    rec.numbers["figures12_14"] = {"design": name, "amplitude_m": settings.amplitude,
                                   "centre": centre.tolist(), "motions": numbers}
    rec.numbers["imu"] = _imu_effect(robot, paths, trajs, settings)


def _imu_effect(robot: Any, paths: dict, trajs: dict, settings: ReproduceSettings
                ) -> dict[str, Any]:
    """What the IMU's weight changes, for each assumed mass (IMU_MASSES): the Figs. 12-14
    motions solved again with the sensor as a body at the platform centre, and the Fig. 8
    load cases Fz = 10 N and 50 N at the loaded home pose (the weight adds m g to Fz)."""
    import dataclasses

    from .analysis.trajectory import solve_trajectory
    from .analysis.workspace import LoadCase, loaded_home
    from .design import Body
    from .robot import Robot

    g = float(np.linalg.norm(robot.design.gravity))
    base = {fz: loaded_home(robot, LoadCase(f"Fz{fz:g}", (0.0, 0.0, fz))) for fz in (10.0, 50.0)}
    out: dict[str, Any] = {"position": [0.0, 0.0, 0.0], "gravity_m_s2": g, "masses": []}
    for m in IMU_MASSES:
        heavy = Robot(dataclasses.replace(
            robot.design, bodies=(Body(name="imu", mass=m, position=(0.0, 0.0, 0.0)),)))
        row: dict[str, Any] = {"mass_kg": m, "weight_n": m * g, "motions": {}, "load_cases": {}}
        for axis, path in paths.items():
            t = solve_trajectory(heavy, path, rate=settings.rate)
            t0 = trajs[axis]
            row["motions"][axis] = {
                "converged": t.all_converged,
                "max_euler_angle_deg": float(np.nanmax(np.degrees(t.parasitic_angle))),
                "max_change_euler_angle_deg": float(np.nanmax(np.abs(np.degrees(
                    t.parasitic_angle - t0.parasitic_angle)))),
                "max_change_tilt_deg": float(np.nanmax(np.abs(np.degrees(t.tilt - t0.tilt)))),
                "max_change_inputs_mm": float(np.nanmax(np.abs(t.inputs - t0.inputs)) * 1e3),
            }
        for fz, sol0 in base.items():
            sol = loaded_home(heavy, LoadCase(f"Fz{fz:g}", (0.0, 0.0, fz)))
            row["load_cases"][f"Fz{fz:g}"] = {
                "converged": bool(sol.converged and sol0.converged),
                "weight_share_of_load": m * g / fz,
                "platform_shift_mm": float(np.linalg.norm(sol.position - sol0.position) * 1e3),
                "change_parasitic_angle_deg": float(np.degrees(
                    abs(sol.parasitic_angle - sol0.parasitic_angle))),
            }
        out["masses"].append(row)
    return out


# ---------------------------------------------------------------------------------------------
# the report
# ---------------------------------------------------------------------------------------------


def _litres(v: Any) -> str:
    return _f(None if v is None else float(v) * 1e3, ".3g")


def _mm(v: Any) -> str:
    return _f(None if v is None else float(v) * 1e3, ".0f")


def _report(rec: Reproduction, designs: dict[str, str]) -> str:
    s, n = rec.settings, rec.numbers
    lines = ["# pcmkit reproduction of Altuzarra et al., Appl. Sci. 14 (2024) 9744", ""]
    from . import __version__

    lines += [f"Run: {'`--quick` (coarse grids, CI)' if s.quick else 'full'}; "
              f"duration **{rec.duration:.1f} s** wall; pcmkit {__version__}, Python "
              f"{platform.python_version()}, {platform.machine()}.",
              f"Workspace grids: keops-delta {s.keops_step * 1e3:g} mm, rotational-delta "
              f"{s.rotational_step * 1e3:g} mm, planes {s.plane_spacing * 1e3:g} mm apart "
              + (f"({s.planes} around the home height)" if s.planes else
                 "(every plane the axis reaches)")
              + f"; the paper's `--limits actuator_range`; trajectories at {s.rate:g} Hz; "
              f"workspace worker processes: {s.jobs or 'all cores'}.",
              "", "## Figures", "",
              "| paper | figure | file | data source |", "|---|---|---|---|"]
    for f in rec.figures:
        data = ", ".join(f"`{d}`" for d in f.data)
        lines.append(f"| {f.paper} | {_cell(f.title)} | [`{f.image}`]({f.image}) | {data}: "
                     f"{_cell(f.source)} |")
    lines += ["", "## The paper's statements and the numbers", ""]

    if "figure4" in n:
        lines += ["### Figure 4: ellipsoids", "",
                  "Paper: rotations mainly about X and Y, the rotation about the vertical axis Z "
                  "being almost zero.", "",
                  "| design | translational semi-axes (m/unit) | rotational semi-axes "
                  "(deg/unit) | about Z (deg/unit) |", "|---|---|---|---|"]
        for name, r in n["figure4"].items():
            lines.append(f"| {name} | {', '.join(_f(v) for v in r['translational_semi_axes'])}"
                         f" | {', '.join(_f(v) for v in r['rotational_semi_axes_deg'])} | "
                         f"{_f(r['rotational_about_z_deg'])} |")
        lines.append("")

    def ws_table(rows: list[dict[str, Any]]) -> list[str]:
        out = ["| case | planes | V all (L) | V <= 10 deg (L) | V <= 5 deg (L) | "
               "<= 5 deg disc radius (mm) | <= 10 deg cylinder r x h (mm) | "
               "mean within 30 mm (deg) | max (deg) |",
               "|---|---|---|---|---|---|---|---|---|"]
        for r in rows:
            out.append(f"| {r['label']} | {r['planes']} | {_litres(r['volume_reachable'])} | "
                       f"{_litres(r['volume_max_parasitic'])} | "
                       f"{_litres(r['volume_low_parasitic'])} | "
                       f"{_mm(r['low_zone_axis_radius'])} | {_mm(r['cylinder_radius'])} x "
                       f"{_mm(r['cylinder_height'])} | "
                       f"{_f(r['central_parasitic_deg_mean'])} | "
                       f"{_f(r['parasitic_deg_max'])} |")
        return out

    if "figure6" in n:
        r = n["figure6"]
        lines += ["### Figure 6: rotational-delta workspace", "",
                  "Paper: a fairly cylindrical workspace limited to 10 deg; less than 5 deg "
                  "within a radius of 0.2 m.", ""] + ws_table([r]) + [
                  "", f"Model: the <= 5 deg region reaches **{_mm(r['low_zone_axis_radius'])} "
                  f"mm** from the axis (largest axis-centred disc over the planes; paper "
                  f"0.2 m); one connected central region in every plane: "
                  f"{r['low_zone_connected']}.", ""]
    if "figure7" in n:
        r = n["figure7"]
        lines += ["### Figure 7: keops-delta workspace", "",
                  "Paper: cylindrical workspace when limited to 10 deg, a large central zone "
                  "below 5 deg (quasi-translational); the actuators' limit is the 0.6 m "
                  "guide stroke.", ""] + ws_table([r]) + [
                  "", f"Model: <= 5 deg radius **{_mm(r['low_zone_axis_radius'])} mm**, "
                  f"connected and central: {r['low_zone_connected']}; stop reasons "
                  f"{r['stop_reasons']}.", ""]
    if "figure8" in n:
        rows = n["figure8"]["cases"]
        by = {r["load_case"]: r for r in rows}
        lines += ["### Figure 8: load cases (keops-delta)", "",
                  "Paper: (a, b) Fz = 10 N and 50 N keep a central low-angle zone, the "
                  "periphery shrinks with the load; (c) Fy = 10 N: the low-angle zone shrinks "
                  "to a small part, large angles, gaps; (d) Fx = 10 N with Fz = 50 N: a more "
                  "level platform again, somewhat smaller.", ""] + ws_table(rows) + [""]
        if {"no_load", "Fz50", "Fy10", "Fx10_Fz50"} <= set(by):
            lines += [
                f"- Centre under Fz = 50 N vs no load: mean parasitic angle within 30 mm "
                f"{_f(by['Fz50']['central_parasitic_deg_mean'])} vs "
                f"{_f(by['no_load']['central_parasitic_deg_mean'])} deg; reachable volume "
                f"{_litres(by['Fz50']['volume_reachable'])} vs "
                f"{_litres(by['no_load']['volume_reachable'])} L.",
                f"- Fy = 10 N: <= 5 deg volume {_litres(by['Fy10']['volume_low_parasitic'])} L"
                f" (reachable {_litres(by['Fy10']['volume_reachable'])} L; the centre is "
                f"reachable in {by['Fy10']['planes']} plane(s)"
                + (f"; mean parasitic angle near the axis "
                   f"{_f(by['Fy10']['central_parasitic_deg_mean'])} deg" if by["Fy10"]["planes"]
                   else "") + "). Without a vertical load the rods are slack: at the home "
                "inputs the platform swings out to the side and up (the loaded home pose, "
                "found past two folds), and the planes start under it, reached by "
                "continuation from it (docs/workspace.md).",
                *(["- Panel (c) is empty: under Fy = 10 N neither the centre nor the point "
                   "under the loaded home pose is accepted in any plane."]
                  if by["Fy10"]["volume_reachable"] == 0 else []),
                f"- Fx = 10 N + Fz = 50 N: <= 5 deg volume "
                f"{_litres(by['Fx10_Fz50']['volume_low_parasitic'])} L; "
                f"{by['Fx10_Fz50']['stop_reasons'].get('unstable', 0)} point(s) stopped as "
                "elastically unstable (held at the centre, the two rods facing the load "
                "carry it in compression beyond their buckling load; docs/workspace.md).", ""]
    if "figures12_14" in n:
        t = n["figures12_14"]
        lines += ["### Figures 12-14: motions along Z, X, Y (keops-delta, no load)", "",
                  "Paper: along Z the model's e1 = e2 = e3 = 0 (pure translation); along X and Y "
                  "the Euler angle is smallest in the central zone and grows away from it.",
                  "", f"Lines of +-{t['amplitude_m'] * 1e3:g} mm about the home position "
                  f"({', '.join(_f(v, '.3f') for v in t['centre'])}) m.", "",
                  "| motion | set-points | converged | max Euler angle (deg) | max tilt (deg) "
                  "| max within 10 mm of the centre (deg) | max abs e1, e2, e3 |",
                  "|---|---|---|---|---|---|---|"]
        for axis, m in t["motions"].items():
            lines.append(f"| {axis.upper()} ({m['figure']}) | {m['points']} | "
                         f"{m['converged']} | {_f(m['max_euler_angle_deg'])} | "
                         f"{_f(m['max_tilt_deg'])} | {_f(m['central_max_euler_angle_deg'])} | "
                         f"{', '.join(_f(v, '.2g') for v in m['max_abs_e123'])} |")
        lines.append("")
        for axis, m in t["motions"].items():
            if m["violations"]:
                lines.append(f"Limits violated along {axis.upper()} ({m['figure']}; the shaded "
                             "bands of its angle panel):")
                lines += [f"- {v}" for v in m["violations"]]
                lines.append("")
            else:
                lines.append(f"Along {axis.upper()} ({m['figure']}) no limit is violated.")
        lines += ["", "The quaternion and angle panels keep a fixed scale (1e-3, 0.1 deg) when "
                  "the motion stays below it, with the model's resolution (~1e-6, against a "
                  "discretisation 8 times finer) marked: below that the curves are noise.",
                  "", "The paper's measured errors (IMU) cannot be reproduced: no recordings "
                  "ship with it (`pcmkit compare` does that with a log).", ""]
    if "imu" in n:
        t = n["imu"]
        lines += ["### The IMU's weight (Figures 8 and 12-14)", "",
                  "The paper's prototype carries an MTi-680 IMU \"at the center of the moving "
                  "platform\" and names its weight as one cause of the measured differences; "
                  "its mass is not published. The reproduction assumes none in the figures "
                  "above and shows here what "
                  + ", ".join(f"{r['mass_kg'] * 1e3:g} g" for r in t["masses"])
                  + " at the platform centre change (a body in the design: `[[bodies]]`, "
                  "docs/design-files.md; at the reference point its weight adds m g to the "
                  "load and no moment).", "",
                  "| IMU mass | weight (N) | Figs. 12-14: max change of the Euler angle "
                  "(deg) Z / X / Y | of the tilt (deg) | of the inputs (mm) | Fig. 8 "
                  "(Fz = 10 N, 50 N): weight / load | platform shift at the loaded home (mm) "
                  "|", "|---|---|---|---|---|---|---|"]
        for r in t["masses"]:
            mo, lc = r["motions"], r["load_cases"]
            lines.append(
                f"| {r['mass_kg'] * 1e3:g} g | {_f(r['weight_n'])} | "
                + " / ".join(_f(mo[a]["max_change_euler_angle_deg"], ".2g") for a in mo)
                + " | " + " / ".join(_f(mo[a]["max_change_tilt_deg"], ".2g") for a in mo)
                + " | " + " / ".join(_f(mo[a]["max_change_inputs_mm"], ".2g") for a in mo)
                + " | " + ", ".join(f"{lc[k]['weight_share_of_load'] * 100:.2g} %" for k in lc)
                + " | " + ", ".join(_f(lc[k]["platform_shift_mm"], ".3g") for k in lc) + " |")
        lines.append("")
    lines += ["## Assumed parameters", "",
              "The paper publishes only the rod length (0.7 m), the material (Nitinol), the "
              "guide stroke (0.6 m) and the test speed; every other number is assumed. The "
              "design files say which (their `notes`):", ""]
    for name, notes in designs.items():
        lines += [f"- **{name}**: {notes}"]
    lines += ["", "Also assumed by this reproduction: the pose of Figure 4 (the home inputs, no "
              f"load), the line amplitude ({s.amplitude * 1e3:g} mm), that the motions are "
              "unloaded and that the platform is massless (the IMU's effect: its own "
              "section above).", ""]
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------
# entry points
# ---------------------------------------------------------------------------------------------


def reproduce(out: str | Path = "reproduction", quick: bool = False, jobs: int | None = None,
              log: Callable[[str], None] | None = None) -> Reproduction:
    """Regenerate the paper's figures (analogues) and write ``report.md`` into ``out``.

    Parameters
    ----------
    out : path-like
        Output directory (created).
    quick : bool
        Coarse settings (:meth:`ReproduceSettings.for_run`), for CI.
    jobs : int or None
        Workspace worker processes (default: 1 with ``quick``, all cores otherwise).
    log : callable(str), optional
        Progress messages.

    Returns
    -------
    Reproduction

    Examples
    --------
    >>> ReproduceSettings.for_run(True).ellipsoid_designs
    ('keops-delta',)
    """
    from . import load_design
    from .analysis.workspace import PAPER_LOAD_CASES
    from .io.paths import atomic_write_text

    say = log or (lambda _msg: None)
    start = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    settings = ReproduceSettings.for_run(quick, jobs)
    rec = Reproduction(out=out, settings=settings)

    say("Figure 4: ellipsoids")
    _figure4(out, settings, rec)

    say("Figure 6: rotational-delta workspace")
    no_load = [c for c in PAPER_LOAD_CASES if c.name == "no_load"]
    ds, data, source = _workspace_run(out, settings, "rotational-delta",
                                      settings.rotational_step, no_load)
    _figures_6_7(out, settings, rec, "6", "rotational-delta", ds, data, source)

    say("Figures 7 and 8: keops-delta workspace, paper load cases")
    ds, data, source = _workspace_run(out, settings, "keops-delta", settings.keops_step,
                                      PAPER_LOAD_CASES)
    _figures_6_7(out, settings, rec, "7", "keops-delta", ds, data, source)
    _figure8(out, rec, "keops-delta", ds, data, source)

    say("Figures 12-14: motions along Z, X, Y")
    _figures_12_14(out, settings, rec)

    designs = sorted({"keops-delta", "rotational-delta", *settings.ellipsoid_designs})
    notes = {name: _notes(load_design(name)) for name in designs}
    rec.duration = time.perf_counter() - start
    rec.numbers["run"] = {"quick": quick, "duration_s": rec.duration,
                          "figures": [f.__dict__ for f in rec.figures],
                          "assumed": notes}
    _write_json(out / "numbers.json", rec.numbers)
    rec.report = out / "report.md"
    atomic_write_text(rec.report, _report(rec, notes))
    say(f"wrote {len(rec.figures)} figures and {rec.report} in {rec.duration:.1f} s")
    return rec


def add_reproduce_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``reproduce`` subcommand to an argparse ``subparsers`` object.

    The handler (``args.handler(args) -> int``) is :func:`cmd_reproduce`.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        From ``parser.add_subparsers()``.

    Returns
    -------
    argparse.ArgumentParser
        The ``reproduce`` subparser.

    Examples
    --------
    >>> import argparse
    >>> sub = argparse.ArgumentParser(prog="pcmkit").add_subparsers()
    >>> add_reproduce_parser(sub).parse_args(["--quick"]).out
    'reproduction'
    """
    p = subparsers.add_parser(
        "reproduce", help="regenerate the paper's figures (analogues) and a report",
        description="Regenerate, for the built-in designs, the analogues of the paper's "
        "Figures 4, 6, 7, 8 and 12-14 with their data and report.md (numbers behind the "
        "paper's statements, assumed parameters, duration).")
    p.add_argument("--out", default="reproduction", metavar="DIR",
                   help="output directory (default ./reproduction)")
    p.add_argument("--quick", action="store_true",
                   help="coarse grids and few planes (for CI)")
    from .cli.workspace import JOBS

    p.add_argument("--jobs", type=JOBS, default=None, metavar="N",
                   help=f"workspace worker processes, {JOBS.text} "
                        "(default: 1 with --quick, else all cores)")
    p.set_defaults(handler=cmd_reproduce)
    return p


def cmd_reproduce(args: argparse.Namespace) -> int:
    """Handler of ``pcmkit reproduce``: 0 on success, 2 on a missing extra or bad argument."""
    from ._extras import missing_extra

    if message := missing_extra("pcmkit reproduce", "xarray", "h5netcdf", "h5py",
                                "matplotlib"):
        print(f"pcmkit: error: {message}", file=sys.stderr)
        return 2
    if args.jobs is not None and args.jobs < 1:
        print(f"pcmkit reproduce: --jobs must be >= 1, got {args.jobs}", file=sys.stderr)
        return 2
    try:
        rec = reproduce(args.out, quick=args.quick, jobs=args.jobs,
                        log=lambda msg: print(msg, flush=True))
    except OSError as exc:
        print(f"pcmkit reproduce: {exc}", file=sys.stderr)
        return 2
    print(f"report: {rec.report}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``pcmkit reproduce`` with ``argv`` (the arguments after ``reproduce``).

    Parameters
    ----------
    argv : sequence of str, optional
        E.g. ``["--quick", "--out", "repro"]``; default ``sys.argv[1:]``.

    Returns
    -------
    int
        Exit status: 0 success, 2 bad arguments or a missing extra.

    Examples
    --------
    >>> main(["--quick", "--jobs", "0"])      # the reason goes to stderr
    2
    """
    parser = argparse.ArgumentParser(prog="pcmkit")
    sub = parser.add_subparsers(dest="command", required=True)
    add_reproduce_parser(sub)
    try:
        args = parser.parse_args(["reproduce", *(sys.argv[1:] if argv is None else argv)])
    except SystemExit as exc:  # argparse's usage error (2) or --help (0), as a status
        return int(exc.code or 0)
    return args.handler(args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

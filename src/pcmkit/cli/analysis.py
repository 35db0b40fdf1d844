"""Commands ``pcmkit trajectory``, ``pcmkit compare`` and ``pcmkit path``.

:mod:`pcmkit.cli` adds them with :func:`add_parsers`; :func:`main` runs them on their own.

::

    pcmkit path DESIGN SHAPE --out PATH.csv [--amplitude M] [--speed M/S] ...
    pcmkit trajectory DESIGN PATH.csv --out OUT.csv [--force Fx,Fy,Fz] [--moment ...]
                      [--rate HZ] [--plot FIG.png] [--fit-limits] [--allow-violations]
                      [--inertial]
    pcmkit compare DESIGN TRAJECTORY.csv IMU.txt [--home-window S] [--offset S]
                   [--find-offset] [--mount q0,q1,q2,q3] [--imu-frame ENU|NED|NWU]
                   [--central-radius M] [--plot FIG.png] [--json]

Exit status: 0 success; 1 a set-point failed or exceeded a design limit (trajectory), or
the comparison is impossible (compare), the reason on stderr and nothing written; 2 bad
arguments or a bad file: one line ``pcmkit: error: ...`` naming the file, line and column,
and nothing written.

Examples
--------
>>> main(["trajectory", "keops-delta", "no-such-path.csv", "--out", "out.csv"])
2
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from .args import PROG, Parser, Range, UsageError, join_negative_values, one_line, parse_numbers
from .common import load_robot, print_json

__all__ = ["VALUE_OPTIONS", "add_parsers", "cmd_compare", "cmd_path", "cmd_trajectory",
           "main"]

_PROG = PROG
#: Options of these commands whose value may start with "-" (joined as "--opt=-1,2,3" by
#: :func:`~pcmkit.cli.args.join_negative_values` when they run on their own).
VALUE_OPTIONS = frozenset({"--force", "--moment", "--mount", "--offset", "--center", "--to"})
_SHAPES = ("line-x", "line-y", "line-z", "circle", "point-to-point")

#: Sane ranges of the options (checked before any work; the help texts show them).
AMPLITUDE = Range("--amplitude", 0.0, 1.0, "m", lower_open=True)
RADIUS = Range("--radius", 0.0, 1.0, "m", lower_open=True)
SPEED = Range("--speed", 1e-4, 10.0, "m/s")
ACCELERATION = Range("--acceleration", 1e-3, 1e3, "m/s^2")
DWELL = Range("--dwell", 0.0, 60.0, "s")
SAMPLE_RATE = Range("--sample-rate", 1.0, 1000.0, "Hz")
RATE = Range("--rate", 1.0, 1000.0, "Hz")
HOME_WINDOW = Range("--home-window", 0.0, 60.0, "s", lower_open=True)
OFFSET = Range("--offset", -1e6, 1e6, "s")
MAX_OFFSET = Range("--max-offset", 0.0, 1e6, "s", lower_open=True)
CENTRAL_RADIUS = Range("--central-radius", 0.0, 1.0, "m", lower_open=True)
#: Longest path, s (a trajectory becomes one run's set-point table: pcmkit run's limit).
MAX_PATH_DURATION_S = 3600.0


class _Fail(Exception):
    """A run that cannot complete (exit 1); the message is printed."""


def add_parsers(subparsers: Any) -> None:
    """Add the ``path``, ``trajectory`` and ``compare`` subcommands.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        From ``parser.add_subparsers(...)``; each new parser gets ``handler(args) -> int``
        as a default.
    """

    def add(name: str, help_text: str, handler: Callable[[argparse.Namespace], int]):
        p = subparsers.add_parser(name, help=help_text, description=help_text,
                                  allow_abbrev=False)
        p.set_defaults(handler=handler)
        p.add_argument("design", metavar="DESIGN",
                       help="built-in design name or TOML design file")
        return p

    p = add("path", "write a built-in test path (the paper's lines, a circle, a "
            "point-to-point move) as a path CSV", cmd_path)
    p.add_argument("shape", metavar="SHAPE", choices=_SHAPES,
                   help="one of " + ", ".join(_SHAPES))
    p.add_argument("--out", metavar="PATH.csv", required=True, help="the path CSV to write")
    p.add_argument("--amplitude", type=AMPLITUDE, default=0.03, metavar="M",
                   help=f"half-length of a line, m (0.03; {AMPLITUDE.text})")
    p.add_argument("--radius", type=RADIUS, default=0.03, metavar="M",
                   help=f"circle radius, m (0.03; {RADIUS.text})")
    p.add_argument("--plane", choices=("xy", "yz", "zx"), default="xy",
                   help="circle plane (xy)")
    p.add_argument("--to", metavar="x,y,z",
                   help="point-to-point target, m (each within +-10)")
    p.add_argument("--center", metavar="x,y,z",
                   help="centre / start, m (default the home position; each within +-10)")
    p.add_argument("--speed", type=SPEED, default=0.1, metavar="M/S",
                   help=f"peak platform speed, m/s (0.1, the prototype's test speed; "
                   f"{SPEED.text})")
    p.add_argument("--acceleration", type=ACCELERATION, metavar="M/S2",
                   help=f"peak platform acceleration, m/s^2 (default unlimited; "
                   f"{ACCELERATION.text})")
    p.add_argument("--dwell", type=DWELL, default=0.5, metavar="S",
                   help=f"rest at the start and the end, s (0.5; {DWELL.text})")
    p.add_argument("--sample-rate", type=SAMPLE_RATE, default=100.0,
                   metavar="HZ", help=f"path samples per second (100; {SAMPLE_RATE.text}); "
                   f"the path lasts at most {MAX_PATH_DURATION_S:g} s")

    p = add("trajectory", "solve along a path (warm-started), check the design's limits, "
            "write controller set-points", cmd_trajectory)
    p.add_argument("path", metavar="PATH.csv",
                   help="t_s,x_m,y_m,z_m[,q0..q3] (IK) or t_s,rho_1_<unit>,... (FK)")
    p.add_argument("--out", metavar="OUT.csv", required=True, help="the set-point CSV")
    p.add_argument("--force", metavar="Fx,Fy,Fz",
                   help="platform force, N (default 0; each within +-1e6)")
    p.add_argument("--moment", metavar="Mx,My,Mz",
                   help="platform moment, N m (default 0; each within +-1e5)")
    p.add_argument("--rate", type=RATE, default=100.0, metavar="HZ",
                   help=f"set-point rate, Hz (100; {RATE.text}); the path lasts at least one "
                   f"set-point interval and at most {MAX_PATH_DURATION_S:g} s")
    p.add_argument("--plot", metavar="FIG.png", help="also draw inputs, path and angles")
    p.add_argument("--interpolation", choices=("cubic", "linear"), default="cubic",
                   help="between path points (cubic)")
    p.add_argument("--fit-limits", action="store_true",
                   help="run the path slower, if needed, so that no actuator exceeds its "
                   "maximum speed or acceleration")
    p.add_argument("--allow-violations", action="store_true",
                   help="write the set-points even if a design limit is exceeded (warned)")
    p.add_argument("--inertial", action="store_true",
                   help="add the platform's d'Alembert load from the path's acceleration "
                   "(its mass: platform_mass and [[bodies]] of the design); the report says "
                   "how much it changes the inputs and the angles")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")

    p = add("compare", "compare a trajectory's orientation with an IMU log (Xsens MT "
            "Manager export or CSV): tare, align, errors", cmd_compare)
    p.add_argument("trajectory", metavar="TRAJECTORY.csv",
                   help="set-points written by 'pcmkit trajectory'")
    p.add_argument("imu", metavar="IMU.txt", help="MT Manager text export or generic CSV")
    p.add_argument("--home-window", type=HOME_WINDOW, default=0.5,
                   metavar="SECONDS", help="time at home at the start of the trajectory, "
                   f"used to tare the IMU (0.5; {HOME_WINDOW.text})")
    p.add_argument("--offset", type=OFFSET, default=0.0, metavar="SECONDS",
                   help="log time at which the trajectory starts (0; with --find-offset: "
                   f"the centre of the search; {OFFSET.text})")
    p.add_argument("--find-offset", action="store_true",
                   help="search the offset maximising the correlation of the rotations")
    p.add_argument("--max-offset", type=MAX_OFFSET, metavar="SECONDS",
                   help=f"search within --offset +- this (default: all; {MAX_OFFSET.text})")
    p.add_argument("--mount", metavar="q0,q1,q2,q3",
                   help="sensor frame in the platform frame, unit quaternion (default: "
                   "level, x along x, top up)")
    p.add_argument("--imu-frame", choices=("ENU", "NED", "NWU"),
                   help="the log's convention (default: its header, else ENU)")
    p.add_argument("--central-radius", type=CENTRAL_RADIUS, metavar="M",
                   help="also summarise within this horizontal distance of the centre, m "
                   f"({CENTRAL_RADIUS.text})")
    p.add_argument("--plot", metavar="FIG.png", help="theory (red) vs measured (blue)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``path``, ``trajectory`` or ``compare`` on their own (as ``pcmkit`` would).

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments without the program name.

    Returns
    -------
    int
        Exit status.
    """
    parser = Parser(prog=_PROG, allow_abbrev=False)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    sub.required = True
    add_parsers(sub)
    args_list = list(sys.argv[1:] if argv is None else argv)
    try:
        args = parser.parse_args(join_negative_values(args_list, VALUE_OPTIONS))
    except UsageError as exc:
        print(f"{_PROG}: error: {one_line(str(exc))}", file=sys.stderr)
        return 2
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else 0
    return args.handler(args)


# ---------------------------------------------------------------------------------------------
# shared helpers
# ---------------------------------------------------------------------------------------------


def _run(body: Callable[[argparse.Namespace], int], args: argparse.Namespace) -> int:
    """Run a command body, turning its errors into the exit statuses."""
    from ..analysis.compare import ComparisonError
    from ..io.paths import FileFormatError

    try:
        return body(args)
    except _Fail as exc:
        print(f"{_PROG}: {exc}", file=sys.stderr)
        return 1
    except ComparisonError as exc:
        print(f"{_PROG}: comparison impossible: {one_line(str(exc))}", file=sys.stderr)
        return 1
    except (UsageError, FileFormatError, ValueError) as exc:
        print(f"{_PROG}: error: {one_line(str(exc))}", file=sys.stderr)
        return 2


def _output(option: str, path: str, *others: tuple[str, str | None]) -> Path:
    """Check that an output file can be written (before any work is done)."""
    from .._files import output_problem, same_file

    p = Path(path)
    problem = output_problem(path)
    if problem:
        raise UsageError(f"{option}: {problem}")
    for other_option, other in others:
        if other is not None and same_file(path, other):
            raise UsageError(f"{option}: {path!r} is also {other_option}")
    return p


def _plot_output(path: str | None, *others: tuple[str, str | None]) -> Path | None:
    if path is None:
        return None
    from ..plot.trajectory import FIGURE_FORMATS

    out = _output("--plot", path, *others)
    fmt = out.suffix.lower().lstrip(".")
    if fmt not in FIGURE_FORMATS:
        raise UsageError(f"--plot: unknown figure format {out.suffix or '(none)'!r}; use "
                         f"one of .{', .'.join(FIGURE_FORMATS)}")
    from .._extras import missing_extra

    if message := missing_extra("--plot", "matplotlib"):
        raise UsageError(message)
    return out


def _g(x: float | None, spec: str = ".4g") -> str:
    if x is None or not math.isfinite(x):
        return "n/a"
    return format(x, spec)


# ---------------------------------------------------------------------------------------------
# pcmkit path
# ---------------------------------------------------------------------------------------------


def cmd_path(args: argparse.Namespace) -> int:
    """``pcmkit path DESIGN SHAPE --out PATH.csv``: write a generated path CSV."""
    return _run(_path, args)


def _path(args: argparse.Namespace) -> int:
    import numpy as np

    from ..analysis import trajectory as tr
    from ..io.paths import write_path_csv

    robot = load_robot(args.design)
    out = _output("--out", args.out)
    centre = parse_numbers("--center", args.center, 3)
    target = parse_numbers("--to", args.to, 3) if args.shape == "point-to-point" else None
    c = np.asarray(centre) if centre is not None else tr.workspace_centre(robot)
    if args.shape.startswith("line-"):
        distance, what = 4.0 * args.amplitude, "--amplitude"
    elif args.shape == "circle":
        distance, what = (2.0 + 2.0 * math.pi) * args.radius, "--radius"
    else:
        distance = float(np.linalg.norm(np.asarray(target) - c)) if target is not None else 0.0
        what = "--to"
    # the min-jerk motion lasts at least 1.875 distance / speed: refuse before sampling it
    moving = tr.MIN_JERK_PEAK_SPEED * distance / args.speed
    if moving + 2.0 * args.dwell > MAX_PATH_DURATION_S:
        raise ValueError(f"--speed: {args.speed:g} m/s over {what} would make the path last "
                         f"{moving + 2.0 * args.dwell:.4g} s, more than {MAX_PATH_DURATION_S:g} s")
    common = {"speed": args.speed, "acceleration": args.acceleration, "dwell": args.dwell,
              "sample_rate": args.sample_rate}
    if args.shape.startswith("line-"):
        path = tr.line(c, args.shape[-1], amplitude=args.amplitude, **common)
    elif args.shape == "circle":
        path = tr.circle(c, radius=args.radius, plane=args.plane, **common)
    else:
        if target is None:
            raise UsageError("--to: point-to-point needs the target position x,y,z (m)")
        path = tr.point_to_point(c, target, **common)
    if path.duration > MAX_PATH_DURATION_S:
        raise ValueError(f"--speed/--acceleration/--dwell: the path would last "
                         f"{path.duration:.4g} s, more than {MAX_PATH_DURATION_S:g} s")
    write_path_csv(out, path)
    centre_text = ", ".join(f"{round(float(v), 9) + 0.0:.6g}" for v in c)
    print(f"{robot.name}: {path.source}, {path.n_points} points over {path.duration:.4g} s "
          f"(centre {centre_text} m; peak speed {args.speed:g} m/s); wrote {out}")
    return 0


# ---------------------------------------------------------------------------------------------
# pcmkit trajectory
# ---------------------------------------------------------------------------------------------


def cmd_trajectory(args: argparse.Namespace) -> int:
    """``pcmkit trajectory DESIGN PATH.csv --out OUT.csv ...``."""
    return _run(_trajectory, args)


def _trajectory(args: argparse.Namespace) -> int:
    from ..analysis import trajectory as tr
    from ..io.paths import read_path_csv

    robot = load_robot(args.design)
    force = parse_numbers("--force", args.force, 3)
    moment = parse_numbers("--moment", args.moment, 3)
    out = _output("--out", args.out, ("PATH.csv", args.path))
    fig = _plot_output(args.plot, ("PATH.csv", args.path), ("--out", args.out))
    path = read_path_csv(args.path, robot.input_units, robot.design.principal)
    if path.kind == "inputs" and path.values.shape[1] != robot.n_inputs:
        raise ValueError(f"{args.path}: {path.values.shape[1]} input columns, {robot.name} "
                         f"has {robot.n_inputs} inputs")
    if path.duration > MAX_PATH_DURATION_S:
        raise ValueError(f"{args.path}: the path lasts {path.duration:.6g} s, more than "
                         f"{MAX_PATH_DURATION_S:g} s (one run of the rig)")
    if path.duration < 1.0 / args.rate:
        raise ValueError(f"{args.path}: the path lasts {path.duration:.3g} s, less than one "
                         f"set-point interval (1/--rate = {1.0 / args.rate:g} s)")
    inertial = bool(getattr(args, "inertial", False))
    traj = tr.solve_trajectory(robot, path, force=force, moment=moment, rate=args.rate,
                               interpolation=args.interpolation, inertial=inertial)
    notes = list(traj.notes)
    if traj.all_converged and args.fit_limits:
        factor = tr.time_scale_for_limits(robot, traj)
        if factor > 1.0:
            traj = tr.solve_trajectory(robot, tr.scale_time(path, factor), force=force,
                                       moment=moment, rate=args.rate,
                                       interpolation=args.interpolation, inertial=inertial)
            notes = list(traj.notes)
            notes.append(f"slowed down {factor:.4g} times to meet the actuators' speed and "
                         f"acceleration limits (duration {path.duration:.4g} s -> "
                         f"{traj.path.duration:.4g} s)")
    if not traj.all_converged:
        n_bad = sum(1 for f in traj.failures if f.status != "not_attempted")
        lines = [f"trajectory: {n_bad} of {traj.n_points} set-points failed; nothing written"]
        lines += [f"  {f}" for f in traj.failures[:10]]
        if len(traj.failures) > 10:
            lines.append(f"  ... and {len(traj.failures) - 10} more")
        if args.json:
            print_json(dict(traj.summary(), failures=[str(f) for f in traj.failures],
                            written=[], notes=notes))
        raise _Fail("\n".join(lines))
    effect = None
    if inertial and traj.all_converged:
        static = tr.solve_trajectory(robot, traj.path, force=force, moment=moment,
                                     rate=args.rate, interpolation=args.interpolation,
                                     singularity=None)
        effect = _inertial_effect(traj, static)
        if effect is not None:
            units = ", ".join(f"{_g(v)} {u}" for v, u in zip(
                effect["max_change_inputs"], traj.input_units, strict=True))
            notes.append(f"inertial load (max {_g(effect['max_inertial_force_n'])} N) against "
                         f"the quasi-static solution: inputs change by at most {units}, the "
                         f"parasitic angle by {_g(effect['max_change_parasitic_angle_deg'])} "
                         f"deg, the tilt by {_g(effect['max_change_tilt_deg'])} deg")
    blocked = bool(traj.violations) and not args.allow_violations
    written: list[str] = []
    if not blocked:
        traj.write_csv(out)
        written.append(str(out))
        if fig is not None:
            from ..plot.trajectory import plot_trajectory

            plot_trajectory(traj, fig)
            written.append(str(fig))
    if args.json:
        extra = {} if effect is None else {"inertial_effect": effect}
        print_json(dict(traj.summary(), written=written, notes=notes, **extra))
    else:
        print(_trajectory_text(robot, traj, notes, written))
    if blocked:
        lines = [f"trajectory: {len(traj.violations)} design limit(s) exceeded; nothing "
                 "written (--fit-limits slows the path down for speed/acceleration; "
                 "--allow-violations writes anyway)"]
        lines += [f"  {v}" for v in traj.violations[:10]]
        if len(traj.violations) > 10:
            lines.append(f"  ... and {len(traj.violations) - 10} more")
        raise _Fail("\n".join(lines))
    for v in traj.violations:
        print(f"{_PROG}: warning: {v}", file=sys.stderr)
    return 0


def _inertial_effect(traj: Any, static: Any) -> dict[str, Any] | None:
    """How much the inertial load changes a trajectory: largest differences against the
    quasi-static solution of the same set-points (None if that one failed somewhere)."""
    import numpy as np

    if not static.all_converged or traj.inertial_force is None:
        return None
    d_in = np.abs(traj.inputs - static.inputs).max(axis=0)
    return {
        "max_inertial_force_n": float(np.linalg.norm(traj.inertial_force, axis=1).max()),
        "max_change_inputs": [float(v) for v in d_in],
        "max_change_parasitic_angle_deg": float(np.degrees(
            np.abs(traj.parasitic_angle - static.parasitic_angle).max())),
        "max_change_tilt_deg": float(np.degrees(np.abs(traj.tilt - static.tilt).max())),
    }


def _trajectory_text(robot: Any, traj: Any, notes: list[str], written: list[str]) -> str:
    import numpy as np

    s = traj.summary()
    lines = [f"{robot.name}: {traj.kind} kinematics along {traj.path.source or 'the path'}, "
             f"{traj.n_points} set-points at {traj.rate:g} Hz (t = {traj.t[0]:.4g}.."
             f"{traj.t[-1]:.4g} s), all converged (mean {s['mean_iterations']:.3g} Newton "
             "iterations)"]
    for i, act in enumerate(robot.design.actuators):
        u = traj.input_units[i]
        lo, hi = s["input_range"][i]
        v, a = s["max_abs_input_rate"][i], s["max_abs_input_acceleration"][i]
        vl = f" (limit {act.max_speed:g})" if act.max_speed is not None else ""
        al = f" (limit {act.max_acceleration:g})" if act.max_acceleration is not None else ""
        lines.append(f"  input {i + 1}: {lo:.6g}..{hi:.6g} {u}, max |rate| {_g(v)} {u}/s{vl}, "
                     f"max |accel| {_g(a)} {u}/s^2{al}")
    strain = s["max_strain"]
    limits = [r.material.strain_limit for r in robot.design.rods
              if r.material.strain_limit is not None]
    sl = f" (limit {100 * min(limits):g} %)" if limits else ""
    lines.append(f"  platform: max parasitic angle {_g(s['max_parasitic_angle_deg'])} deg, "
                 f"max tilt {_g(s['max_tilt_deg'])} deg; max bending strain "
                 f"{_g(None if strain is None else 100 * strain)} %{sl}")
    if np.any(np.isfinite(traj.condition_number)):
        lines.append(f"  singularity: max condition number "
                     f"{np.nanmax(traj.condition_number):.4g}")
    if traj.violations:
        lines.append(f"  limits exceeded: {len(traj.violations)}")
    else:
        lines.append("  limits: none exceeded")
    lines += [f"  note: {n}" for n in notes]
    if written:
        lines.append("wrote " + ", ".join(written))
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------
# pcmkit compare
# ---------------------------------------------------------------------------------------------


def cmd_compare(args: argparse.Namespace) -> int:
    """``pcmkit compare DESIGN TRAJECTORY.csv IMU.txt ...``."""
    return _run(_compare, args)


def _compare(args: argparse.Namespace) -> int:
    from ..analysis.compare import compare_orientation
    from ..io.imu import read_imu
    from ..io.paths import read_setpoints_csv

    robot = load_robot(args.design)
    mount = parse_numbers("--mount", args.mount, 4)
    if mount is not None:
        norm = math.sqrt(sum(q * q for q in mount))
        if abs(norm - 1.0) > 1e-3:
            raise UsageError(f"--mount: must be a unit quaternion (norm {norm:.6g})")
    fig = _plot_output(args.plot, ("TRAJECTORY.csv", args.trajectory), ("IMU.txt", args.imu))
    model = read_setpoints_csv(args.trajectory, robot.input_units)
    log = read_imu(args.imu)
    cmp = compare_orientation(robot, model, log, home_window=args.home_window,
                              offset=args.offset, find_offset=args.find_offset,
                              max_offset=args.max_offset, mount=mount, frame=args.imu_frame,
                              central_radius=args.central_radius)
    written: list[str] = []
    if fig is not None:
        from ..plot.trajectory import plot_comparison

        plot_comparison(cmp, fig, title=f"{robot.name}: {Path(args.trajectory).name} vs "
                        f"{Path(args.imu).name}: theory (red), measured (blue)")
        written.append(str(fig))
    if args.json:
        d = cmp.to_dict()
        d.update(design=robot.name, trajectory=str(args.trajectory), imu=str(args.imu),
                 imu_rows_dropped=log.n_dropped, imu_missing_packets=log.n_missing_packets,
                 written=written)
        print_json(d)
        return 0
    rate = f"{log.update_rate:g} Hz" if log.update_rate else "rate not stated"
    lines = [
        f"{robot.name}: {args.trajectory} ({model.t.size} set-points, "
        f"{model.t[-1] - model.t[0]:.4g} s) vs {args.imu} ({log.n_samples} samples, "
        f"{log.frame or 'frame not stated'}, "
        f"{rate}; {log.n_dropped} rows without time/orientation dropped, "
        f"{log.n_missing_packets} packets missing)",
        f"time offset: {cmp.offset:.4f} s ({cmp.offset_method}"
        + (f", correlation {cmp.correlation:.3f}" if cmp.correlation is not None else "")
        + "): the log time at which the trajectory starts",
        f"tare: average of the log over the first {cmp.home_window:g} s of the trajectory; "
        f"mount q_PS = [{', '.join(f'{v:.6g}' for v in cmp.mount)}]; convention {cmp.frame}",
        f"compared: {cmp.t.size} log samples",
        cmp.table(),
    ]
    lines += [f"note: {n}" for n in cmp.notes]
    if written:
        lines.append("wrote " + ", ".join(written))
    print("\n".join(lines))
    return 0

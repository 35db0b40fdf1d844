"""Commands on one design or one pose: designs, warmup, show, fk, ik, jacobian, ellipsoids, rod.

:func:`add_parsers` adds all but ``rod`` to the ``pcmkit`` subcommands and
:func:`add_rod_parser` adds ``rod`` (the root adds it last, after the other groups, so that
``pcmkit --help`` lists the commands in their usual order). Output formats and exit
statuses are described in :mod:`pcmkit.cli`.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import re
import sys
from collections.abc import Callable, Sequence
from typing import Any

from .args import (
    DEFAULT_DESIGN,
    PROG,
    Range,
    UsageError,
    bound_text,
    one_line,
    parse_numbers,
)
from .common import call_api, load_robot, print_json, read_design

__all__ = ["FIGURE_SUFFIXES", "ROD_LENGTH", "ROD_POISSON", "ROD_RADIUS", "ROD_STEPS",
           "ROD_YOUNGS", "add_parsers", "add_rod_parser"]

_ANGLE_UNIT = "rad"

_SOLVE_OPTIONS = {
    "inputs": "--inputs",
    "force": "--force",
    "moment": "--moment",
    "position": "--position",
    "orientation": "--orientation",
}
_ROD_OPTIONS = {
    "length": "--length",
    "radius": "--radius",
    "youngs_modulus": "--youngs",
    "poisson_ratio": "--poisson",
    "tip_force": "--tip-force",
    "tip_moment": "--tip-moment",
    "steps": "--steps",
    "model": "--model",
    "density": "--self-weight",
    "gravity": "--gravity",
}

#: Ranges of the rod command's options.
ROD_LENGTH = Range("--length", 1e-3, 10.0, "m")
ROD_RADIUS = Range("--radius", 1e-6, 0.1, "m")
ROD_YOUNGS = Range("--youngs", 1e3, 1e13, "Pa")
ROD_POISSON = Range("--poisson", -1.0, 0.5, "", lower_open=True)
ROD_STEPS = Range("--steps", 1, 100_000, integer=True)
ROD_DENSITY = Range("--self-weight", 0.0, 1e5, "kg/m^3")
ROD_MODES = Range("--modes", 1, 50, integer=True)
ROD_MODES_NEAR = Range("--modes-near", 0.0, 1e7, "Hz")


def _add(sub: Any, name: str, help_text: str,
         handler: Callable[[argparse.Namespace], int]) -> argparse.ArgumentParser:
    p = sub.add_parser(name, help=help_text, description=help_text, allow_abbrev=False)
    p.set_defaults(handler=handler)
    return p


def _design_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "design",
        metavar="DESIGN",
        nargs="?",
        default=DEFAULT_DESIGN,
        help=f"built-in design name or TOML file path (default {DEFAULT_DESIGN})",
    )


def _json_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")


def _load_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--force", metavar="Fx,Fy,Fz",
                   help=f"platform force, N (default 0; {bound_text('--force')})")
    p.add_argument("--moment", metavar="Mx,My,Mz",
                   help=f"platform moment, N m (default 0; {bound_text('--moment')})")


def add_parsers(sub: Any) -> None:
    """Add designs, warmup, show, fk, ik, jacobian and ellipsoids to the subcommands.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        From ``parser.add_subparsers(...)``; each new parser gets ``handler(args) -> int``.
    """
    _add(sub, "designs", "list the built-in designs", _cmd_designs)
    _add(sub, "warmup", "compile the solver kernels into numba's on-disk cache (setup step)",
         _cmd_warmup)

    p = _add(sub, "show", "summarise a design (actuators, rods, material, model)", _cmd_show)
    _design_arg(p)
    _json_arg(p)

    p = _add(sub, "fk", "forward kinematics: inputs (+ load) -> platform pose", _cmd_fk)
    _design_arg(p)
    group = p.add_mutually_exclusive_group(required=True)
    group.add_argument(
        "--inputs",
        metavar="Q1,Q2,...",
        help="actuator inputs in the design's units (m; rad for rotary arms)",
    )
    group.add_argument(
        "--inputs-deg",
        metavar="D1,D2,...",
        help="inputs of a rotary-arm design in degrees (instead of --inputs)",
    )
    _load_args(p)
    _json_arg(p)

    p = _add(sub, "ik", "inverse kinematics: platform position (+ orientation, load) -> inputs",
             _cmd_ik)
    _design_arg(p)
    p.add_argument("--position", metavar="x,y,z", required=True, help="platform position, m")
    p.add_argument(
        "--orientation",
        metavar="q0,q1,q2,q3",
        help='unit quaternion, scalar first; only for "pose" designs (default: home orientation)',
    )
    _load_args(p)
    _json_arg(p)

    for name, text, handler in (
        ("jacobian", "J_T, J_w, singular values, condition numbers and compliance at a pose",
         _cmd_jacobian),
        ("ellipsoids", "translational and rotational motion ellipsoids at a pose (Figure 4)",
         _cmd_ellipsoids),
        ("modes", "vibration modes about a pose, the inputs held: natural frequencies and "
         "mode shapes (rod and platform masses)", _cmd_modes),
    ):
        p = _add(sub, name, text, handler)
        _design_arg(p)
        group = p.add_mutually_exclusive_group(required=True)
        group.add_argument("--inputs", metavar="Q1,Q2,...",
                           help="pose by FK of these inputs (design units: m; rad for arms)")
        group.add_argument("--inputs-deg", metavar="D1,D2,...",
                           help="FK inputs of a rotary-arm design in degrees")
        group.add_argument("--position", metavar="x,y,z", help="pose by IK of this position, m")
        p.add_argument("--orientation", metavar="q0,q1,q2,q3",
                       help='IK orientation (unit quaternion) for "pose" designs')
        _load_args(p)
        _json_arg(p)
        if name == "ellipsoids":
            p.add_argument("--plot", metavar="FILE", help="write the figure (PNG, PDF, SVG)")
        if name == "modes":
            p.add_argument("--count", type=ROD_MODES, default=6, metavar="N",
                           help=f"modes to compute (6; {ROD_MODES.text})")
            p.add_argument("--near-hz", type=ROD_MODES_NEAR, metavar="HZ",
                           help=f"the modes nearest this frequency instead of the lowest, Hz "
                           f"({ROD_MODES_NEAR.text})")
            p.add_argument("--out", metavar="MODES.nc",
                           help="also write the frequencies and mode shapes (platform and "
                           "rods) as a NetCDF file (xarray)")


def add_rod_parser(sub: Any) -> None:
    """Add ``rod`` (one cantilever rod) to the subcommands.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        From ``parser.add_subparsers(...)``; the parser gets ``handler(args) -> int``.
    """
    p = _add(sub, "rod",
             "one cantilever rod: base clamped at the origin (tangent +z), tip load", _cmd_rod)
    p.add_argument("--length", type=ROD_LENGTH, required=True,
                   help=f"rod length, m ({ROD_LENGTH.text})")
    p.add_argument("--radius", type=ROD_RADIUS, required=True,
                   help=f"rod radius, m ({ROD_RADIUS.text}, at most the length)")
    p.add_argument("--youngs", type=ROD_YOUNGS, required=True,
                   help=f"Young's modulus E, Pa ({ROD_YOUNGS.text})")
    p.add_argument("--poisson", type=ROD_POISSON, required=True,
                   help="Poisson ratio, in (-1, 0.5)")
    p.add_argument("--tip-force", metavar="Fx,Fy,Fz",
                   help=f"tip force, N ({bound_text('--tip-force')}); required, except with "
                   "--modes (default 0 there)")
    p.add_argument("--tip-moment", metavar="Mx,My,Mz",
                   help=f"tip moment, N m (default 0; {bound_text('--tip-moment')})")
    p.add_argument(
        "--model", choices=("kirchhoff", "cosserat"), default="kirchhoff", help="rod model"
    )
    p.add_argument("--steps", type=ROD_STEPS, default=200,
                   help=f"RK4 steps along the rod (200; {ROD_STEPS.text})")
    p.add_argument("--self-weight", "--density", dest="density", type=ROD_DENSITY,
                   metavar="DENSITY",
                   help=f"self-weight: the rod's density, kg/m^3 ({ROD_DENSITY.text}); "
                        "needs --gravity")
    p.add_argument("--gravity", metavar="gx,gy,gz",
                   help="self-weight: gravity, m/s^2, in the rod's frame (base tangent +z; "
                        f"e.g. 0,0,9.81 hangs the rod; {bound_text('--gravity')}); needs "
                        "--self-weight")
    p.add_argument("--modes", type=ROD_MODES, metavar="N",
                   help=f"also the N lowest vibration modes about the shape ({ROD_MODES.text}; "
                   "needs --density; gravity optional)")
    p.add_argument("--modes-near", type=ROD_MODES_NEAR, metavar="HZ",
                   help="the modes nearest this frequency instead of the lowest, Hz "
                   f"({ROD_MODES_NEAR.text}; the torsional and axial ones lie far above "
                   "the bending ones)")
    _json_arg(p)


def _cmd_warmup(args: argparse.Namespace) -> int:
    """Compile and cache the kernels: ``pcmkit warmup``."""
    from ..warmup import warmup

    seconds = warmup(verbose=True)
    print(f"numba kernels compiled and cached in {seconds:.1f} s")
    return 0


def _cmd_designs(args: argparse.Namespace) -> int:
    from ..design import builtin_designs, load_builtin

    names = builtin_designs()
    width = max(len(n) for n in names)
    for name in names:
        mark = "*" if name == DEFAULT_DESIGN else " "
        print(f"{name:<{width}} {mark} {load_builtin(name).description}")
    print("(* default; DESIGN may also be the path of a TOML design file)")
    return 0


def _cmd_show(args: argparse.Namespace) -> int:
    design = read_design(args.design)
    summary = _design_summary(design)
    if args.json:
        print_json(summary)
    else:
        print(_design_text(summary))
    return 0


def _cmd_fk(args: argparse.Namespace) -> int:
    robot = load_robot(args.design)
    inputs, option = _read_inputs(robot, args)
    force = parse_numbers("--force", args.force, 3)
    moment = parse_numbers("--moment", args.moment, 3)
    options = dict(_SOLVE_OPTIONS, inputs=option)
    sol = call_api(options, robot.forward, inputs, force=force, moment=moment)
    return _report_solution(robot, sol, args.json, "forward kinematics")


def _cmd_ik(args: argparse.Namespace) -> int:
    robot = load_robot(args.design)
    position = parse_numbers("--position", args.position, 3)
    orientation = parse_numbers("--orientation", args.orientation, 4)
    if orientation is not None and robot.design.principal != "pose":
        raise UsageError(
            f"--orientation: design {robot.name!r} controls the platform position only (its "
            "orientation is parasitic and solved for); leave out --orientation"
        )
    force = parse_numbers("--force", args.force, 3)
    moment = parse_numbers("--moment", args.moment, 3)
    try:
        sol = call_api(_SOLVE_OPTIONS, robot.inverse, position, orientation, force=force,
                       moment=moment)
    except UsageError as exc:
        if orientation is not None and str(exc).startswith("--orientation"):
            norm = math.sqrt(math.fsum(q * q for q in orientation))
            if norm > 0.0:
                hint = ",".join(f"{q / norm:.12g}" for q in orientation)
                raise UsageError(f"{exc}; did you mean {hint}?") from None
        raise
    note = ""
    if orientation is None and robot.design.principal == "pose":
        note = "orientation not given: the design's home orientation was used"
    return _report_solution(robot, sol, args.json, "inverse kinematics", note)


def _pose_solution(args: argparse.Namespace) -> tuple[Any, Any]:
    """Solve the pose asked for by --inputs/--inputs-deg (FK) or --position (IK)."""
    robot = load_robot(args.design)
    force = parse_numbers("--force", args.force, 3)
    moment = parse_numbers("--moment", args.moment, 3)
    if args.position is not None:
        position = parse_numbers("--position", args.position, 3)
        orientation = parse_numbers("--orientation", args.orientation, 4)
        if orientation is not None and robot.design.principal != "pose":
            raise UsageError(f"--orientation: design {robot.name!r} controls the platform "
                             "position only; leave out --orientation")
        sol = call_api(_SOLVE_OPTIONS, robot.inverse, position, orientation, force=force,
                       moment=moment)
    else:
        if args.orientation is not None:
            raise UsageError("--orientation: only with --position (IK)")
        inputs, option = _read_inputs(robot, args)
        sol = call_api(dict(_SOLVE_OPTIONS, inputs=option), robot.forward, inputs, force=force,
                       moment=moment)
    return robot, sol


def _matrix_text(name: str, M: Any, unit: str) -> str:
    rows = [" ".join(f"{x:+.6e}" for x in row) for row in M]
    pad = " " * (len(name) + 3)
    return f"{name} = [{rows[0]}" + "".join(f"\n{pad}{r}" for r in rows[1:]) + f"]  {unit}"


def _cmd_modes(args: argparse.Namespace) -> int:
    """``pcmkit modes``: vibration modes about a converged pose."""
    from ..analysis.vibration import modes

    robot, sol = _pose_solution(args)
    if not sol.converged:
        return _report_solution(robot, sol, args.json, "solve")
    found = call_api({}, modes, robot, sol, count=args.count, near_hz=args.near_hz)
    written = None
    if args.out is not None and found.converged:
        from ..io.results import write_netcdf

        written = str(write_netcdf(found.to_dataset(robot.name), args.out))
    if args.json:
        data = {"design": robot.name, "kind": sol.kind, "inputs": sol.inputs.tolist(),
                "input_units": list(robot.input_units), "position": sol.position.tolist(),
                "quaternion": sol.quaternion.tolist(), **found.to_dict()}
        if found.platform is not None:
            data["platform_shapes"] = found.platform.tolist()
        data["written"] = [] if written is None else [written]
        print_json(data)
    else:
        mass = robot.design.mass_properties().mass
        lines = [f"{robot.name}: vibration modes at the {sol.kind} solution, position "
                 f"[{', '.join(_num(x, '.6f') for x in sol.position)}] m, inputs held "
                 f"(platform {_num(mass)} kg, rods from their material density)",
                 f"status:     {found.message}"]
        lines += [f"  {f:12.6g} Hz  {kind}" for f, kind in zip(found.frequencies_hz,
                                                                found.kinds, strict=True)]
        if written is not None:
            lines.append(f"wrote {written}")
        print("\n".join(lines))
    if not found.converged or not found.stable:
        if not args.json:
            print(f"{PROG}: modes: {found.message}", file=sys.stderr)
        return 1
    return 0


def _cmd_jacobian(args: argparse.Namespace) -> int:
    """``pcmkit jacobian``: sensitivities at a converged pose."""
    from ..analysis import sensitivities

    robot, sol = _pose_solution(args)
    if not sol.converged:
        return _report_solution(robot, sol, args.json, "solve")
    sens = sensitivities(robot, sol)
    if args.json:
        data = {"design": robot.name, "kind": sol.kind, "inputs": sol.inputs.tolist(),
                "input_units": list(robot.input_units), "position": sol.position.tolist(),
                "quaternion": sol.quaternion.tolist(), **sens.to_dict()}
        print_json(data)
        return 0
    u = "/".join(sorted(set(robot.input_units)))
    m = sens.singularity
    lines = [
        f"{robot.name}: sensitivities at the {sol.kind} solution, position "
        f"[{', '.join(_num(x, '.6f') for x in sol.position)}] m",
        _matrix_text("J_T", sens.J_T, f"m per {u}"),
        _matrix_text("J_w", sens.J_w, f"rad per {u} (angular velocity, global frame)"),
        f"J_T singular values: {', '.join(_num(x) for x in m.JT_singular_values)} m/{u}; "
        f"condition number {_num(m.JT_condition_number)}",
        f"solver Jacobian ({sol.kind}): det sign {m.det_sign:+d}, smallest singular value "
        f"{_num(m.min_singular_value)}, condition number {_num(m.condition_number)} "
        "(scaled units)",
        f"FK Jacobian: det sign {m.fk_det_sign:+d}, condition {_num(m.fk_condition_number)}; "
        f"IK Jacobian: det sign {m.ik_det_sign:+d}, condition {_num(m.ik_condition_number)}",
        _matrix_text("compliance", sens.compliance,
                     "[dp (m); dphi (rad)] per [dF (N); dM (N m)]"),
    ]
    print("\n".join(lines))
    return 0


def _cmd_ellipsoids(args: argparse.Namespace) -> int:
    """``pcmkit ellipsoids``: motion ellipsoids at a converged pose, optionally plotted."""
    from .._extras import missing_extra
    from ..analysis import motion_ellipsoids, sensitivities

    if args.plot is not None:
        plot_problem = _figure_problem(args.plot)
        if plot_problem:
            raise UsageError(f"--plot: {plot_problem}")
    if args.plot and (message := missing_extra("--plot", "matplotlib")):
        raise UsageError(message)
    robot, sol = _pose_solution(args)
    if not sol.converged:
        return _report_solution(robot, sol, args.json, "solve")
    unit = robot.input_units[0] if len(set(robot.input_units)) == 1 else "unit"
    tr, rot = motion_ellipsoids(sensitivities(robot, sol), unit)
    if args.plot:
        from ..plot.ellipsoids import plot_ellipsoids

        try:
            plot_ellipsoids(tr, rot, title=f"{robot.name}: position "
                            f"[{', '.join(f'{x:.3f}' for x in sol.position)}] m", path=args.plot)
        except (OSError, ValueError) as exc:
            raise UsageError(f"--plot: cannot write {args.plot!r}: {one_line(str(exc))}") \
                from None
    if args.json:
        print_json({"design": robot.name, "position": sol.position.tolist(),
                     "inputs": sol.inputs.tolist(), "translational": tr.to_dict(),
                     "rotational": rot.to_dict(), "plot": args.plot})
        return 0
    print(f"{robot.name}: motion ellipsoids for unit input norm at position "
          f"[{', '.join(_num(x, '.6f') for x in sol.position)}] m")
    for ell, scale, shown in ((tr, 1.0, tr.unit), (rot, 180 / math.pi,
                                                      rot.unit.replace("rad", "deg"))):
        print(f"{ell.kind}:")
        for i in range(3):
            axis = ", ".join(f"{x:+.4f}" for x in ell.axes[:, i])
            print(f"  semi-axis {i + 1}: {_num(ell.semi_axes[i] * scale)} {shown} "
                  f"along [{axis}]")
    if args.plot:
        print(f"figure written to {args.plot}")
    return 0


#: Figure formats written by --plot (the suffix of the file name).
FIGURE_SUFFIXES = (".png", ".pdf", ".svg")


def _figure_problem(path: str) -> str | None:
    """Why a figure cannot be written to ``path`` (format by suffix, then writability).

    Examples
    --------
    >>> _figure_problem("fig")
    "unknown figure format '(none)' of 'fig'; use a name ending in .png, .pdf or .svg"
    """
    from .._files import output_problem

    suffix = os.path.splitext(path)[1].lower()
    if suffix not in FIGURE_SUFFIXES:
        return (f"unknown figure format {suffix or '(none)'!r} of {path!r}; use a name ending "
                f"in {', '.join(FIGURE_SUFFIXES[:-1])} or {FIGURE_SUFFIXES[-1]}")
    return output_problem(path)


def _cmd_rod(args: argparse.Namespace) -> int:
    from .. import solve_rod

    if args.radius > args.length:
        raise UsageError(f"--radius: {args.radius:g} m is more than --length {args.length:g} m "
                         "(a rod is slender)")
    if not args.poisson < 0.5:
        raise UsageError(f"--poisson: must be in (-1, 0.5), got {args.poisson:g}")
    modes = getattr(args, "modes", None)
    if args.tip_force is None and modes is None:
        raise UsageError("--tip-force: required (the tip force Fx,Fy,Fz in N), except with "
                         "--modes")
    if getattr(args, "modes_near", None) is not None and modes is None:
        raise UsageError("--modes-near: needs --modes N")
    tip_force = parse_numbers("--tip-force", args.tip_force or "0,0,0", 3)
    tip_moment = parse_numbers("--tip-moment", args.tip_moment, 3) or [0.0, 0.0, 0.0]
    if modes is not None and not (args.density or 0.0) > 0.0:
        raise UsageError("--modes: needs --density > 0 (kg/m^3), the rod's mass")
    if args.gravity is not None and args.density is None:
        raise UsageError("--self-weight and --gravity: give both (the density and gravity), "
                         "or neither")
    if modes is None and args.density is not None and args.gravity is None:
        raise UsageError("--self-weight and --gravity: give both (the density and gravity), "
                         "or neither")
    gravity = parse_numbers("--gravity", args.gravity, 3) or [0.0, 0.0, 0.0]
    sol = call_api(
        _ROD_OPTIONS,
        solve_rod,
        args.length,
        radius=args.radius,
        youngs_modulus=args.youngs,
        poisson_ratio=args.poisson,
        tip_force=tip_force,
        tip_moment=tip_moment,
        model=args.model,
        steps=args.steps,
        density=(args.density or 0.0) if args.gravity is not None else 0.0,
        gravity=gravity,
    )
    found = None
    if modes is not None and sol.converged:
        from ..analysis.vibration import rod_modes

        found = rod_modes(sol, args.density, radius=args.radius, count=modes,
                          near_hz=args.modes_near)
    if args.json:
        out = sol.to_dict()
        if found is not None:
            out["modes"] = found.to_dict()
        print_json(out)
    else:
        print(_rod_text(args, sol, tip_force, tip_moment))
        if found is not None:
            print(f"modes:           {found.message}")
            for f, kind in zip(found.frequencies_hz, found.kinds, strict=True):
                print(f"  {f:12.6g} Hz  {kind}")
    if not sol.converged:
        if not args.json:
            print(f"{PROG}: rod solve did not converge: {sol.message}", file=sys.stderr)
        return 1
    if not sol.stable:
        if not args.json:
            print(f"{PROG}: rod: the shape is not a stable equilibrium "
                  f"({sol.stability.message})", file=sys.stderr)
        return 1
    return 0


def _read_inputs(robot: Any, args: argparse.Namespace) -> tuple[list[float], str]:
    """The FK inputs in the design's units, from ``--inputs`` or ``--inputs-deg``."""
    n = robot.n_inputs
    units = robot.input_units
    context = f" for {robot.name}"
    hint = f" (inputs in {', '.join(units)})"
    if args.inputs_deg is not None:
        if any(u != _ANGLE_UNIT for u in units):
            raise UsageError(
                f"--inputs-deg: only for rotary-arm designs (all inputs in rad); {robot.name} "
                f"has inputs in {', '.join(units)}: use --inputs"
            )
        degrees = parse_numbers("--inputs-deg", args.inputs_deg, n, context, " (degrees)")
        assert degrees is not None
        return [math.radians(d) for d in degrees], "--inputs-deg"
    values = parse_numbers("--inputs", args.inputs, n, context, hint)
    assert values is not None
    return values, "--inputs"


def _num(x: Any, spec: str = ".6g") -> str:
    """Format a number; NaN/inf/None as ``n/a``, and never ``-0``."""
    if x is None:
        return "n/a"
    x = float(x)
    if not math.isfinite(x):
        return "n/a"
    text = format(x, spec)
    return text[1:] if re.fullmatch(r"-0(\.0*)?(e[+-]?0+)?", text) else text


def _vec(values: Any, spec: str = ".6g") -> str:
    return "[" + ", ".join(_num(v, spec) for v in values) + "]"


def _angle(rad: Any) -> str:
    """An angle in degrees and rad, saying which."""
    if rad is None or not math.isfinite(float(rad)):
        return "n/a"
    return f"{_num(math.degrees(float(rad)))} deg ({_num(rad)} rad)"


def _report_solution(robot: Any, sol: Any, as_json: bool, what: str, note: str = "") -> int:
    """Print an FK/IK Solution; return 0, or 1 if it did not converge or its equilibrium is
    not stable (an unstable equilibrium is not where the robot stays)."""
    if as_json:
        data = sol.to_dict()
        data["input_units"] = list(robot.input_units)
        print_json(data)
    else:
        print(_solution_text(robot, sol, what, note))
    if not sol.converged:
        if not as_json:
            print(f"{PROG}: {what} did not converge ({sol.status}): {sol.message}",
                  file=sys.stderr)
        return 1
    if not sol.stable:
        if not as_json:
            print(f"{PROG}: {what}: the equilibrium is not stable ({sol.stability.message})",
                  file=sys.stderr)
        return 1
    return 0


def _input_line(name: str, value: float, unit: str) -> str:
    if unit == _ANGLE_UNIT:
        text = f"{_num(value, '.9g')} rad = {_num(math.degrees(value), '.6f')} deg"
    else:
        text = f"{_num(value, '.9g')} m = {_num(value * 1e3, '.4f')} mm"
    return f"  {name:<14} {text}"


def _solution_text(robot: Any, sol: Any, what: str, note: str) -> str:
    import numpy as np

    design = robot.design
    state = "converged" if sol.converged else f"NOT CONVERGED ({sol.status})"
    lines = [f"{robot.name}: {what}, {state}"]
    if note:
        lines.append(f"  note: {note}")
    lines.append("inputs:")
    for k, (act, value, unit) in enumerate(
        zip(design.actuators, sol.inputs, robot.input_units, strict=True)
    ):
        lines.append(_input_line(f"{k + 1} {act.name}", float(value), unit))
    p = np.asarray(sol.position, dtype=float)
    lines += [
        f"load:            force {_vec(sol.force)} N, moment {_vec(sol.moment)} N m",
        f"position:        {_vec(p, '.6f')} m = {_vec(p * 1e3, '.3f')} mm",
        f"quaternion:      {_vec(sol.quaternion, '.9f')} (w, x, y, z; scalar first)",
        (
            f"rotation angle:  {_angle(sol.parasitic_angle)} (2 acos|w|; commanded, not parasitic)"
            if design.principal == "pose"
            else f"parasitic angle: {_angle(sol.parasitic_angle)}"
        ),
        f"tilt:            {_angle(sol.tilt)}",
    ]
    strain = np.asarray(sol.max_strain, dtype=float)
    if strain.size and np.isfinite(strain).any():
        worst = int(np.nanargmax(strain))
        limit = design.rods[worst].material.strain_limit
        limit_text = f", limit {_num(100 * limit, '.4g')} %" if limit else ""
        per_rod = ", ".join(_num(100 * s, ".4g") for s in strain)
        lines.append(
            f"max strain:      {_num(100 * strain[worst], '.4g')} % (rod {worst + 1}"
            f"{limit_text}); per rod [{per_rod}] %"
        )
    else:
        lines.append("max strain:      n/a")
    status = sol.status if sol.message == sol.status else f"{sol.status}: {sol.message}"
    lines += [
        f"iterations:      {sol.iterations}",
        f"residual:        {_num(sol.residual_norm, '.3e')} (scaled max-norm)",
        f"status:          {status}",
    ]
    if sol.converged:
        lines.append(f"stability:       {sol.stability.message}")
    return "\n".join(lines)


def _rod_text(args: argparse.Namespace, sol: Any, tip_force: Any, tip_moment: Any) -> str:
    import numpy as np

    from ..rotations import matrix_from_quaternion

    p = np.asarray(sol.tip_position, dtype=float)
    lines = [
        f"rod ({args.model}, {args.steps} steps): "
        + ("converged" if sol.converged else "NOT CONVERGED"),
        f"rod:             length {_num(args.length)} m, radius {_num(args.radius)} m "
        f"({_num(args.radius * 1e3)} mm), E {_num(args.youngs)} Pa, nu {_num(args.poisson)}; "
        "base clamped at the origin, tangent +z"
        + (f"; self-weight {_num(args.density)} kg/m^3 under gravity "
           f"{args.gravity} m/s^2" if args.density else ""),
        f"tip load:        force {_vec(tip_force)} N, moment {_vec(tip_moment)} N m",
        f"tip position:    {_vec(p, '.6f')} m = {_vec(p * 1e3, '.3f')} mm",
        f"tip deflection:  {_num(math.hypot(p[0], p[1]) * 1e3, '.6g')} mm lateral (x, y)",
        f"tip quaternion:  {_vec(sol.tip_quaternion, '.9f')} (w, x, y, z; scalar first)",
    ]
    if np.all(np.isfinite(sol.tip_quaternion)):
        tangent = matrix_from_quaternion(sol.tip_quaternion)[:, 2]
        tip_angle = math.acos(max(-1.0, min(1.0, float(tangent[2]))))
        lines.append(f"tip angle:       {_angle(tip_angle)} (tip tangent from +z)")
    lines += [
        f"clamp reaction:  force {_vec(sol.clamp_reaction_force)} N, moment "
        f"{_vec(sol.clamp_reaction_moment)} N m (the clamp's load on the rod; the rod's on "
        "the clamp is the opposite)",
        f"max strain:      {_num(100 * sol.max_strain, '.4g')} %",
        f"iterations:      {sol.iterations}",
        f"residual:        {_num(sol.residual_norm, '.3e')} N (tip-moment error / length)",
        f"status:          {sol.message}",
    ]
    if sol.converged:
        lines.append(f"stability:       {sol.stability.message}")
    return "\n".join(lines)


def _fields(obj: Any, skip: Sequence[str] = ()) -> dict[str, Any]:
    return {f.name: getattr(obj, f.name) for f in dataclasses.fields(obj) if f.name not in skip}


def _design_summary(design: Any) -> dict[str, Any]:
    """A JSON-friendly summary of a Design (SI units; angles also in degrees).

    Parameters
    ----------
    design : pcmkit.Design

    Returns
    -------
    dict
    """
    actuators = []
    for k, act in enumerate(design.actuators):
        entry = {"index": k, **_fields(act), "unit": act.input_unit}
        if act.input_unit == _ANGLE_UNIT:
            entry["limits_deg"] = [math.degrees(x) for x in act.limits]
            entry["home_deg"] = math.degrees(act.home)
            if act.max_speed is not None:
                entry["max_speed_deg"] = math.degrees(act.max_speed)
        actuators.append(entry)
    rods, materials = [], {}
    for i, rod in enumerate(design.rods):
        entry = {"index": i, **_fields(rod, skip=("material", "section"))}
        entry["length_is_input"] = rod.length is None
        if rod.tilt_limit is not None:
            entry["tilt_limit_deg"] = math.degrees(rod.tilt_limit)
        entry["material"] = rod.material.name
        entry["radius"] = rod.section.radius
        entry["section"] = _fields(rod.section)
        rods.append(entry)
        materials[rod.material.name] = _fields(rod.material, skip=("name",))
    home_deg = None
    if design.home_inputs is not None and all(
        a.input_unit == _ANGLE_UNIT for a in design.actuators
    ):
        home_deg = [math.degrees(x) for x in design.home_inputs]
    return {
        "name": design.name,
        "description": design.description,
        "source": design.source,
        "principal": design.principal,
        "n_inputs": design.n_inputs,
        "n_rods": design.n_rods,
        "input_units": [a.input_unit for a in design.actuators],
        "units": {
            "length": "m",
            "angle": "rad (keys ending in _deg: degrees)",
            "force": "N",
            "moment": "N m",
            "modulus": "Pa",
            "stiffness": "N m^2 (bending, torsion), N (axial, shear)",
            "density": "kg/m^3",
            "gravity": "m/s^2",
            "mass": "kg",
        },
        "actuators": actuators,
        "rods": rods,
        "materials": materials,
        "model": _fields(design.model),
        "gravity": design.gravity,
        "platform_mass": design.platform_mass,
        "platform_com": design.platform_com,
        "bodies": [{"name": b.name, "mass": b.mass, "position": b.position}
                   for b in design.bodies],
        "total_mass": design.mass_properties().mass,
        "centre_of_mass": design.mass_properties().com.tolist(),
        "home_inputs": design.home_inputs,
        "home_inputs_deg": home_deg,
        "home_position": design.home_position,
        "home_orientation": design.home_orientation,
        "notes": design.notes,
    }


def _design_text(s: dict[str, Any]) -> str:
    principal = {
        "position": "3 inputs control the platform position; its orientation is parasitic",
        "pose": "6 inputs control the platform position and orientation",
    }.get(s["principal"], "")
    lines = [
        f"{s['name']}: {s['description']}",
        f"source:     {s['source']}",
        f"principal:  {s['principal']} ({principal})",
        f"actuators ({s['n_inputs']}):",
    ]
    for a in s["actuators"]:
        unit = a["unit"]
        lo, hi = a["limits"]
        text = f"limits [{_num(lo)}, {_num(hi)}] {unit}"
        home = f"home {_num(a['home'])} {unit}"
        speed = f"max speed {_num(a['max_speed'])} {unit}/s" if a["max_speed"] else ""
        if unit == _ANGLE_UNIT:
            dlo, dhi = a["limits_deg"]
            text += f" = [{_num(dlo)}, {_num(dhi)}] deg"
            home += f" = {_num(a['home_deg'])} deg"
            if speed:
                speed += f" = {_num(a['max_speed_deg'])} deg/s"
        if s["home_position"] is not None:
            # the home pose sets the home inputs (by IK); an actuator's own home is its fallback
            home = home.replace("home", "start without a home pose", 1)
        parts = [p for p in (text, home, speed) if p]
        lines.append(f"  {a['index'] + 1} {a['name']:<10} {a['kind']:<12} " + ", ".join(parts))
    lines.append(f"rods ({s['n_rods']}):")
    for r in s["rods"]:
        length = "length = input" if r["length_is_input"] else f"length {_num(r['length'])} m"
        radius = r["radius"]
        section = (
            f"radius {_num(radius * 1e3)} mm" if radius is not None
            else f"EI {_num(r['section']['bending_stiffness'])} N m^2"
        )
        tilt = ""
        if r["tilt_limit"] is not None:
            tilt = f", tilt limit {_num(r['tilt_limit_deg'])} deg"
        lines.append(
            f"  {r['index'] + 1} actuator {r['actuator'] + 1}, {length}, {section}, "
            f"{r['material']}, joints {r['proximal_joint']} -> {r['distal_joint']}{tilt}, "
            f"attachment {_vec(r['attachment'])} m"
        )
    lines.append("materials:")
    for name, m in s["materials"].items():
        parts = [
            f"E {_num(m['youngs_modulus'] / 1e9)} GPa",
            f"G {_num(m['shear_modulus'] / 1e9)} GPa",
        ]
        if m["poisson_ratio"] is not None:
            parts.append(f"nu {_num(m['poisson_ratio'])}")
        parts.append(f"density {_num(m['density'])} kg/m^3")
        if m["strain_limit"] is not None:
            parts.append(f"strain limit {_num(100 * m['strain_limit'])} %")
        if m["stress_limit"] is not None:
            parts.append(f"stress limit {_num(m['stress_limit'] / 1e6)} MPa")
        lines.append(f"  {name}: " + ", ".join(parts))
    model = s["model"]
    lines.append(
        "model:      "
        + ", ".join(f"{k} {str(v).lower() if isinstance(v, bool) else v}" for k, v in model.items())
    )
    lines.append(
        f"gravity:    {_vec(s['gravity'])} m/s^2; platform mass {_num(s['platform_mass'])} kg"
    )
    if s["bodies"] or any(s["platform_com"]):
        names = ", ".join(f"{b['name']} {_num(b['mass'])} kg" for b in s["bodies"])
        lines.append(
            f"mass:       {_num(s['total_mass'])} kg in all"
            + (f" (bodies: {names})" if names else "")
            + f", centre of mass {_vec(s['centre_of_mass'])} m (platform frame)"
        )
    if s["home_inputs"] is not None:
        home = f"inputs {_vec(s['home_inputs'])} ({', '.join(s['input_units'])})"
        if s["home_inputs_deg"] is not None:
            home += f" = {_vec(s['home_inputs_deg'])} deg"
        lines.append(f"home:       {home}")
    if s["home_position"] is not None:
        lines.append(
            f"home pose:  position {_vec(s['home_position'])} m, orientation "
            f"{_vec(s['home_orientation'])} (w, x, y, z)"
        )
    if s["notes"].strip():
        lines.append("notes:")
        lines += [f"  {line}" for line in s["notes"].strip().splitlines()]
    return "\n".join(lines)

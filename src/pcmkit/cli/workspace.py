"""Command line of the workspace maps: ``pcmkit workspace`` and ``pcmkit workspace-plot``.

:func:`add_parsers` adds both subcommands to the ``pcmkit`` parser (:mod:`pcmkit.cli` calls
it); ``python -m pcmkit.cli.workspace workspace ...`` runs them on their own.

Exit status: 0 success; 1 the workspace is empty (the IK failed at the centre of every
plane); 2 bad arguments or files (one line ``pcmkit: error: ...`` naming the option).

Examples
--------
>>> parse_z("0.3:0.5:3")
[0.3, 0.4, 0.5]
>>> parse_z("auto:0.02")
('auto', 0.02)
"""

from __future__ import annotations

import argparse
import math
import shutil
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .args import (
    DEFAULT_DESIGN,
    PROG,
    NumberError,
    Parser,
    Range,
    UsageError,
    join_negative_values,
    number,
    one_line,
    parse_numbers,
)
from .common import call_api, load_robot, print_json

__all__ = ["add_parsers", "cmd_workspace", "cmd_workspace_plot", "main", "parse_z"]

_PROG = PROG

#: Sane ranges of the options (checked before any work; the help texts show them).
STEP = Range("--step", 1e-3, 0.05, "m")
Z_RANGE = Range("--z", -10.0, 10.0, "m")
DZ = Range("--z", 1e-3, 0.1, "m")
MAX_PLANES = 1000
#: Most grid points along x (and y) of a plane: (2 max_radius / step + 1) at most this.
MAX_GRID_SIDE = 1001
MAX_PARASITIC = Range("--max-parasitic", 0.0, 180.0, "deg", lower_open=True)
MAX_CONDITION = Range("--max-condition", 1.0, 1e16)
MAX_ITERATIONS = Range("--max-iterations", 1, 1000, integer=True)
MAX_JACOBIANS = Range("--max-jacobians", 1, 1000, integer=True)
STALL_LIMIT = Range("--stall-limit", 0, 1000, integer=True)
MAX_RADIUS = Range("--max-radius", 0.0, 10.0, "m", lower_open=True)
SEED_SEARCH = Range("--seed-search", 0.0, 1.0, "m")
MAX_BISECTIONS = Range("--max-bisections", 0, 10, integer=True)
#: pcmkit.analysis.workspace.STABILITY_CHECKS (not imported here: it pulls in numba)
STABILITY_CHECKS = ("fast", "full", "off")
JOBS = Range("--jobs", 1, 1024, integer=True)


def parse_z(text: str) -> list[float] | tuple[str, float | None]:
    """Parse ``--z``: ``ZMIN:ZMAX:N`` (N planes), one height ``Z``, or ``auto[:DZ]``.

    ``auto`` finds the heights by solving along the axis (planes spaced by DZ, default the
    grid step). Raises the CLI's usage error naming ``--z`` on a bad value.

    Examples
    --------
    >>> parse_z("0.46")
    [0.46]
    >>> parse_z("auto")
    ('auto', None)
    """
    s = text.strip()
    if s.lower().startswith("auto"):
        rest = s[4:]
        if not rest:
            return ("auto", None)
        if not rest.startswith(":"):
            raise UsageError(f"--z: expected auto or auto:DZ, got {text!r}")
        dz = _number("--z", rest[1:], text)
        if not DZ.contains(dz):
            raise UsageError(f"--z: auto:DZ must be in {DZ.interval}, got {text!r}")
        return ("auto", dz)
    parts = s.split(":")
    if len(parts) == 1:
        return [_height(parts[0], text)]
    if len(parts) != 3:
        raise UsageError(f"--z: expected ZMIN:ZMAX:N, Z or auto[:DZ], got {text!r}")
    zmin, zmax = _height(parts[0], text), _height(parts[1], text)
    try:
        n = int(parts[2])
    except ValueError:
        raise UsageError(f"--z: N must be a whole number of planes, got {parts[2]!r}") from None
    if not 1 <= n <= MAX_PLANES:
        raise UsageError(f"--z: N must be in [1, {MAX_PLANES}] planes, got {n}")
    if n == 1:
        if zmin != zmax:
            raise UsageError(f"--z: one plane needs ZMIN = ZMAX, got {text!r}")
        return [zmin]
    if not zmax > zmin:
        raise UsageError(f"--z: ZMAX must be greater than ZMIN, got {text!r}")
    return [round(zmin + (zmax - zmin) * k / (n - 1), 12) for k in range(n)]


def _height(item: str, text: str) -> float:
    z = _number("--z", item, text)
    if not Z_RANGE.contains(z):
        raise UsageError(f"--z: heights must be in {Z_RANGE.interval}, got {text!r}")
    return z


def _number(option: str, item: str, text: str) -> float:
    try:
        return number(item)
    except NumberError as exc:
        if exc.reason == "not_finite":
            raise UsageError(f"{option}: must be finite, got {text!r}") from None
        raise UsageError(f"{option}: {exc.text!r} is not a number (in {text!r})") from None


def add_parsers(subparsers: Any) -> None:
    """Add ``workspace`` and ``workspace-plot`` to the ``pcmkit`` subcommands.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        From ``parser.add_subparsers(...)``; each new parser gets ``handler(args) -> int``.
    """
    text = ("workspace map: wavefront over Z planes, parasitic angle, stop reasons (paper "
            "Figures 6-8); NetCDF output")
    p = subparsers.add_parser("workspace", help=text, description=text, allow_abbrev=False)
    p.set_defaults(handler=cmd_workspace)
    p.add_argument("design", metavar="DESIGN", nargs="?", default=DEFAULT_DESIGN,
                   help=f"built-in design name or TOML file path (default {DEFAULT_DESIGN})")
    p.add_argument("--z", required=True, metavar="ZMIN:ZMAX:N",
                   help="plane heights, m: ZMIN:ZMAX:N, one height Z, or auto[:DZ] (the axis "
                        "range found by solving, planes DZ apart; default DZ = --step); "
                        f"heights in {Z_RANGE.interval}, N in [1, {MAX_PLANES}], DZ in "
                        f"{DZ.interval}")
    p.add_argument("--step", required=True, type=STEP, metavar="H",
                   help=f"grid spacing in x and y, m ({STEP.text}; at most {MAX_GRID_SIDE} "
                   "points across 2 --max-radius)")
    p.add_argument("--force", metavar="Fx,Fy,Fz",
                   help="platform force, N (default 0; each within +-1e6)")
    p.add_argument("--moment", metavar="Mx,My,Mz",
                   help="platform moment, N m (default 0; each within +-1e5)")
    p.add_argument("--load-cases", choices=("paper",),
                   help="the paper's cases: no load, Fz = 10 N, Fz = 50 N, Fy = 10 N, "
                        "Fx = 10 N with Fz = 50 N (instead of --force/--moment)")
    p.add_argument("--max-parasitic", type=MAX_PARASITIC, default=10.0,
                   metavar="DEG", help="parasitic-angle limit, deg (flag only; default 10; "
                   f"{MAX_PARASITIC.text})")
    p.add_argument("--limits", default="all", metavar="LIST",
                   help="limits that stop the wavefront: all (default), none, or a comma list "
                        "of actuator_range, joint_tilt, strain_limit (the paper: "
                        "actuator_range)")
    p.add_argument("--max-condition", type=MAX_CONDITION, default=1e12,
                   help="stop where the IK Jacobian's condition number exceeds this (1e12; "
                   f"{MAX_CONDITION.text})")
    p.add_argument("--max-iterations", type=MAX_ITERATIONS, default=12,
                   help=f"Newton iterations per warm-started point (12; {MAX_ITERATIONS.text})")
    p.add_argument("--max-jacobians", type=MAX_JACOBIANS, default=8,
                   help="fresh Jacobian evaluations per warm-started point (8): points beyond "
                        "the reachable edge fail after these instead of 12 iterations "
                        f"({MAX_JACOBIANS.text})")
    p.add_argument("--stall-limit", type=STALL_LIMIT, default=2,
                   help="a warm-started point gives up after this many fresh Jacobians in a "
                        "row that each left the residual above 0.7 times the one before "
                        f"(2; 0: never; {STALL_LIMIT.text})")
    p.add_argument("--max-radius", type=MAX_RADIUS, metavar="R",
                   help="do not solve farther than R m from the axis (default: from the "
                   f"design; {MAX_RADIUS.text})")
    p.add_argument("--seed-search", type=SEED_SEARCH, default=0.0, metavar="R",
                   help="if a plane's centre is not reachable, look for a seed up to R m "
                        f"away (default 0: the centre only, as the paper; {SEED_SEARCH.text})")
    p.add_argument("--stability", choices=STABILITY_CHECKS, default="fast",
                   help="stop at elastically unstable equilibria: fast (default: the "
                        "reduced stiffness and the rods condensed on the solver's segments, "
                        "compiled), full (the full check at every point, ~15-30 ms each), "
                        "off (the paper's rule: no check)")
    p.add_argument("--max-bisections", type=MAX_BISECTIONS, default=2,
                   help="halve a failed step from the parent up to this many times (2: a "
                        f"20 mm step down to 5 mm; 0: one solve per point; "
                        f"{MAX_BISECTIONS.text})")
    p.add_argument("--orientation", metavar="q0,q1,q2,q3",
                   help='fixed platform orientation for "pose" designs (default: home)')
    p.add_argument("--jobs", type=JOBS, default=None,
                   help=f"worker processes (default: all cores; {JOBS.text})")
    p.add_argument("--out", required=True, metavar="WS.nc", help="NetCDF output file")
    p.add_argument("--points", metavar="FILE",
                   help="also write the reachable points as CSV (.csv) or Parquet (.parquet)")
    p.add_argument("--fresh", action="store_true",
                   help="ignore planes left by an interrupted run (default: resume)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")

    text = "figures of a workspace file: 3D cloud, per-plane maps or the load-case comparison"
    p = subparsers.add_parser("workspace-plot", help=text, description=text,
                              allow_abbrev=False)
    p.set_defaults(handler=cmd_workspace_plot)
    p.add_argument("file", metavar="WS.nc", help="output of pcmkit workspace")
    p.add_argument("--out", metavar="FIG", help="figure file, PNG/PDF/SVG (default WS.png)")
    p.add_argument("--kind", choices=("auto", "cloud", "planes", "cases"), default="auto",
                   help="cloud: 3D points coloured by parasitic angle (Figures 6, 7); planes: "
                        "heat map per plane; cases: 2 x 2 load cases (Figure 8); auto: cases "
                        "for a multi-case file, else cloud")
    p.add_argument("--view", choices=("actuators", "parasitic"), default="actuators",
                   help="all reachable points (a), or only those within the parasitic limit (b)")
    p.add_argument("--load-case", metavar="NAME", help="load case to draw (cloud, planes)")
    p.add_argument("--max-parasitic", type=MAX_PARASITIC, metavar="DEG",
                   help=f"limit for --view parasitic (default: the file's; {MAX_PARASITIC.text})")


def _limits(text: str) -> tuple[str, ...]:
    from ..analysis.workspace import LIMITS

    t = text.strip().lower()
    if t == "all":
        return LIMITS
    if t == "none":
        return ()
    names = tuple(s.strip().replace("-", "_") for s in t.split(","))
    bad = [n for n in names if n not in LIMITS]
    if bad or not names:
        raise UsageError(f"--limits: unknown {', '.join(bad) or repr(text)} (all, none, or "
                         f"a comma list of {', '.join(LIMITS)})")
    return names


def _progress_bar(disabled: bool):
    """A progress callback (done, total) and a closer; the bar appears at the first call."""
    if disabled:
        return None, lambda: None
    state: dict[str, Any] = {}

    def update(done: int, total: int) -> None:
        bar = state.get("bar")
        if bar is None:
            try:
                from tqdm import tqdm
            except ImportError:  # pragma: no cover - tqdm comes with the workspace extra
                print(f"\rplanes {done}/{total}", end="" if done < total else "\n",
                      file=sys.stderr, flush=True)
                return
            bar = state["bar"] = tqdm(total=total, unit="plane", desc="workspace",
                                      file=sys.stderr)
        bar.n = done
        bar.refresh()

    def close() -> None:
        if state.get("bar") is not None:
            state["bar"].close()

    return update, close


def _require(what: str, *modules: str) -> None:
    from .._extras import missing_extra

    if message := missing_extra(what, *modules):
        raise UsageError(message)


def cmd_workspace(args: argparse.Namespace) -> int:
    """``pcmkit workspace``: compute a workspace map and write it (see module docstring)."""
    _require("pcmkit workspace", "xarray", "h5netcdf", "h5py")
    if args.points is not None:
        _require("--points", "pandas",
                 *(["pyarrow"] if Path(args.points).suffix.lower() == ".parquet" else []))
    from .._files import output_problem, same_file
    from ..analysis import workspace as ws

    robot = load_robot(args.design)
    if args.load_cases and (args.force is not None or args.moment is not None):
        raise UsageError("--load-cases: give either --load-cases or --force/--moment")
    out = Path(args.out)
    if out.suffix.lower() not in (".nc", ".nc4", ".netcdf"):
        raise UsageError(f"--out: expected a NetCDF file name ending in .nc, got {args.out!r}")
    if args.points is not None and Path(args.points).suffix.lower() not in (".csv", ".parquet"):
        raise UsageError(f"--points: expected a .csv or .parquet file, got {args.points!r}")
    for option, path in (("--out", args.out), ("--points", args.points)):
        problem = None if path is None else output_problem(path)
        if problem:
            raise UsageError(f"{option}: {problem}")
    if args.points is not None and same_file(args.points, args.out):
        raise UsageError(f"--points: {args.points!r} is also --out")
    radius = args.max_radius if args.max_radius is not None else ws._default_radius(robot)
    side = 2 * int(math.floor(radius / args.step + 1e-9)) + 1
    if side > MAX_GRID_SIDE:
        raise UsageError(f"--step: {args.step:g} m makes a {side} x {side} grid within "
                         f"--max-radius {radius:.3g} m; at most {MAX_GRID_SIDE} points "
                         "across: raise --step or lower --max-radius")
    force = parse_numbers("--force", args.force, 3)
    moment = parse_numbers("--moment", args.moment, 3)
    orientation = parse_numbers("--orientation", args.orientation, 4)
    limits = _limits(args.limits)
    if args.load_cases == "paper":
        cases: list[ws.LoadCase] | None = list(ws.PAPER_LOAD_CASES)
    else:
        cases = None
    options = {"force": "--force", "moment": "--moment", "orientation": "--orientation",
               "step": "--step", "z": "--z", "max_radius": "--max-radius",
               "limits": "--limits", "max_parasitic": "--max-parasitic",
               "seed_search": "--seed-search"}
    zspec = parse_z(args.z)
    if isinstance(zspec, tuple):
        dz = zspec[1] or args.step
        opts = call_api(options, ws.WavefrontOptions, step=args.step, limits=limits,
                        seed_search=args.seed_search, stability=args.stability,
                        max_bisections=args.max_bisections,
                        max_iterations=args.max_iterations, max_jacobians=args.max_jacobians,
                        stall_limit=args.stall_limit, max_condition=args.max_condition,
                        orientation=None if orientation is None else tuple(orientation))
        loads = cases or [ws.LoadCase.from_wrench(force, moment)]
        per_case = call_api(options, ws.plane_heights, robot, dz, loads, opts)
        for name, heights in per_case.items():
            if len(heights):
                print(f"{robot.name}, {name}: planes z = {heights[0]:.4g} .. "
                      f"{heights[-1]:.4g} m ({len(heights)}, {dz:g} m apart) from the line "
                      "search", file=sys.stderr)
            else:
                print(f"{robot.name}, {name}: neither the axis x = y = 0 nor the loaded home "
                      "pose is reachable near the home height (no planes)", file=sys.stderr)
        per_case = {k: v for k, v in per_case.items() if len(v)}
        if not per_case:
            return 1
        if cases is None:
            zs = next(iter(per_case.values()))
        else:
            # cases without a plane keep one empty home plane
            z0 = float(robot.home_solution().position[2])
            zs = {c.name: per_case.get(c.name, [z0]) for c in cases}
    else:
        zs = zspec
    store = out.with_name(out.name + ".parts")
    call_api(options, ws.WavefrontOptions, step=args.step, limits=limits,
             seed_search=args.seed_search, max_radius=args.max_radius,
             orientation=None if orientation is None else tuple(orientation))
    call_api(options, ws._orientation, robot, ws.WavefrontOptions(
        args.step, orientation=None if orientation is None else tuple(orientation)))
    update, close_bar = _progress_bar(args.no_progress)
    try:
        from ..io.results import StoreMismatchError

        def run_workspace(*a: Any, **kw: Any) -> Any:
            try:
                return ws.workspace_map(*a, **kw)
            except StoreMismatchError as exc:  # a ValueError: keep it from _api's naming
                raise UsageError(f"--out: {exc}; pass --fresh to discard them") from None

        ds = call_api(options, run_workspace, robot, zs, args.step, force=force, moment=moment,
                      load_cases=cases, max_parasitic=math.radians(args.max_parasitic),
                      limits=limits, max_condition=args.max_condition,
                      max_iterations=args.max_iterations, max_jacobians=args.max_jacobians,
                      stall_limit=args.stall_limit, max_radius=args.max_radius,
                      orientation=orientation, seed_search=args.seed_search,
                      stability=args.stability, max_bisections=args.max_bisections,
                      jobs=args.jobs,
                      store=store, fresh=args.fresh, progress=update)
    except KeyboardInterrupt:
        print(f"{_PROG}: interrupted: the finished planes are in {store}; run the same "
              "command again to resume", file=sys.stderr)
        raise
    finally:
        close_bar()
    from ..io.results import write_netcdf, write_points

    write_netcdf(ds, out)
    if args.points:
        write_points(ds, args.points)
    shutil.rmtree(store, ignore_errors=True)
    rows = ws.workspace_summary(ds)
    if args.json:
        print_json({"file": str(out), "design": robot.name, "summary": rows})
    else:
        print(f"{robot.name}: workspace written to {out} (grid {args.step * 1e3:g} mm, "
              f"{len(zs)} plane{'s' if len(zs) != 1 else ''}, limits: {ds.attrs['limits']})")
        print(ws.summary_table(rows))
        print("V: volume (grid points x cell); cyl: largest vertical cylinder inside the "
              f"<= {args.max_parasitic:g} deg region; axis: largest parasitic angle on x = y "
              "= 0; centre: mean within 30 mm of the axis; max: largest in the reachable set")
    empty = all(r["points"] == 0 for r in rows)
    return 1 if empty else 0


def cmd_workspace_plot(args: argparse.Namespace) -> int:
    """``pcmkit workspace-plot``: draw a workspace file (see module docstring)."""
    _require("pcmkit workspace-plot", "xarray", "h5netcdf", "h5py", "matplotlib")
    from ..io.results import read_netcdf
    from ..plot.workspace import plot_load_cases, plot_planes, plot_workspace

    path = Path(args.file)
    try:
        ds = read_netcdf(path)
    except FileNotFoundError:
        raise UsageError(f"WS.nc: {path}: no such file") from None
    except ValueError as exc:
        raise UsageError(f"WS.nc: {exc}") from None
    if "stop_reason" not in ds or "parasitic_angle" not in ds:
        raise UsageError(f"WS.nc: {path} is not a pcmkit workspace file")
    from .._files import output_problem, same_file

    out = Path(args.out) if args.out else path.with_suffix(".png")
    if out.suffix.lower() not in (".png", ".pdf", ".svg"):
        raise UsageError(f"--out: expected a .png, .pdf or .svg file, got {str(out)!r}")
    problem = output_problem(out)
    if problem:
        raise UsageError(f"--out: {problem}")
    if same_file(out, path):
        raise UsageError(f"--out: {str(out)!r} is also WS.nc")
    multi = "load_case" in ds.dims
    names = [str(v) for v in ds["load_case"].values] if multi else []
    if args.load_case is not None and args.load_case not in names:
        have = ", ".join(names) if names else str(ds.attrs.get("load_case", "one case"))
        raise UsageError(f"--load-case: {args.load_case!r} is not in {path.name} ({have})")
    kind = args.kind
    if kind == "auto":
        kind = "cases" if multi and args.load_case is None else "cloud"
    if kind == "cases" and not multi:
        raise UsageError(f"--kind: cases needs a file with several load cases; {path.name} "
                         "has one")
    limit = args.max_parasitic
    if kind == "cloud":
        plot_workspace(ds, load_case=args.load_case, view=args.view, max_parasitic_deg=limit,
                       path=out)
    elif kind == "planes":
        plot_planes(ds, load_case=args.load_case, path=out)
    else:
        plot_load_cases(ds, view=args.view, max_parasitic_deg=limit, path=out)
    print(f"figure written to {out}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``workspace`` / ``workspace-plot`` without the rest of the ``pcmkit`` CLI.

    Examples
    --------
    >>> main(["workspace", "keops-delta", "--z", "0.4:0.3:2", "--step", "0.01", "--out", "a.nc"])
    2
    """
    parser = Parser(prog=_PROG, allow_abbrev=False)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    sub.required = True
    add_parsers(sub)
    try:
        args_list = join_negative_values(list(sys.argv[1:] if argv is None else argv))
        args = parser.parse_args(args_list)
        return args.handler(args)
    except UsageError as exc:
        print(f"{_PROG}: error: {one_line(str(exc))}", file=sys.stderr)
        return 2
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
    except KeyboardInterrupt:
        print(f"{_PROG}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

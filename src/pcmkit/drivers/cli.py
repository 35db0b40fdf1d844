"""``pcmkit run``: run a set-point file on the simulator or on the dryve D1 controllers.

::

    pcmkit run DESIGN SETPOINTS.csv [--driver sim|dryve] [--hosts IP1,IP2,IP3]
               [--hardware FILE] [--log run.csv] [--imu IMU.txt] [--wait-each]
               [--max-tracking-error E]

The command checks everything before anything moves (the design, the set-point file, the
hardware file, the addresses, the log folder, the limits of every row), then connects,
enables, references (homes) the axes, moves to the first set-point at half the max speed,
streams the rest and waits for the last. ``--driver sim`` (the default) runs the same
sequence on the simulator, as fast as it computes; ``--driver dryve`` needs ``--hardware``
(the calibration) and the controllers' addresses (``--hosts`` or the hardware file).
With the simulator, ``--imu`` also writes the log that an IMU lying level on the platform
would record (MT Manager text-export layout, 100 Hz, from the first set-point to 0.5 s after
the last): the set-points' platform orientation without sensor error, an input for
``pcmkit compare`` until a log of the rig exists.

Exit status: 0 the run completed; 1 the run was aborted (a fault, a timeout, a lost
connection, Ctrl-C: all axes were stopped, the reason is printed); 2 bad arguments or files
(one line ``pcmkit: error: ...``, nothing moved).

The main ``pcmkit`` parser registers this command with :func:`add_run_parser`; the handler
is :func:`cmd_run`. :func:`main` runs the command on its own (for tests).

Examples
--------
>>> import tempfile, os
>>> folder = tempfile.mkdtemp()
>>> path = os.path.join(folder, "sp.csv")
>>> with open(path, "w") as fh:
...     _ = fh.write("t_s,rho_1_m,rho_2_m,rho_3_m\\n0,0.3,0.3,0.3\\n1,0.32,0.3,0.3\\n")
>>> main(["keops-delta", path])  # doctest: +ELLIPSIS
run complete: 2 set-points ...
0
>>> main(["keops-delta", path, "--driver", "dryve"])
2
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .._cliargs import one_line as _one_line
from .._cliargs import positive as _positive

__all__ = ["add_run_parser", "cmd_run", "main"]

_PROG = "pcmkit"


class _Usage(Exception):
    """A bad argument or file: printed as one line, exit status 2."""


def add_run_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``run`` subcommand to ``pcmkit``'s subparsers.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        From ``parser.add_subparsers()``.

    Returns
    -------
    argparse.ArgumentParser
        The ``run`` parser; its defaults set ``handler=cmd_run``.

    Examples
    --------
    >>> p = argparse.ArgumentParser(prog="pcmkit")
    >>> run = add_run_parser(p.add_subparsers(dest="command"))
    >>> a = p.parse_args(["run", "keops-delta", "sp.csv", "--driver", "dryve",
    ...                   "--hosts", "10.0.0.1,10.0.0.2,10.0.0.3"])
    >>> a.driver, a.hosts, a.handler is cmd_run
    ('dryve', '10.0.0.1,10.0.0.2,10.0.0.3', True)
    """
    text = "run a set-point CSV on the simulator or on the dryve D1 controllers"
    p = subparsers.add_parser(
        "run",
        help=text,
        description=text + ". Everything is checked before anything moves.",
        epilog="Exit status: 0 run completed, 1 run aborted (all axes stopped; the reason is "
        "printed), 2 bad arguments or files (nothing moved).",
        allow_abbrev=False,
    )
    p.add_argument("design", metavar="DESIGN", help="built-in design name or TOML file path")
    p.add_argument("setpoints", metavar="SETPOINTS.csv",
                   help="set-points: t_s,rho_1_<unit>,... (as written by pcmkit trajectory)")
    p.add_argument("--driver", choices=("sim", "dryve"), default="sim",
                   help="sim: in-process simulator (default); dryve: igus dryve D1 over "
                   "Modbus TCP")
    p.add_argument("--hosts", metavar="IP1,IP2,IP3",
                   help="controller addresses, one per axis, in the design's order "
                   "(host or host:port; overrides the hardware file)")
    p.add_argument("--hardware", metavar="FILE",
                   help="hardware TOML: per-axis calibration and limits (required for dryve)")
    p.add_argument("--log", metavar="run.csv",
                   help="write commanded and reported positions with timestamps to this CSV")
    p.add_argument("--imu", metavar="IMU.txt",
                   help="sim only: also write the log an IMU level on the platform would "
                   "record (MT Manager text export of the set-points' orientation, 100 Hz), "
                   "for pcmkit compare")
    p.add_argument("--wait-each", action="store_true",
                   help="reach every set-point before sending the next (point-to-point)")
    p.add_argument("--max-tracking-error", metavar="E", type=_positive("--max-tracking-error"),
                   help="abort if an axis is farther than E (m or rad) from its set-point")
    p.set_defaults(handler=cmd_run)
    return p


def cmd_run(args: argparse.Namespace) -> int:
    """Run ``pcmkit run`` with parsed arguments.

    Parameters
    ----------
    args : argparse.Namespace
        From the parser built by :func:`add_run_parser`.

    Returns
    -------
    int
        0 run completed, 1 run aborted, 2 bad arguments or files.
    """
    try:
        plan = _prepare(args)
    except _Usage as exc:
        print(f"{_PROG}: error: {_one_line(str(exc))}", file=sys.stderr)
        return 2
    return _execute(plan, args)


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``pcmkit run`` on its own: ``argv`` are the arguments after ``run``.

    Returns
    -------
    int
        The exit status.
    """
    parser = _StandaloneParser(prog=_PROG, allow_abbrev=False)
    sub = parser.add_subparsers(dest="command", parser_class=_StandaloneParser)
    add_run_parser(sub)
    try:
        args = parser.parse_args(["run", *(sys.argv[1:] if argv is None else argv)])
    except _Usage as exc:
        print(f"{_PROG}: error: {_one_line(str(exc))} (see '{_PROG} run --help')",
              file=sys.stderr)
        return 2
    except SystemExit as exc:  # --help
        return exc.code if isinstance(exc.code, int) else 0
    return cmd_run(args)


class _StandaloneParser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # type: ignore[override]
        raise _Usage(message)


# ---------------------------------------------------------------------------------------------
# checking everything before anything moves
# ---------------------------------------------------------------------------------------------


class _Plan:
    def __init__(self, **kw: Any) -> None:
        self.__dict__.update(kw)


def _prepare(args: argparse.Namespace) -> _Plan:
    import pcmkit
    from pcmkit.hardware import HardwareError, load_hardware

    from .base import SafetyError, axis_limits
    from .setpoints import SetPointError, check_setpoints, read_setpoints
    from .sim import SIM_DEFAULT_ACCELERATION, SIM_DEFAULT_SPEED

    try:
        robot = pcmkit.load_design(args.design)
    except pcmkit.DesignError as exc:
        raise _Usage(str(exc)) from None
    try:
        setpoints = read_setpoints(args.setpoints, robot)
    except SetPointError as exc:
        raise _Usage(str(exc)) from None
    hardware = None
    if args.hardware is not None:
        try:
            hardware = load_hardware(args.hardware)
        except HardwareError as exc:
            raise _Usage(str(exc)) from None
    hosts = None
    if args.hosts is not None:
        hosts = _parse_hosts(args.hosts, robot.n_inputs, robot.name)
        if args.driver != "dryve":
            raise _Usage("--hosts: only with --driver dryve")
    if args.driver == "dryve":
        if hardware is None:
            raise _Usage("--driver dryve needs --hardware FILE (the axes' calibration: "
                         "controller units per metre, zero offset, direction, homing method)")
        try:
            if hosts is not None:
                hardware = hardware.with_hosts(hosts)
            hardware.check_design(robot.design)
        except HardwareError as exc:
            raise _Usage(str(exc)) from None
        missing = [i for i, a in enumerate(hardware.axes) if not a.host]
        if missing:
            raise _Usage(f"no controller address for axis {missing[0] + 1}: give --hosts "
                         f"IP1,...,IP{robot.n_inputs} or host in axes[{missing[0]}] of "
                         f"{hardware.source}")
        from .dryve import parse_host

        for i, a in enumerate(hardware.axes):
            try:
                parse_host(str(a.host), a.port)
            except ValueError as exc:
                raise _Usage(f"address of axis {i + 1}: {exc}") from None
    try:
        if args.driver == "dryve":
            axes = axis_limits(robot, hardware)
        else:
            axes = axis_limits(robot, hardware, default_speed=SIM_DEFAULT_SPEED,
                               default_acceleration=SIM_DEFAULT_ACCELERATION)
        check_setpoints(setpoints, axes)
    except HardwareError as exc:
        raise _Usage(str(exc)) from None
    except SafetyError as exc:
        raise _Usage(f"refused: {exc}") from None
    for option, path in (("--log", args.log), ("--imu", args.imu)):
        if path is None:
            continue
        folder = Path(path).parent
        if str(folder) and not folder.is_dir():
            raise _Usage(f"{option}: folder {str(folder)!r} does not exist")
        if Path(path).is_dir():
            raise _Usage(f"{option}: {path!r} is a folder")
        if not os.access(folder if str(folder) else ".", os.W_OK):
            raise _Usage(f"{option}: cannot write in {str(folder) or '.'!r}")
    pose = None
    if args.imu is not None:
        if args.driver != "sim":
            raise _Usage("--imu: only with --driver sim (record the rig's IMU with its own "
                         "software)")
        from ..io.paths import FileFormatError, read_setpoints_csv

        try:
            pose = read_setpoints_csv(args.setpoints, robot.input_units)
        except FileFormatError as exc:
            raise _Usage(f"--imu needs the platform pose of a 'pcmkit trajectory' set-point "
                         f"file: {exc}") from None
    return _Plan(robot=robot, setpoints=setpoints, hardware=hardware, hosts=hosts, pose=pose)


# sample rate (Hz) of the simulator's IMU log and its length after the last set-point (s)
_IMU_RATE, _IMU_TAIL = 100.0, 0.5


def _write_imu(plan: _Plan, path: str) -> None:
    """The simulator's IMU log: the set-points' orientation seen by a level sensor."""
    from ..analysis.compare import default_mount, simulate_imu
    from ..io.imu import write_mtmanager

    log = simulate_imu(plan.pose, rate=_IMU_RATE, offset=0.0, tail=_IMU_TAIL,
                       mount=default_mount(plan.robot))
    write_mtmanager(path, log.t, log.quaternion, update_rate=_IMU_RATE, extra=log.extra,
                    frame=log.frame)


def _parse_hosts(text: str, n: int, name: str) -> list[str]:
    items = [s.strip() for s in text.split(",")]
    if len(items) != n:
        raise _Usage(f"--hosts: expected {n} addresses (one per axis of {name}), got "
                     f"{len(items)}: {text!r}")
    for k, item in enumerate(items, start=1):
        if not item:
            raise _Usage(f"--hosts: address {k} is empty in {text!r}")
    return items


# ---------------------------------------------------------------------------------------------
# the run
# ---------------------------------------------------------------------------------------------


def _execute(plan: _Plan, args: argparse.Namespace) -> int:
    from . import open_driver
    from .base import DriverError

    driver = open_driver(args.driver, plan.robot, plan.hardware)
    sp = plan.setpoints
    print(f"{args.driver}: {plan.robot.name}, {sp.n_setpoints} set-points over "
          f"{sp.duration:g} s from {sp.source}", file=sys.stderr)
    try:
        with driver:
            driver.enable()
            driver.home(move_to_home=False)
            result = driver.run(sp, log=args.log, wait_each=args.wait_each,
                                max_tracking_error=args.max_tracking_error)
    except DriverError as exc:
        print(f"{_PROG}: run aborted: {_one_line(str(exc))}", file=sys.stderr)
        partial = exc.result
        if partial is not None:
            print(f"  {partial.commanded} of {partial.n_setpoints} set-points sent"
                  + (f"; log: {partial.log_path}" if partial.log_path else ""), file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"{_PROG}: run aborted: interrupted (stop sent to all axes)", file=sys.stderr)
        return 1
    units = sorted(set(driver.units))
    err = result.max_tracking_error
    err_text = "n/a" if math.isnan(err) else f"{err:.3g} {'/'.join(units)}"
    final = ", ".join(f"{x:.6g}" for x in (result.final_position
                                            if result.final_position is not None else []))
    if args.imu is not None:
        _write_imu(plan, args.imu)
    print(f"run complete: {result.n_setpoints} set-points in {result.duration_s:.3g} s; "
          f"max tracking error {err_text}; final inputs [{final}]"
          + (f"; log: {result.log_path}" if result.log_path else "")
          + (f"; IMU log: {args.imu}" if args.imu else ""))
    return 0

"""``pcmkit run``: run a set-point file on the simulator or on the dryve D1 controllers.

::

    pcmkit run DESIGN SETPOINTS.csv [--driver sim|dryve] [--realtime] [--hosts IP1,IP2,IP3]
               [--hardware FILE] [--log run.csv] [--imu IMU.txt] [--wait-each]
               [--max-tracking-error E] [--max-lag S]

The command checks everything before anything moves (the design, the set-point file, the
hardware file, the addresses, that the log can be written and is none of the inputs, the
limits of every row), then connects, enables, references (homes) the axes, moves to the
first set-point at half the max speed, streams the rest and waits for the last.
``--driver sim`` (the default) runs the same sequence on the simulator, as fast as it
computes, or (``--realtime``) paced by the wall clock as a hardware run is; ``--driver
dryve`` needs ``--hardware`` (the calibration) and the controllers' addresses (``--hosts``
or the hardware file). Every set-point is checked against a tracking-error limit (default
:func:`~pcmkit.drivers.default_tracking_limit`, from the design's speeds and strokes) and
the run against a lag limit (default 1 s behind its plan). The log is streamed to
``LOG.partial`` as the run goes and moved over ``LOG`` when it ends.
With the simulator, ``--imu`` also writes the log that an IMU lying level on the platform
would record (MT Manager text-export layout, 100 Hz, from the first set-point to 0.5 s after
the last): the set-points' platform orientation without sensor error, an input for
``pcmkit compare`` until a log of the rig exists.

Exit status: 0 the run completed; 1 the run was aborted (a fault, a timeout, a lost
connection, a tracking error or lag over its limit, Ctrl-C, SIGTERM or SIGHUP: all axes were
stopped, the log was written, the reason is printed); 2 bad arguments or files (one line
``pcmkit: error: ...``, nothing moved).

The root parser (:mod:`pcmkit.cli`) registers this command with :func:`add_run_parser`; the
handler is :func:`cmd_run`. :func:`main` runs the command on its own (for tests).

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
import contextlib
import math
import signal
import sys
import threading
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

from .args import PROG, Range, UsageError
from .args import one_line as _one_line

__all__ = ["LAG_RANGE", "STOP_SIGNALS", "TRACKING_RANGE", "StopSignal", "add_run_parser",
           "cmd_run", "main", "stop_signals"]

_PROG = PROG


#: --max-tracking-error, m or rad: from a micrometre to a metre (a whole stroke).
TRACKING_RANGE = Range("--max-tracking-error", 1e-6, 1.0, "m or rad")
#: --max-lag, s.
LAG_RANGE = Range("--max-lag", 0.01, 60.0, "s")
#: Signals that stop a run like Ctrl-C (a service manager, a closed terminal, docker stop).
STOP_SIGNALS = tuple(getattr(signal, name) for name in ("SIGTERM", "SIGHUP")
                     if hasattr(signal, name))


class StopSignal(KeyboardInterrupt):
    """SIGTERM or SIGHUP during a run: handled like Ctrl-C (halt, write the log, exit 1).

    Examples
    --------
    >>> str(StopSignal(signal.SIGTERM))
    'SIGTERM received'
    """

    def __init__(self, signum: int) -> None:
        self.signum = signum
        super().__init__(f"{signal.Signals(signum).name} received")


@contextlib.contextmanager
def stop_signals() -> Iterator[None]:
    """Within the block, SIGTERM and SIGHUP raise :class:`StopSignal` (main thread only).

    Only the first signal raises: a second one must not interrupt the halt and the log
    writing that the first one started. The previous handlers are restored on exit.

    Examples
    --------
    >>> with stop_signals():
    ...     signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL
    True
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    fired: list[int] = []

    def handler(signum: int, frame: Any) -> None:
        if not fired:
            fired.append(signum)
            raise StopSignal(signum)

    previous = {sig: signal.signal(sig, handler) for sig in STOP_SIGNALS}
    try:
        yield
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)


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
    p.add_argument("--realtime", action="store_true",
                   help="sim: run on the wall clock, paced as a hardware run is (a dry run; "
                   "default: as fast as it computes)")
    p.add_argument("--hosts", metavar="IP1,IP2,IP3",
                   help="controller addresses, one per axis, in the design's order "
                   "(host or host:port; overrides the hardware file)")
    p.add_argument("--hardware", metavar="FILE",
                   help="hardware TOML: per-axis calibration and limits (required for dryve)")
    p.add_argument("--log", metavar="run.csv",
                   help="write commanded and reported positions with timestamps to this CSV "
                   "(streamed to run.csv.partial during the run, also kept after an abort)")
    p.add_argument("--imu", metavar="IMU.txt",
                   help="sim only: also write the log an IMU level on the platform would "
                   "record (MT Manager text export of the set-points' orientation, 100 Hz), "
                   "for pcmkit compare")
    p.add_argument("--wait-each", action="store_true",
                   help="reach every set-point before sending the next (point-to-point)")
    p.add_argument("--max-tracking-error", metavar="E", type=TRACKING_RANGE,
                   help="abort if an axis is farther than E (m or rad) from its set-point, "
                   "checked at every set-point (default per axis: the distance covered at "
                   "max_speed in 0.25 s or 5 %% of the stroke, the smaller; "
                   f"{TRACKING_RANGE.text})")
    p.add_argument("--max-lag", metavar="S", type=LAG_RANGE,
                   help="abort if the run falls more than S seconds behind its plan "
                   f"(default 1; {LAG_RANGE.text})")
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
    except UsageError as exc:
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
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        bare = next((a for a in argv if a.startswith("--") and a.endswith("=--")), None)
        if bare is not None:  # argparse would hand the option an empty list
            raise UsageError(f"{bare[:-3]}: '--' is not a value")
        args = parser.parse_args(["run", *argv])
    except UsageError as exc:
        print(f"{_PROG}: error: {_one_line(str(exc))} (see '{_PROG} run --help')",
              file=sys.stderr)
        return 2
    except SystemExit as exc:  # --help
        return exc.code if isinstance(exc.code, int) else 0
    return cmd_run(args)


class _StandaloneParser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # type: ignore[override]
        raise UsageError(message)


# ---------------------------------------------------------------------------------------------
# checking everything before anything moves
# ---------------------------------------------------------------------------------------------


class _Plan:
    def __init__(self, **kw: Any) -> None:
        self.__dict__.update(kw)


def _prepare(args: argparse.Namespace) -> _Plan:
    import pcmkit
    from pcmkit.hardware import HardwareError, load_hardware

    from ..drivers.base import SafetyError, axis_limits, check_setpoints
    from ..drivers.setpoints import SetPointError, read_setpoints
    from ..drivers.sim import SIM_DEFAULT_ACCELERATION, SIM_DEFAULT_SPEED

    if not str(args.design).strip():
        raise UsageError("DESIGN: empty; give a built-in design name (pcmkit designs) or a TOML "
                         "file path")
    try:
        robot = pcmkit.load_design(args.design)
    except pcmkit.DesignError as exc:
        raise UsageError(str(exc)) from None
    if args.realtime and args.driver != "sim":
        raise UsageError("--realtime: only with --driver sim (a hardware run is always real time)")
    try:
        setpoints = read_setpoints(args.setpoints, robot)
    except SetPointError as exc:
        raise UsageError(str(exc)) from None
    hardware = None
    if args.hardware is not None:
        try:
            hardware = load_hardware(args.hardware)
        except HardwareError as exc:
            raise UsageError(str(exc)) from None
    hosts = None
    if args.hosts is not None:
        hosts = _parse_hosts(args.hosts, robot.n_inputs, robot.name)
        if args.driver != "dryve":
            raise UsageError("--hosts: only with --driver dryve")
    if args.driver == "dryve":
        if hardware is None:
            raise UsageError("--driver dryve needs --hardware FILE (the axes' calibration: "
                             "controller units per metre, zero offset, direction, homing method)")
        try:
            if hosts is not None:
                hardware = hardware.with_hosts(hosts)
            hardware.check_design(robot.design)
        except HardwareError as exc:
            raise UsageError(str(exc)) from None
        missing = [i for i, a in enumerate(hardware.axes) if not a.host]
        if missing:
            raise UsageError(f"no controller address for axis {missing[0] + 1}: give --hosts "
                             f"IP1,...,IP{robot.n_inputs} or host in axes[{missing[0]}] of "
                             f"{hardware.source}")
        from ..drivers.dryve import parse_host

        for i, a in enumerate(hardware.axes):
            try:
                parse_host(str(a.host), a.port)
            except ValueError as exc:
                raise UsageError(f"address of axis {i + 1}: {exc}") from None
    try:
        if args.driver == "dryve":
            axes = axis_limits(robot, hardware)
        else:
            axes = axis_limits(robot, hardware, default_speed=SIM_DEFAULT_SPEED,
                               default_acceleration=SIM_DEFAULT_ACCELERATION)
        check_setpoints(setpoints, axes)
    except HardwareError as exc:
        raise UsageError(str(exc)) from None
    except SafetyError as exc:
        raise UsageError(f"refused: {exc}") from None
    _check_outputs(args)
    pose = None
    if args.imu is not None:
        if args.driver != "sim":
            raise UsageError("--imu: only with --driver sim (record the rig's IMU with its own "
                             "software)")
        from ..io.paths import FileFormatError, read_setpoints_csv

        try:
            pose = read_setpoints_csv(args.setpoints, robot.input_units)
        except FileFormatError as exc:
            raise UsageError(f"--imu needs the platform pose of a 'pcmkit trajectory' set-point "
                             f"file: {exc}") from None
    return _Plan(robot=robot, setpoints=setpoints, hardware=hardware, hosts=hosts, pose=pose)


def _check_outputs(args: argparse.Namespace) -> None:
    """--log and --imu: writable, none of the inputs, not each other (before anything moves)."""
    from .._files import output_problem, same_file
    from ..drivers.base import partial_log_path

    inputs = [("SETPOINTS.csv", args.setpoints), ("--hardware", args.hardware)]
    if Path(args.design).suffix.lower() == ".toml" or Path(args.design).exists():
        inputs.append(("DESIGN", args.design))
    outputs = [("--log", args.log), ("--imu", args.imu)]
    if args.log is not None:
        outputs.append(("--log", str(partial_log_path(args.log))))
    for option, path in outputs:
        if path is None:
            continue
        problem = output_problem(path)
        if problem:
            raise UsageError(f"{option}: {problem}")
        for what, other in inputs:
            if other is not None and same_file(path, other):
                raise UsageError(f"{option}: {path!r} is also the input {what}: refusing to "
                                 "overwrite it")
    if args.log is not None:
        partial = partial_log_path(args.log)
        if partial.exists():
            raise UsageError(f"--log: {str(partial)!r} exists (the log of an interrupted run?): "
                             "rename or delete it")
        if args.imu is not None and same_file(args.log, args.imu):
            raise UsageError(f"--imu: {args.imu!r} is also --log")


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
    from ..drivers.dryve import parse_host

    items = [s.strip() for s in text.split(",")]
    if len(items) != n:
        raise UsageError(f"--hosts: expected {n} addresses (one per axis of {name}), got "
                         f"{len(items)}: {text!r}")
    for k, item in enumerate(items, start=1):
        if not item:
            raise UsageError(f"--hosts: address {k} is empty in {text!r}")
        try:
            parse_host(item)
        except ValueError as exc:
            raise UsageError(f"--hosts: address {k}: {exc}") from None
    return items


# ---------------------------------------------------------------------------------------------
# the run
# ---------------------------------------------------------------------------------------------


def _execute(plan: _Plan, args: argparse.Namespace) -> int:
    from ..drivers import open_driver
    from ..drivers.base import DriverError

    options = {"realtime": True} if args.realtime else {}
    driver = open_driver(args.driver, plan.robot, plan.hardware, **options)
    sp = plan.setpoints
    pace = " in real time" if args.driver == "dryve" or args.realtime else ""
    print(f"{args.driver}: {plan.robot.name}, {sp.n_setpoints} set-points over "
          f"{sp.duration:g} s from {sp.source}{pace}", file=sys.stderr)
    try:
        with stop_signals(), driver:
            driver.enable()
            driver.home(move_to_home=False)
            result = driver.run(sp, log=args.log, wait_each=args.wait_each,
                                max_tracking_error=args.max_tracking_error,
                                max_lag_s=args.max_lag)
    except DriverError as exc:
        print(f"{_PROG}: run aborted: {_one_line(str(exc))}", file=sys.stderr)
        _print_partial(exc.result, args.log)
        return 1
    except KeyboardInterrupt as exc:
        why = str(exc) if isinstance(exc, StopSignal) else "interrupted"
        print(f"{_PROG}: run aborted: {why} (stop sent to all axes)", file=sys.stderr)
        _print_partial(getattr(exc, "run_result", None), args.log)
        return 1
    units = "/".join(sorted(set(driver.units)))
    err = result.max_tracking_error
    err_text = "n/a" if math.isnan(err) else f"{err:.3g} {units}"
    final = ", ".join(f"{x:.6g}" for x in (result.final_position
                                            if result.final_position is not None else []))
    if args.imu is not None:
        _write_imu(plan, args.imu)
    print(f"run complete: {result.n_setpoints} set-points in {result.duration_s:.3g} s "
          f"(plan {result.planned_duration_s:.3g} s, max lag {result.max_lag_s:.3g} s); "
          f"max tracking error {err_text}; final inputs [{final}]"
          + (f"; log: {result.log_path}" if result.log_path else "")
          + (f"; IMU log: {args.imu}" if args.imu else ""))
    return 0


def _print_partial(result: Any, log: str | None) -> None:
    """What an aborted run did: set-points sent, lag, where its log is."""
    from ..drivers.base import partial_log_path

    if result is None:
        if log is not None and partial_log_path(log).exists():
            print(f"  log so far: {partial_log_path(log)}", file=sys.stderr)
        return
    where = ""
    if result.log_path:
        where = f"; log: {result.log_path}"
    elif log is not None and partial_log_path(log).exists():
        where = f"; log so far: {partial_log_path(log)}"
    print(f"  {result.commanded} of {result.n_setpoints} set-points sent, max lag "
          f"{result.max_lag_s:.3g} s{where}", file=sys.stderr)

"""The root of the ``pcmkit`` command line: the parser of every command group and dispatch.

Each command group lives in its own module (:mod:`pcmkit.cli.solve`,
:mod:`pcmkit.cli.analysis`, :mod:`pcmkit.cli.workspace`, :mod:`pcmkit.cli.run`; the GUI's
and reproduce's parsers beside their code) and adds its subcommands with an ``add_*``
function; this module only assembles them and runs the chosen handler.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence

from . import analysis, run, solve, workspace
from .args import PROG, Parser, UsageError, join_negative_values, one_line

__all__ = ["build_parser", "main"]


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``pcmkit`` command line.

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments without the program name; default ``sys.argv[1:]``.

    Returns
    -------
    int
        Exit status: 0 success, 1 a solve did not converge, 2 bad arguments or design file.

    Examples
    --------
    >>> main(["designs"])  # doctest: +ELLIPSIS
    horizontal-delta ...
    0
    >>> main(["fk", "keops-delta", "--inputs", "0.3,0.3"])
    2
    """
    parser = build_parser()
    try:
        args_list = join_negative_values(list(sys.argv[1:] if argv is None else argv))
        args = parser.parse_args(args_list)
        return args.handler(args)
    except UsageError as exc:
        print(f"{PROG}: error: {one_line(str(exc))}", file=sys.stderr)
        return 2
    except SystemExit as exc:  # --help and --version
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # e.g. "pcmkit show keops-delta | head"
        _silence_stdout()
        return 1


def _silence_stdout() -> None:
    """Point stdout at /dev/null so that the interpreter's final flush does not fail."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # stdout without a file descriptor
        pass


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``pcmkit``: every command group's subcommands.

    Returns
    -------
    argparse.ArgumentParser
        Each subcommand's namespace has a ``handler(args) -> int``.

    Examples
    --------
    >>> build_parser().parse_args(["fk", "--inputs", "0.3,0.3,0.3"]).design
    'keops-delta'
    """
    from .. import __version__

    parser = Parser(
        prog=PROG,
        allow_abbrev=False,
        description=(
            "Statics and kinematics of parallel continuum robots. SI units (m, N, N m, Pa, "
            "rad); actuator inputs in the design's units (m, or rad for rotary arms)."
        ),
        epilog="Exit status: 0 success, 1 solve did not converge, 2 bad arguments or design.",
    )
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    sub.required = True

    solve.add_parsers(sub)  # designs, warmup, show, fk, ik, jacobian, ellipsoids
    analysis.add_parsers(sub)  # path, trajectory, compare
    workspace.add_parsers(sub)  # workspace, workspace-plot
    run.add_run_parser(sub)
    # the GUI and reproduce keep their parsers beside their code; imported here, when used
    from ..gui.cli import add_gui_parser
    from ..reproduce import add_reproduce_parser

    add_gui_parser(sub)
    add_reproduce_parser(sub)
    solve.add_rod_parser(sub)
    return parser

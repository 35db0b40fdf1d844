"""``pcmkit gui [DESIGN] [--host 127.0.0.1] [--port 8050]``: serve the web GUI.

Examples
--------
>>> import argparse
>>> from pcmkit.gui.cli import add_gui_parser
>>> sub = argparse.ArgumentParser(prog="pcmkit").add_subparsers(dest="command")
>>> p = add_gui_parser(sub)
>>> args = p.parse_args(["vertical-delta", "--port", "8060"])
>>> args.design, args.host, args.port
('vertical-delta', '127.0.0.1', 8060)
"""

from __future__ import annotations

import argparse
import sys

from .._cliargs import Range

PORT = Range("--port", 1, 65535, integer=True)


def add_gui_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the ``gui`` subcommand; its handler (``args.handler(args)``) returns an exit code."""
    p = subparsers.add_parser(
        "gui", help="web GUI: move the robot (FK/IK), trajectories, IMU comparison",
        description="Serve pcmkit's web GUI (Dash) until Ctrl-C. Needs the gui extra: "
                    "pip install 'pcmkit[gui]'.")
    p.add_argument("design", nargs="?", default="keops-delta",
                   help="built-in design name or TOML file shown first (default keops-delta)")
    p.add_argument("--host", default="127.0.0.1",
                   help="address to listen on (default 127.0.0.1: this machine only)")
    p.add_argument("--port", type=PORT, default=8050, help=f"port, {PORT.text} (default 8050)")
    p.set_defaults(func=gui_command, handler=gui_command)
    return p


def gui_command(args: argparse.Namespace) -> int:
    """Run the GUI server; 0 after Ctrl-C, 2 on a bad design or a missing extra."""
    from .._extras import missing_extra

    if message := missing_extra("pcmkit gui", "dash", "plotly"):
        print(f"pcmkit: error: {message}", file=sys.stderr)
        return 2
    try:
        from .app import create_app
    except ImportError as exc:
        print(f"pcmkit: error: the GUI needs dash and plotly ({exc}); "
              "pip install 'pcmkit[gui]'", file=sys.stderr)
        return 2
    if not 0 < args.port < 65536:
        print(f"pcmkit: error: --port {args.port} is not a port number", file=sys.stderr)
        return 2
    try:
        app = create_app(args.design)
    except (ValueError, OSError) as exc:
        print(f"pcmkit: error: {exc}", file=sys.stderr)
        return 2
    print(f"pcmkit gui: http://{args.host}:{args.port}/ (Ctrl-C to stop)", file=sys.stderr)
    try:
        app.run(host=args.host, port=args.port, debug=False, threaded=True)
    except KeyboardInterrupt:
        pass
    except OSError as exc:
        print(f"pcmkit: error: {exc}", file=sys.stderr)
        return 2
    return 0


def main(argv: list[str] | None = None) -> int:
    """Stand-alone entry (``python -m pcmkit.gui.cli``), for tests and before wiring."""
    parser = argparse.ArgumentParser(prog="pcmkit")
    sub = parser.add_subparsers(dest="command", required=True)
    add_gui_parser(sub)
    args = parser.parse_args(["gui", *(sys.argv[1:] if argv is None else argv)])
    return args.func(args)


if __name__ == "__main__":
    raise SystemExit(main())

"""Command-line interface: ``pcmkit designs | show | fk | ik | trajectory | workspace | run ...``.

The CLI is a thin layer over the Python API: it parses the arguments, calls
:func:`pcmkit.load_design`, :meth:`pcmkit.Robot.forward`, :meth:`pcmkit.Robot.inverse` or
:func:`pcmkit.solve_rod`, and prints the result as a readable report or (``--json``) as exactly
one JSON object on stdout.

Units follow the API: SI throughout (m, N, N m, Pa, rad). Actuator inputs are in the design's
input units (m for linear guides and rod feeds, rad for rotary arms); ``--inputs-deg`` gives
the inputs of a rotary design in degrees instead. Text reports state every unit, and give
angles in degrees and rad.

Exit status
-----------
0
    Success.
1
    A solve did not converge (the reason is printed on stderr in text mode, and is the
    ``message`` of the JSON object in ``--json`` mode).
2
    Bad arguments or a bad design file: one line ``pcmkit: error: ...`` on stderr.

Examples
--------
>>> from pcmkit.cli import main
>>> main(["--version"])  # doctest: +ELLIPSIS
pcmkit ...
0
"""

from __future__ import annotations

from typing import Any

from .args import DEFAULT_DESIGN, VECTOR_BOUNDS, UsageError

__all__ = ["DEFAULT_DESIGN", "VECTOR_BOUNDS", "UsageError", "build_parser", "main"]


def __getattr__(name: str) -> Any:
    # the root imports every command module: loaded on first use, so that
    # ``python -m pcmkit.cli.workspace`` runs a module not imported before
    if name in ("build_parser", "main"):
        from . import root

        value = globals()[name] = getattr(root, name)
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

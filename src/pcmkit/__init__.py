"""pcmkit: statics and kinematics of parallel continuum manipulators.

Quick start
-----------
>>> import pcmkit
>>> robot = pcmkit.load_design("keops-delta")
>>> sol = robot.forward([0.3, 0.3, 0.3], force=[0, 0, 50])
>>> sol.converged
True

The package follows a one-way data flow: a design file -> a validated, immutable
:class:`Design` -> a :class:`Robot` (compiled arrays) -> solvers -> :class:`Solution`.
Every error it raises on purpose is a :class:`PcmkitError`.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from .design import (
    Design,
    DesignError,
    builtin_designs,
    load_design_file,
    save_design,
)
from .errors import PcmkitError
from .solution import RodState, Solution

if TYPE_CHECKING:
    from .robot import Robot
    from .rod.cantilever import RodSolution, solve_rod

# Names whose modules import the compiled kernels (numba): loaded on first use, so that
# commands that solve nothing (pcmkit designs, show, --help) start without numba.
_LAZY = {"Robot": ".robot", "RodSolution": ".rod.cantilever", "solve_rod": ".rod.cantilever"}

__version__ = "0.1.0"

__all__ = [
    "Design",
    "DesignError",
    "PcmkitError",
    "Robot",
    "RodSolution",
    "RodState",
    "Solution",
    "builtin_designs",
    "load_design",
    "load_design_file",
    "save_design",
    "solve_rod",
    "__version__",
]


def __getattr__(name: str) -> Any:
    """Import the solver's names (:class:`Robot`, :func:`solve_rod`) on first use.

    Examples
    --------
    >>> import pcmkit
    >>> pcmkit.Robot.__name__
    'Robot'
    """
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name], __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def load_design(name_or_path, backend: str = "numba", **model_options) -> Robot:
    """Load a built-in design by name, or a TOML design file by path, as a :class:`Robot`.

    Parameters
    ----------
    name_or_path : str or os.PathLike
        A built-in name (see :func:`builtin_designs`) or the path of a TOML design file.
    backend : {"numba", "reference"}
        Compiled kernels (default) or their plain-NumPy reference (slow; for checks).
    **model_options
        Overrides of the design's ``[model]`` table (rod_model, self_weight, segments,
        steps_per_segment).

    Examples
    --------
    >>> import pcmkit
    >>> robot = pcmkit.load_design("keops-delta")
    >>> robot.name
    'keops-delta'
    >>> pcmkit.load_design("keops-delta", steps_per_segment=20).design.model.steps_per_segment
    20
    """
    from .design import read_design
    from .robot import Robot

    design = read_design(name_or_path)
    if model_options:
        design = design.with_options(**model_options)
    return Robot(design, backend=backend)

"""Analyses on top of solutions: sensitivities (Jacobians, compliance, singularities), ...

Also trajectories along paths, workspace maps and the model-vs-IMU comparison:

>>> from pcmkit.analysis import compare_orientation, solve_trajectory, workspace_map
>>> callable(solve_trajectory) and callable(compare_orientation) and callable(workspace_map)
True

``pcmkit.analysis.workspace`` is the module of the workspace search; its map function, once
``pcmkit.analysis.workspace.workspace``, is :func:`~pcmkit.analysis.workspace.workspace_map`
(the old name still works but warns).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .compare import Comparison, ComparisonError, ErrorStats, compare_orientation, simulate_imu
    from .ellipsoids import Ellipsoid, motion_ellipsoids
    from .jacobian import Sensitivities, SingularityMeasures, sensitivities, singularity_measures
    from .trajectory import (
        LimitViolation,
        PointFailure,
        Trajectory,
        check_limits,
        circle,
        line,
        point_to_point,
        solve_trajectory,
        time_scale_for_limits,
        waypoints,
        workspace_centre,
    )
    from .workspace import (
        PAPER_LOAD_CASES,
        STOP_REASONS,
        LoadCase,
        WavefrontOptions,
        axis_range,
        solve_plane,
        summary_table,
        workspace_map,
        workspace_summary,
    )


__all__ = ["Ellipsoid", "Sensitivities", "SingularityMeasures", "motion_ellipsoids",
           "sensitivities", "singularity_measures"]
__all__ += ["Comparison", "ComparisonError", "ErrorStats", "compare_orientation",
            "simulate_imu"]
__all__ += ["LimitViolation", "PointFailure", "Trajectory", "check_limits", "circle", "line",
            "point_to_point", "solve_trajectory", "time_scale_for_limits", "waypoints",
            "workspace_centre"]
__all__ += ["Modes", "modes", "rod_modes"]
__all__ += ["PAPER_LOAD_CASES", "STOP_REASONS", "LoadCase", "WavefrontOptions", "axis_range",
            "solve_plane", "summary_table", "workspace_map", "workspace_summary"]

# Each name's module: the analyses import the compiled kernels (numba), so they load on first
# use and the command-line parser (which imports pcmkit.analysis.cli) starts without numba.
_LAZY = {name: module for module, names in (
    (".compare", ("Comparison", "ComparisonError", "ErrorStats", "compare_orientation",
                  "simulate_imu")),
    (".ellipsoids", ("Ellipsoid", "motion_ellipsoids")),
    (".jacobian", ("Sensitivities", "SingularityMeasures", "sensitivities",
                   "singularity_measures")),
    (".vibration", ("Modes", "modes", "rod_modes")),
    (".trajectory", ("LimitViolation", "PointFailure", "Trajectory", "check_limits", "circle",
                     "line", "point_to_point", "solve_trajectory", "time_scale_for_limits",
                     "waypoints", "workspace_centre")),
    (".workspace", ("PAPER_LOAD_CASES", "STOP_REASONS", "LoadCase", "WavefrontOptions",
                    "axis_range", "solve_plane", "summary_table", "workspace_map",
                    "workspace_summary")),
) for name in names}


_SUBMODULES = ("cli", "compare", "ellipsoids", "jacobian", "trajectory", "vibration",
               "workspace", "workspace_cli")


def __getattr__(name: str) -> Any:
    """Import an analysis name from its module on first use.

    Examples
    --------
    >>> import pcmkit.analysis
    >>> pcmkit.analysis.motion_ellipsoids.__name__
    'motion_ellipsoids'
    """
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name], __name__), name)
        globals()[name] = value
        return value
    if name in _SUBMODULES:  # pcmkit.analysis.workspace etc. after a bare import of the package
        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


"""Compile every numba kernel once so that numba's on-disk cache is warm.

The setup command of the README runs ``pcmkit warmup``; afterwards the first solve in a new
process loads machine code from the cache instead of compiling (seconds -> milliseconds).
"""

from __future__ import annotations

import time


def warmup(verbose: bool = False) -> float:
    """Run one solve of each kind on every built-in design; returns the seconds it took.

    Examples
    --------
    >>> seconds = warmup()
    >>> seconds >= 0
    True
    """
    import numpy as np

    from . import builtin_designs, load_design, solve_rod
    from .analysis.jacobian import sensitivities, singularity_and_linearization

    t0 = time.perf_counter()
    for name in builtin_designs():
        robot = load_design(name)
        home = robot.forward(robot.home_inputs)
        # a short warm chain: the polynomial predictor's kernels
        sol = home
        for k in range(1, 7):
            inputs = robot.home_inputs.copy()
            inputs[0] += 1e-4 * k
            sol = robot.forward(inputs, guess=sol)
        _ = home.max_strain  # rod shapes and stresses
        _ = sensitivities(robot, home).singularity  # the sensitivity and SVD kernels
        if robot.design.principal == "pose":
            ik = robot.inverse(home.position, orientation=home.quaternion, guess=home)
        else:
            ik = robot.inverse(home.position, guess=home)
        if ik.converged:  # the workspace's per-point path (strided SVD inputs)
            singularity_and_linearization(robot, ik)
        if verbose:
            print(f"warmed {name}: home solve converged={home.converged}")
    from .engine import kernels as K

    work = np.empty(K.sv_work_size(3, 3))
    K.sv_extremes(np.eye(3), work)  # the singular-value kernels (C-ordered input only)
    K.sv_all(np.eye(3), work, np.empty(3))
    # the workspace's compiled per-point path (pcmkit.analysis._wavefront), strain limit included
    from .analysis.workspace import LoadCase, WavefrontOptions, solve_plane

    keops = load_design("keops-delta")
    solve_plane(keops, float(keops.home_solution().position[2]), LoadCase("no_load"),
                WavefrontOptions(0.02, max_radius=0.03))
    for model in ("kirchhoff", "cosserat"):
        solve_rod(0.5, radius=1e-3, youngs_modulus=58e9, tip_force=np.array([0.1, 0.0, 0.0]),
                  model=model, steps=10)
    load_design("keops-delta", rod_model="cosserat").forward([0.3, 0.3, 0.3])
    return time.perf_counter() - t0

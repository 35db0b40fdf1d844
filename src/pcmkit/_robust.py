"""What a cold solve does when the plain load ramp fails (docs/model.md section 2.7).

1. Loads in order: the vertical force first (it puts the rods of the built-in designs in
   tension, which stiffens them against what follows), then the lateral force and the
   moment.
2. Forward kinematics past a fold: where the ramp's branch ends at a limit point, the
   platform snaps. The load is raised a little past the last equilibrium, the energy is
   descended in the platform pose from there (:func:`pcmkit._relax.relax_platform`), Newton
   polishes the minimum, and the ramp goes on from it; each snap is reported with its load
   fraction and how far the platform moved.
3. An equilibrium the ramp ends on that is not stable is left along its unstable direction
   by the same descent.
"""

from __future__ import annotations

import math

import numpy as np

from . import solve as _S
from ._fullshoot import ramp_full
from ._relax import relax_platform

__all__ = ["robust_continuation"]

MAX_SNAPS = 8
SNAP_STEP = 1.0 / 32  # of the load path beyond the last equilibrium before the fold
# the ramps around folds go in steps of at most this many continuation steps (0.5 N), so
# that they stay on the stable branch up to its fold instead of leaping to another branch
FINE_STEP = 0.05


def _moved(a, b) -> str:
    dp = float(np.linalg.norm(b.position - a.position))
    angle = math.degrees(_S._rotation_angle(b.rotation, a.rotation))
    return f"{dp * 1e3:.0f} mm and {angle:.0f} deg"


def _stable(robot, res, prob) -> bool | None:
    sol = _S._build_solution(robot, res, prob, res.iterations)
    st = sol.stability
    return None if st is None else bool(st.stable)


def robust_continuation(robot, start_state, start_prob, prob, failed, ws, tol, step_tol,
                        max_iterations, max_steps):
    """Solve ``prob`` after the straight load ramp from ``start_prob`` failed (``failed``).

    Returns (result, Newton iterations, fresh Jacobians, events); the result is ``failed``
    (with the furthest point reached) when nothing worked.
    """
    its = jev = 0
    events: list[str] = []
    path_start, path_state = start_prob, start_state
    lateral = bool(np.any(prob.force[:2] != 0.0) or np.any(prob.moment != 0.0))
    if lateral and prob.force[2] != 0.0:
        leg = _S._Problem(prob.kind, prob.inputs, prob.position, prob.rotation,
                          np.array([0.0, 0.0, prob.force[2]]), np.zeros(3))
        r1, i1 = _S._continuation(robot, start_state, start_prob, leg, ws, tol, step_tol,
                                  max_iterations, max_steps)
        its += i1
        jev += r1.jacobian_evaluations
        if r1.converged:
            r2, i2 = _S._continuation(robot, r1.state, leg, prob, ws, tol, step_tol,
                                      max_iterations, max_steps)
            its += i2
            jev += r2.jacobian_evaluations
            events.append("loads applied in order: the vertical force first, then the "
                          "lateral force and the moment")
            if r2.converged:
                return _finish(robot, r2, prob, ws, tol, step_tol, max_iterations, its, jev,
                               events)
            failed, path_start, path_state = r2, leg, r1.state
    if prob.kind != "forward":
        return failed, its, jev, tuple(events)
    res, i1 = _S._continuation(robot, path_state, path_start, prob, ws, tol, step_tol,
                               max_iterations, 4 * max_steps, FINE_STEP)
    its += i1
    jev += res.jacobian_evaluations
    if res.converged:
        return _finish(robot, res, prob, ws, tol, step_tol, max_iterations, its, jev, events)
    t0 = 0.0  # where the current ramp started, as a fraction of the whole path
    for _ in range(MAX_SNAPS):
        t = t0 + (1.0 - t0) * res.fraction
        t_s = min(1.0, t + SNAP_STEP)
        p_s = prob.interpolate(path_start, (t_s - t0) / (1.0 - t0)) if t_s < 1.0 else prob
        before = res.state
        relaxed, why = relax_platform(robot, before, p_s)
        if relaxed is None:
            # no fold to snap past: the condensed Newton lost its accuracy (rods spanning
            # many bending lengths); the whole multiple-shooting system from here
            p_t = prob.interpolate(path_start, (t - t0) / (1.0 - t0)) if t0 < 1.0 else prob
            full, _ = ramp_full(robot, before, p_t, prob, tol)
            its += full.iterations
            if full.converged:
                events.append(f"the condensed Newton stopped at {t:.3g} of the load: the "
                              "uncondensed multiple-shooting system was solved from there")
                return _finish(robot, full, prob, ws, tol, step_tol, max_iterations, its,
                               jev, events)
            failed.message = (f"{failed.message}; past {t:.3g} of the load the energy descent "
                              f"found no equilibrium ({why}), nor the uncondensed system "
                              f"({full.message})")
            return failed, its, jev, tuple(events)
        r = _S._newton(robot, relaxed, p_s, ws, tol, step_tol, max_iterations)
        its += r.iterations
        jev += r.jacobian_evaluations
        if not r.converged:
            failed.message = (f"{failed.message}; past {t:.3g} of the load the descended "
                              f"state did not converge ({r.message})")
            return failed, its, jev, tuple(events)
        events.append(f"the branch ended at {t:.3g} of the load (a fold): the platform "
                      f"snapped by {_moved(before, r.state)}")
        if t_s >= 1.0:
            return _finish(robot, r, prob, ws, tol, step_tol, max_iterations, its, jev,
                           events)
        res, i2 = _S._continuation(robot, r.state, p_s, prob, ws, tol, step_tol,
                                   max_iterations, 4 * max_steps, FINE_STEP)
        its += i2
        jev += res.jacobian_evaluations
        if res.converged:
            return _finish(robot, res, prob, ws, tol, step_tol, max_iterations, its, jev,
                           events)
        path_start, t0 = p_s, t_s
    failed.message = f"{failed.message}; more than {MAX_SNAPS} folds on the load path"
    return failed, its, jev, tuple(events)


def _finish(robot, res, prob, ws, tol, step_tol, max_iterations, its, jev, events):
    """Leave an unstable end point along its unstable direction (FK), then report."""
    if prob.kind == "forward" and _stable(robot, res, prob) is False:
        relaxed, _ = relax_platform(robot, res.state, prob)
        if relaxed is not None:
            r = _S._newton(robot, relaxed, prob, ws, tol, step_tol, max_iterations)
            its += r.iterations
            jev += r.jacobian_evaluations
            if r.converged and _stable(robot, r, prob):
                events.append("the equilibrium the ramp reached was unstable: the platform "
                              f"moved by {_moved(res.state, r.state)} to a stable one")
                res = r
    if events:
        res.message = "; ".join(events)
    return res, its, jev, tuple(events)

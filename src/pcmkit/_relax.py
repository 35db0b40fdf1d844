"""Energy descent in the platform pose: the equilibrium a load ramp snaps to past a fold.

Where the branch a forward-kinematics load ramp follows ends at a limit point (a fold), the
platform snaps to another equilibrium. This module finds a stable one by descending the
potential energy in the six platform coordinates, with the actuator inputs held
(docs/model.md section 2.7):

1. For a platform pose x, the rods settle with their tips held at the attachment points:
   Newton on the rods' own unknowns z (their tip rows only; the rods are independent).
2. The platform rows of the residual are then the gradient g of the reduced energy V(x),
   and the Schur complement K = D - C A^-1 B of the solver Jacobian its Hessian.
3. A saddle-free Newton step dx = -|K|^-1 g (eigenvalues by absolute value) in a trust
   region, accepted when the energy falls (rods' elastic energy and self-weight, minus the
   work of the dead platform load), so that the descent leaves saddles and maxima along
   their negative curvature and ends at a minimum.

The full Newton solve then polishes the result (docs/model.md section 2.7).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from . import solve as _S
from .solution import SolverState

__all__ = ["relax_platform"]

ROD_TOL = 1e-11        # scaled residual of the rods-held solve
GRADIENT_TOL = 1e-6    # scaled platform residual at which the full Newton takes over
MAX_ITERATIONS = 100  # descent steps before the descent gives up
MAX_RADIUS = 0.1       # m (scaled) platform step
MIN_RADIUS = 1e-9


def _rotations(q: NDArray) -> NDArray:
    q = q / np.linalg.norm(q, axis=1)[:, None]
    w, x, y, z = q.T
    R = np.empty((q.shape[0], 3, 3))
    R[:, 0, 0] = 1 - 2 * (y * y + z * z)
    R[:, 0, 1] = 2 * (x * y - w * z)
    R[:, 0, 2] = 2 * (x * z + w * y)
    R[:, 1, 0] = 2 * (x * y + w * z)
    R[:, 1, 1] = 1 - 2 * (x * x + z * z)
    R[:, 1, 2] = 2 * (y * z - w * x)
    R[:, 2, 0] = 2 * (x * z - w * y)
    R[:, 2, 1] = 2 * (y * z + w * x)
    R[:, 2, 2] = 1 - 2 * (x * x + y * y)
    return R


def potential_energy(robot, st: SolverState, force: NDArray) -> float:
    """Elastic energy of the rods plus their self-weight potential minus the work of the
    dead platform force (trapezoidal rule on the RK4 grid), J.

    Examples
    --------
    >>> import pcmkit
    >>> from pcmkit._relax import potential_energy
    >>> robot = pcmkit.load_design("keops-delta")
    >>> sol = robot.forward(robot.home_inputs)
    >>> bool(potential_energy(robot, sol.state, sol.force) > 0)  # bent rods, no load
    True
    """
    lay = robot.engine.data
    s, Y = _S._rod_arrays(robot, st)[:2]
    V = 0.0
    for i in range(lay.n_rods):
        R = _rotations(Y[i, :, 3:7])
        mb = np.einsum("kji,kj->ki", R, Y[i, :, 10:13])
        e = 0.5 * np.sum(mb * mb * lay.prm[i, 0:3], axis=1)
        if lay.prm[i, 9] > 0.5:
            nb = np.einsum("kji,kj->ki", R, Y[i, :, 7:10])
            e += 0.5 * np.sum(nb * nb * lay.prm[i, 3:6], axis=1)
        e -= Y[i, :, 0:3] @ lay.prm[i, 6:9]
        V += float(np.sum(0.5 * (e[1:] + e[:-1]) * np.diff(s[i])))  # numpy 1.26 has no trapezoid
    d = robot.engine.data
    if not d.has_com:
        return V - float(robot.engine.applied_force(force) @ st.position)
    # the load at the reference point, the platform's weight at its centre of mass
    return (V - float(np.asarray(force, dtype=float) @ st.position)
            - float(d.gravity_force @ (st.position + st.rotation @ d.platform_com)))


def _rods_held(robot, st: SolverState, prob, ws, max_iterations: int = 40):
    """Newton on the rods' unknowns with the platform pose and inputs held.

    Returns (state, evaluation with a fresh exact Jacobian at it) or (None, None)."""
    lay = robot.engine.data
    Nz = lay.n_z
    u = _S._column_units(robot)[:Nz]
    full = np.zeros(Nz + 6 + robot.n_inputs)
    for _ in range(max_iterations):
        ev = _S._evaluate(robot, st, prob, ws, jac=True)
        if ev is None:
            return None, None
        rlin, _, _, dpos, dlength = ev
        norm = _rod_norm(ws.res, ws.defects, Nz)
        if not np.isfinite(norm):
            return None, None
        if norm < ROD_TOL:
            return st, ev
        try:
            ds = np.linalg.solve(ws.J[:Nz, :Nz] * u, -rlin[:Nz])
        except np.linalg.LinAlgError:
            return None, None
        full[:] = 0.0
        full[:Nz] = ds * u
        alpha = 1.0
        while True:
            trial = _S._apply(robot, st, full, alpha, "forward", ws, dpos, dlength)
            evt = _S._evaluate(robot, trial, prob, ws, jac=False, trial=True)
            if evt is not None:
                nt = _rod_norm(ws.res_t, ws.defects_t, Nz)
                if nt < (1.0 - 1e-4 * alpha) * norm or nt < ROD_TOL:
                    break
            alpha *= 0.5
            if alpha < 1e-4:
                return None, None
        st = trial
    return None, None


def _rod_norm(res: NDArray, defects: NDArray, Nz: int) -> float:
    r = float(np.max(np.abs(res[:Nz]))) if Nz else 0.0
    if defects.size:
        r = max(r, float(np.max(np.abs(defects))))
    return r


def _reduced(robot, ws) -> tuple[NDArray, NDArray, NDArray]:
    """(K, A, B): the reduced Hessian in the scaled platform columns, and its blocks."""
    lay = robot.engine.data
    Nz = lay.n_z
    u = _S._column_units(robot)
    uz, ux = u[:Nz], u[Nz:Nz + 6]
    A = ws.J[:Nz, :Nz] * uz
    B = ws.J[:Nz, Nz:Nz + 6] * ux
    C = ws.J[Nz:, :Nz] * uz
    D = ws.J[Nz:, Nz:Nz + 6] * ux
    K = D - C @ np.linalg.solve(A, B)
    return 0.5 * (K + K.T), A, B


def relax_platform(robot, st: SolverState, prob) -> tuple[SolverState | None, str]:
    """Descend the energy in the platform pose from ``st`` under ``prob``'s load (FK).

    Parameters
    ----------
    robot : pcmkit.Robot
    st : SolverState
        The start (the last equilibrium before a fold, typically).
    prob : pcmkit.solve._Problem
        A forward problem (inputs and load held).

    Returns
    -------
    state : SolverState or None
        Near a local minimum (platform residual below GRADIENT_TOL, reduced Hessian
        positive definite), for the full Newton solve to polish; None if the descent failed.
    message : str
        What happened.

    Examples
    --------
    >>> import numpy as np, pcmkit
    >>> from pcmkit._relax import relax_platform
    >>> from pcmkit.solve import _Problem
    >>> robot = pcmkit.load_design("keops-delta")
    >>> home = robot.forward(robot.home_inputs)
    >>> prob = _Problem("forward", robot.home_inputs, None, None, np.zeros(3), np.zeros(3))
    >>> st, msg = relax_platform(robot, home.state, prob)   # already a minimum
    >>> st is not None
    True
    """
    lay = robot.engine.data
    Nz = lay.n_z
    u = _S._column_units(robot)
    ux = u[Nz:Nz + 6]
    ws = _S._Workspace(robot)
    state, ev = _rods_held(robot, st.copy(), prob, ws)
    if state is None:
        return None, "the rods found no equilibrium with the platform held at the start"
    V = potential_energy(robot, state, prob.force)
    turned = np.zeros(3)  # platform rotation so far, for the work of a dead moment
    radius = 0.02
    for _ in range(MAX_ITERATIONS):
        g = ev[0][Nz:].copy()
        try:
            K, A, B = _reduced(robot, ws)
            w, Q = np.linalg.eigh(K)
        except np.linalg.LinAlgError:
            return None, "the rods' Jacobian became singular during the descent"
        gn = float(np.max(np.abs(g)))
        if gn < GRADIENT_TOL and w[0] > 0:
            state.lin = None  # linearisation and predictor history belong to the start
            state.prev = None
            return state, "descended to a minimum"
        wa = np.maximum(np.abs(w), 1e-12 * float(np.max(np.abs(w))))
        dx = -Q @ ((Q.T @ g) / wa)
        nd = float(np.linalg.norm(dx))
        dz = -np.linalg.solve(A, B @ dx)  # the rods' first-order response to the step
        base, ev_base = state, ev
        while True:
            f = min(1.0, radius / nd) if nd > 0 else 1.0
            step = f * dx
            full = np.zeros(Nz + 6 + robot.n_inputs)
            full[:Nz] = f * dz * u[:Nz]
            full[Nz:Nz + 6] = step * ux
            trial = _S._apply(robot, base, full, 1.0, "forward", ws, ev_base[3], ev_base[4])
            t_state, t_ev = _rods_held(robot, trial, prob, ws)
            if t_state is not None:
                t_turned = turned + step[3:6] * ux[3:6]
                V2 = potential_energy(robot, t_state, prob.force) - prob.moment @ t_turned
                V1 = V - prob.moment @ turned
                pred = float(g @ step + 0.5 * step @ K @ step)
                if V2 <= V1 + 1e-4 * min(pred, 0.0) or (gn < 1e-3 and V2 <= V1 + 1e-12):
                    if f == 1.0 or abs(V2 - V1) >= 0.75 * abs(pred):
                        radius = min(MAX_RADIUS, 2.0 * radius)
                    state, ev, V, turned = t_state, t_ev, V2 + prob.moment @ t_turned, \
                        t_turned
                    break
            radius *= 0.5
            if radius < MIN_RADIUS:
                return None, "the energy descent stalled"
            # the rods-held solve overwrote the workspace: linearise at the base again
            ev_base = _S._evaluate(robot, base, prob, ws, jac=True)
            if ev_base is None:
                return None, "the energy descent left the rods' domain"
            K, A, B = _reduced(robot, ws)
            dz = -np.linalg.solve(A, B @ dx)
    return None, f"no minimum within {MAX_ITERATIONS} descent steps"

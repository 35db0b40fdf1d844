"""Forward kinematics by Newton on the whole multiple-shooting system (no condensation).

The solver's Newton condenses each rod's interior nodes into its base unknowns, which makes
its linear system the single-shooting Jacobian: for a rod spanning many bending lengths
sqrt(EI / T) (thin rods in tension: 0.5 mm Nitinol at 50 N, about 38 of them over 0.7 m)
its condition number grows like exp(L / sqrt(EI / T)) and passes 1e13, and Newton stalls.
Here the interior nodes stay unknowns: the system is block-bidiagonal per rod (the segment
maps and the continuity defects), well conditioned when each segment spans a few bending
lengths, and is factorised as a whole with partial pivoting (docs/model.md section 2.8).
It is slower than the condensed Newton (one dense LU of 12 S N + 6 rows), so the solver
uses it only where that one fails.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

from . import solve as _S
from .rod import reference as _R
from .rotations import matrix_from_rotation_vector

__all__ = ["newton_full", "ramp_full"]


class _System:
    """Index bookkeeping of the uncondensed FK system (unknowns and rows alike)."""

    def __init__(self, robot) -> None:
        lay = robot.engine.data
        self.N, self.S = lay.n_rods, lay.n_segments
        self.rod_off = np.zeros(self.N + 1, dtype=np.int64)
        for i in range(self.N):
            self.rod_off[i + 1] = self.rod_off[i] + int(lay.nz[i]) + 12 * (self.S - 1)
        self.n = int(self.rod_off[-1]) + 6
        # scaled units of a node perturbation and a defect: m, rad * Ls, N, N m / Ls
        Ls = lay.Ls
        self.scale = np.concatenate([np.ones(3), Ls * np.ones(3), np.ones(3), np.ones(3) / Ls])


def _assemble(robot, st, prob, ws, sysm: _System):
    """(A, b, merit) of the scaled uncondensed system at ``st`` (A dx = b), or None."""
    lay = robot.engine.data
    ev = _S._evaluate(robot, st, prob, ws, jac=True, exact=True)
    if ev is None:
        return None
    N, S, n = sysm.N, sysm.S, sysm.n
    Ls = lay.Ls
    sc = sysm.scale
    A = np.zeros((n, n))
    b = np.zeros(n)
    Nz = lay.n_z
    units = _S._column_units(robot)
    ux = units[Nz:Nz + 6]
    pb = n - 6  # platform unknowns and balance rows
    for i in range(N):
        o, nzi, zo = int(sysm.rod_off[i]), int(lay.nz[i]), int(lay.z_off[i])
        colz = np.zeros((12, nzi))
        colz[6:9, 0:3] = np.eye(3)
        colz[9:12, 3:] = lay.Bm[i][:, :nzi - 3]
        colz_s = colz * units[zo:zo + nzi][None, :]   # SI node perturbation per scaled z

        def node_cols(k, o=o, nzi=nzi, colz_s=colz_s):
            """(column slice start, SI-per-scaled map) of node k's perturbation."""
            if k == 0:
                return o, colz_s
            return o + nzi + 12 * (k - 1), np.diag(1.0 / sc)

        for k in range(S - 1):
            row = o + nzi + 12 * k
            c0, M0 = node_cols(k)
            Phi = ws.Phi[i, k, :, :12]
            A[row:row + 12, c0:c0 + M0.shape[1]] = (sc[:, None] * Phi) @ M0
            c1, M1 = node_cols(k + 1)
            A[row:row + 12, c1:c1 + 12] -= np.eye(12)
            b[row:row + 12] = -ws.defects[i, k]
        tip = ws.tips[i]
        r, D, E = _R.tip_rows(tip, st.position, st.rotation, lay.attach[i], lay.attach_R[i],
                              int(lay.joint[i]), int(lay.reduced[i]), Ls)
        cl, Ml = node_cols(S - 1)
        T = ws.Phi[i, S - 1, :, :12] @ Ml  # tip perturbation per scaled last-node unknown
        A[o:o + nzi, cl:cl + Ml.shape[1]] = D @ T
        A[o:o + nzi, pb:pb + 6] = E * ux[None, :]
        b[o:o + nzi] = -r
        nvec, arm = tip[7:10], tip[0:3] - st.position
        Q = np.zeros((6, 12))
        Q[0:3, 6:9] = np.eye(3)
        Q[3:6, 0:3] = -_R.hat(nvec) / Ls
        Q[3:6, 6:9] = _R.hat(arm) / Ls
        Q[3:6, 9:12] = np.eye(3) / Ls
        A[pb:pb + 6, cl:cl + Ml.shape[1]] += Q @ T
        A[pb + 3:pb + 6, pb:pb + 3] += _R.hat(nvec) / Ls
    b[pb:] = -ws.res[Nz:]
    return A, b, float(ev[2]), ev


def _update(robot, st, dx: NDArray, alpha: float, sysm: _System):
    """The state st + alpha * dx (scaled unknowns of the uncondensed system)."""
    lay = robot.engine.data
    new = st.copy()
    units = _S._column_units(robot)
    S = sysm.S
    for i in range(sysm.N):
        o, nzi, zo = int(sysm.rod_off[i]), int(lay.nz[i]), int(lay.z_off[i])
        dz = alpha * dx[o:o + nzi] * units[zo:zo + nzi]
        new.nodes[i, 0, 7:10] += dz[0:3]
        new.nodes[i, 0, 10:13] += lay.Bm[i][:, :nzi - 3] @ dz[3:]
        if S == 1:
            continue
        xi = (alpha * dx[o + nzi:o + nzi + 12 * (S - 1)]).reshape(S - 1, 12) / sysm.scale
        nd = new.nodes[i, 1:]
        nd[:, 0:3] += xi[:, 0:3]
        nd[:, 7:10] += xi[:, 6:9]
        nd[:, 10:13] += xi[:, 9:12]
        # q <- q (x) exp(dtheta / 2), all nodes of the rod at once
        th = np.linalg.norm(xi[:, 3:6], axis=1)
        half = 0.5 * th
        k = np.where(th > 1e-12, np.sin(half) / np.where(th > 1e-12, th, 1.0), 0.5)
        e0, ev = np.cos(half), xi[:, 3:6] * k[:, None]
        q0, qv = nd[:, 3].copy(), nd[:, 4:7].copy()
        nd[:, 3] = q0 * e0 - np.sum(qv * ev, axis=1)
        cr = np.empty_like(qv)  # qv x ev, without np.cross's per-call overhead
        cr[:, 0] = qv[:, 1] * ev[:, 2] - qv[:, 2] * ev[:, 1]
        cr[:, 1] = qv[:, 2] * ev[:, 0] - qv[:, 0] * ev[:, 2]
        cr[:, 2] = qv[:, 0] * ev[:, 1] - qv[:, 1] * ev[:, 0]
        nd[:, 4:7] = q0[:, None] * ev + e0[:, None] * qv + cr
        nd[:, 3:7] /= np.linalg.norm(nd[:, 3:7], axis=1)[:, None]
    pb = sysm.n - 6
    ux = units[lay.n_z:lay.n_z + 6]
    new.position = st.position + alpha * dx[pb:pb + 3] * ux[0:3]
    new.rotation = matrix_from_rotation_vector(alpha * dx[pb + 3:pb + 6] * ux[3:6]) @ st.rotation
    new.lin = None
    new.prev = None
    return new


def newton_full(robot, st, prob, tol: float = _S.DEFAULT_TOL, max_iterations: int = 40):
    """Newton with line search on the uncondensed FK system from ``st`` (a SolverState).

    Returns a ``pcmkit.solve._NewtonResult``; converged when the scaled residual (tip rows,
    defects and balance, max-norm) is below ``tol``.

    Examples
    --------
    >>> import pcmkit
    >>> from pcmkit._fullshoot import newton_full
    >>> from pcmkit.solve import _problem_of
    >>> robot = pcmkit.load_design("keops-delta")
    >>> home = robot.home_solution()
    >>> newton_full(robot, home.state, _problem_of(home, "forward", robot)).converged
    True
    """
    sysm = _System(robot)
    ws = _S._Workspace(robot)
    it = 0
    njev = 0
    norm = np.inf
    while True:
        out = _assemble(robot, st, prob, ws, sysm)
        if out is None:
            return _S._NewtonResult(st, False, "not_finite", "a rod length became "
                                    "non-positive", it, np.inf, njev)
        A, b, merit, ev = out
        njev += 1
        norm = float(np.max(np.abs(b)))
        if not np.isfinite(norm):
            return _S._NewtonResult(st, False, "not_finite", "the residual is not finite",
                                    it, norm, njev)
        if norm < tol:
            return _S._NewtonResult(st, True, "converged", "converged", it, norm, njev,
                                    ws.tips.copy())
        if it >= max_iterations:
            return _S._NewtonResult(st, False, "max_iterations", f"no convergence in "
                                    f"{max_iterations} iterations (residual {norm:.3g})",
                                    it, norm, njev)
        try:
            dx = scipy.linalg.lu_solve(scipy.linalg.lu_factor(A, check_finite=False), b,
                                       check_finite=False)
        except (ValueError, np.linalg.LinAlgError):
            return _S._NewtonResult(st, False, "singular_jacobian", "the uncondensed "
                                    "Jacobian is singular", it, norm, njev)
        if not np.all(np.isfinite(dx)):
            return _S._NewtonResult(st, False, "singular_jacobian", "the uncondensed "
                                    "Jacobian is singular", it, norm, njev)
        rot = float(np.linalg.norm(dx[-3:] / robot.engine.data.Ls))
        alpha = min(1.0, _S.MAX_ROTATION_STEP / rot) if rot > 0 else 1.0
        while True:
            trial = _update(robot, st, dx, alpha, sysm)
            evt = _S._evaluate(robot, trial, prob, ws, jac=False, trial=True)
            if evt is not None and np.isfinite(evt[2]) and (
                    evt[2] <= (1 - 1e-4 * alpha) * merit or evt[1] < tol):
                break
            alpha *= 0.5
            if alpha < 1e-3:  # a step this short is no Newton step: give up, the ramp halves
                return _S._NewtonResult(st, False, "line_search_failed", "no decrease along "
                                        f"the Newton step (residual {norm:.3g})", it, norm,
                                        njev)
        st = trial
        it += 1


#: Newton iterations one uncondensed ramp may spend (each a dense LU and a line search):
#: where no equilibrium is within reach, it gives up within this bound
RAMP_ITERATIONS = 200


def ramp_full(robot, state, start, target, tol: float = _S.DEFAULT_TOL,
              min_step: float = 1.0 / 1024, max_total: int = RAMP_ITERATIONS):
    """Follow the straight path from ``start`` to ``target`` with :func:`newton_full` steps
    (halved on failure, doubled after an easy one), within ``max_total`` Newton iterations.
    Returns (result, fraction reached)."""
    t, dt = 0.0, 1.0 / 8
    last = None
    its = 0
    while t < 1.0 and its < max_total:
        t1 = min(1.0, t + dt)
        prob = target.interpolate(start, t1)
        r = newton_full(robot, state, prob, tol if t1 == 1.0 else _S.CONTINUATION_TOL,
                        min(25, max(1, max_total - its)))
        its += r.iterations
        if r.converged:
            state, t, last = r.state, t1, r
            if r.iterations <= 4:
                dt = min(2 * dt, 0.25)
        else:
            dt *= 0.5
            if dt < min_step:
                break
    if last is not None and t >= 1.0:
        last.iterations = its
        return last, 1.0
    return _S._NewtonResult(state, False, "continuation_failed", f"the uncondensed ramp "
                            f"stopped at {t:.3g} of the way", its, np.inf, fraction=t), t

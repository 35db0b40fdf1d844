"""Compiled per-point steps of the workspace wavefront (plain arrays in and out).

The wavefront (:mod:`pcmkit.analysis.workspace`) solves the IK of every grid point warm
started from an accepted neighbour and evaluates the singularity measures there. Its
reference path composes these steps from Python (``robot.inverse``, ``_assess``, the NumPy
or compiled kernels one by one); with the numba backend the two steps below do the same
in two calls per point:

* :func:`predict_start`: the start of a point's Newton solve, the parent's state moved
  along the tangent of the IK solution manifold;
* :func:`point_measures`: at a converged point, the exact Jacobian, the sensitivities'
  linear algebra, the singularity measures, the IK linearisation and tangent handed to the
  neighbours, the solution summary and the rod strains.

Both are compositions of the kernels in :mod:`pcmkit.rod._kernels` (same arithmetic, in
one compiled call). tests/workspace/test_compiled_path.py keeps this path and the
reference path in agreement.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from . import _kernels as K
from ._kernels import _JIT

# point_measures' status
PM_OK = 0
PM_FK_SINGULAR = 1      # the FK solver Jacobian is singular (sensitivities raise)
PM_TP_SINGULAR = 2      # d(principal pose)/d(inputs) is singular (sensitivities raise)
PM_IK_SINGULAR = 3      # the IK solver Jacobian's LU is numerically singular
PM_BAD_LENGTH = 4       # a rod length is not positive

# point_measures' scalar outputs
(SC_PARASITIC, SC_TILT, SC_FK_SIGN, SC_IK_SIGN, SC_FK_MIN, SC_FK_COND, SC_IK_MIN, SC_IK_COND,
 SC_JT_COND) = range(9)
N_SCALARS = 9


@njit(**_JIT)
def predict_start(base_nodes, base_R, base_inputs, T, d, Phi, dpos, dlength, rod_input, Bm,
                  nz, z_off, Ls, zero_defects, nodes, R, inputs, full, dbase, dlen):
    """The predicted start of a warm solve: the parent's state ``base`` + T d.

    T : (nfull, 3) tangent of the IK solution over the full column layout (SI) at the
    parent, d : (3,) the step of the platform position. The interior nodes follow the
    parent's segment maps ``Phi`` (robot_update with zero defects), the platform rotation
    is rotated by the rotation part (exp(hat(w)) R), the inputs are moved; as
    ``pcmkit.solve._apply`` with alpha = 1. nodes, R, inputs (out); full, dbase, dlen:
    scratch of sizes nfull, (N, 3), N.
    """
    nfull = T.shape[0]
    n_inputs = inputs.shape[0]
    nr = nfull - n_inputs
    Nz = nr - 6
    for a in range(nfull):
        full[a] = T[a, 0] * d[0] + T[a, 1] * d[1] + T[a, 2] * d[2]
    nodes[:, :, :] = base_nodes
    for i in range(nodes.shape[0]):
        dr = full[nr + rod_input[i]]
        for a in range(3):
            dbase[i, a] = dpos[i, a] * dr
        dlen[i] = dlength[i] * dr
    K.robot_update(nodes, Phi, zero_defects, full[:Nz], dbase, dlen, Bm, nz, z_off, Ls, 1.0)
    K._rotation_step(full[Nz + 3:Nz + 6], base_R, R)
    for j in range(n_inputs):
        inputs[j] = base_inputs[j] + full[nr + j]


@njit(**_JIT)
def _lu_sign(LU, piv):
    """Sign of det from an LU (0 if a pivot is zero)."""
    s = 1.0
    for a in range(LU.shape[0]):
        v = LU[a, a]
        if v == 0.0:
            return 0
        if v < 0.0:
            s = -s
        if piv[a] != a:
            s = -s
    return 1 if s > 0 else -1


@njit(**_JIT)
def _nanmax_rows(X, out):
    """out[i] = max(X[i]) with NaN propagation (np.max(X, axis=1))."""
    for i in range(X.shape[0]):
        m = X[i, 0]
        for j in range(1, X.shape[1]):
            v = X[i, j]
            if v != v or v > m:
                m = v
            if m != m:
                break
        out[i] = m


@njit(**_JIT)
def point_measures(
    nodes, p_plat, R_plat, inputs, tips,
    kind, rod_input, origin, direction, normal, arm, rod_length, base_q, nsteps, prm, Bm, nz,
    z_off, joint, reduced, attach, attach_R, force, moment, Ls,
    units, icol, u_fk, u_pose, k_principal, outer_radius, section, stresses, jt_from_tangent,
    R_out, q, joint_tilt, Phi, Ai, piv_ik, T, svT, max_strain, max_stress, dpos, dlength,
    J, LU_fk, piv_fk, P, Tinv, Kst, dq, dpar, Js, Y, strain, curvature, stress, res, defects,
    tips2, work, ds, rhs, scalars,
):
    """Everything the wavefront keeps of a converged IK point, in one call.

    In order: the solution summary (orthonormalised rotation into ``R_out`` and written back
    to ``R_plat``, quaternion, joint tilts, parasitic angle and tilt), the exact Jacobian
    (robot_linearize, MODE_FRESH, at the state with the orthonormalised rotation, as
    ``pcmkit.analysis.jacobian._linearize``), the scaled Jacobian Js, the extreme singular
    values of the FK and IK solver Jacobians (``sv_extremes``), the LU of the IK solver
    Jacobian (Ai, piv_ik) and its determinant sign, the tangent T = d(full step)/d(position)
    (-A^-1 dg/dp, SI, the position rows the identity), J_T and its singular values
    (``sv_all``; with ``jt_from_tangent``, for 3 inputs and 3 principal coordinates, J_T is
    the inverse of T's input rows, the other parametrisation of the same manifold, without
    an FK solve; otherwise from ``sensitivity_solve``, which also gives the FK determinant
    sign), and the largest strain (and, if ``stresses``, stress) of every rod from the rod
    states. Returns a PM_* status; the scalars are written in the SC_* order. Arguments:
    the state and the rod tips, the layout and constants, the outputs kept by the caller
    (R_out ... dlength), then scratch (J ... scalars; the scalars are read after the call).
    """
    N = nodes.shape[0]
    S = nodes.shape[1]
    nr = J.shape[0]
    n = J.shape[1] - nr
    Nz = nr - 6
    nc = icol.shape[0]
    par, tilt = K.solution_summary(R_plat, tips, attach_R, R_out, q, joint_tilt)
    R_plat[:, :] = R_out
    scalars[SC_PARASITIC] = par
    scalars[SC_TILT] = tilt
    pos = np.empty((N, 3))
    length = np.empty(N)
    # the exact evaluation (base frames set from the inputs: the values the solver's own
    # evaluations left in the converged nodes)
    ok, _ = K._eval_into(nodes, inputs, p_plat, R_plat, K.MODE_FRESH, kind, rod_input, origin,
                         direction, normal, arm, rod_length, base_q, nsteps, nsteps, prm, Bm,
                         nz, z_off, joint, reduced, attach, attach_R, force, moment, Ls, n, S,
                         res, defects, J, Phi, tips2, pos, dpos, length, dlength, np.empty(2))
    if not ok:
        return PM_BAD_LENGTH
    seg = length / S
    for a in range(nr):
        for b in range(nr + n):
            Js[a, b] = J[a, b] * units[b]
    smax, smin = K.sv_extremes(Js[:, :nr], work)
    scalars[SC_FK_MIN] = smin
    scalars[SC_FK_COND] = smax / smin if smin > 0 else np.inf
    for a in range(nr):
        for b in range(nc):
            Ai[a, b] = Js[a, icol[b]]
    smax, smin = K.sv_extremes(Ai, work)
    scalars[SC_IK_MIN] = smin
    scalars[SC_IK_COND] = smax / smin if smin > 0 else np.inf
    regular = K.lu_factor(Ai, piv_ik)  # in place: Ai becomes the LU
    if regular:
        T[:, :] = 0.0
        for a in range(3):
            for b in range(nr):
                rhs[b] = -J[b, Nz + a]
            K.lu_solve(Ai, piv_ik, rhs, ds)
            for b in range(nc):
                T[icol[b], a] = ds[b] * units[icol[b]]
            T[Nz + a, a] = 1.0
    # J_T: with as many inputs as principal coordinates (3), the inverse of the tangent's
    # input rows d(inputs)/d(position) (the same manifold); else from the FK solve
    JT = P[:3, :n]
    if not (jt_from_tangent and regular and K._small_inverse(T[nr:nr + n, :], JT)):
        st = K.sensitivity_solve(J, u_fk, u_pose, Ls, k_principal, q, LU_fk, piv_fk, P, Tinv,
                                 Kst, dq, dpar)
        if st == 1:
            return PM_FK_SINGULAR
        if st == 2:
            return PM_TP_SINGULAR
        scalars[SC_FK_SIGN] = _lu_sign(LU_fk, piv_fk)
    else:
        scalars[SC_FK_SIGN] = 0.0  # not computed
    K.sv_all(JT, work, svT)
    lo = svT[svT.shape[0] - 1]
    scalars[SC_JT_COND] = svT[0] / lo if lo > 0 else np.inf
    # rod strains (and stresses) from the states, as pcmkit.analysis.workspace._max_strain
    K.rod_shapes(nodes, seg, nsteps, prm, outer_radius, Y, strain, curvature)
    _nanmax_rows(strain, max_strain)
    if stresses:
        K.rod_stresses(Y, section, stress)
        _nanmax_rows(stress, max_stress)
    if not regular:
        return PM_IK_SINGULAR
    scalars[SC_IK_SIGN] = _lu_sign(Ai, piv_ik)
    return PM_OK

"""The compiled workspace wavefront (plain arrays in and out).

The wavefront (:mod:`pcmkit.analysis.workspace`) solves the IK of every grid point warm
started from an accepted neighbour and evaluates the singularity measures there. Its
reference path composes these steps from Python (``robot.inverse``, ``_assess``, the NumPy
or compiled kernels one by one, the breadth-first walk in Python); with the numba backend
:func:`plane_wavefront` runs the whole plane after its seed in one call, with per point:

* :func:`predict_start`: the start of a point's Newton solve, the parent's state moved
  along the tangent of the IK solution manifold;
* ``kernels.newton_solve`` from there, with a fresh Jacobian at the start;
* :func:`point_measures`: at a converged point, the exact Jacobian, the sensitivities'
  linear algebra, the singularity measures, the tangent and segment maps handed to the
  neighbours, the solution summary and the rod strains;
* the stop checks of the reference path, in its order.

All are compositions of the kernels in :mod:`pcmkit.engine.kernels` (same arithmetic).
tests/workspace/test_compiled_path.py keeps this path and the reference path in
agreement.
"""

from __future__ import annotations

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

from ..engine import kernels as K
from ..engine.kernels._base import _JIT

# point_measures' status
PM_OK = 0
PM_FK_SINGULAR = 1      # the FK solver Jacobian is singular (sensitivities raise)
PM_TP_SINGULAR = 2      # d(principal pose)/d(inputs) is singular (sensitivities raise)
PM_IK_SINGULAR = 3      # the IK solver Jacobian's LU is numerically singular
PM_BAD_LENGTH = 4       # a rod length is not positive

# point_measures' scalar outputs
(SC_PARASITIC, SC_TILT, SC_FK_SIGN, SC_IK_SIGN, SC_FK_MIN, SC_FK_COND, SC_IK_MIN, SC_IK_COND,
 SC_JT_COND, SC_K_MIN) = range(10)
N_SCALARS = 10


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
def reduced_eigenvalues(J, nz, z_off, Ls, w):
    """Eigenvalues (ascending, into ``w``) of the reduced stiffness K_red = D - C A^-1 B of
    the exact Jacobian J, in scaled coordinates (rotations times Ls, N/m), as
    ``pcmkit.analysis.stability.reduced_eigenvalues``.

    The rods' block A is block diagonal (a rod's tip rows depend on its own unknowns and
    the platform pose only), so each rod's block is factorised on its own. Returns False
    (w NaN) if one is singular.
    """
    Nz = J.shape[0] - 6
    Kr = np.empty((6, 6))
    for a in range(6):
        for b in range(6):
            Kr[a, b] = J[Nz + a, Nz + b]
    for i in range(nz.shape[0]):
        m = nz[i]
        o = z_off[i]
        Ai = np.empty((m, m))
        for a in range(m):
            for b in range(m):
                Ai[a, b] = J[o + a, o + b]
        piv = np.empty(m, dtype=np.int64)
        if not K.lu_factor(Ai, piv):
            for a in range(6):
                w[a] = np.nan
            return False
        col = np.empty(m)
        x = np.empty(m)
        for b in range(6):
            for a in range(m):
                col[a] = J[o + a, Nz + b]
            K.lu_solve(Ai, piv, col, x)
            for a in range(6):
                acc = 0.0
                for c in range(m):
                    acc += J[Nz + a, o + c] * x[c]
                Kr[a, b] -= acc
    # the balance's moment rows are divided by Ls; rotations scaled by Ls
    Ks = np.empty((6, 6))
    for a in range(6):
        for b in range(6):
            ua = Ls if a >= 3 else 1.0
            ub = Ls if b >= 3 else 1.0
            Ks[a, b] = 0.5 * (Kr[a, b] * ua + Kr[b, a] * ub) / (ua * ub)
    for a in range(6):
        for b in range(6):
            if not np.isfinite(Ks[a, b]):
                for c in range(6):
                    w[c] = np.nan
                return False
    symmetric_eigenvalues(Ks, w)
    return True


@njit(**_JIT)
def symmetric_eigenvalues(M, w):
    """Eigenvalues of the symmetric matrix M (not modified), ascending, into w: cyclic
    Jacobi rotations (small matrices; accurate to rounding relative to the largest)."""
    n = M.shape[0]
    A = M.copy()
    for _ in range(64):
        off = 0.0
        tot = 0.0
        for p in range(n):
            for q in range(n):
                v = A[p, q] * A[p, q]
                tot += v
                if p != q:
                    off += v
        if not off > 1e-32 * tot:  # (NaN: stop)
            break
        for p in range(n - 1):
            for q in range(p + 1, n):
                apq = A[p, q]
                if apq == 0.0:
                    continue
                theta = (A[q, q] - A[p, p]) / (2.0 * apq)
                t = 1.0 / (abs(theta) + np.sqrt(theta * theta + 1.0))
                if theta < 0.0:
                    t = -t
                c = 1.0 / np.sqrt(t * t + 1.0)
                sn = t * c
                for k in range(n):
                    akp, akq = A[k, p], A[k, q]
                    A[k, p] = c * akp - sn * akq
                    A[k, q] = sn * akp + c * akq
                for k in range(n):
                    apk, aqk = A[p, k], A[q, k]
                    A[p, k] = c * apk - sn * aqk
                    A[q, k] = sn * apk + c * aqk
    for i in range(n):
        w[i] = A[i, i]
    w.sort()


@njit(**_JIT)
def stiffness_from_transition(Phi, y_a, y_b, S):
    """The 12 x 12 symmetric stiffness of a segment in its two end poses from its transition
    matrix, into S; as ``pcmkit.rod.stability.stiffness_from_transition`` (same formulas).
    Returns False if the segment's d(end pose)/d(start wrench) is singular."""
    Fqw = np.empty((6, 6))
    Fqq = np.empty((6, 6))
    Fwq = np.empty((6, 6))
    Fww = np.empty((6, 6))
    for a in range(6):
        for b in range(6):
            Fqq[a, b] = Phi[a, b]
            Fqw[a, b] = Phi[a, 6 + b]
            Fwq[a, b] = Phi[6 + a, b]
            Fww[a, b] = Phi[6 + a, 6 + b]
    Ai = np.empty((6, 6))
    if not K._small_inverse(Fqw, Ai):
        return False
    Ra = np.empty((3, 3))
    Rb = np.empty((3, 3))
    K.quat_to_rot(y_a[3:7], Ra)
    K.quat_to_rot(y_b[3:7], Rb)
    AiFqq = np.empty((6, 6))
    K._mm(Ai, Fqq, AiFqq)
    tmp = np.empty((6, 6))
    raw = np.empty((12, 12))
    K._mm(Fww, AiFqq, tmp)
    for a in range(6):
        for b in range(6):
            raw[a, b] = AiFqq[a, b]
            raw[a, 6 + b] = -Ai[a, b]
            raw[6 + a, b] = Fwq[a, b] - tmp[a, b]
    K._mm(Fww, Ai, tmp)
    for a in range(6):
        for b in range(6):
            raw[6 + a, 6 + b] = tmp[a, b]
    # the rotation rows in the body frames (L_w = diag(I, R^T) at each end)
    for blk in (0, 6):
        R = Ra if blk == 0 else Rb
        for c in range(12):
            v0, v1, v2 = raw[blk + 3, c], raw[blk + 4, c], raw[blk + 5, c]
            raw[blk + 3, c] = R[0, 0] * v0 + R[1, 0] * v1 + R[2, 0] * v2
            raw[blk + 4, c] = R[0, 1] * v0 + R[1, 1] * v1 + R[2, 1] * v2
            raw[blk + 5, c] = R[0, 2] * v0 + R[1, 2] * v1 + R[2, 2] * v2
    # (the chart terms -1/2 hat(R^T m) at a and +1/2 hat(R^T m) at b of
    # stiffness_from_transition are antisymmetric: the symmetric part drops them)
    for a in range(12):
        for b in range(12):
            S[a, b] = 0.5 * (raw[a, b] + raw[b, a])
    return True


@njit(**_JIT)
def _positive_definite(M):
    """True if the symmetric matrix M has a Cholesky factorisation (every pivot > 0)."""
    n = M.shape[0]
    L = np.empty((n, n))
    for j in range(n):
        d = M[j, j]
        for k in range(j):
            d -= L[j, k] * L[j, k]
        if not d > 0.0:
            return False
        L[j, j] = np.sqrt(d)
        for i in range(j + 1, n):
            v = M[i, j]
            for k in range(j):
                v -= L[i, k] * L[j, k]
            L[i, j] = v / L[j, j]
    return True


@njit(**_JIT)
def _negatives(M):
    """Negative eigenvalues of the symmetric matrix M (a Cholesky factorisation first: the
    pivots of a stable rod are positive definite, and the eigenvalues are only needed where
    they are not)."""
    if _positive_definite(M):
        return 0
    w = np.empty(M.shape[0])
    symmetric_eigenvalues(M, w)
    c = 0
    for v in w:
        if v < 0.0:
            c += 1
    return c


@njit(**_JIT)
def with_section_compliance(Phi, y_a, y_b, length, sprm, out):
    """A Kirchhoff segment's transition matrix with its section's shear and extension
    compliance added to d(end position)/d(start force): length/2 (R_a C R_a^T + R_b C R_b^T),
    C = diag(sprm[3:6]) (first order in the compliance; the inextensible map has no axial
    term, so its segment stiffness would not be finite); as
    ``pcmkit.analysis.stability._with_section_compliance``."""
    for a in range(12):
        for b in range(13):
            out[a, b] = Phi[a, b]
    Ra = np.empty((3, 3))
    Rb = np.empty((3, 3))
    K.quat_to_rot(y_a[3:7], Ra)
    K.quat_to_rot(y_b[3:7], Rb)
    for a in range(3):
        for b in range(3):
            acc = 0.0
            for c in range(3):
                acc += sprm[3 + c] * (Ra[a, c] * Ra[b, c] + Rb[a, c] * Rb[b, c])
            out[a, 6 + b] += 0.5 * length * acc


@njit(**_JIT)
def rod_indices(nodes, tips, Phi_all, seg, prm, sprm, joint, out):
    """Unstable variations of every rod with the platform held (into ``out``; -1 where a
    segment's stiffness is singular), on the solver's segment grid: each segment's
    stiffness from the transition matrix of the exact evaluation ``Phi_all`` (N, S, 12, 13)
    (Kirchhoff rods with their section's compliance, :func:`with_section_compliance`), the
    interior nodes eliminated from the base (block LDL^T, Sylvester's count), then the tip
    joint's free directions; as ``pcmkit.analysis.stability.segment_rod_index`` (NumPy).
    A clamped base with a free twist is not handled here (the caller checks)."""
    N = nodes.shape[0]
    S = nodes.shape[1]
    Phi = np.empty((12, 13))
    St = np.empty((12, 12))
    P = np.empty((6, 6))
    piv = np.empty((6, 6))
    pinv = np.empty((6, 6))
    Sab = np.empty((6, 6))
    Sba = np.empty((6, 6))
    X = np.empty((6, 6))
    Y = np.empty((6, 6))
    P3 = np.empty((3, 3))
    for i in range(N):
        neg = 0
        ok = True
        for k in range(S):
            end = tips[i] if k == S - 1 else nodes[i, k + 1]
            if prm[i, 9] < 0.5:
                with_section_compliance(Phi_all[i, k], nodes[i, k], end, seg[i], sprm[i], Phi)
            else:
                for a in range(12):
                    for b in range(13):
                        Phi[a, b] = Phi_all[i, k, a, b]
            if not stiffness_from_transition(Phi, nodes[i, k], end, St):
                ok = False
                break
            if k == 0:
                for a in range(6):
                    for b in range(6):
                        P[a, b] = St[6 + a, 6 + b]
                continue
            for a in range(6):
                for b in range(6):
                    piv[a, b] = P[a, b] + St[a, b]
            neg += _negatives(piv)
            if not K._small_inverse(piv, pinv):
                ok = False
                break
            for a in range(6):
                for b in range(6):
                    Sab[a, b] = St[a, 6 + b]
                    Sba[a, b] = St[6 + a, b]
            K._mm(pinv, Sab, X)
            K._mm(Sba, X, Y)
            for a in range(6):
                for b in range(6):
                    P[a, b] = St[6 + a, 6 + b] - Y[a, b]
        if not ok:
            out[i] = -1
            continue
        for a in range(6):
            for b in range(a + 1, 6):
                v = 0.5 * (P[a, b] + P[b, a])
                P[a, b] = v
                P[b, a] = v
        if joint[i] == K.SPHERICAL:
            for a in range(3):
                for b in range(3):
                    P3[a, b] = P[3 + a, 3 + b]
            neg += _negatives(P3)
        elif joint[i] != K.CLAMPED:
            if P[5, 5] < 0.0:
                neg += 1
        out[i] = neg


@njit(**_JIT)
def point_measures(
    nodes, p_plat, R_plat, inputs, tips,
    data, force, moment, units, icol, u_fk, u_pose, k_principal, stresses, jt_from_tangent,
    sprm, check_stability,
    R_out, q, joint_tilt, Phi, Ai, piv_ik, T, svT, max_strain, max_stress, dpos, dlength,
    rod_index, J, LU_fk, piv_fk, P, Tinv, Kst, dq, dpar, Js, Y, strain, curvature, stress, res,
    defects, tips2, work, ds, rhs, scalars,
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
    the state and the rod tips, the robot (pcmkit.engine.RobotData), the load (weight
    included) and constants, the outputs kept by the caller
    (R_out ... rod_index; rod_index: each rod's unstable variations with the platform
    held, from :func:`rod_indices` with ``sprm``), then scratch
    (J ... scalars; the scalars are read after the call).
    """
    nsteps, prm, nz, z_off, joint, Ls = (data.n_steps, data.prm, data.nz, data.z_off,
                                         data.joint, data.Ls)
    N = nodes.shape[0]
    S = nodes.shape[1]
    nr = J.shape[0]
    n = J.shape[1] - nr
    Nz = nr - 6
    nc = icol.shape[0]
    par, tilt = K.solution_summary(R_plat, tips, data.joint_axis, R_out, q, joint_tilt)
    R_plat[:, :] = R_out
    scalars[SC_PARASITIC] = par
    scalars[SC_TILT] = tilt
    pos = np.empty((N, 3))
    length = np.empty(N)
    # the exact evaluation (base frames set from the inputs: the values the solver's own
    # evaluations left in the converged nodes)
    fresh = np.int64(K.MODE_FRESH)  # a runtime int: the solver's compiled _eval_into
    ok, _ = K._eval_into(nodes, inputs, p_plat, R_plat, fresh, data, nsteps, force, moment,
                         res, defects, J, Phi, tips2, pos, dpos, length, dlength, np.empty(2))
    if not ok:
        return PM_BAD_LENGTH
    seg = length / S
    # stability: the reduced stiffness's smallest eigenvalue (NaN where a rod's block is
    # singular) and the rods' own index
    kw = np.empty(6)
    reduced_eigenvalues(J, nz, z_off, Ls, kw)
    scalars[SC_K_MIN] = kw[0]
    if check_stability:
        rod_indices(nodes, tips2, Phi, seg, prm, sprm, joint, rod_index)
    for a in range(nr):
        for b in range(nr + n):
            Js[a, b] = J[a, b] * units[b]
    # the singular-value kernels take C-ordered matrices only: one compiled copy each
    Jfk = np.empty((nr, nr))
    for a in range(nr):
        for b in range(nr):
            Jfk[a, b] = Js[a, b]
    smax, smin = K.sv_extremes(Jfk, work)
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
    JTc = np.empty((3, n))
    for a in range(3):
        for b in range(n):
            JTc[a, b] = JT[a, b]
    K.sv_all(JTc, work, svT)
    lo = svT[svT.shape[0] - 1]
    scalars[SC_JT_COND] = svT[0] / lo if lo > 0 else np.inf
    # rod strains (and stresses) from the states, as pcmkit.analysis.workspace._max_strain
    K.rod_shapes(nodes, seg, nsteps, prm, data.outer_radius, Y, strain, curvature)
    _nanmax_rows(strain, max_strain)
    if stresses:
        K.rod_stresses(Y, data.section, stress)
        _nanmax_rows(stress, max_stress)
    if not regular:
        return PM_IK_SINGULAR
    scalars[SC_IK_SIGN] = _lu_sign(Ai, piv_ik)
    return PM_OK


# ---------------------------------------------------------------------------------------------
# one whole plane
# ---------------------------------------------------------------------------------------------

@intrinsic
def _monotonic(typingctx, clock_id):
    """clock_gettime(clock_id) in seconds (a float), callable from compiled code (the
    plane kernel times every point as the reference path does with time.perf_counter)."""
    sig = types.float64(types.int64)

    def codegen(context, builder, signature, args):
        i32, i64, f64 = ir.IntType(32), ir.IntType(64), ir.DoubleType()
        ts = cgutils.alloca_once(builder, ir.ArrayType(i64, 2))
        fnty = ir.FunctionType(i32, [i32, ts.type])
        fn = cgutils.get_or_insert_function(builder.module, fnty, "clock_gettime")
        builder.call(fn, [builder.trunc(args[0], i32), ts])
        zero = ir.Constant(i32, 0)
        sec = builder.load(builder.gep(ts, [zero, zero]))
        nsec = builder.load(builder.gep(ts, [zero, ir.Constant(i32, 1)]))
        return builder.fadd(builder.sitofp(sec, f64),
                            builder.fmul(builder.sitofp(nsec, f64), ir.Constant(f64, 1e-9)))

    return sig, codegen


@njit(**_JIT)
def monotonic(clock_id):
    """clock_gettime(clock_id), s (for the tests: the same clock as time.clock_gettime)."""
    return _monotonic(clock_id)


@njit(**_JIT)
def _all_zero(a):
    """True if every entry of a is 0."""
    for k in range(a.shape[0]):
        if a[k] != 0:
            return False
    return True


@njit(**_JIT)
def _nanmin_row(a):
    """min of a 1-D array ignoring NaN (NaN if all are NaN)."""
    m = np.nan
    for v in a:
        if v == v and not (v >= m):
            m = v
    return m


# plane_wavefront's codes: the indices it writes (stop reasons and solver statuses, in the
# order of the ``codes`` argument)
(C_REACHABLE, C_NOT_CONVERGED, C_SINGULAR_DET, C_SINGULAR_CONDITION, C_SINGULAR_JT,
 C_ACTUATOR_RANGE, C_JOINT_TILT, C_STRAIN_LIMIT, C_GRID_LIMIT, C_ST_CONVERGED,
 C_ST_CONTINUATION_FAILED, C_UNSTABLE) = range(12)
N_CODES = 12

# plane_wavefront's return value
PW_DONE = 0        # the wavefront is exhausted
PW_PAUSED = 1      # ``budget`` points visited in this call: call again to go on
PW_NEED_SLOTS = 2  # no free hand-over slot: enlarge the slots, then call again

# its state vector ``ctr``
CTR_HEAD, CTR_TAIL, CTR_COUNT, CTR_NFREE, CTR_NEXT = range(5)


@njit(**_JIT)
def _bisected_solve(px, py, z, d, max_bisections, b_nodes, b_R, b_inputs, T, Phi_p, dpos,
                    dlength, ps_const, ps_scratch, ns_const, nodes, R, inputs, position, Phi,
                    LU, piv, valid, info, tips, x, y, iterations, njev):
    """A step from the parent (at px, py, z; its state in b_*) by ``d`` whose direct solve
    failed, in halves: from the last converged sub-step a fraction ``frac`` of ``d`` further
    (started along the parent's tangent), ``frac`` halved after a failure, down to
    2^-max_bisections; the last sub-step lands exactly on (x, y, z). Every sub-solve is
    the warm solve of a grid point. On return ``info[0]`` is the status of the last solve
    (converged: the state in nodes, R, inputs is the point's); returns the iterations and
    fresh Jacobians summed over all solves (the direct one's given) and the number of
    solves. The same arithmetic as ``pcmkit.analysis.workspace._bisected`` (reference path).
    """
    t = 0.0
    frac = 0.5
    smallest = 0.5 ** max_bisections
    solves = 1
    dd = np.empty(3)
    while frac >= smallest:
        tn = t + frac
        for a in range(3):
            dd[a] = d[a] * frac
        predict_start(b_nodes, b_R, b_inputs, T, dd, Phi_p, dpos, dlength, *ps_const, nodes,
                      R, inputs, *ps_scratch)
        if tn >= 1.0:
            position[0], position[1] = x, y
        else:
            position[0], position[1] = px + tn * d[0], py + tn * d[1]
        position[2] = z
        valid[0] = 0
        K.newton_solve(nodes, position, R, inputs, *ns_const, Phi, LU, piv, valid, info, tips)
        iterations += int(info[1])
        njev += int(info[2])
        solves += 1
        if int(info[0]) == K.ST_CONVERGED:
            if tn >= 1.0:
                break
            t = tn
            K._copy3(b_nodes, nodes)
            K._copy2(b_R, R)
            K._copy1(b_inputs, inputs)
        else:
            frac *= 0.5
    return iterations, njev, solves


@njit(**_JIT)
def plane_wavefront(
    z, h, r2, G, seen, clock_id, codes, checks, max_condition, jt_drop_ratio, input_lo,
    input_hi, tilt_limit, strain_limit, stress_limit, icol, max_bisections,
    h_nodes, h_R, h_inputs, h_T, h_dpos, h_dlength, h_Phi, free, slot, queue, ctr, budget,
    ps_const, ps_scratch, ns_const, pm_const, pm_scratch,
    o_i, o_j, o_reason, o_status, o_iterations, o_pdi, o_pdj, o_seconds, o_solve, o_jacobians,
    o_inputs, o_q, o_parasitic, o_tilt, o_sv, o_jt_cond, o_ik_cond, o_ik_min, o_fk_cond,
    o_sign, o_strain, o_joint_tilt, o_k_min, o_rod_index, o_solves,
):
    """The wavefront of one plane after its seed, in compiled code; resumable.

    The breadth-first walk of ``pcmkit.analysis.workspace.solve_plane`` (the same order,
    checks and stored values as its reference path): every accepted point's 4 neighbours
    (+x, +y, -x, -y) not yet seen are solved from the point's hand-over
    (:func:`predict_start`, then ``kernels.newton_solve`` from the predicted state with a
    fresh Jacobian there, then :func:`point_measures`), then checked in the reference path's
    order (determinant sign against the parent, condition number, J_T's smallest singular
    value against the parent's, actuator range, joint tilt, material limits); a reachable
    point keeps its hand-over (state, segment maps, tangent) in a slot until its own
    neighbours are done.

    The walk's whole state is in the caller's arrays, so that it can stop and go on: it
    returns PW_PAUSED after ``budget`` points (the caller can handle a Ctrl-C between two
    calls), PW_NEED_SLOTS when a point needs a slot and none is free (the caller enlarges
    the h_* arrays, pushes the new slots on ``free`` and calls again), PW_DONE at the end.

    z, h : the plane height and grid step; r2 : the squared radius (points beyond: the grid
    limit); G : ``seen`` is (2G+1, 2G+1), the visiting row of grid point (i, j) at
    [i + G, j + G] (-1: not seen); clock_id : for clock_gettime; codes : (N_CODES,) stop
    reason and solver status codes (C_* order); checks : (4,) actuator range, joint tilt,
    material limits, stability checked (0/1); input_lo/hi, tilt_limit (inf: none),
    strain_limit, stress_limit (NaN: none): the limits; icol: the IK columns;
    max_bisections: where the direct step from the parent fails, the step is halved up to
    this many times (:func:`_bisected_solve`). h_nodes ... h_Phi: the
    hand-over slots (state, tangent, base frame derivatives, segment maps); free: the stack
    of free slots; slot: the slot of each accepted row; queue: the rows of the accepted
    points in order; ctr: (5,) head and tail of the queue, rows written, free slots, the
    next neighbour of the queue's head (CTR_*). At the first call: the seed in row 0 of the
    outputs and in a slot, queue [0], ctr [0, 1, 1, free slots, 0], seen of the seed 0.
    ps/ns/pm_const, ps/pm_scratch: the constant and scratch arguments of the three steps
    (as ``_Compiled`` builds them). o_*: the per-point outputs (o_k_min: the reduced
    stiffness's smallest eigenvalue, N/m; o_solves: the Newton solves the point took, 1 for
    the direct step), filled by the caller with
    their "no value" (NaN, 0, -1 for the status); the value rows are written only where
    the reference path stores values.
    """
    N = h_nodes.shape[1]
    n = h_inputs.shape[1]
    nc = icol.shape[0]
    nr = h_T.shape[1] - n
    nsv = min(3, n)
    head, tail, count = ctr[CTR_HEAD], ctr[CTR_TAIL], ctr[CTR_COUNT]
    nfree, nxt = ctr[CTR_NFREE], ctr[CTR_NEXT]
    # per-point work (the solver's linearisation; the IK LU of the measures)
    Phi = np.empty(h_Phi.shape[1:])
    LU = np.empty((nr, nc))
    piv = np.empty(nc, dtype=np.int64)
    Ai = np.empty((nr, nc))
    piv_ik = np.empty(nc, dtype=np.int64)
    position = np.empty(3)
    d = np.zeros(3)
    valid = np.zeros(1, dtype=np.int64)
    info = np.empty(4)
    tips = np.empty((N, 13))
    R_out = np.empty((3, 3))
    svT = np.empty(nsv)
    max_stress = np.full(N, np.nan)
    Jsub = np.empty((nr, nc))
    # the base of a bisected step (the last converged sub-step)
    b_nodes = np.empty(h_nodes.shape[1:])
    b_R = np.empty((3, 3))
    b_inputs = np.empty(n)
    Js = pm_scratch[8]
    scalars = pm_scratch[-1]
    di = (1, 0, -1, 0)
    dj = (0, 1, 0, -1)
    visited = 0
    status = PW_DONE
    while head < tail:
        prow = queue[head]
        ps = slot[prow]
        pi, pj = o_i[prow], o_j[prow]
        p_sign = o_sign[prow]
        p_svmin = _nanmin_row(o_sv[prow])
        while nxt < 4:
            i, j = pi + di[nxt], pj + dj[nxt]
            if seen[i + G, j + G] >= 0:
                nxt += 1
                continue
            if visited >= budget:
                status = PW_PAUSED
                break
            x, y = i * h, j * h
            outside = x * x + y * y > r2
            if not outside and nfree == 0:
                status = PW_NEED_SLOTS
                break
            nxt += 1
            visited += 1
            row = count
            count += 1
            seen[i + G, j + G] = row
            o_i[row], o_j[row] = i, j
            o_pdi[row], o_pdj[row] = pi - i, pj - j
            if outside:
                o_reason[row] = codes[C_GRID_LIMIT]
                continue
            t0 = _monotonic(clock_id)
            s = free[nfree - 1]
            nodes, R, inputs = h_nodes[s], h_R[s], h_inputs[s]
            d[0], d[1] = (i - pi) * h, (j - pj) * h
            predict_start(h_nodes[ps], h_R[ps], h_inputs[ps], h_T[ps], d, h_Phi[ps],
                          h_dpos[ps], h_dlength[ps], *ps_const, nodes, R, inputs, *ps_scratch)
            position[0], position[1], position[2] = x, y, z
            # a fresh (solver) Jacobian at the predicted start: chord steps with the parent's
            # contract too slowly (docs/workspace.md "Warm start")
            valid[0] = 0
            K.newton_solve(nodes, position, R, inputs, *ns_const, Phi, LU, piv, valid, info,
                           tips)
            iterations, njev, solves = int(info[1]), int(info[2]), 1
            if int(info[0]) != K.ST_CONVERGED and max_bisections > 0:
                K._copy3(b_nodes, h_nodes[ps])
                K._copy2(b_R, h_R[ps])
                K._copy1(b_inputs, h_inputs[ps])
                iterations, njev, solves = _bisected_solve(
                    pi * h, pj * h, z, d, max_bisections, b_nodes, b_R, b_inputs, h_T[ps],
                    h_Phi[ps], h_dpos[ps], h_dlength[ps], ps_const, ps_scratch, ns_const,
                    nodes, R, inputs, position, Phi, LU, piv, valid, info, tips, x, y,
                    iterations, njev)
            o_solve[row] = _monotonic(clock_id) - t0
            o_iterations[row] = iterations
            o_jacobians[row] = njev
            o_solves[row] = solves
            if int(info[0]) != K.ST_CONVERGED:
                # as robot.inverse reports it: the warm solve failed, no continuation
                o_reason[row] = codes[C_NOT_CONVERGED]
                o_status[row] = codes[C_ST_CONTINUATION_FAILED]
                o_seconds[row] = _monotonic(clock_id) - t0
                continue
            o_status[row] = codes[C_ST_CONVERGED]
            q = o_q[row]
            jt = o_joint_tilt[row]
            max_strain = o_strain[row]
            st = point_measures(nodes, position, R, inputs, tips, *pm_const, R_out, q, jt,
                                h_Phi[s], Ai, piv_ik, h_T[s], svT, max_strain,
                                max_stress, h_dpos[s], h_dlength[s], o_rod_index[row],
                                *pm_scratch)
            sign = 0  # stays 0 where the reference path stores no values
            if st == PM_OK:
                sign = int(scalars[SC_IK_SIGN])  # from a regular LU: +-1
            elif st == PM_IK_SINGULAR:
                # the reference path takes the sign from slogdet (the condition number is
                # then beyond 1e14, and without the LU there is no tangent: the point stops
                # here)
                for a in range(nr):
                    for b in range(nc):
                        Jsub[a, b] = Js[a, icol[b]]
                if np.all(np.isfinite(Jsub)):
                    sg, _ = np.linalg.slogdet(Jsub)
                    sign = int(sg)
            if sign == 0:  # FK or d(pose)/d(inputs) singular, a bad length, det 0
                q[:] = np.nan
                jt[:] = np.nan
                max_strain[:] = np.nan
                o_rod_index[row, :] = 0
                o_reason[row] = codes[C_SINGULAR_CONDITION]
                o_seconds[row] = _monotonic(clock_id) - t0
                continue
            # the stored values
            o_jacobians[row] = njev + 1
            o_inputs[row] = inputs
            o_parasitic[row] = scalars[SC_PARASITIC]
            o_tilt[row] = scalars[SC_TILT]
            o_sv[row, :nsv] = svT
            o_jt_cond[row] = scalars[SC_JT_COND]
            o_ik_cond[row] = scalars[SC_IK_COND]
            o_ik_min[row] = scalars[SC_IK_MIN]
            o_fk_cond[row] = scalars[SC_FK_COND]
            o_sign[row] = sign
            o_k_min[row] = scalars[SC_K_MIN]
            # the checks after convergence, in the reference path's order
            if sign != p_sign:
                reason = C_SINGULAR_DET
            elif st == PM_IK_SINGULAR or not (scalars[SC_IK_COND] <= max_condition):
                reason = C_SINGULAR_CONDITION
            elif _nanmin_row(o_sv[row]) < jt_drop_ratio * p_svmin:
                reason = C_SINGULAR_JT
            elif checks[3] and not (scalars[SC_K_MIN] > 0.0 and _all_zero(o_rod_index[row])):
                # the second variation's index: the rods' own plus K_red's negative
                # eigenvalues (Haynsworth; docs/model.md section 2.6)
                reason = C_UNSTABLE
            else:
                reason = C_REACHABLE
                if checks[0]:
                    for a in range(n):
                        if inputs[a] < input_lo[a] or inputs[a] > input_hi[a]:
                            reason = C_ACTUATOR_RANGE
                            break
                if reason == C_REACHABLE and checks[1]:
                    for a in range(N):
                        if jt[a] > tilt_limit[a]:
                            reason = C_JOINT_TILT
                            break
                if reason == C_REACHABLE and checks[2]:
                    for a in range(N):
                        if max_strain[a] > strain_limit[a] or max_stress[a] > stress_limit[a]:
                            reason = C_STRAIN_LIMIT
                            break
            o_reason[row] = codes[reason]
            if reason == C_REACHABLE:  # keeps its slot until its neighbours are done
                nfree -= 1
                slot[row] = s
                queue[tail] = row
                tail += 1
            o_seconds[row] = _monotonic(clock_id) - t0
        if status != PW_DONE:
            break
        # the parent's neighbours are done: its slot is free again
        free[nfree] = ps
        nfree += 1
        head += 1
        nxt = 0
    ctr[CTR_HEAD], ctr[CTR_TAIL], ctr[CTR_COUNT] = head, tail, count
    ctr[CTR_NFREE], ctr[CTR_NEXT] = nfree, nxt
    return status

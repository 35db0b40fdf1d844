"""The whole robot: base frames, tip and balance rows, residual, condensed Jacobian.

Part of :mod:`pcmkit.engine.kernels` (array layouts and equations there)."""

from __future__ import annotations

import numpy as np
from numba import njit

from ._base import (
    _JIT,
    CLAMPED,
    KIND_LINEAR,
    KIND_ROTARY,
    MODE_FRESH,
    MODE_RESIDUAL,
    MODE_STORED,
    N_PRM,
    N_STATE,
    N_XI,
    SPHERICAL,
    _copy1,
    _copy2,
)
from .linalg import _chain_mm, _chain_mv, _mm, _mv
from .rotations import (
    _left_jacobian_inv,
    _quat_log_s,
    _rot_log,
    quat_exp,
    quat_mul,
    quat_to_rot,
)
from .state import _integrate_batch, _step_size
from .variational import KWORK, _transition_ws


# ----------------------------------------------------------------------------- robot level
@njit(**_JIT)
def _node_defect(y_pred, node, Ls, out):
    """Scaled xi-difference predicted (end of previous segment) minus node: out (12).
    Scalar registers, no allocation."""
    # t = conj(q_node) (x) q_pred
    aw, ax, ay, az = node[3], -node[4], -node[5], -node[6]
    bw, bx, by, bz = y_pred[3], y_pred[4], y_pred[5], y_pred[6]
    tw = aw * bw - ax * bx - ay * by - az * bz
    tx = aw * bx + ax * bw + ay * bz - az * by
    ty = aw * by - ax * bz + ay * bw + az * bx
    tz = aw * bz + ax * by - ay * bx + az * bw
    out[3], out[4], out[5] = _quat_log_s(tw, tx, ty, tz)
    for a in range(3):
        out[a] = y_pred[a] - node[a]
        out[6 + a] = y_pred[7 + a] - node[7 + a]
        out[9 + a] = y_pred[10 + a] - node[10 + a]


@njit(**_JIT)
def _body_moment_rows(R, m, row0, comps, Ls, r, D):
    """Rows r[row0 + a] = (R^T m)[comps[a]] / Ls with d/d dtheta = hat(R^T m), d/d dm = R^T."""
    mb = np.empty(3)
    for a in range(3):
        mb[a] = R[0, a] * m[0] + R[1, a] * m[1] + R[2, a] * m[2]
    H = np.zeros((3, 3))  # hat(mb)
    H[0, 1] = -mb[2]
    H[0, 2] = mb[1]
    H[1, 0] = mb[2]
    H[1, 2] = -mb[0]
    H[2, 0] = -mb[1]
    H[2, 1] = mb[0]
    for a in range(comps.shape[0]):
        ca = comps[a]
        r[row0 + a] = mb[ca] / Ls
        for c in range(3):
            D[row0 + a, 3 + c] = H[ca, c] / Ls
            D[row0 + a, 9 + c] = R[c, ca] / Ls


@njit(**_JIT)
def _alignment_rows(R, R_plat, attach_R, row0, Ls, r, D, E):
    """Rows (R^T t)[0:2] * Ls, t = the platform-fixed joint axis: rod tangent parallel to t.

    d w = hat(w) dtheta - R^T hat(t) dphi, with w = R^T t.
    """
    t = np.empty(3)
    for a in range(3):
        t[a] = (R_plat[a, 0] * attach_R[0, 2] + R_plat[a, 1] * attach_R[1, 2]
                + R_plat[a, 2] * attach_R[2, 2])
    w = np.empty(3)
    for a in range(3):
        w[a] = R[0, a] * t[0] + R[1, a] * t[1] + R[2, a] * t[2]
    r[row0] = w[0] * Ls
    r[row0 + 1] = w[1] * Ls
    D[row0, 4] = -w[2] * Ls
    D[row0, 5] = w[1] * Ls
    D[row0 + 1, 3] = w[2] * Ls
    D[row0 + 1, 5] = -w[0] * Ls
    H = np.zeros((3, 3))  # hat(t)
    H[0, 1] = -t[2]
    H[0, 2] = t[1]
    H[1, 0] = t[2]
    H[1, 2] = -t[0]
    H[2, 0] = -t[1]
    H[2, 1] = t[0]
    for a in range(2):
        for c in range(3):
            s = 0.0
            for k in range(3):
                s += R[k, a] * H[k, c]
            E[row0 + a, 3 + c] = -s * Ls


_XY = np.array([0, 1])
_XYZ = np.array([0, 1, 2])
_Z = np.array([2])


@njit(**_JIT)
def _tip_rows(tip, p_plat, R_plat, attach, attach_R, joint, reduced, Ls, r, D, E):
    """Residual rows of one rod at its tip and their derivatives.

    Rows (nz of them): closure a + p(L) - p_P - R_P r_i (3, metres), then the distal joint:

    ==========  ===============  ==========================================
    joint       base clamped     base free to twist ("reduced", 2 rows)
    ==========  ===============  ==========================================
    spherical   m(L) / Ls (3)    (R^T m)_xy / Ls
    clamped     log(R^T R_P R_a) * Ls (3)   tangent alignment (R^T t)_xy * Ls
    free twist  alignment (2), torsion (R^T m)_z / Ls   alignment (2)
    ==========  ===============  ==========================================

    D (nz x 12) = d r / d xi_tip, E (nz x 6) = d r / d (p_P, phi_P), phi_P spatial.
    """
    R = np.empty((3, 3))
    quat_to_rot(tip[3:7], R)
    b = np.empty(3)
    _mv(R_plat, attach, b)
    D[:, :] = 0.0
    E[:, :] = 0.0
    for a in range(3):
        r[a] = tip[a] - p_plat[a] - b[a]
        D[a, a] = 1.0
        E[a, a] = -1.0
    # d(-R_P r_i)/dphi = +hat(b)
    E[0, 4] = -b[2]
    E[0, 5] = b[1]
    E[1, 3] = b[2]
    E[1, 5] = -b[0]
    E[2, 3] = -b[1]
    E[2, 4] = b[0]
    m = tip[10:13]
    if reduced:
        if joint == SPHERICAL:
            _body_moment_rows(R, m, np.int64(3), _XY, Ls, r, D)
        else:
            _alignment_rows(R, R_plat, attach_R, 3, Ls, r, D, E)
        return
    if joint == SPHERICAL:
        for a in range(3):
            r[3 + a] = m[a] / Ls
            D[3 + a, 9 + a] = 1.0 / Ls
    elif joint == CLAMPED:
        # e = log(R^T R_P R_a); d e = Jl^-1(e) (-dtheta + R^T dphi)
        T1 = np.empty((3, 3))
        Et = np.empty((3, 3))
        _mm(R_plat, attach_R, T1)
        _mm(R.T.copy(), T1, Et)
        e = _rot_log(Et)
        Jli = _left_jacobian_inv(e)
        JR = np.empty((3, 3))
        _mm(Jli, R.T.copy(), JR)
        for a in range(3):
            r[3 + a] = e[a] * Ls
            for c in range(3):
                D[3 + a, 3 + c] = -Jli[a, c] * Ls
                E[3 + a, 3 + c] = JR[a, c] * Ls
    else:
        _alignment_rows(R, R_plat, attach_R, 3, Ls, r, D, E)
        _body_moment_rows(R, m, np.int64(5), _Z, Ls, r, D)


@njit(**_JIT)
def _tip_products(D, Q, Az, nzi, DAz, QAz):
    """DAz = D Az and QAz = Q Az, columns < nzi, using the structure of _tip_rows' D (rows 0-2
    [I 0], the other rows zero except on the rotation and moment columns 3-5, 9-11) and of
    robot_linearize's Q (rows 0-2 pick the force, the other rows have no rotation columns)."""
    for b in range(nzi):
        for a in range(3):
            DAz[a, b] = Az[a, b]
            QAz[a, b] = Az[6 + a, b]
        for a in range(3, 6):
            s = 0.0
            t = 0.0
            for k in range(3):
                s += D[a, 3 + k] * Az[3 + k, b] + D[a, 9 + k] * Az[9 + k, b]
                t += (Q[a, k] * Az[k, b] + Q[a, 6 + k] * Az[6 + k, b]
                      + Q[a, 9 + k] * Az[9 + k, b])
            DAz[a, b] = s
            QAz[a, b] = t


@njit(**_JIT)
def robot_linearize(
    data, nodes, seg_len, dseg_dinput, nsteps, jac_steps, dbase_dinput, p_plat, R_plat,
    force, moment, mode, res, defects, J, Phi_store, tips,
):
    """Residual of the whole robot, and its condensed linearisation.

    ``mode`` = MODE_RESIDUAL (0): residual and defects only; MODE_STORED (1): also the
    condensed right-hand side ``rlin``, using the transition matrices already in
    ``Phi_store`` (a chord / quasi-Newton step); MODE_FRESH (2): integrate the variational
    equations, store the new transition matrices in ``Phi_store`` and assemble ``J``.

    Parameters (N rods, S segments per rod)
    ----------
    data : the robot (pcmkit.engine.RobotData): prm (N, 10) rod parameters, rod_input (N,)
        the input that moves each rod, Bm (N, 3, 3) maps the rod's moment unknowns to m(0)
        (columns 0..nz-4 used), nz and z_off (N,) the number of rod unknowns (6 or 5) and
        their offset, joint and reduced (N,) the distal joint code and 1 if the base twist
        is free, attach and attach_R the attachment point and frame in the platform frame,
        Ls the characteristic length for scaling moments (/Ls) and angles (*Ls).
    nodes : (N, S, 13) node states; node 0 is the rod base (p, q set by the actuator).
    seg_len : (N,) segment length (rod length / S).
    nsteps, jac_steps : RK4 steps per segment of the state (the residual), and of the
        variational equations in MODE_FRESH (== nsteps: the exact derivative of the discrete
        map; fewer: a cheaper, approximate Jacobian for chord steps).
    dseg_dinput : (N,) d(segment length)/d(its input) (1/S for rod-feed actuators, else 0).
    dbase_dinput : (N, 3) d(base position)/d(its input).
    p_plat, R_plat : platform position and orientation.
    force, moment : external wrench at the platform reference point (global frame), the
        platform weight included.

    Outputs
    -------
    res : (Nz + 6,) residual: rod rows, then force (N) and moment/Ls (N) balance.
    defects : (N, S-1, 12) scaled continuity defects between segments (unscaled xi units
        are stored in Phi_store's companion; see robot_update).
    J : (Nz + 6, Nz + 6 + n_inputs) Jacobian of the condensed system w.r.t.
        [z (Nz), p_plat (3), phi_plat (3), inputs (n_inputs)], where each rod's tip
        linearisation already carries the segment defects (the rhs is res_lin, stored
        in the last column block by robot_update's convention: see solve.py).
    Phi_store : (N, S, 12, 13) segment transition matrices (kept for robot_update).
    tips : (N, 13) rod tip states.

    Returns the residual of the linearised tip including the defects (Nz + 6,).
    """
    prm, rod_input, Bm, nz, z_off = data.prm, data.rod_input, data.Bm, data.nz, data.z_off
    joint, reduced, attach, attach_R, Ls = (data.joint, data.reduced, data.attach,
                                            data.attach_R, data.Ls)
    N = nodes.shape[0]
    S = nodes.shape[1]
    Nz = res.shape[0] - 6
    rlin = np.zeros(Nz + 6)
    if mode == MODE_FRESH:
        J[:, :] = 0.0
    r = np.empty(6)
    D = np.empty((6, 12))
    E = np.empty((6, 6))
    yend = np.empty(N_STATE)
    Phi = np.empty((N_XI, 13))
    d = np.empty(N_XI)
    A = np.empty((N_XI, 13))  # d xi_node / d [xi_0, L]
    c = np.empty(N_XI)
    A2 = np.empty((N_XI, 13))
    c2 = np.empty(N_XI)
    Az = np.empty((N_XI, 6))
    Ain = np.empty(N_XI)
    DAz = np.empty((6, 6))
    QAz = np.empty((6, 6))
    DAin = np.empty(6)
    QAin = np.empty(6)
    Dc = np.empty(6)
    Qc = np.empty(6)
    Q = np.zeros((6, 12))
    work = np.empty((3, N_STATE, 10))  # _transition_ws buffers, reused by every segment
    kwork = np.empty(KWORK)
    vec = np.empty((4, N_STATE))
    # the states of all segments, integrated together (_integrate_batch) unless MODE_FRESH
    # integrates them with the variational equations (jac_steps == nsteps)
    batch = mode != MODE_FRESH or jac_steps != nsteps
    M = N * S if batch else 0
    Yb = np.empty((N_STATE, M))
    Pb = np.empty((N_PRM, M))
    hb = np.empty(M)
    if batch:
        for i in range(N):
            for k in range(S):
                j = i * S + k
                for e in range(N_STATE):
                    Yb[e, j] = nodes[i, k, e]
                for e in range(N_PRM):
                    Pb[e, j] = prm[i, e]
                hb[j] = _step_size(seg_len[i], nsteps)
        _integrate_batch(Yb, hb, nsteps, Pb)
    pP = p_plat
    eq = res[Nz:]
    for a in range(6):
        eq[a] = 0.0
    for a in range(3):
        eq[a] = -force[a]
        eq[3 + a] = -moment[a]
    W, com = data.gravity_force, data.platform_com
    rc = np.zeros(3)
    if data.has_com:  # the weight acts at the centre of mass, rc = R_P c from the reference point
        for a in range(3):
            rc[a] = R_plat[a, 0] * com[0] + R_plat[a, 1] * com[1] + R_plat[a, 2] * com[2]
        eq[3] -= rc[1] * W[2] - rc[2] * W[1]
        eq[4] -= rc[2] * W[0] - rc[0] * W[2]
        eq[5] -= rc[0] * W[1] - rc[1] * W[0]
    for i in range(N):
        lc_end = 13 if dseg_dinput[i] != 0.0 else 12  # A's columns 6 <= j < lc_end
        # ---- integrate the segments, accumulate the tip linearisation
        for k in range(S):
            # the segment's transition matrix, in place in Phi_store (not read in
            # MODE_RESIDUAL, whose Phi_store may be a dummy)
            P = Phi_store[i, k] if mode != MODE_RESIDUAL else Phi
            if mode == MODE_FRESH:
                _transition_ws(nodes[i, k], seg_len[i], jac_steps, prm[i], yend, P,
                               3 if k == 0 else 0, lc_end - 3, True, work, vec, kwork)
            if batch:
                for e in range(N_STATE):
                    yend[e] = Yb[e, i * S + k]
            if k < S - 1:
                _node_defect(yend, nodes[i, k + 1], Ls, d)
                for a in range(3):
                    defects[i, k, a] = d[a]
                    defects[i, k, 3 + a] = d[3 + a] * Ls
                    defects[i, k, 6 + a] = d[6 + a]
                    defects[i, k, 9 + a] = d[9 + a] / Ls
            if mode != MODE_RESIDUAL:
                if k == 0:
                    if mode == MODE_FRESH:
                        # A2's columns 0-5 ([I; 0 | 0]) and, without a length column, 12
                        # (0) are never written by _chain_mm: set them once per rod
                        _copy2(A, P)
                        _copy2(A2, P)
                    c[:] = 0.0
                else:
                    if mode == MODE_FRESH:
                        _chain_mm(P, A, A2, lc_end)
                        A, A2 = A2, A
                    _chain_mv(P, c, c2)
                    _copy1(c, c2)
                if k < S - 1:
                    for a in range(N_XI):
                        c[a] += d[a]
        _copy1(tips[i], yend)
        nzi = nz[i]
        zo = z_off[i]
        _tip_rows(yend, pP, R_plat, attach[i], attach_R[i], joint[i], reduced[i], Ls,
                  r, D, E)
        for a in range(nzi):
            res[zo + a] = r[a]
        # equilibrium contributions (moments about the platform reference point)
        n = yend[7:10]
        m = yend[10:13]
        arm = np.empty(3)
        for a in range(3):
            arm[a] = yend[a] - pP[a]
        eq[0] += n[0]
        eq[1] += n[1]
        eq[2] += n[2]
        eq[3] += arm[1] * n[2] - arm[2] * n[1] + m[0]
        eq[4] += arm[2] * n[0] - arm[0] * n[2] + m[1]
        eq[5] += arm[0] * n[1] - arm[1] * n[0] + m[2]
        if mode == MODE_RESIDUAL:
            continue
        # Q: d(eq rows)/d xi_tip  (moment rows not yet divided by Ls)
        Q[:, :] = 0.0
        for a in range(3):
            Q[a, 6 + a] = 1.0
            Q[3 + a, 9 + a] = 1.0
        # -hat(n) on dp ; hat(arm) on dn
        Q[3, 1] = n[2]
        Q[3, 2] = -n[1]
        Q[4, 0] = -n[2]
        Q[4, 2] = n[0]
        Q[5, 0] = n[1]
        Q[5, 1] = -n[0]
        Q[3, 7] = -arm[2]
        Q[3, 8] = arm[1]
        Q[4, 6] = arm[2]
        Q[4, 8] = -arm[0]
        Q[5, 6] = -arm[1]
        Q[5, 7] = arm[0]
        for a in range(3, 6):
            for b in range(12):
                Q[a, b] /= Ls
        _mv(D, c, Dc)
        _mv(Q, c, Qc)
        for a in range(nzi):
            rlin[zo + a] = r[a] + Dc[a]
        for a in range(6):
            rlin[Nz + a] += Qc[a]
        if mode == MODE_STORED:
            continue
        # z columns: xi_0 = [0, 0, dn, Bm dmu], Az = A[:, :12] xi_0 = [A_dn, A_dm Bm]
        for a in range(N_XI):
            Az[a, 0] = A[a, 6]
            Az[a, 1] = A[a, 7]
            Az[a, 2] = A[a, 8]
            for b in range(nzi - 3):
                Az[a, 3 + b] = (A[a, 9] * Bm[i, 0, b] + A[a, 10] * Bm[i, 1, b]
                                + A[a, 11] * Bm[i, 2, b])
        # input column: base shift (A's position columns are [I; 0]) + length change
        ji = rod_input[i]
        for a in range(N_XI):
            Ain[a] = (dbase_dinput[i, a] if a < 3 else 0.0) + A[a, 12] * dseg_dinput[i]
        _tip_products(D, Q, Az, nzi, DAz, QAz)
        _mv(D, Ain, DAin)
        _mv(Q, Ain, QAin)
        for a in range(nzi):
            for b in range(nzi):
                J[zo + a, zo + b] = DAz[a, b]
            for b in range(6):
                J[zo + a, Nz + b] = E[a, b]
            J[zo + a, Nz + 6 + ji] += DAin[a]
        for a in range(6):
            for b in range(nzi):
                J[Nz + a, zo + b] = QAz[a, b]
            J[Nz + a, Nz + 6 + ji] += QAin[a]
        # d(moment about pP)/d pP = sum hat(n) / Ls
        J[Nz + 3, Nz + 1] += -n[2] / Ls
        J[Nz + 3, Nz + 2] += n[1] / Ls
        J[Nz + 4, Nz + 0] += n[2] / Ls
        J[Nz + 4, Nz + 2] += -n[0] / Ls
        J[Nz + 5, Nz + 0] += -n[1] / Ls
        J[Nz + 5, Nz + 1] += n[0] / Ls
    if data.has_com and mode == MODE_FRESH:
        # d(-(rc x W))/d phi_P = (W . rc) I - rc W^T (rc turns with the platform: d rc = dphi x rc)
        wr = W[0] * rc[0] + W[1] * rc[1] + W[2] * rc[2]
        for a in range(3):
            for b in range(3):
                J[Nz + 3 + a, Nz + 3 + b] += ((wr if a == b else 0.0) - rc[a] * W[b]) / Ls
    # scale the moment balance; apply to the platform-load part too
    for a in range(3, 6):
        eq[a] /= Ls
    if mode != MODE_RESIDUAL:
        for a in range(6):
            rlin[Nz + a] += eq[a]
    else:
        _copy1(rlin, res)
    return rlin


@njit(**_JIT)
def robot_update(nodes, Phi_store, defects_raw_scale, dz, dbase, dlen, Bm, nz, z_off, Ls, alpha):
    """Apply a Newton step (scaled by alpha) to the rod unknowns and all segment nodes.

    dz : (Nz,) step of the rod unknowns; dbase : (N, 3) step of the base positions;
    dlen : (N,) step of the rod lengths (for rod-feed actuators; else 0). The interior
    nodes follow the linearised segment maps: dX_{k+1} = Phi_k [dX_k; dL/S] + d_k.
    ``defects_raw_scale`` holds the scaled defects from robot_linearize; they are unscaled
    here with Ls.
    """
    N = nodes.shape[0]
    S = nodes.shape[1]
    dX = np.empty(N_XI)
    dX2 = np.empty(N_XI)
    qn = np.empty(4)
    ex = np.empty(4)
    ex_in = np.empty(3)
    for i in range(N):
        zo = z_off[i]
        nzi = nz[i]
        dX[:] = 0.0
        for a in range(3):
            dX[a] = dbase[i, a]
            dX[6 + a] = dz[zo + a]
        for b in range(nzi - 3):
            for a in range(3):
                dX[9 + a] += Bm[i, a, b] * dz[zo + 3 + b]
        # base node: p from the actuator is set by the caller; n, m updated here
        for a in range(3):
            nodes[i, 0, 7 + a] += alpha * dX[6 + a]
            nodes[i, 0, 10 + a] += alpha * dX[9 + a]
        dls = dlen[i] / S
        for k in range(S - 1):
            Phi = Phi_store[i, k]
            for a in range(N_XI):
                # Phi's position columns are [I; 0] (see _chain_mm)
                s = Phi[a, 12] * dls + (dX[a] if a < 3 else 0.0)
                for b in range(3, N_XI):
                    s += Phi[a, b] * dX[b]
                d = defects_raw_scale[i, k, a]
                if 3 <= a < 6:
                    d /= Ls
                elif a >= 9:
                    d *= Ls
                dX2[a] = s + d
            _copy1(dX, dX2)
            node = nodes[i, k + 1]
            for a in range(3):
                node[a] += alpha * dX[a]
                node[7 + a] += alpha * dX[6 + a]
                node[10 + a] += alpha * dX[9 + a]
            for a in range(3):
                ex_in[a] = alpha * dX[3 + a]
            quat_exp(ex_in, ex)
            quat_mul(node[3:7], ex, qn)
            nq = np.sqrt(qn[0] ** 2 + qn[1] ** 2 + qn[2] ** 2 + qn[3] ** 2)
            for a in range(4):
                node[3 + a] = qn[a] / nq


@njit(**_JIT)
def base_frames(inputs, data, pos, dpos, length, dlength):
    """Actuator kinematics of every rod (see pcmkit.Robot.base_frames); ``data`` a
    pcmkit.engine.RobotData."""
    kind, rod_input, origin, direction = data.kind, data.rod_input, data.origin, data.direction
    normal, arm, rod_length = data.normal, data.arm, data.rod_length
    for i in range(kind.shape[0]):
        rho = inputs[rod_input[i]]
        length[i] = rod_length[i]
        dlength[i] = 0.0
        if kind[i] == KIND_LINEAR:
            for a in range(3):
                pos[i, a] = origin[i, a] + rho * direction[i, a]
                dpos[i, a] = direction[i, a]
        elif kind[i] == KIND_ROTARY:
            c = np.cos(rho)
            s = np.sin(rho)
            for a in range(3):
                pos[i, a] = origin[i, a] + arm[i] * (c * direction[i, a] + s * normal[i, a])
                dpos[i, a] = arm[i] * (-s * direction[i, a] + c * normal[i, a])
        else:
            for a in range(3):
                pos[i, a] = origin[i, a]
                dpos[i, a] = 0.0
            length[i] = rho
            dlength[i] = 1.0

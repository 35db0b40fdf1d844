"""The compiled Newton loop, the solution summary and the sensitivity solve.

Part of :mod:`pcmkit.engine.kernels` (array layouts and equations there)."""

from __future__ import annotations

import numpy as np
from numba import njit

from ._base import (
    _JIT,
    MODE_FRESH,
    MODE_STORED,
    ST_BAD_LENGTH,
    ST_CONVERGED,
    ST_LINE_SEARCH,
    ST_MAX_ITER,
    ST_MAX_JAC,
    ST_NOT_FINITE,
    ST_SINGULAR,
    ST_STALLED,
    _copy1,
    _copy2,
    _copy3,
)
from .condense import base_frames, robot_linearize, robot_update
from .linalg import _polar, _small_inverse, lu_factor, lu_solve
from .rotations import _rotation_step, quat_to_rot


@njit(**_JIT)
def _eval_into(nodes, inputs, p_plat, R_plat, mode, data, jac_steps, force, moment, res,
               defects, J, Phi_store, tips, pos, dpos, length, dlength, out):
    """Base frames + robot_linearize (``jac_steps`` RK4 steps per segment in the variational
    equations); out[0] = max-norm, out[1] = merit. False if a length is not positive."""
    base_q = data.base_q
    S = nodes.shape[1]
    base_frames(inputs, data, pos, dpos, length, dlength)
    N = nodes.shape[0]
    for i in range(N):
        if not length[i] > 0.0:
            return False, np.zeros(1)
        for a in range(3):
            nodes[i, 0, a] = pos[i, a]
        for a in range(4):
            nodes[i, 0, 3 + a] = base_q[i, a]
    seg = np.empty(N)
    dseg = np.empty(N)
    for i in range(N):  # scalar loops: an array expression costs compile time
        seg[i] = length[i] / S
        dseg[i] = dlength[i] / S
    rlin = robot_linearize(data, nodes, seg, dseg, data.n_steps, jac_steps, dpos, p_plat,
                           R_plat, force, moment, mode, res, defects, J, Phi_store, tips)
    norm = 0.0
    merit = 0.0
    for a in range(res.shape[0]):
        norm = max(norm, abs(res[a]))
        merit += res[a] * res[a]
    for i in range(defects.shape[0]):
        for k in range(defects.shape[1]):
            for a in range(12):
                d = defects[i, k, a]
                norm = max(norm, abs(d))
                merit += d * d
    out[0] = norm
    out[1] = merit
    return True, rlin


@njit(**_JIT)
def _chord_too_slow(step, prev_step, step_tol, max_theta):
    """Refresh the Jacobian? True if chord steps contract by more than ``max_theta`` per step,
    or would need more than CHORD_MAX_STEPS further steps to reach ``step_tol``."""
    if not prev_step < np.inf or prev_step <= 0.0:
        return False
    theta = step / prev_step
    if theta >= max_theta:
        return True
    if step <= step_tol or theta <= 0.0:
        return False
    return np.log(step_tol / step) / np.log(theta) > CHORD_MAX_STEPS


CHORD_MAX_STEPS = 6.0
chord_too_slow = _chord_too_slow  # the name the backends share (pcmkit.rod.reference)


@njit(**_JIT)
def newton_solve(
    nodes, p_plat, R_plat, inputs, solve_kind, cols, units, data, force, moment, settings,
    lin_Phi, lin_LU, lin_piv, lin_valid, info, tips_out,
):
    """The whole Newton solve in compiled code (same algorithm as pcmkit.solve._newton_py).

    data: the robot (pcmkit.engine.RobotData); force, moment: the load at the platform
    reference point, its weight included; settings: pcmkit.engine.NewtonSettings.

    max_fresh: at most this many fresh Jacobian evaluations (status ST_MAX_JAC beyond).
    stall_limit: give up (ST_STALLED) when this many fresh Jacobians in a row each find the
    residual norm above stall_ratio times the one at the fresh Jacobian before (0: never).

    nodes, p_plat, R_plat, inputs are updated in place to the last accepted iterate.
    solve_kind: 0 forward, 1 inverse (columns given by ``cols``; their SI units ``units``).
    lin_*: the stored linearisation (transition matrices, LU of the scaled Jacobian over
    ``cols``, pivots); lin_valid[0] = 1 if usable on entry, set to 1 on exit when updated.
    info (out): [status, iterations, jacobian evaluations, residual norm].
    tips_out (out): (N, 13) rod tip states at the returned iterate.
    """
    rod_input, Bm, nz, z_off, Ls = data.rod_input, data.Bm, data.nz, data.z_off, data.Ls
    jac_steps = data.jac_steps
    (tol, step_tol, max_iterations, max_fresh, stall_limit, stall_ratio, chord_contraction,
     max_rotation_step) = settings
    N = nodes.shape[0]
    S = nodes.shape[1]
    Nz = 0
    for i in range(N):
        Nz += nz[i]
    n_inputs = inputs.shape[0]
    nr = Nz + 6
    nfull = nr + n_inputs
    nc = cols.shape[0]
    res = np.zeros(nr)
    defects = np.zeros((N, max(S - 1, 0), 12))
    tips = np.zeros((N, 13))
    res_t = np.zeros(nr)
    defects_t = np.zeros((N, max(S - 1, 0), 12))
    tips_t = np.zeros((N, 13))
    J = np.zeros((nr, nfull))
    dummyJ = np.zeros((1, 1))
    pos = np.zeros((N, 3))
    dpos = np.zeros((N, 3))
    length = np.zeros(N)
    dlength = np.zeros(N)
    pos_t = np.zeros((N, 3))
    dpos_t = np.zeros((N, 3))
    length_t = np.zeros(N)
    dlength_t = np.zeros(N)
    out = np.zeros(2)
    out_t = np.zeros(2)
    ds = np.zeros(nc)
    neg = np.zeros(nc)
    full = np.zeros(nfull)
    trial_nodes = np.empty_like(nodes)
    trial_p = np.empty(3)
    trial_R = np.empty((3, 3))
    trial_in = np.empty(n_inputs)
    dbase = np.zeros((N, 3))
    dlen = np.zeros(N)
    rotv = np.zeros(3)
    need_fresh = lin_valid[0] == 0
    it = 0
    njev = 0
    prev_step = np.inf
    have_ev = False
    rlin = np.zeros(nr)
    norm = np.inf
    merit = np.inf
    fresh_norm = np.inf
    stalls = 0
    # the modes as runtime ints: numba compiles a callee once per literal argument value
    mode_fresh, mode_stored = np.int64(MODE_FRESH), np.int64(MODE_STORED)
    while True:
        fresh = need_fresh
        if fresh and njev >= max_fresh:
            info[0], info[1], info[2], info[3] = ST_MAX_JAC, it, njev, norm
            return
        if fresh:
            ok, rl = _eval_into(nodes, inputs, p_plat, R_plat, mode_fresh, data, jac_steps,
                                force, moment, res, defects, J, lin_Phi, tips, pos, dpos, length,
                                dlength, out)
            if not ok:
                info[0], info[1], info[2], info[3] = ST_BAD_LENGTH, it, njev, np.inf
                return
            _copy1(rlin, rl)
            njev += 1
            if out[0] > stall_ratio * fresh_norm:
                stalls += 1
            else:
                stalls = 0
            fresh_norm = out[0]
            if stall_limit > 0 and stalls >= stall_limit:
                info[0], info[1], info[2], info[3] = ST_STALLED, it, njev, out[0]
                return
            for a in range(nr):
                for b in range(nc):
                    lin_LU[a, b] = J[a, cols[b]] * units[b]
            if not lu_factor(lin_LU, lin_piv):
                lin_valid[0] = 0
                info[0], info[1], info[2], info[3] = ST_SINGULAR, it, njev, out[0]
                return
            lin_valid[0] = 1
            norm, merit = out[0], out[1]
        elif not have_ev:
            ok, rl = _eval_into(nodes, inputs, p_plat, R_plat, mode_stored, data, jac_steps,
                                force, moment, res, defects, dummyJ, lin_Phi, tips, pos, dpos,
                                length, dlength, out)
            if not ok:
                info[0], info[1], info[2], info[3] = ST_BAD_LENGTH, it, njev, np.inf
                return
            _copy1(rlin, rl)
            norm, merit = out[0], out[1]
        have_ev = False
        if not np.isfinite(merit):
            info[0], info[1], info[2], info[3] = ST_NOT_FINITE, it, njev, norm
            return
        for a in range(nc):
            neg[a] = -rlin[a]
        lu_solve(lin_LU, lin_piv, neg, ds)
        step = 0.0
        finite = True
        for a in range(nc):
            if not np.isfinite(ds[a]):
                finite = False
            step = max(step, abs(ds[a]))
        if not finite:
            if fresh:
                info[0], info[1], info[2], info[3] = ST_SINGULAR, it, njev, norm
                return
            need_fresh = True
            continue
        if norm < tol and step < step_tol:
            _copy2(tips_out, tips)
            info[0], info[1], info[2], info[3] = ST_CONVERGED, it, njev, norm
            return
        if it >= max_iterations:
            info[0], info[1], info[2], info[3] = ST_MAX_ITER, it, njev, norm
            return
        if not fresh and _chord_too_slow(step, prev_step, step_tol, chord_contraction):
            need_fresh = True
            continue
        for a in range(nfull):
            full[a] = 0.0
        for b in range(nc):
            full[cols[b]] = ds[b] * units[b]
        for a in range(3):
            rotv[a] = full[Nz + 3 + a]
        rot = np.sqrt(rotv[0] ** 2 + rotv[1] ** 2 + rotv[2] ** 2)
        alpha = 1.0
        if rot > max_rotation_step:
            alpha = max_rotation_step / rot
        accepted = False
        while True:
            # trial = state + alpha * step
            _copy3(trial_nodes, nodes)
            for a in range(3):
                trial_p[a] = p_plat[a] + (alpha * full[Nz + a] if solve_kind == 0 else 0.0)
                rotv[a] = alpha * full[Nz + 3 + a]
            _rotation_step(rotv, R_plat, trial_R)
            for j in range(n_inputs):
                trial_in[j] = inputs[j] + alpha * full[nr + j]
            for i in range(N):
                dr = full[nr + rod_input[i]]
                for a in range(3):
                    dbase[i, a] = dpos[i, a] * dr
                dlen[i] = dlength[i] * dr
            robot_update(trial_nodes, lin_Phi, defects, full[:Nz], dbase, dlen, Bm, nz, z_off,
                         Ls, alpha)
            ok, rl = _eval_into(trial_nodes, trial_in, trial_p, trial_R, mode_stored, data,
                                jac_steps, force, moment, res_t, defects_t, dummyJ, lin_Phi, tips_t,
                                pos_t, dpos_t, length_t, dlength_t, out_t)
            if ok and np.isfinite(out_t[1]) and (out_t[1] <= (1.0 - 1e-4 * alpha) * merit
                                                or out_t[0] < tol):
                accepted = True
                break
            if not fresh:
                break
            alpha *= 0.5
            if alpha < 1e-6:
                info[0], info[1], info[2], info[3] = ST_LINE_SEARCH, it + 1, njev, norm
                return
        if not accepted:
            need_fresh = True
            continue
        _copy3(nodes, trial_nodes)
        _copy1(p_plat, trial_p)
        _copy2(R_plat, trial_R)
        _copy1(inputs, trial_in)
        it += 1
        prev_step = alpha * step
        need_fresh = False
        # the trial evaluation is the next chord evaluation
        _copy1(res, res_t)
        _copy3(defects, defects_t)
        _copy2(tips, tips_t)
        _copy2(pos, pos_t)
        _copy2(dpos, dpos_t)
        _copy1(length, length_t)
        _copy1(dlength, dlength_t)
        _copy1(rlin, rl)
        norm, merit = out_t[0], out_t[1]
        have_ev = True


@njit(**_JIT)
def solution_summary(R, tips, joint_axis, R_out, q_out, joint_tilt):
    """Orthonormalised platform rotation, its quaternion (w >= 0) and each rod's joint tilt.

    joint_axis : (N, 3) each distal joint's mounting axis in the platform frame (unit); the
    joint tilt is the angle between the rod's tip tangent and R_out joint_axis[i].
    Returns (parasitic angle, tilt) in rad.
    """
    # polar factor: Newton-Schulz from a nearly orthogonal R (the solver's products of
    # exponentials drift by ~1e-16 per step), the SVD otherwise
    Ro = _polar(R)
    _copy2(R_out, Ro)
    t = Ro[0, 0] + Ro[1, 1] + Ro[2, 2]
    if t > max(Ro[0, 0], max(Ro[1, 1], Ro[2, 2])):
        w = 0.5 * np.sqrt(1.0 + t)
        q_out[0] = w
        q_out[1] = (Ro[2, 1] - Ro[1, 2]) / (4 * w)
        q_out[2] = (Ro[0, 2] - Ro[2, 0]) / (4 * w)
        q_out[3] = (Ro[1, 0] - Ro[0, 1]) / (4 * w)
    else:
        i = 0
        if Ro[1, 1] > Ro[0, 0]:
            i = 1
        if Ro[2, 2] > Ro[i, i]:
            i = 2
        j = (i + 1) % 3
        k = (i + 2) % 3
        sq = 2.0 * np.sqrt(1.0 + Ro[i, i] - Ro[j, j] - Ro[k, k])
        q_out[0] = (Ro[k, j] - Ro[j, k]) / sq
        q_out[1 + i] = 0.25 * sq
        q_out[1 + j] = (Ro[j, i] + Ro[i, j]) / sq
        q_out[1 + k] = (Ro[k, i] + Ro[i, k]) / sq
    if q_out[0] < 0:
        for a in range(4):
            q_out[a] = -q_out[a]
    nq = np.sqrt(q_out[0] ** 2 + q_out[1] ** 2 + q_out[2] ** 2 + q_out[3] ** 2)
    for a in range(4):
        q_out[a] /= nq
    Rt = np.empty((3, 3))
    for i in range(tips.shape[0]):
        quat_to_rot(tips[i, 3:7], Rt)
        ax = np.empty(3)
        for a in range(3):
            ax[a] = (Ro[a, 0] * joint_axis[i, 0] + Ro[a, 1] * joint_axis[i, 1]
                     + Ro[a, 2] * joint_axis[i, 2])
        c0 = Rt[1, 2] * ax[2] - Rt[2, 2] * ax[1]
        c1 = Rt[2, 2] * ax[0] - Rt[0, 2] * ax[2]
        c2 = Rt[0, 2] * ax[1] - Rt[1, 2] * ax[0]
        dot = Rt[0, 2] * ax[0] + Rt[1, 2] * ax[1] + Rt[2, 2] * ax[2]
        joint_tilt[i] = np.arctan2(np.sqrt(c0 * c0 + c1 * c1 + c2 * c2), dot)
    vs = np.sqrt(q_out[1] ** 2 + q_out[2] ** 2 + q_out[3] ** 2)
    parasitic = 2.0 * np.arctan2(vs, abs(q_out[0]))
    tilt = np.arctan2(np.sqrt(Ro[0, 2] ** 2 + Ro[1, 2] ** 2), Ro[2, 2])
    return parasitic, tilt


@njit(**_JIT)
def sensitivity_solve(J, u_fk, u_pose, Ls, k, e, LU, piv, P, Tinv, Kst, dq, dpar):
    """Pose sensitivities at a converged solution from its exact full Jacobian.

    J : (nr, nr + n) Jacobian with columns [z, p_P, phi_P, inputs] (robot_linearize).
    u_fk : (nr,) units of the FK columns; u_pose (6,) of the pose unknowns among them.
    Ls : moment scale of the balance rows; k : number of principal pose components (3 or
    6, = n); e : (4,) the platform quaternion.
    Outputs: LU, piv the LU of the scaled FK solver Jacobian A = J[:, :nr] u_fk;
    P (6, n + 6) = d(pose)/d(inputs, wrench) in SI, -(A^-1 [J_inputs, B_w])[pose rows] u_pose
    (B_w: -I on the force rows, -I/Ls on the moment rows); Tinv (k, k) = P[:k, :n]^-1;
    Kst (6, 6) = P[:, n:]^-1; dq (4, n) = 1/2 [0, w_j] (x) e for the columns w_j of P[3:, :n];
    dpar (3, 3) = P[3:, :n] Tinv (if k == 3).
    Returns 0, or 1 if A is singular, 2 if P[:k, :n] is (the later outputs unset), 3 if the
    compliance is (Kst = inf).
    """
    nr = J.shape[0]
    n = J.shape[1] - nr
    Nz = nr - 6
    for a in range(nr):
        for b in range(nr):
            LU[a, b] = J[a, b] * u_fk[b]
    if not lu_factor(LU, piv):
        return 1
    m = n + 6
    X = np.zeros((nr, m))
    for a in range(nr):
        for b in range(n):
            X[a, b] = J[a, nr + b]
    for b in range(3):
        X[Nz + b, n + b] = -1.0
        X[Nz + 3 + b, n + 3 + b] = -1.0 / Ls
    for kk in range(nr):
        p = piv[kk]
        if p != kk:
            for b in range(m):
                t = X[kk, b]
                X[kk, b] = X[p, b]
                X[p, b] = t
    for i in range(nr):
        for j in range(i):
            f = LU[i, j]
            if f != 0.0:
                for b in range(m):
                    X[i, b] -= f * X[j, b]
    for i in range(nr - 1, -1, -1):
        for j in range(i + 1, nr):
            f = LU[i, j]
            if f != 0.0:
                for b in range(m):
                    X[i, b] -= f * X[j, b]
        inv = 1.0 / LU[i, i]
        for b in range(m):
            X[i, b] *= inv
    for a in range(6):
        for b in range(m):
            P[a, b] = -X[Nz + a, b] * u_pose[a]
    for j in range(n):
        w0, w1, w2 = P[3, j], P[4, j], P[5, j]
        dq[0, j] = 0.5 * (-w0 * e[1] - w1 * e[2] - w2 * e[3])
        dq[1, j] = 0.5 * (w0 * e[0] + w1 * e[3] - w2 * e[2])
        dq[2, j] = 0.5 * (w1 * e[0] + w2 * e[1] - w0 * e[3])
        dq[3, j] = 0.5 * (w2 * e[0] + w0 * e[2] - w1 * e[1])
    if not _small_inverse(P[:k, :n], Tinv):
        return 2
    if k == 3:
        for a in range(3):
            for b in range(3):
                s = 0.0
                for j in range(n):
                    s += P[3 + a, j] * Tinv[j, b]
                dpar[a, b] = s
    if not _small_inverse(P[:, n:], Kst):
        for a in range(6):
            for b in range(6):
                Kst[a, b] = np.inf
        return 3
    return 0

"""Plain-NumPy reference of :mod:`pcmkit.engine.kernels` (same layouts, same signatures).

Written for reading, not for speed: matrices instead of unrolled loops, and the
variational equations from a complex-step Jacobian of the right-hand side instead of the
hand-derived directional derivatives of the kernel. Tests check both agree; the benchmark
runs the whole solver on this module to measure what compilation buys.
"""

from __future__ import annotations

import numpy as np

N_STATE = 13
N_XI = 12
SPHERICAL, CLAMPED, FREE_TWIST = 0, 1, 2
MODE_RESIDUAL, MODE_STORED, MODE_FRESH = 0, 1, 2


def hat(v):
    """Skew matrix with hat(a) b = a x b."""
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]], dtype=v.dtype)


def quat_to_rot(q, R=None):
    """Rotation matrix of q / |q| (analytic in q, so complex steps work)."""
    w, x, y, z = q / np.sqrt(q @ q)
    out = np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])
    if R is not None:
        R[:] = out
    return out


def quat_mul(a, b, out=None):
    a0, av = a[0], a[1:]
    b0, bv = b[0], b[1:]
    res = np.concatenate([[a0 * b0 - av @ bv], a0 * bv + b0 * av + np.cross(av, bv)])
    if out is not None:
        out[:] = res
    return res


def quat_exp(v, out=None):
    th = np.linalg.norm(v)
    res = (np.concatenate([[np.cos(th / 2)], np.sin(th / 2) * v / th]) if th > 1e-12
           else np.concatenate([[1.0], 0.5 * v]))
    if out is not None:
        out[:] = res
    return res


def quat_log(q, out=None):
    q = q if q[0] >= 0 else -q
    s = np.linalg.norm(q[1:])
    res = 2 * q[1:] / q[0] if s < 1e-12 else 2 * np.arctan2(s, q[0]) * q[1:] / s
    if out is not None:
        out[:] = res
    return res


def rod_rhs(y, prm, dy=None):
    """dy/ds; works for complex y (complex-step differentiation)."""
    p, q, n, m = y[0:3], y[3:7], y[7:10], y[10:13]
    R = quat_to_rot(q)
    u = prm[0:3] * (R.T @ m)
    v = prm[3:6] * (R.T @ n) + np.array([0, 0, 1.0]) if prm[9] > 0.5 else np.array([0, 0, 1.0])
    pd = R @ v
    qd = 0.5 * quat_mul(q, np.concatenate([[0.0], u]))
    nd = -prm[6:9] + 0 * p[0]
    md = -np.cross(pd, n)
    res = np.concatenate([pd, qd, nd, md])
    if dy is not None:
        dy[:] = res
    return res


def rhs_jacobian(y, prm):
    """13 x 13 Jacobian of rod_rhs by complex-step differentiation (exact to rounding)."""
    h = 1e-30
    A = np.empty((N_STATE, N_STATE))
    for j in range(N_STATE):
        yc = y.astype(complex)
        yc[j] += 1j * h
        A[:, j] = rod_rhs(yc, prm).imag / h
    return A


def integrate(y0, length, nsteps, prm, traj):
    h = length / nsteps
    y = np.array(y0, dtype=float)
    store = traj.shape[0] == nsteps + 1
    if store:
        traj[0] = y
    for i in range(nsteps):
        k1 = rod_rhs(y, prm)
        k2 = rod_rhs(y + 0.5 * h * k1, prm)
        k3 = rod_rhs(y + 0.5 * h * k2, prm)
        k4 = rod_rhs(y + h * k3, prm)
        y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        if store:
            traj[i + 1] = y
    return y


def integrate_with_transition(y0, length, nsteps, prm, y_end, Phi):
    """RK4 of the state and of W' = A(y) W (+ f/length on the length column)."""
    h = length / nsteps
    y = np.array(y0, dtype=float)
    # columns: p (3), theta (3), n (3), m (3), length (1)
    W = np.zeros((N_STATE, 13))
    W[0:3, 0:3] = np.eye(3)
    for j in range(3):
        e = np.zeros(4)
        e[1 + j] = 0.5
        W[3:7, 3 + j] = quat_mul(y[3:7], e)
    W[7:10, 6:9] = np.eye(3)
    W[10:13, 9:12] = np.eye(3)
    force_col = np.zeros(13)
    force_col[12] = 1.0 / length

    def deriv(yy, WW):
        f = rod_rhs(yy, prm)
        return f, rhs_jacobian(yy, prm) @ WW + np.outer(f, force_col)

    for _ in range(nsteps):
        k1, K1 = deriv(y, W)
        k2, K2 = deriv(y + 0.5 * h * k1, W + 0.5 * h * K1)
        k3, K3 = deriv(y + 0.5 * h * k2, W + 0.5 * h * K2)
        k4, K4 = deriv(y + h * k3, W + h * K3)
        y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        W = W + h / 6 * (K1 + 2 * K2 + 2 * K3 + K4)
    y_end[:] = y
    qc = y[3:7] * np.array([1, -1, -1, -1]) / (y[3:7] @ y[3:7])
    Phi[0:3] = W[0:3]
    Phi[3:6] = np.array([2 * quat_mul(qc, W[3:7, j])[1:] for j in range(13)]).T
    Phi[6:9] = W[7:10]
    Phi[9:12] = W[10:13]


def _rot_log(R):
    c = np.clip(0.5 * (np.trace(R) - 1), -1, 1)
    ax = 0.5 * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    s = np.linalg.norm(ax)
    return ax if s < 1e-12 else ax * np.arctan2(s, c) / s


def _jl_inv(e):
    th = np.linalg.norm(e)
    Kx = hat(e)
    coef = 1 / 12 if th < 1e-6 else (1 - th * np.sin(th) / (2 * (1 - np.cos(th)))) / th**2
    return np.eye(3) - 0.5 * Kx + coef * Kx @ Kx


def tip_rows(tip, p_plat, R_plat, attach, attach_R, joint, reduced, Ls):
    """Residual rows of one rod at its tip, D = dr/dxi_tip and E = dr/d(p_P, phi_P)."""
    R = quat_to_rot(tip[3:7])
    m = tip[10:13]
    b = R_plat @ attach
    rows, Ds, Es = [tip[0:3] - p_plat - b], [np.hstack([np.eye(3), np.zeros((3, 9))])], \
        [np.hstack([-np.eye(3), hat(b)])]
    mb = R.T @ m
    t = R_plat @ attach_R[:, 2]
    w = R.T @ t

    def moment_rows(idx):
        return (mb[idx] / Ls,
                np.hstack([np.zeros((len(idx), 3)), hat(mb)[idx], np.zeros((len(idx), 3)),
                           R.T[idx]]) / Ls,
                np.zeros((len(idx), 6)))

    def align_rows():
        return (w[:2] * Ls, np.hstack([np.zeros((2, 3)), hat(w)[:2], np.zeros((2, 6))]) * Ls,
                np.hstack([np.zeros((2, 3)), -(R.T @ hat(t))[:2]]) * Ls)

    if reduced:
        parts = [moment_rows([0, 1])] if joint == SPHERICAL else [align_rows()]
    elif joint == SPHERICAL:
        parts = [(m / Ls, np.hstack([np.zeros((3, 9)), np.eye(3) / Ls]), np.zeros((3, 6)))]
    elif joint == CLAMPED:
        e = _rot_log(R.T @ R_plat @ attach_R)
        Jli = _jl_inv(e)
        parts = [(e * Ls, np.hstack([np.zeros((3, 3)), -Jli * Ls, np.zeros((3, 6))]),
                  np.hstack([np.zeros((3, 3)), Jli @ R.T * Ls]))]
    else:
        parts = [align_rows(), moment_rows([2])]
    for r, D, E in parts:
        rows.append(r)
        Ds.append(D)
        Es.append(E)
    return np.concatenate(rows), np.vstack(Ds), np.vstack(Es)


def robot_linearize(
    data, nodes, seg_len, dseg_dinput, nsteps, jac_steps, dbase_dinput, p_plat, R_plat,
    force, moment, mode, res, defects, J, Phi_store, tips,
):
    """Same contract as pcmkit.engine.kernels.robot_linearize."""
    prm, rod_input, Bm, nz, z_off = data.prm, data.rod_input, data.Bm, data.nz, data.z_off
    joint, reduced, attach, attach_R, Ls = (data.joint, data.reduced, data.attach,
                                            data.attach_R, data.Ls)
    want_jac = mode == MODE_FRESH
    N, S = nodes.shape[0], nodes.shape[1]
    Nz = res.shape[0] - 6
    scale = np.concatenate([np.ones(3), Ls * np.ones(3), np.ones(3), np.ones(3) / Ls])
    rlin = np.zeros(Nz + 6)
    if want_jac:
        J[:] = 0.0
    fsum = -np.asarray(force, dtype=float)
    msum = -np.asarray(moment, dtype=float)
    if data.has_com:  # the weight at the centre of mass
        rc = R_plat @ data.platform_com
        msum = msum - np.cross(rc, data.gravity_force)
    Phi = np.zeros((12, 13))
    for i in range(N):
        A = np.hstack([np.eye(12), np.zeros((12, 1))])
        c = np.zeros(12)
        y = None
        for k in range(S):
            yend = np.zeros(13)
            if mode == MODE_STORED:
                yend = integrate(nodes[i, k], seg_len[i], nsteps, prm[i], np.empty((0, 13)))
                Phi = Phi_store[i, k]
                A = np.hstack([Phi[:, :12] @ A[:, :12], Phi[:, :12] @ A[:, 12:] + Phi[:, 12:]])
                c = Phi[:, :12] @ c
            elif want_jac:
                integrate_with_transition(nodes[i, k], seg_len[i], jac_steps, prm[i], yend, Phi)
                if jac_steps != nsteps:
                    yend = integrate(nodes[i, k], seg_len[i], nsteps, prm[i], np.empty((0, 13)))
                # same contract as the kernel: columns that cannot matter are zero
                if k == 0:
                    Phi[:, 3:6] = 0.0   # the clamp's orientation is given
                if dseg_dinput[i] == 0.0:
                    Phi[:, 12] = 0.0    # the length is not an input
                Phi_store[i, k] = Phi
                A = np.hstack([Phi[:, :12] @ A[:, :12], Phi[:, :12] @ A[:, 12:] + Phi[:, 12:]])
                c = Phi[:, :12] @ c
            else:
                yend = integrate(nodes[i, k], seg_len[i], nsteps, prm[i], np.empty((0, 13)))
            if k < S - 1:
                nd = nodes[i, k + 1]
                d = np.concatenate([
                    yend[0:3] - nd[0:3],
                    quat_log(quat_mul(nd[3:7] * np.array([1, -1, -1, -1]), yend[3:7])),
                    yend[7:10] - nd[7:10], yend[10:13] - nd[10:13]])
                defects[i, k] = d * scale
                c = c + d
            y = yend
        tips[i] = y
        r, D, E = tip_rows(y, p_plat, R_plat, attach[i], attach_R[i], joint[i], reduced[i], Ls)
        zo, nzi = z_off[i], nz[i]
        res[zo:zo + nzi] = r
        n, m = y[7:10], y[10:13]
        arm = y[0:3] - p_plat
        fsum = fsum + n
        msum = msum + np.cross(arm, n) + m
        if mode == MODE_RESIDUAL:
            continue
        Q = np.zeros((6, 12))
        Q[0:3, 6:9] = np.eye(3)
        Q[3:6, 0:3] = -hat(n) / Ls
        Q[3:6, 6:9] = hat(arm) / Ls
        Q[3:6, 9:12] = np.eye(3) / Ls
        colz = np.zeros((12, nzi))
        colz[6:9, 0:3] = np.eye(3)
        colz[9:12, 3:] = Bm[i][:, :nzi - 3]
        Az = A[:, :12] @ colz
        Ain = A[:, 0:3] @ dbase_dinput[i] + A[:, 12] * dseg_dinput[i]
        ji = rod_input[i]
        rlin[zo:zo + nzi] = r + D @ c
        if mode == MODE_STORED:
            rlin[Nz:] += Q @ c
            continue
        J[zo:zo + nzi, zo:zo + nzi] = D @ Az
        J[zo:zo + nzi, Nz:Nz + 6] = E
        J[zo:zo + nzi, Nz + 6 + ji] += D @ Ain
        rlin[Nz:] += Q @ c
        J[Nz:, zo:zo + nzi] = Q @ Az
        J[Nz:, Nz + 6 + ji] += Q @ Ain
        J[Nz + 3:Nz + 6, Nz:Nz + 3] += hat(n) / Ls
    if want_jac and data.has_com:
        W = data.gravity_force
        J[Nz + 3:, Nz + 3:Nz + 6] += -hat(W) @ hat(rc) / Ls
    res[Nz:Nz + 3] = fsum
    res[Nz + 3:] = msum / Ls
    if mode != MODE_RESIDUAL:
        rlin[Nz:] += res[Nz:]
        return rlin
    return res.copy()


def robot_update(nodes, Phi_store, defects, dz, dbase, dlen, Bm, nz, z_off, Ls, alpha):
    """Same contract as pcmkit.engine.kernels.robot_update."""
    N, S = nodes.shape[0], nodes.shape[1]
    unscale = np.concatenate([np.ones(3), np.ones(3) / Ls, np.ones(3), Ls * np.ones(3)])
    for i in range(N):
        zo, nzi = z_off[i], nz[i]
        dX = np.concatenate([dbase[i], np.zeros(3), dz[zo:zo + 3],
                             Bm[i][:, :nzi - 3] @ dz[zo + 3:zo + nzi]])
        nodes[i, 0, 7:13] += alpha * dX[6:12]
        for k in range(S - 1):
            dX = Phi_store[i, k][:, :12] @ dX + Phi_store[i, k][:, 12] * dlen[i] / S \
                + defects[i, k] * unscale
            node = nodes[i, k + 1]
            node[0:3] += alpha * dX[0:3]
            node[7:13] += alpha * dX[6:12]
            qn = quat_mul(node[3:7], quat_exp(alpha * dX[3:6]))
            node[3:7] = qn / np.linalg.norm(qn)


def rod_shapes(nodes, seg_len, nsteps, prm, outer_radius, Y, strain, curvature):
    """Same contract as pcmkit.engine.kernels.rod_shapes."""
    N, S = nodes.shape[0], nodes.shape[1]
    for i in range(N):
        parts = []
        for k in range(S):
            traj = np.empty((nsteps + 1, N_STATE))
            integrate(nodes[i, k], seg_len[i], nsteps, prm[i], traj)
            parts.append(traj if k == 0 else traj[1:])
        Yi = np.concatenate(parts)
        Yi[:, 3:7] /= np.linalg.norm(Yi[:, 3:7], axis=1, keepdims=True)
        Y[i] = Yi
        for j in range(Yi.shape[0]):
            u = prm[i, 0:3] * (quat_to_rot(Yi[j, 3:7]).T @ Yi[j, 10:13])
            curvature[i, j] = u
            strain[i, j] = outer_radius[i] * np.hypot(u[0], u[1])


def rod_stresses(Y, section, stress):
    """Same contract as pcmkit.engine.kernels.rod_stresses."""
    from .stress import von_mises_stress

    for i in range(Y.shape[0]):
        t = np.array([quat_to_rot(q)[:, 2] for q in Y[i, :, 3:7]])
        stress[i] = von_mises_stress(Y[i, :, 7:10], Y[i, :, 10:13], t, *section[i])


def predict_state(w, H, nodes, position, R, inputs):
    """Weighted sum of packed states, unpacked (see pcmkit.engine.kernels.predict_state)."""
    v = w @ H[len(H) - len(w):]
    n = nodes.size
    nodes[:] = v[:n].reshape(nodes.shape)
    q = nodes[:, :, 3:7]
    q /= np.linalg.norm(q, axis=2, keepdims=True)
    position[:] = v[n:n + 3]
    A = v[n + 3:n + 12].reshape(3, 3)
    B = A
    for _ in range(8):
        err = np.max(np.abs(B.T @ B - np.eye(3)))
        if err < 1e-15 or err > 0.1:
            break
        B = 1.5 * B - 0.5 * B @ B.T @ B
    if not err < 1e-15:  # far from orthogonal: the polar factor from the SVD
        U, _, Vt = np.linalg.svd(A)
        B = U @ Vt
    R[:] = B
    inputs[:] = v[n + 12:]


def solution_summary(R, tips, joint_axis, R_out, q_out, joint_tilt):
    """Same contract as pcmkit.engine.kernels.solution_summary: the polar factor of R, its
    quaternion (w >= 0), each rod's joint tilt from R_out joint_axis[i]; (parasitic, tilt)."""
    U, _, Vt = np.linalg.svd(R)  # the orthogonal polar factor
    Ro = U @ Vt
    R_out[:] = Ro
    # quaternion from the largest of w^2, x^2, y^2, z^2 (numerically safe everywhere)
    d = np.array([1 + Ro[0, 0] + Ro[1, 1] + Ro[2, 2], 1 + Ro[0, 0] - Ro[1, 1] - Ro[2, 2],
                  1 - Ro[0, 0] + Ro[1, 1] - Ro[2, 2], 1 - Ro[0, 0] - Ro[1, 1] + Ro[2, 2]])
    k = int(np.argmax(d))
    r = 0.5 * np.sqrt(d[k])
    skew = [Ro[2, 1] - Ro[1, 2], Ro[0, 2] - Ro[2, 0], Ro[1, 0] - Ro[0, 1]]
    q = np.empty(4)
    if k == 0:
        q[:] = r, *(np.array(skew) / (4 * r))
    else:
        i = k - 1
        j, m = (i + 1) % 3, (i + 2) % 3
        q[0] = skew[i] / (4 * r)
        q[1 + i] = r
        q[1 + j] = (Ro[j, i] + Ro[i, j]) / (4 * r)
        q[1 + m] = (Ro[m, i] + Ro[i, m]) / (4 * r)
    q *= np.sign(q[0]) if q[0] != 0 else 1.0
    q_out[:] = q / np.linalg.norm(q)
    for i in range(tips.shape[0]):
        t = quat_to_rot(tips[i, 3:7])[:, 2]
        ax = Ro @ joint_axis[i]
        joint_tilt[i] = np.arctan2(np.linalg.norm(np.cross(t, ax)), t @ ax)
    parasitic = 2.0 * np.arctan2(np.linalg.norm(q_out[1:]), abs(q_out[0]))
    tilt = np.arctan2(np.hypot(Ro[0, 2], Ro[1, 2]), Ro[2, 2])
    return parasitic, tilt


def extrapolation_weights(cs, c_new, order, min_cos, max_ratio, w):
    """Lagrange weights along the straight tail of cs (see the kernel of the same name)."""
    d_new = c_new - cs[-1]
    l_new = float(np.linalg.norm(d_new))
    if len(cs) < 2 or l_new == 0.0:
        return 0
    pos, prev, prev_l = [0.0], d_new, l_new
    for k in range(len(cs) - 1, 0, -1):
        if len(pos) > order:
            break
        d = cs[k] - cs[k - 1]
        ln = float(np.linalg.norm(d))
        if ln == 0.0:
            break
        ratio = prev_l / ln
        if float(d @ prev) / (ln * prev_l) < min_cos or not 1 / max_ratio <= ratio <= max_ratio:
            break
        pos.append(pos[-1] - ln)
        prev, prev_l = d, ln
    if len(pos) < 2:
        return 0
    ts = np.array(pos[::-1])
    for a in range(len(ts)):
        others = np.delete(ts, a)
        w[a] = np.prod((l_new - others) / (ts[a] - others))
    return len(ts)


def sensitivity_solve(J, u_fk, u_pose, Ls, k, e, LU, piv, P, Tinv, Kst, dq, dpar):
    """NumPy twin of the kernels' sensitivity_solve (LAPACK through scipy-free numpy)."""
    nr = J.shape[0]
    n = J.shape[1] - nr
    Nz = nr - 6
    A = J[:, :nr] * u_fk
    # the factorisation in the kernels' convention (partial pivoting, piv[k] = swapped row)
    LU[:, :] = A
    piv[:] = np.arange(nr)
    for c in range(nr):
        p = c + int(np.argmax(np.abs(LU[c:, c])))
        piv[c] = p
        if not abs(LU[p, c]) > 1e-14 * np.abs(A).max():
            return 1
        if p != c:
            LU[[c, p]] = LU[[p, c]]
        LU[c + 1:, c] /= LU[c, c]
        LU[c + 1:, c + 1:] -= np.outer(LU[c + 1:, c], LU[c, c + 1:])
    B = np.zeros((nr, n + 6))
    B[:, :n] = J[:, nr:]
    B[Nz:Nz + 3, n:n + 3] = -np.eye(3)
    B[Nz + 3:, n + 3:] = -np.eye(3) / Ls
    X = np.linalg.solve(A, B)
    P[:, :] = -X[Nz:] * u_pose[:, None]
    w = P[3:, :n]
    dq[0] = 0.5 * (-w[0] * e[1] - w[1] * e[2] - w[2] * e[3])
    dq[1] = 0.5 * (w[0] * e[0] + w[1] * e[3] - w[2] * e[2])
    dq[2] = 0.5 * (w[1] * e[0] + w[2] * e[1] - w[0] * e[3])
    dq[3] = 0.5 * (w[2] * e[0] + w[0] * e[2] - w[1] * e[1])
    try:
        Tinv[:, :] = np.linalg.inv(P[:k, :n])
    except np.linalg.LinAlgError:
        return 2
    if k == 3:
        dpar[:, :] = w @ Tinv
    try:
        Kst[:, :] = np.linalg.inv(P[:, n:])
    except np.linalg.LinAlgError:
        Kst[:, :] = np.inf
        return 3
    return 0


SV_LANES = 8


def sv_work_size(m, n):
    """Same contract as pcmkit.engine.kernels.sv_work_size."""
    return max(m, n) * min(m, n) + 12 * min(m, n) + 4 * SV_LANES + 2 * max(m, n)


def _sv(A):
    """Singular values of A (descending) by LAPACK; NaN if A has a NaN or infinite entry."""
    A = np.asarray(A, dtype=float)
    if not np.isfinite(A).all():
        return np.full(min(A.shape), np.nan)
    return np.linalg.svd(A, compute_uv=False)


def sv_extremes(A, work):
    """NumPy twin of the kernels' sv_extremes: (largest, smallest) singular value of A."""
    sv = _sv(A)
    return float(sv[0]), float(sv[-1])


def sv_all(A, work, out):
    """NumPy twin of the kernels' sv_all: the min(m, n) singular values, descending."""
    out[:] = _sv(A)


KIND_LINEAR, KIND_ROTARY, KIND_FEED = 0, 1, 2
CHORD_MAX_STEPS = 6.0


def base_frames(inputs, data, pos, dpos, length, dlength):
    """Same contract as pcmkit.engine.kernels.base_frames: the actuator kinematics of every
    rod (``data`` a pcmkit.engine.RobotData)."""
    rho = np.asarray(inputs, dtype=float)[data.rod_input]
    kind = data.kind
    linear, rotary, feed = kind == KIND_LINEAR, kind == KIND_ROTARY, kind == KIND_FEED
    arm = data.arm[:, None]
    c, s = np.cos(rho)[:, None], np.sin(rho)[:, None]
    pos[:] = np.where(linear[:, None], data.origin + rho[:, None] * data.direction,
                      data.origin + arm * (c * data.direction + s * data.normal))
    dpos[:] = np.where(linear[:, None], data.direction,
                       arm * (-s * data.direction + c * data.normal))
    pos[feed] = data.origin[feed]
    dpos[feed] = 0.0
    length[:] = np.where(feed, rho, data.rod_length)
    dlength[:] = np.where(feed, 1.0, 0.0)
    assert np.all(linear | rotary | feed)


def lu_factor(A, piv):
    """Same contract as pcmkit.engine.kernels.lu_factor (LAPACK's getrf by scipy): A is
    overwritten by its LU, ``piv`` by the row interchanges; False if a pivot is below
    1e-14 times the largest entry of A."""
    import scipy.linalg

    amax = float(np.abs(A).max()) if A.size else 0.0
    lu, p = scipy.linalg.lu_factor(A, check_finite=False)
    A[:] = lu
    piv[:] = p
    return bool(np.all(np.abs(np.diag(lu)) > 1e-14 * amax))


def lu_solve(LU, piv, b, x):
    """Same contract as pcmkit.engine.kernels.lu_solve: x = A^-1 b from lu_factor's output."""
    import scipy.linalg

    x[:] = scipy.linalg.lu_solve((LU, piv), b, check_finite=False)


def chord_too_slow(step, prev_step, step_tol, max_theta):
    """Same contract as pcmkit.engine.kernels.chord_too_slow: refresh the Jacobian when chord
    steps contract by more than ``max_theta`` per step, or would need more than
    CHORD_MAX_STEPS further steps to reach ``step_tol``."""
    if not prev_step < np.inf or prev_step <= 0.0:
        return False
    theta = step / prev_step
    if theta >= max_theta:
        return True
    if step <= step_tol or theta <= 0.0:
        return False
    return float(np.log(step_tol / step) / np.log(theta)) > CHORD_MAX_STEPS

"""The rod equations and their RK4 integration: one rod, batches, shapes, stresses.

Part of :mod:`pcmkit.engine.kernels` (array layouts and equations there)."""

from __future__ import annotations

import numpy as np
from numba import njit

from ._base import _JIT, KB, N_PRM, N_STATE
from .rotations import _rot, quat_to_rot


# ----------------------------------------------------------------------------- right-hand side
@njit(**_JIT)
def rod_rhs(y, prm, dy):
    """Right-hand side dy/ds of the rod ODE at state y (13) with parameters prm (10)."""
    d = _f(y[3], y[4], y[5], y[6], y[7], y[8], y[9], y[10], y[11], y[12], prm)
    for r in range(N_STATE):
        dy[r] = d[r]


@njit(**_JIT)
def _f(w, x, yq, z, n0, n1, n2, m0, m1, m2, prm):
    """Right-hand side of the rod ODE on scalars (p does not enter): returns
    (p', q', n', m') as a 13-tuple."""
    return _fs(w, x, yq, z, n0, n1, n2, m0, m1, m2, prm[0], prm[1], prm[2], prm[3], prm[4],
               prm[5], prm[6], prm[7], prm[8], prm[9] > 0.5)


@njit(**_JIT)
def _fs(w, x, yq, z, n0, n1, n2, m0, m1, m2, k0, k1, k2, e0, e1, e2, f0, f1, f2, cos):
    """_f with the rod parameters as scalars (prm[0:9], cos = prm[9] > 0.5)."""
    s, R00, R01, R02, R10, R11, R12, R20, R21, R22 = _rot(w, x, yq, z)
    u0 = k0 * (R00 * m0 + R10 * m1 + R20 * m2)
    u1 = k1 * (R01 * m0 + R11 * m1 + R21 * m2)
    u2 = k2 * (R02 * m0 + R12 * m1 + R22 * m2)
    if cos:
        v0 = e0 * (R00 * n0 + R10 * n1 + R20 * n2)
        v1 = e1 * (R01 * n0 + R11 * n1 + R21 * n2)
        v2 = e2 * (R02 * n0 + R12 * n1 + R22 * n2) + 1.0
    else:
        v0 = 0.0
        v1 = 0.0
        v2 = 1.0
    pd0 = R00 * v0 + R01 * v1 + R02 * v2
    pd1 = R10 * v0 + R11 * v1 + R12 * v2
    pd2 = R20 * v0 + R21 * v1 + R22 * v2
    return (pd0, pd1, pd2,
            0.5 * (-x * u0 - yq * u1 - z * u2),
            0.5 * (w * u0 + yq * u2 - z * u1),
            0.5 * (w * u1 - x * u2 + z * u0),
            0.5 * (w * u2 + x * u1 - yq * u0),
            -f0, -f1, -f2,
            -(pd1 * n2 - pd2 * n1),
            -(pd2 * n0 - pd0 * n2),
            -(pd0 * n1 - pd1 * n0))


# State integration in vector lanes: the segments (columns) are the lanes of blocks of KB,
# each block SROWS rows of KB floats in one flat buffer W (row r of lane c of block b at
# b SBLOCK + r KB + c): the state (rows 0-12), then the step size h, the inverse
# stiffnesses 1/EI, 1/EI, 1/GJ, 1/GA, 1/GA, 1/EA and the distributed force f. A block's
# lane loop (a whole RK4 step) has the fixed trip count KB and no branch, so LLVM
# vectorises it across the segments without runtime checks, as _make_kstage. Padding lanes
# hold the identity quaternion, zero forces and step size 0. Rods without distributed load
# (n constant along a segment) have blocks and stage code of their own, Kirchhoff ones
# (v = e3: _batch_run_kh) and Cosserat ones (_batch_run_ch), both from one RK4 loop
# (_make_const_force_run); the others (_batch_run_gen) take the blocks after them.
SROWS = 24
SBLOCK = SROWS * KB
_SR_H = 13  # row of h
_SR_K = 14  # rows of 1/EI, 1/EI, 1/GJ
_SR_E = 17  # rows of 1/GA, 1/GA, 1/EA (0 on Kirchhoff lanes: v = e3 exactly)
_SR_F = 20  # rows of f


@njit(**_JIT)
def _batch_is_general(P, j):
    """Column j of P needs _batch_run_gen: a distributed load."""
    return P[6, j] != 0.0 or P[7, j] != 0.0 or P[8, j] != 0.0


@njit(**_JIT)
def _batch_class(P, j):
    """The kernel of column j of P: 0 _batch_run_kh (Kirchhoff, no distributed load),
    1 _batch_run_ch (Cosserat, no distributed load), 2 _batch_run_gen (distributed load)."""
    if _batch_is_general(P, j):
        return 2
    return 1 if P[9, j] > 0.5 else 0


@njit(**_JIT)
def _batch_pack(Y, hs, P):
    """The work buffer of _batch_run for the columns of Y (13, M) with step sizes hs (M) and
    rod parameters P (10, M); returns (W, off, nbk, nbc, nb): off[j] the offset of column
    j's lane; the columns of Kirchhoff rods without distributed load first (blocks 0 to
    nbk - 1, _batch_run_kh), then the Cosserat ones without (nbk to nbc - 1, _batch_run_ch),
    then the others (nbc to nb - 1, _batch_run_gen). So a column's path and arithmetic
    depend on its own parameters only, not on the other columns."""
    M = Y.shape[1]
    count = np.zeros(3, dtype=np.int64)
    for j in range(M):
        count[_batch_class(P, j)] += 1
    nbk = (count[0] + KB - 1) // KB
    nbc = nbk + (count[1] + KB - 1) // KB
    nb = nbc + (count[2] + KB - 1) // KB
    W = np.zeros(nb * SBLOCK)
    for i in range(nb * KB):
        W[(i // KB) * SBLOCK + 3 * KB + i % KB] = 1.0  # padding lanes: identity quaternion
    off = np.empty(M, dtype=np.int64)
    nxt = np.array([0, nbk * KB, nbc * KB], dtype=np.int64)
    for j in range(M):
        g = _batch_class(P, j)
        i = nxt[g]
        nxt[g] += 1
        o = (i // KB) * SBLOCK + i % KB
        off[j] = o
        for r in range(N_STATE):
            W[o + r * KB] = Y[r, j]
        W[o + _SR_H * KB] = hs[j]
        cos = P[9, j] > 0.5
        for a in range(3):
            W[o + (_SR_K + a) * KB] = P[a, j]
            W[o + (_SR_E + a) * KB] = P[3 + a, j] if cos else 0.0
            W[o + (_SR_F + a) * KB] = P[6 + a, j]
    return W, off, nbk, nbc, nb


@njit(**_JIT)
def _batch_unpack(W, off, Y):
    """The states of the columns of Y (13, M) from the work buffer W of _batch_run."""
    for j in range(Y.shape[1]):
        o = off[j]
        for r in range(N_STATE):
            Y[r, j] = W[o + r * KB]


@njit(**_JIT)
def _fk(w, x, yq, z, n0, n1, n2, m0, m1, m2, k0, k1, k2, e0, e1, e2):
    """_fs of a Kirchhoff rod without distributed load: (p', q', m'), n' = 0 (e unused)."""
    s, R00, R01, R02, R10, R11, R12, R20, R21, R22 = _rot(w, x, yq, z)
    u0 = k0 * (R00 * m0 + R10 * m1 + R20 * m2)
    u1 = k1 * (R01 * m0 + R11 * m1 + R21 * m2)
    u2 = k2 * (R02 * m0 + R12 * m1 + R22 * m2)
    return (R02, R12, R22,
            0.5 * (-x * u0 - yq * u1 - z * u2),
            0.5 * (w * u0 + yq * u2 - z * u1),
            0.5 * (w * u1 - x * u2 + z * u0),
            0.5 * (w * u2 + x * u1 - yq * u0),
            -(R12 * n2 - R22 * n1),
            -(R22 * n0 - R02 * n2),
            -(R02 * n1 - R12 * n0))


@njit(**_JIT)
def _fc(w, x, yq, z, n0, n1, n2, m0, m1, m2, k0, k1, k2, e0, e1, e2):
    """_fs of a Cosserat rod without distributed load: (p', q', m'), n' = 0. The same
    arithmetic as _fs for the other rows: where f = 0, _fs's n' is -0 and leaves n as it is."""
    s, R00, R01, R02, R10, R11, R12, R20, R21, R22 = _rot(w, x, yq, z)
    u0 = k0 * (R00 * m0 + R10 * m1 + R20 * m2)
    u1 = k1 * (R01 * m0 + R11 * m1 + R21 * m2)
    u2 = k2 * (R02 * m0 + R12 * m1 + R22 * m2)
    v0 = e0 * (R00 * n0 + R10 * n1 + R20 * n2)
    v1 = e1 * (R01 * n0 + R11 * n1 + R21 * n2)
    v2 = e2 * (R02 * n0 + R12 * n1 + R22 * n2) + 1.0
    pd0 = R00 * v0 + R01 * v1 + R02 * v2
    pd1 = R10 * v0 + R11 * v1 + R12 * v2
    pd2 = R20 * v0 + R21 * v1 + R22 * v2
    return (pd0, pd1, pd2,
            0.5 * (-x * u0 - yq * u1 - z * u2),
            0.5 * (w * u0 + yq * u2 - z * u1),
            0.5 * (w * u1 - x * u2 + z * u0),
            0.5 * (w * u2 + x * u1 - yq * u0),
            -(pd1 * n2 - pd2 * n1),
            -(pd2 * n0 - pd0 * n2),
            -(pd0 * n1 - pd1 * n0))


def _make_const_force_run(rhs):
    """_batch_run of the blocks b0 <= b < b1 for rods without distributed load (n constant
    along a segment: it is neither integrated nor written back), with the right-hand side
    ``rhs`` (_fk: Kirchhoff, _fc: Cosserat); one RK4 loop for both kinds."""

    @njit(**_JIT)
    def run(W, b0, b1, nsteps):
        for _ in range(nsteps):
            for b in range(b0, b1):
                o = b * SBLOCK
                for c in range(KB):
                    i = o + c
                    p0 = W[i]
                    p1 = W[i + KB]
                    p2 = W[i + 2 * KB]
                    w = W[i + 3 * KB]
                    x = W[i + 4 * KB]
                    yq = W[i + 5 * KB]
                    z = W[i + 6 * KB]
                    n0 = W[i + 7 * KB]
                    n1 = W[i + 8 * KB]
                    n2 = W[i + 9 * KB]
                    m0 = W[i + 10 * KB]
                    m1 = W[i + 11 * KB]
                    m2 = W[i + 12 * KB]
                    h = W[i + _SR_H * KB]
                    k0 = W[i + _SR_K * KB]
                    k1 = W[i + (_SR_K + 1) * KB]
                    k2 = W[i + (_SR_K + 2) * KB]
                    e0 = W[i + _SR_E * KB]
                    e1 = W[i + (_SR_E + 1) * KB]
                    e2 = W[i + (_SR_E + 2) * KB]
                    h2 = 0.5 * h
                    h6 = h / 6.0
                    a = rhs(w, x, yq, z, n0, n1, n2, m0, m1, m2, k0, k1, k2, e0, e1, e2)
                    b_ = rhs(w + h2 * a[3], x + h2 * a[4], yq + h2 * a[5], z + h2 * a[6],
                             n0, n1, n2, m0 + h2 * a[7], m1 + h2 * a[8], m2 + h2 * a[9],
                             k0, k1, k2, e0, e1, e2)
                    c_ = rhs(w + h2 * b_[3], x + h2 * b_[4], yq + h2 * b_[5], z + h2 * b_[6],
                             n0, n1, n2, m0 + h2 * b_[7], m1 + h2 * b_[8], m2 + h2 * b_[9],
                             k0, k1, k2, e0, e1, e2)
                    d = rhs(w + h * c_[3], x + h * c_[4], yq + h * c_[5], z + h * c_[6],
                            n0, n1, n2, m0 + h * c_[7], m1 + h * c_[8], m2 + h * c_[9],
                            k0, k1, k2, e0, e1, e2)
                    W[i] = p0 + h6 * (a[0] + 2.0 * b_[0] + 2.0 * c_[0] + d[0])
                    W[i + KB] = p1 + h6 * (a[1] + 2.0 * b_[1] + 2.0 * c_[1] + d[1])
                    W[i + 2 * KB] = p2 + h6 * (a[2] + 2.0 * b_[2] + 2.0 * c_[2] + d[2])
                    W[i + 3 * KB] = w + h6 * (a[3] + 2.0 * b_[3] + 2.0 * c_[3] + d[3])
                    W[i + 4 * KB] = x + h6 * (a[4] + 2.0 * b_[4] + 2.0 * c_[4] + d[4])
                    W[i + 5 * KB] = yq + h6 * (a[5] + 2.0 * b_[5] + 2.0 * c_[5] + d[5])
                    W[i + 6 * KB] = z + h6 * (a[6] + 2.0 * b_[6] + 2.0 * c_[6] + d[6])
                    W[i + 10 * KB] = m0 + h6 * (a[7] + 2.0 * b_[7] + 2.0 * c_[7] + d[7])
                    W[i + 11 * KB] = m1 + h6 * (a[8] + 2.0 * b_[8] + 2.0 * c_[8] + d[8])
                    W[i + 12 * KB] = m2 + h6 * (a[9] + 2.0 * b_[9] + 2.0 * c_[9] + d[9])

    return run


_batch_run_kh = _make_const_force_run(_fk)
_batch_run_ch = _make_const_force_run(_fc)


@njit(**_JIT)
def _batch_run_gen(W, b0, b1, nsteps):
    """_batch_run of the blocks b0 <= b < b1, the general rod (Cosserat lanes (1/GA, 1/EA
    rows 0 on Kirchhoff lanes, v = e3 exactly), distributed loads)."""
    for _ in range(nsteps):
        for b in range(b0, b1):
            o = b * SBLOCK
            for c in range(KB):
                i = o + c
                y = (W[i], W[i + KB], W[i + 2 * KB], W[i + 3 * KB], W[i + 4 * KB],
                     W[i + 5 * KB], W[i + 6 * KB], W[i + 7 * KB], W[i + 8 * KB],
                     W[i + 9 * KB], W[i + 10 * KB], W[i + 11 * KB], W[i + 12 * KB])
                h = W[i + _SR_H * KB]
                k0 = W[i + _SR_K * KB]
                k1 = W[i + (_SR_K + 1) * KB]
                k2 = W[i + (_SR_K + 2) * KB]
                e0 = W[i + _SR_E * KB]
                e1 = W[i + (_SR_E + 1) * KB]
                e2 = W[i + (_SR_E + 2) * KB]
                f0 = W[i + _SR_F * KB]
                f1 = W[i + (_SR_F + 1) * KB]
                f2 = W[i + (_SR_F + 2) * KB]
                h2 = 0.5 * h
                h6 = h / 6.0
                a = _fs(y[3], y[4], y[5], y[6], y[7], y[8], y[9], y[10], y[11], y[12],
                        k0, k1, k2, e0, e1, e2, f0, f1, f2, True)
                b_ = _fs(y[3] + h2 * a[3], y[4] + h2 * a[4], y[5] + h2 * a[5],
                         y[6] + h2 * a[6], y[7] + h2 * a[7], y[8] + h2 * a[8],
                         y[9] + h2 * a[9], y[10] + h2 * a[10], y[11] + h2 * a[11],
                         y[12] + h2 * a[12], k0, k1, k2, e0, e1, e2, f0, f1, f2, True)
                c_ = _fs(y[3] + h2 * b_[3], y[4] + h2 * b_[4], y[5] + h2 * b_[5],
                         y[6] + h2 * b_[6], y[7] + h2 * b_[7], y[8] + h2 * b_[8],
                         y[9] + h2 * b_[9], y[10] + h2 * b_[10], y[11] + h2 * b_[11],
                         y[12] + h2 * b_[12], k0, k1, k2, e0, e1, e2, f0, f1, f2, True)
                d = _fs(y[3] + h * c_[3], y[4] + h * c_[4], y[5] + h * c_[5],
                        y[6] + h * c_[6], y[7] + h * c_[7], y[8] + h * c_[8],
                        y[9] + h * c_[9], y[10] + h * c_[10], y[11] + h * c_[11],
                        y[12] + h * c_[12], k0, k1, k2, e0, e1, e2, f0, f1, f2, True)
                W[i] = y[0] + h6 * (a[0] + 2.0 * b_[0] + 2.0 * c_[0] + d[0])
                W[i + KB] = y[1] + h6 * (a[1] + 2.0 * b_[1] + 2.0 * c_[1] + d[1])
                W[i + 2 * KB] = y[2] + h6 * (a[2] + 2.0 * b_[2] + 2.0 * c_[2] + d[2])
                W[i + 3 * KB] = y[3] + h6 * (a[3] + 2.0 * b_[3] + 2.0 * c_[3] + d[3])
                W[i + 4 * KB] = y[4] + h6 * (a[4] + 2.0 * b_[4] + 2.0 * c_[4] + d[4])
                W[i + 5 * KB] = y[5] + h6 * (a[5] + 2.0 * b_[5] + 2.0 * c_[5] + d[5])
                W[i + 6 * KB] = y[6] + h6 * (a[6] + 2.0 * b_[6] + 2.0 * c_[6] + d[6])
                W[i + 7 * KB] = y[7] + h6 * (a[7] + 2.0 * b_[7] + 2.0 * c_[7] + d[7])
                W[i + 8 * KB] = y[8] + h6 * (a[8] + 2.0 * b_[8] + 2.0 * c_[8] + d[8])
                W[i + 9 * KB] = y[9] + h6 * (a[9] + 2.0 * b_[9] + 2.0 * c_[9] + d[9])
                W[i + 10 * KB] = y[10] + h6 * (a[10] + 2.0 * b_[10] + 2.0 * c_[10] + d[10])
                W[i + 11 * KB] = y[11] + h6 * (a[11] + 2.0 * b_[11] + 2.0 * c_[11] + d[11])
                W[i + 12 * KB] = y[12] + h6 * (a[12] + 2.0 * b_[12] + 2.0 * c_[12] + d[12])


@njit(**_JIT)
def _batch_run(W, nbk, nbc, nb, nsteps):
    """nsteps RK4 steps of every lane of the nb blocks of W (_batch_pack), in place."""
    if nbk > 0:
        _batch_run_kh(W, 0, nbk, nsteps)
    if nbc > nbk:
        _batch_run_ch(W, nbk, nbc, nsteps)
    if nb > nbc:
        _batch_run_gen(W, nbc, nb, nsteps)


@njit(**_JIT)
def _integrate_batch(Y, hs, nsteps, P):
    """RK4 of every column j of Y (13, M), in place: nsteps steps of size hs[j] with the rod
    parameters P[:, j] (10, M).

    This is the solver's map of a segment's state (robot_linearize) and of rod shapes
    (rod_shapes, integrate: one column). The columns are the vector lanes of _batch_run (a
    column's arithmetic does not depend on M, on its lane or on the other columns, tested
    bitwise). Without distributed loads the forces are constant and are not updated.
    """
    W, off, nbk, nbc, nb = _batch_pack(Y, hs, P)
    _batch_run(W, nbk, nbc, nb, nsteps)
    _batch_unpack(W, off, Y)


@njit(cache=True, nogil=True, error_model="numpy")
def _step_size(length, nsteps):
    """length / nsteps, correctly rounded: compiled without fastmath, so that a caller's
    loop cannot turn it into a multiplication by 1 / nsteps (arcp), which rounds differently
    and would make the solver's segment map differ from integrate's by ~1e-18."""
    return length / nsteps


# ----------------------------------------------------------------------------- integrators
@njit(**_JIT)
def integrate(y0, length, nsteps, prm, traj):
    """RK4 from y0 over ``length`` in ``nsteps`` equal steps; returns the end state.

    If ``traj`` has nsteps + 1 rows, the state at every step is stored there. The arithmetic
    is the solver's (_integrate_batch), so rod shapes are bitwise the states it converged on.
    """
    m = 1
    Y = np.empty((N_STATE, m))
    P = np.empty((N_PRM, m))
    hs = np.empty(m)
    for r in range(N_STATE):
        Y[r, 0] = y0[r]
    for r in range(N_PRM):
        P[r, 0] = prm[r]
    hs[0] = _step_size(length, nsteps)
    y = np.empty(N_STATE)
    if traj.shape[0] != nsteps + 1:
        _integrate_batch(Y, hs, nsteps, P)
    else:
        for r in range(N_STATE):
            traj[0, r] = Y[r, 0]
        W, off, nbk, nbc, nb = _batch_pack(Y, hs, P)
        one = np.int64(1)  # not a literal: the solver's compiled _batch_run, not a copy
        for i in range(nsteps):
            _batch_run(W, nbk, nbc, nb, one)  # one step, the same arithmetic
            _batch_unpack(W, off, Y)
            for r in range(N_STATE):
                traj[i + 1, r] = Y[r, 0]
    for r in range(N_STATE):
        y[r] = Y[r, 0]
    return y


@njit(**_JIT)
def rod_stresses(Y, section, stress):
    """Largest von Mises stress of every cross-section (see pcmkit.rod.stress), Pa.

    Y : (N, K, 13) states with unit quaternions; section : (N, 4) area, I, J, outer radius.
    """
    R = np.empty((3, 3))
    for i in range(Y.shape[0]):
        A, I, Jp, r = section[i, 0], section[i, 1], section[i, 2], section[i, 3]
        for j in range(Y.shape[1]):
            quat_to_rot(Y[i, j, 3:7], R)
            n = Y[i, j, 7:10]
            m = Y[i, j, 10:13]
            N_ax = n[0] * R[0, 2] + n[1] * R[1, 2] + n[2] * R[2, 2]
            T = m[0] * R[0, 2] + m[1] * R[1, 2] + m[2] * R[2, 2]
            b0 = m[0] - T * R[0, 2]
            b1 = m[1] - T * R[1, 2]
            b2 = m[2] - T * R[2, 2]
            Mb = np.sqrt(b0 * b0 + b1 * b1 + b2 * b2)
            sig = abs(N_ax) / A + Mb * r / I
            tau = abs(T) * r / Jp
            stress[i, j] = np.sqrt(sig * sig + 3.0 * tau * tau)


@njit(**_JIT)
def rod_shapes(nodes, seg_len, nsteps, prm, outer_radius, Y, strain, curvature):
    """States along every rod: Y (N, S*nsteps + 1, 13), bending strain and curvature u.

    The quaternions in Y are normalised; ``strain`` is outer_radius * |u_xy| (NaN where the
    outer radius is NaN).
    """
    N = nodes.shape[0]
    S = nodes.shape[1]
    # all segments stepped together, the solver's arithmetic (robot_linearize's batch)
    M = N * S
    Yb = np.empty((N_STATE, M))
    Pb = np.empty((N_PRM, M))
    hb = np.empty(M)
    for i in range(N):
        for k in range(S):
            j = i * S + k
            for e in range(N_STATE):
                Yb[e, j] = nodes[i, k, e]
            for e in range(N_PRM):
                Pb[e, j] = prm[i, e]
            hb[j] = _step_size(seg_len[i], nsteps)
        for e in range(N_STATE):
            Y[i, 0, e] = nodes[i, 0, e]
    W, off, nbk, nbc, nb = _batch_pack(Yb, hb, Pb)
    one = np.int64(1)  # not a literal: the solver's compiled _batch_run, not a copy
    for s in range(1, nsteps + 1):
        _batch_run(W, nbk, nbc, nb, one)
        _batch_unpack(W, off, Yb)
        for i in range(N):
            for k in range(S):
                for e in range(N_STATE):
                    Y[i, k * nsteps + s, e] = Yb[e, i * S + k]
    R = np.empty((3, 3))
    for i in range(N):
        for j in range(Y.shape[1]):
            q = Y[i, j, 3:7]
            nq = np.sqrt(q[0] ** 2 + q[1] ** 2 + q[2] ** 2 + q[3] ** 2)
            for a in range(4):
                q[a] /= nq
            quat_to_rot(q, R)
            m = Y[i, j, 10:13]
            for a in range(3):
                curvature[i, j, a] = prm[i, a] * (R[0, a] * m[0] + R[1, a] * m[1] + R[2, a] * m[2])
            strain[i, j] = outer_radius[i] * np.sqrt(curvature[i, j, 0] ** 2
                                                     + curvature[i, j, 1] ** 2)

"""The variational equations: RK4 tangent stages and the transition matrix of a segment.

Part of :mod:`pcmkit.engine.kernels` (array layouts and equations there)."""

from __future__ import annotations

import numpy as np
from numba import njit

from ._base import _JIT, KB, N_STATE, N_XI
from .rotations import _rot


@njit(**_JIT)
def _stage(y, W, c0, c1, prm, inv_len, len_col, dy, W0, Wout, Acc, a, kind):
    """One RK4 stage of the state and its tangents, fused with the stage combination.

    dy = f(y); with d_c = (df/dy) W[:, c] for c0 <= c < c1 (+ f/len on len_col):
    kind 0 (first stage): Acc = d, Wout = W0 + a d; kind 1 (middle): Acc += 2 d,
    Wout = W0 + a d; kind 2 (last): W0 += a (Acc + d). Rows 0-2 (dp) of W are never read
    (f does not depend on p); rows 7-9 (dn) are constant except in the length column
    (dn' = 0 without self-weight, f/len in the length column), so they are only written there.
    Wout may be W (each column is read before it is written).
    """
    w, x, yq, z = y[3], y[4], y[5], y[6]
    s, R00, R01, R02, R10, R11, R12, R20, R21, R22 = _rot(w, x, yq, z)
    n0, n1, n2 = y[7], y[8], y[9]
    m0, m1, m2 = y[10], y[11], y[12]
    mb0 = R00 * m0 + R10 * m1 + R20 * m2
    mb1 = R01 * m0 + R11 * m1 + R21 * m2
    mb2 = R02 * m0 + R12 * m1 + R22 * m2
    k0, k1, k2 = prm[0], prm[1], prm[2]
    u0 = k0 * mb0
    u1 = k1 * mb1
    u2 = k2 * mb2
    cos = prm[9] > 0.5
    if cos:
        nb0 = R00 * n0 + R10 * n1 + R20 * n2
        nb1 = R01 * n0 + R11 * n1 + R21 * n2
        nb2 = R02 * n0 + R12 * n1 + R22 * n2
        v0 = prm[3] * nb0
        v1 = prm[4] * nb1
        v2 = prm[5] * nb2 + 1.0
    else:
        nb0 = nb1 = nb2 = 0.0
        v0 = 0.0
        v1 = 0.0
        v2 = 1.0
    # the state's derivative (the arithmetic of _f, inline: calling _f would compute the
    # rotation and u twice; docs/solver.md "Kernels")
    pd0 = R00 * v0 + R01 * v1 + R02 * v2
    pd1 = R10 * v0 + R11 * v1 + R12 * v2
    pd2 = R20 * v0 + R21 * v1 + R22 * v2
    dy[0] = pd0
    dy[1] = pd1
    dy[2] = pd2
    dy[3] = 0.5 * (-x * u0 - yq * u1 - z * u2)
    dy[4] = 0.5 * (w * u0 + yq * u2 - z * u1)
    dy[5] = 0.5 * (w * u1 - x * u2 + z * u0)
    dy[6] = 0.5 * (w * u2 + x * u1 - yq * u0)
    dy[7] = -prm[6]
    dy[8] = -prm[7]
    dy[9] = -prm[8]
    dy[10] = -(pd1 * n2 - pd2 * n1)
    dy[11] = -(pd2 * n0 - pd0 * n2)
    dy[12] = -(pd0 * n1 - pd1 * n0)
    s2 = 2.0 * s
    for c in range(c0, c1):
        dw = W[3, c]
        dx = W[4, c]
        dyy = W[5, c]
        dz = W[6, c]
        dn0 = W[7, c]
        dn1 = W[8, c]
        dn2 = W[9, c]
        dm0 = W[10, c]
        dm1 = W[11, c]
        dm2 = W[12, c]
        # dR = R hat(om), om = 2 vec(conj(q) (x) dq) / |q|^2 (exact for R(q/|q|))
        om0 = s2 * (w * dx - x * dw - yq * dz + z * dyy)
        om1 = s2 * (w * dyy - yq * dw - z * dx + x * dz)
        om2 = s2 * (w * dz - z * dw - x * dyy + yq * dx)
        # d(R^T m) = mb x om + R^T dm
        du0 = k0 * (mb1 * om2 - mb2 * om1 + R00 * dm0 + R10 * dm1 + R20 * dm2)
        du1 = k1 * (mb2 * om0 - mb0 * om2 + R01 * dm0 + R11 * dm1 + R21 * dm2)
        du2 = k2 * (mb0 * om1 - mb1 * om0 + R02 * dm0 + R12 * dm1 + R22 * dm2)
        # dp' = R (om x v + dv)
        a0 = om1 * v2 - om2 * v1
        a1 = om2 * v0 - om0 * v2
        a2 = om0 * v1 - om1 * v0
        if cos:
            a0 += prm[3] * (nb1 * om2 - nb2 * om1 + R00 * dn0 + R10 * dn1 + R20 * dn2)
            a1 += prm[4] * (nb2 * om0 - nb0 * om2 + R01 * dn0 + R11 * dn1 + R21 * dn2)
            a2 += prm[5] * (nb0 * om1 - nb1 * om0 + R02 * dn0 + R12 * dn1 + R22 * dn2)
        dp0 = R00 * a0 + R01 * a1 + R02 * a2
        dp1 = R10 * a0 + R11 * a1 + R12 * a2
        dp2 = R20 * a0 + R21 * a1 + R22 * a2
        d3 = 0.5 * (-dx * u0 - dyy * u1 - dz * u2 - x * du0 - yq * du1 - z * du2)
        d4 = 0.5 * (dw * u0 + dyy * u2 - dz * u1 + w * du0 + yq * du2 - z * du1)
        d5 = 0.5 * (dw * u1 - dx * u2 + dz * u0 + w * du1 - x * du2 + z * du0)
        d6 = 0.5 * (dw * u2 + dx * u1 - dyy * u0 + w * du2 + x * du1 - yq * du0)
        d10 = -(dp1 * n2 - dp2 * n1 + pd1 * dn2 - pd2 * dn1)
        d11 = -(dp2 * n0 - dp0 * n2 + pd2 * dn0 - pd0 * dn2)
        d12 = -(dp0 * n1 - dp1 * n0 + pd0 * dn1 - pd1 * dn0)
        if kind == 0:
            Acc[0, c] = dp0
            Acc[1, c] = dp1
            Acc[2, c] = dp2
            Acc[3, c] = d3
            Acc[4, c] = d4
            Acc[5, c] = d5
            Acc[6, c] = d6
            Acc[10, c] = d10
            Acc[11, c] = d11
            Acc[12, c] = d12
        elif kind == 1:
            Acc[0, c] += 2.0 * dp0
            Acc[1, c] += 2.0 * dp1
            Acc[2, c] += 2.0 * dp2
            Acc[3, c] += 2.0 * d3
            Acc[4, c] += 2.0 * d4
            Acc[5, c] += 2.0 * d5
            Acc[6, c] += 2.0 * d6
            Acc[10, c] += 2.0 * d10
            Acc[11, c] += 2.0 * d11
            Acc[12, c] += 2.0 * d12
        else:
            dp0 += Acc[0, c]
            dp1 += Acc[1, c]
            dp2 += Acc[2, c]
            d3 += Acc[3, c]
            d4 += Acc[4, c]
            d5 += Acc[5, c]
            d6 += Acc[6, c]
            d10 += Acc[10, c]
            d11 += Acc[11, c]
            d12 += Acc[12, c]
        Wout[0, c] = W0[0, c] + a * dp0
        Wout[1, c] = W0[1, c] + a * dp1
        Wout[2, c] = W0[2, c] + a * dp2
        Wout[3, c] = W0[3, c] + a * d3
        Wout[4, c] = W0[4, c] + a * d4
        Wout[5, c] = W0[5, c] + a * d5
        Wout[6, c] = W0[6, c] + a * d6
        Wout[10, c] = W0[10, c] + a * d10
        Wout[11, c] = W0[11, c] + a * d11
        Wout[12, c] = W0[12, c] + a * d12
    if c0 <= len_col < c1:
        # the length column also carries f / len (all rows, dn rows included)
        L = len_col
        for r in range(N_STATE):
            e = dy[r] * inv_len
            if 7 <= r <= 9:
                if kind == 0:
                    Acc[r, L] = e
                    Wout[r, L] = W0[r, L] + a * e
                elif kind == 1:
                    Acc[r, L] += 2.0 * e
                    Wout[r, L] = W0[r, L] + a * e
                else:
                    W0[r, L] += a * (Acc[r, L] + e)
            else:
                if kind == 0:
                    Acc[r, L] += e
                elif kind == 1:
                    Acc[r, L] += 2.0 * e
                Wout[r, L] += a * e
KBLOCK = N_STATE * KB  # floats per slot
KSW, KST, KSU, KSA = 0, 1, 2, 3  # slots: W (step start), Wt, Wu (stage values), Acc
KWORK = 2 * 4 * KBLOCK  # _transition_kh buffer: two blocks (up to 16 columns)


def _make_kstage(kind, s_in, s_out):
    """The Kirchhoff tangent stage for one RK4 stage ``kind`` (a compile-time constant):
    kind 0 (first stage): Acc = d, Wout = W0 + a d; kind 1 (middle): Acc += 2 d,
    Wout = W0 + a d; kind 2 (last): W0 += a (Acc + d) (Wout unused), with W0 the slot W,
    the stage's tangents in slot s_in and Wout the slot s_out. Arithmetic per column as
    _stage's with v = e3."""
    o_in = s_in * KBLOCK
    o_out = (KSW if kind == 2 else s_out) * KBLOCK
    o_w0 = KSW * KBLOCK
    o_acc = KSA * KBLOCK

    @njit(**_JIT)
    def kstage(y, T, nb, k0, k1, k2, f0, f1, f2, lane_len, blk_len, inv_len, dy, a):
        w, x, yq, z = y[3], y[4], y[5], y[6]
        s, R00, R01, R02, R10, R11, R12, R20, R21, R22 = _rot(w, x, yq, z)
        n0, n1, n2 = y[7], y[8], y[9]
        m0, m1, m2 = y[10], y[11], y[12]
        mb0 = R00 * m0 + R10 * m1 + R20 * m2
        mb1 = R01 * m0 + R11 * m1 + R21 * m2
        mb2 = R02 * m0 + R12 * m1 + R22 * m2
        u0 = k0 * mb0
        u1 = k1 * mb1
        u2 = k2 * mb2
        dy[0] = R02
        dy[1] = R12
        dy[2] = R22
        dy[3] = 0.5 * (-x * u0 - yq * u1 - z * u2)
        dy[4] = 0.5 * (w * u0 + yq * u2 - z * u1)
        dy[5] = 0.5 * (w * u1 - x * u2 + z * u0)
        dy[6] = 0.5 * (w * u2 + x * u1 - yq * u0)
        dy[7] = -f0
        dy[8] = -f1
        dy[9] = -f2
        dy[10] = -(R12 * n2 - R22 * n1)
        dy[11] = -(R22 * n0 - R02 * n2)
        dy[12] = -(R02 * n1 - R12 * n0)
        s2 = 2.0 * s
        for b in range(nb):
            base = 4 * KBLOCK * b
            i_in = base + o_in
            i_w0 = base + o_w0
            i_out = base + o_out
            i_acc = base + o_acc
            for c in range(KB):
                dw = T[i_in + 3 * KB + c]
                dx = T[i_in + 4 * KB + c]
                dyy = T[i_in + 5 * KB + c]
                dz = T[i_in + 6 * KB + c]
                dn0 = T[i_in + 7 * KB + c]
                dn1 = T[i_in + 8 * KB + c]
                dn2 = T[i_in + 9 * KB + c]
                dm0 = T[i_in + 10 * KB + c]
                dm1 = T[i_in + 11 * KB + c]
                dm2 = T[i_in + 12 * KB + c]
                om0 = s2 * (w * dx - x * dw - yq * dz + z * dyy)
                om1 = s2 * (w * dyy - yq * dw - z * dx + x * dz)
                om2 = s2 * (w * dz - z * dw - x * dyy + yq * dx)
                du0 = k0 * (mb1 * om2 - mb2 * om1 + R00 * dm0 + R10 * dm1 + R20 * dm2)
                du1 = k1 * (mb2 * om0 - mb0 * om2 + R01 * dm0 + R11 * dm1 + R21 * dm2)
                du2 = k2 * (mb0 * om1 - mb1 * om0 + R02 * dm0 + R12 * dm1 + R22 * dm2)
                # dp' = R (om x e3) = om1 R e1 - om0 R e2
                dp0 = R00 * om1 - R01 * om0
                dp1 = R10 * om1 - R11 * om0
                dp2 = R20 * om1 - R21 * om0
                d3 = 0.5 * (-dx * u0 - dyy * u1 - dz * u2 - x * du0 - yq * du1 - z * du2)
                d4 = 0.5 * (dw * u0 + dyy * u2 - dz * u1 + w * du0 + yq * du2 - z * du1)
                d5 = 0.5 * (dw * u1 - dx * u2 + dz * u0 + w * du1 - x * du2 + z * du0)
                d6 = 0.5 * (dw * u2 + dx * u1 - dyy * u0 + w * du2 + x * du1 - yq * du0)
                d10 = -(dp1 * n2 - dp2 * n1 + R12 * dn2 - R22 * dn1)
                d11 = -(dp2 * n0 - dp0 * n2 + R22 * dn0 - R02 * dn2)
                d12 = -(dp0 * n1 - dp1 * n0 + R02 * dn1 - R12 * dn0)
                if kind == 0:
                    T[i_acc + c] = dp0
                    T[i_acc + KB + c] = dp1
                    T[i_acc + 2 * KB + c] = dp2
                    T[i_acc + 3 * KB + c] = d3
                    T[i_acc + 4 * KB + c] = d4
                    T[i_acc + 5 * KB + c] = d5
                    T[i_acc + 6 * KB + c] = d6
                    T[i_acc + 10 * KB + c] = d10
                    T[i_acc + 11 * KB + c] = d11
                    T[i_acc + 12 * KB + c] = d12
                elif kind == 1:
                    T[i_acc + c] += 2.0 * dp0
                    T[i_acc + KB + c] += 2.0 * dp1
                    T[i_acc + 2 * KB + c] += 2.0 * dp2
                    T[i_acc + 3 * KB + c] += 2.0 * d3
                    T[i_acc + 4 * KB + c] += 2.0 * d4
                    T[i_acc + 5 * KB + c] += 2.0 * d5
                    T[i_acc + 6 * KB + c] += 2.0 * d6
                    T[i_acc + 10 * KB + c] += 2.0 * d10
                    T[i_acc + 11 * KB + c] += 2.0 * d11
                    T[i_acc + 12 * KB + c] += 2.0 * d12
                else:
                    dp0 += T[i_acc + c]
                    dp1 += T[i_acc + KB + c]
                    dp2 += T[i_acc + 2 * KB + c]
                    d3 += T[i_acc + 3 * KB + c]
                    d4 += T[i_acc + 4 * KB + c]
                    d5 += T[i_acc + 5 * KB + c]
                    d6 += T[i_acc + 6 * KB + c]
                    d10 += T[i_acc + 10 * KB + c]
                    d11 += T[i_acc + 11 * KB + c]
                    d12 += T[i_acc + 12 * KB + c]
                T[i_out + c] = T[i_w0 + c] + a * dp0
                T[i_out + KB + c] = T[i_w0 + KB + c] + a * dp1
                T[i_out + 2 * KB + c] = T[i_w0 + 2 * KB + c] + a * dp2
                T[i_out + 3 * KB + c] = T[i_w0 + 3 * KB + c] + a * d3
                T[i_out + 4 * KB + c] = T[i_w0 + 4 * KB + c] + a * d4
                T[i_out + 5 * KB + c] = T[i_w0 + 5 * KB + c] + a * d5
                T[i_out + 6 * KB + c] = T[i_w0 + 6 * KB + c] + a * d6
                T[i_out + 10 * KB + c] = T[i_w0 + 10 * KB + c] + a * d10
                T[i_out + 11 * KB + c] = T[i_w0 + 11 * KB + c] + a * d11
                T[i_out + 12 * KB + c] = T[i_w0 + 12 * KB + c] + a * d12
        if lane_len >= 0:
            # the length column also carries f / len (all rows, dn rows included)
            base = 4 * KBLOCK * blk_len + lane_len
            for r in range(N_STATE):
                e = dy[r] * inv_len
                i = base + r * KB
                if 7 <= r <= 9:
                    if kind == 0:
                        T[o_acc + i] = e
                        T[o_out + i] = T[o_w0 + i] + a * e
                    elif kind == 1:
                        T[o_acc + i] += 2.0 * e
                        T[o_out + i] = T[o_w0 + i] + a * e
                    else:
                        T[o_w0 + i] += a * (T[o_acc + i] + e)
                else:
                    if kind == 0:
                        T[o_acc + i] += e
                    elif kind == 1:
                        T[o_acc + i] += 2.0 * e
                    T[o_out + i] += a * e

    return kstage


_kstage0 = _make_kstage(0, KSW, KST)  # W -> Wt
_kstage1 = _make_kstage(1, KST, KSU)  # Wt -> Wu
_kstage1b = _make_kstage(1, KSU, KST)  # Wu -> Wt
_kstage2 = _make_kstage(2, KST, KSW)  # Wt -> W


@njit(**_JIT)
def _kh_layout(ci, ce):
    """(blocks, lane and block of the length column or -1, 0) of _transition_kh."""
    LCOL = 9
    nb = (ce - ci + KB - 1) // KB
    if ci <= LCOL < ce:
        return nb, (LCOL - ci) % KB, (LCOL - ci) // KB
    return nb, -1, 0


@njit(**_JIT)
def _kh_init(y0, ci, ce, nb, T):
    """The initial tangents (identity) of the columns ci <= j < ce in T (_transition_kh)."""
    for b in range(nb):
        o = 4 * KBLOCK * b
        for i in range(KBLOCK):
            T[o + i] = 0.0
    qw, qx, qy, qz = y0[3], y0[4], y0[5], y0[6]
    for j in range(ci, ce):
        o = 4 * KBLOCK * ((j - ci) // KB) + (j - ci) % KB  # lane of slot W
        if j < 3:
            # d q = q (x) [0, e_j / 2]
            if j == 0:
                d3, d4, d5, d6 = -0.5 * qx, 0.5 * qw, 0.5 * qz, -0.5 * qy
            elif j == 1:
                d3, d4, d5, d6 = -0.5 * qy, -0.5 * qz, 0.5 * qw, 0.5 * qx
            else:
                d3, d4, d5, d6 = -0.5 * qz, 0.5 * qy, -0.5 * qx, 0.5 * qw
            T[o + 3 * KB] = d3
            T[o + 4 * KB] = d4
            T[o + 5 * KB] = d5
            T[o + 6 * KB] = d6
        elif j < 9:
            T[o + (4 + j) * KB] = 1.0
    # the stages write every lane of rows 0-6 and 10-12 of Wt, Wu and Acc before reading
    # them; the dn rows 7-9 are constant (read from Wt, Wu) except in the length lane
    for b in range(nb):
        o = 4 * KBLOCK * b
        for i in range(7 * KB, 10 * KB):
            T[o + KST * KBLOCK + i] = T[o + i]
            T[o + KSU * KBLOCK + i] = T[o + i]


@njit(**_JIT)
def _phi_reset(y, Phi):
    """Zero Phi (12 x 13) but for its position columns [I; 0]; returns conj(q) / |q|^2 of
    the end state y (the factor of the rotation rows, see _phi_rotation_rows)."""
    inv = 1.0 / (y[3] * y[3] + y[4] * y[4] + y[5] * y[5] + y[6] * y[6])
    for r in range(N_XI):
        for c in range(13):
            Phi[r, c] = 0.0
    for a in range(3):
        Phi[a, a] = 1.0
    return y[3] * inv, -y[4] * inv, -y[5] * inv, -y[6] * inv


@njit(**_JIT)
def _phi_rotation_rows(Phi, col, cw, cx, cy, cz, dw, dx, dyy, dz):
    """Phi[3:6, col] = 2 vec(conj(q) (x) dq) / |q|^2 (the body rotation of a tangent dq),
    with (cw, cx, cy, cz) = conj(q) / |q|^2 from _phi_reset."""
    Phi[3, col] = 2.0 * (cw * dx + cx * dw + cy * dz - cz * dyy)
    Phi[4, col] = 2.0 * (cw * dyy - cx * dz + cy * dw + cz * dx)
    Phi[5, col] = 2.0 * (cw * dz + cx * dyy - cy * dx + cz * dw)


@njit(**_JIT)
def _kh_extract(y, T, ci, ce, Phi):
    """Phi (12 x 13) from the end state y and the tangents in T (_transition_kh)."""
    cw, cx, cy, cz = _phi_reset(y, Phi)
    for j in range(ci, ce):
        col = 3 + j if j < 9 else 12
        o = 4 * KBLOCK * ((j - ci) // KB) + (j - ci) % KB
        for a in range(3):
            Phi[a, col] = T[o + a * KB]
            Phi[6 + a, col] = T[o + (7 + a) * KB]
            Phi[9 + a, col] = T[o + (10 + a) * KB]
        _phi_rotation_rows(Phi, col, cw, cx, cy, cz, T[o + 3 * KB], T[o + 4 * KB],
                           T[o + 5 * KB], T[o + 6 * KB])


@njit(**_JIT)
def _transition_kh(y0, length, nsteps, prm, y_end, Phi, ci, ce, T, vec):
    """_transition_ws of a Kirchhoff rod (prm[9] <= 0.5) for the integrated columns
    ci <= j < ce (see there) with the vectorised stages _kstage*: column j is lane
    (j - ci) % KB of block (j - ci) // KB; T (KWORK) the work buffer."""
    y = vec[0]
    k = vec[1]
    acc = vec[2]
    yt = vec[3]
    h = length / nsteps
    inv_len = 1.0 / length
    nb, lane_len, blk_len = _kh_layout(ci, ce)
    for r in range(N_STATE):
        y[r] = y0[r]
    _kh_init(y0, ci, ce, nb, T)
    k0, k1, k2 = prm[0], prm[1], prm[2]
    f0, f1, f2 = prm[6], prm[7], prm[8]
    h2 = 0.5 * h
    h6 = h / 6.0
    for _ in range(nsteps):
        _kstage0(y, T, nb, k0, k1, k2, f0, f1, f2, lane_len, blk_len, inv_len, k, h2)
        for r in range(N_STATE):
            acc[r] = k[r]
            yt[r] = y[r] + h2 * k[r]
        _kstage1(yt, T, nb, k0, k1, k2, f0, f1, f2, lane_len, blk_len, inv_len, k, h2)
        for r in range(N_STATE):
            acc[r] += 2.0 * k[r]
            yt[r] = y[r] + h2 * k[r]
        _kstage1b(yt, T, nb, k0, k1, k2, f0, f1, f2, lane_len, blk_len, inv_len, k, h)
        for r in range(N_STATE):
            acc[r] += 2.0 * k[r]
            yt[r] = y[r] + h * k[r]
        _kstage2(yt, T, nb, k0, k1, k2, f0, f1, f2, lane_len, blk_len, inv_len, k, h6)
        for r in range(N_STATE):
            y[r] += h6 * (acc[r] + k[r])
    for r in range(N_STATE):
        y_end[r] = y[r]
    _kh_extract(y, T, ci, ce, Phi)


@njit(**_JIT)
def integrate_with_transition(y0, length, nsteps, prm, y_end, Phi):
    """RK4 of the state and its variational equations over one segment.

    Writes the end state into ``y_end`` (13) and the 12 x 13 transition matrix into ``Phi``:
    ``Phi[:, :12]`` = d xi_end / d xi_start, ``Phi[:, 12]`` = d xi_end / d length. Because the
    variational equations are integrated by the same RK4 stages, Phi is the exact derivative
    of the discrete map (quadratic Newton convergence).
    """
    _transition(y0, length, nsteps, prm, y_end, Phi, 0, 10)


@njit(**_JIT)
def _transition(y0, length, nsteps, prm, y_end, Phi, c0, c1):
    """_transition_ws with its own work buffers (see there)."""
    work = np.empty((3, N_STATE, 10))
    vec = np.empty((4, N_STATE))
    _transition_ws(y0, length, nsteps, prm, y_end, Phi, c0, c1, True, work, vec,
                   np.empty(KWORK))


@njit(**_JIT)
def _closed_length_column(prm):
    """True if the length column follows from the scaling symmetry (see _transition_ws):
    a Kirchhoff rod (no shear or extension) without distributed load."""
    return prm[9] <= 0.5 and prm[6] == 0.0 and prm[7] == 0.0 and prm[8] == 0.0


@njit(**_JIT)
def _transition_ws(y0, length, nsteps, prm, y_end, Phi, c0, c1, closed_len, work, vec,
                   kwork=None):
    """integrate_with_transition for the tangent columns c0 <= j < c1 only, with the work
    buffers ``work`` (3, 13, 10) and ``vec`` (4, 13) (no allocation).

    Columns: 0-2 dtheta, 3-5 dn, 6-8 dm, 9 dlength. A rod's first segment starts at the
    clamp, whose orientation is given (c0 = 3), and the length column is only needed for
    rod-feed actuators (c1 = 10): skipped columns of Phi are zero.

    Without a distributed load (f = 0) the rod equations, and their RK4 map exactly, commute
    with a rigid rotation about the segment's start. A body rotation dtheta of the start is
    such a rotation (omega = R0 dtheta) less the rotation of the start's n and m, so its
    columns follow from the dn and dm columns in closed form:
    Phi dtheta_j = [omega x (p1 - p0), R1^T omega, omega x n1, omega x m1]
    - Phi_dn (omega x n0) - Phi_dm (omega x m0). Only 6 (+ length) columns are integrated then
    (the tangent cost falls by a third; equal to the integrated columns to ~1e-15).

    A Kirchhoff rod without distributed load has, besides, an exact scaling symmetry:
    S_l (p, q, n, m) = (l p, q, n / l^2, m / l) gives f(S_l y) = S_l f(y) / l, so the RK4 map
    of a segment (fixed step count, h = L / nsteps) satisfies Phi_{lL}(S_l y0) = S_l Phi_L(y0)
    exactly. At l = 1: d y1/dL = (G y1 - DPhi G y0) / L, G = diag(1, 0, -2, -1) on (p, q, n, m),
    i.e. the length column is (1/L) ([p1 - p0; 0; -2 n1; -m1] + 2 Phi_dn n0 + Phi_dm m0).
    With ``closed_len`` (and _closed_length_column(prm)) it is formed so instead of being
    integrated (equal to the integrated column to ~1e-15).
    """
    NC = 10  # tangent columns: dtheta (3), dn (3), dm (3), dlength (1)
    LCOL = 9
    W = work[0]
    Wt = work[1]
    Acc = work[2]
    y = vec[0]
    k = vec[1]
    acc = vec[2]
    yt = vec[3]
    h = length / nsteps
    inv_len = 1.0 / length
    rigid = c0 == 0 and prm[6] == 0.0 and prm[7] == 0.0 and prm[8] == 0.0
    ci = 3 if rigid else c0  # first integrated column
    cl = c1 == NC and closed_len and _closed_length_column(prm)
    ce = LCOL if cl else c1  # integrated columns: ci <= j < ce
    if prm[9] <= 0.5:
        if kwork is None:
            _transition_kh(y0, length, nsteps, prm, y_end, Phi, ci, ce, np.empty(KWORK), vec)
        else:
            _transition_kh(y0, length, nsteps, prm, y_end, Phi, ci, ce, kwork, vec)
        if cl:
            _scaling_length_column(y0, y_end, inv_len, Phi)
        if rigid:
            _rigid_rotation_columns(y0, y_end, Phi)
        return
    for r in range(N_STATE):
        y[r] = y0[r]
    for j in range(ci, ce):
        for r in range(N_STATE):
            W[r, j] = 0.0
    qw, qx, qy, qz = y0[3], y0[4], y0[5], y0[6]
    for j in range(ci, min(ce, 3)):
        # d q = q (x) [0, e_j / 2]
        if j == 0:
            W[3, j], W[4, j], W[5, j], W[6, j] = -0.5 * qx, 0.5 * qw, 0.5 * qz, -0.5 * qy
        elif j == 1:
            W[3, j], W[4, j], W[5, j], W[6, j] = -0.5 * qy, -0.5 * qz, 0.5 * qw, 0.5 * qx
        else:
            W[3, j], W[4, j], W[5, j], W[6, j] = -0.5 * qz, 0.5 * qy, -0.5 * qx, 0.5 * qw
    for j in range(max(ci, 3), min(ce, 6)):
        W[4 + j, j] = 1.0
    for j in range(max(ci, 6), min(ce, 9)):
        W[4 + j, j] = 1.0
    for j in range(ci, ce):
        for r in range(N_STATE):
            Wt[r, j] = W[r, j]
    h2 = 0.5 * h
    h6 = h / 6.0
    for _ in range(nsteps):
        _stage(y, W, ci, ce, prm, inv_len, LCOL, k, W, Wt, Acc, h2, 0)
        for r in range(N_STATE):
            acc[r] = k[r]
            yt[r] = y[r] + h2 * k[r]
        _stage(yt, Wt, ci, ce, prm, inv_len, LCOL, k, W, Wt, Acc, h2, 1)
        for r in range(N_STATE):
            acc[r] += 2.0 * k[r]
            yt[r] = y[r] + h2 * k[r]
        _stage(yt, Wt, ci, ce, prm, inv_len, LCOL, k, W, Wt, Acc, h, 1)
        for r in range(N_STATE):
            acc[r] += 2.0 * k[r]
            yt[r] = y[r] + h * k[r]
        _stage(yt, Wt, ci, ce, prm, inv_len, LCOL, k, W, W, Acc, h6, 2)
        for r in range(N_STATE):
            y[r] += h6 * (acc[r] + k[r])
    for r in range(N_STATE):
        y_end[r] = y[r]
    cw, cx, cy, cz = _phi_reset(y, Phi)
    for j in range(ci, ce):
        col = 3 + j if j < 9 else 12
        for a in range(3):
            Phi[a, col] = W[a, j]
            Phi[6 + a, col] = W[7 + a, j]
            Phi[9 + a, col] = W[10 + a, j]
        _phi_rotation_rows(Phi, col, cw, cx, cy, cz, W[3, j], W[4, j], W[5, j], W[6, j])
    if cl:
        _scaling_length_column(y0, y, inv_len, Phi)
    if rigid:
        _rigid_rotation_columns(y0, y, Phi)


@njit(**_JIT)
def _scaling_length_column(y0, y1, inv_len, Phi):
    """Phi[:, 12] of a Kirchhoff rod without distributed load from its dn and dm columns
    (the scaling symmetry, see _transition_ws)."""
    n0, n1, n2 = 2.0 * y0[7], 2.0 * y0[8], 2.0 * y0[9]
    m0, m1, m2 = y0[10], y0[11], y0[12]
    for r in range(N_XI):
        s = (Phi[r, 6] * n0 + Phi[r, 7] * n1 + Phi[r, 8] * n2
             + Phi[r, 9] * m0 + Phi[r, 10] * m1 + Phi[r, 11] * m2)
        if r < 3:
            s += y1[r] - y0[r]
        elif r >= 6:
            s -= (2.0 if r < 9 else 1.0) * y1[1 + r]
        Phi[r, 12] = s * inv_len


@njit(**_JIT)
def _rigid_rotation_columns(y0, y1, Phi):
    """Phi[:, 3:6] (body rotation of a segment's start) from its dn and dm columns, for
    f = 0 (see _transition_ws). Scalar registers, no allocation."""
    (_, A00, A01, A02, A10, A11, A12, A20, A21, A22) = _rot(y0[3], y0[4], y0[5], y0[6])
    c = np.int64(3)  # runtime ints: one compiled copy, not one per literal column
    _rigid_rotation_column(y0, y1, Phi, c, A00, A10, A20)
    _rigid_rotation_column(y0, y1, Phi, c + 1, A01, A11, A21)
    _rigid_rotation_column(y0, y1, Phi, c + 2, A02, A12, A22)


@njit(**_JIT)
def _rigid_rotation_column(y0, y1, Phi, col, o0, o1, o2):
    """Column ``col`` of _rigid_rotation_columns for omega = (o0, o1, o2) = R0 e_j."""
    # a = omega x n0, b = omega x m0
    a0 = o1 * y0[9] - o2 * y0[8]
    a1 = o2 * y0[7] - o0 * y0[9]
    a2 = o0 * y0[8] - o1 * y0[7]
    b0 = o1 * y0[12] - o2 * y0[11]
    b1 = o2 * y0[10] - o0 * y0[12]
    b2 = o0 * y0[11] - o1 * y0[10]
    for r in range(N_XI):
        Phi[r, col] = -(Phi[r, 6] * a0 + Phi[r, 9] * b0) - (Phi[r, 7] * a1 + Phi[r, 10] * b1) \
            - (Phi[r, 8] * a2 + Phi[r, 11] * b2)
    d0 = y1[0] - y0[0]
    d1 = y1[1] - y0[1]
    d2 = y1[2] - y0[2]
    Phi[0, col] += o1 * d2 - o2 * d1
    Phi[1, col] += o2 * d0 - o0 * d2
    Phi[2, col] += o0 * d1 - o1 * d0
    (_, R00, R01, R02, R10, R11, R12, R20, R21, R22) = _rot(y1[3], y1[4], y1[5], y1[6])
    Phi[3, col] += R00 * o0 + R10 * o1 + R20 * o2
    Phi[4, col] += R01 * o0 + R11 * o1 + R21 * o2
    Phi[5, col] += R02 * o0 + R12 * o1 + R22 * o2
    Phi[6, col] += o1 * y1[9] - o2 * y1[8]
    Phi[7, col] += o2 * y1[7] - o0 * y1[9]
    Phi[8, col] += o0 * y1[8] - o1 * y1[7]
    Phi[9, col] += o1 * y1[12] - o2 * y1[11]
    Phi[10, col] += o2 * y1[10] - o0 * y1[12]
    Phi[11, col] += o0 * y1[11] - o1 * y1[10]

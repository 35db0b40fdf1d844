"""Compiled (numba) kernels of the rod model: arrays in, arrays out.

Nothing here is public API. The plain-NumPy twin of every kernel lives in
:mod:`pcmkit.rod.reference`; ``tests/unit/test_kernels.py`` checks that both agree.

State layout (one rod cross-section, 13 floats, SI units, global frame)::

    y[0:3]   p   centre-line position                      m
    y[3:7]   q   orientation, unit quaternion (w, x, y, z)  -
    y[7:10]  n   internal force  (part beyond s on part before s)  N
    y[10:13] m   internal moment (same convention)          N m

Rod parameters ``prm`` (10 floats)::

    prm[0:3]  1/EI, 1/EI, 1/GJ          (inverse bending/torsion stiffness)
    prm[3:6]  1/GA, 1/GA, 1/EA          (inverse shear/extension stiffness; Cosserat only)
    prm[6:9]  f, distributed force per unit length (self-weight), N/m
    prm[9]    0 = Kirchhoff (inextensible, unshearable), 1 = Cosserat (shear + extension)

Perturbation coordinates ``xi`` of a state (12 floats): ``dp`` (3), ``dtheta`` (3, a rotation
vector in the *body* frame: q -> q (x) exp(dtheta/2)), ``dn`` (3), ``dm`` (3). A segment's
transition matrix ``Phi`` is 12 x 13: rows are xi at the segment end, columns xi at its start
plus one last column, the derivative with respect to the segment length.

Equations (docs/model.md section 2.1: Kirchhoff with the moment m as state; Cosserat adds v)::

    u  = K_BT^-1 R^T m,   v = e3 (Kirchhoff) or K_SE^-1 R^T n + e3 (Cosserat)
    p' = R v,   q' = 1/2 q (x) [0, u],   n' = -f,   m' = -p' x n
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from . import _compile_notice

_compile_notice.install()  # a line on stderr while numba compiles these kernels

N_STATE = 13
N_XI = 12
N_PRM = 10

# robot_linearize modes
MODE_RESIDUAL = 0
MODE_STORED = 1
MODE_FRESH = 2

# distal joint codes
SPHERICAL = 0
CLAMPED = 1
FREE_TWIST = 2

_JIT = {"cache": True, "nogil": True, "error_model": "numpy",
        "fastmath": {"nsz", "arcp", "contract", "afn", "reassoc"}}


# ----------------------------------------------------------------------------- copies
# Explicit loops instead of slice assignment (a[:] = b): numba compiles a broadcasting
# setitem with a shape-mismatch error path for each array rank, ~1.5 s of compile time each.
@njit(**_JIT)
def _copy1(dst, src):
    """dst[:] = src for 1-D arrays of equal length."""
    for a in range(src.shape[0]):
        dst[a] = src[a]


@njit(**_JIT)
def _copy2(dst, src):
    """dst[:, :] = src for 2-D arrays of equal shape."""
    for a in range(src.shape[0]):
        for b in range(src.shape[1]):
            dst[a, b] = src[a, b]


@njit(**_JIT)
def _copy3(dst, src):
    """dst[:, :, :] = src for 3-D arrays of equal shape."""
    for a in range(src.shape[0]):
        for b in range(src.shape[1]):
            for c in range(src.shape[2]):
                dst[a, b, c] = src[a, b, c]


# ----------------------------------------------------------------------------- small algebra
@njit(**_JIT)
def _rot(w, x, yq, z):
    """1/|q|^2 and the rotation matrix of q/|q| (row-major 9 entries) on scalars.

    Normalising here makes R exactly orthogonal although RK4 lets |q| drift by O(h^4), and
    makes the rod equations invariant to the scale of q.
    """
    s = 1.0 / (w * w + x * x + yq * yq + z * z)
    R00 = 1.0 - 2.0 * s * (yq * yq + z * z)
    R01 = 2.0 * s * (x * yq - w * z)
    R02 = 2.0 * s * (x * z + w * yq)
    R10 = 2.0 * s * (x * yq + w * z)
    R11 = 1.0 - 2.0 * s * (x * x + z * z)
    R12 = 2.0 * s * (yq * z - w * x)
    R20 = 2.0 * s * (x * z - w * yq)
    R21 = 2.0 * s * (yq * z + w * x)
    R22 = 1.0 - 2.0 * s * (x * x + yq * yq)
    return s, R00, R01, R02, R10, R11, R12, R20, R21, R22


@njit(**_JIT)
def quat_to_rot(q, R):
    """Rotation matrix of the quaternion q/|q| (w, x, y, z), written into R (3x3)."""
    (_, R[0, 0], R[0, 1], R[0, 2], R[1, 0], R[1, 1], R[1, 2],
     R[2, 0], R[2, 1], R[2, 2]) = _rot(q[0], q[1], q[2], q[3])


@njit(**_JIT)
def quat_mul(a, b, out):
    """Hamilton product out = a (x) b (scalar first). out must not alias a or b."""
    out[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3]
    out[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2]
    out[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1]
    out[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]


@njit(**_JIT)
def quat_exp(rotvec, out):
    """Unit quaternion of a rotation vector (angle * axis)."""
    th = np.sqrt(rotvec[0] ** 2 + rotvec[1] ** 2 + rotvec[2] ** 2)
    if th < 1e-8:
        # series to O(th^4): exact to double precision for th < 1e-8
        out[0] = 1.0 - th * th / 8.0
        s = 0.5 - th * th / 48.0
    else:
        out[0] = np.cos(0.5 * th)
        s = np.sin(0.5 * th) / th
    out[1] = s * rotvec[0]
    out[2] = s * rotvec[1]
    out[3] = s * rotvec[2]


@njit(**_JIT)
def quat_log(q, out):
    """Rotation vector of a unit quaternion (shortest rotation: the sign of q is irrelevant)."""
    out[0], out[1], out[2] = _quat_log_s(q[0], q[1], q[2], q[3])


@njit(**_JIT)
def _quat_log_s(w, x, y, z):
    """quat_log on scalars: returns the rotation vector as a 3-tuple."""
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    sv = np.sqrt(x * x + y * y + z * z)
    if sv < 1e-12:
        k = 2.0 / w if w > 0.0 else 2.0
    else:
        k = 2.0 * np.arctan2(sv, w) / sv
    return k * x, k * y, k * z


@njit(**_JIT)
def cross(a, b, out):
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


# ----------------------------------------------------------------------------- right-hand side
@njit(**_JIT)
def rod_rhs(y, prm, dy):
    """Right-hand side dy/ds of the rod ODE at state y (13) with parameters prm (10)."""
    d = _f(y[3], y[4], y[5], y[6], y[7], y[8], y[9], y[10], y[11], y[12], prm)
    for r in range(N_STATE):
        dy[r] = d[r]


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
    # the state's derivative (the arithmetic of _f, kept inline: calling _f here and
    # reusing its p' measured 45 % slower, the rotation and u being computed twice)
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


# Kirchhoff tangent stage: v = e3, so p' = R e3 (R's third column), dp' = R (om x e3) =
# om1 R e1 - om0 R e2, and no dn terms in dp'. The tangent columns live in one flat buffer T:
# blocks of KB lanes (columns), each block holding four slots (W, Wt, Wu, Acc) of N_STATE rows
# (row r of lane c of slot s in block b at (4 b + s) KBLOCK + r KB + c). A block's column
# loop has the fixed trip count KB and no branch, and the slots are compile-time constants of
# each stage variant, so LLVM sees that inputs and outputs do not overlap and vectorises the
# loop across the columns without runtime checks (padding lanes carry zeros).
KB = 8  # lanes (tangent columns) per block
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
# hold the identity quaternion, zero forces and step size 0. The Kirchhoff rods without
# distributed load (the common case: v = e3, n constant) have their own blocks and stage
# code (_batch_run_kh), the others (_batch_run_gen) the blocks after them.
SROWS = 24
SBLOCK = SROWS * KB
_SR_H = 13  # row of h
_SR_K = 14  # rows of 1/EI, 1/EI, 1/GJ
_SR_E = 17  # rows of 1/GA, 1/GA, 1/EA (0 on Kirchhoff lanes: v = e3 exactly)
_SR_F = 20  # rows of f


@njit(**_JIT)
def _batch_is_general(P, j):
    """Column j of P needs _batch_run_gen: a Cosserat rod or a distributed load."""
    return P[9, j] > 0.5 or P[6, j] != 0.0 or P[7, j] != 0.0 or P[8, j] != 0.0


@njit(**_JIT)
def _batch_pack(Y, hs, P):
    """The work buffer of _batch_run for the columns of Y (13, M) with step sizes hs (M) and
    rod parameters P (10, M); returns (W, off, nbk, nb): off[j] the offset of column j's
    lane, the columns of Kirchhoff rods without distributed load first (blocks 0 to nbk - 1,
    _batch_run_kh), then the others (blocks nbk to nb - 1, _batch_run_gen). So a column's
    path and arithmetic depend on its own parameters only, not on the other columns."""
    M = Y.shape[1]
    mg = 0
    for j in range(M):
        if _batch_is_general(P, j):
            mg += 1
    nbk = (M - mg + KB - 1) // KB
    nb = nbk + (mg + KB - 1) // KB
    W = np.zeros(nb * SBLOCK)
    for i in range(nb * KB):
        W[(i // KB) * SBLOCK + 3 * KB + i % KB] = 1.0  # padding lanes: identity quaternion
    off = np.empty(M, dtype=np.int64)
    ik = 0
    ig = nbk * KB
    for j in range(M):
        if _batch_is_general(P, j):
            i = ig
            ig += 1
        else:
            i = ik
            ik += 1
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
    return W, off, nbk, nb


@njit(**_JIT)
def _batch_unpack(W, off, Y):
    """The states of the columns of Y (13, M) from the work buffer W of _batch_run."""
    for j in range(Y.shape[1]):
        o = off[j]
        for r in range(N_STATE):
            Y[r, j] = W[o + r * KB]


@njit(**_JIT)
def _fk(w, x, yq, z, n0, n1, n2, m0, m1, m2, k0, k1, k2):
    """_fs of a Kirchhoff rod without distributed load: (p', q', m'), n' = 0."""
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
def _batch_run_kh(W, b0, b1, nsteps):
    """_batch_run of the blocks b0 <= b < b1, Kirchhoff rods without distributed load
    (n constant)."""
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
                h2 = 0.5 * h
                h6 = h / 6.0
                a = _fk(w, x, yq, z, n0, n1, n2, m0, m1, m2, k0, k1, k2)
                b_ = _fk(w + h2 * a[3], x + h2 * a[4], yq + h2 * a[5], z + h2 * a[6],
                         n0, n1, n2, m0 + h2 * a[7], m1 + h2 * a[8], m2 + h2 * a[9],
                         k0, k1, k2)
                c_ = _fk(w + h2 * b_[3], x + h2 * b_[4], yq + h2 * b_[5], z + h2 * b_[6],
                         n0, n1, n2, m0 + h2 * b_[7], m1 + h2 * b_[8], m2 + h2 * b_[9],
                         k0, k1, k2)
                d = _fk(w + h * c_[3], x + h * c_[4], yq + h * c_[5], z + h * c_[6],
                        n0, n1, n2, m0 + h * c_[7], m1 + h * c_[8], m2 + h * c_[9],
                        k0, k1, k2)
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
def _batch_run(W, nbk, nb, nsteps):
    """nsteps RK4 steps of every lane of the nb blocks of W (_batch_pack), in place."""
    if nbk > 0:
        _batch_run_kh(W, 0, nbk, nsteps)
    if nb > nbk:
        _batch_run_gen(W, nbk, nb, nsteps)


@njit(**_JIT)
def _integrate_batch(Y, hs, nsteps, P):
    """RK4 of every column j of Y (13, M), in place: nsteps steps of size hs[j] with the rod
    parameters P[:, j] (10, M).

    This is the solver's map of a segment's state (robot_linearize) and of rod shapes
    (rod_shapes, integrate: one column). The columns are the vector lanes of _batch_run (a
    column's arithmetic does not depend on M, on its lane or on the other columns, tested
    bitwise). Without distributed loads the forces are constant and are not updated.
    """
    W, off, nbk, nb = _batch_pack(Y, hs, P)
    _batch_run(W, nbk, nb, nsteps)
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
        W, off, nbk, nb = _batch_pack(Y, hs, P)
        one = np.int64(1)  # not a literal: the solver's compiled _batch_run, not a copy
        for i in range(nsteps):
            _batch_run(W, nbk, nb, one)  # one step, the same arithmetic
            _batch_unpack(W, off, Y)
            for r in range(N_STATE):
                traj[i + 1, r] = Y[r, 0]
    for r in range(N_STATE):
        y[r] = Y[r, 0]
    return y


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
def _mm(A, B, out):
    """out = A @ B for small dense matrices (explicit loops: no BLAS call overhead)."""
    for i in range(A.shape[0]):
        for j in range(B.shape[1]):
            s = 0.0
            for k in range(A.shape[1]):
                s += A[i, k] * B[k, j]
            out[i, j] = s


@njit(**_JIT)
def _chain_mm(Phi, A, out, cend=13):
    """out = Phi[:, :12] A + [0 | Phi[:, 12]] for a segment transition Phi (12 x 13) and the
    accumulated A = d xi_node / d [xi_0, L] (12 x 13), columns 6 <= j < cend only.

    Uses the structure of both: Phi's position columns are [I; 0] (a shift of the segment's
    start shifts its end and nothing else), so A's position columns stay [I; 0]; A's
    base-rotation columns 3-5 are zero (the clamp's orientation is given) and stay zero; and
    without a length column (cend = 12) column 12 stays zero. out's columns 0-5 (and 12 if
    cend = 12) are not written: they must hold [I; 0 | 0] (and 0) already. The inner loop
    runs over contiguous columns of a row.
    """
    for a in range(N_XI):
        if a < 3:
            s6, s7, s8 = A[a, 6], A[a, 7], A[a, 8]
            s9, s10, s11 = A[a, 9], A[a, 10], A[a, 11]
            s12 = A[a, 12]
        else:
            s6 = s7 = s8 = s9 = s10 = s11 = s12 = 0.0
        for k in range(3, N_XI):
            f = Phi[a, k]
            s6 += f * A[k, 6]
            s7 += f * A[k, 7]
            s8 += f * A[k, 8]
            s9 += f * A[k, 9]
            s10 += f * A[k, 10]
            s11 += f * A[k, 11]
            if cend == 13:
                s12 += f * A[k, 12]
        out[a, 6] = s6
        out[a, 7] = s7
        out[a, 8] = s8
        out[a, 9] = s9
        out[a, 10] = s10
        out[a, 11] = s11
        if cend == 13:
            out[a, 12] = s12 + Phi[a, 12]


@njit(**_JIT)
def _chain_mv(Phi, x, out):
    """out = Phi[:, :12] x, with Phi's position columns [I; 0] (see _chain_mm)."""
    for a in range(N_XI):
        s = x[a] if a < 3 else 0.0
        for k in range(3, N_XI):
            s += Phi[a, k] * x[k]
        out[a] = s


@njit(**_JIT)
def _mv(A, x, out):
    """out = A @ x (explicit loops)."""
    for i in range(A.shape[0]):
        s = 0.0
        for k in range(A.shape[1]):
            s += A[i, k] * x[k]
        out[i] = s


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
def _rot_log(Rm):
    """Rotation vector of a rotation matrix (robust for all angles < pi)."""
    c = 0.5 * (Rm[0, 0] + Rm[1, 1] + Rm[2, 2] - 1.0)
    c = min(1.0, max(-1.0, c))
    ax = np.empty(3)
    ax[0] = 0.5 * (Rm[2, 1] - Rm[1, 2])
    ax[1] = 0.5 * (Rm[0, 2] - Rm[2, 0])
    ax[2] = 0.5 * (Rm[1, 0] - Rm[0, 1])
    s = np.sqrt(ax[0] ** 2 + ax[1] ** 2 + ax[2] ** 2)
    th = np.arctan2(s, c)
    if s < 1e-12:
        return ax  # theta ~ s: the skew part is the rotation vector to O(theta^3)
    f = th / s
    for i in range(3):
        ax[i] *= f
    return ax


@njit(**_JIT)
def _left_jacobian_inv(e):
    """Inverse of the left Jacobian of SO(3) at rotation vector e:
    I - K / 2 + coef K^2 with K = hat(e), K^2 = e e^T - |e|^2 I (scalar loops: no BLAS)."""
    th2 = e[0] ** 2 + e[1] ** 2 + e[2] ** 2
    th = np.sqrt(th2)
    if th < 1e-6:
        coef = 1.0 / 12.0
    else:
        coef = (1.0 - th * np.sin(th) / (2.0 * (1.0 - np.cos(th)))) / (th * th)
    out = np.empty((3, 3))
    for a in range(3):
        for b in range(3):
            out[a, b] = coef * (e[a] * e[b] - (th2 if a == b else 0.0)) + (1.0 if a == b else 0.0)
    out[0, 1] += 0.5 * e[2]
    out[0, 2] -= 0.5 * e[1]
    out[1, 0] -= 0.5 * e[2]
    out[1, 2] += 0.5 * e[0]
    out[2, 0] += 0.5 * e[1]
    out[2, 1] -= 0.5 * e[0]
    return out


@njit(**_JIT)
def robot_linearize(
    nodes, seg_len, dseg_dinput, nsteps, jac_steps, prm, rod_input, dbase_dinput, Bm, nz,
    z_off, joint, reduced, attach, attach_R, p_plat, R_plat, force, moment, Ls, n_inputs,
    mode, res, defects, J, Phi_store, tips,
):
    """Residual of the whole robot, and its condensed linearisation.

    ``mode`` = MODE_RESIDUAL (0): residual and defects only; MODE_STORED (1): also the
    condensed right-hand side ``rlin``, using the transition matrices already in
    ``Phi_store`` (a chord / quasi-Newton step); MODE_FRESH (2): integrate the variational
    equations, store the new transition matrices in ``Phi_store`` and assemble ``J``.

    Parameters (N rods, S segments per rod)
    ----------
    nodes : (N, S, 13) node states; node 0 is the rod base (p, q set by the actuator).
    seg_len : (N,) segment length (rod length / S).
    nsteps, jac_steps : RK4 steps per segment of the state (the residual), and of the
        variational equations in MODE_FRESH (== nsteps: the exact derivative of the discrete
        map; fewer: a cheaper, approximate Jacobian for chord steps).
    dseg_dinput : (N,) d(segment length)/d(its input) (1/S for rod-feed actuators, else 0).
    prm : (N, 10) rod parameters.
    rod_input : (N,) index of the input that moves each rod.
    dbase_dinput : (N, 3) d(base position)/d(its input).
    Bm : (N, 3, 3) maps the rod's moment unknowns to m(0) (columns 0..nz-4 used).
    nz, z_off : (N,) number of rod unknowns (6 or 5) and their offset in the unknown vector.
    joint, reduced : (N,) distal joint code and 1 if the base twist is free.
    attach, attach_R : (N, 3), (N, 3, 3) attachment point and frame in the platform frame.
    p_plat, R_plat : platform position and orientation.
    force, moment : external wrench at the platform reference point (global frame).
    Ls : characteristic length for scaling moments (/Ls) and angles (*Ls).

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
    W, off, nbk, nb = _batch_pack(Yb, hb, Pb)
    one = np.int64(1)  # not a literal: the solver's compiled _batch_run, not a copy
    for s in range(1, nsteps + 1):
        _batch_run(W, nbk, nb, one)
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


# ------------------------------------------------------------------------- Newton, compiled
# status codes of newton_solve
ST_CONVERGED = 0
ST_MAX_ITER = 1
ST_SINGULAR = 2
ST_LINE_SEARCH = 3
ST_NOT_FINITE = 4
ST_BAD_LENGTH = 5
ST_MAX_JAC = 6
ST_STALLED = 7

KIND_LINEAR = 0
KIND_ROTARY = 1
KIND_FEED = 2


@njit(**_JIT)
def base_frames(inputs, kind, rod_input, origin, direction, normal, arm, rod_length,
                pos, dpos, length, dlength):
    """Actuator kinematics of every rod (see pcmkit.Robot.base_frames)."""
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


@njit(**_JIT)
def lu_factor(A, piv):
    """In-place LU with partial pivoting (A = P L U); returns False if A is singular."""
    n = A.shape[0]
    amax = 0.0
    for i in range(n):
        for j in range(n):
            amax = max(amax, abs(A[i, j]))
    for k in range(n):
        p = k
        big = abs(A[k, k])
        for i in range(k + 1, n):
            if abs(A[i, k]) > big:
                big = abs(A[i, k])
                p = i
        piv[k] = p
        if not big > 1e-14 * amax:
            return False
        if p != k:
            for j in range(n):
                t = A[k, j]
                A[k, j] = A[p, j]
                A[p, j] = t
        inv = 1.0 / A[k, k]
        for i in range(k + 1, n):
            A[i, k] *= inv
            f = A[i, k]
            if f != 0.0:
                for j in range(k + 1, n):
                    A[i, j] -= f * A[k, j]
    return True


@njit(**_JIT)
def lu_solve(LU, piv, b, x):
    """Solve with a factorisation from lu_factor: x = A^-1 b."""
    n = LU.shape[0]
    for i in range(n):
        x[i] = b[i]
    for k in range(n):
        p = piv[k]
        if p != k:
            t = x[k]
            x[k] = x[p]
            x[p] = t
    for i in range(n):
        s = x[i]
        for j in range(i):
            s -= LU[i, j] * x[j]
        x[i] = s
    for i in range(n - 1, -1, -1):
        s = x[i]
        for j in range(i + 1, n):
            s -= LU[i, j] * x[j]
        x[i] = s / LU[i, i]


@njit(**_JIT)
def _rotation_step(v, R, out):
    """out = exp(hat(v)) R (Rodrigues: I + a K + b K^2, K^2 = v v^T - |v|^2 I)."""
    th2 = v[0] ** 2 + v[1] ** 2 + v[2] ** 2
    th = np.sqrt(th2)
    if th < 1e-8:
        a = 1.0 - th * th / 6.0
        b = 0.5 - th * th / 24.0
    else:
        a = np.sin(th) / th
        b = (1.0 - np.cos(th)) / (th * th)
    E = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            E[i, j] = b * (v[i] * v[j] - (th2 if i == j else 0.0)) + (1.0 if i == j else 0.0)
    E[0, 1] -= a * v[2]
    E[0, 2] += a * v[1]
    E[1, 0] += a * v[2]
    E[1, 2] -= a * v[0]
    E[2, 0] -= a * v[1]
    E[2, 1] += a * v[0]
    _mm(E, R, out)


@njit(**_JIT)
def _eval_into(nodes, inputs, p_plat, R_plat, mode, frame, rods, force, moment, res, defects, J,
               Phi_store, tips, pos, dpos, length, dlength, out):
    """Base frames + robot_linearize; out[0] = max-norm, out[1] = merit. False if a length
    is not positive.

    ``frame`` = (kind, rod_input, origin, direction, normal, arm, rod_length, base_q) and
    ``rods`` = (nsteps, jac_steps, prm, Bm, nz, z_off, joint, reduced, attach, attach_R, Ls,
    n_inputs, S): the constants of base_frames and robot_linearize.
    """
    kind, rod_input, origin, direction, normal, arm, rod_length, base_q = frame
    (nsteps, jac_steps, prm, Bm, nz, z_off, joint, reduced, attach, attach_R, Ls, n_inputs,
     S) = rods
    base_frames(inputs, kind, rod_input, origin, direction, normal, arm, rod_length, pos, dpos,
                length, dlength)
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
    rlin = robot_linearize(nodes, seg, dseg, nsteps, jac_steps, prm, rod_input, dpos, Bm, nz,
                           z_off, joint, reduced, attach, attach_R, p_plat, R_plat, force,
                           moment, Ls, n_inputs, mode, res, defects, J, Phi_store, tips)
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


@njit(**_JIT)
def newton_solve(
    nodes, p_plat, R_plat, inputs, solve_kind, cols, units,
    kind, rod_input, origin, direction, normal, arm, rod_length, base_q,
    nsteps, jac_steps, prm, Bm, nz, z_off, joint, reduced, attach, attach_R, force, moment,
    Ls, tol, step_tol, max_iterations, max_fresh, stall_limit, stall_ratio, chord_contraction,
    max_rotation_step, lin_Phi, lin_LU, lin_piv, lin_valid, info, tips_out,
):
    """The whole Newton solve in compiled code (same algorithm as pcmkit.solve._newton_py).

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
    frame = (kind, rod_input, origin, direction, normal, arm, rod_length, base_q)
    rods = (nsteps, jac_steps, prm, Bm, nz, z_off, joint, reduced, attach, attach_R, Ls,
            n_inputs, S)
    while True:
        fresh = need_fresh
        if fresh and njev >= max_fresh:
            info[0], info[1], info[2], info[3] = ST_MAX_JAC, it, njev, norm
            return
        if fresh:
            ok, rl = _eval_into(nodes, inputs, p_plat, R_plat, mode_fresh, frame, rods, force,
                                moment, res, defects, J, lin_Phi, tips, pos, dpos, length,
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
            ok, rl = _eval_into(nodes, inputs, p_plat, R_plat, mode_stored, frame, rods, force,
                                moment, res, defects, dummyJ, lin_Phi, tips, pos, dpos, length,
                                dlength, out)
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
            ok, rl = _eval_into(trial_nodes, trial_in, trial_p, trial_R, mode_stored, frame,
                                rods, force, moment, res_t, defects_t, dummyJ, lin_Phi, tips_t,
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


POLAR_ITERATIONS = 8  # Newton-Schulz steps from a nearly orthogonal start


@njit(**_JIT)
def _polar(A):
    """The orthogonal polar factor of a 3x3 matrix: Newton-Schulz iterations
    (A <- 1.5 A - 0.5 A A^T A, quadratic) from a nearly orthogonal A; from any other
    non-singular A first the scaled Newton iteration A <- (g A + A^-T / g) / 2 (Higham),
    which converges from every non-singular start. NaN for a singular A. Scalar loops:
    no BLAS or LAPACK (each costs seconds of compile time)."""
    Ro = A.copy()
    AtA = np.empty((3, 3))
    Inv = np.empty((3, 3))
    err = np.inf
    for _ in range(POLAR_ITERATIONS + 40):
        for a in range(3):
            for b in range(3):
                AtA[a, b] = Ro[0, a] * Ro[0, b] + Ro[1, a] * Ro[1, b] + Ro[2, a] * Ro[2, b]
        err = 0.0
        for a in range(3):
            for b in range(3):
                err = max(err, abs(AtA[a, b] - (1.0 if a == b else 0.0)))
        if err < 1e-15:
            return Ro
        if err > 0.1:  # far from orthogonal: a scaled Newton step
            if not _small_inverse(Ro, Inv):
                break
            nx = 0.0
            ni = 0.0
            for a in range(3):
                for b in range(3):
                    nx += Ro[a, b] ** 2
                    ni += Inv[a, b] ** 2
            g = np.sqrt(np.sqrt(ni / nx))
            if not np.isfinite(g):
                break
            for a in range(3):
                for b in range(3):
                    Ro[a, b] = 0.5 * (g * Ro[a, b] + Inv[b, a] / g)
            continue
        for a in range(3):
            for b in range(3):
                Inv[a, b] = (Ro[a, 0] * AtA[0, b] + Ro[a, 1] * AtA[1, b]
                             + Ro[a, 2] * AtA[2, b])
        for a in range(3):
            for b in range(3):
                Ro[a, b] = 1.5 * Ro[a, b] - 0.5 * Inv[a, b]
    if err < 1e-12:
        return Ro
    Ro[:, :] = np.nan
    return Ro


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
def predict_state(w, H, nodes, position, R, inputs):
    """Weighted sum of packed states (rows of H, the last len(w) are used), unpacked.

    A packed state is [nodes (N, S, 13) raveled, platform position (3), rotation matrix (9,
    row-major), inputs]. Node quaternions are normalised and the rotation matrix is made
    orthogonal again by Newton-Schulz polar iterations (R <- 1.5 R - 0.5 R R^T R, quadratic
    convergence: two suffice for an extrapolation along a smooth path).
    """
    k = w.shape[0]
    r0 = H.shape[0] - k
    m = H.shape[1]
    v = np.zeros(m)
    for i in range(k):
        wi = w[i]
        for j in range(m):
            v[j] += wi * H[r0 + i, j]
    N, S = nodes.shape[0], nodes.shape[1]
    o = 0
    for i in range(N):
        for s in range(S):
            for j in range(13):
                nodes[i, s, j] = v[o + j]
            nq = np.sqrt(v[o + 3] ** 2 + v[o + 4] ** 2 + v[o + 5] ** 2 + v[o + 6] ** 2)
            for j in range(3, 7):
                nodes[i, s, j] /= nq
            o += 13
    for a in range(3):
        position[a] = v[o + a]
    o += 3
    A = np.empty((3, 3))
    for a in range(3):
        for b in range(3):
            A[a, b] = v[o + 3 * a + b]
    o += 9
    _copy2(R, _polar(A))
    for j in range(inputs.shape[0]):
        inputs[j] = v[o + j]


@njit(**_JIT)
def extrapolation_weights(cs, c_new, order, min_cos, max_ratio, w):
    """Lagrange weights (into w[:k], oldest first) extrapolating the rows of cs (oldest
    first, the last is the current point) to c_new over the longest tail of at most
    order + 1 rows that is a nearly straight (step cosines >= min_cos), nearly evenly stepped
    (successive step ratios within max_ratio) line continued by the new step. Returns k, or
    0 if not even the last step qualifies (the warm-start predictor, pcmkit.solve._prepare).
    """
    n, m = cs.shape
    if n < 2:
        return 0
    dn = np.empty(m)
    l_new = 0.0
    for j in range(m):
        dn[j] = c_new[j] - cs[n - 1, j]
        l_new += dn[j] * dn[j]
    l_new = np.sqrt(l_new)
    if l_new == 0.0:
        return 0
    pos = np.zeros(order + 1)  # newest first; the target is at +l_new
    npos = 1
    prev = dn.copy()
    prev_l = l_new
    d = np.empty(m)
    for k in range(n - 1, 0, -1):
        if npos > order:
            break
        ln = 0.0
        dot = 0.0
        for j in range(m):
            d[j] = cs[k, j] - cs[k - 1, j]
            ln += d[j] * d[j]
            dot += d[j] * prev[j]
        ln = np.sqrt(ln)
        if ln == 0.0:
            break
        cos = dot / (ln * prev_l)
        ratio = prev_l / ln
        if cos < min_cos or ratio < 1.0 / max_ratio or ratio > max_ratio:
            break
        pos[npos] = pos[npos - 1] - ln
        npos += 1
        _copy1(prev, d)
        prev_l = ln
    if npos < 2:
        return 0
    for a in range(npos):
        ta = pos[npos - 1 - a]
        wa = 1.0
        for b in range(npos):
            if b != a:
                tb = pos[npos - 1 - b]
                wa *= (l_new - tb) / (ta - tb)
        w[a] = wa
    return npos


# ----------------------------------------------------------------------------- sensitivities
@njit(**_JIT)
def _small_inverse(M, out):
    """out = M^-1 for a small square matrix (Gauss-Jordan with partial pivoting; M is not
    modified). Returns False if M is singular."""
    n = M.shape[0]
    A = M.copy()
    for i in range(n):
        for j in range(n):
            out[i, j] = 1.0 if i == j else 0.0
    for k in range(n):
        p = k
        big = abs(A[k, k])
        for i in range(k + 1, n):
            if abs(A[i, k]) > big:
                big = abs(A[i, k])
                p = i
        if not big > 0.0:
            return False
        if p != k:
            for j in range(n):
                t = A[k, j]
                A[k, j] = A[p, j]
                A[p, j] = t
                t = out[k, j]
                out[k, j] = out[p, j]
                out[p, j] = t
        inv = 1.0 / A[k, k]
        for j in range(n):
            A[k, j] *= inv
            out[k, j] *= inv
        for i in range(n):
            if i != k:
                f = A[i, k]
                if f != 0.0:
                    for j in range(n):
                        A[i, j] -= f * A[k, j]
                        out[i, j] -= f * out[k, j]
    return True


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


# ----------------------------------------------------------------------------- singular values
# sv_extremes / sv_all: Householder bidiagonalisation of a C-ordered copy of the matrix in a
# caller's work buffer (one fused pass over the trailing rows per step: the left reflector's
# update, the right reflector's update and the next column's v^T A), then the singular values
# of the bidiagonal B from Sturm counts of B^T B by the stationary qd transform (relatively
# accurate for a bidiagonal: Demmel-Kahan, Fernando-Parlett), SV_LANES shifts per sweep over
# B: Laguerre steps (for simple, multiple and clustered roots) + bisection for the two
# extremes, multisection for sv_all.
SV_LANES = 8
_SV_EPS = 2.220446049250313e-16
_SV_PIVMIN = 1e-290  # |pivot| below this counts as -pivmin (the data is scaled to max|a| < 1)
_SV_FLOOR = 1e-280   # a squared singular value below this (scaled) counts as 0


def sv_work_size(m: int, n: int) -> int:
    """Length of the float64 work buffer of :func:`sv_extremes` and :func:`sv_all` for an
    m x n matrix."""
    p, q = max(m, n), min(m, n)
    return p * q + 12 * q + 4 * SV_LANES + 2 * p


@njit(**_JIT)
def _sv_load(A, work):
    """Copy A into work[:m n] as a C-ordered M x N matrix, M >= N (A or A^T), scaled by a
    power of two to max|entry| in [0.5, 1). Returns (M, N, exponent of the scale, status):
    status 0 regular, 1 zero matrix, 2 a NaN or infinite entry.

    A first pass keeps per-column maxima of |a| and sums of 2^-600 a (NaN or infinite iff
    an entry is: no overflow, and fastmath cannot fold them away as it folds a - a to 0),
    elementwise over A's rows so that they vectorise; the second copies and scales.
    """
    m, n = A.shape
    M, N = max(m, n), min(m, n)
    v = m * n + 12 * N + 4 * SV_LANES
    cmax, csum = work[v:v + n], work[v + n:v + 2 * n]
    for j in range(n):
        cmax[j] = 0.0
        csum[j] = 0.0
    for i in range(m):
        r = A[i]
        for j in range(n):
            a = r[j]
            b = abs(a)
            if b > cmax[j]:
                cmax[j] = b
            csum[j] += a * 2.0 ** -600
    amax = 0.0
    check = 0.0
    for j in range(n):
        amax = max(amax, cmax[j])
        check += csum[j]
    if not abs(check) < np.inf:
        return M, N, 0, 2
    if amax == 0.0:
        return M, N, 0, 1
    ex = math.frexp(amax)[1]
    two = not -1000 < ex < 1000  # 2^-ex alone would overflow or underflow: two exact factors
    f = math.ldexp(1.0, -(ex // 2)) if two else math.ldexp(1.0, -ex)
    if m >= n:
        W = work[:m * n].reshape((m, n))
        for i in range(m):
            r, wr = A[i], W[i]
            for j in range(n):
                wr[j] = r[j] * f
    else:
        W = work[:m * n].reshape((n, m))
        for i in range(m):
            for j in range(n):
                W[j, i] = A[i, j] * f
    if two:
        f = math.ldexp(1.0, (ex // 2) - ex)
        for i in range(M * N):
            work[i] *= f
    return M, N, ex, 0


@njit(**_JIT)
def _sv_bidiag(W, d, e, w, u, s):
    """Householder bidiagonalisation of the M x N matrix W (C-ordered, M >= N, overwritten):
    d (N) the diagonal, e (N - 1) the superdiagonal of the upper bidiagonal U^T W V; w, u,
    s (N) are work. Reflectors as LAPACK's dlarfg (I - tau v v^T, v[0] = 1), not stored.

    Step k: the left reflector of column k needs v^T W[k:, k+1:] = W[k, k+1:] + s / (alpha -
    beta), with s = sum_{i > k} W[i, k] W[i, k+1:] accumulated by the previous step's pass,
    which updates each row i > k once with both reflectors: row - tau v_i w - sig z_i u, with
    z_i = row . u - tau v_i (w . u). The inner loops run over row slices from index 0 (so
    that LLVM sees contiguous, non-negative indices and vectorises them).
    """
    M, N = W.shape
    nrm2 = 0.0
    for j in range(N):
        s[j] = 0.0
    s1 = s[1:]
    for i in range(1, M):
        r = W[i, 1:]
        x = W[i, 0]
        nrm2 += x * x
        for j in range(N - 1):
            s1[j] += x * r[j]
    for k in range(N):
        alpha = W[k, k]
        if nrm2 == 0.0:
            tau, beta, scal = 0.0, alpha, 0.0
        else:
            beta = -math.copysign(math.sqrt(alpha * alpha + nrm2), alpha)
            tau = (beta - alpha) / beta
            scal = 1.0 / (alpha - beta)
        d[k] = beta
        if k == N - 1:
            break
        k1 = k + 1
        L = N - k1
        rk, wv, uv, sv = W[k, k1:], w[k1:], u[k1:], s[k1:]
        for j in range(L):
            wj = rk[j] + scal * sv[j]
            wv[j] = wj
            rk[j] -= tau * wj
        # right reflector of row k (its columns k+1..N-1)
        alpha = rk[0]
        ynrm2 = 0.0
        for j in range(1, L):
            ynrm2 += rk[j] * rk[j]
        uv[0] = 1.0
        if ynrm2 == 0.0:
            sig, gamma = 0.0, alpha
            for j in range(1, L):
                uv[j] = 0.0
        else:
            gamma = -math.copysign(math.sqrt(alpha * alpha + ynrm2), alpha)
            sig = (gamma - alpha) / gamma
            sc = 1.0 / (alpha - gamma)
            for j in range(1, L):
                uv[j] = rk[j] * sc
        e[k] = gamma
        wu = 0.0
        for j in range(L):
            wu += wv[j] * uv[j]
        ta = tau * scal
        nrm2 = 0.0
        for j in range(L):
            sv[j] = 0.0
        w0 = wv[0]
        # row k1 (not in the next column's tail), then pairs of rows (loads of w, u, s and
        # loop overheads shared), then the last row if one is left
        r = W[k1, k1:]
        a = ta * W[k1, k]
        dot = 0.0
        for j in range(L):
            dot += r[j] * uv[j]
        b = sig * (dot - a * wu)
        for j in range(L):
            r[j] = r[j] - a * wv[j] - b * uv[j]
        for i in range(k1 + 1, M - 1, 2):
            r, r2 = W[i, k1:], W[i + 1, k1:]
            a, a2 = ta * W[i, k], ta * W[i + 1, k]
            dot = dot2 = 0.0
            for j in range(L):
                dot += r[j] * uv[j]
                dot2 += r2[j] * uv[j]
            b, b2 = sig * (dot - a * wu), sig * (dot2 - a2 * wu)
            x, x2 = r[0] - a * w0 - b, r2[0] - a2 * w0 - b2
            nrm2 += x * x + x2 * x2
            r[0], r2[0] = x, x2
            for j in range(1, L):
                wj, uj = wv[j], uv[j]
                y = r[j] - a * wj - b * uj
                y2 = r2[j] - a2 * wj - b2 * uj
                r[j], r2[j] = y, y2
                sv[j] += x * y + x2 * y2
        if (M - k1 - 1) % 2:
            i = M - 1
            r = W[i, k1:]
            a = ta * W[i, k]
            dot = 0.0
            for j in range(L):
                dot += r[j] * uv[j]
            b = sig * (dot - a * wu)
            x = r[0] - a * w0 - b
            nrm2 += x * x
            r[0] = x
            for j in range(1, L):
                y = r[j] - a * wv[j] - b * uv[j]
                r[j] = y
                sv[j] += x * y


@njit(**_JIT, inline="always")
def _sv_qd_step(qi, ei, s, x, c):
    """One step of the stationary qd transform at shift x: (next s, count + pivot < 0)."""
    dp = qi + s
    if dp < _SV_PIVMIN:
        c += 1.0
        if dp > -_SV_PIVMIN:
            dp = -_SV_PIVMIN
    return (ei * s) / dp - x, c  # ei s off the critical path (s -> dp -> /)


@njit(**_JIT)
def _sv_counts(q, ee, N, x, sl, c):
    """Sturm counts of B^T B (diagonal q = d^2 of B, superdiagonal ee = e^2) at the SV_LANES
    (8) shifts x: c[l] = number of eigenvalues below x[l], from the signs of the pivots of
    the stationary qd transform L D L^T - x = L+ D+ L+^T (a pivot of magnitude below
    _SV_PIVMIN is taken as -_SV_PIVMIN). The 8 recurrences in scalars (independent chains
    of divisions); sl is unused."""
    x0, x1, x2, x3, x4, x5, x6, x7 = x[0], x[1], x[2], x[3], x[4], x[5], x[6], x[7]
    s0, s1, s2, s3, s4, s5, s6, s7 = -x0, -x1, -x2, -x3, -x4, -x5, -x6, -x7
    c0 = c1 = c2 = c3 = c4 = c5 = c6 = c7 = 0.0
    for i in range(N - 1):
        qi, ei = q[i], ee[i]
        s0, c0 = _sv_qd_step(qi, ei, s0, x0, c0)
        s1, c1 = _sv_qd_step(qi, ei, s1, x1, c1)
        s2, c2 = _sv_qd_step(qi, ei, s2, x2, c2)
        s3, c3 = _sv_qd_step(qi, ei, s3, x3, c3)
        s4, c4 = _sv_qd_step(qi, ei, s4, x4, c4)
        s5, c5 = _sv_qd_step(qi, ei, s5, x5, c5)
        s6, c6 = _sv_qd_step(qi, ei, s6, x6, c6)
        s7, c7 = _sv_qd_step(qi, ei, s7, x7, c7)
    qi = q[N - 1]
    c[0] = c0 + (qi + s0 < _SV_PIVMIN)
    c[1] = c1 + (qi + s1 < _SV_PIVMIN)
    c[2] = c2 + (qi + s2 < _SV_PIVMIN)
    c[3] = c3 + (qi + s3 < _SV_PIVMIN)
    c[4] = c4 + (qi + s4 < _SV_PIVMIN)
    c[5] = c5 + (qi + s5 < _SV_PIVMIN)
    c[6] = c6 + (qi + s6 < _SV_PIVMIN)
    c[7] = c7 + (qi + s7 < _SV_PIVMIN)


@njit(**_JIT)
def _sv_multisection(q, ee, N, t, lo, hi, K, x, sl, c):
    """Refine the brackets lo[k] <= lambda_t[k] <= hi[k] (t[k]: index of the eigenvalue of
    B^T B, ascending) of K targets until hi - lo <= 4 eps hi or hi <= _SV_FLOOR: every sweep
    splits the bracket of each unconverged target (up to SV_LANES of them) at equally many
    shifts (geometric ones while hi > 1000 lo)."""
    while True:
        nact = 0
        for k in range(K):
            if hi[k] - lo[k] > 4.0 * _SV_EPS * hi[k] and hi[k] > _SV_FLOOR:
                nact += 1
        if nact == 0:
            return
        per = max(SV_LANES // nact, 1)
        lane = 0
        for k in range(K):
            if lane + per > SV_LANES:
                break
            a, b = lo[k], hi[k]
            if not (b - a > 4.0 * _SV_EPS * b and b > _SV_FLOOR):
                continue
            for j in range(per):
                if b > 1000.0 * a:  # geometric: from b down to max(a, b 2^-30 per lane)
                    if a > _SV_FLOOR:
                        x[lane + j] = a * (b / a) ** ((j + 1.0) / (per + 1.0))
                    else:
                        x[lane + j] = b * 2.0 ** (-30.0 * (per - j) / per)
                else:
                    x[lane + j] = a + (b - a) * ((j + 1.0) / (per + 1.0))
            lane += per
        for j in range(lane, SV_LANES):
            x[j] = x[lane - 1]
        _sv_counts(q, ee, N, x, sl, c)
        lane = 0
        for k in range(K):
            if lane + per > SV_LANES:
                break
            a, b = lo[k], hi[k]
            if not (b - a > 4.0 * _SV_EPS * b and b > _SV_FLOOR):
                continue
            for j in range(per):
                xs = x[lane + j]
                if c[lane + j] <= t[k]:
                    a = max(a, xs)
                else:
                    b = min(b, xs)
            lo[k], hi[k] = a, b
            lane += per


@njit(**_JIT, inline="always")
def _sv_qd_dstep(qi, ei, eq, s, sp, spp, g, h, x, c):
    """_sv_qd_step with the derivatives s' = ds/dx, s'' and g += d log|pivot| / dx,
    h -= d^2 log|pivot| / dx^2."""
    dp = qi + s
    if dp < _SV_PIVMIN:
        c += 1.0
        if dp > -_SV_PIVMIN:
            dp = -_SV_PIVMIN
    r = 1.0 / dp
    t = sp * r
    g += t
    h += t * t - spp * r
    u = eq * (r * r)
    return (ei * s) * r - x, u * sp - 1.0, u * (spp - 2.0 * sp * t), g, h, c


@njit(**_JIT)
def _sv_counts_newton(q, ee, N, x, c, g):
    """_sv_counts (8 lanes), g = d/dx log|det(B^T B - x)| = sum_j 1 / (x - lambda_j) at
    every shift (from the derivatives of the qd recurrence: its Newton step) and, returned,
    the 8 values h = -dg/dx = sum_j 1 / (x - lambda_j)^2."""
    x0, x1, x2, x3, x4, x5, x6, x7 = x[0], x[1], x[2], x[3], x[4], x[5], x[6], x[7]
    s0, s1, s2, s3, s4, s5, s6, s7 = -x0, -x1, -x2, -x3, -x4, -x5, -x6, -x7
    c0 = c1 = c2 = c3 = c4 = c5 = c6 = c7 = 0.0
    p0 = p1 = p2 = p3 = p4 = p5 = p6 = p7 = -1.0
    r0 = r1 = r2 = r3 = r4 = r5 = r6 = r7 = 0.0
    g0 = g1 = g2 = g3 = g4 = g5 = g6 = g7 = 0.0
    h0 = h1 = h2 = h3 = h4 = h5 = h6 = h7 = 0.0
    for i in range(N):
        qi = q[i]
        ei = ee[i] if i < N - 1 else 0.0
        eq = ei * qi
        s0, p0, r0, g0, h0, c0 = _sv_qd_dstep(qi, ei, eq, s0, p0, r0, g0, h0, x0, c0)
        s1, p1, r1, g1, h1, c1 = _sv_qd_dstep(qi, ei, eq, s1, p1, r1, g1, h1, x1, c1)
        s2, p2, r2, g2, h2, c2 = _sv_qd_dstep(qi, ei, eq, s2, p2, r2, g2, h2, x2, c2)
        s3, p3, r3, g3, h3, c3 = _sv_qd_dstep(qi, ei, eq, s3, p3, r3, g3, h3, x3, c3)
        s4, p4, r4, g4, h4, c4 = _sv_qd_dstep(qi, ei, eq, s4, p4, r4, g4, h4, x4, c4)
        s5, p5, r5, g5, h5, c5 = _sv_qd_dstep(qi, ei, eq, s5, p5, r5, g5, h5, x5, c5)
        s6, p6, r6, g6, h6, c6 = _sv_qd_dstep(qi, ei, eq, s6, p6, r6, g6, h6, x6, c6)
        s7, p7, r7, g7, h7, c7 = _sv_qd_dstep(qi, ei, eq, s7, p7, r7, g7, h7, x7, c7)
    c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7] = c0, c1, c2, c3, c4, c5, c6, c7
    g[0], g[1], g[2], g[3], g[4], g[5], g[6], g[7] = g0, g1, g2, g3, g4, g5, g6, g7
    return h0, h1, h2, h3, h4, h5, h6, h7


@njit(**_JIT)
def _sv_counts_newton4(q, ee, N, x, c, g, k):
    """_sv_counts_newton for the 4 lanes k..k+3 only (one target left): c, g there, and
    the 4 values h returned twice (an 8-tuple, as _sv_counts_newton's)."""
    x0, x1, x2, x3 = x[k], x[k + 1], x[k + 2], x[k + 3]
    s0, s1, s2, s3 = -x0, -x1, -x2, -x3
    c0 = c1 = c2 = c3 = 0.0
    p0 = p1 = p2 = p3 = -1.0
    r0 = r1 = r2 = r3 = 0.0
    g0 = g1 = g2 = g3 = 0.0
    h0 = h1 = h2 = h3 = 0.0
    for i in range(N):
        qi = q[i]
        ei = ee[i] if i < N - 1 else 0.0
        eq = ei * qi
        s0, p0, r0, g0, h0, c0 = _sv_qd_dstep(qi, ei, eq, s0, p0, r0, g0, h0, x0, c0)
        s1, p1, r1, g1, h1, c1 = _sv_qd_dstep(qi, ei, eq, s1, p1, r1, g1, h1, x1, c1)
        s2, p2, r2, g2, h2, c2 = _sv_qd_dstep(qi, ei, eq, s2, p2, r2, g2, h2, x2, c2)
        s3, p3, r3, g3, h3, c3 = _sv_qd_dstep(qi, ei, eq, s3, p3, r3, g3, h3, x3, c3)
    c[k], c[k + 1], c[k + 2], c[k + 3] = c0, c1, c2, c3
    g[k], g[k + 1], g[k + 2], g[k + 3] = g0, g1, g2, g3
    return h0, h1, h2, h3, h0, h1, h2, h3


@njit(**_JIT, inline="always")
def _sv_laguerre(n, m, ag, h):
    """Laguerre's step for a root of multiplicity m of a degree n real-rooted polynomial from
    a point outside its roots with |p'/p| = ag, h = sum 1/d_j^2: exact for an m-fold root
    and n - m equal others; for m = 1 it does not overshoot the nearest root."""
    disc = max((n - m) / m * (n * h - ag * ag), 0.0)
    return n / (ag + math.sqrt(disc))


@njit(**_JIT)
def _sv_extreme_pair(q, ee, N, br, x, c, g):
    """Refine br = [lo_max, lo_min, hi_max, hi_min] around the largest and the smallest
    eigenvalue of B^T B until hi - lo <= 4 eps hi (or hi_min <= _SV_FLOOR).

    Each target has 4 lanes per sweep. Its base point b is its best bound on the outer side
    (hi for the largest, lo for the smallest), where all roots lie on one side. From g =
    d log|det| / dx and h = -dg/dx at b (_sv_counts_newton), with me = g^2 / h (the
    multiplicity the roots look like from b: 1 for a simple root, m for m equal ones), the
    distances d1 = L(1) and dm = L(me) of Laguerre's steps (_sv_laguerre: L(1) does not
    overshoot the nearest root and is cubic for a simple one; L(me) is exact for a multiple
    root, and for a cluster of nearly equal values seen from afar) give the lanes, with z =
    min(dm, hi - lo) and m2 = 1.5 eps b: b -+ (d1 - m2), b -+ (z - phi (z - d1)), b -+ (z -
    phi^3 (z - d1) - m2) and b -+ (dm + m2) (or d1 + m2 for a simple root: the point beyond
    it that closes the bracket). phi (1/16 at first) adapts to how good z has been: squared
    when the third lane fell short of the root and the fourth beyond it, its square root
    when the second and third overshot. Within 20 eps the last sweep splits the bracket in
    5. Points outside the bracket are replaced by bisection points; every point is
    classified by its count alone, so the brackets are Sturm-count exact whatever the
    steps' quality. A cluster of 12 equal values takes no more sweeps than a simple value.
    """
    tmax = N - 1.0
    n = float(N)
    gb_max = gb_min = 0.0  # g at the base points (0: not known yet)
    hb_max = hb_min = 0.0  # h at the base points
    phi_max = phi_min = 0.0625  # lanes 1, 2 at offsets phi, phi^3 of w from z
    for _ in range(600):
        lo_a, lo_b, hi_a, hi_b = br[0], br[1], br[2], br[3]
        done_a = hi_a - lo_a <= 4.0 * _SV_EPS * hi_a
        done_b = hi_b - lo_b <= 4.0 * _SV_EPS * hi_b or hi_b <= _SV_FLOOR
        if done_a and done_b:
            return
        for side in range(2):
            lo, hi = br[side], br[2 + side]
            k = 4 * side
            if done_a if side == 0 else done_b:
                for j in range(4):
                    x[k + j] = hi
                continue
            gb, hb = (gb_max, hb_max) if side == 0 else (gb_min, hb_min)
            ag = abs(gb)
            if not (0.0 < ag < np.inf and 0.0 < hb < np.inf):
                b = hi if side == 0 else lo  # evaluate g and h at the base first
                x[k] = b
                for j in range(1, 4):
                    x[k + j] = lo + (hi - lo) * (0.25 * j)
                continue
            if hi - lo <= 20.0 * _SV_EPS * hi:  # the last sweep: 5 equal parts
                for j in range(4):
                    x[k + j] = lo + (hi - lo) * (0.2 * (j + 1))
                continue
            b, sg = (hi, -1.0) if side == 0 else (lo, 1.0)  # lanes go away from b
            mar = 1.5 * _SV_EPS * b
            me = min(max(ag * ag / hb, 1.0), n)  # multiplicity seen from b
            d1 = _sv_laguerre(n, 1.0, ag, hb)
            dm = _sv_laguerre(n, me, ag, hb)
            z = min(dm, hi - lo)  # the root is at most this far from b (estimate)
            phi = phi_max if side == 0 else phi_min
            x[k] = b + sg * (d1 - mar)
            x[k + 1] = b + sg * (z - phi * (z - d1))
            x[k + 2] = b + sg * (z - phi * phi * phi * (z - d1) - mar)
            x[k + 3] = b + sg * ((d1 if me < 1.5 else dm) + mar)
            # outside the bracket: bisection points of [lo, hi] (or of its part on the
            # root's side of b -+ d1)
            a0, a1 = lo, hi
            if lo < x[k] < hi:
                if side == 0:
                    a1 = x[k]
                else:
                    a0 = x[k]
            frac = 0.5
            for j in range(4):
                if not lo < x[k + j] < hi:
                    x[k + j] = a0 + (a1 - a0) * frac
                    frac = 0.25 if frac == 0.5 else 0.75
        if done_a or done_b:  # one target left: its 4 lanes only
            hs = _sv_counts_newton4(q, ee, N, x, c, g, 4 if done_a else 0)
        else:
            hs = _sv_counts_newton(q, ee, N, x, c, g)
        for side in range(2):
            if done_a if side == 0 else done_b:
                continue
            t = tmax if side == 0 else 0.0
            lo, hi = br[side], br[2 + side]
            k = 4 * side
            # adapt phi: lanes 1 and 2 both beyond the root: the estimate z overshoots
            # (offsets towards d1); lane 2 short of it and lane 3 beyond: z is accurate to
            # phi^3 w (offsets squared)
            phi = phi_max if side == 0 else phi_min
            beyond1 = c[k + 1] <= t if side == 0 else c[k + 1] > t
            beyond2 = c[k + 2] <= t if side == 0 else c[k + 2] > t
            beyond3 = c[k + 3] <= t if side == 0 else c[k + 3] > t
            if beyond1 and beyond2:
                phi = min(math.sqrt(phi), 0.5)
            elif beyond3 and not beyond2:
                phi = max(phi * phi, 1e-5)
            if side == 0:
                phi_max = phi
            else:
                phi_min = phi
            for j in range(4):
                xs = x[k + j]
                if c[k + j] <= t:
                    if xs >= lo:
                        lo = xs
                        if side == 1 and c[k + j] == 0.0:
                            gb_min, hb_min = g[k + j], hs[k + j]
                else:
                    if xs <= hi:
                        hi = xs
                        if side == 0 and c[k + j] >= N:
                            gb_max, hb_max = g[k + j], hs[k + j]
            br[side], br[2 + side] = lo, hi


@njit(**_JIT)
def _sv_prepare(A, work):
    """Load, scale and bidiagonalise A in work; returns (N, exponent, status) with the
    squares of the bidiagonal in work (see _sv_slices), status as _sv_load's."""
    M, N, ex, status = _sv_load(A, work)
    if status != 0:
        return N, ex, status
    o = M * N
    d, e = work[o:o + N], work[o + N:o + 2 * N]
    w, u, s = work[o + 2 * N:o + 3 * N], work[o + 3 * N:o + 4 * N], work[o + 4 * N:o + 5 * N]
    _sv_bidiag(work[:o].reshape((M, N)), d, e, w, u, s)
    e[N - 1] = 0.0
    return N, ex, 0


@njit(**_JIT)
def sv_extremes(A, work):
    """(largest, smallest) singular value of the real matrix A (m x n), (NaN, NaN) if A has
    a NaN or infinite entry. work: float64, length sv_work_size(m, n), overwritten.

    Householder bidiagonalisation (backward stable, as LAPACK's), then the extremes of the
    bidiagonal B to full relative precision (brackets of relative width <= 4 eps in
    sigma^2) by _sv_extreme_pair (Laguerre steps checked by Sturm counts, and bisection),
    from the brackets: the largest in [max row/column norm, Gershgorin bound of B^T B], the
    smallest from 1/||B^-1||_inf and 1/||B^-1||_1 (exact recurrences): sqrt(lam mu) <=
    sigma_min <= sqrt(N) min(lam, mu). About 24 us for 42 x 42 (LAPACK's gesdd: ~60 us).
    """
    N, ex, status = _sv_prepare(A, work)
    if status == 2:
        return np.nan, np.nan
    if status == 1:
        return 0.0, 0.0
    o = A.shape[0] * A.shape[1]
    d, e = work[o:o + N], work[o + N:o + 2 * N]
    q, ee = work[o + 5 * N:o + 6 * N], work[o + 6 * N:o + 7 * N]
    v = o + 12 * N
    x, sl, c = work[v:v + SV_LANES], work[v + SV_LANES:v + 2 * SV_LANES], \
        work[v + 2 * SV_LANES:v + 3 * SV_LANES]
    br = work[v + 3 * SV_LANES:v + 4 * SV_LANES]  # lo_max, lo_min, hi_max, hi_min
    lmax = 0.0
    gmax = 0.0
    prev = 0.0  # |a_{i-1} b_{i-1}|
    for i in range(N):
        q[i] = d[i] * d[i]
        ee[i] = e[i] * e[i]
        eb = ee[i - 1] if i > 0 else 0.0
        lmax = max(lmax, q[i] + ee[i], q[i] + eb)
        ab = abs(d[i] * e[i])
        gmax = max(gmax, q[i] + eb + ab + prev)
        prev = ab
    # 1/||B^-1||_inf (lam) and 1/||B^-1||_1 (mu)
    lam = abs(d[N - 1])
    mlam = lam
    for i in range(N - 2, -1, -1):
        if lam == 0.0:
            break
        lam = abs(d[i]) * (lam / (lam + abs(e[i])))
        mlam = min(mlam, lam)
    mu = abs(d[0])
    mmu = mu
    for i in range(1, N):
        if mu == 0.0:
            break
        mu = abs(d[i]) * (mu / (mu + abs(e[i - 1])))
        mmu = min(mmu, mu)
    mlam = min(mlam, lam)
    mmu = min(mmu, mu)
    br[0] = 0.999 * lmax
    br[2] = 1.001 * gmax
    br[1] = 0.98 * (mlam * mmu)
    br[3] = min(1.02 * N * min(mlam, mmu) ** 2, br[2])
    if br[3] == 0.0:
        br[1] = 0.0
    if N == 1:
        br[0] = br[1] = br[2] = br[3] = q[0]
    else:
        _sv_extreme_pair(q, ee, N, br[:4], x, sl, c)
    smax = math.sqrt(0.5 * (br[0] + br[2]))
    smin = math.sqrt(0.5 * (br[1] + br[3])) if br[3] > _SV_FLOOR else 0.0
    return math.ldexp(smax, ex), math.ldexp(smin, ex)


@njit(**_JIT)
def sv_all(A, work, out):
    """All min(m, n) singular values of the real matrix A (m x n) into out, descending (NaN
    if A has a NaN or infinite entry); as sv_extremes, each value bisected from [0, the
    Gershgorin bound of B^T B]. Meant for small matrices."""
    N, ex, status = _sv_prepare(A, work)
    if status != 0:
        for i in range(N):
            out[i] = np.nan if status == 2 else 0.0
        return
    o = A.shape[0] * A.shape[1]
    d, e = work[o:o + N], work[o + N:o + 2 * N]
    q, ee = work[o + 5 * N:o + 6 * N], work[o + 6 * N:o + 7 * N]
    lo, hi, t = work[o + 7 * N:o + 8 * N], work[o + 8 * N:o + 9 * N], work[o + 9 * N:o + 10 * N]
    v = o + 12 * N
    x, sl, c = work[v:v + SV_LANES], work[v + SV_LANES:v + 2 * SV_LANES], \
        work[v + 2 * SV_LANES:v + 3 * SV_LANES]
    gmax = 0.0
    prev = 0.0
    for i in range(N):
        q[i] = d[i] * d[i]
        ee[i] = e[i] * e[i]
        eb = ee[i - 1] if i > 0 else 0.0
        ab = abs(d[i] * e[i])
        gmax = max(gmax, q[i] + eb + ab + prev)
        prev = ab
    for k in range(N):
        lo[k], hi[k], t[k] = 0.0, 1.001 * gmax, N - 1.0 - k
    _sv_multisection(q, ee, N, t, lo, hi, N, x, sl, c)
    for k in range(N):
        out[k] = math.ldexp(math.sqrt(0.5 * (lo[k] + hi[k])), ex) if hi[k] > _SV_FLOOR else 0.0

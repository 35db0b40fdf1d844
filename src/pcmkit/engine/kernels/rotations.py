"""Quaternions and rotation matrices in scalar code (the rods' and the platform's orientations).

Part of :mod:`pcmkit.engine.kernels` (array layouts and equations there)."""

from __future__ import annotations

import numpy as np
from numba import njit

from ._base import _JIT
from .linalg import _mm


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

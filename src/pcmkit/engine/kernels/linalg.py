"""Small dense linear algebra: products, the LU factorisation the Newton loop uses, a 3 x 3 inverse.

Part of :mod:`pcmkit.engine.kernels` (array layouts and equations there)."""

from __future__ import annotations

import numpy as np
from numba import njit

from ._base import _JIT, N_XI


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

"""Singular values of small dense matrices (bidiagonalisation and qd counts).

Part of :mod:`pcmkit.engine.kernels` (array layouts and equations there)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._base import _JIT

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
    sigma_min <= sqrt(N) min(lam, mu). Faster than LAPACK's gesdd at the solver's sizes
    (docs/solver.md "Kernels").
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

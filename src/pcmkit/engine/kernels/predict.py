"""Predicted start states of warm solves (polynomial extrapolation along a chain).

Part of :mod:`pcmkit.engine.kernels` (array layouts and equations there)."""

from __future__ import annotations

import numpy as np
from numba import njit

from ._base import _JIT, _copy1, _copy2
from .linalg import _polar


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

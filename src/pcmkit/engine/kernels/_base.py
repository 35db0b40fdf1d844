"""What every kernel module shares: numba options, layout constants, codes, copies.

Part of :mod:`pcmkit.engine.kernels` (array layouts and equations there)."""

from __future__ import annotations

from .._cache_guard import refresh

# before any kernel is loaded: numba's cache of a kernel is stale when a callee's file changed
refresh()

from numba import njit  # noqa: E402

from ...rod import _compile_notice  # noqa: E402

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
# Explicit loops instead of slice assignment (a[:] = b): numba's broadcasting setitem costs
# compile time for each array rank (docs/solver.md "Compile time").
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


# Kirchhoff tangent stage: v = e3, so p' = R e3 (R's third column), dp' = R (om x e3) =
# om1 R e1 - om0 R e2, and no dn terms in dp'. The tangent columns live in one flat buffer T:
# blocks of KB lanes (columns), each block holding four slots (W, Wt, Wu, Acc) of N_STATE rows
# (row r of lane c of slot s in block b at (4 b + s) KBLOCK + r KB + c). A block's column
# loop has the fixed trip count KB and no branch, and the slots are compile-time constants of
# each stage variant, so LLVM sees that inputs and outputs do not overlap and vectorises the
# loop across the columns without runtime checks (padding lanes carry zeros).
KB = 8  # lanes (tangent columns) per block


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

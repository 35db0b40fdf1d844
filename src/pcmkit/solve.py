"""Newton solver for the statics of a parallel continuum robot (multiple shooting).

Unknowns (SI; the solver works on them scaled, see ``_column_units``)
---------------------------------------------------------------------

=====================  =======  ===============================================================
block                  size     meaning
=====================  =======  ===============================================================
z_i (rod i)            6 or 5   n_i(0) (3, N) and m_i(0) (3, N m); 2 moment components when the
                                base is free to twist (the torsion is then zero)
nodes of rod i         12(S-1)  interior multiple-shooting nodes (p, rotation, n, m); condensed
                                out of the linear system rod by rod
p_P                    3        platform position, m                    (FK only)
phi_P                  3        platform rotation increment, rad        (FK, IK with position)
inputs                 n        actuator inputs, m or rad               (IK only)
=====================  =======  ===============================================================

Residuals (scaled: metres and newtons; angles times Ls, moments divided by Ls)
------------------------------------------------------------------------------

=====================  =======  ===============================================================
block                  size     meaning
=====================  =======  ===============================================================
closure of rod i       3        p_i(L) - p_P - R_P r_i                                 (eq. 15)
distal joint of rod i  3 or 2   m_i(L) = 0 (spherical, eq. 16), orientation error (clamped),
                                tangent alignment + zero torsion (clamped, free twist)
segment defects        12(S-1)  continuity of the state between segments
force balance          3        sum_i n_i(L) - F_ext                                   (eq. 17)
moment balance         3        sum_i (p_i(L) - p_P) x n_i(L) + m_i(L) - M_ext         (eq. 17)
=====================  =======  ===============================================================

The platform rotation is updated multiplicatively, R_P <- exp(hat(phi)) R_P, so the unit
quaternion condition (eq. 18) holds by construction and the dense system is 6N + 6 (FK with
clamped bases), not 6N + 7. The Jacobian is exact: each rod's variational equations are
integrated by the same RK4 stages as its state, so Newton converges quadratically.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

from .engine import NewtonSettings, newton_settings
from .engine import kernels as K
from .rotations import (
    matrix_from_quaternion,
    matrix_from_rotation_vector,
)
from .solution import Solution, SolverState

__all__ = ["Linearization", "solve", "solve_home"]

DEFAULT_TOL = 1e-9
DEFAULT_STEP_TOL = 1e-6
QUATERNION_NORM_TOL = 1e-4  # accepted |norm - 1| of a given orientation (then normalised)
MAX_ROTATION_STEP = 0.2  # rad of platform rotation per Newton iteration
STALL_RATIO = 0.7  # a fresh Jacobian "stalls" if its residual is above this times the last's
CHORD_CONTRACTION = 0.7  # chord steps contracting slower than this: refresh J (also when
                         # more than K.CHORD_MAX_STEPS further chord steps would be needed)
# Polynomial predictor (see _prepare): a warm solve that continues a chain of solves along a
# smooth path starts from the Lagrange extrapolation of the chain's last (up to
# PREDICTOR_ORDER + 1) states.
USE_PREDICTOR = True  # under load, a curved start pays (docs/solver.md "Predictor")
PREDICTOR_ORDER = 4  # fastest order on the warm paths overall (docs/solver.md "Predictor")
PREDICTOR_COSINE = 0.98  # extrapolate along the last steps only if the new one continues them
# Under load a Jacobian one solve old does not contract (docs/solver.md "Fresh-start rule"):
# after failed chord steps the next solves start fresh, every FRESH_RETRY-th tries chords again
FRESH_RETRY = 4
# A chord-only solve of this many iterations costs more than a fresh (coarse) Jacobian and one
# step: it counts as a chord failure (docs/solver.md "Expensive chord solves")
CHORD_EXPENSIVE = 4
PREDICTOR_MAX_RATIO = 2.0  # ... and only over steps whose lengths are within this factor
# SolverState.prev of a start that keeps no predictor history: the workspace wavefront, where
# building it costs more than it saves (docs/solver.md "Predictor history")
NO_HISTORY = ("none",)


@dataclass
class _Problem:
    """What is fixed in one solve: mode, targets and load."""

    kind: str                  # "forward" | "inverse"
    inputs: NDArray | None     # FK target inputs
    position: NDArray | None   # IK target position
    rotation: NDArray | None   # IK target orientation (pose-principal robots)
    force: NDArray
    moment: NDArray

    def interpolate(self, start: _Problem, t: float) -> _Problem:
        """The problem a fraction t of the way from ``start`` to ``self``."""
        def lerp(a, b):
            return None if b is None else (1 - t) * a + t * b
        rot = self.rotation
        if rot is not None and start.rotation is not None:
            from .rotations import rotation_vector_from_matrix
            d = rotation_vector_from_matrix(rot @ start.rotation.T)
            rot = matrix_from_rotation_vector(t * d) @ start.rotation
        return _Problem(self.kind, lerp(start.inputs, self.inputs),
                        lerp(start.position, self.position), rot,
                        lerp(start.force, self.force), lerp(start.moment, self.moment))


# Largest change of the problem in one continuation step (and in a direct warm start): small
# enough that Newton stays on the branch it starts from (a flexible robot has several
# equilibria for the same inputs; large jumps can land on another one).
STEP_FORCE = 10.0       # N
STEP_INPUT = 0.05       # m (rad inputs: STEP_ANGLE)
STEP_ANGLE = 0.1        # rad
STEP_POSITION = 0.05    # m

# Continuation (cold starts, and warm starts further than one step away): the path is the
# straight line from the start problem to the target (inputs or pose, and load), followed in
# steps of at most CONTINUATION_MAX_STEP continuation steps (_distance units). Intermediate
# points are only stepping stones: they are solved to CONTINUATION_TOL (scaled residual) and
# CONTINUATION_STEP_TOL (scaled Newton step) in at most CONTINUATION_MAX_ITERATIONS
# iterations; the last point to the caller's tolerances. Few steps of moderate size: every
# step needs fresh Jacobians however large (docs/solver.md "Continuation steps").
CONTINUATION_MAX_STEP = 1.7
CONTINUATION_TOL = 1e-3
CONTINUATION_STEP_TOL = 1e-2
CONTINUATION_MAX_ITERATIONS = 12
CONTINUATION_GOOD_ITERATIONS = 6  # a step that needed more does not let the next one grow
CONTINUATION_MIN_STEP = 1.0 / 1024  # of the whole path: give up below this
# Branch check: a converged step is accepted only if the corrector moved the solved part of
# the pose (platform position, parasitic rotation, IK inputs) by at most this much away from
# the first-order (Euler) prediction of the step; otherwise the step is halved. Jumps to
# another equilibrium move far more than steps on the branch (docs/solver.md "Branch check").
BRANCH_ANGLE = STEP_ANGLE        # rad
BRANCH_POSITION = STEP_POSITION  # m
BRANCH_INPUT = STEP_INPUT        # m (rad inputs: BRANCH_ANGLE)


def _distance(robot, a: _Problem, b: _Problem) -> float:
    """How many continuation steps the change from problem a to problem b needs (>= 0)."""
    Ls = robot.engine.data.Ls
    d = max(_max_abs(b.force - a.force) / STEP_FORCE,
            _max_abs(b.moment - a.moment) / (STEP_FORCE * Ls))
    if b.inputs is not None and a.inputs is not None:
        d = max(d, _max_abs((b.inputs - a.inputs) / _input_steps(robot)))
    if b.position is not None and a.position is not None:
        d = max(d, _max_abs(b.position - a.position) / STEP_POSITION)
    if b.rotation is not None and a.rotation is not None:
        d = max(d, _rotation_angle(b.rotation, a.rotation) / STEP_ANGLE)
    return d


def _input_steps(robot) -> NDArray[np.float64]:
    """One continuation step of each input (STEP_INPUT m, or STEP_ANGLE rad), memoised."""
    return robot.engine.memo("solver_input_steps", lambda: np.array(
        [STEP_ANGLE if u == "rad" else STEP_INPUT for u in robot.input_units]))


def _max_abs(v: NDArray) -> float:
    """Largest absolute entry of a small vector (NaN propagates; Python floats are faster
    than a NumPy reduction at this size)."""
    out = 0.0
    for x in v.tolist():
        x = abs(x)
        if not x <= out:  # NaN as well
            out = x
    return out


def _rotation_angle(Ra: NDArray, Rb: NDArray) -> float:
    """Angle (rad) of the rotation Ra Rb^T between two rotation matrices."""
    c = 0.5 * (float(np.vdot(Ra, Rb)) - 1.0)  # trace(Ra Rb^T) = sum of elementwise products
    if c > 0.99:  # small angles: from the skew part, accurate where acos is not
        M = Ra @ Rb.T
        s = 0.5 * math.sqrt((M[2, 1] - M[1, 2]) ** 2 + (M[0, 2] - M[2, 0]) ** 2
                            + (M[1, 0] - M[0, 1]) ** 2)
        return math.asin(min(1.0, s))
    return math.acos(max(-1.0, c))


class _Workspace:
    """Preallocated arrays of one robot's kernels, allocated on first use (the compiled
    Newton loop allocates its own, so a warm solve that needs no continuation never pays)."""

    def __init__(self, robot, max_jacobians: int = 1 << 30, stall_limit: int = 0) -> None:
        self._robot = robot
        # options of the solve, read by both Newton backends: at most this many fresh
        # Jacobians per Newton solve (solve()'s max_jacobians), and give up after this many
        # fresh Jacobians in a row that did not reduce the residual (0: never)
        self.max_jacobians = max_jacobians
        self.stall_limit = stall_limit

    def __getattr__(self, name: str):
        if name.startswith("__") or "_robot" not in self.__dict__ or "res" in self.__dict__:
            raise AttributeError(name)
        self._allocate(self._robot)
        return self.__dict__[name]

    def _allocate(self, robot) -> None:
        lay = robot.engine.data
        N, S = lay.n_rods, lay.n_segments
        nr = lay.n_z + 6
        self.res = np.zeros(nr)
        self.defects = np.zeros((N, max(S - 1, 0), 12))
        self.J = np.zeros((nr, nr + robot.n_inputs))
        self.Phi = np.zeros((N, S, 12, 13))
        self.tips = np.zeros((N, 13))
        self.res_t = np.zeros(nr)
        self.defects_t = np.zeros_like(self.defects)
        self.tips_t = np.zeros((N, 13))
        self.dummy_J = np.zeros((1, 1))
        self.dummy_Phi = np.zeros((1, 1, 12, 13))


def _columns(robot, kind: str) -> NDArray[np.int64]:
    """Indices of the unknown columns of the full Jacobian for a kind of solve."""
    return robot.engine.columns(kind)


def _column_units(robot) -> NDArray[np.float64]:
    """SI size of one scaled unit of every column of the full Jacobian."""
    return robot.engine.column_units()


def _column_units_of_kind(robot, kind: str) -> NDArray[np.float64]:
    """_column_units(robot)[_columns(robot, kind)]."""
    return robot.engine.column_units(kind)


def _evaluate(robot, st: SolverState, prob: _Problem, ws: _Workspace, jac: bool,
              lin_Phi: NDArray | None = None, trial: bool = False, exact: bool = True):
    """Set the base nodes from the inputs and evaluate the residual.

    jac=True: fresh linearisation (transition matrices into ``ws.Phi``, Jacobian into
    ``ws.J``). Otherwise, with ``lin_Phi``: the condensed right-hand side of a chord step with
    those stored transition matrices; without: the residual only. ``trial`` evaluations go
    to the ``*_t`` buffers so that the linearisation point's defects stay in ``ws.defects``.
    Returns (rlin, norm, merit, dpos, dlength), or None if a rod length is not positive.
    """
    engine = robot.engine
    bases = engine.set_bases(st.nodes, st.inputs)
    if bases is None:
        return None
    dpos, length, dlength = bases
    force = engine.applied_force(prob.force)
    if jac:
        mode, Phi, J = K.MODE_FRESH, ws.Phi, ws.J
    elif lin_Phi is not None:
        mode, Phi, J = K.MODE_STORED, lin_Phi, ws.dummy_J
    else:
        mode, Phi, J = K.MODE_RESIDUAL, ws.dummy_Phi, ws.dummy_J
    if trial:
        res, dfc, tips = ws.res_t, ws.defects_t, ws.tips_t
    else:
        res, dfc, tips = ws.res, ws.defects, ws.tips
    rlin = engine.linearize(st.nodes, st.position, st.rotation, dpos, length, dlength, force,
                            prob.moment, mode, res, dfc, J, Phi, tips,
                            jac_steps=None if exact else engine.data.jac_steps)
    with np.errstate(over="ignore", invalid="ignore"):
        norm = max(np.max(np.abs(res)), np.max(np.abs(dfc)) if dfc.size else 0.0)
        merit = float(res @ res + np.sum(dfc * dfc))
    return rlin, norm, merit, dpos, dlength


def _apply(robot, st: SolverState, dx: NDArray, alpha: float, kind: str, ws: _Workspace,
           dpos: NDArray, dlength: NDArray, Phi: NDArray | None = None) -> SolverState:
    """A new state: st + alpha * dx (dx in SI over the full column layout).

    The interior nodes follow the segment maps linearised by ``Phi`` (default ``ws.Phi``)
    and the defects in ``ws.defects``.
    """
    lay = robot.engine.data
    Nz = lay.n_z
    new = st.copy()
    if kind == "forward":
        new.position = st.position + alpha * dx[Nz:Nz + 3]
    new.rotation = matrix_from_rotation_vector(alpha * dx[Nz + 3:Nz + 6]) @ st.rotation
    dinp = dx[Nz + 6:]
    new.inputs = st.inputs + alpha * dinp
    drod = dinp[lay.rod_input]
    kern = robot.engine.kernels
    kern.robot_update(new.nodes, ws.Phi if Phi is None else Phi, ws.defects, dx[:Nz],
                      dpos * drod[:, None], dlength * drod, lay.Bm, lay.nz, lay.z_off, lay.Ls,
                      alpha)
    return new


@dataclass
class _NewtonResult:
    state: SolverState
    converged: bool
    status: str
    message: str
    iterations: int
    residual_norm: float
    jacobian_evaluations: int = 0
    tips: NDArray | None = None  # (N, 13) rod tips at the state, when known
    fraction: float = 1.0  # of a continuation path: how far it got (the state is there)
    step_limit: bool = False  # the continuation stopped at the caller's step limit


@dataclass(frozen=True)
class Linearization:
    """A factorised solver Jacobian and the segment transition matrices it came with.

    Kept in the SolverState so that the next solve (a warm start, a continuation step) can
    take chord steps with it instead of integrating the variational equations again.
    """

    kind: str
    Phi: NDArray
    lu: tuple
    #: solves in a row of this chain that started with chord steps from a stored
    #: linearisation and still needed a fresh Jacobian
    chord_failures: int = 0
    #: solves in a row that then started with a fresh Jacobian (see start_fresh)
    fresh_streak: int = 0

    def start_fresh(self) -> bool:
        """Should the next solve skip the chord steps and start with a fresh Jacobian?

        Yes after two solves in a row whose chord steps from the stored Jacobian did not
        suffice (their first chord iterations were wasted), except every FRESH_RETRY-th
        solve, which tries the chord steps again (the path may have become more linear).
        """
        return self.chord_failures >= 2 and self.fresh_streak < FRESH_RETRY


_Linearization = Linearization  # the old name, for code that still imports it


def _factorise(A: NDArray):
    lu = scipy.linalg.lu_factor(A, check_finite=False)
    d = np.abs(np.diag(lu[0]))
    if not np.all(np.isfinite(d)) or d.min() <= 1e-14 * max(d.max(), 1e-300):
        return None
    return lu


def _parameters(robot, prob: _Problem) -> tuple[str, NDArray]:
    """The problem's parameters as one scaled vector (for the predictor's path geometry):
    inputs (FK) or position [and rotation] (IK) and the load, each divided by its
    continuation step."""
    scales = robot.engine.memo("solver_parameter_scales", dict)
    if prob.kind == "forward":
        sc = scales.get("forward")
        if sc is None:
            sc = scales["forward"] = 1.0 / np.concatenate([
                _input_steps(robot), np.full(3, STEP_FORCE),
                np.full(3, STEP_FORCE * robot.engine.data.Ls)])
        return "forward", np.concatenate((prob.inputs, prob.force, prob.moment)) * sc
    rot = prob.rotation is not None
    sc = scales.get(("inverse", rot))
    if sc is None:
        sc = scales[("inverse", rot)] = 1.0 / np.concatenate([
            np.full(3, STEP_POSITION), np.full(3, STEP_FORCE),
            np.full(3, STEP_FORCE * robot.engine.data.Ls), np.full(3 if rot else 0, STEP_ANGLE)])
    if rot:
        v = np.concatenate((prob.position, prob.force, prob.moment,
                            _rotation_parameter(prob.rotation)))
    else:
        v = np.concatenate((prob.position, prob.force, prob.moment))
    return "inverse", v * sc


def _rotation_parameter(R: NDArray) -> NDArray:
    """2 vec(q) = 2 sin(angle/2) axis of a rotation matrix: a cheap coordinate of rotations,
    equal to the rotation vector to second order (for the predictor's path geometry)."""
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    if tr < -0.9:  # near a half turn: the full conversion
        from .rotations import quaternion_from_matrix
        return 2.0 * quaternion_from_matrix(R)[1:]
    k = 1.0 / math.sqrt(1.0 + tr)  # 2 vec(q) = skew(R) / (2 w), w = sqrt(1 + tr) / 2
    return np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]) * k


def _prepare(robot, st: SolverState, prob: _Problem,
             predict: bool = True) -> tuple[SolverState, bool]:
    """The start of a solve: the state with the problem's targets set, extrapolated from the
    last solves of the chain when the new one continues them (polynomial predictor).

    ``st.prev`` holds the chain's history: ``(kind, (cs, H))`` for up to PREDICTOR_ORDER + 1
    earlier converged solves, oldest first, the last being ``st`` itself: ``cs`` their scaled
    problem parameters (:func:`_parameters`) and ``H`` their states packed, as rows
    (:func:`_pack_state`; the kernels' ``predict_state`` unpacks them). Over the longest
    tail of that history that lies on a nearly straight line with nearly regular steps, and
    continues to the new parameters, the state is extrapolated by Lagrange polynomials in
    the path length (order = points - 1, at most PREDICTOR_ORDER). Returns the prepared
    state and whether it was extrapolated.
    """
    new = st.copy()
    predicted = False
    if st.prev is NO_HISTORY:  # the result keeps none either (see _remember_start)
        _set_targets(new, prob)
        return new, predicted
    if not USE_PREDICTOR:
        new.prev = None
        _set_targets(new, prob)
        return new, predicted
    kind, c_new = _parameters(robot, prob)
    hist = st.prev[1] if (st.prev is not None and st.prev[0] == kind) else None
    if predict and hist is not None and hist[0].shape[1] == c_new.shape[0]:
        cs, H = hist
        w = _extrapolation_weights(cs, c_new, kern=robot.engine.kernels)
        if w is not None:
            new.nodes = np.empty_like(st.nodes)
            new.position = np.empty(3)
            new.rotation = np.empty((3, 3))
            new.inputs = np.empty_like(st.inputs)
            robot.engine.kernels.predict_state(w, H, new.nodes, new.position, new.rotation,
                                               new.inputs)
            predicted = True
    new.prev = ("pending", kind, c_new, hist)  # completed by _remember_start
    _set_targets(new, prob)
    return new, predicted


def _extrapolation_weights(cs, c_new: NDArray, max_ratio: float = PREDICTOR_MAX_RATIO,
                           kern=K) -> NDArray | None:
    """Lagrange weights extrapolating values at parameters ``cs`` (oldest first, the last
    is the current point) to ``c_new``, over the longest tail of ``cs`` (at most
    PREDICTOR_ORDER + 1 points) that is a nearly straight, nearly evenly stepped line
    continued by the new step. Returns the weights of that tail (oldest first), or None if
    not even the last step qualifies (the rule of the kernels' ``extrapolation_weights``).

    Examples
    --------
    >>> import numpy as np
    >>> cs = [np.array([0.0]), np.array([1.0]), np.array([2.0])]
    >>> _extrapolation_weights(cs, np.array([3.0]))  # quadratic: 3 y2 - 3 y1 + y0
    array([ 1., -3.,  3.])
    """
    w = np.empty(PREDICTOR_ORDER + 1)
    k = kern.extrapolation_weights(np.asarray(cs, dtype=float), np.asarray(c_new, dtype=float),
                                   PREDICTOR_ORDER, PREDICTOR_COSINE, max_ratio, w)
    return w[:k] if k else None


def _set_targets(new: SolverState, prob: _Problem) -> None:
    """Write the problem's targets (inputs, or position and orientation) into a state."""
    if prob.kind == "forward":
        new.inputs = np.array(prob.inputs, dtype=float)
    else:
        new.position = np.array(prob.position, dtype=float)
        if prob.rotation is not None:
            new.rotation = np.array(prob.rotation, dtype=float)


def _pack_state(st: SolverState) -> NDArray:
    """A state's nodes, platform position and rotation matrix and inputs as one vector."""
    return np.concatenate([st.nodes.ravel(), st.position, st.rotation.ravel(), st.inputs])


def _remember_start(robot, start: SolverState, start_prob: _Problem | None,
                    result_state: SolverState) -> None:
    """Append a converged solve to its chain's history (see :func:`_prepare`)."""
    pending = result_state.prev
    if pending is NO_HISTORY:
        return
    result_state.prev = None
    if pending is None or pending[0] != "pending":
        return
    _, kind, c_new, hist = pending
    row = _pack_state(result_state)
    keep = PREDICTOR_ORDER
    if hist is not None:
        cs = np.concatenate((hist[0][-keep:], c_new[None, :]))
        H = np.concatenate((hist[1][-keep:], row[None, :]))
    else:
        cs, H = c_new[None, :], row[None, :]
        if start_prob is not None:
            k0, c_start = _parameters(robot, start_prob)
            if k0 == kind and c_start.shape == c_new.shape:
                cs = np.vstack((c_start, c_new))
                H = np.vstack((_pack_state(start), row))
    result_state.prev = (kind, (cs, H))


_STATUS = {
    K.ST_CONVERGED: ("converged", "converged"),
    K.ST_MAX_ITER: ("max_iterations", "no convergence in {max_it} iterations (residual {r:.3g})"),
    K.ST_SINGULAR: ("singular_jacobian", "the solver Jacobian is singular"),
    K.ST_LINE_SEARCH: ("line_search_failed",
                       "no decrease along the Newton step (residual {r:.3g})"),
    K.ST_NOT_FINITE: ("not_finite", "the residual is not finite"),
    K.ST_BAD_LENGTH: ("not_finite", "a rod length became non-positive"),
    K.ST_MAX_JAC: ("max_iterations",
                   "no convergence within {max_jac} fresh Jacobians (residual {r:.3g})"),
    K.ST_STALLED: ("stalled", "no progress: {stall} fresh Jacobians in a row reduced the "
                   "residual by less than " + f"{100 * (1 - STALL_RATIO):.0f} % (residual "
                   "{r:.3g})"),
}


def _newton(robot, st: SolverState, prob: _Problem, ws: _Workspace, tol: float,
            step_tol: float, max_iterations: int,
            start_prob: _Problem | None = None) -> _NewtonResult:
    """Newton with exact Jacobians and chord steps; the whole loop runs in compiled code
    (:func:`pcmkit.engine.kernels.newton_solve`) unless the robot uses the reference backend,
    which runs the same algorithm in Python (:func:`_newton_py`)."""
    backend = _newton_py if robot.backend != "numba" else _newton_compiled
    prepared, predicted = _prepare(robot, st, prob)
    lin0 = _usable(prepared.lin, prob.kind)
    fresh_start = lin0 is not None and lin0.start_fresh()
    res = backend(robot, prepared, prob, ws, tol, step_tol, max_iterations, fresh_start)
    if not res.converged and predicted:
        # the extrapolated start failed: start again from the previous solution
        prepared, _ = _prepare(robot, st, prob, predict=False)
        lin0 = _usable(prepared.lin, prob.kind)
        fresh_start = lin0 is not None and lin0.start_fresh()
        res = backend(robot, prepared, prob, ws, tol, step_tol, max_iterations, fresh_start)
    lin = res.state.lin
    if lin is not None and lin0 is not None:
        if fresh_start:
            counts = (lin0.chord_failures, lin0.fresh_streak + 1)
        elif res.jacobian_evaluations > 0 or res.iterations >= CHORD_EXPENSIVE:
            counts = (lin0.chord_failures + 1, 0)
        else:
            counts = (0, 0)
        if counts != (lin.chord_failures, lin.fresh_streak):
            res.state.lin = Linearization(lin.kind, lin.Phi, lin.lu, counts[0], counts[1])
    if res.converged:
        _remember_start(robot, st, start_prob, res.state)
    else:
        res.state.prev = None
    return res


def _usable(lin, kind: str):
    """The linearisation if it is one of this kind of solve, else None."""
    return lin if (lin is not None and lin.kind == kind) else None


# the compiled loop's settings by (tol, step_tol, max_iterations, max_jacobians, stall_limit):
# a warm solve reuses its tuple instead of building one
_SETTINGS: dict[tuple, NewtonSettings] = {}


def _newton_compiled(robot, st: SolverState, prob: _Problem, ws: _Workspace, tol: float,
                     step_tol: float, max_iterations: int,
                     fresh_start: bool = False) -> _NewtonResult:
    """The compiled Newton loop (see _newton)."""
    lay = robot.engine.data
    cols = _columns(robot, prob.kind)
    units = _column_units_of_kind(robot, prob.kind)
    nc = cols.shape[0]
    lin = st.lin if (st.lin is not None and st.lin.kind == prob.kind) else None
    if lin is None or fresh_start:
        # the first evaluation is a fresh one, which writes all of these
        Phi = np.empty((lay.n_rods, lay.n_segments, 12, 13))
        LU = np.empty((nc, nc))
        piv = np.zeros(nc, dtype=np.int64)
        valid = np.zeros(1, dtype=np.int64)
    else:
        Phi = lin.Phi.copy()
        LU = lin.lu[0].copy()
        piv = np.asarray(lin.lu[1], dtype=np.int64).copy()
        valid = np.ones(1, dtype=np.int64)
    info = np.zeros(4)
    tips = np.zeros((lay.n_rods, 13))
    key = (tol, step_tol, max_iterations, ws.max_jacobians, ws.stall_limit)
    settings = _SETTINGS.get(key)
    if settings is None:
        settings = _SETTINGS[key] = newton_settings(
            tol, step_tol, max_iterations, ws.max_jacobians, ws.stall_limit, STALL_RATIO,
            CHORD_CONTRACTION, MAX_ROTATION_STEP)
    K.newton_solve(
        st.nodes, st.position, st.rotation, st.inputs, 0 if prob.kind == "forward" else 1,
        cols, units, lay, robot.engine.applied_force(prob.force), prob.moment, settings,
        Phi, LU, piv, valid, info, tips,
    )
    code, its, njev, norm = int(info[0]), int(info[1]), int(info[2]), float(info[3])
    if not valid[0]:
        st.lin = None
    elif njev > 0 or lin is None:
        st.lin = Linearization(prob.kind, Phi, (LU, piv))
    else:
        st.lin = lin
    status, msg = _STATUS[code]
    if code != K.ST_CONVERGED:
        msg = msg.format(max_it=max_iterations, max_jac=ws.max_jacobians, stall=ws.stall_limit,
                         r=norm)
    return _NewtonResult(st, code == K.ST_CONVERGED, status, msg, its, norm, njev,
                         tips if code == K.ST_CONVERGED else None)


def _newton_py(robot, st: SolverState, prob: _Problem, ws: _Workspace, tol: float,
               step_tol: float, max_iterations: int, fresh_start: bool = False) -> _NewtonResult:
    """Newton with exact Jacobians and chord steps (Python loop; reference backend).

    Each iteration solves with the last factorised Jacobian (possibly from the previous
    solve). A fresh Jacobian is computed when there is none for this kind of solve, when the
    chord steps stop contracting fast (the step grows beyond CHORD_CONTRACTION times the
    previous one) or when a chord step fails to decrease the residual; fresh steps use a
    backtracking line search. Converged means: scaled residual < tol and the Newton (chord)
    step computed at the current point < step_tol.
    """
    lay = robot.engine.data
    cols = _columns(robot, prob.kind)
    units = _column_units(robot)[cols]
    full = np.zeros(lay.n_z + 6 + robot.n_inputs)
    lin = st.lin if (st.lin is not None and st.lin.kind == prob.kind) else None
    need_fresh = lin is None or fresh_start
    it = 0
    njev = 0
    prev_step = np.inf
    norm = np.inf
    fresh_norm = np.inf  # the residual at the last fresh Jacobian
    stalls = 0
    ev = None  # an evaluation at st reusable as a chord evaluation
    while True:
        fresh = need_fresh
        if fresh and njev >= ws.max_jacobians:
            return _NewtonResult(st, False, "max_iterations",
                                 f"no convergence within {ws.max_jacobians} fresh Jacobians "
                                 f"(residual {norm:.3g})", it, norm, njev)
        if fresh:
            ev = _evaluate(robot, st, prob, ws, jac=True, exact=False)
            if ev is not None:
                njev += 1
                stalls = stalls + 1 if ev[1] > STALL_RATIO * fresh_norm else 0
                fresh_norm = ev[1]
                if ws.stall_limit > 0 and stalls >= ws.stall_limit:
                    msg = _STATUS[K.ST_STALLED][1].format(stall=ws.stall_limit, r=ev[1])
                    return _NewtonResult(st, False, "stalled", msg, it, ev[1], njev)
                lu = _factorise(ws.J[:, cols] * units)
                if lu is None:
                    return _NewtonResult(st, False, "singular_jacobian",
                                         "the solver Jacobian is singular", it, ev[1], njev)
                lin = Linearization(prob.kind, ws.Phi.copy(), lu)
        elif ev is None:
            ev = _evaluate(robot, st, prob, ws, jac=False, lin_Phi=lin.Phi)
        if ev is None:
            return _NewtonResult(st, False, "not_finite", "a rod length became non-positive",
                                 it, np.inf, njev)
        rlin, norm, merit, dpos, dlength = ev
        ev = None
        if not np.isfinite(merit):
            return _NewtonResult(st, False, "not_finite", "the residual is not finite", it,
                                 norm, njev)
        ds = scipy.linalg.lu_solve(lin.lu, -rlin, check_finite=False)
        if not np.all(np.isfinite(ds)):
            if fresh:
                return _NewtonResult(st, False, "singular_jacobian",
                                     "the solver Jacobian is singular", it, norm, njev)
            need_fresh = True
            continue
        step = float(np.max(np.abs(ds)))
        if norm < tol and step < step_tol:
            st.lin = lin
            return _NewtonResult(st, True, "converged", "converged", it, norm, njev,
                                 ws.tips.copy())
        if it >= max_iterations:
            return _NewtonResult(st, False, "max_iterations",
                                 f"no convergence in {max_iterations} iterations "
                                 f"(residual {norm:.3g})", it, norm, njev)
        if not fresh and robot.engine.kernels.chord_too_slow(step, prev_step, step_tol,
                                                             CHORD_CONTRACTION):
            need_fresh = True  # the stored Jacobian no longer contracts well: refresh here
            continue
        full[:] = 0.0
        full[cols] = ds * units
        # trust bound: at most MAX_ROTATION_STEP of platform rotation per iteration
        rot = float(np.linalg.norm(full[lay.n_z + 3:lay.n_z + 6]))
        alpha = min(1.0, MAX_ROTATION_STEP / rot) if rot > 0 else 1.0
        accepted = None
        while True:
            trial = _apply(robot, st, full, alpha, prob.kind, ws, dpos, dlength, lin.Phi)
            evt = _evaluate(robot, trial, prob, ws, jac=False, lin_Phi=lin.Phi, trial=True)
            if evt is not None:
                merit_t, norm_t = evt[2], evt[1]
                if np.isfinite(merit_t) and (merit_t <= (1 - 1e-4 * alpha) * merit
                                             or norm_t < tol):
                    accepted = evt
                    break
            if not fresh:
                break  # a chord step that does not decrease: refresh instead of backtracking
            alpha *= 0.5
            if alpha < 1e-6:
                return _NewtonResult(st, False, "line_search_failed",
                                     f"no decrease along the Newton step (residual {norm:.3g})",
                                     it + 1, norm, njev)
        if accepted is None:
            need_fresh = True
            continue
        st = trial
        it += 1
        prev_step = alpha * step
        need_fresh = False
        # the trial evaluation is the next chord evaluation: move it to the main buffers
        ws.res, ws.res_t = ws.res_t, ws.res
        ws.defects, ws.defects_t = ws.defects_t, ws.defects
        ws.tips, ws.tips_t = ws.tips_t, ws.tips
        ev = accepted


# ----------------------------------------------------------------------------- public entry
def _vec3(name: str, v: ArrayLike | None) -> NDArray[np.float64]:
    if v is None:
        return np.zeros(3)
    a = np.asarray(v, dtype=float).reshape(-1)
    if a.shape != (3,) or not all(map(math.isfinite, a.tolist())):
        raise ValueError(f"{name} must be 3 finite numbers, got {v!r}")
    return a


_ROTATION_ARG_CACHE: dict = {}


def _rotation_arg(orientation: ArrayLike) -> NDArray[np.float64]:
    """A validated rotation matrix from a unit quaternion or a rotation matrix (the last few
    quaternions are memoised: paths often keep the orientation)."""
    a = np.asarray(orientation, dtype=float)
    if a.shape == (4,):
        key = tuple(a.tolist())
        R = _ROTATION_ARG_CACHE.get(key)
        if R is None:
            if len(_ROTATION_ARG_CACHE) > 64:
                _ROTATION_ARG_CACHE.clear()
            R = _ROTATION_ARG_CACHE[key] = _quaternion_arg(a)
            R.setflags(write=False)
        return R.copy()
    if a.shape == (3, 3):
        if not np.allclose(a.T @ a, np.eye(3), atol=1e-8) or np.linalg.det(a) < 0:
            raise ValueError("orientation matrix must be a rotation matrix")
        return a
    raise ValueError("orientation must be a unit quaternion (4,) or a rotation matrix (3, 3)")


def _quaternion_arg(a: NDArray) -> NDArray[np.float64]:
    """Rotation matrix of a (nearly) unit quaternion given by the caller."""
    nq = math.sqrt(float(a @ a))
    # hand-typed quaternions (0.7071, 0.7071, 0, 0) are unit to ~1e-5: accept 1e-4
    if not np.isfinite(nq) or abs(nq - 1.0) > QUATERNION_NORM_TOL:
        raise ValueError(f"orientation quaternion must be unit to {QUATERNION_NORM_TOL:g} "
                         f"(norm {nq:.6g})")
    return matrix_from_quaternion(a / nq)


def _limit_violation(robot, inputs: NDArray) -> str | None:
    lim = robot._input_limits
    bounds = robot.engine.memo("solver_bounds", lambda: [(lo - 1e-12, hi + 1e-12)
                                                         for lo, hi in lim.tolist()])
    if all(lo <= x <= hi for x, (lo, hi) in zip(inputs.tolist(), bounds, strict=True)):
        return None
    for j, (x, (lo, hi)) in enumerate(zip(inputs, lim, strict=True)):
        if not lo - 1e-12 <= x <= hi + 1e-12:
            unit = robot.input_units[j]
            return (f"input {j + 1} = {x:.6g} {unit} is outside its range "
                    f"[{lo:.6g}, {hi:.6g}] {unit}")
    return None


def solve(robot, kind: str, inputs=None, position=None, orientation=None, force=None,
          moment=None, guess: Solution | None = None, tol: float = DEFAULT_TOL,
          step_tol: float = DEFAULT_STEP_TOL, max_iterations: int = 50,
          enforce_limits: bool = True, max_continuation_steps: int = 64,
          max_jacobians: int | None = None, stall_limit: int | None = None) -> Solution:
    """Solve FK or IK; see :meth:`pcmkit.Robot.forward` and :meth:`pcmkit.Robot.inverse`.

    ``max_jacobians`` bounds the fresh Jacobian evaluations of each Newton solve (None: no
    bound); a solve that would need more ends with status ``max_iterations``. A warm start
    close to its target needs at most one or two; the workspace wavefront uses the bound so
    that points beyond the reachable edge fail early. ``stall_limit``: a Newton solve gives
    up (status ``stalled``) when this many fresh Jacobians in a row each find the residual
    above STALL_RATIO (0.7) times the one at the fresh Jacobian before (None: never); where
    no solution exists the residual stagnates like that, a solution that exists is reached
    with the residual falling by 5-1000x per fresh Jacobian.

    Examples
    --------
    >>> import pcmkit
    >>> from pcmkit.solve import solve
    >>> robot = pcmkit.load_design("keops-delta")
    >>> solve(robot, "forward", inputs=[0.3, 0.3, 0.3]).converged
    True
    """
    force_v = _vec3("force", force)
    moment_v = _vec3("moment", moment)
    if kind == "forward":
        if inputs is None:
            raise ValueError("forward kinematics needs inputs")
        inp = np.asarray(inputs, dtype=float).reshape(-1)
        if inp.shape != (robot.n_inputs,) or not all(map(math.isfinite, inp.tolist())):
            raise ValueError(f"inputs must be {robot.n_inputs} finite numbers, got {inputs!r}")
        prob = _Problem("forward", inp, None, None, force_v, moment_v)
        if enforce_limits:
            bad = _limit_violation(robot, inp)
            if bad:
                return _failed(robot, prob, "input_out_of_range", bad, guess)
    elif kind == "inverse":
        pos = _vec3("position", position)
        rot = None
        if robot.design.principal == "pose":
            rot = _rotation_arg(orientation if orientation is not None
                                else (robot.design.home_orientation or (1.0, 0.0, 0.0, 0.0)))
        elif orientation is not None:
            raise ValueError(f"design {robot.name!r} controls the position only; its "
                             "orientation is parasitic (solved for), do not give one")
        prob = _Problem("inverse", None, pos, rot, force_v, moment_v)
    else:
        raise ValueError(f"kind must be 'forward' or 'inverse', got {kind!r}")

    lay = robot.engine.data
    if max_jacobians is None:
        ws = _Workspace(robot)
    else:
        if isinstance(max_jacobians, bool) or not isinstance(max_jacobians, int | np.integer) \
                or max_jacobians < 1:
            raise ValueError(f"max_jacobians must be a positive integer or None, got "
                             f"{max_jacobians!r}")
        ws = _Workspace(robot, int(max_jacobians))
    if stall_limit is not None:
        if isinstance(stall_limit, bool) or not isinstance(stall_limit, int | np.integer) \
                or stall_limit < 1:
            raise ValueError(f"stall_limit must be a positive integer or None, got "
                             f"{stall_limit!r}")
        ws.stall_limit = int(stall_limit)
    total_it = 0
    total_jev = 0
    if guess is not None and guess.state is not None and guess.state.layout_key == lay.key:
        start_state, start_prob = guess.state, _problem_of(guess, prob.kind, robot)
        res = None
        if _distance(robot, start_prob, prob) <= 1.0:
            res = _newton(robot, guess.state, prob, ws, tol, step_tol, max_iterations,
                          start_prob)
            total_it += res.iterations
            total_jev += res.jacobian_evaluations
    else:
        res = None
        home = robot.home_solution()
        if not home.converged:
            return _failed(robot, prob, "continuation_failed",
                           f"the home pose did not converge: {home.message}", None)
        start_prob = _problem_of(home, prob.kind, robot)
        start_state = _home_state(robot, home, start_prob)
    if res is None or not res.converged:
        res, its = _continuation(robot, start_state, start_prob, prob, ws, tol, step_tol,
                                 max_iterations, max_continuation_steps)
        total_it += its
        total_jev += res.jacobian_evaluations
    events: tuple[str, ...] = ()
    if not res.converged and res.status == "continuation_failed" and not res.step_limit:
        from ._robust import robust_continuation

        res, its, jev, events = robust_continuation(
            robot, start_state, start_prob, prob, res, ws, tol, step_tol, max_iterations,
            max_continuation_steps)
        total_it += its
        total_jev += jev
    sol = _build_solution(robot, res, prob, total_it, total_jev)
    if events:
        sol = _replace(sol, events=events, message=res.message)
    if sol.converged and kind == "inverse" and enforce_limits:
        bad = _limit_violation(robot, sol.inputs)
        if bad:
            sol = _replace(sol, converged=False, status="input_out_of_range", message=bad)
    return sol


def _problem_of(sol: Solution, kind: str, robot) -> _Problem:
    """The problem that ``sol`` solves, expressed in the given mode."""
    rot = sol.rotation_matrix if robot.design.principal == "pose" else None
    return _Problem(kind, sol.inputs, sol.position, rot, sol.force, sol.moment)


def _continuation(robot, state: SolverState, start: _Problem, target: _Problem, ws,
                  tol, step_tol, max_iterations, max_steps,
                  max_step: float = CONTINUATION_MAX_STEP):
    """Follow the straight path from ``start`` to ``target`` in adaptive, bounded steps.

    The path is ``target.interpolate(start, t)``, t from 0 to 1 (inputs or pose, and load,
    all linear in t). It starts with equal steps of at most ``max_step`` (default
    CONTINUATION_MAX_STEP) continuation steps (:func:`_distance`). A step is accepted when
    Newton converges (to the loose CONTINUATION_TOL at intermediate points, to ``tol`` at t
    = 1) and the result is on the branch the step started from (:func:`_on_branch`);
    otherwise it is halved and retried from the last accepted point. After an accepted step
    that converged in at most CONTINUATION_GOOD_ITERATIONS iterations the step grows again
    (doubles, up to the first one). The sequence of steps depends only on ``state``,
    ``start`` and ``target``, so a cold start (from the memoised home solution) is
    deterministic.

    Returns (result, Newton iterations of all steps, rejected ones included); the result's
    ``jacobian_evaluations`` counts all steps too.
    """
    n_first = max(1.0, np.ceil(_distance(robot, start, target) / max_step - 1e-9))
    dt_max = 1.0 / n_first
    t, dt = 0.0, dt_max
    state_prob = start
    total = 0
    jev = 0
    last = None
    reason = ""
    steps = 0
    while t < 1.0:
        steps += 1
        if steps > max_steps:
            reason = f"more than {max_steps} steps"
            break
        t1 = 1.0 if t + dt > 1.0 - 1e-12 else t + dt
        final = t1 == 1.0
        prob = target.interpolate(start, t1)
        predicted, njac = _predict(robot, state, state_prob, prob, ws)
        jev += njac
        r = _newton(robot, predicted, prob, ws, tol if final else CONTINUATION_TOL,
                    step_tol if final else CONTINUATION_STEP_TOL,
                    max_iterations if final else min(max_iterations,
                                                      CONTINUATION_MAX_ITERATIONS))
        total += r.iterations
        jev += r.jacobian_evaluations
        accepted = r.converged and _on_branch(robot, predicted, r.state, prob.kind)
        if accepted:
            last = r
            state, t, state_prob = r.state, t1, prob
            if r.iterations <= CONTINUATION_GOOD_ITERATIONS:
                dt = min(2.0 * dt, dt_max)
        else:
            reason = (r.message if not r.converged else
                      "the step left the branch it started from")
            dt *= 0.5
            if dt < CONTINUATION_MIN_STEP:
                break
    if last is not None and t >= 1.0:
        last.jacobian_evaluations = jev
        return last, total
    msg = f"continuation stopped at {t:.3g} of the way from the start ({reason})"
    return _NewtonResult(state, False, "continuation_failed", msg, total,
                         last.residual_norm if last else np.inf, jev, fraction=t,
                         step_limit=steps > max_steps), total


def _home_state(robot, home: Solution, prob: _Problem) -> SolverState:
    """The home solution's state with a linearisation for solves of ``prob.kind`` (memoised
    per robot and kind), so that a cold start's first step needs no fresh Jacobian for the
    prediction: the home of a pose-principal robot is solved by IK, its cold FK needs the FK
    one."""
    if home.state.lin is not None and home.state.lin.kind == prob.kind:
        return home.state
    cache = robot.engine.memo("cold_start_states", dict)
    key = (robot.engine.data.key, prob.kind)
    if key not in cache:
        state = _linearized(robot, home.state, prob, _Workspace(robot))
        cache[key] = home.state if state is None else state
    return cache[key]


def _linearized(robot, state: SolverState, prob: _Problem, ws) -> SolverState | None:
    """A copy of ``state`` (an equilibrium of ``prob``) with a fresh linearisation for solves
    of ``prob.kind``; None if the Jacobian is singular or the state not finite."""
    ev = _evaluate(robot, state.copy(), prob, ws, jac=True)
    if ev is None:
        return None
    cols = _columns(robot, prob.kind)
    lu = _factorise(ws.J[:, cols] * _column_units(robot)[cols])
    if lu is None:
        return None
    new = state.copy()
    new.lin = Linearization(prob.kind, ws.Phi.copy(), lu)
    return new


def _predict(robot, state: SolverState, state_prob: _Problem, prob: _Problem, ws):
    """Euler predictor of one continuation step: the start of the step's Newton solve.

    The chord step from ``state`` (an equilibrium of ``state_prob``) towards ``prob`` with
    the state's stored linearisation (one residual evaluation; it is the tangent of the
    branch to first order), applied like a Newton step (interior nodes through the linearised
    segment maps; platform rotation at most MAX_ROTATION_STEP). Without a stored
    linearisation of this kind (a cold FK from a home pose solved by IK, say) a fresh one is
    computed at ``state`` first.

    Returns (start state, fresh Jacobians computed). The start is ``state`` itself (with the
    new targets set by Newton) when no prediction could be formed.
    """
    njac = 0
    cols = _columns(robot, prob.kind)
    units = _column_units(robot)[cols]
    if state.lin is None or state.lin.kind != prob.kind:
        njac = 1
        fresh = _linearized(robot, state, state_prob, ws)
        if fresh is None:
            return state, njac
        state = fresh
    lin = state.lin
    trial = state.copy()
    _set_targets(trial, prob)
    ev = _evaluate(robot, trial, prob, ws, jac=False, lin_Phi=lin.Phi)
    if ev is None or not np.isfinite(ev[2]):
        return state, njac
    ds = _lu_solve(robot, lin.lu, -ev[0])
    if not np.all(np.isfinite(ds)):
        return state, njac
    Nz = robot.engine.data.n_z
    full = np.zeros(Nz + 6 + robot.n_inputs)
    full[cols] = ds * units
    rot = float(np.linalg.norm(full[Nz + 3:Nz + 6]))
    alpha = min(1.0, MAX_ROTATION_STEP / rot) if rot > 0 else 1.0
    predicted = _apply(robot, trial, full, alpha, prob.kind, ws, ev[3], ev[4], lin.Phi)
    predicted.prev = None  # not an equilibrium: no history for the polynomial predictor
    return predicted, njac


def _lu_solve(robot, lu: tuple, b: NDArray) -> NDArray:
    """Solve with a stored factorisation by the backend's kernel (the compiled one: scipy's
    LAPACK brings its own threaded BLAS, slow for these small systems when the cores are
    busy)."""
    x = np.empty_like(b)
    robot.engine.kernels.lu_solve(lu[0], np.asarray(lu[1], dtype=np.int64), b, x)
    return x


def _on_branch(robot, predicted: SolverState, b: SolverState, kind: str) -> bool:
    """Did a continuation step stay on the branch it started from?

    True if the corrector (Newton from the Euler prediction ``predicted``, see
    :func:`_predict`, to the equilibrium ``b``) moved the solved part of the pose (FK:
    platform position and rotation; IK: the rotation of position-principal robots, and the
    inputs) by at most BRANCH_POSITION, BRANCH_ANGLE and BRANCH_INPUT. A step that lands on
    another equilibrium moves far beyond its prediction.
    """
    from .rotations import rotation_vector_from_matrix

    if kind == "forward":
        if np.max(np.abs(b.position - predicted.position)) > BRANCH_POSITION:
            return False
    if kind == "forward" or robot.design.principal == "position":
        dphi = rotation_vector_from_matrix(b.rotation @ predicted.rotation.T)
        if np.linalg.norm(dphi) > BRANCH_ANGLE:
            return False
    if kind == "inverse":
        unit = np.array([BRANCH_ANGLE if u == "rad" else BRANCH_INPUT
                         for u in robot.input_units])
        if np.max(np.abs(b.inputs - predicted.inputs) / unit) > 1.0:
            return False
    return True


# ----------------------------------------------------------------------------- home and guess
def solve_home(robot) -> Solution:
    """Solve the unloaded home pose from a geometric guess (used for cold starts)."""
    design = robot.design
    lay = robot.engine.data
    zero = np.zeros(3)
    if design.home_inputs is not None:
        inputs = np.array(design.home_inputs, dtype=float)
        pos, _, length, _ = robot.base_frames(inputs)
        t0 = np.array([matrix_from_quaternion(q)[:, 2] for q in lay.base_q])
        # straight rods would end at pos + L t0; the platform hangs about 0.9 of the way
        p_guess = np.mean(pos + 0.9 * length[:, None] * t0, axis=0) - np.mean(lay.attach, axis=0)
        R_guess = matrix_from_quaternion(design.home_orientation or (1.0, 0.0, 0.0, 0.0))
        if design.home_position is not None:
            p_guess = np.asarray(design.home_position, dtype=float)
        prob = _Problem("forward", inputs, None, None, zero, zero)
        st = _geometric_guess(robot, inputs, p_guess, R_guess)
    else:
        p = np.asarray(design.home_position, dtype=float)
        R = matrix_from_quaternion(design.home_orientation or (1.0, 0.0, 0.0, 0.0))
        inputs = _guess_inputs_for_pose(robot, p, R)
        kind = "inverse"
        prob = _Problem(kind, None, p, R if design.principal == "pose" else None, zero, zero)
        st = _geometric_guess(robot, inputs, p, R)
    ws = _Workspace(robot)
    res = _newton(robot, st, prob, ws, DEFAULT_TOL, DEFAULT_STEP_TOL, 200)
    return _build_solution(robot, res, prob, res.iterations)


def _guess_inputs_for_pose(robot, p, R) -> NDArray:
    """Inputs guess for a pose: rod-feed lengths from the guess curves, others at home."""
    lay = robot.engine.data
    inputs = np.array([0.5 * (a.limits[0] + a.limits[1]) for a in robot.design.actuators])
    for a_idx, act in enumerate(robot.design.actuators):
        inputs[a_idx] = act.home
    pos, _, _, _ = robot.base_frames(inputs)
    for i in range(lay.n_rods):
        if lay.kind[i] == 2:
            b = p + R @ lay.attach[i]
            t0 = matrix_from_quaternion(lay.base_q[i])[:, 2]
            t1 = R @ lay.attach_R[i][:, 2]
            P, _ = _curve(pos[i], b, t0, t1, True, 64)
            inputs[lay.rod_input[i]] = float(np.sum(np.linalg.norm(np.diff(P, axis=0), axis=1)))
    return inputs


def _curve(a, b, t0, t1, clamped_tip: bool, n: int):
    """Guess centre line from a (tangent t0) to b: cubic Hermite (clamped tip, tangent t1)
    or the linear cantilever deflection shape (free tip moment). Returns points and the
    first and second derivatives at n samples of sigma in [0, 1]."""
    s = np.linspace(0.0, 1.0, n)[:, None]
    d = b - a
    if clamped_tip:
        lam = np.linalg.norm(d)
        h00, h10, h01, h11 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, \
            s**3 - s**2
        P = h00 * a + h10 * lam * t0 + h01 * b + h11 * lam * t1
        d1 = (6 * s**2 - 6 * s) * a + (3 * s**2 - 4 * s + 1) * lam * t0 \
            + (-6 * s**2 + 6 * s) * b + (3 * s**2 - 2 * s) * lam * t1
        d2 = (12 * s - 6) * a + (6 * s - 4) * lam * t0 + (-12 * s + 6) * b + (6 * s - 2) * lam * t1
    else:
        ax = (d @ t0) * t0
        lat = d - ax
        P = a + s * ax + lat * (3 * s**2 - s**3) / 2
        d1 = ax + lat * (6 * s - 3 * s**2) / 2 + 0 * s
        d2 = lat * (6 - 6 * s) / 2
    return P, (d1, d2)


def _quat_between(t0, t) -> NDArray:
    """Unit quaternion of the smallest rotation taking unit vector t0 to t."""
    c = float(t0 @ t)
    v = np.cross(t0, t)
    q = np.array([1.0 + c, *v])
    nq = np.linalg.norm(q)
    if nq < 1e-9:  # opposite: any perpendicular axis
        axis = np.cross(t0, [1.0, 0, 0])
        if np.linalg.norm(axis) < 1e-6:
            axis = np.cross(t0, [0, 1.0, 0])
        return np.array([0.0, *(axis / np.linalg.norm(axis))])
    return q / nq


def _geometric_guess(robot, inputs, p_plat, R_plat) -> SolverState:
    from .rotations import quaternion_multiply

    lay = robot.engine.data
    N, S = lay.n_rods, lay.n_segments
    pos, _, length, _ = robot.base_frames(inputs)
    nodes = np.zeros((N, S, 13))
    for i in range(N):
        Rb = matrix_from_quaternion(lay.base_q[i])
        t0 = Rb[:, 2]
        b = p_plat + R_plat @ lay.attach[i]
        spherical = lay.joint[i] == K.SPHERICAL
        t1 = R_plat @ lay.attach_R[i][:, 2]
        P, (d1, d2) = _curve(pos[i], b, t0, t1, not spherical, S + 1)
        L = length[i]
        EI = lay.stiffness[i, 0]
        lat = (b - pos[i]) - ((b - pos[i]) @ t0) * t0
        n_guess = (3.0 if spherical else 12.0) * EI * lat / L**3
        for k in range(S):
            tk = d1[k] / np.linalg.norm(d1[k])
            qk = quaternion_multiply(_quat_between(t0, tk), lay.base_q[i])
            sp = np.linalg.norm(d1[k]) / 1.0  # |dP/dsigma|
            # rescale sigma-derivatives to arc length of a rod of length L
            m = EI * np.cross(d1[k], d2[k]) / sp**3
            if lay.reduced[i] and k == 0:
                m = m - (m @ t0) * t0
            nodes[i, k, 0:3] = P[k]
            nodes[i, k, 3:7] = qk
            nodes[i, k, 7:10] = n_guess
            nodes[i, k, 10:13] = m
    return SolverState(nodes, np.asarray(p_plat, float).copy(), np.asarray(R_plat, float).copy(),
                       np.asarray(inputs, float).copy(), lay.key)


# ----------------------------------------------------------------------------- solutions
def _rod_arrays(robot, st: SolverState):
    """(s, Y, strain, curvature, stress) along every rod, all computed in the kernels."""
    lay = robot.engine.data
    nst, S, N = lay.n_steps, lay.n_segments, lay.n_rods
    _, _, length, _ = robot.base_frames(st.inputs)
    Kp = S * nst + 1
    Y = np.empty((N, Kp, 13))
    strain = np.empty((N, Kp))
    curv = np.empty((N, Kp, 3))
    stress = np.empty((N, Kp))
    robot.engine.kernels.rod_shapes(st.nodes, length / S, nst, lay.prm, lay.outer_radius, Y, strain,
                           curv)
    robot.engine.kernels.rod_stresses(Y, lay.section, stress)
    s = length[:, None] * np.linspace(0.0, 1.0, Kp)[None, :]
    return s, Y, strain, curv, stress


def _build_solution(robot, res: _NewtonResult, prob: _Problem, iterations: int,
                    jacobian_evaluations: int | None = None) -> Solution:
    lay = robot.engine.data
    st = res.state
    frozen = st.copy()
    tips = res.tips if res.tips is not None else _rod_arrays(robot, st)[1][:, -1]
    R = np.empty((3, 3))
    q = np.empty(4)
    jt = np.empty(lay.n_rods)
    # re-orthonormalised rotation (products of exponentials drift by ~1e-16 per step)
    parasitic, tilt = robot.engine.kernels.solution_summary(st.rotation, tips, lay.joint_axis,
                                                            R, q, jt)
    frozen.rotation = R

    def data():
        return _rod_arrays(robot, frozen)

    return Solution(
        converged=res.converged, status=res.status, message=res.message, kind=prob.kind,
        iterations=iterations, residual_norm=float(res.residual_norm), inputs=frozen.inputs,
        jacobian_evaluations=(res.jacobian_evaluations if jacobian_evaluations is None
                              else jacobian_evaluations),
        position=frozen.position, quaternion=q, rotation_matrix=R.copy(),
        parasitic_angle=float(parasitic), tilt=float(tilt), force=prob.force.copy(),
        moment=prob.moment.copy(), rod_data=data, tip_forces=tips[:, 7:10].copy(),
        tip_moments=tips[:, 10:13].copy(), joint_tilt=jt, strain_limit=lay.strain_limit,
        stress_limit=lay.stress_limit, design_name=robot.name, state=frozen,
        stability_fn=_stability_of(robot), weight=lay.gravity_force,
        weight_moment=(np.cross(R @ lay.platform_com, lay.gravity_force) if lay.has_com
                       else _NO_MOMENT),
    )


_NO_MOMENT = np.zeros(3)
_NO_MOMENT.setflags(write=False)  # shared by the solutions whose weight acts at the reference


def _stability_of(robot):
    """The lazy stability check of a Solution (the analysis layer, imported on use)."""
    def assess(sol: Solution):
        from .analysis.stability import stability

        return stability(robot, sol)

    return assess


def _replace(sol: Solution, **kw) -> Solution:
    from dataclasses import replace

    return replace(sol, **kw)


def _failed(robot, prob: _Problem, status: str, message: str, guess) -> Solution:
    nan3 = np.full(3, np.nan)
    inputs = prob.inputs if prob.inputs is not None else np.full(robot.n_inputs, np.nan)
    position = prob.position if prob.position is not None else nan3
    return Solution(
        converged=False, status=status, message=message, kind=prob.kind, iterations=0,
        residual_norm=float("inf"), inputs=np.array(inputs, float), position=np.array(position),
        quaternion=np.full(4, np.nan), rotation_matrix=np.full((3, 3), np.nan),
        parasitic_angle=float("nan"), tilt=float("nan"), force=prob.force, moment=prob.moment,
        rod_data=None, tip_forces=np.zeros((0, 3)), tip_moments=np.zeros((0, 3)),
        joint_tilt=np.zeros(0), design_name=robot.name, state=None,
    )

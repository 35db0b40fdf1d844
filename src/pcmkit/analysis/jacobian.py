"""Sensitivities at a solution: kinematic Jacobians, compliance, singularity measures.

Everything here comes from implicit differentiation of the solver's residual g(x, c) = 0 at a
converged solution (x: the solve's unknowns, c: inputs, load or prescribed pose): one
evaluation of the exact Jacobian and one LU factorisation, no extra nonlinear solves::

    dx/dc = -(dg/dx)^-1 dg/dc

Conventions: angular quantities are spatial (global-frame) rotation vectors, so ``J_w`` maps
input rates to the platform's angular velocity; the quaternion form follows from
de = 1/2 [0, dw] (x) e. Poses are ordered (position, rotation), wrenches (force, moment at
the platform reference point).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from threading import get_ident
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..engine import kernels as _K
from ..solution import Solution
from ..solve import Linearization

__all__ = ["SingularityMeasures", "Sensitivities", "sensitivities", "singularity_measures",
           "singularity_and_linearization"]


@dataclass(frozen=True)
class SingularityMeasures:
    """How close a pose is to a singularity.

    Attributes
    ----------
    det_sign : int
        Sign (+1/-1) of the determinant of the solver Jacobian of the solution's kind (FK or
        IK). A change of sign between neighbouring poses means a singularity was crossed.
    min_singular_value, condition_number : float
        Of that Jacobian, in the solver's scaled units (metres and newtons).
    fk_det_sign, fk_min_singular_value, fk_condition_number
        The same for the forward-kinematics Jacobian (platform free, inputs fixed): it becomes
        singular where the platform loses stiffness (a parallel/"type II" singularity).
    ik_det_sign, ik_min_singular_value, ik_condition_number
        The same for the inverse-kinematics Jacobian (principal pose fixed, inputs free).
    JT_singular_values : (min(3, n),) singular values of J_T (m per input unit).
    JT_condition_number : float
    """

    det_sign: int
    min_singular_value: float
    condition_number: float
    fk_det_sign: int
    fk_min_singular_value: float
    fk_condition_number: float
    ik_det_sign: int
    ik_min_singular_value: float
    ik_condition_number: float
    JT_singular_values: NDArray[np.float64]
    JT_condition_number: float

    def to_dict(self) -> dict:
        """JSON-friendly form."""
        out = {k: (v.tolist() if isinstance(v, np.ndarray) else v)
               for k, v in self.__dict__.items()}
        return {k: (float(v) if isinstance(v, float | np.floating) else v)
                for k, v in out.items()}


@dataclass(frozen=True)
class Sensitivities:
    """Exact first-order sensitivities at a converged solution.

    Attributes
    ----------
    J_T : (3, n) d(platform position)/d(inputs) at fixed load, m per input unit.
    J_w : (3, n) d(platform rotation)/d(inputs) as angular velocity (spatial), rad per unit.
    dquaternion_dinputs : (4, n) d(e)/d(inputs), the paper's eq. 24 form.
    dinputs_dpose : (n, 3) for position-principal robots d(inputs)/d(position) along the IK
        manifold (orientation free); (n, 6) for pose-principal robots d(inputs)/d(pose).
    dparasitic_dposition : (3, 3) or None
        d(platform rotation)/d(position) along the IK manifold (position-principal robots).
    compliance : (6, 6) d(pose)/d(wrench) at fixed inputs: [dp; dphi] = C [dF; dM].
    stiffness : (6, 6) inverse of the compliance (wrench per pose change).
    singularity : SingularityMeasures
        Computed on first access (singular values of the solver Jacobians: the compiled
        ``sv_extremes``/``sv_all`` of pcmkit.engine.kernels, or LAPACK's on the reference
        backend).
    """

    J_T: NDArray[np.float64]
    J_w: NDArray[np.float64]
    dquaternion_dinputs: NDArray[np.float64]
    dinputs_dpose: NDArray[np.float64]
    dparasitic_dposition: NDArray[np.float64] | None
    compliance: NDArray[np.float64]
    stiffness: NDArray[np.float64]
    # ((LU, piv) of the scaled FK solver Jacobian, J, _Constants, kind, robot.engine.kernels)
    _jacobians: Any = field(repr=False, compare=False, default=None)

    @cached_property
    def singularity(self) -> SingularityMeasures:
        """Singularity measures of the solver Jacobians at this solution."""
        (LU, piv), J, c, kind, kern = self._jacobians
        sign = _lu_det_sign(LU, piv)  # of the FK solver Jacobian, factorised by sensitivities
        T_P = self.J_T if c.n_principal == 3 else np.concatenate([self.J_T, self.J_w])
        # the IK sign from the FK one (see _ik_fk_sign): a 3x3 or 6x6 instead of a second
        # (Nz+6)-square determinant
        work = np.empty(kern.sv_work_size(c.nr, c.nr))
        fk = (sign, *_sv_measures(kern, J[:, :c.nr] * c.u_fk, work))
        ik = (sign * c.ik_fk_sign * int(np.linalg.slogdet(T_P)[0]),
              *_sv_measures(kern, J[:, c.icol] * c.u_ik, work))
        mine = fk if kind == "forward" else ik
        svT = _sv_all(kern, self.J_T, work)
        return SingularityMeasures(
            det_sign=mine[0], min_singular_value=mine[1], condition_number=mine[2],
            fk_det_sign=fk[0], fk_min_singular_value=fk[1], fk_condition_number=fk[2],
            ik_det_sign=ik[0], ik_min_singular_value=ik[1], ik_condition_number=ik[2],
            JT_singular_values=svT,
            JT_condition_number=float(svT[0] / svT[-1]) if svT[-1] > 0 else float("inf"),
        )

    def to_dict(self) -> dict:
        """JSON-friendly form."""
        out: dict[str, Any] = {}
        for k in ("J_T", "J_w", "dquaternion_dinputs", "dinputs_dpose", "dparasitic_dposition",
                  "compliance", "stiffness"):
            v = getattr(self, k)
            out[k] = v.tolist() if isinstance(v, np.ndarray) else v
        out["singularity"] = self.singularity.to_dict()
        return out


def _check(robot, sol: Solution) -> None:
    """Refuse a solution the sensitivities cannot be computed at."""
    if not sol.converged or sol.state is None:
        raise ValueError(f"sensitivities need a converged solution (status {sol.status!r}: "
                         f"{sol.message})")
    if sol.state.layout_key != robot.engine.data.key or sol.design_name != robot.name:
        raise ValueError("the solution does not belong to this robot (design or discretisation "
                         "differ)")


def _linearize(robot, sol: Solution, w: _Scratch | None = None) -> tuple[NDArray, NDArray]:
    """The exact full Jacobian [z, p_P, phi_P, inputs] at a converged solution, and the
    segment transition matrices of the same evaluation.

    What ``solve._evaluate(robot, sol.state.copy(), problem, ws, jac=True)`` leaves in
    ``ws.J`` and ``ws.Phi`` (tests/analysis/test_jacobian.py checks they are equal), without
    the solver workspace, the residual norms and the merit: one call of the kernel. With
    ``w`` (a :class:`_Scratch`) J and the kernel's other outputs are written into its
    buffers (J is then overwritten by the next call in the thread); Phi is always new.
    """
    _check(robot, sol)
    lay = robot.engine.data
    c = _constants(robot)
    st = sol.state
    N, S, nr = lay.n_rods, lay.n_segments, c.nr
    pos, dpos, length, dlength = robot.base_frames(st.inputs)
    if w is None:
        nodes = st.nodes.copy()
        J = np.empty((nr, nr + c.n))  # zeroed by the kernel in MODE_FRESH
        res, defects, tips = np.empty(nr), np.empty((N, max(S - 1, 0), 12)), np.empty((N, 13))
    else:
        nodes, J = w.nodes, w.J
        np.copyto(nodes, st.nodes)
        res, defects, tips = w.res, w.defects, w.tips
    if not all(map(_POSITIVE, length.tolist())):  # pragma: no cover - (NaN too)
        raise ValueError("the solution's rod lengths are not positive")
    nodes[:, 0, 0:3] = pos
    nodes[:, 0, 3:7] = lay.base_q
    Phi = np.empty((N, S, 12, 13))  # every segment written in MODE_FRESH
    robot.engine.linearize(nodes, st.position, st.rotation, dpos, length, dlength,
                           robot.engine.applied_force(sol.force), sol.moment, _K.MODE_FRESH,
                           res, defects, J, Phi, tips)
    return J, Phi


@dataclass(frozen=True)
class _Constants:
    """Per-robot constants of the sensitivity computation (memoised on the robot)."""

    nr: int                 # residual rows = FK unknowns (z, p_P, phi_P: the first nr columns)
    Nz: int
    n: int
    u_fk: NDArray           # (nr,) units of the FK columns
    u_pose: NDArray         # (6,) units of the pose unknowns among the FK columns
    icol: NDArray           # IK columns
    u_ik: NDArray           # (len(icol),) their units
    n_principal: int        # 3 (position-principal) or 6 (pose-principal)
    ik_fk_sign: int         # sign(det A_ik) = ik_fk_sign * sign(det A_fk) * sign(det T_P)


def _permutation_sign(perm: NDArray) -> int:
    seen = np.zeros(len(perm), dtype=bool)
    sign = 1
    for i in range(len(perm)):
        j, length = i, 0
        while not seen[j]:
            seen[j] = True
            j = perm[j]
            length += 1
        if length and length % 2 == 0:
            sign = -sign
    return sign


def _ik_fk_sign(icol: NDArray, nr: int, k: int) -> int:
    """sign(det A_ik) / (sign(det A_fk) sign(det T_P)) for the scaled solver Jacobians.

    A_fk^-1 A_ik has the unit column e_c for every IK column c the FK system shares, and
    A_fk^-1 dg/d(input_m) u_m for input m, whose rows at the k principal pose unknowns (the
    FK unknowns the IK system does not have) are -T_P[:, m] u_m / u_pose. Moving column j
    to row perm[j] (c, or the m-th principal slot) makes it block triangular, so
    det(A_ik) = det(A_fk) sgn(perm) (-1)^k det(T_P) times positive unit factors.
    """
    shared = icol[icol < nr]
    missing = np.setdiff1d(np.arange(nr), shared)
    assert len(missing) == k == len(icol) - len(shared)
    perm = icol.copy()
    perm[icol >= nr] = missing
    return _permutation_sign(perm) * (-1) ** k


def _constants(robot) -> _Constants:
    return robot.engine.memo("sensitivity_constants", lambda: _constants_of(robot.engine))


def _constants_of(engine) -> _Constants:
    Nz, n = engine.data.n_z, engine.n_inputs
    nr = Nz + 6
    units = engine.column_units()
    fk = engine.columns("forward")
    assert np.array_equal(fk, np.arange(nr))  # FK unknowns: the first nr columns
    icol = engine.columns("inverse")
    k = 3 if engine.design.principal == "position" else 6
    return _Constants(nr=nr, Nz=Nz, n=n, u_fk=units[:nr].copy(), u_pose=units[Nz:nr].copy(),
                      icol=icol, u_ik=units[icol], n_principal=k,
                      ik_fk_sign=_ik_fk_sign(icol, nr, k))


# [0, w] (x) e = G(e) w, with G(e) = _QUAT_SIGN * e[_QUAT_INDEX] (see _omega_quat)
_QUAT_INDEX = np.array([[1, 2, 3], [0, 3, 2], [3, 0, 1], [2, 1, 0]])
_QUAT_SIGN = np.array([[-1.0, -1.0, -1.0], [1.0, 1.0, -1.0], [-1.0, 1.0, 1.0],
                       [1.0, -1.0, 1.0]])


def sensitivities(robot, sol: Solution) -> Sensitivities:
    """Exact Jacobians, compliance and singularity measures at a converged solution.

    One exact Jacobian and one LU factorisation (of the FK solver Jacobian, with the input
    and wrench columns as right-hand sides); the IK direction follows from the FK one on the
    same equilibrium manifold (d(inputs)/d(principal pose) is the inverse of the principal
    rows of d(pose)/d(inputs)), the stiffness is the inverse of the compliance.

    Parameters
    ----------
    robot : pcmkit.Robot
    sol : pcmkit.Solution
        A converged FK or IK solution of ``robot``.

    Returns
    -------
    Sensitivities

    Examples
    --------
    >>> import numpy as np, pcmkit
    >>> from pcmkit.analysis.jacobian import sensitivities
    >>> robot = pcmkit.load_design("keops-delta")
    >>> sens = sensitivities(robot, robot.forward([0.3, 0.3, 0.3]))
    >>> sens.J_T.shape, sens.compliance.shape
    ((3, 3), (6, 6))
    >>> bool(abs(sens.J_w[2]).max() < 1e-9)   # symmetric home: inputs do not twist about z
    True
    """
    J, _ = _linearize(robot, sol)
    c = _constants(robot)
    n, k = c.n, c.n_principal
    P, din_dpose, stiffness, dq, dpar, lu = _pose_sensitivities(robot, sol, J, c)
    return Sensitivities(J_T=P[:3, :n], J_w=P[3:, :n], dquaternion_dinputs=dq,
                         dinputs_dpose=din_dpose, dparasitic_dposition=dpar if k == 3 else None,
                         compliance=P[:, n:], stiffness=stiffness,
                         _jacobians=(lu, J, c, sol.kind, robot.engine.kernels))


def _pose_sensitivities(robot, sol: Solution, J: NDArray, c: _Constants,
                        w: _Scratch | None = None):
    """The linear algebra of :func:`sensitivities` in one kernel call
    (``robot.engine.kernels.sensitivity_solve``).

    FK system: unknowns z, p_P, phi_P (the first nr columns of J), parameters inputs and
    wrench, solved in the solver's scaled columns (as it factorises them, so that the
    rounding is the solver's: docs/solver.md "Kernels"). The IK direction on
    the same manifold: with the principal pose fixed, d(inputs) = T_P^-1 d(principal), the
    other pose components follow with the FK rows; the stiffness is the inverse of the
    compliance. Returns (P, T_P^-1, stiffness, d(quaternion)/d(inputs), d(parasitic)/d(position),
    (LU, piv)) with P (6, n + 6) = d(pose)/d(inputs, wrench) in SI, in new arrays, or in the
    buffers of ``w`` (a :class:`_Scratch`) if given.
    Raises numpy.linalg.LinAlgError if the FK Jacobian or T_P is singular; a singular
    compliance gives an infinite stiffness.
    """
    nr, n, k = c.nr, c.n, c.n_principal
    if w is None:
        LU, piv = np.empty((nr, nr)), np.zeros(nr, dtype=np.int64)
        P, din_dpose, stiffness = np.empty((6, n + 6)), np.empty((n, k)), np.empty((6, 6))
        dq, dpar = np.empty((4, n)), np.empty((3, 3))
    else:
        LU, piv, P, din_dpose, stiffness, dq, dpar = (w.LU, w.piv, w.P, w.Tinv, w.Kst, w.dq,
                                                       w.dpar)
    status = robot.engine.kernels.sensitivity_solve(J, c.u_fk, c.u_pose, robot.engine.data.Ls, k,
                                           sol.quaternion, LU, piv, P, din_dpose, stiffness,
                                           dq, dpar)
    if status == 1:
        raise np.linalg.LinAlgError("Singular matrix: the FK solver Jacobian")
    if status == 2:
        raise np.linalg.LinAlgError("Singular matrix: d(principal pose)/d(inputs)")
    return P, din_dpose, stiffness, dq, dpar, (LU, piv)


def _lu_det_sign(lu: NDArray, piv: NDArray) -> int:
    """Sign of det(A) from its LAPACK LU factorisation (0 if a pivot is zero)."""
    sign = float(np.sign(lu.diagonal()).prod())  # 0.0 if a pivot is zero
    if sign == 0.0:
        return 0
    swaps = int(np.count_nonzero(piv != np.arange(len(piv))))
    return -int(sign) if swaps % 2 else int(sign)


def _sv_measures(kern, A: NDArray, work: NDArray) -> tuple[float, float]:
    """(smallest singular value, 2-norm condition number) of A by ``kern.sv_extremes``
    (``work``: its buffer); the condition number is infinite if A is exactly singular.
    Raises numpy.linalg.LinAlgError, as numpy's SVD, if A has a NaN or infinite entry."""
    # a fresh C-ordered copy: the compiled kernel exists for that layout only
    hi, lo = kern.sv_extremes(np.array(A, dtype=float, order="C"), work)
    if not lo >= 0.0:  # NaN
        raise np.linalg.LinAlgError("SVD did not converge")
    return lo, (hi / lo if lo > 0.0 else _INF)


def _sv_all(kern, A: NDArray, work: NDArray) -> NDArray:
    """The min(m, n) singular values of the small matrix A, descending, in a new array
    (``kern.sv_all``); raises numpy.linalg.LinAlgError for a NaN or infinite entry."""
    out = np.empty(min(A.shape))
    kern.sv_all(np.array(A, dtype=float, order="C"), work, out)  # C-ordered, as compiled
    if not out[-1] >= 0.0:
        raise np.linalg.LinAlgError("SVD did not converge")
    return out


def singularity_and_linearization(robot, sol: Solution) -> tuple[SingularityMeasures, Any]:
    """The singularity measures of a converged IK solution, and the solver linearisation
    they come from.

    The measures are those of :func:`sensitivities` (``sensitivities(robot, sol).singularity``,
    equal to rounding), computed without the compliance and the other sensitivities. The
    second item is the exact Jacobian at the solution, factorised over the IK solver's
    columns, with its segment transition matrices (a ``pcmkit.solve.Linearization``):
    attach it to the solution's state (``state.lin``) and a warm start from the solution
    takes its first chord steps with a Jacobian exact at the solution instead of the one its
    own solve last factorised. None if that Jacobian is numerically singular.

    Parameters
    ----------
    robot : pcmkit.Robot
    sol : pcmkit.Solution
        A converged IK solution of ``robot``.

    Returns
    -------
    (SingularityMeasures, Linearization or None)

    Examples
    --------
    >>> import numpy as np, pcmkit
    >>> from pcmkit.analysis.jacobian import sensitivities, singularity_and_linearization
    >>> robot = pcmkit.load_design("keops-delta")
    >>> ik = robot.inverse([0.01, 0.0, 0.46])
    >>> meas, lin = singularity_and_linearization(robot, ik)
    >>> ref = sensitivities(robot, ik).singularity
    >>> meas.ik_det_sign == ref.ik_det_sign, lin.kind
    (True, 'inverse')
    >>> bool(np.allclose(meas.JT_singular_values, ref.JT_singular_values, rtol=1e-9))
    True
    """
    if sol.kind != "inverse":
        raise ValueError(f"an IK solution is needed, got a {sol.kind!r} one")
    c = _constants(robot)
    w = _scratch(robot, c)
    J, Phi = _linearize(robot, sol, w)
    P, _, _, _, _, (LU, piv) = _pose_sensitivities(robot, sol, J, c, w)
    fk_sign = _lu_sign(LU, piv)
    # J scaled once: its first nr columns are the FK solver Jacobian, the IK columns the IK one
    Js = np.multiply(J, w.units, out=w.Js)
    Ai = Js[:, c.icol]
    # extreme singular values by the compiled sv_extremes (the same routine as
    # Sensitivities.singularity: equal results), one call per matrix
    kern = robot.engine.kernels
    fk_min, fk_cond = _sv_measures(kern, Js[:, :c.nr], w.sv_work)
    ik_min, ik_cond = _sv_measures(kern, Ai, w.sv_work)
    # the IK Jacobian factorised (in place: Ai becomes the LU) by the solver's own compiled
    # LU (what its Newton loop would store)
    piv_ik = np.zeros(len(Ai), dtype=np.int64)
    regular = bool(kern.lu_factor(Ai, piv_ik))
    ik_sign = _lu_sign(Ai, piv_ik) if regular else int(np.linalg.slogdet(Js[:, c.icol])[0])
    if ik_sign == 0:
        raise np.linalg.LinAlgError("Singular matrix")  # as sensitivities' solve raises
    svT = _sv_all(kern, P[:3, :c.n], w.sv_work)
    lo = float(svT[-1])
    meas = SingularityMeasures(
        ik_sign, ik_min, ik_cond, fk_sign, fk_min, fk_cond, ik_sign, ik_min, ik_cond, svT,
        float(svT[0]) / lo if lo > 0 else _INF)
    if not regular:  # the compiled solver would not accept it either
        return meas, None
    return meas, Linearization("inverse", Phi, (Ai, piv_ik))


_INF = float("inf")
_POSITIVE = (0.0).__lt__  # x > 0, False for NaN
_ARANGE: dict[int, NDArray] = {}


def _lu_sign(lu: NDArray, piv: NDArray) -> int:
    """:func:`_lu_det_sign` with fewer NumPy calls: the sign of the product of the pivots
    (IEEE keeps it through overflow and underflow); a product that is zero or not finite
    (a zero or NaN pivot, or an over- or underflow) takes :func:`_lu_det_sign` itself."""
    p = math.prod(lu.diagonal().tolist())
    if p == 0.0 or not math.isfinite(p):
        return _lu_det_sign(lu, piv)
    n = len(piv)
    ar = _ARANGE.get(n)
    if ar is None:
        ar = _ARANGE[n] = np.arange(n)
    odd = (int(np.count_nonzero(piv != ar)) + (p < 0.0)) % 2
    return -1 if odd else 1


class _Scratch:
    """Buffers of :func:`singularity_and_linearization` that do not outlive a call
    (memoised on the robot, one set per thread; every one is written in full before it is
    read)."""

    def __init__(self, robot, c: _Constants) -> None:
        lay = robot.engine.data
        N, S, nr, n, k = lay.n_rods, lay.n_segments, c.nr, c.n, c.n_principal
        self.nodes = np.empty((N, S, 13))
        self.J = np.empty((nr, nr + n))
        self.Js = np.empty((nr, nr + n))
        self.units = robot.engine.column_units()
        self.res = np.empty(nr)
        self.defects = np.empty((N, max(S - 1, 0), 12))
        self.tips = np.empty((N, 13))
        self.LU = np.empty((nr, nr))
        self.piv = np.zeros(nr, dtype=np.int64)
        self.P = np.empty((6, n + 6))
        self.Tinv = np.empty((n, k))
        self.Kst = np.empty((6, 6))
        self.dq = np.empty((4, n))
        self.dpar = np.empty((3, 3))
        self.sv_work = np.empty(max(robot.engine.kernels.sv_work_size(nr, nr),
                                    robot.engine.kernels.sv_work_size(3, n)))


def _scratch(robot, c: _Constants) -> _Scratch:
    """The calling thread's :class:`_Scratch` of ``robot`` (the kernels release the GIL)."""
    per_thread = robot.engine.memo("singularity_scratch", dict)
    w = per_thread.get(get_ident())
    if w is None:
        w = per_thread[get_ident()] = _Scratch(robot, c)
    return w


def _omega_quat(w: NDArray, e: NDArray) -> NDArray:
    """[0, w] (x) e."""
    return np.array([
        -w @ e[1:],
        w[0] * e[0] + w[1] * e[3] - w[2] * e[2],
        w[1] * e[0] + w[2] * e[1] - w[0] * e[3],
        w[2] * e[0] + w[0] * e[2] - w[1] * e[1],
    ])


def singularity_measures(robot, sol: Solution) -> SingularityMeasures:
    """Singularity measures of a converged solution (see :class:`SingularityMeasures`).

    Examples
    --------
    >>> import pcmkit
    >>> from pcmkit.analysis.jacobian import singularity_measures
    >>> robot = pcmkit.load_design("keops-delta")
    >>> m = singularity_measures(robot, robot.forward([0.3, 0.3, 0.3]))
    >>> m.det_sign in (-1, 1), m.condition_number > 1
    (True, True)
    """
    return sensitivities(robot, sol).singularity

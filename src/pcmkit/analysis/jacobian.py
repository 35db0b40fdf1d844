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

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..solution import Solution
from ..solve import _column_units, _columns, _evaluate, _Problem, _Workspace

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
        Computed on first access (SVDs of the solver Jacobians).
    """

    J_T: NDArray[np.float64]
    J_w: NDArray[np.float64]
    dquaternion_dinputs: NDArray[np.float64]
    dinputs_dpose: NDArray[np.float64]
    dparasitic_dposition: NDArray[np.float64] | None
    compliance: NDArray[np.float64]
    stiffness: NDArray[np.float64]
    _jacobians: Any = field(repr=False, compare=False, default=None)  # (A_fk, A_ik, kind)

    @cached_property
    def singularity(self) -> SingularityMeasures:
        """Singularity measures of the solver Jacobians at this solution."""
        A, Ai, kind = self._jacobians
        fk, ik = _measures(A), _measures(Ai)
        mine = fk if kind == "forward" else ik
        svT = np.linalg.svd(self.J_T, compute_uv=False)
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


def _full_jacobian(robot, sol: Solution, with_phi: bool = False):
    """The full Jacobian [z, p_P, phi_P, inputs] at the solution and its column units
    (with ``with_phi`` also the segment transition matrices of the same evaluation)."""
    if not sol.converged or sol.state is None:
        raise ValueError(f"sensitivities need a converged solution (status {sol.status!r}: "
                         f"{sol.message})")
    if sol.state.layout_key != robot._layout.key or sol.design_name != robot.name:
        raise ValueError("the solution does not belong to this robot (design or discretisation "
                         "differ)")
    ws = _Workspace(robot)
    prob = _Problem(sol.kind, sol.inputs, sol.position, sol.rotation_matrix, sol.force,
                    sol.moment)
    ev = _evaluate(robot, sol.state.copy(), prob, ws, jac=True)
    if ev is None:  # pragma: no cover - a converged state always has positive rod lengths
        raise ValueError("the solution's rod lengths are not positive")
    if with_phi:
        return ws.J.copy(), _column_units(robot), ws.Phi.copy()
    return ws.J.copy(), _column_units(robot)


def _measures(A: NDArray) -> tuple[int, float, float]:
    sign, _ = np.linalg.slogdet(A)
    sv = np.linalg.svd(A, compute_uv=False)
    cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else float("inf")
    return int(sign), float(sv[-1]), cond


def sensitivities(robot, sol: Solution) -> Sensitivities:
    """Exact Jacobians, compliance and singularity measures at a converged solution.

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
    J, units = _full_jacobian(robot, sol)
    lay = robot._layout
    Nz, n = lay.n_z, robot.n_inputs
    nr = J.shape[0]
    # ---- FK system: unknowns z, p_P, phi_P; parameters inputs and wrench
    cols = _columns(robot, "forward")
    A = J[:, cols] * units[cols]
    B_in = J[:, Nz + 6:]
    B_w = np.zeros((nr, 6))
    B_w[Nz:Nz + 3, 0:3] = -np.eye(3)            # force balance: sum n - F
    B_w[Nz + 3:Nz + 6, 3:6] = -np.eye(3) / lay.Ls  # moment balance: (... - M) / Ls
    # (numpy's gesv: scipy's lu_solve was slow here for a few right-hand sides)
    X = -np.linalg.solve(A, np.hstack([B_in, B_w]))
    X *= units[cols][:, None]
    dpose_din = X[Nz:Nz + 6, :n]
    compliance = X[Nz:Nz + 6, n:]
    J_T, J_w = dpose_din[:3], dpose_din[3:]
    e = sol.quaternion
    dq = 0.5 * np.stack([_omega_quat(J_w[:, j], e) for j in range(n)], axis=1)
    # ---- IK system: unknowns z, (phi_P,) inputs; parameters the principal pose
    icol = _columns(robot, "inverse")
    Ai = J[:, icol] * units[icol]
    if robot.design.principal == "position":
        Bp = J[:, Nz:Nz + 3]
    else:
        Bp = J[:, Nz:Nz + 6]
    Y = -np.linalg.solve(Ai, Bp) * units[icol][:, None]
    din_dpose = Y[-n:]
    dpar = Y[Nz:Nz + 3] if robot.design.principal == "position" else None
    try:
        stiffness = np.linalg.inv(compliance)
    except np.linalg.LinAlgError:
        stiffness = np.full((6, 6), np.inf)
    return Sensitivities(J_T=J_T, J_w=J_w, dquaternion_dinputs=dq, dinputs_dpose=din_dpose,
                         dparasitic_dposition=dpar, compliance=compliance, stiffness=stiffness,
                         _jacobians=(A, Ai, sol.kind))


def _lu_det_sign(lu: NDArray, piv: NDArray) -> int:
    """Sign of det(A) from its LAPACK LU factorisation (0 if a pivot is zero)."""
    d = np.diag(lu)
    if np.any(d == 0):
        return 0
    neg = int(np.count_nonzero(d < 0)) + int(np.count_nonzero(piv != np.arange(len(piv))))
    return -1 if neg % 2 else 1


def _sv_measures(A: NDArray) -> tuple[float, float]:
    """(smallest singular value, condition number) of A, as in _measures."""
    sv = np.linalg.svd(A, compute_uv=False)
    cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else float("inf")
    return float(sv[-1]), cond


def singularity_and_linearization(robot, sol: Solution) -> tuple[SingularityMeasures, Any]:
    """The singularity measures of a converged IK solution, and the solver linearisation
    they come from.

    The measures are those of :func:`sensitivities` (``sensitivities(robot, sol).singularity``,
    equal to rounding), computed without the compliance and the other sensitivities. The
    second item is the exact Jacobian at the solution, factorised over the IK solver's
    columns, with its segment transition matrices (a ``pcmkit.solve._Linearization``):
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
    (SingularityMeasures, _Linearization or None)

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
    from ..rod import _kernels as K
    from ..solve import _Linearization

    if sol.kind != "inverse":
        raise ValueError(f"an IK solution is needed, got a {sol.kind!r} one")
    J, units, Phi = _full_jacobian(robot, sol, with_phi=True)
    Nz, n = robot._layout.n_z, robot.n_inputs
    cols = _columns(robot, "forward")
    A = J[:, cols] * units[cols]
    icol = _columns(robot, "inverse")
    Ai = J[:, icol] * units[icol]
    # J_T: the position rows of -A^-1 dg/d(inputs), as in sensitivities (without the wrench)
    J_T = -np.linalg.solve(A, J[:, Nz + 6:])[Nz:Nz + 3, :n] * units[cols][Nz:Nz + 3, None]
    # the IK Jacobian factorised by the solver's own compiled LU (what its Newton loop would
    # store); numpy for the rest, as sensitivities (scipy's LAPACK brings a second
    # multi-threaded OpenBLAS whose idle threads slowed the compiled solver down)
    lu_ik = np.array(Ai, dtype=float, order="C")
    piv_ik = np.zeros(len(lu_ik), dtype=np.int64)
    regular = bool(K.lu_factor(lu_ik, piv_ik))
    fk = (int(np.linalg.slogdet(A)[0]), *_sv_measures(A))
    ik = ((_lu_det_sign(lu_ik, piv_ik) if regular else int(np.linalg.slogdet(Ai)[0])),
          *_sv_measures(Ai))
    if ik[0] == 0:
        raise np.linalg.LinAlgError("Singular matrix")  # as sensitivities' solve raises
    svT = np.linalg.svd(J_T, compute_uv=False)
    meas = SingularityMeasures(
        det_sign=ik[0], min_singular_value=ik[1], condition_number=ik[2],
        fk_det_sign=fk[0], fk_min_singular_value=fk[1], fk_condition_number=fk[2],
        ik_det_sign=ik[0], ik_min_singular_value=ik[1], ik_condition_number=ik[2],
        JT_singular_values=svT,
        JT_condition_number=float(svT[0] / svT[-1]) if svT[-1] > 0 else float("inf"),
    )
    if not regular:  # the compiled solver would not accept it either
        return meas, None
    return meas, _Linearization("inverse", Phi, (lu_ik, piv_ik))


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

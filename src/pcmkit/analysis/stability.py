"""Elastic stability of an equilibrium of a parallel continuum robot.

An equilibrium is stable when the second variation of the total potential energy is
positive definite on the variations the joints allow, with the actuator inputs held
(docs/model.md section 2.6; the criterion of Till and Rucker, "Elastic stability of
Cosserat rods and parallel continuum robots", IEEE T-RO 33(3), 2017). Split the variations
into those that keep the platform still (each rod on its own, both ends held) and the
platform's six: by Haynsworth's inertia additivity the number of unstable directions is

    index = sum over rods of the rod's own (pcmkit.rod.stability.condense_rod)
            + negative eigenvalues of the reduced stiffness K_red (6 x 6),

where K_red, the Hessian of the energy in the platform pose once every rod has settled, is
the Schur complement of the solver's own exact Jacobian on the platform pose (the inverse
of the compliance of :func:`pcmkit.analysis.sensitivities`; :func:`reduced_stiffness`).
Everything runs on the kernels a solve has compiled already. The eigenvalues are reported for
K_red in scaled coordinates (rotations times the characteristic length Ls), so all are in
N/m. Loads are dead loads at the platform reference point: conservative, so K_red is
symmetric; an external moment is not conservative for finite rotations, and its
antisymmetric part is left out.

Rods whose both ends may twist about their axis have a neutral spin of their cross
sections about the centre line (round sections: no energy, no change of shape); holding the
base twist removes it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..engine import kernels as K
from ..rod.reference import hat as _hat
from ..rod.stability import condense_rod, stability_parameters
from ..rotations import matrix_from_quaternion

__all__ = ["Stability", "condensed_stiffness", "marginal_tolerance", "reduced_eigenvalues",
           "reduced_stiffness",
           "segment_rod_index", "stability"]

#: relative size (to the median magnitude) below which the smallest eigenvalue counts as
#: zero; the median, not the largest: rods aligned with a platform direction make that
#: direction's stiffness nearly infinite (inextensible rods), which says nothing about the
#: softest one
MARGINAL = 1e-9


def marginal_tolerance(w: NDArray) -> float:
    """Magnitude below which the smallest of the reduced stiffness's eigenvalues ``w``
    counts as zero: MARGINAL times their median magnitude, or the rounding of the largest
    (1e3 eps of it), whichever is larger.

    Examples
    --------
    >>> import numpy as np
    >>> bool(marginal_tolerance(np.array([1.05, 43.5, 43.5, 2.8e7, 2.8e7, 4.4e9])) < 1.05)
    True
    """
    a = np.abs(np.asarray(w, dtype=float))
    return float(max(MARGINAL * np.median(a), 1e3 * np.finfo(float).eps * np.max(a)))
#: condition number of the rods' (scaled) block of the solver Jacobian beyond which its
#: Schur complement is rounding (thin rods spanning many bending lengths, docs/model.md
#: section 2.8): the condensed rods give the reduced stiffness there
MAX_CONDITION = 1e12


@dataclass(frozen=True)
class Stability:
    """Elastic stability of one equilibrium.

    Attributes
    ----------
    stable : bool
        True when every admissible variation raises the energy (index 0, no zero
        eigenvalue).
    status : str
        "stable", "unstable", "marginal" (the smallest eigenvalue is zero to rounding: a
        fold or a bifurcation) or "undetermined" (the stiffness could not be computed).
    message : str
    index : int
        Number of independent unstable variations (negative eigenvalues of the second
        variation), -1 if undetermined.
    rod_index : (N,) int
        Unstable variations of each rod with the platform held.
    conjugate_arcs : tuple of (k,) arrays
        Arc lengths (m) where each rod's unstable variations appeared.
    eigenvalues : (6,)
        Eigenvalues of the reduced stiffness in scaled coordinates (platform translations
        in m, rotations times ``length_scale``), ascending, N/m.
    min_eigenvalue : float
        The smallest of them, N/m.
    stiffness : (6, 6)
        Reduced stiffness in SI (force and moment about the platform point per
        translation and rotation).
    length_scale : float
        Ls, m.
    """

    stable: bool
    status: str
    message: str
    index: int
    rod_index: NDArray[np.int64]
    conjugate_arcs: tuple = field(repr=False)
    eigenvalues: NDArray[np.float64]
    min_eigenvalue: float
    stiffness: NDArray[np.float64] = field(repr=False)
    length_scale: float = 1.0

    def to_dict(self) -> dict:
        """JSON-friendly summary.

        Examples
        --------
        >>> import pcmkit
        >>> robot = pcmkit.load_design("keops-delta")
        >>> d = robot.forward(robot.home_inputs, force=[0, 0, 50]).stability.to_dict()
        >>> d["status"], d["index"]
        ('stable', 0)
        """
        return {
            "stable": bool(self.stable), "status": self.status, "message": self.message,
            "index": int(self.index), "rod_index": [int(v) for v in self.rod_index],
            "min_eigenvalue": float(self.min_eigenvalue),
            "eigenvalues": [float(v) for v in self.eigenvalues],
            "length_scale": float(self.length_scale),
        }


def _undetermined(n_rods: int, message: str, Ls: float) -> Stability:
    nan6 = np.full(6, np.nan)
    return Stability(False, "undetermined", message, -1, np.full(n_rods, -1),
                     (), nan6, float("nan"), np.full((6, 6), np.nan), Ls)


def stability(robot, sol) -> Stability:
    """Elastic stability of a converged FK or IK solution (inputs held).

    Parameters
    ----------
    robot : pcmkit.Robot
    sol : pcmkit.Solution
        A converged solution of ``robot``.

    Returns
    -------
    Stability

    Examples
    --------
    >>> import pcmkit
    >>> from pcmkit.analysis.stability import stability
    >>> robot = pcmkit.load_design("keops-delta")
    >>> st = stability(robot, robot.forward(robot.home_inputs, force=[0, 0, 50]))
    >>> st.stable, st.index, bool(st.min_eigenvalue > 0)
    (True, 0, True)
    """
    lay = robot.engine.data
    N = lay.n_rods
    if not sol.converged:
        return _undetermined(N, f"not converged ({sol.status})", lay.Ls)
    note = ""
    try:
        K_red = reduced_stiffness(robot, sol)
        if not np.all(np.isfinite(K_red)):
            raise np.linalg.LinAlgError("the compliance is singular")
        _, rod_index, arcs = _condense(robot, sol)
    except np.linalg.LinAlgError as err:
        # the solver's condensed Jacobian can be singular to rounding where the rods span
        # many bending lengths: the condensed rods give the reduced stiffness stably
        K_red, rod_index, arcs = _condense(robot, sol)
        note = (f" (from the condensed rods: the solver Jacobian is singular to rounding, "
                f"{err})")
    w = _scaled_eigenvalues(K_red, lay.Ls)
    lam = float(w[0])
    tol = marginal_tolerance(w)
    index = int(rod_index.sum()) + int(np.count_nonzero(w < -tol))
    if index > 0:
        where = [f"rod {i + 1}: {int(v)}" for i, v in enumerate(rod_index) if v]
        msg = (f"unstable: {index} unstable direction(s)"
               + (f" (with the platform held: {', '.join(where)})" if where else "")
               + f"; smallest stiffness eigenvalue {lam:.4g} N/m")
        status, stable = "unstable", False
    elif abs(lam) <= tol:
        status, stable = "marginal", False
        msg = f"marginal: the smallest stiffness eigenvalue is {lam:.3g} N/m (a fold)"
    else:
        status, stable = "stable", True
        msg = f"stable: smallest stiffness eigenvalue {lam:.4g} N/m"
    msg += note
    return Stability(stable, status, msg, index, rod_index, arcs, w, lam, K_red,
                     lay.Ls)


def reduced_stiffness(robot, sol) -> NDArray[np.float64]:
    """K_red: the Schur complement of the exact FK Jacobian on the platform pose, SI.

    With J = [[A, B], [C, D]] (rows: the rods' tip rows, the platform balance; columns: the
    rods' unknowns, the platform pose), K_red = D - C A^-1 B, the change of the balance
    (force, and moment about the platform point) per platform translation and rotation once
    the rods have settled: the inverse of the compliance of
    :func:`pcmkit.analysis.sensitivities` (tested), from the kernels the solver compiles.

    Examples
    --------
    >>> import numpy as np, pcmkit
    >>> from pcmkit.analysis import sensitivities
    >>> from pcmkit.analysis.stability import reduced_stiffness
    >>> robot = pcmkit.load_design("keops-delta")
    >>> sol = robot.forward(robot.home_inputs, force=[0, 0, 50])
    >>> K = reduced_stiffness(robot, sol)
    >>> bool(np.allclose(K, sensitivities(robot, sol).stiffness, rtol=1e-6, atol=1e-6))
    True
    """
    from .jacobian import _linearize

    J, _ = _linearize(robot, sol)
    Nz = robot.engine.data.n_z
    A, B = J[:Nz, :Nz], J[:Nz, Nz:Nz + 6]
    u = robot.engine.column_units()[:Nz]
    if np.linalg.cond(A * u[None, :]) > MAX_CONDITION:
        raise np.linalg.LinAlgError("the rods' block of the solver Jacobian is singular to "
                                    "rounding")
    C, D = J[Nz:Nz + 6, :Nz], J[Nz:Nz + 6, Nz:Nz + 6]
    K = D - C @ np.linalg.solve(A, B)
    K[3:6] *= robot.engine.data.Ls  # the balance's moment rows are divided by Ls
    return K


def _scaled_eigenvalues(K_red: NDArray, Ls: float) -> NDArray[np.float64]:
    """Eigenvalues (ascending) of the symmetric part of K_red (SI) with rotations times Ls:
    all in N/m."""
    U = np.ones(6)
    U[3:] = 1.0 / Ls
    return np.linalg.eigvalsh(0.5 * (K_red + K_red.T) * np.outer(U, U))


def reduced_eigenvalues(J: NDArray, layout) -> NDArray[np.float64]:
    """Eigenvalues of the reduced stiffness from an exact Jacobian, as
    :attr:`Stability.eigenvalues` (scaled coordinates, N/m, ascending; NaN if a rod's block
    is singular).

    The rods' block of J is block diagonal (a rod's tip rows depend on its own unknowns and
    the platform pose only), so each rod is eliminated on its own; the workspace's compiled
    path does the same (``pcmkit.analysis._wavefront.reduced_eigenvalues``).

    Parameters
    ----------
    J : (nr, nr + n) the exact Jacobian (columns: rods, platform pose, inputs).
    layout : the robot's compiled layout (``robot.engine.data``: ``nz``, ``z_off``, ``Ls``).

    Examples
    --------
    >>> import numpy as np, pcmkit
    >>> from pcmkit.analysis.jacobian import _linearize
    >>> from pcmkit.analysis.stability import reduced_eigenvalues
    >>> robot = pcmkit.load_design("keops-delta")
    >>> sol = robot.forward(robot.home_inputs, force=[0, 0, 50])
    >>> w = reduced_eigenvalues(_linearize(robot, sol)[0], robot.engine.data)
    >>> bool(np.allclose(w, sol.stability.eigenvalues, rtol=1e-6))
    True
    """
    Nz = J.shape[0] - 6
    Kr = np.array(J[Nz:Nz + 6, Nz:Nz + 6])
    for m, o in zip(layout.nz.tolist(), layout.z_off.tolist(), strict=True):
        try:
            Kr -= J[Nz:Nz + 6, o:o + m] @ np.linalg.solve(J[o:o + m, o:o + m],
                                                          J[o:o + m, Nz:Nz + 6])
        except np.linalg.LinAlgError:
            return np.full(6, np.nan)
    Kr[3:6] *= layout.Ls  # the balance's moment rows are divided by Ls
    if not np.all(np.isfinite(Kr)):
        return np.full(6, np.nan)
    return _scaled_eigenvalues(Kr, layout.Ls)


def segment_rod_index(robot, sol, prms: NDArray, Phi: NDArray | None = None
                      ) -> NDArray[np.int8]:
    """Each rod's unstable variations with the platform held, on the solver's own segments.

    The cheaper form of the rods' part of :func:`stability` used by the workspace maps:
    each of the S segments of a rod is one condensation step, its stiffness from the
    transition matrix of the solution's exact evaluation (a Kirchhoff rod's with its
    section's shear and extension compliance added to first order), instead of segments of
    a quarter of the bending length integrated with the stability parameters. Exact as long
    as no segment on its own, both ends held, reaches a conjugate point (for a straight
    segment of length l in compression, the load 4 pi^2 EI / l^2: 58 N for keops-delta's
    rods). -1 where a segment's stiffness is singular. The compiled twin is
    ``pcmkit.analysis._wavefront.rod_indices``.

    Parameters
    ----------
    robot : pcmkit.Robot
    sol : pcmkit.Solution
        A converged solution.
    prms : (N, 10) the rods' stability parameters (:func:`stability_parameters`).
    Phi : (N, S, 12, 13), optional
        The segment transition matrices of the exact evaluation at ``sol`` (computed here
        if not given).

    Examples
    --------
    >>> import numpy as np, pcmkit
    >>> from pcmkit.analysis.stability import segment_rod_index
    >>> from pcmkit.rod.stability import stability_parameters
    >>> robot = pcmkit.load_design("keops-delta")
    >>> prms = np.array([stability_parameters(p) for p in robot.engine.data.prm])
    >>> segment_rod_index(robot, robot.forward(robot.home_inputs), prms).tolist()
    [0, 0, 0, 0, 0, 0]
    """
    from .jacobian import _linearize

    lay = robot.engine.data
    st = sol.state
    if Phi is None:
        _, Phi = _linearize(robot, sol)
    pos, _, length, _ = robot.base_frames(st.inputs)
    S = lay.n_segments
    Y = np.concatenate([st.nodes, sol._arrays[1][:, -1:]], axis=1)
    Y[:, 0, 0:3] = pos  # the base frames the exact evaluation set
    Y[:, 0, 3:7] = lay.base_q
    out = np.zeros(lay.n_rods, dtype=np.int8)
    for i in range(lay.n_rods):
        seg = float(length[i] / S)
        T = Phi[i]
        if lay.prm[i][9] < 0.5:
            T = np.array([_with_section_compliance(T[k], Y[i, k], Y[i, k + 1], seg, prms[i])
                          for k in range(S)])
        try:
            c = condense_rod(Y[i], seg, prms[i], False, robot.engine.kernels, transitions=T)
        except np.linalg.LinAlgError:
            out[i] = -1
            continue
        out[i] = c.negatives + _tip_negatives(c.tip_stiffness, int(lay.joint[i]))
    return out


def _with_section_compliance(Phi: NDArray, y_a: NDArray, y_b: NDArray, length: float,
                             prm: NDArray) -> NDArray:
    """A Kirchhoff segment's transition matrix with its section's compliance added to
    d(end position)/d(start force): length/2 (R_a C R_a^T + R_b C R_b^T), C = diag(prm[3:6])
    (the inextensible map has no axial term: its segment stiffness would not be finite)."""
    C = np.diag(prm[3:6])
    Ra, Rb = (matrix_from_quaternion(y[3:7] / np.linalg.norm(y[3:7])) for y in (y_a, y_b))
    out = np.array(Phi)
    out[0:3, 6:9] += 0.5 * length * (Ra @ C @ Ra.T + Rb @ C @ Rb.T)
    return out


def _tip_negatives(P: NDArray, joint: int) -> int:
    """Unstable directions the tip joint frees (its rotations for a spherical joint, the
    twist about the rod for a free-twist one) in the rod's tip stiffness P."""
    if joint == K.SPHERICAL:
        return int(np.count_nonzero(np.linalg.eigvalsh(P[3:6, 3:6]) < 0))
    if joint == K.CLAMPED:
        return 0
    return int(P[5, 5] < 0)


def condensed_stiffness(robot, sol) -> tuple[NDArray[np.float64], int]:
    """The reduced stiffness by the second route: the rods' condensed tip stiffnesses
    (:func:`pcmkit.rod.stability.condense_rod`) carried to the platform.

    Each rod's tip pose follows the platform, dp_tip = dp_P - hat(b) dphi (b: the tip from
    the platform point), its tip rotation with it (clamped joints), free (spherical) or free
    about the rod axis (free twist; the second-order term of the composed rotation couples
    the twist with the platform rotation); the tip force adds the second-order term of the
    rotating arm, 1/2 (n b^T + b n^T) - (n . b) I. For Cosserat rods this is the inverse of
    the solver's compliance to the integrator's symmetry error (tests/unit/test_stability.py);
    Kirchhoff rods are condensed with their section's axial and shear stiffness, so it
    includes the rods' stretching.

    Parameters
    ----------
    robot : pcmkit.Robot
    sol : pcmkit.Solution
        A converged solution.

    Returns
    -------
    stiffness : (6, 6) SI, as :attr:`Stability.stiffness`.
    negatives : int
        Unstable variations met while condensing (with the platform held).

    Examples
    --------
    >>> import numpy as np, pcmkit
    >>> from pcmkit.analysis.stability import condensed_stiffness
    >>> robot = pcmkit.load_design("stewart-gough")
    >>> sol = robot.forward(robot.home_inputs, force=[0, 0, -0.5])
    >>> Kc, neg = condensed_stiffness(robot, sol)
    >>> neg, bool(np.allclose(Kc, sol.stability.stiffness, rtol=1e-6, atol=1e-6))
    (0, True)
    """
    H, rod_index, _ = _condense(robot, sol)
    return H, int(rod_index.sum())


def _condense(robot, sol):
    """(condensed platform stiffness, unstable variations per rod, their arc lengths)."""
    lay = robot.engine.data
    prms = np.array([stability_parameters(p) for p in lay.prm])
    prms.setflags(write=False)  # as the layout's: the kernels' compiled signature
    s, Y, Phi = robot.engine.transitions(sol, prms)
    nseg = Y.shape[1] - 1
    H = np.zeros((6, 6))
    rod_index = np.zeros(lay.n_rods, dtype=np.int64)
    arcs = []
    for i in range(lay.n_rods):
        joint = int(lay.joint[i])
        twist = bool(lay.reduced[i]) and joint == K.CLAMPED
        c = condense_rod(Y[i], float(s[i, -1]) / nseg, prms[i], twist, robot.engine.kernels,
                         transitions=Phi[i])
        negatives = c.negatives
        arcs.append(c.conjugate_arcs)
        P, tip = c.tip_stiffness, c.tip_state
        Rk = matrix_from_quaternion(tip[3:7] / np.linalg.norm(tip[3:7]))
        b = tip[0:3] - sol.position
        n = tip[7:10]
        T = np.zeros((6, 6))
        T[0:3, 0:3] = np.eye(3)
        T[0:3, 3:6] = -_hat(b)
        T[3:6, 3:6] = Rk.T
        negatives += _tip_negatives(P, joint)
        if joint == K.SPHERICAL:
            piv = P[3:6, 3:6]
            Pp = P[0:3, 0:3] - P[0:3, 3:6] @ np.linalg.solve(piv, P[3:6, 0:3])
            H += T[0:3].T @ Pp @ T[0:3]
        elif joint == K.CLAMPED:
            H += T.T @ P @ T
        else:
            e = np.zeros(6)
            e[5] = 1.0
            G = Rk.T @ tip[10:13]  # body moment at the tip (no torsion)
            coupling = np.zeros(6)
            coupling[3:6] = 0.5 * Rk @ np.cross([0.0, 0.0, 1.0], G)
            hxp = T.T @ (P @ e) + coupling
            hpp = float(P[5, 5])
            H += T.T @ P @ T - np.outer(hxp, hxp) / hpp
        H[3:6, 3:6] += 0.5 * (np.outer(n, b) + np.outer(b, n)) - (n @ b) * np.eye(3)
        rod_index[i] = negatives
    if lay.has_com:  # the weight at the centre of mass turns with the platform
        W, rc = lay.gravity_force, sol.rotation_matrix @ lay.platform_com
        H[3:6, 3:6] += (W @ rc) * np.eye(3) - 0.5 * (np.outer(W, rc) + np.outer(rc, W))
    return 0.5 * (H + H.T), rod_index, tuple(arcs)

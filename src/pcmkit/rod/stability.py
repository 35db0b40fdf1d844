"""Second variation of a rod's energy: the stiffness of its segments and their condensation.

An equilibrium is stable when the second variation of the total potential energy is
positive on every admissible variation (docs/model.md section 2.6). Along a rod the
variations are described by the poses of nodes at the RK4 grid points, (dp, dtheta): the
position change (global frame) and the body-frame rotation vector, the same perturbation
coordinates as the kernels' transition matrices. Each segment between two nodes, with its
own shape minimising its energy for given end poses, has a 12 x 12 stiffness: the Hessian
of its energy in the two end poses, computed from the segment's transition matrix. The
stiffnesses of consecutive segments add at their common node; eliminating the nodes one
after the other from the base (block LDL^T, a discrete Riccati sweep) leaves the rod's
stiffness at its tip, and by Sylvester's law of inertia the number of negative eigenvalues
of the pivots is the number of independent unstable variations that keep the tip fixed:
the conjugate points of the Jacobi condition, counted with their multiplicity (an Euler
column's two bending planes buckle together).

Inextensible (Kirchhoff) rods are assessed with their section's axial and shear stiffness:
the stiffness of a short inextensible segment is not finite, and the sign of its tiny
axial compliance in the discrete map is below the integrator's error.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..engine import kernels as K
from ..rotations import matrix_from_quaternion
from .reference import hat as _hat

__all__ = ["RodCondensation", "RodStability", "cantilever_stability", "condense_rod",
           "segment_stiffness", "stability_parameters", "stiffness_from_transition",
           "substeps"]


def _rotation(q: NDArray) -> NDArray:
    return matrix_from_quaternion(q / np.sqrt(q @ q))


def stability_parameters(prm: NDArray, step: float | None = None) -> NDArray:
    """The kernel parameters a rod's stability is assessed with: the rod's own, and for a
    Kirchhoff rod the same rod with its section's shear and axial stiffness (read-only, as
    the kernels' compiled signature expects).

    A section given by its bending and torsional stiffness only gets shear and axial
    stiffnesses of 100 EI / step^2: a hundred times the bending stiffness of a segment,
    so the inertia is that of the inextensible limit.

    Examples
    --------
    >>> from pcmkit.rod.cantilever import rod_parameters
    >>> prm = rod_parameters(0.0456, 0.0343, axial_stiffness=1.8e5, shear_stiffness=6.9e4)
    >>> float(stability_parameters(prm)[9])   # assessed as a Cosserat rod
    1.0
    """
    out = np.array(prm, dtype=float)
    if out[9] < 0.5:
        missing = ~(np.isfinite(out[3:6]) & (out[3:6] > 0))
        if missing.any():
            if step is None:
                raise ValueError("the stability of a Kirchhoff rod needs its shear and "
                                 "axial stiffness, or the node spacing")
            out[3:6][missing] = step**2 / (100.0 / out[0])
        out[9] = 1.0
    out.setflags(write=False)
    return out


def segment_stiffness(y_a: NDArray, length: float, nsteps: int, prm: NDArray,
                      kern=K) -> tuple[NDArray, NDArray]:
    """Stiffness of one rod segment in the poses of its two ends.

    With the segment's transition matrix Phi (end perturbation per start perturbation,
    xi = (dp, dtheta, dn, dm)), the end wrenches follow from the end poses q = (dp, dtheta):
    dw_a = Phi_qw^-1 (dq_b - Phi_qq dq_a), dw_b = Phi_wq dq_a + Phi_ww dw_a. The generalised
    forces conjugate to the end poses are (n, R^T m) at the far end and minus those at the
    near end; their derivative, plus the exponential chart's -1/2 hat(G) at each end, is the
    Hessian of the segment's energy. RK4 is not symplectic, so the result is symmetric to the
    integrator's order only (asymmetry ~ (h / bending length)^4); it is symmetrised.

    Parameters
    ----------
    y_a : (13,) state at the segment's start.
    length : float
        Segment length, m.
    nsteps : int
        RK4 steps across the segment.
    prm : (10,) kernel parameters (read-only; see :func:`stability_parameters`).

    Returns
    -------
    S : (12, 12) symmetric stiffness in (dq_a, dq_b): N/m, N, N m per rad.
    y_b : (13,) the state at the segment's end.

    Examples
    --------
    >>> import numpy as np
    >>> from pcmkit.rod.cantilever import rod_parameters
    >>> prm = stability_parameters(rod_parameters(0.0456, 0.0343, 1.8e5, 6.9e4))
    >>> y = np.zeros(13); y[3] = 1.0
    >>> S, _ = segment_stiffness(y, 0.01, 1, prm)   # straight, unloaded
    >>> round(float(S[6, 6]) / (12 * 0.0456 / 0.01**3))  # 12 EI / l^3 (shear adds little)
    1
    """
    y_b = np.empty(13)
    Phi = np.empty((12, 13))
    kern.integrate_with_transition(y_a, length, nsteps, prm, y_b, Phi)
    return stiffness_from_transition(Phi, y_a, y_b), y_b


def stiffness_from_transition(Phi: NDArray, y_a: NDArray, y_b: NDArray) -> NDArray:
    """The 12 x 12 stiffness of a segment from its transition matrix and end states (see
    :func:`segment_stiffness`).

    Examples
    --------
    >>> import numpy as np
    >>> from pcmkit.rod.cantilever import rod_parameters
    >>> prm = stability_parameters(rod_parameters(0.0456, 0.0343, 1.8e5, 6.9e4))
    >>> y = np.zeros(13); y[3] = 1.0
    >>> S, y_b = segment_stiffness(y, 0.01, 1, prm)
    >>> Phi = np.empty((12, 13)); y_end = np.empty(13)
    >>> from pcmkit.engine import kernels as K
    >>> K.integrate_with_transition(y, 0.01, 1, prm, y_end, Phi)
    >>> bool(np.allclose(stiffness_from_transition(Phi, y, y_end), S))
    True
    """
    Fqq, Fqw = Phi[0:6, 0:6], Phi[0:6, 6:12]
    Fwq, Fww = Phi[6:12, 0:6], Phi[6:12, 6:12]
    Ai = np.linalg.inv(Fqw)
    Ra, Rb = _rotation(y_a[3:7]), _rotation(y_b[3:7])
    mba, mbb = Ra.T @ y_a[10:13], Rb.T @ y_b[10:13]  # body moments at the ends
    Lwa = np.eye(6)
    Lwa[3:, 3:] = Ra.T
    Lwb = np.eye(6)
    Lwb[3:, 3:] = Rb.T
    AiFqq = Ai @ Fqq
    S = np.empty((12, 12))
    S[0:6, 0:6] = Lwa @ AiFqq
    S[0:6, 6:12] = -Lwa @ Ai
    S[6:12, 0:6] = Lwb @ (Fwq - Fww @ AiFqq)
    S[6:12, 6:12] = Lwb @ Fww @ Ai
    # d(R^T m)/dtheta = hat(R^T m), and the chart term -1/2 hat(G) with G_a = -R^T m_a,
    # G_b = R^T m_b: -hat(mba) + 1/2 hat(mba) at a, hat(mbb) - 1/2 hat(mbb) at b
    S[3:6, 3:6] -= 0.5 * _hat(mba)
    S[9:12, 9:12] += 0.5 * _hat(mbb)
    return 0.5 * (S + S.T)


#: a segment of the condensation is at most this fraction of the rod's bending length
#: sqrt(EI / |n|) and of EI / |m|: one RK4 step is then accurate enough that its stiffness
#: is symmetric to ~1e-5 (the grid of a solution can be coarser, for thin rods in tension)
SEGMENT_FRACTION = 0.25


def substeps(y: NDArray, step: float, prm: NDArray) -> int:
    """Sub-segments of one grid step for the condensation (at least 1).

    Examples
    --------
    >>> import numpy as np
    >>> y = np.zeros(13); y[3] = 1.0; y[9] = 8.0      # 8 N of tension
    >>> prm = np.zeros(10); prm[0:3] = 1 / 0.0456
    >>> substeps(y, 0.0175, prm)                       # a quarter of sqrt(EI / 8 N) = 19 mm
    1
    """
    EI = 1.0 / max(prm[0], prm[1])
    n = float(np.linalg.norm(y[7:10]))
    m = float(np.linalg.norm(y[10:13]))
    length = min(np.sqrt(EI / n) if n > 0 else np.inf, EI / m if m > 0 else np.inf)
    return max(1, int(np.ceil(step / (SEGMENT_FRACTION * length))))


def max_substeps(Y: NDArray, step: float, prm: NDArray) -> int:
    """The most sub-segments any grid step of a rod needs: ``max(substeps(y, step, prm))``
    over the states ``Y`` (n, 13) of its grid, in one pass (a modes call meets every step).

    Examples
    --------
    >>> import numpy as np
    >>> Y = np.zeros((3, 13)); Y[:, 3] = 1.0; Y[:, 9] = [8.0, 800.0, 0.0]
    >>> prm = np.zeros(10); prm[0:3] = 1 / 0.0456
    >>> max_substeps(Y, 0.0175, prm) == max(substeps(y, 0.0175, prm) for y in Y)
    True
    """
    EI = 1.0 / max(prm[0], prm[1])
    n = np.linalg.norm(Y[:, 7:10], axis=1)
    m = np.linalg.norm(Y[:, 10:13], axis=1)
    with np.errstate(divide="ignore"):
        length = np.minimum(np.where(n > 0, np.sqrt(EI / np.where(n > 0, n, 1.0)), np.inf),
                            np.where(m > 0, EI / np.where(m > 0, m, 1.0), np.inf))
    return max(1, int(np.ceil(step / (SEGMENT_FRACTION * length)).max(initial=1)))


@dataclass(frozen=True)
class RodCondensation:
    """A rod's stiffness at its tip after its interior nodes are eliminated.

    Attributes
    ----------
    negatives : int
        Negative pivots met on the way (independent unstable variations with the tip pose
        held; the base twist among them when ``free_base_twist``).
    conjugate_arcs : (k,) arc lengths (m) of the nodes where they were met (repeated by
        multiplicity).
    tip_stiffness : (6, 6) Hessian of the rod's energy in its tip pose (dp, dtheta_body).
    tip_state : (13,) state at the tip.
    """

    negatives: int
    conjugate_arcs: NDArray[np.float64]
    tip_stiffness: NDArray[np.float64]
    tip_state: NDArray[np.float64]


def condense_rod(Y: NDArray, step: float, prm: NDArray, free_base_twist: bool = False,
                 kern=K, transitions: NDArray | None = None) -> RodCondensation:
    """Eliminate a rod's interior nodes from its clamped base to its tip.

    Parameters
    ----------
    Y : (k + 1, 13) states at the nodes (the RK4 grid of a solution), base first.
    step : float
        Arc length between nodes, m.
    prm : (10,) parameters from :func:`stability_parameters`.
    free_base_twist : bool
        The base may turn about the rod's axis (a clamp with free twist): its twist is one
        more variable, eliminated first.
    transitions : (k, 12, 13), optional
        The segments' transition matrices, computed by the caller on this grid (then no
        segment is integrated here, nor sub-divided: the caller chose the grid); the first
        one's rotation columns may be left out unless ``free_base_twist``.

    Returns
    -------
    RodCondensation

    Examples
    --------
    >>> import numpy as np
    >>> from pcmkit.rod.cantilever import rod_parameters
    >>> prm = stability_parameters(rod_parameters(0.0456, 0.0343, 1.8e5, 6.9e4))
    >>> Y = np.zeros((11, 13)); Y[:, 3] = 1.0; Y[:, 2] = np.linspace(0, 0.1, 11)
    >>> c = condense_rod(Y, 0.01, prm)         # straight and unloaded: stable
    >>> c.negatives, c.tip_stiffness.shape
    (0, (6, 6))
    """
    n = Y.shape[0] - 1
    if n < 1:
        raise ValueError("a rod needs at least two nodes")
    negatives = 0
    arcs: list[float] = []
    P = np.zeros((6, 6))
    first = True
    for k in range(n):
        y = np.ascontiguousarray(Y[k])
        sub = 1 if transitions is not None else substeps(y, step, prm)
        h = step / sub
        for j in range(sub):
            if transitions is not None and not (k == 0 and free_base_twist):
                y_next = np.ascontiguousarray(Y[k + 1])
                S = stiffness_from_transition(transitions[k], y, y_next)
            else:
                S, y_next = segment_stiffness(y, h, 1, prm, kern)
            Saa, Sab, Sba, Sbb = S[0:6, 0:6], S[0:6, 6:12], S[6:12, 0:6], S[6:12, 6:12]
            if first:
                first = False
                P = Sbb.copy()
                if free_base_twist:
                    piv = Saa[5, 5]
                    if piv < 0:
                        negatives += 1
                        arcs.append(0.0)
                    P -= np.outer(Sba[:, 5], Sab[5, :]) / piv
            else:
                piv = P + Saa
                neg = int(np.count_nonzero(np.linalg.eigvalsh(piv) < 0))
                if neg:
                    negatives += neg
                    arcs.extend([(k + j / sub) * step] * neg)
                P = Sbb - Sba @ np.linalg.solve(piv, Sab)
            y = y_next
    P = 0.5 * (P + P.T)
    return RodCondensation(negatives, np.array(arcs), P, np.array(Y[-1]))


@dataclass(frozen=True)
class RodStability:
    """Elastic stability of a cantilever (base clamped, tip free under a dead load).

    Attributes
    ----------
    stable : bool
    status : str
        "stable", "unstable" or "marginal" (smallest eigenvalue zero to rounding).
    message : str
    index : int
        Independent unstable variations (with multiplicity).
    conjugate_arcs : (index,) arc lengths (m) where they appear along the rod (the free
        tip, where the last ones appear, is the rod's length).
    min_eigenvalue : float
        Smallest eigenvalue of the tip stiffness (rotations times the rod length), N/m.
    """

    stable: bool
    status: str
    message: str
    index: int
    conjugate_arcs: NDArray[np.float64]
    min_eigenvalue: float

    def to_dict(self) -> dict:
        """JSON-friendly form."""
        return {"stable": bool(self.stable), "status": self.status, "message": self.message,
                "index": int(self.index), "conjugate_arcs": self.conjugate_arcs.tolist(),
                "min_eigenvalue": float(self.min_eigenvalue)}


def cantilever_stability(Y: NDArray, step: float, prm: NDArray, kern=K,
                         axisymmetric: bool = False) -> RodStability:
    """Stability of a cantilever's equilibrium: its interior nodes condensed, then its free tip.

    A dead tip force has no second variation of its own; a dead tip moment is not
    conservative for finite rotations and only its symmetric part enters.

    Parameters
    ----------
    Y : (k + 1, 13) states on the RK4 grid, base first.
    step : float
        Arc length between nodes, m.
    prm : (10,) the rod's kernel parameters (converted by :func:`stability_parameters`).
    axisymmetric : bool
        The loads lie along the base tangent (+z) and the section is round: turning the
        whole shape about the z axis costs nothing, a neutral direction that is left out.

    Returns
    -------
    RodStability

    Examples
    --------
    >>> from pcmkit import solve_rod
    >>> solve_rod(0.7, radius=0.001, youngs_modulus=58e9,
    ...           tip_force=[0, 0, -0.2]).stability.status    # below the Euler load 0.23 N
    'stable'
    """
    c = condense_rod(Y, step, stability_parameters(prm, step), False, kern)
    L = step * (Y.shape[0] - 1)
    U = np.ones(6)
    U[3:] = 1.0 / L
    Ps = c.tip_stiffness * np.outer(U, U)
    if axisymmetric:
        # the neutral turn: the shape about z, each cross-section back about its own tangent
        # by the same angle (no strain for a round rod; the clamp's frame is unchanged); at
        # the tip dp = e3 x p, dtheta_body = R^T e3 - e3 (scaled)
        tip = c.tip_state
        R = _rotation(tip[3:7])
        e3 = np.array([0.0, 0.0, 1.0])
        v = np.concatenate([np.cross(e3, tip[0:3]), L * (R.T @ e3 - e3)])
        if np.linalg.norm(v) > 1e-9 * L:  # a straight rod has no such turn
            Q = np.linalg.qr(np.column_stack([v, np.eye(6)]))[0][:, 1:6]
            Ps = Q.T @ Ps @ Q
    w = np.linalg.eigvalsh(Ps)
    scale = float(np.max(np.abs(w)))
    lam = float(w[0])
    tip_neg = int(np.count_nonzero(w < -1e-9 * scale))
    index = c.negatives + tip_neg
    arcs = np.concatenate([c.conjugate_arcs, np.full(tip_neg, L)])
    if index:
        return RodStability(False, "unstable", f"unstable: {index} unstable direction(s) "
                            f"(smallest stiffness eigenvalue {lam:.4g} N/m)", index, arcs, lam)
    if abs(lam) <= 1e-9 * scale:
        return RodStability(False, "marginal", "marginal: the smallest stiffness eigenvalue "
                            f"is {lam:.3g} N/m", 0, arcs, lam)
    return RodStability(True, "stable", f"stable: smallest stiffness eigenvalue {lam:.4g} N/m",
                        0, arcs, lam)

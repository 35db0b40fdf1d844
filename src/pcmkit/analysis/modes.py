"""Vibration modes about an equilibrium: natural frequencies and mode shapes.

The linearised dynamics about a static equilibrium (docs/model.md section 2.9). Along a rod
the static variational equations of the solver (the transition matrix of every RK4 step,
from the kernels a solve has compiled) carry the perturbation xi = (dp, dtheta, dn, dm)
from one grid point to the next; the rod's mass and rotary inertia are lumped at the grid
points (trapezoidal weights), where for a harmonic motion of angular frequency omega they
make the internal force and moment jump by

    dn+ = dn- - omega^2 rho A h dp,     dm+ = dm- - omega^2 R (rho J h) dtheta

(J = diag(I, I, I_p) per unit length, body frame). With the base clamped and the tip's
dead load unchanged this is a sparse pencil (A0 + omega^2 A1) x = 0 over all grid points; its
eigenvalues omega^2 nearest zero come from shift-invert Arnoldi (scipy's ARPACK) on a sparse
LU of A0. The lumped masses converge with the square of the grid step (the RK4 grid of the
static solve: 200 steps by default give the first three bending frequencies of a
cantilever to 1e-4 of Euler-Bernoulli's, tests/unit/test_modes.py).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

__all__ = ["Modes", "rod_modes"]


@dataclass(frozen=True)
class Modes:
    """Natural frequencies and mode shapes about one equilibrium.

    Attributes
    ----------
    converged : bool
        The eigen-solver returned the modes asked for.
    status, message : str
        ``"converged"``, ``"unstable"`` (a negative omega^2: the equilibrium is not
        stable, its frequencies are not physical), ``"not_converged"`` (ARPACK) or
        ``"not_solved"`` (the equilibrium itself did not converge).
    stable : bool
        No omega^2 found is negative (zero ones are neutral directions: a symmetry of the
        equilibrium, as the plane a straight rod buckled in).
    frequencies_hz : (k,) ascending, Hz.
    angular_frequencies : (k,) rad/s.
    eigenvalues : (k,) omega^2, 1/s^2 (negative ones kept: they flag instability).
    shapes : (k, K, 6) dp (m) and dtheta (rad, body frame) along the grid, each mode scaled
        to a largest |dp| of 1 (a pure twist: a largest |dtheta| of 1).
    kinds : tuple of str
        What dominates each mode: "bending x", "bending y" (the rod's body axes),
        "bending" (a mix of both: equal frequencies of a round rod), "torsion" or "axial".
    s : (K,) arc length of the grid points, m.
    """

    converged: bool
    status: str
    message: str
    stable: bool
    frequencies_hz: NDArray[np.float64]
    angular_frequencies: NDArray[np.float64]
    eigenvalues: NDArray[np.float64]
    shapes: NDArray[np.float64] = field(repr=False)
    kinds: tuple[str, ...]
    s: NDArray[np.float64] = field(repr=False)

    def to_dict(self) -> dict:
        """JSON-friendly summary (frequencies in Hz, no shapes).

        Examples
        --------
        >>> from pcmkit import solve_rod
        >>> sol = solve_rod(0.7, radius=0.001, youngs_modulus=58e9, steps=100)
        >>> d = rod_modes(sol, density=6450.0, radius=0.001, count=2).to_dict()
        >>> d["status"], len(d["frequencies_hz"])
        ('converged', 2)
        """
        return {"converged": self.converged, "status": self.status, "message": self.message,
                "stable": self.stable,
                "frequencies_hz": [float(f) for f in self.frequencies_hz],
                "eigenvalues": [float(v) for v in self.eigenvalues],
                "kinds": list(self.kinds)}


def _section(radius, area, second_moment, polar_moment):
    if radius is not None:
        r = float(radius)
        if not r > 0:
            raise ValueError(f"radius must be positive (m), got {radius!r}")
        I = np.pi * r**4 / 4.0
        return np.pi * r * r, I, 2.0 * I
    if area is None or second_moment is None:
        raise ValueError("give the radius of a circular section, or its area and second "
                         "moment of area (and polar_moment, default twice that)")
    a, i = float(area), float(second_moment)
    ip = 2.0 * i if polar_moment is None else float(polar_moment)
    for name, v in (("area", a), ("second_moment", i), ("polar_moment", ip)):
        if not v > 0 or not np.isfinite(v):
            raise ValueError(f"{name} must be positive and finite, got {v!r}")
    return a, i, ip


def rod_modes(sol, density: float, radius: float | None = None, *, area: float | None = None,
              second_moment: float | None = None, polar_moment: float | None = None,
              count: int = 6, near_hz: float | None = None) -> Modes:
    """The lowest vibration modes of a cantilever about its equilibrium
    (:func:`pcmkit.solve_rod`): base clamped, the tip's dead load held.

    Parameters
    ----------
    sol : RodSolution
        A converged cantilever (its RK4 grid is the modes' grid).
    density : float
        kg/m^3 (> 0).
    radius : float, optional
        m, a circular section (A = pi r^2, I = pi r^4 / 4, I_p = 2 I); or give ``area``
        (m^2), ``second_moment`` (m^4) and optionally ``polar_moment`` (m^4, default 2 I).
    count : int
        Modes to compute (1..50).
    near_hz : float, optional
        The modes nearest this frequency, Hz (default: the lowest). The torsional and, for
        Cosserat rods, axial modes of a slender rod lie far above its first bending modes.

    Returns
    -------
    Modes

    Examples
    --------
    >>> import numpy as np
    >>> from pcmkit import solve_rod
    >>> sol = solve_rod(0.7, radius=0.001, youngs_modulus=58e9)
    >>> m = rod_modes(sol, density=6450.0, radius=0.001, count=3)
    >>> m.kinds[:2], bool(abs(m.frequencies_hz[0] - m.frequencies_hz[1]) < 1e-6)
    (('bending x', 'bending y'), True)
    """
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    from ..engine import kernels as K
    from ..rotations import matrix_from_quaternion

    if not isinstance(count, int | np.integer) or not 1 <= count <= 50:
        raise ValueError(f"count must be an integer in 1..50, got {count!r}")
    rho = float(density)
    if not rho > 0 or not np.isfinite(rho):
        raise ValueError(f"density must be positive (kg/m^3), got {density!r}")
    A, I, Ip = _section(radius, area, second_moment, polar_moment)
    rod = sol.rod
    npts = len(rod.s)
    empty = np.zeros(0)
    if not sol.converged or sol.grid is None:
        return Modes(False, "not_solved", "the equilibrium did not converge: no modes",
                     False, empty, empty, empty, np.zeros((0, npts, 6)), (), rod.s)
    prm, h = sol.grid
    prm = np.ascontiguousarray(prm, dtype=float)
    Y = np.hstack([rod.position, rod.quaternion, rod.force, rod.moment])
    nK = npts - 1
    n = 12 * npts
    w = np.full(npts, h)
    w[0] = w[-1] = 0.5 * h  # trapezoidal lumping
    Jb = np.array([I, I, Ip])
    # A0: base rows, continuity, tip rows; A1: the inertia jumps (times omega^2)
    r0, c0, v0 = [], [], []
    r1, c1, v1 = [], [], []

    def add(rows, cols, vals, r, c, block):
        ii, jj = np.nonzero(block)
        rows.extend((r + ii).tolist())
        cols.extend((c + jj).tolist())
        vals.extend(block[ii, jj].tolist())

    def jump(k):
        """H_k: xi- -> (xi+ - xi-) / omega^2 at grid point k."""
        H = np.zeros((12, 12))
        H[6:9, 0:3] = -rho * A * w[k] * np.eye(3)
        R = matrix_from_quaternion(Y[k, 3:7] / np.linalg.norm(Y[k, 3:7]))
        H[9:12, 3:6] = -rho * w[k] * (R * Jb[None, :])
        return H

    add(r0, c0, v0, 0, 0, np.eye(6, 12))  # clamped base: dp = dtheta = 0
    Phi = np.empty((12, 13))
    y_end = np.empty(13)
    for k in range(nK):
        K.integrate_with_transition(np.ascontiguousarray(Y[k]), h, 1, prm, y_end, Phi)
        P = Phi[:, :12]
        row = 6 + 12 * k
        add(r0, c0, v0, row, 12 * (k + 1), np.eye(12))
        add(r0, c0, v0, row, 12 * k, -P)
        add(r1, c1, v1, row, 12 * k, -P @ jump(k))
    tip = np.zeros((6, 12))
    tip[:, 6:12] = np.eye(6)  # dn+ = dm+ = 0: the dead load is unchanged
    row = 6 + 12 * nK
    add(r0, c0, v0, row, 12 * nK, tip)
    add(r1, c1, v1, row, 12 * nK, tip @ jump(nK))
    A0 = sp.csc_matrix((v0, (r0, c0)), shape=(n, n))
    A1 = sp.csc_matrix((v1, (r1, c1)), shape=(n, n))
    # (A0 + lam A1) x = 0, shift-invert about sigma: OP = (A0 + sigma A1)^-1 A1 has the
    # eigenvalues nu = 1 / (sigma - lam)
    try:
        lu = spla.splu(A0)
    except RuntimeError:
        return Modes(False, "unstable", "the static stiffness is singular (a buckling "
                     "point): no modes", False, empty, empty, empty,
                     np.zeros((0, npts, 6)), (), rod.s)
    sigma = 0.0
    if near_hz is not None:
        if not near_hz >= 0 or not np.isfinite(near_hz):
            raise ValueError(f"near_hz must be a frequency >= 0 (Hz), got {near_hz!r}")
        sigma = (2.0 * np.pi * float(near_hz)) ** 2
        lu = spla.splu(sp.csc_matrix(A0 + sigma * A1))
    op = spla.LinearOperator((n, n), matvec=lambda x: lu.solve(A1 @ x), dtype=float)
    k_ask = min(n - 2, 2 * count + 4)  # pairs of equal bending frequencies, some margin
    try:
        # a fixed generic start: the same modes every run, and both of an equal pair
        v0 = np.random.default_rng(12345).standard_normal(n)
        nu, vecs = spla.eigs(op, k=k_ask, which="LM", tol=1e-12, maxiter=20000, v0=v0)
    except spla.ArpackNoConvergence as exc:
        return Modes(False, "not_converged", f"ARPACK did not converge: {exc}", False,
                     empty, empty, empty, np.zeros((0, npts, 6)), (), rod.s)
    keep = np.abs(nu) > 0
    lam = (sigma - 1.0 / nu[keep]).real
    vecs = vecs[:, keep].real
    order = np.argsort(np.abs(lam - sigma))[:count]
    lam, vecs = lam[order], vecs[:, order]
    o2 = np.argsort(lam)
    lam, vecs = lam[o2], vecs[:, o2]
    _align_pairs(lam, vecs, Y)
    shapes = np.empty((len(lam), npts, 6))
    kinds = []
    for j in range(len(lam)):
        x = vecs[:, j].reshape(npts, 12)
        dp, dth = x[:, 0:3], x[:, 3:6]
        scale = float(np.linalg.norm(dp, axis=1).max())
        if not scale > 1e-12 * max(float(np.abs(dth).max()), 1e-300):  # pure twist
            scale = float(np.linalg.norm(dth, axis=1).max()) or 1.0
        shapes[j, :, 0:3] = dp / scale
        shapes[j, :, 3:6] = dth / scale
        kinds.append(_kind(dp, dth, Y))
    # neutral directions (a symmetry of the shape, as the plane a straight rod buckled in)
    # have omega^2 = 0 to rounding: below this they are zero, not unstable
    tol = 1e-8 * max(float(np.abs(lam).max()), sigma)
    neutral = np.abs(lam) <= tol
    lam = np.where(neutral, 0.0, lam)
    stable = bool(np.all(lam >= 0))
    omega = np.sqrt(np.abs(lam))
    status = "converged" if stable else "unstable"
    msg = (f"{len(lam)} modes, lowest {omega[0] / (2 * np.pi):.6g} Hz" if stable else
           "a negative omega^2: the equilibrium is not stable")
    if stable and neutral.any():
        msg += f" ({int(neutral.sum())} neutral: a symmetry of the shape)"
    return Modes(len(lam) == count, status, msg, stable, omega / (2 * np.pi), omega, lam,
                 shapes, tuple(kinds), rod.s.copy())


def _align_pairs(lam: NDArray, vecs: NDArray, Y: NDArray) -> None:
    """Equal frequencies (a round rod bends alike in every plane): turn each pair's modes in
    place so that the first moves the tip along the tip section's body x axis only."""
    from ..rotations import matrix_from_quaternion

    Rt = matrix_from_quaternion(Y[-1, 3:7] / np.linalg.norm(Y[-1, 3:7]))
    npts = Y.shape[0]
    j = 0
    while j + 1 < len(lam):
        if abs(lam[j + 1] - lam[j]) <= 1e-6 * max(abs(lam[j]), 1e-300):
            x1, x2 = vecs[:, j].copy(), vecs[:, j + 1].copy()
            t1 = Rt.T @ x1.reshape(npts, 12)[-1, 0:3]
            t2 = Rt.T @ x2.reshape(npts, 12)[-1, 0:3]
            a, b = t1[1], t2[1]  # the combination without tip motion along body y
            u1, u2 = b * x1 - a * x2, a * x1 + b * x2
            n1, n2 = np.linalg.norm(u1), np.linalg.norm(u2)
            if n1 > 1e-6 * (abs(a) + abs(b)) and n2 > 1e-6 * (abs(a) + abs(b)):
                vecs[:, j] = u1 / n1
                vecs[:, j + 1] = u2 / n2
            j += 2
        else:
            j += 1


def _kind(dp: NDArray, dth: NDArray, Y: NDArray) -> str:
    """What dominates a mode: the twist (against the centre line's motion over the rod's
    length), else the body-frame component of dp with the most of the motion."""
    from ..rotations import matrix_from_quaternion

    L = max(float(np.linalg.norm(Y[-1, 0:3] - Y[0, 0:3])), 1e-12)
    if np.abs(dth[:, 2]).max() * L > 10.0 * np.abs(dp).max():
        return "torsion"
    body = np.array([matrix_from_quaternion(q / np.linalg.norm(q)).T @ d
                     for q, d in zip(Y[:, 3:7], dp, strict=True)])
    share = np.sum(body**2, axis=0)
    share = share / max(float(share.sum()), 1e-300)
    if share[2] > 0.5:
        return "axial"
    if max(share[0], share[1]) < 0.9:  # a degenerate pair mixes the two bending planes
        return "bending"
    return "bending x" if share[0] > share[1] else "bending y"

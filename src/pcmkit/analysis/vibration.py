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
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["Modes", "modes", "rod_modes"]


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
    shapes : (k, K, 6) for one rod, (k, N, K, 6) for a robot's N rods: dp (m) and dtheta
        (rad, body frame) along the grid, each mode scaled to a largest |dp| of 1 (a pure
        twist: a largest |dtheta| of 1).
    platform : (k, 6) or None
        A robot's modes: the platform's dp (m) and dphi (rad, global frame), same scale.
    kinds : tuple of str
        One rod: what dominates each mode, "bending x", "bending y" (the rod's body axes),
        "bending" (a mix of both: equal frequencies of a round rod), "torsion" or "axial".
        A robot: the platform's largest motion, "x", "y", "z" (translation), "rx", "ry",
        "rz" (rotation, times the robot's length scale), or "rods" where the rods move much
        more than the platform.
    s : (K,) or (N, K) arc length of the grid points, m.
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
    platform: NDArray[np.float64] | None = field(default=None, repr=False)

    def to_dataset(self, design_name: str = "") -> Any:
        """The modes as an xarray Dataset: ``frequency_hz`` (mode), ``platform`` (mode,
        dof: dx dy dz in m, rx ry rz in rad) for a robot, and the rod shapes ``shape``
        (mode, [rod,] point, component: dp x y z in m, dtheta x y z in rad) with the arc
        length ``s``.

        Examples
        --------
        >>> from pcmkit import solve_rod
        >>> sol = solve_rod(0.7, radius=0.001, youngs_modulus=58e9, steps=50)
        >>> ds = rod_modes(sol, density=6450.0, radius=0.001, count=2).to_dataset()
        >>> dict(ds["shape"].sizes)
        {'mode': 2, 'point': 51, 'component': 6}
        """
        import xarray as xr

        comps = ["dpx", "dpy", "dpz", "dthx", "dthy", "dthz"]
        robot = self.shapes.ndim == 4
        dims = ("mode", "rod", "point", "component") if robot else ("mode", "point",
                                                                      "component")
        s_dims = ("rod", "point") if robot else ("point",)
        data = {
            "frequency_hz": (("mode",), self.frequencies_hz),
            "eigenvalue": (("mode",), self.eigenvalues),
            "kind": (("mode",), np.array(self.kinds, dtype=str)),
            "shape": (dims, self.shapes),
            "s": (s_dims, np.asarray(self.s)),
        }
        if self.platform is not None:
            data["platform"] = (("mode", "dof"), self.platform)
        ds = xr.Dataset(data, coords={"component": comps, **(
            {"dof": ["dx", "dy", "dz", "rx", "ry", "rz"]} if self.platform is not None
            else {})})
        ds.attrs.update({"design": design_name, "status": self.status,
                         "message": self.message, "stable": int(self.stable),
                         "units": "frequency Hz; dp m, dtheta rad (body frame), platform dp "
                                  "m and dphi rad (global frame), each mode scaled to a "
                                  "largest |dp| of 1"})
        return ds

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
    solved = _solve_pencil(A0, A1, count, near_hz)
    if isinstance(solved, str):
        status, message = solved.split(": ", 1)
        return Modes(False, status, message, False, empty, empty, empty,
                     np.zeros((0, npts, 6)), (), rod.s)
    lam, vecs, sigma = solved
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
    return _result(lam, sigma, count, shapes, tuple(kinds), rod.s.copy())


def modes(robot, sol, count: int = 6, near_hz: float | None = None) -> Modes:
    """The lowest vibration modes of a robot about an equilibrium, the inputs held.

    Every rod's grid (the solution's RK4 grid) carries its lumped mass and rotary inertia
    (docs/model.md section 2.9: density from the rod's material, area and second moments
    from its section), the platform its mass, centre of mass and inertia with those of its
    bodies (``Design.mass_properties``); the rods meet the platform through the solver's
    tip rows, the platform's balance gains its d'Alembert terms. Rods of zero density give
    the platform on the rods' stiffness (the 6 x 6 reduced stiffness of section 2.6).

    Parameters
    ----------
    robot : Robot
    sol : Solution
        A converged equilibrium of ``robot``.
    count : int
        Modes to compute (1..50).
    near_hz : float, optional
        The modes nearest this frequency, Hz (default: the lowest).

    Returns
    -------
    Modes
        ``platform`` holds each mode's platform motion, ``shapes`` the rods'.

    Examples
    --------
    >>> import pcmkit
    >>> from pcmkit.analysis.vibration import modes
    >>> robot = pcmkit.load_design("keops-delta")
    >>> m = modes(robot, robot.home_solution(), count=2)
    >>> m.status, bool(m.frequencies_hz[0] > 0)
    ('converged', True)
    """
    import scipy.sparse as sp

    from .._relax import _rotations
    from ..engine import kernels as K
    from ..rod import reference as REF
    from ..rotations import matrix_from_quaternion

    if not isinstance(count, int | np.integer) or not 1 <= count <= 50:
        raise ValueError(f"count must be an integer in 1..50, got {count!r}")
    empty = np.zeros(0)
    if not sol.converged or sol.state is None:
        return Modes(False, "not_solved", "the equilibrium did not converge: no modes", False,
                     empty, empty, empty, np.zeros((0, 0, 0, 6)), (), empty)
    d = robot.engine.data
    N, Ls = d.n_rods, d.Ls
    s_grid, Y, Phi = robot.engine.transitions(sol)
    nK = Y.shape[1] - 1
    npts = nK + 1
    per_rod = 12 * npts
    P0 = N * per_rod  # the platform's 6 unknowns follow the rods'
    n = P0 + 6
    R_P, p_P = sol.rotation_matrix, sol.position
    r0, c0, v0, r1, c1, v1 = [], [], [], [], [], []

    def add(rows, cols, vals, r, c, block):
        ii, jj = np.nonzero(block)
        rows.append(r + ii)
        cols.append(c + jj)
        vals.append(block[ii, jj])

    def add_chain(rows, cols, vals, r, c, blocks):
        """blocks (nK, 12, 12): block k at rows r + 12 k, columns c + 12 k."""
        k, a, b = np.indices(blocks.shape)
        rows.append((r + 12 * k + a).ravel())
        cols.append((c + 12 * k + b).ravel())
        vals.append(blocks.ravel())

    row = 0
    tip_blocks = []
    for i, rod in enumerate(robot.design.rods):
        rho = float(rod.material.density)
        area = d.section[i, 0]
        if rho > 0 and not np.isfinite(area):
            raise ValueError(f"rods[{i}]: its section has no area: its mass is unknown")
        mu = rho * area if rho > 0 else 0.0
        Jb = rho * np.array([d.section[i, 1], d.section[i, 1], d.section[i, 2]]) if rho > 0 \
            else np.zeros(3)
        h = float(s_grid[i, -1]) / nK
        w = np.full(npts, h)
        w[0] = w[-1] = 0.5 * h
        off = i * per_rod

        def jump(k, i=i, mu=mu, Jb=Jb, w=w):
            H = np.zeros((12, 12))
            H[6:9, 0:3] = -mu * w[k] * np.eye(3)
            R = matrix_from_quaternion(Y[i, k, 3:7] / np.linalg.norm(Y[i, k, 3:7]))
            H[9:12, 3:6] = -w[k] * (R * Jb[None, :])
            return H

        # the base: clamped, or free to twist about the rod (torsion moment zero); a rod
        # free to twist at both ends would spin about its axis at zero frequency: its base
        # twist is held, as the statics hold it
        if d.reduced[i] and int(d.joint[i]) != K.FREE_TWIST:
            base = np.zeros((6, 12))
            base[0:5, 0:5] = np.eye(5)
            R0 = matrix_from_quaternion(Y[i, 0, 3:7] / np.linalg.norm(Y[i, 0, 3:7]))
            mb = R0.T @ Y[i, 0, 10:13]
            base[5, 3:6] = np.cross([0.0, 0.0, 1.0], mb)
            base[5, 9:12] = R0[:, 2]
        else:
            base = np.eye(6, 12)
        add(r0, c0, v0, row, off, base)
        row += 6
        # continuity with the lumped inertia: xi_{k+1} - P_k (I + omega^2 H_k) xi_k = 0
        P = Phi[i, :, :, :12]
        add_chain(r0, c0, v0, row, off + 12, np.broadcast_to(np.eye(12), P.shape))
        add_chain(r0, c0, v0, row, off, -P)
        if mu > 0 or np.any(Jb):
            q = Y[i, :nK, 3:7] / np.linalg.norm(Y[i, :nK, 3:7], axis=1)[:, None]
            Rk = _rotations(q)
            PH = np.zeros_like(P)  # -P H_k: H_k's only blocks are (n, p) and (m, theta)
            PH[:, :, 0:3] = mu * w[:nK, None, None] * P[:, :, 6:9]
            PH[:, :, 3:6] = w[:nK, None, None] * (P[:, :, 9:12] @ (Rk * Jb[None, None, :]))
            add_chain(r1, c1, v1, row, off, PH)
        row += 12 * nK
        tip = Y[i, nK]
        _, D, E = REF.tip_rows(tip, p_P, R_P, d.attach[i], d.attach_R[i], int(d.joint[i]), 0,
                               Ls)
        Hn = jump(nK)
        add(r0, c0, v0, row, off + 12 * nK, D)
        add(r1, c1, v1, row, off + 12 * nK, D @ Hn)
        add(r0, c0, v0, row, P0, E)
        row += D.shape[0]
        tip_blocks.append((off + 12 * nK, tip, Hn))
    # the platform's balance (moment rows about the reference point, divided by Ls)
    B = np.zeros((6, 6))
    for col, tip, Hn in tip_blocks:
        nvec, arm = tip[7:10], tip[0:3] - p_P
        Q = np.zeros((6, 12))
        Q[0:3, 6:9] = np.eye(3)
        Q[3:6, 0:3] = -REF.hat(nvec) / Ls
        Q[3:6, 6:9] = REF.hat(arm) / Ls
        Q[3:6, 9:12] = np.eye(3) / Ls
        add(r0, c0, v0, row, col, Q)
        add(r1, c1, v1, row, col, Q @ Hn)
        B[3:6, 0:3] += REF.hat(nvec) / Ls
    W, rc = d.gravity_force, R_P @ d.platform_com
    if d.has_com:
        B[3:6, 3:6] += ((W @ rc) * np.eye(3) - np.outer(rc, W)) / Ls
    add(r0, c0, v0, row, P0, B)
    m = d.platform_mass
    Iw = R_P @ d.platform_inertia @ R_P.T
    G = np.hstack([np.eye(3), -REF.hat(rc)])  # d(centre of mass) / d(dp_P, dphi)
    Mp = np.zeros((6, 6))
    Mp[0:3] = -m * G
    Mp[3:6] = (-m * REF.hat(rc) @ G - np.hstack([np.zeros((3, 3)), Iw])) / Ls
    add(r1, c1, v1, row, P0, Mp)
    row += 6
    assert row == n, (row, n)
    A0 = sp.csc_matrix((np.concatenate(v0), (np.concatenate(r0), np.concatenate(c0))),
                       shape=(n, n))
    A1 = sp.csc_matrix((np.concatenate(v1) if v1 else np.zeros(0),
                        (np.concatenate(r1) if r1 else np.zeros(0, dtype=int),
                         np.concatenate(c1) if c1 else np.zeros(0, dtype=int))),
                       shape=(n, n))
    A1.eliminate_zeros()
    if A1.nnz == 0:
        raise ValueError("the robot has no mass: give the rods' material a density, or the "
                         "platform a mass (platform_mass, [[bodies]])")
    solved = _solve_pencil(A0, A1, count, near_hz)
    if isinstance(solved, str):
        status, message = solved.split(": ", 1)
        return Modes(False, status, message, False, empty, empty, empty,
                     np.zeros((0, N, npts, 6)), (), s_grid)
    lam, vecs, sigma = solved
    shapes = np.empty((len(lam), N, npts, 6))
    platform = np.empty((len(lam), 6))
    kinds = []
    for j in range(len(lam)):
        x = vecs[:, j]
        rods = x[:P0].reshape(N, npts, 12)
        plat = x[P0:]
        scale = max(float(np.linalg.norm(rods[:, :, 0:3], axis=2).max()),
                    float(np.linalg.norm(plat[0:3])))
        if not scale > 0:
            scale = float(np.abs(x).max()) or 1.0
        shapes[j, :, :, 0:3] = rods[:, :, 0:3] / scale
        shapes[j, :, :, 3:6] = rods[:, :, 3:6] / scale
        platform[j] = plat / scale
        motion = np.concatenate([np.abs(plat[0:3]), np.abs(plat[3:6]) * Ls])
        rod_motion = float(np.linalg.norm(rods[:, :, 0:3], axis=2).max())
        if motion.max() < 0.1 * rod_motion:
            kinds.append("rods")
        else:
            kinds.append(("x", "y", "z", "rx", "ry", "rz")[int(np.argmax(motion))])
    return _result(lam, sigma, count, shapes, tuple(kinds), s_grid, platform)


_BLAS: Any = None


def _one_blas_thread() -> Any:
    """BLAS limited to one thread for a block: ARPACK's eigenvector step (dneupd) is small
    dense products that cost far more CPU spread over threads than on one (docs/solver.md
    "Vibration modes: cost"). The limit holds for the whole process while the block runs."""
    global _BLAS
    if _BLAS is None:  # after scipy.sparse.linalg is loaded: its BLAS is among the libraries
        from threadpoolctl import ThreadpoolController

        _BLAS = ThreadpoolController()
    return _BLAS.limit(limits=1, user_api="blas")


def _solve_pencil(A0, A1, count: int, near_hz: float | None):
    """The ``count`` eigenvalues omega^2 of (A0 + omega^2 A1) x = 0 nearest (2 pi near_hz)^2
    (default 0), ascending, with their vectors: (lam, vecs, sigma); or "status: message".

    Shift-invert Arnoldi: OP = (A0 + sigma A1)^-1 A1 has the eigenvalues 1 / (sigma - lam).
    """
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    n = A0.shape[0]
    sigma = 0.0
    if near_hz is not None:
        if not near_hz >= 0 or not np.isfinite(near_hz):
            raise ValueError(f"near_hz must be a frequency >= 0 (Hz), got {near_hz!r}")
        sigma = (2.0 * np.pi * float(near_hz)) ** 2
    try:
        lu = spla.splu(sp.csc_matrix(A0 + sigma * A1) if sigma else A0)
    except RuntimeError:
        return ("unstable: the static stiffness is singular (a buckling point): no modes"
                if not sigma else "not_converged: the shifted pencil is singular: shift it")
    op = spla.LinearOperator((n, n), matvec=lambda x: lu.solve(A1 @ x), dtype=float)
    k_ask = min(n - 2, 2 * count + 4)  # equal pairs and triples need the margin
    # a fixed generic start: the same modes every run, and both of an equal pair
    v0 = np.random.default_rng(12345).standard_normal(n)
    try:
        with _one_blas_thread():
            nu, vecs = spla.eigs(op, k=k_ask, which="LM", tol=1e-12, maxiter=20000, v0=v0)
    except spla.ArpackNoConvergence as exc:
        return f"not_converged: ARPACK did not converge: {exc}"
    keep = np.abs(nu) > 0
    lam = (sigma - 1.0 / nu[keep]).real
    vecs = vecs[:, keep].real
    order = np.argsort(np.abs(lam - sigma))[:count]
    lam, vecs = lam[order], vecs[:, order]
    o2 = np.argsort(lam)
    return lam[o2], vecs[:, o2], sigma


def _result(lam, sigma, count, shapes, kinds, s, platform=None) -> Modes:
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
                 shapes, kinds, s, platform)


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

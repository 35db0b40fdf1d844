r"""Independent reference of the continuum Stewart-Gough robot of Till et al. (ICRA 2015).

A test oracle, deliberately independent of :mod:`pcmkit` (it imports only NumPy): the
statics of Till, Bryson, Chung, Orekhov and Rucker, "Efficient computation of multiple
coupled Cosserat rod models for real-time simulation and control of parallel continuum
manipulators" (ICRA 2015), as in Till's public example code (ContinuumRobotExamples,
``01_Statics/03_CSG_IK_Speedup``), written from its equations:

* parameters: six spring-steel rods, E = 207 GPa, nu = 0.305 (G = E / (2 (1 + nu))),
  radius 0.65 mm; A = pi r^2, I = pi r^4 / 4, J = 2 I; Kse = diag(GA, GA, EA),
  Kbt = diag(EI, EI, GJ) (no shear coefficient: GA is G times A);
* hole pattern: radius 0.087 m, major angle 100 deg, minor 20 deg; base hole i at
  theta_b = (-a2 + (i + 1 - (i + 1) mod 2) a2 + (i - i mod 2) a1) / 2, platform hole i at
  theta_L with a1 and a2 swapped (i = 0..5);
* rod i: the full Cosserat rod (shear and extension), state (p, R, n, m) with
  v = Kse^-1 R^T n + e3, u = Kbt^-1 R^T m, p' = R v, R' = R hat(u), n' = 0,
  m' = -p' x n; it starts at base hole i with R(0) = I and no torsional moment
  (m(0) . e3 = 0: twist free at the base);
* at the platform, per rod: the tip at p_E + R_E r_i (3 rows), the tip tangent along the
  platform's z axis (2 rows: the rod twists freely in its hole); platform equilibrium
  F - sum n_i(L) = 0, M - sum (m_i(L) + (p_i(L) - p_E) x n_i(L)) = 0.

The unknowns are, per rod, n(0) and the two bending components of m(0), plus the six rod
lengths (inverse kinematics at a given pose) or the platform pose (forward kinematics at
given lengths). Each rod is integrated by classical RK4 with a fixed number of steps on the
18-number state (R as a full matrix, not re-orthonormalised); the boundary-value problem is
solved by Newton's method with a forward-difference Jacobian (all perturbed rods integrated
together as array lanes). Newton converges to the root of the discretised equations whatever
its Jacobian, so the result depends only on the step count: with 2000 steps per rod the RK4
error is below 1e-14 m (``steps`` doubling changes the answer by less than that), i.e. this is
the continuum-limit solution of the published model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["TillCSG", "hole_pattern"]

E3 = np.array([0.0, 0.0, 1.0])


def hole_pattern(radius: float = 0.087, major_deg: float = 100.0
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Base holes p0 and platform holes r (platform frame), (6, 3) each, in m.

    Examples
    --------
    >>> p0, r = hole_pattern()
    >>> np.degrees(np.arctan2(p0[:, 1], p0[:, 0])).round(6).tolist()
    [-10.0, 10.0, 110.0, 130.0, -130.0, -110.0]
    """
    a1 = math.radians(major_deg)
    a2 = math.radians(120.0) - a1
    p0, r = np.zeros((6, 3)), np.zeros((6, 3))
    for i in range(6):
        tb = (-a2 + ((i + 1) - (i + 1) % 2) * a2 + (i - i % 2) * a1) / 2
        tl = (-a1 + ((i + 1) - (i + 1) % 2) * a1 + (i - i % 2) * a2) / 2
        p0[i] = radius * math.cos(tb), radius * math.sin(tb), 0.0
        r[i] = radius * math.cos(tl), radius * math.sin(tl), 0.0
    return p0, r


def _hat(w: np.ndarray) -> np.ndarray:
    """Skew matrices of the rows of w, (K, 3) -> (K, 3, 3)."""
    h = np.zeros((*w.shape[:-1], 3, 3))
    h[..., 0, 1], h[..., 0, 2], h[..., 1, 2] = -w[..., 2], w[..., 1], -w[..., 0]
    h[..., 1, 0], h[..., 2, 0], h[..., 2, 1] = w[..., 2], -w[..., 1], w[..., 0]
    return h


def _expm(w: np.ndarray) -> np.ndarray:
    """Rotation matrix of a rotation vector (Rodrigues)."""
    t = float(np.linalg.norm(w))
    K = _hat(w)
    if t < 1e-12:
        return np.eye(3) + K + 0.5 * K @ K
    return np.eye(3) + math.sin(t) / t * K + (1 - math.cos(t)) / t**2 * K @ K


@dataclass
class TillCSG:
    """The reference robot; ``steps`` RK4 steps per rod.

    Examples
    --------
    >>> ref = TillCSG(steps=200)
    >>> lengths, _ = ref.inverse([0.0, 0.0, 0.48])
    >>> bool(np.all((lengths > 0.48) & (lengths < 0.5)))
    True
    """

    steps: int = 2000
    youngs_modulus: float = 207e9
    poisson_ratio: float = 0.305
    radius: float = 0.0013 / 2

    def __post_init__(self) -> None:
        E, r = self.youngs_modulus, self.radius
        G = E / (2 * (1 + self.poisson_ratio))
        A, I = math.pi * r**2, math.pi * r**4 / 4
        self.kse_inv = 1.0 / np.array([G * A, G * A, E * A])
        self.kbt_inv = 1.0 / np.array([E * I, E * I, G * 2 * I])
        self.p0, self.r = hole_pattern()

    # ---------------------------------------------------------------- one batch of rods
    def _rhs(self, p, R, n, m):
        Rt = np.swapaxes(R, 1, 2)
        v = np.einsum("kij,kj->ki", Rt, n) * self.kse_inv + E3
        u = np.einsum("kij,kj->ki", Rt, m) * self.kbt_inv
        ps = np.einsum("kij,kj->ki", R, v)
        return ps, R @ _hat(u), np.cross(n, ps)  # m' = -p' x n = n x p'

    def integrate(self, base, n0, m0, length):
        """Tip states of a batch of rods: base (K, 3), n0, m0 (K, 3), length (K,)."""
        p, n, m = base.copy(), n0.copy(), m0.copy()
        R = np.repeat(np.eye(3)[None], len(base), axis=0)
        h = (np.asarray(length, float) / self.steps)[:, None]
        hh = h[:, :, None]
        for _ in range(self.steps):
            k1 = self._rhs(p, R, n, m)
            k2 = self._rhs(p + h / 2 * k1[0], R + hh / 2 * k1[1], n, m + h / 2 * k1[2])
            k3 = self._rhs(p + h / 2 * k2[0], R + hh / 2 * k2[1], n, m + h / 2 * k2[2])
            k4 = self._rhs(p + h * k3[0], R + hh * k3[1], n, m + h * k3[2])
            p = p + h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
            R = R + hh / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
            m = m + h / 6 * (k1[2] + 2 * k2[2] + 2 * k3[2] + k4[2])
        return p, R, n, m

    # ---------------------------------------------------------------- boundary conditions
    def _residual(self, tips, pE, RE, F, M):
        pL, RL, nL, mL = tips
        res = np.empty(36)
        for i in range(6):
            res[5 * i:5 * i + 3] = pL[i] - (pE + RE @ self.r[i])
            # the tip tangent in the platform frame has no x, y part (along its +z)
            res[5 * i + 3:5 * i + 5] = (RE.T @ RL[i][:, 2])[:2]
        res[30:33] = F - nL.sum(axis=0)
        res[33:36] = M - (mL + np.cross(pL - pE, nL)).sum(axis=0)
        return res

    @staticmethod
    def _split(x):
        rods = x[:30].reshape(6, 5)
        n0 = rods[:, :3]
        m0 = np.zeros((6, 3))
        m0[:, :2] = rods[:, 3:5]  # no torsion at the base: twist free in the hole
        return n0, m0

    def _solve(self, x, tips_of, pose_of, n_cols, tol, max_iter):
        """Newton on the 36 unknowns x; rod i's tip depends on columns 5i..5i+4 (and, in IK,
        on its length, column 30+i), the platform only on the pose columns."""
        for _ in range(max_iter):
            tips = tips_of(x, None)
            r0 = self._residual(tips, *pose_of(x))
            J = np.empty((36, 36))
            h = 1e-7 * np.maximum(1.0, np.abs(x))
            # every rod column of every rod in one batch of 6 x n_cols lanes
            lanes = np.repeat(x[None], 6 * n_cols, axis=0)
            cols = []
            for i in range(6):
                own = [5 * i + j for j in range(5)] + ([30 + i] if n_cols == 6 else [])
                for c, col in enumerate(own):
                    lanes[i * n_cols + c, col] += h[col]
                    cols.append((i, col))
            batch = tips_of(lanes, [i for i, _ in cols])
            for k, (i, col) in enumerate(cols):
                tipk = [a.copy() for a in tips]
                for a, b in zip(tipk, batch, strict=True):
                    a[i] = b[k]
                J[:, col] = (self._residual(tipk, *pose_of(lanes[k])) - r0) / h[col]
            for col in range(36):
                if any(c == col for _, c in cols):
                    continue
                xp = x.copy()
                xp[col] += h[col]
                J[:, col] = (self._residual(tips, *pose_of(xp)) - r0) / h[col]
            dx = np.linalg.lstsq(J, -r0, rcond=None)[0]  # minimum norm where J is singular
            x = x + dx
            if np.abs(dx).max() < tol:
                return x
        raise RuntimeError("the reference Newton solve did not converge")

    def inverse(self, position, orientation=None, force=(0.0, 0.0, 0.0),
                moment=(0.0, 0.0, 0.0), tol: float = 1e-12, max_iter: int = 60):
        """Rod lengths (6,) at a platform pose, and the solution vector.

        The solve starts from straight rods of length p_E[2] (as Till's example)."""
        pE = np.asarray(position, float)
        RE = np.eye(3) if orientation is None else np.asarray(orientation, float)
        F, M = np.asarray(force, float), np.asarray(moment, float)
        x = np.zeros(36)
        x[30:] = pE[2]

        def tips_of(xs, rods):
            if rods is None:
                n0, m0 = self._split(xs)
                return self.integrate(self.p0, n0, m0, xs[30:])
            rods = np.asarray(rods)
            parts = [self._split(row) for row in xs]
            n0 = np.array([pt[0][i] for pt, i in zip(parts, rods, strict=True)])
            m0 = np.array([pt[1][i] for pt, i in zip(parts, rods, strict=True)])
            length = xs[np.arange(len(rods)), 30 + rods]
            return self.integrate(self.p0[rods], n0, m0, length)

        x = self._solve(x, tips_of, lambda _x: (pE, RE, F, M), 6, tol, max_iter)
        return x[30:].copy(), x

    def forward(self, lengths, force=(0.0, 0.0, 0.0), moment=(0.0, 0.0, 0.0),
                start=None, tol: float = 1e-12, max_iter: int = 60):
        """Platform position (3,) and rotation matrix (3, 3) at given rod lengths.

        ``start``: a solution vector of :meth:`inverse` (rod unknowns, then anything) and
        its platform position and rotation, as ``(x, position, rotation)``."""
        L = np.asarray(lengths, float)
        F, M = np.asarray(force, float), np.asarray(moment, float)
        x0, p_start, R_start = start
        x = np.zeros(36)
        x[:30] = x0[:30]
        x[30:33] = p_start

        def pose_of(xs):
            return xs[30:33], _expm(xs[33:36]) @ R_start, F, M

        def tips_of(xs, rods):
            if rods is None:
                n0, m0 = self._split(xs)
                return self.integrate(self.p0, n0, m0, L)
            rods = np.asarray(rods)
            parts = [self._split(row) for row in xs]
            n0 = np.array([pt[0][i] for pt, i in zip(parts, rods, strict=True)])
            m0 = np.array([pt[1][i] for pt, i in zip(parts, rods, strict=True)])
            return self.integrate(self.p0[rods], n0, m0, L[rods])

        x = self._solve(x, tips_of, pose_of, 5, tol, max_iter)
        return x[30:33].copy(), _expm(x[33:36]) @ R_start

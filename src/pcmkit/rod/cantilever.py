"""The single-rod solve: a rod clamped at its base and loaded by a tip wrench.

The base is at the origin with its tangent along +z (identity frame). The internal force is
known in closed form, n(s) = F + f (L - s); the unknown is the base moment m(0), found by
Newton on m(L) - M = 0 with the exact transition matrix of the RK4 map, and continuation in
the load when a full step fails.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..rotations import matrix_from_quaternion
from ..solution import RodState
from . import _kernels as K
from .stability import RodStability, cantilever_stability
from .stress import von_mises_stress

__all__ = ["RodSolution", "solve_rod", "rod_parameters"]


@dataclass(frozen=True)
class RodSolution:
    """Result of :func:`solve_rod`.

    Attributes
    ----------
    converged, message, iterations, residual_norm : as for :class:`pcmkit.Solution`
        (residual: the tip-moment error divided by the length, N).
    rod : RodState
        Shape and internal loads along the rod.
    tip_position : (3,) m.  tip_quaternion : (4,) scalar first.
    base_force, base_moment : (3,) reaction the clamp must carry, N and N m
        (the internal force and moment at s = 0).
    max_strain : float
        Largest outer-fibre bending strain.
    max_stress : float
        Largest von Mises stress, Pa (NaN for a section given by stiffnesses only).
    """

    converged: bool
    message: str
    iterations: int
    residual_norm: float
    rod: RodState
    tip_position: NDArray[np.float64]
    tip_quaternion: NDArray[np.float64]
    base_force: NDArray[np.float64]
    base_moment: NDArray[np.float64]
    max_strain: float
    max_stress: float = float("nan")
    # (prm, step) of the RK4 grid, for the stability check
    grid: Any = field(default=None, repr=False, compare=False)

    @cached_property
    def stability(self) -> RodStability | None:
        """Elastic stability of the shape (dead tip load), computed on first access; None
        if not converged."""
        if not self.converged or self.grid is None:
            return None
        prm, step = self.grid
        Y = np.concatenate([self.rod.position, self.rod.quaternion, self.rod.force,
                            self.rod.moment], axis=1)
        return cantilever_stability(Y, step, prm)

    @property
    def stable(self) -> bool:
        """True when converged and stable (see :attr:`stability`)."""
        st = self.stability
        return bool(st is not None and st.stable)

    def to_dict(self) -> dict:
        """JSON-friendly summary."""
        return {
            "converged": bool(self.converged),
            "message": self.message,
            "iterations": int(self.iterations),
            "residual_norm": float(self.residual_norm),
            "tip_position": self.tip_position.tolist(),
            "tip_quaternion": self.tip_quaternion.tolist(),
            "base_force": self.base_force.tolist(),
            "base_moment": self.base_moment.tolist(),
            "max_strain": float(self.max_strain),
            "max_stress_MPa": float(self.max_stress / 1e6),
            "stable": self.stable,
            "stability": None if self.stability is None else self.stability.to_dict(),
        }


def rod_parameters(bending_stiffness: float, torsional_stiffness: float,
                   axial_stiffness: float = np.inf, shear_stiffness: float = np.inf,
                   distributed_force: ArrayLike = (0.0, 0.0, 0.0),
                   model: str = "kirchhoff") -> NDArray[np.float64]:
    """The kernel parameter vector of one rod (see :mod:`pcmkit.rod._kernels`).

    Examples
    --------
    >>> prm = rod_parameters(0.0456, 0.0343)
    >>> prm.shape, float(prm[9])
    ((10,), 0.0)
    """
    if model not in ("kirchhoff", "cosserat"):
        raise ValueError(f"model must be 'kirchhoff' or 'cosserat', got {model!r}")
    prm = np.zeros(K.N_PRM)
    prm[0:3] = 1.0 / bending_stiffness, 1.0 / bending_stiffness, 1.0 / torsional_stiffness
    prm[3:6] = 1.0 / shear_stiffness, 1.0 / shear_stiffness, 1.0 / axial_stiffness
    prm[6:9] = np.asarray(distributed_force, dtype=float)
    prm[9] = 1.0 if model == "cosserat" else 0.0
    return prm


def _positive(name: str, value: float) -> float:
    v = float(value)
    if not np.isfinite(v) or v <= 0:
        raise ValueError(f"{name} must be a positive finite number, got {value!r}")
    return v


def solve_rod(length: float, radius: float | None = None, youngs_modulus: float | None = None,
              poisson_ratio: float | None = 0.33, tip_force: ArrayLike = (0.0, 0.0, 0.0),
              tip_moment: ArrayLike = (0.0, 0.0, 0.0), *, shear_modulus: float | None = None,
              bending_stiffness: float | None = None, torsional_stiffness: float | None = None,
              axial_stiffness: float | None = None, shear_stiffness: float | None = None,
              density: float = 0.0, gravity: ArrayLike = (0.0, 0.0, 0.0),
              model: str = "kirchhoff", steps: int = 200, tol: float = 1e-12,
              max_iterations: int = 50) -> RodSolution:
    """Solve a cantilever: base clamped at the origin (tangent +z), tip wrench given.

    Give the section either as a circular ``radius`` with ``youngs_modulus`` and
    ``poisson_ratio`` (or ``shear_modulus``), or as stiffnesses (``bending_stiffness`` EI,
    ``torsional_stiffness`` GJ and, for ``model="cosserat"``, ``axial_stiffness`` EA and
    ``shear_stiffness`` GA).

    Parameters
    ----------
    length : float
        Rod length, m.
    tip_force, tip_moment : (3,)
        Dead load at the tip (global frame), N and N m.
    density, gravity : self-weight (kg/m^3, m/s^2); needs ``radius``.
    model : {"kirchhoff", "cosserat"}
    steps : int
        RK4 steps along the rod.

    Returns
    -------
    RodSolution

    Examples
    --------
    >>> sol = solve_rod(0.7, radius=0.001, youngs_modulus=58e9, tip_force=[0.1, 0, 0])
    >>> sol.converged, round(float(sol.tip_position[0]), 4)
    (True, 0.2241)
    """
    L = _positive("length", length)
    if not isinstance(steps, int | np.integer) or steps < 1:
        raise ValueError(f"steps must be a positive integer, got {steps!r}")
    F = np.asarray(tip_force, dtype=float).reshape(-1)
    M = np.asarray(tip_moment, dtype=float).reshape(-1)
    for name, v in (("tip_force", F), ("tip_moment", M)):
        if v.shape != (3,) or not np.all(np.isfinite(v)):
            raise ValueError(f"{name} must be 3 finite numbers, got {v.tolist()!r}")
    outer = np.nan
    area = None
    if radius is not None:
        r = _positive("radius", radius)
        E = _positive("youngs_modulus", youngs_modulus if youngs_modulus is not None else -1)
        if shear_modulus is not None:
            G = _positive("shear_modulus", shear_modulus)
        else:
            nu = float(poisson_ratio) if poisson_ratio is not None else np.nan
            if not -1.0 < nu < 0.5:
                raise ValueError(f"poisson_ratio must be in (-1, 0.5), got {poisson_ratio!r}")
            G = E / (2.0 * (1.0 + nu))
        area = np.pi * r**2
        inertia = np.pi * r**4 / 4.0
        EI, GJ, EA, GA = E * inertia, G * 2.0 * inertia, E * area, G * area
        outer = r
    else:
        if bending_stiffness is None or torsional_stiffness is None:
            raise ValueError("give radius and youngs_modulus, or bending_stiffness and "
                             "torsional_stiffness")
        EI = _positive("bending_stiffness", bending_stiffness)
        GJ = _positive("torsional_stiffness", torsional_stiffness)
        EA = _positive("axial_stiffness", axial_stiffness) if axial_stiffness else np.inf
        GA = _positive("shear_stiffness", shear_stiffness) if shear_stiffness else np.inf
        if model == "cosserat" and (not np.isfinite(EA) or not np.isfinite(GA)):
            raise ValueError("model='cosserat' needs axial_stiffness and shear_stiffness")
    g = np.asarray(gravity, dtype=float)
    f = np.zeros(3)
    if density:
        if area is None:
            raise ValueError("self-weight (density) needs a circular radius")
        f = float(density) * area * g
    prm = rod_parameters(EI, GJ, EA, GA, f, model)
    prm.setflags(write=False)  # read-only as a robot's: the kernels compiled for robots serve
    section = (area, inertia, 2.0 * inertia, r) if radius is not None else None
    return _shoot(L, prm, F, M, f, outer, steps, tol, max_iterations, section)


def _shoot(L, prm, F, M, f, outer, steps, tol, max_iterations, section=None) -> RodSolution:
    y0 = np.zeros(K.N_STATE)
    y0[3] = 1.0
    Phi = np.empty((K.N_XI, 13))
    yend = np.empty(K.N_STATE)
    total = 0
    # load steps of at most ~3 in F L^2/EI keep Newton on the principal (unlooped) branch
    EI = 1.0 / prm[0]
    P = (np.linalg.norm(F) + np.linalg.norm(f) * L) * L**2 / EI + np.linalg.norm(M) * L / EI
    dt_max = min(1.0, 3.0 / max(P, 1e-300))
    t, dt = 0.0, dt_max
    m0 = np.zeros(3)
    Phi_conv = Phi
    norm = np.inf
    ok = False
    message = ""
    while t < 1.0:
        t1 = min(1.0, t + dt)
        Ft, Mt = t1 * F, t1 * M
        y0[7:10] = Ft + f * L
        # first step: the base moment of the straight rod; later: the last converged one
        if t == 0:
            m = Mt + np.cross([0.0, 0.0, L], Ft) + np.cross([0.0, 0.0, 0.5 * L], f * L)
        else:
            # Euler predictor along the load path: d m(L) = Phi_mm dm0 + Phi_mn dF = dM
            dF, dM = Ft - t * F, Mt - t * M
            m = m0 + np.linalg.solve(Phi_conv[9:12, 9:12], dM - Phi_conv[9:12, 6:9] @ dF)
        ok = False
        empty = np.empty((0, K.N_STATE))
        for _ in range(max_iterations):
            y0[10:13] = m
            K.integrate_with_transition(y0, L, steps, prm, yend, Phi)
            total += 1
            r = yend[10:13] - Mt
            norm = float(np.max(np.abs(r))) / L
            if not np.isfinite(norm):
                break
            try:
                dm = np.linalg.solve(Phi[9:12, 9:12], -r)
            except np.linalg.LinAlgError:
                break
            if norm < tol and np.max(np.abs(dm)) / L < 1e3 * tol:
                ok = True
                Phi_conv = Phi.copy()
                break
            # backtracking line search on |m(L) - M|
            alpha, r2 = 1.0, r @ r
            while alpha > 1e-4:
                y0[10:13] = m + alpha * dm
                rt = K.integrate(y0, L, steps, prm, empty)[10:13] - Mt
                if rt @ rt < (1.0 - 1e-4 * alpha) * r2 or np.max(np.abs(rt)) / L < tol:
                    break
                alpha *= 0.5
            m = m + alpha * dm
        if ok:
            m0, t = m, t1
            dt = min(dt_max, 2 * dt)
        else:
            dt *= 0.5
            if dt < 1e-3:
                message = f"no convergence (load continuation stopped at {t:.3g})"
                break
    y0[10:13] = m0 if ok else m
    y0[7:10] = F + f * L if ok else y0[7:10]
    nodes = y0[None, None, :].copy()
    Y = np.empty((1, steps + 1, K.N_STATE))
    strain = np.empty((1, steps + 1))
    curv = np.empty((1, steps + 1, 3))
    outer_radius = np.array([outer])
    outer_radius.setflags(write=False)  # as a robot's layout: the same compiled rod_shapes
    K.rod_shapes(nodes, np.array([L]), steps, prm[None, :], outer_radius, Y, strain, curv)
    tangent = np.array([matrix_from_quaternion(q)[:, 2] for q in Y[0, :, 3:7]])
    if section is None:
        vm = np.full(steps + 1, np.nan)
    else:
        vm = von_mises_stress(Y[0, :, 7:10], Y[0, :, 10:13], tangent, *section)
    rod = RodState(np.linspace(0.0, L, steps + 1), Y[0, :, 0:3], Y[0, :, 3:7], Y[0, :, 7:10],
                   Y[0, :, 10:13], curv[0], strain[0], vm)
    return RodSolution(
        converged=ok, message="converged" if ok else message, iterations=total,
        residual_norm=float(np.max(np.abs(rod.moment[-1] - M)) / L), rod=rod,
        tip_position=rod.position[-1].copy(), tip_quaternion=rod.quaternion[-1].copy(),
        base_force=rod.force[0].copy(), base_moment=rod.moment[0].copy(),
        max_strain=float(np.max(strain)) if np.isfinite(outer) else float("nan"),
        max_stress=float(np.max(vm)), grid=(prm, L / steps),
    )

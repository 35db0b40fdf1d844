"""The single-rod solve: a rod clamped at its base and loaded by a tip wrench.

The base is at the origin with its tangent along +z (identity frame). The internal force is
known in closed form, n(s) = F + f (L - s); the unknown is the base moment m(0), found by
Newton on m(L) - M = 0 with the exact transition matrix of the RK4 map, and continuation in
the load when a full step fails.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..design.schema import circular_shear_coefficient
from ..engine import kernels as K
from ..rotations import (
    matrix_from_quaternion,
    quaternion_from_rotation_vector,
    quaternion_multiply,
)
from ..solution import RodState
from .reference import quat_log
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
    base_force, base_moment : (3,) the load the rod puts on its clamp, N and N m: the
        internal force and moment at s = 0, n(0) and m(0).
    clamp_reaction_force, clamp_reaction_moment : (3,) the clamp's reaction on the rod,
        -n(0) and -m(0).
    load_fraction : float
        Fraction of the requested tip load the shape belongs to (1 when converged; where
        the load continuation stopped otherwise).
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
    load_fraction: float = 1.0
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
        return cantilever_stability(Y, step, prm, axisymmetric=self._axisymmetric(prm))

    def _axisymmetric(self, prm) -> bool:
        """Tip load and self-weight along the base tangent (+z): the shape may turn about
        the z axis at no cost (a round section), a neutral direction of the stability."""
        loads = (self.rod.force[-1], self.rod.moment[-1], prm[6:9])
        scale = max(float(np.max(np.abs(np.concatenate(loads)))), 1e-300)
        return all(float(np.max(np.abs(v[0:2]))) <= 1e-12 * scale for v in loads)

    @property
    def clamp_reaction_force(self) -> NDArray[np.float64]:
        """The clamp's reaction force on the rod, -n(0), N."""
        return -self.base_force

    @property
    def clamp_reaction_moment(self) -> NDArray[np.float64]:
        """The clamp's reaction moment on the rod, -m(0), N m."""
        return -self.base_moment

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
            "clamp_reaction_force": self.clamp_reaction_force.tolist(),
            "clamp_reaction_moment": self.clamp_reaction_moment.tolist(),
            "load_fraction": float(self.load_fraction),
            "max_strain": float(self.max_strain),
            "max_stress_MPa": float(self.max_stress / 1e6),
            "stable": self.stable,
            "stability": None if self.stability is None else self.stability.to_dict(),
        }


def rod_parameters(bending_stiffness: float, torsional_stiffness: float,
                   axial_stiffness: float = np.inf, shear_stiffness: float = np.inf,
                   distributed_force: ArrayLike = (0.0, 0.0, 0.0),
                   model: str = "kirchhoff") -> NDArray[np.float64]:
    """The kernel parameter vector of one rod (see :mod:`pcmkit.engine.kernels`).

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
        # shear stiffness kappa G A, as Section.circular (docs/model.md section 2.1)
        kappa = circular_shear_coefficient(None if shear_modulus is not None else nu)
        EI, GJ, EA, GA = E * inertia, G * 2.0 * inertia, E * area, kappa * G * area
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
    if g.shape != (3,) or not np.all(np.isfinite(g)):
        raise ValueError(f"gravity must be 3 finite numbers (m/s^2), got {np.ravel(g).tolist()!r}")
    f = np.zeros(3)
    if not (np.isfinite(density) and density >= 0):
        raise ValueError(f"density must be a finite number >= 0 (kg/m^3), got {density!r}")
    if density:
        if area is None:
            raise ValueError("self-weight (density) needs a circular radius")
        if not np.any(g):
            raise ValueError("density is given but gravity is zero: give gravity too, e.g. "
                             "gravity=(0, 0, 9.81) for gravity along +z")
        f = float(density) * area * g
    prm = rod_parameters(EI, GJ, EA, GA, f, model)
    prm.setflags(write=False)  # read-only as a robot's: the kernels compiled for robots serve
    section = (area, inertia, 2.0 * inertia, r) if radius is not None else None
    return _shoot(L, prm, F, M, f, outer, steps, tol, max_iterations, section)


# multiple shooting: a segment spans at most this many bending lengths sqrt(EI / |n|)
SEGMENT_BENDING_LENGTHS = 2.0
# load steps of the continuation: at most 3 + 25 % of the load reached, in F L^2 / EI
LOAD_STEP = 3.0
LOAD_STEP_GROWTH = 0.25
MIN_LOAD_STEP = 1e-4  # of the whole load


class _Shooting:
    """The cantilever's multiple-shooting system: base moment and interior node states.

    Nodes 0..S on the RK4 grid (uniform step h = L / steps, segment k spanning ``counts[k]``
    steps). The internal force is known, n(s) = F + f (L - s); the unknowns are the base
    moment (3) and the position, rotation and moment of every interior node (9 each); the
    equations the interior continuity defects (9 each) and the tip moment (3), scaled to
    newtons (positions / L^2 * EI ... see ``_scale``).
    """

    def __init__(self, L, prm, F, f, steps, S, kern=K):
        self.L, self.prm, self.F, self.f, self.kern = L, prm, F, f, kern
        self.h = L / steps
        base, extra = divmod(steps, S)
        self.counts = [base + (1 if k < extra else 0) for k in range(S)]
        self.s = np.concatenate([[0.0], np.cumsum(self.counts) * self.h])
        self.S = S
        # unknown / row scales: metres, radians * L, newton metres / L
        self.scale = np.concatenate([np.ones(3), L * np.ones(3), np.ones(3) / L])
        self.n_unknowns = 3 + 9 * (S - 1)

    def force_at(self, s: float, F) -> NDArray:
        return F + self.f * (self.L - s)

    def initial(self, m0: NDArray, F) -> NDArray:
        """Node states from a single shooting from the base (the straight-rod start)."""
        nodes = np.empty((self.S, K.N_STATE))
        y = np.zeros(K.N_STATE)
        y[3] = 1.0
        y[7:10] = self.force_at(0.0, F)
        y[10:13] = m0
        empty = np.empty((0, K.N_STATE))
        for k in range(self.S):
            nodes[k] = y
            y = self.kern.integrate(y.copy(), self.counts[k] * self.h, self.counts[k],
                                    self.prm, empty)
        return nodes

    def evaluate(self, nodes: NDArray, F, M, jac: bool):
        """(residual, Jacobian or None, tip state) at the node states."""
        S = self.S
        r = np.zeros(self.n_unknowns)
        J = np.zeros((self.n_unknowns, self.n_unknowns)) if jac else None
        Phi = np.empty((K.N_XI, 13))
        yend = np.empty(K.N_STATE)
        sel = np.r_[0:6, 9:12]  # the (p, theta, m) rows and columns of a transition
        empty = np.empty((0, K.N_STATE))
        for k in range(S):
            y0 = nodes[k].copy()
            y0[7:10] = self.force_at(self.s[k], F)
            seg = self.counts[k] * self.h
            if jac:
                self.kern.integrate_with_transition(y0, seg, self.counts[k], self.prm, yend, Phi)
                P = Phi[sel][:, sel]
            else:
                yend = self.kern.integrate(y0, seg, self.counts[k], self.prm, empty)
            col = 0 if k == 0 else 3 + 9 * (k - 1)
            if k < S - 1:
                row = 9 * k
                nd = nodes[k + 1]
                d = np.concatenate([yend[0:3] - nd[0:3],
                                    _quat_log_rel(nd[3:7], yend[3:7]),
                                    yend[10:13] - nd[10:13]])
                r[row:row + 9] = d * self.scale
                if jac:
                    rows = self.scale[:, None] * P
                    if k == 0:
                        J[row:row + 9, 0:3] = rows[:, 6:9]  # base moment columns
                    else:
                        J[row:row + 9, col:col + 9] = rows / self.scale[None, :]
                    J[row:row + 9, 3 + 9 * k:3 + 9 * (k + 1)] -= np.eye(9)
            else:
                row = 9 * (S - 1)
                r[row:row + 3] = (yend[10:13] - M) / self.L
                if jac:
                    rows = P[6:9] / self.L
                    if k == 0:
                        J[row:row + 3, 0:3] = rows[:, 6:9]
                    else:
                        J[row:row + 3, col:col + 9] = rows / self.scale[None, :]
        return r, J, yend.copy()

    def update(self, nodes: NDArray, dx: NDArray, alpha: float) -> NDArray:
        new = nodes.copy()
        new[0, 10:13] += alpha * dx[0:3]
        for k in range(1, self.S):
            xi = alpha * dx[3 + 9 * (k - 1):3 + 9 * k] / self.scale
            new[k, 0:3] += xi[0:3]
            q = quaternion_multiply(new[k, 3:7], quaternion_from_rotation_vector(xi[3:6]))
            new[k, 3:7] = q / np.linalg.norm(q)
            new[k, 10:13] += xi[6:9]
        return new


def _quat_log_rel(q_node, q_end):
    """Rotation vector of conj(q_node) (x) q_end (the end in the node's frame)."""
    qc = q_node * np.array([1.0, -1.0, -1.0, -1.0]) / (q_node @ q_node)
    return quat_log(quaternion_multiply(qc, q_end))


def _newton(sh: _Shooting, nodes, F, M, tol, max_iterations):
    """Newton with backtracking on the scaled residual; (nodes, converged, its, norm)."""
    norm = np.inf
    for it in range(max_iterations + 1):
        r, J, _ = sh.evaluate(nodes, F, M, jac=True)
        norm = float(np.max(np.abs(r)))
        if not np.isfinite(norm):
            return nodes, False, it, norm
        if norm < tol:
            return nodes, True, it, norm
        if it == max_iterations:
            break
        try:
            dx = np.linalg.solve(J, -r)
        except np.linalg.LinAlgError:
            return nodes, False, it, norm
        merit = float(r @ r)
        alpha = 1.0
        while alpha > 1e-6:
            trial = sh.update(nodes, dx, alpha)
            rt = sh.evaluate(trial, F, M, jac=False)[0]
            mt = float(rt @ rt)
            if np.isfinite(mt) and (mt <= (1 - 1e-4 * alpha) * merit
                                    or float(np.max(np.abs(rt))) < tol):
                break
            alpha *= 0.5
        else:
            return nodes, False, it, norm
        nodes = trial
    return nodes, False, max_iterations, norm


def _segments(L, prm, F, M, f) -> int:
    EI = 1.0 / prm[0]
    load = np.linalg.norm(F) + np.linalg.norm(f) * L
    bend = np.sqrt(EI / load) if load > 0 else np.inf
    if np.linalg.norm(M) > 0:
        bend = min(bend, EI / np.linalg.norm(M))
    return int(min(64, max(1, np.ceil(L / (SEGMENT_BENDING_LENGTHS * bend)))))


def _continuation(L, prm, F, M, f, steps, tol, max_iterations, S, dt_cap=1.0, check=None):
    """Ramp the tip load from zero; returns (sh, nodes, converged, fraction, iterations)."""
    sh = _Shooting(L, prm, F, f, steps, S)
    EI = 1.0 / prm[0]
    P = (np.linalg.norm(F) + np.linalg.norm(f) * L) * L**2 / EI + np.linalg.norm(M) * L / EI
    scale = max(1.0, np.linalg.norm(F) + np.linalg.norm(M) / L + np.linalg.norm(f) * L)
    tol_eff = tol * scale
    t = 0.0
    nodes = sh.initial(np.zeros(3), np.zeros(3))
    total = 0
    ok_nodes = nodes
    while t < 1.0:
        step = min(dt_cap, (LOAD_STEP + LOAD_STEP_GROWTH * t * P) / max(P, 1e-300))
        t1 = min(1.0, t + step)
        while True:
            nodes, ok, its, _ = _newton(sh, ok_nodes, t1 * F, t1 * M,
                                        tol_eff if t1 == 1.0 else max(tol_eff, 1e-9 * scale),
                                        max_iterations)
            total += its
            if ok and check is not None and not check(sh, nodes, t1):
                ok = False
            if ok:
                ok_nodes, t = nodes, t1
                break
            step *= 0.5
            if step < MIN_LOAD_STEP:
                return sh, ok_nodes, False, t, total
            t1 = t + step
    return sh, ok_nodes, True, 1.0, total


def _shoot(L, prm, F, M, f, outer, steps, tol, max_iterations, section=None) -> RodSolution:
    S = min(steps, _segments(L, prm, F, M, f))
    sh, nodes, ok, frac, total = _continuation(L, prm, F, M, f, steps, tol, max_iterations, S)
    message = "converged" if ok else (
        f"no convergence: the load continuation reached {frac:.3g} of the requested load "
        f"(requested tip force {F.tolist()} N, tip moment {M.tolist()} N m; the shape "
        f"returned is at tip force {np.round(frac * F, 6).tolist()} N, tip moment "
        f"{np.round(frac * M, 6).tolist()} N m)")
    sol = _solution(sh, nodes, ok, message, total, frac, F, M, f, outer, steps, section)
    if ok and not sol.stable:
        # a load step may have jumped to another branch: ramp again in small steps, each
        # one checked, so the stable branch is followed
        def stable_step(sh_, nodes_, t1):
            return _solution(sh_, nodes_, True, "", 0, t1, F, M, f, outer, steps,
                             section).stable
        sh2, nodes2, ok2, frac2, total2 = _continuation(
            L, prm, F, M, f, steps, tol, max_iterations, S, dt_cap=1.0 / 16,
            check=stable_step)
        total += total2
        if ok2:
            sol = _solution(sh2, nodes2, True, "converged (the load ramp followed in checked "
                            "steps: a coarser one had left the stable branch)", total, 1.0, F,
                            M, f, outer, steps, section)
        else:
            buckled = _buckle(L, prm, F, M, f, outer, steps, tol, max_iterations, S, section,
                              stable_step)
            if buckled is not None:
                return dataclasses.replace(buckled, iterations=total + buckled.iterations)
            sol = dataclasses.replace(sol, iterations=total, message=(
                f"converged, but not stable; the stable branch ends at {frac2:.3g} of the "
                "load"))
    return sol


IMPERFECTION = 1e-2  # side force, relative to the tip force, that picks a buckling direction


def _buckle(L, prm, F, M, f, outer, steps, tol, max_iterations, S, section, stable_step):
    """The buckled stable shape of a rod whose loaded straight-ish shape is unstable.

    A small side force perpendicular to the tip force (IMPERFECTION of it) picks the way the
    rod buckles; the load is ramped with it in checked steps, then the side force is removed
    in steps, each solution checked stable. Returns None if that fails.
    """
    Fn = float(np.linalg.norm(F))
    if Fn == 0:
        return None
    axis = F / Fn
    side = np.cross(axis, [0.0, 1.0, 0.0])
    if np.linalg.norm(side) < 1e-6:
        side = np.cross(axis, [1.0, 0.0, 0.0])
    side = side / np.linalg.norm(side)
    eps = IMPERFECTION * Fn * side
    Fi = F + eps
    def stable_imperfect(sh_, nodes_, t1):
        return _solution(sh_, nodes_, True, "", 0, t1, Fi, M, f, outer, steps,
                         section).stable

    sh, nodes, ok, frac, total = _continuation(L, prm, Fi, M, f, steps, tol, max_iterations,
                                              S, dt_cap=1.0 / 16, check=stable_imperfect)
    if not ok:
        return None
    scale = max(1.0, Fn + np.linalg.norm(M) / L + np.linalg.norm(f) * L)
    for w in (0.5, 0.25, 0.125, 1.0 / 16, 1.0 / 64, 1.0 / 256, 0.0):
        nodes, ok, its, _ = _newton(sh, nodes, F + w * eps, M, tol * scale, max_iterations)
        total += its
        if not ok:
            return None
    sol = _solution(sh, nodes, True, "", total, 1.0, F, M, f, outer, steps, section)
    if not sol.stable:
        return None
    direction = ", ".join(f"{v + 0.0:+.3g}" for v in side)
    return dataclasses.replace(sol, message=(
        "converged to the buckled shape: the compressed straight shape is unstable; it "
        f"buckles here towards ({direction}) (a side force of {IMPERFECTION:g} of the load "
        "picked the direction, then was removed; a round rod may buckle any way about its "
        "axis)"))


def _solution(sh: _Shooting, nodes, ok, message, total, frac, F, M, f, outer, steps,
              section) -> RodSolution:
    L, prm = sh.L, sh.prm
    Fr = frac * F
    Mr = frac * M
    nodes = nodes.copy()
    for k in range(sh.S):
        nodes[k, 7:10] = sh.force_at(sh.s[k], Fr)
    residual = float(np.max(np.abs(sh.evaluate(nodes, Fr, Mr, jac=False)[0]))) if ok \
        else float("inf")
    Y = np.empty((1, steps + 1, K.N_STATE))
    strain = np.empty((1, steps + 1))
    curv = np.empty((1, steps + 1, 3))
    outer_radius = np.array([outer])
    outer_radius.setflags(write=False)  # as a robot's layout: the same compiled rod_shapes
    row = 0
    for k in range(sh.S):
        n_k = sh.counts[k]
        Yk = np.empty((1, n_k + 1, K.N_STATE))
        sk = np.empty((1, n_k + 1))
        ck = np.empty((1, n_k + 1, 3))
        K.rod_shapes(nodes[k][None, None, :].copy(), np.array([n_k * sh.h]), n_k,
                     prm[None, :], outer_radius, Yk, sk, ck)
        Y[0, row:row + n_k + 1] = Yk[0]
        strain[0, row:row + n_k + 1] = sk[0]
        curv[0, row:row + n_k + 1] = ck[0]
        row += n_k
    tangent = np.array([matrix_from_quaternion(q)[:, 2] for q in Y[0, :, 3:7]])
    if section is None:
        vm = np.full(steps + 1, np.nan)
    else:
        vm = von_mises_stress(Y[0, :, 7:10], Y[0, :, 10:13], tangent, *section)
    rod = RodState(np.linspace(0.0, L, steps + 1), Y[0, :, 0:3], Y[0, :, 3:7], Y[0, :, 7:10],
                   Y[0, :, 10:13], curv[0], strain[0], vm)
    return RodSolution(
        converged=ok, message=message, iterations=total,
        residual_norm=residual, rod=rod,
        tip_position=rod.position[-1].copy(), tip_quaternion=rod.quaternion[-1].copy(),
        base_force=rod.force[0].copy(), base_moment=rod.moment[0].copy(),
        max_strain=float(np.max(strain)) if np.isfinite(outer) else float("nan"),
        max_stress=float(np.max(vm)), load_fraction=float(frac), grid=(prm, L / steps),
    )

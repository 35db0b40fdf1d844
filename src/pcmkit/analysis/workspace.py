"""Workspace maps (the paper's Section 3.1, Figures 6-8): a wavefront over Z planes.

The workspace is sampled on planes of constant platform height z and, in each plane, on a
regular (x, y) grid of spacing ``step`` with a node at x = y = 0. In each plane the inverse
kinematics (IK) is solved first at the centre (a cold solve: continuation from the unloaded
home pose), then a breadth-first wavefront visits the 4-neighbours of every point it has
accepted, solving each new point warm-started from the accepted neighbour it came from (its
*parent*). A point that fails one of the checks below is recorded with its *stop reason* and
the wavefront does not advance through it, so the accepted points of a plane are a connected,
singularity-free region: an *aspect* of the workspace, as in the paper.

Stop reasons (in the order they are checked; the first that applies is recorded)

======================  =====================================================================
reason                  meaning
======================  =====================================================================
``reachable``           accepted; the wavefront advances from here
``not_converged``       the IK did not converge (the solver's status is kept separately)
``singular_det``        the determinant of the IK solver Jacobian changed sign with respect
                        to the parent (a singularity lies between them)
``singular_condition``  the IK solver Jacobian's condition number exceeds ``max_condition``
``singular_jt``         the smallest singular value of J_T = dp/d(inputs) dropped below
                        ``jt_drop_ratio`` times the parent's (the position map folds)
``actuator_range``      an input is outside its range (``limits``)
``joint_tilt``          a rod's tip leaves its platform joint's tilt limit (``limits``)
``strain_limit``        a rod exceeds its material strain or stress limit (``limits``)
``grid_limit``          outside ``max_radius`` (not solved)
======================  =====================================================================

Points with a parasitic angle above ``max_parasitic`` are *not* stopped: they are flagged
(``within_parasitic_limit`` false), so the actuator-limited view (the paper's Figures 6a, 7a)
and the parasitic-limited view (6b, 7b) come from one run.

Planes are independent: :func:`workspace_map` runs them in worker processes and, given a
``store`` directory, writes every finished plane there as it goes, so an interrupted run
resumes from the planes already written and ends with exactly the same Dataset.

Examples
--------
>>> import pcmkit
>>> from pcmkit.analysis.workspace import workspace_map
>>> robot = pcmkit.load_design("keops-delta")
>>> ds = workspace_map(robot, z=[0.46], step=0.04, limits=["actuator_range"], max_radius=0.05)
>>> int(ds["reachable"].sum()), float(ds["parasitic_angle"].sel(x=0, y=0, z=0.46)) < 1e-8
(5, True)
"""

from __future__ import annotations

import hashlib
import math
import os
import time
from collections import deque
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..engine.kernels import CLAMPED
from ..solution import Solution, SolverState
from ..solve import NO_HISTORY, _apply
from . import jacobian as _jac
from .jacobian import sensitivities, singularity_and_linearization
from .stability import reduced_eigenvalues, segment_rod_index, stability_parameters

__all__ = [
    "PAPER_LOAD_CASES",
    "STABILITY_CHECKS",
    "STOP_REASONS",
    "LoadCase",
    "WavefrontOptions",
    "axis_range",
    "iter_load_cases",
    "loaded_home",
    "plane_heights",
    "solve_plane",
    "summary_table",
    "workspace_map",
    "workspace_summary",
]

#: Stop reasons; the code stored in the Dataset's ``stop_reason`` is the index (-1: not visited).
STOP_REASONS: tuple[str, ...] = (
    "reachable",
    "not_converged",
    "singular_det",
    "singular_condition",
    "singular_jt",
    "actuator_range",
    "joint_tilt",
    "strain_limit",
    "grid_limit",
    "unstable",
)
NOT_VISITED = -1
_CODE = {name: k for k, name in enumerate(STOP_REASONS)}

#: Solver statuses; the code stored in ``solver_status`` is the index (-1: not solved).
SOLVER_STATUSES: tuple[str, ...] = (
    "converged", "max_iterations", "singular_jacobian", "line_search_failed",
    "continuation_failed", "input_out_of_range", "not_finite", "other",
)
_STATUS = {name: k for k, name in enumerate(SOLVER_STATUSES)}
_GRID_LIMIT, _OTHER = _CODE["grid_limit"], _STATUS["other"]

#: How the wavefront checks stability (WavefrontOptions.stability).
STABILITY_CHECKS: tuple[str, ...] = ("fast", "full", "off")

#: Limits the wavefront can enforce (all by default).
LIMITS: tuple[str, ...] = ("actuator_range", "joint_tilt", "strain_limit")

# wavefront neighbour order (fixed: the result does not depend on anything else)
_NEIGHBOURS: tuple[tuple[int, int], ...] = ((1, 0), (0, 1), (-1, 0), (0, -1))

# The reference per-point path (sensitivities() for the singularity measures, the rod states
# for the strains, warm starts with the linearisation the parent's own solve last
# factorised), for the benchmark's same-run comparison (docs/workspace.md "Performance").
_REFERENCE_PATH = False


# ---------------------------------------------------------------------------------------------
# parameters
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class LoadCase:
    """An external wrench at the platform reference point (global frame).

    Attributes
    ----------
    name : str
        Short identifier (a coordinate value of the Dataset), e.g. ``"Fz50"``.
    force : (3,) tuple of float, N.
    moment : (3,) tuple of float, N m.
    label : str
        For people, e.g. ``"Fz = 50 N"``.

    Examples
    --------
    >>> LoadCase.from_wrench([0, 0, 50]).name
    'Fz50'
    >>> LoadCase.from_wrench([10, 0, 50]).label
    'Fx = 10 N, Fz = 50 N'
    """

    name: str
    force: tuple[float, float, float] = (0.0, 0.0, 0.0)
    moment: tuple[float, float, float] = (0.0, 0.0, 0.0)
    label: str = ""

    @classmethod
    def from_wrench(cls, force: ArrayLike | None = None,
                    moment: ArrayLike | None = None) -> LoadCase:
        """A load case named after its non-zero components."""
        f = _vec3("force", force)
        m = _vec3("moment", moment)
        names, labels = [], []
        for prefix, unit, vec in (("F", "N", f), ("M", "N m", m)):
            for axis, value in zip("xyz", vec, strict=True):
                if value != 0.0:
                    names.append(f"{prefix}{axis}{value:g}")
                    labels.append(f"{prefix}{axis} = {value:g} {unit}")
        return cls("_".join(names) or "no_load", tuple(f), tuple(m),
                   ", ".join(labels) or "no load")


#: The paper's load cases (Figure 8) plus the unloaded reference (Figures 6, 7).
PAPER_LOAD_CASES: tuple[LoadCase, ...] = (
    LoadCase("no_load", label="no load"),
    LoadCase("Fz10", (0.0, 0.0, 10.0), label="Fz = 10 N"),
    LoadCase("Fz50", (0.0, 0.0, 50.0), label="Fz = 50 N"),
    LoadCase("Fy10", (0.0, 10.0, 0.0), label="Fy = 10 N"),
    LoadCase("Fx10_Fz50", (10.0, 0.0, 50.0), label="Fx = 10 N, Fz = 50 N"),
)


@dataclass(frozen=True)
class WavefrontOptions:
    """Settings of the wavefront in one plane.

    Attributes
    ----------
    step : float
        Grid spacing in x and y, m (at most 0.05 m: a warm start further away is not a
        single Newton solve).
    max_parasitic : float
        Parasitic-angle limit, rad (the paper's 10 deg). Points above it are flagged, not
        stopped.
    limits : tuple of str
        Limits that stop the wavefront, a subset of ``("actuator_range", "joint_tilt",
        "strain_limit")``. The paper's Figures 6-8 impose the actuator range only.
    max_condition : float
        Stop where the condition number of the (scaled) IK solver Jacobian exceeds this.
        Default 1e12: under a 50 N load the Jacobian of a regular pose already has condition
        numbers of 1e7-1e9 (nearly straight rods in tension), so this is a guard against
        numerically singular systems, not the main detector (that is the sign of the
        determinant and the drop of J_T's smallest singular value).
    jt_drop_ratio : float
        Stop where J_T's smallest singular value is below this fraction of the parent's.
    max_iterations : int
        Newton iterations per warm-started point (the centre's cold solve has 50).
    max_jacobians : int
        Fresh Jacobian evaluations per warm-started point (default 8: keeps nearly every
        reachable point, also under load, and caps what the points beyond the reachable edge
        spend before they fail; docs/workspace.md, Algorithm, step 3).
    stall_limit : int
        A warm-started point gives up when this many fresh Jacobians in a row each find
        the residual above 0.7 times the one at the fresh Jacobian before (the solver's
        ``stall_limit``; 0: never). Default 2: beyond the reachable edge the residual
        stagnates while a reachable point's falls (docs/workspace.md, Algorithm, step 3).
    max_radius : float or None
        Points farther than this from the axis are not solved (``grid_limit``); None: the
        longest rod plus the farthest rod base from the axis at home.
    orientation : (4,) tuple or None
        For robots whose principal coordinates are the full pose (Stewart-Gough): the fixed
        platform orientation of the map (unit quaternion, scalar first); None: the design's
        home orientation. Must be None for position-principal robots.
    seed_search : float
        If the centre x = y = 0 of a plane is not accepted (under lateral loads it often is
        not), try seeds on 8 rays from it, every max(step, 0.02) m up to this distance, m;
        the wavefront starts from the first accepted one. Default 0: the centre only, as the
        paper. Each failed seed costs a cold solve (~0.5-1 s).
    stability : str
        How the wavefront checks that an equilibrium is elastically stable (stop reason
        ``unstable``; docs/model.md section 2.6). ``"fast"`` (default): the seed by the full
        check (``Solution.stability``), every other point in compiled code by the same
        criterion on a coarser grid: the reduced stiffness's eigenvalues from the exact
        Jacobian the measures evaluate anyway, and each rod condensed over the solver's own
        segments (``pcmkit.analysis.stability.segment_rod_index``). ``"full"``: the full
        check at every point (the reference path, ~15-30 ms a point). ``"off"``: the paper's
        rule, nothing stops at an unstable point and the seed is not checked either (the
        reduced stiffness's eigenvalue is still stored).
    max_bisections : int
        Where the direct warm solve from the parent fails, the step is halved up to this
        many times (sub-steps continued from the last converged one), so that a coarse grid
        reaches what a fine one does (default 2: a 20 mm step down to 5 mm); 0: one solve
        per point.
    """

    step: float
    max_parasitic: float = math.radians(10.0)
    limits: tuple[str, ...] = LIMITS
    max_condition: float = 1e12
    jt_drop_ratio: float = 0.5
    max_iterations: int = 12
    max_jacobians: int = 8
    stall_limit: int = 2
    max_radius: float | None = None
    orientation: tuple[float, float, float, float] | None = None
    seed_search: float = 0.0
    stability: str = "fast"
    max_bisections: int = 2

    def __post_init__(self) -> None:
        if not (math.isfinite(self.step) and 0.0 < self.step <= 0.05):
            raise ValueError(f"step must be in (0, 0.05] m, got {self.step!r}")
        if not (math.isfinite(self.max_parasitic) and self.max_parasitic > 0.0):
            raise ValueError(f"max_parasitic must be positive, got {self.max_parasitic!r}")
        bad = [name for name in self.limits if name not in LIMITS]
        if bad:
            raise ValueError(f"limits: unknown {', '.join(bad)} (choose from "
                             f"{', '.join(LIMITS)})")
        object.__setattr__(self, "limits", tuple(n for n in LIMITS if n in self.limits))
        if not self.max_condition > 1.0:
            raise ValueError(f"max_condition must be > 1, got {self.max_condition!r}")
        if not 0.0 <= self.jt_drop_ratio < 1.0:
            raise ValueError(f"jt_drop_ratio must be in [0, 1), got {self.jt_drop_ratio!r}")
        for name in ("max_iterations", "max_jacobians"):
            v = getattr(self, name)
            if (isinstance(v, bool) or not isinstance(v, int | float | np.integer)
                    or not math.isfinite(v) or int(v) != v or v < 1):
                raise ValueError(f"{name} must be a positive integer, got {v!r}")
        for name, top in (("stall_limit", None), ("max_bisections", 10)):
            v = getattr(self, name)
            if (isinstance(v, bool) or not isinstance(v, int | float | np.integer)
                    or not math.isfinite(v) or int(v) != v or v < 0
                    or (top is not None and v > top)):
                bound = f"in [0, {top}]" if top is not None else ">= 0"
                raise ValueError(f"{name} must be an integer {bound}, got {v!r}")
        if self.stability not in STABILITY_CHECKS:
            raise ValueError(f"stability must be one of {', '.join(STABILITY_CHECKS)}, got "
                             f"{self.stability!r}")
        if self.max_radius is not None and not (math.isfinite(self.max_radius)
                                                and self.max_radius > 0):
            raise ValueError(f"max_radius must be positive, got {self.max_radius!r}")
        if not (math.isfinite(self.seed_search) and self.seed_search >= 0):
            raise ValueError(f"seed_search must be >= 0, got {self.seed_search!r}")


def _vec3(name: str, v: ArrayLike | None) -> NDArray[np.float64]:
    if v is None:
        return np.zeros(3)
    a = np.asarray(v, dtype=float).reshape(-1)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be 3 finite numbers, got {v!r}")
    return a + 0.0  # no negative zeros in names


def _default_radius(robot) -> float:
    pos, _, length, _ = robot.base_frames(robot.home_inputs)
    if not np.all(np.isfinite(length)):  # pragma: no cover - lengths are known at home
        length = np.full(len(pos), 1.0)
    lengths = [np.max(length)] + [a.limits[1] for a in robot.design.actuators
                                  if type(a).__name__ == "RodFeed"]
    return float(max(lengths) + np.max(np.hypot(pos[:, 0], pos[:, 1])))


# ---------------------------------------------------------------------------------------------
# one plane
# ---------------------------------------------------------------------------------------------


@dataclass(slots=True)
class _Point:
    """What the wavefront keeps of one visited point."""

    i: int
    j: int
    reason: int
    status: int = -1
    iterations: int = 0
    parent: tuple[int, int] = (0, 0)
    seconds: float = 0.0
    values: dict[str, Any] | None = None
    jacobians: int = 0  # fresh Jacobian evaluations (solver + singularity measures)
    solve_seconds: float = 0.0  # of ``seconds``: the IK solve (the rest: measures, checks)
    solves: int = 0  # Newton solves (1: the direct step; more: bisected)


def _input_bounds(robot) -> list[tuple[float, float]]:
    """The input ranges widened by 1e-12, as Python floats (memoised on the robot)."""
    def build():
        lim = robot.input_limits
        return list(zip((lim[:, 0] - 1e-12).tolist(), (lim[:, 1] + 1e-12).tolist(),
                        strict=True))

    return robot.engine.memo("workspace_input_bounds", build)


def _limits_reason(robot, inputs: NDArray, joint_tilt: NDArray,
                   within_material: Callable[[], bool], limits: tuple[str, ...]) -> str | None:
    """The first limit a converged point violates (``within_material`` is called only if
    the strain limit is checked), or None."""
    if "actuator_range" in limits:
        for x, (lo, hi) in zip(inputs.tolist(), _input_bounds(robot), strict=True):
            if x < lo or x > hi:
                return "actuator_range"
    if "joint_tilt" in limits:
        for rod, tilt in zip(robot.design.rods, joint_tilt, strict=True):
            if rod.tilt_limit is not None and tilt > rod.tilt_limit:
                return "joint_tilt"
    if "strain_limit" in limits and not within_material():
        return "strain_limit"
    return None


def _nanmin(a: NDArray) -> float:
    """``np.nanmin`` of a few numbers (NaN if all are NaN, without the warning)."""
    finite = [x for x in a.tolist() if x == x]
    return min(finite) if finite else math.nan


def _assess(robot, sol, parent: _Point | None, opts: WavefrontOptions,
            handover: bool = False) -> tuple[str, dict, Any]:
    """Stop reason and stored values of a solved point, and the exact linearisation there.

    The values are those of :func:`pcmkit.analysis.sensitivities` at the converged point;
    the third item is the IK solver Jacobian evaluated at the point (factorised, with its
    transition matrices) for the warm starts of the point's neighbours (None if the point
    did not converge or that Jacobian is singular); with ``handover`` a :class:`_Handover`
    of it (with the tangent of the IK solution there) instead.
    """
    if not sol.converged:
        return "not_converged", {}, None
    lin = None
    try:
        if _REFERENCE_PATH or sol.kind != "inverse":
            sing = sensitivities(robot, sol).singularity
            J = None
        else:
            sing, lin = singularity_and_linearization(robot, sol)
            # the exact Jacobian just evaluated (the per-thread scratch of the measures)
            J = _jac._scratch(robot, _jac._constants(robot)).J
            k_min = float(reduced_eigenvalues(J, robot.engine.data)[0])
            Phi = None if lin is None else lin.Phi  # the exact evaluation's segment maps
            if lin is not None and handover and _PREDICT:
                st = sol.state
                lin = _Handover(lin, *_tangent(robot, lin, sol), st.nodes, st.rotation,
                                st.inputs)
    except (ValueError, np.linalg.LinAlgError):
        return "singular_condition", {}, None
    rod_index = np.zeros(robot.n_rods, dtype=np.int8)
    full = None
    if J is None:
        k_min = math.nan  # (the reference path computes K_red only for the full check)
    if opts.stability != "off" and (parent is None or J is None or _full_check(robot, opts)):
        # a seed (or the reference path): the full check decides, the rods with the platform
        # held included (a marginal or undetermined equilibrium is not accepted)
        stab = sol.stability
        full = bool(stab.stable)
        k_min = float(stab.min_eigenvalue)
        rod_index = np.asarray(stab.rod_index, dtype=np.int8)
    elif opts.stability == "fast":
        rod_index = segment_rod_index(robot, sol, _stability_parameters(robot), Phi)
    sv = sing.JT_singular_values
    if sv.shape != (3,):
        sv = np.full(3, np.nan)
        sv[:len(sing.JT_singular_values)] = sing.JT_singular_values[:3]
    # the Solution's arrays are its own (a solve copies the state it starts from): no copies
    values = {
        "inputs": sol.inputs,
        "quaternion": sol.quaternion,
        "parasitic_angle": float(sol.parasitic_angle),
        "tilt": float(sol.tilt),
        "JT_singular_values": sv,
        "JT_condition_number": float(sing.JT_condition_number),
        "ik_condition_number": float(sing.ik_condition_number),
        "ik_min_singular_value": float(sing.ik_min_singular_value),
        "fk_condition_number": float(sing.fk_condition_number),
        "ik_det_sign": int(sing.ik_det_sign),
        "max_strain": _max_strain(robot, sol, opts.limits),
        "joint_tilt": sol.joint_tilt,
        "stiffness_min_eigenvalue": k_min,
        "rod_index": rod_index,
        "_stable": full,
    }
    return _stop_reason(values, parent, opts, lambda: _limits_reason(
        robot, sol.inputs, sol.joint_tilt, lambda: sol.within_material_limits, opts.limits)), \
        values, lin


def _stop_reason(values: dict, parent: _Point | None, opts: WavefrontOptions,
                 limits_reason: Callable[[], str | None]) -> str:
    """The stop reason of a converged point from its values and its parent's (the checks
    after convergence, in their order; ``limits_reason`` is called last)."""
    pv = parent.values if parent is not None else None
    # J_T's smallest singular value, kept with the values (each parent has up to 4 children)
    sv_min = values["_sv_min"] = _nanmin(values["JT_singular_values"])
    if pv is not None and values["ik_det_sign"] != pv["ik_det_sign"]:
        return "singular_det"
    if not values["ik_condition_number"] <= opts.max_condition:
        return "singular_condition"
    if pv is not None and sv_min < opts.jt_drop_ratio * pv["_sv_min"]:
        return "singular_jt"
    # the second variation's index: the rods' own plus K_red's negative eigenvalues
    if opts.stability != "off":
        full = values.get("_stable")
        if full is not None:
            if not full:
                return "unstable"
        elif not values["stiffness_min_eigenvalue"] > 0.0 or np.any(values["rod_index"] != 0):
            return "unstable"
    return limits_reason() or "reachable"


def _max_strain(robot, sol, limits: tuple[str, ...]) -> NDArray[np.float64]:
    """``sol.max_strain``: from the rod states when the strain (and stress) limit is checked
    (they are computed for it anyway), else from the kernel's strains alone (no stresses)."""
    if _REFERENCE_PATH or "strain_limit" in limits:
        return np.array(sol.max_strain, dtype=float)
    lay = robot.engine.data
    st = sol.state
    _, _, length, _ = robot.base_frames(st.inputs)
    N, kp = lay.n_rods, lay.n_segments * lay.n_steps + 1
    strain = np.empty((N, kp))  # (the shapes and curvatures are not kept)
    robot.engine.kernels.rod_shapes(st.nodes, length / lay.n_segments, lay.n_steps, lay.prm,
                           lay.outer_radius, np.empty((N, kp, 13)), strain, np.empty((N, kp, 3)))
    return strain.max(axis=1)


# start each warm solve from a predicted state (see _predicted) instead of the parent's
_PREDICT = True


@dataclass(frozen=True)
class _Handover:
    """What an accepted point hands to its neighbours' warm starts: the exact IK
    linearisation at the point and the tangent of the IK solution manifold there."""

    lin: Any
    #: (nfull, 3) d(step over the full column layout)/d(platform position), SI
    tangent: NDArray[np.float64]
    #: d(base position)/d(input), d(length)/d(input) at the point (for robot_update)
    dpos: NDArray[np.float64]
    dlength: NDArray[np.float64]
    #: the point's converged state (nodes, platform rotation, inputs; not written)
    nodes: NDArray[np.float64]
    R: NDArray[np.float64]
    inputs: NDArray[np.float64]


def _tangent(robot, lin, sol) -> tuple:
    """The tangent dx/dp of the IK solution at a converged point: -A^-1 dg/dp, with A the
    scaled IK solver Jacobian (factorised in ``lin``) and dg/dp the platform-position columns
    of the exact Jacobian just evaluated (the per-thread scratch of the measures). Returned
    over the full column layout in SI (the position rows are the identity), with the base
    frame derivatives at the point."""
    c = _jac._constants(robot)
    J = _jac._scratch(robot, c).J
    Nz = c.Nz
    icol = robot.engine.columns("inverse")
    units = robot.engine.column_units()[icol]
    LU, piv = lin.lu
    T = np.zeros((J.shape[1], 3))
    ds = np.empty(len(icol))
    for a in range(3):
        robot.engine.kernels.lu_solve(LU, piv, -J[:, Nz + a], ds)
        T[icol, a] = ds * units
    for a in range(3):
        T[Nz + a, a] = 1.0
    _, dpos, _, dlength = robot.base_frames(sol.state.inputs)
    return T, dpos, dlength


class _NoDefects:
    """The ``ws`` of :func:`pcmkit.solve._apply` for a predictor step: zero defects (the
    step is the tangent map of the segment chain, not a Newton step)."""

    def __init__(self, robot) -> None:
        lay = robot.engine.data
        self.defects = np.zeros((lay.n_rods, max(lay.n_segments - 1, 0), 12))


def _predicted(robot, parent, h: _Handover, d: NDArray):
    """The start of a warm solve at ``parent``'s position + ``d``: the parent's state moved
    along the tangent of the IK solution (``h.tangent @ d``, interior nodes through the
    parent's segment maps: error O(h^2) where the parent's own state is O(h) off), without
    a linearisation (the solve starts with a fresh Jacobian there) and without solver
    history. A new Solution sharing the parent's other fields.

    Why this start, and a fresh Jacobian there: docs/workspace.md "Warm start".
    """
    zero = robot.engine.memo("workspace_no_defects", lambda: _NoDefects(robot))
    st = _apply(robot, parent.state, h.tangent @ d, 1.0, "inverse", zero, h.dpos, h.dlength,
                h.lin.Phi)
    st.lin = None  # a fresh Jacobian at the start (see _wavefront.plane_wavefront)
    st.prev = NO_HISTORY
    new = object.__new__(Solution)
    new.__dict__.update(parent.__dict__)
    new.__dict__["state"] = st
    return new


# the numba backend solves warm points with the compiled per-point steps
# (pcmkit.analysis._wavefront); False: the reference path (robot.inverse, _assess) for all
_COMPILED = True


class _Compiled:
    """Constants and scratch buffers of the compiled wavefront for one robot and load (see
    :mod:`pcmkit.analysis._wavefront`); :meth:`plane` solves a plane after its seed."""

    def __init__(self, robot, load: LoadCase, opts: WavefrontOptions) -> None:
        from ..engine import kernels as K
        from ..engine import newton_settings
        from ..solve import (
            CHORD_CONTRACTION,
            DEFAULT_STEP_TOL,
            DEFAULT_TOL,
            MAX_ROTATION_STEP,
            STALL_RATIO,
        )
        from . import _wavefront as W

        self.W = W
        self.robot = robot
        lay = self.lay = robot.engine.data
        c = self.c = _jac._constants(robot)
        N, S, n = lay.n_rods, lay.n_segments, robot.n_inputs
        nr = c.nr
        nc = len(c.icol)
        self.cols = robot.engine.columns("inverse")
        self.units_ik = robot.engine.column_units("inverse")
        self.units = robot.engine.column_units()
        self.force = robot.engine.applied_force(np.asarray(load.force, dtype=float))
        self.moment = np.asarray(load.moment, dtype=float)
        self.opts = opts
        self.stresses = "strain_limit" in opts.limits
        self.jt_from_tangent = c.n_principal == 3 and n == 3
        kp = S * lay.n_steps + 1
        e = np.empty
        self.zero_defects = np.zeros((N, max(S - 1, 0), 12))
        self.full, self.dbase, self.dlen = e(nr + n), e((N, 3)), e(N)
        self.Js, self.scalars = e((nr, nr + n)), e(W.N_SCALARS)
        # the kernels' constant and scratch arguments, in their order (one tuple each: the
        # per-point Python is mostly argument passing)
        self.ps_const = (lay.rod_input, lay.Bm, lay.nz, lay.z_off, lay.Ls, self.zero_defects)
        self.ps_scratch = (self.full, self.dbase, self.dlen)
        settings = newton_settings(DEFAULT_TOL, DEFAULT_STEP_TOL, opts.max_iterations,
                                   opts.max_jacobians, opts.stall_limit, STALL_RATIO,
                                   CHORD_CONTRACTION, MAX_ROTATION_STEP)
        self.ns_const = (1, self.cols, self.units_ik, lay, self.force, self.moment, settings)
        self.pm_const = (
            lay, self.force, self.moment, self.units, c.icol, c.u_fk, c.u_pose, c.n_principal,
            self.stresses, self.jt_from_tangent, _stability_parameters(robot),
            opts.stability == "fast")
        self.pm_scratch = (
            e((nr, nr + n)), e((nr, nr)), np.zeros(nr, dtype=np.int64), e((6, n + 6)),
            e((n, c.n_principal)), e((6, 6)), e((4, n)), e((3, 3)), self.Js, e((N, kp, 13)),
            e((N, kp)), e((N, kp, 3)), e((N, kp)), e(nr), e((N, max(S - 1, 0), 12)),
            e((N, 13)), e(K.sv_work_size(nr, nr)), e(nc), e(nr), self.scalars)
        self.icol = c.icol
        self.codes = np.array([_CODE[r] for r in (
            "reachable", "not_converged", "singular_det", "singular_condition",
            "singular_jt", "actuator_range", "joint_tilt", "strain_limit", "grid_limit")]
            + [_STATUS["converged"], _STATUS["continuation_failed"], _CODE["unstable"]],
            dtype=np.int64)
        assert len(self.codes) == W.N_CODES
        self.checks = np.array([name in opts.limits for name in LIMITS]
                               + [opts.stability == "fast"], dtype=np.int64)
        bounds = np.array(_input_bounds(robot), dtype=float).reshape(n, 2)
        self.input_lo, self.input_hi = bounds[:, 0].copy(), bounds[:, 1].copy()
        self.tilt_limit = np.array([np.inf if rod.tilt_limit is None else rod.tilt_limit
                                    for rod in robot.design.rods], dtype=float)

    def plane(self, seed: _Point, hand: _Handover, z: float, r2: float
              ) -> tuple[dict[str, NDArray], Callable[[int, int], bool]]:
        """The wavefront of the plane at height ``z`` from its accepted ``seed`` (with its
        hand-over) in compiled code (:func:`pcmkit.analysis._wavefront.plane_wavefront`, called
        for every ``_BUDGET`` points): the rows :func:`solve_plane` returns, the seed's
        first, and whether a grid point was visited."""
        W = self.W
        opts, lay, robot = self.opts, self.lay, self.robot
        h = opts.step
        G = int(math.sqrt(r2) / h) + 2
        G = max(G, abs(seed.i) + 2, abs(seed.j) + 2)
        M = (2 * G + 1) ** 2
        out = {}
        for k, v in _pack(robot, [seed]).items():  # row 0 the seed's, then "no value"
            fill = -1 if k == "solver_status" else (
                np.nan if v.dtype.kind == "f" and k not in ("seconds", "solve_seconds")
                else 0)
            out[k] = np.full((M, *v.shape[1:]), fill, dtype=v.dtype)
            out[k][0] = v[0]
        seen = np.full((2 * G + 1, 2 * G + 1), -1, dtype=np.int64)
        seen[seed.i + G, seed.j + G] = 0
        # the hand-over slots (the seed's in slot 0), enlarged when the kernel asks
        slots = []
        for a in (hand.nodes, hand.R, hand.inputs, hand.tangent, hand.dpos, hand.dlength,
                  hand.lin.Phi):
            slots.append(np.empty((_SLOTS, *a.shape)))
            slots[-1][0] = a
        free = np.zeros(_SLOTS, dtype=np.int64)  # the stack of free slots (0 is taken)
        free[:_SLOTS - 1] = np.arange(_SLOTS - 1, 0, -1)
        slot = np.zeros(M, dtype=np.int64)
        queue = np.zeros(M, dtype=np.int64)
        ctr = np.array([0, 1, 1, _SLOTS - 1, 0], dtype=np.int64)
        fixed = (float(z), float(h), float(r2), G, seen, _CLOCK, self.codes, self.checks,
                 float(opts.max_condition), float(opts.jt_drop_ratio), self.input_lo,
                 self.input_hi, self.tilt_limit, lay.strain_limit, lay.stress_limit,
                 self.icol, int(opts.max_bisections))
        rest = (self.ps_const, self.ps_scratch, self.ns_const, self.pm_const,
                self.pm_scratch, *(out[k] for k in _ROW_FIELDS))
        while True:  # a Ctrl-C is handled between two calls
            status = W.plane_wavefront(*fixed, *slots, free, slot, queue, ctr, _BUDGET,
                                       *rest)
            if status == W.PW_DONE:
                break
            if status == W.PW_NEED_SLOTS:  # twice as many; the new ones are free
                c = len(slots[0])
                slots = [np.concatenate([a, np.empty_like(a)]) for a in slots]
                free = np.zeros(2 * c, dtype=np.int64)  # it was empty
                free[:c] = np.arange(2 * c - 1, c - 1, -1)
                ctr[W.CTR_NFREE] = c
        count = int(ctr[W.CTR_COUNT])
        rows = {k: v[:count].copy() for k, v in out.items()}

        def visited(i: int, j: int) -> bool:
            return abs(i) <= G and abs(j) <= G and seen[i + G, j + G] >= 0

        return rows, visited


# plane_wavefront's output arguments, in order
_ROW_FIELDS = (
    "i", "j", "stop_reason", "solver_status", "iterations", "parent_di", "parent_dj",
    "seconds", "solve_seconds", "jacobians", "inputs", "quaternion", "parasitic_angle", "tilt",
    "JT_singular_values", "JT_condition_number", "ik_condition_number",
    "ik_min_singular_value", "fk_condition_number", "ik_det_sign", "max_strain", "joint_tilt",
    "stiffness_min_eigenvalue", "rod_index", "solves")
# the clock of the compiled plane's per-point times (time.perf_counter's on Linux)
_CLOCK = getattr(time, "CLOCK_MONOTONIC", None)
# hand-over slots at the start of a compiled plane (doubled when the front needs more)
_SLOTS = 16
# points per compiled call (~0.1 s): a Ctrl-C waits at most that long
_BUDGET = 256


def _with_linearization(sol, lin):
    """``sol`` as the warm start of its neighbours: its stored linearisation replaced by
    ``lin`` (exact at ``sol``; kept as it is if None), without the solver's history.

    A new Solution sharing ``sol``'s arrays (nothing of it is written in place: a solve
    copies the state it starts from); ``sol`` itself is left as it is.
    """
    if _REFERENCE_PATH or sol.state is None:
        return sol
    st = sol.state
    # no solver history: a predicted start with a fallback solve costs more than it saves
    # here, the failing points pay twice (docs/workspace.md "What does not pay")
    state = SolverState(st.nodes, st.position, st.rotation, st.inputs, st.layout_key,
                        st.lin if lin is None else lin, NO_HISTORY)
    new = object.__new__(Solution)  # dataclasses.replace without its per-field overhead
    new.__dict__.update(sol.__dict__)
    new.__dict__["state"] = state
    return new


def _orientation(robot, opts: WavefrontOptions):
    if robot.design.principal == "pose":
        q = opts.orientation or robot.design.home_orientation or (1.0, 0.0, 0.0, 0.0)
        return np.asarray(q, dtype=float)
    if opts.orientation is not None:
        raise ValueError(f"orientation: design {robot.name!r} controls the position only; "
                         "its orientation is parasitic (solved for), do not give one")
    return None


def _cold_solve(robot, position: Sequence[float], load: LoadCase, orientation):
    """IK of a seed point without a neighbour: the load along gravity first, then the rest.

    The flexible robots carry a lateral load far better once the rods are in tension, and
    a continuation that raises a lateral load on slack rods leaves the main branch early.
    """
    force = np.asarray(load.force, dtype=float)
    moment = np.asarray(load.moment, dtype=float)
    kw: dict[str, Any] = {"enforce_limits": False}
    if orientation is not None:
        kw["orientation"] = orientation
    g = np.asarray(robot.design.gravity, dtype=float)
    axis = g / np.linalg.norm(g) if np.any(g) else np.array([0.0, 0.0, 1.0])
    vertical = (force @ axis) * axis
    staged = np.any(np.abs(force - vertical) > 0) or np.any(moment != 0)
    if staged:
        first = robot.inverse(position, force=vertical, **kw)
        if first.converged:
            sol = robot.inverse(position, force=force, moment=moment, guess=first, **kw)
            if sol.converged:
                return sol
    return robot.inverse(position, force=force, moment=moment, **kw)


def _bisected(robot, direct, parent, h: _Handover, d: NDArray, origin: tuple, target: tuple,
              max_bisections: int, warm_kw: dict) -> tuple[Any, int, int, int]:
    """A warm step by ``d`` from ``parent`` (at ``origin``) whose direct solve failed, in
    halves (as ``pcmkit.analysis._wavefront._bisected_solve``, the same arithmetic): from the
    last converged sub-step a fraction of ``d`` further, started along the parent's
    tangent, the fraction halved after a failure down to 2^-max_bisections; the last
    sub-step lands exactly on ``target``. Returns the last solution and the iterations,
    fresh Jacobians and solves before it (the failed ``direct`` one's included)."""
    t, frac, smallest = 0.0, 0.5, 0.5 ** max_bisections
    base = parent
    iterations = jacobians = solves = 0
    sol = direct
    while frac >= smallest:
        tn = t + frac
        start = _predicted(robot, base, h, d * frac)
        position = (list(target) if tn >= 1.0
                    else [origin[0] + tn * d[0], origin[1] + tn * d[1]]) + [origin[2]]
        if sol is not None:
            iterations += int(sol.iterations)
            jacobians += int(sol.jacobian_evaluations)
            solves += 1
        sol = robot.inverse(position, guess=start, **warm_kw)
        if sol.converged:
            if tn >= 1.0:
                break
            t, base = tn, sol
        else:
            frac *= 0.5
    return sol, iterations, jacobians, solves


def _full_check(robot, opts: WavefrontOptions) -> bool:
    """Whether every point gets the full stability check: asked for, or a rod has a
    clamped tip with a free base twist (the segment-grid check does not handle it)."""
    lay = robot.engine.data
    return opts.stability == "full" or (
        opts.stability == "fast" and bool(np.any(lay.reduced.astype(bool)
                                                 & (lay.joint == CLAMPED))))


def _stability_parameters(robot) -> NDArray[np.float64]:
    """The rods' kernel parameters for the stability check (read-only; memoised)."""
    def build():
        prm = np.array([stability_parameters(p) for p in robot.engine.data.prm])
        prm.setflags(write=False)
        return prm

    return robot.engine.memo("workspace_stability_prm", build)


def loaded_home(robot, load: LoadCase):
    """The forward kinematics at the home inputs under ``load``: where the loaded robot
    rests before it moves (the robust cold path: vertical load first, past folds; its
    ``stable`` says whether it is an energy minimum). Memoised per robot and load.

    Examples
    --------
    >>> import pcmkit
    >>> robot = pcmkit.load_design("keops-delta")
    >>> sol = loaded_home(robot, LoadCase.from_wrench([0, 0, 50]))
    >>> sol.converged, sol.stable, round(float(sol.position[2]), 3)
    (True, True, 0.464)
    """
    memo = robot.engine.memo("workspace_loaded_home", dict)
    key = (tuple(float(v) for v in load.force), tuple(float(v) for v in load.moment))
    sol = memo.get(key)
    if sol is None:
        sol = memo[key] = robot.forward(robot.home_inputs, force=load.force,
                                        moment=load.moment)
    return sol


def _from_loaded_home(robot, position: Sequence[float], load: LoadCase, orientation):
    """IK of a seed point by continuation from the loaded home pose (:func:`loaded_home`)
    in the platform pose: the load is already carried, so the path does not cross the
    folds a load ramp at the seed point meets."""
    home = loaded_home(robot, load)
    if not (home.converged and home.stable):
        return home  # not converged, or no minimum: not a seed
    kw: dict[str, Any] = {"enforce_limits": False}
    if orientation is not None:
        kw["orientation"] = orientation
    return robot.inverse(position, force=load.force, moment=load.moment, guess=home, **kw)


def _seeds(robot, z: float, load: LoadCase, opts: WavefrontOptions, r2: float):
    """The seeds a plane tries, in order, with how each is solved: the centre by a load
    ramp there (the paper's rule); then, by continuation from the loaded home pose, the
    centre and the grid node under the loaded home pose; then the rays of ``seed_search``
    (load ramps). Yields (i, j, solve)."""
    yield 0, 0, _cold_solve
    home = loaded_home(robot, load)
    if home.converged and home.stable:
        yield 0, 0, _from_loaded_home
        h = opts.step
        i, j = int(round(home.position[0] / h)), int(round(home.position[1] / h))
        if (i, j) != (0, 0) and (i * h) ** 2 + (j * h) ** 2 <= r2:
            yield i, j, _from_loaded_home
    for i, j in _seed_candidates(opts)[1:]:
        yield i, j, _cold_solve


def _seed_candidates(opts: WavefrontOptions) -> list[tuple[int, int]]:
    """Grid points to try as the seed, centre first, then 8 rays (deterministic order)."""
    h = opts.step
    out = [(0, 0)]
    spacing = max(h, 0.02)
    k = 1
    while k * spacing <= opts.seed_search * (1 + 1e-9):
        r = k * spacing
        for n in range(8):
            a = n * math.pi / 4
            ij = (int(round(r * math.cos(a) / h)), int(round(r * math.sin(a) / h)))
            if ij not in out:
                out.append(ij)
        k += 1
    return out


def solve_plane(robot, z: float, load: LoadCase, opts: WavefrontOptions) -> dict[str, NDArray]:
    """Run the wavefront in one plane of constant platform height ``z``.

    Parameters
    ----------
    robot : pcmkit.Robot
    z : float
        Platform height, m (the design's frame: z down for the Delta designs).
    load : LoadCase
    opts : WavefrontOptions

    Returns
    -------
    dict of numpy arrays
        One row per visited point, in visiting order: ``i, j`` (grid indices, x = i step,
        y = j step), ``stop_reason``, ``solver_status``, ``iterations``, ``parent_di,
        parent_dj`` (offset of the parent, 0 for the centre), ``seconds`` (time spent on
        the point), ``solve_seconds`` (of which the IK solve), ``jacobians`` (fresh
        Jacobian evaluations: the solver's plus one for the singularity measures), and the
        solution values (NaN where the IK did not converge).

    Examples
    --------
    >>> import pcmkit
    >>> robot = pcmkit.load_design("keops-delta")
    >>> opts = WavefrontOptions(0.04, max_radius=0.05)
    >>> plane = solve_plane(robot, 0.46, LoadCase("no_load"), opts)
    >>> [STOP_REASONS[k] for k in plane["stop_reason"]][:2]
    ['reachable', 'reachable']
    """
    h = opts.step
    radius = opts.max_radius if opts.max_radius is not None else _default_radius(robot)
    orientation = _orientation(robot, opts)
    force = np.asarray(load.force, dtype=float)
    moment = np.asarray(load.moment, dtype=float)
    points: list[_Point] = []
    seen: dict[tuple[int, int], _Point] = {}
    front: dict[tuple[int, int], Any] = {}   # accepted points whose neighbours are pending
    queue: deque[tuple[int, int]] = deque()

    warm_kw: dict[str, Any] = {"force": force, "moment": moment, "enforce_limits": False,
                               "max_iterations": opts.max_iterations,
                               "max_jacobians": int(opts.max_jacobians),
                               "stall_limit": int(opts.stall_limit) or None,
                               "max_continuation_steps": 0}
    if orientation is not None:
        warm_kw["orientation"] = orientation
    inverse = robot.inverse
    clock = time.perf_counter
    compiled = (_Compiled(robot, load, opts) if _COMPILED and _PREDICT and not _REFERENCE_PATH
                and robot.backend == "numba" and _CLOCK is not None
                and not _full_check(robot, opts) else None)
    r2 = radius * radius * (1 + 1e-12)

    def visit(i: int, j: int, parent: _Point | None, guess, handover=None,
              seed=_cold_solve) -> bool:
        x, y = i * h, j * h
        offset = (0, 0) if parent is None else (parent.i - i, parent.j - j)
        if x * x + y * y > r2:
            pt = _Point(i, j, _GRID_LIMIT, parent=offset)
            points.append(pt)
            seen[(i, j)] = pt
            return False
        t0 = clock()
        iterations = jacobians = solves = 0
        if guess is None:
            sol = seed(robot, [x, y, z], load, orientation)
        else:
            base = guess
            if handover is not None:
                d = np.array([(i - parent.i) * h, (j - parent.j) * h, 0.0])
                guess = _predicted(robot, base, handover, d)
            sol = inverse([x, y, z], guess=guess, **warm_kw)
            if not sol.converged and handover is not None and opts.max_bisections > 0:
                sol, iterations, jacobians, solves = _bisected(
                    robot, sol, base, handover, d, (parent.i * h, parent.j * h, z), (x, y),
                    opts.max_bisections, warm_kw)
        t1 = clock()
        reason, values, lin = _assess(robot, sol, parent, opts, handover=True)
        handover = None
        if isinstance(lin, _Handover):
            handover, lin = lin, lin.lin
        pt = _Point(i, j, _CODE[reason], _STATUS.get(sol.status, _OTHER),
                    iterations + int(sol.iterations), offset, clock() - t0, values or None,
                    jacobians + int(sol.jacobian_evaluations) + (1 if values else 0), t1 - t0,
                    solves + 1)
        if reason == "reachable":
            front[(i, j)] = (_with_linearization(sol, lin), handover)
            queue.append((i, j))
        elif parent is None:  # a failed seed: kept aside, the wavefront may still reach it
            if not any(p.i == i and p.j == j for p in failed_seeds):
                failed_seeds.append(pt)
            return False
        points.append(pt)
        seen[(i, j)] = pt
        return reason == "reachable"

    failed_seeds: list[_Point] = []
    for i, j, how in _seeds(robot, z, load, opts, r2):
        if visit(i, j, None, None, seed=how):
            break
    if compiled is not None and queue and front[queue[0]][1] is not None:
        # the rest of the plane in one compiled call
        seed = points[0]
        rows, visited = compiled.plane(seed, front[queue[0]][1], z, r2)
        rest = [pt for pt in failed_seeds if not visited(pt.i, pt.j)]
        if rest:
            more = _pack(robot, rest)
            rows = {k: np.concatenate([v, more[k]]) for k, v in rows.items()}
        return rows
    while queue:
        key = queue.popleft()
        parent = seen[key]
        guess, handover = front.pop(key)
        for di, dj in _NEIGHBOURS:
            nb = (key[0] + di, key[1] + dj)
            if nb not in seen:
                visit(nb[0], nb[1], parent, guess, handover)
    for pt in failed_seeds:
        if (pt.i, pt.j) not in seen:
            points.append(pt)
            seen[(pt.i, pt.j)] = pt
    return _pack(robot, points)


def _pack(robot, points: Sequence[_Point]) -> dict[str, NDArray]:
    n, m, nrod = len(points), robot.n_inputs, robot.n_rods
    out: dict[str, NDArray] = {
        "i": np.array([p.i for p in points], dtype=np.int32),
        "j": np.array([p.j for p in points], dtype=np.int32),
        "stop_reason": np.array([p.reason for p in points], dtype=np.int8),
        "solver_status": np.array([p.status for p in points], dtype=np.int8),
        "iterations": np.array([p.iterations for p in points], dtype=np.int16),
        "parent_di": np.array([p.parent[0] for p in points], dtype=np.int8),
        "parent_dj": np.array([p.parent[1] for p in points], dtype=np.int8),
        "seconds": np.array([p.seconds for p in points], dtype=float),
        "jacobians": np.array([p.jacobians for p in points], dtype=np.int16),
        "solve_seconds": np.array([p.solve_seconds for p in points], dtype=float),
        "solves": np.array([p.solves for p in points], dtype=np.int16),
    }
    for name, shape in _value_shapes(m, nrod).items():
        dtype = np.int8 if name in _SIGNS else float
        fill = 0 if dtype is np.int8 else np.nan
        arr = np.full((n, *shape), fill, dtype=dtype)
        for k, p in enumerate(points):
            if p.values is not None:
                arr[k] = p.values[name]
        out[name] = arr
    return out


def _value_shapes(m: int, nrod: int) -> dict[str, tuple[int, ...]]:
    return {
        "inputs": (m,), "quaternion": (4,), "parasitic_angle": (), "tilt": (),
        "JT_singular_values": (3,), "JT_condition_number": (), "ik_condition_number": (),
        "ik_min_singular_value": (), "fk_condition_number": (), "ik_det_sign": (),
        "max_strain": (nrod,), "joint_tilt": (nrod,), "stiffness_min_eigenvalue": (),
        "rod_index": (nrod,),
    }


# the integer values; the others are floats
_SIGNS = frozenset({"ik_det_sign", "rod_index"})


# ---------------------------------------------------------------------------------------------
# the height range
# ---------------------------------------------------------------------------------------------


def plane_heights(robot, step: float, loads: Iterable[LoadCase] = (LoadCase("no_load"),),
                  opts: WavefrontOptions | None = None, max_planes: int = 400,
                  count: int | None = None) -> dict[str, NDArray]:
    """Plane heights of each load case: the vertical line where its wavefront starts.

    The line is the axis x = y = 0 if its point at the home height is accepted (a load ramp
    there, the paper's rule), else the vertical through the loaded home pose (the forward
    kinematics at the home inputs under the load, :func:`loaded_home`; its point at the
    lattice height nearest to it solved by continuation from there), the seed the planes
    then use (:func:`solve_plane`). It is walked up and down in steps of ``step``
    (warm-started, with the wavefront's checks, including the design's limits in
    ``opts.limits`` and the stability check) until a point fails. The heights are on one
    lattice, home_z + k step (k integer).

    Parameters
    ----------
    robot : pcmkit.Robot
    step : float
        Spacing of the planes, m.
    loads : iterable of LoadCase
    opts : WavefrontOptions, optional
        Checks and iteration cap (default: ``WavefrontOptions(min(step, 0.05))``).
    max_planes : int
        Safety bound on the walk in each direction.
    count : int, optional
        Instead of walking, ``count`` heights centred on the start of each case's line.

    Returns
    -------
    dict
        Load case name -> (K,) heights, ascending (empty if no start is accepted).

    Examples
    --------
    >>> import pcmkit
    >>> robot = pcmkit.load_design("keops-delta")
    >>> opts = WavefrontOptions(0.01, limits=("actuator_range",))  # the paper's figures'
    >>> zs = plane_heights(robot, 0.05, [LoadCase("no_load"), LoadCase("Fy10", (0, 10, 0))],
    ...                    opts, count=1)
    >>> [round(float(z), 3) for z in zs["no_load"]], [round(float(z), 3) for z in zs["Fy10"]]
    ([0.46], [0.01])
    """
    if not (math.isfinite(step) and step > 0):
        raise ValueError(f"step must be positive, got {step!r}")
    if count is not None and (isinstance(count, bool) or not isinstance(count, int | np.integer)
                              or count < 1):
        raise ValueError(f"count must be a positive integer, got {count!r}")
    opts = opts or WavefrontOptions(min(step, 0.05))
    orientation = _orientation(robot, opts)
    z0 = float(robot.home_solution().position[2])
    out: dict[str, NDArray] = {}
    for load in loads:
        ks = _line_walk(robot, load, opts, orientation, step, z0, max_planes, count)
        out[load.name] = (z0 + np.arange(min(ks), max(ks) + 1) * step if ks
                          else np.zeros(0))
    return out


def _line_walk(robot, load: LoadCase, opts: WavefrontOptions, orientation, step: float,
               z0: float, max_planes: int, count: int | None) -> list[int]:
    """The lattice indices k (heights z0 + k step) of one load case's line (see
    :func:`plane_heights`)."""
    x = y = 0.0
    k0 = 0
    start = _cold_solve(robot, [0.0, 0.0, z0], load, orientation)
    reason, values, lin = _assess(robot, start, None, opts)
    if reason != "reachable":
        home = loaded_home(robot, load)
        if not (home.converged and home.stable):
            return []
        h = opts.step
        x, y = round(home.position[0] / h) * h, round(home.position[1] / h) * h
        k0 = int(round((home.position[2] - z0) / step))
        start = _from_loaded_home(robot, [x, y, z0 + k0 * step], load, orientation)
        reason, values, lin = _assess(robot, start, None, opts)
        if reason != "reachable":
            return []
    if count is not None:
        return list(range(k0 - (count - 1) // 2, k0 - (count - 1) // 2 + count))
    kw: dict[str, Any] = {"force": load.force, "moment": load.moment,
                          "enforce_limits": False, "max_iterations": opts.max_iterations}
    if orientation is not None:
        kw["orientation"] = orientation
    ks = [k0]
    for sign in (1, -1):
        prev, pv = _with_linearization(start, lin), _Point(0, 0, 0, values=values)
        for k in range(1, max_planes + 1):
            sol = robot.inverse([x, y, z0 + (k0 + sign * k) * step], guess=prev, **kw)
            reason, values_k, lin_k = _assess(robot, sol, pv, opts)
            if reason != "reachable":
                break
            ks.append(k0 + sign * k)
            prev, pv = _with_linearization(sol, lin_k), _Point(0, 0, 0, values=values_k)
    return ks


def axis_range(robot, step: float, loads: Iterable[LoadCase] = (LoadCase("no_load"),),
               opts: WavefrontOptions | None = None, max_planes: int = 400) -> NDArray:
    """Plane heights covering every load case's line (the union of :func:`plane_heights`).

    Parameters
    ----------
    robot : pcmkit.Robot
    step : float
        Spacing of the planes, m.
    loads : iterable of LoadCase
    opts : WavefrontOptions, optional
    max_planes : int
        Safety bound on the walk in each direction.

    Returns
    -------
    (K,) numpy array of z, ascending (empty if no line is reachable).

    Examples
    --------
    >>> import pcmkit
    >>> z = axis_range(pcmkit.load_design("keops-delta"), 0.05)
    >>> bool(z.min() < 0.46 < z.max())
    True
    """
    per_case = plane_heights(robot, step, loads, opts, max_planes)
    zs = [z for z in per_case.values() if len(z)]
    if not zs:
        return np.zeros(0)
    z0 = float(robot.home_solution().position[2])
    ks = np.rint((np.concatenate(zs) - z0) / step).astype(int)
    return z0 + np.arange(ks.min(), ks.max() + 1) * step


# ---------------------------------------------------------------------------------------------
# all planes, in parallel, with a store
# ---------------------------------------------------------------------------------------------

_WORKER: dict[str, Any] = {}


def _init_worker(design, backend: str) -> None:
    from ..robot import Robot

    _WORKER["robot"] = Robot(design, backend=backend)


def _run_task(task: tuple[str, float, LoadCase, WavefrontOptions]) -> tuple[str, dict]:
    key, z, load, opts = task
    return key, solve_plane(_WORKER["robot"], z, load, opts)


def _pool_context():
    """Fork when this process runs a single thread (then nothing can hold a lock across the
    fork, and the workers start at once with the kernels loaded); otherwise forkserver (or
    spawn where there is none): a new interpreter imports pcmkit first (docs/workspace.md
    "Parallel runs, resume")."""
    import multiprocessing as mp

    methods = mp.get_all_start_methods()
    if "fork" in methods and _single_threaded():
        return mp.get_context("fork")
    return mp.get_context("forkserver" if "forkserver" in methods else "spawn")


# OS threads that may run at a fork: jemalloc's purging thread (pyarrow's allocator, started
# by importing pandas or xarray) takes all of jemalloc's locks in its own fork handlers
_FORK_SAFE_THREADS = frozenset({"jemalloc_bg_thd"})


def _single_threaded() -> bool:
    """True if this process runs one OS thread (Linux: /proc/self/task) apart from
    _FORK_SAFE_THREADS; False if it runs more (OpenBLAS's idle worker threads count) or that
    cannot be told."""
    import threading

    if threading.active_count() != 1:
        return False
    try:
        tasks = os.listdir("/proc/self/task")
        others = 0
        for t in tasks:
            with open(f"/proc/self/task/{t}/comm") as f:
                if f.read().strip() not in _FORK_SAFE_THREADS:
                    others += 1
        return others == 1
    except OSError:
        return False


def _manifest(robot, z: NDArray, cases: Sequence[LoadCase], opts: WavefrontOptions,
              computed: NDArray | None = None) -> dict:
    from .. import __version__
    from ..design import design_to_toml

    toml = design_to_toml(robot.design)
    return {
        "kind": "pcmkit workspace planes",
        "pcmkit_version": __version__,
        "design": robot.name,
        "design_sha256": hashlib.sha256(toml.encode()).hexdigest(),
        "backend": robot.backend,
        "z": [float(v) for v in z],
        "load_cases": [asdict(c) for c in cases],
        "options": asdict(opts),
        **({} if computed is None or computed.all() else
           {"planes_per_case": computed.astype(int).tolist()}),
    }


def _task_key(c: int, k: int) -> str:
    return f"case{c:02d}_plane{k:04d}"


def workspace_map(robot, z: ArrayLike, step: float, force: ArrayLike | None = None,
              moment: ArrayLike | None = None, *, load_cases: Sequence[LoadCase] | None = None,
              max_parasitic: float = math.radians(10.0), limits: Sequence[str] = LIMITS,
              max_condition: float = 1e12, jt_drop_ratio: float = 0.5,
              max_iterations: int = 12, max_jacobians: int = 8, stall_limit: int = 2,
              max_radius: float | None = None,
              orientation: ArrayLike | None = None, seed_search: float = 0.0,
              stability: str = "fast", max_bisections: int = 2,
              jobs: int | None = 1,
              store: str | os.PathLike | None = None, fresh: bool = False,
              progress: Callable[[int, int], None] | None = None,
              stats: dict | None = None) -> Any:
    """Workspace map of a robot: the wavefront in every plane, as an xarray Dataset.

    Parameters
    ----------
    robot : pcmkit.Robot
    z : array_like
        Plane heights, m (see :func:`axis_range` to find them by solving).
    step : float
        Grid spacing in x and y, m (<= 0.05).
    force, moment : (3,) array_like, optional
        One external wrench at the platform reference point (N, N m); default none.
    load_cases : sequence of LoadCase, optional
        Several wrenches instead (e.g. :data:`PAPER_LOAD_CASES`); the Dataset then has a
        ``load_case`` dimension.
    max_parasitic : float
        Parasitic-angle limit, rad (flag only).
    limits, max_condition, jt_drop_ratio, max_iterations, max_jacobians, stall_limit, \
    max_radius, \
    orientation, seed_search, stability, max_bisections
        See :class:`WavefrontOptions`.
    jobs : int or None
        Worker processes (None: all cores; 1: in this process).
    store : path-like, optional
        Directory for the finished planes (resume); kept after the run.
    fresh : bool
        Discard what ``store`` holds instead of resuming from it.
    progress : callable(done, total), optional
        Called after every finished plane.
    stats : dict, optional
        Filled with run statistics: points, failed points, seconds on all / failed points
        and in the IK solves, fresh Jacobian evaluations (all / on failed points), mean
        Newton iterations, wall time, planes computed and planes resumed.

    Returns
    -------
    xarray.Dataset
        Dimensions ``z, y, x`` (plus ``load_case`` with ``load_cases``, and ``input``,
        ``rod``, ``quaternion_component``, ``singular_value`` for vector quantities); NaN
        outside the reachable set. See ``docs/workspace.md`` for every variable.

    Examples
    --------
    >>> import pcmkit
    >>> robot = pcmkit.load_design("keops-delta")
    >>> ds = workspace_map(robot, [0.44, 0.46], 0.04, force=[0, 0, 10], max_radius=0.05)
    >>> ds["reachable"].dims, int(ds["reachable"].sum())
    (('z', 'y', 'x'), 10)
    """
    opts = WavefrontOptions(
        step=float(step), max_parasitic=float(max_parasitic), limits=tuple(limits),
        max_condition=float(max_condition), jt_drop_ratio=float(jt_drop_ratio),
        max_iterations=int(max_iterations), max_jacobians=int(max_jacobians),
        stall_limit=stall_limit,
        max_radius=None if max_radius is None else float(max_radius),
        orientation=None if orientation is None else tuple(float(v) for v in
                                                           np.asarray(orientation).ravel()),
        seed_search=float(seed_search), stability=stability, max_bisections=max_bisections,
    )
    _orientation(robot, opts)
    per_case = None
    if isinstance(z, Mapping):
        if load_cases is None:
            raise ValueError("z: heights per load case need load_cases")
        per_case = {str(k): np.asarray(v, dtype=float).reshape(-1) for k, v in z.items()}
        zs = np.concatenate(list(per_case.values())) if per_case else np.zeros(0)
        zs = np.unique(zs)
    else:
        zs = np.asarray(z, dtype=float).reshape(-1)
        if len(np.unique(zs)) != zs.size:
            raise ValueError("z: plane heights must be distinct")
    if zs.size == 0 or not np.all(np.isfinite(zs)):
        raise ValueError(f"z must be one or more finite heights, got {z!r}")
    zs = np.sort(zs)
    single = load_cases is None
    if single:
        cases: list[LoadCase] = [LoadCase.from_wrench(force, moment)]
    else:
        if force is not None or moment is not None:
            raise ValueError("force: give either force/moment or load_cases, not both")
        cases = list(load_cases)
        if not cases:
            raise ValueError("load_cases must not be empty")
        names = [c.name for c in cases]
        if len(set(names)) != len(names):
            raise ValueError("load_cases: names must be distinct")
        if per_case is not None and set(per_case) != set(names):
            raise ValueError(f"z: heights per load case must name the load cases "
                             f"({', '.join(names)}), got {', '.join(per_case)}")
    computed = np.ones((len(cases), len(zs)), dtype=bool)
    if per_case is not None:
        for c, case in enumerate(cases):
            computed[c] = np.isin(zs, per_case[case.name])
    tasks = [(_task_key(c, k), float(zk), case, opts)
             for c, case in enumerate(cases) for k, zk in enumerate(zs) if computed[c, k]]
    planes: dict[str, dict] = {}
    st = None
    if store is not None:
        from ..io.results import PlaneStore

        st = PlaneStore(store, _manifest(robot, zs, cases, opts, computed), fresh=fresh)
        planes.update(st.read_valid())  # a damaged plane file is solved again
    resumed = len(planes)
    todo = [t for t in tasks if t[0] not in planes]
    # middle planes first: they are the largest, so the last ones to finish are small and
    # the lanes end together (the result does not depend on the order)
    mid = 0.5 * (zs[0] + zs[-1])
    todo.sort(key=lambda t: abs(t[1] - mid))
    total = len(tasks)
    t_wall = time.perf_counter()

    def finished(key: str, plane: dict) -> None:
        planes[key] = plane
        if st is not None:
            st.write(key, plane)
        if progress is not None:
            progress(len(planes), total)

    if progress is not None and resumed:
        progress(len(planes), total)
    njobs = (os.cpu_count() or 1) if jobs is None else max(1, int(jobs))
    njobs = min(njobs, len(todo))
    if njobs <= 1:
        for key, zk, case, o in todo:
            finished(key, solve_plane(robot, zk, case, o))
    else:
        _run_parallel(robot, todo, njobs, finished)
    wall = time.perf_counter() - t_wall
    if stats is not None:
        stats.update(_run_stats(planes, [t[0] for t in todo], wall, resumed))
    empty = _pack(robot, [])
    ds = _assemble(robot, zs, cases, opts,
                   [[planes[_task_key(c, k)] if computed[c, k] else empty
                     for k in range(len(zs))] for c in range(len(cases))], single, computed)
    return ds


def _run_parallel(robot, todo: Sequence[tuple], njobs: int,
                  finished: Callable[[str, dict], None]) -> None:
    """Solve the tasks in ``njobs`` lanes: ``njobs - 1`` worker processes and this process.

    This process already has the kernels loaded, so it solves planes from the first moment
    while the workers start (a new process imports pcmkit and loads the compiled kernels
    first: docs/workspace.md "Parallel runs, resume"). Tasks are handed out one at a
    time from the given order to whichever lane is free; ``finished`` is called here, in
    this process's main thread, for every plane (any lane), so the store is written from
    one place only. A worker's exception is raised here after the pool is stopped.
    """
    import queue
    import threading

    pending = deque(todo)
    lock = threading.Lock()
    done: queue.SimpleQueue = queue.SimpleQueue()

    def take():
        with lock:
            return pending.popleft() if pending else None

    ctx = _pool_context()
    saved = {v: os.environ.get(v) for v in _THREAD_VARS}
    os.environ.update({v: "1" for v in _THREAD_VARS})
    try:
        pool = ctx.Pool(njobs - 1, initializer=_init_worker,
                        initargs=(robot.design, robot.backend))
    finally:
        for v, old in saved.items():
            if old is None:
                os.environ.pop(v, None)
            else:
                os.environ[v] = old
    outstanding = 0

    def submit() -> bool:
        task = take()
        if task is None:
            return False
        pool.apply_async(_run_task, (task,), callback=on_result, error_callback=on_error)
        return True

    def on_result(result) -> None:  # in the pool's result thread
        if submit():
            done.put(None)  # one more task outstanding (counted before this one's end)
        done.put(result)

    def on_error(exc) -> None:
        done.put(exc)

    try:
        for _ in range(njobs - 1):
            outstanding += submit()
        while True:
            while True:  # what the workers finished so far
                try:
                    item = done.get_nowait()
                except queue.Empty:
                    break
                outstanding += _handle(item, finished)
            task = take()
            if task is None:
                break
            key, z, load, opts = task
            finished(key, solve_plane(robot, z, load, opts))
        while outstanding > 0:
            outstanding += _handle(done.get(), finished)
        pool.close()
    except BaseException:
        pool.terminate()
        raise
    finally:
        pool.join()


def _handle(item, finished: Callable[[str, dict], None]) -> int:
    """One message of :func:`_run_parallel`'s queue; returns the change of the number of
    outstanding worker tasks."""
    if item is None:
        return 1
    if isinstance(item, BaseException):
        raise item
    finished(*item)
    return -1


_THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
                "NUMBA_NUM_THREADS")


def _run_stats(planes: Mapping[str, dict], computed: Sequence[str], wall: float,
               resumed: int) -> dict:
    solved = [planes[k] for k in computed]
    if solved:
        reason = np.concatenate([p["stop_reason"] for p in solved])
        status = np.concatenate([p["solver_status"] for p in solved])
        secs = np.concatenate([p["seconds"] for p in solved])
        its = np.concatenate([p["iterations"] for p in solved])
        jev = np.concatenate([p.get("jacobians", np.zeros(len(p["i"]))) for p in solved])
        ssecs = np.concatenate([p.get("solve_seconds", np.zeros(len(p["i"])))
                                for p in solved])
    else:
        reason = status = its = jev = np.zeros(0, dtype=int)
        secs = ssecs = np.zeros(0)
    attempted = status >= 0
    failed = attempted & (reason == _CODE["not_converged"])
    return {
        "points": int(attempted.sum()),
        "reachable": int((reason == _CODE["reachable"]).sum()),
        "failed": int(failed.sum()),
        "seconds_points": float(secs.sum()),
        "seconds_failed": float(secs[failed].sum()),
        "seconds_solve": float(ssecs.sum()),
        "jacobians": int(jev[attempted].sum()),
        "jacobians_failed": int(jev[failed].sum()),
        "mean_iterations": float(its[attempted].mean()) if attempted.any() else float("nan"),
        "mean_iterations_converged": (float(its[attempted & ~failed].mean())
                                      if (attempted & ~failed).any() else float("nan")),
        "wall_seconds": wall,
        "planes_computed": len(computed),
        "planes_resumed": resumed,
    }


# ---------------------------------------------------------------------------------------------
# the Dataset
# ---------------------------------------------------------------------------------------------

_UNITS = {
    "parasitic_angle": ("rad", "parasitic angle 2 acos|e0| of the platform"),
    "tilt": ("rad", "angle between the platform normal and the z axis"),
    "JT_singular_values": ("m per input unit", "singular values of J_T = dp/d(inputs)"),
    "JT_condition_number": ("1", "condition number of J_T"),
    "ik_condition_number": ("1", "condition number of the scaled IK solver Jacobian"),
    "ik_min_singular_value": ("1", "smallest singular value of the scaled IK solver Jacobian"),
    "fk_condition_number": ("1", "condition number of the scaled FK solver Jacobian"),
    "ik_det_sign": ("1", "sign of the determinant of the IK solver Jacobian (0: none)"),
    "rod_index": ("1", "unstable variations of each rod with the platform held (on the "
                  "solver's segments; 0 where not checked)"),
    "max_strain": ("1", "largest outer-fibre bending strain along each rod"),
    "joint_tilt": ("rad", "angle between each rod's tip tangent and its platform joint axis"),
    "quaternion": ("1", "platform orientation, unit quaternion, scalar first"),
    "inputs": ("design units (m; rad for rotary arms)", "actuator inputs"),
    "stiffness_min_eigenvalue": ("N/m", "smallest eigenvalue of the reduced stiffness "
                                 "(rotations times the length scale)"),
}


def _assemble(robot, zs: NDArray, cases: Sequence[LoadCase], opts: WavefrontOptions,
              planes: Sequence[Sequence[dict]], single: bool,
              computed: NDArray | None = None) -> Any:
    import xarray as xr

    from .. import __version__
    from ..design import design_to_toml

    h = opts.step
    all_i = np.concatenate([p["i"] for row in planes for p in row])
    all_j = np.concatenate([p["j"] for row in planes for p in row])
    i0, i1 = int(all_i.min()), int(all_i.max())
    j0, j1 = int(all_j.min()), int(all_j.max())
    nx, ny, nz, nc = i1 - i0 + 1, j1 - j0 + 1, len(zs), len(cases)
    m, nrod = robot.n_inputs, robot.n_rods
    shapes = _value_shapes(m, nrod)
    grid = (nc, nz, ny, nx)
    reason = np.full(grid, NOT_VISITED, dtype=np.int8)
    status = np.full(grid, -1, dtype=np.int8)
    iters = np.full(grid, -1, dtype=np.int16)
    solves = np.zeros(grid, dtype=np.int16)
    pdi = np.zeros(grid, dtype=np.int8)
    pdj = np.zeros(grid, dtype=np.int8)
    values = {name: np.full(grid + shape, 0 if name in _SIGNS else np.nan,
                            dtype=np.int8 if name in _SIGNS else float)
              for name, shape in shapes.items()}
    for c, row in enumerate(planes):
        for k, p in enumerate(row):
            ii, jj = p["i"] - i0, p["j"] - j0
            reason[c, k, jj, ii] = p["stop_reason"]
            status[c, k, jj, ii] = p["solver_status"]
            iters[c, k, jj, ii] = p["iterations"]
            solves[c, k, jj, ii] = p["solves"]
            pdi[c, k, jj, ii] = p["parent_di"]
            pdj[c, k, jj, ii] = p["parent_dj"]
            ok = p["stop_reason"] == _CODE["reachable"]
            for name in shapes:
                values[name][c, k, jj[ok], ii[ok]] = p[name][ok]
    reachable = reason == _CODE["reachable"]
    with np.errstate(invalid="ignore"):
        within = reachable & (values["parasitic_angle"] <= opts.max_parasitic)

    dims = ("load_case", "z", "y", "x")
    extra = {"inputs": ("input",), "quaternion": ("quaternion_component",),
             "JT_singular_values": ("singular_value",), "max_strain": ("rod",),
             "joint_tilt": ("rod",), "rod_index": ("rod",)}
    flag = {"flag_values": np.arange(-1, len(STOP_REASONS), dtype=np.int8),
            "flag_meanings": " ".join(("not_visited",) + STOP_REASONS)}
    sflag = {"flag_values": np.arange(-1, len(SOLVER_STATUSES), dtype=np.int8),
             "flag_meanings": " ".join(("not_solved",) + SOLVER_STATUSES)}
    data = {
        "reachable": (dims, reachable, {"long_name": "accepted by the wavefront (an aspect)"}),
        "within_parasitic_limit": (dims, within, {
            "long_name": "reachable and parasitic angle <= max_parasitic"}),
        "stop_reason": (dims, reason, {"long_name": "why the wavefront stopped here", **flag}),
        "solver_status": (dims, status, {"long_name": "IK solver status", **sflag}),
        "iterations": (dims, iters, {"long_name": "Newton iterations (-1: not solved)"}),
        "solves": (dims, solves, {"long_name": "Newton solves (1: the direct step from the "
                                  "parent, more: bisected; 0: not solved)"}),
        "parent_dx": (dims, pdi, {"long_name": "x offset of the parent point, grid steps"}),
        "parent_dy": (dims, pdj, {"long_name": "y offset of the parent point, grid steps"}),
        "plane_computed": (("load_case", "z"),
                           np.ones((nc, nz), dtype=bool) if computed is None else computed,
                           {"long_name": "the wavefront ran in this plane for this case"}),
    }
    for name, arr in values.items():
        unit, long = _UNITS[name]
        data[name] = (dims + extra.get(name, ()), arr, {"units": unit, "long_name": long})
    forces = np.array([c.force for c in cases], dtype=float)
    moments = np.array([c.moment for c in cases], dtype=float)
    coords = {
        "load_case": ("load_case", [c.name for c in cases]),
        "load_label": ("load_case", [c.label for c in cases]),
        "force": (("load_case", "axis"), forces, {"units": "N"}),
        "moment": (("load_case", "axis"), moments, {"units": "N m"}),
        "axis": ("axis", ["x", "y", "z"]),
        "z": ("z", zs, {"units": "m", "long_name": "platform height"}),
        "y": ("y", np.arange(j0, j1 + 1) * h, {"units": "m"}),
        "x": ("x", np.arange(i0, i1 + 1) * h, {"units": "m"}),
        "input": ("input", np.arange(1, m + 1)),
        "rod": ("rod", np.arange(1, nrod + 1)),
        "quaternion_component": ("quaternion_component", ["w", "x", "y", "z"]),
        "singular_value": ("singular_value", np.arange(1, 4)),
    }
    gz = float(robot.design.gravity[2])
    frame = "z down (gravity +z)" if gz > 0 else ("z up (gravity -z)" if gz < 0 else
                                                   "design frame")
    attrs = {
        "title": f"pcmkit workspace map of {robot.name}",
        "design": robot.name,
        "design_toml": design_to_toml(robot.design),
        "pcmkit_version": __version__,
        "frame": frame,
        "principal": robot.design.principal,
        "input_units": ",".join(robot.input_units),
        "input_limits": robot.input_limits.ravel(),
        "grid_step": h,
        "plane_spacing": float(np.min(np.diff(zs))) if nz > 1 else h,
        "neighbours": "4 (x and y)",
        "max_parasitic": opts.max_parasitic,
        "max_parasitic_deg": math.degrees(opts.max_parasitic),
        "limits": ",".join(opts.limits) if opts.limits else "none",
        "max_condition": opts.max_condition,
        "jt_drop_ratio": opts.jt_drop_ratio,
        "max_iterations": opts.max_iterations,
        "max_jacobians": opts.max_jacobians,
        "stall_limit": opts.stall_limit,
        "max_radius": (opts.max_radius if opts.max_radius is not None
                       else _default_radius(robot)),
        "seed_search": opts.seed_search,
        "stability": opts.stability,
        "max_bisections": opts.max_bisections,
        "stop_reasons": " ".join(STOP_REASONS),
    }
    if opts.orientation is not None or robot.design.principal == "pose":
        attrs["orientation"] = np.asarray(_orientation(robot, opts), dtype=float)
    ds = xr.Dataset(data, coords=coords, attrs=attrs)
    if single:
        ds = ds.isel(load_case=0)
        case = cases[0]
        ds.attrs.update(load_case=case.name, load_label=case.label,
                        force=np.asarray(case.force, float), moment=np.asarray(case.moment, float))
        ds = ds.drop_vars(["load_case", "load_label", "force", "moment", "axis"])
    return ds


def iter_load_cases(ds: Any) -> Iterable[tuple[str, str, Any]]:
    """(name, label, per-case Dataset) for each load case of a workspace Dataset.

    Examples
    --------
    >>> import xarray as xr
    >>> ds = xr.Dataset(attrs={"load_case": "Fz50", "load_label": "Fz = 50 N"})
    >>> [(name, label) for name, label, _ in iter_load_cases(ds)]
    [('Fz50', 'Fz = 50 N')]
    """
    if "load_case" in ds.dims:
        for k in range(ds.sizes["load_case"]):
            sub = ds.isel(load_case=k)
            yield str(sub["load_case"].values), str(sub["load_label"].values), sub
    else:
        yield str(ds.attrs.get("load_case", "")), str(ds.attrs.get("load_label", "")), ds


# ---------------------------------------------------------------------------------------------
# summary numbers
# ---------------------------------------------------------------------------------------------


def _components(mask: NDArray[np.bool_]) -> tuple[NDArray, int]:
    from scipy import ndimage

    return ndimage.label(mask)  # 4-connectivity in 2D


def _largest_cylinder(region: NDArray[np.bool_], h: float, dz: float, x: NDArray, y: NDArray,
                      z: NDArray) -> dict[str, float]:
    """Largest vertical cylinder (by volume) whose grid points all lie in ``region``.

    A disc of radius r around a grid point fits in a plane where the nearest grid point
    outside the region is at distance d > r; the radius reported is d - h/2 (the boundary is
    taken halfway between the last point inside and the first outside). The cylinder spans
    consecutive planes; its height is their count times ``dz``.
    """
    from scipy import ndimage

    nz = region.shape[0]
    best = {"cylinder_radius": 0.0, "cylinder_height": 0.0, "cylinder_volume": 0.0,
            "cylinder_x": float("nan"), "cylinder_y": float("nan"),
            "cylinder_zmin": float("nan"), "cylinder_zmax": float("nan")}
    if not region.any():
        return best
    dist = np.empty(region.shape, dtype=float)
    for k in range(nz):
        padded = np.pad(region[k], 1, constant_values=False)
        dist[k] = ndimage.distance_transform_edt(padded)[1:-1, 1:-1] * h - 0.5 * h
    dist[~region] = -np.inf
    for a in range(nz):
        running = dist[a].copy()
        for b in range(a, nz):
            if b > a:
                np.minimum(running, dist[b], out=running)
            idx = int(np.argmax(running))
            r = float(running.flat[idx])
            if r <= 0:
                break
            vol = math.pi * r * r * (b - a + 1) * dz
            if vol > best["cylinder_volume"] * (1 + 1e-12):
                jj, ii = np.unravel_index(idx, running.shape)
                best = {"cylinder_radius": r, "cylinder_height": (b - a + 1) * dz,
                        "cylinder_volume": vol, "cylinder_x": float(x[ii]),
                        "cylinder_y": float(y[jj]), "cylinder_zmin": float(z[a]),
                        "cylinder_zmax": float(z[b])}
    return best


def workspace_summary(ds: Any, max_parasitic_deg: float | None = None,
                      low_parasitic_deg: float = 5.0,
                      central_radius: float = 0.03) -> list[dict[str, Any]]:
    """Summary numbers of a workspace Dataset, one dict per load case.

    Volumes count grid points times ``grid_step**2 * plane_spacing`` (each point stands for
    a cell of that size; a single plane is given a thickness of one grid step).

    Keys: ``load_case, label, force, moment, planes`` (planes whose centre is reachable),
    ``points``, ``volume_reachable``, ``volume_max_parasitic`` (parasitic <= max),
    ``volume_low_parasitic`` (<= ``low_parasitic_deg``), m^3; ``cylinder_radius,
    cylinder_height`` (m), ``cylinder_x, cylinder_y, cylinder_zmin, cylinder_zmax`` of the
    largest vertical cylinder inside the <= max region; ``axis_parasitic_deg_max`` (largest
    parasitic angle on x = y = 0), ``central_parasitic_deg_mean`` (mean over reachable points
    within ``central_radius`` of the axis), ``parasitic_deg_max`` and ``parasitic_deg_mean``
    (reachable set), ``low_zone_connected`` (in every plane the <= low region is one
    4-connected set containing the centre), ``low_zone_axis_radius`` (largest radius, over the
    planes, of a disc about the axis inside the <= low region), ``stop_reasons`` (counts).

    Examples
    --------
    >>> import pcmkit
    >>> from pcmkit.analysis.workspace import workspace_map
    >>> ds = workspace_map(pcmkit.load_design("keops-delta"), [0.46], 0.04,
    ...                    limits=["actuator_range"], max_radius=0.05)
    >>> row = workspace_summary(ds)[0]
    >>> row["points"], row["low_zone_connected"], round(row["volume_reachable"] * 1e6, 1)
    (5, True, 320.0)
    """
    h = float(ds.attrs["grid_step"])
    dz = float(ds.attrs.get("plane_spacing", h))
    lim = float(ds.attrs["max_parasitic_deg"] if max_parasitic_deg is None
                else max_parasitic_deg)
    rows = []
    for name, label, sub in iter_load_cases(ds):
        x, y, z = sub["x"].values, sub["y"].values, sub["z"].values
        reach = np.asarray(sub["reachable"].values, dtype=bool)
        par = np.degrees(sub["parasitic_angle"].values)
        with np.errstate(invalid="ignore"):
            region = reach & (par <= lim)
            low = reach & (par <= low_parasitic_deg)
        cell = h * h * dz
        ix0 = int(np.argmin(np.abs(x)))
        jy0 = int(np.argmin(np.abs(y)))
        axis_par = par[:, jy0, ix0][reach[:, jy0, ix0]]
        rr = np.hypot(x[None, :], y[:, None])
        central = reach & (rr <= central_radius + 1e-12)[None]
        connected = True
        axis_radius = 0.0
        for k in range(len(z)):
            if not low[k].any():
                continue
            lab, n = _components(low[k])
            if n != 1 or lab[jy0, ix0] == 0:
                connected = False
            outside = rr[~low[k]]
            axis_radius = max(axis_radius, float(outside.min()) - 0.5 * h
                              if outside.size else float(rr.max()))
        reasons = np.asarray(sub["stop_reason"].values)
        counts = {nm: int((reasons == code).sum()) for code, nm in enumerate(STOP_REASONS)
                  if nm != "reachable" and (reasons == code).any()}
        row = {
            "load_case": name,
            "label": label,
            "force": (np.asarray(sub["force"].values).tolist() if "force" in sub.coords
                      else np.asarray(sub.attrs.get("force", [0, 0, 0])).tolist()),
            "moment": (np.asarray(sub["moment"].values).tolist() if "moment" in sub.coords
                       else np.asarray(sub.attrs.get("moment", [0, 0, 0])).tolist()),
            "planes": int(reach[:, jy0, ix0].sum()),
            "points": int(reach.sum()),
            "volume_reachable": float(reach.sum() * cell),
            "volume_max_parasitic": float(region.sum() * cell),
            "volume_low_parasitic": float(low.sum() * cell),
            **_largest_cylinder(region, h, dz, x, y, z),
            "axis_parasitic_deg_max": float(axis_par.max()) if axis_par.size else float("nan"),
            "central_parasitic_deg_mean": (float(par[central].mean()) if central.any()
                                           else float("nan")),
            "parasitic_deg_max": float(par[reach].max()) if reach.any() else float("nan"),
            "parasitic_deg_mean": float(par[reach].mean()) if reach.any() else float("nan"),
            "low_zone_connected": bool(connected and low.any()),
            "low_zone_axis_radius": axis_radius,
            "max_parasitic_deg": lim,
            "low_parasitic_deg": float(low_parasitic_deg),
            "stop_reasons": counts,
        }
        rows.append(row)
    return rows


def summary_table(rows: Sequence[Mapping[str, Any]]) -> str:
    """A plain-text table of :func:`workspace_summary` rows (volumes in litres, dm^3).

    Examples
    --------
    >>> print(summary_table([{"load_case": "no_load", "points": 5, "planes": 1,
    ...     "volume_reachable": 8e-6, "volume_max_parasitic": 8e-6, "volume_low_parasitic": 8e-6,
    ...     "cylinder_radius": 0.02, "cylinder_height": 0.04, "axis_parasitic_deg_max": 0.0,
    ...     "central_parasitic_deg_mean": 0.0, "parasitic_deg_max": 0.1,
    ...     "max_parasitic_deg": 10.0, "low_parasitic_deg": 5.0}]).splitlines()[2])
    no_load          1      5    0.008    0.008    0.008    20.0    40.0   0.000   0.000   0.10
    """
    lim = rows[0]["max_parasitic_deg"] if rows else 10.0
    low = rows[0]["low_parasitic_deg"] if rows else 5.0
    head = (f"{'load case':<12} {'planes':>5} {'points':>6} {'V all':>8} "
            f"{f'V<={lim:g}':>8} {f'V<={low:g}':>8} {'cyl r':>7} {'cyl h':>7} "
            f"{'axis':>7} {'centre':>7} {'max':>6}")
    units = (f"{'':<12} {'':>5} {'':>6} {'L':>8} {'L':>8} {'L':>8} {'mm':>7} {'mm':>7} "
             f"{'deg':>7} {'deg':>7} {'deg':>6}")
    lines = [head, units]
    for r in rows:
        lines.append(
            f"{r['load_case']:<12} {r['planes']:>5d} {r['points']:>6d} "
            f"{r['volume_reachable'] * 1e3:>8.3f} {r['volume_max_parasitic'] * 1e3:>8.3f} "
            f"{r['volume_low_parasitic'] * 1e3:>8.3f} {r['cylinder_radius'] * 1e3:>7.1f} "
            f"{r['cylinder_height'] * 1e3:>7.1f} {r['axis_parasitic_deg_max']:>7.3f} "
            f"{r['central_parasitic_deg_mean']:>7.3f} {r['parasitic_deg_max']:>6.2f}")
    return "\n".join(lines)


def __getattr__(name: str) -> Any:
    """``workspace``, the old name of :func:`workspace_map` (it was this module's name too).

    Examples
    --------
    >>> import warnings
    >>> from pcmkit.analysis import workspace as W
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     W.workspace is W.workspace_map
    True
    >>> caught[0].category.__name__
    'DeprecationWarning'
    """
    from .._deprecation import renamed_attribute

    return renamed_attribute(__name__, name, {"workspace": workspace_map})

"""Result objects: one :class:`Solution` type for forward and inverse kinematics.

A Solution is computed data (pinocchio's *Data*); the robot description it came from is
never changed by a solve. Pass a Solution back as ``guess=`` to warm-start the next solve.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["RodState", "Solution", "SolverState"]


@dataclass(frozen=True)
class RodState:
    """The state of one rod along its arc length (K samples, base first).

    Attributes
    ----------
    s : (K,) arc length from the base, m.
    position : (K, 3) centre line, m (global frame).
    quaternion : (K, 4) cross-section orientation, scalar first.
    force : (K, 3) internal force n(s), N (global frame; the part beyond s on the part before).
    moment : (K, 3) internal moment m(s), N m (global frame).
    curvature : (K, 3) u(s) = K_BT^-1 R^T m, 1/m (body frame: bending x, y; twist z).
    bending_strain : (K,) outer-fibre bending strain r |u_xy| (NaN without an outer radius).
    von_mises_stress : (K,) largest von Mises stress of each cross-section, Pa (axial +
        bending + torsion at the outer fibre; NaN without an outer radius).
    """

    s: NDArray[np.float64]
    position: NDArray[np.float64]
    quaternion: NDArray[np.float64]
    force: NDArray[np.float64]
    moment: NDArray[np.float64]
    curvature: NDArray[np.float64]
    bending_strain: NDArray[np.float64]
    von_mises_stress: NDArray[np.float64]

    @property
    def length(self) -> float:
        """Arc length of the rod, m."""
        return float(self.s[-1])

    @property
    def max_strain(self) -> float:
        """Largest outer-fibre bending strain along the rod (NaN without an outer radius)."""
        return float(np.max(self.bending_strain))

    @property
    def max_stress(self) -> float:
        """Largest von Mises stress along the rod, Pa (NaN without an outer radius)."""
        return float(np.max(self.von_mises_stress))


@dataclass
class SolverState:
    """Everything a Newton solve iterates on (private layout; used for warm starts).

    nodes: (N, S, 13) multiple-shooting node states; position, rotation (3x3) of the
    platform; inputs (n_inputs,).
    """

    nodes: NDArray[np.float64]
    position: NDArray[np.float64]
    rotation: NDArray[np.float64]
    inputs: NDArray[np.float64]
    layout_key: tuple = ()
    lin: Any = None  # the last factorised Jacobian (shared, never modified in place)
    prev: Any = None  # (kind, (params, packed states)) of the chain: solve._prepare

    def copy(self) -> SolverState:
        return SolverState(self.nodes.copy(), self.position.copy(), self.rotation.copy(),
                           self.inputs.copy(), self.layout_key, self.lin, self.prev)


@dataclass(frozen=True)
class Solution:
    """Result of a forward (FK) or inverse (IK) kinematics solve.

    Like :class:`scipy.optimize.OptimizeResult`, check ``converged`` before using the
    numbers: a non-converged Solution carries the last iterate only for diagnosis.

    Attributes
    ----------
    converged : bool
        True when the scaled residual is below tolerance AND the last Newton step was small.
    status : str
        "converged", "max_iterations", "singular_jacobian", "line_search_failed",
        "stalled" (only with the solve option ``stall_limit``), "input_out_of_range",
        "not_finite" or "continuation_failed".
    message : str
        Human-readable reason.
    kind : str
        "forward" or "inverse".
    iterations : int
        Newton iterations (all continuation steps included).
    jacobian_evaluations : int
        Fresh Jacobians (integrations of the variational equations) the solve needed; the
        other iterations were chord steps with a stored factorisation.
    residual_norm : float
        Max-norm of the scaled residual (metres for positions, newtons for forces; angles
        times and moments divided by the characteristic length).
    inputs : (n_inputs,) actuator inputs (m, or rad for rotary arms).
    position : (3,) platform reference point, m.
    quaternion : (4,) platform orientation, unit, scalar first, e0 >= 0.
    rotation_matrix : (3, 3) platform orientation.
    parasitic_angle : float
        2 acos|e0|, rad.
    tilt : float
        Angle between the platform normal and the vertical axis, rad.
    force, moment : (3,) external load at the platform reference point (N, N m).
    weight, weight_moment : (3,) the weight of the platform and its bodies (N; zero without
        ``model.self_weight``) and its moment about the reference point (N m; from the
        centre of mass, ``Design.mass_properties``).
    rods : tuple of RodState
    tip_forces, tip_moments : (N, 3) n_i(L), m_i(L).
    joint_tilt : (N,) angle between each rod's tip tangent and its distal joint's mounting axis
        (``RodSpec.mounting_axis``, turned with the platform), rad.
    events : tuple of str
        What the solver did beyond the plain load ramp: the order it applied the loads in,
        and each fold where the branch ended and the platform snapped (load fraction, how
        far the platform moved).
    stability, stable : elastic stability of the equilibrium with the inputs held (computed
        on first access; see :mod:`pcmkit.analysis.stability`).
    max_strain : (N,) maximum bending strain per rod.
    max_stress : (N,) maximum von Mises stress per rod, Pa.
    strain_limit, stress_limit : (N,) the material limits of each rod from the design (NaN if
        the design gives none).
    """

    converged: bool
    status: str
    message: str
    kind: str
    iterations: int
    residual_norm: float
    inputs: NDArray[np.float64]
    position: NDArray[np.float64]
    quaternion: NDArray[np.float64]
    rotation_matrix: NDArray[np.float64]
    parasitic_angle: float
    tilt: float
    force: NDArray[np.float64]
    moment: NDArray[np.float64]
    rod_data: Any = field(repr=False, compare=False)  # callable -> (s, Y, strain, curv, stress)
    tip_forces: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 3)))
    tip_moments: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 3)))
    joint_tilt: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    strain_limit: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    stress_limit: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    design_name: str = ""
    jacobian_evaluations: int = 0
    state: SolverState | None = field(default=None, repr=False, compare=False)
    stability_fn: Any = field(default=None, repr=False, compare=False)  # sol -> Stability
    events: tuple[str, ...] = ()
    weight: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))
    weight_moment: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))

    @cached_property
    def stability(self) -> Any:
        """Elastic stability of this equilibrium (inputs held), computed on first access:
        a :class:`pcmkit.analysis.stability.Stability`, or None if not converged.

        Examples
        --------
        >>> import pcmkit
        >>> robot = pcmkit.load_design("keops-delta")
        >>> robot.forward(robot.home_inputs, force=[0, 0, 50]).stability.status
        'stable'
        """
        if not self.converged or self.stability_fn is None:
            return None
        return self.stability_fn(self)

    @property
    def stable(self) -> bool:
        """True when the solution converged and its equilibrium is stable (see
        :attr:`stability`; computed on first access: ~150 warm solves' worth,
        ``python benchmarks/bench_robust.py``)."""
        st = self.stability
        return bool(st is not None and st.stable)

    @cached_property
    def _arrays(self):
        return None if self.rod_data is None else self.rod_data()

    @property
    def max_strain(self) -> NDArray[np.float64]:
        """(N,) largest outer-fibre bending strain of each rod (NaN without outer radius)."""
        a = self._arrays
        return np.zeros(0) if a is None else a[2].max(axis=1)

    @property
    def max_stress(self) -> NDArray[np.float64]:
        """(N,) largest von Mises stress of each rod, Pa (NaN without outer radius)."""
        a = self._arrays
        return np.zeros(0) if a is None else a[4].max(axis=1)

    @cached_property
    def rods(self) -> tuple[RodState, ...]:
        """Per-rod states along the arc length (integrated on first access)."""
        if self._arrays is None:
            return ()
        s, Y, strain, curv, stress = self._arrays
        return tuple(RodState(s[i], Y[i, :, 0:3], Y[i, :, 3:7], Y[i, :, 7:10], Y[i, :, 10:13],
                              curv[i], strain[i], stress[i]) for i in range(Y.shape[0]))

    @property
    def within_material_limits(self) -> bool:
        """True when no rod exceeds its strain or stress limit (limits not given are ignored)."""
        with np.errstate(invalid="ignore"):
            over_e = np.any(self.max_strain > self.strain_limit)
            over_s = np.any(self.max_stress > self.stress_limit)
        return bool(self.converged and not over_e and not over_s)

    @property
    def success(self) -> bool:
        """Alias of ``converged`` (scipy's name)."""
        return self.converged

    def equilibrium_error(self) -> NDArray[np.float64]:
        """Platform force and moment balance (6,), N and N m, from the stored tip loads.

        Examples
        --------
        >>> import pcmkit
        >>> sol = pcmkit.load_design("keops-delta").forward([0.3, 0.3, 0.3], force=[0, 0, 10])
        >>> bool(abs(sol.equilibrium_error()).max() < 1e-7)
        True
        """
        tips = np.array([r.position[-1] for r in self.rods])
        f = self.tip_forces.sum(axis=0) - self.force - self.weight
        arm = tips - self.position
        mom = ((np.cross(arm, self.tip_forces) + self.tip_moments).sum(axis=0) - self.moment
               - self.weight_moment)
        return np.concatenate([f, mom])

    def to_dict(self) -> dict[str, Any]:
        """A JSON-friendly summary (angles also in degrees, for people).

        Examples
        --------
        >>> import pcmkit
        >>> d = pcmkit.load_design("keops-delta").forward([0.3, 0.3, 0.3]).to_dict()
        >>> sorted(k for k in ("converged", "position", "tilt_deg") if k in d)
        ['converged', 'position', 'tilt_deg']
        """
        return {
            "design": self.design_name,
            "kind": self.kind,
            "converged": bool(self.converged),
            "status": self.status,
            "message": self.message,
            "iterations": int(self.iterations),
            "residual_norm": float(self.residual_norm),
            "inputs": self.inputs.tolist(),
            "position": self.position.tolist(),
            "quaternion": self.quaternion.tolist(),
            "rotation_matrix": self.rotation_matrix.tolist(),
            "parasitic_angle": float(self.parasitic_angle),
            "parasitic_angle_deg": float(np.degrees(self.parasitic_angle)),
            "tilt": float(self.tilt),
            "tilt_deg": float(np.degrees(self.tilt)),
            "force": self.force.tolist(),
            "moment": self.moment.tolist(),
            "tip_forces": self.tip_forces.tolist(),
            "tip_moments": self.tip_moments.tolist(),
            "joint_tilt_deg": np.degrees(self.joint_tilt).tolist(),
            "max_strain": (float(np.nanmax(self.max_strain))
                           if np.any(np.isfinite(self.max_strain)) else None),
            "max_strain_per_rod": self.max_strain.tolist(),
            "max_stress_MPa_per_rod": (self.max_stress / 1e6).tolist(),
            "strain_limit_per_rod": self.strain_limit.tolist(),
            "within_material_limits": self.within_material_limits,
            "stable": self.stable,
            "stability": None if self.stability is None else self.stability.to_dict(),
            "events": list(self.events),
        }

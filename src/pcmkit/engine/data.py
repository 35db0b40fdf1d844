"""The engine's data: a design compiled into the typed structures the kernels take.

:class:`RobotData` holds what never changes for one robot (the rods' parameters, the joint
and actuator arrays, the scaling length Ls, the platform weight); :class:`NewtonSettings`
the compiled Newton loop's options. Both are named tuples of arrays and numbers: numba
types them once and the kernels read their fields by name (``data.prm``), so one argument
replaces dozens of positional arrays. Array layouts: :mod:`pcmkit.engine.kernels`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from ..design import Design, LinearGuide, RodFeed, RotaryArm
from ..rotations import matrix_from_quaternion
from . import kernels as K

__all__ = ["NewtonSettings", "RobotData", "compile_design", "jacobian_steps", "newton_settings"]

JOINT_CODES = {"spherical": K.SPHERICAL, "clamped": K.CLAMPED,
               "clamped_free_twist": K.FREE_TWIST}

JACOBIAN_STEP_FRACTION = 0.3  # a third of the exact cost (docs/solver.md "Solver Jacobian steps")


def jacobian_steps(steps_per_segment: int) -> int:
    """RK4 steps per segment of the variational equations for the solver's Jacobian.

    The Newton solver converges to the residual of the full ``steps_per_segment``
    discretisation whatever Jacobian it uses; a Jacobian of a coarser integration of the
    variational equations is a chord-method approximation. With 30 % of the steps (at least
    2) the Jacobian costs about a third, and a warm solve from a predicted start still needs
    only two chord steps after it (docs/solver.md, "Solver Jacobian steps"). Sensitivities
    (pcmkit.analysis) use the exact Jacobian.

    Examples
    --------
    >>> from pcmkit.engine.data import jacobian_steps
    >>> jacobian_steps(10), jacobian_steps(40), jacobian_steps(2)
    (3, 12, 2)
    """
    return min(steps_per_segment, max(2, round(JACOBIAN_STEP_FRACTION * steps_per_segment)))


class RobotData(NamedTuple):
    """A robot compiled for the kernels: read-only arrays (N rods) and sizes.

    Examples
    --------
    >>> import pcmkit
    >>> data = pcmkit.load_design("stewart-gough").engine.data
    >>> data.n_rods, data.n_inputs, data.prm.shape
    (6, 6, (6, 10))
    """

    n_rods: int
    n_segments: int
    n_steps: int
    n_inputs: int
    jac_steps: int                    # RK4 steps per segment of the solver's Jacobian
    prm: NDArray[np.float64]          # (N, 10)
    Bm: NDArray[np.float64]           # (N, 3, 3)
    nz: NDArray[np.int64]             # (N,)
    z_off: NDArray[np.int64]          # (N,)
    n_z: int
    joint: NDArray[np.int64]          # (N,)
    reduced: NDArray[np.int64]        # (N,)
    attach: NDArray[np.float64]       # (N, 3)
    attach_R: NDArray[np.float64]     # (N, 3, 3)
    joint_axis: NDArray[np.float64]   # (N, 3) distal joints' mounting axes, platform frame
    base_q: NDArray[np.float64]       # (N, 4)
    rod_input: NDArray[np.int64]      # (N,)
    rod_length: NDArray[np.float64]   # (N,) NaN where the input is the length
    Ls: float                         # characteristic length (scales moments and angles)
    # actuator kinematics, per rod
    kind: NDArray[np.int64]
    origin: NDArray[np.float64]       # (N, 3): guide origin / rotary axis / feed hole, + offset
    direction: NDArray[np.float64]    # (N, 3): guide direction / rotary zero direction
    normal: NDArray[np.float64]       # (N, 3): rotary axis x zero direction
    arm: NDArray[np.float64]          # (N,)
    outer_radius: NDArray[np.float64]  # (N,) NaN if unknown
    stiffness: NDArray[np.float64]    # (N, 3): EI, EI, GJ
    gravity_force: NDArray[np.float64]  # (3,) platform weight (N), zero without self-weight
    platform_com: NDArray[np.float64]   # (3,) its centre of mass, platform frame (m)
    has_com: int                        # 1 if the weight has a moment about the reference point
    platform_mass: float                # kg, the platform with its bodies
    platform_inertia: NDArray[np.float64]  # (3, 3) about the centre of mass, platform frame
    section: NDArray[np.float64]      # (N, 4): area, I, J (= GJ/G), outer radius (NaN if unknown)
    strain_limit: NDArray[np.float64]  # (N,) NaN if none
    stress_limit: NDArray[np.float64]  # (N,) NaN if none


    @property
    def key(self) -> tuple:
        """What a solver state must match to be reused: (rods, segments, RK4 steps)."""
        return (self.n_rods, self.n_segments, self.n_steps)


class NewtonSettings(NamedTuple):
    """Options of the compiled Newton loop (:func:`pcmkit.engine.kernels.newton_solve`)."""

    tol: float                # scaled residual norm to reach
    step_tol: float           # ... and scaled Newton step
    max_iterations: int
    max_fresh: int            # fresh Jacobians per solve at most
    stall_limit: int          # give up after this many fresh Jacobians in a row that stall
    stall_ratio: float        # a fresh Jacobian stalls above this times the last one's norm
    chord_contraction: float  # chord steps contracting slower than this refresh J
    max_rotation_step: float  # rad of platform rotation per iteration


def newton_settings(tol: float, step_tol: float, max_iterations: int, max_fresh: int,
                    stall_limit: int, stall_ratio: float, chord_contraction: float,
                    max_rotation_step: float) -> NewtonSettings:
    """A :class:`NewtonSettings` with each field of its numba type (one compiled variant).

    Examples
    --------
    >>> newton_settings(1e-9, 1e-6, 50, 8, 2, 0.7, 0.7, 0.2).max_iterations
    50
    """
    return NewtonSettings(float(tol), float(step_tol), int(max_iterations), int(max_fresh),
                          int(stall_limit), float(stall_ratio), float(chord_contraction),
                          float(max_rotation_step))


def compile_design(design: Design) -> RobotData:
    """The kernels' data of a design: every array read-only.

    Examples
    --------
    >>> import pcmkit
    >>> from pcmkit.engine.data import compile_design
    >>> data = compile_design(pcmkit.load_design("keops-delta").design)
    >>> data.n_rods, data.n_z, data.prm.flags.writeable
    (6, 36, False)
    """
    rods = design.rods
    N = len(rods)
    opts = design.model
    prm = np.zeros((N, K.N_PRM))
    Bm = np.zeros((N, 3, 3))
    nz = np.zeros(N, dtype=np.int64)
    joint = np.zeros(N, dtype=np.int64)
    reduced = np.zeros(N, dtype=np.int64)
    attach = np.zeros((N, 3))
    attach_R = np.zeros((N, 3, 3))
    joint_axis = np.zeros((N, 3))
    base_q = np.zeros((N, 4))
    rod_input = np.zeros(N, dtype=np.int64)
    rod_length = np.full(N, np.nan)
    kind = np.zeros(N, dtype=np.int64)
    origin = np.zeros((N, 3))
    direction = np.zeros((N, 3))
    normal = np.zeros((N, 3))
    arm = np.zeros(N)
    outer = np.full(N, np.nan)
    stiff = np.zeros((N, 3))
    section = np.zeros((N, 4))
    strain_limit = np.full(N, np.nan)
    stress_limit = np.full(N, np.nan)
    g = np.asarray(design.gravity, dtype=float)
    for i, rod in enumerate(rods):
        sec, mat = rod.section, rod.material
        EI, GJ = sec.bending_stiffness, sec.torsional_stiffness
        prm[i, 0:3] = 1.0 / EI, 1.0 / EI, 1.0 / GJ
        GA, EA = sec.shear_stiffness, sec.axial_stiffness
        prm[i, 3:6] = 1.0 / GA, 1.0 / GA, 1.0 / EA
        if opts.self_weight:
            prm[i, 6:9] = mat.density * sec.area * g
        prm[i, 9] = 1.0 if opts.rod_model == "cosserat" else 0.0
        stiff[i] = EI, EI, GJ
        section[i] = (sec.area, EI / mat.youngs_modulus, GJ / mat.shear_modulus,
                      np.nan if sec.outer_radius is None else sec.outer_radius)
        if mat.strain_limit is not None:
            strain_limit[i] = mat.strain_limit
        if mat.stress_limit is not None:
            stress_limit[i] = mat.stress_limit
        outer[i] = np.nan if sec.outer_radius is None else sec.outer_radius
        bq = np.asarray(rod.base_orientation, dtype=float)
        base_q[i] = bq
        Rb = matrix_from_quaternion(bq)
        joint[i] = JOINT_CODES[rod.distal_joint]
        if rod.proximal_joint == "clamped_free_twist":
            reduced[i] = 1
            nz[i] = 5
            Bm[i, :, 0] = Rb[:, 0]
            Bm[i, :, 1] = Rb[:, 1]
        else:
            nz[i] = 6
            Bm[i] = np.eye(3)
        attach[i] = rod.attachment
        attach_R[i] = matrix_from_quaternion(rod.attachment_orientation)
        joint_axis[i] = rod.mounting_axis
        rod_input[i] = rod.actuator
        act = design.actuators[rod.actuator]
        off = np.asarray(rod.offset, dtype=float)
        if isinstance(act, LinearGuide):
            kind[i] = K.KIND_LINEAR
            origin[i] = np.asarray(act.origin) + off
            direction[i] = act.direction
            rod_length[i] = rod.length
        elif isinstance(act, RotaryArm):
            kind[i] = K.KIND_ROTARY
            origin[i] = np.asarray(act.axis_point) + off
            direction[i] = act.zero_direction
            normal[i] = np.cross(act.axis, act.zero_direction)
            arm[i] = act.arm_length
            rod_length[i] = rod.length
        elif isinstance(act, RodFeed):
            kind[i] = K.KIND_FEED
            origin[i] = np.asarray(act.origin) + off
        else:  # pragma: no cover - the schema admits only these three
            raise TypeError(f"unknown actuator type {type(act).__name__}")
    z_off = np.concatenate([[0], np.cumsum(nz)[:-1]]).astype(np.int64)
    lengths = [r.length for r in rods if r.length is not None]
    if not lengths:
        lengths = [float(np.mean([a.home for a in design.actuators]))]
    Ls = float(np.mean(lengths))
    mp = design.mass_properties()
    wplat = mp.mass * g  # the platform's weight whatever self_weight says (the rods' only)
    wplat = np.ascontiguousarray(wplat, dtype=float)
    com = np.ascontiguousarray(mp.com, dtype=float)
    inertia = np.ascontiguousarray(mp.inertia, dtype=float)
    has_com = int(bool(np.any(com != 0.0)) and bool(np.any(wplat != 0.0)))
    for a in (prm, Bm, nz, z_off, joint, reduced, attach, attach_R, joint_axis, base_q,
              rod_input, rod_length, kind, origin, direction, normal, arm, outer, stiff,
              section, strain_limit, stress_limit, wplat, com, inertia):
        a.setflags(write=False)  # shared by every solve; one array type per kernel argument
    return RobotData(
        n_rods=N, n_segments=opts.segments, n_inputs=len(design.actuators),
        n_steps=opts.steps_per_segment,
        jac_steps=jacobian_steps(opts.steps_per_segment), prm=prm, Bm=Bm,
        nz=nz, z_off=z_off, n_z=int(nz.sum()), joint=joint, reduced=reduced, attach=attach,
        attach_R=attach_R, joint_axis=joint_axis, base_q=base_q, rod_input=rod_input,
        rod_length=rod_length, Ls=Ls,
        kind=kind, origin=origin, direction=direction, normal=normal, arm=arm,
        outer_radius=outer, stiffness=stiff, gravity_force=wplat, section=section,
        strain_limit=strain_limit, stress_limit=stress_limit, platform_com=com,
        has_com=has_com, platform_mass=float(mp.mass), platform_inertia=inertia,
    )

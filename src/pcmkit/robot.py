"""Robot: an immutable Design compiled into the arrays the kernels work on.

The Robot never changes its Design; solves return new :class:`~pcmkit.solution.Solution`
objects. The only state a Robot keeps is a memo of its unloaded home solution, the start
of every cold solve.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .design import Design, LinearGuide, RodFeed, RotaryArm
from .rod import _kernels as K
from .rotations import matrix_from_quaternion

if TYPE_CHECKING:
    from .solution import Solution

__all__ = ["Robot"]

_JOINT = {"spherical": K.SPHERICAL, "clamped": K.CLAMPED, "clamped_free_twist": K.FREE_TWIST}
_KIND_LINEAR, _KIND_ROTARY, _KIND_FEED = K.KIND_LINEAR, K.KIND_ROTARY, K.KIND_FEED


JACOBIAN_STEP_FRACTION = 0.3


def jacobian_steps(steps_per_segment: int) -> int:
    """RK4 steps per segment of the variational equations for the solver's Jacobian.

    The Newton solver converges to the residual of the full ``steps_per_segment``
    discretisation whatever Jacobian it uses; a Jacobian of a coarser integration of the
    variational equations is a chord-method approximation. Measured on keops-delta (10 steps
    per segment; spectral radius of J_coarse^-1 J - I, the chord contraction): 8 / 5 / 4 / 3
    steps: 4e-4 / 4e-3 / 9e-3 / 2.5e-2 at Fz = 50 N, 1e-7 to 1e-5 unloaded; stewart-gough
    4e-6 to 4e-4. With 30 % of the steps (at least 2) the Jacobian costs about a third and a
    warm solve from a predicted start still needs two chord steps after it: warm FK on
    keops-delta at 50 N (1 mm steps) took 0.256 / 0.250 / 0.268 / 0.280 / 0.310 ms with 2 / 3
    / 4 / 5 / 10 steps in one run. Sensitivities (pcmkit.analysis) use the exact Jacobian.

    Examples
    --------
    >>> jacobian_steps(10), jacobian_steps(40), jacobian_steps(2)
    (3, 12, 2)
    """
    return min(steps_per_segment, max(2, round(JACOBIAN_STEP_FRACTION * steps_per_segment)))


@dataclass(frozen=True)
class _Layout:
    """Compiled, read-only arrays of a robot (see pcmkit.rod._kernels for the layouts)."""

    n_rods: int
    n_segments: int
    n_steps: int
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
    Ls: float
    # actuator kinematics, per rod
    kind: NDArray[np.int64]
    origin: NDArray[np.float64]       # (N, 3): guide origin / rotary axis / feed hole, + offset
    direction: NDArray[np.float64]    # (N, 3): guide direction / rotary zero direction
    normal: NDArray[np.float64]       # (N, 3): rotary axis x zero direction
    arm: NDArray[np.float64]          # (N,)
    outer_radius: NDArray[np.float64]  # (N,) NaN if unknown
    stiffness: NDArray[np.float64]    # (N, 3): EI, EI, GJ
    gravity_force: NDArray[np.float64]  # (3,) platform weight (N), zero without self-weight
    section: NDArray[np.float64]      # (N, 4): area, I, J (= GJ/G), outer radius (NaN if unknown)
    strain_limit: NDArray[np.float64]  # (N,) NaN if none
    stress_limit: NDArray[np.float64]  # (N,) NaN if none

    @property
    def key(self) -> tuple:
        return (self.n_rods, self.n_segments, self.n_steps)


class Robot:
    """A parallel continuum robot: N Cosserat rods holding one rigid platform.

    Build one with :func:`pcmkit.load_design` or ``Robot(design)``.

    Examples
    --------
    >>> import pcmkit
    >>> robot = pcmkit.load_design("keops-delta")
    >>> robot.n_inputs, robot.n_rods
    (3, 6)
    >>> sol = robot.forward(robot.home_inputs)
    >>> sol.converged, round(float(sol.position[0]), 9) == 0.0
    (True, True)
    """

    def __init__(self, design: Design, backend: str = "numba") -> None:
        if backend == "numba":
            self._kern = K
        elif backend == "reference":
            from .rod import reference

            self._kern = reference
        else:
            raise ValueError(f"backend must be 'numba' or 'reference', got {backend!r}")
        self.backend = backend
        self.design = design
        self._layout = _compile(design)
        self._home_cache: dict[tuple, Solution] = {}

    # ------------------------------------------------------------------ description
    @property
    def name(self) -> str:
        """The design's name."""
        return self.design.name

    @property
    def n_rods(self) -> int:
        """Number of rods."""
        return self._layout.n_rods

    @property
    def n_inputs(self) -> int:
        """Number of actuator inputs."""
        return len(self.design.actuators)

    @property
    def input_limits(self) -> NDArray[np.float64]:
        """(n_inputs, 2) lower and upper limit of each input (m, or rad for rotary arms)."""
        return self._input_limits.copy()

    @cached_property
    def _input_limits(self) -> NDArray[np.float64]:
        return np.array([a.limits for a in self.design.actuators], dtype=float)

    @property
    def input_units(self) -> tuple[str, ...]:
        """Unit of each input: "m" or "rad"."""
        return tuple("rad" if isinstance(a, RotaryArm) else "m" for a in self.design.actuators)

    @cached_property
    def home_inputs(self) -> NDArray[np.float64]:
        """Home inputs from the design file (or, if it gives a home pose, by IK of that pose)."""
        if self.design.home_inputs is not None:
            return np.array(self.design.home_inputs, dtype=float)
        return self.home_solution().inputs.copy()

    def with_options(self, **options) -> Robot:
        """A new Robot with changed model options (rod_model, segments, steps_per_segment, ...).

        Examples
        --------
        >>> import pcmkit
        >>> fine = pcmkit.load_design("keops-delta").with_options(steps_per_segment=40)
        >>> fine.design.model.steps_per_segment
        40
        """
        return Robot(self.design.with_options(**options), backend=self.backend)

    def __repr__(self) -> str:
        return f"Robot({self.design.name!r}, rods={self.n_rods}, inputs={self.n_inputs})"

    # ------------------------------------------------------------------ kinematics of actuators
    def base_frames(self, inputs: ArrayLike):
        """Rod bases for given inputs.

        Returns
        -------
        position : (N, 3) base point of every rod, m.
        dposition : (N, 3) derivative of each base point w.r.t. the rod's own input.
        length : (N,) rod free lengths, m.
        dlength : (N,) derivative of each length w.r.t. the rod's own input.

        Examples
        --------
        >>> import pcmkit
        >>> pos, dpos, L, dL = pcmkit.load_design("keops-delta").base_frames([0, 0, 0])
        >>> round(float(pos[0, 0]), 6), round(float(L[0]), 3)
        (0.45, 0.7)
        """
        lay = self._layout
        N = lay.n_rods
        pos, dpos = np.empty((N, 3)), np.empty((N, 3))
        length, dlength = np.empty(N), np.empty(N)
        K.base_frames(np.asarray(inputs, dtype=float), lay.kind, lay.rod_input, lay.origin,
                      lay.direction, lay.normal, lay.arm, lay.rod_length, pos, dpos, length,
                      dlength)
        return pos, dpos, length, dlength

    # ------------------------------------------------------------------ solves
    def forward(self, inputs: ArrayLike, force: ArrayLike | None = None,
                moment: ArrayLike | None = None, guess: Solution | None = None,
                **options) -> Solution:
        """Forward kinematics: inputs + load -> platform pose, rod shapes and forces.

        Parameters
        ----------
        inputs : (n_inputs,) actuator inputs, m (rad for rotary arms).
        force, moment : (3,) external load at the platform reference point, N and N m
            (global frame). Default zero.
        guess : a previous Solution of this robot to warm-start from; without it, the solve
            starts at the unloaded home pose and continues in inputs and load.
        **options : tol (1e-9), step_tol (1e-6), max_iterations (50), enforce_limits (True),
            max_continuation_steps (64), max_jacobians (None: fresh Jacobians per Newton
            solve unbounded).

        Returns
        -------
        Solution

        Examples
        --------
        >>> import pcmkit
        >>> robot = pcmkit.load_design("keops-delta")
        >>> sol = robot.forward([0.3, 0.3, 0.3], force=[0, 0, 50])
        >>> sol.converged, bool(sol.parasitic_angle < 1e-9)
        (True, True)
        """
        from .solve import solve

        return solve(self, "forward", inputs=inputs, force=force, moment=moment,
                     guess=guess, **options)

    def inverse(self, position: ArrayLike, orientation: ArrayLike | None = None,
                force: ArrayLike | None = None, moment: ArrayLike | None = None,
                guess: Solution | None = None, **options) -> Solution:
        """Inverse kinematics: principal pose components + load -> inputs and parasitic pose.

        For a 3-input robot (``principal = "position"``) give the platform position; its
        orientation is solved for (the parasitic rotation). For a 6-input robot give the
        position and the orientation (a unit quaternion, scalar first, or a 3x3 matrix).

        Examples
        --------
        >>> import pcmkit
        >>> robot = pcmkit.load_design("keops-delta")
        >>> fk = robot.forward([0.3, 0.32, 0.28])
        >>> ik = robot.inverse(fk.position, guess=fk)
        >>> ik.converged, bool(abs(ik.inputs - fk.inputs).max() < 1e-8)
        (True, True)
        """
        from .solve import solve

        return solve(self, "inverse", position=position, orientation=orientation, force=force,
                     moment=moment, guess=guess, **options)

    def equilibria(self, inputs: ArrayLike, force: ArrayLike | None = None,
                   moment: ArrayLike | None = None, **options) -> list:
        """The distinct equilibria found for one input set, each with its stability, lowest
        potential energy first (:func:`pcmkit.analysis.equilibria.equilibria`; ``options``:
        ``starts``, ``seed``, ``spread``, ``same``, ``walk_steps``).

        Examples
        --------
        >>> import pcmkit
        >>> robot = pcmkit.load_design("keops-delta")
        >>> [e.stable for e in robot.equilibria(robot.home_inputs, starts=2)][:1]
        [True]
        """
        from .analysis.equilibria import equilibria

        return equilibria(self, inputs, force=force, moment=moment, **options)

    def home_solution(self) -> Solution:
        """The unloaded solution at the home inputs (or home pose): the start of cold solves.

        Computed once per Robot from a geometric guess (curves joining each rod base to its
        platform attachment), then memoised.
        """
        from .solve import solve_home

        key = self._layout.key
        if key not in self._home_cache:
            self._home_cache[key] = solve_home(self)
        return self._home_cache[key]


def _compile(design: Design) -> _Layout:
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
        joint[i] = _JOINT[rod.distal_joint]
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
            kind[i] = _KIND_LINEAR
            origin[i] = np.asarray(act.origin) + off
            direction[i] = act.direction
            rod_length[i] = rod.length
        elif isinstance(act, RotaryArm):
            kind[i] = _KIND_ROTARY
            origin[i] = np.asarray(act.axis_point) + off
            direction[i] = act.zero_direction
            normal[i] = np.cross(act.axis, act.zero_direction)
            arm[i] = act.arm_length
            rod_length[i] = rod.length
        elif isinstance(act, RodFeed):
            kind[i] = _KIND_FEED
            origin[i] = np.asarray(act.origin) + off
        else:  # pragma: no cover - the schema admits only these three
            raise TypeError(f"unknown actuator type {type(act).__name__}")
    z_off = np.concatenate([[0], np.cumsum(nz)[:-1]]).astype(np.int64)
    lengths = [r.length for r in rods if r.length is not None]
    if not lengths:
        lengths = [float(np.mean([a.home for a in design.actuators]))]
    Ls = float(np.mean(lengths))
    wplat = design.platform_mass * g if opts.self_weight else np.zeros(3)
    for a in (prm, Bm, attach, attach_R, joint_axis, base_q, origin, direction, normal, arm,
              outer, stiff, section, strain_limit, stress_limit):
        a.setflags(write=False)
    return _Layout(
        n_rods=N, n_segments=opts.segments, n_steps=opts.steps_per_segment,
        jac_steps=jacobian_steps(opts.steps_per_segment), prm=prm, Bm=Bm,
        nz=nz, z_off=z_off, n_z=int(nz.sum()), joint=joint, reduced=reduced, attach=attach,
        attach_R=attach_R, joint_axis=joint_axis, base_q=base_q, rod_input=rod_input,
        rod_length=rod_length, Ls=Ls,
        kind=kind, origin=origin, direction=direction, normal=normal, arm=arm,
        outer_radius=outer, stiffness=stiff, gravity_force=wplat, section=section,
        strain_limit=strain_limit, stress_limit=stress_limit,
    )

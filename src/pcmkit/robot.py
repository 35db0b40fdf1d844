"""Robot: an immutable Design compiled into the arrays the kernels work on.

The Robot never changes its Design; solves return new :class:`~pcmkit.solution.Solution`
objects. Its compiled data and the constants derived from it are in its
:class:`~pcmkit.engine.Engine` (``robot.engine``); besides the engine's memos the only
state a Robot keeps is a memo of its unloaded home solution, the start of every cold
solve.
"""

from __future__ import annotations

from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .design import Design, RotaryArm
from .engine import Engine, jacobian_steps

if TYPE_CHECKING:
    from .solution import Solution

__all__ = ["Robot", "jacobian_steps"]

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
        self.design = design
        self.engine = Engine(design, backend)
        self.backend = backend
        self._home_cache: dict[tuple, Solution] = {}

    # ------------------------------------------------------------------ description
    @property
    def name(self) -> str:
        """The design's name."""
        return self.design.name

    @property
    def n_rods(self) -> int:
        """Number of rods."""
        return self.engine.data.n_rods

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
        return self.engine.base_frames(inputs)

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

        key = self.engine.data.key
        if key not in self._home_cache:
            self._home_cache[key] = solve_home(self)
        return self._home_cache[key]

"""Several equilibria of one input set: multi-start from turned and shifted platform poses.

A flexible robot can hold its platform in several equilibria for the same inputs and load
(docs/model.md section 2.5). :func:`equilibria` looks for them from many starts: the
platform is moved from the forward-kinematics pose towards a start pose (turned about a
random axis by up to half a turn, shifted by up to ``spread`` times the rod length) in small
steps, the rods settling with the platform held; from there an energy descent finds a
minimum (a stable equilibrium, :func:`pcmkit._relax.relax_platform`) and a plain Newton solve
any equilibrium nearby (stable or not). Distinct results (platform pose and rod tip loads
apart by more than ``same``) are kept, each with its stability and potential energy,
ordered by energy (docs/model.md section 2.7).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .. import solve as _S
from .._relax import _rods_held, potential_energy, relax_platform
from ..rotations import matrix_from_rotation_vector
from ..solution import Solution

__all__ = ["Equilibrium", "equilibria"]


@dataclass(frozen=True)
class Equilibrium:
    """One equilibrium of an input set.

    Attributes
    ----------
    solution : pcmkit.Solution
        Converged; ``solution.stability`` has the details.
    energy : float
        Potential energy, J: the rods' elastic energy and self-weight minus the work of the
        dead platform force (a dead moment has no potential and is left out).
    stable : bool
    index : int
        Unstable directions (0 for a stable one).
    """

    solution: Solution
    energy: float
    stable: bool
    index: int


def _key(sol: Solution) -> np.ndarray:
    return np.concatenate([sol.position, sol.rotation_matrix.ravel(),
                           sol.tip_forces.ravel() / 100.0])


def _walk(robot, state, prob, pose_to, steps: int):
    """Move the platform from ``state``'s pose towards ``pose_to`` (p, R) in ``steps`` steps,
    the rods settling with the platform held; returns the furthest settled state."""
    p0, R0 = state.position.copy(), state.rotation.copy()
    p1, R1 = pose_to
    from ..rotations import rotation_vector_from_matrix

    d = rotation_vector_from_matrix(R1 @ R0.T)
    ws = _S._Workspace(robot)
    last = state
    for k in range(1, steps + 1):
        t = k / steps
        trial = last.copy()
        trial.position = (1 - t) * p0 + t * p1
        trial.rotation = matrix_from_rotation_vector(t * d) @ R0
        settled, _ = _rods_held(robot, trial, prob, ws)
        if settled is None:
            break
        last = settled
    return last


#: extra forces of the load detours, N
DETOUR_FORCES = (10.0, 50.0)


def _detours(robot, inputs, force, moment, sizes) -> list[Solution]:
    out = []
    for size in sizes:
        size = float(size)
        for axis in range(3):
            for sign in (1.0, -1.0):
                extra = np.zeros(3)
                extra[axis] = sign * size
                sol = robot.forward(inputs, force=force + extra, moment=moment)
                n = int(np.ceil(size / 2.0))
                for k in range(n - 1, -1, -1):
                    if not sol.converged:
                        break
                    sol = robot.forward(inputs, force=force + extra * k / n, moment=moment,
                                        guess=sol)
                if sol.converged:
                    out.append(sol)
    return out


def equilibria(robot, inputs: ArrayLike, force: ArrayLike | None = None,
               moment: ArrayLike | None = None, starts: int = 24, seed: int = 0,
               spread: float = 0.3, same: float = 1e-6, walk_steps: int = 8,
               detours: Sequence[float] = DETOUR_FORCES) -> list[Equilibrium]:
    """The distinct equilibria found for one input set, ordered by potential energy.

    Parameters
    ----------
    robot : pcmkit.Robot
    inputs : (n_inputs,) actuator inputs (m, or rad).
    force, moment : (3,) dead load at the platform point (N, N m).
    starts : int
        Start poses beyond the forward-kinematics solution.
    seed : int
        Seed of the start poses (the result is deterministic for a seed).
    spread : float
        Largest shift of a start pose, times the mean rod length.
    same : float
        Two results whose platform pose (m, and rotation-matrix entries) and tip forces
        (per 100 N) differ by less than this are the same equilibrium.
    walk_steps : int
        Steps from the FK pose to a start pose.
    detours : sequence of float
        Also reach the load along detours: first to the load plus an extra force of each of
        these sizes (N; default DETOUR_FORCES) along +-x, +-y, +-z, then back in steps of at
        most 2 N (the branches a load history can leave the robot on). Empty: none.

    Returns
    -------
    list of Equilibrium
        Lowest energy first; empty if not even the forward kinematics converged.

    Examples
    --------
    >>> import pcmkit
    >>> robot = pcmkit.load_design("keops-delta")
    >>> eqs = robot.equilibria(robot.home_inputs, force=[0, 0, 50], starts=4)
    >>> eqs[0].stable, len(eqs) >= 1
    (True, True)
    """
    if isinstance(starts, bool) or not isinstance(starts, int | np.integer) or starts < 0:
        raise ValueError(f"starts must be an integer >= 0, got {starts!r}")
    if isinstance(walk_steps, bool) or not isinstance(walk_steps, int | np.integer) \
            or walk_steps < 1:
        raise ValueError(f"walk_steps must be an integer >= 1, got {walk_steps!r}")
    for name, value in (("spread", spread), ("same", same)):
        if not (np.isfinite(value) and value >= 0):
            raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
    if not all(np.isfinite(float(d)) and float(d) > 0 for d in detours):
        raise ValueError(f"detours must be forces > 0 (N), got {list(detours)!r}")
    base = robot.forward(inputs, force=force, moment=moment)
    if not base.converged:
        return []
    prob = _S._problem_of(base, "forward", robot)
    found: list[Solution] = [base]
    rng = np.random.default_rng(seed)
    Ls = robot.engine.data.Ls
    ws = _S._Workspace(robot)
    for _ in range(int(starts)):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        angle = rng.uniform(0.0, np.pi)
        shift = rng.normal(size=3)
        shift *= spread * Ls * rng.uniform() ** (1 / 3) / np.linalg.norm(shift)
        pose = (base.position + shift,
                matrix_from_rotation_vector(angle * axis) @ base.rotation_matrix)
        start = _walk(robot, base.state, prob, pose, walk_steps)
        candidates = []
        relaxed, _ = relax_platform(robot, start, prob)
        if relaxed is not None:
            candidates.append(relaxed)
        plain = start.copy()
        plain.lin = None
        plain.prev = None
        candidates.append(plain)
        for cand in candidates:
            r = _S._newton(robot, cand, prob, ws, _S.DEFAULT_TOL, _S.DEFAULT_STEP_TOL, 50)
            if r.converged:
                found.append(_S._build_solution(robot, r, prob, r.iterations))
    found.extend(_detours(robot, inputs, base.force, base.moment, detours))
    distinct: list[Solution] = []
    for sol in found:
        k = _key(sol)
        if all(np.max(np.abs(k - _key(d))) > same for d in distinct):
            distinct.append(sol)
    out = []
    for sol in distinct:
        st = sol.stability
        out.append(Equilibrium(sol, potential_energy(robot, sol.state, sol.force),
                               bool(st is not None and st.stable),
                               int(st.index) if st is not None else -1))
    return sorted(out, key=lambda e: e.energy)

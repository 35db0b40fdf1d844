"""The engine seam: a robot's compiled data, its memos, and the kernel calls everything
above it uses.

Every :class:`~pcmkit.robot.Robot` owns one :class:`Engine` (``robot.engine``). The solver
(:mod:`pcmkit.solve`), the analyses (sensitivities, stability, workspace maps, trajectories)
and the coming ones (dynamics, sweeps) reach the kernels through it:

* ``engine.data``: the :class:`~pcmkit.engine.data.RobotData` the kernels take (read-only);
* ``engine.memo(name, build)``: per-robot constants derived once (column layouts, bounds,
  scratch buffers); the only mutable state of a Robot besides its home memo;
* ``engine.applied_force(force)``: the external force plus the platform weight (the one
  place the weight is added);
* ``engine.base_frames(inputs)``, ``engine.set_bases(nodes, inputs)``: the rod bases;
* ``engine.linearize(...)``: the residual and (condensed) Jacobian of the whole robot;
* ``engine.columns(kind)``, ``engine.column_units(kind)``: the unknowns of a kind of solve
  and the SI size of one scaled unit of each.

docs/architecture.md has the layer picture and where a new analysis plugs in.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..design import Design, RotaryArm
from . import kernels as K
from .data import NewtonSettings, RobotData, compile_design, jacobian_steps, newton_settings

__all__ = ["Engine", "NewtonSettings", "RobotData", "compile_design", "jacobian_steps",
           "newton_settings", "MODE_RESIDUAL", "MODE_STORED", "MODE_FRESH"]

MODE_RESIDUAL, MODE_STORED, MODE_FRESH = K.MODE_RESIDUAL, K.MODE_STORED, K.MODE_FRESH

_T = TypeVar("_T")


class Engine:
    """A design compiled for the kernels, with the per-robot memos of what is derived from it.

    Parameters
    ----------
    design : the immutable Design.
    backend : "numba" (compiled kernels) or "reference" (their NumPy twins,
        :mod:`pcmkit.rod.reference`, where a twin exists).

    Examples
    --------
    >>> import pcmkit
    >>> engine = pcmkit.load_design("keops-delta").engine
    >>> engine.data.n_rods, engine.columns("forward").shape
    (6, (42,))
    """

    def __init__(self, design: Design, backend: str = "numba") -> None:
        if backend == "numba":
            self.kernels: Any = K
        elif backend == "reference":
            from ..rod import reference

            self.kernels = reference
        else:
            raise ValueError(f"backend must be 'numba' or 'reference', got {backend!r}")
        self.backend = backend
        self.design = design
        self.data: RobotData = compile_design(design)
        self.n_inputs = len(design.actuators)
        self.input_units = tuple("rad" if isinstance(a, RotaryArm) else "m"
                                 for a in design.actuators)
        self._memo: dict[Any, Any] = {}
        # the solver asks for these on every solve: plain dicts, no key tuples
        self._columns: dict[str, NDArray[np.int64]] = {}
        self._units: dict[str | None, NDArray[np.float64]] = {}

    def __repr__(self) -> str:
        return f"Engine({self.design.name!r}, backend={self.backend!r})"

    # ------------------------------------------------------------------ memos
    def memo(self, name: Any, build: Callable[[], _T]) -> _T:
        """The value memoised under ``name``, built by ``build()`` on first use.

        Examples
        --------
        >>> import pcmkit
        >>> engine = pcmkit.load_design("keops-delta").engine
        >>> engine.memo("answer", lambda: 42), engine.memo("answer", lambda: 0)
        (42, 42)
        """
        try:
            return self._memo[name]
        except KeyError:
            value = self._memo[name] = build()
            return value

    # ------------------------------------------------------------------ loads and bases
    def applied_force(self, force: NDArray[np.float64]) -> NDArray[np.float64]:
        """The force the rods carry at the platform: ``force`` plus the platform weight.

        Examples
        --------
        >>> import pcmkit, numpy as np
        >>> engine = pcmkit.load_design("keops-delta").engine
        >>> engine.applied_force(np.array([0.0, 0.0, 50.0])).tolist()
        [0.0, 0.0, 50.0]
        """
        return force + self.data.gravity_force

    def base_frames(self, inputs: ArrayLike):
        """Rod bases for given inputs: (position (N, 3), d position / d own input (N, 3),
        free length (N,), d length / d own input (N,)).

        Examples
        --------
        >>> import pcmkit
        >>> pos, dpos, L, dL = pcmkit.load_design("keops-delta").engine.base_frames([0, 0, 0])
        >>> round(float(L[0]), 3)
        0.7
        """
        N = self.data.n_rods
        pos, dpos = np.empty((N, 3)), np.empty((N, 3))
        length, dlength = np.empty(N), np.empty(N)
        self.kernels.base_frames(np.asarray(inputs, dtype=float), self.data, pos, dpos, length,
                                 dlength)
        return pos, dpos, length, dlength

    def set_bases(self, nodes: NDArray[np.float64], inputs: ArrayLike):
        """Write the rod bases of ``inputs`` into node 0 of ``nodes`` (in place).

        Returns (dposition, length, dlength) of :meth:`base_frames`, or None if a rod
        length is not positive (or not finite): no equilibrium exists there.

        Examples
        --------
        >>> import pcmkit
        >>> robot = pcmkit.load_design("keops-delta")
        >>> nodes = robot.home_solution().state.nodes.copy()
        >>> robot.engine.set_bases(nodes, robot.home_inputs) is not None
        True
        """
        pos, dpos, length, dlength = self.base_frames(inputs)
        if not all(0.0 < x < math.inf for x in length.tolist()):  # NaN as well
            return None
        nodes[:, 0, 0:3] = pos
        nodes[:, 0, 3:7] = self.data.base_q
        return dpos, length, dlength

    # ------------------------------------------------------------------ linearisation
    def linearize(self, nodes, position, rotation, dpos, length, dlength, force, moment,
                  mode: int, res, defects, J, Phi, tips, *, nsteps: int | None = None,
                  jac_steps: int | None = None, data: RobotData | None = None):
        """Residual and linearisation of the whole robot at a state (robot_linearize).

        ``nodes`` carry the bases (:meth:`set_bases`); ``force`` is the applied force
        (:meth:`applied_force`). ``mode``: MODE_RESIDUAL, MODE_STORED (chord right-hand
        side with the transition matrices in ``Phi``) or MODE_FRESH (new transition
        matrices into ``Phi``, the Jacobian into ``J``). ``nsteps``/``jac_steps``: RK4
        steps per segment of the state and of the variational equations (default: the
        design's, both); ``data``: other rod parameters (:meth:`with_parameters`).
        Returns the condensed right-hand side (MODE_STORED/MODE_FRESH).

        Examples
        --------
        >>> import numpy as np, pcmkit
        >>> robot = pcmkit.load_design("keops-delta")
        >>> e, st = robot.engine, robot.home_solution().state
        >>> nodes = st.nodes.copy()
        >>> dpos, L, dL = e.set_bases(nodes, st.inputs)
        >>> N, S, nr = e.data.n_rods, e.data.n_segments, e.data.n_z + 6
        >>> res = np.empty(nr)
        >>> _ = e.linearize(nodes, st.position, st.rotation, dpos, L, dL,
        ...                 e.applied_force(np.zeros(3)), np.zeros(3), e.MODE_RESIDUAL, res,
        ...                 np.empty((N, S - 1, 12)), np.zeros((1, 1)),
        ...                 np.zeros((1, 1, 12, 13)), np.empty((N, 13)))
        >>> bool(np.abs(res).max() < 1e-8)
        True
        """
        d = self.data if data is None else data
        S = nodes.shape[1]
        nst = d.n_steps if nsteps is None else nsteps
        return self.kernels.robot_linearize(
            d, nodes, length / S, dlength / S, nst, nst if jac_steps is None else jac_steps,
            dpos, position, rotation, force, moment, mode, res, defects, J, Phi, tips)

    MODE_RESIDUAL, MODE_STORED, MODE_FRESH = MODE_RESIDUAL, MODE_STORED, MODE_FRESH

    def transitions(self, sol: Any, prm: NDArray[np.float64] | None = None):
        """A solution's states on its RK4 grid and the transition matrix of every grid step.

        Each step is integrated in as many sub-steps as the stiffest rod needs there
        (:func:`pcmkit.rod.stability.substeps`), with the rod parameters ``prm`` (default the
        design's; the stability check passes its own). What the stability check and the
        vibration modes build on.

        Parameters
        ----------
        sol : Solution
            A converged solution of this robot.
        prm : (N, 10) array, optional

        Returns
        -------
        s : (N, n + 1) arc lengths of the grid, m.
        Y : (N, n + 1, 13) states on it.
        Phi : (N, n, 12, 13) transition matrices of the steps (the last column: the
            inhomogeneous part).

        Examples
        --------
        >>> import pcmkit
        >>> robot = pcmkit.load_design("keops-delta")
        >>> s, Y, Phi = robot.engine.transitions(robot.home_solution())
        >>> Y.shape[1] == s.shape[1] == Phi.shape[1] + 1, Phi.shape[2:]
        (True, (12, 13))
        """
        from ..rod.stability import max_substeps  # the rod's physics, a layer above

        d = self.data
        prm = d.prm if prm is None else prm
        st = sol.state
        s, Y = sol._arrays[0], sol._arrays[1]
        N, n = d.n_rods, Y.shape[1] - 1
        sub = max(max_substeps(Y[i, :n], float(s[i, -1]) / n, prm[i]) for i in range(N))
        _, dpos, length, dlength = self.base_frames(st.inputs)
        nodes = np.ascontiguousarray(Y[:, :n])
        nr = d.n_z + 6
        Phi = np.empty((N, n, 12, 13))
        self.linearize(
            nodes, st.position, st.rotation, dpos, length, dlength,
            self.applied_force(sol.force), sol.moment, MODE_FRESH, np.empty(nr),
            np.empty((N, max(n - 1, 0), 12)), np.empty((nr, nr + d.n_inputs)), Phi,
            np.empty((N, 13)), nsteps=sub, jac_steps=sub,
            data=None if prm is d.prm else self.with_parameters(prm))
        return s, Y, Phi

    def with_parameters(self, prm: NDArray[np.float64]) -> RobotData:
        """The robot's data with other rod parameters (N, 10), e.g. stiffer sub-stepped rods.

        Examples
        --------
        >>> import pcmkit
        >>> e = pcmkit.load_design("keops-delta").engine
        >>> e.with_parameters(e.data.prm * 2).prm.flags.writeable
        False
        """
        prm = np.array(prm, dtype=float, order="C")
        if prm.shape != self.data.prm.shape:
            raise ValueError(f"prm must have shape {self.data.prm.shape}, got {prm.shape}")
        prm.setflags(write=False)
        return self.data._replace(prm=prm)

    # ------------------------------------------------------------------ unknowns
    def columns(self, kind: str) -> NDArray[np.int64]:
        """Indices of the unknowns of a kind of solve ("forward" or "inverse") among the
        columns of the full Jacobian [rod unknowns, p_P, phi_P, inputs] (memoised).

        Examples
        --------
        >>> import pcmkit
        >>> pcmkit.load_design("keops-delta").engine.columns("inverse")[-3:].tolist()
        [42, 43, 44]
        """
        cols = self._columns.get(kind)
        if cols is None:
            cols = self._columns[kind] = self._columns_of(kind)
            cols.setflags(write=False)
        return cols

    def _columns_of(self, kind: str) -> NDArray[np.int64]:
        Nz = self.data.n_z
        z = np.arange(Nz)
        if kind == "forward":
            return np.concatenate([z, Nz + np.arange(6)])
        inputs = Nz + 6 + np.arange(self.n_inputs)
        if self.design.principal == "position":
            return np.concatenate([z, Nz + 3 + np.arange(3), inputs])
        return np.concatenate([z, inputs])

    def column_units(self, kind: str | None = None) -> NDArray[np.float64]:
        """SI size of one scaled unit of every column of the full Jacobian, or of the
        columns of one kind of solve (memoised).

        Examples
        --------
        >>> import pcmkit
        >>> e = pcmkit.load_design("keops-delta").engine
        >>> float(e.column_units()[3]) == e.data.Ls   # a moment unknown: N m per scaled N
        True
        """
        units = self._units.get(kind)
        if units is None:
            units = (self._column_units_of() if kind is None
                     else self.column_units()[self.columns(kind)])
            units.setflags(write=False)
            self._units[kind] = units
        return units

    def _column_units_of(self) -> NDArray[np.float64]:
        d = self.data
        Ls = d.Ls
        u = np.ones(d.n_z + 6 + self.n_inputs)
        for i in range(d.n_rods):
            o = d.z_off[i]
            u[o + 3:o + d.nz[i]] = Ls  # moments: N m per scaled N
        u[d.n_z + 3:d.n_z + 6] = 1.0 / Ls  # rotation: rad per scaled m
        for j, unit in enumerate(self.input_units):
            if unit == "rad":
                u[d.n_z + 6 + j] = 1.0 / Ls
        return u

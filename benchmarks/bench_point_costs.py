"""What one wavefront point costs, kernel by kernel (issue 5's per-point budget).

At a converged IK point of a design (keops-delta by default), times the compiled kernels a
wavefront point calls: a chord evaluation (residual with stored transition matrices), the
residual alone, the solver's fresh Jacobian (its RK4 steps for the variational equations),
the exact Jacobian (all steps), the 42 x 42 LU and a solve with it, the extreme singular
values of a solver Jacobian, and the rod strains; each as the best of 5 repeats of a loop,
and as a ratio to the chord evaluation measured in the same run (the machine is noisy).

    python benchmarks/bench_point_costs.py
    python benchmarks/bench_point_costs.py --design rotational-delta --position 0.02,0.01,0.70
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

import pcmkit  # noqa: E402
from pcmkit.analysis import workspace as W  # noqa: E402
from pcmkit.engine import kernels as K  # noqa: E402


def _best(f, loops: int, repeats: int = 5) -> float:
    """Best time per call of f, us (one call first: loading, caches)."""
    f()
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(loops):
            f()
        best = min(best, (time.perf_counter() - t0) / loops)
    return best * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--design", default="keops-delta")
    parser.add_argument("--position", default="0.03,0.01,0.42",
                        help="platform position of the IK point, m (x,y,z)")
    parser.add_argument("--loops", type=int, default=2000)
    args = parser.parse_args()
    robot = pcmkit.load_design(args.design)
    sol = robot.inverse([float(v) for v in args.position.split(",")])
    if not sol.converged:
        raise SystemExit(f"the IK at {args.position} did not converge: {sol.message}")
    lay = robot.engine.data
    comp = W._Compiled(robot, W.LoadCase("no_load"), W.WavefrontOptions(0.01))
    st = sol.state
    N, S, n, nr = lay.n_rods, lay.n_segments, robot.n_inputs, comp.c.nr
    nodes, inputs, R = st.nodes.copy(), st.inputs.copy(), st.rotation.copy()
    p = np.array(sol.position, dtype=float)
    res, defects = np.empty(nr), np.empty((N, max(S - 1, 0), 12))
    J, Phi = np.zeros((nr, nr + n)), np.empty(st.lin.Phi.shape)
    tips, pos, dpos = np.empty((N, 13)), np.empty((N, 3)), np.empty((N, 3))
    length, dlength, out = np.empty(N), np.empty(N), np.empty(2)
    none = np.zeros((1, 1))

    def ev(mode, steps, Jm):
        return K._eval_into(nodes, inputs, p, R, mode, lay, steps, comp.force, comp.moment,
                            res, defects, Jm, Phi, tips, pos, dpos, length, dlength, out)

    ev(K.MODE_FRESH, lay.n_steps, J)
    A = np.ascontiguousarray(J[:, comp.icol] * comp.units[comp.icol])
    piv = np.zeros(len(comp.icol), dtype=np.int64)
    LU = A.copy()
    K.lu_factor(LU, piv)
    b, x = np.ones(nr), np.empty(nr)
    work = np.empty(K.sv_work_size(nr, nr))
    kp = S * lay.n_steps + 1
    Y, strain, curv = np.empty((N, kp, 13)), np.empty((N, kp)), np.empty((N, kp, 3))
    L = args.loops
    def chord_eval():
        return ev(K.MODE_STORED, lay.jac_steps, none)

    chord = _best(chord_eval, L)
    rows = [
        ("chord evaluation (residual + stored transition matrices)", chord),
        ("residual alone", _best(lambda: ev(K.MODE_RESIDUAL, lay.jac_steps, none), L)),
        (f"solver Jacobian ({lay.jac_steps} RK4 steps for the variational equations)",
         _best(lambda: ev(K.MODE_FRESH, lay.jac_steps, J), L // 4)),
        (f"exact Jacobian ({lay.n_steps} steps)",
         _best(lambda: ev(K.MODE_FRESH, lay.n_steps, J), L // 4)),
        (f"LU of the {nr} x {nr} IK Jacobian", _best(lambda: K.lu_factor(A.copy(), piv), L)),
        ("a solve with that LU", _best(lambda: K.lu_solve(LU, piv, b, x), L)),
        ("its extreme singular values", _best(lambda: K.sv_extremes(A, work), L)),
        ("rod strains (states along the rods)", _best(lambda: K.rod_shapes(
            nodes, length / S, lay.n_steps, lay.prm, lay.outer_radius, Y, strain, curv), L)),
    ]
    chord = min(chord, _best(chord_eval, L))  # the baseline again, after the others
    rows[0] = (rows[0][0], chord)
    print(f"design {robot.name}, IK point {args.position} m, {N} rods x {S} segments x "
          f"{lay.n_steps} RK4 steps, {nr} unknowns; best of 5 x loops:")
    for label, us in rows:
        print(f"  {label}: {us:7.1f} us  ({us / chord:5.2f} x the chord evaluation)")


if __name__ == "__main__":
    main()

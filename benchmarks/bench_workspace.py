"""Benchmark of the workspace wavefront (issue 5's performance target).

Runs the full workspace of a design under no load on a 10 mm grid over its whole reachable
height (found by solving along the axis), in parallel lanes (this process and jobs - 1
worker processes), and prints the IK points per second, the per-point split (IK solve /
singularity measures and checks), the fresh Jacobian evaluations and mean Newton
iterations per point, the share of the time spent on points that fail, and the wall time.
The target was >= 5000 points/s and <= 60 s wall on 2 cores.

Before that it compares, in this process and on the 3 planes about the home height, the
per-point path with the reference path it replaced (``sensitivities()`` per point, warm
starts with the parent solve's own last linearisation), alternating A B A B so that the
ratio is measured under the same machine load.

    python benchmarks/bench_workspace.py                 # keops-delta, 10 mm, all cores
    python benchmarks/bench_workspace.py --quick         # only the same-run comparison
    python benchmarks/bench_workspace.py --design rotational-delta --limits all

Run it once at a time: the machine's 2 cores are shared.
"""

from __future__ import annotations

import argparse
import os
import time
from dataclasses import replace

# one BLAS thread in this process too, as in the worker processes (workspace_map() sets the
# same for them): idle OpenBLAS threads otherwise compete with the compiled solver for the cores
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

import pcmkit  # noqa: E402
from pcmkit.analysis import workspace as W  # noqa: E402
from pcmkit.analysis.workspace import (  # noqa: E402
    LIMITS,
    LoadCase,
    WavefrontOptions,
    axis_range,
    workspace_map,
)


def _planes(robot, zs, opts: WavefrontOptions, reference: bool) -> dict:
    """Solve planes in this process with the reference or the current per-point path."""
    W._REFERENCE_PATH = reference
    try:
        t0 = time.perf_counter()
        planes = [W.solve_plane(robot, float(z), LoadCase("no_load"), opts) for z in zs]
        wall = time.perf_counter() - t0
    finally:
        W._REFERENCE_PATH = False
    cat = {k: np.concatenate([p[k] for p in planes]) for k in planes[0]}
    solved = cat["solver_status"] >= 0
    return {"wall": wall, "points": int(solved.sum()),
            "reachable": int((cat["stop_reason"] == 0).sum()),
            "reasons": tuple(np.bincount(cat["stop_reason"][solved], minlength=9)),
            "ms": 1e3 * cat["seconds"][solved].mean(),
            "ms_solve": 1e3 * cat["solve_seconds"][solved].mean(),
            "jacobians": cat["jacobians"][solved].mean(),
            "iterations": cat["iterations"][solved].mean()}


def compare(robot, zs, opts: WavefrontOptions, rounds: int = 3) -> None:
    """Print reference path vs current path, alternating (same-run ratio)."""
    runs: dict[bool, list[dict]] = {True: [], False: []}
    for _ in range(rounds):
        for ref in (True, False):
            runs[ref].append(_planes(robot, zs, opts, ref))
    print(f"same-run comparison, one process, {len(zs)} planes z = "
          + ", ".join(f"{z:.3f}" for z in zs) + f" m, {rounds} rounds A B (A: reference):")
    for ref, label in ((True, "reference path (sensitivities, parent's own J)"),
                       (False, "current path (compiled plane, tangent start, fresh J)")):
        best = min(runs[ref], key=lambda x: x["ms"])
        print(f"  {label}: {best['points']} points ({best['reachable']} reachable), "
              f"{best['ms']:.2f} ms/point in the best round (IK solve {best['ms_solve']:.2f} "
              f"+ measures and checks {best['ms'] - best['ms_solve']:.2f}), "
              f"{best['jacobians']:.2f} fresh Jacobians/point, "
              f"{best['iterations']:.2f} iterations/point")
    ratios = [a["ms"] / b["ms"] for a, b in zip(runs[False], runs[True], strict=True)]
    print("  time per point, current / reference, per round: "
          + ", ".join(f"{x:.3f}" for x in ratios) + f" (median {np.median(ratios):.3f})")
    same = runs[True][-1]["reasons"] == runs[False][-1]["reasons"]
    print(f"  stop-reason counts identical: {same}"
          + ("" if same else f" (reference {runs[True][-1]['reasons']}, "
                             f"current {runs[False][-1]['reasons']})"))


def compare_measures(robot, opts: WavefrontOptions, batches: int = 7) -> None:
    """Print the per-point measures and checks alone, reference vs current path, on the same
    converged solutions (interleaved batches; the fastest batch of each, robust to load)."""
    z0 = float(robot.home_solution().position[2])
    h = opts.step
    sols = [robot.inverse([i * h, j * h, z0]) for i in range(-3, 4) for j in range(-3, 4)]
    sols = [s for s in sols if s.converged]
    best = {True: np.inf, False: np.inf}
    for _ in range(batches):
        for ref in (True, False):
            W._REFERENCE_PATH = ref
            fresh = [replace(s) for s in sols]  # no rod states cached from the last batch
            try:
                t0 = time.perf_counter()
                for s in fresh:
                    W._with_linearization(s, W._assess(robot, s, None, opts)[2])
                best[ref] = min(best[ref], (time.perf_counter() - t0) / len(sols))
            finally:
                W._REFERENCE_PATH = False
    print(f"measures and checks of a converged point alone ({len(sols)} solutions, fastest of "
          f"{batches} interleaved batches): reference {best[True] * 1e3:.3f} ms, current "
          f"{best[False] * 1e3:.3f} ms (ratio {best[False] / best[True]:.3f})")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--design", default="keops-delta")
    parser.add_argument("--step", type=float, default=0.01, help="grid spacing, m (0.01)")
    parser.add_argument("--limits", default="actuator_range",
                        help="comma list, 'all' or 'none' (default actuator_range, as the paper)")
    parser.add_argument("--jobs", type=int, default=None,
                        help="lanes: this process + jobs - 1 workers (all cores)")
    parser.add_argument("--max-iterations", type=int, default=12)
    parser.add_argument("--max-jacobians", type=int, default=8,
                        help="fresh Jacobians per warm-started point (8, the default of the API)")
    parser.add_argument("--stall-limit", type=int, default=2,
                        help="fresh Jacobians in a row without progress before a point gives "
                             "up (2, the default of the API; 0: never)")
    parser.add_argument("--quick", action="store_true",
                        help="only the same-run comparison on 3 planes about the home height")
    parser.add_argument("--no-compare", action="store_true", help="skip the comparison")
    parser.add_argument("--rounds", type=int, default=3, help="A B rounds of the comparison")
    args = parser.parse_args()
    limits = (LIMITS if args.limits == "all" else () if args.limits == "none"
              else tuple(args.limits.split(",")))
    robot = pcmkit.load_design(args.design)
    import xarray  # noqa: F401  # imported once per process (~0.3 s), as the kernels load
    opts = WavefrontOptions(args.step, limits=limits, max_iterations=args.max_iterations,
                            max_jacobians=args.max_jacobians, stall_limit=args.stall_limit)
    z0 = float(robot.home_solution().position[2])
    # load the compiled kernels (solver, wavefront: ~0.2 s from numba's cache) before timing;
    # the forked workers inherit them
    W.solve_plane(robot, z0, LoadCase("no_load"), replace(opts, step=0.04, max_radius=0.05))
    if not args.no_compare:
        zs = z0 + np.array([-1, 0, 1]) * args.step
        for ref in (True, False):  # warm-up of both paths (first calls, caches), not counted
            _planes(robot, zs[:1], opts, ref)
        compare(robot, zs, opts, args.rounds)
        compare_measures(robot, opts)
    if args.quick:
        return
    t0 = time.perf_counter()
    z = axis_range(robot, args.step, opts=opts)
    t_axis = time.perf_counter() - t0
    stats: dict = {}
    t1 = time.perf_counter()
    ds = workspace_map(robot, z, args.step, limits=limits, max_iterations=args.max_iterations,
                       max_jacobians=args.max_jacobians, stall_limit=args.stall_limit,
                       jobs=args.jobs, stats=stats)
    wall = time.perf_counter() - t1
    jobs = args.jobs or os.cpu_count()
    reach = int(ds["reachable"].sum())
    n = stats["points"]
    print(f"design {robot.name}, no load, grid {args.step * 1e3:g} mm, limits "
          f"{','.join(limits) or 'none'}, {jobs} lanes (this process + {jobs - 1} workers)")
    print(f"planes: {len(z)} (z = {z[0]:.3f} .. {z[-1]:.3f} m; axis search {t_axis:.1f} s)")
    print(f"IK points solved: {n} ({reach} reachable, {stats['failed']} did not converge)")
    print(f"wall time: {wall:.1f} s  ->  {n / wall:.0f} points/s "
          f"(target >= 5000 points/s, <= 60 s)")
    per_point = stats["seconds_points"] / n * 1e3
    solve = stats["seconds_solve"] / n * 1e3
    print(f"time per point (one process): {per_point:.2f} ms = IK solve {solve:.2f} ms + "
          f"singularity measures and checks {per_point - solve:.2f} ms")
    print(f"fresh Jacobian evaluations per point: {stats['jacobians'] / n:.2f} (solver + 1 for "
          f"the measures of a converged point; {stats['jacobians_failed']} of "
          f"{stats['jacobians']} on points that fail)")
    print(f"mean Newton iterations per point: {stats['mean_iterations']:.2f} (converged points "
          f"{stats['mean_iterations_converged']:.2f}; cap {args.max_iterations} iterations, "
          f"{args.max_jacobians} fresh Jacobians)")
    share = stats["seconds_failed"] / stats["seconds_points"] if stats["seconds_points"] else 0
    print(f"share of the solve time spent on points that fail: {100 * share:.1f} %")


if __name__ == "__main__":
    main()

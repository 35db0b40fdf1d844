"""Benchmark of the vibration modes at an equilibrium (prints CPU times, asserts nothing).

Usage::

    python benchmarks/bench_modes.py [--repeat N]

For each built-in design, at its home solution, in this process, CPU time
(``time.process_time``: the machine may be shared), the best of ``N`` calls after one
unmeasured call (compiling and caching do not count):

* ``pcmkit.analysis.modes(robot, sol, count=6)``, the whole call;
* ``robot.engine.transitions(sol)``, the part that integrates the variational equations
  (the rest is the sparse assembly of the mass and stiffness and ARPACK's shift-invert);
* one warm FK solve at the same inputs, and the ratio of a modes call to it;
* with ``--ab-threads``: a modes call with ARPACK's BLAS on one thread (what ``modes`` does)
  against the same call with BLAS on its default threads, alternated, and the ratio.

Issue 22's target for a modes call is 20 ms.
"""

from __future__ import annotations

import argparse
import contextlib
import time

import pcmkit
from pcmkit.analysis import modes, vibration


def cpu(fn, repeat: int) -> float:
    """Smallest CPU time of ``repeat`` calls, s (after one unmeasured call)."""
    fn()
    best = float("inf")
    for _ in range(repeat):
        t = time.process_time()
        fn()
        best = min(best, time.process_time() - t)
    return best


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--ab-threads", action="store_true",
                    help="also time modes with BLAS on its default threads (alternated)")
    args = ap.parse_args()
    print(f"{'design':<20} {'modes (ms)':>11} {'transitions (ms)':>17} {'warm FK (ms)':>13} "
          f"{'modes / FK':>11}")
    for name in pcmkit.builtin_designs():
        robot = pcmkit.load_design(name)
        sol = robot.home_solution()
        t_modes = cpu(lambda: modes(robot, sol, count=6), args.repeat)  # noqa: B023
        t_tr = cpu(lambda: robot.engine.transitions(sol), args.repeat)  # noqa: B023
        t_fk = cpu(lambda: robot.forward(sol.inputs, guess=sol), args.repeat)  # noqa: B023
        print(f"{name:<20} {t_modes * 1e3:11.1f} {t_tr * 1e3:17.1f} {t_fk * 1e3:13.2f} "
              f"{t_modes / t_fk:11.0f}")
    if args.ab_threads:
        _ab_threads(args.repeat)
    return 0


def _ab_threads(repeat: int) -> None:
    one = vibration._one_blas_thread
    print(f"\n{'design':<20} {'one thread (ms)':>16} {'default (ms)':>13} {'default / one':>14}")
    for name in pcmkit.builtin_designs():
        robot = pcmkit.load_design(name)
        sol = robot.home_solution()
        a, b = [], []
        for _ in range(repeat):  # alternated: the machine's load falls on both alike
            for limit, out in ((one, a), (contextlib.nullcontext, b)):
                vibration._one_blas_thread = limit
                modes(robot, sol, count=6)
                time.sleep(0.5)  # idle BLAS threads spin a while: their CPU is not this call's
                out.append(cpu(lambda: modes(robot, sol, count=6), 1))  # noqa: B023
        vibration._one_blas_thread = one
        ta, tb = min(a), min(b)
        print(f"{name:<20} {ta * 1e3:16.1f} {tb * 1e3:13.1f} {tb / ta:14.2f}")


if __name__ == "__main__":
    raise SystemExit(main())

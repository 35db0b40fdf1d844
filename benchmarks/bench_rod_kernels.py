"""Benchmark of the rod state integration per segment-step (prints CPU times, asserts nothing).

Usage::

    python benchmarks/bench_rod_kernels.py [--columns 240] [--steps 4] [--repeat 2000]

``pcmkit.engine.kernels._integrate_batch``, the solver's map of every segment's state (the
residual of every Newton step goes through it), on ``--columns`` segments (240: stewart-gough's
6 rods of 40 segments) of one kind of rod, ``--steps`` RK4 steps each, in this process: CPU
time (``time.process_time``) per segment and RK4 step, the best of five batches of
``--repeat`` calls, after one unmeasured call. The kinds: Kirchhoff without distributed load
(the specialised kernel), Cosserat (shear and extension) without distributed load, and a
Cosserat rod under a distributed load (the general kernel); the ratio to the Kirchhoff one.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from pcmkit.engine import kernels as K
from pcmkit.rod.cantilever import rod_parameters

EI, GJ, EA = 0.0456, 0.0351, 1.0e4


def _states(m: int, rng: np.random.Generator) -> np.ndarray:
    Y = np.zeros((13, m))
    q = rng.normal(size=(4, m))
    Y[3:7] = q / np.linalg.norm(q, axis=0)
    Y[7:10] = rng.normal(scale=5.0, size=(3, m))
    Y[10:13] = rng.normal(scale=0.2, size=(3, m))
    return Y


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--columns", type=int, default=240)
    ap.add_argument("--steps", type=int, default=4)
    ap.add_argument("--repeat", type=int, default=2000)
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    kinds = {
        "kirchhoff, no distributed load": rod_parameters(EI, GJ, EA, 0.38 * EA, (0, 0, 0),
                                                         "kirchhoff"),
        "cosserat, no distributed load": rod_parameters(EI, GJ, EA, 0.38 * EA, (0, 0, 0),
                                                        "cosserat"),
        "cosserat, distributed load": rod_parameters(EI, GJ, EA, 0.38 * EA, (0, 0, -0.5),
                                                     "cosserat"),
    }
    Y0 = _states(args.columns, rng)
    hs = np.full(args.columns, 0.0175 / args.steps)
    base = None
    print(f"{'rod':<34} {'ns per segment-step':>20} {'/ kirchhoff':>12}")
    for name, prm in kinds.items():
        P = np.repeat(np.asarray(prm, dtype=float)[:, None], args.columns, axis=1)
        Y = Y0.copy()
        K._integrate_batch(Y, hs, args.steps, P)
        best = float("inf")
        for _ in range(5):
            t = time.process_time()
            for _ in range(args.repeat):
                Y[:] = Y0
                K._integrate_batch(Y, hs, args.steps, P)
            best = min(best, time.process_time() - t)
        ns = best / (args.repeat * args.columns * args.steps) * 1e9
        base = ns if base is None else base
        print(f"{name:<34} {ns:20.1f} {ns / base:12.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

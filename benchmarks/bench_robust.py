"""Benchmark of the stability check and the robust fallbacks (prints CPU times, asserts nothing).

Usage::

    python benchmarks/bench_robust.py

Measured, in this process, CPU time (``time.process_time``: the machine may be shared), after
one unmeasured run of each so that compiling and caching do not count:

* ``sol.stability`` of each built-in design's FK at the home inputs (50 N along the rods;
  stewart-gough 0.5 N), against one warm FK solve of the same design (the ratio);
* cold FK of keops-delta at the home inputs under Fy = 10 N (two folds: the snap path);
* cold FK of keops-delta with 0.5 mm rods under Fz = 50 N (the uncondensed Newton);
* a solve that finds no equilibrium: keops-delta, Fz = -10 kN warm from Fz = 20 N;
* ``pcmkit.solve_rod`` of a 0.7 m, 1 mm Nitinol rod under a 50 N side force;
* reach of a cold IK: stewart-gough, 25 random input sets within +-0.15 m of home (seed 0),
  the FK of each, then a cold IK at the pose it reached: how many converge (and stable).
"""

from __future__ import annotations

import importlib.resources
import time

import numpy as np

import pcmkit
from pcmkit.design import loads_design
from pcmkit.robot import Robot


def cpu(fn, repeat: int = 3) -> float:
    """Smallest CPU time of ``repeat`` calls, s."""
    best = float("inf")
    for _ in range(repeat):
        t = time.process_time()
        fn()
        best = min(best, time.process_time() - t)
    return best


def _stability_and_warm(robot, force) -> tuple[float, float]:
    """CPU s of a fresh stability check at the home FK, and of one warm FK solve."""
    from pcmkit import solve as S

    sol = robot.forward(robot.home_inputs, force=force)
    prob = S._problem_of(sol, "forward", robot)

    def check():
        res = S._NewtonResult(sol.state.copy(), True, "converged", "", 0, 0.0)
        return S._build_solution(robot, res, prob, 0).stability

    check()  # caches loaded once
    return cpu(check), cpu(lambda: robot.forward(robot.home_inputs, force=force, guess=sol))


def main() -> int:
    print("stability check (sol.stability, computed anew each time) against a warm FK solve:")
    for name in pcmkit.builtin_designs():
        robot = pcmkit.load_design(name)
        force = [0, 0, -0.5] if name == "stewart-gough" else [0, 0, 50]
        t_st, t_fk = _stability_and_warm(robot, force)
        print(f"  {name:<18} {t_st * 1e3:7.1f} ms   warm FK {t_fk * 1e3:6.2f} ms   "
              f"ratio {t_st / t_fk:6.0f}")
    keops = pcmkit.load_design("keops-delta")
    keops.forward(keops.home_inputs, force=[0, 10, 0])
    t = cpu(lambda: keops.forward(keops.home_inputs, force=[0, 10, 0]), 2)
    print(f"cold FK keops-delta, Fy = 10 N (snaps past two folds): {t:.2f} s")
    text = (importlib.resources.files("pcmkit.design") / "builtin" / "keops-delta.toml"
            ).read_text()
    thin = Robot(loads_design(text.replace("radius = 0.001               # m",
                                           "radius = 0.0005   # m")))
    thin.forward(thin.home_inputs, force=[0, 0, 50])
    t = cpu(lambda: thin.forward(thin.home_inputs, force=[0, 0, 50]), 2)
    print(f"cold FK keops-delta with 0.5 mm rods, Fz = 50 N (uncondensed Newton): {t:.2f} s")
    g = keops.forward(keops.home_inputs, force=[0, 0, 20])
    t = cpu(lambda: keops.forward(keops.home_inputs, force=[0, 0, -1e4], guess=g), 2)
    print(f"a solve with no equilibrium found (Fz = -10 kN from Fz = 20 N): {t:.2f} s")
    rod = dict(radius=0.001, youngs_modulus=58e9, tip_force=[50, 0, 0])
    pcmkit.solve_rod(0.7, **rod)
    t = cpu(lambda: pcmkit.solve_rod(0.7, **rod))
    print(f"solve_rod, 0.7 m x 1 mm Nitinol, 50 N side force: {t * 1e3:.0f} ms")
    sg = pcmkit.load_design("stewart-gough")
    rng = np.random.default_rng(0)
    reached = solved = stable = 0
    t = time.process_time()
    for _ in range(25):
        fk = sg.forward(sg.home_inputs + rng.uniform(-0.15, 0.15, size=6))
        if not fk.converged:
            continue
        reached += 1
        ik = sg.inverse(fk.position, orientation=fk.quaternion)
        solved += bool(ik.converged)
        stable += bool(ik.converged and ik.stable)
    print(f"cold IK of stewart-gough at {reached} poses its FK reached: {solved} converge "
          f"({stable} stable), {time.process_time() - t:.1f} s in all")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""What the workspace's stability check and bisected steps cost, and what they change.

Solves the same planes in this process with the wavefront's defaults (``stability="fast"``,
``max_bisections=2``) and with both switched off (the map as it was before them),
alternating A B A B so that the ratio is measured under the same machine load, in CPU
time. Prints, per setting, the points solved, the reachable points, the stop reasons and
the CPU time per solved point (the seeds' cold solves included), and the same with only
one of the two switched on.

    python benchmarks/bench_map_checks.py                        # keops-delta, 10 mm
    python benchmarks/bench_map_checks.py --design stewart-gough --step 0.02
    python benchmarks/bench_map_checks.py --force 10,0,50 --rounds 2
    python benchmarks/bench_map_checks.py --what-they-change   # the grid and Fy = 10 N cases

``--what-they-change`` instead prints what the two change: the points the 20 mm map of
keops-delta with 1.5 mm rods under Fz = 50 N (z = 0.46 m) reaches on its own nodes against
the 10 and 5 mm maps, with and without bisections, and the reachable points of the
Fy = 10 N plane through the loaded home pose at 10 mm (stop reasons included).

Run it once at a time: the machine's 2 cores are shared.
"""

from __future__ import annotations

import argparse
import os
import time

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

import pcmkit  # noqa: E402
from pcmkit.analysis.workspace import (  # noqa: E402
    STOP_REASONS,
    LoadCase,
    WavefrontOptions,
    solve_plane,
)


def _run(robot, zs, load, opts) -> dict:
    t0 = time.process_time()
    planes = [solve_plane(robot, float(z), load, opts) for z in zs]
    cpu = time.process_time() - t0
    reason = np.concatenate([p["stop_reason"] for p in planes])
    solved = np.concatenate([p["solver_status"] for p in planes]) >= 0
    return {"cpu": cpu, "points": int(solved.sum()), "reachable": int((reason == 0).sum()),
            "reasons": {STOP_REASONS[k]: int(v)
                        for k, v in enumerate(np.bincount(reason, minlength=len(STOP_REASONS)))
                        if v}}


def _what_they_change() -> None:
    import importlib.resources

    from pcmkit.analysis.workspace import loaded_home
    from pcmkit.design import loads_design
    from pcmkit.robot import Robot

    text = (importlib.resources.files("pcmkit.design") / "builtin" / "keops-delta.toml"
            ).read_text()
    thin = Robot(loads_design(text.replace("radius = 0.001               # m",
                                           "radius = 0.00075   # m")))
    load = LoadCase.from_wrench([0, 0, 50])
    print("keops-delta, 1.5 mm rods, Fz = 50 N, z = 0.46 m: reachable grid nodes of the "
          "20 mm grid")
    for bis in (0, 2):
        counts = []
        for step in (0.02, 0.01, 0.005):
            p = solve_plane(thin, 0.46, load, WavefrontOptions(
                step, limits=("actuator_range",), max_bisections=bis))
            k = round(0.02 / step)
            ok = p["stop_reason"] == 0
            counts.append(int(np.sum(ok & (p["i"] % k == 0) & (p["j"] % k == 0))))
        print(f"  max_bisections = {bis}: 20 mm map {counts[0]}, 10 mm map {counts[1]}, "
              f"5 mm map {counts[2]}")
    robot = pcmkit.load_design("keops-delta")
    fy = LoadCase.from_wrench([0, 10, 0])
    home = loaded_home(robot, fy)
    p = solve_plane(robot, float(home.position[2]), fy,
                    WavefrontOptions(0.01, limits=("actuator_range",)))
    reasons = {STOP_REASONS[k]: int(v)
               for k, v in enumerate(np.bincount(p["stop_reason"], minlength=len(STOP_REASONS)))
               if v}
    print(f"keops-delta, Fy = 10 N: loaded home pose {np.round(home.position, 4)} m (stable: "
          f"{home.stable}); its plane at 10 mm: {reasons}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--design", default="keops-delta")
    ap.add_argument("--step", type=float, default=0.01, help="grid step, m (0.01)")
    ap.add_argument("--force", default="0,0,0", help="platform force, N (0,0,0)")
    ap.add_argument("--planes", type=int, default=3,
                    help="planes about the home height, 0.02 m apart (3)")
    ap.add_argument("--rounds", type=int, default=3, help="alternated rounds (3)")
    ap.add_argument("--what-they-change", action="store_true",
                    help="print what the checks change instead of timing them")
    args = ap.parse_args()
    if args.what_they_change:
        _what_they_change()
        return
    robot = pcmkit.load_design(args.design)
    z0 = float(robot.home_solution().position[2])
    zs = z0 + 0.02 * (np.arange(args.planes) - (args.planes - 1) // 2)
    load = LoadCase.from_wrench([float(v) for v in args.force.split(",")])
    settings = {
        "off": WavefrontOptions(args.step, limits=("actuator_range",), stability="off",
                                max_bisections=0),
        "stability only": WavefrontOptions(args.step, limits=("actuator_range",),
                                           max_bisections=0),
        "bisections only": WavefrontOptions(args.step, limits=("actuator_range",),
                                            stability="off"),
        "defaults": WavefrontOptions(args.step, limits=("actuator_range",)),
    }
    for opts in settings.values():  # compile and warm up outside the timing
        solve_plane(robot, z0, load, WavefrontOptions(0.05, limits=opts.limits,
                                                       stability=opts.stability,
                                                       max_bisections=opts.max_bisections,
                                                       max_radius=0.06))
    cpu = {k: [] for k in settings}
    last = {}
    for _ in range(args.rounds):
        for name, opts in settings.items():
            r = _run(robot, zs, load, opts)
            cpu[name].append(r["cpu"] / max(r["points"], 1))
            last[name] = r
    print(f"{args.design}, {args.step * 1e3:g} mm, F = {args.force} N, planes "
          f"{', '.join(f'{z:.3f}' for z in zs)} m, {args.rounds} alternated rounds")
    for name, r in last.items():
        print(f"  {name:15s}: {r['points']} points, {r['reachable']} reachable, "
              f"{min(cpu[name]) * 1e6:.0f} us CPU per point (best of {args.rounds}); "
              f"{r['reasons']}")
    for name in list(settings)[1:]:
        ratio = np.median(np.array(cpu[name]) / np.array(cpu["off"]))
        print(f"  CPU per point, {name} / off: {ratio:.2f} (median of the paired rounds)")


if __name__ == "__main__":
    main()

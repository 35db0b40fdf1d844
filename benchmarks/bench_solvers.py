"""Benchmark of the FK/IK solvers (not a test: prints medians and ratios, asserts nothing).

Usage::

    python benchmarks/bench_solvers.py            # full run (under a minute)
    python benchmarks/bench_solvers.py --quick    # fewer samples

For keops-delta and stewart-gough it prints: warm-started FK and IK per-solve medians along
a path of 1 mm steps, converged to 1e-9 (m, N, scaled), with Newton iterations; the error of
the converged pose against a fine-step (8x) reference; cold FK (no guess) over random
reachable inputs: median time, continuation steps, fresh Jacobians, and success (defined in
SUCCESS, printed) with its parts counted separately; the ratio against the plain-NumPy
reference kernels run in the same process; and, for stewart-gough, the ICRA 2015 benchmark
path (start (0, 0.02, 0.48) m, level platform, +1 mm in y and z per solve, reversing every
100 solves) in solves/s; and the cost of all sensitivities (pcmkit.analysis.sensitivities)
relative to one warm FK solve.
Every time is measured here, in this process: compare ratios, not absolute numbers.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import pcmkit


def _timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def _triangle(k, amplitude=30):
    """Triangle wave in steps: 0, 1, ..., amplitude, ..., 0, ..., -amplitude, ..."""
    period = 4 * amplitude
    k = k % period
    if k <= amplitude:
        return k
    if k <= 3 * amplitude:
        return 2 * amplitude - k
    return k - period


def warm_path(robot, kind, n, force):
    """Warm-started solves along a path of 1 mm steps; returns times, iterations, solutions.

    FK: input 1 moves back and forth by +-30 mm (triangle wave). IK: the platform follows a
    circle of radius 20 mm through the home position in the horizontal plane (1 mm of arc per
    solve). Both stay inside the regular region: on keops-delta at 50 N the position map folds
    (J_T singular) about 42 mm from the centre along x.
    """
    home = robot.forward(robot.home_inputs, force=force)
    assert home.converged, home.message
    sol = home
    times, its, sols = [], [], []
    for k in range(1, n + 1):
        if kind == "forward":
            inputs = robot.home_inputs.copy()
            inputs[0] += 0.001 * _triangle(k)
            s, dt = _timed(lambda inputs=inputs, g=sol: robot.forward(inputs, force=force,
                                                                       guess=g))
        else:
            th = 0.001 * k / 0.02
            p = home.position + 0.02 * np.array([np.cos(th) - 1.0, np.sin(th), 0.0])
            kw = {}
            if robot.design.principal == "pose":
                kw["orientation"] = home.quaternion
            s, dt = _timed(lambda p=p, g=sol, kw=kw: robot.inverse(p, force=force, guess=g,
                                                                   **kw))
        if not s.converged:
            raise RuntimeError(f"{robot.name} warm {kind} failed at step {k}: {s.message}")
        times.append(dt)
        its.append(s.iterations)
        sols.append(s)
        sol = s
    return times, its, sols


def pose_error(robot, sols, force, fine_factor=8):
    """Max position / orientation error of solutions against a fine-step reference."""
    opts = robot.design.model
    fine = robot.with_options(steps_per_segment=opts.steps_per_segment * fine_factor)
    err_p, err_q = 0.0, 0.0
    for s in sols:
        ref = fine.forward(s.inputs, force=force, guess=s)
        err_p = max(err_p, float(np.linalg.norm(ref.position - s.position)))
        err_q = max(err_q, float(np.linalg.norm(ref.quaternion - s.quaternion)))
    return err_p, err_q


# ----------------------------------------------------------------------------- cold starts
# Reference paths below take only warm solves of small steps with the continuation disabled
# (max_continuation_steps=0: a step that does not converge directly fails), so the targets and
# the references do not depend on the cold-start code being measured.
_DIRECT = {"max_continuation_steps": 0}
REF_SUBSTEPS = 8  # reference paths: steps of 1/8 of a continuation step (1.25 N, 6.25 mm)


def _steps(robot, a, b):
    """Number of reference steps between two problems (inputs or position, and load)."""
    from pcmkit.solve import _distance

    return max(1, int(np.ceil(_distance(robot, a, b) * REF_SUBSTEPS - 1e-9)))


def loaded_home(robot, force):
    """The home pose with the load ramped from zero at the home inputs in reference steps."""
    from pcmkit.solve import _Problem

    home = robot.home_solution()
    zero = np.zeros(3)
    n = _steps(robot, _Problem("forward", None, None, None, zero, zero),
               _Problem("forward", None, None, None, np.asarray(force, float), zero))
    s = home
    for k in range(1, n + 1):
        s = robot.forward(home.inputs, force=np.asarray(force) * k / n, guess=s, **_DIRECT)
        if not s.converged:
            raise RuntimeError(f"{robot.name}: the load ramp at home failed: {s.message}")
    return s


def reachable_inputs(robot, n, force, rng):
    """n random reachable targets: IK solutions reached from the loaded home.

    Platform positions (3-input robots) are drawn uniformly in a cylinder about the loaded
    home (radius 80 mm, height +-50 mm); poses (6-input robots) uniformly in a +-20 mm box
    with rotation vectors uniform in a +-5 deg box. Each is approached by warm IK along the
    straight line from the loaded home in steps of at most 6.25 mm / 12.5 mrad; a draw is
    rejected if a step fails or an input leaves its range (near the fold of the position map,
    at about 40 mm on keops-delta at 50 N, most draws beyond it are). Returns (accepted IK
    solutions, draws).
    """
    home = loaded_home(robot, force)
    out, draws = [], 0
    pose = robot.design.principal == "pose"
    while len(out) < n:
        draws += 1
        if pose:
            d = rng.uniform(-0.02, 0.02, 3)
            ang = rng.uniform(-np.radians(5), np.radians(5), 3)
        else:
            r, phi = 0.08 * np.sqrt(rng.uniform()), rng.uniform(0, 2 * np.pi)
            d = np.array([r * np.cos(phi), r * np.sin(phi), rng.uniform(-0.05, 0.05)])
            ang = np.zeros(3)
        k_n = max(1, int(np.ceil(max(np.max(np.abs(d)) / 0.05, np.linalg.norm(ang) / 0.1)
                                 * REF_SUBSTEPS)))
        s = home
        for k in range(1, k_n + 1):
            kw = dict(_DIRECT)
            if pose:
                kw["orientation"] = pcmkit.rotations.quaternion_from_rotation_vector(
                    ang * k / k_n)
            s = robot.inverse(home.position + d * k / k_n, force=force, guess=s, **kw)
            if not s.converged:
                break
        if s.converged:
            out.append(s)
    return out, draws


def tracked(robot, inputs, force):
    """The canonical-path equilibrium: warm FK from the unloaded home along the straight line
    in inputs and load to (inputs, force), in reference steps (None if a step fails)."""
    from pcmkit.solve import _Problem, _problem_of

    home = robot.home_solution()
    start = _problem_of(home, "forward", robot)
    target = _Problem("forward", np.asarray(inputs, float), None, None,
                      np.asarray(force, float), np.zeros(3))
    n = _steps(robot, start, target)
    s = home
    for k in range(1, n + 1):
        p = target.interpolate(start, k / n)
        s = robot.forward(p.inputs, force=p.force, guess=s, **_DIRECT)
        if not s.converged:
            return None
    return s


def same_equilibrium(a, b) -> bool:
    """Same platform pose to 1e-6 m and 1e-6 in the quaternion (both converged).

    Converged to 1e-9, ill-conditioned equilibria (large parasitic angles) agree to ~2e-7;
    the distinct equilibria of the same inputs seen differ by 1e-3 or more."""
    if a is None or b is None or not (a.converged and b.converged):
        return False
    dq = min(np.linalg.norm(a.quaternion - b.quaternion),
             np.linalg.norm(a.quaternion + b.quaternion))
    return bool(np.linalg.norm(a.position - b.position) < 1e-6 and dq < 1e-6)


def stable(robot, sol) -> bool:
    """Is an FK equilibrium stable? Its platform stiffness at fixed inputs (the inverse of
    d(pose)/d(wrench), pcmkit.analysis.sensitivities) has a positive-definite symmetric part,
    and the determinant of its FK Jacobian has the sign it has at the (stable) unloaded home:
    an even number of unstable directions of the whole system, so with the platform stiff, no
    single unstable rod mode either. (Necessary conditions; a pair of unstable rod modes with
    a stiff platform would pass.)"""
    from pcmkit.analysis import sensitivities

    se = sensitivities(robot, sol)
    K = se.stiffness
    if not np.all(np.isfinite(K)):
        return False
    home_sign = robot.__dict__.get("_bench_home_det_sign")
    if home_sign is None:
        h = robot.forward(robot.home_solution().inputs, guess=robot.home_solution())
        home_sign = robot.__dict__["_bench_home_det_sign"] = sensitivities(
            robot, h).singularity.fk_det_sign
    return bool(np.linalg.eigvalsh(0.5 * (K + K.T)).min() > 0
                and se.singularity.fk_det_sign == home_sign)


SAMPLING = ("IK solutions of platform positions uniform in a cylinder r <= 80 mm, |dz| <= 50 "
            "mm (6-input robots: +-20 mm, +-5 deg) about the loaded home, each reached by warm "
            "IK along the straight line from it in steps <= 6.25 mm; draws with a failed step "
            "(beyond the fold of the position map) or an input out of range are rejected")
SUCCESS = ("success = converged (scaled residual < 1e-9, Newton step < 1e-6) AND the same "
           "equilibrium (pose to 1e-6) as the canonical-path reference: warm FK from the "
           "unloaded home along the straight line in inputs and load, steps of 1/8 of the "
           "continuation step, AND stable (platform stiffness positive definite, FK Jacobian "
           "determinant of the home's sign)")


def cold_starts(robot, targets, force):
    """Cold FK (from the memoised home, no guess) of each target's inputs.

    Returns times, Newton solves (continuation steps, rejected ones included), fresh
    Jacobians, and the per-target flags converged, on the canonical-path branch, stable, same
    equilibrium as the IK reference, and the IK reference's parasitic angle and stability.
    """
    import pcmkit.solve as S

    calls = [0]
    newton = S._newton

    def counted(*a, **k):
        calls[0] += 1
        return newton(*a, **k)

    times, nsteps, njac, sols = [], [], [], []
    S._newton = counted
    try:
        for t in targets:
            calls[0] = 0
            s, dt = _timed(lambda t=t: robot.forward(t.inputs, force=force))
            times.append(dt)
            nsteps.append(calls[0])
            njac.append(s.jacobian_evaluations)
            sols.append(s)
    finally:
        S._newton = newton
    conv = np.array([s.converged for s in sols])
    on_branch = np.array([same_equilibrium(s, tracked(robot, t.inputs, force))
                          for s, t in zip(sols, targets, strict=True)])
    st = np.array([s.converged and stable(robot, s) for s in sols])
    same_ik = np.array([same_equilibrium(s, t) for s, t in zip(sols, targets, strict=True)])
    angle = np.array([np.degrees(t.parasitic_angle) for t in targets])
    ik_stable = np.full(len(targets), False)
    ik_fk = np.full(len(targets), False)  # the IK reference re-solved as an FK equilibrium
    for i in np.flatnonzero(~same_ik):
        fk = robot.forward(targets[i].inputs, force=force, guess=targets[i], **_DIRECT)
        ik_fk[i] = fk.converged and same_equilibrium(fk, targets[i])
        ik_stable[i] = ik_fk[i] and stable(robot, fk)
    # deterministic: the same targets again, in reverse order, give bitwise the same poses
    again = [robot.forward(t.inputs, force=force) for t in targets[::-1][:20]]
    det = all(np.array_equal(a.position, s.position) for a, s in zip(again, sols[::-1][:20],
                                                                 strict=True))
    return dict(times=times, steps=np.array(nsteps), jac=np.array(njac), conv=conv,
                on_branch=on_branch, stable=st, same_ik=same_ik, angle=angle,
                ik_stable=ik_stable, ik_fk=ik_fk, deterministic=det)


def cold_other_load(robot, targets, force):
    """Cold FK of the targets' inputs under another load (no IK reference there): times and
    success flags (converged, on the canonical-path branch, stable), for those targets whose
    canonical-path reference exists."""
    times, ok, n = [], [], 0
    for t in targets:
        ref = tracked(robot, t.inputs, force)
        if ref is None:
            continue
        n += 1
        s, dt = _timed(lambda t=t: robot.forward(t.inputs, force=force))
        times.append(dt)
        ok.append(s.converged and same_equilibrium(s, ref) and stable(robot, s))
    return times, np.array(ok), n


def report_cold(name, c, draws):
    n = len(c["conv"])
    low = c["angle"] <= 10.0
    ok = c["conv"] & c["on_branch"] & c["stable"]
    mis = ~c["same_ik"] & c["conv"]

    def pct(k, m):
        return f"{k}/{m} ({100 * k / m:.1f} %)" if m else "0/0"

    print(f"cold FK from home ({n} IK-reachable targets, {draws} draws): median "
          f"{med_ms(c['times']):6.2f} ms, continuation steps median {np.median(c['steps']):.0f}"
          f" max {c['steps'].max()}, fresh Jacobians median {np.median(c['jac']):.0f} mean "
          f"{c['jac'].mean():.1f}")
    print(f"  targets: {SAMPLING}")
    print(f"  {SUCCESS}")
    print(f"  success {pct(ok.sum(), n)}; converged {pct(c['conv'].sum(), n)}; on the "
          f"canonical-path branch {pct(c['on_branch'].sum(), n)}; stable "
          f"{pct(c['stable'].sum(), n)}"
          f"; same equilibrium as the IK reference {pct(c['same_ik'].sum(), n)}; within the "
          f"<= 10 deg parasitic region same as IK {pct((c['same_ik'] & low).sum(), low.sum())}, "
          f"success {pct((ok & low).sum(), low.sum())}")
    print(f"  cold FK != IK reference: {mis.sum()} (IK parasitic angles "
          f"{np.array2string(np.round(c['angle'][mis], 1), separator=', ')} deg); there the "
          f"cold FK result is stable in {(c['stable'] & mis).sum()}; the IK reference is an FK "
          f"equilibrium of the same inputs in {(c['ik_fk'] & mis).sum()}, stable in "
          f"{(c['ik_stable'] & mis).sum()} (both stable: two stable equilibria of the same "
          f"inputs, either a correct FK answer; an unstable one is none)")
    print(f"  repeated cold solves (20, reverse order) bitwise identical: {c['deterministic']}")


def icra_path(robot, n):
    """The ICRA 2015 real-time benchmark path on stewart-gough: solves per second."""
    p = np.array([0.0, 0.02, 0.48])
    q = np.array([1.0, 0.0, 0.0, 0.0])
    sol = robot.inverse(p, orientation=q)
    assert sol.converged, sol.message
    step, times, its = 0.001, [], []
    for k in range(n):
        if k and k % 100 == 0:
            step = -step
        p = p + np.array([0.0, step, step])
        s, dt = _timed(lambda p=p, g=sol: robot.inverse(p, orientation=q, guess=g))
        if not s.converged:
            raise RuntimeError(f"ICRA path failed at solve {k}: {s.message}")
        times.append(dt)
        its.append(s.iterations)
        sol = s
    return times, its


def med_ms(times):
    return 1e3 * statistics.median(times)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer samples")
    args = ap.parse_args(argv)
    n_warm = 30 if args.quick else 100
    n_cold = 40 if args.quick else 200
    n_ref = 3
    rng = np.random.default_rng(2026)
    print(f"pcmkit {pcmkit.__version__} solver benchmark ({'quick' if args.quick else 'full'})")
    t0 = time.perf_counter()
    for name, force in (("keops-delta", [0.0, 0.0, 50.0]), ("stewart-gough", [0.0, 0.0, 0.0])):
        robot = pcmkit.load_design(name)
        robot.forward(robot.home_inputs, force=force)  # compile / warm caches
        m = robot.design.model
        print(f"\n== {name}: {robot.n_rods} rods, {m.segments} segments x "
              f"{m.steps_per_segment} RK4 steps, load {force} N")
        for kind in ("forward", "inverse"):
            times, its, sols = warm_path(robot, kind, n_warm, force)
            ep, eq = pose_error(robot, sols[::10], force)
            ref = pcmkit.Robot(robot.design, backend="reference")
            rtimes, _, _ = warm_path(ref, kind, n_ref, force)
            if kind == "forward":
                from pcmkit.analysis import sensitivities

                st = [_timed(lambda s=s, r=robot: sensitivities(r, s))[1] for s in sols[:30]]
                sm = [_timed(lambda s=s, r=robot: sensitivities(r, s).singularity)[1]
                      for s in sols[:30]]
                print(f"all sensitivities at a solution (J_T, J_w, de/drho, drho/dp, compliance,"
                      f" stiffness): median {med_ms(st):7.3f} ms = "
                      f"{statistics.median(st) / statistics.median(times):.2f} x one warm FK "
                      f"solve; with the singularity measures (SVDs) {med_ms(sm):7.3f} ms = "
                      f"{statistics.median(sm) / statistics.median(times):.2f} x")
            print(f"warm {kind:7s}: median {med_ms(times):7.3f} ms/solve, "
                  f"{np.mean(its):.2f} Newton it/solve, {len(times)} solves; "
                  f"NumPy reference {med_ms(rtimes):8.1f} ms/solve "
                  f"(ratio {statistics.median(rtimes) / statistics.median(times):6.0f}x); "
                  f"pose error vs 8x steps: {ep:.2e} m, quaternion {eq:.2e}")
        targets, draws = reachable_inputs(robot, n_cold, force, rng)
        report_cold(name, cold_starts(robot, targets, force), draws)
        if name == "keops-delta":
            lateral = [10.0, 0.0, 50.0]  # the paper's combined load case
            times, ok, n = cold_other_load(robot, targets[:40], lateral)
            print(f"  cold FK of the first 40 targets' inputs at {lateral} N: success {ok.sum()}/"
                  f"{n} (same definition), median {med_ms(times):6.2f} ms")
        if name == "stewart-gough":
            times, its = icra_path(robot, 200 if args.quick else 600)
            print(f"ICRA 2015 path (IK, warm): {1.0 / statistics.median(times):7.0f} solves/s "
                  f"(median {med_ms(times):.3f} ms, {np.mean(its):.2f} it/solve)")
    print(f"\ntotal benchmark time {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main()

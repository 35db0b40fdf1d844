"""The per-point fast path of the wavefront: the singularity measures and strains it stores
are those at the converged point (as sensitivities() computes them), and the linearisation
it hands to the neighbours' warm starts is exact there."""

from __future__ import annotations

import numpy as np
import pytest

import pcmkit
from pcmkit.analysis import workspace as W
from pcmkit.analysis.jacobian import sensitivities, singularity_and_linearization
from pcmkit.analysis.workspace import LoadCase, WavefrontOptions, solve_plane, workspace_map

pytest.importorskip("xarray")

FIELDS = ("det_sign", "min_singular_value", "condition_number", "fk_det_sign",
          "fk_min_singular_value", "fk_condition_number", "ik_det_sign",
          "ik_min_singular_value", "ik_condition_number", "JT_singular_values",
          "JT_condition_number")


@pytest.fixture(scope="module")
def keops():
    return pcmkit.load_design("keops-delta")


def _assert_same_measures(meas, ref, rtol=1e-6):
    for name in FIELDS:
        a, b = np.asarray(getattr(meas, name)), np.asarray(getattr(ref, name))
        if name.endswith("det_sign"):
            assert a == b, name
        else:
            np.testing.assert_allclose(a, b, rtol=rtol, atol=0, err_msg=name)


@pytest.mark.parametrize("design,position,force", [
    ("keops-delta", [0.0, 0.0, 0.46], [0, 0, 0]),
    ("keops-delta", [0.04, -0.03, 0.42], [0, 0, 0]),
    ("keops-delta", [-0.02, 0.01, 0.46], [0, 0, 50]),
    ("keops-delta", [0.01, 0.0, 0.46], [10, 0, 50]),
    ("rotational-delta", [0.05, 0.02, 0.70], [0, 0, 10]),
])
def test_measures_are_those_of_sensitivities(design, position, force):
    robot = pcmkit.load_design(design)
    sol = W._cold_solve(robot, position, LoadCase.from_wrench(force), None)
    assert sol.converged
    meas, lin = singularity_and_linearization(robot, sol)
    _assert_same_measures(meas, sensitivities(robot, sol).singularity)
    assert lin is not None and lin.kind == "inverse"


def test_measures_need_a_converged_ik_solution(keops):
    with pytest.raises(ValueError, match="IK solution"):
        singularity_and_linearization(keops, keops.forward(keops.home_inputs))
    bad = keops.inverse([0.0, 0.0, 0.46], max_iterations=1, max_continuation_steps=0,
                        guess=keops.forward(keops.home_inputs))
    if not bad.converged:
        with pytest.raises(ValueError, match="converged"):
            singularity_and_linearization(keops, bad)


@pytest.mark.parametrize("force", [[0, 0, 0], [0, 0, 50]])
def test_handed_over_linearization_is_exact_at_the_point(keops, force):
    sol = keops.inverse([0.02, -0.01, 0.46], force=force)
    _, lin = singularity_and_linearization(keops, sol)
    warm = W._with_linearization(sol, lin)
    assert warm.state.lin is lin and sol.state.lin is not lin  # the original is untouched
    # one Newton solve from the parent, no extrapolation, and no history kept for one
    from pcmkit.solve import NO_HISTORY

    assert warm.state.prev is NO_HISTORY
    # the transition matrices and the factorised IK Jacobian of a fresh evaluation there
    from pcmkit import solve as S

    ws = S._Workspace(keops)
    prob = S._Problem("inverse", None, sol.position, None, sol.force, sol.moment)
    assert S._evaluate(keops, sol.state.copy(), prob, ws, jac=True) is not None
    np.testing.assert_array_equal(lin.Phi, ws.Phi)
    cols = keops.engine.columns("inverse")
    A = ws.J[:, cols] * keops.engine.column_units()[cols]
    LU, piv = lin.lu
    L, U = np.tril(LU, -1) + np.eye(len(LU)), np.triu(LU)
    PA = A.copy()
    for k, p in enumerate(piv):  # LAPACK row interchanges, as the kernels apply them
        PA[[k, p]] = PA[[p, k]]
    np.testing.assert_allclose(L @ U, PA, rtol=0, atol=1e-10 * np.abs(A).max())
    kw = {"force": force, "enforce_limits": False, "max_iterations": 12,
          "max_continuation_steps": 0}
    # a neighbour 10 mm away reaches the same solution as from the plain warm start
    target = sol.position + [0.01, 0.0, 0.0]
    a = keops.inverse(target, guess=warm, **kw)
    b = keops.inverse(target, guess=sol, **kw)
    assert a.converged and b.converged
    np.testing.assert_allclose(a.inputs, b.inputs, rtol=0, atol=1e-8)


def test_lean_max_strain_is_the_solutions(keops):
    sol = keops.inverse([0.05, 0.02, 0.40])
    np.testing.assert_array_equal(W._max_strain(keops, sol, ("actuator_range",)),
                                  sol.max_strain)


@pytest.mark.parametrize("load,limits", [
    (LoadCase("no_load"), ("actuator_range",)),
    (LoadCase("Fz50", (0.0, 0.0, 50.0)), W.LIMITS),
])
def test_stored_values_are_those_at_the_converged_point(keops, monkeypatch, load, limits):
    """Every stored point's measures and strains equal sensitivities() / max_strain of the
    Solution the wavefront converged to there (on the reference path, which builds the
    Solutions; tests/workspace/test_compiled_path.py checks the compiled path against it)."""
    seen = []
    assess = W._assess

    def spy(robot, sol, parent, opts, **kw):
        out = assess(robot, sol, parent, opts, **kw)
        seen.append((sol, out))
        return out

    monkeypatch.setattr(W, "_assess", spy)
    monkeypatch.setattr(W, "_COMPILED", False)
    solve_plane(keops, 0.46, load, WavefrontOptions(0.02, limits=limits, max_radius=0.05))
    checked = 0
    for sol, (reason, values, lin) in seen:
        if not values:
            assert reason in ("not_converged", "singular_condition") and lin is None
            continue
        assert lin is None or isinstance(lin, W._Handover)
        assert sol.converged
        ref = sensitivities(keops, sol).singularity
        np.testing.assert_allclose(values["JT_singular_values"], ref.JT_singular_values,
                                   rtol=1e-6)
        for name in ("JT_condition_number", "ik_condition_number", "ik_min_singular_value",
                     "fk_condition_number"):
            np.testing.assert_allclose(values[name], getattr(ref, name), rtol=1e-6,
                                       err_msg=name)
        assert values["ik_det_sign"] == ref.ik_det_sign
        np.testing.assert_allclose(values["max_strain"], sol.max_strain, rtol=1e-12)
        checked += 1
    assert checked >= 9


def test_fast_path_matches_the_reference_path(keops, monkeypatch):
    """Same stop reasons and, to solver tolerance, the same values as the per-point path it
    replaced (sensitivities() per point, warm starts from the parent's state with the parent
    solve's own Jacobian): the solutions agree to the solver's tolerance (residual 1e-9,
    cond ~300: states to ~1e-7, the parasitic angle to ~5e-9 rad absolute)."""
    kw = {"limits": ("actuator_range",), "max_radius": 0.06}
    fast = workspace_map(keops, [0.44, 0.46], 0.02, **kw)
    monkeypatch.setattr(W, "_REFERENCE_PATH", True)
    ref = workspace_map(keops, [0.44, 0.46], 0.02, **kw)
    np.testing.assert_array_equal(fast["stop_reason"].values, ref["stop_reason"].values)
    for name in ("inputs", "JT_singular_values", "ik_condition_number",
                 "fk_condition_number", "max_strain", "parasitic_angle"):
        np.testing.assert_allclose(fast[name].values, ref[name].values, rtol=1e-6,
                                   atol=1e-8 if name == "parasitic_angle" else 1e-12,
                                   err_msg=name)


def test_run_statistics_split_the_time(keops):
    stats: dict = {}
    workspace_map(keops, [0.46], 0.04, limits=("actuator_range",), max_radius=0.05, stats=stats)
    assert stats["points"] == 5
    assert 0 < stats["seconds_solve"] < stats["seconds_points"]
    # one fresh Jacobian per converged point for its measures, plus the solver's own
    assert stats["jacobians"] >= stats["points"] - stats["failed"]


def test_lu_sign_is_that_of_lu_det_sign():
    """The per-point determinant sign (product of the pivots in Python floats) equals the
    NumPy rule, also for zero and NaN pivots and products that over- or underflow."""
    from pcmkit.analysis.jacobian import _lu_det_sign, _lu_sign

    rng = np.random.default_rng(7)
    for trial in range(3000):
        n = int(rng.integers(1, 45))
        lu = rng.standard_normal((n, n))
        if trial % 3 == 0:  # pivots of 1e-200 .. 1e200: the product over- or underflows
            lu *= 10.0 ** rng.integers(-200, 200, size=(n, n))
        if trial % 5 == 0:
            lu[rng.integers(n), rng.integers(n)] = 0.0
            lu[np.diag_indices(n)] = np.where(rng.random(n) < 0.1, 0.0, lu.diagonal())
        if trial % 7 == 0:
            lu[0, 0] = -0.0
        if trial % 11 == 0:
            lu[np.diag_indices(n)] = np.where(rng.random(n) < 0.2, np.nan, lu.diagonal())
        piv = np.maximum(rng.integers(0, n, size=n), np.arange(n))
        try:
            ref = _lu_det_sign(lu, piv)
        except ValueError:
            with pytest.raises(ValueError):
                _lu_sign(lu, piv)
        else:
            assert _lu_sign(lu, piv) == ref


def test_measures_in_threads_are_those_of_one_thread(keops):
    """singularity_and_linearization keeps its buffers per thread (the kernels release the
    GIL): concurrent calls on one robot give the results of sequential ones."""
    from concurrent.futures import ThreadPoolExecutor

    sols = [keops.inverse([0.01 * k, -0.005 * k, 0.46]) for k in range(-3, 4)]
    assert all(s.converged for s in sols)
    ref = [singularity_and_linearization(keops, s) for s in sols]
    with ThreadPoolExecutor(4) as pool:
        got = list(pool.map(lambda s: singularity_and_linearization(keops, s), sols * 3))
    for (meas, lin), (rmeas, rlin) in zip(got, ref * 3, strict=True):
        for name in FIELDS:
            np.testing.assert_array_equal(getattr(meas, name), getattr(rmeas, name), name)
        np.testing.assert_array_equal(lin.Phi, rlin.Phi)
        np.testing.assert_array_equal(lin.lu[0], rlin.lu[0])


def test_no_history_start_gives_the_plain_solve(keops):
    """A start marked NO_HISTORY solves exactly as one without history (no extrapolation
    either way) and its result keeps no history for the next solve."""
    from pcmkit.solve import NO_HISTORY

    sol = keops.inverse([0.02, -0.01, 0.46])
    _, lin = singularity_and_linearization(keops, sol)
    warm = W._with_linearization(sol, lin)
    plain = W._with_linearization(sol, lin)
    plain.state.prev = None
    a = keops.inverse([0.03, -0.01, 0.46], guess=warm)
    b = keops.inverse([0.03, -0.01, 0.46], guess=plain)
    assert a.converged and b.converged
    np.testing.assert_array_equal(a.inputs, b.inputs)
    np.testing.assert_array_equal(a.quaternion, b.quaternion)
    assert a.state.prev is NO_HISTORY
    assert b.state.prev is not None and b.state.prev[0] == "inverse"

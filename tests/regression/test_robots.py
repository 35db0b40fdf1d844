"""Robot-level statics: symmetry, equilibrium, FK/IK round trips on every built-in design."""

from __future__ import annotations

import numpy as np
import pytest

import pcmkit
from pcmkit.rotations import matrix_from_quaternion

DESIGNS = ["keops-delta", "vertical-delta", "horizontal-delta", "rotational-delta",
           "stewart-gough"]


@pytest.fixture(scope="module")
def robots():
    return {name: pcmkit.load_design(name) for name in DESIGNS}


def _check_valid(sol, tol=1e-7):
    assert sol.converged, sol.message
    assert sol.status == "converged"
    assert sol.residual_norm < 1e-9
    np.testing.assert_allclose(np.linalg.norm(sol.quaternion), 1.0, atol=1e-12)
    np.testing.assert_allclose(matrix_from_quaternion(sol.quaternion), sol.rotation_matrix,
                               atol=1e-12)
    assert abs(sol.equilibrium_error()).max() < tol
    # closure: every rod tip at its platform attachment
    lay_attach = np.array([r.attachment for r in _design(sol).rods])
    tips = np.array([r.position[-1] for r in sol.rods])
    np.testing.assert_allclose(tips, sol.position + lay_attach @ sol.rotation_matrix.T,
                               atol=1e-9)


def _design(sol):
    return pcmkit.load_design(sol.design_name).design


@pytest.mark.parametrize("fz", [0.0, 10.0, 50.0])
def test_symmetric_keops_is_level_and_shares_load(robots, fz):
    sol = robots["keops-delta"].forward([0.3, 0.3, 0.3], force=[0, 0, fz])
    _check_valid(sol)
    assert np.max(np.abs(sol.quaternion[1:])) < 1e-12
    assert sol.parasitic_angle < 1e-11 and sol.tilt < 1e-11
    np.testing.assert_allclose(sol.position[:2], 0.0, atol=1e-12)
    # six rods share the vertical load equally, and the horizontal parts cancel
    np.testing.assert_allclose(sol.tip_forces[:, 2], fz / 6, atol=1e-9)
    norms = np.linalg.norm(sol.tip_forces, axis=1)
    np.testing.assert_allclose(norms, norms[0], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(sol.tip_forces.sum(axis=0), [0, 0, fz], atol=1e-9)
    # spherical joints: no moment at the rod tips, to the solver's tolerance (the joint rows
    # are m(L) / Ls, converged to a scaled residual of 1e-9)
    Ls = robots["keops-delta"].engine.data.Ls
    assert np.abs(sol.tip_moments).max() / Ls < pcmkit.solve.DEFAULT_TOL


def test_load_lowers_the_platform(robots):
    r = robots["keops-delta"]
    z = [r.forward([0.3] * 3, force=[0, 0, f]).position[2] for f in (0.0, 10.0, 50.0)]
    assert z[0] < z[1] < z[2]  # z points down in the paper frame: the load pulls it down


POSES = {
    "keops-delta": [[0.3, 0.33, 0.27], [0.25, 0.3, 0.35], [0.4, 0.4, 0.3]],
    "vertical-delta": [[0.3, 0.32, 0.29], [0.2, 0.25, 0.3]],
    "horizontal-delta": [[0.3, 0.32, 0.29], [0.25, 0.35, 0.3]],
    "rotational-delta": [np.radians([45, 50, 40]).tolist(), np.radians([30, 40, 60]).tolist()],
}


@pytest.mark.parametrize("name", list(POSES))
@pytest.mark.parametrize("fz", [0.0, 50.0])
def test_ik_of_fk_recovers_inputs(robots, name, fz):
    r = robots[name]
    for inputs in POSES[name]:
        fk = r.forward(inputs, force=[0, 0, fz])
        _check_valid(fk)
        # IK of a flexible Delta is not unique (the parasitic rotation can settle on other
        # branches): warm-started from the FK solution it must come back to the same inputs
        ik = r.inverse(fk.position, force=[0, 0, fz], guess=fk)
        _check_valid(ik)
        np.testing.assert_allclose(ik.inputs, inputs, atol=1e-8)
        np.testing.assert_allclose(ik.quaternion, fk.quaternion, atol=1e-8)
        # and FK of those inputs gives the position back
        fk2 = r.forward(ik.inputs, force=[0, 0, fz], guess=ik)
        np.testing.assert_allclose(fk2.position, fk.position, atol=1e-9)


@pytest.mark.parametrize("name", list(POSES))
def test_fk_of_ik_recovers_position(robots, name):
    r = robots[name]
    home = r.forward(r.home_inputs)
    for d in ([0.02, -0.01, 0.0], [-0.03, 0.02, 0.01], [0.0, 0.0, -0.02]):
        p = home.position + np.array(d)
        ik = r.inverse(p, force=[1.0, 0, 20.0])
        _check_valid(ik)
        np.testing.assert_allclose(ik.position, p, atol=1e-12)
        fk = r.forward(ik.inputs, force=[1.0, 0, 20.0])
        _check_valid(fk)
        np.testing.assert_allclose(fk.position, p, atol=1e-9)


def test_stewart_gough_full_pose_round_trip(robots):
    r = robots["stewart-gough"]
    half = 0.5 * np.radians(3.0)
    q = np.array([np.cos(half), np.sin(half) * 0.6, np.sin(half) * 0.8, 0.0])
    ik = r.inverse([0.01, 0.02, 0.46], orientation=q, force=[0, 0, -1.0])
    _check_valid(ik)
    np.testing.assert_allclose(ik.quaternion, q, atol=1e-12)
    fk = r.forward(ik.inputs, force=[0, 0, -1.0])
    _check_valid(fk)
    np.testing.assert_allclose(fk.position, [0.01, 0.02, 0.46], atol=1e-9)
    np.testing.assert_allclose(fk.quaternion, q, atol=1e-9)
    # free twist at both ends: no torsion anywhere
    for rod in fk.rods:
        R_tip = matrix_from_quaternion(rod.quaternion[-1])
        assert abs(rod.moment[-1] @ R_tip[:, 2]) < 1e-9


def test_stewart_gough_home_is_the_published_pose(robots):
    r = robots["stewart-gough"]
    sol = r.forward(r.home_inputs)
    _check_valid(sol)
    np.testing.assert_allclose(sol.position, [0, 0, 0.48], atol=1e-9)
    assert sol.parasitic_angle < 1e-9


def test_warm_start_needs_few_iterations(robots):
    r = robots["keops-delta"]
    sol = r.forward([0.3, 0.3, 0.3], force=[0, 0, 50])
    its = []
    for k in range(1, 6):
        sol = r.forward([0.3 + 0.001 * k, 0.3, 0.3], force=[0, 0, 50], guess=sol)
        assert sol.converged
        its.append(sol.iterations)
    assert max(its) <= 4


def test_kirchhoff_and_cosserat_differ_by_rod_extension():
    kir = pcmkit.load_design("keops-delta")
    cos = pcmkit.load_design("keops-delta", rod_model="cosserat")
    a = kir.forward([0.3] * 3, force=[0, 0, 50])
    b = cos.forward([0.3] * 3, force=[0, 0, 50])
    _check_valid(b)
    EA = kir.design.rods[0].section.axial_stiffness
    # each rod carries ~50/6 N along its (inclined) tangent: the platform drops ~ n L / EA
    n_axial = np.linalg.norm(a.tip_forces, axis=1).mean()
    expected = n_axial * 0.7 / EA
    drop = b.position[2] - a.position[2]
    assert 0.7 * expected < drop < 1.3 * expected
    # the horizontal pose is unaffected by the extension
    np.testing.assert_allclose(b.position[:2], 0.0, atol=1e-12)


def test_fk_out_of_range_input_is_reported_not_solved(robots):
    sol = robots["keops-delta"].forward([0.7, 0.3, 0.3])
    assert not sol.converged and sol.status == "input_out_of_range"
    assert "input 1" in sol.message and "0.6" in sol.message


def test_unreachable_ik_is_not_converged(robots):
    sol = robots["keops-delta"].inverse([0.0, 0.0, 1.5])
    assert not sol.converged
    assert sol.status != "converged" and sol.message


def test_ik_outside_stroke_is_flagged(robots):
    r = robots["keops-delta"]
    sol = r.inverse([0.0, 0.0, 0.2])  # needs a carriage beyond 0.6 m
    assert not sol.converged
    assert sol.status in ("input_out_of_range", "continuation_failed", "max_iterations")


def test_bad_arguments_raise(robots):
    r = robots["keops-delta"]
    with pytest.raises(ValueError, match="inputs"):
        r.forward([0.3, 0.3])
    with pytest.raises(ValueError, match="force"):
        r.forward([0.3] * 3, force=[0, np.nan, 0])
    with pytest.raises(ValueError, match="parasitic"):
        r.inverse([0, 0, 0.45], orientation=[1, 0, 0, 0])
    with pytest.raises(ValueError, match="unit"):
        robots["stewart-gough"].inverse([0, 0, 0.48], orientation=[1, 1, 0, 0])


def test_strain_is_radius_times_curvature(robots):
    sol = robots["keops-delta"].forward([0.3, 0.35, 0.3], force=[0, 0, 10])
    rod = sol.rods[0]
    r = robots["keops-delta"].design.rods[0].section.outer_radius
    np.testing.assert_allclose(rod.bending_strain, r * np.hypot(*rod.curvature[:, :2].T))
    assert sol.max_strain[0] == rod.bending_strain.max() > 0


def test_reference_backend_gives_the_same_solution():
    fast = pcmkit.load_design("keops-delta", steps_per_segment=3)
    slow = pcmkit.load_design("keops-delta", steps_per_segment=3, backend="reference")
    g = fast.home_solution()
    a = fast.forward([0.3, 0.31, 0.3], force=[0, 0, 10], guess=g)
    b = slow.forward([0.3, 0.31, 0.3], force=[0, 0, 10], guess=g)
    _check_valid(a)
    _check_valid(b)
    np.testing.assert_allclose(a.position, b.position, atol=1e-13)
    np.testing.assert_allclose(a.quaternion, b.quaternion, atol=1e-12)
    assert a.iterations == b.iterations


def test_rk4_platform_error_converges_at_fourth_order():
    errs = []
    ref = pcmkit.load_design("keops-delta", steps_per_segment=160)
    inputs, f = [0.3, 0.36, 0.27], [0, 0, 50]
    p_ref = ref.forward(inputs, force=f).position
    for n in (5, 10, 20):
        errs.append(np.linalg.norm(
            pcmkit.load_design("keops-delta", steps_per_segment=n).forward(inputs, force=f)
            .position - p_ref))
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(orders > 3.7), orders


def test_secant_predictor_gives_the_same_solutions(monkeypatch, robots):
    """The (optional) predictor changes the start of a solve, never its result."""
    from pcmkit import solve as S

    r = robots["keops-delta"]
    plain, predicted = [], []
    for flag, out in ((False, plain), (True, predicted)):
        monkeypatch.setattr(S, "USE_PREDICTOR", flag)
        sol = r.forward([0.3, 0.3, 0.3], force=[0, 0, 10])
        for k in range(1, 6):
            sol = r.forward([0.3 + 0.002 * k, 0.3, 0.3], force=[0, 0, 10], guess=sol)
            assert sol.converged
            out.append(sol.position)
    np.testing.assert_allclose(predicted, plain, atol=1e-9)


@pytest.mark.parametrize("backend", ["numba", "reference"])
def test_max_jacobians_bounds_the_fresh_jacobians(backend):
    """A warm solve that needs several fresh Jacobians fails with max_iterations (and says
    why) when they are bounded below that; bounded above it, the result is the same."""
    r = pcmkit.load_design("keops-delta", steps_per_segment=3, backend=backend)
    g = r.forward([0.3, 0.3, 0.3], force=[0, 0, 50], guess=r.home_solution())
    target = [0.305, 0.3, 0.295]  # far enough from the guess for several fresh Jacobians
    free = r.forward(target, force=[0, 0, 50], guess=g, max_continuation_steps=0)
    _check_valid(free)
    assert free.jacobian_evaluations >= 2
    bound = free.jacobian_evaluations - 1
    bounded = r.forward(target, force=[0, 0, 50], guess=g, max_continuation_steps=0,
                        max_jacobians=bound)
    assert not bounded.converged and bounded.jacobian_evaluations == bound
    # the Newton solve itself reports why (solve() then tries a continuation, here none)
    from pcmkit import solve as S

    prob = S._Problem("forward", np.array(target), None, None, np.array([0, 0, 50.0]),
                      np.zeros(3))
    res = S._newton(r, g.state, prob, S._Workspace(r, bound), 1e-9, 1e-6, 50)
    assert not res.converged and res.status == "max_iterations"
    assert f"within {bound} fresh Jacobians" in res.message
    same = r.forward(target, force=[0, 0, 50], guess=g, max_continuation_steps=0,
                     max_jacobians=free.jacobian_evaluations)
    np.testing.assert_array_equal(same.position, free.position)
    for bad in (0, 1.5, True):
        with pytest.raises(ValueError, match="max_jacobians"):
            r.forward(target, guess=g, max_jacobians=bad)


@pytest.mark.parametrize("backend", ["numba", "reference"])
def test_stall_limit_gives_up_where_no_solution_is(backend):
    """Walking out of the reachable region with warm IK solves: the first target without a
    solution costs many fresh Jacobians without the stall rule and ends early as 'stalled'
    with it; the solves before it are the same with and without it."""
    r = pcmkit.load_design("keops-delta", steps_per_segment=3, backend=backend)
    kw = {"enforce_limits": False, "max_iterations": 12, "max_jacobians": 8,
          "max_continuation_steps": 0}
    guess = r.inverse([0.0, 0.0, 0.46])
    for k in range(1, 40):
        target = [0.01 * k, 0.0, 0.46]
        free = r.inverse(target, guess=guess, **kw)
        if not free.converged:
            break
        stalled = r.inverse(target, guess=guess, stall_limit=2, **kw)
        np.testing.assert_array_equal(stalled.inputs, free.inputs)
        assert stalled.iterations == free.iterations
        guess = free
    else:
        pytest.fail("the walk did not leave the reachable region")
    assert k >= 5 and free.jacobian_evaluations >= 4
    from pcmkit import solve as S

    prob = S._Problem("inverse", None, np.array(target), None, np.zeros(3), np.zeros(3))
    ws = S._Workspace(r, 8, stall_limit=2)
    res = S._newton(r, guess.state, prob, ws, 1e-9, 1e-6, 12)
    assert res.status == "stalled" and not res.converged
    assert "2 fresh Jacobians in a row" in res.message
    assert res.jacobian_evaluations < free.jacobian_evaluations
    for bad in (0, 1.5, True):
        with pytest.raises(ValueError, match="stall_limit"):
            r.inverse(target, guess=guess, stall_limit=bad)


def test_stall_rule_is_the_same_in_both_newton_loops(monkeypatch):
    """The compiled Newton loop and the Python one (the reference backend's) give up at the
    same fresh Jacobian."""
    from pcmkit import solve as S

    r = pcmkit.load_design("keops-delta")
    guess = r.inverse([0.09, 0.0, 0.46])
    prob = S._Problem("inverse", None, np.array([0.12, 0.0, 0.46]), None, np.zeros(3),
                      np.zeros(3))
    out = []
    for loop in (S._newton_compiled, S._newton_py):
        monkeypatch.setattr(S, "_newton_compiled", loop)
        res = S._newton(r, guess.state, prob, S._Workspace(r, 8, stall_limit=2), 1e-9, 1e-6,
                        12)
        out.append((res.status, res.iterations, res.jacobian_evaluations))
    assert out[0] == out[1] and out[0][0] == "stalled"

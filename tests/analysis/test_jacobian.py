"""Sensitivities by implicit differentiation against central finite differences of FK/IK."""

from __future__ import annotations

import numpy as np
import pytest

import pcmkit
from pcmkit.analysis.jacobian import sensitivities, singularity_measures
from pcmkit.rotations import rotation_vector_from_matrix

TIGHT = {"tol": 1e-13, "step_tol": 1e-9}

CASES = {
    "keops-delta": ([0.3, 0.33, 0.27], [1.0, 0.5, 30.0], [0.01, 0.0, -0.02]),
    "rotational-delta": (np.radians([45, 50, 40]).tolist(), [0.0, 1.0, 10.0], [0.0, 0.005, 0.0]),
    "stewart-gough": (None, [0.5, 0.0, -1.0], [0.0, 0.0, 0.01]),
}


@pytest.fixture(scope="module", params=list(CASES))
def case(request):
    name = request.param
    robot = pcmkit.load_design(name)
    inputs, force, moment = CASES[name]
    if inputs is None:
        inputs = robot.home_inputs + np.array([0.01, -0.01, 0.005, 0.0, 0.01, -0.005])
    sol = robot.forward(inputs, force=force, moment=moment, **TIGHT)
    assert sol.converged, sol.message
    return robot, sol, np.asarray(force, float), np.asarray(moment, float)


def _fk(robot, sol, inputs, force, moment):
    s = robot.forward(inputs, force=force, moment=moment, guess=sol, **TIGHT)
    assert s.converged, s.message
    return s


def _pose_diff(a, b):
    return np.concatenate([a.position - b.position,
                           rotation_vector_from_matrix(a.rotation_matrix @ b.rotation_matrix.T)])


def _rel(a, b):
    return np.abs(a - b).max() / np.abs(b).max()


def test_input_jacobians_match_finite_differences(case):
    robot, sol, force, moment = case
    sens = sensitivities(robot, sol)
    h = 1e-5
    fd = np.empty((6, robot.n_inputs))
    fdq = np.empty((4, robot.n_inputs))
    for j in range(robot.n_inputs):
        dp = np.zeros(robot.n_inputs)
        dp[j] = h
        a = _fk(robot, sol, sol.inputs + dp, force, moment)
        b = _fk(robot, sol, sol.inputs - dp, force, moment)
        fd[:, j] = _pose_diff(a, b) / (2 * h)
        fdq[:, j] = (a.quaternion - b.quaternion) / (2 * h)
    assert _rel(sens.J_T, fd[:3]) < 1e-6
    assert _rel(sens.J_w, fd[3:]) < 1e-6
    assert _rel(sens.dquaternion_dinputs, fdq) < 1e-6


def test_compliance_matches_finite_differences(case):
    robot, sol, force, moment = case
    sens = sensitivities(robot, sol)
    fd = np.empty((6, 6))
    for k in range(6):
        h = 1e-3 if k < 3 else 1e-4
        d = np.zeros(6)
        d[k] = h
        a = _fk(robot, sol, sol.inputs, force + d[:3], moment + d[3:])
        b = _fk(robot, sol, sol.inputs, force - d[:3], moment - d[3:])
        fd[:, k] = _pose_diff(a, b) / (2 * h)
    assert _rel(sens.compliance, fd) < 1e-6
    np.testing.assert_allclose(sens.stiffness @ sens.compliance, np.eye(6), atol=1e-8)


def test_inverse_direction_matches_finite_differences_of_ik(case):
    robot, sol, force, moment = case
    sens = sensitivities(robot, sol)
    pose = robot.design.principal == "pose"
    ncol = 6 if pose else 3
    fd = np.empty((robot.n_inputs, ncol))
    for k in range(ncol):
        h = 1e-5
        sides = []
        for sgn in (1, -1):
            p = sol.position.copy()
            R = sol.rotation_matrix
            if k < 3:
                p[k] += sgn * h
            else:
                v = np.zeros(3)
                v[k - 3] = sgn * h
                R = pcmkit.rotations.matrix_from_rotation_vector(v) @ R
            kw = {"orientation": R} if pose else {}
            s = robot.inverse(p, force=force, moment=moment, guess=sol, **kw, **TIGHT)
            assert s.converged, s.message
            sides.append(s.inputs)
        fd[:, k] = (sides[0] - sides[1]) / (2 * h)
    assert _rel(sens.dinputs_dpose, fd) < 1e-6
    if not pose:
        # FK and IK describe the same manifold: J_T is the inverse of d(inputs)/d(position)
        np.testing.assert_allclose(sens.J_T @ sens.dinputs_dpose, np.eye(3), atol=1e-8)


def test_keops_rotational_ellipsoid_is_flat_about_z():
    """The paper's Figure 4 observation: the platform hardly rotates about Z."""
    robot = pcmkit.load_design("keops-delta")
    for fz in (0.0, 50.0):
        sens = sensitivities(robot, robot.forward([0.3, 0.3, 0.3], force=[0, 0, fz]))
        U, s, _ = np.linalg.svd(sens.J_w)
        z_axis = int(np.argmax(np.abs(U[2])))  # the principal axis closest to Z
        others = [s[i] for i in range(3) if i != z_axis]
        assert s[z_axis] * 10 <= min(others)
        assert min(others) > 0.1  # rad of tilt per metre of input: rotations about X/Y exist


def test_singularity_measures_and_ik_kind():
    robot = pcmkit.load_design("keops-delta")
    fk = robot.forward([0.3, 0.31, 0.3])
    ik = robot.inverse(fk.position, guess=fk)
    m_fk, m_ik = singularity_measures(robot, fk), singularity_measures(robot, ik)
    assert m_fk.det_sign == m_fk.fk_det_sign and m_ik.det_sign == m_ik.ik_det_sign
    assert m_fk.condition_number >= 1 and np.isfinite(m_fk.condition_number)
    assert len(m_fk.JT_singular_values) == 3 and m_fk.JT_condition_number >= 1
    np.testing.assert_allclose(m_fk.fk_condition_number, m_ik.fk_condition_number, rtol=1e-6)


def test_sensitivities_refuse_a_failed_solution():
    robot = pcmkit.load_design("keops-delta")
    bad = robot.forward([0.9, 0.3, 0.3])
    with pytest.raises(ValueError, match="converged"):
        sensitivities(robot, bad)


# ---- the cheap evaluation path (one kernel call, one LU, the IK direction from the FK one)

DESIGNS = ("keops-delta", "rotational-delta", "stewart-gough")


@pytest.fixture(scope="module", params=DESIGNS)
def solutions(request):
    """An FK and an IK solution of a design, under load."""
    robot = pcmkit.load_design(request.param)
    force = [2.0, -1.0, 40.0 if request.param == "keops-delta" else 5.0]
    fk = robot.forward(robot.home_inputs + 0.01 * np.arange(robot.n_inputs) / robot.n_inputs,
                       force=force)
    assert fk.converged, fk.message
    kw = {"orientation": fk.rotation_matrix} if robot.design.principal == "pose" else {}
    ik = robot.inverse(fk.position + [0.004, -0.003, 0.002], force=force, guess=fk, **kw)
    assert ik.converged, ik.message
    return robot, (fk, ik)


def test_linearize_is_the_solvers_exact_evaluation(solutions, monkeypatch):
    """jacobian._linearize calls the kernel itself: it must leave what solve._evaluate
    (jac=True, exact) leaves in the solver workspace (guards against the two drifting), and
    its uninitialised buffers must be written in full (they start as NaN here)."""
    from pcmkit import solve as S
    from pcmkit.analysis import jacobian as Jm

    robot, sols = solutions
    empty = np.empty
    for sol in sols:
        monkeypatch.setattr(np, "empty", lambda shape, *a, **k: np.full(shape, np.nan))
        J, Phi = Jm._linearize(robot, sol)
        monkeypatch.setattr(np, "empty", empty)
        ws = S._Workspace(robot)
        prob = S._Problem(sol.kind, sol.inputs, sol.position, sol.rotation_matrix, sol.force,
                          sol.moment)
        assert S._evaluate(robot, sol.state.copy(), prob, ws, jac=True) is not None
        np.testing.assert_array_equal(J, ws.J)
        np.testing.assert_array_equal(Phi, ws.Phi)


def _direct(robot, sol):
    """The sensitivities the long way: both solver Jacobians, each solved on its own."""
    from pcmkit.analysis import jacobian as Jm

    J, _ = Jm._linearize(robot, sol)
    units = robot.engine.column_units()
    Nz, n = robot.engine.data.n_z, robot.n_inputs
    cols, icol = robot.engine.columns("forward"), robot.engine.columns("inverse")
    A, Ai = J[:, cols] * units[cols], J[:, icol] * units[icol]
    B_w = np.zeros((Nz + 6, 6))
    B_w[Nz:Nz + 3, :3] = -np.eye(3)
    B_w[Nz + 3:, 3:] = -np.eye(3) / robot.engine.data.Ls
    X = -np.linalg.solve(A, np.hstack([J[:, Nz + 6:], B_w])) * units[cols][:, None]
    pose = robot.design.principal == "pose"
    Y = -np.linalg.solve(Ai, J[:, Nz:Nz + (6 if pose else 3)]) * units[icol][:, None]
    return {"dpose_dinputs": X[Nz:Nz + 6, :n], "compliance": X[Nz:Nz + 6, n:],
            "dinputs_dpose": Y[-n:], "dparasitic_dposition": None if pose else Y[Nz:Nz + 3],
            "fk_det_sign": int(np.linalg.slogdet(A)[0]),
            "ik_det_sign": int(np.linalg.slogdet(Ai)[0]), "A": A, "Ai": Ai}


def test_sensitivities_equal_the_direct_solves_to_rounding(solutions):
    robot, sols = solutions
    for sol in sols:
        sens, ref = sensitivities(robot, sol), _direct(robot, sol)
        # the compiled LU vs LAPACK's: equal to rounding (cond ~1e7 at 50 N)
        assert _rel(np.vstack([sens.J_T, sens.J_w]), ref["dpose_dinputs"]) < 1e-10
        assert _rel(sens.compliance, ref["compliance"]) < 1e-10
        # the IK direction from the FK one: d(inputs)/d(principal pose) = T_P^-1
        assert _rel(sens.dinputs_dpose, ref["dinputs_dpose"]) < 1e-10
        if ref["dparasitic_dposition"] is None:
            assert sens.dparasitic_dposition is None
        else:
            assert _rel(sens.dparasitic_dposition, ref["dparasitic_dposition"]) < 1e-10
        assert _rel(sens.stiffness, np.linalg.inv(ref["compliance"])) < 1e-10
        # quaternion rates: 1/2 [0, w] (x) e per column
        e = sol.quaternion
        w = sens.J_w
        dq = 0.5 * np.stack([[-w[:, j] @ e[1:],
                              w[0, j] * e[0] + w[1, j] * e[3] - w[2, j] * e[2],
                              w[1, j] * e[0] + w[2, j] * e[1] - w[0, j] * e[3],
                              w[2, j] * e[0] + w[0, j] * e[2] - w[1, j] * e[1]]
                             for j in range(robot.n_inputs)], axis=1)
        np.testing.assert_allclose(sens.dquaternion_dinputs, dq, rtol=1e-13, atol=1e-15)


def test_singularity_measures_are_those_of_both_solver_jacobians(solutions):
    """Signs from the LU of each matrix, singular values those of LAPACK's SVD to the
    accuracy of a backward stable bidiagonalisation (the IK sign is derived from the FK one,
    the workspace path's FK sign from the IK one)."""
    from pcmkit.analysis.jacobian import singularity_and_linearization

    robot, sols = solutions
    for sol in sols:
        sens, ref = sensitivities(robot, sol), _direct(robot, sol)
        m = sens.singularity
        assert m.fk_det_sign == ref["fk_det_sign"] and m.ik_det_sign == ref["ik_det_sign"]
        svT = np.linalg.svd(sens.J_T, compute_uv=False)
        np.testing.assert_allclose(m.JT_singular_values, svT, rtol=0,
                                   atol=16 * np.finfo(float).eps * svT[0])
        for prefix, M in (("fk", ref["A"]), ("ik", ref["Ai"])):
            sv = np.linalg.svd(M, compute_uv=False)
            # |error| <= ~n eps sigma_max for sigma_min (observed: < 0.1 eps sigma_max)
            tol = 16 * np.finfo(float).eps * sv[0]
            assert abs(getattr(m, f"{prefix}_min_singular_value") - sv[-1]) <= tol
            np.testing.assert_allclose(getattr(m, f"{prefix}_condition_number"),
                                       sv[0] / sv[-1], rtol=tol / sv[-1] + 1e-14)
        if sol.kind == "inverse":
            w, lin = singularity_and_linearization(robot, sol)
            assert lin is not None
            assert w.fk_det_sign == ref["fk_det_sign"] and w.ik_det_sign == ref["ik_det_sign"]
            for name in ("fk_min_singular_value", "fk_condition_number",
                         "ik_min_singular_value", "ik_condition_number", "JT_condition_number"):
                assert getattr(w, name) == getattr(m, name), name
            np.testing.assert_array_equal(w.JT_singular_values, m.JT_singular_values)


def test_ik_sign_relation_follows_a_flipped_determinant():
    """The derived IK sign is not a constant: mirroring one input column flips det(A_ik)
    and det(T_P) together, the FK determinant stays."""
    from pcmkit.analysis import jacobian as Jm

    robot = pcmkit.load_design("keops-delta")
    sol = robot.forward([0.3, 0.31, 0.29], force=[0, 0, 20.0])
    sens = sensitivities(robot, sol)
    J, c = sens._jacobians[1], sens._jacobians[2]
    J2 = J.copy()
    J2[:, c.nr] *= -1.0  # d/d(input 0) mirrored
    A = J[:, :c.nr] * c.u_fk
    s_fk = int(np.linalg.slogdet(A)[0])
    for M in (J, J2):
        T = -np.linalg.solve(A, M[:, c.nr:])[c.Nz:c.Nz + 3] * c.u_pose[:3, None]
        s_ik = int(np.linalg.slogdet(M[:, c.icol] * c.u_ik)[0])
        assert s_ik == s_fk * c.ik_fk_sign * int(np.linalg.slogdet(T)[0])
    assert Jm._permutation_sign(np.array([1, 0, 2])) == -1
    assert Jm._permutation_sign(np.array([1, 2, 0])) == 1
    assert Jm._permutation_sign(np.arange(5)) == 1


def test_singular_compliance_gives_infinite_stiffness(monkeypatch):
    """When the compliance cannot be inverted the kernel reports it (status 3) and the
    stiffness is infinite, the other sensitivities stay."""
    from pcmkit.engine import kernels as K

    robot = pcmkit.load_design("keops-delta")
    sol = robot.forward([0.3, 0.3, 0.3])
    ref = sensitivities(robot, sol)
    solve = K.sensitivity_solve

    def failing(*args):
        solve(*args)
        args[10][:] = np.inf  # Kst, as the kernel leaves it for a singular compliance
        return 3

    monkeypatch.setattr(K, "sensitivity_solve", failing)
    sens = sensitivities(robot, sol)
    assert np.all(np.isinf(sens.stiffness))
    assert _rel(sens.dinputs_dpose, ref.dinputs_dpose) < 1e-14


@pytest.mark.parametrize("backend", ["numba", "reference"])
def test_sensitivity_solve_flags_singular_blocks(backend):
    """The kernel (and its NumPy twin) on a synthetic Jacobian: A = [[0, I], [I, 0]] makes
    the compliance zero (status 3, infinite stiffness) while T_P = -I stays invertible; a
    zero input column makes T_P singular (status 2); a zero A is singular (status 1)."""
    from pcmkit.engine import kernels as K
    from pcmkit.rod import reference as REF

    f = (K if backend == "numba" else REF).sensitivity_solve
    nr, n = 12, 3
    J = np.zeros((nr, nr + n))
    J[:6, 6:12] = np.eye(6)
    J[6:, :6] = np.eye(6)
    J[:3, nr:] = np.eye(3)
    e = np.array([1.0, 0.0, 0.0, 0.0])

    def run(J):
        out = (np.empty((nr, nr)), np.zeros(nr, dtype=np.int64), np.empty((6, n + 6)),
               np.empty((3, 3)), np.empty((6, 6)), np.empty((4, n)), np.empty((3, 3)))
        return f(J, np.ones(nr), np.ones(6), 0.5, 3, e, *out), out

    status, out = run(J)
    assert status == 3
    np.testing.assert_array_equal(out[2][:3, :n], -np.eye(3))
    np.testing.assert_array_equal(out[3], -np.eye(3))
    assert np.all(out[2][:, n:] == 0) and np.all(np.isinf(out[4]))
    J2 = J.copy()
    J2[:, nr] = 0.0
    assert run(J2)[0] == 2
    assert run(np.zeros((nr, nr + n)))[0] == 1


def test_lu_det_sign_is_the_determinants_sign():
    from pcmkit.analysis.jacobian import _lu_det_sign
    from pcmkit.engine import kernels as K

    rng = np.random.default_rng(7)
    signs = set()
    for _ in range(50):
        A = rng.standard_normal((9, 9))
        lu, piv = A.copy(), np.zeros(9, dtype=np.int64)
        assert K.lu_factor(lu, piv)
        s = _lu_det_sign(lu, piv)
        assert s == int(np.linalg.slogdet(A)[0])
        signs.add(s)
    assert signs == {-1, 1}
    lu[4, 4] = 0.0
    assert _lu_det_sign(lu, piv) == 0


def test_sensitivity_solve_kernel_equals_its_numpy_twin(solutions):
    """The compiled sensitivity core and the NumPy twin agree on real Jacobians (results to
    rounding)."""
    from pcmkit.analysis import jacobian as Jm
    from pcmkit.engine import kernels as K
    from pcmkit.rod import reference as REF

    robot, sols = solutions
    c = Jm._constants(robot)
    for sol in sols:
        J, _ = Jm._linearize(robot, sol)
        outs = []
        for f in (K.sensitivity_solve, REF.sensitivity_solve):
            out = (np.empty((c.nr, c.nr)), np.zeros(c.nr, dtype=np.int64),
                   np.empty((6, c.n + 6)), np.empty((c.n, c.n_principal)), np.empty((6, 6)),
                   np.empty((4, c.n)), np.zeros((3, 3)))
            status = f(J, c.u_fk, c.u_pose, robot.engine.data.Ls, c.n_principal,
                       sol.quaternion, *out)
            outs.append((status, out))
        (s1, o1), (s2, o2) = outs
        assert s1 == s2 == 0
        # (the pivots may differ where two candidates tie to an ulp: compare the solves)
        n_out = 5 if c.n_principal == 3 else 4  # d(parasitic)/d(position): position robots
        for a, b in zip(o1[2:2 + n_out], o2[2:2 + n_out], strict=True):
            assert _rel(a, b) < 1e-10

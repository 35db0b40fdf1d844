"""The numba kernels against their plain-NumPy reference and against finite differences."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import pcmkit
from pcmkit.engine import kernels as K
from pcmkit.rod import reference as REF
from pcmkit.rod.cantilever import rod_parameters
from pcmkit.solve import _evaluate, _Problem, _Workspace

RNG = np.random.default_rng(1234)
EI = 58e9 * np.pi * 1e-3**4 / 4
GJ = EI / 1.33
EA = 58e9 * np.pi * 1e-6


def _random_state(scale_n=5.0, scale_m=0.05):
    y = np.zeros(13)
    y[0:3] = RNG.normal(size=3) * 0.1
    q = RNG.normal(size=4)
    y[3:7] = q / np.linalg.norm(q)
    y[7:10] = RNG.normal(size=3) * scale_n
    y[10:13] = RNG.normal(size=3) * scale_m
    return y


PARAMS = {
    "kirchhoff": rod_parameters(EI, GJ, EA, 0.38 * EA, (0.1, -0.2, 0.3), "kirchhoff"),
    "cosserat": rod_parameters(EI, GJ, EA, 0.38 * EA, (0.1, -0.2, 0.3), "cosserat"),
}


@pytest.mark.parametrize("model", ["kirchhoff", "cosserat"])
def test_rhs_matches_reference(model):
    prm = PARAMS[model]
    for _ in range(20):
        y = _random_state()
        dy = np.empty(13)
        K.rod_rhs(y, prm, dy)
        np.testing.assert_allclose(dy, REF.rod_rhs(y, prm), rtol=1e-13, atol=1e-15)


@pytest.mark.parametrize("model", ["kirchhoff", "cosserat"])
def test_integrate_matches_reference(model):
    prm = PARAMS[model]
    y0 = _random_state()
    traj_k = np.empty((31, 13))
    traj_r = np.empty((31, 13))
    yk = K.integrate(y0, 0.35, 30, prm, traj_k)
    yr = REF.integrate(y0, 0.35, 30, prm, traj_r)
    np.testing.assert_allclose(yk, yr, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(traj_k, traj_r, rtol=1e-12, atol=1e-14)
    np.testing.assert_array_equal(traj_k[-1], yk)


@pytest.mark.parametrize("model", ["kirchhoff", "cosserat"])
def test_transition_matrix_matches_reference(model):
    """Hand-derived variational equations == complex-step variational equations."""
    prm = PARAMS[model]
    y0 = _random_state()
    yk, yr = np.empty(13), np.empty(13)
    Pk, Pr = np.empty((12, 13)), np.empty((12, 13))
    K.integrate_with_transition(y0, 0.2, 20, prm, yk, Pk)
    REF.integrate_with_transition(y0, 0.2, 20, prm, yr, Pr)
    np.testing.assert_allclose(yk, yr, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(Pk, Pr, rtol=1e-9, atol=1e-10 * np.abs(Pk).max())


def _perturb(y, dxi):
    out = y.copy()
    out[0:3] += dxi[0:3]
    out[3:7] = REF.quat_mul(y[3:7], REF.quat_exp(dxi[3:6]))
    out[7:13] += dxi[6:12]
    return out


def _xi_diff(a, b):
    qc = b[3:7] * np.array([1, -1, -1, -1])
    return np.concatenate([a[0:3] - b[0:3], REF.quat_log(REF.quat_mul(qc, a[3:7])),
                           a[7:13] - b[7:13]])


def test_transition_matrix_matches_central_differences():
    prm = PARAMS["kirchhoff"]
    y0 = _random_state(scale_n=2.0)
    L, n = 0.3, 40
    yend, Phi = np.empty(13), np.empty((12, 13))
    K.integrate_with_transition(y0, L, n, prm, yend, Phi)
    empty = np.empty((0, 13))
    fd = np.empty((12, 13))
    for j in range(12):
        h = 1e-6
        e = np.zeros(12)
        e[j] = h
        yp = K.integrate(_perturb(y0, e), L, n, prm, empty)
        ym = K.integrate(_perturb(y0, -e), L, n, prm, empty)
        fd[:, j] = _xi_diff(yp, ym) / (2 * h)
    h = 1e-6
    fd[:, 12] = _xi_diff(K.integrate(y0, L + h, n, prm, empty),
                         K.integrate(y0, L - h, n, prm, empty)) / (2 * h)
    np.testing.assert_allclose(Phi, fd, atol=1e-6 * np.abs(Phi).max())


@pytest.fixture(scope="module", params=["keops-delta", "stewart-gough", "rotational-delta"])
def robot_and_state(request):
    robot = pcmkit.load_design(request.param, steps_per_segment=5)
    sol = robot.home_solution()
    assert sol.converged
    st = sol.state.copy()
    # move away from the solution so that every residual block is non-zero
    st.nodes[:, :, 7:13] += RNG.normal(size=st.nodes[:, :, 7:13].shape) * 1e-3
    st.nodes[:, 1:, 0:3] += RNG.normal(size=st.nodes[:, 1:, 0:3].shape) * 1e-3
    st.position = st.position + np.array([1e-3, -2e-3, 1e-3])
    st.inputs = st.inputs + 1e-3
    return robot, st


def test_robot_linearize_matches_reference(robot_and_state):
    robot, st = robot_and_state
    ref = pcmkit.Robot(robot.design, backend="reference")
    prob = _Problem("forward", st.inputs, None, None, np.array([1.0, -2.0, 10.0]),
                    np.array([0.01, 0.0, -0.02]))
    out = []
    for r in (robot, ref):
        ws = _Workspace(r)
        s = st.copy()
        rlin, norm, merit, _, _ = _evaluate(r, s, prob, ws, jac=True)
        out.append((rlin, ws.res.copy(), ws.defects.copy(), ws.J.copy(), ws.Phi.copy()))
    for a, b in zip(out[0], out[1], strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-8, atol=1e-9 * max(1.0, np.abs(b).max()))


def test_robot_jacobian_matches_finite_differences_single_shooting():
    """With one segment per rod the condensed Jacobian is the plain derivative."""
    robot = pcmkit.load_design("stewart-gough", segments=1, steps_per_segment=20)
    sol = robot.forward(robot.home_inputs + np.array([0.01, 0, -0.01, 0.02, 0, 0]))
    assert sol.converged
    st = sol.state.copy()
    prob = _Problem("forward", st.inputs, None, None, np.array([0.5, 0.2, -1.0]), np.zeros(3))
    ws = _Workspace(robot)
    _evaluate(robot, st, prob, ws, jac=True)
    J = ws.J.copy()
    lay = robot.engine.data
    Nz = lay.n_z

    def residual(dx):
        s = st.copy()
        for i in range(lay.n_rods):
            o = lay.z_off[i]
            s.nodes[i, 0, 7:10] += dx[o:o + 3]
            s.nodes[i, 0, 10:13] += lay.Bm[i][:, :lay.nz[i] - 3] @ dx[o + 3:o + lay.nz[i]]
        s.position = s.position + dx[Nz:Nz + 3]
        s.rotation = pcmkit.rotations.matrix_from_rotation_vector(dx[Nz + 3:Nz + 6]) @ s.rotation
        s.inputs = s.inputs + dx[Nz + 6:]
        w = _Workspace(robot)
        _evaluate(robot, s, prob, w, jac=False)
        return w.res.copy()

    fd = np.empty_like(J)
    for j in range(J.shape[1]):
        e = np.zeros(J.shape[1])
        e[j] = 1e-6
        fd[:, j] = (residual(e) - residual(-e)) / 2e-6
    np.testing.assert_allclose(J, fd, atol=2e-5 * np.abs(J).max())


def test_rod_shapes_match_reference():
    robot = pcmkit.load_design("keops-delta", steps_per_segment=4)
    st = robot.home_solution().state
    lay = robot.engine.data
    _, _, length, _ = robot.base_frames(st.inputs)
    out = []
    for mod in (K, REF):
        Kp = lay.n_segments * 4 + 1
        Y, strain, curv = np.empty((6, Kp, 13)), np.empty((6, Kp)), np.empty((6, Kp, 3))
        mod.rod_shapes(st.nodes, length / lay.n_segments, 4, lay.prm, lay.outer_radius, Y,
                       strain, curv)
        out.append((Y, strain, curv))
    for a, b in zip(*out, strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-11, atol=1e-13)


def test_predict_state_matches_reference():
    """The compiled state extrapolation (weighted packed states, normalised quaternions,
    orthogonalised rotation) against its NumPy twin, and its result is a valid state."""
    N, S, n_in = 3, 4, 3
    rows = []
    for _ in range(4):
        nodes = np.stack([[_random_state() for _ in range(S)] for _ in range(N)])
        R = pcmkit.rotations.matrix_from_rotation_vector(RNG.normal(size=3) * 0.01 + 0.3)
        rows.append(np.concatenate([nodes.ravel(), RNG.normal(size=3), R.ravel(),
                                    RNG.normal(size=n_in)]))
    H = np.array(rows)
    w = np.array([1.0, -3.0, 3.0])  # quadratic extrapolation of the last three rows
    out_k = [np.empty((N, S, 13)), np.empty(3), np.empty((3, 3)), np.empty(n_in)]
    out_r = [np.empty((N, S, 13)), np.empty(3), np.empty((3, 3)), np.empty(n_in)]
    K.predict_state(w, H, *out_k)
    REF.predict_state(w, H, *out_r)
    for a, b in zip(out_k, out_r, strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-14)
    nodes, pos, R, inputs = out_k
    np.testing.assert_allclose(np.linalg.norm(nodes[:, :, 3:7], axis=2), 1.0, rtol=1e-14)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-13)
    v = w @ H[1:]
    np.testing.assert_allclose(pos, v[N * S * 13:N * S * 13 + 3], rtol=1e-14)
    np.testing.assert_allclose(inputs, v[-n_in:], rtol=1e-14)
    np.testing.assert_allclose(nodes[:, :, 7:13], v[:N * S * 13].reshape(N, S, 13)[:, :, 7:13],
                               rtol=1e-14)


def test_extrapolation_weights_match_reference():
    """Compiled and NumPy path-extrapolation weights agree, including the cases that stop
    the tail (corner, reversal, uneven steps) and the none-case."""
    line = np.array([[0.0, 0.0], [1.0, 0.0], [2.1, 0.0], [3.0, 0.0]])
    corner = np.array([[0.0, -2.0], [0.0, -1.0], [0.0, 0.0], [1.0, 0.0]])
    uneven = np.array([[0.0, 0.0], [0.2, 0.0], [1.0, 0.0], [2.0, 0.0]])
    cases = [(line, [4.0, 0.0]), (line, [3.5, 0.01]), (corner, [2.0, 0.0]),
             (corner, [0.0, 0.0]), (uneven, [3.0, 0.0]), (line[:1], [1.0, 0.0]),
             (line, [3.0, 0.0])]
    for cs, c_new in cases:
        for order in (1, 2, 3):
            wk, wr = np.zeros(order + 1), np.zeros(order + 1)
            args = (cs, np.array(c_new), order, 0.98, 2.0)
            nk = K.extrapolation_weights(*args, wk)
            nr = REF.extrapolation_weights(*args, wr)
            assert nk == nr
            np.testing.assert_allclose(wk[:nk], wr[:nr], rtol=1e-12)
            if nk:
                assert abs(wk[:nk].sum() - 1.0) < 1e-12  # constants are reproduced
    w = np.zeros(4)
    assert K.extrapolation_weights(corner, np.array([2.0, 0.0]), 3, 0.98, 2.0, w) == 2
    assert K.extrapolation_weights(uneven, np.array([3.0, 0.0]), 3, 0.98, 2.0, w) == 3


@pytest.mark.parametrize("model", ["kirchhoff", "cosserat"])
def test_transition_without_distributed_load_uses_rotation_symmetry(model):
    """Without self-weight the rotation columns are formed from the force and moment columns
    (rigid-rotation symmetry of the RK4 map); they must equal the integrated ones of the
    reference, for interior segments (all columns) and first segments (c0 = 3)."""
    prm = rod_parameters(EI, GJ, EA, 0.38 * EA, (0.0, 0.0, 0.0), model)
    for _ in range(5):
        y0 = _random_state()
        yk, Pk = np.empty(13), np.empty((12, 13))
        yr, Pr = np.empty(13), np.empty((12, 13))
        K.integrate_with_transition(y0, 0.2, 20, prm, yk, Pk)
        REF.integrate_with_transition(y0, 0.2, 20, prm, yr, Pr)
        np.testing.assert_allclose(yk, yr, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(Pk, Pr, rtol=1e-9, atol=1e-11 * np.abs(Pr).max())
        # a first segment: the clamp's orientation is given, its columns are zero
        Pc = np.empty((12, 13))
        K._transition(y0, 0.2, 20, prm, yk, Pc, 3, 9)
        assert not Pc[:, 3:6].any()
        np.testing.assert_allclose(Pc[:, 6:12], Pr[:, 6:12], rtol=1e-9,
                                   atol=1e-11 * np.abs(Pr).max())


def _transition(y0, L, n, prm, c0, c1, closed_len):
    y, P = np.empty(13), np.empty((12, 13))
    K._transition_ws(y0, L, n, prm, y, P, c0, c1, closed_len, np.empty((3, 13, 10)),
                     np.empty((4, 13)))
    return y, P


@pytest.mark.parametrize("c0", [0, 3])
def test_length_column_from_scaling_symmetry(c0):
    """A Kirchhoff rod without distributed load: the length column formed from the scaling
    symmetry equals the integrated one (and the complex-step reference); the other columns
    and the state are unchanged."""
    prm = rod_parameters(EI, GJ, EA, 0.38 * EA, (0.0, 0.0, 0.0), "kirchhoff")
    assert K._closed_length_column(prm)
    for n in (1, 3, 10):
        y0 = _random_state()
        yc, Pc = _transition(y0, 0.2, n, prm, c0, 10, True)
        yi, Pi = _transition(y0, 0.2, n, prm, c0, 10, False)
        np.testing.assert_array_equal(yc, yi)
        np.testing.assert_array_equal(Pc[:, :12], Pi[:, :12])
        np.testing.assert_allclose(Pc[:, 12], Pi[:, 12], rtol=0,
                                   atol=1e-13 * np.abs(Pi[:, 12]).max())
        if c0 == 0:
            yr, Pr = np.empty(13), np.empty((12, 13))
            REF.integrate_with_transition(y0, 0.2, n, prm, yr, Pr)
            np.testing.assert_allclose(Pc, Pr, rtol=1e-9, atol=1e-11 * np.abs(Pr).max())


@pytest.mark.parametrize("model, load", [("cosserat", (0.0, 0.0, 0.0)),
                                         ("kirchhoff", (0.1, -0.2, 0.3)),
                                         ("cosserat", (0.1, -0.2, 0.3))])
def test_length_column_integrated_without_scaling_symmetry(model, load):
    """Shear/extension or a distributed load break the scaling symmetry: the length column
    is integrated (the same result with the closed form allowed or not)."""
    prm = rod_parameters(EI, GJ, EA, 0.38 * EA, load, model)
    assert not K._closed_length_column(prm)
    y0 = _random_state()
    yc, Pc = _transition(y0, 0.2, 10, prm, 0, 10, True)
    yi, Pi = _transition(y0, 0.2, 10, prm, 0, 10, False)
    np.testing.assert_array_equal(Pc, Pi)
    np.testing.assert_array_equal(yc, yi)
    yr, Pr = np.empty(13), np.empty((12, 13))
    REF.integrate_with_transition(y0, 0.2, 10, prm, yr, Pr)
    np.testing.assert_allclose(Pc, Pr, rtol=1e-9, atol=1e-11 * np.abs(Pr).max())


@pytest.mark.parametrize("name", ["keops-delta", "stewart-gough"])
def test_rod_shapes_are_the_solver_states(name):
    """rod_shapes integrates the segments with the solver's batch (_integrate_batch), so the
    shapes' segment ends are bitwise robot_linearize's (positions, forces, moments); a single
    segment (integrate) agrees to rounding."""
    robot = pcmkit.load_design(name)
    st = robot.home_solution().state
    lay = robot.engine.data
    pos, _, length, dlength = robot.base_frames(st.inputs)
    nodes = st.nodes.copy()
    nodes[:, 0, 0:3] = pos
    nodes[:, 0, 3:7] = lay.base_q
    nodes[:, :, 7:13] += RNG.normal(size=nodes[:, :, 7:13].shape) * 1e-3
    N, S, ns = lay.n_rods, lay.n_segments, lay.n_steps
    nr = lay.n_z + 6
    res, tips = np.empty(nr), np.empty((N, 13))
    defects = np.empty((N, S - 1, 12))
    robot.engine.linearize(
        nodes, st.position, st.rotation, np.zeros((N, 3)), length, dlength, np.zeros(3),
        np.zeros(3), K.MODE_RESIDUAL, res, defects, np.zeros((1, 1)),
        np.zeros((1, 1, 12, 13)), tips)
    Kp = S * ns + 1
    Y, strain, curv = np.empty((N, Kp, 13)), np.empty((N, Kp)), np.empty((N, Kp, 3))
    K.rod_shapes(nodes, length / S, ns, lay.prm, lay.outer_radius, Y, strain, curv)
    rows = np.r_[0:3, 7:13]
    np.testing.assert_array_equal(Y[:, -1, rows], tips[:, rows])
    # the segment ends against the next nodes: the defects (p and n rows are unscaled)
    for k in range(S - 1):
        np.testing.assert_array_equal(Y[:, (k + 1) * ns, 0:3] - nodes[:, k + 1, 0:3],
                                      defects[:, k, 0:3])
        np.testing.assert_array_equal(Y[:, (k + 1) * ns, 7:10] - nodes[:, k + 1, 7:10],
                                      defects[:, k, 6:9])
    empty = np.empty((0, 13))
    for i in range(N):
        y = K.integrate(nodes[i, S - 1], length[i] / S, ns, lay.prm[i], empty)
        np.testing.assert_allclose(y[rows], tips[i, rows], rtol=0, atol=1e-15)


@pytest.mark.parametrize("load", [(0.0, 0.0, 0.0), (0.1, -0.2, 0.3)])
def test_kirchhoff_transition_lanes_are_independent(load):
    """The Kirchhoff tangent stages (_kstage*) integrate the columns in vector lanes of fixed
    blocks: a column's result does not depend on its lane or block (c0 = 0 with a load puts
    10 columns into two blocks, c0 = 3 seven into one), nor on the work buffer passed."""
    prm = rod_parameters(EI, GJ, EA, 0.38 * EA, load, "kirchhoff")
    for _ in range(3):
        y0 = _random_state()
        y_all, P_all = _transition(y0, 0.2, 10, prm, 0, 10, False)
        y_sub, P_sub = _transition(y0, 0.2, 10, prm, 3, 10, False)
        np.testing.assert_array_equal(y_all, y_sub)
        np.testing.assert_array_equal(P_all[:, 6:], P_sub[:, 6:])
        yk, Pk = np.empty(13), np.empty((12, 13))
        K._transition_ws(y0, 0.2, 10, prm, yk, Pk, 0, 10, False, np.empty((3, 13, 10)),
                         np.empty((4, 13)), np.full(K.KWORK, np.nan))
        np.testing.assert_array_equal(Pk, P_all)
        np.testing.assert_array_equal(yk, y_all)


@pytest.mark.parametrize("general", [False, True])
def test_integrate_batch_lanes_are_independent(general):
    """_integrate_batch integrates the columns in vector lanes of fixed blocks (_batch_run):
    a column's result does not depend on its lane or block, on the number of columns (the
    padding lanes) or on the others, bitwise, also with Cosserat and loaded columns (the
    general path) among them; integrate is the same map, with or without a trajectory."""
    load = (0.0, 0.0, 0.0)
    kh = rod_parameters(EI, GJ, EA, 0.38 * EA, load, "kirchhoff")
    others = [kh, PARAMS["kirchhoff"], PARAMS["cosserat"]] if general else [kh]
    M = 19
    Y0 = np.stack([_random_state() for _ in range(M)], axis=1)
    P = np.stack([others[j % len(others)] for j in range(M)], axis=1)
    lengths = 0.2 + 0.1 * RNG.random(M)
    hs = lengths / 10
    Y = Y0.copy()
    with np.errstate(all="raise"):
        K._integrate_batch(Y, hs, 10, P)
    assert np.isfinite(Y).all()
    for j in [0, 7, 8, 18]:
        for sub in [[j], list(range(j, M)), [j, *range(j)]]:
            Ys = Y0[:, sub].copy()
            K._integrate_batch(Ys, hs[sub], 10, P[:, sub])
            np.testing.assert_array_equal(Ys[:, 0], Y[:, j])
    empty = np.empty((0, 13))
    for j in range(M):
        traj = np.empty((11, 13))
        y = K.integrate(Y0[:, j], lengths[j], 10, P[:, j], empty)
        np.testing.assert_array_equal(y, Y[:, j])
        np.testing.assert_array_equal(K.integrate(Y0[:, j], lengths[j], 10, P[:, j], traj), y)
        np.testing.assert_array_equal(traj[-1], y)


@pytest.mark.parametrize("model", ["kirchhoff", "cosserat"])
def test_constant_force_kernels_are_the_general_map(model):
    """Without a distributed load the forces are constant: _batch_run_kh and _batch_run_ch
    (one RK4 loop, _make_const_force_run) are the general kernel's map on such rods, to
    rounding (the general one integrates n' = 0 as well)."""
    prm = rod_parameters(EI, GJ, EA, 0.38 * EA, (0.0, 0.0, 0.0), model)
    M = 21
    Y0 = np.stack([_random_state() for _ in range(M)], axis=1)
    P = np.repeat(prm[:, None], M, axis=1)
    hs = (0.2 + 0.1 * RNG.random(M)) / 10
    W0, off, nbk, nbc, nb = K._batch_pack(Y0, hs, P)
    assert (nbk, nbc) == ((nb, nb) if model == "kirchhoff" else (0, nb))
    special, general = W0.copy(), W0.copy()
    (K._batch_run_kh if model == "kirchhoff" else K._batch_run_ch)(special, 0, nb, 10)
    K._batch_run_gen(general, 0, nb, 10)
    Ys, Yg = np.empty_like(Y0), np.empty_like(Y0)
    K._batch_unpack(special, off, Ys)
    K._batch_unpack(general, off, Yg)
    np.testing.assert_array_equal(Ys[7:10], Y0[7:10])  # n: constant, not integrated
    scale = np.abs(Yg).max(axis=1, keepdims=True) + 1e-300
    assert np.max(np.abs(Ys - Yg) / scale) <= 1e-14
    assert np.max(np.abs(Ys - Y0) / scale) > 1e-3  # the states did move


# ----------------------------------------------------------------------------- singular values
EPS = np.finfo(float).eps


def _sv_kernel(A):
    work = np.empty(K.sv_work_size(*A.shape))
    hi, lo = K.sv_extremes(A, work)
    out = np.empty(min(A.shape))
    K.sv_all(A, work, out)
    return hi, lo, out


def _assert_sv_close(A, sv=None, rtol_max=1e-14, abs_min=64.0):
    """sv_extremes and sv_all against LAPACK: sigma_max to rtol_max, the others to
    abs_min eps sigma_max (a backward stable bidiagonalisation)."""
    sv = np.linalg.svd(A, compute_uv=False) if sv is None else sv
    hi, lo, out = _sv_kernel(A)
    assert abs(hi - sv[0]) <= rtol_max * sv[0], (hi, sv[0])
    assert abs(lo - sv[-1]) <= abs_min * EPS * sv[0], (lo, sv[-1], sv[0])
    np.testing.assert_allclose(out, sv, rtol=0, atol=abs_min * EPS * sv[0])
    return hi, lo


@pytest.mark.parametrize("shape", [(42, 42), (50, 42), (42, 50), (3, 3), (3, 6), (6, 3),
                                   (2, 2), (1, 1), (1, 4), (4, 1), (8, 8)])
def test_singular_values_match_lapack_on_random_matrices(shape):
    for _ in range(10):
        A = RNG.normal(size=shape) * 10.0 ** RNG.uniform(-3, 3)
        hi, lo = _assert_sv_close(A)
        sv = np.linalg.svd(A, compute_uv=False)
        if sv[0] / sv[-1] < 1e3:  # well conditioned: sigma_min to relative rounding too
            assert abs(lo - sv[-1]) <= 1e-12 * sv[-1]
    # non-contiguous input (a column slice, as the workspace path passes it)
    B = RNG.normal(size=(shape[0], shape[1] + 3))[:, :shape[1]]
    _assert_sv_close(B)


def _solver_jacobians(name, force):
    from pcmkit.analysis import jacobian as JJ

    robot = pcmkit.load_design(name)
    sol = robot.forward(robot.home_inputs, force=force)
    assert sol.converged
    c = JJ._constants(robot)
    J, _ = JJ._linearize(robot, sol)
    Js = J * robot.engine.column_units()
    return Js[:, :c.nr], Js[:, c.icol]


@pytest.mark.parametrize("name", ["keops-delta", "stewart-gough"])
@pytest.mark.parametrize("force", [None, [0.0, 0.0, 50.0]])
def test_singular_values_of_the_solver_jacobians(name, force):
    """Clusters of nearly equal top singular values and degenerate pairs."""
    for A in _solver_jacobians(name, force):
        sv = np.linalg.svd(A, compute_uv=False)
        _assert_sv_close(A, sv)
        work = np.empty(REF.sv_work_size(*A.shape))
        np.testing.assert_allclose(K.sv_extremes(A, work), REF.sv_extremes(A, work),
                                   rtol=16 * EPS * sv[0] / sv[-1])


def test_singular_values_of_clusters_and_graded_matrices():
    n = 42
    U, _ = np.linalg.qr(RNG.normal(size=(n, n)))
    V, _ = np.linalg.qr(RNG.normal(size=(n, n)))
    # 12 equal top values, degenerate pairs below
    s = np.concatenate([np.ones(12), np.repeat(np.linspace(0.9, 0.1, 15), 2)])
    _assert_sv_close((U * s) @ V.T, s, rtol_max=4e-15)
    for cond in (1e8, 1e10, 1e12):
        s = np.geomspace(1.0, 1.0 / cond, n)
        hi, lo = _assert_sv_close((U * s) @ V.T, s)
        assert abs(lo - s[-1]) <= 16 * EPS * cond * s[-1]
        # graded rows: the same accuracy class
        A = (U * s) @ V.T * np.geomspace(1.0, 1e-6, n)[:, None]
        _assert_sv_close(A)


def test_singular_values_of_clusters_of_several_sizes_at_both_ends():
    """Multiple and nearly multiple extreme values (the Laguerre steps of sv_extremes'
    multiplicity model): sigma_max to 4 eps, a well conditioned sigma_min to 1e-12."""
    n = 42
    U, _ = np.linalg.qr(RNG.normal(size=(n, n)))
    V, _ = np.linalg.qr(RNG.normal(size=(n, n)))
    for m in (2, 3, 5, 12, 20, 41):
        for spread in (0.0, 1e-14, 1e-9, 1e-6):
            top = 1.0 - spread * np.arange(m)
            for s in (np.concatenate([top, np.linspace(0.8, 0.1, n - m)]),
                      np.concatenate([np.linspace(1.0, 0.2, n - m), 0.1 * top[::-1]])):
                s = np.sort(s)[::-1]
                hi, lo = _assert_sv_close((U * s) @ V.T, s, rtol_max=4e-15)
                assert abs(lo - s[-1]) <= 1e-12 * s[-1], (m, spread, lo, s[-1])
    # exactly equal values: an orthogonal matrix (all 42), diagonal ones with repeats
    for A in (3.0 * U, np.eye(n), np.diag(np.repeat([2.0, 1.0, 0.5], 14)), np.eye(5)):
        sv = np.linalg.svd(A, compute_uv=False)
        hi, lo = _assert_sv_close(A, sv, rtol_max=4e-15)
        assert abs(lo - sv[-1]) <= 1e-12 * sv[-1]


def test_singular_values_scale_exactly_by_powers_of_two():
    A = RNG.uniform(0.5, 1.0, size=(42, 42)) * RNG.choice([-1.0, 1.0], size=(42, 42))
    hi, lo, out = _sv_kernel(A)
    for e in (-1010, -600, 600, 1000):  # |exponent| >= 1000: scaled in two steps
        his, los, outs = _sv_kernel(A * 2.0 ** e)
        assert (his, los) == (hi * 2.0 ** e, lo * 2.0 ** e)
        np.testing.assert_array_equal(outs, out * 2.0 ** e)


def test_singular_values_of_singular_zero_and_nonfinite_matrices():
    from pcmkit.analysis.jacobian import _sv_all, _sv_measures

    A = RNG.normal(size=(42, 42))
    A[:, 0] = 0.0  # exactly singular: a zero bidiagonal entry
    hi, lo, out = _sv_kernel(A)
    assert lo == 0.0 and out[-1] == 0.0
    assert _sv_measures(K, A, np.empty(K.sv_work_size(42, 42))) == (0.0, np.inf)
    B = RNG.normal(size=(42, 20)) @ RNG.normal(size=(20, 42))  # rank 20
    _assert_sv_close(B)
    hi, lo, out = _sv_kernel(B)
    assert lo <= 16 * EPS * hi and np.all(out[20:] <= 16 * EPS * hi)
    for shape in ((42, 42), (3, 6), (1, 1)):
        hi, lo, out = _sv_kernel(np.zeros(shape))
        assert (hi, lo) == (0.0, 0.0) and not out.any()
    for bad in (np.nan, np.inf, -np.inf):
        for shape in ((42, 42), (3, 6)):
            A = RNG.normal(size=shape)
            A[1, 2] = bad
            hi, lo, out = _sv_kernel(A)
            assert np.isnan(hi) and np.isnan(lo) and np.isnan(out).all()
            work = np.empty(K.sv_work_size(*shape))
            for kern in (K, REF):
                with pytest.raises(np.linalg.LinAlgError, match="SVD did not converge"):
                    _sv_measures(kern, A, work)
                with pytest.raises(np.linalg.LinAlgError, match="SVD did not converge"):
                    _sv_all(kern, A, work)


def test_singular_values_match_reference():
    for shape in ((42, 42), (3, 3), (3, 6)):
        A = RNG.normal(size=shape)
        work = np.empty(K.sv_work_size(*shape))
        assert K.sv_work_size(*shape) == REF.sv_work_size(*shape)
        np.testing.assert_allclose(K.sv_extremes(A, work), REF.sv_extremes(A, work),
                                   rtol=1e-12)
        out_k, out_r = np.empty(min(shape)), np.empty(min(shape))
        K.sv_all(A, work, out_k)
        REF.sv_all(A, work, out_r)
        np.testing.assert_allclose(out_k, out_r, rtol=1e-12)


def _unit(v):
    return v / np.linalg.norm(v)


@pytest.mark.parametrize("angle", [0.3, 2.0, 3.1])  # the trace branch, then each diagonal one
def test_solution_summary_matches_reference(angle):
    """Orthonormalised rotation, quaternion, joint tilts from the mounting axes, parasitic
    angle and tilt: compiled kernel and NumPy twin agree."""
    N = 6
    for axis in (np.array([1.0, 0.2, 0.1]), np.array([0.1, -1.0, 0.3]),
                 np.array([0.2, 0.1, 1.0])):
        R0 = pcmkit.rotations.matrix_from_rotation_vector(angle * _unit(axis))
        R = R0 + RNG.normal(size=(3, 3)) * 1e-9  # the solver's drift from orthogonality
        tips = np.stack([_random_state() for _ in range(N)])
        joint_axis = np.array([_unit(RNG.normal(size=3)) for _ in range(N)])
        joint_axis.setflags(write=False)  # as the robot's layout
        out = []
        for kern in (K, REF):
            R_out, q, jt = np.empty((3, 3)), np.empty(4), np.empty(N)
            par, tilt = kern.solution_summary(R, tips, joint_axis, R_out, q, jt)
            out.append((R_out, q, jt, np.array([par, tilt])))
        for a, b in zip(*out, strict=True):
            np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-13)
        R_out, q, jt, (par, _) = out[0]
        np.testing.assert_allclose(R_out.T @ R_out, np.eye(3), atol=1e-14)
        np.testing.assert_allclose(pcmkit.rotations.matrix_from_quaternion(q), R_out,
                                   atol=1e-13)
        assert q[0] >= 0 and par == pytest.approx(angle, abs=1e-8)
        # the tilt is the angle between each tip tangent and the rotated mounting axis
        for i in range(N):
            t = pcmkit.rotations.matrix_from_quaternion(tips[i, 3:7])[:, 2]
            c = np.clip(t @ (R_out @ joint_axis[i]), -1.0, 1.0)
            assert jt[i] == pytest.approx(np.arccos(c), abs=1e-7)


@pytest.mark.parametrize("name", ["keops-delta", "vertical-delta", "horizontal-delta",
                                  "rotational-delta", "stewart-gough"])
def test_joint_tilt_is_measured_from_the_mounting_axis(name):
    robot = pcmkit.load_design(name)
    lay = robot.engine.data
    assert not lay.joint_axis.flags.writeable  # read-only: one compiled copy of the kernels
    np.testing.assert_array_equal(lay.joint_axis,
                                  [rod.mounting_axis for rod in robot.design.rods])
    home = robot.home_solution()
    # the built-in Delta joints are mounted along the home rods, stewart-gough's along the
    # platform normal which its free-twist joints hold the rods to: no tilt at home
    assert home.joint_tilt.max() < 1e-8
    if name == "keops-delta":
        # the same design with the platform normal as axis sits at the rods' home angle
        normal = pcmkit.Robot(dataclasses.replace(robot.design, rods=tuple(
            dataclasses.replace(r, joint_axis=(0.0, 0.0, 1.0)) for r in robot.design.rods)))
        angle = np.arccos(np.array([r.mounting_axis[2] for r in robot.design.rods]))
        np.testing.assert_allclose(normal.home_solution().joint_tilt, angle, atol=1e-7)
        assert angle.min() > np.radians(20)

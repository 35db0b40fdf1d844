"""The warm-start predictor (polynomial extrapolation along a chain of solves) and the
fresh-start rule of the Newton solver."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import pcmkit
from pcmkit import solve as S


@pytest.fixture(scope="module")
def keops():
    return pcmkit.load_design("keops-delta")


def _line(n, step=1.0, direction=(1.0, 0.0)):
    d = np.asarray(direction)
    return [k * step * d for k in range(n)]


def test_weights_are_lagrange_extrapolation_on_a_line():
    cs = _line(4)
    w = S._extrapolation_weights(cs, np.array([4.0, 0.0]))
    np.testing.assert_allclose(w, [-1.0, 4.0, -6.0, 4.0])
    # a cubic in the path coordinate is reproduced exactly from uneven (within 2x) steps
    t = np.array([0.0, 0.7, 1.5, 2.6])
    w = S._extrapolation_weights([np.array([x, 0.0]) for x in t], np.array([3.4, 0.0]))
    f = lambda x: 2.0 - x + 0.5 * x**2 - 0.1 * x**3  # noqa: E731
    assert abs(w @ f(t) - f(3.4)) < 1e-12


def test_weights_use_only_the_straight_regular_tail():
    # a corner two points back: only the last two points are on the line of the new step
    cs = [np.array([0.0, -2.0]), np.array([0.0, -1.0]), np.array([0.0, 0.0]),
          np.array([1.0, 0.0])]
    w = S._extrapolation_weights(cs, np.array([2.0, 0.0]))
    np.testing.assert_allclose(w, [-1.0, 2.0])
    # reversal, sideways step, zero step, or a step much longer than the last: no prediction
    for c_new in ([0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [4.0, 0.0]):
        assert S._extrapolation_weights(cs, np.array(c_new)) is None


def _path(robot, n, force, predictor, monkeypatch):
    monkeypatch.setattr(S, "USE_PREDICTOR", predictor)
    sol = robot.forward(robot.home_inputs, force=force)
    out = []
    for k in range(1, n + 1):
        u = robot.home_inputs.copy()
        u[0] += 0.001 * k
        sol = robot.forward(u, force=force, guess=sol)
        assert sol.converged, sol.message
        out.append(sol)
    return out


@pytest.mark.parametrize("fz", [0.0, 50.0])
def test_predictor_saves_iterations_and_changes_no_result(keops, monkeypatch, fz):
    force = [0.0, 0.0, fz]
    plain = _path(keops, 10, force, False, monkeypatch)
    pred = _path(keops, 10, force, True, monkeypatch)
    for a, b in zip(plain, pred, strict=True):
        # the same equilibrium to the convergence tolerance (the discretisation error of the
        # pose is ~3e-7 m, benchmarks/bench_solvers.py)
        np.testing.assert_allclose(a.position, b.position, atol=2e-8)
        np.testing.assert_allclose(a.quaternion, b.quaternion, atol=2e-8)
    # from the 4th solve on the polynomial (cubic or higher) predictor applies
    it_plain = sum(s.iterations for s in plain[4:])
    it_pred = sum(s.iterations for s in pred[4:])
    assert it_pred < 0.6 * it_plain, (it_pred, it_plain)


def test_bad_prediction_falls_back_to_the_previous_solution(keops, monkeypatch):
    force = [0.0, 0.0, 10.0]
    good = _path(keops, 6, force, True, monkeypatch)[-1]
    real = keops.engine.kernels.predict_state
    calls = []

    def wrong(w, H, nodes, position, R, inputs):
        real(w, H, nodes, position, R, inputs)
        nodes[:, :, 7:13] *= -50.0  # absurd rod forces: this start cannot converge
        calls.append(1)

    monkeypatch.setattr(keops.engine.kernels, "predict_state", wrong)
    again = _path(keops, 6, force, True, monkeypatch)[-1]
    assert calls, "the predictor was not used"
    assert again.converged
    np.testing.assert_allclose(again.position, good.position, atol=2e-8)


def test_fresh_start_rule():
    lin = S._Linearization("forward", np.zeros(1), (np.eye(1), np.zeros(1, dtype=int)))
    assert not lin.start_fresh()
    assert not dataclasses.replace(lin, chord_failures=1).start_fresh()
    two = dataclasses.replace(lin, chord_failures=2)
    assert two.start_fresh()
    assert not dataclasses.replace(two, fresh_streak=S.FRESH_RETRY).start_fresh()


def test_fresh_start_rule_under_load(keops, monkeypatch):
    """At Fz = 50 N chord steps from the last Jacobian fail along a 1 mm path (see solve.py):
    the chain learns to start fresh, and retries chord steps every FRESH_RETRY-th solve."""
    sols = _path(keops, 12, [0.0, 0.0, 50.0], True, monkeypatch)
    lins = [s.state.lin for s in sols]
    assert any(lin.start_fresh() for lin in lins)
    assert any(0 < lin.fresh_streak for lin in lins)
    assert all(lin.fresh_streak <= S.FRESH_RETRY for lin in lins)

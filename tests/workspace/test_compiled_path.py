"""The compiled per-point path of the wavefront (pcmkit.analysis._wavefront) against the
reference path it composes (robot.inverse from the predicted start, then _assess): the same
points in the same order, the same stop reasons, solver statuses and iteration counts, and
the same stored values to rounding; and the predictor it uses."""

from __future__ import annotations

import numpy as np
import pytest

import pcmkit
from pcmkit.analysis import workspace as W
from pcmkit.analysis.workspace import LIMITS, LoadCase, WavefrontOptions, solve_plane

EXACT = ("i", "j", "stop_reason", "solver_status", "iterations", "jacobians", "parent_di",
         "parent_dj", "ik_det_sign")
# values that go through a singular value or a condition number carry the Jacobian's
# conditioning (1e7..1e9 under 50 N): rounding differences of the states grow by that much
LOOSE = ("JT_singular_values", "JT_condition_number", "ik_condition_number",
         "ik_min_singular_value", "fk_condition_number")


def _plane(robot, z, load, opts, compiled, monkeypatch):
    monkeypatch.setattr(W, "_COMPILED", compiled)
    return solve_plane(robot, z, load, opts)


def _assert_same_plane(got, ref):
    assert set(got) == set(ref)
    for name in EXACT:
        np.testing.assert_array_equal(got[name], ref[name], err_msg=name)
    for name in ("inputs", "quaternion", "parasitic_angle", "tilt", "max_strain", "joint_tilt",
                 *LOOSE):
        rtol = 1e-6 if name in LOOSE else 1e-9
        np.testing.assert_allclose(got[name], ref[name], rtol=rtol, atol=1e-13, err_msg=name)
    for name in got:
        assert got[name].dtype == ref[name].dtype, name


@pytest.mark.parametrize("design,force,z,limits,step", [
    ("keops-delta", (0.0, 0.0, 0.0), 0.46, ("actuator_range",), 0.02),
    # 10 mm: a front of more than the compiled plane's 16 initial hand-over slots
    ("keops-delta", (0.0, 0.0, 0.0), 0.40, ("actuator_range",), 0.01),
    ("keops-delta", (0.0, 0.0, 50.0), 0.44, ("actuator_range",), 0.02),
    ("rotational-delta", (0.0, 0.0, 10.0), 0.70, ("actuator_range", "strain_limit"), 0.02),
    ("stewart-gough", (0.0, 0.0, 0.0), None, LIMITS, 0.02),
])
def test_compiled_path_is_the_reference_path(design, force, z, limits, step, monkeypatch):
    robot = pcmkit.load_design(design)
    if z is None:
        z = float(robot.home_solution().position[2])
    load = LoadCase.from_wrench(force)
    opts = WavefrontOptions(step, limits=limits, max_radius=0.1)
    ref = _plane(robot, z, load, opts, False, monkeypatch)
    got = _plane(robot, z, load, opts, True, monkeypatch)
    assert (got["stop_reason"] == 0).sum() >= 10
    _assert_same_plane(got, ref)
    if step == 0.01:
        # the largest front (points accepted, their neighbours pending) exceeded 16
        assert (got["stop_reason"] == 0).sum() > 200
    # the per-point times: measured on every solved point, none on the grid limit
    solved = got["solver_status"] >= 0
    assert np.all(got["seconds"][solved] > 0)
    assert np.all(got["solve_seconds"][solved] > 0)
    assert np.all(got["seconds"] >= got["solve_seconds"])
    assert np.all(got["seconds"][~solved] == 0)


def test_failed_centre_seed_is_reached_by_the_wavefront(monkeypatch):
    """A centre whose cold solve fails is kept aside; the wavefront from the next seed
    solves it warm (once), on both paths alike."""
    robot = pcmkit.load_design("keops-delta")
    cold = W._cold_solve

    def failing_centre(robot, position, load, orientation):
        if position[0] == 0 and position[1] == 0:
            return robot.inverse([0.0, 0.0, 5.0], enforce_limits=False)  # out of reach
        return cold(robot, position, load, orientation)

    monkeypatch.setattr(W, "_cold_solve", failing_centre)
    monkeypatch.setattr(W, "_from_loaded_home", failing_centre)  # (no load: the home pose)
    opts = WavefrontOptions(0.02, limits=("actuator_range",), max_radius=0.08,
                            seed_search=0.04)
    ref = _plane(robot, 0.46, LoadCase("no_load"), opts, False, monkeypatch)
    got = _plane(robot, 0.46, LoadCase("no_load"), opts, True, monkeypatch)
    _assert_same_plane(got, ref)
    assert (got["i"][0], got["j"][0]) == (1, 0)  # the seed: the first point of the ray
    centre = np.flatnonzero((got["i"] == 0) & (got["j"] == 0))
    assert len(centre) == 1 and got["stop_reason"][centre[0]] == 0
    assert (got["parent_di"][centre[0]], got["parent_dj"][centre[0]]) != (0, 0)


def test_compiled_path_is_used(monkeypatch):
    """With the numba backend the warm points do not go through robot.inverse."""
    robot = pcmkit.load_design("keops-delta")
    calls = []
    inverse = robot.inverse

    def counting(*args, **kw):
        calls.append(kw.get("guess") is not None)
        return inverse(*args, **kw)

    monkeypatch.setattr(robot, "inverse", counting)
    plane = solve_plane(robot, 0.46, LoadCase("no_load"),
                        WavefrontOptions(0.02, limits=("actuator_range",), max_radius=0.06))
    assert (plane["stop_reason"] == 0).sum() >= 9
    assert not any(calls)  # only the centre's cold solve


def test_predictor_saves_newton_iterations(monkeypatch):
    """Started from the tangent prediction, the points need fewer Newton iterations than
    started from the parent's state, and reach the same solutions."""
    robot = pcmkit.load_design("keops-delta")
    opts = WavefrontOptions(0.01, limits=("actuator_range",), max_radius=0.05)
    pred = solve_plane(robot, 0.46, LoadCase("no_load"), opts)
    monkeypatch.setattr(W, "_PREDICT", False)
    plain = solve_plane(robot, 0.46, LoadCase("no_load"), opts)
    ok_p, ok_q = pred["stop_reason"] == 0, plain["stop_reason"] == 0
    assert ok_p.sum() >= 60 and ok_p.sum() >= ok_q.sum()
    # each warm point's solve starts with a fresh Jacobian (+ 1 for the measures)
    warm = ok_p & ((pred["parent_di"] != 0) | (pred["parent_dj"] != 0))
    assert np.all(pred["jacobians"][warm] >= 2)
    assert pred["iterations"][ok_p].mean() < 0.9 * plain["iterations"][ok_q].mean()
    key_p = {(i, j): k for k, (i, j) in enumerate(zip(pred["i"], pred["j"], strict=True))}
    both = [(key_p[(i, j)], k) for k, (i, j) in enumerate(zip(plain["i"], plain["j"],
                                                               strict=True))
            if ok_q[k] and (i, j) in key_p and ok_p[key_p[(i, j)]]]
    assert len(both) >= 60
    a, b = zip(*both, strict=True)
    np.testing.assert_allclose(pred["inputs"][list(a)], plain["inputs"][list(b)], rtol=0,
                               atol=1e-8)


def test_predict_start_kernel_is_the_python_predictor():
    """predict_start (compiled) moves the parent's state as pcmkit.solve._apply does with
    the tangent step."""
    from pcmkit.analysis import _wavefront as PW

    robot = pcmkit.load_design("keops-delta")
    lay = robot.engine.data
    parent = robot.inverse([0.03, 0.01, 0.45])
    _, _, h = W._assess(robot, parent, None, WavefrontOptions(0.01), handover=True)
    d = np.array([0.01, 0.0, 0.0])
    start = W._predicted(robot, parent, h, d)
    py = start.state
    assert py.lin is None  # the child's solve starts with a fresh Jacobian
    N, S = lay.n_rods, lay.n_segments
    nodes, R, inputs = np.empty((N, S, 13)), np.empty((3, 3)), np.empty(robot.n_inputs)
    PW.predict_start(parent.state.nodes, parent.state.rotation, parent.state.inputs, h.tangent,
                     d, h.lin.Phi, h.dpos, h.dlength, lay.rod_input, lay.Bm, lay.nz, lay.z_off,
                     lay.Ls, np.zeros((N, max(S - 1, 0), 12)), nodes, R, inputs,
                     np.empty(h.tangent.shape[0]), np.empty((N, 3)), np.empty(N))
    np.testing.assert_allclose(nodes, py.nodes, rtol=0, atol=1e-14)
    np.testing.assert_allclose(R, py.rotation, rtol=0, atol=1e-15)
    np.testing.assert_allclose(inputs, py.inputs, rtol=0, atol=1e-15)
    assert np.abs(nodes - parent.state.nodes).max() > 1e-4  # it moved
    # the prediction is the tangent: the solution 10 mm away is much closer to it than to
    # the parent (second order against first)
    child = robot.inverse(parent.position + d, guess=parent)
    err_pred = np.abs(inputs - child.inputs).max()
    err_parent = np.abs(parent.inputs - child.inputs).max()
    assert err_pred < 0.1 * err_parent


def test_reference_backend_plane_is_the_compiled_plane():
    """The reference (NumPy) backend runs the Python wavefront with its own kernels; it
    finds the same points, reasons and values as the compiled plane."""
    opts = WavefrontOptions(0.02, limits=("actuator_range",), max_radius=0.02)
    ref = solve_plane(pcmkit.load_design("keops-delta", backend="reference"), 0.46,
                      LoadCase("no_load"), opts)
    got = solve_plane(pcmkit.load_design("keops-delta"), 0.46, LoadCase("no_load"), opts)
    assert (got["stop_reason"] == 0).sum() >= 5
    for name in ("i", "j", "stop_reason", "solver_status", "parent_di", "parent_dj",
                 "ik_det_sign"):
        np.testing.assert_array_equal(got[name], ref[name], err_msg=name)
    for name in ("inputs", "quaternion", "parasitic_angle", "max_strain", *LOOSE):
        np.testing.assert_allclose(got[name], ref[name], rtol=1e-6, atol=1e-12, err_msg=name)


def test_compiled_plane_pauses_and_grows_without_changing_the_result(monkeypatch):
    """The compiled plane returns to Python every _BUDGET points (a Ctrl-C is handled
    there) and asks for more hand-over slots when the front needs them; neither changes
    the result: 1 point per call and 2 initial slots give the defaults' plane."""
    robot = pcmkit.load_design("keops-delta")
    opts = WavefrontOptions(0.01, limits=("actuator_range",), max_radius=0.06)
    ref = solve_plane(robot, 0.44, LoadCase("no_load"), opts)
    calls = []
    from pcmkit.analysis import _wavefront as PW

    plane_wavefront = PW.plane_wavefront

    def counting(*args):
        status = plane_wavefront(*args)
        calls.append(status)
        return status

    monkeypatch.setattr(PW, "plane_wavefront", counting)
    monkeypatch.setattr(W, "_BUDGET", 1)
    monkeypatch.setattr(W, "_SLOTS", 2)
    got = solve_plane(robot, 0.44, LoadCase("no_load"), opts)
    assert (got["stop_reason"] == 0).sum() >= 80
    assert calls.count(PW.PW_NEED_SLOTS) >= 3  # 2 -> 4 -> 8 -> 16 slots at least
    assert calls.count(PW.PW_PAUSED) >= len(got["i"]) - 2
    assert calls[-1] == PW.PW_DONE
    for name in ref:
        if name not in ("seconds", "solve_seconds"):
            np.testing.assert_array_equal(got[name], ref[name], err_msg=name)

"""Trajectories: generators, warm-started solves, failures, limit checks, singularities."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

import pcmkit
from pcmkit.analysis import trajectory as tr
from pcmkit.io import TimedPath

# ------------------------------------------------------------------------------ generators


def test_min_jerk_profile():
    tau = np.linspace(0, 1, 2001)
    s = tr.min_jerk(tau)
    ds = np.gradient(s, tau)
    dds = np.gradient(ds, tau)
    assert s[0] == 0 and s[-1] == 1 and np.all(np.diff(s) >= 0)
    assert ds.max() == pytest.approx(tr.MIN_JERK_PEAK_SPEED, rel=1e-5)
    assert np.abs(dds).max() == pytest.approx(tr.MIN_JERK_PEAK_ACCELERATION, rel=1e-3)
    assert abs(ds[0]) < 1e-5 and abs(ds[-1]) < 1e-5


@pytest.mark.parametrize("axis", ["x", "y", "z"])
def test_line_through_the_centre_at_the_paper_speed(axis):
    c = np.array([0.0, 0.0, 0.46])
    p = tr.line(c, axis, amplitude=0.04, dwell=0.5, sample_rate=1000)
    k = "xyz".index(axis)
    np.testing.assert_allclose(p.values[0], c)
    np.testing.assert_allclose(p.values[-1], c)
    assert p.values[:, k].max() == pytest.approx(c[k] + 0.04, abs=1e-9)
    assert p.values[:, k].min() == pytest.approx(c[k] - 0.04, abs=1e-9)
    others = [j for j in range(3) if j != k]
    np.testing.assert_allclose(p.values[:, others], np.tile(c[others], (p.n_points, 1)))
    speed = np.linalg.norm(np.gradient(p.values, p.t, axis=0), axis=1)
    assert speed.max() == pytest.approx(tr.DEFAULT_SPEED, rel=1e-3)
    # at rest during the dwell at both ends
    assert np.all(speed[p.t < 0.5] < 1e-9) and np.all(speed[p.t > p.t[-1] - 0.5] < 1e-9)


def test_point_to_point_duration_from_speed_and_acceleration():
    a, b = [0, 0, 0.46], [0.05, 0, 0.46]
    p = tr.point_to_point(a, b, dwell=0.0, speed=0.1)
    assert p.duration == pytest.approx(1.875 * 0.05 / 0.1)
    slow = tr.point_to_point(a, b, dwell=0.0, speed=0.1, acceleration=0.05)
    assert slow.duration == pytest.approx(np.sqrt(tr.MIN_JERK_PEAK_ACCELERATION * 0.05 / 0.05))
    acc = np.gradient(np.gradient(slow.values[:, 0], slow.t), slow.t)
    assert np.abs(acc).max() <= 0.05 * 1.01


def test_circle_generator():
    c = np.array([0.0, 0.0, 0.46])
    p = tr.circle(c, radius=0.02, plane="xy", dwell=0.2, sample_rate=500)
    r = np.hypot(p.values[:, 0], p.values[:, 1])
    assert r.max() == pytest.approx(0.02, abs=1e-12)
    np.testing.assert_allclose(p.values[:, 2], 0.46)
    np.testing.assert_allclose(p.values[[0, -1]], [c, c], atol=1e-12)
    speed = np.linalg.norm(np.gradient(p.values, p.t, axis=0), axis=1)
    assert speed.max() <= tr.DEFAULT_SPEED * 1.001


def test_generators_refuse_bad_arguments():
    with pytest.raises(ValueError, match="axis"):
        tr.line([0, 0, 0.46], "w")
    with pytest.raises(ValueError, match="speed"):
        tr.line([0, 0, 0.46], "x", speed=0.0)
    with pytest.raises(ValueError, match="points"):
        tr.waypoints([[0, 0, 0.46]])


# ------------------------------------------------------------------------------ solving


def test_keops_line_x_is_warm_started_and_matches_independent_solves(keops, keops_x):
    traj = keops_x
    assert traj.kind == "inverse" and traj.all_converged and not traj.failures
    assert traj.n_points == int(np.ceil(traj.path.duration * 50)) + 1
    np.testing.assert_allclose(np.diff(traj.t), 0.02, atol=1e-12)
    # continuation: warm solves need few iterations
    assert np.median(traj.iterations[1:]) <= 5
    # the same set-points from cold, independent solves
    for k in (0, traj.n_points // 4, traj.n_points // 2):
        cold = keops.inverse(traj.position[k])
        assert cold.converged
        np.testing.assert_allclose(cold.inputs, traj.inputs[k], atol=1e-8)
    # along x through the centre: guides 2 and 3 mirror each other, y stays 0
    np.testing.assert_allclose(traj.inputs[:, 1], traj.inputs[:, 2], atol=1e-9)
    np.testing.assert_allclose(traj.position[:, 1], 0.0, atol=1e-9)
    # the platform follows the path
    np.testing.assert_allclose(traj.position, tr._targets(traj.path, traj.t, "cubic")[0],
                               atol=1e-9)
    # quasi-translational near the centre, tilting away from it (paper, section 3.2)
    centre = np.abs(traj.position[:, 0]) < 0.002
    assert np.degrees(traj.parasitic_angle[centre]).max() < 0.1
    assert np.degrees(traj.parasitic_angle).max() > 0.3


def _spy(monkeypatch, robot, method):
    """Record (guess, result) of every solve of ``robot.method``."""
    calls = []
    real = getattr(robot, method)

    def spy(*args, guess=None, **kwargs):
        sol = real(*args, guess=guess, **kwargs)
        calls.append((guess, sol))
        return sol

    monkeypatch.setattr(robot, method, spy)
    return calls


def test_each_point_is_warm_started_from_the_last_converged_one(keops, monkeypatch):
    calls = _spy(monkeypatch, keops, "inverse")
    p = tr.point_to_point([0, 0, 0.46], [0.003, 0.002, 0.46], duration=0.5, dwell=0.1)
    traj = tr.solve_trajectory(keops, p, rate=20.0, singularity=None)
    assert traj.all_converged and len(calls) == traj.n_points
    assert calls[0][0] is None  # the first from the home pose
    for (guess, _), (_, previous) in zip(calls[1:], calls[:-1], strict=True):
        assert guess is previous


def test_input_rates_are_the_time_derivative_of_the_inputs(keops_x):
    traj = keops_x
    dt = 1.0 / traj.rate
    central = (traj.inputs[2:] - traj.inputs[:-2]) / (2 * dt)
    np.testing.assert_allclose(traj.input_rates[1:-1], central, atol=1e-9)
    peak = np.abs(traj.input_rates).max()
    assert 0.02 < peak < 0.1  # below the design's 0.1 m/s
    acc = (traj.input_rates[2:] - traj.input_rates[:-2]) / (2 * dt)
    np.testing.assert_allclose(traj.input_accelerations[1:-1], acc, atol=1e-8)


def test_rotational_delta_trajectory_in_radians(rotational, rotational_y):
    traj = rotational_y
    assert traj.input_units == ("rad", "rad", "rad")
    lo, hi = rotational.input_limits.T
    assert np.all(traj.inputs >= lo) and np.all(traj.inputs <= hi)
    np.testing.assert_allclose(traj.position[:, 0], 0.0, atol=1e-9)
    assert np.abs(traj.input_rates).max() < 0.4  # rad/s, the design's limit


def test_forward_path_reproduces_the_inverse_one(keops, keops_x):
    k = slice(0, None, 5)
    fk_path = TimedPath(keops_x.t[k], "inputs", keops_x.inputs[k])
    fk = tr.solve_trajectory(keops, fk_path, rate=10.0)
    assert fk.kind == "forward" and fk.ok
    np.testing.assert_allclose(fk.position, keops_x.position[k], atol=1e-8)
    np.testing.assert_allclose(fk.quaternion, keops_x.quaternion[k], atol=1e-8)


def test_loaded_trajectory(keops):
    p = tr.point_to_point([0, 0, 0.46], [0.01, 0.0, 0.46], duration=0.5, dwell=0.1)
    traj = tr.solve_trajectory(keops, p, rate=20.0, force=[0, 0, 20])
    assert traj.all_converged
    sol = keops.inverse(traj.position[-1], force=[0, 0, 20])
    np.testing.assert_allclose(traj.inputs[-1], sol.inputs, atol=1e-8)


def test_pose_design_uses_the_path_orientation():
    sg = pcmkit.load_design("stewart-gough")
    home = sg.home_solution()
    t = np.array([0.0, 0.1, 0.2])
    q = np.array([home.quaternion, home.quaternion,
                  [np.cos(0.005), np.sin(0.005), 0.0, 0.0]])
    p = TimedPath(t, "position", np.tile(home.position, (3, 1)), orientation=q)
    traj = tr.solve_trajectory(sg, p, rate=10.0, interpolation="linear")
    assert traj.all_converged
    np.testing.assert_allclose(traj.quaternion[-1], q[-1], atol=1e-9)
    with pytest.raises(ValueError, match="controls the position only"):
        tr.solve_trajectory(pcmkit.load_design("keops-delta"), p, rate=10.0)


def test_a_failed_point_is_reported_with_its_time_never_skipped(keops, monkeypatch):
    # straight down to the stroke end and beyond: the rods straighten, the solve fails
    calls = _spy(monkeypatch, keops, "inverse")
    p = tr.point_to_point([0, 0, 0.46], [0, 0, 0.75], duration=1.0, dwell=0.0)
    traj = tr.solve_trajectory(keops, p, rate=10.0, max_consecutive_failures=2)
    assert not traj.all_converged
    assert traj.n_points == 11  # every tick has a row
    first = traj.failures[0]
    assert first.status not in ("converged", "not_attempted") and first.message
    assert traj.t[first.index] == pytest.approx(first.t)
    assert not traj.converged[first.index] and np.isnan(traj.inputs[first.index]).all()
    assert np.all(traj.converged[:first.index])
    # the point after a failure starts again from the last converged solution
    last_good = calls[first.index - 1][1]
    assert last_good.converged and calls[first.index + 1][0] is last_good
    # after two failures in a row the rest is reported as not attempted
    assert traj.failures[-1].status == "not_attempted"
    assert f"{traj.t[traj.failures[-1].index]:.4f}" in traj.failures[-1].message
    with pytest.raises(ValueError, match="failed"):
        traj.write_csv("never-written.csv")


def test_bad_calls():
    robot = pcmkit.load_design("keops-delta")
    p = tr.point_to_point([0, 0, 0.46], [0.001, 0, 0.46], duration=0.1, dwell=0.0)
    with pytest.raises(ValueError, match="rate"):
        tr.solve_trajectory(robot, p, rate=0.0)
    with pytest.raises(ValueError, match="inputs"):
        tr.solve_trajectory(robot, TimedPath(np.array([0.0, 1.0]), "inputs",
                                             np.full((2, 2), 0.3)))
    with pytest.raises(ValueError, match="set-points"):
        tr.solve_trajectory(robot, p, rate=1e9)


# ------------------------------------------------------------------------------ limits


def test_speed_and_acceleration_violations_on_the_z_line(keops):
    # along z the guides move about twice as fast as the platform: 0.1 m/s is too fast
    p = tr.line(tr.workspace_centre(keops), "z", amplitude=0.02, dwell=0.2)
    traj = tr.solve_trajectory(keops, p, rate=50.0)
    assert traj.all_converged and not traj.ok
    speed = [v for v in traj.violations if v.check == "speed"]
    assert {v.item for v in speed} == {"input 1", "input 2", "input 3"}
    for v in speed:
        assert v.peak > v.limit == 0.1 and v.t_start <= v.t_peak <= v.t_end
        k = int(round((v.t_peak - traj.t[0]) * traj.rate))
        i = int(v.item.split()[1]) - 1
        assert abs(traj.input_rates[k, i]) == pytest.approx(v.peak)
        assert "m/s" in str(v) and f"{v.t_peak:.4f}" in str(v)
    # running it slower removes them
    factor = tr.time_scale_for_limits(keops, traj)
    assert factor > 1.5
    slower = tr.solve_trajectory(keops, tr.scale_time(p, factor), rate=50.0)
    assert slower.ok, slower.violations
    assert np.abs(slower.input_rates).max() <= 0.1


def test_stroke_violation(keops):
    # up the z axis (z down): the guides run past their 0.6 m stroke
    p = tr.point_to_point([0, 0, 0.46], [0, 0, 0.26], duration=20.0, dwell=0.0)
    traj = tr.solve_trajectory(keops, p, rate=2.0)
    stroke = [v for v in traj.violations if v.check == "stroke"]
    assert traj.all_converged and len(stroke) == 3
    assert all(v.limit == 0.6 and v.peak > 0.6 for v in stroke)
    assert np.nanmax(traj.inputs) == pytest.approx(max(v.peak for v in stroke))


def test_strain_and_joint_tilt_limits_from_the_design(keops_x, design_file):
    # mounted along the home rods, the joints tilt by a few degrees on this +-30 mm path
    path = design_file("keops-delta", {"strain_limit = 0.04": "strain_limit = 0.0013",
                                       "tilt_limit_deg = 30.0": "tilt_limit_deg = 5.0"})
    robot = pcmkit.load_design(path)
    traj = tr.solve_trajectory(robot, keops_x.path, rate=25.0, singularity=None)
    checks = {v.check for v in traj.violations}
    assert checks == {"strain", "joint_tilt"}
    for v in traj.violations:
        assert v.peak > v.limit
        if v.check == "strain":
            assert v.limit == 0.0013
            r = int(v.item.split()[1]) - 1
            assert np.nanmax(traj.max_strain[:, r]) == pytest.approx(v.peak)
    assert "deg" in str(next(v for v in traj.violations if v.check == "joint_tilt"))


def test_singularity_crossing_with_a_stub_measure(keops):
    p = tr.point_to_point([0, 0, 0.46], [0.004, 0, 0.46], duration=1.0, dwell=0.0)
    calls = []

    def stub(robot, sol):
        calls.append(float(sol.position[0]))
        sign = 1 if sol.position[0] < 0.0025 else -1
        return SimpleNamespace(det_sign=sign, condition_number=10.0,
                               min_singular_value=abs(sol.position[0] - 0.0025))

    traj = tr.solve_trajectory(keops, p, rate=40.0, singularity=stub, singularity_every=8)
    sing = [v for v in traj.violations if v.check == "singularity"]
    assert len(sing) == 1
    x = traj.position[:, 0]
    a = int(np.flatnonzero(x < 0.0025)[-1])
    assert sing[0].t_start == pytest.approx(traj.t[a])
    assert sing[0].t_end == pytest.approx(traj.t[a + 1])  # located to one set-point step
    assert len(calls) < traj.n_points  # not evaluated at every point
    assert np.isfinite(traj.det_sign[a]) and np.isfinite(traj.det_sign[a + 1])
    no = tr.solve_trajectory(keops, p, rate=40.0, singularity=None)
    assert not no.violations and any("not checked" in n for n in no.notes)


def test_real_singularity_measures_on_the_x_line(keops, keops_x):
    signs = keops_x.det_sign[np.isfinite(keops_x.det_sign)]
    assert signs.size >= 3 and np.all(signs == signs[0])
    assert np.nanmin(keops_x.condition_number) > 1

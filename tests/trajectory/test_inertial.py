"""Quasi-static inertial loads along trajectories (``solve_trajectory(..., inertial=True)``,
``pcmkit trajectory --inertial``): the platform's d'Alembert force at its centre of mass and,
for pose paths, the moment of its prescribed rotation."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

import pcmkit
from pcmkit.analysis.trajectory import point_to_point, solve_trajectory, workspace_centre
from pcmkit.design import Body, load_builtin, save_design
from pcmkit.io.paths import TimedPath, write_path_csv
from pcmkit.rotations import matrix_from_quaternion


def _heavy(name="keops-delta", mass=2.0, com=(0.0, 0.0, 0.0), inertia=(0.0,) * 6):
    d = load_builtin(name)
    return pcmkit.Robot(dataclasses.replace(d, platform_mass=mass, platform_com=com,
                                            platform_inertia=inertia))


def _move(robot, d=0.02, T=0.5):
    c = workspace_centre(robot)
    return point_to_point(c, c + np.array([d, 0.0, 0.0]), duration=T, dwell=0.2,
                          sample_rate=200.0), d, T


def test_inertial_force_is_mass_times_the_paths_acceleration():
    robot = _heavy()
    path, d, T = _move(robot)
    traj = solve_trajectory(robot, path, rate=200.0, inertial=True, singularity=None)
    assert traj.all_converged
    F = traj.inertial_force
    peak = 10.0 / math.sqrt(3.0) * d / T**2  # minimum jerk: peak acceleration
    assert np.linalg.norm(F, axis=1).max() == pytest.approx(2.0 * peak, rel=0.02)
    # d'Alembert: against the acceleration (towards +x first), none at rest
    first = np.argmax(np.abs(F[:, 0]))
    k_acc = int(np.argmax(traj.t > path.t[0] + 0.2 + 0.05))  # early in the move
    assert F[k_acc, 0] < 0 and abs(F[first, 1]) < 1e-9 and abs(F[first, 2]) < 1e-9
    rest = traj.t < path.t[0] + 0.15
    assert np.abs(F[rest]).max() < 1e-9
    static = solve_trajectory(robot, path, rate=200.0, singularity=None)
    np.testing.assert_allclose(traj.inputs[rest], static.inputs[rest], rtol=0, atol=1e-9)
    assert np.abs(traj.inputs - static.inputs).max() > 1e-5  # the load moved the actuators


def test_centre_of_mass_moment_uses_the_solved_rotation():
    robot = _heavy(com=(0.02, -0.01, 0.03))
    path, _, _ = _move(robot)
    traj = solve_trajectory(robot, path, rate=100.0, inertial=True, singularity=None)
    assert traj.all_converged
    for k in range(traj.n_points):
        rc = matrix_from_quaternion(traj.quaternion[k]) @ robot.design.platform_com
        np.testing.assert_allclose(traj.inertial_moment[k], np.cross(rc, traj.inertial_force[k]),
                                   rtol=0, atol=2e-12)  # the re-solve stops at 1e-12
    assert np.abs(traj.inertial_moment).max() > 1e-3


def test_prescribed_rotation_adds_its_inertia_moment():
    """A pose path turning about z at a constant angular acceleration alpha: the moment is
    -I_zz alpha about z (omega is parallel to I omega: no gyroscopic term)."""
    Izz = 2e-3
    robot = _heavy("stewart-gough", mass=0.3, inertia=(1e-3, 1e-3, Izz, 0.0, 0.0, 0.0))
    home = robot.home_solution()
    alpha = 4.0  # rad/s^2
    t = np.linspace(0.0, 0.2, 41)
    theta = 0.5 * alpha * t**2
    q = np.stack([np.cos(theta / 2), 0 * t, 0 * t, np.sin(theta / 2)], axis=1)
    path = TimedPath(t=t, kind="position", values=np.tile(home.position, (len(t), 1)),
                     orientation=q, source="spin")
    traj = solve_trajectory(robot, path, rate=200.0, inertial=True, singularity=None)
    assert traj.all_converged
    inner = slice(3, -3)  # the ends use one-sided differences
    np.testing.assert_allclose(traj.inertial_moment[inner, 2], -Izz * alpha, rtol=1e-3)
    assert np.abs(traj.inertial_moment[inner, :2]).max() < 1e-9
    assert np.abs(traj.inertial_force).max() < 1e-9  # the centre of mass stays put


def test_massless_platform_and_input_paths():
    robot = pcmkit.load_design("keops-delta")
    path, _, _ = _move(robot)
    traj = solve_trajectory(robot, path, rate=50.0, inertial=True, singularity=None)
    static = solve_trajectory(robot, path, rate=50.0, singularity=None)
    assert any("massless" in n for n in traj.notes)
    np.testing.assert_array_equal(traj.inputs, static.inputs)
    inputs = TimedPath(t=traj.t, kind="inputs", values=traj.inputs, source="inputs")
    with pytest.raises(ValueError, match="platform path"):
        solve_trajectory(robot, inputs, rate=50.0, inertial=True)


def test_cli_reports_what_the_inertial_load_changes(tmp_path, capsys):
    from pcmkit.cli import main

    d = dataclasses.replace(load_builtin("keops-delta"),
                            bodies=(Body(name="payload", mass=1.0),))
    design = save_design(d, tmp_path / "heavy.toml")
    path, _, _ = _move(pcmkit.Robot(d))
    write_path_csv(tmp_path / "p.csv", path)
    code = main(["trajectory", str(design), str(tmp_path / "p.csv"), "--out",
                 str(tmp_path / "sp.csv"), "--rate", "100", "--inertial", "--json",
                 "--allow-violations"])  # the move's end exceeds 1 m/s^2: not the subject
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    eff = out["inertial_effect"]
    assert eff["max_inertial_force_n"] == pytest.approx(1.0 * 10 / math.sqrt(3) * 0.02 / 0.25,
                                                        rel=0.03)
    assert max(eff["max_change_inputs"]) > 1e-5
    assert out["max_inertial_force_n"] == pytest.approx(eff["max_inertial_force_n"])

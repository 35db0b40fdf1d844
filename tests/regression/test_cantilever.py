"""The single-rod solve against closed forms: elastica, linear beam theory, axial load."""

from __future__ import annotations

import importlib.util
import pathlib

import numpy as np
import pytest

import pcmkit

_spec = importlib.util.spec_from_file_location(
    "elastica", pathlib.Path(__file__).with_name("elastica.py"))
elastica = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(elastica)

E, R, L, NU = 58e9, 1e-3, 0.7, 0.33
EI = E * np.pi * R**4 / 4


@pytest.mark.parametrize("P", [1.0, 3.0, 10.0])
def test_cantilever_matches_elastica(P):
    F = P * EI / L**2
    sol = pcmkit.solve_rod(L, radius=R, youngs_modulus=E, poisson_ratio=NU,
                           tip_force=[F, 0, 0], steps=800)
    assert sol.converged, sol.message
    x, z, theta = elastica.cantilever_tip(P)
    np.testing.assert_allclose(sol.tip_position, [x * L, 0.0, z * L], atol=1e-9)
    # tip tangent angle
    t = sol.rod.quaternion[-1]
    tangent = pcmkit.rotations.matrix_from_quaternion(t)[:, 2]
    np.testing.assert_allclose(np.arctan2(tangent[0], tangent[2]), theta, atol=1e-9)
    # zero tip moment, and the base carries F x lever arm
    np.testing.assert_allclose(sol.rod.moment[-1], 0.0, atol=1e-12)
    np.testing.assert_allclose(sol.base_moment, np.cross(sol.tip_position, [F, 0, 0]),
                               atol=1e-12)


def test_inclined_tip_load_matches_elastica():
    P, angle = 3.0, 3 * np.pi / 4
    F = P * EI / L**2 * np.array([np.sin(angle), 0.0, np.cos(angle)])
    sol = pcmkit.solve_rod(L, radius=R, youngs_modulus=E, tip_force=F, steps=800)
    x, z, _ = elastica.cantilever_tip(P, angle)
    np.testing.assert_allclose(sol.tip_position, [x * L, 0, z * L], atol=1e-9)


def test_rk4_converges_at_fourth_order():
    P = 3.0
    F = P * EI / L**2
    x, z, _ = elastica.cantilever_tip(P)
    errs = []
    for n in (20, 40, 80):
        s = pcmkit.solve_rod(L, radius=R, youngs_modulus=E, tip_force=[F, 0, 0], steps=n)
        errs.append(np.linalg.norm(s.tip_position - [x * L, 0, z * L]))
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    np.testing.assert_allclose(orders, 4.0, atol=0.15)


def test_small_load_matches_linear_beam_theory():
    F = 1e-4
    sol = pcmkit.solve_rod(L, radius=R, youngs_modulus=E, tip_force=[0, F, 0], steps=100)
    np.testing.assert_allclose(sol.tip_position[1], F * L**3 / (3 * EI), rtol=1e-5)
    # a tip moment bends into a circle arc: deflection M L^2 / (2 EI) for small M
    M = 1e-5
    sol = pcmkit.solve_rod(L, radius=R, youngs_modulus=E, tip_moment=[0, M, 0], steps=100)
    np.testing.assert_allclose(sol.tip_position[0], M * L**2 / (2 * EI), rtol=1e-5)


def test_axial_load_keeps_the_rod_straight():
    for model in ("kirchhoff", "cosserat"):
        sol = pcmkit.solve_rod(L, radius=R, youngs_modulus=E, tip_force=[0, 0, 50.0],
                               model=model, steps=50)
        assert sol.converged
        np.testing.assert_allclose(sol.rod.position[:, :2], 0.0, atol=1e-15)
        assert sol.max_strain == 0.0
    # Cosserat: extension F L / (E A); Kirchhoff: inextensible
    EA = E * np.pi * R**2
    cos = pcmkit.solve_rod(L, radius=R, youngs_modulus=E, tip_force=[0, 0, 50.0],
                           model="cosserat", steps=50)
    kir = pcmkit.solve_rod(L, radius=R, youngs_modulus=E, tip_force=[0, 0, 50.0], steps=50)
    np.testing.assert_allclose(cos.tip_position[2] - L, 50.0 * L / EA, rtol=1e-10)
    np.testing.assert_allclose(kir.tip_position[2], L, rtol=1e-14)


def test_cosserat_bending_agrees_with_kirchhoff_to_shear_order():
    F = 3.0 * EI / L**2
    kir = pcmkit.solve_rod(L, radius=R, youngs_modulus=E, tip_force=[F, 0, 0], steps=200)
    cos = pcmkit.solve_rod(L, radius=R, youngs_modulus=E, tip_force=[F, 0, 0], steps=200,
                           model="cosserat")
    d = np.linalg.norm(cos.tip_position - kir.tip_position)
    # shear and extension strains are ~ F / (G A) ~ 1e-6 here: the tips differ by ~L * that
    assert 1e-9 < d < 1e-5


def test_strain_of_a_bent_rod():
    M = 0.01
    sol = pcmkit.solve_rod(L, radius=R, youngs_modulus=E, tip_moment=[M, 0, 0], steps=50)
    np.testing.assert_allclose(sol.rod.bending_strain, R * M / EI, rtol=1e-10)


@pytest.mark.parametrize("kwargs, match", [
    ({"length": -1.0, "radius": R, "youngs_modulus": E}, "length"),
    ({"length": L, "radius": 0.0, "youngs_modulus": E}, "radius"),
    ({"length": L, "radius": R, "youngs_modulus": E, "poisson_ratio": 0.7}, "poisson"),
    ({"length": L, "radius": R, "youngs_modulus": E, "tip_force": [1, 2]}, "tip_force"),
    ({"length": L, "radius": R, "youngs_modulus": np.nan}, "youngs_modulus"),
    ({"length": L}, "radius"),
])
def test_bad_rod_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        pcmkit.solve_rod(**kwargs)


def test_von_mises_stress_of_tension_bending_and_torsion():
    A, I = np.pi * R**2, np.pi * R**4 / 4
    tension = pcmkit.solve_rod(L, radius=R, youngs_modulus=E, tip_force=[0, 0, 50.0], steps=20)
    np.testing.assert_allclose(tension.rod.von_mises_stress, 50.0 / A, rtol=1e-12)
    bend = pcmkit.solve_rod(L, radius=R, youngs_modulus=E, tip_moment=[0.01, 0, 0], steps=20)
    np.testing.assert_allclose(bend.max_stress, 0.01 * R / I, rtol=1e-10)
    twist = pcmkit.solve_rod(L, radius=R, youngs_modulus=E, tip_moment=[0, 0, 0.01], steps=20)
    np.testing.assert_allclose(twist.max_stress, np.sqrt(3) * 0.01 * R / (2 * I), rtol=1e-10)


# ----------------------------------------------------------------- large and compressive loads
@pytest.mark.parametrize("F", [12.0, 50.0])
def test_large_side_loads_match_the_elastica_to_a_micrometre(F):
    # 12 N once converged to a looped shape 0.249 m from the exact tip; 50 N did not converge
    sol = pcmkit.solve_rod(L, radius=R, youngs_modulus=E, poisson_ratio=NU, tip_force=[F, 0, 0])
    assert sol.converged and sol.stable, sol.message
    x, z, _ = elastica.cantilever_tip(F * L**2 / EI)
    assert np.linalg.norm(sol.tip_position - [x * L, 0.0, z * L]) < 1e-6


def test_every_side_load_from_1_to_50_n_converges_on_the_stable_branch():
    for F in (1, 2, 5, 8, 9, 10, 15, 20, 25, 30, 35, 40, 45, 50):
        sol = pcmkit.solve_rod(L, radius=R, youngs_modulus=E, poisson_ratio=NU,
                               tip_force=[F, 0, 0])
        assert sol.converged and sol.stable, (F, sol.message)
        x, z, _ = elastica.cantilever_tip(F * L**2 / EI)
        assert np.linalg.norm(sol.tip_position - [x * L, 0.0, z * L]) < 1e-6, F


def _buckled_elastica(P: float) -> tuple[float, float]:
    """Tip (x, z) / L of the clamped-free column buckled under an axial dead load
    P = F L^2 / EI > pi^2 / 4: L sqrt(P) = K(k), x = 2 k / sqrt(P), z = (2 E(k) - K(k)) /
    sqrt(P), with k = sin(theta_tip / 2) (Timoshenko and Gere, the elastica)."""
    from scipy.optimize import brentq
    from scipy.special import ellipe, ellipk

    k = brentq(lambda k: ellipk(k * k) - np.sqrt(P), 1e-12, 1 - 1e-15)
    return 2 * k / np.sqrt(P), (2 * ellipe(k * k) - ellipk(k * k)) / np.sqrt(P)


@pytest.mark.parametrize("factor", [1.2, 2.0, 5.0])
def test_a_compressed_column_returns_its_buckled_stable_shape(factor):
    P_cr = np.pi**2 / 4
    F = factor * P_cr * EI / L**2
    sol = pcmkit.solve_rod(L, radius=R, youngs_modulus=E, poisson_ratio=NU,
                           tip_force=[0, 0, -F])
    assert sol.converged and sol.stable, sol.message
    assert "buckled shape" in sol.message and "straight shape is unstable" in sol.message
    x, z = _buckled_elastica(factor * P_cr)
    r = np.hypot(*sol.tip_position[:2])  # a round rod: any direction about the axis
    assert r == pytest.approx(x * L, abs=1e-5)
    assert sol.tip_position[2] == pytest.approx(z * L, abs=1e-5)


def test_below_the_euler_load_the_column_stays_straight():
    F = 0.9 * np.pi**2 / 4 * EI / L**2
    sol = pcmkit.solve_rod(L, radius=R, youngs_modulus=E, poisson_ratio=NU, tip_force=[0, 0, -F])
    assert sol.converged and sol.stable and sol.message == "converged"
    np.testing.assert_allclose(sol.tip_position, [0, 0, L], atol=1e-12)


def test_a_failed_solve_names_the_requested_load_and_the_fraction_reached():
    sol = pcmkit.solve_rod(L, radius=R, youngs_modulus=E, poisson_ratio=NU,
                           tip_force=[50, 0, 0], max_iterations=1)
    assert not sol.converged
    assert "reached" in sol.message and "of the requested load" in sol.message
    assert 0 <= sol.load_fraction < 1
    assert sol.to_dict()["load_fraction"] == sol.load_fraction


def test_one_shear_convention_in_the_api_the_cli_and_the_robot_model():
    # kappa G A with kappa = 6 (1 + nu) / (7 + 6 nu), as Section.circular (docs/model.md 2.1)
    import json
    import subprocess
    import sys

    from pcmkit.design.schema import Material, Section

    sec = Section.circular(R, Material.isotropic("nitinol", E, 6450.0, poisson_ratio=NU))
    api = pcmkit.solve_rod(L, radius=R, youngs_modulus=E, poisson_ratio=NU,
                           tip_force=[5, 0, 0], model="cosserat")
    stiff = pcmkit.solve_rod(L, bending_stiffness=sec.bending_stiffness,
                             torsional_stiffness=sec.torsional_stiffness,
                             axial_stiffness=sec.axial_stiffness,
                             shear_stiffness=sec.shear_stiffness, tip_force=[5, 0, 0],
                             model="cosserat")
    np.testing.assert_allclose(api.tip_position, stiff.tip_position, atol=1e-12)
    out = subprocess.run([sys.executable, "-m", "pcmkit", "rod", "--length", str(L), "--radius",
                          str(R), "--youngs", str(E), "--poisson", str(NU), "--tip-force",
                          "5,0,0", "--model", "cosserat", "--json"],
                         capture_output=True, text=True, check=True)
    np.testing.assert_allclose(json.loads(out.stdout)["tip_position"], api.tip_position,
                               atol=1e-12)


def test_self_weight_needs_gravity_and_gravity_needs_three_numbers():
    with pytest.raises(ValueError, match="gravity is zero"):
        pcmkit.solve_rod(L, radius=R, youngs_modulus=E, density=6450.0)
    with pytest.raises(ValueError, match="gravity must be 3 finite numbers"):
        pcmkit.solve_rod(L, radius=R, youngs_modulus=E, density=6450.0, gravity=(0, -9.81))
    sol = pcmkit.solve_rod(L, radius=R, youngs_modulus=E, density=6450.0,
                           gravity=(0, 0, 9.81))
    weight = 6450.0 * np.pi * R**2 * L * 9.81
    # the clamp holds the hanging rod up: its reaction on the rod is the weight, along -z
    np.testing.assert_allclose(sol.clamp_reaction_force, [0, 0, -weight], rtol=1e-12)
    np.testing.assert_allclose(sol.base_force, [0, 0, weight], rtol=1e-12)

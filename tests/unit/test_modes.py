"""Vibration modes of one rod (pcmkit.analysis.vibration.rod_modes, ``pcmkit rod --modes``)
against the closed forms of a clamped-free rod."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from pcmkit import solve_rod
from pcmkit.analysis.vibration import rod_modes

L, R, E, NU, RHO = 0.7, 0.001, 58e9, 0.33, 6450.0
A, I = math.pi * R * R, math.pi * R**4 / 4
G = E / (2 * (1 + NU))
BETA_L = (1.87510407, 4.69409113, 7.85475744)  # Euler-Bernoulli, clamped-free


def _bending_hz(bl: float) -> float:
    return bl**2 / (2 * math.pi) * math.sqrt(E * I / (RHO * A * L**4))


@pytest.fixture(scope="module")
def straight():
    return solve_rod(L, radius=R, youngs_modulus=E, poisson_ratio=NU, steps=200)


def test_bending_frequencies_are_euler_bernoullis(straight):
    m = rod_modes(straight, density=RHO, radius=R, count=6)
    assert m.converged and m.stable and m.status == "converged"
    f = m.frequencies_hz
    for n, bl in enumerate(BETA_L):  # each in two planes (a round rod)
        assert f[2 * n] == pytest.approx(_bending_hz(bl), rel=5e-3)
        assert f[2 * n + 1] == pytest.approx(f[2 * n], rel=1e-9)
        assert abs(f[2 * n] / _bending_hz(bl) - 1) < 2e-4  # the lumping is that good
    assert all(k.startswith("bending") for k in m.kinds)
    # the first mode's shape: the tip moves most, the clamp not at all
    dp = np.linalg.norm(m.shapes[0, :, 0:3], axis=1)
    assert dp[0] == pytest.approx(0.0, abs=1e-12) and dp[-1] == pytest.approx(1.0)


def test_lumped_masses_converge_with_the_square_of_the_step():
    errs = []
    for steps in (25, 50):
        sol = solve_rod(L, radius=R, youngs_modulus=E, poisson_ratio=NU, steps=steps)
        f = rod_modes(sol, density=RHO, radius=R, count=6).frequencies_hz[4]
        errs.append(abs(f / _bending_hz(BETA_L[2]) - 1))
    assert 3.0 < errs[0] / errs[1] < 5.0  # halving the step quarters the error


def test_torsion_and_axial_frequencies(straight):
    torsion = 1 / (4 * L) * math.sqrt(G / RHO)  # G J / (rho I_p), J = I_p
    m = rod_modes(straight, density=RHO, radius=R, count=3, near_hz=torsion)
    j = m.kinds.index("torsion")
    assert m.frequencies_hz[j] == pytest.approx(torsion, rel=5e-3)
    cosserat = solve_rod(L, radius=R, youngs_modulus=E, poisson_ratio=NU, steps=200,
                         model="cosserat")
    axial = 1 / (4 * L) * math.sqrt(E / RHO)
    m = rod_modes(cosserat, density=RHO, radius=R, count=4, near_hz=axial)
    j = m.kinds.index("axial")
    assert m.frequencies_hz[j] == pytest.approx(axial, rel=5e-3)
    # the Kirchhoff rod is inextensible: no axial mode there
    m = rod_modes(straight, density=RHO, radius=R, count=6, near_hz=axial)
    assert "axial" not in m.kinds


def test_the_load_tunes_the_rod_and_buckling_is_flagged(straight):
    f0 = rod_modes(straight, density=RHO, radius=R, count=1).frequencies_hz[0]
    pulled = solve_rod(L, radius=R, youngs_modulus=E, poisson_ratio=NU, steps=200,
                       tip_force=[0, 0, 5.0])
    pushed = solve_rod(L, radius=R, youngs_modulus=E, poisson_ratio=NU, steps=200,
                       tip_force=[0, 0, -0.1])
    assert rod_modes(pulled, density=RHO, radius=R, count=1).frequencies_hz[0] > 2 * f0
    f_c = rod_modes(pushed, density=RHO, radius=R, count=1).frequencies_hz[0]
    # Southwell: f^2 falls about linearly with the load towards the Euler load
    p_cr = math.pi**2 * E * I / (4 * L**2)
    assert f_c**2 == pytest.approx(f0**2 * (1 - 0.1 / p_cr), rel=0.05)
    beyond = solve_rod(L, radius=R, youngs_modulus=E, poisson_ratio=NU, steps=200,
                       tip_force=[0, 0, -2.5 * p_cr])
    m = rod_modes(beyond, density=RHO, radius=R, count=2)
    if beyond.stable:  # a buckled shape: stable, with its own (low) frequencies
        assert m.stable
    else:
        assert not m.stable and m.status == "unstable" and m.eigenvalues[0] < 0


def test_bad_arguments(straight):
    with pytest.raises(ValueError, match="density"):
        rod_modes(straight, density=0.0, radius=R)
    with pytest.raises(ValueError, match="count"):
        rod_modes(straight, density=RHO, radius=R, count=0)
    with pytest.raises(ValueError, match="radius"):
        rod_modes(straight, density=RHO)


def test_cli_rod_modes(capsys):
    from pcmkit.cli import main

    base = ["rod", "--length", "0.7", "--radius", "0.001", "--youngs", "58e9", "--poisson",
            "0.33"]
    assert main(base + ["--density", "6450", "--modes", "2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["modes"]["frequencies_hz"][0] == pytest.approx(_bending_hz(BETA_L[0]),
                                                              rel=5e-3)
    assert main(base + ["--modes", "2"]) == 2  # no density
    assert "--density" in capsys.readouterr().err
    assert main(base + ["--density", "6450"]) == 2  # no tip force, no modes
    assert main(base + ["--tip-force", "0,0,0", "--density", "6450", "--modes-near",
                        "10"]) == 2


# ---------------------------------------------------------------------------------------------
# the robot (pcmkit.analysis.vibration.modes, pcmkit modes)
# ---------------------------------------------------------------------------------------------

def _variant(name, rho_scale=1.0, mass=0.0, com=(0.0, 0.0, 0.0),
             inertia=(2e-3, 2e-3, 3e-3, 0.0, 0.0, 0.0)):
    import dataclasses

    import pcmkit
    from pcmkit.design import load_builtin

    d = load_builtin(name)
    rods = tuple(dataclasses.replace(r, material=dataclasses.replace(
        r.material, density=r.material.density * rho_scale)) for r in d.rods)
    return pcmkit.Robot(dataclasses.replace(d, rods=rods, platform_mass=mass,
                                            platform_com=com, platform_inertia=inertia))


def _platform_on_its_stiffness(robot, sol):
    """omega^2 of the platform (mass matrix about the reference point) on the 6 x 6
    reduced stiffness of the rods (docs/model.md 2.6)."""
    import scipy.linalg

    d = robot.engine.data
    R = sol.rotation_matrix
    rc = R @ d.platform_com
    H = np.array([[0, -rc[2], rc[1]], [rc[2], 0, -rc[0]], [-rc[1], rc[0], 0]])
    m = d.platform_mass
    M = np.block([[m * np.eye(3), -m * H], [m * H, R @ d.platform_inertia @ R.T - m * H @ H]])
    return np.sort(scipy.linalg.eigvals(sol.stability.stiffness, M).real)


@pytest.mark.parametrize("name", ["keops-delta", "stewart-gough"])
def test_massless_rods_leave_the_platform_on_its_stiffness(name):
    from pcmkit.analysis.vibration import modes

    robot = _variant(name, rho_scale=1e-9, mass=1.0, com=(0.0, 0.0, 0.01))
    sol = robot.home_solution()
    m = modes(robot, sol, count=6)
    assert m.converged and m.stable
    w2 = _platform_on_its_stiffness(robot, sol)
    np.testing.assert_allclose(m.eigenvalues, w2, rtol=1e-6)
    assert m.platform.shape == (6, 6) and np.abs(m.platform).max() > 0.5


def test_robot_modes_with_rod_mass():
    from pcmkit.analysis.vibration import modes

    light = _variant("keops-delta")
    sol = light.home_solution()
    m = modes(light, sol, count=6)
    assert m.status == "converged" and m.stable
    f = m.frequencies_hz
    assert f[1] == pytest.approx(f[0], rel=1e-6)  # the three-fold symmetry: a pair
    assert m.shapes.shape == (6, light.n_rods, sol._arrays[1].shape[1], 6)
    np.testing.assert_allclose(m.shapes[:, :, 0, 0:3], 0.0, atol=1e-12)  # clamped bases
    # the rods' own mass matters: the platform alone (massless rods) would not vibrate
    heavy = _variant("keops-delta", mass=1.0)
    fh = modes(heavy, heavy.home_solution(), count=3).frequencies_hz
    assert fh[0] < 0.8 * f[0]  # a heavy platform lowers the lowest mode
    # the same robot, the rods' mass shown by the rods-only modes of a light platform
    assert "rods" in m.kinds


def test_robot_modes_arguments():
    import pcmkit
    from pcmkit.analysis.vibration import modes

    robot = pcmkit.load_design("keops-delta")
    sol = robot.home_solution()
    with pytest.raises(ValueError, match="count"):
        modes(robot, sol, count=0)
    bad = robot.forward(robot.home_inputs, force=[0, 0, -1e4])
    assert modes(robot, bad).status == "not_solved"
    with pytest.raises(ValueError, match="no mass"):
        massless = _variant("keops-delta", rho_scale=0.0)
        modes(massless, massless.home_solution())


def test_cli_modes(capsys):
    from pcmkit.cli import main

    assert main(["modes", "keops-delta", "--inputs", "0.3,0.3,0.3", "--count", "3",
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["status"] == "converged" and len(out["frequencies_hz"]) == 3
    assert out["frequencies_hz"] == sorted(out["frequencies_hz"])
    assert len(out["platform_shapes"]) == 3
    assert main(["modes", "keops-delta", "--inputs", "0.3,0.3,0.3", "--count", "0"]) == 2


def test_cli_modes_writes_the_shapes(tmp_path, capsys):
    import xarray as xr

    from pcmkit.cli import main

    out = tmp_path / "m.nc"
    assert main(["modes", "keops-delta", "--inputs", "0.3,0.3,0.3", "--count", "3", "--out",
                 str(out)]) == 0
    assert "wrote" in capsys.readouterr().out
    ds = xr.load_dataset(out)
    assert dict(ds["shape"].sizes) == {"mode": 3, "rod": 6, "point": ds.sizes["point"],
                                       "component": 6}
    assert ds["frequency_hz"].values.tolist() == sorted(ds["frequency_hz"].values.tolist())
    assert ds["platform"].sizes["dof"] == 6 and ds.attrs["stable"] == 1
    np.testing.assert_allclose(ds["shape"].values[:, :, 0, 0:3], 0.0, atol=1e-12)  # clamps
    assert not list(tmp_path.glob("*.tmp*"))


def test_robot_modes_miss_none_of_a_cluster():
    """keops-delta's rods vibrate in near-equal triples: asking for 6 modes gives the first 6
    of asking for 12 (no member of a cluster is skipped)."""
    import pcmkit
    from pcmkit.analysis.vibration import modes

    robot = pcmkit.load_design("keops-delta")
    sol = robot.home_solution()
    six = modes(robot, sol, count=6).frequencies_hz
    twelve = modes(robot, sol, count=12).frequencies_hz
    np.testing.assert_allclose(six, twelve[:6], rtol=1e-8)

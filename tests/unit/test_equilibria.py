"""Several equilibria of one input set (robot.equilibria): multi-start and load detours.

Anchors: the unloaded keops-delta has, besides its home pose, a flipped pose repeated by
its three-fold symmetry (same energy, positions turned by 120 deg about z); under a lateral
load the detour through Fz = 50 N reaches an unstable equilibrium above the stable one; a
planar three-rod robot (tests/data/planar-three-rod.toml) past its sway loads has its
equilibria in mirror pairs, and a denser, wider search finds none that the default misses.
"""

from __future__ import annotations

import pathlib

import numpy as np
import pytest

import pcmkit


@pytest.fixture(scope="module")
def keops():
    return pcmkit.load_design("keops-delta")


@pytest.fixture(scope="module")
def unloaded(keops):
    return keops.equilibria(keops.home_inputs, starts=2, detours=(10.0,))


def test_the_lowest_equilibrium_is_the_forward_kinematics_one(keops, unloaded):
    fk = keops.forward(keops.home_inputs)
    assert unloaded[0].solution.position == pytest.approx(fk.position, abs=1e-9)
    assert unloaded[0].stable and unloaded[0].index == 0
    energies = [e.energy for e in unloaded]
    assert energies == sorted(energies)


def test_flipped_equilibria_come_in_the_designs_three_fold_symmetry(unloaded):
    flipped = [e for e in unloaded if e.solution.tilt > np.radians(90)]
    assert len(flipped) >= 3
    E = flipped[0].energy
    same = [e for e in flipped if abs(e.energy - E) <= 1e-9 * abs(E)]
    assert len(same) == 3
    p = np.array([e.solution.position for e in same])
    # one position turned by +-120 deg about z gives the others
    c, s = np.cos(2 * np.pi / 3), np.sin(2 * np.pi / 3)
    Rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    for turn in (Rz, Rz.T):
        q = p[0] @ turn.T
        assert np.min(np.linalg.norm(p - q, axis=1)) < 1e-6


def test_every_equilibrium_balances_and_reports_its_stability(unloaded):
    for e in unloaded:
        sol = e.solution
        assert sol.converged
        assert np.abs(sol.equilibrium_error()).max() < 1e-8
        assert e.stable == sol.stable
        assert (e.index == 0) == e.stable


def test_a_lateral_load_has_a_stable_and_an_unstable_equilibrium(keops):
    eqs = keops.equilibria(keops.home_inputs, force=[0, 2, 0], starts=0, detours=(50.0,))
    fk = keops.forward(keops.home_inputs, force=[0, 2, 0])
    assert eqs[0].stable and eqs[0].solution.position == pytest.approx(fk.position, abs=1e-6)
    unstable = [e for e in eqs if not e.stable]
    assert unstable and all(e.energy > eqs[0].energy for e in unstable)
    assert any(e.index == 1 for e in unstable)


@pytest.mark.parametrize("kw, name", [({"starts": -1}, "starts"), ({"walk_steps": 0}, "walk_steps"),
                                      ({"spread": float("nan")}, "spread"),
                                      ({"detours": (10.0, -5.0)}, "detours")])
def test_bad_options_are_refused_by_name(keops, kw, name):
    with pytest.raises(ValueError, match=name):
        keops.equilibria(keops.home_inputs, **kw)


PLANAR = pathlib.Path(__file__).parents[1] / "data" / "planar-three-rod.toml"


@pytest.fixture(scope="module")
def planar():
    """Three clamped 0.3 m rods in the x-z plane under 5 N of compression: past the sway
    loads in both directions (out of the plane the platform turns freely about its rod line
    and the rods act as cantilevers, pi^2 EI / (4 L^2) each; in the plane they are guided,
    pi^2 EI / L^2 each: 0.84 N and 3.4 N for the three)."""
    robot = pcmkit.load_design(PLANAR)
    return robot, robot.equilibria([0.3, 0.3, 0.3], force=[0, 0, -5])


def test_planar_robot_equilibria_are_those_a_denser_search_finds(planar):
    """The anchor of Till and Rucker's planar enumeration (Mathematics 12(22) 3562, 2024):
    the default search finds every equilibrium a search with 1.5 times the starts, another
    seed and five times the spread finds."""
    robot, eqs = planar
    dense = robot.equilibria([0.3, 0.3, 0.3], force=[0, 0, -5], starts=36, seed=2,
                             spread=1.5)

    def pose(e):
        return np.concatenate([e.solution.position, e.solution.rotation_matrix.ravel()])

    for d in dense:
        assert min(np.abs(pose(d) - pose(e)).max() for e in eqs) < 1e-6, d.solution.position
    assert len(eqs) >= 5


def test_planar_robot_equilibria_come_in_mirror_pairs(planar):
    robot, eqs = planar
    straight = [e for e in eqs if np.linalg.norm(e.solution.position - [0, 0, 0.3]) < 1e-3]
    # the straight robot: unstable in both sway directions
    assert len(straight) == 1 and straight[0].index == 2
    for e in eqs:
        p = e.solution.position
        assert np.abs(e.solution.equilibrium_error()).max() < 1e-8
        for mirror in (np.array([-1.0, 1, 1]), np.array([1.0, -1, 1])):
            twins = [f for f in eqs if np.linalg.norm(f.solution.position - mirror * p) < 1e-6]
            assert twins and abs(twins[0].energy - e.energy) <= 1e-9 * max(abs(e.energy), 1e-3)
    # the lowest: swayed out of the plane (the softer direction), stable
    assert eqs[0].stable and abs(eqs[0].solution.position[1]) > 0.05
    assert abs(eqs[0].solution.position[0]) < 1e-9

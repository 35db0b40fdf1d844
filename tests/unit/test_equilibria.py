"""Several equilibria of one input set (robot.equilibria): multi-start and load detours.

Anchors: the unloaded keops-delta has, besides its home pose, a flipped pose repeated by
its three-fold symmetry (same energy, positions turned by 120 deg about z); under a lateral
load the detour through Fz = 50 N reaches an unstable equilibrium above the stable one.
"""

from __future__ import annotations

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

"""Elastic stability: the Jacobi condition on rods and the reduced stiffness of robots.

Anchors: the Euler column (clamped-free, critical load pi^2 EI / (4 L^2), its second mode
at 9 times that), the buckled branch under a side load, the keops-delta's lateral-load fold
(the smallest stiffness eigenvalue falls to zero where the FK load ramp ends), and the
reduced stiffness computed twice, by the rods' condensed segment stiffnesses and by the
solver's compliance.
"""

from __future__ import annotations

import numpy as np
import pytest

import pcmkit
from pcmkit import solve_rod
from pcmkit.analysis.stability import condensed_stiffness, stability
from pcmkit.rod.cantilever import rod_parameters
from pcmkit.rod.stability import cantilever_stability, segment_stiffness, stability_parameters

L, R, E = 0.7, 0.001, 58e9
EI = E * np.pi * R**4 / 4
P_EULER = np.pi**2 * EI / (4 * L**2)


def column(load_factor: float, side: float = 0.0):
    return solve_rod(L, radius=R, youngs_modulus=E,
                     tip_force=[side, 0.0, -load_factor * P_EULER])


def straight_column(load_factor: float, nodes: int = 200):
    """The straight shape of the column (an equilibrium at every load) and its check."""
    Y = np.zeros((nodes + 1, 13))
    Y[:, 2] = np.linspace(0.0, L, nodes + 1)
    Y[:, 3] = 1.0
    Y[:, 9] = -load_factor * P_EULER
    prm = rod_parameters(EI, EI / 1.33, E * np.pi * R**2, E / 2.66 * np.pi * R**2)
    return cantilever_stability(Y, L / nodes, prm, axisymmetric=True)


@pytest.mark.parametrize("factor", [0.5, 0.95])
def test_euler_column_below_the_critical_load_is_stable(factor):
    st = straight_column(factor)
    assert st.stable and st.index == 0 and st.min_eigenvalue > 0
    sol = column(factor)  # the solver's answer is that straight shape
    assert sol.converged and np.allclose(sol.rod.position[:, :2], 0.0) and sol.stable


@pytest.mark.parametrize("factor, index", [(1.05, 2), (5.0, 2), (10.0, 4)])
def test_euler_column_above_the_critical_load_is_unstable(factor, index):
    # two bending planes buckle together (multiplicity 2); the second mode comes at 9 P_cr
    st = straight_column(factor)
    assert not st.stable and st.status == "unstable"
    assert st.index == index


@pytest.mark.parametrize("nodes", [100, 400])
def test_the_critical_load_does_not_depend_on_the_grid(nodes):
    assert straight_column(0.99, nodes).stable
    assert straight_column(1.01, nodes).index == 2


def test_compressed_columns_end_on_their_stable_buckled_shape():
    # with a small side load (0.01 N at 2.2 P_cr) the load ramp once ended next to the
    # straight shape, bent against the side load (unstable); now on the stable branch
    for side in (0.01, 0.1):
        sol = column(2.18, side=side)
        assert sol.converged and sol.stable, sol.message
        assert sol.tip_position[0] > 0.5  # buckled towards the side load


def test_the_looped_shape_of_a_cantilever_is_unstable():
    # a 12 N side load from a straight start in one Newton solve lands on a looped shape
    # (the old solver reported it converged): its stability check says it is no minimum
    from pcmkit.rod.cantilever import _newton, _Shooting

    prm = rod_parameters(EI, EI / 1.33, E * np.pi * R**2, E / 2.66 * np.pi * R**2)
    prm.setflags(write=False)
    F = np.array([12.0, 0.0, 0.0])
    sh = _Shooting(L, prm, F, np.zeros(3), 200, 1)
    nodes, ok, _, _ = _newton(sh, sh.initial(np.cross([0, 0, L], F), F), F, np.zeros(3),
                              1e-10, 50)
    assert ok
    Y = _states(sh, nodes, F)
    angle = np.unwrap(np.arctan2(_tangent_x(Y), _tangent_z(Y)))
    assert angle.min() < -np.pi / 2 and Y[-1, 0] < 0  # looped back, against the load
    st = cantilever_stability(Y, L / 200, prm)
    assert not st.stable and st.index >= 1
    good = solve_rod(L, radius=R, youngs_modulus=E, tip_force=F)
    assert good.converged and good.stable and good.tip_position[0] > 0.3


def test_segment_stiffness_of_a_straight_beam_is_euler_bernoulli():
    EA, GA = E * np.pi * R**2, E / 2.66 * np.pi * R**2
    prm = stability_parameters(rod_parameters(EI, 0.5 * EI / 1.33 * 2, EA, GA))
    y = np.zeros(13)
    y[3] = 1.0
    h = 0.005
    S, _ = segment_stiffness(y, h, 4, prm)
    # clamped-clamped beam: transverse 12 EI/h^3 (with a shear correction), rotation 4 EI/h
    phi = 12 * EI / (GA * h**2)
    assert S[6, 6] == pytest.approx(12 * EI / h**3 / (1 + phi), rel=1e-6)
    assert S[8, 8] == pytest.approx(EA / h, rel=1e-9)
    assert S[10, 10] == pytest.approx((4 + phi) * EI / h / (1 + phi), rel=1e-6)
    assert np.allclose(S, S.T)


@pytest.fixture(scope="module")
def keops():
    return pcmkit.load_design("keops-delta")


def test_every_builtin_home_pose_is_stable():
    for name in pcmkit.builtin_designs():
        robot = pcmkit.load_design(name)
        sol = robot.home_solution()
        assert sol.converged, name
        st = sol.stability
        assert st.stable, (name, st.message)
        assert st.index == 0 and st.min_eigenvalue > 0


def test_condensed_stiffness_equals_the_solver_compliance_for_cosserat_rods():
    robot = pcmkit.load_design("stewart-gough")  # Cosserat rods, free twist at both ends
    for force in ([0, 0, -0.5], [0.3, -0.2, -2.0]):
        sol = robot.forward(robot.home_inputs, force=force)
        Kc, neg = condensed_stiffness(robot, sol)
        K_red = sol.stability.stiffness
        assert neg == 0
        assert np.abs(Kc - K_red).max() <= 1e-6 * np.abs(K_red).max()


def test_condensed_stiffness_of_kirchhoff_rods_adds_their_stretching(keops):
    # the condensation uses the section's axial stiffness: the platform is softer, never
    # stiffer, than with inextensible rods, and by a few per cent (6 rods of EA/L in series)
    sol = keops.forward(keops.home_inputs, force=[0, 0, 50])
    Kc, neg = condensed_stiffness(keops, sol)
    K_red = sol.stability.stiffness
    assert neg == 0
    w_c, w = np.linalg.eigvalsh(Kc), np.linalg.eigvalsh(0.5 * (K_red + K_red.T))
    assert np.all(w_c <= w * (1 + 1e-9))
    assert np.all(w_c >= 0.85 * w)


def test_lateral_load_fold_of_keops_delta(keops):
    # Fy at the home inputs: the smallest eigenvalue falls towards zero as the load nears
    # the fold, where the plain load ramp stops (1.3-1.4 N)
    lams = []
    prev = keops.forward(keops.home_inputs)
    for fy in np.arange(0.2, 1.31, 0.1):
        prev = keops.forward(keops.home_inputs, force=[0, fy, 0], guess=prev)
        assert prev.converged and prev.stable
        lams.append(prev.stability.min_eigenvalue)
    assert np.all(np.diff(lams) < 0)
    assert lams[-1] < 0.1 * lams[0]
    # the tangent of the branch: the load the eigenvalue extrapolates to zero at is the fold
    slope = (lams[-1] - lams[-2]) / 0.1
    fold = 1.3 - lams[-1] / slope
    assert 1.3 < fold < 1.45


def test_stability_of_an_unstable_equilibrium(keops):
    # Fy = 2 N reached by a detour through Fz = 50 N ends on an equilibrium that is not a
    # minimum: converged, equilibrium to 1e-9, yet unstable with one unstable direction
    prev = keops.forward(keops.home_inputs, force=[0, 2, 50])
    for fz in np.linspace(50, 0, 26)[1:]:
        prev = keops.forward(keops.home_inputs, force=[0, 2, fz], guess=prev)
        assert prev.converged
    assert np.abs(prev.equilibrium_error()).max() < 1e-8
    st = prev.stability
    assert st.status == "unstable" and not prev.stable
    assert st.index == 1 and st.min_eigenvalue < 0
    assert prev.to_dict()["stable"] is False


def test_failed_solutions_are_not_stable(keops):
    sol = keops.forward(keops.home_inputs, force=[0, 10, 0])
    if not sol.converged:
        assert sol.stability is None and sol.stable is False
    st = stability(keops, sol)
    assert st.status in ("undetermined", "stable", "unstable", "marginal")


def _states(sh, nodes, F):
    from pcmkit.engine import kernels as K

    y = nodes[0].copy()
    y[7:10] = F
    Y = np.empty((201, 13))
    K.integrate(y, L, 200, sh.prm, Y)
    return Y


def _tangent_x(Y):
    w, x, y, z = Y[:, 3:7].T
    return 2 * (x * z + w * y)


def _tangent_z(Y):
    w, x, y, z = Y[:, 3:7].T
    return 1 - 2 * (x * x + y * y)

"""Cold solves past folds: the load ramp snaps where its branch ends, loads go vertical first.

The keops-delta at its home inputs under a lateral force has a fold near Fy = 1.33 N (the
smallest stiffness eigenvalue reaches zero there: tests/unit/test_stability.py); beyond it
the plain ramp has no equilibrium to follow and used to end ``continuation_failed``.
"""

from __future__ import annotations

import numpy as np
import pytest

import pcmkit


@pytest.fixture(scope="module")
def keops():
    return pcmkit.load_design("keops-delta")


def _balance(sol) -> float:
    """Largest platform force/moment imbalance relative to the load."""
    return float(np.abs(sol.equilibrium_error()).max() / np.linalg.norm(sol.force))


@pytest.mark.parametrize("fy", [2.0, 5.0, 10.0, -10.0])
def test_fk_under_a_lateral_load_snaps_to_a_stable_equilibrium(keops, fy):
    sol = keops.forward(keops.home_inputs, force=[0, fy, 0])
    assert sol.converged, sol.message
    assert sol.stable, sol.stability.message
    assert _balance(sol) < 1e-6
    assert np.sum(sol.tip_forces, axis=0) == pytest.approx([0, fy, 0], abs=1e-6 * abs(fy))
    assert sol.events and all("fold" in e for e in sol.events)
    assert "snapped" in sol.message
    assert np.sign(sol.position[1]) == np.sign(fy)  # pulled the way of the load
    assert sol.to_dict()["events"] == list(sol.events)


def test_mirror_loads_give_mirror_equilibria(keops):
    a = keops.forward(keops.home_inputs, force=[0, 10, 0])
    b = keops.forward(keops.home_inputs, force=[0, -10, 0])
    assert a.converged and b.converged
    assert b.position == pytest.approx(a.position * [1, -1, 1], abs=1e-6)


def test_the_first_fold_is_where_the_stiffness_vanishes(keops):
    # the snap is reported at the load where the tracked branch ends: 1.3-1.4 N
    sol = keops.forward(keops.home_inputs, force=[0, 2, 0])
    frac = float(sol.events[0].split("ended at ")[1].split(" of")[0])
    assert 1.3 < 2 * frac < 1.4


def test_a_plain_ramp_that_works_is_unchanged(keops):
    sol = keops.forward(keops.home_inputs, force=[0, 1, 0])
    assert sol.converged and sol.events == () and sol.message == "converged"


def test_ik_with_vertical_and_lateral_load_applies_the_vertical_first(keops):
    # the straight ramp from the unloaded home fails; Fz first, then Fx, reaches the pose
    sol = keops.inverse([0.0, 0.0, 0.4601240], force=[10, 0, 50])
    assert sol.converged, sol.message
    assert sol.position == pytest.approx([0.0, 0.0, 0.4601240], abs=1e-12)
    assert any("vertical force first" in e for e in sol.events)
    # rods 1 and 2 carry 3.6 N of compression, beyond their clamped-pinned Euler load
    # (about 1.9 N): converged, but not a stable equilibrium, and said so
    st = sol.stability
    assert not sol.stable and list(st.rod_index[:2]) == [2, 2]


def test_the_callers_step_limit_still_fails(keops):
    sol = keops.forward(keops.home_inputs, force=[0, 10, 0], max_continuation_steps=1)
    assert not sol.converged and sol.status == "continuation_failed"
    assert sol.events == ()

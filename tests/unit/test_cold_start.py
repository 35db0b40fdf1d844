"""Cold starts: FK without a guess follows the canonical path from the home pose.

The expected equilibrium of a cold FK is the one connected to the unloaded home pose along
the straight line in inputs and load (``solve._continuation``). Here it is computed
independently, by warm solves of small steps with the continuation disabled, and the cold
solve must land on it: converged, same pose, deterministic. No timings are asserted.
"""

from __future__ import annotations

import numpy as np
import pytest

import pcmkit
import pcmkit.solve as S
from pcmkit.analysis import sensitivities

FZ50 = np.array([0.0, 0.0, 50.0])
# reachable inputs of keops-delta at Fz = 50 N (IK solutions of random positions about the
# loaded home); the first three are in the multistable region: an IK along a straight
# position path from the loaded home ends on another equilibrium than the FK path here
KEOPS_TARGETS = [
    [0.292093, 0.291712, 0.421499],
    [0.41258, 0.319598, 0.365945],
    [0.399642, 0.311837, 0.316193],
    [0.289201, 0.295423, 0.323277],
    [0.278226, 0.288493, 0.141691],
    [0.292193, 0.036562, 0.084916],
    [0.224537, 0.341632, 0.264262],
]


@pytest.fixture(scope="module")
def keops():
    return pcmkit.load_design("keops-delta")


def _tracked(robot, inputs, force, substeps=8):
    """Warm FK from the unloaded home along the straight line in inputs and load, in steps
    of 1/substeps of a continuation step, each a direct Newton solve (no continuation)."""
    home = robot.home_solution()
    start = S._problem_of(home, "forward", robot)
    target = S._Problem("forward", np.asarray(inputs, float), None, None,
                        np.asarray(force, float), np.zeros(3))
    n = max(1, int(np.ceil(S._distance(robot, start, target) * substeps)))
    s = home
    for k in range(1, n + 1):
        p = target.interpolate(start, k / n)
        s = robot.forward(p.inputs, force=p.force, guess=s, max_continuation_steps=0)
        assert s.converged, f"reference step {k}/{n}: {s.message}"
    return s


def _same(a, b, tol=1e-6):
    dq = min(np.linalg.norm(a.quaternion - b.quaternion),
             np.linalg.norm(a.quaternion + b.quaternion))
    return np.linalg.norm(a.position - b.position) < tol and dq < tol


def _stable(robot, sol):
    K = sensitivities(robot, sol).stiffness
    return np.linalg.eigvalsh(0.5 * (K + K.T)).min() > 0


@pytest.mark.parametrize("inputs", KEOPS_TARGETS)
def test_cold_fk_lands_on_the_canonical_path_equilibrium(keops, inputs):
    cold = keops.forward(inputs, force=FZ50)
    assert cold.converged, cold.message
    assert cold.residual_norm < S.DEFAULT_TOL
    assert abs(cold.equilibrium_error()).max() < 1e-7
    ref = _tracked(keops, inputs, FZ50)
    assert _same(cold, ref), (cold.position, ref.position,
                              np.degrees([cold.parasitic_angle, ref.parasitic_angle]))
    assert _stable(keops, cold)


def test_cold_fk_is_deterministic(keops):
    a = keops.forward(KEOPS_TARGETS[0], force=FZ50)
    keops.forward(KEOPS_TARGETS[5], force=FZ50)  # an unrelated solve in between
    keops.forward(KEOPS_TARGETS[3], force=[0.0, 10.0, 50.0])
    b = keops.forward(KEOPS_TARGETS[0], force=FZ50)
    np.testing.assert_array_equal(a.position, b.position)
    np.testing.assert_array_equal(a.quaternion, b.quaternion)
    assert a.iterations == b.iterations


@pytest.mark.parametrize("inputs", [[0.390836, 0.381591, 0.383693],
                                    [0.342148, 0.319968, 0.345918],
                                    [0.289201, 0.295423, 0.323277]])
def test_cold_fk_under_a_lateral_load(keops, inputs):
    """Fx = 10 N with Fz = 50 N: the first two targets are ones where the earlier
    continuation (fixed 10 N steps, no branch check) ended on another stable equilibrium."""
    force = [10.0, 0.0, 50.0]
    cold = keops.forward(inputs, force=force)
    assert cold.converged, cold.message
    assert _same(cold, _tracked(keops, inputs, force))


def test_stewart_gough_cold_fk(keops):
    robot = pcmkit.load_design("stewart-gough")
    home = robot.home_solution()
    rng = np.random.default_rng(7)
    for _ in range(3):
        inputs = home.inputs + rng.uniform(-0.02, 0.02, robot.n_inputs)
        cold = robot.forward(inputs)
        assert cold.converged, cold.message
        assert _same(cold, _tracked(robot, inputs, np.zeros(3)))


def test_cold_ik_reaches_the_position(keops):
    home = keops.forward(keops.home_inputs, force=FZ50)
    target = home.position + np.array([0.02, -0.01, 0.02])
    sol = keops.inverse(target, force=FZ50)
    assert sol.converged, sol.message
    np.testing.assert_allclose(sol.position, target, atol=1e-12)
    fk = keops.forward(sol.inputs, force=FZ50, guess=sol)
    assert fk.converged and _same(fk, sol)


def test_step_limit_fails_honestly(keops):
    sol = keops.forward(KEOPS_TARGETS[0], force=FZ50, max_continuation_steps=1)
    assert not sol.converged
    assert sol.status == "continuation_failed"
    assert "more than 1 steps" in sol.message


def test_on_branch_rejects_a_rotated_equilibrium(keops):
    home = keops.home_solution()
    st = home.state.copy()
    assert S._on_branch(keops, home.state, st, "forward")
    from pcmkit.rotations import matrix_from_rotation_vector

    st.rotation = matrix_from_rotation_vector([0.0, 0.0, 1.5 * S.BRANCH_ANGLE]) @ st.rotation
    assert not S._on_branch(keops, home.state, st, "forward")
    st = home.state.copy()
    st.position = st.position + np.array([1.5 * S.BRANCH_POSITION, 0.0, 0.0])
    assert not S._on_branch(keops, home.state, st, "forward")


def test_a_step_that_leaves_its_branch_is_subdivided(keops, monkeypatch):
    """A converged step far from its prediction (here: a step's result rotated by 0.3 rad,
    as if Newton had landed on another equilibrium) is rejected and the step halved."""
    from pcmkit.rotations import matrix_from_rotation_vector

    inputs = KEOPS_TARGETS[3]
    ref = _tracked(keops, inputs, FZ50)
    newton = S._newton
    calls = []

    def counting(*a, **k):
        calls.append(1)
        return newton(*a, **k)

    monkeypatch.setattr(S, "_newton", counting)
    keops.forward(inputs, force=FZ50)
    normal = len(calls)
    calls.clear()

    def jumping(*a, **k):
        r = newton(*a, **k)
        calls.append(1)
        if len(calls) == 2 and r.converged:
            r.state = r.state.copy()
            r.state.rotation = matrix_from_rotation_vector([0.0, 0.0, 0.3]) @ r.state.rotation
        return r

    monkeypatch.setattr(S, "_newton", jumping)
    sol = keops.forward(inputs, force=FZ50)
    assert sol.converged and _same(sol, ref)
    assert len(calls) > normal  # the jumped step was rejected and retried in halves

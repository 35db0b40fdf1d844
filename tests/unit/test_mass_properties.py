"""Platform mass properties: a centre of mass off the reference point, added bodies (a
sensor), their combined inertia, and the weight's moment in the statics (docs/model.md
"Platform weight")."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import pcmkit
from pcmkit.design import Body, DesignError, load_builtin, loads_design, read_design, save_design
from pcmkit.design.io import design_to_toml
from pcmkit.design.schema import inertia_matrix
from pcmkit.rotations import matrix_from_quaternion
from pcmkit.solve import _evaluate, _Problem, _Workspace

G = (0.0, 0.0, 9.81)  # the built-in Deltas' frame: z points down


def _heavy(name: str = "keops-delta", com=(0.03, -0.01, 0.04), mass: float = 2.0, **model):
    d = load_builtin(name)
    return dataclasses.replace(
        d, gravity=G, platform_mass=mass, platform_com=com,
        model=dataclasses.replace(d.model, self_weight=True, **model))


def test_mass_properties_are_the_parallel_axis_sum():
    d = dataclasses.replace(
        load_builtin("keops-delta"), platform_mass=0.3, platform_com=(0.0, 0.0, -0.01),
        platform_inertia=(1e-3, 1e-3, 2e-3, 0.0, 0.0, 0.0),
        bodies=(Body(name="imu", mass=0.1, position=(0.02, 0.0, 0.03),
                     inertia=(2e-5, 3e-5, 4e-5, 0.0, 0.0, 0.0)),))
    mp = d.mass_properties()
    assert mp.mass == pytest.approx(0.4)
    com = (0.3 * np.array([0, 0, -0.01]) + 0.1 * np.array([0.02, 0, 0.03])) / 0.4
    np.testing.assert_allclose(mp.com, com, rtol=0, atol=1e-15)
    J = np.zeros((3, 3))
    for m, c, Ji in ((0.3, [0, 0, -0.01], inertia_matrix(d.platform_inertia)),
                     (0.1, [0.02, 0, 0.03], inertia_matrix(d.bodies[0].inertia))):
        r = np.asarray(c) - com
        J += Ji + m * (r @ r * np.eye(3) - np.outer(r, r))
    np.testing.assert_allclose(mp.inertia, J, rtol=1e-12, atol=0)
    assert np.all(np.linalg.eigvalsh(mp.inertia) > 0)


@pytest.mark.parametrize(("line", "field", "words"), [
    ("platform_inertia = [1.0, 1.0, 3.0, 0.0, 0.0, 0.0]", "platform_inertia", "triangle"),
    ("platform_inertia = [1.0, 1.0, 1.0, 2.0, 0.0, 0.0]", "platform_inertia", "semidefinite"),
    ("platform_com = [0.0, 0.0]", "platform_com", "3"),
    ('[[bodies]]\nname = "imu"\nmass = -0.1', "bodies[0].mass", ">= 0"),
    ('[[bodies]]\nname = "imu"\nmass = 0.1\ninertia = [1.0, 1.0, 5.0, 0.0, 0.0, 0.0]',
     "bodies[0].inertia", "triangle"),
    ('[[bodies]]\nname = "a"\nmass = 0.1\n[[bodies]]\nname = "a"\nmass = 0.2',
     "bodies[1].name", "unique"),
])
def test_bad_mass_properties_are_named(line, field, words):
    text = design_to_toml(load_builtin("keops-delta"))
    head, sep, tail = text.partition("\n[model]")
    if line.startswith("[["):
        bad = text + "\n" + line + "\n"
    else:
        key = line.split(" = ")[0]
        head = "\n".join(ln for ln in head.splitlines() if not ln.startswith(key + " "))
        bad = head + "\n" + line + sep + tail
    with pytest.raises(DesignError) as err:
        loads_design(bad, source="probe.toml")
    msg = str(err.value)
    assert "probe.toml" in msg and field in msg and words in msg, msg


def test_bodies_and_centre_of_mass_survive_a_file(tmp_path):
    d = dataclasses.replace(
        _heavy(), platform_inertia=(1e-3, 2e-3, 2.5e-3, 1e-4, 0.0, 0.0),
        bodies=(Body(name="imu", mass=0.05, position=(0.0, 0.01, 0.02)),))
    path = save_design(d, tmp_path / "heavy.toml")
    back = read_design(str(path))
    assert back == d
    assert back.mass_properties().mass == pytest.approx(2.05)


def test_weight_off_the_reference_point_is_its_moment():
    """A centre of mass at c is the same as the weight at the reference point plus the moment
    (R c) x W of the solved pose: both robots find the same equilibrium."""
    heavy = pcmkit.Robot(_heavy())
    sol = heavy.forward(heavy.home_inputs)
    assert sol.converged and sol.stable
    R = matrix_from_quaternion(sol.quaternion)
    data = heavy.engine.data
    W = data.gravity_force
    M = np.cross(R @ data.platform_com, W)
    assert np.abs(M).max() > 0.1  # a real moment: the test can tell
    plain = pcmkit.Robot(_heavy(com=(0.0, 0.0, 0.0)))
    twin = plain.forward(heavy.home_inputs, moment=M)
    assert twin.converged
    np.testing.assert_allclose(twin.position, sol.position, rtol=0, atol=1e-9)
    np.testing.assert_allclose(twin.quaternion, sol.quaternion, rtol=0, atol=1e-9)
    np.testing.assert_allclose(sol.weight_moment, M, rtol=1e-12, atol=1e-15)
    assert np.abs(sol.equilibrium_error()).max() < 1e-7
    # without the offset the platform sits elsewhere: the moment matters
    level = plain.forward(heavy.home_inputs)
    assert np.abs(level.quaternion - sol.quaternion).max() > 1e-4


def test_jacobian_of_the_weight_moment_matches_finite_differences():
    """The platform rotation columns carry d((R c) x W)/d phi (single shooting: the
    condensed Jacobian is the plain derivative)."""
    robot = pcmkit.Robot(_heavy("stewart-gough", com=(0.02, -0.03, 0.05), mass=0.5,
                                segments=1, steps_per_segment=20))
    sol = robot.forward(robot.home_inputs)
    assert sol.converged
    st = sol.state.copy()
    prob = _Problem("forward", st.inputs, None, None, np.zeros(3), np.zeros(3))
    ws = _Workspace(robot)
    _evaluate(robot, st, prob, ws, jac=True)
    J = ws.J.copy()
    Nz = robot.engine.data.n_z

    def residual(dphi):
        s = st.copy()
        s.rotation = pcmkit.rotations.matrix_from_rotation_vector(dphi) @ s.rotation
        w = _Workspace(robot)
        _evaluate(robot, s, prob, w, jac=False)
        return w.res.copy()

    for b in range(3):
        e = np.zeros(3)
        e[b] = 1e-6
        fd = (residual(e) - residual(-e)) / 2e-6
        np.testing.assert_allclose(J[:, Nz + 3 + b], fd, atol=2e-5 * np.abs(J).max())
    # and the term is there: the same column without the offset differs
    flat = pcmkit.Robot(_heavy("stewart-gough", com=(0.0, 0.0, 0.0), mass=0.5,
                               segments=1, steps_per_segment=20))
    w = _Workspace(flat)
    _evaluate(flat, st.copy(), prob, w, jac=True)
    assert np.abs(w.J[Nz + 3:Nz + 6, Nz + 3:Nz + 6] - J[Nz + 3:Nz + 6, Nz + 3:Nz + 6]).max() \
        > 1e-3


def test_reference_backend_has_the_weight_moment():
    design = _heavy(steps_per_segment=4)
    fast, ref = pcmkit.Robot(design), pcmkit.Robot(design, backend="reference")
    st = fast.forward(fast.home_inputs).state.copy()
    st.rotation = pcmkit.rotations.matrix_from_rotation_vector([0.01, -0.02, 0.005]) @ st.rotation
    prob = _Problem("forward", st.inputs, None, None, np.zeros(3), np.zeros(3))
    out = []
    for r in (fast, ref):
        ws = _Workspace(r)
        _evaluate(r, st.copy(), prob, ws, jac=True)
        out.append((ws.res.copy(), ws.J.copy()))
    for a, b in zip(*out, strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-8, atol=1e-9 * max(1.0, np.abs(b).max()))


def test_condensed_stiffness_has_the_weight_moment_stiffness():
    """The second route to the platform stiffness (the rods condensed, carried to the
    platform) adds the load stiffness of the weight at its centre of mass,
    (W . rc) I - sym(W rc^T): it equals the solver's reduced stiffness again."""
    from pcmkit.analysis.stability import condensed_stiffness

    d = load_builtin("stewart-gough")  # Cosserat rods: both routes agree to 1e-6
    for com in ((0.0, 0.0, 0.0), (0.02, -0.03, 0.05)):
        heavy = dataclasses.replace(d, gravity=(0.0, 0.0, -9.81), platform_mass=0.3,
                                    platform_com=com,
                                    model=dataclasses.replace(d.model, self_weight=True))
        robot = pcmkit.Robot(heavy)
        sol = robot.forward(robot.home_inputs)
        Kc, _ = condensed_stiffness(robot, sol)
        K_red = sol.stability.stiffness
        assert np.abs(Kc - K_red).max() <= 1e-6 * np.abs(K_red).max(), com
        # the rotation block on its own scale (the weight's term is ~1e-4 of it)
        rot = np.abs(K_red[3:, 3:]).max()
        assert np.abs(Kc - K_red)[3:, 3:].max() <= 1e-6 * rot, com

"""Joint types, self-weight, general sections and the Cosserat model on whole robots."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import pcmkit
from pcmkit.design import Section
from pcmkit.rotations import matrix_from_quaternion


def _with_rods(design, **changes):
    rods = tuple(dataclasses.replace(r, **changes) for r in design.rods)
    return dataclasses.replace(design, rods=rods)


def _keops(**changes):
    d = pcmkit.load_design("keops-delta").design
    return pcmkit.Robot(_with_rods(d, **changes))


@pytest.fixture(scope="module")
def clamped():
    # a clamped joint has no mounting axis of its own (its frame is attachment_orientation)
    return _keops(distal_joint="clamped", tilt_limit=None, joint_axis=None)


def test_clamped_distal_joints_hold_the_rod_frame(clamped):
    sol = clamped.forward([0.3, 0.33, 0.28], force=[0, 0, 20])
    assert sol.converged, sol.message
    assert abs(sol.equilibrium_error()).max() < 1e-8
    for rod in sol.rods:
        # the rod's end frame equals the platform frame (attachment orientation = identity)
        np.testing.assert_allclose(matrix_from_quaternion(rod.quaternion[-1]),
                                   sol.rotation_matrix, atol=1e-9)
    assert np.abs(sol.tip_moments).max() > 1e-4  # clamps carry moments
    ik = clamped.inverse(sol.position, force=[0, 0, 20], guess=sol)
    assert ik.converged
    np.testing.assert_allclose(ik.inputs, [0.3, 0.33, 0.28], atol=1e-8)


def test_clamped_platform_rotates_less_than_spherical(clamped):
    """Clamped rods make the parallelograms stiffer against platform rotation."""
    spherical = pcmkit.load_design("keops-delta")
    a = spherical.forward([0.3, 0.36, 0.26], force=[0, 0, 20])
    b = clamped.forward([0.3, 0.36, 0.26], force=[0, 0, 20])
    assert a.converged and b.converged
    assert b.parasitic_angle < a.parasitic_angle


def test_symmetric_clamped_keops_is_level(clamped):
    sol = clamped.forward([0.3, 0.3, 0.3], force=[0, 0, 50])
    assert sol.converged
    assert sol.parasitic_angle < 1e-11
    np.testing.assert_allclose(sol.tip_forces[:, 2], 50 / 6, atol=1e-9)


def test_free_twist_distal_joint_aligns_tangent_and_carries_no_torsion():
    # held along the platform's z axis: the home-rod mounting axis of the spherical joints
    # would contradict it
    robot = _keops(distal_joint="clamped_free_twist", tilt_limit=None, joint_axis=None)
    sol = robot.forward([0.3, 0.33, 0.28], force=[0, 0, 20])
    assert sol.converged, sol.message
    axis = sol.rotation_matrix[:, 2]
    for rod in sol.rods:
        R_tip = matrix_from_quaternion(rod.quaternion[-1])
        np.testing.assert_allclose(R_tip[:, 2], axis, atol=1e-9)
        assert abs(rod.moment[-1] @ R_tip[:, 2]) < 1e-9  # the solver tolerance (N m / Ls)
    assert abs(sol.equilibrium_error()).max() < 1e-8


def test_self_weight_is_carried_by_the_clamps():
    base = pcmkit.load_design("keops-delta").design
    d = dataclasses.replace(base.with_options(self_weight=True), platform_mass=0.5)
    robot = pcmkit.Robot(d)
    sol = robot.forward([0.3, 0.3, 0.3], force=[0, 0, 10])
    assert sol.converged, sol.message
    rod = d.rods[0]
    g = np.array(d.gravity)
    rod_weight = rod.material.density * rod.section.area * rod.length * g
    # the platform carries the payload and its own weight through the rod tips ...
    np.testing.assert_allclose(sol.tip_forces.sum(axis=0), [0, 0, 10] + 0.5 * g, atol=1e-9)
    # ... and the clamps carry that plus the weight of the six rods
    base_forces = np.array([r.force[0] for r in sol.rods])
    np.testing.assert_allclose(base_forces.sum(axis=0), [0, 0, 10] + 0.5 * g + 6 * rod_weight,
                               atol=1e-9)
    # weight lowers the platform (z down) relative to the weightless model
    light = pcmkit.load_design("keops-delta").forward([0.3, 0.3, 0.3], force=[0, 0, 10])
    assert sol.position[2] > light.position[2]


def test_general_section_equals_the_circular_one():
    base = pcmkit.load_design("keops-delta").design
    circ = base.rods[0].section
    general = Section.general(base.rods[0].material, bending_stiffness=circ.bending_stiffness,
                              torsional_stiffness=circ.torsional_stiffness,
                              axial_stiffness=circ.axial_stiffness, outer_radius=circ.radius)
    robot = pcmkit.Robot(_with_rods(base, section=general))
    a = pcmkit.Robot(base).forward([0.3, 0.32, 0.29], force=[0, 0, 10])
    b = robot.forward([0.3, 0.32, 0.29], force=[0, 0, 10])
    np.testing.assert_allclose(b.position, a.position, atol=1e-13)
    np.testing.assert_allclose(b.max_strain, a.max_strain, rtol=1e-12)


def test_cosserat_stewart_gough_with_free_twist_is_close_to_kirchhoff():
    kir = pcmkit.load_design("stewart-gough", rod_model="kirchhoff")
    cos = pcmkit.load_design("stewart-gough")  # the published model is Cosserat
    inputs = kir.home_inputs + np.array([0.01, -0.01, 0.0, 0.02, 0.0, -0.01])
    a = kir.forward(inputs, force=[0.5, 0, -2])
    b = cos.forward(inputs, force=[0.5, 0, -2])
    assert a.converged and b.converged, b.message
    assert abs(b.equilibrium_error()).max() < 1e-8
    d = np.linalg.norm(b.position - a.position)
    assert 1e-9 < d < 1e-4


def test_material_limits_are_reported_on_every_solution():
    base = pcmkit.load_design("keops-delta").design
    sol = pcmkit.Robot(base).forward([0.3, 0.35, 0.28], force=[0, 0, 20])
    assert sol.within_material_limits
    np.testing.assert_allclose(sol.strain_limit, base.rods[0].material.strain_limit)
    # the reported maxima are the maxima along the rods
    np.testing.assert_allclose(sol.max_stress, [r.von_mises_stress.max() for r in sol.rods])
    assert np.all(sol.max_stress > 0)
    # a stricter material makes the same pose a violation
    mat = dataclasses.replace(base.rods[0].material, strain_limit=0.5 * sol.max_strain.max())
    strict = pcmkit.Robot(_with_rods(base, material=mat))
    s2 = strict.forward([0.3, 0.35, 0.28], force=[0, 0, 20])
    assert s2.converged and not s2.within_material_limits
    assert s2.to_dict()["within_material_limits"] is False

"""The built-in stewart-gough against the published model of Till et al. (ICRA 2015).

The reference is :mod:`till_csg`, an implementation of Till's equations independent of
pcmkit (NumPy only, its own parameters), solved here in its continuum limit (500 RK4 steps
per rod: doubling the steps twice changes its answer by < 2e-14 m). The tolerances are
issue 17's: the IK lengths at (0, 0.02, 0.48) m with a level platform within 2e-8 m, and
the FK of the reference lengths under F = (0, 0, -0.5) N within 1e-7 m, both at the design's
default discretisation.
"""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest

import pcmkit
from pcmkit.rotations import matrix_from_quaternion

# loaded by path: works with both the default and the importlib import modes
_spec = importlib.util.spec_from_file_location(
    "_pcmkit_regression_till_csg", Path(__file__).with_name("till_csg.py"))
_till = sys.modules.setdefault(_spec.name, importlib.util.module_from_spec(_spec))
_spec.loader.exec_module(_till)  # registered first: its dataclass looks its module up
TillCSG = _till.TillCSG

POSITION = np.array([0.0, 0.02, 0.48])
FORCE = np.array([0.0, 0.0, -0.5])
IK_TOL, FK_TOL = 2e-8, 1e-7


@pytest.fixture(scope="module")
def reference():
    ref = TillCSG(steps=500)
    lengths, x = ref.inverse(POSITION)
    position, rotation = ref.forward(lengths, force=FORCE, start=(x, POSITION, np.eye(3)))
    return lengths, position, rotation


def _errors(robot, reference):
    lengths, position, rotation = reference
    ik = robot.inverse(POSITION, orientation=[1.0, 0.0, 0.0, 0.0])
    assert ik.converged, ik.message
    fk = robot.forward(lengths, force=FORCE, guess=ik)
    assert fk.converged, fk.message
    D = matrix_from_quaternion(fk.quaternion).T @ rotation
    # rotation angle of D from its skew part: full precision for small angles (acos is not)
    skew = np.array([D[2, 1] - D[1, 2], D[0, 2] - D[2, 0], D[1, 0] - D[0, 1]])
    angle = math.atan2(0.5 * np.linalg.norm(skew), 0.5 * (np.trace(D) - 1.0))
    return (np.abs(ik.inputs - lengths).max(), np.abs(fk.position - position).max(), angle)


def test_the_design_is_the_published_cosserat_model():
    design = pcmkit.load_design("stewart-gough").design
    assert design.model.rod_model == "cosserat"
    for rod in design.rods:
        sec, mat = rod.section, rod.material
        # Kse = diag(GA, GA, EA) with GA = G A, Kbt = diag(EI, EI, GJ), E = 207 GPa, r = 0.65 mm
        assert sec.radius == 0.00065 and mat.youngs_modulus == 207e9
        assert mat.poisson_ratio == 0.305
        assert sec.shear_stiffness == pytest.approx(mat.shear_modulus * sec.area, rel=1e-15)
        assert sec.axial_stiffness == pytest.approx(mat.youngs_modulus * sec.area, rel=1e-15)


def test_default_settings_match_the_reference(reference):
    ik_err, fk_err, angle = _errors(pcmkit.load_design("stewart-gough"), reference)
    assert ik_err <= IK_TOL, f"IK lengths {ik_err:.2e} m off the reference"
    assert fk_err <= FK_TOL, f"FK position {fk_err:.2e} m off the reference"
    assert angle <= 1e-7, f"FK orientation {angle:.2e} rad off the reference"


def test_fine_settings_converge_to_the_reference(reference):
    # pcmkit's own continuum limit and the reference's agree far below the tolerances
    robot = pcmkit.load_design("stewart-gough", segments=8, steps_per_segment=100)
    ik_err, fk_err, angle = _errors(robot, reference)
    assert ik_err < 1e-10 and fk_err < 1e-10 and angle < 1e-10, (ik_err, fk_err, angle)


def test_the_tolerances_tell_kirchhoff_from_cosserat(reference):
    # the inextensible model of the same rods misses them: the test can fail
    ik_err, fk_err, _ = _errors(pcmkit.load_design("stewart-gough", rod_model="kirchhoff"),
                                reference)
    assert ik_err > 10 * IK_TOL and fk_err > 10 * FK_TOL, (ik_err, fk_err)
